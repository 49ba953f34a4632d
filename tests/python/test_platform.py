"""sx.Platform: shapes, every batch row equal to the bit to the single-pose call, FK's guesses,
the stroke report, and errors for bad input. The kinematics themselves (FK inverting IK,
J_t6 and its derivative against finite differences) are tested in the core
(crates/servohex/tests/suite/kinematics.rs)."""

import numpy as np
import pytest

import servohex as sx
from conftest import random_poses


def test_shapes_single_and_batch(platform):
    n = platform.n_legs
    home = platform.home_pose
    assert home.shape == (6,)
    assert platform.inverse_kinematics(home).shape == (n,)
    assert platform.jacobian(home).shape == (n, 6)
    assert platform.jacobian_dot_v(home, np.zeros(6)).shape == (n,)
    poses = random_poses(platform, 7)
    z = platform.inverse_kinematics(poses)
    assert z.shape == (7, n)
    assert platform.jacobian(poses).shape == (7, n, 6)
    assert platform.jacobian_dot_v(poses, np.ones((7, 6))).shape == (7, n)
    assert platform.forward_kinematics(z).shape == (7, 6)
    frames = platform.leg_frames(poses)
    assert frames["housing"].shape == frames["piston"].shape == (7, n, 3, 3)
    report = platform.check_pose(poses)
    assert report["z"].shape == report["stroke_margin"].shape == (7, n)
    assert report["condition"].shape == report["min_margin"].shape == (7,)
    assert len(report["violations"]) == 7
    # a batch row is the single-pose result, to the bit
    v = np.linspace(-0.2, 0.3, 6)
    single = platform.check_pose(poses[3])
    pairs = [
        (z[3], platform.inverse_kinematics(poses[3])),
        (platform.jacobian(poses)[3], platform.jacobian(poses[3])),
        (platform.jacobian_dot_v(poses, np.tile(v, (7, 1)))[3], platform.jacobian_dot_v(poses[3], v)),
        (frames["housing"][3], platform.leg_frames(poses[3])["housing"]),
        (frames["piston"][3], platform.leg_frames(poses[3])["piston"]),
        (report["z"][3], single["z"]),
        (report["condition"][3], single["condition"]),
        (report["singularity_margin"][3], single["singularity_margin"]),
    ]
    for k, (batch, one) in enumerate(pairs):
        assert np.asarray(batch).tobytes() == np.asarray(one).tobytes(), k


def test_fk_of_a_batch_chains_single_solves(platform):
    # each row of a batch starts from the previous row's solution: the same as solving one
    # row at a time from there, to the bit
    poses = random_poses(platform, 50, seed=1)
    z = platform.inverse_kinematics(poses)
    solved = platform.forward_kinematics(z, guess=platform.home_pose)
    guess = platform.home_pose
    for k, zk in enumerate(z):
        one = platform.forward_kinematics(zk, guess=guess)
        assert one.tobytes() == solved[k].tobytes(), k
        guess = one


def test_fk_defaults_to_the_last_solution(platform):
    z = platform.inverse_kinematics(random_poses(platform, 2, seed=2))
    first = platform.forward_kinematics(z[0])
    assert platform.forward_kinematics(z[1]).tobytes() == platform.forward_kinematics(z[1], guess=first).tobytes()


def test_home_pose_is_inside_the_stroke(platform):
    report = platform.check_pose(platform.home_pose)
    assert report["violations"] == []
    # the margins are min(z, stroke - z) of the inverse kinematics' z, to the bit
    z = platform.inverse_kinematics(platform.home_pose)
    margin = np.minimum(z, platform.stroke - z)
    assert report["z"].tobytes() == z.tobytes() and report["stroke_margin"].tobytes() == margin.tobytes()
    assert report["min_margin"] == margin.min() > 0
    assert report["condition"] >= 1.0
    assert report["singularity_margin"] > 0.0
    assert isinstance(report["condition"], float)


def test_pose_outside_the_stroke_is_reported_and_raises_on_a_trajectory():
    platform = sx.Platform(sx.load("hahn-map"))
    high = platform.home_pose + np.array([0, 0, 0.2, 0, 0, 0])
    report = platform.check_pose(high)
    assert {v["leg"] for v in report["violations"]} == set(range(6))
    assert all(v["limit"] == "z = stroke" and v["amount"] > 0 for v in report["violations"])
    assert report["min_margin"] < 0
    with pytest.raises(sx.PoseError, match=r"t = 0\.5 s: leg \d is outside its stroke"):
        platform.check_trajectory([0.0, 0.5], [platform.home_pose, high])
    platform.check_trajectory([0.0, 0.5], [platform.home_pose, platform.home_pose])


def test_bryant_singularity_is_a_pose_error():
    platform = sx.Platform(sx.load("hahn-map"))
    with pytest.raises(sx.PoseError, match="theta"):
        platform.check_pose([0, 0, 0.5, 0, np.pi / 2, 0])


def test_fk_of_an_impossible_z_raises(platform):
    with pytest.raises(sx.ForwardKinematicsError, match=r"leg 0: z = .* outside the stroke"):
        platform.forward_kinematics(np.full(platform.n_legs, platform.stroke * 1.5))
    # alternate legs at the two end stops: the solver reports failure instead of a pose
    z = np.resize([platform.stroke, 0.0], platform.n_legs)
    with pytest.raises(sx.ForwardKinematicsError, match=r"residual \d\.\d+e-\d+ m"):
        platform.forward_kinematics(z, guess=platform.home_pose)
    # the iteration cap
    far = platform.inverse_kinematics(random_poses(platform, 1, seed=4)[0])
    with pytest.raises(sx.ForwardKinematicsError, match="no convergence after 1 iterations"):
        platform.forward_kinematics(far, guess=platform.home_pose, max_iterations=1)


def test_bad_shapes_raise_argument_errors(platform):
    with pytest.raises(sx.ArgumentError, match=r"pose has shape \(5,\)"):
        platform.inverse_kinematics(np.zeros(5))
    with pytest.raises(sx.ArgumentError, match="z has shape"):
        platform.forward_kinematics(np.zeros((2, 2, 6)))
    with pytest.raises(sx.ArgumentError):
        platform.jacobian("not a pose")
    with pytest.raises(TypeError):
        sx.Platform("hahn-map")


def test_exception_hierarchy():
    for cls in (sx.ConfigError, sx.PoseError, sx.ForwardKinematicsError, sx.MechanicsError, sx.SimulationError, sx.ArgumentError, sx.FileError):
        assert issubclass(cls, sx.ServohexError)
        assert cls.__module__ == "servohex"
    assert issubclass(sx.ServohexError, Exception)


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan, 1e300])
def test_non_finite_poses_are_pose_errors_naming_the_coordinate(platform, bad):
    # an infinite pose used to hang check_pose in an SVD of a NaN Jacobian, with the GIL held
    pose = platform.home_pose.copy()
    pose[0] = bad
    for call in (platform.check_pose, platform.inverse_kinematics, platform.jacobian, platform.leg_frames):
        with pytest.raises(sx.PoseError, match=r"p0\[0\] \(x\) = .* m: expected a finite value with \|x\| <= 1000 m"):
            call(pose)
    with pytest.raises(sx.PoseError, match=r"p0\[0\] \(x\)"):
        platform.check_trajectory([0.0, 0.1], np.vstack([platform.home_pose, pose]))
    with pytest.raises(sx.ArgumentError, match=r"vel\[3\] \(omega_x\) = NaN rad/s"):
        platform.jacobian_dot_v(platform.home_pose, [0, 0, 0, np.nan, 0, 0])


def test_angles_beyond_a_full_turn_are_refused(platform):
    pose = platform.home_pose.copy()
    pose[5] = 30.0  # degrees given as radians
    with pytest.raises(sx.PoseError, match=r"p0\[5\] \(psi\) = 30 rad: .* <= 2 pi rad"):
        platform.inverse_kinematics(pose)


@pytest.mark.parametrize(
    ("options", "name"),
    [
        ({"tolerance": float("nan")}, "tolerance"),
        ({"tolerance": 0.0}, "tolerance"),
        ({"tolerance": 1.0}, "tolerance"),
        ({"tolerance": "tight"}, "tolerance"),
        ({"tolerance": 10**400}, "tolerance"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"max_iterations": 10**6}, "max_iterations"),
        ({"max_iterations": 10**30}, "max_iterations"),
        ({"max_iterations": -3}, "max_iterations"),
        ({"max_iterations": 5.5}, "max_iterations"),
        ({"max_iterations": True}, "max_iterations"),
        ({"max_iterations": np.int64(0)}, "max_iterations"),
        ({"stroke_tolerance": float("nan")}, "stroke_tolerance"),
        ({"stroke_tolerance": -1e-3}, "stroke_tolerance"),
    ],
)
def test_fk_options_are_checked_naming_the_option(platform, options, name):
    z = platform.inverse_kinematics(platform.home_pose)
    guess = platform.home_pose + np.array([0.05, 0, 0, 0, 0, 0])
    with pytest.raises(sx.ArgumentError, match=name):
        platform.forward_kinematics(z, guess=guess, **options)
    # with an empty batch too: the options are checked before anything is solved
    with pytest.raises(sx.ArgumentError, match=name):
        platform.forward_kinematics(np.zeros((0, platform.n_legs)), guess=guess, **options)


def test_fk_takes_numpy_integers_and_floats_for_its_options(platform):
    z = platform.inverse_kinematics(platform.home_pose)
    pose = platform.forward_kinematics(z, guess=platform.home_pose, max_iterations=np.int64(20), tolerance=np.float32(1e-9))
    np.testing.assert_allclose(pose, platform.home_pose, atol=1e-9)


def test_fk_with_a_nan_guess_or_z_is_an_error(platform):
    z = platform.inverse_kinematics(platform.home_pose)
    with pytest.raises(sx.PoseError, match=r"guess\[2\] \(z\)"):
        platform.forward_kinematics(z, guess=[0, 0, np.nan, 0, 0, 0])
    z[1] = np.nan
    with pytest.raises(sx.ForwardKinematicsError, match="leg 1: z = NaN"):
        platform.forward_kinematics(z)


def test_batches_beyond_the_cap_are_refused_before_copying(platform):
    # a broadcast view costs no memory; copying it would take 48 GB
    huge = np.broadcast_to(platform.home_pose, (10**9, 6))
    for call in (platform.inverse_kinematics, platform.check_pose, platform.jacobian, platform.mass_matrix):
        with pytest.raises(sx.ArgumentError, match=f"pose has 1000000000 rows: expected at most {sx._core.MAX_BATCH}"):
            call(huge)
    with pytest.raises(sx.ArgumentError, match="at most"):
        platform.forward_dynamics(huge, huge, np.broadcast_to(np.zeros(platform.n_legs), (10**9, platform.n_legs)))
    # at the cap, a batch is evaluated
    at_cap = np.broadcast_to(platform.home_pose, (sx._core.MAX_BATCH, 6))
    assert platform.inverse_kinematics(at_cap[:1000]).shape == (1000, platform.n_legs)


def test_complex_or_ragged_poses_are_argument_errors(platform):
    with pytest.raises(sx.ArgumentError, match="not an array of numbers"):
        platform.inverse_kinematics(platform.home_pose + 1j)
    with pytest.raises(sx.ArgumentError, match="not an array of numbers"):
        platform.inverse_kinematics([[0, 0, 0.5, 0, 0, 0], [0, 0]])
