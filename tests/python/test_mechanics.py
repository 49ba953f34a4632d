"""Platform mechanics from Python: every batch row equal to the bit to the single-state call,
the linearisation's operating point equal to the static leg forces, the exported geometry,
and errors for bad input. The mechanics themselves (NM against the full-coordinate DAE, the
statics, the joint loads, the mass matrices, LM against finite differences) are tested in the
core (crates/servohex/tests/mechanics_*.rs)."""

import numpy as np
import pytest

import servohex as sx
from conftest import random_poses


def random_states(platform, count, seed):
    """Poses in the workspace, velocities up to 1 m/s and 2 rad/s, leg forces around the
    static ones."""
    rng = np.random.default_rng(seed)
    poses = random_poses(platform, count, seed=seed)
    vel = np.hstack([rng.uniform(-1.0, 1.0, (count, 3)), rng.uniform(-2.0, 2.0, (count, 3))]) / np.sqrt(3.0)
    forces = platform.static_leg_forces(poses) + rng.normal(0.0, 200.0, (count, platform.n_legs))
    return poses, vel, forces


def same_bits(a, b):
    return np.asarray(a).shape == np.asarray(b).shape and np.asarray(a).tobytes() == np.asarray(b).tobytes()


def test_a_batch_row_is_the_single_state_result(platform):
    n = platform.n_legs
    poses, vel, forces = random_states(platform, 8, seed=5)
    k = 2
    for model in ("NM", "RM"):
        m = platform.mass_matrix(poses, model=model)
        assert m.shape == (8, 6, 6)
        assert same_bits(m[k], platform.mass_matrix(poses[k], model=model)), model
    for model in ("NM", "RM", "NM-DAE"):
        acc = platform.forward_dynamics(poses, vel, forces, model=model)
        assert acc.shape == (8, 6)
        assert same_bits(acc[k], platform.forward_dynamics(poses[k], vel[k], forces[k], model=model)), model
        f = platform.static_leg_forces(poses, model=model)
        assert f.shape == (8, n)
        assert same_bits(f[k], platform.static_leg_forces(poses[k], model=model)), model
    loads = platform.joint_forces(poses, vel, forces)
    one = platform.joint_forces(poses[k], vel[k], forces[k])
    for joint in ("base", "middle", "top"):
        for what in ("force", "moment"):
            assert loads[joint][what].shape == (8, n, 3) and one[joint][what].shape == (n, 3)
            assert same_bits(loads[joint][what][k], one[joint][what]), (joint, what)
    assert loads["v0_dot"].shape == (8, 6) and loads["acceleration_residual"].shape == (8,)
    assert same_bits(loads["v0_dot"][k], one["v0_dot"]) and loads["acceleration_residual"][k] == one["acceleration_residual"]


def test_linearize_shapes_and_equilibrium(platform):
    n = platform.n_legs
    home = platform.home_pose
    lin = platform.linearize(home)
    assert isinstance(lin, sx.Linearization) and lin.model == "NM" and lin.input_unit == "N"
    assert lin.A.shape == (12, 12) and lin.B.shape == (12, n)
    assert lin.x_c.shape == lin.f_c.shape == (12,) and lin.u_c.shape == (n,)
    # at rest the operating point's input is the static leg forces, to the bit
    assert same_bits(lin.u_c, platform.static_leg_forces(home))
    assert same_bits(lin.x_c[:6], home) and not lin.x_c[6:].any()
    # pressure input: u_c = F / A_k
    area = 1.5e-3
    lp = platform.linearize(home, "RM", area=area, damping=50.0)
    assert lp.input_unit == "Pa" and lp.model == "RM"
    np.testing.assert_allclose(lp.u_c * area, platform.static_leg_forces(home, "RM"), rtol=1e-12)
    np.testing.assert_allclose(lp.B, platform.linearize(home, "RM").B * area, rtol=1e-9, atol=1e-12)
    # about a moving state: the velocity reaches the core
    moving = platform.linearize(home, vel=[0.1, 0, 0, 0, 0.2, 0])
    assert moving.A.shape == (12, 12) and same_bits(moving.x_c[6:], [0.1, 0, 0, 0, 0.2, 0]) and not np.array_equal(moving.A, lin.A)
    with pytest.raises(sx.ArgumentError, match='"NM", "RM"'):
        platform.linearize(home, "LM")


def test_geometry_for_export(platform):
    cfg = platform.config.to_dict()
    n = platform.n_legs
    g = platform.geometry()
    for key in (
        "n_legs",
        "leg_type",
        "base_joints",
        "table_joints",
        "base_joint_axes",
        "table_joint_axes",
        "length_at_zero",
        "stroke",
        "gravity",
        "pose",
        "table",
        "housings",
        "pistons",
    ):
        assert key in g
    np.testing.assert_allclose(g["base_joints"], cfg["geometry"]["base_joints"])
    np.testing.assert_allclose(g["table_joints"], cfg["geometry"]["table_joints"])
    np.testing.assert_allclose(np.linalg.norm(g["base_joint_axes"], axis=1), 1.0)
    assert len(g["housings"]) == len(g["pistons"]) == n
    masses = g["table"]["mass"] + sum(b["mass"] for b in g["housings"] + g["pistons"])
    expected = cfg["table"]["mass"] + cfg.get("payload", {}).get("mass", 0.0) + n * (cfg["leg"]["housing"]["mass"] + cfg["leg"]["piston"]["mass"])
    assert masses == pytest.approx(expected, rel=1e-12)
    for body in [g["table"], *g["housings"], *g["pistons"]]:
        assert set(body) == {"mass", "com", "inertia", "frame", "origin", "rotation"}
        assert body["com"].shape == (3,) and body["inertia"].shape == (3, 3) and isinstance(body["frame"], str)
        np.testing.assert_allclose(body["rotation"].T @ body["rotation"], np.eye(3), atol=1e-12)
    # placements at the pose: the table at P0, housings at B_i, pistons at the table joints
    pose = platform.home_pose + np.array([0.01, 0.0, 0.0, 0.0, 0.03, 0.0])
    g = platform.geometry(pose)
    np.testing.assert_allclose(g["table"]["origin"], pose[:3])
    a = g["table"]["rotation"]
    for i in range(n):
        np.testing.assert_allclose(g["housings"][i]["origin"], g["base_joints"][i])
        np.testing.assert_allclose(g["pistons"][i]["origin"], pose[:3] + a @ g["table_joints"][i], atol=1e-12)
        leg = g["pistons"][i]["origin"] - g["base_joints"][i]
        np.testing.assert_allclose(g["housings"][i]["rotation"][:, 2], leg / np.linalg.norm(leg), atol=1e-12)


def test_bad_arguments_are_clear_errors(platform):
    home = platform.home_pose
    with pytest.raises(sx.ArgumentError, match='"NM", "RM", "NM-DAE"'):
        platform.forward_dynamics(home, np.zeros(6), np.zeros(platform.n_legs), model="XM")
    with pytest.raises(sx.ArgumentError, match='"NM", "RM"'):
        platform.mass_matrix(home, model="NM-DAE")
    with pytest.raises(sx.ArgumentError, match="leg_forces has shape"):
        platform.forward_dynamics(home, np.zeros(6), np.zeros(3))


@pytest.mark.parametrize("model", ["NM", "RM", "NM-DAE"])
def test_non_finite_forces_and_velocities_are_errors_not_nan(platform, model):
    home = platform.home_pose
    forces = platform.static_leg_forces(home)
    bad = forces.copy()
    bad[2] = np.nan
    with pytest.raises(sx.ArgumentError, match=r"leg_forces\[2\] = NaN N: expected a finite value with \|F\| <= 1e8 N"):
        platform.forward_dynamics(home, np.zeros(6), bad, model=model)
    with pytest.raises(sx.ArgumentError, match=r"v0\[1\] \(y_dot\) = inf m/s"):
        platform.forward_dynamics(home, [0, np.inf, 0, 0, 0, 0], forces, model=model)
    pose = home.copy()
    pose[3] = np.nan
    with pytest.raises(sx.PoseError, match=r"p0\[3\] \(phi\) = NaN rad"):
        platform.forward_dynamics(pose, np.zeros(6), forces, model=model)
    with pytest.raises(sx.PoseError, match=r"p0\[3\] \(phi\)"):
        platform.static_leg_forces(pose, model=model)


def test_mass_matrix_and_linearize_refuse_non_finite_input(platform):
    pose = platform.home_pose.copy()
    pose[2] = np.inf
    with pytest.raises(sx.PoseError, match=r"p0\[2\] \(z\)"):
        platform.mass_matrix(pose)
    with pytest.raises(sx.PoseError, match=r"p0\[2\] \(z\)"):
        platform.geometry(pose)
    with pytest.raises(sx.PoseError, match=r"p0\[2\] \(z\)"):
        platform.linearize(pose)
    with pytest.raises(sx.ArgumentError, match=r"input\[0\]"):
        platform.linearize(platform.home_pose, input=[np.nan] * platform.n_legs)
    with pytest.raises(sx.ArgumentError, match=r"damping\[0\]"):
        platform.linearize(platform.home_pose, damping=-1.0)
    with pytest.raises(sx.ArgumentError, match=r"gain\[0\]"):
        platform.linearize(platform.home_pose, area=np.inf)
