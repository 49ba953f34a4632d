"""FMUs of servohex checked with a real importer, FMPy: the model descriptions validate, a plant
FMU under a controller FMU (two FMUs in a small master) repeats sx.simulate, a plant FMU under
a Python controller repeats sx.Simulation with it, model exchange under FMPy's solver follows
the co-simulation, bad calls are error statuses with logged messages, and the shipped binary
runs from a C program with no Python in the process."""

from __future__ import annotations

import ctypes
import importlib.util
import os
import subprocess
import zipfile
from pathlib import Path
from typing import Any

import fmpy
import numpy as np
import pytest
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Discard,
    fmi2Error,
    fmi2LastSuccessfulTime,
    fmi2OK,
    fmi2Warning,
)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

import servohex as sx
from servohex.cli import main

REPO = Path(__file__).resolve().parents[2]

# what sx.Result records of the plant, by the FMU's variable names (prefix -> Result field)
_LEG_SERIES = {"z": "z", "p_i": "p_i", "p_ii": "p_ii", "spool": "spool", "force": "force", "supply_flow": "supply_flow"}
_TABLE_SERIES = {"pose": "pose", "pose_rate": "velocity", "pose_acceleration": "acceleration"}
_POSE = ("x", "y", "z", "phi", "theta", "psi")
_VELOCITY = ("x", "y", "z", "omega_x", "omega_y", "omega_z")


def _circle(cfg: sx.Config) -> sx.signals.Signal:
    home = np.asarray(cfg.to_dict()["geometry"]["home_pose"], dtype=float)
    return sx.signals.circle(home=home, radius=0.03, turns=1.0, period=1.0, ramp=0.3, approach=0.2)


class _Slave:
    """An FMU instantiated for co-simulation with FMPy, its log messages kept."""

    def __init__(self, path: Path, where: Path, name: str, guid: str | None = None) -> None:
        self.description = fmpy.read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.messages: list[tuple[int, str, str]] = []

        def log(env: Any, instance: bytes, status: int, category: bytes, message: bytes) -> None:
            self.messages.append((status, category.decode(), message.decode()))

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(callbacks))  # formats the printf-style messages
        self.callbacks = callbacks
        unzipped = fmpy.extract(str(path), unzipdir=str(where / name))
        assert self.description.coSimulation is not None
        self.fmu = FMU2Slave(
            guid=guid or self.description.guid, unzipDirectory=unzipped, modelIdentifier=self.description.coSimulation.modelIdentifier, instanceName=name
        )

    def start(self, parameters: dict[str, float] | None = None, *, instantiate: bool = True) -> None:
        if instantiate:
            self.fmu.instantiate(callbacks=self.callbacks)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in (parameters or {}).items():
            self.fmu.setReal([self.vr[name]], [value])
        self.fmu.exitInitializationMode()

    def get(self, names: list[str]) -> np.ndarray:
        return np.array(self.fmu.getReal([self.vr[n] for n in names]))

    def set(self, names: list[str], values: Any) -> None:
        self.fmu.setReal([self.vr[n] for n in names], [float(v) for v in values])

    def step(self, t: float, h: float) -> int:
        """fmi2DoStep's status (FMU2Slave.doStep drops a warning and raises on the others)."""
        try:
            return int(self.fmu.fmi2DoStep(self.fmu.component, t, h, 1))
        except FMICallException as failed:
            return int(failed.status)

    def last(self) -> str:
        return self.messages[-1][2] if self.messages else ""

    def close(self) -> None:
        self.fmu.freeInstance()


def _series_names(n: int) -> dict[str, list[str]]:
    """The plant FMU's output names behind each recorded Result series."""
    names = {field: [f"{prefix}[{i}]" for i in range(1, n + 1)] for prefix, field in _LEG_SERIES.items()}
    names |= {field: [f"{prefix}.{k}" for k in _POSE] for prefix, field in _TABLE_SERIES.items()}
    return names


def _assert_close(name: str, got: np.ndarray, expected: np.ndarray) -> None:
    scale = max(1.0, float(np.max(np.abs(expected))))
    gap = float(np.max(np.abs(got - expected)))
    assert gap <= 1e-9 * scale, f"{name}: largest difference {gap:.3e} (scale {scale:.3e})"


@pytest.mark.parametrize(
    ("preset", "kind", "name"),
    [
        ("hahn-map", "plant", "NMNPLV"),
        ("nanua-hydraulic", "plant", "NMHY"),
        ("hahn-map", "controller", "FL-RMNP"),
        ("hahn-map", "controller", "PD"),
        ("nanua-hydraulic", "controller", "RATE"),
    ],
)
def test_exported_fmus_validate(tmp_path: Path, preset: str, kind: str, name: str) -> None:
    path = sx.fmu.export(preset, path=tmp_path / "x.fmu", **{kind: name})
    assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path))
    units = {u.name for u in md.unitDefinitions}
    described = [v for v in md.modelVariables if v.causality in ("input", "output") and v.type == "Real"]
    assert described and all(v.unit in units and v.description for v in described)
    assert (md.modelExchange is not None) == (kind == "plant")


@pytest.mark.parametrize("controller", ["PD", "FL-RMNP"])
def test_plant_fmu_under_a_controller_fmu_repeats_simulate(tmp_path: Path, controller: str) -> None:
    cfg = sx.load("hahn-map")
    signal, t_end = _circle(cfg), 2.0
    expected = sx.simulate(cfg, plant="NMNPLV", controller=controller, signal=signal, t_end=t_end)
    plant = _Slave(sx.fmu.export(cfg, plant="NMNPLV", path=tmp_path / "plant.fmu"), tmp_path, "plant")
    law = _Slave(sx.fmu.export(cfg, controller=controller, path=tmp_path / "controller.fmu"), tmp_path, "controller")
    plant.start()
    law.start()
    n, ts = cfg.n_legs, cfg.to_dict()["simulation"]["sample_time"]
    inputs = [v.name for v in law.description.modelVariables if v.causality == "input"]
    measured = [name for name in inputs if not name.startswith("reference.")]
    reference = [name for name in inputs if name.startswith("reference.")]
    commands = [f"u[{i}]" for i in range(1, n + 1)]
    series = _series_names(n)
    steps = len(expected.t)
    times = np.arange(steps) * ts
    r = signal.sample(times)
    refs = np.hstack([r.pose, r.velocity, r.acceleration, r.jerk])
    got: dict[str, list[np.ndarray]] = {field: [] for field in [*series, "u"]}
    for k, t in enumerate(times):
        # the sampled-data loop: the controller samples the plant at t_k, its command is held
        # over the plant's step to t_k+1
        law.set(measured, plant.get(measured))
        law.set(reference, refs[k])
        assert law.step(t, ts) == fmi2OK
        u = law.get(commands)
        plant.set(commands, u)
        for field, names in series.items():
            got[field].append(plant.get(names))
        got["u"].append(u)
        if k + 1 < steps:
            assert plant.step(t, ts) == fmi2OK, plant.last()
    plant.close()
    law.close()
    for field, values in got.items():
        _assert_close(field, np.array(values), getattr(expected, field))
    assert np.ptp(expected.pose[:, 0]) > 0.05, "the circle was followed"


def _numpy_pd() -> Any:
    spec = importlib.util.spec_from_file_location("pd_numpy", REPO / "examples/python/pd_numpy.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.NumpyPD


def test_plant_fmu_under_a_python_controller_repeats_a_simulation(tmp_path: Path) -> None:
    cfg = sx.load("hahn-map")
    signal, t_end = _circle(cfg), 1.0
    NumpyPD = _numpy_pd()
    sim = sx.Simulation(cfg, plant="NMNPLV", signal=signal, controller=NumpyPD(cfg), t_end=t_end)
    sim.advance(sim.remaining)
    expected = sim.result()
    plant = _Slave(sx.fmu.export(cfg, plant="NMNPLV", path=tmp_path / "plant.fmu"), tmp_path, "plant")
    plant.start()
    law = NumpyPD(cfg)
    n, ts = cfg.n_legs, cfg.to_dict()["simulation"]["sample_time"]
    legs = ("z", "z_dot", "z_ddot", "p_i", "p_ii", "spool")
    table = {"pose": _POSE, "velocity": _VELOCITY, "pose_rate": _POSE, "velocity_rate": _VELOCITY, "pose_acceleration": _POSE}
    fields = {f: [f"{f}[{i}]" for i in range(1, n + 1)] for f in legs} | {f: [f"{f}.{k}" for k in ks] for f, ks in table.items()}
    commands = [f"u[{i}]" for i in range(1, n + 1)]
    z, u_all = [], []
    for k in range(len(expected.t)):
        t = k * ts
        y = sx.user_controller.Measurements({f: plant.get(names) for f, names in fields.items()})
        r = signal.sample(t)
        reference = sx.user_controller.Reference({"pose": r.pose, "velocity": r.velocity, "acceleration": r.acceleration, "jerk": r.jerk})
        u = np.asarray(law.step(t, y, reference), dtype=float)
        plant.set(commands, u)
        z.append(y.z)
        u_all.append(u)
        if k + 1 < len(expected.t):
            assert plant.step(t, ts) == fmi2OK, plant.last()
    plant.close()
    _assert_close("z", np.array(z), expected.z)
    _assert_close("u", np.array(u_all), expected.u)
    assert np.ptp(expected.z[:, 0]) > 0.01


def test_model_exchange_under_fmpys_solver_follows_the_co_simulation(tmp_path: Path) -> None:
    cfg = sx.load("hahn-map")
    path = sx.fmu.export(cfg, plant="NMNPLV", path=tmp_path / "plant.fmu")
    command = np.array([0.3, -0.2, 0.25, 0.1, -0.3, 0.2])
    names = [f"u[{i}]" for i in range(1, 7)]
    held = np.array([(0.0, *command)], dtype=[("time", float)] + [(n, float) for n in names])
    outputs = ["z[1]", "z[5]", "p_i[1]", "pose.z"]
    me = fmpy.simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=0.2, output_interval=0.01, input=held, output=outputs, relative_tolerance=1e-9)
    cs = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=0.2, output_interval=0.001, input=held, output=outputs)
    sim = sx.Simulation(cfg, plant="NMNPLV", signal=sx.signals.circle(), t_end=0.2)
    z = []
    while not sim.ended:
        z.append(sim.measurements().z.copy())
        sim.step(command)
    assert np.array_equal(cs["z[1]"], np.array(z)[:, 0]), "co-simulation under FMPy is the core's open-loop run"
    at = np.searchsorted(cs["time"], me["time"])
    assert np.max(np.abs(me["z[1]"] - cs["z[1]"][at])) < 2e-6 and np.max(np.abs(me["z[5]"] - cs["z[5]"][at])) < 2e-6
    assert np.max(np.abs(me["p_i[1]"] - cs["p_i[1]"][at])) < 20.0
    assert abs(me["z[1]"][-1] - me["z[1]"][0]) > 5e-3 and abs(me["z[5]"][-1] - me["z[5]"][0]) > 5e-3, "the commands moved the pistons"


def test_bad_calls_are_error_statuses_with_logged_messages(tmp_path: Path) -> None:
    cfg = sx.load("hahn-map")
    ts = cfg.to_dict()["simulation"]["sample_time"]
    path = sx.fmu.export(cfg, plant="NMNPLV", path=tmp_path / "plant.fmu")
    fmu = _Slave(path, tmp_path, "plant")
    commands = [f"u[{i}]" for i in range(1, 7)]

    def failing(call: Any, status: int, text: str) -> None:
        with pytest.raises(FMICallException) as caught:
            call()
        assert caught.value.status == status, fmu.last()
        assert text in fmu.last(), fmu.last()

    fmu.fmu.instantiate(callbacks=fmu.callbacks)
    failing(lambda: fmu.fmu.doStep(0.0, ts), fmi2Error, "fmi2DoStep is not allowed in state instantiated")
    cases = [
        (lambda: fmu.set(["u[1]"], [np.nan]), "u[1] = NaN: expected a finite value (V)"),
        (lambda: fmu.fmu.setReal([10**6], [0.0]), "value reference 1000000 is not a variable of this FMU"),
        (lambda: fmu.fmu.setReal([fmu.vr["z[1]"]], [0.1]), "z[1] cannot be set in state step complete: it is an output"),
        (lambda: fmu.fmu.getReal([fmu.vr["contact[1]"]]), "is contact[1] (an Integer), not a Real"),
        (lambda: fmu.fmu.doStep(0.0, 0.4 * ts), "communicationStepSize = 0.0004 s: expected a multiple n T_s of the sample time T_s = 0.001 s"),
        (lambda: fmu.fmu.doStep(0.5, ts), "currentCommunicationPoint = 0.5 s: expected the FMU's time 0 s"),
    ]
    for call, text in cases:
        fmu.fmu.reset()
        fmu.fmu.setupExperiment(startTime=0.0)
        fmu.fmu.enterInitializationMode()
        fmu.fmu.exitInitializationMode()
        failing(call, fmi2Error, text)
    # a parameter out of its range, applied at fmi2ExitInitializationMode
    fmu.fmu.reset()
    fmu.fmu.enterInitializationMode()
    fmu.set(["table.mass"], [-1.0])
    failing(fmu.fmu.exitInitializationMode, fmi2Error, "table.mass = -1: a finite value from 1e-6 to 1e4 kg")
    # pistons driven into their end stops: the steps go on, with a warning per leg
    fmu.fmu.reset()
    fmu.start(instantiate=False)
    full = cfg.to_dict()["pneumatic"]["valve"]["command_max"]
    fmu.set(commands, [full] * 6)
    statuses = [fmu.step(0.01 * k, 0.01) for k in range(40)]
    assert fmi2Warning in statuses and max(statuses) == fmi2Warning, statuses
    warnings = [m for s, c, m in fmu.messages if s == fmi2Warning and c == "logStatusWarning"]
    assert all(any(f"leg {i} entered its upper (z = stroke) end stop" in m for m in warnings) for i in range(1, 7)), warnings
    fmu.close()
    # without end stops they leave the stroke: the step is discarded where it left the range
    free_path = sx.fmu.export(cfg, plant="NMNPLV", end_stops=False, path=tmp_path / "free.fmu")
    free_fmu = _Slave(free_path, tmp_path, "free")
    free_fmu.start()
    free_fmu.set(commands, [full] * 6)
    assert free_fmu.step(0.0, 0.5) == fmi2Discard
    assert "the plant left its physical range" in free_fmu.last() and "stroke" in free_fmu.last(), free_fmu.last()
    reached = free_fmu.fmu.getRealStatus(fmi2LastSuccessfulTime)
    assert 0.0 < reached < 0.5
    assert free_fmu.step(reached, ts) == fmi2Error and "the last step was discarded" in free_fmu.last()
    free_fmu.close()
    # another FMU's GUID
    stranger = _Slave(path, tmp_path, "stranger", guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="Failed to instantiate"):
        stranger.fmu.instantiate(callbacks=stranger.callbacks)
    assert 'fmuGUID = "{00000000-0000-0000-0000-000000000000}"' in stranger.last()


def test_the_shipped_binary_runs_from_c_without_python(tmp_path: Path) -> None:
    cfg = sx.load("hahn-map")
    path = sx.fmu.export(cfg, plant="NMNPLV", path=tmp_path / "plant.fmu")
    unzipped = tmp_path / "plant"
    with zipfile.ZipFile(path) as archive:
        archive.extractall(unzipped)
    (binary,) = (unzipped / "binaries").glob("*/servohex_NMNPLV.*")
    needed = [
        line for line in subprocess.run(["readelf", "-d", str(binary)], capture_output=True, text=True, check=True).stdout.splitlines() if "NEEDED" in line
    ]
    assert needed and not any("python" in line for line in needed), needed
    host = tmp_path / "fmu_host"
    compiler = os.environ.get("CC", "cc")
    source = REPO / "crates/servohex-fmi/tests/c/fmu_host.c"
    subprocess.run([compiler, "-std=c99", "-O1", "-Wall", "-Werror", str(source), "-o", str(host), "-ldl"], check=True)
    md = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = ["z[1]", "p_ii[3]", "pose.x", "pose.z"]
    out = subprocess.run(
        [str(host), str(binary), (unzipped / "resources").as_uri(), md.guid, "100", "0.001", "6", "0.2", *(str(vr[o]) for o in outputs)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    records = dict(line.split(" ", 1) for line in out.splitlines())
    assert records["python"] == "0" and records["version"] == "2.0 default"
    assert records["bad_step"].startswith("3 fmi2DoStep: communicationStepSize")
    sim = sx.Simulation(cfg, plant="NMNPLV", signal=sx.signals.circle(), t_end=0.1)
    for _ in range(100):
        sim.step(np.full(6, 0.2))
    y = sim.measurements()
    values = {line.split()[1]: float(line.split()[2]) for line in out.splitlines() if line.startswith("y ")}
    assert [values[str(vr[o])] for o in outputs] == [y.z[0], y.p_ii[2], y.pose[0], y.pose[2]]


def test_the_command_line_exports_and_names_bad_arguments(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rate.fmu"
    assert main(["fmu", "export", "--preset", "nanua-hydraulic", "--controller", "RATE", "--out", str(out)]) == 0
    assert "RATE on nanua-hydraulic, FMI 2.0 CoSimulation" in capsys.readouterr().out
    assert validate_fmu(str(out)) == []
    assert main(["fmu", "export", "--preset", "hahn-map", "--controller", "MYSTERY", "--out", str(tmp_path / "x.fmu")]) == 1
    assert 'controller "MYSTERY": an FMU carries a built-in controller' in capsys.readouterr().err
    assert not (tmp_path / "x.fmu").exists() and not list(tmp_path.glob(".x.fmu*"))
    with pytest.raises(sx.ArgumentError, match="exactly one of plant= and controller="):
        sx.fmu.export("hahn-map", path=tmp_path / "y.fmu", plant="NMNPLV", controller="PD")
    # one RK4 step per 1 ms sample grows the friction mode at rest: refused at export, before
    # any importer's first step would refuse it
    with pytest.raises(sx.ArgumentError, match=r"RK4 substeps = 1 .* expected substeps >= 2"):
        sx.fmu.export("hahn-map", path=tmp_path / "z.fmu", plant="NMNPLV", substeps=1)
    assert not (tmp_path / "z.fmu").exists()
