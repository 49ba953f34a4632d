"""The marking of the shipped presets: every numeric value line says where its number comes
from (``# source: ...``) or that it is an estimate (``# estimate: reason``, with
``range a–b`` where a plausible range is known), and the parsed keys, values and ranges
agree with the loaded config."""

import shutil
from pathlib import Path

import pytest

import servohex as sx
from servohex.sensitivity import MARKERS, preset_values


def _lookup(tree, key):
    for part in key.split("."):
        tree = tree[part]
    return tree


def test_every_numeric_value_line_is_marked(preset):
    lines = preset_values(preset)
    assert len(lines) > 50, "the parser found too few value lines"
    unmarked = [f"line {p.line}: {p.key}" for p in lines if p.marker is None]
    assert not unmarked, f"{preset}: value lines without {' or '.join(MARKERS)}: {unmarked}"


def test_a_removed_marker_is_found(preset, tmp_path):
    # the check above can fail: strip the marker from one estimate and one source line
    path = tmp_path / f"{preset}.toml"
    shutil.copy(Path(sx.__file__).parent / "presets" / f"{preset}.toml", path)
    text = path.read_text(encoding="utf-8")
    path.write_text(text.replace("# estimate: ", "# ", 1).replace("# source: ", "# ", 1), encoding="utf-8")
    unmarked = [p for p in preset_values(path) if p.marker is None]
    assert len(unmarked) == 2
    assert {p.key for p in unmarked} >= {"gravity"}  # the first source line of both presets


def test_parsed_keys_and_values_match_the_config(preset):
    tree = sx.load(preset).to_dict()
    for p in preset_values(preset):
        base, _, index = p.key.partition("[")
        value = _lookup(tree, base)
        if index:
            assert isinstance(value, list) and int(index.rstrip("]")) < len(value), p.key
        else:
            assert p.value == value, p.key


def test_ranges_hold_their_values(preset):
    ranged = [p for p in preset_values(preset) if p.range is not None]
    assert len(ranged) >= 10
    for p in ranged:
        lo, hi = p.range
        assert lo < hi, f"{p.key}: range {lo}–{hi}"
        assert lo <= p.value <= hi, f"{p.key} = {p.value} outside its stated range {lo}–{hi}"
        assert p.marker == "estimate", f"{p.key}: a sourced value with a range is an estimate"


@pytest.mark.parametrize(
    ("key", "wanted"), [("hydraulic.proportional_valve.natural_frequency", (628.0, 1571.0)), ("hydraulic.servovalve.natural_frequency", (628.0, 1257.0))]
)
def test_valve_frequencies_are_marked_estimates_with_ranges(key, wanted):
    (p,) = [p for p in preset_values("nanua-hydraulic") if p.key == key]
    assert p.marker == "estimate"
    assert p.range == wanted


def test_unknown_presets_and_unreadable_files_are_named(tmp_path):
    with pytest.raises(sx.ArgumentError, match=r"'hahn-mapp'.*hahn-map"):
        preset_values("hahn-mapp")
    missing = tmp_path / "missing.toml"
    with pytest.raises(sx.FileError, match=r"missing\.toml"):
        preset_values(missing)
