"""servohex.sensitivity: a conclusion rerun with one estimated preset value moved.

The sweeps here are tiny (one or two levels); each level of "nanua" is two step runs of 3.5 s
simulated, each level of "hahn" four 16 s earthquake runs (its preset level is the session's
``hahn_runs``, not run again)."""

import math

import pytest

import servohex as sx
from servohex import sensitivity
from servohex.sensitivity import DOCUMENTED, HAHN_ORDER, preset_values, sweep

PROPORTIONAL = "hydraulic.proportional_valve.natural_frequency"


@pytest.fixture(scope="module")
def nanua_valve():
    # the servovalve's 150 Hz and the preset's 250 Hz for the proportional valve
    return sweep("nanua", PROPORTIONAL, [942.0, 1571.0])


def test_nanua_sweep_has_one_row_per_value(nanua_valve):
    s = nanua_valve
    assert s.key == PROPORTIONAL and s.base == 1571.0
    assert [row["value"] for row in s.rows] == [942.0, 1571.0]
    for row, runs in zip(s.rows, s.results, strict=True):
        assert set(runs) == {"RATE", "FORCE"}
        assert runs["RATE"].options["hydraulic_valve"] == "servovalve"
        assert runs["FORCE"].options["hydraulic_valve"] == "proportional"
        moved = sx.Config.from_toml(runs["FORCE"].config_toml).to_dict()["hydraulic"]["proportional_valve"]["natural_frequency"]
        assert moved == row["value"]
        assert {"rate_reach", "force_reach", "shorter", "rate_swing", "force_swing", "holds", "note"} <= set(row)
    assert s.estimate is not None and s.estimate.marker == "estimate" and s.estimate.range == (628.0, 1571.0)
    table = s.markdown().splitlines()
    assert len(table) == 4 and table[0].startswith(f"| {PROPORTIONAL} |")
    assert table[2].startswith("| 942 |") and table[3].startswith("| **1571** |")
    assert table[2].endswith("| 8 | **no** (FORCE not settled) |") and table[3].endswith("| 8 | yes |")
    assert [row["substeps"] for row in s.rows] == [(8,), (8,)]  # the hydraulic preset's fixed count


def test_nanua_preset_reproduces_force_faster(nanua_valve):
    # docs/reproduction.md: RATE 0.239 s, FORCE 0.097 s to their own final height, to the
    # printed digit (the reach times are multiples of the 1 ms sample time)
    preset = nanua_valve.rows[1]
    assert preset["holds"] and preset["note"] == ""
    assert preset["rate_reach"] == pytest.approx(0.239, abs=5e-4)
    assert preset["force_reach"] == pytest.approx(0.097, abs=5e-4)
    assert preset["shorter"] == pytest.approx(100 * (1 - preset["force_reach"] / preset["rate_reach"]))


def test_a_slower_proportional_valve_breaks_only_force(nanua_valve):
    slow, preset = nanua_valve.rows
    # RATE drives the servovalve: the proportional valve is not in its loop
    assert slow["rate_reach"] == preset["rate_reach"]
    assert slow["rate_swing"] == pytest.approx(preset["rate_swing"], rel=1e-9)
    # at 150 Hz the valve lag inside FORCE's 4000 rad/s force loop leaves a limit cycle of
    # about the step's height; at 250 Hz the height settles to a few µm
    assert preset["force_swing"] < 10e-6
    assert slow["force_swing"] > 0.5e-3 and slow["force_swing"] > 100 * preset["force_swing"]
    assert math.isnan(slow["force_reach"]) and math.isnan(slow["shorter"])
    assert not slow["holds"] and "FORCE not settled" in slow["note"]


def test_an_ideal_proportional_valve_leaves_force_unchanged():
    # valve modes far above the force loop (500 Hz, 1 kHz): FORCE's step no longer depends on
    # them; measured 0.136 s and 0.137 s (one sample apart), a swing of 4.22 and 4.25 µm
    fast, faster = sweep("nanua", PROPORTIONAL, [3142.0, 6283.0]).rows
    assert fast["holds"] and faster["holds"]
    assert faster["force_reach"] == pytest.approx(fast["force_reach"], abs=1.5e-3)
    assert faster["force_swing"] == pytest.approx(fast["force_swing"], rel=0.01)


def test_hahn_coulomb_friction_lowers_the_model_based_q_x(hahn_runs):
    # the preset's 30 N: the session's earthquake runs, judged as sweep() judges a level
    preset = sensitivity.HAHN.judge({c: hahn_runs[("earthquake", c)] for c in HAHN_ORDER})
    s = sweep("hahn", "friction.coulomb", [60.0], scaled=("friction.static_force",))
    assert s.base == 30.0
    (high,) = s.rows
    (runs,) = s.results
    assert set(runs) == set(HAHN_ORDER)
    static = sx.Config.from_toml(runs["PD"].config_toml).to_dict()["friction"]["static_force"]
    assert static == pytest.approx(1.5 * 60.0)  # scaled with the Coulomb force
    # twice the preset's friction: the start check raises the preset's RK4 x 2 to x 4
    assert high["substeps"] == (4,) and {r.options["substeps"] for r in hahn_runs.values()} == {2}
    assert s.markdown().splitlines()[2].endswith("| 4 | yes |")
    for row in (preset, high):
        assert row["holds"] and row["order"] == " < ".join(HAHN_ORDER), row
    # FL-RMNP's and CF-RM's model (RM) leaves the Coulomb force out, so their error is
    # a + b F_c and q_x (Hahn eq. 25a) falls by (a + 30 b) / (a + 60 b) from 30 N to 60 N:
    # above 1/2, below 0.6 while the friction carries more than 2/3 of the error at the
    # preset (measured 0.517 for FL-RMNP, 0.558 for CF-RM)
    for name in ("FL-RMNP", "CF-RM"):
        ratio = high[f"q_x_{name}"] / preset[f"q_x_{name}"]
        assert 0.5 < ratio < 0.6, f"{name}: q_x {preset[f'q_x_{name}']:.1f} at 30 N, {high[f'q_x_{name}']:.1f} at 60 N"


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"conclusion": "nanua2"}, ["'nanua2'", "nanua", "hahn"]),
        ({"key": "hydraulic.no_such_value"}, ["hydraulic.no_such_value", "not in the config"]),
        ({"key": "geometry.leg_type"}, ["geometry.leg_type", "'UPU'"]),
        ({"key": "geometry.home_pose"}, ["geometry.home_pose", "single number"]),
        ({"values": []}, ["0 entries", "1 to 20"]),
        ({"values": list(range(600, 621))}, ["21 entries", "1 to 20"]),
        ({"values": [1000.0, float("nan")]}, ["nan", "finite"]),
        ({"values": [1000.0, 1000.0]}, ["repeat"]),
        ({"values": "1000"}, ["'1000'", "list of numbers"]),
        ({"scaled": ["hydraulic.servovalve.no_such"]}, ["hydraulic.servovalve.no_such", "not in the config"]),
    ],
)
def test_bad_sweep_arguments_are_named_before_any_run(kwargs, words):
    arguments = {"conclusion": "nanua", "key": PROPORTIONAL, "values": [1000.0], **kwargs}
    with pytest.raises(sx.ArgumentError) as err:
        sweep(arguments.pop("conclusion"), arguments.pop("key"), arguments.pop("values"), **arguments)
    for word in words:
        assert word in str(err.value)


def test_a_value_the_config_rejects_is_a_config_error():
    with pytest.raises(sx.ConfigError, match=r"hydraulic\.proportional_valve\.damping"):
        sweep("nanua", "hydraulic.proportional_valve.damping", [0.7, -1.0])


def test_documented_sweeps_move_estimates_over_their_ranges():
    marked = {name: {p.key: p for p in preset_values(name)} for name in ("hahn-map", "nanua-hydraulic")}
    covered = set()
    for spec in DOCUMENTED:
        p = marked[sensitivity.CONCLUSIONS[spec.conclusion].preset][spec.key]
        assert p.marker == "estimate", spec.key
        if spec.base:
            continue  # a retuning at another operating point
        assert p.value in spec.values, f"{spec.key}: the preset value {p.value} is not among the levels"
        if p.range is not None:
            assert min(spec.values) <= p.range[0] and max(spec.values) >= p.range[1], f"{spec.key}: levels do not span {p.range}"
        covered.add((spec.conclusion, spec.key))
    assert covered >= {
        ("nanua", PROPORTIONAL),
        ("nanua", "hydraulic.proportional_valve.damping"),
        ("hahn", "pneumatic.valve.natural_frequency"),
        ("hahn", "pneumatic.valve.damping"),
        ("hahn", "friction.coulomb"),
        ("hahn", "pneumatic.dead_volume_i"),
    }
