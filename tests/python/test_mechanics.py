"""Platform mechanics from Python: mass matrix, forward dynamics NM vs NM-DAE, static leg
forces, joint loads, LM and the exported geometry."""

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


def test_mass_matrix_is_symmetric_positive_definite_and_rm_differs(platform):
    poses = random_poses(platform, 20, seed=4)
    for model in ("NM", "RM"):
        m = platform.mass_matrix(poses, model=model)
        assert m.shape == (20, 6, 6)
        np.testing.assert_allclose(m, np.transpose(m, (0, 2, 1)), rtol=0, atol=1e-12 * np.abs(m).max())
        assert np.linalg.eigvalsh(m).min() > 0
        np.testing.assert_array_equal(platform.mass_matrix(poses[5], model=model), m[5])
    nm, rm = platform.mass_matrix(poses), platform.mass_matrix(poses, "RM")
    # the legs add mass: NM - RM is positive semi-definite and not zero
    assert np.abs(nm - rm).max() > 1e-3 * np.abs(rm).max()
    assert np.linalg.eigvalsh(nm - rm).min() > -1e-9
    # RM's translational block is the table's mass (with payload) times the identity
    cfg = platform.config.to_dict()
    m0 = cfg["table"]["mass"] + cfg.get("payload", {}).get("mass", 0.0)
    np.testing.assert_allclose(rm[:, :3, :3], np.broadcast_to(np.eye(3) * m0, (20, 3, 3)), atol=1e-12)


def test_nm_forward_dynamics_equals_nm_dae(platform):
    poses, vel, forces = random_states(platform, 8, seed=5)
    nm = platform.forward_dynamics(poses, vel, forces)
    dae = platform.forward_dynamics(poses, vel, forces, model="NM-DAE")
    assert nm.shape == dae.shape == (8, 6)
    scale = np.abs(dae).max(axis=1, keepdims=True)
    assert np.abs(nm - dae).max() / scale.min() < 1e-9
    np.testing.assert_array_equal(platform.forward_dynamics(poses[2], vel[2], forces[2]), nm[2])


def test_static_leg_forces_hold_the_pose(platform):
    poses = random_poses(platform, 6, seed=6)
    zero = np.zeros_like(poses)
    for model in ("NM", "RM"):
        f = platform.static_leg_forces(poses, model=model)
        assert f.shape == (6, platform.n_legs)
        acc = platform.forward_dynamics(poses, zero, f, model=model)
        assert np.abs(acc).max() < 1e-9
    # the full-coordinate statics agree with NM's, and hold the pose in NM-DAE too
    f_nm = platform.static_leg_forces(poses)
    f_dae = platform.static_leg_forces(poses, model="NM-DAE")
    np.testing.assert_allclose(f_dae, f_nm, rtol=1e-9, atol=1e-9 * np.abs(f_nm).max())
    assert np.abs(platform.forward_dynamics(poses, zero, f_nm, model="NM-DAE")).max() < 1e-8


def test_joint_forces_balance_the_weights_at_rest(platform):
    pose = random_poses(platform, 1, seed=7)[0]
    f = platform.static_leg_forces(pose)
    loads = platform.joint_forces(pose, np.zeros(6), f)
    n = platform.n_legs
    for joint in ("base", "middle", "top"):
        assert loads[joint]["force"].shape == loads[joint]["moment"].shape == (n, 3)
    assert np.abs(loads["v0_dot"]).max() < 1e-8 and loads["acceleration_residual"] < 1e-9
    g = platform.geometry(pose)
    gravity = g["gravity"]
    total = g["table"]["mass"] + sum(b["mass"] for b in g["housings"] + g["pistons"])
    # the table rests on the top joints; the ground carries everything through the base joints
    np.testing.assert_allclose(loads["top"]["force"].sum(axis=0), [0, 0, g["table"]["mass"] * gravity], atol=1e-6)
    np.testing.assert_allclose(loads["base"]["force"].sum(axis=0), [0, 0, total * gravity], atol=1e-6)
    # a spherical joint transmits no moment
    if platform.config.leg_type == "UPS":
        assert np.abs(loads["top"]["moment"]).max() < 1e-6
    # batch form
    batch = platform.joint_forces(np.array([pose, pose]), np.zeros((2, 6)), np.array([f, f]))
    assert batch["top"]["force"].shape == (2, n, 3) and batch["acceleration_residual"].shape == (2,)


def test_linearize_shapes_and_equilibrium(platform):
    n = platform.n_legs
    home = platform.home_pose
    lin = platform.linearize(home)
    assert isinstance(lin, sx.Linearization) and lin.model == "NM" and lin.input_unit == "N"
    assert lin.A.shape == (12, 12) and lin.B.shape == (12, n)
    assert lin.x_c.shape == lin.f_c.shape == (12,) and lin.u_c.shape == (n,)
    np.testing.assert_allclose(lin.u_c, platform.static_leg_forces(home), rtol=1e-12)
    assert np.abs(lin.f_c).max() < 1e-9
    # kinematic rows: p0_dot = T0 v0 (identity at a level pose), no direct input
    np.testing.assert_allclose(lin.A[:6, 6:], np.eye(6), atol=1e-12)
    assert np.abs(lin.B[:6]).max() == 0.0
    # pressure input: u_c = F / A_k
    area = 1.5e-3
    lp = platform.linearize(home, "RM", area=area, damping=50.0)
    assert lp.input_unit == "Pa" and lp.model == "RM"
    np.testing.assert_allclose(lp.u_c * area, platform.static_leg_forces(home, "RM"), rtol=1e-12)
    np.testing.assert_allclose(lp.B, platform.linearize(home, "RM").B * area, rtol=1e-9, atol=1e-12)
    # about a moving state
    moving = platform.linearize(home, vel=[0.1, 0, 0, 0, 0.2, 0])
    assert moving.A.shape == (12, 12) and np.abs(moving.f_c[:6]).max() > 0
    with pytest.raises(sx.ArgumentError, match='"NM", "RM"'):
        platform.linearize(home, "LM")


def test_geometry_for_export(platform):
    cfg = platform.config.to_dict()
    n = platform.n_legs
    g = platform.geometry()
    for key in ("n_legs", "leg_type", "base_joints", "table_joints", "base_joint_axes", "table_joint_axes",
                "length_at_zero", "stroke", "gravity", "pose", "table", "housings", "pistons"):
        assert key in g
    np.testing.assert_allclose(g["base_joints"], cfg["geometry"]["base_joints"])
    np.testing.assert_allclose(g["table_joints"], cfg["geometry"]["table_joints"])
    np.testing.assert_allclose(np.linalg.norm(g["base_joint_axes"], axis=1), 1.0)
    assert len(g["housings"]) == len(g["pistons"]) == n
    masses = g["table"]["mass"] + sum(b["mass"] for b in g["housings"] + g["pistons"])
    expected = cfg["table"]["mass"] + cfg.get("payload", {}).get("mass", 0.0) + n * (
        cfg["leg"]["housing"]["mass"] + cfg["leg"]["piston"]["mass"]
    )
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
