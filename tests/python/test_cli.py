import os
import subprocess
import sys
import sysconfig
from importlib.metadata import entry_points
from pathlib import Path

import numpy as np
import pytest

import servohex as sx


def servohex(*args):
    return subprocess.run([sys.executable, "-m", "servohex.cli", *args], capture_output=True, text=True, check=False, timeout=120)


def test_console_script_is_installed():
    scripts = {ep.name: ep.value for ep in entry_points(group="console_scripts")}
    assert scripts.get("servohex") == "servohex.cli:main"
    # the script the installer wrote for this interpreter (into its scripts folder, or the
    # user's for a --user install), run directly
    name = "servohex.exe" if os.name == "nt" else "servohex"
    folders = [Path(sysconfig.get_path("scripts")), Path(sysconfig.get_path("scripts", f"{os.name}_user"))]
    exe = next((f / name for f in folders if (f / name).is_file()), None)
    assert exe is not None, f"no {name} in {[str(f) for f in folders]}"
    out = subprocess.run([str(exe), "--version"], capture_output=True, text=True, check=False, timeout=60)
    assert out.returncode == 0 and sx.__version__ in out.stdout


def test_info_lists_presets_models_and_version():
    out = servohex("info")
    assert out.returncode == 0, out.stderr
    for word in ("hahn-map", "nanua-hydraulic", "pneumatic", "hydraulic", "NM", "RM", "LM", "NM-DAE", "TV", "LV", "NP", "LP"):
        assert word in out.stdout
    for controller in ("PD", "MS", "PVG", "CF-NM", "CF-RM", "CF-LM", "FL-RMNP", "FL-LMLP", "GS-LMLP", "SM", "RATE", "FORCE", "FORCE-FF"):
        assert controller in out.stdout
    assert "table acceleration" in out.stdout  # FL-RMNP's sensors are listed
    assert sx.__version__ in out.stdout


def test_kinematics_prints_leg_displacements_and_round_trip(preset):
    platform = sx.Platform(sx.load(preset))
    pose = platform.home_pose + np.array([0.01, 0.0, 0.01, 0.0, 0.05, 0.0])
    out = servohex("kinematics", "--preset", preset, "--pose", *map(str, pose))
    assert out.returncode == 0, out.stderr
    for zi in platform.inverse_kinematics(pose):
        assert f"{zi:.6f}" in out.stdout
    assert "Jacobian condition" in out.stdout
    line = next(line for line in out.stdout.splitlines() if line.startswith("FK round trip error"))
    assert float(line.split()[4]) < 1e-10


def test_kinematics_degrees_and_default_pose():
    out = servohex("kinematics", "--pose", "0", "0", "0.5", "0", "3", "0", "--degrees")
    assert out.returncode == 0, out.stderr
    assert "0.0523599" in out.stdout  # 3 degrees in rad
    assert servohex("kinematics").returncode == 0


@pytest.mark.parametrize(
    ("args", "message", "code"),
    [
        (("kinematics", "--preset", "no-such-preset"), "config: preset = no-such-preset", 1),
        (("kinematics", "--pose", "0", "0", "0.9", "0", "0", "0"), "outside its stroke", 1),
        (("kinematics", "--pose", "0", "0"), "--pose", 2),
        (("kinematics", "--preset", "/no/such/file.toml"), "no such file", 1),
        (("frobnicate",), "invalid choice", 2),
        ((), "required", 2),
    ],
)
def test_errors_are_one_line_and_exit_non_zero(args, message, code):
    out = servohex(*args)
    assert out.returncode == code
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith("servohex: error: ")
    assert message in lines[0]
    assert "Traceback" not in out.stderr


@pytest.mark.parametrize("command", [None, "info", "kinematics", "actuator"])
def test_help_has_an_example(command):
    out = servohex(*([command] if command else []), "--help")
    assert out.returncode == 0
    assert "example" in out.stdout and "servohex " in out.stdout.split("example")[-1]


@pytest.mark.parametrize("preset", ["hahn-map", "nanua-hydraulic"])
def test_actuator_bench_writes_figure_and_table(tmp_path, preset):
    out = servohex("actuator", "--preset", preset, "--step", "0.5", "--t-end", "0.1", "--out", str(tmp_path / "bench"))
    assert out.returncode == 0, out.stderr
    assert "moving mass" in out.stdout and "position z" in out.stdout
    figure = tmp_path / "bench" / "actuator.png"
    assert figure.stat().st_size > 10_000
    table = np.genfromtxt(tmp_path / "bench" / "actuator.csv", delimiter=",", names=True)
    assert table["t"][-1] >= 0.1 - 1e-12
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bench"]


def test_actuator_without_out_writes_nothing(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "servohex.cli", "actuator", "--t-end", "0.05"],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    assert list(tmp_path.iterdir()) == []


def test_actuator_argument_error_is_one_line():
    out = servohex("actuator", "--leg", "9")
    assert out.returncode == 1
    assert out.stderr.strip() == "servohex: error: argument: leg = 9: expected a leg index 0..5"
