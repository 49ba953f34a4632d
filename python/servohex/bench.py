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

Each figure is the median over ``repeat`` repetitions; the spread (min–max) is reported
beside it because shared machines are noisy. The targets are those of the issues, for the
core's criterion figures; a batched or in-loop figure is expected a little above them.
"""

from __future__ import annotations

import functools
import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from itertools import pairwise

import numpy as np

from . import signals, user_controller
from ._core import ServohexError
from .config import load
from .platform import Platform
from .simulation import controllers as registered_controllers, simulate

__all__ = ["HAHN_COST_ORDER", "BenchRow", "OrderCheck", "bench", "cost_order", "shown"]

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
