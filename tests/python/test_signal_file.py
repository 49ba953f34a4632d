"""``servohex run --signal-file``: a trajectory CSV file as the command input, read by header
name and unit like servohex.signals.from_csv, checked for feasibility like any signal."""

import subprocess
import sys

import numpy as np
import pytest

import servohex as sx


def servohex(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "servohex.cli", *args], capture_output=True, text=True, check=False, timeout=180, cwd=cwd)


def offsets(t):
    """x and y on a circle of 10 mm radius, rest to rest over 1 s (m)."""
    s = np.clip(t, 0.0, 1.0)
    ramp = s**4 * (35 - 84 * s + 70 * s**2 - 20 * s**3)
    return 0.01 * np.sin(np.pi * ramp), 0.01 * (1 - np.cos(np.pi * ramp))


def write_trajectory(path, z_mm=0.0):
    """An index column first, time in ms, x and y in mm (as a spreadsheet export may have it)."""
    t = np.linspace(0.0, 1.0, 201).tolist()
    x, y = (v.tolist() for v in offsets(np.asarray(t)))
    with path.open("w") as f:
        f.write(",time [ms],x [mm],y [mm],z [mm],phi,theta,psi\n")
        for k in range(len(t)):
            f.write(f"{k},{t[k] * 1e3!r},{x[k] * 1e3!r},{y[k] * 1e3!r},{z_mm!r},0,0,0\n")


def test_run_follows_a_trajectory_file(tmp_path):
    traj = tmp_path / "traj.csv"
    write_trajectory(traj)
    out = tmp_path / "out"
    done = servohex("run", "--preset", "hahn-map", "--signal-file", str(traj), "--signal-param", "tolerance=0", "--t-end", "0.6", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert str(traj) in done.stdout
    result = sx.Result.load(out / "result.parquet")
    assert result.status == "completed" and len(result.t) == 601
    assert result.signal["kind"] == "tabulated" and result.signal["params"]["units"][:3] == ["ms", "mm", "mm"]
    home = sx.Platform(sx.load("hahn-map")).home_pose
    x, y = offsets(result.t)
    np.testing.assert_allclose(result.pose_ref[:, 0] - home[0], x, atol=1e-8)
    np.testing.assert_allclose(result.pose_ref[:, 1] - home[1], y, atol=1e-8)
    np.testing.assert_allclose(result.pose_ref[:, 2:], np.broadcast_to(home[2:], (601, 4)), atol=1e-12)


def test_signal_file_and_signal_are_exclusive(tmp_path):
    traj = tmp_path / "traj.csv"
    write_trajectory(traj)
    done = servohex("run", "--signal", "circle", "--signal-file", str(traj))
    assert done.returncode == 2 and "not allowed with argument" in done.stderr


@pytest.mark.parametrize(
    ("z_mm", "text", "message"),
    [
        (300.0, None, "infeasible reference at t = 0.0000 s: leg"),
        (0.0, "t,x,y,z,phi,theta,psi\n0,1,2,3,4,5\n", "line 2 has 6 fields, the header line has 7"),
    ],
)
def test_a_bad_or_infeasible_trajectory_file_is_an_error(tmp_path, z_mm, text, message):
    traj = tmp_path / "traj.csv"
    if text is None:
        write_trajectory(traj, z_mm=z_mm)
    else:
        traj.write_text(text)
    done = servohex("run", "--preset", "hahn-map", "--signal-file", str(traj), cwd=tmp_path)
    assert done.returncode != 0
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("servohex: error:") and message in lines[0], done.stderr
    assert list(tmp_path.iterdir()) == [traj]
