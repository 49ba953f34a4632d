"""Properties of the public surface under arbitrary numbers.

- ``Config.replace`` of any numeric value of either preset (keys and array elements taken from
  the presets themselves) with any float, followed by a short run, ends in a servohex error or
  in a result whose recorded arrays are finite (and non-empty when it completed);
- poses, velocities and leg forces of any value give finite kinematics and mechanics or a
  servohex error.

Never another exception type, never a hang.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import servohex as sx

# the plant and controller of a short run on each preset
RUNS = {"hahn-map": ("NMNPLV", "PD"), "nanua-hydraulic": ("NMHY", "RATE")}


def _leaves(tree: Any, key: str, index: tuple[int, ...], out: list) -> None:
    if isinstance(tree, dict) and not index:
        for k, v in tree.items():
            _leaves(v, f"{key}.{k}" if key else k, (), out)
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            _leaves(v, key, (*index, i), out)
    elif isinstance(tree, (int, float)) and not isinstance(tree, bool):
        out.append((key, index, float(tree), isinstance(tree, int)))


LEAVES = []
for _name in RUNS:
    _found: list = []
    _leaves(sx.load(_name).to_dict(), "", (), _found)
    LEAVES += [(_name, *leaf) for leaf in _found]


def _replacement(preset: str, key: str, index: tuple[int, ...], x: float) -> Any:
    """The value for ``key``: ``x`` itself, or the preset's array with element ``index`` set."""
    node: Any = sx.load(preset).to_dict()
    for part in key.split("."):
        node = node[part]
    if not index:
        return x
    array = copy.deepcopy(node)
    target = array
    for i in index[:-1]:
        target = target[i]
    target[index[-1]] = x
    return array


@st.composite
def replacements(draw):
    preset, key, index, value, integer = draw(st.sampled_from(LEAVES))
    x = draw(
        st.one_of(
            st.floats(allow_nan=True, allow_infinity=True),
            st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e300, 5e-324]),
            st.floats(-12.0, 12.0).map(lambda e: value * 10.0**e),
            st.floats(-2.0, 2.0).map(lambda s: value * s),
        )
    )
    if integer and math.isfinite(x) and abs(x) < 2**62:
        x = int(x)
    return preset, key, index, x


def _finite_arrays(result: sx.Result) -> None:
    columns = result.columns()
    assert columns, "a result without columns"
    for name, values in columns.items():
        a = np.asarray(values, dtype=float)
        assert np.isfinite(a).all(), f"{name} holds non-finite values in a {result.status} result"
    if result.status == "completed":
        assert len(result.t) > 0, "a completed run recorded nothing"
    else:
        assert result.error, "a failed run without a message"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(replacements())
def test_replace_any_numeric_value_then_a_short_run(case):
    preset, key, index, x = case
    try:
        cfg = sx.load(preset).replace({key: _replacement(preset, key, index, x)})
    except sx.ConfigError as exc:
        # either outcome holds the property: a refused value names its field
        assert exc.field.startswith(key) or key in exc.expected, f"{key}{list(index)} = {x}: {exc}"  # noqa: PT017
        return
    plant, controller = RUNS[preset]
    signal = sx.signals.step(time=0.005, rise_time=0.005, height=0.001)
    try:
        result = sx.simulate(cfg, signal=signal, t_end=0.02, plant=plant, controller=controller, raise_on_error=False)
    except sx.ServohexError:
        return
    _finite_arrays(result)


def _pose_values():
    wild = st.floats(allow_nan=True, allow_infinity=True)
    near = st.floats(-0.05, 0.05)
    return st.lists(st.one_of(near, near, wild), min_size=6, max_size=6)


@pytest.mark.parametrize("preset", list(RUNS))
@settings(max_examples=20, deadline=None)
@given(
    offset=_pose_values(),
    vel=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=6, max_size=6),
    force=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1e5, 1e5)),
)
def test_any_pose_gives_finite_kinematics_and_mechanics_or_a_servohex_error(preset, offset, vel, force):
    platform = _platform(preset)
    pose = platform.home_pose + np.asarray(offset)
    calls = [
        lambda: platform.inverse_kinematics(pose),
        lambda: platform.jacobian(pose),
        lambda: platform.check_pose(pose)["z"],
        lambda: platform.check_pose(pose)["singularity_margin"],
        lambda: platform.mass_matrix(pose),
        lambda: platform.mass_matrix(pose, model="RM"),
        lambda: platform.forward_kinematics(platform.inverse_kinematics(pose), guess=platform.home_pose),
        lambda: platform.forward_dynamics(pose, np.asarray(vel) * 1e-3, np.full(platform.n_legs, force)),
        lambda: platform.forward_dynamics(pose, np.zeros(6), np.full(platform.n_legs, force), model="RM"),
        lambda: platform.jacobian_dot_v(pose, vel),
    ]
    for call in calls:
        try:
            out = call()
        except sx.ServohexError:
            continue
        assert np.isfinite(np.asarray(out, dtype=float)).all(), f"non-finite output at pose {pose}"


_PLATFORMS: dict[str, sx.Platform] = {}


def _platform(preset: str) -> sx.Platform:
    if preset not in _PLATFORMS:
        _PLATFORMS[preset] = sx.Platform(sx.load(preset))
    return _PLATFORMS[preset]
