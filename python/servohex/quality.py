"""Quality of one run: Hahn's quality indices, per-DOF errors, decoupling, controller cost
and what the actuators drew from their supply.

>>> import servohex as sx
>>> cfg = sx.load("hahn-map")
>>> result = sx.simulate(cfg, controller="PD", signal=sx.signals.circle(), t_end=2.0)
>>> q = sx.quality(result)
>>> q.q_x > 0 and q.q_xdd > 0
True
>>> row = q.to_dict()
>>> sx.quality.quality(result) == q  # the module is callable as its function quality
True

Hahn eq. 25a and Hahn eq. 25b judge a run by the inverse mean integral absolute error of the six pose
coordinates x = (x, y, z, phi, theta, psi) (Hahn eq. 25c) and of their second time derivatives
(x_ddot, ..., psi_ddot) — the pose-coordinate accelerations that :class:`servohex.Result`
records as ``acceleration`` and ``acceleration_ref`` (p0_ddot, not the angular
acceleration omega_dot):

    q_x   = 6 / sum_i int_{t_start}^{t_end} |x_d,i - x_i| dt
    q_xdd = 6 / sum_i int_{t_start}^{t_end} |x_ddot_d,i - x_ddot_i| dt

As in the paper, metres and radians (and m/s² and rad/s²) are summed as plain numbers. The
integrals use the trapezoidal rule on the recorded samples inside the window; a larger index
is better, and a run without error gives ``inf``.

Every number here is computed once, by the core (``servohex::metrics``); its sums are
pairwise with numpy's blocking, so they equal the numpy formulas written above bit for bit.
Step responses are characterised as python-control's ``step_info`` does (:func:`step_info`).
"""

from __future__ import annotations

import dataclasses
import sys
import types
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from .result import DOF, Result

if TYPE_CHECKING:
    from ._core import _Decoupling, _DofErrors

__all__ = ["Decoupling", "DofErrors", "Quality", "StepInfo", "StepMetrics", "quality", "step_info", "step_metrics"]

Array = NDArray[np.float64]

UNCOMMANDED_TOLERANCE: float = _core.UNCOMMANDED_TOLERANCE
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
    commanded DOFs); pose and acceleration separately. As in Hahn eq. 25a, m and rad are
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
    """Hahn eq. 25a: 6 / sum_i int |x_d,i - x_i| dt, in 1/(m s) with rad counted as m."""
    q_xdd: float
    """Hahn eq. 25b: 6 / sum_i int |x_ddot_d,i - x_ddot_i| dt, in 1/(m/s) with rad counted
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
    prestress_error: float | None = None
    """Root mean square of |lam - lam_d| (N) over the window, the internal forces of a
    redundant platform against the commanded prestress
    (:func:`servohex.redundancy.prestress_error`); None for a run without a prestress."""
    prestress_error_max: float | None = None
    """Largest |lam - lam_d| (N) over the window; None without a prestress."""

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
            "prestress_error": self.prestress_error,
            "prestress_error_max": self.prestress_error_max,
        }


def quality(result: Result, *, t_start: float | None = None, t_end: float | None = None) -> Quality:
    """Hahn's quality indices (Hahn eq. 25a, Hahn eq. 25b) and the other measures of :class:`Quality` for
    ``result`` over the recorded samples with t_start <= t <= t_end (s; default the whole
    recording).

    Raises:
        ArgumentError: a window that holds fewer than two recorded samples, naming the
            window and the recorded span; recorded series that are not finite, of unequal
            length or with sample times that do not increase.
    """
    q = _core.quality(
        result.t,
        result.pose,
        result.pose_ref,
        result.acceleration,
        result.acceleration_ref,
        result.supply_flow,
        t_start=None if t_start is None else float(t_start),
        t_end=None if t_end is None else float(t_end),
    )
    return Quality(
        plant=result.plant,
        controller=result.controller,
        signal=str(result.signal.get("kind")),
        status=result.status,
        t_start=q["t_start"],
        t_end=q["t_end"],
        q_x=q["q_x"],
        q_xdd=q["q_xdd"],
        pose=_errors(q["pose"]),
        acceleration=_errors(q["acceleration"]),
        decoupling=None if q["decoupling"] is None else _decoupling(q["decoupling"]),
        controller_time_median=result.controller_time_median,
        controller_time_p99=result.controller_time_p99,
        consumption=q["consumption"],
        consumption_unit="kg" if result.supply_unit == "kg/s" else "m^3",
        **_prestress(result, q["t_start"], q["t_end"]),
    )


def _prestress(result: Result, t_start: float, t_end: float) -> dict[str, float | None]:
    if result.options.get("prestress") is None:
        return {"prestress_error": None, "prestress_error_max": None}
    from .redundancy import prestress_error

    rms, largest = prestress_error(result, t_start, t_end)
    return {"prestress_error": rms, "prestress_error_max": largest}


def _errors(e: _DofErrors) -> DofErrors:
    return DofErrors(
        integral=dict(zip(DOF, e["integral"], strict=True)),
        rms=dict(zip(DOF, e["rms"], strict=True)),
        max=dict(zip(DOF, e["max"], strict=True)),
    )


def _decoupling(d: _Decoupling) -> Decoupling:
    names = tuple(DOF[k] for k in d["dofs"])
    return Decoupling(
        dofs=names,
        pose_amplitude=d["pose_amplitude"],
        acceleration_amplitude=d["acceleration_amplitude"],
        pose_rms=dict(zip(names, d["pose_rms"], strict=True)),
        pose_max=dict(zip(names, d["pose_max"], strict=True)),
        acceleration_rms=dict(zip(names, d["acceleration_rms"], strict=True)),
        acceleration_max=dict(zip(names, d["acceleration_max"], strict=True)),
    )


@dataclasses.dataclass(frozen=True)
class StepInfo:
    """Characteristics of a sampled step response y(t), named and defined as python-control's
    ``step_info`` (``RiseTime`` -> ``rise_time`` ...) for time-series data, with y_inf the
    steady-state value and s = sign(y_inf). Where ``step_info`` reports NaN or fails (a
    given ``final_value`` never reached, a last sample outside the settling band) the
    value here is None."""

    rise_time: float | None
    """Time from the first sample with s (y - r_lo y_inf) >= 0 to the first with
    s (y - r_hi y_inf) >= 0 (s); (r_lo, r_hi) = ``rise_limits``."""
    settling_time: float | None
    """Time of the sample after the last one with |y / y_inf - 1| >= ``settling_threshold``
    (a band relative to y_inf), the first sample's time if none is outside (s)."""
    settling_min: float | None
    """min of y from the upper rise sample on, y_inf included."""
    settling_max: float | None
    """max of y from the upper rise sample on, y_inf included."""
    overshoot: float
    """100 (max(s y) - |y_inf|) / |y_inf| when positive, else 0 (%)."""
    undershoot: float
    """-100 y_u / y_inf with y_u the sample of least s y, when s y_u < 0, else 0 (%)."""
    peak: float
    """max |y|."""
    peak_time: float
    """Time of the first sample with |y| = ``peak`` (s)."""
    steady_state_value: float
    """y_inf: ``final_value``, or the last sample."""

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def step_info(
    t: Any,
    y: Any,
    *,
    settling_threshold: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
    final_value: float | None = None,
) -> StepInfo:
    """:class:`StepInfo` of the samples (t, y) (1-D, equal length, t strictly increasing),
    as ``control.step_info(y, t, SettlingTimeThreshold=settling_threshold,
    RiseTimeLimits=rise_limits, final_output=final_value)``; times are the given ones (pass
    t - t_step to measure from a step).

    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 1001)
    >>> s = step_info(t, 1.0 - np.exp(-t / 0.1), final_value=1.0)
    >>> round(s.rise_time, 3), round(s.settling_time, 3), s.overshoot  # 0.1 ln 9 = 0.2197, 0.1 ln 50 = 0.3912
    (0.22, 0.392, 0.0)

    Raises:
        ArgumentError: no samples, unequal lengths, non-finite values, times that do not
            increase, thresholds outside their ranges, a zero steady-state value.
    """
    info = _core.step_info(
        _samples(t, "t"),
        _samples(y, "y"),
        settling_threshold=float(settling_threshold),
        rise_limits=(float(rise_limits[0]), float(rise_limits[1])),
        final_value=None if final_value is None else float(final_value),
    )
    return StepInfo(**info)


def _samples(x: Any, what: str) -> Array:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1:
        raise _core.ArgumentError(f"argument: {what} has shape {a.shape}: expected one value per sample (1-D)")
    return a


@dataclasses.dataclass(frozen=True)
class StepMetrics:
    """The response of one DOF q to a step command of height h at t_s (Nanua's experiment),
    with the cross-coupling into x and y. Times are measured from t_s; the response is
    Δq(t) = q(t) − q(t_s) on the samples with t >= t_s, the motion from where the table was
    when the step was commanded (with a settled start, the closed loop's rest, standing
    error included).

    ``rise_time`` ... ``steady_state_value`` are python-control's ``step_info`` of
    (t − t_s, Δq) with ``SettlingTimeThreshold = band`` and, as ``step_info`` takes for time
    series, the last sample Δq(end) as the steady-state value (:func:`step_info`). The
    commanded end value is known as well: ``reach_command_time`` and
    ``steady_state_error`` measure the response against it."""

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
    rise_time: float | None
    """``step_info``: from 10 % to 90 % of ``final_change`` (s)."""
    settling_time: float | None
    """``step_info``: from t_s until Δq stays within ``band`` · |final_change| of
    ``final_change`` (s; a band relative to the final change, where ``reach_final_time``
    takes one relative to the step and the first entry)."""
    settling_min: float | None
    """``step_info``: min of Δq after the 90 % rise, ``final_change`` included (m or rad)."""
    settling_max: float | None
    """``step_info``: max of Δq after the 90 % rise, ``final_change`` included (m or rad)."""
    overshoot: float
    """``step_info``: peak of Δq beyond the final change, relative to it (%); 0 without
    overshoot."""
    undershoot: float
    """``step_info``: the largest excursion of Δq against the direction of the final
    change, relative to it (%); 0 without."""
    peak: float
    """``step_info``: max |Δq| (m or rad)."""
    peak_time: float
    """``step_info``: first time of ``peak`` after t_s (s)."""
    steady_state_value: float
    """``step_info``: the steady-state value, here ``final_change`` (m or rad)."""
    steady_state_error: float
    """q_ref(end) − q(end), the commanded end value minus the final value (m or rad);
    positive: short of the command (a sag under the weight). Absolute, so it includes
    ``pre_step_offset``'s standing error: h − final_change is the part the step adds."""
    coupling_x: float
    """max |x - x(0)| over the run (m)."""
    coupling_y: float
    """max |y - y(0)| over the run (m)."""
    band: float
    """Tolerance of the reach times, as a fraction of |step| (0.02: 2 %), and the settling
    threshold, as a fraction of the final change."""

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def step_metrics(result: Result, *, band: float = 0.02) -> StepMetrics:
    """Reach times, ``step_info`` characteristics, steady-state error and cross-coupling of
    a run that followed :func:`servohex.signals.step` (its ``height``, ``dof`` and ``time``
    are read from ``result.signal``).

    Raises:
        ArgumentError: the run did not follow a step signal, ``band`` is not in (0, 1), the
            run ends before the step, or the stepped coordinate ends where it was at the
            step (no final change to measure against).
    """
    if result.signal.get("kind") != "step":
        raise _core.ArgumentError(f"argument: result follows a {result.signal.get('kind')!r} signal; step_metrics needs a 'step' signal")
    params = result.signal["params"]
    m = _core.step_metrics(
        result.t,
        result.pose,
        result.pose_ref,
        dof=params["dof"],
        height=float(params["height"]),
        time=float(params["time"]),
        band=float(band),
    )
    return StepMetrics(dof=DOF[int(params["dof"])], step=float(params["height"]), band=float(band), **m)


class _Module(types.ModuleType):
    """This module, callable as :func:`quality`: ``sx.quality(result)`` rates a run and
    ``sx.quality.step_metrics``, ``sx.quality.Quality`` ... are the module's names."""

    def __call__(self, result: Result, *, t_start: float | None = None, t_end: float | None = None) -> Quality:
        return quality(result, t_start=t_start, t_end=t_end)


sys.modules[__name__].__class__ = _Module
