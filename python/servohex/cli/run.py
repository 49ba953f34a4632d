"""``servohex run``: one simulation run of a preset (plant, controller, command input), with
the result, a summary and a figure written under ``--out``; ``--versus NAME`` runs a second
controller on the same plant and input beside it (for scale) and draws both errors.

The terminal, ``summary.md`` and ``pose.png`` show translations in mm and rotations in mrad;
``summary.json`` and the result file keep SI units (m, rad).

Progress: the Rust loop runs a whole simulation in one call on this (the main) thread, so
that Ctrl-C reaches it (the core stops within a few hundred samples and hands back what it
recorded, which is then written like a finished run with status "interrupted"); a small
thread keeps the spinner's elapsed time current meanwhile.
"""

from __future__ import annotations

import argparse
import ast
import inspect
import json
import math
from pathlib import Path
from typing import Any

from rich.console import Console

from .._core import ArgumentError
from ._arguments import add_hydraulic_valve, add_preset
from ._progress import elapsed_status

NAME = "run"
HELP = "simulate a controller on a plant following a command input; write result, summary and figure"
EXAMPLE = "servohex run --preset hahn-map --controller FL-RMNP --versus PD --signal earthquake --out out/"

SIGNALS = ("earthquake", "sine_sweep", "circle", "ball", "cylinder", "cube_corners", "step")

_SHOWN = ((1e3, "mm"), (1e3, "mm"), (1e3, "mm"), (1e3, "mrad"), (1e3, "mrad"), (1e3, "mrad"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_preset(parser)
    parser.add_argument(
        "--plant",
        metavar="NAME",
        help="plant: NMNPLV, NMNPTV, RMNPLV, RMNPTV, RMNP (Hahn eq. 18), LMLP (pneumatic) or NMHY, RMHY "
        "(hydraulic); 'servohex info' says what each contains (default: NMNPLV for a pneumatic preset, "
        "NMHY for a hydraulic one)",
    )
    from ..simulation import controller_catalogue

    by_medium: dict[str, list[str]] = {}
    for c in controller_catalogue():
        by_medium.setdefault(c.medium, []).append(c.name)
    parser.add_argument(
        "--controller",
        metavar="NAME",
        help="controller, case-insensitive: for a "
        + "; for a ".join(f"{medium} preset {', '.join(names)}" for medium, names in by_medium.items())
        + " ('servohex info --preset P' says which P can host, and why not the others) (default: PD for a "
        "pneumatic preset, RATE for a hydraulic one)",
    )
    parser.add_argument(
        "--versus",
        metavar="NAME",
        help="also run controller NAME on the same plant and command input, print both and draw both errors in pose.png (e.g. PD, for scale)",
    )
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--signal", choices=SIGNALS, default="earthquake", help="command input, with its defaults (default: %(default)s)")
    source.add_argument(
        "--signal-file",
        type=Path,
        metavar="PATH",
        help="command input from a trajectory CSV file instead: columns t, x, y, z, phi, theta, psi picked by header name, "
        "units from the header such as 'x [mm]', offsets from the home pose (see help(servohex.signals.from_csv); "
        "--signal-param sets its options, e.g. tolerance=1e-4 or relative=False)",
    )
    parser.add_argument(
        "--signal-param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a parameter of the signal as a Python literal, e.g. radius=0.03 or axis=[0,0,1]; repeatable (see help(servohex.signals.<name>))",
    )
    parser.add_argument("--t-end", type=float, metavar="S", help="end time in s (default: the signal's duration)")
    parser.add_argument("--ts", type=float, metavar="S", help="controller sample time in s (default: the preset's)")
    parser.add_argument("--integrator", choices=("rk4", "dopri5"), default="rk4", help="plant integrator between samples (default: %(default)s)")
    parser.add_argument("--substeps", type=int, metavar="N", help="RK4 steps per sample (default: the preset's)")
    parser.add_argument(
        "--inertia",
        choices=("exact", "interpolated"),
        help="the mechanics' mass matrix and weight terms at every integrator stage, or interpolated over each sample (default: simulation.inertia)",
    )
    parser.add_argument("--rtol", type=float, default=1e-8, metavar="R", help="dopri5 relative tolerance (default: %(default)g)")
    parser.add_argument("--atol", type=float, default=1e-8, metavar="A", help="dopri5 absolute tolerance (default: %(default)g)")
    parser.add_argument("--h-min", type=float, default=1e-9, metavar="S", help="dopri5 smallest step in s; a smaller one stops the run (default: %(default)g)")
    parser.add_argument(
        "--settle",
        type=float,
        default=0.0,
        metavar="S",
        help="settle time in s run before t = 0 with the reference held at its start pose, unrecorded, so the "
        "run starts from the closed loop's rest (default: %(default)g: from the plant's equilibrium)",
    )
    parser.add_argument("--decimation", type=int, default=1, metavar="N", help="record every N-th sample (default: %(default)s)")
    add_hydraulic_valve(parser, "valve of the hydraulic plants")
    parser.add_argument("--chambers", choices=("thermal", "hahn"), help="chamber equations of a pneumatic plant (default: the plant's)")
    parser.add_argument("--friction", choices=("stribeck", "viscous", "off"), help="friction law (default: the plant's)")
    parser.add_argument("--end-stops", choices=("on", "off"), help="whether the end stops act (default: the plant's)")
    parser.add_argument("--force", action="store_true", help="run even if the reference fails the feasibility check (stroke, singularity, speed)")
    parser.add_argument(
        "--prestress",
        type=float,
        nargs="+",
        metavar="N",
        help="internal forces (N) a redundant platform (7 or 8 legs) holds, one per internal-force mode (docs/redundancy.md)",
    )
    parser.add_argument(
        "--fail-leg",
        metavar="LEG@T:MODE[:told]",
        help="fail leg LEG at T s: MODE stuck, closed or vented; ':told' reconfigures the controller to the remaining legs (7 or 8 legs), e.g. 0@4:vented:told",
    )
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="write result.parquet (with --versus also versus.parquet), summary.json, summary.md and pose.png into DIR (default: write nothing)",
    )


def run(args: argparse.Namespace) -> int:
    from .. import SimulationError, load, signals, simulate
    from ..simulation import controllers, plants
    from . import fail

    cfg = load(args.preset)
    plant = args.plant or plants(cfg)[0]
    controller = args.controller or controllers(cfg)[0]
    if args.signal_file is None:
        signal, label = _signal(signals, args.signal, args.signal_param, cfg), args.signal
    else:
        signal, label = _signal(signals, "from_csv", args.signal_param, cfg, path=args.signal_file), str(args.signal_file)
    if not args.force:
        signals.feasibility(cfg, signal)
    t_end = signal.duration if args.t_end is None else args.t_end
    console = Console(highlight=False)
    beside = "" if args.versus is None else f", beside {args.versus}"
    console.print(f"{cfg.name}: {plant} + {controller}{beside}, {label} for {t_end:g} s, {args.integrator}", soft_wrap=True)

    options = {
        "plant": plant,
        "signal": signal,
        "t_end": t_end,
        "ts": args.ts,
        "integrator": args.integrator,
        "substeps": args.substeps,
        "inertia": args.inertia,
        "rtol": args.rtol,
        "atol": args.atol,
        "h_min": args.h_min,
        "decimation": args.decimation,
        "settle": args.settle,
        "hydraulic_valve": args.hydraulic_valve,
        "chambers": args.chambers,
        "friction": args.friction,
        "end_stops": None if args.end_stops is None else args.end_stops == "on",
        "prestress": args.prestress,
        "failure": None if args.fail_leg is None else _failure(args.fail_leg),
    }
    error, result = _simulate(console, simulate, SimulationError, cfg, controller, label, options)
    versus = None
    if args.versus is not None and not isinstance(error, KeyboardInterrupt):
        # a failed beside run is reported, not raised: the main run is the one asked about
        _, versus = _simulate(console, simulate, SimulationError, cfg, args.versus, label, options)

    summary = _summary(result)
    for line in _console_lines(summary):
        console.print(line, soft_wrap=True)
    if versus is not None:
        summary["versus"] = _summary(versus)
        console.print(f"beside it, {versus.controller}:", soft_wrap=True)
        for line in _console_lines(summary["versus"])[:5]:
            console.print("  " + line, soft_wrap=True)
    if args.out is not None:
        written = write_outputs(result, summary, args.out, versus=versus)
        console.print("wrote " + ", ".join(str(p) for p in written), soft_wrap=True)
    if isinstance(error, KeyboardInterrupt):
        console.print(f'interrupted at t = {result.t_reached:g} s; the partial result is marked status "interrupted"')
        return 130
    if error is not None:
        fail(error)
        return 1
    return 0


def _failure(text: str) -> dict[str, Any]:
    """``LEG@T:MODE[:told]`` -> simulate()'s failure (the core checks leg, time and mode)."""
    head, _, rest = text.partition(":")
    leg, at, time = head.partition("@")
    mode, _, told = rest.partition(":")
    try:
        if not (at and mode and told in ("", "told")):
            raise ValueError
        return {"leg": int(leg), "time": float(time), "mode": mode, "told": told == "told"}
    except ValueError:
        raise ArgumentError(f"argument: --fail-leg {text!r}: expected LEG@T:MODE[:told], e.g. 0@4:vented:told") from None


def _simulate(console: Console, simulate: Any, failure: type[BaseException], cfg: Any, controller: str, label: str, options: dict[str, Any]) -> tuple[Any, Any]:
    """One run with the spinner: (the error it stopped with or None, the result)."""
    what = f"simulating {options['t_end']:g} s of {label} on {options['plant']} + {controller}"
    with elapsed_status(console, f"simulating {options['t_end']:g} s", lambda s: f"{what}: {s:.1f} s elapsed"):
        try:
            return None, simulate(cfg, controller=controller, **options)
        except (failure, KeyboardInterrupt) as exc:
            if getattr(exc, "result", None) is None:
                raise
            return exc, exc.result  # type: ignore[attr-defined]


def _summary(result: Any) -> dict[str, Any]:
    """:meth:`servohex.Result.summary` with Hahn's quality indices ``q_x`` (1/(m s)) and
    ``q_xdd`` (1/(m/s)) (NaN for a run of fewer than two samples)."""
    from ..quality import quality

    s: dict[str, Any] = result.summary()
    q = quality(result) if len(result.t) >= 2 else None
    s["q_x"] = math.nan if q is None else q.q_x
    s["q_xdd"] = math.nan if q is None else q.q_xdd
    s["prestress_error"] = None if q is None else q.prestress_error
    s["prestress_error_max"] = None if q is None else q.prestress_error_max
    return s


def _signal(signals: Any, name: str, params: list[str], cfg: Any, **given: Any) -> Any:
    build = getattr(signals, name)
    allowed = [p for p in inspect.signature(build).parameters if p != "home" and p not in given]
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
    return build(home=cfg, **given, **kwargs)


def _largest(s: dict[str, Any]) -> str:
    """The largest tracking error of the translations and of the rotations, in mm and mrad."""
    parts = []
    for dofs, unit in ((("x", "y", "z"), "mm"), (("phi", "theta", "psi"), "mrad")):
        worst = max(dofs, key=lambda d: -1.0 if math.isnan(s["max_error"][d]) else s["max_error"][d])
        parts.append(f"{s['max_error'][worst] * 1e3:.3g} {unit} ({worst})")
    return ", ".join(parts)


def _console_lines(s: dict[str, Any]) -> list[str]:
    errors = ", ".join(f"{dof} {s['max_error'][dof] * scale:.3g} {unit}" for dof, (scale, unit) in zip(s["max_error"], _SHOWN, strict=True))
    stops = [e for e in s["end_stop_events"] if e["contact"] != 0]
    first = "" if not stops else f" (first: leg {stops[0]['leg']} at t = {stops[0]['time']:.3f} s, {'lower' if stops[0]['contact'] < 0 else 'upper'} stop)"
    share = s["valve_saturation_time"] / s["t_reached"] if s["t_reached"] > 0 else 0.0
    return [
        f"status             {s['status']}" + ("" if s["error"] is None else f" at t = {s['error_time']:g} s"),
        f"quality            q_x {s['q_x']:.4g} 1/(m s), q_ẍ {s['q_xdd']:.4g} 1/(m/s) (Hahn eq. 25a, 25b; larger is better)",
        f"largest error      {_largest(s)}",
        f"valve saturation   {s['valve_saturation_time']:.3g} s ({100 * share:.2g} % of the run) at ±{s['valve_limit']:g} {s['command_unit']}",
        f"end-stop entries   {s['end_stop_entries']}{first}",
        f"max error          {errors}",
        f"wall time          {s['wall_time']:.3f} s (real-time factor {s['real_time_factor']:.3g})",
        f"controller time    median {s['controller_time_median'] * 1e6:.3g} us, p99 {s['controller_time_p99'] * 1e6:.3g} us",
    ] + ([] if s.get("prestress_error") is None else [f"prestress error     rms {s['prestress_error']:.3g} N, largest {s['prestress_error_max']:.3g} N"])


def write_outputs(result: Any, summary: dict[str, Any], out: Path, *, versus: Any = None) -> list[Path]:
    """Writes result.parquet (and versus.parquet, the run beside it), summary.json,
    summary.md and pose.png into ``out``, each atomically (:func:`servohex.files.atomic`)."""
    from .. import files

    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "result.parquet", out / "summary.json", out / "summary.md", out / "pose.png"]
    result.save(paths[0])
    if versus is not None:
        paths.insert(1, versus.save(out / "versus.parquet"))
    files.write_text(out / "summary.json", json.dumps(_finite_or_null(summary), indent=2, allow_nan=False) + "\n")
    files.write_text(out / "summary.md", summary_markdown(summary))
    result.plot(out / "pose.png", versus=versus)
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
    """The summary as a short Markdown report (errors in mm and mrad)."""
    lines = [
        f"# {s['config']}: {s['plant']} + {s['controller']}, {s['signal']}",
        "",
        f"- status: {s['status']}" + ("" if s["error"] is None else f" — {s['error']}"),
        f"- simulated: {s['t_reached']:g} s of {s['t_end']:g} s, {s['samples']} samples",
        f"- quality: q_x {s['q_x']:.4g} 1/(m s), q_ẍ {s['q_xdd']:.4g} 1/(m/s) (Hahn eq. 25a, Hahn eq. 25b)",
        f"- largest tracking error: {_largest(s)}",
        f"- valve saturation: {s['valve_saturation_time']:.3g} s at ±{s['valve_limit']:g} {s['command_unit']}",
        f"- wall time: {s['wall_time']:.3f} s, real-time factor {s['real_time_factor']:.3g}",
        f"- controller CPU time per step: median {s['controller_time_median'] * 1e6:.3g} µs, p99 {s['controller_time_p99'] * 1e6:.3g} µs",
        f"- plant right-hand-side evaluations: {s['integrator_stats']['evaluations']}",
    ]
    if "versus" in s:
        v = s["versus"]
        lines.append(f"- beside it, {v['controller']}: {v['status']}, q_x {v['q_x']:.4g} 1/(m s), q_ẍ {v['q_xdd']:.4g} 1/(m/s), largest error {_largest(v)}")
    lines += [
        "",
        "## Tracking error (pose − reference)",
        "",
        "| DOF | max abs | RMS | unit |",
        "|---|---:|---:|---|",
    ]
    for dof, (scale, unit) in zip(s["max_error"], _SHOWN, strict=True):
        lines.append(f"| {dof} | {s['max_error'][dof] * scale:.4g} | {s['rms_error'][dof] * scale:.4g} | {unit} |")
    lines += ["", "## End-stop events", ""]
    if s["end_stop_events"]:
        lines += ["| time (s) | leg | contact |", "|---:|---:|---|"]
        names = {-1: "entered lower stop (z = 0)", 1: "entered upper stop (z = stroke)", 0: "left the stop"}
        for e in s["end_stop_events"]:
            lines.append(f"| {e['time']:.4f} | {e['leg']} | {names.get(e['contact'], e['contact'])} |")
    else:
        lines.append("none")
    return "\n".join(lines) + "\n"
