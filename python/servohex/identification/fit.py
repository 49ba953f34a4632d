"""Output-error least squares of config parameters against a measured record, with the
statistics of the estimate.

The model is simulated open loop from the measured commands (:mod:`.models`); the residual
of channel c (column j, sample k) is r = (y_sim - y_meas) / sigma_cj, with sigma_cj the noise
level of that column (estimated from the data unless given), stacked over all columns and
samples (m entries). SciPy's ``least_squares`` (trust-region reflective, bounded) minimises
|r|^2 over the scaled parameters theta (:mod:`.ranges`) within the core's validation ranges.

Sensitivities are finite differences of whole simulations: forward differences (step
``FORWARD_STEP`` in theta) in the iterations, central differences (step ``CENTRAL_STEP``)
for the Jacobian J at the optimum. Forward-mode AD through a simulation is not reachable from
Python.

Statistics at the optimum (Gauss-Newton; m > p required, else an ArgumentError): residual
variance s^2 = |r|^2 / (m - p), covariance of theta C = s^2 (J^T J)^-1, standard errors
sqrt(C_jj), correlations C_ij / sqrt(C_ii C_jj), two-sided intervals theta +- t_{m-p}(1 -
alpha/2) sqrt(C_jj) mapped back to values (and clipped to the range). The intervals are
linearised; each is checked by simulating its two ends (the other parameters moved along the
covariance): where the cost rises by other than about t^2 s^2 there
(:attr:`ParameterEstimate.linearity`), the model is nonlinear over the interval and the
report calls it approximate.

Identifiability: from the singular values s_k and right singular vectors v_k of J, a
direction is unresolved when s_k <= ``RANK_TOLERANCE`` s_1 (numerically rank deficient) or
when the data fix theta along it only to a standard deviation s / s_k > ``MAX_STD`` (badly
conditioned: the combination is unknown within a factor exp(MAX_STD) and more). Every
parameter with |v_kj| >= ``DIRECTION_SHARE`` in an unresolved direction is reported as not
identifiable, kept at its start value, and the others are fitted again, until every
direction is resolved.

A trial point of the optimiser whose simulation fails (a non-physical state at extreme trial
values) gets the large finite residual ``FAILED_RESIDUAL`` instead of ending the fit; such
trials are counted (:attr:`Identification.failed_trials`). A failure at the start values, or
at both sides of a finite difference, is an error.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _core
from ..config import Config, _float as _float_text, load
from ..result import DOF
from .models import BENCH, BenchModel, PlantModel, model_for
from .ranges import ParameterRange, fit_range, number_at
from .record import CHANNELS, MeasuredRecord, read_measured

__all__ = ["Channel", "Identification", "ParameterEstimate", "identify", "noise_level"]

Array = NDArray[np.float64]

FORWARD_STEP = 1e-6
"""Forward-difference step in the scaled parameters during the iterations."""
CENTRAL_STEP = 1e-4
"""Central-difference step in the scaled parameters for the Jacobian at the optimum."""
RANK_TOLERANCE = 1e-7
"""Singular values below this fraction of the largest count as zero."""
MAX_STD = 0.5
"""Largest standard deviation (scaled units: ln for positive parameters, 1 mm, 1 bar or
1 mrad for the start state) of a resolved direction."""
DIRECTION_SHARE = 0.3
"""Component of an unresolved direction above which a parameter takes part in it."""
LINEARITY_BAND = (0.5, 2.0)
"""Ratios of simulated to linearised cost increase at the interval ends within which the
interval counts as borne out."""
NOISE_FLOOR = 1e-9
"""Smallest noise level taken from the residuals, relative to the largest |value| of the
column."""
MAX_PARAMS = 20
"""Most parameters fitted at once."""
FAILED_RESIDUAL = 1e3
"""A trial point whose simulation fails gets every residual entry this many times the largest
RMS residual of the simulations that ran (at least 1): a cost far above that of the point the
optimiser comes from, so that it rejects the step and shortens the next one."""


@dataclass(frozen=True)
class ParameterEstimate:
    """One fitted parameter. ``value``, ``std`` and ``interval`` are None when it is not
    identifiable from the record."""

    key: str
    unit: str
    start: float
    value: float | None
    std: float | None
    """Standard error (parameter units), from the scaled one by the chain rule."""
    interval: tuple[float, float] | None
    """Confidence interval at ``Identification.confidence``."""
    identifiable: bool
    reason: str
    """Why it is not identifiable; empty when it is."""
    range: ParameterRange
    scale: str
    """``"ln"`` or ``"linear"`` (:mod:`servohex.identification.ranges`)."""
    linearity: tuple[float, float] | None = None
    """At the lower and the upper end of the interval (the others moved with it as the
    covariance says), the increase of |r|^2 simulated divided by the linearised one
    (t^2 s^2); 1 for a model linear in the parameters there. None for the start state and
    when not identifiable."""

    def covers(self, value: float) -> bool:
        """Whether the interval contains ``value`` (False when there is none)."""
        return self.interval is not None and self.interval[0] <= value <= self.interval[1]

    @property
    def linear(self) -> bool:
        """Whether the linearised interval is borne out by the simulations at its ends
        (:attr:`linearity` within ``LINEARITY_BAND``)."""
        lo, hi = LINEARITY_BAND
        return self.linearity is not None and all(lo <= x <= hi for x in self.linearity)


@dataclass(frozen=True)
class Channel:
    """One fitted column of the record."""

    name: str
    """``z_0`` ... (``{series}_{leg}``), or ``acceleration_x`` ..."""
    header: str
    """The column's name in the record as given, e.g. ``z [mm]``."""
    series: str
    """``z``, ``p_i``, ``p_ii`` or ``acceleration``."""
    unit: str
    noise: float
    """Noise level sigma used as its weight (unit of the column)."""
    noise_estimated: bool
    measured: Array
    start: Array
    """Simulated with the start values."""
    fitted: Array
    """Simulated with the identified values."""

    @property
    def rms_start(self) -> float:
        return float(np.sqrt(np.mean((self.start - self.measured) ** 2)))

    @property
    def rms_fitted(self) -> float:
        return float(np.sqrt(np.mean((self.fitted - self.measured) ** 2)))


@dataclass(frozen=True)
class Identification:
    """The outcome of :func:`servohex.identify`."""

    parameters: list[ParameterEstimate]
    """The requested config parameters, in the order asked for."""
    initial_state: list[ParameterEstimate]
    """The model's start state fitted with them (the bench: ``initial.z``, ``initial.p_i``,
    ``initial.p_ii``); empty for a full plant."""
    config: Config
    """The start config with the identified values set (the others at their start)."""
    model: str
    """What was simulated."""
    t: Array
    """Sample times (s), shape (N,)."""
    channels: list[Channel]
    confidence: float
    residual_variance: float
    """s^2 = |r|^2 / (m - p) of the weighted residuals (about 1 when the noise levels are
    right and the model fits)."""
    samples: int
    """m, the number of residual entries."""
    correlation: Array
    """Correlations of the identified parameters and start state, (q, q), in the order of
    ``identified``."""
    identified: list[str]
    singular_values: Array
    """Of the scaled Jacobian at the optimum with every requested parameter and the start
    state, (p,)."""
    singular_vectors: Array
    """Its right singular vectors as rows, (p, p), columns in the order of ``singular_keys``."""
    singular_keys: list[str]
    converged: bool
    message: str
    evaluations: int
    """Simulations run (residuals and finite differences)."""
    iterations: int
    """Jacobian evaluations of the iterations (one per iteration)."""
    wall_time: float
    simulation_time_median: float
    """Median wall time of one simulation (s)."""
    iteration_time_median: float
    """Median wall time of one iteration: a residual and its forward-difference Jacobian
    (p + 1 simulations) (s)."""
    sensitivities: str
    source: str
    failed_trials: int = 0
    """Trial points whose simulation failed and that got the residual ``FAILED_RESIDUAL``."""
    rounds: list[dict[str, Any]] = field(default_factory=list)
    """Per fit round: the parameters fitted and those found not identifiable."""

    def __getitem__(self, key: str) -> ParameterEstimate:
        for p in self.parameters + self.initial_state:
            if p.key == key:
                return p
        raise KeyError(key)

    @property
    def values(self) -> dict[str, float | None]:
        """Identified value per key, None where not identifiable."""
        return {p.key: p.value for p in self.parameters}

    @property
    def condition_number(self) -> float:
        """s_1 / s_p of the scaled Jacobian with every requested parameter (inf when rank
        deficient)."""
        s = self.singular_values
        return float(s[0] / s[-1]) if s.size and s[-1] > 0 else math.inf

    def to_dict(self) -> dict[str, Any]:
        """The fit report as JSON-ready data (what ``fit.json`` holds)."""
        from .report import report_dict

        return report_dict(self)

    def to_markdown(self) -> str:
        """The fit report as markdown (what ``fit.md`` holds)."""
        from .report import report_markdown

        return report_markdown(self)

    def save(self, out: str | os.PathLike[str]) -> list[Any]:
        """Writes ``fit.md``, ``fit.json``, ``fit.png`` (measured against simulated),
        ``residuals.png`` and ``identified.toml`` into directory ``out`` (created), each
        atomically; returns the paths."""
        from .report import write_all

        return write_all(self, out)

    def __repr__(self) -> str:
        parts = [f"{p.key} = {p.value:.4g}" if p.value is not None else f"{p.key}: not identifiable" for p in self.parameters]
        return f"<Identification {self.model.split(':')[0]}: {'; '.join(parts)}>"


def noise_level(y: Array) -> float:
    """Standard deviation of white noise on a smooth series, from its second differences:
    for white noise of sigma, Var(y[k+1] - 2 y[k] + y[k-1]) = 6 sigma^2. Robust (median of
    absolute deviations); the RMS where more than half the differences are zero (a
    quantised series at rest)."""
    d2 = np.diff(y, 2)
    mad = float(np.median(np.abs(d2 - np.median(d2)))) / 0.6744897501960817
    if mad == 0.0:
        mad = float(np.sqrt(np.mean(d2**2)))
    return mad / math.sqrt(6.0)


class _Problem:
    """The weighted residual as a function of the scaled parameters (config keys, then the
    model's start state), with the bookkeeping of simulations and their cost."""

    def __init__(
        self, base: Config, model: BenchModel | PlantModel, targets: list[_Target], ranges: list[ParameterRange], start: list[float], n_config: int
    ) -> None:
        self.base = base
        self.model = model
        self.targets = targets
        self.ranges = ranges
        self.start = start
        self.n_config = n_config
        self.sim_times: list[float] = []
        self.iteration_times: list[float] = []
        self.fixed: dict[int, float] = {}
        self.failures: list[str] = []
        """The messages of the failed trial simulations."""
        self._worst = 1.0  # largest RMS residual of a simulation that ran, at least 1
        self._last: tuple[Array, Array] | None = None
        self._last_start = 0.0

    def values(self, theta: Array, active: Sequence[int]) -> dict[str, float]:
        full = dict(self.fixed)
        for j, x in zip(active, theta, strict=True):
            full[j] = float(x)
        return {r.key: r.value(full.get(j, 0.0), self.start[j]) for j, r in enumerate(self.ranges)}

    def config(self, values: Mapping[str, float]) -> Config:
        keys = [r.key for r in self.ranges[: self.n_config]]
        try:
            # the core's replace with TOML number text: Config.replace would look up each
            # key's type in a fresh copy of the tree, which costs more than a bench run
            return Config(self.base._inner.replace([(k, _float_text(values[k])) for k in keys]))
        except _core.ConfigError as err:
            trial = ", ".join(f"{k} = {values[k]:.6g}" for k in keys)
            raise _core.ConfigError(
                f"{err} (at the fit's trial values {trial}: a rule between keys that the fitted ones cross; fit the other key too, or start nearer)"
            ) from err

    def simulate(self, values: Mapping[str, float]) -> dict[str, Array]:
        cfg = self.config(values)
        t0 = time.perf_counter()
        try:
            out = self.model.run(cfg, dict(values))
        except _core.SimulationError as err:
            trial = ", ".join(f"{k} = {v:.6g}" for k, v in values.items())
            raise _core.SimulationError(f"{err} (with {trial})") from err
        self.sim_times.append(time.perf_counter() - t0)
        return out

    def residual_of(self, out: Mapping[str, Array]) -> Array:
        r = np.concatenate([(out[t.series][:, t.column] - t.measured) / t.noise for t in self.targets])
        self._worst = max(self._worst, float(np.sqrt(np.mean(r**2))))
        return r

    @property
    def size(self) -> int:
        """m, the residual entries."""
        return sum(t.measured.size for t in self.targets)

    def trial(self, theta: Array, active: Sequence[int]) -> Array | None:
        """The residual at ``theta``; None (the failure recorded) where the simulation fails."""
        try:
            return self.residual_of(self.simulate(self.values(theta, active)))
        except _core.SimulationError as err:
            self.failures.append(str(err))
            return None

    def residual(self, theta: Array, active: Sequence[int]) -> Array:
        """The residual at an optimiser's trial point; ``FAILED_RESIDUAL`` where it fails."""
        self._last_start = time.perf_counter()
        r = self.trial(theta, active)
        if r is None:
            r = np.full(self.size, FAILED_RESIDUAL * self._worst)
        self._last = (np.array(theta), r)
        return r

    def jacobian(self, theta: Array, active: Sequence[int], lower: Array, upper: Array, *, central: bool) -> Array:
        """Finite differences of the residual in the active scaled parameters: forward (the
        iterations; the residual at ``theta`` reused) or central (at the optimum); one-sided
        inwards at a bound."""
        if self._last is None or not np.array_equal(self._last[0], theta):
            self.residual(theta, active)
        assert self._last is not None  # set by residual()
        r0 = self._last[1]
        t0 = self._last_start  # the iteration: the residual at theta and its differences
        cols = []
        for j in range(len(theta)):
            h = CENTRAL_STEP if central else FORWARD_STEP
            if central and theta[j] - h >= lower[j] and theta[j] + h <= upper[j]:
                up, down = self._shifted(theta, active, j, h), self._shifted(theta, active, j, -h)
                if up is not None and down is not None:
                    cols.append((up - down) / (2 * h))
                    continue
            sides = (-h, h) if theta[j] + h > upper[j] else (h, -h)  # inwards at a bound first
            for step in sides:
                if lower[j] <= theta[j] + step <= upper[j]:
                    shifted = self._shifted(theta, active, j, step)
                    if shifted is not None:
                        cols.append((shifted - r0) / step)
                        break
            else:
                values = ", ".join(f"{k} = {v:.6g}" for k, v in self.values(theta, active).items())
                why = self.failures[-1] if self.failures else f"the range is narrower than the step {h:g}"
                raise _core.SimulationError(f"simulation: the finite differences of {self.ranges[active[j]].key} failed on both sides of {values}: {why}")
        self._last = (np.array(theta), r0)
        if not central:
            self.iteration_times.append(time.perf_counter() - t0)
        return np.column_stack(cols)

    def _shifted(self, theta: Array, active: Sequence[int], j: int, step: float) -> Array | None:
        x = theta.copy()
        x[j] += step
        return self.trial(x, active)


@dataclass
class _Target:
    """One fitted column: where the model gives it, its measured values, its weight."""

    name: str
    header: str
    series: str
    column: int
    measured: Array
    noise: float
    estimated: bool


@dataclass
class _Round:
    """The outcome of one least-squares fit over the active parameters."""

    theta: Array
    residual: Array
    jacobian: Array
    variance: float
    dof: int
    singular_values: Array
    singular_vectors: Array
    converged: bool
    message: str
    iterations: int


def _fit(problem: _Problem, active: list[int], theta: Array, lower: Array, upper: Array, max_evaluations: int, progress: Callable[[], None] | None) -> _Round:
    from scipy.optimize import least_squares

    lo, hi = lower[active], upper[active]

    def fun(x: Array) -> Array:
        return problem.residual(x, active)

    def jac(x: Array) -> Array:
        J = problem.jacobian(x, active, lo, hi, central=False)
        if progress is not None:
            progress()
        return J

    x0 = np.clip(theta[active], lo, hi)
    sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", x_scale=1.0, max_nfev=max_evaluations, xtol=1e-10, ftol=1e-10, gtol=1e-10)
    r = problem.trial(sol.x, active)
    if r is None:  # the optimiser ends at a point it has simulated: only at the start can it fail
        raise _core.SimulationError(f"{problem.failures[-1]} (at the start of the fit)")
    J = problem.jacobian(sol.x, active, lo, hi, central=True)
    dof = r.size - len(active)  # > 0: identify() checks m > p
    _, sv, vt = np.linalg.svd(J, full_matrices=False)
    out = theta.copy()
    out[active] = sol.x
    return _Round(out, r, J, float(r @ r) / dof, dof, sv, vt, bool(sol.status > 0), str(sol.message), int(sol.njev or 0))


def _held(problem: _Problem, theta: Array) -> _Round:
    """The round of no fitted parameter: every one held at its start value, the residual
    simulated there (s^2 = |r|^2 / m)."""
    r = problem.residual_of(problem.simulate(problem.values(np.zeros(0), [])))
    message = "no parameter is identifiable: every one held at its start value, the residual variance taken there"
    empty = np.zeros(0)
    return _Round(np.zeros_like(theta), r, np.zeros((r.size, 0)), float(r @ r) / r.size, r.size, empty, np.zeros((0, 0)), True, message, 0)


def _unresolved(fit: _Round, ranges: list[ParameterRange], active: list[int]) -> dict[int, str]:
    """The active parameters in directions the data do not resolve, with the reason."""
    sv, vt, s = fit.singular_values, fit.singular_vectors, math.sqrt(fit.variance)
    flagged: dict[int, str] = {}
    for k in range(sv.size):
        deficient = sv[k] <= RANK_TOLERANCE * sv[0]
        if not deficient and s / sv[k] <= MAX_STD:
            continue
        share = np.abs(vt[k])
        members = [i for i in range(len(active)) if share[i] >= DIRECTION_SHARE] or [int(np.argmax(share))]
        direction = " ".join(f"{vt[k, i]:+.2f}·{ranges[active[i]].key}" for i in np.argsort(-share) if share[i] >= 0.05)
        if deficient:
            share_of = f"{sv[k] / sv[0]:.2g} of the largest" if sv[0] > 0.0 else "every one is 0: the record does not depend on it"
            why = f"rank deficient: singular value {sv[k]:.3g} = {share_of}, along {direction}"
        else:
            why = f"badly conditioned: the record fixes {direction} only to a standard deviation of {s / sv[k]:.3g} (scaled units; limit {MAX_STD})"
        for i in members:
            flagged.setdefault(active[i], why)
    return flagged


def _linearity(problem: _Problem, fit: _Round, active: list[int], i: int, step: Array, lower: Array, upper: Array) -> tuple[float, float]:
    """Simulated over linearised increase of |r|^2 at theta -+ ``step`` (the interval ends of
    parameter ``i`` with the others moved along the covariance), each end clipped to the
    bounds; NaN where the simulation fails there."""
    r0 = float(fit.residual @ fit.residual)
    out = []
    for sign in (-1.0, 1.0):
        x = np.clip(fit.theta[active] + sign * step, lower[active], upper[active])
        dx = x - fit.theta[active]
        predicted = float(np.sum((fit.jacobian @ dx) ** 2))
        try:
            r = problem.residual_of(problem.simulate(problem.values(x, active)))
        except _core.SimulationError:
            out.append(math.nan)
            continue
        out.append((float(r @ r) - r0) / predicted if predicted > 0.0 else math.nan)
    return out[0], out[1]


def identify(
    measured: str | os.PathLike[str] | MeasuredRecord | Mapping[str, Any] | Any,
    config: Config | str | os.PathLike[str],
    *,
    params: Sequence[str],
    plant: str = BENCH,
    start: Mapping[str, float] | None = None,
    outputs: Sequence[str] | None = None,
    noise: Mapping[str, float] | None = None,
    confidence: float = 0.95,
    max_evaluations: int = 200,
    leg: int | None = None,
    mass: float | None = None,
    inclination: float | None = None,
    valve: str | None = None,
    chambers: str | None = None,
    hydraulic_valve: str | None = None,
    friction: str | None = None,
    end_stops: bool | None = None,
    substeps: int | None = None,
    progress: Callable[[int, float], None] | None = None,
) -> Identification:
    """Fits the config parameters ``params`` to a measured record by output-error least
    squares (see the module documentation).

    Args:
        measured: a ``.csv`` or ``.parquet`` path, a :class:`servohex.Result`, a mapping of
            columns, or a :class:`MeasuredRecord` (:func:`read_measured`).
        config: the model's parameters (the start of the fit), a Config, preset name or path.
        params: dotted config keys to fit, e.g. ``["friction.coulomb",
            "pneumatic.valve.natural_frequency"]``.
        plant: ``"bench"`` (one actuator, :func:`servohex.actuator.actuator_bench`; options
            ``leg``, ``mass`` (kg), ``inclination`` (rad), ``valve``, ``chambers``,
            ``hydraulic_valve``) or a plant name of :func:`servohex.plants` (options
            ``hydraulic_valve``, ``chambers``, ``friction``, ``end_stops``, ``substeps``).
        start: start values of some of ``params`` instead of the config's.
        outputs: the measured series to fit (``z``, ``p_i``, ``p_ii``, ``acceleration``);
            default every one the record has and the model gives.
        noise: noise level sigma per series (its SI unit), the weight of its residuals;
            default estimated per column: from its second differences (:func:`noise_level`)
            for the first fit, then from its residual at that fit's optimum for the final one.
        confidence: level of the intervals, 0 < confidence < 1.
        max_evaluations: cap of residual evaluations per fit round (SciPy's ``max_nfev``);
            each iteration adds p finite-difference simulations (p the fitted parameters and
            start-state values).
        progress: called as ``progress(simulations, elapsed_s)`` after each iteration.

    Returns:
        An :class:`Identification`.

    Raises:
        ArgumentError: an unknown parameter (the message suggests keys), a parameter the core
            gives no range, a missing or badly named column, a unit of the wrong kind, a
            command unit the plant does not read, an option out of range, no more residuals
            than fitted values, a z lead-in outside [0, stroke].
        ConfigError: a start value out of its range (naming the key, the value and the range),
            or trial values that break a rule between keys.
        SimulationError: the simulation failed at the start values, or on both sides of a
            finite difference (with the trial values); a failed trial point of the optimiser
            is no error (:attr:`Identification.failed_trials`).
    """
    from scipy.special import stdtrit

    wall0 = time.perf_counter()
    base = config if isinstance(config, Config) else load(config)
    record = read_measured(measured)
    params = list(params)
    if not 1 <= len(params) <= MAX_PARAMS:
        raise _core.ArgumentError(f"argument: params: {len(params)} parameters; expected 1 to {MAX_PARAMS}")
    if len(set(params)) != len(params):
        raise _core.ArgumentError(f"argument: params: {min(p for p in params if params.count(p) > 1)!r} is given twice")
    if isinstance(confidence, bool) or not (isinstance(confidence, float | int) and 0.0 < float(confidence) < 1.0):
        raise _core.ArgumentError(f"argument: confidence = {confidence!r}: expected a number between 0 and 1")
    if isinstance(max_evaluations, bool) or not (isinstance(max_evaluations, int) and 1 <= max_evaluations <= 100_000):
        raise _core.ArgumentError(f"argument: max_evaluations = {max_evaluations!r}: expected an integer from 1 to 100000")
    for key in params:
        fit_range(base, key, params)  # an unknown key fails before the start values are set
    for key in start or {}:
        if key not in params:
            raise _core.ArgumentError(f"argument: start: {key!r} is not one of params {params}")
    if start:
        base = base.replace({k: float(v) for k, v in start.items()})
    options = {
        "leg": leg,
        "mass": mass,
        "inclination": inclination,
        "valve": valve,
        "chambers": chambers,
        "hydraulic_valve": hydraulic_valve,
        "friction": friction,
        "end_stops": end_stops,
        "substeps": substeps,
    }
    model = model_for(base, record, plant, options)
    available = [c for c in record.channels() if c in model.channels]
    chosen = available if outputs is None else list(outputs)
    for c in chosen:
        if c not in CHANNELS:
            raise _core.ArgumentError(f"argument: outputs: {c!r} is not a measured series; expected some of {list(CHANNELS)}")
        if c not in available:
            why = "the record has no such columns" if getattr(record, c) is None else f"the {plant} model does not give it"
            raise _core.ArgumentError(f"argument: outputs: {c!r}: {why}")
    if not chosen:
        raise _core.ArgumentError(f"argument: the record measures {record.channels()}, none of which the {plant} model gives ({list(model.channels)})")
    for key, value in (noise or {}).items():
        if key not in chosen:
            raise _core.ArgumentError(f"argument: noise: {key!r} is not one of the fitted outputs {chosen}")
        if isinstance(value, bool) or not (isinstance(value, float | int) and math.isfinite(value) and value > 0.0):
            raise _core.ArgumentError(f"argument: noise[{key!r}] = {value!r}: expected a finite value > 0 (the unit of the series)")
    targets: list[_Target] = []
    for series in chosen:
        data = getattr(record, series)
        canonical = [f"acceleration_{d}" for d in DOF] if series == "acceleration" else [f"{series}_{i}" for i in range(data.shape[1])]
        names = record.columns.get(series) or canonical
        for col in range(data.shape[1]):
            given = (noise or {}).get(series)
            sigma = float(given) if given is not None else noise_level(data[:, col])
            if not sigma > 0.0:
                raise _core.ArgumentError(f"argument: column {names[col]!r} is constant: no noise level can be estimated; give noise={{{series!r}: sigma}}")
            targets.append(_Target(canonical[col], names[col], series, col, data[:, col], sigma, given is None))

    initial = model.initial_state()
    ranges = [fit_range(base, key, params) for key in params] + [r for r, _ in initial]
    start_values = [float(number_at(base, key) or 0.0) for key in params] + [v for _, v in initial]  # real-valued: fit_range checked
    m = sum(t.measured.size for t in targets)
    if m <= len(ranges):
        raise _core.ArgumentError(
            f"argument: {m} residuals (samples x fitted columns) for {len(ranges)} fitted values ({len(params)} parameters and "
            f"{len(initial)} start-state values {[r.key for r, _ in initial]}): a fit needs more residuals than values; a longer record or fewer parameters"
        )
    problem = _Problem(base, model, targets, ranges, start_values, len(params))
    start_out = problem.simulate(problem.values(np.zeros(0), []))
    lower = np.array([r.theta_bounds(v)[0] for r, v in zip(ranges, start_values, strict=True)])
    upper = np.array([r.theta_bounds(v)[1] for r, v in zip(ranges, start_values, strict=True)])

    def tick() -> None:
        if progress is not None:
            progress(len(problem.sim_times), time.perf_counter() - wall0)

    active = list(range(len(ranges)))
    fit = _fit(problem, active, np.zeros(len(ranges)), lower, upper, max_evaluations, tick)
    converged, iterations = fit.converged, fit.iterations
    if any(t.estimated for t in targets):
        offset = 0
        for t in targets:
            n = t.measured.size
            if t.estimated:
                # floor: a relative 1e-9 of the signal, the resolution of any record (an exact fit to
                # noise-free data would otherwise weight its rounding errors without bound)
                floor = NOISE_FLOOR * max(float(np.max(np.abs(t.measured))), 1e-300)
                t.noise = max(float(np.sqrt(np.mean((fit.residual[offset : offset + n] * t.noise) ** 2))), floor)
            offset += n
        fit = _fit(problem, active, fit.theta, lower, upper, max_evaluations, tick)
        converged, iterations = converged and fit.converged, iterations + fit.iterations
    first = fit
    reasons: dict[int, str] = {}
    rounds: list[dict[str, Any]] = []
    while True:
        flagged = _unresolved(fit, ranges, active)
        rounds.append({"fitted": [ranges[j].key for j in active], "not_identifiable": [ranges[j].key for j in flagged], "residual_variance": fit.variance})
        if not flagged:
            break
        reasons.update(flagged)
        for j in flagged:
            problem.fixed[j] = 0.0
        theta = fit.theta.copy()
        theta[list(flagged)] = 0.0
        active = [j for j in active if j not in flagged]
        if not active:
            fit = _held(problem, theta)
            rounds.append({"fitted": [], "not_identifiable": [], "residual_variance": fit.variance})
            break
        fit = _fit(problem, active, theta, lower, upper, max_evaluations, tick)
        converged, iterations = converged and fit.converged, iterations + fit.iterations

    q_level = float(stdtrit(fit.dof, 0.5 + confidence / 2.0))
    if active:
        sv, vt = fit.singular_values, fit.singular_vectors
        cov = fit.variance * (vt.T @ np.diag(1.0 / sv**2) @ vt)
        std_theta = np.sqrt(np.diag(cov))
        corr = cov / np.outer(std_theta, std_theta)
    else:
        std_theta, corr = np.zeros(0), np.zeros((0, 0))
    theta = np.where(np.isin(np.arange(len(ranges)), active), fit.theta, 0.0)
    estimates = []
    for j, rng in enumerate(ranges):
        v0 = start_values[j]
        if j in active:
            i = active.index(j)
            value = rng.value(float(theta[j]), v0)
            slope = value if rng.scale_name(v0) == "ln" else rng.linear_scale(v0)
            ends = [min(max(rng.value(float(theta[j] + sign * q_level * std_theta[i]), v0), rng.lo), rng.hi) for sign in (-1.0, 1.0)]
            linearity = _linearity(problem, fit, active, i, q_level * cov[:, i] / std_theta[i], lower, upper) if j < len(params) else None
            estimate = ParameterEstimate(
                rng.key, rng.unit, v0, value, float(slope * std_theta[i]), (ends[0], ends[1]), True, "", rng, rng.scale_name(v0), linearity
            )
            estimates.append(estimate)
        else:
            estimates.append(ParameterEstimate(rng.key, rng.unit, v0, None, None, None, False, reasons.get(j, ""), rng, rng.scale_name(v0)))
    final_values = problem.values(theta, list(range(len(ranges))))
    fitted_cfg = problem.config(final_values)
    fitted_out = problem.simulate(final_values)
    units = {"z": "m", "p_i": "Pa", "p_ii": "Pa"}
    channels = [
        Channel(
            t.name,
            t.header,
            t.series,
            units.get(t.series, "m/s^2" if t.column < 3 else "rad/s^2"),
            t.noise,
            t.estimated,
            t.measured,
            start_out[t.series][:, t.column],
            fitted_out[t.series][:, t.column],
        )
        for t in targets
    ]
    its = problem.iteration_times
    return Identification(
        parameters=estimates[: len(params)],
        initial_state=estimates[len(params) :],
        config=fitted_cfg,
        model=f"{BENCH if plant.lower() == BENCH else plant}: {model.description}",
        t=record.t,
        channels=channels,
        confidence=float(confidence),
        residual_variance=fit.variance,
        samples=int(fit.residual.size),
        correlation=corr,
        identified=[ranges[j].key for j in active],
        singular_values=first.singular_values,
        singular_vectors=first.singular_vectors,
        singular_keys=[r.key for r in ranges],
        converged=converged,
        message=fit.message,
        evaluations=len(problem.sim_times),
        iterations=iterations,
        wall_time=time.perf_counter() - wall0,
        simulation_time_median=float(np.median(problem.sim_times)),
        iteration_time_median=float(np.median(its)) if its else math.nan,
        sensitivities=(
            f"finite differences of whole simulations: forward (step {FORWARD_STEP:g} in the scaled parameters) in the iterations, "
            f"central (step {CENTRAL_STEP:g}) for the Jacobian at the optimum; forward-mode AD through a simulation is not reachable from Python"
        ),
        source=record.source,
        failed_trials=len(problem.failures),
        rounds=rounds,
    )
