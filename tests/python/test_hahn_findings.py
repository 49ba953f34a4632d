"""The findings of Hahn 2005 sec. 4 as acceptance tests (marked ``paper``): on hahn-map with
the simulation plant NMNPLV and the preset gains, for the modified earthquake (16 s) and
the motion on the surface of a ball, the quality indices (Hahn 25a, 25b) order the
controllers as the paper's conclusions 1, 2 and 4 state, and the controller cost (CPU
time per step, row 13 of Figs. 6-8) grows with the controller's complexity.

These compare controllers; a failure means a controller or the preset gains changed
behaviour, not that the bound should move.
"""

import pytest

import servohex as sx

pytestmark = pytest.mark.paper

CONTROLLERS = ("PD", "MS", "CF-RM", "FL-RMNP")
SIGNALS = {"earthquake": 16.0, "ball": None}  # earthquake as in the paper; ball with its default 18 s


@pytest.fixture(scope="module")
def quality():
    cfg = sx.load("hahn-map")
    runs = [
        {"signal": getattr(sx.signals, name)(home=cfg), "controller": c, "t_end": t_end}
        for name, t_end in SIGNALS.items()
        for c in CONTROLLERS
    ]
    results = sx.simulate_many(runs, config=cfg, plant="NMNPLV")
    keys = [(name, c) for name in SIGNALS for c in CONTROLLERS]
    return {k: sx.quality(r) for k, r in zip(keys, results)}


@pytest.mark.parametrize("signal", list(SIGNALS))
def test_feedback_linearisation_is_by_far_the_best_tracking(quality, signal):
    q = {c: quality[(signal, c)].q_x for c in CONTROLLERS}
    # conclusion 4 (FL by far best) against conclusion 1 (PD poor)
    assert q["FL-RMNP"] >= 3 * q["PD"], q
    # the actuator dynamics in the model matter more than the mechanics (CF-RM)
    assert q["FL-RMNP"] > q["CF-RM"], q


@pytest.mark.parametrize("signal", list(SIGNALS))
def test_the_multi_sensor_controller_improves_on_pd(quality, signal):
    # conclusion 2: quality grows with the controller's model content
    q = {c: quality[(signal, c)].q_x for c in CONTROLLERS}
    assert q["MS"] > q["PD"], q


@pytest.mark.parametrize("signal", list(SIGNALS))
def test_feedback_linearisation_tracks_accelerations_better_than_pd(quality, signal):
    q = {c: quality[(signal, c)].q_xdd for c in CONTROLLERS}
    assert q["FL-RMNP"] > q["PD"], q


# medians over the 16,000 steps of the run: PD's step (prefilter to z_d, z_d' only) costs
# about half of MS's (z_d'' as well), CF-RM and FL-RMNP several times more
def test_controller_cost_grows_with_complexity(quality):
    # Hahn Figs. 6-8, row 13: PD < MS < CF-RM < FL-RMNP (median in-loop CPU time per step)
    t = {c: quality[("earthquake", c)].controller_time_median for c in CONTROLLERS}
    assert t["PD"] < t["MS"] < t["CF-RM"] < t["FL-RMNP"], {c: f"{v * 1e9:.0f} ns" for c, v in t.items()}
