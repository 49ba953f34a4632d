"""servohex reproduce: Nanua's step study (the real one, a few seconds) and a shortened
Hahn study through the library."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

import servohex as sx
from servohex import reproduce

STEP_COLUMNS = [
    "controller",
    "valve",
    "status",
    "pre_step_offset",
    "reach_final_time",
    "reach_command_time",
    "overshoot",
    "steady_state_error",
    "final_change",
    "coupling_x",
    "coupling_y",
    "error",
]


def test_reproduce_nanua_writes_the_step_table_and_figure(tmp_path):
    out = tmp_path / "nanua"
    done = subprocess.run(
        [sys.executable, "-m", "servohex.cli", "reproduce", "nanua", "--out", str(out)], capture_output=True, text=True, check=False, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "results", "step.csv", "step.md", "step_responses.png"]
    with (out / "step.csv").open() as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    assert reader.fieldnames == STEP_COLUMNS
    rate = "RATE"
    assert [(r["controller"], r["valve"], r["status"]) for r in rows] == [
        (rate, "servovalve", "completed"),
        ("FORCE", "proportional", "completed"),
        ("FORCE-FF", "proportional", "completed"),
    ]
    by = {r["controller"]: r for r in rows}
    # every scheme settled at the home pose first: the step starts from the loop's rest,
    # RATE above home (the standing error that opens the servovalves against the leakage),
    # FORCE below (the sag under the weight), FORCE-FF at home; no creep left (< 1 % of the step)
    assert reproduce.NANUA_SETTLE == 3.0
    for name in ("RATE", "FORCE", "FORCE-FF"):
        r = sx.Result.load(out / "results" / f"step__{name}.parquet")
        assert r.options["settle"] == reproduce.NANUA_SETTLE
        before = r.t <= 0.1
        assert np.ptp(r.pose[before, 2]) < 0.01 * 0.002, name
    assert float(by["RATE"]["pre_step_offset"]) > 1e-4 and float(by["FORCE"]["pre_step_offset"]) < -1e-4
    assert abs(float(by["FORCE-FF"]["pre_step_offset"])) < 1e-5
    # Nanua: the force-based scheme with the weight feed-forward reaches the step sooner
    assert float(by["FORCE-FF"]["reach_command_time"]) < float(by[rate]["reach_command_time"])
    # FORCE sags under the weight: short of the command; the feed-forward removes >= 90 %
    assert float(by["FORCE"]["steady_state_error"]) > 1e-4
    assert abs(float(by["FORCE-FF"]["steady_state_error"])) <= 0.1 * abs(float(by["FORCE"]["steady_state_error"]))
    # to its own final position, the force-based scheme is at least 1.5 x sooner (issue 7)
    assert 1.5 * float(by["FORCE"]["reach_final_time"]) <= float(by[rate]["reach_final_time"])
    assert "reach command ±2 % (s)" in (out / "step.md").read_text()


def test_hahn2005_short_run_writes_all_parts(tmp_path):
    study = reproduce.hahn2005(tmp_path, signals=["sine_sweep"], controllers=["PD", "fl-rmnp"], sweep_scales=(1.5,), t_end=0.6)
    names = {p.name for p in tmp_path.iterdir()}
    assert names == {
        "summary.csv",
        "summary.md",
        "quality.png",
        "quality.csv",
        "quality.md",
        "sweep_tuning.csv",
        "sweep_tuning.md",
        "sine_sweep_tracking.png",
        "sine_sweep_errors.png",
        "sine_sweep_spatial.png",
        "sine_sweep_frequency_response.png",
        "sine_sweep_tuned_tracking.png",
        "results",
        "manifest.json",
    }
    assert sorted(p.name for p in (tmp_path / "results").iterdir()) == [
        "sine_sweep__FL-RMNP.parquet",
        "sine_sweep__FL-RMNP_poles_x1.5.parquet",
        "sine_sweep__PD.parquet",
    ]
    assert [r["controller"] for r in study.rows][:2] == ["PD", "FL-RMNP"]
    assert study.rows[-1]["controller"].startswith("FL-RMNP tuned (poles x")
    with (tmp_path / "sweep_tuning.csv").open() as f:
        scan = list(csv.DictReader(f))
    assert [float(r["scale"]) for r in scan] == [1.0, 1.5]
    assert scan[1]["poles"] == "-45 -67.5 -90"
    assert "- 3 runs, complete" in (tmp_path / "summary.md").read_text()
    assert study.wall_time > 0
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["state"] == "complete" and manifest["planned"] == 3 and len(manifest["runs"]) == 3
    assert manifest["arguments"] == {
        "signals": ["sine_sweep"],
        "controllers": ["PD", "FL-RMNP"],
        "plant": "NMNPLV",
        "t_end": 0.6,
        "sweep_scales": [1.0, 1.5],
        "decimation": reproduce.HAHN_DECIMATION,
    }
    # every 2nd sample recorded by default; the table's indices are those of the saved runs
    saved = sx.Result.load(tmp_path / "results" / "sine_sweep__PD.parquet")
    assert len(saved.t) == 301 and saved.options["decimation"] == 2
    assert study.rows[0]["q_x"] == sx.quality(saved).q_x
    assert study.timings.simulate > 0 and study.timings.results > 0 and study.timings.figures > 0
    assert {tmp_path / f for f in manifest["files"]} | {tmp_path / r["file"] for r in manifest["runs"]} == set(study.paths)


def test_hahn2005_without_results_writes_figures_and_tables_only(tmp_path):
    args = ["hahn2005", "--signals", "circle", "--controllers", "PD", "--t-end", "0.3", "--no-results", "--decimation", "1", "--out", str(tmp_path)]
    done = subprocess.run(
        [sys.executable, "-m", "servohex.cli", "reproduce", *args],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "circle_errors.png",
        "circle_spatial.png",
        "circle_tracking.png",
        "manifest.json",
        "quality.csv",
        "quality.md",
        "quality.png",
        "summary.csv",
        "summary.md",
    ]
    assert "results not kept" in (tmp_path / "summary.md").read_text()
    assert "time: simulating" in done.stdout
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["state"] == "complete" and manifest["runs"] == [] and manifest["arguments"]["results"] is False
    assert "decimation" not in manifest["arguments"]  # every sample, as asked


def test_a_controller_hahn2005_does_not_know_is_an_error_before_anything_is_written(tmp_path):
    with pytest.raises(sx.ArgumentError, match="controller 'NOT-YET' is not registered; known controllers"):
        reproduce.hahn2005(tmp_path / "h", signals=["circle"], controllers=["PD", "NOT-YET"], t_end=0.1)
    done = subprocess.run(
        [sys.executable, "-m", "servohex.cli", "reproduce", "hahn2005", "--signals", "circle", "--controllers", "PD,NOT-YET", "--out", str(tmp_path / "c")],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert done.returncode == 1 and "'NOT-YET' is not registered" in done.stderr
    assert not (tmp_path / "h").exists() and not (tmp_path / "c").exists()
    # every controller the study names by default is registered
    assert [sx.simulation.controller_name(c) for c in reproduce.HAHN_CONTROLLERS] == list(reproduce.HAHN_CONTROLLERS)
    nanua = subprocess.run(
        [sys.executable, "-m", "servohex.cli", "reproduce", "nanua", "--controllers", "RATE", "--out", str(tmp_path / "n")],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert nanua.returncode == 1 and "--signals and --controllers apply to hahn2005 only" in nanua.stderr
