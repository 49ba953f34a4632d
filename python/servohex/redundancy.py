"""Redundant actuation: platforms with 7 or 8 legs (``hahn-map-7``, ``hahn-map-8``).

With n > 6 legs the leg forces that hold or move the table are not unique: F = F_LN + N lam,
the least-norm part and n - 6 internal forces lam that put no wrench on the table (the null
space of J_t6^T, ``crates/servohex/src/mechanics/statics.rs``). Internal-force mode k is named by
the redundant leg 6 + k, which pushes in it. ``simulate(..., prestress=...)`` commands lam,
``simulate(..., failure=...)`` fails a leg; this module reads both back from a result.

>>> import servohex as sx
>>> basis, legs = modes(sx.load("hahn-map-8"))
>>> basis.shape, legs
((8, 2), [6, 7])
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import _core
from .config import Config, load
from .result import Result

__all__ = ["failure_option", "internal_forces", "modes", "prestress_error", "prestress_option", "prestress_reference"]

_FAILURE_KEYS = frozenset({"leg", "time", "mode", "told"})


def modes(config: Config | str, pose: Sequence[float] | None = None) -> tuple[np.ndarray, list[int]]:
    """The internal-force modes at ``pose`` (default: the home pose): the orthonormal basis N
    (n, n - 6) of the null space of J_t6^T, and the leg naming each mode."""
    cfg = load(config) if isinstance(config, str) else config
    at = np.asarray(cfg.to_dict()["geometry"]["home_pose"] if pose is None else pose, dtype=float).reshape(1, 6)
    basis, legs = _core.internal_force_modes(cfg._inner, at)
    return np.asarray(basis), list(legs)


def internal_forces(result: Result) -> np.ndarray:
    """lam(t) = N^T F_p of a run (N), shape (samples, n - 6): the internal forces of the
    recorded chamber pressures at the recorded poses."""
    cfg = Config.from_toml(result.config_toml)
    return np.asarray(_core.internal_forces(cfg._inner, np.asarray(result.pose), np.asarray(result.p_i), np.asarray(result.p_ii)))


def prestress_reference(result: Result) -> np.ndarray | None:
    """lam_d(t) (N) of a run's ``prestress`` option at its samples, shape (samples, modes), or
    None for a run without one."""
    option = result.options.get("prestress")
    if option is None:
        return None
    t, values = np.asarray(option["t"], dtype=float), np.asarray(option["values"], dtype=float)
    return np.column_stack([np.interp(result.t, t, values[:, k]) for k in range(values.shape[1])])


def prestress_error(result: Result, t_start: float | None = None, t_end: float | None = None) -> tuple[float, float]:
    """(root mean square, largest) of |lam(t) - lam_d(t)| (N) over a prestressed run's samples
    with t_start <= t <= t_end (s; default all); ArgumentError for a run without a prestress
    or a window without samples."""
    ref = prestress_reference(result)
    if ref is None:
        raise _core.ArgumentError("argument: the run has no prestress option (simulate(..., prestress=...))")
    t = np.asarray(result.t)
    inside = (t >= (-np.inf if t_start is None else t_start)) & (t <= (np.inf if t_end is None else t_end))
    if not inside.any():
        raise _core.ArgumentError(f"argument: the window [{t_start}, {t_end}] s holds no sample of the run ({t[0]} to {t[-1]} s)")
    err = np.linalg.norm(internal_forces(result)[inside, : ref.shape[1]] - ref[inside], axis=1)
    return float(np.sqrt(np.mean(err**2))), float(err.max())


def prestress_option(prestress: float | Sequence[float] | Mapping[str, Any] | None) -> dict[str, list[Any]] | None:
    """``simulate``'s ``prestress`` argument as recorded: ``{"t": [...], "values": [[...], ...]}``."""
    if prestress is None:
        return None
    if isinstance(prestress, Mapping):
        if set(prestress) != {"t", "values"}:
            raise _core.ArgumentError(f"argument: prestress = {dict(prestress)!r}: expected the keys 't' and 'values'")
        t = np.atleast_1d(np.asarray(prestress["t"], dtype=float))
        values = np.asarray(prestress["values"], dtype=float)
        values = values.reshape(len(t), -1) if values.ndim < 2 else values
        return {"t": t.tolist(), "values": values.tolist()}
    try:
        row = np.atleast_1d(np.asarray(prestress, dtype=float))
    except (TypeError, ValueError):
        raise _core.ArgumentError(
            f"argument: prestress = {prestress!r}: expected internal forces in N, a list of them or {{'t': ..., 'values': ...}}"
        ) from None
    if row.ndim != 1:
        raise _core.ArgumentError(f"argument: prestress = {prestress!r}: expected one internal force per mode")
    return {"t": [0.0], "values": [row.tolist()]}


def failure_option(failure: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """``simulate``'s ``failure`` argument as recorded: leg, time, mode and told."""
    if failure is None:
        return None
    if not isinstance(failure, Mapping) or not {"leg", "time", "mode"} <= set(failure) <= _FAILURE_KEYS:
        raise _core.ArgumentError(f"argument: failure = {failure!r}: expected {{'leg': i, 'time': t, 'mode': 'stuck' | 'closed' | 'vented', 'told': bool}}")
    leg, told = failure["leg"], failure.get("told", False)
    if isinstance(leg, bool) or not isinstance(leg, (int, np.integer)) or not isinstance(told, bool):
        raise _core.ArgumentError(f"argument: failure = {dict(failure)!r}: expected an integer leg and a bool told")
    return {"leg": int(leg), "time": float(failure["time"]), "mode": str(failure["mode"]), "told": told}
