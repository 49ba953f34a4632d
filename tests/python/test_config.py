import pickle
import tomllib

import numpy as np
import pytest

import servohex as sx


def test_presets_are_listed_and_load():
    names = sx.presets()
    assert names == ["hahn-map", "nanua-hydraulic"]
    for name in names:
        cfg = sx.load(name)
        assert cfg.name == name
        assert cfg.n_legs == 6
        assert name in repr(cfg)
    assert sx.load("hahn-map").actuator == "pneumatic"
    assert sx.load("hahn-map").leg_type == "UPS"
    assert sx.load("nanua-hydraulic").actuator == "hydraulic"
    assert sx.load("nanua-hydraulic").leg_type == "UPU"


def test_preset_files_ship_inside_the_package():
    from importlib.resources import files

    folder = files("servohex") / "presets"
    for name in sx.presets():
        text = (folder / f"{name}.toml").read_text(encoding="utf-8")
        assert sx.Config.from_toml(text) == sx.load(name)


def test_load_a_path(tmp_path, preset):
    path = tmp_path / "machine.toml"
    path.write_text(sx.load(preset).replace({"name": "machine"}).to_toml())
    assert sx.load(path).name == "machine"
    assert sx.load(str(path)).name == "machine"


def test_to_toml_round_trip(preset):
    cfg = sx.load(preset)
    text = cfg.to_toml()
    assert sx.Config.from_toml(text) == cfg
    assert tomllib.loads(text) == cfg.to_dict()
    assert pickle.loads(pickle.dumps(cfg)) == cfg


def test_replace_returns_a_new_validated_config():
    cfg = sx.load("hahn-map")
    heavier = cfg.replace({"table.mass": 40})
    assert heavier.to_dict()["table"]["mass"] == 40.0
    assert isinstance(heavier.to_dict()["table"]["mass"], float)
    assert cfg.to_dict()["table"]["mass"] == 30.0  # the original is unchanged
    assert heavier != cfg
    assert sx.Config.from_toml(heavier.to_toml()) == heavier


def test_replace_forms_agree():
    cfg = sx.load("hahn-map")
    a = cfg.replace({"table.mass": 41.5, "leg.stroke": 0.25})
    b = cfg.replace({"table": {"mass": 41.5}, "leg": {"stroke": 0.25}})
    c = cfg.replace(table={"mass": 41.5}, leg={"stroke": 0.25})
    assert a == b == c


def test_replace_value_types():
    cfg = sx.load("hahn-map")
    new = cfg.replace(
        {
            "geometry.home_pose": np.array([0.0, 0.0, 0.51, 0.0, 0.0, 0.0]),
            "simulation.substeps": 8.0,  # integral float for an integer field
            "description": 'a "quoted" test\tmachine',
            "friction.viscous": np.float32(35.0),
            "table.com": (0, 0, 0.01),
            "leg_overrides": [{"leg": 2, "piston": {"mass": 1.5, "com": [0, 0, -0.2], "inertia": np.eye(3) * 0.02}}],
        }
    )
    d = new.to_dict()
    assert d["geometry"]["home_pose"][2] == 0.51
    assert d["simulation"]["substeps"] == 8
    assert d["description"] == 'a "quoted" test\tmachine'
    assert d["friction"]["viscous"] == 35.0
    assert d["table"]["com"] == [0.0, 0.0, 0.01]
    assert d["leg_overrides"][0]["piston"]["mass"] == 1.5


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"table.mass": -1.0}, "table.mass"),
        ({"table.mass": "heavy"}, "table.mass"),
        ({"table.mas": 1.0}, "table.mas"),
        ({"leg.stroke": 0.0}, "leg.stroke"),
        ({"simulation.substeps": 2.5}, "simulation.substeps"),
        ({"geometry.leg_type": "XYZ"}, "geometry.leg_type"),
        ({"gravity": None}, "gravity"),
    ],
)
def test_replace_errors_name_the_field(overrides, field):
    with pytest.raises(sx.ConfigError) as info:
        sx.load("hahn-map").replace(overrides)
    assert field in str(info.value)
    assert info.value.field == field
    assert isinstance(info.value, sx.ServohexError)


def test_range_error_message_has_value_and_range():
    with pytest.raises(sx.ConfigError, match=r"config: table\.mass = -1: a finite value > 0"):
        sx.load("hahn-map").replace({"table.mass": -1})


def test_unknown_preset_lists_the_names():
    with pytest.raises(sx.ConfigError, match="hahn-map, nanua-hydraulic"):
        sx.load("no-such-preset")


def test_malformed_file_and_missing_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(sx.load("hahn-map").to_toml().replace("[table]", "[table]\ncolour = 1"))
    with pytest.raises(sx.ConfigError, match="colour"):
        sx.load(bad)
    with pytest.raises(FileNotFoundError):
        sx.load(tmp_path / "missing.toml")
