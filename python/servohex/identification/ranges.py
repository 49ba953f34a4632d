"""The parameters an identification may fit: scalar keys of a config with the two-sided range
the core validates them against, and the scaled coordinates the fit works in.

The ranges are the core's (``scalar_rules`` in ``crates/servohex/src/config/validate.rs``).
Python has no accessor for that table, so a range is read from the :class:`ConfigError`
the core raises for the key set to NaN ("a finite value from 0 to 1e6 N"); a key whose
message states no two-sided range cannot be fitted.

Scaling: a config parameter whose start value v0 is positive and whose range lies in v >= 0
is fitted as theta = ln(v / v0) (relative units: theta = 0.1 is +10.5 %); any other as
theta = (v - v0) / s with s = |v0|, or a thousandth of its range when v0 = 0. A start-state
value (``initial.*``, :mod:`.models`) is fitted on a linear scale of a fixed unit
(:attr:`ParameterRange.step`: 1 mm, 1 bar, 1 mrad), whatever its start value, 0 included.

>>> import servohex as sx
>>> from servohex.identification import parameter_range
>>> r = parameter_range(sx.load("hahn-map"), "friction.coulomb")
>>> r.lo, r.hi, r.unit
(0.0, 1000000.0, 'N')
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from typing import Any

from .. import _core
from ..config import Config, _lookup

__all__ = ["ORDERED_KEYS", "ParameterRange", "fit_range", "fittable_keys", "number_at", "parameter_range"]

ORDERED_KEYS = (
    ("friction.coulomb", "friction.static_force"),
    ("pneumatic.exhaust_pressure", "pneumatic.supply_pressure"),
    ("pneumatic.polytropic_exponent", "pneumatic.kappa"),
    ("pneumatic.valve.underlap", "pneumatic.valve.spool_max"),
    ("hydraulic.return_pressure", "hydraulic.supply_pressure"),
)
"""Pairs (a, b) of keys that the core's validation requires in the order a <= b (or a < b),
stated here because Python has no accessor for the rules between keys. When a fit varies one
of a pair and not the other, the other's value bounds it."""

_FROM_TO = re.compile(r"^a finite value from (\S+) to (\S+)\s*(.*)$")
_BETWEEN = re.compile(r"^a finite value (>=|>) (\S+) and (<=|<) (\S+)\s*(.*)$")


@dataclass(frozen=True)
class ParameterRange:
    """A config key with its allowed range lo <= v <= hi (< at an exclusive bound)."""

    key: str
    lo: float
    hi: float
    lo_exclusive: bool
    hi_exclusive: bool
    unit: str
    """Unit and remark as the core states them, e.g. ``"N"`` or ``"(damping ratio)"``."""
    expected: str
    """The range as the core's messages state it."""
    step: float | None = None
    """The unit of a linearly scaled value, theta = (v - v0) / step (a start-state value:
    1e-3 m, 1e5 Pa, 1e-3 rad); None for a config parameter (the rule of the module doc)."""

    @property
    def log_scaled(self) -> bool:
        """Whether a positive value of this key is fitted in ln units (a config parameter
        whose range lies within v >= 0)."""
        return self.step is None and self.lo >= 0.0

    def theta_bounds(self, v0: float) -> tuple[float, float]:
        """Bounds of the scaled coordinate theta about the start value ``v0``; an exclusive
        bound is moved inwards by a relative 1e-9."""
        lo = self.lo + (abs(self.lo) * 1e-9 + 1e-300 if self.lo_exclusive else 0.0)
        hi = self.hi - (abs(self.hi) * 1e-9 if self.hi_exclusive else 0.0)
        if self.log_scaled and v0 > 0.0:
            return (math.log(lo / v0) if lo > 0.0 else -math.inf), math.log(hi / v0)
        s = self.linear_scale(v0)
        return (lo - v0) / s, (hi - v0) / s

    def linear_scale(self, v0: float) -> float:
        """s of theta = (v - v0) / s: :attr:`step` when set, else |v0|, or a thousandth of
        the range when v0 = 0."""
        if self.step is not None:
            return self.step
        return abs(v0) if v0 != 0.0 else 1e-3 * (self.hi - self.lo)

    def value(self, theta: float, v0: float) -> float:
        """The parameter value at scaled coordinate ``theta``."""
        if self.log_scaled and v0 > 0.0:
            return v0 * math.exp(theta)
        return v0 + theta * self.linear_scale(v0)

    def scale_name(self, v0: float) -> str:
        """``"ln"`` or ``"linear"``: how this key is scaled about ``v0``."""
        return "ln" if self.log_scaled and v0 > 0.0 else "linear"


def _leaves(tree: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _leaves(v, f"{prefix}{k}.")
    else:
        yield prefix.rstrip("."), tree


def fittable_keys(config: Config) -> list[str]:
    """The dotted keys of ``config`` that hold a real number (candidates for a fit)."""
    return [k for k, v in _leaves(config.to_dict()) if isinstance(v, float)]


def parameter_range(config: Config, key: str) -> ParameterRange:
    """The range the core validates ``key`` against.

    Raises:
        ArgumentError: ``key`` is not a real-valued key of ``config`` (the message suggests
            the closest keys), or the core states no two-sided range for it.
    """
    keys = fittable_keys(config)
    if key not in keys:
        close = difflib.get_close_matches(key, keys, n=3, cutoff=0.5)
        hint = f"; did you mean {', '.join(close)}?" if close else f"; real-valued keys of this config: {', '.join(keys[:12])} ..."
        raise _core.ArgumentError(f"argument: params: {key!r} is not a real-valued parameter of config {config.name!r}{hint}")
    try:
        config.replace({key: math.nan})
    except _core.ConfigError as err:
        expected = str(getattr(err, "expected", ""))
        if getattr(err, "field", key) == key:
            m = _FROM_TO.match(expected)
            if m is not None:
                return ParameterRange(key, float(m.group(1)), float(m.group(2)), False, False, m.group(3).strip(), expected)
            m = _BETWEEN.match(expected)
            if m is not None:
                return ParameterRange(key, float(m.group(2)), float(m.group(4)), m.group(1) == ">", m.group(3) == "<", m.group(5).strip(), expected)
    raise _core.ArgumentError(f"argument: params: {key!r} has no two-sided range in the core's validation, so it cannot be fitted")


def fit_range(config: Config, key: str, fitted: Sequence[str]) -> ParameterRange:
    """:func:`parameter_range` narrowed by :data:`ORDERED_KEYS` partners of ``key`` that are
    not in ``fitted`` (their config values bound it, exclusively)."""
    r = parameter_range(config, key)
    tree = config.to_dict()
    for a, b in ORDERED_KEYS:
        other = b if key == a else a if key == b else None
        if other is None or other in fitted:
            continue
        bound = number_at(tree, other)
        if bound is None:
            continue
        if key == a and bound < r.hi:
            r = replace(r, hi=bound, hi_exclusive=True, expected=f"{r.expected}, and < {other} = {bound:g}")
        elif key == b and bound > r.lo:
            r = replace(r, lo=bound, lo_exclusive=True, expected=f"{r.expected}, and > {other} = {bound:g}")
    return r


def number_at(config: Config | dict[str, Any], key: str) -> float | None:
    """The real number at the dotted ``key`` of a config (or of its ``to_dict()`` tree);
    None where the config holds none there."""
    value = _lookup(config.to_dict() if isinstance(config, Config) else config, key)
    return float(value) if isinstance(value, float) else None
