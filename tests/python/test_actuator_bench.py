"""The actuator bench from Python: what the bindings convert (units from the core, series,
events, temperatures only for air) and the core's argument errors."""

import numpy as np
import pytest

import servohex as sx
from servohex.actuator import actuator_bench


@pytest.mark.parametrize(
    ("preset", "valve", "unit", "full"),
    [("hahn-map", "servovalve", "V", 5.0), ("nanua-hydraulic", "servovalve", "A", None), ("nanua-hydraulic", "proportional", "m", None)],
)
def test_command_unit_and_series_come_from_the_core(preset, valve, unit, full):
    result = actuator_bench(preset, command=0.5, t_end=0.02, t_step=0.0, hydraulic_valve=valve)
    assert result.status == "completed" and result.command_unit == unit
    n = len(result.t)
    assert n == round(0.02 / result.dt) + 1 and result.t[-1] >= 0.02 - 1e-12
    for name in ("z", "zdot", "p_i", "p_ii", "spool", "command", "force", "friction", "end_stop"):
        assert getattr(result, name).shape == (n,), name
    assert (result.temp_i is None) == (preset == "nanua-hydraulic")
    if full is not None:
        # half of the valve's command_max of the preset, in volts
        assert np.all(result.command == 0.5 * full)


def test_stop_contacts_arrive_as_events_in_time_order():
    result = actuator_bench("hahn-map", command=0.5, t_end=0.5, mass=20.0)
    first = result.events[0]
    assert (first.stop, first.entering) == ("upper", True)
    k = int(np.searchsorted(result.t, first.t))
    assert result.t[k] == first.t and result.z[k] > 0.2 >= result.z[k - 1]
    times = [e.t for e in result.events]
    assert times == sorted(times)


def test_core_errors_name_the_argument():
    with pytest.raises(sx.ArgumentError, match="record_every = 0"):
        actuator_bench("hahn-map", record_every=0)
    with pytest.raises(sx.ArgumentError, match=r"dt = .* s: expected 1e-6 s <= dt"):
        actuator_bench("hahn-map", dt=1e-7)
    # 1 ms grows the friction mode at rest, (d_k + F_S/v_eps)/m = 4021 1/s: refused, with the
    # longest step that is not
    with pytest.raises(sx.UnstableStepError, match=r"friction mode of the bench .* expected dt <= 6.596e-4 s") as caught:
        actuator_bench("hahn-map", dt=1e-3)
    assert (caught.value.substeps, caught.value.least) == (1, 2)
    assert actuator_bench("hahn-map", dt=5e-4).status == "completed"
