# Type stubs of the compiled extension. Documentation lives in the wrapping Python modules
# (config.py, platform.py); shapes: B = batch, n = legs.
from typing import Any

import numpy as np
from numpy.typing import NDArray

__version__: str

class ServohexError(Exception): ...

class ConfigError(ServohexError):
    field: str
    value: str
    expected: str

class PoseError(ServohexError): ...
class ForwardKinematicsError(ServohexError): ...
class MechanicsError(ServohexError): ...

class SimulationError(ServohexError):
    time: float

class ArgumentError(ServohexError): ...

class FileError(ServohexError):
    path: str

def preset_names() -> list[str]: ...

class Config:
    @staticmethod
    def from_toml(text: str) -> Config: ...
    @staticmethod
    def from_file(path: str) -> Config: ...
    @staticmethod
    def preset(name: str) -> Config: ...
    def to_toml(self) -> str: ...
    def replace(self, overrides: list[tuple[str, str]]) -> Config: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def n_legs(self) -> int: ...
    @property
    def leg_type(self) -> str: ...
    @property
    def actuator_kind(self) -> str: ...

MAX_BATCH: int  # most rows of one batched Platform or mechanics call

class Platform:
    def __init__(self, config: Config) -> None: ...
    @property
    def n_legs(self) -> int: ...
    @property
    def stroke(self) -> float: ...
    @property
    def length_at_zero(self) -> float: ...
    @property
    def home_pose(self) -> NDArray[np.float64]: ...  # (6,)
    def inverse_kinematics(self, poses: NDArray[np.float64]) -> NDArray[np.float64]: ...  # (B, 6) -> (B, n)
    def jacobian(self, poses: NDArray[np.float64]) -> NDArray[np.float64]: ...  # (B, 6) -> (B, n, 6)
    def jacobian_dot_v(self, poses: NDArray[np.float64], velocities: NDArray[np.float64]) -> NDArray[np.float64]: ...
    def forward_kinematics(
        self,
        z: NDArray[np.float64],  # (B, n)
        guess: NDArray[np.float64],  # (6,)
        *,
        tolerance: float,
        max_iterations: int,
        stroke_tolerance: float,
    ) -> tuple[NDArray[np.float64], list[int], list[float]]: ...  # poses (B, 6), iterations, residuals
    def check_pose(self, poses: NDArray[np.float64]) -> dict[str, object]: ...
    def check_trajectory(self, times: NDArray[np.float64], poses: NDArray[np.float64]) -> None: ...
    def leg_frames(self, poses: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...

# mechanics (documented in servohex.platform); model: "NM" | "RM" (| "NM-DAE" where noted)
def mass_matrix(platform: Platform, poses: NDArray[np.float64], model: str) -> NDArray[np.float64]: ...  # (B, 6) -> (B, 6, 6)
def forward_dynamics(
    platform: Platform,
    poses: NDArray[np.float64],  # (B, 6)
    velocities: NDArray[np.float64],  # (B, 6)
    leg_forces: NDArray[np.float64],  # (B, n)
    model: str,  # also "NM-DAE"
) -> NDArray[np.float64]: ...  # (B, 6)
def joint_forces(
    platform: Platform, poses: NDArray[np.float64], velocities: NDArray[np.float64], leg_forces: NDArray[np.float64]
) -> dict[str, Any]: ...  # {base,middle,top}_{force,moment}: (B, n, 3); v0_dot (B, 6); acceleration_residual [B]
def static_leg_forces(platform: Platform, poses: NDArray[np.float64], model: str) -> NDArray[np.float64]: ...  # (B, n); also "NM-DAE"
def linearize_at_rest(
    platform: Platform, pose: NDArray[np.float64], *, model: str, gain: list[float], damping: list[float]
) -> dict[str, Any]: ...  # model, a (12, 12), b (12, n), x_c (12,), u_c (n,), f_c (12,)
def linearize(
    platform: Platform,
    pose: NDArray[np.float64],
    vel: NDArray[np.float64],
    input: NDArray[np.float64],
    *,
    model: str,
    gain: list[float],
    damping: list[float],
) -> dict[str, Any]: ...
def equilibrium_input(
    platform: Platform, pose: NDArray[np.float64], *, model: str, gain: list[float], damping: list[float]
) -> NDArray[np.float64]: ...  # (n,)
def geometry(platform: Platform, pose: NDArray[np.float64]) -> dict[str, Any]: ...

# simulation (documented in servohex.simulation and servohex.result)
class RunSpec: ...  # a described run; can be run once

def run_spec(
    config: Config,
    signal: Any,  # servohex._core.Signal
    *,
    plant: str,
    controller: str,
    t_end: float,
    sample_time: float,
    integrator: str,  # "rk4" | "dopri5"
    substeps: int,
    rtol: float,
    atol: float,
    h_min: float,
    decimation: int,
    hydraulic_valve: str,  # "servovalve" | "proportional"
    sensors: list[tuple[str, float, float, int]],  # (name, noise, quantum, hold)
    sensor_seed: int,
    pose_from_fk: bool,
) -> RunSpec: ...
def simulate(spec: RunSpec) -> dict[str, Any]: ...  # arrays (N,), (N, 6), (N, n); events; timing; error (exception or None)
def simulate_many(specs: list[RunSpec]) -> list[dict[str, Any]]: ...
def simulation_names() -> dict[str, list[str]]: ...  # plants, controllers, integrators, hydraulic_valves, sensors

# bindings documented elsewhere (servohex.actuator, servohex.signals)
def __getattr__(name: str) -> Any: ...
