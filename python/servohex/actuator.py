"""The single-actuator bench: one leg's actuator (pneumatic or hydraulic, whichever the
config has) moving a mass along its axis, driven by a valve command: a one-leg plant run
open-loop by the simulation loop of the Rust core (fixed-step RK4, one step per sample).

>>> import servohex as sx
>>> from servohex.actuator import actuator_bench, plot_actuator_bench
>>> result = actuator_bench(sx.load("hahn-map"), command=0.5, t_end=0.5)
>>> path = plot_actuator_bench(result, "bench.png")

The bench equation is m z'' = F_p - F_f(z') + F_stop(z, z') - m g sin(inclination), with the
moving mass m = load mass + the piston mass of the leg, the pressure force F_p, the friction
F_f (viscous plus smoothed Stribeck) and the end stops at z = 0 and z = stroke. z is the
piston position from the chamber-I stop; chamber I extends the actuator. SI units, absolute
pressures.

Commands are fractions of the full valve command: +1 is ``pneumatic.valve.command_max``
volts, the servovalve's rated current, or ``hydraulic.spool_max`` metres for the
proportional valve; the valve saturates values beyond +-1, as the hardware does.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core, files
from .config import Config, load

__all__ = ["ActuatorBenchResult", "ContactEvent", "actuator_bench", "plot_actuator_bench"]

Array = NDArray[np.float64]

_SERIES = ("t", "z", "zdot", "p_i", "p_ii", "temp_i", "temp_ii", "spool", "command", "force", "friction", "end_stop")


@dataclass(frozen=True)
class ContactEvent:
    """The piston entering or leaving an end stop."""

    t: float
    """Time of the first step end at which the piston is in the stop (entering) or out of it
    (leaving) (s); the crossing lies within the step ``dt`` before it."""
    stop: str
    """``"lower"`` (z = 0) or ``"upper"`` (z = stroke)."""
    entering: bool
    """True when the piston enters the stop, False when it leaves it."""


@dataclass(frozen=True)
class ActuatorBenchResult:
    """Time series of one bench run; every array has shape (N,), one entry per recorded step.

    A run that reached a non-physical state (``status == "failed"``) keeps the series up to
    the last good sample; ``message`` says what went wrong and ``failure_time`` when.
    """

    kind: str
    """``"pneumatic"`` or ``"hydraulic"``."""
    status: str
    """``"completed"`` or ``"failed"``."""
    message: str
    failure_time: float | None
    moving_mass: float
    """Load plus piston mass (kg)."""
    dt: float
    """RK4 step (s)."""
    command_unit: str
    """Unit of ``command``: ``"V"`` (pneumatic valve), ``"A"`` (servovalve) or ``"m"``
    (proportional valve)."""
    t: Array
    """Time (s)."""
    z: Array
    """Piston position (m)."""
    zdot: Array
    """Piston velocity (m/s)."""
    p_i: Array
    """Chamber-I pressure (Pa, absolute)."""
    p_ii: Array
    """Chamber-II pressure (Pa, absolute)."""
    temp_i: Array | None
    """Chamber-I temperature (K); None for a hydraulic actuator."""
    temp_ii: Array | None
    """Chamber-II temperature (K); None for a hydraulic actuator."""
    spool: Array
    """Spool position (m)."""
    command: Array
    """Valve command in valve units (V, A or m), before saturation."""
    force: Array
    """Pressure force along the actuator, positive extending (N)."""
    friction: Array
    """Friction force, opposing the velocity (N)."""
    end_stop: Array
    """End-stop force (N)."""
    events: list[ContactEvent] = field(default_factory=list)
    """Contacts with the end stops, in time order."""

    def to_dataframe(self) -> Any:
        """The series as a pandas DataFrame indexed by ``t`` (pandas must be installed)."""
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("ActuatorBenchResult.to_dataframe needs pandas: pip install pandas") from exc
        columns = {name: getattr(self, name) for name in _SERIES[1:] if getattr(self, name) is not None}
        return pd.DataFrame(columns, index=pd.Index(self.t, name="t"))

    def plot(self, path: str | os.PathLike[str]) -> Path:
        """Writes the figure of :func:`plot_actuator_bench` to ``path``."""
        return plot_actuator_bench(self, path)


def actuator_bench(
    config: Config | str | os.PathLike[str],
    leg: int = 0,
    command: float | ArrayLike = 0.5,
    t_end: float = 0.5,
    *,
    mass: float = 10.0,
    inclination: float = 0.0,
    t_step: float = 0.01,
    command_dt: float | None = None,
    dt: float | None = None,
    record_every: int = 1,
    z0: float | None = None,
    zdot0: float = 0.0,
    initial_pressures: tuple[float, float] | None = None,
    blocked: bool = False,
    valve: str = "LV",
    chambers: str = "thermal",
    hydraulic_valve: str = "servovalve",
) -> ActuatorBenchResult:
    """Runs one actuator of ``config`` on the bench.

    Args:
        config: a :class:`servohex.Config`, or a preset name or TOML path for
            :func:`servohex.load`.
        leg: leg whose piston mass is added to the load (0-based).
        command: a number: a step from 0 to this fraction of the full command at
            ``t_step``; or a 1-D array of fractions, one per ``command_dt`` seconds from
            t = 0 (zero-order hold, the last value held).
        t_end: end time (s); the run takes ceil(t_end/dt) steps, rounded up to a whole
            number of ``record_every``, so the last recorded time is >= t_end.
        mass: load mass (kg), >= 0.
        inclination: angle of the actuator axis above the horizontal (rad); pi/2 lifts the
            load against gravity.
        t_step: time of the step (s) when ``command`` is a number.
        command_dt: sample spacing (s) when ``command`` is an array.
        dt: RK4 step (s), 1e-6 <= dt <= min(t_end, 1); None takes the config's
            sample_time / max(substeps, 4), divided further where the fastest mode of the bench needs it.
            A step that grows the friction mode at the start, (dF_f/dzdot)/m, is an
            :class:`servohex.UnstableStepError` naming the longest that does not.
        record_every: keep every k-th step, 1 <= k <= ceil(t_end/dt).
        z0: initial piston position (m), default mid-stroke; zdot0: initial velocity (m/s).
        initial_pressures: (p_I, p_II) in Pa; None balances the gravity load with p_II at
            the mean of the line pressures.
        blocked: hold the piston at z0.
        valve: pneumatic valve model, ``"LV"`` (Hahn eq. 10b) or ``"TV"`` (Hahn eq. 10a).
        chambers: pneumatic chambers, ``"thermal"`` (mass and energy balanced, default) or
            ``"hahn"`` (Hahn eq. 11c, Hahn eq. 11d at constant temperature).
        hydraulic_valve: ``"servovalve"`` (command = current) or ``"proportional"``
            (command = spool position).

    The rod end sees ``pneumatic.ambient_pressure`` or ``hydraulic.ambient_pressure`` of the
    config; change it with ``config.replace(...)``.

    Raises:
        ArgumentError: an argument out of range (the message names it).
        ConfigError: the config cannot host the actuator model (e.g. zero dead volume).
    """
    if not isinstance(config, Config):
        config = load(config)
    if np.ndim(command) == 0:
        step_value = float(command)  # type: ignore[arg-type]
        samples = None
        samples_dt = 1.0
    else:
        if command_dt is None:
            raise _core.ArgumentError("command is an array: give command_dt, its sample spacing in seconds")
        samples = np.ascontiguousarray(command, dtype=np.float64)
        if samples.ndim != 1:
            raise _core.ArgumentError(f"command has shape {samples.shape}, expected a 1-D array of fractions")
        step_value = 0.0
        samples_dt = float(command_dt)
    raw = _core.actuator_bench(
        config._inner,
        leg=int(leg),
        mass=float(mass),
        inclination=float(inclination),
        step_time=float(t_step),
        step_value=step_value,
        samples=samples,
        samples_dt=samples_dt,
        t_end=float(t_end),
        dt=None if dt is None else float(dt),
        record_every=int(record_every),
        z0=None if z0 is None else float(z0),
        zdot0=float(zdot0),
        initial_pressures=None if initial_pressures is None else (float(initial_pressures[0]), float(initial_pressures[1])),
        blocked=bool(blocked),
        valve=valve,
        chambers=chambers,
        hydraulic_valve=hydraulic_valve,
    )
    pneumatic = raw["kind"] == "pneumatic"
    return ActuatorBenchResult(
        kind=raw["kind"],
        status=raw["status"],
        message=raw["message"],
        failure_time=raw["failure_time"],
        moving_mass=raw["moving_mass"],
        dt=raw["dt"],
        command_unit=raw["command_unit"],
        events=[ContactEvent(t, stop, entering) for (t, stop, entering) in raw["events"]],
        t=raw["t"],
        z=raw["z"],
        zdot=raw["zdot"],
        p_i=raw["p_i"],
        p_ii=raw["p_ii"],
        temp_i=raw["temp_i"] if pneumatic else None,
        temp_ii=raw["temp_ii"] if pneumatic else None,
        spool=raw["spool"],
        command=raw["command"],
        force=raw["force"],
        friction=raw["friction"],
        end_stop=raw["end_stop"],
    )


def plot_actuator_bench(result: ActuatorBenchResult, path: str | os.PathLike[str]) -> Path:
    """Writes a figure of a bench run: piston position and velocity, chamber pressures, and
    spool position with the command; end-stop contacts are marked. The format follows the
    suffix of ``path`` (png, pdf, svg). Returns the path.

    Needs matplotlib.
    """
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plot_actuator_bench needs matplotlib: pip install matplotlib") from exc
    path = Path(path)
    t = result.t
    fig = Figure(figsize=(8.0, 8.0), layout="constrained")
    ax_z, ax_p, ax_x = fig.subplots(3, 1, sharex=True)

    ax_z.plot(t, result.z * 1e3, color="C0", label="z")
    ax_z.set_ylabel("position z (mm)")
    ax_v = ax_z.twinx()
    ax_v.plot(t, result.zdot, color="C1", lw=0.8, label="velocity")
    ax_v.set_ylabel("velocity (m/s)", color="C1")
    ax_z.set_title(f"{result.kind} actuator bench, moving mass {result.moving_mass:.1f} kg")

    ax_p.plot(t, result.p_i * 1e-5, label="chamber I")
    ax_p.plot(t, result.p_ii * 1e-5, label="chamber II")
    ax_p.set_ylabel("pressure (bar abs.)")
    ax_p.legend(loc="best")

    ax_x.plot(t, result.spool * 1e3, color="C2", label="spool")
    ax_x.set_ylabel("spool x (mm)")
    ax_x.set_xlabel("time t (s)")
    ax_u = ax_x.twinx()
    ax_u.step(t, result.command, where="post", color="C3", lw=0.8, label="command")
    ax_u.set_ylabel(f"command ({result.command_unit})", color="C3")

    for event in result.events:
        style = "-" if event.entering else ":"
        for ax in (ax_z, ax_p, ax_x):
            ax.axvline(event.t, color="0.5", lw=0.6, ls=style)
    if result.status != "completed":
        ax_z.text(0.01, 0.02, f"failed at t = {result.failure_time:.4g} s: {result.message}", transform=ax_z.transAxes, color="red")
    for ax in (ax_z, ax_p, ax_x):
        ax.grid(True, lw=0.3)
    files.save_figure(fig, path)
    return path
