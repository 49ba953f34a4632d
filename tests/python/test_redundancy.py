"""Redundant actuation from Python: the seven- and eight-leg presets, the internal-force modes,
``simulate(..., prestress=..., failure=...)`` and what a run records of them."""

import numpy as np
import pytest

import servohex as sx
from servohex import redundancy


@pytest.fixture(scope="module")
def eight():
    return sx.load("hahn-map-8")


def _hold(t_end):
    return sx.signals.step(height=0.0, duration=t_end)


def test_modes_span_the_null_space_of_the_jacobian_transpose(eight):
    basis, legs = redundancy.modes(eight)
    assert legs == [6, 7]
    j = sx.Platform(eight).jacobian(eight.to_dict()["geometry"]["home_pose"])
    assert np.abs(j.T @ basis).max() < 1e-12
    assert np.allclose(basis.T @ basis, np.eye(2), atol=1e-12)
    # mode k pushes its redundant leg
    assert basis[6, 0] > 0.5 and basis[7, 1] > 0.5
    seven, legs7 = redundancy.modes("hahn-map-7")
    assert seven.shape == (7, 1) and legs7 == [6]


def test_a_constant_prestress_is_held_and_recorded(eight):
    r = sx.simulate(eight, signal=_hold(0.3), controller="FL-RMNP", prestress=[300.0, -150.0])
    assert r.options["prestress"] == {"t": [0.0], "values": [[300.0, -150.0]]}
    lam = redundancy.internal_forces(r)
    assert lam.shape == (len(r.t), 2)
    assert np.allclose(lam[-1], [300.0, -150.0], atol=3.0), lam[-1]
    ref = redundancy.prestress_reference(r)
    assert np.allclose(ref, [[300.0, -150.0]] * len(r.t))
    rms, peak = redundancy.prestress_error(r)
    # the run starts from the least-norm rest (lam = 0): the error is the initial step, then small
    assert peak == pytest.approx(np.hypot(300.0, 150.0), rel=1e-3)
    assert rms < 0.2 * peak
    # sx.quality carries it, over its window: after the initial step has decayed it is small
    q = sx.quality(r)
    assert (q.prestress_error, q.prestress_error_max) == (rms, peak)
    late = sx.quality(r, t_start=0.1)
    assert late.prestress_error_max < 0.05 * peak
    assert late.to_dict()["prestress_error"] == late.prestress_error
    # the table hardly notices: internal forces put no wrench on it
    home = np.asarray(eight.to_dict()["geometry"]["home_pose"])
    assert np.abs(r.pose[:, :3] - home[:3]).max() < 2e-3


def test_a_prestress_history_through_simulate_many(eight):
    history = {"t": [0.1, 0.2], "values": [[0.0, 0.0], [400.0, 0.0]]}
    a, b = sx.simulate_many([{"prestress": history}, {"prestress": None}], config=eight, signal=_hold(0.4), controller="CF-RM")
    assert redundancy.internal_forces(a)[-1, 0] == pytest.approx(400.0, abs=10.0)
    assert abs(redundancy.internal_forces(b)[-1, 0]) < 10.0
    with pytest.raises(sx.ArgumentError, match="no prestress"):
        redundancy.prestress_error(b)
    assert sx.quality(b).prestress_error is None and sx.quality(b).prestress_error_max is None


def test_eight_legs_ride_on_after_a_vented_leg_when_told(eight):
    quake = sx.signals.earthquake()
    free, told, blind = sx.simulate_many(
        [{}, {"failure": {"leg": 0, "time": 2.0, "mode": "vented", "told": True}}, {"failure": {"leg": 0, "time": 2.0, "mode": "vented"}}],
        config=eight,
        signal=quake,
        controller="FL-RMNP",
        t_end=6.0,
    )
    q = {name: sx.quality(r).q_x for name, r in (("free", free), ("told", told), ("blind", blind))}
    assert q["told"] > 0.6 * q["free"], q
    assert q["blind"] < 0.1 * q["free"], q
    assert told.options["failure"] == {"leg": 0, "time": 2.0, "mode": "vented", "told": True}
    # the vented leg sits at the exhaust pressure and gets no command
    assert abs(told.p_i[-1, 0] - 1.013e5) < 3e3 and told.u[-1, 0] == 0.0
    assert not told.events


def test_bad_options_are_named(eight):
    with pytest.raises(sx.ArgumentError, match="7 or 8 legs"):
        sx.simulate("hahn-map", signal=_hold(0.2), controller="CF-RM", prestress=100.0)
    with pytest.raises(sx.ArgumentError, match="3 internal forces"):
        sx.simulate(eight, signal=_hold(0.2), controller="CF-RM", prestress=[1.0, 2.0, 3.0])
    with pytest.raises(sx.ArgumentError, match='failure mode "burst" is not supported; supported: stuck, closed, vented'):
        sx.simulate(eight, signal=_hold(0.2), failure={"leg": 1, "time": 0.0, "mode": "burst"})
    with pytest.raises(sx.ArgumentError, match=r"failure.leg = 9: expected a leg index 0..=7"):
        sx.simulate(eight, signal=_hold(0.2), failure={"leg": 9, "time": 0.0, "mode": "closed"})
    with pytest.raises(sx.ArgumentError, match="5 legs cannot hold"):
        sx.simulate("hahn-map", signal=_hold(0.2), controller="FL-RMNP", failure={"leg": 1, "time": 0.0, "mode": "closed", "told": True})
    with pytest.raises(sx.ArgumentError, match="expected the keys 't' and 'values'"):
        sx.simulate(eight, signal=_hold(0.2), prestress={"t": [0.0]})
    with pytest.raises(sx.ArgumentError, match="expected an integer leg"):
        sx.simulate(eight, signal=_hold(0.2), failure={"leg": 1.5, "time": 0.0, "mode": "closed"})
