"""``servohex run``: one simulation run of a preset (plant, controller, command input), with
the result, a summary and a figure written under ``--out``.

Progress: the Rust loop runs a whole simulation in one call, so the run goes to a worker
thread (the core releases the GIL) while the terminal shows a spinner with the elapsed time.
"""

from __future__ import annotations

import argparse
import ast
import inspect
import json
import math
import threading
import time
from pathlib import Path
from typing import Any

from rich.console import Console

from ._arguments import add_hydraulic_valve, add_preset

NAME = "run"
HELP = "simulate a controller on a plant following a command input; write result, summary and figure"
EXAMPLE = "servohex run --preset hahn-map --plant NMNPLV --controller PD --signal earthquake --t-end 16 --out out/"

SIGNALS = ("earthquake", "sine_sweep", "circle", "ball", "cylinder", "cube_corners", "step")

_UNITS = ("m", "m", "m", "rad", "rad", "rad")
_SHOWN = ((1e3, "mm"), (1e3, "mm"), (1e3, "mm"), (1e3, "mrad"), (1e3, "mrad"), (1e3, "mrad"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_preset(parser)
    parser.add_argument(
        "--plant",
        metavar="NAME",
        help="plant: NMNPLV, NMNPTV, RMNPLV, RMNP (pneumatic) or NMHY, RMHY (hydraulic) "
        "(default: NMNPLV for a pneumatic preset, NMHY for a hydraulic one)",
    )
    parser.add_argument("--controller", default="PD", metavar="NAME", help="controller (default: %(default)s)")
    parser.add_argument(
        "--signal", choices=SIGNALS, default="earthquake", help="command input, with its defaults (default: %(default)s)"
    )
    parser.add_argument(
        "--signal-param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a parameter of the signal as a Python literal, e.g. radius=0.03 or axis=[0,0,1]; repeatable "
        "(see help(servohex.signals.<name>))",
    )
    parser.add_argument("--t-end", type=float, metavar="S", help="end time in s (default: the signal's duration)")
    parser.add_argument("--ts", type=float, metavar="S", help="controller sample time in s (default: the preset's)")
    parser.add_argument(
        "--integrator", choices=("rk4", "dopri5"), default="rk4", help="plant integrator between samples (default: %(default)s)"
    )
    parser.add_argument("--substeps", type=int, metavar="N", help="RK4 steps per sample (default: the preset's)")
    parser.add_argument("--rtol", type=float, default=1e-8, metavar="R", help="dopri5 relative tolerance (default: %(default)g)")
    parser.add_argument("--atol", type=float, default=1e-8, metavar="A", help="dopri5 absolute tolerance (default: %(default)g)")
    parser.add_argument("--h-min", type=float, default=1e-9, metavar="S", help="dopri5 smallest step in s; a smaller one stops the run (default: %(default)g)")
    parser.add_argument(
        "--settle", type=float, default=0.0, metavar="S",
        help="settle time in s run before t = 0 with the reference held at its start pose, unrecorded, so the "
        "run starts from the closed loop's rest (default: %(default)g: from the plant's equilibrium)",
    )
    parser.add_argument("--decimation", type=int, default=1, metavar="N", help="record every N-th sample (default: %(default)s)")
    add_hydraulic_valve(parser, "valve of the hydraulic plants")
    parser.add_argument(
        "--force", action="store_true", help="run even if the reference fails the feasibility check (stroke, singularity, speed)"
    )
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="write result.parquet, summary.json, summary.md and pose.png into DIR (default: write nothing)",
    )


def run(args: argparse.Namespace) -> int:
    from .. import SimulationError, load, signals, simulate
    from . import fail

    cfg = load(args.preset)
    plant = args.plant or ("NMNPLV" if cfg.actuator == "pneumatic" else "NMHY")
    signal = _signal(signals, args.signal, args.signal_param, cfg)
    if not args.force:
        signals.feasibility(cfg, signal)
    t_end = signal.duration if args.t_end is None else args.t_end
    console = Console(highlight=False)
    console.print(
        f"{cfg.name}: {plant} + {args.controller}, {args.signal} for {t_end:g} s, {args.integrator}", soft_wrap=True
    )

    outcome: dict[str, Any] = {}

    def work() -> None:
        try:
            outcome["result"] = simulate(
                cfg,
                plant=plant,
                controller=args.controller,
                signal=signal,
                t_end=t_end,
                ts=args.ts,
                integrator=args.integrator,
                substeps=args.substeps,
                rtol=args.rtol,
                atol=args.atol,
                h_min=args.h_min,
                decimation=args.decimation,
                settle=args.settle,
                hydraulic_valve=args.hydraulic_valve,
            )
        except Exception as exc:  # handed to the main thread
            outcome["error"] = exc

    worker = threading.Thread(target=work, name="servohex-run", daemon=True)
    start = time.perf_counter()
    with console.status(f"simulating {t_end:g} s") as status:
        worker.start()
        while worker.is_alive():
            worker.join(0.1)
            status.update(f"simulating {t_end:g} s of {args.signal} on {plant} + {args.controller}: {time.perf_counter() - start:.1f} s elapsed")

    error = outcome.get("error")
    if error is not None and not isinstance(error, SimulationError):
        raise error
    result = outcome["result"] if error is None else error.result
    summary = result.summary()
    for line in _console_lines(summary):
        console.print(line, soft_wrap=True)
    if args.out is not None:
        written = write_outputs(result, summary, args.out)
        console.print("wrote " + ", ".join(str(p) for p in written), soft_wrap=True)
    if error is not None:
        fail(error)
        return 1
    return 0


def _signal(signals: Any, name: str, params: list[str], cfg: Any) -> Any:
    build = getattr(signals, name)
    allowed = [p for p in inspect.signature(build).parameters if p != "home"]
    kwargs: dict[str, Any] = {}
    for item in params:
        key, sep, text = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            raise ValueError(f"--signal-param {item!r}: expected KEY=VALUE")
        if key not in allowed:
            raise ValueError(f"--signal-param {key!r}: {name} has no such parameter; parameters: {', '.join(allowed)}")
        try:
            kwargs[key] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            kwargs[key] = text
    return build(home=cfg, **kwargs)


def _console_lines(s: dict[str, Any]) -> list[str]:
    errors = ", ".join(
        f"{dof} {s['max_error'][dof] * scale:.3g} {unit}" for dof, (scale, unit) in zip(s["max_error"], _SHOWN)
    )
    return [
        f"status             {s['status']}" + ("" if s["error"] is None else f" at t = {s['error_time']:g} s"),
        f"max error          {errors}",
        f"end-stop entries   {s['end_stop_entries']}",
        f"wall time          {s['wall_time']:.3f} s (real-time factor {s['real_time_factor']:.3g})",
        f"controller time    median {s['controller_time_median'] * 1e6:.3g} us, p99 {s['controller_time_p99'] * 1e6:.3g} us",
    ]


def write_outputs(result: Any, summary: dict[str, Any], out: Path) -> list[Path]:
    """Writes result.parquet, summary.json, summary.md and pose.png into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "result.parquet", out / "summary.json", out / "summary.md", out / "pose.png"]
    result.save(paths[0])
    paths[1].write_text(json.dumps(_finite_or_null(summary), indent=2, allow_nan=False) + "\n", encoding="utf-8")
    paths[2].write_text(summary_markdown(summary), encoding="utf-8")
    result.plot(paths[3])
    return paths


def _finite_or_null(x: Any) -> Any:
    # strict JSON has no NaN: a run that recorded nothing has no errors to report
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _finite_or_null(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_finite_or_null(v) for v in x]
    return x


def summary_markdown(s: dict[str, Any]) -> str:
    """The summary as a short Markdown report."""
    lines = [
        f"# {s['config']}: {s['plant']} + {s['controller']}, {s['signal']}",
        "",
        f"- status: {s['status']}" + ("" if s["error"] is None else f" — {s['error']}"),
        f"- simulated: {s['t_reached']:g} s of {s['t_end']:g} s, {s['samples']} samples",
        f"- wall time: {s['wall_time']:.3f} s, real-time factor {s['real_time_factor']:.3g}",
        (
            f"- controller CPU time per step: median {s['controller_time_median'] * 1e6:.3g} µs, "
            f"p99 {s['controller_time_p99'] * 1e6:.3g} µs"
        ),
        f"- plant right-hand-side evaluations: {s['integrator_stats']['evaluations']}",
        "",
        "## Tracking error (pose − reference)",
        "",
        "| DOF | max abs | RMS | unit |",
        "|---|---:|---:|---|",
    ]
    for dof, unit in zip(s["max_error"], _UNITS):
        lines.append(f"| {dof} | {s['max_error'][dof]:.4g} | {s['rms_error'][dof]:.4g} | {unit} |")
    lines += ["", "## End-stop events", ""]
    if s["end_stop_events"]:
        lines += ["| time (s) | leg | contact |", "|---:|---:|---|"]
        names = {-1: "entered lower stop (z = 0)", 1: "entered upper stop (z = stroke)", 0: "left the stop"}
        for e in s["end_stop_events"]:
            lines.append(f"| {e['time']:.4f} | {e['leg']} | {names.get(e['contact'], e['contact'])} |")
    else:
        lines.append("none")
    return "\n".join(lines) + "\n"
