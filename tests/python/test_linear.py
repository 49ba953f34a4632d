"""sx.linearize and sx.frequency_response: names and units, the python-control and SciPy forms,
the branches at the spool kink, the loop against simulate, MS's designed poles, modes per DOF,
the FRF of a sweep and of a noise run against the exact response, the command line."""

import json
import subprocess
import sys

import numpy as np
import pytest

import servohex as sx

CFG = sx.load("hahn-map")
HOME = sx.Platform(CFG).home_pose


@pytest.fixture(scope="module")
def plant():
    return sx.linearize(CFG, plant="NMNPLV")


@pytest.fixture(scope="module")
def ms_loop():
    # MS on NMNPLV with the sliding friction's model (the smoothed Stribeck law's slope at rest
    # is a damping that holds only below its smoothing velocity)
    return sx.linearize(CFG, plant="NMNPLV", controller="MS", friction="viscous")


def test_plant_model_has_named_states_inputs_outputs_with_units(plant):
    assert plant.A.shape == (48, 48) and plant.B.shape == (48, 6) and plant.C.shape == (72, 48) and plant.D.shape == (72, 6)
    assert plant.dt == 0.0 and plant.controller is None
    assert plant.states[:12] == ("x", "y", "z", "phi", "theta", "psi", "xdot", "ydot", "zdot", "omega_x", "omega_y", "omega_z")
    assert plant.states[12:18] == ("leg0_p_i", "leg0_p_ii", "leg0_temp_i", "leg0_temp_ii", "leg0_x_v", "leg0_v_v")
    assert plant.state_units[12:18] == ("Pa", "Pa", "K", "K", "m", "m/s")
    assert plant.inputs == tuple(f"leg{i}_u" for i in range(6)) and set(plant.input_units) == {"V"}
    assert plant.outputs[:3] == ("x", "y", "z") and plant.outputs[-1] == "leg5_force" and plant.output_units[-1] == "N"
    assert plant.output_units[plant.outputs.index("psi_ddot")] == "rad/s^2"
    # rest at home: no drift, the pressures of the equilibrium, the pose an output of itself
    np.testing.assert_array_equal(plant.pose, HOME)
    assert np.abs(plant.f_c).max() < 1e-9
    assert plant.y_c[plant.outputs.index("leg0_p_i")] == plant.x_c[12]
    np.testing.assert_array_equal(plant.C[plant.outputs.index("z")], np.eye(48)[2])
    # the centred zero-overlap valve is a kink
    assert plant.kink and plant.slope == "mean"
    # dz/dp0 at a level pose is J_t6 (T0 = I there)
    np.testing.assert_allclose(plant.leg_map, sx.Platform(CFG).jacobian(HOME), rtol=0, atol=1e-12)


def test_python_control_and_scipy_forms(plant, ms_loop):
    sys_c = plant.to_control()
    assert sys_c.dt == 0 and sys_c.state_labels == list(plant.states) and sys_c.input_labels == list(plant.inputs)
    np.testing.assert_array_equal(sys_c.A, plant.A)
    np.testing.assert_allclose(np.sort_complex(sys_c.poles()), np.sort_complex(plant.poles()), rtol=1e-9, atol=1e-9)
    loop = ms_loop.to_control()
    assert loop.dt == pytest.approx(1e-3) and loop.output_labels[-1] == "leg5_u" and loop.input_labels[0] == "ref_x"
    assert ms_loop.to_scipy().dt == pytest.approx(1e-3)
    np.testing.assert_array_equal(plant.to_scipy().B, plant.B)


def test_mean_slope_is_the_mean_of_the_branches():
    # TV: the command reaches the chambers directly, through the supply edge on the extend
    # branch and the exhaust edge on the retract one
    e, r, m = (sx.linearize(CFG, plant="NMNPTV", slope=s) for s in ("extend", "retract", "mean"))
    p_i = e.states.index("leg0_p_i")
    assert e.B[p_i, 0] > 0 and r.B[p_i, 0] > 0 and abs(e.B[p_i, 0] - r.B[p_i, 0]) > 0.05 * e.B[p_i, 0]
    np.testing.assert_allclose(m.B, (e.B + r.B) / 2, rtol=0, atol=1e-12 * np.abs(m.B).max())
    np.testing.assert_array_equal(e.A[:12], r.A[:12])


def test_loop_model_reproduces_the_simulated_loop():
    # LMLP under PD is linear while no valve saturates: the discrete model is the sampled loop
    # (its held commands included: LMLP's static valve shows the command in its spool)
    loop = sx.linearize(CFG, plant="LMLP", controller="PD")
    assert loop.states[-1] == "leg5_u_held" and loop.A.shape == (24, 24)
    step = sx.signals.step(home=CFG, height=2e-4, dof=2, time=0.01, rise_time=0.01, duration=0.15)
    lin = loop.simulate(step)
    run = sx.simulate(CFG, plant="LMLP", controller="PD", signal=step, substeps=8)
    assert run.pose[-1, 2] - HOME[2] > 1e-4
    np.testing.assert_allclose(lin.pose, run.pose, rtol=0, atol=1e-8)
    # the commands to the integrator's accuracy (RK4, 8 steps per sample), amplified by k_d
    np.testing.assert_allclose(lin.outputs[:, loop.outputs.index("leg2_u")], run.u[:, 2], rtol=0, atol=1e-3 * np.abs(run.u).max())


def test_ms_on_its_design_model_has_the_designed_poles():
    # MS places -30, -45, -60 rad/s on every leg-space mode of a continuous model that leaves
    # out the stiffness of the leg forces: on that model (no gravity, Hahn's chambers, TV,
    # viscous friction) and sampled fast, the loop has exactly those poles, each six times
    design = {"plant": "NMNPTV", "controller": "MS", "chambers": "hahn", "friction": "viscous", "end_stops": False}
    loop = sx.linearize(CFG.replace({"gravity": 1e-3}), ts=1e-6, **design)
    modes = [m for m in loop.modes() if 0 < m.natural_frequency < np.inf]
    frequencies = np.sort([m.natural_frequency for m in modes])
    np.testing.assert_allclose(frequencies, np.repeat([30.0, 45.0, 60.0], 6), rtol=2e-3)
    assert all(m.damping > 0.999 for m in modes)
    # with gravity and at 1 kHz they move: -30 and -45 merge into a pair near -33 +- 6j
    real = sx.linearize(CFG, **design)
    slowest = next(m for m in real.modes() if 0 < m.natural_frequency < np.inf)
    assert slowest.damping < 0.99 and abs(slowest.pole.imag) > 3.0


def test_unstable_mode_of_pd_grows_in_the_nonlinear_plant_as_predicted():
    # PD on NMNPLV with the sliding friction alone: the heave and rocking modes near 10 Hz
    # are unstable in the linear loop; after a step in z the simulated error grows at the
    # rate Re s of the heave mode
    loop = sx.linearize(CFG, plant="NMNPLV", controller="PD", friction="viscous")
    unstable = {m.group for m in loop.modes() if m.pole.real > 0}
    assert unstable >= {"z", "phi", "theta"}
    growth = max(m.pole.real for m in loop.dof_modes()["z"])
    assert growth > 1.0
    step = sx.signals.step(home=CFG, height=1e-4, dof=2, time=0.05, duration=2.5)
    run = sx.simulate(CFG, plant="NMNPLV", controller="PD", friction="viscous", signal=step)
    error = np.abs(run.pose[:, 2] - run.pose_ref[:, 2])
    # the envelope: the largest error in each 0.25 s window from 1 s on, fitted in log
    windows = np.arange(1.0, 2.5, 0.25)
    peaks = [error[(run.t >= a) & (run.t < a + 0.25)].max() for a in windows]
    rate = np.polyfit(windows, np.log(peaks), 1)[0]
    assert rate == pytest.approx(growth, rel=0.1)
    # the smoothed Stribeck law's damping at rest stabilises the same loop
    stribeck = sx.linearize(CFG, plant="NMNPLV", controller="PD")
    assert max(m.pole.real for m in stribeck.modes() if np.isfinite(m.pole.real)) <= 1e-9


def test_modes_belong_to_their_dof(ms_loop):
    modes = ms_loop.modes()
    assert len(modes) == ms_loop.A.shape[0]
    neutral = [m for m in modes if m.group == sx.linear.NEUTRAL]
    # the closed chambers keep their air masses (two per leg) and temperatures per entropy
    assert len(neutral) >= 12 and all(m.natural_frequency == 0.0 for m in neutral)
    by_dof = ms_loop.dof_modes()
    assert all(by_dof[d] for d in sx.result.DOF)
    # the platform is symmetric: x and y, phi and theta have the same modes
    for a, b in (("x", "y"), ("phi", "theta")):
        np.testing.assert_allclose([m.natural_frequency for m in by_dof[a]], [m.natural_frequency for m in by_dof[b]], rtol=1e-6)
    for m in modes:
        if 0 < m.natural_frequency < np.inf:
            assert m.natural_frequency == pytest.approx(abs(m.pole)) and m.damping == pytest.approx(-m.pole.real / abs(m.pole))
    # the loop's poles are the z-plane eigenvalues: s = ln(z) / T_s
    z = np.exp(np.array([m.pole for m in modes if np.isfinite(m.pole.real)]) * ms_loop.dt)
    eig = ms_loop.poles()
    assert max(np.abs(eig - zk).min() for zk in z) < 1e-9


def test_frequency_response_of_a_sweep_is_the_exact_response(ms_loop):
    # one DOF swept at a time: z from 0 to 16 Hz at 1 Hz/s on the linear loop
    sweep = sx.signals.sine_sweep(home=CFG, displacement=(0.0, 0.0, 0.002, 0.0, 0.0, 0.0))
    fr = sx.frequency_response(ms_loop.simulate(sweep), threshold=0.99)
    exact = ms_loop.dof_response(fr.frequency)
    band = fr.band[:, 2] & (fr.frequency >= 1.0) & (fr.frequency <= 15.0)
    assert band.sum() >= 10
    error = np.abs(fr.response[band, 2] - exact[band, 2]) / np.abs(exact[band, 2])
    assert error.max() < 0.035, error
    assert np.isnan(fr.response[:, 0]).all() and not fr.band[:, 0].any(), "x is not excited"
    assert not fr.band[fr.frequency == 0.0].any()


def test_frequency_response_of_a_noise_run_is_the_exact_response(ms_loop):
    # a random-phase multisine in x (0.5 to 12 Hz, exact derivatives) as a tabulated signal
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 16.0, 1e-3)
    f = np.arange(0.5, 12.0, 0.25)
    phase = rng.uniform(0, 2 * np.pi, f.size)
    w = 2 * np.pi * f
    amp = 2e-4 / np.sqrt(f.size)
    jet = [amp * np.sum((w**k) * np.sin(np.outer(t, w) + phase + k * np.pi / 2), axis=1) for k in range(4)]
    padded = [np.column_stack([j, np.zeros((t.size, 5))]) for j in jet]
    noise = sx.signals.tabulated(t, *padded, home=CFG)
    fr = sx.frequency_response(ms_loop.simulate(noise), nperseg=4000, threshold=0.99)
    exact = ms_loop.dof_response(fr.frequency)
    band = fr.band[:, 0] & (fr.frequency >= 1.0) & (fr.frequency <= 11.0)
    assert band.sum() >= 30
    error = np.abs(fr.response[band, 0] - exact[band, 0]) / np.abs(exact[band, 0])
    assert error.max() < 0.02, error


def test_frequency_response_of_the_nonlinear_plant_follows_the_linear_model(ms_loop):
    # the small-signal model describes NMNPLV at a 2 mm sweep to within its nonlinearity
    sweep = sx.signals.sine_sweep(home=CFG, f_end=12.0, rate=2.0, displacement=(0.0, 0.0, 0.002, 0.0, 0.0, 0.0))
    run = sx.simulate(CFG, plant="NMNPLV", controller="MS", friction="viscous", signal=sweep)
    fr = sx.frequency_response(run, threshold=0.99)
    band = fr.band[:, 2] & (fr.frequency >= 1.5) & (fr.frequency <= 11.0)
    assert band.sum() >= 5
    exact = ms_loop.dof_response(fr.frequency[band])[:, 2]
    estimate = fr.response[band, 2]
    assert np.abs(np.abs(estimate) / np.abs(exact) - 1).max() < 0.15
    assert np.degrees(np.abs(np.angle(estimate / exact))).max() < 10.0


def test_bandwidth_and_figures(ms_loop, plant, tmp_path):
    bw = ms_loop.bandwidth()
    assert bw.shape == (6,) and np.all(bw > 5.0)
    fig = ms_loop.plot_bode(tmp_path / "bode.png")
    assert (tmp_path / "bode.png").stat().st_size > 10_000 and len(fig.axes) == 12
    plant.plot_poles(tmp_path / "poles.png")
    assert (tmp_path / "poles.png").exists()
    sweep = sx.signals.sine_sweep(home=CFG, f_end=8.0, rate=2.0, displacement=(0.0, 0.0, 0.002, 0.0, 0.0, 0.0))
    fig = sx.frequency_response(ms_loop.simulate(sweep)).plot(tmp_path / "frf.png", model=ms_loop)
    assert len(fig.axes) == 18


def test_what_cannot_be_linearised_says_why():
    with pytest.raises(sx.ArgumentError, match="valve observer"):
        sx.linearize(CFG, controller="PVG")
    with pytest.raises(sx.ArgumentError, match="sliding surface"):
        sx.linearize(CFG, controller="SM")
    with pytest.raises(sx.ArgumentError, match="slope"):
        sx.linearize(CFG, slope="sideways")
    with pytest.raises(sx.ArgumentError, match="end stop"):
        sx.linearize(CFG, at=HOME + np.array([0, 0, 0.2, 0, 0, 0]))
    with pytest.raises(sx.ArgumentError, match="has 5 entries"):
        sx.linearize(CFG, at=HOME[:5])
    model = sx.linearize(CFG, plant="RMNP")
    with pytest.raises(sx.ArgumentError, match="discrete closed loop"):
        model.simulate(sx.signals.step(home=CFG))
    with pytest.raises(sx.ArgumentError, match="closed loop"):
        model.bandwidth()
    run = sx.linearize(CFG, controller="PD").simulate(sx.signals.step(home=CFG, duration=0.2))
    uneven = sx.linear.LinearRun(t=run.t**1.5, pose=run.pose, pose_ref=run.pose_ref, outputs=run.outputs, output_names=run.output_names)
    with pytest.raises(sx.ArgumentError, match="equally spaced"):
        sx.frequency_response(uneven)


def servohex(*args):
    return subprocess.run([sys.executable, "-m", "servohex.cli", *args], capture_output=True, text=True, check=False, timeout=300)


def test_cli_linear_writes_pole_maps_bode_plots_tables_and_summary(tmp_path):
    out = servohex("linear", "--preset", "hahn-map", "--plant", "NMNPLV", "--controller", "MS", "--friction", "viscous", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "loop with MS" in out.stdout and "bandwidth" in out.stdout
    written = [f"{what}_{kind}.{ext}" for kind in ("open", "closed") for what, ext in (("poles", "png"), ("bode", "png"), ("modes", "csv"), ("model", "npz"))]
    for name in [*written, "summary.json"]:
        assert (tmp_path / name).is_file(), name
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["closed"]["dt"] == pytest.approx(1e-3) and summary["open"]["dt"] == 0.0
    assert summary["closed"]["bandwidth_hz"]["z"] > 5.0
    saved = np.load(tmp_path / "model_closed.npz")
    ref = sx.linearize(CFG, plant="NMNPLV", controller="MS", friction="viscous")
    np.testing.assert_array_equal(saved["A"], ref.A)
    assert list(saved["states"]) == list(ref.states)
    rows = (tmp_path / "modes_closed.csv").read_text().splitlines()
    assert rows[0].startswith("group,real,imag") and len(rows) == 1 + ref.A.shape[0]
    bad = servohex("linear", "--preset", "hahn-map", "--controller", "PVG", "--out", str(tmp_path / "bad"))
    assert bad.returncode == 1 and bad.stderr.count("\n") == 1 and "valve observer" in bad.stderr
