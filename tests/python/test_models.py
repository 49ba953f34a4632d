"""servohex.models: the catalogue of model names and which of them this version runs."""

from servohex.models import MODELS, Model


def test_catalogue_names_are_unique_and_cover_both_papers():
    names = [m.name for m in MODELS]
    assert len(names) == len(set(names))
    assert {"IK/FK", "NM", "RM", "LM", "NM-DAE", "TV", "LV", "NP", "LP"} <= set(names)


def test_every_model_is_run_by_the_entry_point_it_names():
    # a renamed or removed function makes its model unavailable: every catalogued model has one
    assert [m.name for m in MODELS if not m.available] == []


def test_a_missing_entry_point_is_not_available():
    assert Model("IK/FK", "kinematics", "", "platform:Platform.forward_kinematics").available
    for entry_point in (None, "platform:Platform.no_such_method", "no_such_module:simulate", "platform:NoSuchClass.method"):
        assert not Model("X", "kinematics", "", entry_point).available, entry_point
