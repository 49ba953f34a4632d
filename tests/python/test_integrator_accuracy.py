"""The accuracy (not the speed) of the presets' integrator settings: one simulated second of
NMNPLV + PD (hahn-map) and of NMHY + FORCE through the proportional valve (nanua-hydraulic)
on the circle of `servohex bench`, against Dormand–Prince at rtol = atol = 1e-10."""

import pytest

from servohex.bench import HYDRAULIC_LOOP, PNEUMATIC_LOOP, integrator_accuracy

# the target of issue 19 for every faster setting: P0 within 1 µm of the tight reference
TOLERANCE = 1e-6


@pytest.mark.parametrize("loop", [PNEUMATIC_LOOP, HYDRAULIC_LOOP], ids=lambda spec: spec[1])
def test_preset_integrator_stays_within_a_micrometre_of_the_tight_reference(loop):
    reference, preset, coarse = integrator_accuracy(settings=[("preset", {}), ("RK4 × 1", {"substeps": 1})], loops=[loop])
    assert reference.deviation == 0.0 and reference.evaluations > 30_000
    assert preset.deviation < TOLERANCE, preset
    assert preset.end_deviation <= preset.deviation
    # the reference resolves what one RK4 step per sample misses (tens of µm and more)
    assert coarse.deviation > 30 * TOLERANCE, coarse
