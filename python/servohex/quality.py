"""Quality of one run: Hahn's quality indices, per-DOF errors, decoupling, controller cost
and what the actuators drew from their supply.

>>> import servohex as sx
>>> cfg = sx.load("hahn-map")
>>> result = sx.simulate(cfg, controller="PD", signal=sx.signals.circle(), t_end=2.0)
>>> q = sx.quality(result)
>>> q.q_x > 0 and q.q_xdd > 0
True
>>> row = q.to_dict()

Hahn (25a, 25b) judge a run by the inverse mean integral absolute error of the six pose
coordinates x = (x, y, z, phi, theta, psi) (25c) and of their second time derivatives
(x_ddot, ..., psi_ddot) — the pose-coordinate accelerations that :class:`servohex.Result`
records as ``acceleration`` and ``acceleration_ref`` (p0_ddot, not the angular
acceleration omega_dot):

    q_x   = 6 / sum_i int_{t_start}^{t_end} |x_d,i - x_i| dt
    q_xdd = 6 / sum_i int_{t_start}^{t_end} |x_ddot_d,i - x_ddot_i| dt

As in the paper, metres and radians (and m/s² and rad/s²) are summed as plain numbers. The
integrals use the trapezoidal rule on the recorded samples inside the window; a larger index
is better, and a run without error gives ``inf``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from .result import DOF, Result

__all__ = ["Decoupling", "DofErrors", "Quality", "StepMetrics", "quality", "step_metrics"]

Array = NDArray[np.float64]

UNCOMMANDED_TOLERANCE = 1e-12
"""A reference coordinate that never leaves its initial value by more than this (m, rad,
relative to max(1, |initial value|)) counts as not commanded."""


@dataclasses.dataclass(frozen=True)
class DofErrors:
    """Errors of one series per DOF, keyed by the names x, y, z, phi, theta, psi.

    For the pose: ``integral`` in m s and rad s, ``rms`` and ``max`` in m and rad. For the
    accelerations: ``integral`` in m/s and rad/s, ``rms`` and ``max`` in m/s² and rad/s².
    """

    integral: dict[str, float]
    """int |desired - actual| dt over the window, trapezoidal rule."""
    rms: dict[str, float]
    """Root mean square of desired - actual over the samples of the window."""
    max: dict[str, float]
    """max |desired - actual| over the samples of the window."""

    def to_dict(self) -> dict[str, dict[str, float]]:
        return {"integral": dict(self.integral), "rms": dict(self.rms), "max": dict(self.max)}


@dataclasses.dataclass(frozen=True)
class Decoupling:
    """How much the DOFs that the reference leaves at rest move anyway.

    Each uncommanded DOF's response (its deviation from its initial reference value) is
    divided by the largest commanded amplitude (max |x_d,i - x_d,i(t_start)| over the
    commanded DOFs); pose and acceleration separately. As in Hahn (25a), m and rad are
    compared as plain numbers, so the ratios are dimensionless in that convention.
    """

    dofs: tuple[str, ...]
    """Names of the uncommanded DOFs."""
    pose_amplitude: float
    """Largest commanded pose amplitude (m or rad)."""
    acceleration_amplitude: float
    """Largest commanded acceleration amplitude (m/s² or rad/s²)."""
    pose_rms: dict[str, float]
    """RMS pose response of each uncommanded DOF / ``pose_amplitude``."""
    pose_max: dict[str, float]
    """Max abs pose response of each uncommanded DOF / ``pose_amplitude``."""
    acceleration_rms: dict[str, float]
    """RMS acceleration of each uncommanded DOF / ``acceleration_amplitude``."""
    acceleration_max: dict[str, float]
    """Max abs acceleration of each uncommanded DOF / ``acceleration_amplitude``."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "dofs": list(self.dofs),
            "pose_amplitude": self.pose_amplitude,
            "acceleration_amplitude": self.acceleration_amplitude,
            "pose_rms": dict(self.pose_rms),
            "pose_max": dict(self.pose_max),
            "acceleration_rms": dict(self.acceleration_rms),
            "acceleration_max": dict(self.acceleration_max),
        }


@dataclasses.dataclass(frozen=True)
class Quality:
    """The quality of one run over a time window (see :func:`quality`)."""

    plant: str
    controller: str
    signal: str
    """Kind of the command input."""
    status: str
    """Status of the run: ``"completed"``, or ``"failed"`` (then the window ends where the
    run stopped)."""
    t_start: float
    """Start of the window (s)."""
    t_end: float
    """End of the window: the last recorded sample inside it (s)."""
    q_x: float
    """Hahn (25a): 6 / sum_i int |x_d,i - x_i| dt, in 1/(m s) with rad counted as m."""
    q_xdd: float
    """Hahn (25b): 6 / sum_i int |x_ddot_d,i - x_ddot_i| dt, in 1/(m/s) with rad counted
    as m."""
    pose: DofErrors
    """Pose errors x_d - x per DOF."""
    acceleration: DofErrors
    """Errors of the pose accelerations x_ddot_d - x_ddot per DOF."""
    decoupling: Decoupling | None
    """Response of the DOFs the reference did not command; None when it commands all six."""
    controller_time_median: float
    """Median CPU time of one controller step over the whole run (s)."""
    controller_time_p99: float
    """99th percentile of the CPU time of one controller step over the whole run (s)."""
    consumption: float | None
    """What all legs drew from the supply over the window: air mass (kg) on a pneumatic
    plant, oil volume (m³) on a hydraulic one; None where the plant has no supply model."""
    consumption_unit: str
    """``"kg"`` (air) or ``"m^3"`` (oil)."""

    def to_dict(self) -> dict[str, Any]:
        """Plain numbers and strings (JSON-ready apart from ``inf``/``nan``)."""
        return {
            "plant": self.plant,
            "controller": self.controller,
            "signal": self.signal,
            "status": self.status,
            "t_start": self.t_start,
            "t_end": self.t_end,
            "q_x": self.q_x,
            "q_xdd": self.q_xdd,
            "pose": self.pose.to_dict(),
            "acceleration": self.acceleration.to_dict(),
            "decoupling": None if self.decoupling is None else self.decoupling.to_dict(),
            "controller_time_median": self.controller_time_median,
            "controller_time_p99": self.controller_time_p99,
            "consumption": self.consumption,
            "consumption_unit": self.consumption_unit,
        }


def quality(result: Result, *, t_start: float | None = None, t_end: float | None = None) -> Quality:
    """Hahn's quality indices (25a, 25b) and the other measures of :class:`Quality` for
    ``result`` over the recorded samples with t_start <= t <= t_end (s; default the whole
    recording).

    Raises:
        ArgumentError: a window that holds fewer than two recorded samples, naming the
            window and the recorded span.
    """
    t = result.t
    lo = -math.inf if t_start is None else float(t_start)
    hi = math.inf if t_end is None else float(t_end)
    inside = (t >= lo) & (t <= hi)
    if np.count_nonzero(inside) < 2:
        span = f"{t[0]:g} .. {t[-1]:g} s" if len(t) else "nothing"
        raise _core.ArgumentError(
            f"argument: window t_start = {t_start}, t_end = {t_end} s holds {np.count_nonzero(inside)} recorded samples; "
            f"expected at least 2 (recorded: {span})"
        )
    tw = t[inside]
    pose_err = result.pose_ref[inside] - result.pose[inside]
    acc_err = result.acceleration_ref[inside] - result.acceleration[inside]
    pose = _errors(tw, pose_err)
    acceleration = _errors(tw, acc_err)
    flow = result.supply_flow[inside].sum(axis=1)
    consumption = _trapezoid(flow, tw) if np.all(np.isfinite(flow)) else None
    return Quality(
        plant=result.plant,
        controller=result.controller,
        signal=str(result.signal.get("kind")),
        status=result.status,
        t_start=float(tw[0]),
        t_end=float(tw[-1]),
        q_x=_index(pose),
        q_xdd=_index(acceleration),
        pose=pose,
        acceleration=acceleration,
        decoupling=_decoupling(result.pose_ref[inside], result.pose[inside], result.acceleration[inside], result.acceleration_ref[inside]),
        controller_time_median=result.controller_time_median,
        controller_time_p99=result.controller_time_p99,
        consumption=consumption,
        consumption_unit="kg" if result.supply_unit == "kg/s" else "m^3",
    )


def _errors(t: Array, err: Array) -> DofErrors:
    absolute = np.abs(err)
    return DofErrors(
        integral={d: _trapezoid(absolute[:, k], t) for k, d in enumerate(DOF)},
        rms={d: float(np.sqrt(np.mean(err[:, k] ** 2))) for k, d in enumerate(DOF)},
        max={d: float(absolute[:, k].max()) for k, d in enumerate(DOF)},
    )


def _trapezoid(y: Array, t: Array) -> float:
    # the trapezoidal rule on the samples (numpy >= 1.26 has no np.trapezoid yet)
    return float(0.5 * np.sum((y[1:] + y[:-1]) * np.diff(t)))


def _index(errors: DofErrors) -> float:
    # Hahn (25a, 25b): six over the summed integral absolute errors
    total = sum(errors.integral.values())
    return math.inf if total == 0.0 else 6.0 / total


def _decoupling(pose_ref: Array, pose: Array, acc: Array, acc_ref: Array) -> Decoupling | None:
    start = pose_ref[0]
    excursion = np.abs(pose_ref - start).max(axis=0)
    still = excursion <= UNCOMMANDED_TOLERANCE * np.maximum(1.0, np.abs(start))
    if not still.any() or still.all():
        return None
    pose_amp = float(excursion[~still].max())
    acc_amp = float(np.abs(acc_ref[:, ~still] - acc_ref[0, ~still]).max())
    names = tuple(d for d, s in zip(DOF, still) if s)
    idx = [k for k, s in enumerate(still) if s]
    response = pose[:, idx] - start[idx]
    acc_response = acc[:, idx]

    def ratio(x: float, amp: float) -> float:
        return x / amp if amp > 0 else math.inf if x > 0 else 0.0

    return Decoupling(
        dofs=names,
        pose_amplitude=pose_amp,
        acceleration_amplitude=acc_amp,
        pose_rms={d: ratio(float(np.sqrt(np.mean(response[:, j] ** 2))), pose_amp) for j, d in enumerate(names)},
        pose_max={d: ratio(float(np.abs(response[:, j]).max()), pose_amp) for j, d in enumerate(names)},
        acceleration_rms={d: ratio(float(np.sqrt(np.mean(acc_response[:, j] ** 2))), acc_amp) for j, d in enumerate(names)},
        acceleration_max={d: ratio(float(np.abs(acc_response[:, j]).max()), acc_amp) for j, d in enumerate(names)},
    )


@dataclasses.dataclass(frozen=True)
class StepMetrics:
    """The response of one DOF q to a step command of height h at t_s (Nanua's experiment),
    with the cross-coupling into x and y. Times are measured from t_s; the response is
    Δq(t) = q(t) − q(t_s), the motion from where the table was when the step was commanded
    (with a settled start, the closed loop's rest, standing error included)."""

    dof: str
    """Name of the stepped DOF."""
    step: float
    """Commanded step height h (m or rad)."""
    pre_step_offset: float
    """q(t_s) − q_ref(t_s): the standing error when the step is commanded (m or rad), e.g.
    a sag under the weight, or an offset that holds a valve open against leakage."""
    final_change: float
    """Δq at the last sample: q(end) − q(t_s) (m or rad)."""
    reach_final_time: float | None
    """First time after t_s with |Δq − final_change| <= ``band`` · |h| (s); None if never."""
    reach_command_time: float | None
    """First time after t_s with |Δq − h| <= ``band`` · |h| (s); None if never (a final
    change off by more than the band)."""
    overshoot: float
    """Peak of Δq after t_s beyond the final change, relative to it (%), as
    python-control's ``step_info``; 0 without overshoot."""
    steady_state_error: float
    """q_ref(end) − q(end), the commanded end value minus the final value (m or rad);
    positive: short of the command (a sag under the weight). Absolute, so it includes
    ``pre_step_offset``'s standing error: h − final_change is the part the step adds."""
    coupling_x: float
    """max |x - x(0)| over the run (m)."""
    coupling_y: float
    """max |y - y(0)| over the run (m)."""
    band: float
    """Tolerance of the reach times, as a fraction of |step| (0.02: 2 %)."""

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def step_metrics(result: Result, *, band: float = 0.02) -> StepMetrics:
    """Reach times, overshoot, steady-state error and cross-coupling of a run that followed
    :func:`servohex.signals.step` (its ``height``, ``dof`` and ``time`` are read from
    ``result.signal``).

    Raises:
        ArgumentError: the run did not follow a step signal, or ``band`` is not in (0, 1).
    """
    if result.signal.get("kind") != "step":
        raise _core.ArgumentError(f"argument: result follows a {result.signal.get('kind')!r} signal; step_metrics needs a 'step' signal")
    if not 0.0 < band < 1.0:
        raise _core.ArgumentError(f"argument: band = {band}: expected a fraction in (0, 1), e.g. 0.02 for 2 %")
    params = result.signal["params"]
    k, height, t_step = int(params["dof"]), float(params["height"]), float(params["time"])
    after = result.t >= t_step
    if not after.any():
        raise _core.ArgumentError(f"argument: result ends at t = {result.t_reached:g} s, before the step at t = {t_step:g} s")
    k_step = int(np.argmax(after))
    start = result.pose_ref[0]
    y = result.pose[:, k] - result.pose[k_step, k]
    final = float(y[-1])
    tol = band * abs(height)

    def first_within(target: float) -> float | None:
        hits = np.flatnonzero(after & (np.abs(y - target) <= tol))
        return None if hits.size == 0 else float(result.t[hits[0]] - t_step)

    peak = float(y[after].max() if final >= 0 else -y[after].min())
    overshoot = 100.0 * max(0.0, peak - abs(final)) / abs(final) if final != 0 else 0.0
    return StepMetrics(
        dof=DOF[k],
        step=height,
        pre_step_offset=float(result.pose[k_step, k] - result.pose_ref[k_step, k]),
        final_change=final,
        reach_final_time=first_within(final),
        reach_command_time=first_within(height),
        overshoot=overshoot,
        steady_state_error=float(result.pose_ref[-1, k] - result.pose[-1, k]),
        coupling_x=float(np.abs(result.pose[:, 0] - start[0]).max()),
        coupling_y=float(np.abs(result.pose[:, 1] - start[1]).max()),
        band=band,
    )
