"""An RK4 step that grows a mode of the plant at the start is refused before the first sample,
and the substeps the error names are the fewest that are not: over the friction's estimates and
beyond them (the friction at rest is the fastest mode of NMNPLV, slope d_k + F_S/v_ε). A config
with ``simulation.step_check = "raise"`` (the pneumatic presets) takes those substeps instead."""

import pytest
from hypothesis import given, settings, strategies as st

import servohex as sx
from servohex.bench import _circle

BASE = sx.load("hahn-map")
SIGNAL = _circle(sx.Platform(BASE).home_pose, 1.0)


def _refusal(cfg, substeps):
    """None when a 2 ms run with ``substeps`` builds and runs, else the fewest substeps the
    refusal names."""
    try:
        sx.simulate(cfg, signal=SIGNAL, t_end=0.002, substeps=substeps)
    except sx.UnstableStepError as e:
        refused = e
    else:
        return None
    message = str(refused)
    assert isinstance(refused, sx.ArgumentError) and refused.substeps == substeps, message
    assert f"RK4 substeps = {substeps} " in message and "is unstable for the mode" in message, message
    assert f"expected substeps >= {refused.least} " in message, message
    return refused.least


@settings(max_examples=15, deadline=None)
@given(
    coulomb=st.floats(10.0, 120.0),
    ratio=st.floats(1.0, 2.0),
    smoothing=st.sampled_from([2e-3, 1e-3, 5e-4]),
    substeps=st.integers(1, 6),
)
def test_the_named_substeps_are_the_fewest_that_run(coulomb, ratio, smoothing, substeps):
    cfg = BASE.replace({"friction.coulomb": coulomb, "friction.static_force": coulomb * ratio, "friction.smoothing_velocity": smoothing})
    least = _refusal(cfg, substeps)
    # the preset's own count (2) raised by its step_check: the fewest from 2 on that run
    raised = sx.simulate(cfg, signal=SIGNAL, t_end=0.002)
    assert raised.options["substeps"] == (_refusal(cfg, 2) or 2)
    if least is None:
        return
    assert least > substeps
    assert _refusal(cfg, least) is None
    assert _refusal(cfg, least - 1) == least


def test_the_adaptive_integrator_runs_where_the_configs_step_is_refused():
    stiff = BASE.replace({"friction.coulomb": 90.0, "friction.static_force": 135.0})
    assert _refusal(stiff, 4) == 6
    r = sx.simulate(stiff, signal=SIGNAL, t_end=0.002, integrator="dopri5")
    assert r.status == "completed"
    refusing = stiff.replace({"simulation.step_check": "refuse"})
    with pytest.raises(sx.UnstableStepError, match=r"RK4 substeps = 2 .*-15763 1/s of plant NMNPLV"):
        sx.simulate(refusing, signal=SIGNAL, t_end=0.002)
    # the preset raises its 2 substeps instead, and the result says so
    raised = sx.simulate(stiff, signal=SIGNAL, t_end=0.002)
    assert raised.status == "completed" and raised.options["substeps"] == 6
    assert raised.integrator_stats["evaluations"] == 2 * 4 * 6
