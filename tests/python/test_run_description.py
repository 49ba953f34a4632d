"""Runs mean what they say: defaults from the preset and the controller, the command check
between controller and plant, which controllers and plants a config hosts, Hahn's RMNP by
name, sizes checked before anything is allocated, and Ctrl-C that keeps the partial result."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import servohex as sx


def test_force_on_the_servovalve_is_refused_naming_both_units() -> None:
    with pytest.raises(sx.ArgumentError) as err:
        sx.simulate("nanua-hydraulic", plant="NMHY", controller="FORCE", hydraulic_valve="servovalve", signal=sx.signals.step())
    message = str(err.value)
    assert "spool position (m)" in message and "current (A)" in message and "proportional" in message
    with pytest.raises(sx.ArgumentError, match=r"current \(A\).*spool position \(m\)"):
        sx.simulate("nanua-hydraulic", controller="RATE", hydraulic_valve="proportional", signal=sx.signals.step())


@pytest.mark.parametrize(("controller", "valve", "unit", "measured"), [("FORCE", "proportional", "m", 1.99395e-3), ("RATE", "servovalve", "A", 1.96290e-3)])
def test_the_valve_and_the_plant_follow_the_controller_and_the_preset(controller: str, valve: str, unit: str, measured: float) -> None:
    # no plant and no valve named: NMHY (the preset is hydraulic) with Nanua's pairing
    result = sx.simulate("nanua-hydraulic", controller=controller, signal=sx.signals.step(), settle=1.0)
    assert result.status == "completed"
    assert (result.plant, result.options["hydraulic_valve"], result.command_unit) == ("NMHY", valve, unit)
    # the rise of the 2 mm step by t = 0.5 s, measured on the paired valve: FORCE within 0.3 %
    # of the step, RATE 1.9 % short (still approaching); the mismatched pairing crept to +3 mm
    # or -5.7 mm. ±0.1 % of the measured rise (2 µm)
    rise = result.pose[-1, 2] - result.pose[0, 2]
    assert rise == pytest.approx(measured, rel=1e-3), f"{controller}: {rise * 1e3:.5f} mm"


def test_a_plant_the_preset_cannot_host_names_the_ones_it_can() -> None:
    assert sx.plants("nanua-hydraulic") == ["NMHY", "RMHY"]
    assert sx.plants("hahn-map")[0] == "NMNPLV"
    with pytest.raises(sx.ArgumentError, match="NMHY, RMHY"):
        sx.simulate("nanua-hydraulic", plant="NMNPLV", controller="RATE", signal=sx.signals.step())


def test_controllers_of_a_config_and_the_reason_for_the_others() -> None:
    assert sx.controllers("nanua-hydraulic") == ["RATE", "FORCE", "FORCE-FF"]
    pneumatic = sx.controllers("hahn-map")
    assert pneumatic[0] == "PD" and "FL-RMNP" in pneumatic and "RATE" not in pneumatic
    reasons = {c.name: c.reason for c in sx.controller_catalogue("hahn-map")}
    assert reasons["FL-RMNP"] is None
    assert reasons["FORCE"] is not None and "hydraulic" in reasons["FORCE"]
    catalogue = {c.name: c for c in sx.controller_catalogue()}
    assert (catalogue["FORCE"].command, catalogue["FORCE"].unit) == ("spool position", "m")
    assert (catalogue["PD"].command, catalogue["PD"].unit) == ("voltage", "V")


def test_rmnp_is_hahns_plant_and_its_options_can_be_chosen() -> None:
    plants = {p.name: p for p in sx.plant_catalogue()}
    rmnp = plants["RMNP"]
    assert (rmnp.chambers, rmnp.friction, rmnp.end_stops) == ("hahn", "viscous", False)
    assert "18" in rmnp.description
    circle = sx.signals.circle(radius=0.01)
    hahn = sx.simulate("hahn-map", plant="RMNP", controller="FL-RMNP", signal=circle, t_end=1.0)
    assert hahn.options["chambers"] == "hahn" and hahn.options["friction"] == "viscous" and not hahn.options["end_stops"]
    full = sx.simulate("hahn-map", plant="RMNP", controller="FL-RMNP", signal=circle, t_end=1.0, chambers="thermal", friction="stribeck", end_stops=True)
    same = sx.simulate("hahn-map", plant="RMNPTV", controller="FL-RMNP", signal=circle, t_end=1.0)
    np.testing.assert_array_equal(full.pose, same.pose)
    # FL-RMNP on its own design model tracks far better than on the plant with Stribeck friction
    e_hahn = np.abs(hahn.pose_error[:, :3]).max()
    e_full = np.abs(full.pose_error[:, :3]).max()
    assert e_hahn < 0.5 * e_full, (e_hahn, e_full)
    with pytest.raises(sx.ArgumentError, match="chambers"):
        sx.simulate("nanua-hydraulic", controller="RATE", chambers="hahn", signal=sx.signals.step())


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"t_end": 0.05, "ts": 1e-12}, "sample time"),
        ({"t_end": 1e30}, "at most"),
        ({"t_end": 20_000.0}, "decimation"),
        ({"substeps": 10**12}, "substeps"),
        ({"decimation": 10**40}, "decimation"),
        ({"settle": float("nan")}, "settle"),
    ],
)
def test_sizes_are_checked_before_anything_is_allocated(options: dict[str, float], match: str) -> None:
    with pytest.raises(sx.ArgumentError, match=match):
        sx.simulate("hahn-map", signal=sx.signals.circle(), **options)  # type: ignore[arg-type]


def test_a_bad_run_in_simulate_many_is_named_before_any_run_starts() -> None:
    good = {"config": "hahn-map", "signal": sx.signals.circle(), "t_end": 0.05}
    with pytest.raises(sx.ArgumentError) as err:
        sx.simulate_many([good, {**good, "ts": 1e-12}])
    assert any("run 1" in note for note in getattr(err.value, "__notes__", []))


def test_ctrl_c_stops_a_long_run_and_keeps_its_partial_result(ctrl_c: None) -> None:
    main = threading.main_thread().ident
    assert main is not None
    timer = threading.Timer(0.5, lambda: signal.pthread_kill(main, signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt) as err:
        sx.simulate("hahn-map", signal=sx.signals.circle(), t_end=300.0, decimation=10)
    timer.join()
    # stopped where the interrupt found it, long before the end (no wall-clock bound: the
    # speed of a run is a benchmark's business)
    result = err.value.result  # type: ignore[attr-defined]
    assert result.status == "interrupted" and 0 < result.t_reached < 300
    assert len(result.t) > 0 and np.isfinite(result.pose).all()


def test_servohex_run_interrupted_writes_the_partial_result_and_exits_130(tmp_path: Path, ctrl_c: None) -> None:
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "servohex",
            "run",
            "--preset",
            "hahn-map",
            "--signal",
            "circle",
            "--t-end",
            "500",
            "--decimation",
            "20",
            "--force",
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(4.0)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, (stdout, stderr)
    result = sx.Result.load(out / "result.parquet")
    assert result.status == "interrupted" and result.t_reached > 0


def test_servohex_run_refuses_an_absurd_end_time(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "servohex", "run", "--preset", "hahn-map", "--signal", "circle", "--t-end", "1e30", "--force"],
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
        env={**os.environ},
    )
    assert proc.returncode == 1 and "at most" in proc.stderr, proc.stderr
