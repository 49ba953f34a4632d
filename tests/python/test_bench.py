"""sx.bench and `servohex bench`: every figure measured, finite and in its unit."""

import json
import math

import pytest

import servohex as sx
from servohex.bench import bench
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


def test_bench_reports_a_controller_that_does_not_build_as_skipped():
    rows = bench(repeat=1, batch=200, sim_seconds=0.2, controllers=None)
    force = next(r for r in rows if r.name == "FORCE")
    assert math.isnan(force.median) and force.note.startswith("skipped")


def test_bench_rejects_bad_arguments():
    with pytest.raises(ValueError, match="repeat"):
        bench(repeat=0)
    with pytest.raises(ValueError, match="sim_seconds"):
        bench(sim_seconds=-1.0)


def test_bench_command_writes_markdown_and_json(tmp_path):
    code = main(["bench", "--repeat", "1", "--batch", "200", "--sim-seconds", "0.2", "--controllers", "PD", "--out", str(tmp_path)])
    assert code == 0
    record = json.loads((tmp_path / "bench.json").read_text())
    assert [r["name"] for r in record["rows"]][-1] == "PD"
    assert "| controller step | PD |" in (tmp_path / "bench.md").read_text()
