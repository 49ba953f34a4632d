"""sx.quality and the step metrics through the core (``servohex::metrics``, whose own tests
check the definitions): the core gives numpy's numbers bit for bit, the step metrics equal
python-control's ``step_info`` on the same responses, a real hydraulic step included, and
the recorded supply flow follows the orifice laws."""

import dataclasses
import math
import types

import control
import numpy as np
import pytest
from scipy.integrate import trapezoid

import servohex as sx
from servohex.quality import UNCOMMANDED_TOLERANCE, step_info, step_metrics

STEP_INFO_NAMES = {
    "RiseTime": "rise_time",
    "SettlingTime": "settling_time",
    "SettlingMin": "settling_min",
    "SettlingMax": "settling_max",
    "Overshoot": "overshoot",
    "Undershoot": "undershoot",
    "Peak": "peak",
    "PeakTime": "peak_time",
    "SteadyStateValue": "steady_state_value",
}


@pytest.fixture(scope="module")
def hahn():
    return sx.load("hahn-map")


@pytest.fixture(scope="module")
def circle_run(hahn):
    return sx.simulate(hahn, controller="MS", signal=sx.signals.circle(), t_end=1.5)


@pytest.fixture(scope="module")
def force_step():
    return sx.simulate("nanua-hydraulic", controller="FORCE", signal=sx.signals.step(), settle=1.0)


def numpy_quality(r, lo, hi):
    """The quality measures as numpy formulas (trapezoid, mean, max) on the window's samples."""
    inside = (r.t >= lo) & (r.t <= hi)
    t = r.t[inside]

    def trapz(y):
        return float(0.5 * np.sum((y[1:] + y[:-1]) * np.diff(t)))

    def errors(err):
        return {
            "integral": [trapz(np.abs(err[:, k])) for k in range(6)],
            "rms": [float(np.sqrt(np.mean(err[:, k] ** 2))) for k in range(6)],
            "max": [float(np.abs(err[:, k]).max()) for k in range(6)],
        }

    pose = errors(r.pose_ref[inside] - r.pose[inside])
    acc = errors(r.acceleration_ref[inside] - r.acceleration[inside])
    ref, start = r.pose_ref[inside], r.pose_ref[inside][0]
    still = np.abs(ref - start).max(axis=0) <= UNCOMMANDED_TOLERANCE * np.maximum(1.0, np.abs(start))
    amp = float(np.abs(ref - start).max(axis=0)[~still].max())
    response = r.pose[inside][:, still] - start[still]
    return {
        "q_x": 6.0 / sum(pose["integral"]),
        "q_xdd": 6.0 / sum(acc["integral"]),
        "pose": pose,
        "acceleration": acc,
        "pose_rms": [float(np.sqrt(np.mean(response[:, j] ** 2))) / amp for j in range(response.shape[1])],
        "consumption": trapz(r.supply_flow[inside].sum(axis=1)),
    }


@pytest.mark.parametrize("window", [(None, None), (0.3, 1.2)])
def test_the_core_gives_the_numpy_formulas_bit_for_bit(circle_run, window):
    r = circle_run
    q = sx.quality(r, t_start=window[0], t_end=window[1])
    lo, hi = (-math.inf if window[0] is None else window[0]), (math.inf if window[1] is None else window[1])
    expected = numpy_quality(r, lo, hi)
    assert (q.q_x, q.q_xdd, q.consumption) == (expected["q_x"], expected["q_xdd"], expected["consumption"])
    for series in ("pose", "acceleration"):
        got = getattr(q, series).to_dict()
        assert {k: list(v.values()) for k, v in got.items()} == expected[series], series
    # the circle lies in the x-y plane: z and the three angles are not commanded
    assert q.decoupling.dofs == ("z", "phi", "theta", "psi")
    assert list(q.decoupling.pose_rms.values()) == expected["pose_rms"]
    assert (q.t_start, q.t_end) == (r.t[r.t >= lo][0], r.t[r.t <= hi][-1])
    assert q.controller_time_median == r.controller_time_median > 0
    assert q.to_dict()["q_x"] == q.q_x


def test_step_info_equals_python_controls_on_responses_of_linear_systems():
    t = np.linspace(0.0, 20.0, 2001)
    systems = [
        control.tf([1], [0.5, 1]),  # first order
        control.tf([100], [1, 6, 100]),  # underdamped, ζ = 0.3
        control.tf([-1, 1], [1, 1, 1]),  # non-minimum phase: undershoot
        control.tf([-2], [1, 2, 4]),  # negative gain
    ]
    for sys in systems:
        y = control.step_response(sys, T=t).outputs
        for final in (None, float(control.dcgain(sys))):
            theirs = control.step_info(y, t, yfinal=final)
            ours = step_info(t, y, final_value=final).to_dict()
            assert ours == {STEP_INFO_NAMES[k]: v for k, v in theirs.items()}, (sys, final)
    # another band and rise limits
    y = control.step_response(systems[1], T=t).outputs
    theirs = control.step_info(y, t, SettlingTimeThreshold=0.05, RiseTimeLimits=(0.05, 0.95))
    ours = step_info(t, y, settling_threshold=0.05, rise_limits=(0.05, 0.95)).to_dict()
    assert ours == {STEP_INFO_NAMES[k]: v for k, v in theirs.items()}


def test_where_step_info_reports_nan_or_fails_the_value_is_none():
    t = np.linspace(0.0, 1.0, 101)
    y = 1.0 - np.exp(-t / 0.1)
    # a final value 5 % above the response's end: risen to 90 % of it, but never settled
    s = step_info(t, y, final_value=1.05)
    assert math.isnan(control.step_info(y, t, yfinal=1.05)["SettlingTime"])
    assert s.settling_time is None and s.rise_time == control.step_info(y, t, yfinal=1.05)["RiseTime"]
    # 90 % of 1.2 is never reached: step_info fails, here no rise time
    with pytest.raises(IndexError):
        control.step_info(y, t, yfinal=1.2)
    s = step_info(t, y, final_value=1.2)
    assert (s.rise_time, s.settling_time, s.settling_min, s.settling_max) == (None, None, None, None)


def test_step_metrics_of_the_hydraulic_step_equal_step_info_of_its_response(force_step):
    r, band = force_step, 0.02
    t_s, k = r.signal["params"]["time"], r.signal["params"]["dof"]
    after = r.t >= t_s
    dq = r.pose[after, k] - r.pose[after, k][0]
    for b in (band, 0.05):
        m = step_metrics(r, band=b)
        theirs = control.step_info(dq, r.t[after] - t_s, SettlingTimeThreshold=b)
        assert {n: getattr(m, n) for n in STEP_INFO_NAMES.values()} == {STEP_INFO_NAMES[key]: v for key, v in theirs.items()}
    # and the reach times (within the band of the step, first entry) as numpy finds them
    m = step_metrics(r, band=band)
    tol = band * abs(m.step)
    first = r.t[after][np.abs(dq - dq[-1]) <= tol][0] - t_s
    assert (m.reach_final_time, m.final_change, m.steady_state_value) == (first, dq[-1], dq[-1])
    assert m.dof == "z" and m.step == 0.002 and m.band == band
    assert m.to_dict()["settling_time"] == m.settling_time


def test_bad_input_is_an_argument_error_from_the_core(circle_run, force_step):
    with pytest.raises(sx.ArgumentError, match="t_start = 2, t_end = 3 s holds 0 recorded samples"):
        sx.quality(circle_run, t_start=2.0, t_end=3.0)
    with pytest.raises(sx.ArgumentError, match="needs a 'step' signal"):
        step_metrics(circle_run)
    with pytest.raises(sx.ArgumentError, match=r"band = 1.5: expected a fraction in \(0, 1\)"):
        step_metrics(force_step, band=1.5)
    bad = force_step.pose.copy()
    bad[3, 1] = np.nan
    with pytest.raises(sx.ArgumentError, match=r"pose\[3\] \(y\) = NaN: expected finite values"):
        sx.quality(dataclasses.replace(force_step, pose=bad))
    with pytest.raises(sx.ArgumentError, match=r"y has shape \(2, 2\)"):
        step_info([0.0, 1.0], [[0.0, 1.0], [1.0, 1.0]])
    with pytest.raises(sx.ArgumentError, match="settling_threshold = 0: expected"):
        step_info([0.0, 1.0], [0.0, 1.0], settling_threshold=0.0)


def test_pneumatic_supply_flow_follows_the_orifice_law_and_integrates_to_the_consumption(hahn, circle_run):
    r, p = circle_run, hahn.to_dict()["pneumatic"]
    v = p["valve"]
    assert r.supply_unit == "kg/s"
    # Hahn eq. 12a, Hahn eq. 12c, Hahn eq. 12e for the supply edges (zero underlap): spool > 0
    # feeds chamber I, spool < 0 chamber II; choked or subsonic flow from p_S at T_S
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
    r = sx.simulate(cfg, plant="NMHY", controller="FORCE-FF", hydraulic_valve="proportional", signal=sx.signals.step(home=cfg), t_end=0.5)
    assert r.supply_unit == "m^3/s"
    # Nanua eq. b1 with the regularised root: Q = K_s |x| dp / (dp^2 + delta^2)^(1/4)
    x = np.clip(r.spool, -h["spool_max"], h["spool_max"])
    dp = h["supply_pressure"] - np.where(x >= 0, r.p_i, r.p_ii)
    expected = h["flow_gain"] * np.abs(x) * dp / (dp**2 + h["sqrt_regularisation"] ** 2) ** 0.25
    np.testing.assert_allclose(r.supply_flow, expected, rtol=1e-9, atol=1e-15)
    q = sx.quality(r)
    assert q.consumption_unit == "m^3"
    # extending all six legs needs at least the displaced oil of the full bore side
    displaced = np.pi / 4 * h["bore"] ** 2 * (r.z[-1] - r.z[0]).sum()
    assert q.consumption > 0.9 * displaced > 0


def test_supply_flow_survives_saving(tmp_path, circle_run):
    again = sx.Result.load(circle_run.save(tmp_path / "r.parquet"))
    np.testing.assert_array_equal(again.supply_flow, circle_run.supply_flow)
    assert sx.quality(again) == sx.quality(circle_run)


def test_sx_quality_is_the_module_and_rates_a_run_when_called(circle_run):
    import servohex.quality as module

    assert sx.quality is module and isinstance(sx.quality, types.ModuleType)
    assert sx.quality.step_metrics is step_metrics and sx.quality.Quality is sx.Quality
    q = sx.quality(circle_run, t_start=0.5)
    assert q == module.quality(circle_run, t_start=0.5) and q.t_start >= 0.5
    assert q != sx.quality(circle_run)
    # the submodules the README names are attributes of the package
    assert sx.compare.compare.__module__ == "servohex.compare" and sx.reproduce.hahn2005.__module__ == "servohex.reproduce"
    assert sx.figures.tracking.__module__ == "servohex.figures"
