"""Parameter sets: the shipped presets, TOML files, and validated replacement of values.

A :class:`Config` is immutable and always valid: every constructor and :meth:`Config.replace`
runs the full validation of the Rust core, and a bad value raises
:class:`servohex.ConfigError` naming the dotted field, the value and the allowed range.
"""

from __future__ import annotations

import math
import numbers
import os
import re
import tomllib
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from . import _core

__all__ = ["Config", "load", "presets"]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def presets() -> list[str]:
    """Names of the shipped presets, e.g. ``["hahn-map", "nanua-hydraulic"]``.

    The TOML files themselves are in the ``presets/`` folder of the installed package.
    """
    return list(_core.preset_names())


def load(name_or_path: str | os.PathLike[str]) -> Config:
    """Loads a shipped preset by name, or a TOML parameter file by path.

    A string is a preset name unless it ends in ``.toml`` or contains a path separator;
    a :class:`os.PathLike` is always a path.

    Raises:
        ConfigError: unknown preset (the message lists the names), a file that is not UTF-8
            text, malformed TOML (the message gives the path, line and column), an unknown
            key, a value of the wrong type, or a value outside its range.
        FileError: the path does not exist, is a directory, cannot be read, or is larger
            than a parameter file can be (``err.path`` is the path).
    """
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise _core.ArgumentError(f"argument: load() takes a preset name or a path, not {type(name_or_path).__name__}")
    text = os.fsdecode(os.fspath(name_or_path))
    is_path = isinstance(name_or_path, os.PathLike) or _looks_like_path(text)
    if not is_path and text not in _core.preset_names() and Path(text).exists():
        is_path = True
    if is_path:
        return Config(_core.Config.from_file(text))
    return Config(_core.Config.preset(text))


def _looks_like_path(text: str) -> bool:
    return text.endswith(".toml") or os.sep in text or (os.altsep is not None and os.altsep in text)


class Config:
    """A complete, validated parameter set of one machine (geometry, bodies, actuators,
    friction, end stops, simulation defaults). All values SI.

    Create one with :func:`servohex.load` or :meth:`Config.from_toml`; derive variants with
    :meth:`replace`. Two configs are equal when all their values are.
    """

    __slots__ = ("_inner",)

    def __init__(self, inner: _core.Config) -> None:
        if not isinstance(inner, _core.Config):
            raise TypeError("use servohex.load(name_or_path) or Config.from_toml(text)")
        self._inner = inner

    @classmethod
    def from_toml(cls, text: str) -> Config:
        """Parses and validates a parameter set written as TOML.

        Raises:
            ConfigError: malformed TOML, an unknown or missing key, a value of the wrong
                type or an array of the wrong length (the message gives the line and
                column), or a value out of range.
        """
        if not isinstance(text, str):
            raise _config_error("toml", type(text).__name__, "TOML text as a str")
        return Config(_core.Config.from_toml(text))

    @property
    def name(self) -> str:
        """Short name (the preset name for shipped presets)."""
        return self._inner.name

    @property
    def description(self) -> str:
        """One line on what this machine is."""
        return self._inner.description

    @property
    def n_legs(self) -> int:
        """Number of legs n (6 to 8)."""
        return self._inner.n_legs

    @property
    def leg_type(self) -> str:
        """Joint type of the legs from base to table: ``"UPS"`` or ``"UPU"``."""
        return self._inner.leg_type

    @property
    def actuator(self) -> str:
        """Kind of actuators: ``"pneumatic"`` or ``"hydraulic"``."""
        return self._inner.actuator_kind

    def to_toml(self) -> str:
        """The parameter set as TOML text (comments of a source file are not kept);
        ``Config.from_toml(c.to_toml()) == c``."""
        return self._inner.to_toml()

    def to_dict(self) -> dict[str, Any]:
        """The parameter set as nested dicts and lists (a fresh copy; editing it changes
        nothing here)."""
        return tomllib.loads(self.to_toml())

    def replace(self, overrides: Mapping[str, Any] | None = None, /, **tables: Any) -> Config:
        """A copy with some values replaced, validated again.

        Keys are dotted paths into the parameter set; nested mappings are flattened into
        such paths, and keyword arguments name top-level keys. These three are the same::

            cfg.replace({"table.mass": 40.0, "leg.stroke": 0.25})
            cfg.replace({"table": {"mass": 40.0}, "leg": {"stroke": 0.25}})
            cfg.replace(table={"mass": 40.0}, leg={"stroke": 0.25})

        Values may be Python or numpy numbers, strings, bools, sequences or arrays (for
        vectors and matrices), and mappings inside sequences (``leg_overrides``). A number
        takes the type of the value it replaces: ``{"table.mass": 40}`` sets the float
        40.0, and an integral float replacing an integer (``simulation.substeps``) becomes
        that integer.

        Raises:
            ConfigError: naming the field, for an unknown key, a value of the wrong type,
                or a value outside its range.
        """
        if overrides is not None and not isinstance(overrides, Mapping):
            raise _core.ArgumentError(f"argument: overrides must be a mapping of dotted keys to values, not {type(overrides).__name__}")
        items = list(_flatten(overrides or {}, ""))
        items += list(_flatten(tables, ""))
        current = self.to_dict()
        pairs = [(key, _toml_value(key, value, _lookup(current, key))) for key, value in items]
        return Config(self._inner.replace(pairs))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Config):
            return NotImplemented
        return self._inner == other._inner

    __hash__ = None  # type: ignore[assignment]

    def __reduce__(self) -> tuple[Any, ...]:
        return (Config.from_toml, (self.to_toml(),))

    def __repr__(self) -> str:
        desc = f" - {self.description}" if self.description else ""
        return f"<Config {self.name!r}: {self.n_legs} {self.leg_type} legs, {self.actuator}{desc}>"


# a parameter value nests at most this deep (leg_overrides -> table -> matrix -> row)
_MAX_DEPTH = 8


def _flatten(mapping: Mapping[str, Any], prefix: str, depth: int = 0) -> Iterator[tuple[str, Any]]:
    if depth > _MAX_DEPTH:
        raise _config_error(prefix.rstrip("."), "...", f"at most {_MAX_DEPTH} levels of nested tables")
    for key, value in mapping.items():
        if not isinstance(key, str):
            raise _config_error(prefix + str(key), key, "a string key")
        if isinstance(value, Mapping):
            yield from _flatten(value, f"{prefix}{key}.", depth + 1)
        else:
            yield prefix + key, value


_MISSING = object()


def _lookup(tree: Any, key: str) -> Any:
    for part in key.split("."):
        if not isinstance(tree, dict) or part not in tree:
            return _MISSING
        tree = tree[part]
    return tree


def _config_error(field: str, value: Any, expected: str) -> _core.ConfigError:
    text = repr(value)
    err = _core.ConfigError(f"config: {field} = {text}: {expected}")
    err.field, err.value, err.expected = field, text, expected
    return err


def _toml_value(key: str, value: Any, current: Any, depth: int = 0) -> str:
    """Python value -> TOML value text; numbers take the type of ``current``."""
    if depth > _MAX_DEPTH:
        raise _config_error(key, "...", f"a value nested at most {_MAX_DEPTH} levels deep")
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, numbers.Number):
        if not isinstance(value, numbers.Real):
            raise _config_error(key, value, "a real number")
        if isinstance(current, bool):
            raise _config_error(key, value, "true or false")
        if isinstance(value, numbers.Integral):
            whole = int(value)
            if not -(2**63) <= whole < 2**63:
                raise _config_error(key, f"an integer of {whole.bit_length()} bits", "a number within the range of a 64-bit integer")
            return _float(float(whole)) if isinstance(current, float) else str(whole)
        try:
            x = float(value)
        except OverflowError:
            raise _config_error(key, value, "a real number within the range of a 64-bit float") from None
        if isinstance(current, int):
            if x.is_integer() and -(2**63) <= x < 2**63:
                return str(int(x))
            raise _config_error(key, value, "an integer")
        return _float(x)
    if isinstance(value, str):
        return _string(key, value)
    if isinstance(value, (list, tuple)):
        inner = current if isinstance(current, list) else []
        return "[" + ", ".join(_toml_value(f"{key}[{i}]", v, inner[i] if i < len(inner) else _MISSING, depth + 1) for i, v in enumerate(value)) + "]"
    if isinstance(value, Mapping):
        table = current if isinstance(current, dict) else {}
        parts = []
        for k, v in value.items():
            bare = str(k) if _BARE_KEY.match(str(k)) else _string(f"{key}.{k}", str(k))
            parts.append(f"{bare} = {_toml_value(f'{key}.{k}', v, table.get(k, _MISSING), depth + 1)}")
        return "{ " + ", ".join(parts) + " }"
    raise _config_error(key, value, f"a number, string, bool, sequence or mapping, not {type(value).__name__}")


def _float(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    text = repr(x)
    return text if any(c in text for c in ".en") else text + ".0"


def _string(key: str, text: str) -> str:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise _config_error(key, text, f"valid Unicode text ({exc.reason} at position {exc.start})") from None
    out = []
    for ch in text:
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'
