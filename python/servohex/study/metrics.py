"""What a study keeps of each run: numbers computed from its :class:`servohex.Result`.

- ``q_x``, ``q_xdd``: Hahn's quality indices (Hahn eq. 25a, Hahn eq. 25b; :func:`servohex.quality`).
- ``consumption``: what the actuators drew from the supply (kg of air or m³ of oil).
- ``cpu_median_us``, ``cpu_p99_us``: controller CPU time per sample (µs).
- ``end_stop_events``: end-stop contacts of the run.
- step metrics of a run that follows :func:`servohex.signals.step`
  (:func:`servohex.quality.step_metrics`, band 2 %): ``reach_final_time``,
  ``reach_command_time``, ``rise_time``, ``settling_time``, ``overshoot``, ``undershoot``,
  ``steady_state_error``, ``pre_step_offset``, ``final_change``, ``coupling_x``,
  ``coupling_y``; and ``step_swing``, the peak-to-peak motion of the stepped coordinate over
  the last :data:`servohex.sensitivity.NANUA_TAIL` s (a run that still moves there has not
  settled, whatever its reach time says).
- ``max:<series>``: the largest absolute value of a recorded series of the Result
  (``max:p_i``, ``max:force``, ``max:pose_error``, ...: :data:`SERIES`).

A metric that a run cannot give (it failed before two samples, a step it never reached) is
NaN in the catalogue.

>>> import servohex as sx
>>> from servohex.study import metrics
>>> r = sx.simulate("hahn-map", controller="PD", signal=sx.signals.circle(), t_end=0.2)
>>> values = metrics.compute(r, ["q_x", "max:p_i", "end_stop_events"])
>>> sorted(values)
['end_stop_events', 'max:p_i', 'q_x']
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..quality import quality, step_metrics
from ..result import Result

__all__ = ["QUALITY", "SERIES", "STEP", "check_metric", "column", "compute"]

QUALITY = ("q_x", "q_xdd", "consumption", "cpu_median_us", "cpu_p99_us", "end_stop_events")
"""Metrics of every run."""
STEP = (
    "reach_final_time",
    "reach_command_time",
    "rise_time",
    "settling_time",
    "overshoot",
    "undershoot",
    "steady_state_error",
    "pre_step_offset",
    "final_change",
    "coupling_x",
    "coupling_y",
    "step_swing",
)
"""Metrics of a run that follows a step."""
SERIES = ("pose", "velocity", "acceleration", "pose_error", "u", "z", "p_i", "p_ii", "spool", "force", "supply_flow")
"""Recorded series that ``max:<series>`` takes."""

STEP_BAND = 0.02
"""Band of the reach times and the settling threshold (fraction of the step)."""


def check_metric(name: Any, where: str, error: Callable[[str, Any, str], Exception]) -> None:
    """Raises ``error(where, name, allowed)`` unless ``name`` is a metric."""
    if isinstance(name, str) and (name in QUALITY or name in STEP or (name.startswith("max:") and name[4:] in SERIES)):
        return
    raise error(where, name, f"a metric: one of {', '.join(QUALITY + STEP)}, or max:<series> with a series of {', '.join(SERIES)}")


def column(name: str) -> str:
    """The catalogue column of metric ``name``: ``max:p_i`` -> ``max_p_i``, others as named."""
    return name.replace(":", "_")


def compute(result: Result, names: Sequence[str]) -> dict[str, float]:
    """The metrics ``names`` of ``result`` (NaN where the run cannot give one)."""
    out: dict[str, float] = {}
    usable = len(result.t) >= 2
    q = quality(result) if usable and any(n in QUALITY[:3] for n in names) else None
    step = None
    if usable and result.signal.get("kind") == "step" and any(n in STEP for n in names):
        try:
            step = step_metrics(result, band=STEP_BAND)
        except Exception:  # a run that ends before the step, or never leaves its start
            step = None
    for name in names:
        value: Any
        if name in ("q_x", "q_xdd", "consumption"):
            value = None if q is None else getattr(q, name)
        elif name == "cpu_median_us":
            value = result.controller_time_median * 1e6
        elif name == "cpu_p99_us":
            value = result.controller_time_p99 * 1e6
        elif name == "end_stop_events":
            value = len(result.events)
        elif name == "step_swing":
            value = _swing(result) if step is not None else None
        elif name in STEP:
            value = None if step is None else getattr(step, name)
        else:
            series = np.asarray(getattr(result, name[4:]), dtype=np.float64)
            value = float(np.nanmax(np.abs(series))) if series.size and not np.isnan(series).all() else None
        out[name] = math.nan if value is None else float(value)
    return out


def _swing(result: Result) -> float:
    from ..sensitivity import NANUA_TAIL

    dof = int(result.signal["params"]["dof"])
    tail = result.t >= result.t[-1] - NANUA_TAIL
    return float(np.ptp(result.pose[tail, dof]))
