"""A run stepped sample by sample (sx.Simulation) and controllers written in Python."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import servohex as sx

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "python"


def _example(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _same(a, b):
    for field in ("t", "pose", "velocity", "acceleration", "u", "z", "p_i", "p_ii", "spool", "force", "supply_flow"):
        assert np.array_equal(getattr(a, field), getattr(b, field), equal_nan=True), field


@pytest.fixture(scope="module")
def hahn():
    return sx.load("hahn-map")


def test_stepping_fl_rmnp_sample_by_sample_reproduces_simulate_bit_for_bit(hahn):
    options = {"signal": sx.signals.circle(), "controller": "FL-RMNP", "t_end": 0.3, "settle": 0.02, "sensors": {"pressure": {"noise": 300.0, "hold": 2}}}
    whole = sx.simulate(hahn, **options)
    sim = sx.Simulation(hahn, **options)
    assert sim.time == pytest.approx(-0.02) and sim.remaining == 20 + 301
    steps = 0
    while not sim.ended:
        sim.step()
        steps += 1
    assert steps == 321
    stepped = sim.result()
    _same(stepped, whole)
    assert stepped.controller == "FL-RMNP" and stepped.status == "completed"
    assert stepped.options == whole.options
    with pytest.raises(sx.ArgumentError, match="ended"):
        sim.step()
    sim.reset()
    assert sim.advance_to(0.3) == 321
    _same(sim.result(), whole)


def test_measurements_reference_and_commands_from_outside(hahn):
    sim = sx.Simulation(hahn, signal=sx.signals.circle(), t_end=0.2)
    y, r = sim.measurements(), sim.reference()
    platform = sx.Platform(hahn)
    np.testing.assert_allclose(y.z, platform.inverse_kinematics(platform.home_pose), atol=1e-12)
    np.testing.assert_array_equal(r.pose, platform.home_pose)
    assert y.p_i.shape == (6,) and np.all(y.p_i > 1e5), "absolute chamber pressures in Pa"
    with pytest.raises(sx.ArgumentError, match="no controller"):
        sim.step()
    with pytest.raises(sx.ArgumentError, match="5 entries; expected 6"):
        sim.step(np.zeros(5))
    with pytest.raises(sx.ArgumentError, match=r"u\[1\]"):
        sim.step([0.0, np.nan, 0.0, 0.0, 0.0, 0.0])
    assert sim.time == 0.0, "a refused command does not advance the run"
    # the built-in PD's commands applied from outside give the built-in PD's run
    pd = sx.simulate(hahn, signal=sx.signals.circle(), controller="PD", t_end=0.2)
    for k in range(len(pd.t)):
        sim.step(pd.u[k])
    assert sim.ended
    result = sim.result()
    assert result.controller == "external"
    np.testing.assert_array_equal(result.pose, pd.pose)


def test_a_tabulated_command_plays_in_the_core_as_stepped_from_python(hahn):
    pd = sx.simulate(hahn, signal=sx.signals.circle(), controller="PD", t_end=0.2)
    sim = sx.Simulation(hahn, signal=sx.signals.circle(), t_end=0.2)
    for bad, says in [(np.zeros((5, 5)), "5 columns; expected 6"), (np.zeros(6), "expected \\(samples, legs\\)"), (np.zeros((202, 6)), "202 rows")]:
        with pytest.raises(sx.ArgumentError, match=says):
            sim.play(bad)
    assert sim.time == 0.0
    assert sim.play(pd.u[:50]) == 50 and sim.play(pd.u[50:]) == len(pd.t) - 50
    assert sim.ended
    np.testing.assert_array_equal(sim.result().pose, pd.pose)
    sim.reset()
    with pytest.raises(sx.ArgumentError, match=r"u\[3\]"):
        sim.play(np.where(np.arange(6) == 3, np.inf, pd.u[:4]))


def test_a_run_branches_by_state_and_by_copy(hahn):
    sim = sx.Simulation(hahn, signal=sx.signals.circle(), controller="PVG", t_end=0.3)
    sim.advance_to(0.1)
    twin = sim.copy()
    saved = sim.state()
    assert saved.time == pytest.approx(0.101) and saved.x.shape == (len(sim.state_names),)
    sim.advance(sim.remaining)
    twin.advance(twin.remaining)
    _same(twin.result(), sim.result())
    sim.set_state(saved)
    assert len(sim.result().t) == 101
    while not sim.ended:
        sim.step(np.zeros(6))
    assert not np.array_equal(sim.result().pose[250], twin.result().pose[250])
    with pytest.raises(sx.ArgumentError, match="sample time"):
        sim.set_state(sx.RunState(0.1234, saved.x, saved.u, saved.contact))
    with pytest.raises(sx.ArgumentError, match="advance n = 5"):
        sim.advance(5)


def test_a_numpy_pd_matches_the_built_in_pd(hahn):
    numpy_pd = _example("pd_numpy").NumpyPD
    mine = sx.simulate(hahn, signal=sx.signals.circle(), controller=numpy_pd(hahn), t_end=3.0)
    builtin = sx.simulate(hahn, signal=sx.signals.circle(), controller="PD", t_end=3.0)
    assert mine.controller == "PD-NUMPY" and mine.status == "completed"
    gap = np.abs(mine.pose - builtin.pose).max()
    assert gap < 1e-12, gap
    assert np.abs(mine.u - builtin.u).max() < 1e-9
    # the same object stepped by a Simulation gives the same run
    sim = sx.Simulation(hahn, signal=sx.signals.circle(), controller=numpy_pd(hahn), t_end=0.5)
    sim.advance_to(0.5)
    np.testing.assert_array_equal(sim.result().pose, mine.pose[:501])


def test_python_controllers_declare_their_sensors_and_errors_name_them(hahn):
    circle = sx.signals.circle()

    def no_declaration(t, y, r):
        return np.zeros(6)

    with pytest.raises(sx.ArgumentError, match="declares no sensors"):
        sx.simulate(hahn, signal=circle, controller=no_declaration, t_end=0.01)

    @sx.controller(sensors=("z", "torque"))
    def unknown(t, y, r):
        return np.zeros(6)

    with pytest.raises(sx.ArgumentError, match="unknown sensors"):
        sx.simulate(hahn, signal=circle, controller=unknown, t_end=0.01)

    @sx.controller(sensors=("z",), name="pd")
    def taken(t, y, r):
        return np.zeros(6)

    with pytest.raises(sx.ArgumentError, match="registered controller PD"):
        sx.simulate(hahn, signal=circle, controller=taken, t_end=0.01)

    @sx.controller(sensors=("z",), command="current")
    def amperes(t, y, r):
        return np.zeros(6)

    with pytest.raises(sx.ArgumentError, match="reads a voltage"):
        sx.simulate(hahn, signal=circle, controller=amperes, t_end=0.01)

    seen = {}

    @sx.controller(sensors=("z",))
    def reads_z_only(t, y, r):
        seen["z"], seen["p_i"] = y.z.copy(), y.p_i.copy()
        return np.zeros(6)

    sx.simulate(hahn, signal=circle, controller=reads_z_only, t_end=0.01)
    assert np.all(np.isfinite(seen["z"])) and np.all(np.isnan(seen["p_i"])), "undeclared sensors read NaN"


def test_a_raising_or_malformed_controller_stops_the_run_with_its_reason(hahn):
    circle = sx.signals.circle()

    @sx.controller(sensors=("z",))
    def breaks(t, y, r):
        if t >= 0.005:
            raise ValueError("gain table exhausted")
        return np.zeros(6)

    with pytest.raises(sx.SimulationError, match="gain table exhausted") as info:
        sx.simulate(hahn, signal=circle, controller=breaks, t_end=0.02)
    assert isinstance(info.value.__cause__, ValueError)
    assert info.value.result.t[-1] == pytest.approx(0.004) and info.value.result.status == "failed"

    @sx.controller(sensors=("z",))
    def short(t, y, r):
        return np.zeros(4)

    with pytest.raises(sx.SimulationError, match="returned 4 commands; expected 6"):
        sx.simulate(hahn, signal=circle, controller=short, t_end=0.01)

    @sx.controller(sensors=("z",))
    def text(t, y, r):
        return "open"

    with pytest.raises(sx.SimulationError, match="returned str"):
        sx.simulate(hahn, signal=circle, controller=text, t_end=0.01)


def test_simulate_many_takes_one_controller_object_per_run(hahn):
    numpy_pd = _example("pd_numpy").NumpyPD
    circle = sx.signals.circle()
    runs = [{"controller": numpy_pd(hahn)}, {"controller": "PD"}, {"controller": numpy_pd(hahn), "t_end": 0.2}]
    results = sx.simulate_many(runs, config=hahn, signal=circle, t_end=0.3)
    assert [r.controller for r in results] == ["PD-NUMPY", "PD", "PD-NUMPY"]
    assert np.abs(results[0].pose - results[1].pose).max() < 1e-12
    shared = numpy_pd(hahn)
    with pytest.raises(sx.ArgumentError, match="share the controller object"):
        sx.simulate_many([{"controller": shared}, {"controller": shared}], config=hahn, signal=circle, t_end=0.1)


def test_a_python_controller_runs_in_compare_beside_the_built_in_ones(hahn, tmp_path):
    from servohex import compare

    numpy_pd = _example("pd_numpy").NumpyPD
    c = compare.compare(hahn, signals=["circle"], controllers=["PD", numpy_pd], t_end=1.0, out=tmp_path / "study")
    rows = {r["controller"]: r for r in c.rows()}
    assert set(rows) == {"PD", "PD-NUMPY"}
    assert rows["PD-NUMPY"]["q_x"] == pytest.approx(rows["PD"]["q_x"], rel=1e-9)
    assert rows["PD-NUMPY"]["cpu_median_us"] > rows["PD"]["cpu_median_us"], "the Python call is timed as the controller's"
    table = next(p for p in c.paths if p.suffix == ".md").read_text()
    assert "PD-NUMPY" in table
    # the same from the command line, the controller given as file.py:Name; resume finds it done
    from servohex.cli import main

    spec = f"{EXAMPLES / 'pd_numpy.py'}:NumpyPD"
    args = ["compare", "--preset", "hahn-map", "--signal", "circle", "--controllers", f"PD,{spec}", "--t-end", "0.5", "--out", str(tmp_path / "cli")]
    assert main(args) == 0
    assert "PD-NUMPY" in (tmp_path / "cli").joinpath("manifest.json").read_text()
    assert main([*args, "--resume"]) == 0
    with pytest.raises(sx.ArgumentError, match="has no Missing"):
        compare.compare(hahn, signals=["circle"], controllers=[f"{EXAMPLES / 'pd_numpy.py'}:Missing"], t_end=0.1)


def test_a_c_plugin_controller_runs_by_name_from_python_and_the_command_line(hahn, tmp_path):
    import shutil
    import subprocess

    root = Path(__file__).resolve().parents[2] / "crates" / "servohex-c"
    compiler = shutil.which("cc") or shutil.which("gcc")
    assert compiler is not None, "a C compiler is part of the test environment"
    library = tmp_path / "libhold_plugin.so"
    subprocess.run(
        [compiler, "-shared", "-fPIC", "-O2", "-I", str(root / "include"), str(root / "tests" / "c" / "hold_plugin.c"), "-o", str(library)], check=True
    )
    info = sx.load_plugin(library)
    assert (info.name, info.sensors, info.unit) == ("HOLD-C", ("z", "z_dot"), "V")
    assert "HOLD-C" in sx.controllers(hahn)
    assert sx.load_plugin(library) == info, "loading the same library again changes nothing"
    held = sx.simulate(hahn, signal=sx.signals.circle(), controller="hold-c", t_end=1.0)
    assert held.controller == "HOLD-C" and held.status == "completed"
    platform = sx.Platform(hahn)
    drift = np.abs(held.pose - platform.home_pose).max()
    moving = np.abs(held.pose_ref - platform.home_pose).max()
    assert drift < 1e-3 < moving, (drift, moving)
    from servohex.cli import main

    out = tmp_path / "cli"
    args = ["compare", "--preset", "hahn-map", "--signal", "circle", "--controllers", "PD,HOLD-C", "--t-end", "0.3", "--out", str(out)]
    assert main(["--plugin", str(library), *args]) == 0
    assert "HOLD-C" in (out / "manifest.json").read_text()
    with pytest.raises(sx.FileError, match=r"nothing\.so"):
        sx.load_plugin(tmp_path / "nothing.so")


def test_a_python_controller_takes_part_in_the_hahn2005_reproduction(tmp_path):
    from servohex import reproduce

    numpy_pd = _example("pd_numpy").NumpyPD
    study = reproduce.hahn2005(tmp_path, signals=["circle"], controllers=["PD", numpy_pd], figure_controllers=["PD"], t_end=0.5)
    rows = {r["controller"]: r for r in study.rows}
    assert set(rows) == {"PD", "PD-NUMPY"} and rows["PD-NUMPY"]["status"] == "completed"
    assert rows["PD-NUMPY"]["q_x"] == pytest.approx(rows["PD"]["q_x"], rel=1e-9)
