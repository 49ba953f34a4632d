# Type stubs of the compiled extension (crates/servohex-py), checked against it by
# `python3 -m mypy.stubtest servohex._core` (scripts/test). Documentation lives in the
# wrapping Python modules (config.py, platform.py, signals.py, actuator.py, simulation.py);
# shapes: B = batch, n = legs, N = samples. The TypedDicts (underscore names) exist only here:
# at run time these are plain dicts with exactly these keys.
import os
from collections.abc import Sequence
from typing import Any, Final, NotRequired, Self, TypedDict, final

import numpy as np
from numpy.typing import NDArray

_Array = NDArray[np.float64]

__version__: str
__all__ = [
    "MAX_BATCH",
    "UNCOMMANDED_TOLERANCE",
    "ArgumentError",
    "Config",
    "ConfigError",
    "FileError",
    "ForwardKinematicsError",
    "MechanicsError",
    "Platform",
    "PoseError",
    "RealtimeOptions",
    "RunSpec",
    "RunState",
    "ServohexError",
    "Signal",
    "Simulation",
    "SimulationError",
    "UnstableStepError",
    "__version__",
    "actuator_bench",
    "equilibrium_input",
    "fmu_files",
    "forward_dynamics",
    "geometry",
    "hosted",
    "internal_force_modes",
    "internal_forces",
    "joint_forces",
    "linear_model",
    "linearize",
    "linearize_at_rest",
    "load_plugin",
    "mass_matrix",
    "preset_names",
    "quality",
    "read_at2",
    "read_trajectory_csv",
    "realtime",
    "realtime_options",
    "run_spec",
    "signal_ball",
    "signal_circle",
    "signal_cube_corners",
    "signal_cylinder",
    "signal_defaults",
    "signal_earthquake",
    "signal_feasibility",
    "signal_sine_sweep",
    "signal_step",
    "signal_tabulated",
    "simulate",
    "simulate_many",
    "simulation_names",
    "static_leg_forces",
    "step_info",
    "step_metrics",
    "synthetic_ground_motion",
]

# --- errors (errors.rs); the attributes are set on each raised instance ---------------------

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

class UnstableStepError(ArgumentError):
    substeps: int
    least: int | None

class FileError(ServohexError):
    path: str

# --- config (config.rs) ---------------------------------------------------------------------

def preset_names() -> list[str]: ...

@final
class Config:
    @staticmethod
    def from_toml(text: str) -> Config: ...
    @staticmethod
    def from_file(path: str | os.PathLike[str]) -> Config: ...
    @staticmethod
    def preset(name: str) -> Config: ...
    def to_toml(self) -> str: ...
    def replace(self, overrides: Sequence[tuple[str, str]]) -> Config: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def n_legs(self) -> int: ...
    @property
    def leg_type(self) -> str: ...  # "UPS" | "UPU"
    @property
    def actuator_kind(self) -> str: ...  # "pneumatic" | "hydraulic"

# --- kinematics (platform.rs) ---------------------------------------------------------------

MAX_BATCH: Final[int]  # most rows of one batched Platform or mechanics call

class _PoseReport(TypedDict):
    z: _Array  # (B, n)
    stroke_margin: _Array  # (B, n)
    min_margin: list[float]  # [B]
    condition: list[float]  # [B]
    singularity_margin: list[float]  # [B]
    violations: list[list[tuple[int, float, float, str]]]  # per pose: (leg, z, amount, limit)

@final
class Platform:
    def __new__(cls, config: Config) -> Self: ...
    @property
    def n_legs(self) -> int: ...
    @property
    def stroke(self) -> float: ...
    @property
    def length_at_zero(self) -> float: ...
    @property
    def home_pose(self) -> _Array: ...  # (6,)
    def inverse_kinematics(self, poses: _Array) -> _Array: ...  # (B, 6) -> (B, n)
    def jacobian(self, poses: _Array) -> _Array: ...  # (B, 6) -> (B, n, 6)
    def jacobian_dot_v(self, poses: _Array, velocities: _Array) -> _Array: ...  # (B, 6), (B, 6) -> (B, n)
    def forward_kinematics(
        self,
        z: _Array,  # (B, n)
        guess: _Array,  # (6,)
        *,
        tolerance: float,
        max_iterations: int,
        stroke_tolerance: float,
    ) -> tuple[_Array, list[int], list[float]]: ...  # poses (B, 6), iterations, residuals
    def check_pose(self, poses: _Array) -> _PoseReport: ...
    def check_trajectory(self, times: _Array, poses: _Array) -> None: ...
    def leg_frames(self, poses: _Array) -> tuple[_Array, _Array]: ...  # housing, piston: (B, n, 3, 3) each

# --- mechanics (mechanics.rs); model: "NM" | "RM" (| "NM-DAE" where noted) ------------------

def mass_matrix(platform: Platform, poses: _Array, model: str) -> _Array: ...  # (B, 6) -> (B, 6, 6)
def forward_dynamics(
    platform: Platform,
    poses: _Array,  # (B, 6)
    velocities: _Array,  # (B, 6)
    leg_forces: _Array,  # (B, n)
    model: str,  # also "NM-DAE"
) -> _Array: ...  # (B, 6)

class _JointForces(TypedDict):
    base_force: _Array  # (B, n, 3)
    base_moment: _Array
    middle_force: _Array
    middle_moment: _Array
    top_force: _Array
    top_moment: _Array
    v0_dot: _Array  # (B, 6)
    acceleration_residual: list[float]  # [B]

def joint_forces(platform: Platform, poses: _Array, velocities: _Array, leg_forces: _Array) -> _JointForces: ...
def static_leg_forces(platform: Platform, poses: _Array, model: str) -> _Array: ...  # (B, n); also "NM-DAE"

class _Linearization(TypedDict):
    model: str
    a: _Array  # (12, 12)
    b: _Array  # (12, n)
    x_c: _Array  # (12,)
    u_c: _Array  # (n,)
    f_c: _Array  # (12,)

def linearize_at_rest(platform: Platform, pose: _Array, *, model: str, gain: Sequence[float], damping: Sequence[float]) -> _Linearization: ...
def linearize(
    platform: Platform,
    pose: _Array,
    vel: _Array,
    input: _Array,
    *,
    model: str,
    gain: Sequence[float],
    damping: Sequence[float],
) -> _Linearization: ...
def equilibrium_input(platform: Platform, pose: _Array, *, model: str, gain: Sequence[float], damping: Sequence[float]) -> _Array: ...  # (n,)

# --- linear (linear.rs; documented in servohex.linear) ---------------------------------------

class _LinearModel(TypedDict):
    plant: str
    controller: str | None
    dt: float | None  # None: continuous time; the sample time of a closed loop
    a: _Array  # (nx, nx)
    b: _Array  # (nx, nu)
    c: _Array  # (ny, nx)
    d: _Array  # (ny, nu)
    leg_map: _Array  # (n, 6)
    states: list[tuple[str, str]]  # (name, unit)
    inputs: list[tuple[str, str]]
    outputs: list[tuple[str, str]]
    x_c: _Array  # (nx,)
    u_c: _Array  # (nu,)
    y_c: _Array  # (ny,)
    f_c: _Array  # (nx,)
    pose: _Array  # (6,)
    slope: str  # "mean" | "extend" | "retract"
    kink: bool

def linear_model(
    config: Config,
    *,
    plant: str | None,
    controller: str | None,
    pose: _Array | None,  # (6,)
    slope: str,
    sample_time: float | None,
    hydraulic_valve: str | None,
    chambers: str | None,
    friction: str | None,
    end_stops: bool | None,
) -> _LinearModel: ...

class _Body(TypedDict):
    mass: float
    com: _Array  # (3,)
    inertia: _Array  # (3, 3)
    origin: _Array  # (3,)
    rotation: _Array  # (3, 3)

class _Geometry(TypedDict):
    n_legs: int
    leg_type: str
    base_joints: _Array  # (n, 3)
    table_joints: _Array
    base_joint_axes: _Array
    table_joint_axes: _Array
    length_at_zero: float
    stroke: float
    gravity: float
    pose: _Array  # (6,)
    table: _Body
    housings: list[_Body]
    pistons: list[_Body]

def geometry(platform: Platform, pose: _Array) -> _Geometry: ...

# --- the single-actuator bench (actuator.rs) ------------------------------------------------

class _BenchResult(TypedDict):
    kind: str  # "pneumatic" | "hydraulic"
    status: str  # "completed" | "failed"
    failure_time: float | None
    message: str
    moving_mass: float
    dt: float
    command_unit: str  # "V" | "A" | "m": the unit of `command`
    events: list[tuple[float, str, bool]]  # (time, "lower" | "upper", entering)
    t: _Array  # (N,), and every series below
    z: _Array
    zdot: _Array
    p_i: _Array
    p_ii: _Array
    temp_i: _Array
    temp_ii: _Array
    spool: _Array
    command: _Array
    force: _Array
    friction: _Array
    end_stop: _Array

def actuator_bench(
    config: Config,
    *,
    leg: int,
    mass: float,
    inclination: float,
    step_time: float,
    step_value: float,
    samples: _Array | None,
    samples_dt: float,
    t_end: float,
    dt: float | None,
    record_every: int,
    z0: float | None,
    zdot0: float,
    initial_pressures: tuple[float, float] | None,
    blocked: bool,
    valve: str,  # "LV" | "TV"
    chambers: str,  # "thermal" | "hahn"
    hydraulic_valve: str,  # "servovalve" | "proportional"
) -> _BenchResult: ...

# --- signals (signals.rs) -------------------------------------------------------------------

@final
class Signal:
    @property
    def kind(self) -> str: ...
    @property
    def duration(self) -> float: ...
    @property
    def details(self) -> dict[str, Any]: ...  # keys depend on the kind
    def sample(self, times: _Array) -> tuple[_Array, _Array, _Array, _Array]: ...  # (N,) -> pose, velocity, acceleration, jerk (N, 6)
    def shifted(self, shift: _Array) -> Signal: ...  # (6,)

_GroundRecord = tuple[str, float, _Array]  # name, dt (s), acceleration (N,) in m/s²

def signal_earthquake(
    home: _Array,
    *,
    records: Sequence[_GroundRecord | None] | None,  # x, y, z; None: synthetic
    seed: int,
    record_length: float,
    record_dt: float,
    ground_frequency: float,
    ground_damping: float,
    filter_frequency: float,
    filter_damping: float,
    max_frequency: float,
    rise: float,
    strong_end: float,
    decay: float,
    peak_ground_acceleration: float,
    duration: float,
    start: float | None,
    time_scale: float,
    baseline_order: int,
    taper: float,
    band: Sequence[float],  # 2
    filter_order: int,
    ramp: float,
    displacement_limit: Sequence[float],  # 3
    acceleration_limit: Sequence[float],  # 3
    grid_step: float,
) -> Signal: ...
def signal_sine_sweep(
    home: _Array,
    *,
    f_start: float,
    f_end: float,
    rate: float,
    displacement: Sequence[float],  # 6
    acceleration: Sequence[float],  # 6
    phase: Sequence[float],  # 6
    ramp: float,
) -> Signal: ...
def signal_circle(home: _Array, *, radius: float, axis: Sequence[float], turns: float, period: float, ramp: float, approach: float) -> Signal: ...
def signal_ball(home: _Array, *, radius: float, turns: float, period: float, ramp: float, approach: float) -> Signal: ...
def signal_cylinder(
    home: _Array, *, radius: float, height: float, axis: Sequence[float], turns: float, period: float, ramp: float, approach: float
) -> Signal: ...
def signal_cube_corners(home: _Array, *, edge: float, move_time: float, dwell: float, order: Sequence[int]) -> Signal: ...
def signal_step(home: _Array, *, height: float, dof: int, time: float, rise_time: float, ideal: bool, duration: float) -> Signal: ...
def signal_tabulated(
    home: _Array, times: _Array, pose: _Array, velocity: _Array, acceleration: _Array, jerk: _Array | None
) -> Signal: ...  # times (N,), the others (N, 6)
def read_at2(path: str | os.PathLike[str]) -> _GroundRecord: ...
def read_trajectory_csv(
    path: str | os.PathLike[str], *, columns: Sequence[int | str] | None, delimiter: str | None
) -> tuple[_Array, _Array, list[str], list[str]]: ...  # times (N,), poses (N, 6), header cells, units
def synthetic_ground_motion(
    component: int,
    *,
    seed: int,
    record_length: float,
    record_dt: float,
    ground_frequency: float,
    ground_damping: float,
    filter_frequency: float,
    filter_damping: float,
    max_frequency: float,
    rise: float,
    strong_end: float,
    decay: float,
    peak_ground_acceleration: float,
) -> _GroundRecord: ...

class _Feasibility(TypedDict):
    samples: int
    min_stroke_margin: tuple[float, float, int]  # value (m), time (s), leg
    min_singularity_margin: tuple[float, float]  # value, time (s)
    max_actuator_speed: tuple[float, float, int]  # value (m/s), time (s), leg

def signal_feasibility(
    config: Config,
    signal: Signal,
    *,
    step: float,
    stroke_margin: float,
    min_singularity_margin: float,
    max_actuator_speed: float,
) -> _Feasibility: ...
def signal_defaults() -> dict[str, dict[str, Any]]: ...  # kind -> parameter -> the Rust default

# --- simulation (simulation.rs) -------------------------------------------------------------

@final
class RunSpec: ...  # a described run; can be run once

@final
class RunState:
    def __new__(cls, time: float, x: _Array, u: _Array, contact: Sequence[int]) -> RunState: ...
    @property
    def time(self) -> float: ...
    @property
    def x(self) -> _Array: ...
    @property
    def u(self) -> _Array: ...
    @property
    def contact(self) -> list[int]: ...

@final
class Simulation:
    def __new__(cls, spec: RunSpec, *, external: bool) -> Simulation: ...
    def observe(self) -> tuple[float, dict[str, _Array], dict[str, _Array]]: ...
    def step(self, u: _Array | None = None) -> None: ...
    def play(self, u: NDArray[np.float64]) -> int: ...
    def advance(self, n: int) -> int: ...
    def advance_to(self, t: float) -> int: ...
    def reset(self, state: RunState | None = None) -> None: ...
    def state(self) -> RunState: ...
    def set_state(self, state: RunState) -> None: ...
    def result(self) -> _RunResult: ...
    def copy(self) -> Simulation | None: ...
    @property
    def time(self) -> float: ...
    @property
    def ended(self) -> bool: ...
    @property
    def remaining(self) -> int: ...
    @property
    def n_legs(self) -> int: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def sensors(self) -> list[str]: ...

class _Resolved(TypedDict):
    plant: str
    controller: str
    hydraulic_valve: str | None
    chambers: str | None
    friction: str
    end_stops: bool
    command_quantity: str
    command_unit: str
    t_end: float
    ts: float
    inertia: str  # "exact" | "interpolated"
    substeps: NotRequired[int]  # RK4 only

def run_spec(
    config: Config,
    signal: Signal,
    *,
    design: Config | None,
    plant: str | None,
    controller: str | None,
    controller_object: Any | None,  # servohex.user_controller adapter
    t_end: float | None,
    sample_time: float | None,
    integrator: str,  # "rk4" | "dopri5"
    substeps: int | None,
    rtol: float,
    atol: float,
    h_min: float,
    decimation: int,
    inertia: str | None,  # "exact" | "interpolated"
    settle: float,
    hydraulic_valve: str | None,  # "servovalve" | "proportional"
    chambers: str | None,  # "thermal" | "hahn"
    friction: str | None,  # "stribeck" | "viscous" | "off"
    end_stops: bool | None,
    sensors: Sequence[tuple[str, float, float, int]],  # (name, noise, quantum, hold)
    sensor_seed: int,
    pose_from_fk: bool,
    prestress: tuple[Sequence[float], Sequence[Sequence[float]]] | None = None,  # (times, values per mode)
    failure: tuple[int, float, str, bool] | None = None,  # (leg, time, mode, told)
) -> tuple[RunSpec, _Resolved]: ...
def internal_forces(config: Config, poses: _Array, p_i: _Array, p_ii: _Array) -> _Array: ...  # (B, n - 6)
def internal_force_modes(config: Config, pose: _Array) -> tuple[_Array, list[int]]: ...  # N (n, n - 6), naming legs
def load_plugin(path: str) -> tuple[str, str, list[str], str, str]: ...  # (name, model, sensors, command, unit)

class _RunResult(TypedDict):
    plant: str
    controller: str
    n_legs: int
    command_unit: str
    supply_unit: str  # "kg/s" | "m^3/s"
    t: _Array  # (N,)
    pose: _Array  # (N, 6), and the next six
    pose_ref: _Array
    velocity: _Array
    velocity_ref: _Array
    acceleration: _Array
    acceleration_ref: _Array
    jerk_ref: _Array
    u: _Array  # (N, n), and the next six
    z: _Array
    p_i: _Array
    p_ii: _Array
    spool: _Array
    force: _Array
    supply_flow: _Array
    events: list[tuple[float, int, int]]  # (time, leg, contact)
    controller_time_median: float
    controller_time_p99: float
    wall_time: float
    t_reached: float
    real_time_factor: float
    substeps: int | None  # RK4 steps per sample the run took; None for dopri5 or a refused run
    evaluations: int
    accepted_steps: int
    rejected_steps: int
    error: ServohexError | KeyboardInterrupt | None

def simulate(spec: RunSpec) -> _RunResult: ...
def simulate_many(specs: Sequence[RunSpec]) -> list[_RunResult]: ...

class _Names(TypedDict):
    plants: list[str]
    plant_catalogue: list[tuple[str, str, str, str | None, str, bool]]  # name, description, medium, chambers, friction, end stops
    controllers: list[str]
    controller_catalogue: list[tuple[str, str, list[str], str, str, str]]  # name, model, sensors, command, unit, medium
    integrators: list[str]
    hydraulic_valves: list[str]
    chambers: list[str]
    friction: list[str]
    sensors: list[str]
    commands: list[tuple[str, str]]  # quantity, unit
    # controller, name, key, kind ("value"/"factor"/"switch"), entries of a factor ("all"/"row"/"column"/""),
    # row or column index, (lo, hi), scale ("lin"/"log"), unit, meaning (control/tunable.rs)
    tunable: list[tuple[str, str, str, str, str, int, tuple[float, float], str, str, str]]

def simulation_names() -> _Names: ...

class _Hosted(TypedDict):
    plants: list[str]
    default_plant: str
    default_controller: str
    controllers: list[tuple[str, str | None]]  # name, None or the reason the config cannot host it

def hosted(config: Config) -> _Hosted: ...

# --- realtime (realtime.rs; documented in servohex.realtime) ---------------------------------

@final
class RealtimeOptions: ...  # checked options of a paced run

class _RealtimeReport(TypedDict):
    samples: int
    sample_time: float  # s, as every time below
    late: int
    overruns: int
    start_error_p50: float
    start_error_p99: float
    start_error_max: float
    compute_p50: float
    compute_p99: float
    compute_max: float
    wall_time: float
    spin: float
    udp_local: str | None  # "IP:port"; None (and the counts 0) without a UDP peer
    udp_peer: str | None
    command_deadline: float | None
    packets_sent: int
    packets_received: int
    commands_applied: int
    commands_missing: int
    commands_stale: int
    packets_rejected: int
    first_rejection: str | None

def realtime_options(*, duration: float, spin: float | None, udp_bind: str | None, udp_peer: str | None, command_deadline: float | None) -> RealtimeOptions: ...
def realtime(spec: RunSpec, options: RealtimeOptions) -> tuple[_RunResult, _RealtimeReport]: ...

# metrics (documented in servohex.quality); N = samples, n = legs
UNCOMMANDED_TOLERANCE: Final[float]  # an uncommanded reference coordinate stays within it (m, rad, relative)

class _DofErrors(TypedDict):
    integral: list[float]  # 6, x .. psi
    rms: list[float]
    max: list[float]

class _Decoupling(TypedDict):
    pose_amplitude: float
    acceleration_amplitude: float
    dofs: list[int]  # the uncommanded DOFs, 0..5
    pose_rms: list[float]  # one per entry of dofs
    pose_max: list[float]
    acceleration_rms: list[float]
    acceleration_max: list[float]

class _Quality(TypedDict):
    samples: tuple[int, int]  # start, stop of the window's samples
    t_start: float
    t_end: float
    q_x: float
    q_xdd: float
    pose: _DofErrors
    acceleration: _DofErrors
    decoupling: _Decoupling | None
    consumption: float | None

def quality(
    t: _Array,  # (N,)
    pose: _Array,  # (N, 6)
    pose_ref: _Array,
    acceleration: _Array,
    acceleration_ref: _Array,
    supply_flow: _Array,  # (N, n)
    *,
    t_start: float | None,
    t_end: float | None,
) -> _Quality: ...

class _StepInfo(TypedDict):
    rise_time: float | None
    settling_time: float | None
    settling_min: float | None
    settling_max: float | None
    overshoot: float
    undershoot: float
    peak: float
    peak_time: float
    steady_state_value: float

def step_info(t: _Array, y: _Array, *, settling_threshold: float, rise_limits: tuple[float, float], final_value: float | None) -> _StepInfo: ...

class _StepMetrics(_StepInfo):
    pre_step_offset: float
    final_change: float
    reach_final_time: float | None
    reach_command_time: float | None
    steady_state_error: float
    coupling_x: float
    coupling_y: float

def step_metrics(t: _Array, pose: _Array, pose_ref: _Array, *, dof: int, height: float, time: float, band: float) -> _StepMetrics: ...

# --- FMU export (fmu.rs): (model identifier, GUID, [(path in the archive, content)]) ---------

def fmu_files(
    config: Config,
    *,
    kind: str,
    name: str,
    hydraulic_valve: str | None,
    chambers: str | None,
    friction: str | None,
    end_stops: bool | None,
    sample_time: float | None,
    integrator: str,
    substeps: int | None,
    rtol: float,
    atol: float,
    h_min: float,
) -> tuple[str, str, list[tuple[str, bytes]]]: ...
