"""sx.simulate and sx.simulate_many: what a run on the pneumatic and the hydraulic plant
returns, equal to the bit to what the core's other paths give (the signal's samples, the
platform's inverse kinematics, single runs, Parquet files), failures with partial results,
name errors. The physics of the loop (tracking, the settle phase, integrator accuracy) is
tested in the core (crates/servohex/tests/suite/sim_loop.rs)."""

import dataclasses
import json

import numpy as np
import pytest

import servohex as sx


@pytest.fixture(scope="module")
def hahn():
    return sx.load("hahn-map")


@pytest.fixture(scope="module")
def circle_run(hahn):
    return sx.simulate(hahn, plant="NMNPLV", controller="PD", signal=sx.signals.circle(turns=1.0), t_end=3.0)


def test_a_run_on_nmnplv_records_what_the_core_computes(circle_run, hahn):
    r = circle_run
    assert r.status == "completed" and r.error is None and r.error_time is None
    assert (r.plant, r.controller, r.n_legs) == ("NMNPLV", "PD", 6)
    n = 3001
    assert r.t.shape == (n,) and r.t[-1] == pytest.approx(3.0)
    for name in ("pose", "pose_ref", "velocity", "velocity_ref", "acceleration", "acceleration_ref", "jerk_ref"):
        assert getattr(r, name).shape == (n, 6), name
    for name in ("u", "z", "p_i", "p_ii", "spool", "force"):
        assert getattr(r, name).shape == (n, 6), name
    # the reference is the signal placed at the config's home pose, sampled at the recorded
    # times, and the recorded z is the platform's inverse kinematics of the recorded pose
    reference = sx.signals.circle(turns=1.0).at_home(hahn).sample(r.t)
    for name in ("pose", "velocity", "acceleration", "jerk"):
        assert getattr(r, f"{name}_ref").tobytes() == getattr(reference, name).tobytes(), name
    assert r.z.tobytes() == sx.Platform(hahn).inverse_kinematics(r.pose).tobytes()
    assert r.events == []
    assert r.command_unit == "V"
    assert 0 < r.controller_time_median <= r.controller_time_p99
    assert r.wall_time > 0 and r.real_time_factor > 0 and r.t_reached == pytest.approx(3.0)
    assert r.integrator_stats["evaluations"] == 4 * 3000 * hahn.to_dict()["simulation"]["substeps"]
    assert np.all(r.p_i > 0) and np.all(r.p_ii > 0)
    s = r.summary()
    assert s["max_error"]["x"] == pytest.approx(np.abs(r.pose_error[:, 0]).max())
    assert s["units"]["phi"] == "rad" and s["end_stop_entries"] == 0


def test_a_hydraulic_run_names_its_controller_valve_and_command_unit():
    cfg = sx.load("nanua-hydraulic")
    step = sx.signals.step()
    r = sx.simulate(cfg, plant="NMHY", signal=step)  # RATE by default; t_end: the signal's 0.5 s
    assert r.status == "completed" and r.t[-1] == pytest.approx(step.duration) and len(r.t) == 501
    assert (r.controller, r.options["hydraulic_valve"], r.command_unit) == ("RATE", "servovalve", "A")
    proportional = sx.simulate(cfg, plant="NMHY", controller="FORCE", signal=step, t_end=0.05)
    assert proportional.command_unit == "m" and proportional.options["hydraulic_valve"] == "proportional"


def test_settle_starts_from_the_closed_loops_rest_and_is_kept_in_the_result(tmp_path):
    cfg = sx.load("nanua-hydraulic")
    hold = sx.signals.step(time=1.0, duration=2.0)  # at rest at the home pose until t = 1 s
    cold = sx.simulate(cfg, plant="NMHY", signal=hold, t_end=0.1)
    warm = sx.simulate(cfg, plant="NMHY", signal=hold, t_end=0.1, settle=2.0)
    assert cold.options["settle"] == 0.0 and warm.options["settle"] == 2.0
    assert warm.t[0] == 0.0 and len(warm.t) == 101

    # the option reaches the core (what settling does is tested there: sim_loop.rs)
    assert not np.array_equal(warm.pose, cold.pose)
    # simulate_many passes it through
    [many] = sx.simulate_many([{"config": cfg, "signal": hold, "settle": 2.0}], plant="NMHY", t_end=0.1)
    assert many.pose.tobytes() == warm.pose.tobytes() and many.options["settle"] == 2.0
    # Parquet keeps it; a file written before the option existed loads with 0
    path = warm.save(tmp_path / "warm.parquet")
    assert sx.Result.load(path).options["settle"] == 2.0
    import json

    import pyarrow.parquet as pq

    table = pq.read_table(path)
    meta = dict(table.schema.metadata)
    info = json.loads(meta[b"servohex.result"])
    del info["options"]["settle"]
    meta[b"servohex.result"] = json.dumps(info).encode()
    meta[b"servohex.format"] = b"servohex.result/1"  # the format of that time, without a metadata checksum
    del meta[b"servohex.checksum"]
    pq.write_table(table.replace_schema_metadata(meta), tmp_path / "old.parquet")
    assert sx.Result.load(tmp_path / "old.parquet").options["settle"] == 0.0


def test_the_integrator_and_its_options_reach_the_core(hahn):
    # which integrator ran and with what: its options and statistics (the accuracy of both
    # integrators is tested in the core: sim_loop.rs)
    signal = sx.signals.circle(turns=0.5, ramp=0.5)
    rk = sx.simulate(hahn, signal=signal, t_end=0.5, substeps=8)
    dp = sx.simulate(hahn, signal=signal, t_end=0.5, integrator="dopri5", rtol=1e-10, atol=1e-10)
    assert (rk.options["integrator"], rk.options["substeps"]) == ("rk4", 8) and rk.integrator_stats["evaluations"] == 4 * 8 * 500
    assert (dp.options["integrator"], dp.options["rtol"], dp.options["atol"]) == ("dopri5", 1e-10, 1e-10)
    assert dp.integrator_stats["accepted_steps"] > 0 and not np.array_equal(rk.pose, dp.pose)


def test_the_inertia_option_reaches_the_core_and_is_recorded(hahn):
    # the preset interpolates NM's M and q_G + q_W over each sample; "exact" evaluates them at
    # every stage: a different run (same evaluations), within 1e-7 m of it (the accuracy
    # against a tight reference is tested in the core: sim_inertia.rs)
    signal = sx.signals.circle(turns=0.5, ramp=0.5)
    preset = sx.simulate(hahn, signal=signal, t_end=0.5)
    exact = sx.simulate(hahn, signal=signal, t_end=0.5, inertia="exact")
    assert (preset.options["inertia"], exact.options["inertia"]) == ("interpolated", "exact")
    assert preset.integrator_stats["evaluations"] == exact.integrator_stats["evaluations"]
    gap = np.linalg.norm(preset.pose[:, :3] - exact.pose[:, :3], axis=1).max()
    assert 0 < gap < 1e-7
    assert sx.simulate(hahn.replace({"simulation.inertia": "exact"}), signal=signal, t_end=0.5).pose.tobytes() == exact.pose.tobytes()
    with pytest.raises(sx.ArgumentError, match='inertia "frozen" is not supported; supported: exact, interpolated'):
        sx.simulate(hahn, signal=signal, t_end=0.5, inertia="frozen")


def test_save_load_round_trip_is_exact(circle_run, tmp_path):
    path = circle_run.save(tmp_path / "run.parquet")
    again = sx.Result.load(path)
    import pyarrow as pa
    import pyarrow.parquet as pq

    for f in dataclasses.fields(sx.Result):
        a, b = getattr(circle_run, f.name), getattr(again, f.name)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype == np.float64 and a.shape == b.shape, f.name
            assert a.tobytes() == b.tobytes(), f.name  # bit-identical
        else:
            assert a == b, f.name
    assert again.config == circle_run.config
    # the run's versions; the file's metadata adds the pyarrow that wrote it
    assert set(again.versions) == {"servohex", "numpy", "python"}
    written = json.loads(pq.read_schema(path).metadata[b"servohex.versions"])
    assert written == {**again.versions, "pyarrow": pa.__version__}

    schema = pq.read_schema(path)
    assert b"servohex.config" in schema.metadata and b"servohex.versions" in schema.metadata
    assert schema.field("p_i_0").metadata == {b"unit": b"Pa"} and schema.field("u_0").metadata == {b"unit": b"V"}
    assert set(circle_run.columns()) | set(sx.result.LABELS) == set(schema.names)


def test_round_trip_of_a_failed_run_and_bad_files(hahn, tmp_path):
    r = sx.simulate(hahn, t_end=0.2, decimation=3, raise_on_error=False, **_failing())
    assert r.status == "failed"
    again = sx.Result.load(r.save(tmp_path / "failed.parquet"))
    assert (again.status, again.error, again.error_time) == (r.status, r.error, r.error_time)
    assert again.pose.tobytes() == r.pose.tobytes() and again.options["decimation"] == 3
    with pytest.raises(FileNotFoundError):
        sx.Result.load(tmp_path / "missing.parquet")
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table({"t": [0.0]}), tmp_path / "other.parquet")
    with pytest.raises(sx.FileError, match="not a servohex result"):
        sx.Result.load(tmp_path / "other.parquet")


def test_to_dataframe_or_a_clear_error(circle_run):
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pip install pandas"):
            circle_run.to_dataframe()
    else:
        df = circle_run.to_dataframe()
        assert df.index.name == "t" and len(df) == len(circle_run.t) and "pose_ref_psi" in df.columns
    cols = circle_run.columns()
    np.testing.assert_array_equal(cols["force_5"], circle_run.force[:, 5])


def _failing():
    # a 10 mm jump in z at t = 0.05 s excites dynamics that need steps below the h_min of a
    # Dormand-Prince run: it stops in the sample that starts at 0.05 s
    return {"signal": sx.signals.step(dof=2, height=0.01, time=0.05, ideal=True), "integrator": "dopri5", "h_min": 5e-4, "rtol": 1e-10, "atol": 1e-10}


def test_a_failure_raises_with_the_partial_result(hahn):
    with pytest.raises(sx.SimulationError) as info:
        sx.simulate(hahn, t_end=0.2, **_failing())
    err = info.value
    assert err.time == pytest.approx(0.05)
    assert "t = 0.05 s" in str(err) and "h_min" in str(err)
    partial = err.result
    assert isinstance(partial, sx.Result) and partial.status == "failed"
    assert len(partial.t) == 51 and partial.t[-1] == pytest.approx(0.05)
    assert partial.error == str(err) and partial.error_time == pytest.approx(0.05)
    # or as a value
    r = sx.simulate(hahn, t_end=0.2, raise_on_error=False, **_failing())
    assert r.status == "failed" and r.pose.tobytes() == partial.pose.tobytes()


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"plant": "XXNP"}, ["XXNP", "NMNPLV", "RMNP", "LMLP", "NMHY"]),
        ({"controller": "NOPE"}, ["NOPE", "PD"]),
        ({"integrator": "euler"}, ["rk4", "dopri5"]),
        ({"hydraulic_valve": "pilot"}, ["servovalve", "proportional"]),
        ({"sensors": {"thermometer": {}}}, ["thermometer", "z_dot", "pressure"]),
        ({"plant": "NMHY"}, ["hydraulic"]),
        ({"t_end": -1.0}, ["t_end"]),
        ({"decimation": 0}, ["decimation"]),
        ({"settle": -1.0}, ["settle = -1 s", ">= 0"]),
    ],
)
def test_bad_names_and_options_list_what_is_supported(hahn, kwargs, words):
    with pytest.raises(sx.ArgumentError) as info:
        sx.simulate(hahn, signal=sx.signals.step(), raise_on_error=False, **kwargs)
    for word in words:
        assert word in str(info.value)
    assert "PD" in sx.simulation.controllers() and "NMNPLV" in sx.simulation.plants()


def test_sensor_noise_is_seeded(hahn):
    def run(seed):
        return sx.simulate(hahn, signal=sx.signals.step(), t_end=0.1, sensors={"z": {"noise": 1e-4}}, sensor_seed=seed)

    a, b, c = run(3), run(3), run(4)
    ideal = sx.simulate(hahn, signal=sx.signals.step(), t_end=0.1)
    assert a.u.tobytes() == b.u.tobytes()
    assert not np.array_equal(a.u, c.u) and not np.array_equal(a.u, ideal.u)
    assert a.options["sensors"] == {"z": {"noise": 1e-4, "quantum": 0.0, "hold": 1}}


def test_simulate_many_runs_in_order_and_equals_single_runs(hahn):
    heavy = hahn.replace({"payload.mass": 35.0})
    circle = sx.signals.circle(turns=0.5, ramp=0.5)
    runs = [{"config": hahn}, {"config": heavy}, {"config": hahn, "signal": sx.signals.step(), "t_end": 0.3}]
    results = sx.simulate_many(runs, signal=circle, t_end=0.4)
    assert [len(r.t) for r in results] == [401, 401, 301]
    assert results[2].signal["kind"] == "step"
    for run, r in zip(runs, results, strict=True):
        kwargs = {"signal": circle, "t_end": 0.4, **run}
        single = sx.simulate(kwargs.pop("config"), **kwargs)
        assert single.pose.tobytes() == r.pose.tobytes() and single.u.tobytes() == r.u.tobytes()
    assert not np.array_equal(results[0].pose, results[1].pose)
    # a failing run: raised with all results attached, or returned as a value
    runs.append({"config": hahn, **_failing(), "t_end": 0.2})
    with pytest.raises(sx.SimulationError) as info:
        sx.simulate_many(runs, signal=circle, t_end=0.4)
    assert len(info.value.results) == 4 and info.value.result is info.value.results[3]
    statuses = [r.status for r in sx.simulate_many(runs, signal=circle, t_end=0.4, raise_on_error=False)]
    assert statuses == ["completed", "completed", "completed", "failed"]
    # names are checked before anything runs
    with pytest.raises(sx.ArgumentError, match="controller"):
        sx.simulate_many([{"config": hahn}, {"config": hahn, "controller": "NOPE"}], signal=circle)
    with pytest.raises(sx.ArgumentError, match="unknown simulate"):
        sx.simulate_many([{"config": hahn, "signal": circle, "tend": 1.0}])


# largest translational error (m) on the first 1.5 s of the circle (approach and ramp-in),
# measured: MS and FL-RMNP, which model the actuators, stay within 0.22 mm, CF-RM (the
# mechanics only) ten times more; ±1 % of each
CIRCLE_ERROR = {"MS": 0.13997e-3, "CF-RM": 2.1655e-3, "FL-RMNP": 0.21326e-3}


@pytest.mark.parametrize("controller", list(CIRCLE_ERROR))
def test_model_based_controllers_run_by_paper_name(hahn, controller):
    signal = sx.signals.circle(turns=1.0)
    r = sx.simulate(hahn, signal=signal, controller=controller, t_end=1.5)
    assert r.controller == controller and r.status == "completed"
    error = np.abs(r.pose_error[:, :3]).max()
    assert error == pytest.approx(CIRCLE_ERROR[controller], rel=0.01)
    # the name in any case is the same controller: the same run to the bit
    again = sx.simulate(hahn, signal=signal, controller=controller.lower(), t_end=1.5)
    assert again.controller == controller and again.pose.tobytes() == r.pose.tobytes()


def test_pose_from_forward_kinematics_matches_the_direct_measurement(hahn):
    circle = sx.signals.circle(turns=1.0)
    direct = sx.simulate(hahn, signal=circle, controller="CF-RM", t_end=1.0)
    from_fk = sx.simulate(hahn, signal=circle, controller="CF-RM", t_end=1.0, pose_from_fk=True)
    # FK of ideal leg sensors reproduces the pose to its 1e-12 m tolerance, and so the runs
    # agree within it (measured 6e-14 m)
    assert not np.array_equal(direct.pose, from_fk.pose)
    assert np.abs(direct.pose - from_fk.pose).max() < 1e-12
