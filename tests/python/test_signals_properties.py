"""Property tests over the signal constructors of servohex.signals, wild values included
(NaN, ±inf, 0, negative, 1e-300, 1e300, huge integers, wrong lengths): each call returns a
Signal or raises a servohex error, and a Signal drives a short run of hahn-map that either
completes with finite recorded arrays or raises a servohex error — never another exception,
never a hang."""

import inspect
import math
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings, strategies as st

import servohex as sx
import servohex.signals as signals

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

RECORDED = ("t", "pose", "pose_ref", "velocity", "velocity_ref", "acceleration", "acceleration_ref", "jerk_ref", "u", "z")

WILD_FLOATS = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 1e-300, 1e300, -1e300, 5e-324, 1.7976931348623157e308]),
    st.floats(allow_nan=True, allow_infinity=True),
)
WILD_INTEGERS = st.one_of(st.sampled_from([-1, 0, 2**32, 2**63, 2**64, -(2**70), 10**400]), st.integers(-1000, 1000))


def wild_for(default):
    """A value for a parameter whose default is ``default``: near it, or wild of its kind (and
    sometimes of another kind)."""
    if isinstance(default, bool):
        return st.one_of(st.booleans(), WILD_INTEGERS, WILD_FLOATS)
    if isinstance(default, int):
        return st.one_of(st.integers(-2, 12), WILD_INTEGERS, WILD_FLOATS)
    if isinstance(default, float):
        return st.one_of(st.floats(0.25, 4.0).map(lambda k: k * default), WILD_FLOATS, WILD_INTEGERS)
    if default is None:
        return st.one_of(st.none(), WILD_FLOATS)
    n = len(default)
    if all(isinstance(v, int) for v in default):  # cube corner order
        return st.lists(st.one_of(st.integers(0, 7), WILD_INTEGERS, WILD_FLOATS), max_size=12)
    scalar = st.one_of(st.floats(0.25, 4.0), WILD_FLOATS)
    return st.one_of(
        st.lists(st.floats(0.25, 4.0), min_size=n, max_size=n).map(lambda k: [a * b for a, b in zip(k, default, strict=True)]),
        st.lists(scalar, min_size=n, max_size=n),
        st.lists(scalar, min_size=0, max_size=n + 2),
        scalar,
    )


def overrides(function, skip=("home",)):
    """Keyword arguments for ``function``: the defaults with zero to two of them replaced."""
    defaults = {
        name: p.default
        for name, p in inspect.signature(function).parameters.items()
        if name not in skip and p.default is not inspect.Parameter.empty and p.kind is inspect.Parameter.KEYWORD_ONLY
    }
    return st.lists(st.sampled_from(sorted(defaults)), max_size=2, unique=True).flatmap(
        lambda names: st.fixed_dictionaries({name: wild_for(defaults[name]) for name in names})
    )


def build_and_run(make):
    """``make()`` returns a Signal or raises a servohex error; a Signal is sampled and drives a
    20 ms run that completes with finite arrays or raises a servohex error."""
    try:
        signal = make()
    except sx.ServohexError:
        return
    assert isinstance(signal, signals.Signal)
    assert math.isfinite(signal.duration) and signal.duration >= 0.0
    r = signal.sample(np.array([0.0, signal.duration / 2, signal.duration, np.inf]))
    assert all(np.isfinite(a).all() for a in (r.pose, r.velocity, r.acceleration, r.jerk))
    try:
        result = sx.simulate("hahn-map", signal=signal, controller="PD", t_end=0.02)
    except sx.ServohexError:
        return
    assert result.status == "completed" and len(result.t) == 21
    for name in RECORDED:
        assert np.isfinite(np.asarray(getattr(result, name))).all(), name


KINDS = {
    "earthquake": signals.earthquake,
    "sine_sweep": signals.sine_sweep,
    "circle": signals.circle,
    "ball": signals.ball,
    "cylinder": signals.cylinder,
    "cube_corners": signals.cube_corners,
    "step": signals.step,
}


@SETTINGS
@given(kind=st.sampled_from(sorted(KINDS)), data=st.data())
def test_signal_constructors_return_a_signal_or_a_servohex_error(kind, data):
    function = KINDS[kind]
    skip = ("home", "x", "y", "z", "fema_p695")
    kwargs = data.draw(overrides(function, skip), label=kind)
    build_and_run(lambda: function(**kwargs))


@SETTINGS
@given(kwargs=overrides(signals.synthetic_ground_motion), component=st.one_of(st.integers(0, 2), WILD_INTEGERS))
def test_recorded_and_synthetic_ground_motions(kwargs, component):
    try:
        g = signals.synthetic_ground_motion(component, **kwargs)
    except sx.ServohexError:
        return
    assert np.isfinite(g.acceleration).all() and g.dt > 0
    build_and_run(lambda: signals.earthquake(y=g, duration=min(8.0, 0.9 * g.dt * (len(g.acceleration) - 1)), ramp=0.5))


# one change to an otherwise valid input, or none: (where, what) with where drawn in [0, 1)
CORRUPTION = st.one_of(st.none(), st.tuples(st.floats(0.0, 0.999), WILD_FLOATS))


@SETTINGS
@given(
    n=st.integers(2, 12),
    data=st.data(),
    with_jerk=st.booleans(),
    corruption=CORRUPTION,
)
def test_tabulated_samples(n, data, with_jerk, corruption):
    steps = data.draw(st.lists(st.floats(1e-3, 0.2), min_size=n - 1, max_size=n - 1), label="steps")
    values = np.array(data.draw(st.lists(st.floats(-0.02, 0.02), min_size=24 * n, max_size=24 * n), label="values"))
    flat = np.concatenate([[0.0], steps, values])
    if corruption is not None:
        where, value = corruption
        flat[int(where * len(flat))] = value
    with np.errstate(all="ignore"):
        t = np.cumsum(flat[:n])
    block = flat[n:].reshape(4, n, 6)
    build_and_run(lambda: signals.tabulated(t, block[0], block[1], block[2], block[3] if with_jerk else None))


TOKENS = st.one_of(WILD_FLOATS.map(repr), st.sampled_from(["", "nan", "inf", "0,5", "abc", '"1"', "1e400", "1;2"]))
HEADERS = st.sampled_from(
    [
        "",
        "t,x,y,z,phi,theta,psi",
        ",t,x,y,z,phi,theta,psi",
        "t [ms],x [mm],y [mm],z [mm],phi [deg],theta,psi",
        "time_s,x_mm,y,z,phi,theta,psi",
        "t,x,x,y,z,phi,theta",
        "t [h],x,y,z,phi,theta,psi",
        "a,b,c,d,e,f,g",
    ]
)


@SETTINGS
@given(
    header=HEADERS,
    n=st.one_of(st.integers(6, 14), st.integers(0, 6)),
    data=st.data(),
    change=st.one_of(st.none(), st.tuples(st.floats(0.0, 0.999), st.floats(0.0, 0.999), st.one_of(TOKENS, st.none()))),
    raw=st.one_of(st.none(), st.none(), st.none(), st.binary(max_size=64)),
)
def test_trajectory_files(header, n, data, change, raw):
    """Mostly valid files (increasing times, small offsets) with at most one cell changed
    (to a wild token, or removed), or arbitrary bytes."""
    index = header.startswith(",")
    rows = [[str(k)] * index + [repr(0.05 * k)] + [repr(v) for v in data.draw(st.lists(st.floats(-0.01, 0.01), min_size=6, max_size=6))] for k in range(n)]
    if change is not None and rows:
        r, c, token = change
        row = rows[int(r * len(rows))]
        if token is None:
            del row[int(c * len(row))]
        else:
            row[int(c * len(row))] = token
    content = raw if raw is not None else ("\n".join(([header] if header else []) + [",".join(row) for row in rows]) + "\n").encode()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "traj.csv"
        path.write_bytes(content)
        build_and_run(lambda: signals.from_csv(path, tolerance=0.0))
