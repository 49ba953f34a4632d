"""servohex: simulation and control of parallel robots (6-DOF platforms, multi-axes test
facilities) driven by servopneumatic and servohydraulic actuators.

>>> import servohex as sx
>>> cfg = sx.load("hahn-map")
>>> platform = sx.Platform(cfg)
>>> z = platform.inverse_kinematics(cfg.to_dict()["geometry"]["home_pose"])

>>> result = sx.simulate(cfg, plant="NMNPLV", controller="PD", signal=sx.signals.circle())
>>> path = result.save("circle.parquet")
>>> q = sx.quality(result)  # q_x, q_xdd (Hahn eq. 25a, Hahn eq. 25b) and per-DOF errors

All numerics run in the Rust core (``servohex._core``); this package adds the Python API,
the ``servohex`` command line, figures and result files. SI units throughout.
"""

from . import compare, figures, fmu, quality, reproduce, signals, study
from ._core import (
    ArgumentError,
    ConfigError,
    FileError,
    ForwardKinematicsError,
    MechanicsError,
    PoseError,
    ServohexError,
    SimulationError,
    UnstableStepError,
    __version__,
)
from .config import Config, load, presets
from .identification import Identification, identify
from .linear import FrequencyResponse, LinearModel, frequency_response, linearize
from .platform import Linearization, Platform
from .quality import Quality
from .realtime import RealtimeReport, realtime
from .result import EndStopEvent, Result
from .simulation import ControllerInfo, PlantInfo, controller_catalogue, controllers, load_plugin, plant_catalogue, plants, simulate, simulate_many
from .stepping import RunState, Simulation
from .user_controller import controller

__all__ = [
    "ArgumentError",
    "Config",
    "ConfigError",
    "ControllerInfo",
    "EndStopEvent",
    "FileError",
    "ForwardKinematicsError",
    "FrequencyResponse",
    "Identification",
    "LinearModel",
    "Linearization",
    "MechanicsError",
    "PlantInfo",
    "Platform",
    "PoseError",
    "Quality",
    "RealtimeReport",
    "Result",
    "RunState",
    "ServohexError",
    "Simulation",
    "SimulationError",
    "UnstableStepError",
    "__version__",
    "compare",
    "controller",
    "controller_catalogue",
    "controllers",
    "figures",
    "fmu",
    "frequency_response",
    "identify",
    "linearize",
    "load",
    "load_plugin",
    "plant_catalogue",
    "plants",
    "presets",
    "quality",
    "realtime",
    "reproduce",
    "signals",
    "simulate",
    "simulate_many",
    "study",
]
