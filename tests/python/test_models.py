from servohex.models import MODELS


def test_catalogue_names_are_unique_and_kinematics_is_available():
    names = [m.name for m in MODELS]
    assert len(names) == len(set(names))
    assert {"NM", "RM", "LM", "NM-DAE", "TV", "LV", "NP", "LP"} <= set(names)
    assert next(m for m in MODELS if m.name == "IK/FK").available


def test_availability_follows_the_api():
    import servohex

    for model in MODELS:
        if model.entry_point is None:
            assert not model.available
            continue
        module, _, attrs = model.entry_point.partition(":")
        assert module and attrs, model
        if model.available:
            obj = __import__(f"servohex.{module}", fromlist=["_"])
            for attr in attrs.split("."):
                obj = getattr(obj, attr)
            assert callable(obj)
    assert servohex.Platform.forward_kinematics
