"""``servohex run``: the files it writes, its summary, its errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

import servohex as sx


def servohex(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "servohex.cli", *args], capture_output=True, text=True, check=False, timeout=180, cwd=cwd)


def test_run_writes_result_summary_and_figure(tmp_path):
    out = tmp_path / "out"
    done = servohex("run", "--preset", "hahn-map", "--plant", "NMNPLV", "--controller", "PD", "--signal", "earthquake", "--t-end", "0.5", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert sorted(p.name for p in out.iterdir()) == ["pose.png", "result.parquet", "summary.json", "summary.md"]
    assert (out / "pose.png").stat().st_size > 20_000
    result = sx.Result.load(out / "result.parquet")
    assert (result.plant, result.controller, result.signal["kind"]) == ("NMNPLV", "PD", "earthquake")
    assert len(result.t) == 501 and result.status == "completed"
    summary = json.loads((out / "summary.json").read_text())
    for key in ("max_error", "rms_error", "units", "end_stop_events", "wall_time", "real_time_factor", "controller_time_median", "controller_time_p99"):
        assert key in summary
    assert summary["max_error"]["x"] == pytest.approx(np.abs(result.pose_error[:, 0]).max())
    report = (out / "summary.md").read_text()
    assert "| x |" in report and "real-time factor" in report and "End-stop events" in report
    assert "max error" in done.stdout and "real-time factor" in done.stdout


def test_run_hydraulic_preset_with_signal_parameters_and_no_out(tmp_path):
    done = servohex("run", "--preset", "nanua-hydraulic", "--signal", "step", "--signal-param", "height=0.001", "--t-end", "0.2", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "NMHY + RATE" in done.stdout  # the hydraulic preset's default plant and controller
    assert list(tmp_path.iterdir()) == []


def test_a_failed_run_writes_the_partial_result_and_exits_non_zero(tmp_path):
    out = tmp_path / "failed"
    # a 10 mm jump in z needs steps below the h_min of this Dormand-Prince run
    done = servohex(
        "run",
        "--signal",
        "step",
        "--signal-param",
        "dof=2",
        "--signal-param",
        "height=0.01",
        "--signal-param",
        "ideal=True",
        "--signal-param",
        "time=0.05",
        "--t-end",
        "0.2",
        "--integrator",
        "dopri5",
        "--h-min",
        "5e-4",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-10",
        "--out",
        str(out),
    )
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("servohex: error: simulation stopped at t = 0.05 s")
    result = sx.Result.load(out / "result.parquet")
    assert result.status == "failed" and len(result.t) == 51
    assert json.loads((out / "summary.json").read_text())["status"] == "failed"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--controller", "NOPE"), 'controller "NOPE" is not available; available controllers: PD'),
        (("--plant", "XXNP"), "supported plants: NMNPLV"),
        (("--signal-param", "radius=0.1"), "step has no such parameter"),
        (("--signal-param", "height=0.5"), "pose:"),
        (("--settle", "-1"), "settle = -1 s: expected a finite value >= 0"),
    ],
)
def test_run_errors_are_one_line(args, message):
    done = servohex("run", "--signal", "step", "--t-end", "0.05", *args)
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("servohex: error: ") and message in lines[0], done.stderr


def test_run_help_has_the_example():
    done = servohex("run", "--help")
    assert done.returncode == 0
    assert "servohex run --preset hahn-map --plant NMNPLV --controller PD --signal earthquake --t-end 16 --out out/" in done.stdout
