"""Speed of the installed build on this machine, measured through the public API.

The criterion benchmarks of the Rust core (``scripts/bench``) time one call of each kernel in
isolation. This module answers the user's question instead: how fast is the package I
installed, here? It times

- batched kinematics and mechanics (one Python call over many poses, so the binding's cost
  is spread over the batch and the figure per pose is close to the core's),
- whole closed-loop runs (wall-clock milliseconds per simulated second, and the real-time
  factor), and
- every controller's step inside the loop (median and 99th percentile of the CPU time the
  loop records per step),

and checks on the figures: :func:`cost_order` says whether the controller steps are as
costly in the order of Hahn Figs. 6-8, row 13 (PD < MS < CF-RM < FL-RMNP).

:func:`peers` times the speed targets of the closed loops side by side with MuJoCo on the
same mechanism (:func:`mujoco_model`, the optional ``bench`` extra) and reports them as ratios
of one run; :func:`integrator_accuracy` measures each integrator setting against a tight
Dormand–Prince reference.

Each figure is the median over ``repeat`` repetitions; the spread (min–max) is reported
beside it because shared machines are noisy. The targets are those of the issues, for the
core's criterion figures; a batched or in-loop figure is expected a little above them.
"""

from __future__ import annotations

import functools
import math
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from itertools import pairwise
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import signals, user_controller
from ._core import ServohexError, UnstableStepError
from .config import load
from .platform import Platform
from .simulation import controllers as registered_controllers, simulate

__all__ = [
    "HAHN_COST_ORDER",
    "Accuracy",
    "BenchRow",
    "OrderCheck",
    "PeerRatio",
    "bench",
    "cost_order",
    "integrator_accuracy",
    "mujoco_model",
    "mujoco_table_acceleration",
    "peers",
    "shown",
]

# targets (s) of the issues for the criterion figure of the same kernel
_TARGETS = {
    "IK + J_t6": 150e-9,
    "FK (previous sample as guess)": 2e-6,
    "NM forward dynamics": 1.5e-6,
    "RM forward dynamics": 300e-9,
    "NMNPLV + PD, one simulated second": 20e-3,
    "PD": 100e-9,
    "MS": 150e-9,
    "PVG": 300e-9,
    "CF-RM": 1e-6,
    "CF-NM": 2e-6,
    "FL-RMNP": 2e-6,
    "SM": 2e-6,
    "Python controller call": 5e-6,
}


@dataclass(frozen=True)
class BenchRow:
    """One measured figure."""

    group: str
    """``"kinematics"``, ``"mechanics"``, ``"simulation"`` or ``"controller step"``."""
    name: str
    """What was timed, e.g. ``"IK + J_t6"`` or ``"FL-RMNP"``."""
    median: float
    """Median over the repetitions (s per pose, per state, per simulated second or per step)."""
    low: float
    """Smallest repetition (s)."""
    high: float
    """Largest repetition (s); for a controller step, the median of the per-run p99."""
    target: float | None
    """The issue's target for the core's criterion figure (s), if there is one."""
    note: str
    """How it was measured."""

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


HAHN_COST_ORDER = ("PD", "MS", "CF-RM", "FL-RMNP")
"""Hahn Figs. 6-8, row 13: the CPU time of a controller step grows with the controller's model
content (PD's step uses the prefilter's z_d and z_d' only, MS's z_d'' as well, CF-RM and
FL-RMNP a model of the mechanics)."""


@dataclass(frozen=True)
class OrderCheck:
    """Whether measured figures stand in a claimed order."""

    claim: str
    """What is claimed, e.g. ``"PD < MS < CF-RM < FL-RMNP"`` and where it comes from."""
    holds: bool | None
    """Whether the measured figures are strictly increasing in the claimed order; None when
    one of them was not measured."""
    measured: str
    """The figures in the claimed order, each pair joined by ``<`` or ``>=``, or what was not
    measured."""

    def line(self) -> str:
        """One line for a report: the claim, the verdict and the figures."""
        verdict = "not measured" if self.holds is None else ("holds" if self.holds else "does not hold")
        return f"{self.claim}: {verdict} ({self.measured})"

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def shown(seconds: float) -> str:
    """A time in s as ns, µs or ms with three significant digits; ``-`` for NaN."""
    if not math.isfinite(seconds):
        return "-"
    for scale, unit in ((1e-6, "ns"), (1e-3, "µs"), (1.0, "ms")):
        if seconds < scale:
            return f"{seconds / scale * 1e3:.3g} {unit}"
    return f"{seconds * 1e3:.4g} ms"


def cost_order(rows: Sequence[BenchRow], order: Sequence[str] = HAHN_COST_ORDER) -> OrderCheck | None:
    """Whether the median step times of the controllers in ``order`` (rows of group
    ``"controller step"``) increase in that order; None when ``rows`` time none of them."""
    steps = {r.name: r.median for r in rows if r.group == "controller step" and math.isfinite(r.median)}
    claim = f"controller cost {' < '.join(order)} (Hahn Figs. 6-8, row 13; median CPU time per step)"
    missing = [name for name in order if name not in steps]
    if len(missing) == len(order):
        return None
    if missing:
        return OrderCheck(claim, None, f"{', '.join(missing)} not timed")
    pairs = [f"{'<' if steps[a] < steps[b] else '>='} {b} {shown(steps[b])}" for a, b in pairwise(order)]
    measured = " ".join([f"{order[0]} {shown(steps[order[0]])}", *pairs])
    return OrderCheck(claim, all(steps[a] < steps[b] for a, b in pairwise(order)), measured)


def _row(group: str, name: str, samples: Sequence[float], note: str, high: float | None = None) -> BenchRow:
    return BenchRow(
        group,
        name,
        statistics.median(samples),
        min(samples),
        max(samples) if high is None else high,
        _TARGETS.get(name),
        note,
    )


def _per_item(call: Callable[[], object], items: int, repeat: int) -> list[float]:
    call()  # warm-up: first-touch allocations and caches
    out = []
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        out.append((time.perf_counter() - start) / items)
    return out


def _circle(home: np.ndarray, seconds: float) -> signals.Signal:
    # a 20 mm circle at 2 Hz, ramped in over the first quarter of the run
    return signals.circle(home=home, radius=0.02, period=0.5, turns=2 * seconds, ramp=seconds / 4, approach=seconds / 4)


def bench(
    *,
    preset: str = "hahn-map",
    repeat: int = 5,
    batch: int = 10_000,
    sim_seconds: float = 1.0,
    controllers: Sequence[str] | None = None,
    hydraulic_valve: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[BenchRow]:
    """Measures the installed build; see the module doc.

    Args:
        preset: the machine the kernels and loops run on (a preset name or TOML path); the
            loops are NMNPLV and RMNPTV under PD for a pneumatic machine, NMHY and RMHY under
            RATE (Nanua's PD on the limb lengths) for a hydraulic one.
        repeat: repetitions per figure (≥ 1); the median is reported.
        batch: poses or states per batched call (≥ 100).
        sim_seconds: simulated time per closed-loop run (s, > 0).
        controllers: controllers whose step is timed in the loop, on NMNPLV for a pneumatic
            preset and NMHY for a hydraulic one (default: every controller ``preset`` can host,
            :func:`servohex.controllers`; one that fails to run is reported as skipped).
        hydraulic_valve: the valve of NMHY, ``"servovalve"`` or ``"proportional"`` (default:
            the one that reads each controller's command).
        progress: called with a short label before each figure.

    Returns:
        One :class:`BenchRow` per figure, in measuring order.
    """
    if not (isinstance(repeat, int) and repeat >= 1):
        raise ValueError(f"repeat = {repeat!r}: an integer >= 1")
    if not (isinstance(batch, int) and batch >= 100):
        raise ValueError(f"batch = {batch!r}: an integer >= 100")
    if not (np.isfinite(sim_seconds) and sim_seconds > 0):
        raise ValueError(f"sim_seconds = {sim_seconds!r}: a finite time > 0 s")
    say = progress or (lambda _label: None)
    cfg = load(preset)
    platform = Platform(cfg)
    rng = np.random.default_rng(2005)
    home = platform.home_pose
    poses = home + rng.uniform(-1, 1, (batch, 6)) * np.array([0.02, 0.02, 0.02, 0.03, 0.03, 0.03])
    vels = rng.uniform(-1, 1, (batch, 6)) * np.array([0.2, 0.2, 0.2, 0.5, 0.5, 0.5])
    forces = platform.static_leg_forces(home) + rng.uniform(-50, 50, (batch, platform.n_legs))
    rows: list[BenchRow] = []
    per_pose = f"batched, {batch} poses per call"

    say("IK + J_t6")
    rows.append(_row("kinematics", "IK + J_t6", _per_item(lambda: platform.jacobian(poses), batch, repeat), per_pose))
    # a slowly moving trajectory, each solve starting from the previous one
    path = home + np.outer(np.sin(np.linspace(0, 2 * np.pi, batch)), [0.02, 0.01, 0.01, 0.02, 0.01, 0.02])
    lengths = platform.inverse_kinematics(path)
    say("FK")
    fk = _per_item(lambda: platform.forward_kinematics(lengths, guess=path[0]), batch, repeat)
    rows.append(_row("kinematics", "FK (previous sample as guess)", fk, f"batched trajectory of {batch} samples"))
    for model in ("NM", "RM"):
        say(f"{model} forward dynamics")
        t = _per_item(functools.partial(platform.forward_dynamics, poses, vels, forces, model=model), batch, repeat)
        rows.append(_row("mechanics", f"{model} forward dynamics", t, per_pose.replace("poses", "states")))

    hydraulic = cfg.actuator == "hydraulic"
    loop_plants = ("NMHY", "RMHY") if hydraulic else ("NMNPLV", "RMNPTV")
    loop_controller = "RATE" if hydraulic else "PD"
    for plant in loop_plants:
        say(f"{plant} + {loop_controller}")
        signal = _circle(home, sim_seconds)
        runs = [
            simulate(cfg, signal=signal, plant=plant, controller=loop_controller, t_end=sim_seconds, hydraulic_valve=hydraulic_valve) for _ in range(repeat)
        ]
        per_second = [r.wall_time / r.t_reached for r in runs]
        rows.append(
            _row(
                "simulation",
                f"{plant} + {loop_controller}, one simulated second",
                per_second,
                f"{preset}, circle, {sim_seconds:g} s, {runs[0].options['substeps']} RK4 substeps; real-time factor {1 / statistics.median(per_second):.0f}",
            )
        )

    circle = _circle(home, sim_seconds)
    plant = loop_plants[0]
    for name in controllers if controllers is not None else registered_controllers(cfg):
        say(f"step {name}")
        try:
            runs = [simulate(cfg, signal=circle, plant=plant, controller=name, t_end=sim_seconds, hydraulic_valve=hydraulic_valve) for _ in range(repeat)]
        except ServohexError as exc:
            if controllers is not None:
                raise
            rows.append(BenchRow("controller step", name, float("nan"), float("nan"), float("nan"), None, f"skipped: {str(exc).split(':')[-1].strip()}"))
            continue
        medians = [r.controller_time_median for r in runs]
        p99 = statistics.median(r.controller_time_p99 for r in runs)
        rows.append(_row("controller step", name, medians, f"in the {plant} loop (circle); high = median p99", high=p99))

    # what calling Python from the loop costs: a controller that reads z and z_dot and returns
    # a command it holds, so that the figure is the call (measurements in, command out) alone
    held = np.zeros(platform.n_legs)

    @user_controller.controller(sensors=("z", "z_dot"), name="PY-CALL")
    def call_only(t: float, y: user_controller.Measurements, r: user_controller.Reference) -> np.ndarray:
        return held

    say("Python controller call")
    runs = [simulate(cfg, signal=circle, plant=plant, controller=call_only, t_end=sim_seconds, hydraulic_valve=hydraulic_valve) for _ in range(repeat)]
    p99 = statistics.median(r.controller_time_p99 for r in runs)
    note = f"a Python function returning a held command, in the {plant} loop (circle); high = median p99"
    rows.append(_row("controller step", "Python controller call", [r.controller_time_median for r in runs], note, high=p99))
    return rows


# --- peers: the same mechanism in MuJoCo; the speed targets of issue 19 as ratios of one run ---

PNEUMATIC_LOOP = ("hahn-map", "NMNPLV", "PD", None)
"""Preset, plant, controller and valve of the pneumatic loop of :func:`peers` and
:func:`integrator_accuracy`."""
HYDRAULIC_LOOP = ("nanua-hydraulic", "NMHY", "FORCE", "proportional")
"""The same for the hydraulic loop: Nanua's force control through the proportional valve."""
MUJOCO_DT = 0.25e-3
"""Time step of the MuJoCo runs (s): as often as RK4 × 4 evaluates the plant at the 1 ms sample,
kept whatever substeps the presets take, so that the ratios of different days compare."""


@dataclass(frozen=True)
class PeerRatio:
    """A target of issue 19 as measured in one :func:`peers` run."""

    name: str
    """What is compared, e.g. ``"NMNPLV + PD second / mj_step second"``."""
    value: float
    """The measured ratio (or runs-per-second speedup), from medians of the same run."""
    target: float | None
    """The issue's bound, if any."""
    at_least: bool
    """True when ``target`` is a lower bound (a speedup), False for an upper bound."""
    note: str
    """What the two figures are."""

    @property
    def met(self) -> bool | None:
        """Whether ``value`` meets ``target``; None without a target or a finite value."""
        if self.target is None or not math.isfinite(self.value):
            return None
        return self.value >= self.target if self.at_least else self.value <= self.target

    def to_dict(self) -> dict[str, object]:
        return {**asdict(self), "met": self.met}


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError as exc:
        raise ImportError("the peer comparison needs MuJoCo: pip install 'servohex[bench]' (or pip install mujoco)") from exc
    return mujoco


def _numbers(v: Any) -> str:
    return " ".join(f"{float(x):.17g}" for x in np.ravel(v))


def _inertial(body: dict[str, Any]) -> str:
    i = np.asarray(body["inertia"], dtype=float)
    full = (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
    return f'<inertial pos="{_numbers(body["com"])}" mass="{float(body["mass"]):.17g}" fullinertia="{_numbers(full)}"/>'


def mujoco_model(geometry: dict[str, Any], dt: float = MUJOCO_DT) -> Any:
    """The 1 + 2n bodies of :meth:`servohex.Platform.geometry` (13 for six legs) as a MuJoCo model.

    Each leg is a housing hinged to the world at B_i by a universal joint (a hinge about the
    base joint's fixed axis, then one about the housing's x axis) and a piston sliding along
    the housing's z axis (the joint ``leg{i}``, where the leg force acts); the table is a free
    body whose table joints are tied to the pistons' origins by ``connect`` constraints
    (spherical joints, made stiff: ``solimp`` 0.9999). UPU legs would need a twist
    constraint at the table as well: only UPS geometries are accepted. Contacts are off:
    rigid-body dynamics only, the loop closure solved by MuJoCo's constraint solver.

    Raises:
        ValueError: a UPU geometry or a step ``dt`` that is not a finite time > 0.
        ImportError: MuJoCo is not installed.
    """
    if geometry["leg_type"] != "UPS":
        raise ValueError(f"leg_type = {geometry['leg_type']!r}: the MuJoCo model covers UPS legs only")
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r}: a finite time step > 0 s")
    mujoco = _mujoco()

    def quat(rotation: Any) -> Any:
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(rotation, dtype=float).ravel())
        return q

    legs, ties = [], []
    for i, (housing, piston) in enumerate(zip(geometry["housings"], geometry["pistons"], strict=True)):
        rh = np.asarray(housing["rotation"], dtype=float)
        length = float(rh[:, 2] @ (np.asarray(piston["origin"]) - np.asarray(housing["origin"])))
        axis = rh.T @ np.asarray(geometry["base_joint_axes"][i], dtype=float)
        legs.append(
            f'<body name="housing{i}" pos="{_numbers(housing["origin"])}" quat="{_numbers(quat(rh))}">{_inertial(housing)}'
            f'<joint name="u{i}a" type="hinge" axis="{_numbers(axis)}"/><joint name="u{i}b" type="hinge" axis="1 0 0"/>'
            f'<body name="piston{i}" pos="0 0 {length:.17g}" quat="{_numbers(quat(rh.T @ np.asarray(piston["rotation"])))}">{_inertial(piston)}'
            f'<joint name="leg{i}" type="slide" axis="0 0 1"/></body></body>'
        )
        ties.append(f'<connect body1="piston{i}" body2="table" anchor="0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>')
    table = geometry["table"]
    xml = (
        f'<mujoco model="servohex"><option timestep="{dt:.17g}" gravity="0 0 {-float(geometry["gravity"]):.17g}"><flag contact="disable"/></option>'
        f"<worldbody>{''.join(legs)}"
        f'<body name="table" pos="{_numbers(table["origin"])}" quat="{_numbers(quat(table["rotation"]))}">{_inertial(table)}<freejoint/></body>'
        f"</worldbody><equality>{''.join(ties)}</equality></mujoco>"
    )
    return mujoco.MjModel.from_xml_string(xml)


def mujoco_table_acceleration(model: Any, leg_forces: ArrayLike) -> NDArray[np.float64]:
    """MuJoCo's v0_dot at the model's reference pose at rest with ``leg_forces`` (N) on the
    leg joints: (r_ddot of P0 in R, omega_dot in the table's axes), as
    :meth:`servohex.Platform.forward_dynamics` gives it."""
    mujoco = _mujoco()
    data = mujoco.MjData(model)
    data.qfrc_applied[_leg_dofs(model)] = np.asarray(leg_forces, dtype=float)
    mujoco.mj_forward(model, data)
    table = model.joint(model.body("table").jntadr[0]).dofadr[0]
    return np.array(data.qacc[table : table + 6])


def _leg_dofs(model: Any) -> list[int]:
    legs = sum(1 for j in range(model.njnt) if model.joint(j).name.startswith("leg"))
    return [int(model.joint(f"leg{i}").dofadr[0]) for i in range(legs)]


def _loop_run(loop: tuple[str, str, str, str | None], seconds: float, **options: Any) -> Any:
    preset, plant, controller, valve = loop
    cfg = load(preset)
    return simulate(cfg, signal=_circle(Platform(cfg).home_pose, seconds), plant=plant, controller=controller, t_end=seconds, hydraulic_valve=valve, **options)


# `python -c` of one simulate_many timing in a fresh process: rayon sizes its pool from
# RAYON_NUM_THREADS once per process, so one and two cores are two processes
_MANY = """
import time
import servohex as sx
from servohex.bench import PNEUMATIC_LOOP, _circle
preset, plant, controller, _ = PNEUMATIC_LOOP
cfg = sx.load(preset)
signal = _circle(sx.Platform(cfg).home_pose, {seconds!r})
runs = [dict(config=cfg, signal=signal, plant=plant, controller=controller, t_end={seconds!r})] * {runs!r}
start, cpu = time.perf_counter(), time.process_time()
sx.simulate_many(runs)
print(time.perf_counter() - start, time.process_time() - cpu)
"""


def _many_seconds(threads: int, runs: int, seconds: float) -> tuple[float, float]:
    """Wall and CPU time (s) of one ``simulate_many`` call in a fresh process."""
    env = {**os.environ, "RAYON_NUM_THREADS": str(threads)}
    code = _MANY.format(seconds=seconds, runs=runs)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    wall, cpu = out.strip().splitlines()[-1].split()
    return float(wall), float(cpu)


def peers(
    *,
    rounds: int = 5,
    sim_seconds: float = 1.0,
    batch: int = 10_000,
    many_runs: int = 16,
    progress: Callable[[str], None] | None = None,
) -> tuple[list[BenchRow], list[PeerRatio]]:
    """The speed targets of issue 19 side by side with MuJoCo on the same mechanism.

    Each of ``rounds`` rounds times, one after the other: MuJoCo's ``mj_step`` over
    ``sim_seconds`` at dt = 0.25 ms (the model of :func:`mujoco_model` for the preset of
    :data:`PNEUMATIC_LOOP`, held by its static leg forces: rigid-body dynamics only), its
    ``mj_forward`` (called from Python), NM forward dynamics (batched, ``batch`` states), a
    run of :data:`PNEUMATIC_LOOP` and one of :data:`HYDRAULIC_LOOP` with their presets'
    integrator settings (the core's wall time of the loop). Then ``rounds`` pairs of
    ``simulate_many`` over ``many_runs`` runs, in fresh processes on one and on two rayon
    threads. Figures are medians over the rounds, ratios are of those medians.

    Returns:
        The rows (s per evaluation or per simulated second, group ``"peers"``) and the
        ratios, each with the issue's target.

    Raises:
        ValueError: ``rounds``, ``batch``, ``many_runs`` or ``sim_seconds`` out of range.
        ImportError: MuJoCo is not installed (the ``bench`` extra).
    """
    if not (isinstance(rounds, int) and rounds >= 1):
        raise ValueError(f"rounds = {rounds!r}: an integer >= 1")
    if not (isinstance(batch, int) and batch >= 100):
        raise ValueError(f"batch = {batch!r}: an integer >= 100")
    if not (isinstance(many_runs, int) and many_runs >= 2):
        raise ValueError(f"many_runs = {many_runs!r}: an integer >= 2")
    if not (np.isfinite(sim_seconds) and sim_seconds >= 10 * MUJOCO_DT):
        raise ValueError(f"sim_seconds = {sim_seconds!r}: a finite time >= {10 * MUJOCO_DT:g} s")
    mujoco = _mujoco()
    say = progress or (lambda _label: None)
    cfg = load(PNEUMATIC_LOOP[0])
    platform = Platform(cfg)
    home = platform.home_pose
    model = mujoco_model(platform.geometry(), MUJOCO_DT)
    data = mujoco.MjData(model)
    hold = platform.static_leg_forces(home)
    steps = round(sim_seconds / MUJOCO_DT)
    calls = max(batch // 10, 100)
    rng = np.random.default_rng(2005)
    poses = home + rng.uniform(-1, 1, (batch, 6)) * np.array([0.02, 0.02, 0.02, 0.03, 0.03, 0.03])
    vels = rng.uniform(-1, 1, (batch, 6)) * np.array([0.2, 0.2, 0.2, 0.5, 0.5, 0.5])
    forces = hold + rng.uniform(-50, 50, (batch, platform.n_legs))

    def mj_second() -> float:
        mujoco.mj_resetData(model, data)
        data.qfrc_applied[_leg_dofs(model)] = hold
        mujoco.mj_step(model, data, nstep=40)  # the constraint solver's warm start, as in a running loop
        start = time.perf_counter()
        mujoco.mj_step(model, data, nstep=steps)
        return (time.perf_counter() - start) / sim_seconds

    def mj_forward() -> float:
        start = time.perf_counter()
        for _ in range(calls):
            mujoco.mj_forward(model, data)
        return (time.perf_counter() - start) / calls

    def nm() -> float:
        start = time.perf_counter()
        platform.forward_dynamics(poses, vels, forces, model="NM")
        return (time.perf_counter() - start) / batch

    def loop(spec: tuple[str, str, str, str | None], **options: Any) -> Callable[[], float]:
        def second() -> float:
            r = _loop_run(spec, sim_seconds, **options)
            return float(r.wall_time / r.t_reached)

        return second

    pn_name = f"{PNEUMATIC_LOOP[1]} + {PNEUMATIC_LOOP[2]}, one simulated second"
    hy_name = f"{HYDRAULIC_LOOP[1]} + {HYDRAULIC_LOOP[2]} ({HYDRAULIC_LOOP[3]} valve), one simulated second"
    timed: dict[str, Callable[[], float]] = {
        "MuJoCo mj_step, one simulated second": mj_second,
        "MuJoCo mj_forward": mj_forward,
        "NM forward dynamics": nm,
        pn_name: loop(PNEUMATIC_LOOP),
        hy_name: loop(HYDRAULIC_LOOP),
        f"{pn_name}, inertia exact": loop(PNEUMATIC_LOOP, inertia="exact"),
        f"{hy_name}, inertia exact": loop(HYDRAULIC_LOOP, inertia="exact"),
    }
    for call in timed.values():  # warm-up: first-touch allocations, caches, lazy imports
        call()
    samples: dict[str, list[float]] = {name: [] for name in timed}
    for k in range(rounds):
        say(f"round {k + 1} of {rounds}")
        for name, call in timed.items():
            samples[name].append(call())
    say("simulate_many on one and two threads")
    many: dict[int, list[float]] = {1: [], 2: []}
    many_cpu: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(rounds):
        for threads in many:
            wall, cpu = _many_seconds(threads, many_runs, sim_seconds)
            many[threads].append(wall)
            many_cpu[threads].append(cpu)

    notes = {
        "MuJoCo mj_step, one simulated second": f"dt = {MUJOCO_DT * 1e3:g} ms, {steps} steps in one call, static leg forces, contacts off",
        "MuJoCo mj_forward": f"{calls} calls from Python (the call's own cost included)",
        "NM forward dynamics": f"batched, {batch} states per call",
    }
    pn, hy, many_note = _loop_run(PNEUMATIC_LOOP, 0.01), _loop_run(HYDRAULIC_LOOP, 0.01), f"{many_runs} runs of {sim_seconds:g} s"
    for name, spec, r in ((pn_name, PNEUMATIC_LOOP, pn), (hy_name, HYDRAULIC_LOOP, hy)):
        setting = f"RK4 × {r.options['substeps']}, inertia {r.options['inertia']}"
        notes[name] = f"{spec[0]}, circle, {sim_seconds:g} s, {setting} (preset); the core's wall time of the loop"
        notes[f"{name}, inertia exact"] = "the same with NM's M and q_G + q_W at every stage (inertia exact)"
    targets = {"NM forward dynamics": 0.5e-6, pn_name: 8e-3, hy_name: 15e-3}
    rows = [BenchRow("peers", name, statistics.median(v), min(v), max(v), targets.get(name), notes[name]) for name, v in samples.items()]
    for threads, v in many.items():
        on = f"on {threads} thread{'s' if threads > 1 else ''}"
        rows.append(_row("peers", f"simulate_many {on}, wall per run", [t / many_runs for t in v], many_note))
        rows.append(_row("peers", f"simulate_many {on}, CPU per run", [t / many_runs for t in many_cpu[threads]], f"{many_note}; the process's CPU time"))
    med = {r.name: r.median for r in rows}
    mj_s, mj_f, nm_f, pn_s, hy_s, pn_exact, hy_exact = (med[name] for name in timed)
    ratios = [
        PeerRatio(f"{PNEUMATIC_LOOP[1]} second, preset / inertia exact", pn_s / pn_exact, None, False, "what interpolating M and q over a sample saves"),
        PeerRatio(f"{HYDRAULIC_LOOP[1]} second, preset / inertia exact", hy_s / hy_exact, None, False, "what interpolating M and q over a sample saves"),
        PeerRatio("NM forward dynamics / MuJoCo mj_forward", nm_f / mj_f, None, False, "per evaluation, same mechanism"),
        PeerRatio(f"{PNEUMATIC_LOOP[1]} second / mj_step second", pn_s / mj_s, 0.2, False, "closed loop with actuators against rigid-body only"),
        PeerRatio(f"{HYDRAULIC_LOOP[1]} second / mj_step second", hy_s / mj_s, None, False, "closed loop with actuators against rigid-body only"),
        PeerRatio(f"{HYDRAULIC_LOOP[1]} second / {PNEUMATIC_LOOP[1]} second", hy_s / pn_s, None, False, "the two loops of the issue"),
        PeerRatio(
            "simulate_many runs per second, 2 threads / 1 thread",
            statistics.median(many[1]) / statistics.median(many[2]),
            1.8,
            True,
            f"{many_note}, fresh processes, RAYON_NUM_THREADS; wall time",
        ),
        PeerRatio(
            "simulate_many CPU per run, 2 threads / 1 thread",
            statistics.median(many_cpu[2]) / statistics.median(many_cpu[1]),
            None,
            False,
            "1 when nothing serialises or contends: the wall speedup is then the cores the machine has free",
        ),
    ]
    return rows, ratios


REFERENCE_TOLERANCE = 1e-10
"""rtol = atol of the Dormand–Prince reference of :func:`integrator_accuracy`."""
SETTINGS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("preset", {}),
    ("RK4 × 1", {"substeps": 1}),
    *(
        (f"RK4 × {n}{label}", {"substeps": n, "inertia": inertia})
        for n in (2, 4, 8)
        for label, inertia in ((", inertia exact", "exact"), (", inertia interpolated", "interpolated"))
    ),
    ("Dormand–Prince 1e-6", {"integrator": "dopri5", "rtol": 1e-6, "atol": 1e-6, "inertia": "exact"}),
    ("Dormand–Prince 1e-8", {"integrator": "dopri5", "rtol": 1e-8, "atol": 1e-8, "inertia": "exact"}),
)
"""The integrator settings of :func:`integrator_accuracy`: a label and the options of
:func:`servohex.simulate` (``"preset"``: the config's own, RK4 with ``simulation.substeps``
and ``simulation.inertia``)."""


@dataclass(frozen=True)
class Accuracy:
    """One integrator setting on one loop against the tight reference."""

    loop: str
    """E.g. ``"NMNPLV + PD"``."""
    setting: str
    """A label of :data:`SETTINGS`."""
    evaluations: int
    """Right-hand-side evaluations of the run."""
    deviation: float
    """Largest distance of P0 from the reference's over the recorded samples (m)."""
    end_deviation: float
    """The same at the last sample (m)."""
    seconds: float
    """The core's wall time of the loop (s)."""
    refused: str | None = None
    """Why the core refused the setting before the first sample (an RK4 step that grows a mode
    of the plant at the start, :mod:`servohex.simulation`); the numbers are then NaN."""

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def integrator_accuracy(
    *,
    sim_seconds: float = 1.0,
    settings: Sequence[tuple[str, dict[str, Any]]] = SETTINGS,
    loops: Sequence[tuple[str, str, str, str | None]] = (PNEUMATIC_LOOP, HYDRAULIC_LOOP),
) -> list[Accuracy]:
    """Each setting of ``settings`` on each loop (:data:`PNEUMATIC_LOOP`,
    :data:`HYDRAULIC_LOOP`: the circle of :func:`bench` over ``sim_seconds``) against
    Dormand–Prince at rtol = atol = :data:`REFERENCE_TOLERANCE` of the same run; the first
    row of each loop is the reference itself (deviation 0). A setting the core refuses (an RK4
    step outside its stability region for a mode of the plant at the start) is a row with
    ``refused`` set."""
    if not (np.isfinite(sim_seconds) and sim_seconds > 0):
        raise ValueError(f"sim_seconds = {sim_seconds!r}: a finite time > 0 s")
    out = []
    tight = {"integrator": "dopri5", "rtol": REFERENCE_TOLERANCE, "atol": REFERENCE_TOLERANCE, "h_min": 1e-12, "inertia": "exact"}
    for spec in loops:
        label = f"{spec[1]} + {spec[2]}"
        for name, options in (("Dormand–Prince 1e-10 (reference)", tight), *settings):
            try:
                r = _loop_run(spec, sim_seconds, **options)
            except UnstableStepError as e:
                out.append(Accuracy(label, name, 0, math.nan, math.nan, math.nan, refused=str(e)))
                continue
            if name.endswith("(reference)"):
                ref = r.pose[:, :3]
            gap = np.linalg.norm(r.pose[:, :3] - ref, axis=1)
            out.append(Accuracy(label, name, int(r.integrator_stats["evaluations"]), float(gap.max()), float(gap[-1]), float(r.wall_time)))
    return out
