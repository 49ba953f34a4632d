"""``servohex run``: the files it writes, its summary, its errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

import servohex as sx
from servohex.cli import build_parser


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
    assert result.options["inertia"] == "interpolated"  # the preset's simulation.inertia
    assert len(result.t) == 501 and result.status == "completed"
    summary = json.loads((out / "summary.json").read_text())
    for key in ("max_error", "rms_error", "units", "end_stop_events", "wall_time", "real_time_factor", "controller_time_median", "controller_time_p99"):
        assert key in summary
    assert summary["max_error"]["x"] == pytest.approx(np.abs(result.pose_error[:, 0]).max())
    report = (out / "summary.md").read_text()
    assert "| x |" in report and "real-time factor" in report and "End-stop events" in report
    assert "max error" in done.stdout and "real-time factor" in done.stdout
    q = sx.quality(result)
    lines = done.stdout.splitlines()
    assert f"quality            q_x {q.q_x:.4g} 1/(m s), q_ẍ {q.q_xdd:.4g} 1/(m/s)" in done.stdout
    worst = max("xyz", key=lambda d: summary["max_error"][d])
    assert next(line for line in lines if line.startswith("largest error")).split()[2:5] == [f"{summary['max_error'][worst] * 1e3:.3g}", "mm", f"({worst}),"]
    assert summary["valve_saturation_time"] == result.saturation_time() and summary["valve_limit"] == 5.0
    assert any(line.startswith("valve saturation") and "at ±5 V" in line for line in lines)
    assert any(line.startswith("end-stop entries   0") for line in lines)
    assert f"| x | {summary['max_error']['x'] * 1e3:.4g} |" in report and "| mm |" in report and "| mrad |" in report


def test_run_versus_prints_both_and_draws_both_errors(tmp_path):
    out = tmp_path / "out"
    done = servohex("run", "--controller", "FL-RMNP", "--versus", "PD", "--signal", "earthquake", "--t-end", "1", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[0] == "hahn-map: NMNPLV + FL-RMNP, beside PD, earthquake for 1 s, rk4"
    assert sorted(p.name for p in out.iterdir()) == ["pose.png", "result.parquet", "summary.json", "summary.md", "versus.parquet"]
    main, beside = sx.Result.load(out / "result.parquet"), sx.Result.load(out / "versus.parquet")
    assert (main.controller, beside.controller) == ("FL-RMNP", "PD")
    np.testing.assert_array_equal(main.pose_ref, beside.pose_ref)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["q_x"] == sx.quality(main).q_x and summary["versus"]["q_x"] == sx.quality(beside).q_x
    assert summary["q_x"] > 5 * summary["versus"]["q_x"]  # the feedback-linearising controller beside PD
    shown = [line.split()[2] for line in done.stdout.splitlines() if line.strip().startswith("quality")]
    assert shown == [f"{summary['q_x']:.4g}", f"{summary['versus']['q_x']:.4g}"]
    assert "beside it, PD:" in done.stdout and "- beside it, PD: completed" in (out / "summary.md").read_text()


def test_run_inertia_reaches_the_result(tmp_path, capsys):
    # the preset's "interpolated" reaches the result in test_run_writes_result_summary_and_figure
    out = tmp_path / "out"
    done = servohex("run", "--signal", "circle", "--t-end", "0.05", "--inertia", "exact", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert sx.Result.load(out / "result.parquet").options["inertia"] == "exact"
    with pytest.raises(SystemExit) as refused:
        build_parser().parse_args(["run", "--inertia", "frozen"])
    assert refused.value.code == 2 and "invalid choice: 'frozen'" in capsys.readouterr().err


def test_run_hydraulic_preset_with_signal_parameters_and_no_out(tmp_path):
    done = servohex("run", "--preset", "nanua-hydraulic", "--signal", "step", "--signal-param", "height=0.001", "--t-end", "0.2", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "NMHY + RATE" in done.stdout  # the hydraulic preset's default plant and controller
    assert list(tmp_path.iterdir()) == []


def test_run_prestresses_and_fails_a_leg_of_the_eight_leg_facility(tmp_path):
    out = tmp_path / "out"
    args = ("run", "--preset", "hahn-map-8", "--controller", "CF-RM", "--signal", "circle", "--t-end", "0.3", "--prestress", "300", "0")
    done = servohex(*args, "--fail-leg", "7@0.2:vented:told", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert "prestress error     rms" in done.stdout
    result = sx.Result.load(out / "result.parquet")
    assert result.options["failure"] == {"leg": 7, "time": 0.2, "mode": "vented", "told": True}
    assert result.options["prestress"] == {"t": [0.0], "values": [[300.0, 0.0]]}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["prestress_error"] == sx.quality(result).prestress_error > 0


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
        (("--fail-leg", "0@x:vented"), "expected LEG@T:MODE[:told]"),
        (("--fail-leg", "0@0.01:vented:told"), "5 legs cannot hold the table's six degrees of freedom"),
        (("--prestress", "100"), "prestress"),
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
    assert "servohex run --preset hahn-map --controller FL-RMNP --versus PD --signal earthquake --out out/" in done.stdout
