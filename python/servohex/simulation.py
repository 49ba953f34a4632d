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
the step floor ``h_min``); every ``decimation``-th sample is recorded. The run starts at rest
at the plant's equilibrium in the reference's start pose (valves centred, chamber pressures
that hold the weight), or, with ``settle`` > 0, from where the closed loop comes to rest
when it holds that pose for ``settle`` seconds before t = 0 (a hydraulic plant with piston
leakage needs a standing valve opening, so its centred valves are no closed-loop rest).

Plants (mechanics x actuators, Hahn Table 1): ``NMNPLV`` (the simulation plant of Hahn),
``NMNPTV``, ``RMNPLV``, ``RMNP`` for pneumatic configurations; ``NMHY``, ``RMHY`` for hydraulic
ones (Nanua; ``hydraulic_valve`` chooses the servovalve or the proportional valve).
Controllers: ``PD`` on the actuator displacements behind the kinematic prefilter (gains
``control.pd`` of the config). Unknown names are errors that list the supported ones.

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
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from . import _core
from .config import Config, load
from .result import EndStopEvent, Result
from .signals import Signal

__all__ = ["controllers", "plants", "simulate", "simulate_many"]

_SENSOR_KEYS = ("noise", "quantum", "hold")


def plants() -> list[str]:
    """Names of the plants :func:`simulate` runs."""
    return list(_core.simulation_names()["plants"])


def controllers() -> list[str]:
    """Names of the controllers :func:`simulate` runs."""
    return list(_core.simulation_names()["controllers"])


def simulate(
    config: Config | str | os.PathLike[str],
    *,
    signal: Signal,
    plant: str = "NMNPLV",
    controller: str = "PD",
    t_end: float | None = None,
    ts: float | None = None,
    integrator: str = "rk4",
    substeps: int | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    h_min: float = 1e-9,
    decimation: int = 1,
    settle: float = 0.0,
    hydraulic_valve: str = "servovalve",
    sensors: Mapping[str, Mapping[str, float]] | None = None,
    sensor_seed: int = 1,
    pose_from_fk: bool = False,
    raise_on_error: bool = True,
) -> Result:
    """Runs ``controller`` on ``plant`` of ``config`` following ``signal``.

    Args:
        config: a :class:`servohex.Config`, or a preset name or TOML path for
            :func:`servohex.load`.
        signal: a command input from :mod:`servohex.signals`; one without a home pose is
            placed at the config's home pose.
        plant: plant name (see the module documentation and :func:`plants`).
        controller: controller name (see :func:`controllers`).
        t_end: end time (s); default the signal's duration.
        ts: controller sample time (s); default ``simulation.sample_time`` of the config.
        integrator: ``"rk4"`` (fixed step) or ``"dopri5"`` (adaptive Dormand-Prince 5(4)).
        substeps: RK4 steps per sample; default ``simulation.substeps`` of the config.
        rtol, atol: tolerances of ``"dopri5"`` (atol in the units of each state entry).
        h_min: smallest step of ``"dopri5"`` (s); a smaller one is a step-size underflow.
        decimation: record every ``decimation``-th sample.
        settle: settle time (s, >= 0) run before t = 0: round(settle / ts) samples of the
            same loop with the reference held at rest at the signal's start pose, not
            recorded, so that the run starts from the closed loop's rest (controller state
            carried over) instead of the plant's equilibrium. End-stop events of the settle
            phase are reported with their negative times; a failure in it raises
            SimulationError at its negative time, the message saying it was settling.
        hydraulic_valve: ``"servovalve"`` (command: current) or ``"proportional"``
            (command: spool position), for the hydraulic plants.
        sensors: imperfect sensors, by name: ``"z"``, ``"z_dot"``, ``"z_ddot"``,
            ``"pressure"``, ``"spool"``, ``"pose"``, ``"velocity"``, ``"acceleration"``, each
            mapped to ``{"noise": sigma, "quantum": q, "hold": k}`` (white noise of standard
            deviation sigma, rounding to multiples of q, a new value every k samples; all
            optional, in the sensor's units). Sensors not named are ideal.
        sensor_seed: seed of the sensor noise.
        pose_from_fk: the controller reads the table pose and velocity from the forward
            kinematics of the measured leg displacements and velocities instead of a direct
            measurement; a failing forward kinematics stops the run with SimulationError.
        raise_on_error: raise :class:`servohex.SimulationError` when the run stops early
            (default), or return the partial result with ``status == "failed"``.

    Returns:
        A :class:`servohex.Result`.

    Raises:
        SimulationError: the run stopped early (``err.result`` is the partial result).
        ArgumentError: an unknown plant, controller, integrator, valve or sensor name (the
            message lists the supported ones), or an option out of range.
        ConfigError: the config cannot host the plant or the controller.
    """
    spec, context = _describe(config, signal=signal, plant=plant, controller=controller, t_end=t_end, ts=ts,
                              integrator=integrator, substeps=substeps, rtol=rtol, atol=atol, h_min=h_min,
                              decimation=decimation, settle=settle, hydraulic_valve=hydraulic_valve, sensors=sensors,
                              sensor_seed=sensor_seed, pose_from_fk=pose_from_fk)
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
        ArgumentError, ConfigError: a bad argument of a run (a note names the run).
    """
    if isinstance(runs, (Mapping, str, bytes)):
        raise _core.ArgumentError("argument: runs must be a sequence of dicts of simulate() arguments")
    specs, contexts = [], []
    for k, run in enumerate(list(runs)):
        kwargs = {**common, **dict(run)}
        try:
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
    pairs = [_result(raw, ctx) for raw, ctx in zip(_core.simulate_many(specs), contexts)]
    results = [r for r, _ in pairs]
    for k, (_, error) in enumerate(pairs):
        if error is not None and (raise_on_error or not isinstance(error, _core.SimulationError)):
            error.results = results
            error.add_note(f"in run {k} of simulate_many")
            raise error
    return results


def _describe(
    config: Config | str | os.PathLike[str],
    *,
    signal: Signal,
    plant: str,
    controller: str,
    t_end: float | None,
    ts: float | None,
    integrator: str,
    substeps: int | None,
    rtol: float,
    atol: float,
    h_min: float,
    decimation: int,
    settle: float,
    hydraulic_valve: str,
    sensors: Mapping[str, Mapping[str, float]] | None,
    sensor_seed: int,
    pose_from_fk: bool,
) -> tuple[_core.RunSpec, dict[str, Any]]:
    """Arguments of :func:`simulate` -> the core's run spec and what the Result records."""
    if not isinstance(config, Config):
        config = load(config)
    if not isinstance(signal, Signal):
        raise TypeError(f"signal must be a servohex.signals.Signal, got {type(signal).__name__}")
    if signal.home is None:
        signal = signal.at_home(config)
    defaults = config.to_dict()["simulation"]
    options = {
        "t_end": float(signal.duration if t_end is None else t_end),
        "ts": float(defaults["sample_time"] if ts is None else ts),
        "integrator": str(integrator),
        "substeps": _count(defaults["substeps"] if substeps is None else substeps, "substeps"),
        "rtol": float(rtol),
        "atol": float(atol),
        "h_min": float(h_min),
        "decimation": _count(decimation, "decimation"),
        "settle": float(settle),
        "hydraulic_valve": str(hydraulic_valve),
        "sensors": _sensors(sensors),
        "sensor_seed": int(sensor_seed),
        "pose_from_fk": bool(pose_from_fk),
    }
    spec = _core.run_spec(
        config._inner,
        signal._inner,
        plant=str(plant),
        controller=str(controller),
        t_end=options["t_end"],
        sample_time=options["ts"],
        integrator=options["integrator"],
        substeps=options["substeps"],
        rtol=options["rtol"],
        atol=options["atol"],
        h_min=options["h_min"],
        decimation=options["decimation"],
        settle=options["settle"],
        hydraulic_valve=options["hydraulic_valve"],
        sensors=[(name, s["noise"], s["quantum"], s["hold"]) for name, s in options["sensors"].items()],
        sensor_seed=options["sensor_seed"],
        pose_from_fk=options["pose_from_fk"],
    )
    if config.actuator == "pneumatic":
        command_unit = "V"
    else:
        command_unit = "A" if hydraulic_valve == "servovalve" else "m"
    context = {
        "config_toml": config.to_toml(),
        "signal": _plain({"kind": signal.kind, "duration": signal.duration, "home": signal.home, "params": signal.params}),
        "options": options,
        "command_unit": command_unit,
    }
    return spec, context


def _result(raw: dict[str, Any], context: dict[str, Any]) -> tuple[Result, BaseException | None]:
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
        command_unit=context["command_unit"],
        controller_time_median=float(raw["controller_time_median"]),
        controller_time_p99=float(raw["controller_time_p99"]),
        wall_time=float(raw["wall_time"]),
        real_time_factor=float(raw["real_time_factor"]),
        t_reached=float(raw["t_reached"]),
        status="completed" if error is None else "failed",
        error=None if error is None else str(error),
        error_time=None if error is None else _time_of(error),
        config_toml=context["config_toml"],
        signal=context["signal"],
        options=context["options"],
        integrator_stats={
            "evaluations": int(raw["evaluations"]),
            "accepted_steps": int(raw["accepted_steps"]),
            "rejected_steps": int(raw["rejected_steps"]),
        },
        versions=_versions(),
    )
    if error is not None:
        error.result = result
    return result, error


def _time_of(error: BaseException) -> float:
    # a SimulationError carries the time; an argument error stops the run before it starts
    return float(getattr(error, "time", 0.0))


def _count(x: Any, what: str) -> int:
    try:
        ok = not isinstance(x, bool) and float(x).is_integer() and int(x) >= 1
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise _core.ArgumentError(f"argument: {what} = {x!r}: expected an integer >= 1")
    return int(x)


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
            "noise": float(spec.get("noise", 0.0)),
            "quantum": float(spec.get("quantum", 0.0)),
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
    try:
        import pyarrow

        arrow = pyarrow.__version__
    except ImportError:  # pragma: no cover - pyarrow is a dependency
        arrow = "not installed"
    return {"servohex": _core.__version__, "numpy": np.__version__, "pyarrow": arrow, "python": _python.python_version()}
