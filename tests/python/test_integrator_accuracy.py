"""The accuracy (not the speed) of the presets' integrator settings: one simulated second of
NMNPLV + PD (hahn-map) and of NMHY + FORCE through the proportional valve (nanua-hydraulic)
on the circle of `servohex bench`, against Dormand–Prince at rtol = atol = 1e-10."""

import functools

import numpy as np
import pytest

import servohex as sx
from servohex.bench import HYDRAULIC_LOOP, PNEUMATIC_LOOP, _circle, integrator_accuracy

# the target of issue 19 for every faster setting: P0 within 1 µm of the tight reference
TOLERANCE = 1e-6


@pytest.mark.parametrize("loop", [PNEUMATIC_LOOP, HYDRAULIC_LOOP], ids=lambda spec: spec[1])
def test_preset_integrator_stays_within_a_micrometre_of_the_tight_reference(loop):
    reference, preset, coarse = integrator_accuracy(settings=[("preset", {}), ("RK4 × 1", {"substeps": 1})], loops=[loop])
    assert reference.deviation == 0.0 and reference.evaluations > 30_000
    assert preset.deviation < TOLERANCE, preset
    assert preset.end_deviation <= preset.deviation
    # one RK4 step per 1 ms sample grows the fastest mode at rest (the friction's on NMNPLV,
    # -5257 1/s; -3525 1/s on NMHY): refused before the first sample, naming the least substeps
    assert coarse.refused is not None and "expected substeps >= 2" in coarse.refused, coarse
    assert np.isnan(coarse.deviation) and coarse.evaluations == 0


def _least_damping(cfg):
    """ζ of the least damped oscillation (above 20 Hz) of NMHY + FORCE, linearised at rest."""
    model = sx.linearize(cfg, plant="NMHY", hydraulic_valve="proportional", controller="FORCE")
    poles = np.log(np.linalg.eigvals(np.asarray(model.A)).astype(complex)) / cfg.to_dict()["simulation"]["sample_time"]
    return min(-s.real / abs(s) for s in poles if s.imag > 2 * np.pi * 20)


def test_the_hydraulic_loops_damping_sets_the_step_it_needs():
    # The preset's proportional valve (250 Hz, an estimate at the top of its range) leaves the
    # FORCE loop lightly damped, and a lightly damped loop carries every integration error
    # along: RK4 x 2 misses the micrometre there. A valve of 318 Hz damps the loop twice as
    # well, and RK4 x 2 then meets it with margin (docs/performance.md).
    base = sx.load("nanua-hydraulic")
    gaps, damping = {}, {}
    for w in (1571.0, 2000.0):
        cfg = base.replace({"hydraulic.proportional_valve.natural_frequency": w})
        damping[w] = _least_damping(cfg)
        signal = _circle(sx.Platform(cfg).home_pose, 1.0)
        run = functools.partial(sx.simulate, cfg, signal=signal, plant="NMHY", controller="FORCE", t_end=1.0, hydraulic_valve="proportional")
        reference = run(integrator="dopri5", rtol=1e-10, atol=1e-10, h_min=1e-12)
        gaps[w] = float(np.linalg.norm(run(substeps=2).pose[:, :3] - reference.pose[:, :3], axis=1).max())
    assert damping[1571.0] < 0.12 < 0.15 < damping[2000.0], damping
    assert gaps[1571.0] > 10 * TOLERANCE and gaps[2000.0] < TOLERANCE / 3, gaps
