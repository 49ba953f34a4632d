"""servohex compare: the files it writes, its table, controller names (one rule with run),
bad names."""

import csv
import json
import subprocess
import sys

import pytest
from PIL import Image

import servohex as sx
from servohex import compare


def servohex(*args):
    return subprocess.run([sys.executable, "-m", "servohex.cli", *args], capture_output=True, text=True, check=False, timeout=300)


def test_compare_writes_figures_table_and_results(tmp_path):
    out = tmp_path / "cmp"
    done = servohex("compare", "--preset", "hahn-map", "--signal", "circle", "--controllers", "pd,FL-rmnp", "--t-end", "1", "--out", str(out))
    assert done.returncode == 0, done.stderr
    names = sorted(p.name for p in out.iterdir())
    assert names == ["circle_errors.png", "circle_spatial.png", "circle_tracking.png", "manifest.json", "quality.csv", "quality.md", "quality.png", "results"]
    for name in names:
        if name.endswith(".png"):
            with Image.open(out / name) as image:  # palette PNGs (figures.save) with something drawn
                assert image.mode == "P" and min(image.size) > 200, name
                assert len(image.convert("RGB").getcolors(maxcolors=256) or []) >= 16, name
    assert sorted(p.name for p in (out / "results").iterdir()) == ["circle__FL-RMNP.parquet", "circle__PD.parquet"]
    with (out / "quality.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [(r["signal"], r["controller"], r["status"]) for r in rows] == [("circle", "PD", "completed"), ("circle", "FL-RMNP", "completed")]
    saved = sx.Result.load(out / "results" / "circle__PD.parquet")
    assert float(rows[0]["q_x"]) == pytest.approx(sx.quality(saved).q_x)
    assert float(rows[0]["cpu_median_us"]) == pytest.approx(saved.controller_time_median * 1e6)
    md = (out / "quality.md").read_text()
    assert "| circle | FL-RMNP | completed |" in md and "- 2 runs, complete" in md
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["state"] == "complete" and manifest["study"] == "compare"
    assert [(r["label"], r["file"]) for r in manifest["runs"]] == [("PD", "results/circle__PD.parquet"), ("FL-RMNP", "results/circle__FL-RMNP.parquet")]
    assert sorted(manifest["files"]) == sorted(n for n in names if n not in ("manifest.json", "results"))


def test_no_results_and_decimation(tmp_path):
    out = tmp_path / "cmp"
    args = ("compare", "--signal", "circle", "--controllers", "PD,MS", "--t-end", "0.6", "--decimation", "3", "--no-results", "--out", str(out))
    done = servohex(*args)
    assert done.returncode == 0, done.stderr
    assert "results" not in {p.name for p in out.iterdir()} and (out / "circle_errors.png").is_file()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["runs"] == [] and manifest["arguments"]["results"] is False and manifest["arguments"]["options"] == {"decimation": 3}
    assert "- 2 runs, complete; results not kept" in (out / "quality.md").read_text()
    line = next(line for line in done.stdout.splitlines() if line.startswith("time: "))
    assert "simulating" in line and "drawing figures" in line
    c = compare.compare("hahn-map", signals=["circle"], controllers=["PD"], t_end=0.6, decimation=3)
    assert len(c.results[("circle", "PD")].t) == 201 and c.timings.simulate > 0 and c.timings.figures == 0
    with (out / "quality.csv").open() as f:
        (row, _) = list(csv.DictReader(f))
    assert float(row["q_x"]) == c.rows()[0]["q_x"]


def test_failed_runs_are_kept_in_the_table_with_their_error():
    cfg = sx.load("hahn-map")
    # a 10 mm jump in z needs steps below h_min of this Dormand-Prince run: it stops at 0.05 s
    bad = sx.signals.step(home=cfg, dof=2, height=0.01, ideal=True, time=0.05)
    c = compare.compare(cfg, signals=[bad], controllers=["PD"], t_end=0.2, integrator="dopri5", h_min=5e-4, rtol=1e-10, atol=1e-10)
    (row,) = c.rows()
    assert row["status"] == "failed" and "t = 0.05" in row["error"] and row["t_reached"] == pytest.approx(0.05)
    assert len(c.results[("step", "PD")].t) == 51


def test_unknown_names_are_clear_errors(tmp_path):
    done = servohex("compare", "--signal", "earthquake,wobble", "--out", str(tmp_path / "x"))
    assert done.returncode == 1
    assert done.stderr.strip() == "servohex: error: argument: signal 'wobble' is not one of earthquake, sine_sweep, circle, ball, cylinder, cube_corners"
    with pytest.raises(sx.ArgumentError, match="controller 'NOPE' is not registered; known controllers: PD, MS"):
        compare.compare("hahn-map", signals=["circle"], controllers=["PD", "NOPE"], t_end=0.1, out=tmp_path / "y")
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_one_controller_name_rule_for_run_and_compare(tmp_path):
    # run accepts fl-rmnp; so does compare, under the registered name; an unknown name is an
    # error with exit status 1 for both, never a skip
    ran = servohex("run", "--controller", "fl-rmnp", "--signal", "circle", "--t-end", "0.05")
    assert ran.returncode == 0, ran.stderr
    c = compare.compare("hahn-map", signals=["circle"], controllers=["fl-rmnp", "Pd", "PD"], t_end=0.05)
    assert c.labels == ("FL-RMNP", "PD") and c.results[("circle", "FL-RMNP")].controller == "FL-RMNP"
    for command in (
        ["run", "--controller", "fl-rmpn", "--signal", "circle", "--t-end", "0.05"],
        ["compare", "--signal", "circle", "--controllers", "PD,fl-rmpn", "--t-end", "0.05", "--out", str(tmp_path / "c")],
    ):
        done = servohex(*command)
        assert done.returncode == 1, command
        assert done.stderr.startswith("servohex: error: argument: controller ") and "fl-rmpn" in done.stderr
        assert "controllers: PD, MS, PVG" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize(("runs", "batches"), [(6, [2, 2, 2]), (20, [5, 5, 5, 5]), (40, [8] * 5), (66, [8] * 8 + [2])])
def test_runs_go_in_batches_of_a_quarter_between_one_and_four_per_core(monkeypatch, runs, batches):
    sizes = []

    def simulate_many(entries, **kw):
        sizes.append(len(entries))
        return [object() for _ in entries]

    monkeypatch.setattr(compare, "simulate_many", simulate_many)
    monkeypatch.setattr(compare.os, "cpu_count", lambda: 2)
    cases = [compare.Case("circle", f"run {k}", {}) for k in range(runs)]
    assert len(compare.run_cases(cases)) == runs
    assert sizes == batches
