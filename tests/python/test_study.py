"""Studies: the spec and its named errors, the designs, the runs as plain data, the local
executor with its catalogue (one Parquet row per run, resume, SQL), the metrics and the
figures, and the command line."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import servohex as sx
from servohex import study
from servohex.quality import step_metrics
from servohex.study import Catalogue, SpecError, designs, metrics, plots, runs, spec as specs

BASE = {"base": "hahn-map", "controller": "PD", "signal": "circle", "t_end": 0.2, "metrics": ["q_x", "q_xdd", "max:p_i", "end_stop_events"]}


def spec_of(**fields):
    return {**BASE, **fields}


# --- the spec ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("fields", "field", "says"),
    [
        ({"desing": "grid"}, "desing", "not a study field"),
        ({"base": "no-such-preset"}, "base", "a preset name"),
        ({"controller": "PDX"}, "controller", "one of PD"),
        ({"signal": "square"}, "signal", "one of earthquake"),
        ({"signal_params": {"radius2": 1.0}}, "signal_params.radius2", "a parameter of signals.circle"),
        ({"options": {"t_end": 1.0}}, "options.t_end", "other than"),
        ({"design": "lhs"}, "samples", "the number of points"),
        ({"metrics": ["q_x", "max:pressure"]}, "metrics[1]", "max:<series>"),
        ({"factors": [{"key": "payload.mas", "levels": [1.0]}]}, "factors[0].key", "a dotted key"),
        ({"factors": [{"key": "payload.mass", "range": [10.0, 30.0]}]}, "factors[0].points", "grid design"),
        ({"factors": [{"key": "payload.mass", "range": [30.0, 10.0], "points": 2}]}, "factors[0].range", "lo < hi"),
        ({"factors": [{"key": "payload.mass", "levels": [1.0], "range": [1.0, 2.0]}]}, "factors[0]", "exactly one of levels"),
        ({"factors": [{"key": "controller", "levels": ["PD", "RATE"]}]}, "factors[0].levels[1]", "one of PD"),
        ({"factors": [{"key": "controller", "range": [0.0, 1.0]}]}, "factors[0].range", "the controller is a name"),
        ({"factors": [{"key": "payload.mass", "levels": [1.0, 1.0]}]}, "factors[0].levels", "each level once"),
        ({"estimates": "all"}, "estimates", "a sampled design"),
        ({"design": "lhs", "samples": 2, "estimates": ["payload.inertia"]}, "estimates", "marks 'estimate:'"),
        (
            {"factors": [{"key": "control.pd.kp", "levels": list(range(1, 11))}, {"key": "control.pd.kd", "levels": list(range(1, 20001))}]},
            "factors",
            "at most",
        ),
    ],
)
def test_a_bad_spec_is_refused_naming_its_field(fields, field, says):
    with pytest.raises(SpecError) as err:
        specs.parse(spec_of(**fields))
    assert err.value.field == field
    assert says in str(err.value)


def test_a_run_the_config_rejects_is_refused_before_anything_runs(tmp_path):
    bad = spec_of(factors=[{"key": "pneumatic.supply_pressure", "levels": [6e5, 3e6]}])
    with pytest.raises(SpecError, match=r"run 1 \(pneumatic.supply_pressure = 3000000.0\).*pneumatic.supply_pressure") as err:
        study.run(bad, tmp_path / "s")
    assert err.value.field == "pneumatic.supply_pressure"
    assert not (tmp_path / "s").exists()


def test_a_spec_file_and_its_dict_are_the_same(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text('base = "hahn-map"\nsignal = "circle"\nt_end = 0.2\n[[factors]]\nkey = "payload.mass"\nlevels = [10.0, 20.0]\n')
    from_file = specs.load(path)
    from_dict = specs.parse({"base": "hahn-map", "signal": "circle", "t_end": 0.2, "factors": [{"key": "payload.mass", "levels": [10.0, 20.0]}]})
    assert from_file == from_dict


def test_estimates_become_continuous_factors_with_the_preset_ranges():
    s = specs.parse(spec_of(design="lhs", samples=4, estimates="all"))
    by_key = {f.key: f for f in s.factors}
    assert by_key["pneumatic.valve.natural_frequency"].range == (377.0, 785.0)
    assert by_key["friction.coulomb"].range == (20.0, 60.0)
    assert not any(k.startswith("control.") for k in by_key)


# --- designs ---------------------------------------------------------------------------------


def test_grid_crosses_every_level_in_factor_order():
    s = specs.parse(spec_of(factors=[{"key": "control.pd.kp", "levels": [5.0, 10.0]}, {"key": "payload.mass", "range": [10.0, 30.0], "points": 3}]))
    points = designs.points(s)
    assert [(p["control.pd.kp"], p["payload.mass"]) for p in points] == [(a, b) for a in (5.0, 10.0) for b in (10.0, 20.0, 30.0)]


@pytest.mark.parametrize("design", ["random", "lhs", "sobol"])
def test_sampled_designs_fill_the_ranges_and_cross_the_levels(design):
    s = specs.parse(
        spec_of(
            design=design,
            samples=16,
            seed=3,
            factors=[
                {"key": "payload.mass", "range": [10.0, 30.0]},
                {"key": "pneumatic.valve.natural_frequency", "range": [300.0, 900.0], "scale": "log"},
                {"key": "controller", "levels": ["PD", "MS"]},
            ],
        )
    )
    points = designs.points(s)
    assert len(points) == 32 == specs.planned_count(s)
    mass = np.array([p["payload.mass"] for p in points[::2]])
    assert mass.min() >= 10.0 and mass.max() <= 30.0
    # every sampled machine meets both controllers
    assert all(points[k]["payload.mass"] == points[k + 1]["payload.mass"] and points[k]["controller"] != points[k + 1]["controller"] for k in range(0, 32, 2))
    if design == "lhs":
        # one point in each of the 16 strata of each range
        strata = np.floor((mass - 10.0) / 20.0 * 16).astype(int)
        assert sorted(strata) == list(range(16))
    assert designs.points(s) == points  # same seed, same points


def test_a_normal_factor_is_sampled_truncated_to_its_range():
    factor = {"key": "payload.mass", "range": [14.0, 26.0], "scale": "normal", "mean": 19.0, "sd": 2.0}
    s = specs.parse(spec_of(design="lhs", samples=2000, factors=[factor]))
    values = np.array([p["payload.mass"] for p in designs.points(s)])
    assert values.min() >= 14.0 and values.max() <= 26.0
    # the truncation at -2.5 sigma and +3.5 sigma moves the mean by +0.034 and the sd by -2.4 %
    assert values.mean() == pytest.approx(19.0335, abs=0.005)
    assert values.std() == pytest.approx(1.952, rel=0.005)
    for fields, field in [
        ({"sd": 0.0}, "factors[0].sd"),
        ({"mean": 30.0}, "factors[0].mean"),
        ({"scale": "lin", "sd": 1.0}, "factors[0]"),
    ]:
        with pytest.raises(SpecError) as err:
            specs.parse(spec_of(design="lhs", samples=2, factors=[{**factor, **fields}]))
        assert err.value.field == field
    with pytest.raises(SpecError, match="a normal factor is sampled"):
        specs.parse(spec_of(factors=[{**factor, "points": 3}]))


def test_relative_factors_multiply_the_base_and_move_the_scaled_keys():
    cfg = sx.load("hahn-map").to_dict()
    s = specs.parse(spec_of(factors=[{"key": "payload.mass", "levels": [0.8, 1.2], "relative": True, "scaled": ["payload.inertia"]}]))
    entries = runs.plan(s)
    light = sx.Config.from_toml(entries[0].config_toml).to_dict()["payload"]
    assert light["mass"] == pytest.approx(0.8 * cfg["payload"]["mass"])
    assert np.allclose(light["inertia"], 0.8 * np.asarray(cfg["payload"]["inertia"]))
    assert entries[0].factors == {"payload.mass": 0.8}


def test_entries_are_plain_data_and_their_ids_follow_what_they_run():
    s = specs.parse(spec_of(factors=[{"key": "control.pd.kp", "levels": [5.0, 10.0]}]))
    a, b = runs.plan(s)
    assert json.loads(json.dumps(a.to_dict())) == a.to_dict()
    assert runs.RunEntry.from_dict(a.to_dict()) == a
    assert a.run_id.startswith("000000-") and b.run_id.startswith("000001-")
    assert runs.plan(s)[0].run_id == a.run_id
    other = specs.parse(spec_of(t_end=0.3, factors=[{"key": "control.pd.kp", "levels": [5.0, 10.0]}]))
    assert runs.plan(other)[0].run_id != a.run_id


# --- model errors: the machine and the model the controllers are designed on -------------------


def test_a_model_error_factor_moves_the_machine_and_leaves_the_design_at_the_base():
    payload = {"key": "payload.mass", "levels": [1.0, 1.4], "relative": True, "scaled": ["payload.inertia"]}
    s = specs.parse(spec_of(controller="CF-RM", factors=[{**payload, "model_error": True}, {"key": "control.cf.pressure_pole", "levels": [-200.0]}]))
    nominal, heavy = runs.plan(s)
    base = sx.load("hahn-map").to_dict()["payload"]["mass"]
    assert sx.Config.from_toml(heavy.config_toml).to_dict()["payload"]["mass"] == pytest.approx(1.4 * base)
    assert sx.Config.from_toml(heavy.design_toml).to_dict()["payload"]["mass"] == pytest.approx(base)
    assert sx.Config.from_toml(nominal.design_toml).to_dict() == sx.Config.from_toml(nominal.config_toml).to_dict()
    # a factor that is not a model error reaches the design too
    assert sx.Config.from_toml(heavy.design_toml).to_dict()["control"]["cf"]["pressure_pole"] == -200.0
    assert runs.RunEntry.from_dict(heavy.to_dict()) == heavy
    # without model errors the design is the run's config, and the ids are those of before
    plain = runs.plan(specs.parse(spec_of(controller="CF-RM", factors=[payload, {"key": "control.cf.pressure_pole", "levels": [-200.0]}])))
    assert all(e.design_toml is None for e in plain)
    assert plain[1].run_id != heavy.run_id
    # designed_on = "base": every config factor is a model error
    every = runs.plan(specs.parse(spec_of(controller="CF-RM", designed_on="base", factors=[payload])))
    assert sx.Config.from_toml(every[1].design_toml).to_dict() == sx.load("hahn-map").to_dict()


def test_a_model_error_costs_the_model_based_controller_tracking_and_the_row_is_simulate_with_design(tmp_path):
    s = spec_of(controller="CF-RM", t_end=3.0, factors=[{"key": "payload.mass", "levels": [1.4], "relative": True, "model_error": True}])
    study.run(s, tmp_path / "s")
    (row,) = Catalogue(tmp_path / "s").rows()
    nominal = sx.load("hahn-map")
    heavy = nominal.replace({"payload.mass": 1.4 * nominal.to_dict()["payload"]["mass"]})
    told = sx.quality(sx.simulate(heavy, controller="CF-RM", signal=sx.signals.circle(home=heavy), t_end=3.0)).q_x
    untold = sx.simulate(heavy, controller="CF-RM", design=nominal, signal=sx.signals.circle(home=heavy), t_end=3.0)
    assert row["q_x"] == sx.quality(untold).q_x
    assert row["q_x"] < 0.97 * told  # CF-RM compensates 20 kg of payload, the machine carries 28 kg
    assert sx.Config.from_toml(untold.options["design_toml"]).to_dict() == nominal.to_dict()


def test_a_design_config_is_refused_for_a_controller_object_and_another_kind_of_machine():
    nominal = sx.load("hahn-map")

    @sx.controller(sensors=("z",))
    def zero(t, m, r):
        return np.zeros(6)

    with pytest.raises(sx.ArgumentError, match="design config applies to the named controllers"):
        sx.simulate(nominal, controller=zero, design=nominal, signal=sx.signals.circle(), t_end=0.01)
    with pytest.raises(sx.ArgumentError, match="actuator medium"):
        sx.simulate(nominal, controller="PD", design="nanua-hydraulic", signal=sx.signals.circle(), t_end=0.01)
    with pytest.raises(SpecError, match="model error is a config value"):
        specs.parse(spec_of(factors=[{"key": "controller", "levels": ["PD"], "model_error": True}]))
    with pytest.raises(SpecError, match="one of machine, base"):
        specs.parse(spec_of(designed_on="plant"))


# --- running, the catalogue, resuming ---------------------------------------------------------


def test_a_study_writes_one_row_per_run_equal_to_simulate_and_resumes(tmp_path):
    s = spec_of(factors=[{"key": "control.pd.kp", "levels": [5.0, 20.0]}, {"key": "controller", "levels": ["PD", "MS"]}])
    seen = []
    first = study.run(s, tmp_path / "s", batch=2, progress=seen.append)
    assert (first.planned, first.ran, first.loaded, first.failed) == (4, 4, 0, 0)
    assert [p.done for p in seen] == [0, 1, 2, 3, 4]
    assert seen[-1].eta == 0.0 and seen[-1].rate > 0
    rows = Catalogue(tmp_path / "s").rows()
    assert [(r["control.pd.kp"], r["controller"]) for r in rows] == [(5.0, "PD"), (5.0, "MS"), (20.0, "PD"), (20.0, "MS")]
    # each row is the run simulate() makes of the same arguments
    cfg = sx.load("hahn-map").replace({"control.pd.kp": 20.0})
    direct = sx.simulate(cfg, controller="PD", signal=sx.signals.circle(home=cfg), t_end=0.2)
    assert rows[2]["q_x"] == sx.quality(direct).q_x
    assert rows[2]["max_p_i"] == float(np.abs(direct.p_i).max())
    assert rows[2]["status"] == "completed" and rows[2]["servohex"] == sx.__version__
    # a lost row runs again, the others are kept
    (tmp_path / "s" / "catalogue" / f"{rows[1]['run_id']}.parquet").unlink()
    again = study.run(s, tmp_path / "s")
    assert (again.ran, again.loaded) == (1, 3)
    assert [r["q_x"] for r in Catalogue(tmp_path / "s").rows()] == [r["q_x"] for r in rows]
    # another spec into the same folder is refused
    with pytest.raises(sx.ArgumentError, match="holds another study"):
        study.run(spec_of(t_end=0.3), tmp_path / "s")


def test_a_finished_study_is_compacted_and_reads_back_the_same(tmp_path, monkeypatch):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from servohex.study import runner

    s = spec_of(factors=[{"key": "control.pd.kp", "levels": [5.0, 10.0, 20.0, 40.0]}])
    study.run(s, tmp_path / "loose")
    loose = Catalogue(tmp_path / "loose")
    assert len(loose.row_files()) == 4 and not loose.parts()  # below COMPACT_FILES
    monkeypatch.setattr(runner, "COMPACT_FILES", 3)
    study.run(s, tmp_path / "s")
    cat = Catalogue(tmp_path / "s")
    assert not cat.row_files() and len(cat.parts()) == 1
    keep = ["run_id", "control.pd.kp", "q_x", "status"]
    assert [{k: r[k] for k in keep} for r in cat.rows()] == [{k: r[k] for k in keep} for r in loose.rows()]
    assert cat.done() == loose.done()
    # DuckDB adds in the order its threads read the files: the sum agrees to rounding, not to the bit
    (n_part, sum_part), (n_loose, sum_loose) = (c.query("SELECT count(*), sum(q_x) FROM runs")[1][0] for c in (cat, loose))
    assert n_part == n_loose == 4 and sum_part == pytest.approx(sum_loose, rel=1e-14)
    again = study.run(s, tmp_path / "s")
    assert (again.ran, again.loaded) == (0, 4)
    # a row file beside the part that holds the same run (a crash between writing the part and
    # removing the files, or a run recorded again) is that run's row, read once
    first = cat.rows()[0]
    path = cat.rows_folder / f"{first['run_id']}.parquet"
    pq.write_table(pa.Table.from_pylist([{**first, "q_x": -1.0}]), path)
    assert cat.rows()[0]["q_x"] == -1.0 and len(cat.rows()) == 4
    assert cat.query("SELECT count(*), min(q_x) FROM runs")[1] == [(4, -1.0)]
    # compacting again merges the part and the file
    assert cat.compact() is not None and len(cat.parts()) == 1 and not cat.row_files()
    assert cat.rows()[0]["q_x"] == -1.0 and len(cat.rows()) == 4


def test_failed_and_rejected_runs_are_rows_with_their_error(tmp_path):
    # friction smoothed over 10 µm/s instead of 1 mm/s is a hundred times steeper at rest: the
    # adaptive step falls below its floor in the first sample; FORCE cannot run on a pneumatic
    # config
    levels = [1e-3, 1e-5]
    s = spec_of(t_end=0.5, options={"integrator": "dopri5", "h_min": 1e-5}, factors=[{"key": "friction.smoothing_velocity", "levels": levels}])
    out = study.run(s, tmp_path / "s")
    rows = Catalogue(tmp_path / "s").rows()
    assert out.failed == sum(r["status"] != "completed" for r in rows)
    assert [r["status"] for r in rows] == ["completed", "failed"]
    assert "step-size underflow" in rows[1]["error"] and "h_min" in rows[1]["error"]
    assert rows[1]["t_reached"] < 0.5 and out.failed == 1
    entry = runs.plan(specs.parse(spec_of()))[0].to_dict() | {"controller": "FORCE"}
    [rejected] = runs.execute([entry], ["q_x"])
    assert rejected.row["status"] == "error" and "FORCE" in rejected.row["error"] and math.isnan(rejected.row["q_x"])
    # the adaptive integrator and a refused run have no RK4 substeps
    assert all(math.isnan(r["substeps"]) for r in rows) and math.isnan(rejected.row["substeps"])


def test_a_row_records_the_substeps_its_run_took(tmp_path):
    # the preset's 2 substeps, raised by its step_check where the friction at rest needs more
    s = spec_of(t_end=0.05, factors=[{"key": "friction.static_force", "levels": [45.0, 90.0]}])
    study.run(s, tmp_path / "s")
    assert [r["substeps"] for r in Catalogue(tmp_path / "s").rows()] == [2.0, 4.0]


def test_kept_results_are_saved_decimated(tmp_path):
    s = spec_of(keep="results", decimation=10, factors=[{"key": "control.pd.kp", "levels": [5.0]}])
    study.run(s, tmp_path / "s")
    [row] = Catalogue(tmp_path / "s").rows()
    kept = sx.Result.load(tmp_path / "s" / "results" / f"{row['run_id']}.parquet")
    assert len(kept.t) == 21 and kept.t[1] == pytest.approx(0.01)


def test_sql_on_the_catalogue(tmp_path):
    pytest.importorskip("duckdb")
    s = spec_of(factors=[{"key": "controller", "levels": ["PD", "MS"]}])
    study.run(s, tmp_path / "s")
    names, rows = Catalogue(tmp_path / "s").query("SELECT controller, q_x FROM runs ORDER BY q_x DESC")
    assert names == ["controller", "q_x"]
    by = {r["controller"]: r["q_x"] for r in Catalogue(tmp_path / "s").rows()}
    assert rows == sorted(by.items(), key=lambda kv: -kv[1])
    with pytest.raises(sx.ArgumentError, match="query"):
        Catalogue(tmp_path / "s").query("SELECT nope FROM runs")


# --- metrics and figures ----------------------------------------------------------------------


def test_step_metrics_of_a_step_run():
    cfg = sx.load("hahn-map")
    r = sx.simulate(cfg, controller="PD", signal=sx.signals.step(home=cfg), t_end=0.6)
    m = metrics.compute(r, ["reach_final_time", "overshoot", "step_swing", "q_x"])
    expected = step_metrics(r, band=0.02)
    assert expected.reach_final_time is not None
    assert (m["reach_final_time"], m["overshoot"]) == (expected.reach_final_time, expected.overshoot)
    assert m["q_x"] == sx.quality(r).q_x
    assert m["step_swing"] == float(np.ptp(r.pose[r.t >= r.t[-1] - 0.1, 2]))
    # a circle has no step: its step metrics are NaN
    circle = sx.simulate(cfg, controller="PD", signal=sx.signals.circle(), t_end=0.1)
    assert math.isnan(metrics.compute(circle, ["overshoot"])["overshoot"])


def test_plots_of_a_study(tmp_path):
    s = spec_of(
        design="lhs",
        samples=4,
        factors=[
            {"key": "payload.mass", "range": [10.0, 30.0]},
            {"key": "friction.viscous", "range": [5.0, 50.0]},
            {"key": "controller", "levels": ["PD", "MS"]},
        ],
    )
    study.run(s, tmp_path / "s")
    paths = plots.plot_study(tmp_path / "s")
    assert [p.name for p in paths] == ["main_effects.png", "interactions.png", "surface.png", "distribution_controller.png"]
    assert all(p.stat().st_size > 5000 for p in paths)
    with pytest.raises(sx.ArgumentError, match="not a column"):
        plots.plot_study(tmp_path / "s", metric="nope")


def test_the_command_line(tmp_path):
    spec = tmp_path / "study.toml"
    spec.write_text('base = "hahn-map"\ncontroller = "PD"\nsignal = "circle"\nt_end = 0.2\n[[factors]]\nkey = "control.pd.kp"\nlevels = [5.0, 10.0]\n')
    run = [sys.executable, "-m", "servohex", "study"]
    done = subprocess.run([*run, "run", str(spec), "--out", str(tmp_path / "s")], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert "2 runs: 2 run now, 0 found finished, 0 failed" in done.stdout + done.stderr
    q = subprocess.run(
        [*run, "query", str(tmp_path / "s"), 'SELECT "control.pd.kp" AS kp FROM runs ORDER BY 1', "--csv"], capture_output=True, text=True, check=False
    )
    assert q.returncode == 0, q.stderr
    assert q.stdout.split() == ["kp", "5.0", "10.0"]
    bad = subprocess.run([*run, "query", str(tmp_path / "nothing"), "SELECT 1"], capture_output=True, text=True, check=False)
    assert bad.returncode == 1 and bad.stderr.count("\n") == 1 and "holds no study" in bad.stderr


def test_ctrl_c_keeps_the_finished_runs_and_the_same_command_finishes(tmp_path, ctrl_c):
    import signal
    import time

    spec = tmp_path / "study.toml"
    spec.write_text(
        'base = "hahn-map"\ncontroller = "FL-RMNP"\nsignal = "earthquake"\nt_end = 3.0\n[[factors]]\nkey = "payload.mass"\nrange = [10.0, 40.0]\npoints = 12\n'
    )
    command = [sys.executable, "-m", "servohex", "study", "run", str(spec), "--out", str(tmp_path / "s"), "--batch", "2"]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rows = tmp_path / "s" / "catalogue"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(list(rows.glob("0*.parquet")) if rows.is_dir() else []) < 2:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    saved = len(Catalogue(tmp_path / "s").done())
    assert 2 <= saved < 12
    assert f"{saved} runs saved" in err and "to finish: servohex study run" in err
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert f"12 runs: {12 - saved} run now, {saved} found finished" in done.stdout + done.stderr
