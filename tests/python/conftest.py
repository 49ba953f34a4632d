import signal

import numpy as np
import pytest

import servohex as sx
from servohex import compare, sensitivity

# per preset: half-widths of the random pose box around the home pose (m, rad)
POSE_BOX = {
    "hahn-map": np.array([0.04, 0.04, 0.04, 0.12, 0.12, 0.2]),
    "hahn-map-7": np.array([0.04, 0.04, 0.04, 0.12, 0.12, 0.2]),
    "hahn-map-8": np.array([0.04, 0.04, 0.04, 0.12, 0.12, 0.2]),
    "nanua-hydraulic": np.array([0.1, 0.1, 0.1, 0.12, 0.12, 0.2]),
}


@pytest.fixture(params=sx.presets())
def preset(request):
    return request.param


@pytest.fixture
def platform(preset):
    return sx.Platform(sx.load(preset))


def random_poses(platform, count, seed=0):
    """Random poses inside the stroke limits, uniformly in a box around the home pose."""
    rng = np.random.default_rng(seed)
    box = POSE_BOX[platform.config.name]
    poses = platform.home_pose + rng.uniform(-1.0, 1.0, size=(4 * count, 6)) * box
    report = platform.check_pose(poses)
    inside = poses[(report["min_margin"] > 1e-3) & (report["singularity_margin"] > 1e-2)]
    assert len(inside) >= count, "the pose box is too large for the workspace"
    return inside[:count]


@pytest.fixture(scope="session")
def hahn_runs():
    """Hahn sec. 4 on hahn-map, run once per session and shared by the tests that judge it: the
    modified earthquake (16 s) and the motion on the surface of a ball (18 s) on NMNPLV with
    the preset gains, under one controller of each class of Hahn's figures (PD, CF-RM, MS,
    FL-RMNP), as {(signal, controller): Result}. The earthquake runs are those that
    ``sensitivity.sweep("hahn", ...)`` runs at the preset's values."""
    cfg = sx.load("hahn-map")
    quake = sensitivity.HAHN.runs(cfg)
    ball = {c.label: dict(c.arguments) for c in compare.cases(cfg, signals=["ball"], controllers=list(quake), plant="NMNPLV")}
    keys = [("earthquake", c) for c in quake] + [("ball", c) for c in ball]
    return dict(zip(keys, sx.simulate_many([*quake.values(), *ball.values()]), strict=True))


@pytest.fixture
def ctrl_c():
    """Ctrl-C raises KeyboardInterrupt during the test, as in a terminal, also where the tests
    were started with SIGINT ignored (a background job of a non-interactive shell inherits
    SIG_IGN, and Python then installs no handler of its own). A process the test starts gets
    SIGINT's default action (exec resets a handled signal, not an ignored one) and so handles
    it too."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)
