"""Simulation runs: a controller sampling a plant and following a command input.

>>> import servohex as sx
>>> cfg = sx.load("hahn-map")
>>> result = sx.simulate(cfg, plant="NMNPLV", controller="PD", signal=sx.signals.circle())
>>> float(abs(result.pose_error[:, :3]).max()) < 0.03
True

The loop (in the Rust core, without the GIL): at t_k = k ts the controller reads its sensors
and the reference and computes the valve commands u_k; the plant is integrated over
[t_k, t_k + ts] with u_k held (zero-order hold) by fixed-step RK4 with ``substeps`` steps or
by adaptive Dormand-Prince 5(4) (``integrator="dopri5"``, tolerances ``rtol``/``atol`` and
the step floor ``h_min``); every ``decimation``-th sample is recorded. An RK4 step that would
grow one of the plant's modes at the start (h = ts / substeps outside RK4's stability region for
an eigenvalue of the plant's Jacobian, e.g. the friction at rest of a pneumatic plant) is an
:class:`servohex.UnstableStepError` (an :class:`servohex.ArgumentError`) naming the mode and
the fewest substeps that keep it (its ``least``). The run starts at rest
at the plant's equilibrium in the reference's start pose (valves centred, chamber pressures
that hold the weight), or, with ``settle`` > 0, from where the closed loop comes to rest
when it holds that pose for ``settle`` seconds before t = 0 (a hydraulic plant with piston
leakage needs a standing valve opening, so its centred valves are no closed-loop rest).

Plants (mechanics x actuators, Hahn Table 1; :func:`plant_catalogue` says what each name
contains): ``NMNPLV`` (the simulation plant of Hahn, the default for a pneumatic config),
``NMNPTV``, ``RMNPLV``, ``RMNPTV``, ``RMNP`` (exactly Hahn's RMNP, Hahn eq. 18) and ``LMLP`` for
pneumatic configurations; ``NMHY`` (the default for a hydraulic config) and ``RMHY`` for
hydraulic ones (Nanua). The valve of a hydraulic plant follows the controller: RATE writes a
servovalve current (A), FORCE and FORCE-FF a proportional-valve spool position (m); a
``hydraulic_valve`` that reads another command than the controller writes is an error naming
both. Controllers: :func:`controllers`, :func:`controller_catalogue` (with the reason a config
cannot host one). Names are case-insensitive; unknown names are errors that list the known ones.

Interrupting: Ctrl-C during :func:`simulate` or :func:`simulate_many` stops the runs within a
few hundred samples and raises ``KeyboardInterrupt`` whose ``result`` (``results``) holds the
partial Result(s), with ``status == "interrupted"``.

Failure: when a run stops early (non-finite state, step-size underflow, a pressure outside
physical bounds, an inadmissible pose of the reference, ...) :func:`simulate` raises
:class:`servohex.SimulationError`, whose message names the time and the quantity and whose
``result`` attribute holds the partial :class:`Result`; with ``raise_on_error=False`` it
returns that Result instead, with ``status == "failed"`` and ``error`` set. Errors in the
arguments (unknown names, t_end <= 0, ...) always raise.
"""

from __future__ import annotations

import inspect
import json
import os
import platform as _python
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _core, redundancy as _redundancy, user_controller as _controller
from .config import Config, load
from .result import EndStopEvent, Result
from .signals import Signal

if TYPE_CHECKING:
    from ._core import _RunResult

__all__ = [
    "ControllerInfo",
    "PlantInfo",
    "controller_catalogue",
    "controller_name",
    "controllers",
    "load_plugin",
    "plant_catalogue",
    "plants",
    "simulate",
    "simulate_many",
]

_SENSOR_KEYS = ("noise", "quantum", "hold")


@dataclass(frozen=True)
class PlantInfo:
    """What a plant name means (from the core's registry)."""

    name: str
    description: str
    medium: str
    """``"pneumatic"`` or ``"hydraulic"``: the config section the plant needs."""
    chambers: str | None
    """Default chamber equations (``"thermal"`` or ``"hahn"``; None for hydraulic plants)."""
    friction: str
    """Default friction law: ``"stribeck"``, ``"viscous"`` or ``"off"``."""
    end_stops: bool
    """Whether the end stops act by default."""


@dataclass(frozen=True)
class ControllerInfo:
    """What a controller name means, and whether a config can host it."""

    name: str
    model: str
    """The model it is based on (Hahn Table 2) or its law."""
    sensors: tuple[str, ...]
    command: str
    """The valve command it writes, e.g. ``"voltage"``."""
    unit: str
    """Its unit: ``"V"``, ``"A"`` or ``"m"``."""
    medium: str
    """``"pneumatic"`` or ``"hydraulic"``: the valves its command drives."""
    reason: str | None = None
    """Why the config asked about cannot host it; None when it can (or none was asked about)."""


def plant_catalogue() -> list[PlantInfo]:
    """Every plant with what its name contains and its default options."""
    return [PlantInfo(*entry) for entry in _core.simulation_names()["plant_catalogue"]]


def plants(config: Config | str | os.PathLike[str] | None = None) -> list[str]:
    """Names of the plants :func:`simulate` runs; with a config, those it can host (of its
    actuator medium), the default first."""
    if config is None:
        return list(_core.simulation_names()["plants"])
    hosted = _core.hosted(_config(config)._inner)
    default = hosted["default_plant"]
    return [default] + [p for p in hosted["plants"] if p != default]


def controller_catalogue(config: Config | str | os.PathLike[str] | None = None) -> list[ControllerInfo]:
    """Every controller with its model, sensors and command; with a config, each one that
    config cannot host carries the reason in ``reason``."""
    reasons: dict[str, str | None] = {}
    if config is not None:
        reasons = dict(_core.hosted(_config(config)._inner)["controllers"])
    return [
        ControllerInfo(name, model, tuple(sensors), command, unit, medium, reasons.get(name))
        for name, model, sensors, command, unit, medium in _core.simulation_names()["controller_catalogue"]
    ]


def controllers(config: Config | str | os.PathLike[str] | None = None) -> list[str]:
    """Names of the controllers :func:`simulate` runs; with a config, those it can host, the
    default first (:func:`controller_catalogue` gives the reason for the others)."""
    names = [c.name for c in controller_catalogue(config) if c.reason is None]
    if config is None:
        return names
    default = _core.hosted(_config(config)._inner)["default_controller"]
    return [default] + [n for n in names if n != default]


def load_plugin(path: str | os.PathLike[str]) -> ControllerInfo:
    """Loads a controller plugin (a shared library exporting ``servohex_controller_plugin_v1``,
    written in C or in Rust: docs/c-api.md, docs/controllers.md) and registers its controller
    by name for this process: from then on :func:`simulate`, :func:`compare.compare` and the
    command line (``servohex --plugin PATH ...``) run it like a built-in one.

    Raises:
        FileError: the library cannot be opened, has no entry symbol, or another ABI version.
        ArgumentError: its controller's name is taken.
    """
    name, model, sensors, command, unit = _core.load_plugin(os.fspath(path))
    return ControllerInfo(name, model, tuple(sensors), command, unit, "pneumatic" if unit == "V" else "hydraulic")


def controller_name(name: str) -> str:
    """The registered name of controller ``name`` (case-insensitive: ``"fl-rmnp"`` ->
    ``"FL-RMNP"``); an unknown name raises :class:`servohex.ArgumentError` listing the known ones.
    """
    known = controllers()
    for k in known:
        if str(name).upper() == k.upper():
            return k
    raise _core.ArgumentError(f"argument: controller {name!r} is not registered; known controllers: {', '.join(known)}")


def _config(config: Config | str | os.PathLike[str]) -> Config:
    return config if isinstance(config, Config) else load(config)


def simulate(
    config: Config | str | os.PathLike[str],
    *,
    signal: Signal,
    plant: str | None = None,
    controller: str | Any | None = None,
    design: Config | str | os.PathLike[str] | None = None,
    t_end: float | None = None,
    ts: float | None = None,
    integrator: str = "rk4",
    substeps: int | None = None,
    inertia: str | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    h_min: float = 1e-9,
    decimation: int = 1,
    settle: float = 0.0,
    hydraulic_valve: str | None = None,
    chambers: str | None = None,
    friction: str | None = None,
    end_stops: bool | None = None,
    sensors: Mapping[str, Mapping[str, float]] | None = None,
    sensor_seed: int = 1,
    pose_from_fk: bool = False,
    prestress: float | Sequence[float] | Mapping[str, Any] | None = None,
    failure: Mapping[str, Any] | None = None,
    raise_on_error: bool = True,
) -> Result:
    """Runs ``controller`` on ``plant`` of ``config`` following ``signal``.

    Args:
        config: a :class:`servohex.Config`, or a preset name or TOML path for
            :func:`servohex.load`.
        signal: a command input from :mod:`servohex.signals`; one without a home pose is
            placed at the config's home pose.
        plant: plant name (see the module documentation and :func:`plant_catalogue`); default
            NMNPLV for a pneumatic config, NMHY for a hydraulic one.
        controller: controller name (see :func:`controllers`), case-insensitive; default PD
            for a pneumatic config, RATE (Nanua's PD on the limb lengths) for a hydraulic one.
            Or a controller of your own: an object with ``step(t, measurements, reference)``
            or a function of those arguments, with its ``sensors`` declared
            (:mod:`servohex.user_controller`); an exception it raises stops the run with
            SimulationError, the exception as ``__cause__``.
        design: a model error: the config (or preset name or TOML path) the named controller
            is designed on, while the plant is the machine of ``config`` (e.g. the nominal
            preset as the design, a heavier specimen as the machine). The same number of
            legs, actuator medium and sample time as ``config``; not for a controller object
            of your own. Recorded in the result as ``options["design_toml"]``.
        t_end: end time (s); default the signal's duration.
        ts: controller sample time (s); default ``simulation.sample_time`` of the config.
        integrator: ``"rk4"`` (fixed step) or ``"dopri5"`` (adaptive Dormand-Prince 5(4)).
        substeps: RK4 steps per sample; default ``simulation.substeps`` of the config. Too few
            for a mode of the plant at the start is an error naming the fewest that keep it;
            the config's own count is raised to those instead where its
            ``simulation.step_check`` is ``"raise"`` (the pneumatic presets). The count the run
            took is ``result.options["substeps"]``.
        inertia: how the mechanics' mass matrix M and its velocity-product and weight terms
            (Hahn eq. 1b) enter within a sample: ``"exact"`` (at every integrator stage) or
            ``"interpolated"`` (at the sample's start and its Euler-predicted end, linear in
            time between; the legs, actuators and friction stay exact; about 1e-8 m from
            ``"exact"`` on the presets' loops at a fraction of the cost); default
            ``simulation.inertia`` of the config.
        rtol, atol: tolerances of ``"dopri5"`` (atol in the units of each state entry).
        h_min: smallest step of ``"dopri5"`` (s); a smaller one is a step-size underflow.
        decimation: record every ``decimation``-th sample.
        settle: settle time (s, >= 0) run before t = 0: round(settle / ts) samples of the
            same loop with the reference held at rest at the signal's start pose, not
            recorded, so that the run starts from the closed loop's rest (controller state
            carried over) instead of the plant's equilibrium. End-stop events of the settle
            phase are reported with their negative times; a failure in it raises
            SimulationError at its negative time, the message saying it was settling.
        hydraulic_valve: ``"servovalve"`` (command: current, A) or ``"proportional"``
            (command: spool position, m), for the hydraulic plants; default: the valve that
            reads the controller's command.
        chambers: chamber equations of a pneumatic plant, ``"thermal"`` (pressure and
            temperature, mass and energy balanced) or ``"hahn"`` (Hahn eq. 11c, Hahn eq. 11d); default:
            the plant's (``"hahn"`` for RMNP, ``"thermal"`` otherwise).
        friction: ``"stribeck"`` (viscous plus Stribeck), ``"viscous"`` (d_k only) or
            ``"off"``; default: the plant's (``"viscous"`` for RMNP).
        end_stops: whether the end stops act; default: the plant's (off for RMNP).
        sensors: imperfect sensors, by name: ``"z"``, ``"z_dot"``, ``"z_ddot"``,
            ``"pressure"``, ``"spool"``, ``"pose"``, ``"velocity"``, ``"acceleration"``, each
            mapped to ``{"noise": sigma, "quantum": q, "hold": k}`` (white noise of standard
            deviation sigma, rounding to multiples of q, a new value every k samples; all
            optional, in the sensor's units). Sensors not named are ideal.
        sensor_seed: seed of the sensor noise.
        pose_from_fk: the controller reads the table pose and velocity from the forward
            kinematics of the measured leg displacements and velocities instead of a direct
            measurement; a failing forward kinematics stops the run with SimulationError.
        prestress: internal forces (N) for a redundant platform (7 or 8 legs) to hold, one
            per internal-force mode (n - 6 of them, :mod:`servohex.redundancy`): a number or a
            list for a constant prestress, or ``{"t": [...], "values": [[...], ...]}`` for a
            history, piecewise linear through the samples and held outside them. Recorded
            as ``options["prestress"]``; :func:`servohex.redundancy.prestress_error` is its
            tracking error.
        failure: a failed leg, ``{"leg": i, "time": t, "mode": m, "told": b}``: leg i
            (0-based) fails at t (s) in mode ``"stuck"`` (valve held at its last command),
            ``"closed"`` (valve centred, chambers sealed) or ``"vented"`` (both chambers dumped
            to the exhaust); ``told`` (default False): the controller reconfigures to the
            remaining legs (7 or 8 legs only). Recorded as ``options["failure"]``.
        raise_on_error: raise :class:`servohex.SimulationError` when the run stops early
            (default), or return the partial result with ``status == "failed"``.

    Returns:
        A :class:`servohex.Result`.

    Raises:
        SimulationError: the run stopped early (``err.result`` is the partial result).
        KeyboardInterrupt: Ctrl-C stopped the run (``err.result`` is the partial result,
            ``status == "interrupted"``).
        ArgumentError: an unknown plant, controller, integrator, valve or sensor name (the
            message lists the supported ones), a controller whose command the plant does not
            read, or an option out of range.
        ConfigError: the config cannot host the plant or the controller.
    """
    spec, context = _describe(
        config,
        signal=signal,
        plant=plant,
        controller=controller,
        design=design,
        t_end=t_end,
        ts=ts,
        integrator=integrator,
        substeps=substeps,
        inertia=inertia,
        rtol=rtol,
        atol=atol,
        h_min=h_min,
        decimation=decimation,
        settle=settle,
        hydraulic_valve=hydraulic_valve,
        chambers=chambers,
        friction=friction,
        end_stops=end_stops,
        sensors=sensors,
        sensor_seed=sensor_seed,
        pose_from_fk=pose_from_fk,
        prestress=prestress,
        failure=failure,
    )
    result, error = _result(_core.simulate(spec), context)
    if error is not None and (raise_on_error or not isinstance(error, _core.SimulationError)):
        raise error
    return result


# the options of one run and their defaults, as simulate() declares them
_PARAMETERS = inspect.signature(simulate).parameters
_OPTIONS = frozenset(_PARAMETERS) - {"config", "raise_on_error"}
_DEFAULTS = {name: _PARAMETERS[name].default for name in _OPTIONS if _PARAMETERS[name].default is not inspect.Parameter.empty}


def simulate_many(
    runs: Iterable[Mapping[str, Any]],
    /,
    *,
    raise_on_error: bool = True,
    **common: Any,
) -> list[Result]:
    """Many runs in parallel on all cores; the results in the order of ``runs``.

    Each entry of ``runs`` holds the arguments of :func:`simulate` for one run (``config``
    and ``signal`` included); ``common`` gives arguments shared by all runs, which an entry
    may override::

        sx.simulate_many([{"config": c} for c in configs], signal=sx.signals.circle(), t_end=3.0)

    Every run is described (and its names checked) before any of them starts. The runs
    share nothing and their results equal those of :func:`simulate` one by one.

    Raises:
        SimulationError: with ``raise_on_error`` (default), for the first run that stopped
            early; ``err.result`` is its partial result and ``err.results`` all results.
            Otherwise failed runs come back with ``status == "failed"``.
        KeyboardInterrupt: Ctrl-C stopped the runs; ``err.results`` holds every result
            (finished ones complete, the others with ``status == "interrupted"``).
        ArgumentError, ConfigError: a bad argument of a run (a note names the run).
    """
    if isinstance(runs, (Mapping, str, bytes)):
        raise _core.ArgumentError("argument: runs must be a sequence of dicts of simulate() arguments")
    specs, contexts = [], []
    owners: dict[int, int] = {}
    for k, run in enumerate(list(runs)):
        kwargs = {**common, **dict(run)}
        try:
            own = kwargs.get("controller")
            # a function holds no state of its own (a closure's is the caller's business)
            if own is not None and not isinstance(own, str) and not inspect.isfunction(own):
                if id(own) in owners:
                    raise _core.ArgumentError(
                        f"argument: runs {owners[id(own)]} and {k} share the controller object {own!r}; the runs are parallel: give each its own instance"
                    )
                owners[id(own)] = k
            unknown = sorted(set(kwargs) - _OPTIONS - {"config"})
            if unknown:
                raise _core.ArgumentError(f"argument: unknown simulate() arguments {unknown}")
            if "config" not in kwargs or "signal" not in kwargs:
                raise _core.ArgumentError("argument: each run needs a config and a signal")
            spec, context = _describe(kwargs.pop("config"), **{**_DEFAULTS, **kwargs})
        except _core.ServohexError as exc:
            exc.add_note(f"in run {k} of simulate_many")
            raise
        specs.append(spec)
        contexts.append(context)
    pairs = [_result(raw, ctx) for raw, ctx in zip(_core.simulate_many(specs), contexts, strict=True)]
    results = [r for r, _ in pairs]
    interrupted = next((e for _, e in pairs if isinstance(e, KeyboardInterrupt)), None)
    if interrupted is not None:
        _attach(interrupted, "results", results)
        raise interrupted
    for k, (_, error) in enumerate(pairs):
        if error is not None and (raise_on_error or not isinstance(error, _core.SimulationError)):
            _attach(error, "results", results)
            error.add_note(f"in run {k} of simulate_many")
            raise error
    return results


def _describe(
    config: Config | str | os.PathLike[str],
    *,
    signal: Signal,
    plant: str | None,
    controller: str | Any | None,
    design: Config | str | os.PathLike[str] | None,
    t_end: float | None,
    ts: float | None,
    integrator: str,
    substeps: int | None,
    inertia: str | None,
    rtol: float,
    atol: float,
    h_min: float,
    decimation: int,
    settle: float,
    hydraulic_valve: str | None,
    chambers: str | None,
    friction: str | None,
    end_stops: bool | None,
    sensors: Mapping[str, Mapping[str, float]] | None,
    sensor_seed: int,
    pose_from_fk: bool,
    prestress: float | Sequence[float] | Mapping[str, Any] | None = None,
    failure: Mapping[str, Any] | None = None,
) -> tuple[_core.RunSpec, dict[str, Any]]:
    """Arguments of :func:`simulate` -> the core's run spec and what the Result records (the
    options as the core resolved them: plant, valve, command unit, sample time, ...)."""
    config = _config(config)
    if not isinstance(signal, Signal):
        raise _core.ArgumentError(f"argument: signal must be a servohex.signals.Signal, got {type(signal).__name__}")
    if signal.home is None:
        signal = signal.at_home(config)
    own = None if controller is None or isinstance(controller, str) else _controller.adapter(controller, config.n_legs)
    options: dict[str, Any] = {
        "t_end": None if t_end is None else _number(t_end, "t_end"),
        "ts": None if ts is None else _number(ts, "ts"),
        "integrator": str(integrator),
        "substeps": None if substeps is None else _count(substeps, "substeps"),
        "inertia": None if inertia is None else str(inertia),
        "rtol": _number(rtol, "rtol"),
        "atol": _number(atol, "atol"),
        "h_min": _number(h_min, "h_min"),
        "decimation": _count(decimation, "decimation"),
        "settle": _number(settle, "settle"),
        "sensors": _sensors(sensors),
        "sensor_seed": _count(sensor_seed, "sensor_seed", low=0),
        "pose_from_fk": bool(pose_from_fk),
        "prestress": _redundancy.prestress_option(prestress),
        "failure": _redundancy.failure_option(failure),
    }
    design_config = None if design is None else _config(design)
    spec, resolved = _core.run_spec(
        config._inner,
        signal._inner,
        design=None if design_config is None else design_config._inner,
        plant=None if plant is None else str(plant),
        controller=None if controller is None or own is not None else str(controller),
        controller_object=own,
        t_end=options["t_end"],
        sample_time=options["ts"],
        integrator=options["integrator"],
        substeps=options["substeps"],
        inertia=options["inertia"],
        rtol=options["rtol"],
        atol=options["atol"],
        h_min=options["h_min"],
        decimation=options["decimation"],
        settle=options["settle"],
        hydraulic_valve=None if hydraulic_valve is None else str(hydraulic_valve),
        chambers=None if chambers is None else str(chambers),
        friction=None if friction is None else str(friction),
        end_stops=None if end_stops is None else bool(end_stops),
        sensors=[(name, s["noise"], s["quantum"], s["hold"]) for name, s in options["sensors"].items()],
        sensor_seed=options["sensor_seed"],
        pose_from_fk=options["pose_from_fk"],
        prestress=None if options["prestress"] is None else (options["prestress"]["t"], options["prestress"]["values"]),
        failure=None if options["failure"] is None else tuple(options["failure"][k] for k in ("leg", "time", "mode", "told")),
    )
    options.update(
        t_end=resolved["t_end"],
        ts=resolved["ts"],
        substeps=resolved.get("substeps", options["substeps"]),
        inertia=resolved["inertia"],
        plant=resolved["plant"],
        controller=resolved["controller"],
        hydraulic_valve=resolved["hydraulic_valve"],
        chambers=resolved["chambers"],
        friction=resolved["friction"],
        end_stops=resolved["end_stops"],
        command=resolved["command_quantity"],
        design_toml=None if design_config is None else design_config.to_toml(),
    )
    context = {
        "config_toml": config.to_toml(),
        "signal": _plain({"kind": signal.kind, "duration": signal.duration, "home": signal.home, "params": signal.params}),
        "options": options,
    }
    return spec, context


def _result(raw: _RunResult, context: dict[str, Any]) -> tuple[Result, BaseException | None]:
    """The core's result dict -> Result, and the exception to raise if the run failed (with
    the Result attached as ``.result``)."""
    error = raw["error"]
    result = Result(
        plant=raw["plant"],
        controller=raw["controller"],
        n_legs=int(raw["n_legs"]),
        t=raw["t"],
        pose=raw["pose"],
        pose_ref=raw["pose_ref"],
        velocity=raw["velocity"],
        velocity_ref=raw["velocity_ref"],
        acceleration=raw["acceleration"],
        acceleration_ref=raw["acceleration_ref"],
        jerk_ref=raw["jerk_ref"],
        u=raw["u"],
        z=raw["z"],
        p_i=raw["p_i"],
        p_ii=raw["p_ii"],
        spool=raw["spool"],
        force=raw["force"],
        supply_flow=raw["supply_flow"],
        events=[EndStopEvent(float(t), int(leg), int(c)) for t, leg, c in raw["events"]],
        command_unit=raw["command_unit"],
        supply_unit=raw["supply_unit"],
        controller_time_median=float(raw["controller_time_median"]),
        controller_time_p99=float(raw["controller_time_p99"]),
        wall_time=float(raw["wall_time"]),
        real_time_factor=float(raw["real_time_factor"]),
        t_reached=float(raw["t_reached"]),
        status="completed" if error is None else "interrupted" if isinstance(error, KeyboardInterrupt) else "failed",
        error=None if error is None else str(error),
        error_time=None if error is None else _time_of(error),
        config_toml=context["config_toml"],
        signal=context["signal"],
        # the RK4 substeps the run took: the config's simulation.step_check may raise them
        options=context["options"] if raw["substeps"] is None else {**context["options"], "substeps": int(raw["substeps"])},
        integrator_stats={
            "evaluations": int(raw["evaluations"]),
            "accepted_steps": int(raw["accepted_steps"]),
            "rejected_steps": int(raw["rejected_steps"]),
        },
        versions=_versions(),
    )
    if error is not None:
        _attach(error, "result", result)
    return result, error


def _attach(error: BaseException, name: str, value: Result | list[Result]) -> None:
    """Attaches the partial ``result`` (or all ``results``) to the exception a run raises."""
    setattr(error, name, value)


def _time_of(error: BaseException) -> float:
    # a SimulationError carries the time; an argument error stops the run before it starts
    return float(getattr(error, "time", 0.0))


_COUNT_MAX = 2**63 - 1


def _count(x: Any, what: str, *, low: int = 1) -> int:
    try:
        ok = not isinstance(x, bool) and float(x).is_integer() and low <= int(x) <= _COUNT_MAX
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise _core.ArgumentError(f"argument: {what} = {x!r}: expected an integer in {low}..={_COUNT_MAX}")
    return int(x)


def _number(x: Any, what: str) -> float:
    try:
        if isinstance(x, bool):
            raise TypeError
        return float(x)
    except (TypeError, ValueError, OverflowError):
        raise _core.ArgumentError(f"argument: {what} = {x!r}: expected a number") from None


def _sensors(sensors: Mapping[str, Mapping[str, float]] | None) -> dict[str, dict[str, float]]:
    if sensors is None:
        return {}
    if not isinstance(sensors, Mapping):
        raise _core.ArgumentError(f"argument: sensors is a {type(sensors).__name__}; expected a dict of sensor name -> dict")
    out = {}
    for name, spec in sensors.items():
        if not isinstance(spec, Mapping):
            raise _core.ArgumentError(f"argument: sensors[{name!r}] is a {type(spec).__name__}; expected a dict with {_SENSOR_KEYS}")
        unknown = sorted(set(spec) - set(_SENSOR_KEYS))
        if unknown:
            raise _core.ArgumentError(f"argument: sensors[{name!r}] has unknown keys {unknown}; expected some of {list(_SENSOR_KEYS)}")
        out[str(name)] = {
            "noise": _number(spec.get("noise", 0.0), f"sensors[{name!r}].noise"),
            "quantum": _number(spec.get("quantum", 0.0), f"sensors[{name!r}].quantum"),
            "hold": _count(spec.get("hold", 1), f"sensors[{name!r}].hold"),
        }
    return out


def _plain(x: Any) -> Any:
    """x as JSON types (lists, dicts, floats, ...), so that a saved and loaded Result equals
    the one in memory."""

    def default(o: Any) -> Any:
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, np.generic):
            return o.item()
        if isinstance(o, (set, frozenset)):
            return sorted(o)
        return str(o)

    return json.loads(json.dumps(x, default=default))


def _versions() -> dict[str, str]:
    # pyarrow is not imported for its version (a first import costs 20-50 ms, serial after the
    # parallel runs of simulate_many): a saved file adds the version of the pyarrow that wrote it
    return {"servohex": _core.__version__, "numpy": np.__version__, "python": _python.python_version()}
