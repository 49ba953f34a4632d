"""The findings of Hahn 2005 sec. 4 as acceptance tests (marked ``paper``): on hahn-map with
the simulation plant NMNPLV and the preset gains, for the modified earthquake (16 s) and
the motion on the surface of a ball, the quality indices (Hahn eq. 25a, Hahn eq. 25b) order
the controllers as the paper's conclusions 1, 2 and 4 state. The runs are the session's
(``hahn_runs`` in conftest.py). The controller cost of row 13 of Figs. 6-8 (CPU time per
step) is a measurement of the machine, reported by ``servohex bench``, not tested here.

These compare controllers; a failure means a controller or the preset gains changed
behaviour, not that the bound should move.
"""

import pytest

import servohex as sx

pytestmark = pytest.mark.paper

CONTROLLERS = ("PD", "MS", "CF-RM", "FL-RMNP")
SIGNALS = ("earthquake", "ball")


@pytest.fixture(scope="module")
def quality(hahn_runs):
    return {k: sx.quality(r) for k, r in hahn_runs.items()}


@pytest.mark.parametrize("signal", SIGNALS)
def test_feedback_linearisation_is_by_far_the_best_tracking(quality, signal):
    q = {c: quality[(signal, c)].q_x for c in CONTROLLERS}
    # conclusion 4 (FL by far best) against conclusion 1 (PD poor)
    assert q["FL-RMNP"] >= 3 * q["PD"], q
    # the actuator dynamics in the model matter more than the mechanics (CF-RM)
    assert q["FL-RMNP"] > q["CF-RM"], q


@pytest.mark.parametrize("signal", SIGNALS)
def test_the_multi_sensor_controller_improves_on_pd(quality, signal):
    # conclusion 2: quality grows with the controller's model content
    q = {c: quality[(signal, c)].q_x for c in CONTROLLERS}
    assert q["MS"] > q["PD"], q


@pytest.mark.parametrize("signal", SIGNALS)
def test_feedback_linearisation_tracks_accelerations_better_than_pd(quality, signal):
    q = {c: quality[(signal, c)].q_xdd for c in CONTROLLERS}
    assert q["FL-RMNP"] > q["PD"], q
