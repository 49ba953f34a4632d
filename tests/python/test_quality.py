"""sx.quality: Hahn's quality indices (25a, 25b), per-DOF errors, decoupling, controller
time and supply consumption; the recorded supply flow against the orifice laws."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import trapezoid

import servohex as sx
from servohex.quality import step_metrics


@pytest.fixture(scope="module")
def hahn():
    return sx.load("hahn-map")


@pytest.fixture(scope="module")
def circle_run(hahn):
    return sx.simulate(hahn, controller="MS", signal=sx.signals.circle(), t_end=1.5)


def test_a_constant_error_e_over_t_gives_one_over_e_t(circle_run):
    e, t = 2e-3, circle_run.t
    synthetic = dataclasses.replace(
        circle_run,
        pose=circle_run.pose_ref - e,
        acceleration=circle_run.acceleration_ref + 4 * e,
    )
    q = sx.quality(synthetic)
    span = t[-1] - t[0]
    assert q.q_x == pytest.approx(6 / (6 * e * span), rel=1e-12)
    assert q.q_xdd == pytest.approx(6 / (6 * 4 * e * span), rel=1e-12)
    assert q.pose.rms == pytest.approx(dict.fromkeys(q.pose.rms, e))
    assert q.acceleration.max["psi"] == pytest.approx(4 * e)
    # a window: the same error over the shorter span
    w = sx.quality(synthetic, t_start=0.5, t_end=1.0)
    assert (w.t_start, w.t_end) == (0.5, 1.0)
    assert w.q_x == pytest.approx(1 / (e * 0.5), rel=1e-9)


def test_hahn_indices_match_an_independent_numpy_computation(circle_run):
    r = circle_run
    q = sx.quality(r)
    expected_x = 6 / sum(trapezoid(np.abs(r.pose_ref[:, i] - r.pose[:, i]), r.t) for i in range(6))
    expected_xdd = 6 / sum(trapezoid(np.abs(r.acceleration_ref[:, i] - r.acceleration[:, i]), r.t) for i in range(6))
    assert q.q_x == pytest.approx(expected_x, rel=1e-12)
    assert q.q_xdd == pytest.approx(expected_xdd, rel=1e-12)
    assert q.pose.max["x"] == pytest.approx(np.abs(r.pose_error[:, 0]).max())
    assert q.controller_time_median == r.controller_time_median > 0
    assert q.controller_time_p99 == r.controller_time_p99 >= q.controller_time_median
    d = q.to_dict()
    assert d["q_x"] == q.q_x and set(d["pose"]) == {"integral", "rms", "max"}
    # the circle lies in the x-y plane: z and the three angles are not commanded
    assert q.decoupling.dofs == ("z", "phi", "theta", "psi")
    assert q.decoupling.pose_amplitude == pytest.approx(0.05, rel=1e-6)


def test_decoupling_of_a_pure_z_command_on_the_symmetric_platform(hahn):
    r = sx.simulate(hahn, controller="PD", signal=sx.signals.step(home=hahn), t_end=0.5)
    d = sx.quality(r).decoupling
    assert d.dofs == ("x", "y", "phi", "theta", "psi")
    assert d.pose_amplitude == pytest.approx(0.002)
    assert max(d.pose_max.values()) < 1e-4
    assert max(d.acceleration_max.values()) < 1e-3


def test_no_decoupling_when_the_reference_commands_all_six_dof(hahn):
    r = sx.simulate(hahn, controller="PD", signal=sx.signals.sine_sweep(), t_end=0.5)
    assert sx.quality(r).decoupling is None


def test_a_window_without_two_samples_is_an_argument_error(circle_run):
    with pytest.raises(sx.ArgumentError, match="t_start = 2.0, t_end = 3.0"):
        sx.quality(circle_run, t_start=2.0, t_end=3.0)


def test_pneumatic_supply_flow_follows_the_orifice_law_and_integrates_to_the_consumption(hahn, circle_run):
    r, p = circle_run, hahn.to_dict()["pneumatic"]
    v = p["valve"]
    assert r.supply_unit == "kg/s"
    # Hahn 12a, 12c, 12e for the supply edges (zero underlap): spool > 0 feeds chamber I,
    # spool < 0 chamber II; choked or subsonic flow from p_S at T_S
    x = r.spool
    chamber = np.where(x >= 0, r.p_i, r.p_ii)
    ratio = chamber / p["supply_pressure"]
    b = v["critical_pressure_ratio"]
    psi = np.where(ratio <= b, v["psi0"], v["psi0"] * np.sqrt(np.clip(1 - ((ratio - b) / (1 - b)) ** 2, 0, None)))
    area = np.pi * v["edge_diameter"] * np.minimum(np.abs(x), v["spool_max"])
    expected = v["discharge_coefficient"] * area * psi * p["supply_pressure"] * np.sqrt(2 / (p["gas_constant"] * p["temperature"]))
    moving = np.abs(x) > 1e-6  # the LV spool of the recorded sample equals the one the flow sees
    np.testing.assert_allclose(r.supply_flow[moving], expected[moving], rtol=1e-9)
    q = sx.quality(r)
    assert q.consumption_unit == "kg"
    assert q.consumption == pytest.approx(trapezoid(r.supply_flow.sum(axis=1), r.t), rel=1e-12)
    assert 0 < q.consumption < 1.0


def test_hydraulic_supply_flow_and_consumption():
    cfg = sx.load("nanua-hydraulic")
    h = cfg.to_dict()["hydraulic"]
    r = sx.simulate(cfg, plant="NMHY", controller="FORCE-FF", hydraulic_valve="proportional",
                    signal=sx.signals.step(home=cfg), t_end=0.5)
    assert r.supply_unit == "m^3/s"
    # Nanua b1 with the regularised root: Q = K_s |x| dp / (dp^2 + delta^2)^(1/4)
    x = np.clip(r.spool, -h["spool_max"], h["spool_max"])
    dp = h["supply_pressure"] - np.where(x >= 0, r.p_i, r.p_ii)
    expected = h["flow_gain"] * np.abs(x) * dp / (dp**2 + h["sqrt_regularisation"] ** 2) ** 0.25
    np.testing.assert_allclose(r.supply_flow, expected, rtol=1e-9, atol=1e-15)
    q = sx.quality(r)
    assert q.consumption_unit == "m^3"
    # extending all six legs needs at least the displaced oil of the full bore side
    displaced = np.pi / 4 * h["bore"] ** 2 * (r.z[-1] - r.z[0]).sum()
    assert q.consumption > 0.9 * displaced > 0


def test_a_plant_without_a_supply_model_has_no_consumption(hahn):
    r = sx.simulate(hahn, plant="LMLP", controller="PD", signal=sx.signals.circle(), t_end=0.2)
    assert np.isnan(r.supply_flow).all()
    assert sx.quality(r).consumption is None


def test_supply_flow_survives_saving(tmp_path, circle_run):
    again = sx.Result.load(circle_run.save(tmp_path / "r.parquet"))
    np.testing.assert_array_equal(again.supply_flow, circle_run.supply_flow)
    assert sx.quality(again) == sx.quality(circle_run)


def test_step_metrics_of_a_synthetic_first_order_response(circle_run, hahn):
    run = sx.simulate(hahn, controller="PD", signal=sx.signals.step(home=hahn, ideal=True), t_end=0.4)
    t, tau, h = run.t, 0.02, 0.002
    z = np.where(t >= 0.1, h * (1 - np.exp(-(t - 0.1) / tau)), 0.0)
    pose = run.pose_ref.copy()
    pose[:, 2] = run.pose_ref[0, 2] + z
    pose[:, 0] += 1e-5 * np.sin(50 * t)
    m = step_metrics(dataclasses.replace(run, pose=pose))
    assert m.dof == "z" and m.step == h
    # within 2 % of the final value 1 - exp(-0.3/tau) ~ 1: t = tau ln(50) after the step
    assert m.reach_command_time == pytest.approx(tau * math.log(50), abs=1.5e-3)
    assert m.overshoot == 0 and m.steady_state_error == pytest.approx(h * math.exp(-0.3 / tau))
    assert m.coupling_x == pytest.approx(1e-5, rel=1e-3) and m.coupling_y == 0
    with pytest.raises(sx.ArgumentError, match="needs a 'step' signal"):
        step_metrics(circle_run)
