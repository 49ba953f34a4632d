"""The models an identification simulates: open loop, from the measured commands held over
each sample (zero-order hold, as the sampled-data loop applies them), starting at rest where
the record starts.

- :class:`BenchModel`: one actuator on the bench (:func:`servohex.actuator.actuator_bench`),
  the rig engineer's setup for friction and valve parameters; a one-leg record. Its start
  state (piston position, chamber pressures; at rest) is fitted with the parameters, starting
  from the mean of the record's lead-in (the samples before the command first changes):
  taken from noisy samples as fixed, it would bias estimates that the record determines
  more closely than that.
- :class:`PlantModel`: a full plant (NMNPLV, RMNP, NMHY, ...) run by
  :meth:`servohex.Simulation.play` from the measured commands, without a controller; it starts at the plant's equilibrium in
  a start pose fitted with the parameters, from the pose whose leg displacements are the
  lead-in mean of the measured ones (forward kinematics, Hahn eq. 3b).

Both return the simulated series of :data:`~servohex.identification.record.CHANNELS` at the
record's sample times.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _core
from ..actuator import actuator_bench
from ..config import Config
from ..platform import Platform
from ..result import DOF
from ..signals import step as _hold
from ..stepping import Simulation
from .ranges import ParameterRange, number_at
from .record import MeasuredRecord

__all__ = ["BENCH", "BenchModel", "PlantModel", "model_for"]

Array = NDArray[np.float64]

BENCH = "bench"
"""The plant name of the single-actuator bench in :func:`servohex.identify`."""


# the key holding what the bench's command fraction +1 stands for, per command unit (the keys of
# Result.valve_limit, which gives the value but not the key; the key is needed because the
# full command may itself be a fitted parameter)
_FULL_COMMAND = {"V": "pneumatic.valve.command_max", "A": "hydraulic.servovalve.rated_current", "m": "hydraulic.spool_max"}


class BenchModel:
    """The single-actuator bench driven by a one-leg record's command."""

    channels = ("z", "p_i", "p_ii")

    def __init__(
        self,
        config: Config,
        record: MeasuredRecord,
        *,
        leg: int = 0,
        mass: float = 10.0,
        inclination: float = 0.0,
        valve: str = "LV",
        chambers: str = "thermal",
        hydraulic_valve: str | None = None,
    ) -> None:
        if record.n_legs != 1:
            raise _core.ArgumentError(
                f"argument: the bench has one actuator; the record has commands for {record.n_legs} legs (columns u_0 ... u_{record.n_legs - 1})"
            )
        if config.actuator == "pneumatic":
            self.command_unit = "V"
            hydraulic_valve = "servovalve"
        else:
            hydraulic_valve = hydraulic_valve or {"A": "servovalve", "m": "proportional"}.get(record.command_unit, "servovalve")
            self.command_unit = "A" if hydraulic_valve == "servovalve" else "m"
        self.record = record
        self.options: dict[str, Any] = {
            "leg": int(leg),
            "mass": float(mass),
            "inclination": float(inclination),
            "valve": valve,
            "chambers": chambers,
            "hydraulic_valve": hydraulic_valve,
        }
        self.ts = record.ts
        self.t_end = (record.t.size - 1) * self.ts  # the samples equally spaced (checked by the record)
        # the RK4 step of the bench at the start config, made a whole fraction of the sample
        # time and kept for the fit (a step that moved with the parameters would make the
        # simulated series jump in them)
        probe = actuator_bench(config, command=np.zeros(1), command_dt=self.ts, t_end=self.ts, **self.options)
        self.substeps = max(1, int(np.ceil(self.ts / probe.dt - 1e-9)))
        self.dt = self.ts / self.substeps
        tree = config.to_dict()
        self.full_command_key = _FULL_COMMAND[self.command_unit]
        self.full_command = _number(tree, self.full_command_key)
        self.stroke = _number(tree, "leg.stroke")
        self.pressure_max = 2.0 * _number(tree, f"{config.actuator}.supply_pressure")

    def initial_state(self) -> list[tuple[ParameterRange, float]]:
        """The start state fitted with the parameters, each with its range and its value
        from the lead-in: ``initial.z`` (m, scale 1 mm) when z is measured, ``initial.p_i``
        and ``initial.p_ii`` (Pa, scale 1 bar) when both pressures are.

        Raises:
            ArgumentError: the lead-in mean of z lies outside [0, stroke] (z is the
                displacement from the chamber-I stop); the message names the column and rows.
        """
        rec, lead = self.record, self.record.lead_in()
        out = []
        if rec.z is not None:
            z0 = float(np.mean(rec.z[:lead, 0]))
            if not 0.0 <= z0 <= self.stroke:
                column = rec.columns.get("z", ["z"])[0]
                raise _core.ArgumentError(
                    f"argument: column {column!r}, rows 0 to {lead - 1} (the lead-in, before the command first changes): mean z = {z0:.6g} m; "
                    f"expected from 0 to the stroke {self.stroke:g} m (z is the displacement from the chamber-I stop)"
                )
            rng = ParameterRange("initial.z", 0.0, self.stroke, False, False, "m", f"from 0 to the stroke {self.stroke:g} m", step=1e-3)
            out.append((rng, z0))
        if rec.p_i is not None and rec.p_ii is not None:
            for name, series in (("initial.p_i", rec.p_i), ("initial.p_ii", rec.p_ii)):
                expected = f"from 1e3 Pa to twice the supply pressure, {self.pressure_max:g} Pa"
                out.append((ParameterRange(name, 1e3, self.pressure_max, False, False, "Pa", expected, step=1e5), float(np.mean(series[:lead, 0]))))
        return out

    @property
    def description(self) -> str:
        o = self.options
        return (
            f"single-actuator bench (leg {o['leg']}, load {o['mass']:g} kg, inclination {o['inclination']:g} rad), RK4 step {self.dt:.3g} s, "
            "start state (position, pressures) fitted with the parameters from the lead-in mean of the record"
        )

    def run(self, config: Config, values: dict[str, float]) -> dict[str, Array]:
        """The simulated z, p_i, p_ii (each (N, 1)) with ``config``'s parameters from the
        start state in ``values`` (the fit's trial values: config keys and those of
        :meth:`initial_state`; the bench's default for a start value missing: mid-stroke,
        pressures that balance the load).

        Raises:
            SimulationError: the bench run failed (non-physical state), or its step would grow
                the friction mode at the start (:func:`_trial`); the message says when.
        """
        n = self.record.t.size
        fraction = self.record.u[:, 0] / values.get(self.full_command_key, self.full_command)
        pressures = (values["initial.p_i"], values["initial.p_ii"]) if "initial.p_i" in values else None
        with _trial():
            result = actuator_bench(
                config,
                command=fraction,
                command_dt=self.ts,
                t_end=self.t_end,
                dt=self.dt,
                record_every=self.substeps,
                z0=values.get("initial.z"),
                initial_pressures=pressures,
                **self.options,
            )
        if result.status != "completed" or result.t.size < n:
            raise _core.SimulationError(f"simulation: the bench run failed at t = {result.failure_time} s: {result.message}")
        return {"z": result.z[:n, None], "p_i": result.p_i[:n, None], "p_ii": result.p_ii[:n, None]}


class PlantModel:
    """A full plant run open loop from the record's commands, one per leg (Simulation.play)."""

    channels = ("z", "p_i", "p_ii", "acceleration")

    def __init__(
        self,
        config: Config,
        record: MeasuredRecord,
        *,
        plant: str,
        hydraulic_valve: str | None = None,
        chambers: str | None = None,
        friction: str | None = None,
        end_stops: bool | None = None,
        substeps: int | None = None,
    ) -> None:
        if record.n_legs != config.n_legs:
            raise _core.ArgumentError(
                f"argument: config {config.name!r} has {config.n_legs} legs; the record has commands for {record.n_legs} (columns u_0 ...)"
            )
        self.record = record
        self.plant = plant
        self.ts = record.ts
        self.t_end = (record.t.size - 1) * self.ts  # the samples equally spaced (checked by the record)
        platform = Platform(config)
        home = platform.home_pose
        if record.z is None:
            self.pose0 = np.asarray(home, dtype=np.float64)
        else:
            z0 = np.mean(record.z[: record.lead_in()], axis=0)
            self.pose0 = np.asarray(platform.forward_kinematics(z0, guess=home), dtype=np.float64)
        self.options: dict[str, Any] = {
            "plant": plant,
            "ts": self.ts,
            "t_end": self.t_end,
            "hydraulic_valve": hydraulic_valve,
            "chambers": chambers,
            "friction": friction,
            "end_stops": end_stops,
            "substeps": substeps,
        }
        probe = Simulation(config, signal=_hold(home=self.pose0, height=0.0), **{**self.options, "t_end": self.ts}).result()
        self.command_unit = probe.command_unit
        # the RK4 substeps the start config takes (its simulation.step_check may raise them),
        # kept for the fit: a count that moved with the parameters would make the simulated
        # series jump in them; a trial that needs more fails (_trial)
        self.options["substeps"] = probe.options.get("substeps")

    @property
    def description(self) -> str:
        return f"{self.plant} run open loop by servohex.Simulation.play from its equilibrium in a start pose fitted with the parameters"

    def initial_state(self) -> list[tuple[ParameterRange, float]]:
        """The start pose ``initial.x`` ... ``initial.psi`` (m, rad; scale 1 mm, 1 mrad),
        within 0.1 m or rad of the lead-in pose, when z is measured; none otherwise (the home
        pose)."""
        if self.record.z is None:
            return []
        out = []
        for k, d in enumerate(DOF):
            unit = "m" if k < 3 else "rad"
            v = float(self.pose0[k])
            out.append((ParameterRange(f"initial.{d}", v - 0.1, v + 0.1, False, False, unit, f"within 0.1 {unit} of the lead-in pose", step=1e-3), v))
        return out

    def run(self, config: Config, values: dict[str, float]) -> dict[str, Array]:
        """The simulated z, p_i, p_ii (each (N, n)) and acceleration ((N, 6)) with
        ``config``'s parameters from the start pose in ``values`` (the fit's trial values:
        config keys and those of :meth:`initial_state`; the lead-in pose where missing).

        Raises:
            SimulationError: the run failed, or its RK4 step would grow a mode of the plant at
                the start (:func:`_trial`); the message says when and what.
        """
        pose = [values.get(f"initial.{d}", float(self.pose0[k])) for k, d in enumerate(DOF)]
        with _trial():
            sim = Simulation(config, signal=_hold(home=pose, height=0.0, duration=max(self.t_end, 1e-3)), **self.options)
        sim.play(self.record.u)
        r = sim.result()
        n = self.record.t.size
        return {"z": r.z[:n], "p_i": r.p_i[:n], "p_ii": r.p_ii[:n], "acceleration": r.acceleration[:n]}


@contextlib.contextmanager
def _trial() -> Iterator[None]:
    """A trial whose step the core refuses (:class:`servohex.UnstableStepError`: e.g. a friction
    too steep at rest for the fit's step) is a failed trial, as a diverging one is: a
    SimulationError with the step it would need in the message."""
    try:
        yield
    except _core.UnstableStepError as err:
        raise _core.SimulationError(f"simulation: {err}") from err


def _number(tree: dict[str, Any], key: str) -> float:
    value = number_at(tree, key)
    if value is None:
        raise _core.ArgumentError(f"argument: the config holds no number at {key!r}, which the bench reads")
    return value


def model_for(config: Config, record: MeasuredRecord, plant: str, options: dict[str, Any]) -> BenchModel | PlantModel:
    """The model of ``plant`` (``"bench"`` or a plant name) for ``record``.

    Raises:
        ArgumentError: an option the model does not take, a record of the wrong number of
            legs, a command unit the plant does not read.
    """
    bench_options = {"leg", "mass", "inclination", "valve", "chambers", "hydraulic_valve"}
    plant_options = {"hydraulic_valve", "chambers", "friction", "end_stops", "substeps"}
    if plant.lower() == BENCH:
        extra = sorted(k for k, v in options.items() if v is not None and k not in bench_options)
        if extra:
            raise _core.ArgumentError(f"argument: {extra} are not options of the bench; it takes {sorted(bench_options)}")
        model: BenchModel | PlantModel = BenchModel(config, record, **{k: v for k, v in options.items() if v is not None})
    else:
        extra = sorted(k for k, v in options.items() if v is not None and k not in plant_options)
        if extra:
            raise _core.ArgumentError(f"argument: {extra} are options of the bench only; a plant takes {sorted(plant_options)}")
        model = PlantModel(config, record, plant=plant, **{k: v for k, v in options.items() if k in plant_options})
    if model.command_unit != record.command_unit:
        raise _core.ArgumentError(
            f"argument: column {record.columns.get('u', ['u_0'])[0]!r} holds a command in {record.command_unit}; "
            f"the {plant} of config {config.name!r} reads {model.command_unit}"
        )
    return model
