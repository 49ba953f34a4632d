"""Tuning: the core's table of tunable parameters as Python sees it, objectives and
constraints, Optuna TPE through the study executor with its trials in the catalogue, resume,
the best design as a config fragment, and ``servohex tune``."""

import math
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import servohex as sx
from servohex.study import Catalogue, SpecError, tunables as tun

optuna = pytest.importorskip("optuna")
from servohex.study import tuning  # noqa: E402


def test_every_builtin_controller_declares_tunable_parameters_inside_the_config_ranges():
    from servohex.reproduce import HAHN_CONTROLLERS, NANUA_CONTROLLERS

    # the built-in ones (a plugin another test loaded into this process declares none)
    builtin = [*HAHN_CONTROLLERS, *(name for name, _ in NANUA_CONTROLLERS)]
    assert set(builtin) <= set(sx.controllers()) and len(builtin) == 13
    for name in builtin:
        params = tun.tunable(name)
        assert params, name
        hosting = sx.load("nanua-hydraulic" if name in ("RATE", "FORCE", "FORCE-FF") else "hahn-map")
        for p in params:
            assert p.lo < p.hi and p.scale in ("lin", "log") and p.kind in ("value", "factor", "switch")
            for end in (p.lo, p.hi):
                tun.apply(hosting, params, {p.name: end})  # validated by the core: raises if outside
    assert [p.name for p in tun.tunable("pd")] == ["control.pd.kp", "control.pd.kd"]
    with pytest.raises(sx.ArgumentError, match="not registered"):
        tun.tunable("NOPE")


def test_factors_scale_rows_and_columns_and_multiply():
    cfg = sx.load("hahn-map")
    params = tun.tunable("FL-RMNP")
    base = np.asarray(cfg.to_dict()["control"]["fl"]["poles"])
    tuned = tun.apply(cfg, params, {"control.fl.poles:scale_theta": 2.0, "control.fl.poles:scale_0": 0.5, "control.fl.measured_acceleration": False})
    fl = tuned.to_dict()["control"]["fl"]
    expected = base.copy()
    expected[4] *= 2.0
    expected[:, 0] *= 0.5
    assert np.array_equal(fl["poles"], expected) and fl["measured_acceleration"] is False
    assert tun.apply(cfg, params, tun.design_values(cfg, params)) == cfg
    fragment = tun.fragment(cfg, params, {"control.fl.poles:scale_theta": 2.0, "control.fl.poles:scale_0": 0.5}, comment=["why"])
    assert fragment.startswith("# why\n")
    assert cfg.replace(tomllib.loads(fragment)) == tun.apply(cfg, params, {"control.fl.poles:scale_theta": 2.0, "control.fl.poles:scale_0": 0.5})
    with pytest.raises(sx.ArgumentError, match="not a tunable parameter"):
        tun.apply(cfg, params, {"control.pd.kp": 3.0})


@pytest.mark.parametrize(
    ("expression", "constraints", "says"),
    [
        ("q_x +", (), "an expression of"),
        ("q_y", (), "neither a metric"),
        ("__import__('os')", (), "calls of"),
        ("q_x >= 1", (), "not a comparison"),
        ("q_x", ("q_xdd",), "a comparison"),
        ("q_x", ("1 < q_xdd < 2",), "a comparison"),
    ],
)
def test_bad_objectives_are_named(expression, constraints, says):
    with pytest.raises(SpecError, match=says):
        tuning.Objective.parse(expression, constraints=constraints)


def test_objective_and_constraints_evaluate():
    o = tuning.Objective.parse("sqrt(q_x*q_xdd) - max_p_i/1e6", constraints=["q_xdd >= 0.02", "overshoot <= 5"])
    assert set(o.metrics) == {"q_x", "q_xdd", "max:p_i", "overshoot"}
    m = {"q_x": 100.0, "q_xdd": 0.01, "max:p_i": 7e5, "overshoot": 8.0}
    assert o.value(m) == pytest.approx(1.0 - 0.7)
    assert o.violations(m) == pytest.approx([0.01, 3.0])
    assert math.isnan(o.value({**m, "q_x": -1.0}))


def test_tuning_keeps_every_trial_resumes_and_writes_the_best(tmp_path):
    run = {"controller": "PD", "signal": "circle", "t_end": 0.3, "objective": "q_x", "out": tmp_path / "t", "batch": 2}
    first = tuning.tune("hahn-map", budget=4, **run)
    assert (first.trials, first.ran) == (4, 4)
    rows = Catalogue(tmp_path / "t").rows()
    assert sorted(r["trial"] for r in rows) == [0, 1, 2, 3]
    # trial 0 is the preset's own design, and its row is the run simulate() makes
    design = next(r for r in rows if r["trial"] == 0)
    assert (design["control.pd.kp"], design["control.pd.kd"]) == (10.0, 3.0)
    preset = sx.simulate("hahn-map", controller="PD", signal=sx.signals.circle(), t_end=0.3)
    assert design["objective"] == sx.quality(preset).q_x
    assert first.best["objective"] == max(r["objective"] for r in rows) >= design["objective"]
    params = tun.tunable("PD")
    assert all(p.lo <= r[p.name] <= p.hi for r in rows for p in params)
    best = sx.load("hahn-map").replace(tomllib.loads(first.fragment_path.read_text()))
    assert best == first.config and best.to_dict()["control"]["pd"]["kp"] == first.best["control.pd.kp"]
    # the same call with a larger budget runs only the new trials
    more = tuning.tune("hahn-map", budget=6, **run)
    assert (more.trials, more.ran) == (6, 2)
    assert more.best["objective"] >= first.best["objective"]


def test_constraints_exclude_infeasible_trials_and_negative_log_ranges_are_searched(tmp_path):
    tuning.tune(
        "hahn-map",
        controller="CF-RM",
        signal="circle",
        t_end=0.2,
        budget=4,
        parameters=["control.cf.pressure_pole"],
        objective="q_x",
        constraints=["q_xdd >= 0.0"],
        out=tmp_path / "t",
    )
    rows = Catalogue(tmp_path / "t").rows()
    assert all(-600.0 <= r["control.cf.pressure_pole"] <= -50.0 for r in rows)
    assert all(r["feasible"] and r["violation_0"] <= 0 for r in rows)
    none = tuning.tune("hahn-map", controller="PD", signal="circle", t_end=0.2, budget=2, constraints=["q_x <= 0"], out=tmp_path / "u")
    assert none.best is None and none.fragment_path is None and not (tmp_path / "u" / "best.toml").exists()
    assert none.config == sx.load("hahn-map")


def test_servohex_tune(tmp_path):
    cmd = [sys.executable, "-m", "servohex", "tune", "--controller", "PD", "--signal", "circle", "--t-end", "0.2", "--budget", "3"]
    done = subprocess.run([*cmd, "--objective", "q_x", "--out", str(tmp_path / "t")], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert "3 trials (3 run now)" in done.stdout and (tmp_path / "t" / "best.toml").is_file()
    bad = subprocess.run([*cmd, "--objective", "q_y", "--out", str(tmp_path / "u")], capture_output=True, text=True, check=False)
    assert bad.returncode == 1 and "neither a metric" in bad.stderr and bad.stderr.count("\n") == 1


def test_fair_reproductions_tune_every_controller_with_the_same_budget(tmp_path):
    import csv

    from servohex import reproduce

    study = reproduce.hahn2005(tmp_path / "h", signals=["circle"], controllers=["PD", "MS"], t_end=0.3, fair=reproduce.Fair(budget=3))
    with (tmp_path / "h" / "fair.csv").open() as f:
        fair = list(csv.DictReader(f))
    assert [(r["signal"], r["controller"]) for r in fair] == [("circle", "PD"), ("circle", "MS")]
    main = {r["controller"]: r for r in study.rows}
    for r in fair:
        # the preset design is trial 0 of each tuning: the run of the main table
        assert float(r["preset_q_x"]) == main[r["controller"]]["q_x"]
        assert float(r["tuned_objective"]) >= float(r["preset_objective"])
        assert len(Catalogue(tmp_path / "h" / "fair" / "circle" / r["controller"]).done()) == 3
    assert sorted(int(r["tuned_rank"]) for r in fair) == [1, 2]
    nanua = reproduce.nanua(tmp_path / "n", t_end=0.3, settle=0.5, fair=reproduce.nanua_fair(1), valve_frequencies=(1571.0,))
    with (tmp_path / "n" / "fair.csv").open() as f:
        rows = {(r["signal"], r["controller"]): r for r in csv.DictReader(f)}
    assert set(rows) == {("step", "RATE"), ("step@1571", "FORCE"), ("step@1571", "FORCE-FF")}
    reach = {r["controller"]: r["reach_final_time"] for r in nanua.rows}
    # FORCE has settled within 2 % of the step by 0.3 s and is ranked by its reach time; RATE still moves
    force = rows[("step@1571", "FORCE")]
    assert float(force["preset_objective"]) == reach["FORCE"] and float(force["preset_step_swing"]) <= 0.02 * 0.002
    assert (force["preset_rank"], rows[("step@1571", "FORCE-FF")]["preset_rank"]) == ("1", "2")
    rate = rows[("step", "RATE")]
    assert float(rate["preset_step_swing"]) > 0.02 * 0.002 and rate["best"] == "no feasible trial" and rate["preset_rank"] == "0"
