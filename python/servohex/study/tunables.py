"""The design parameters each built-in controller declares tunable in the core
(``crates/servohex/src/control/tunable.rs``: key, range, scale, meaning), and how a set of
their values becomes a configuration.

A ``value`` sets the number at its key, a ``factor`` multiplies entries of an array of poles
(all, one DOF row, or one pole of every row; several factors on one key multiply), a
``switch`` sets a boolean.

>>> import servohex as sx
>>> from servohex.study import tunables
>>> cfg = sx.load("hahn-map")
>>> params = tunables.tunable("FL-RMNP")
>>> tuned = tunables.apply(cfg, params, {"control.fl.poles:scale_z": 1.5})
>>> tuned.to_dict()["control"]["fl"]["poles"][2]
[-45.0, -67.5, -90.0]
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .. import _core
from ..config import Config
from ..simulation import controller_name

__all__ = ["Tunable", "apply", "design_values", "fragment", "overrides", "tunable"]


@dataclasses.dataclass(frozen=True)
class Tunable:
    """One tunable design parameter of a controller (from the core's table)."""

    controller: str
    name: str
    """The key for a value or a switch; ``<key>:scale``, ``<key>:scale_<dof>`` or
    ``<key>:scale_<k>`` for a factor."""
    key: str
    kind: str
    """``"value"``, ``"factor"`` or ``"switch"``."""
    entries: str
    """What a factor multiplies: ``"all"``, ``"row"`` (DOF ``index``) or ``"column"`` (entry
    ``index`` of every row); empty for values and switches."""
    index: int
    lo: float
    hi: float
    scale: str
    """``"lin"`` or ``"log"`` (uniform in log |value|)."""
    unit: str
    meaning: str


def tunable(controller: str) -> list[Tunable]:
    """The tunable parameters of ``controller`` (case-insensitive); none for a controller of
    your own or a plugin's.

    Raises:
        ArgumentError: an unknown controller name (listing the registered ones).
    """
    name = controller_name(controller)
    return [
        Tunable(c, n, key, kind, entries, int(index), float(lo), float(hi), scale, unit, meaning)
        for c, n, key, kind, entries, index, (lo, hi), scale, unit, meaning in _core.simulation_names()["tunable"]
        if c == name
    ]


def design_values(config: Config, params: Sequence[Tunable]) -> dict[str, Any]:
    """The values of ``params`` that reproduce ``config``'s own design: each factor 1, each
    value and switch as the config holds it."""
    tree = config.to_dict()
    return {p.name: 1.0 if p.kind == "factor" else _at(tree, p.key) for p in params}


def apply(config: Config, params: Sequence[Tunable], values: Mapping[str, Any]) -> Config:
    """``config`` with the parameters named in ``values`` set (those not named keep the
    config's design), validated again.

    Raises:
        ArgumentError: a name that is not one of ``params``.
        ConfigError: a value the config does not accept (naming the field).
    """
    return config.replace(overrides(config, params, values)) if values else config


def overrides(config: Config, params: Sequence[Tunable], values: Mapping[str, Any]) -> dict[str, Any]:
    """The dotted-key overrides of :meth:`servohex.Config.replace` that ``values`` make."""
    by_name = {p.name: p for p in params}
    unknown = sorted(set(values) - set(by_name))
    if unknown:
        raise _core.ArgumentError(f"argument: {unknown[0]!r} is not a tunable parameter here; known: {', '.join(by_name)}")
    tree = config.to_dict()
    out: dict[str, Any] = {}
    for name, value in values.items():
        p = by_name[name]
        if p.kind == "value":
            out[p.key] = float(value)
        elif p.kind == "switch":
            out[p.key] = bool(value)
        else:
            current = np.asarray(out.get(p.key, _at(tree, p.key)), dtype=np.float64)
            if p.entries == "all":
                current = current * float(value)
            elif p.entries == "row":
                current[p.index] *= float(value)
            elif current.ndim == 2:
                current[:, p.index] *= float(value)
            else:
                current[p.index] *= float(value)
            out[p.key] = current.tolist()
    return out


def fragment(config: Config, params: Sequence[Tunable], values: Mapping[str, Any], *, comment: Sequence[str] = ()) -> str:
    """The keys that ``values`` change, as a TOML fragment of ``[control.*]`` tables to paste
    into a parameter file (or pass to ``Config.replace`` after ``tomllib.loads``)."""
    changed = overrides(config, params, values)
    tables: dict[str, list[str]] = {}
    for key, value in changed.items():
        table, _, leaf = key.rpartition(".")
        tables.setdefault(table, []).append(f"{leaf} = {_toml(value)}")
    lines = [f"# {c}" for c in comment]
    for table, items in tables.items():
        lines += ["", f"[{table}]", *items]
    return "\n".join(lines).lstrip("\n") + "\n"


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        if value and isinstance(value[0], list):
            return "[\n" + "".join(f"  {_toml(row)},\n" for row in value) + "]"
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(float(value))


def _at(tree: Mapping[str, Any], key: str) -> Any:
    node: Any = tree
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise _core.ArgumentError(f"argument: the configuration has no {key} (the controller's design table is missing)")
        node = node[part]
    return node
