"""sx.bench and `servohex bench`: every figure measured, finite and in its unit, and the
check of the controllers' cost order (a reported measurement, never a pass/fail of a test)."""

import dataclasses
import json
import math

import numpy as np
import pytest

import servohex as sx
from servohex.bench import SETTINGS, BenchRow, bench, cost_order
from servohex.cli import main


def test_bench_measures_every_group_with_finite_positive_figures():
    rows = bench(repeat=1, batch=200, sim_seconds=0.2, controllers=["PD", "CF-RM"])
    groups = {r.group for r in rows}
    assert groups == {"kinematics", "mechanics", "simulation", "controller step"}
    for r in rows:
        assert math.isfinite(r.median) and 0 < r.low <= r.median <= r.high, r
    # one simulated second of NMNPLV takes far more than one controller step
    sim = next(r for r in rows if r.name.startswith("NMNPLV"))
    step = next(r for r in rows if r.name == "PD")
    assert sim.median > 1000 * step.median


def test_bench_times_every_controller_the_preset_hosts():
    rows = bench(repeat=1, batch=200, sim_seconds=0.2, controllers=None)
    timed = [r.name for r in rows if r.group == "controller step"]
    # Nanua's schemes are not hosted: not listed; then the cost of calling a Python controller
    assert timed == [*sx.controllers("hahn-map"), "Python controller call"]
    assert all(math.isfinite(r.median) for r in rows if r.group == "controller step")


def test_bench_rejects_bad_arguments():
    with pytest.raises(ValueError, match="repeat"):
        bench(repeat=0)
    with pytest.raises(ValueError, match="sim_seconds"):
        bench(sim_seconds=-1.0)


def _step(name, median):
    return BenchRow("controller step", name, median, median, median, None, "in the loop")


def test_cost_order_says_whether_the_steps_grow_with_the_model_content():
    rows = [_step(name, t) for name, t in (("PD", 1e-7), ("MS", 1.5e-7), ("CF-RM", 6e-7), ("FL-RMNP", 1.2e-6))]
    ordered = cost_order(rows)
    assert ordered.holds is True and ordered.measured == "PD 100 ns < MS 150 ns < CF-RM 600 ns < FL-RMNP 1.2 µs"
    assert ordered.line().startswith("controller cost PD < MS < CF-RM < FL-RMNP (Hahn Figs. 6-8, row 13; median CPU time per step): holds (")
    swapped = cost_order([rows[0], _step("MS", 9e-7), *rows[2:]])
    assert swapped.holds is False and swapped.measured == "PD 100 ns < MS 900 ns >= CF-RM 600 ns < FL-RMNP 1.2 µs"
    assert ": does not hold (" in swapped.line()
    # a controller skipped (NaN) or not timed: no verdict; none of them timed: no check
    partial = cost_order([*rows[:2], dataclasses.replace(rows[2], median=math.nan)])
    assert partial.holds is None and partial.measured == "CF-RM, FL-RMNP not timed" and ": not measured (" in partial.line()
    assert cost_order([_step("RATE", 1e-7), BenchRow("kinematics", "PD", 1e-7, 1e-7, 1e-7, None, "")]) is None


def test_bench_command_writes_markdown_and_json_with_the_cost_order(tmp_path):
    four = "PD,MS,CF-RM,FL-RMNP"
    code = main(["bench", "--repeat", "1", "--batch", "200", "--sim-seconds", "0.2", "--controllers", four, "--out", str(tmp_path)])
    assert code == 0
    record = json.loads((tmp_path / "bench.json").read_text())
    assert [r["name"] for r in record["rows"]][-5:] == [*four.split(","), "Python controller call"]
    (check,) = record["checks"]
    assert check["claim"].startswith("controller cost PD < MS < CF-RM < FL-RMNP") and isinstance(check["holds"], bool)
    report = (tmp_path / "bench.md").read_text()
    assert "| controller step | PD |" in report
    assert cost_order([BenchRow(**r) for r in record["rows"]]).line() in report


def test_mujoco_model_of_the_geometry_is_the_nm_mechanism():
    pytest.importorskip("mujoco")
    from servohex.bench import mujoco_model, mujoco_table_acceleration

    platform = sx.Platform(sx.load("hahn-map"))
    model = mujoco_model(platform.geometry())
    # 13 bodies and the world; 6 x (2 hinges + 1 slide) + the table's free joint; 6 ball ties
    assert (model.nbody, model.nv, model.neq) == (14, 24, 6)
    forces = platform.static_leg_forces(platform.home_pose) + np.array([30.0, -20.0, 10.0, 0.0, 40.0, -50.0])
    nm = platform.forward_dynamics(platform.home_pose, np.zeros(6), forces)
    mj = mujoco_table_acceleration(model, forces)
    # the table accelerates by 0.2-5 m/s^2 (rad/s^2); MuJoCo's stiff soft ties leave < 1e-3 of it
    assert np.abs(nm).max() > 1.0
    np.testing.assert_allclose(mj, nm, atol=2e-3)
    with pytest.raises(ValueError, match="UPS legs only"):
        mujoco_model(sx.Platform(sx.load("nanua-hydraulic")).geometry())


def test_bench_peers_reports_every_target_as_a_ratio_of_the_same_run(tmp_path):
    pytest.importorskip("mujoco")
    args = ["bench", "--peers", "--accuracy", "--repeat", "1", "--batch", "200", "--sim-seconds", "0.05", "--many-runs", "2", "--out", str(tmp_path)]
    assert main(args) == 0
    record = json.loads((tmp_path / "bench.json").read_text())
    rows = {r["name"]: r for r in record["rows"]}
    for r in rows.values():
        assert math.isfinite(r["median"]) and 0 < r["low"] <= r["median"] <= r["high"], r
    assert rows["NM forward dynamics"]["target"] == 0.5e-6
    assert rows["NMNPLV + PD, one simulated second"]["target"] == 8e-3
    assert rows["NMHY + FORCE (proportional valve), one simulated second"]["target"] == 15e-3
    ratios = {q["name"]: q for q in record["ratios"]}
    loop = ratios["NMNPLV second / mj_step second"]
    assert loop["target"] == 0.2 and isinstance(loop["met"], bool)
    assert loop["value"] == pytest.approx(rows["NMNPLV + PD, one simulated second"]["median"] / rows["MuJoCo mj_step, one simulated second"]["median"])
    many = ratios["simulate_many runs per second, 2 threads / 1 thread"]
    assert many["target"] == 1.8 and many["at_least"] is True
    report = (tmp_path / "bench.md").read_text()
    assert "| NMNPLV second / mj_step second |" in report
    # every integrator setting on both loops, each loop's first row the reference itself
    accuracy = record["accuracy"]
    assert [a["setting"] for a in accuracy] == 2 * ["Dormand–Prince 1e-10 (reference)", *(name for name, _ in SETTINGS)]
    assert {a["loop"] for a in accuracy} == {"NMNPLV + PD", "NMHY + FORCE"}
    assert [a["deviation"] for a in accuracy if a["setting"].endswith("(reference)")] == [0.0, 0.0]
    rows_of = [a for a in accuracy if not a["setting"].endswith("(reference)")]
    assert all(a["deviation"] > 0 and a["evaluations"] > 0 for a in rows_of if a["refused"] is None)
    # one RK4 step per sample grows the fastest mode at rest on both plants: refused by the core
    assert [a["setting"] for a in rows_of if a["refused"]] == ["RK4 × 1", "RK4 × 1"]
    assert "| NMHY + FORCE | RK4 × 1 | refused: unstable |" in report


def test_peers_rejects_bad_arguments():
    from servohex.bench import peers

    with pytest.raises(ValueError, match="many_runs"):
        peers(many_runs=1)
    with pytest.raises(ValueError, match="sim_seconds"):
        peers(sim_seconds=1e-4)
