import pickle
import tomllib

import numpy as np
import pytest

import servohex as sx


def test_presets_are_listed_and_load():
    names = sx.presets()
    assert names == ["hahn-map", "nanua-hydraulic", "hahn-map-7", "hahn-map-8"]
    for name in names:
        cfg = sx.load(name)
        assert cfg.name == name
        assert cfg.n_legs == {"hahn-map-7": 7, "hahn-map-8": 8}.get(name, 6)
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
    ("overrides", "field"),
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
    with pytest.raises(sx.ConfigError, match=r"config: table\.mass = -1: a finite value from 1e-6 to 1e4 kg"):
        sx.load("hahn-map").replace({"table.mass": -1})


def test_unknown_preset_lists_the_names():
    with pytest.raises(sx.ConfigError, match="hahn-map, nanua-hydraulic"):
        sx.load("no-such-preset")


def test_malformed_file_and_missing_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(sx.load("hahn-map").to_toml().replace("[table]", "[table]\ncolour = 1"))
    with pytest.raises(sx.ConfigError, match="colour"):
        sx.load(bad)
    with pytest.raises(sx.FileError, match="no such file") as info:
        sx.load(tmp_path / "missing.toml")
    assert info.value.path.endswith("missing.toml")


def test_files_that_are_not_parameter_files_are_servohex_errors(tmp_path):
    with pytest.raises(sx.FileError, match="is a directory"):
        sx.load(tmp_path)
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"name = 'x'\n\xff\xfe\x00\x81 garbage")
    with pytest.raises(sx.ConfigError, match=r"binary.toml, line 2, byte 11: UTF-8 text") as info:
        sx.load(binary)
    assert info.value.field == "toml"
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes(sx.load("hahn-map").to_toml().replace("description = ", "# caf\xe9\ndescription = ").encode("latin-1"))
    with pytest.raises(sx.ConfigError, match="UTF-8"):
        sx.load(latin1)
    huge = tmp_path / "huge.toml"
    huge.write_bytes(b"#" * (2 << 20))
    with pytest.raises(sx.FileError, match="larger than"):
        sx.load(huge)
    with pytest.raises(sx.ArgumentError):
        sx.load(42)


def test_parsing_is_as_strict_as_replace(tmp_path):
    from importlib.resources import files

    text = (files("servohex") / "presets" / "hahn-map.toml").read_text(encoding="utf-8")
    assert "home_pose = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]" in text and "substeps = 2" in text
    seven = text.replace("home_pose = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]", "home_pose = [0, 0, 0.5, 0, 0, 0, 99]")
    with pytest.raises(sx.ConfigError, match=r"geometry.home_pose = 7 entries: an array of 6 entries"):
        sx.Config.from_toml(seven)
    with pytest.raises(sx.ConfigError, match=r"geometry\.home_pose"):
        sx.load("hahn-map").replace({"geometry.home_pose": [0, 0, 0.5, 0, 0, 0, 99]})
    path = tmp_path / "overflow.toml"
    path.write_text(text.replace("substeps = 2", "substeps = 99999999999999999999"))
    with pytest.raises(sx.ConfigError, match=r"overflow.toml, line \d+, column \d+") as info:
        sx.load(path)
    assert info.value.field == "toml"
    with pytest.raises(sx.ConfigError, match=r"line \d+, column \d+"):
        sx.Config.from_toml(text.replace("substeps = 2", "substeps = 4.0"))
    with pytest.raises(sx.ConfigError, match="toml"):
        sx.Config.from_toml(text.encode())


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("simulation.substeps", 99999999999999999999),
        ("simulation.substeps", 10**400),
        ("simulation.substeps", 1e300),
        ("simulation.substeps", float("inf")),
        ("table.mass", 10**400),
        ("table.mass", float("nan")),
        ("name", "\ud800"),
        ("geometry.home_pose", [[[[[[[[[[0.0]]]]]]]]]]),
    ],
)
def test_replace_with_unrepresentable_values_is_a_config_error(key, value):
    with pytest.raises(sx.ConfigError) as info:
        sx.load("hahn-map").replace({key: value})
    assert info.value.field.startswith(key)


def test_replace_needs_a_mapping():
    with pytest.raises(sx.ArgumentError, match="mapping"):
        sx.load("hahn-map").replace([("table.mass", 3.0)])


def test_physically_absurd_values_are_refused_with_their_range():
    nanua = sx.load("nanua-hydraulic")
    with pytest.raises(sx.ConfigError, match=r"hydraulic.supply_pressure = 1e12: a finite value from 1e6 to 1e8 Pa") as info:
        nanua.replace({"hydraulic.supply_pressure": 1e12})
    assert info.value.field == "hydraulic.supply_pressure"
    with pytest.raises(sx.ConfigError, match=r"pneumatic.dead_volume_i = 0: a finite value from 1e-9 to 0.01 m\^3"):
        sx.load("hahn-map").replace({"pneumatic.dead_volume_i": 0.0})
    with pytest.raises(sx.ConfigError, match=r"simulation.sample_time = 1e-12: a finite value from 1e-6 to 1 s"):
        sx.load("hahn-map").replace({"simulation.sample_time": 1e-12})
    with pytest.raises(sx.ConfigError, match=r"simulation.substeps = 1001"):
        sx.load("hahn-map").replace({"simulation.substeps": 1001})
    # on the bounds the values are accepted
    assert nanua.replace({"hydraulic.supply_pressure": 1e8}).to_dict()["hydraulic"]["supply_pressure"] == 1e8
    assert sx.load("hahn-map").replace({"simulation.substeps": 1000}).to_dict()["simulation"]["substeps"] == 1000
