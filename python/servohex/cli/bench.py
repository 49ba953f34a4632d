"""``servohex bench``: how fast the installed build runs on this machine (see
:mod:`servohex.bench`); optionally written as Markdown and JSON."""

from __future__ import annotations

import argparse
import json
import os
import platform as host
import subprocess
from collections.abc import Sequence
from datetime import date
from pathlib import Path

from rich.console import Console
from rich.table import Table

from .. import files
from ._arguments import add_hydraulic_valve, add_preset

NAME = "bench"
HELP = (
    "time kinematics, mechanics, closed-loop runs and every controller step of the installed build; check the controllers' cost order; "
    "or (--peers) time the speed targets side by side with MuJoCo, (--accuracy) each integrator setting against a tight reference"
)
EXAMPLE = "servohex bench --repeat 5 --out out/bench; servohex bench --peers --accuracy --out out/peers"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_preset(parser)
    parser.add_argument("--repeat", type=int, default=5, metavar="N", help="repetitions per figure; the median is shown (default: %(default)s)")
    parser.add_argument("--batch", type=int, default=10_000, metavar="B", help="poses per batched call (default: %(default)s)")
    parser.add_argument("--sim-seconds", type=float, default=1.0, metavar="S", help="simulated time per closed-loop run, s (default: %(default)s)")
    parser.add_argument("--controllers", metavar="A,B", help="controllers to time in the loop (default: all that build on the preset)")
    add_hydraulic_valve(parser, "valve of NMHY for the controller loop of a hydraulic preset")
    parser.add_argument("--out", type=Path, metavar="DIR", help="also write bench.md and bench.json here")
    parser.add_argument(
        "--peers",
        action="store_true",
        help="instead of the kernel figures: NM forward dynamics, one second of NMNPLV + PD and of NMHY + FORCE, simulate_many on 1 and 2 threads, "
        "interleaved with MuJoCo's mj_forward and mj_step on the same mechanism (--repeat rounds; needs the bench extra: mujoco)",
    )
    parser.add_argument("--many-runs", type=int, default=16, metavar="N", help="runs per simulate_many call of --peers (default: %(default)s)")
    parser.add_argument(
        "--accuracy",
        action="store_true",
        help="instead of the kernel figures: each integrator setting on NMNPLV + PD and NMHY + FORCE against Dormand-Prince at 1e-10",
    )


def _cpu_model() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return host.processor() or "unknown CPU"
    return next((line.split(":", 1)[1].strip() for line in out.splitlines() if line.startswith("Model name")), "unknown CPU")


def _record(args: argparse.Namespace, lines: list[str], record: dict[str, object], console: Console) -> None:
    if args.out is None:
        return
    args.out.mkdir(parents=True, exist_ok=True)
    files.write_text(args.out / "bench.md", "\n".join(lines) + "\n")
    files.write_text(args.out / "bench.json", json.dumps(record, indent=2, allow_nan=True) + "\n")
    console.print(f"wrote {args.out / 'bench.md'} and {args.out / 'bench.json'}")


def _table(title: str, columns: tuple[str, ...], cells: Sequence[tuple[str, ...]], lines: list[str]) -> None:
    table = Table(title=title, title_justify="left")
    for column in columns:
        table.add_column(column)
    lines += [f"\n{title}\n", "| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in cells:
        table.add_row(*row)
        lines.append("| " + " | ".join(row) + " |")
    Console(highlight=False).print(table)


def _load() -> str:
    try:
        return ", ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def run(args: argparse.Namespace) -> int:
    from ..bench import bench, cost_order, integrator_accuracy, peers, shown

    console = Console(highlight=False, stderr=True)
    if args.peers or args.accuracy:
        header = f"{date.today().isoformat()}, {_cpu_model()}, load average {_load()} at the start"
        lines = [f"# servohex bench\n\n{header}"]
        record: dict[str, object] = {"date": date.today().isoformat(), "cpu": _cpu_model(), "load_average": _load(), "repeat": args.repeat}
        if args.peers:
            with console.status("benchmarking against MuJoCo") as status:
                rows, ratios = peers(
                    rounds=args.repeat,
                    sim_seconds=args.sim_seconds,
                    batch=args.batch,
                    many_runs=args.many_runs,
                    progress=lambda label: status.update(f"benchmarking against MuJoCo: {label}"),
                )
            cells = [(r.name, shown(r.median), shown(r.low), shown(r.high), shown(r.target) if r.target else "", r.note) for r in rows]
            _table(f"peers, medians of {args.repeat} interleaved rounds", ("what", "median", "min", "max", "target", "how"), cells, lines)
            verdict = {True: "met", False: "missed", None: ""}
            bounds = ["" if q.target is None else f"{'≥' if q.at_least else '≤'} {q.target:g}" for q in ratios]
            _table(
                "ratios of the medians, same run",
                ("ratio", "value", "target", "", "what"),
                [(q.name, f"{q.value:.3g}", bound, verdict[q.met], q.note) for q, bound in zip(ratios, bounds, strict=True)],
                lines,
            )
            record["rows"] = [r.to_dict() for r in rows]
            record["ratios"] = [q.to_dict() for q in ratios]
        if args.accuracy:
            with console.status("integrator accuracy"):
                accuracy = integrator_accuracy(sim_seconds=args.sim_seconds)
            cells = [
                (a.loop, a.setting, "refused: unstable", "-", "-", "-")
                if a.refused
                else (a.loop, a.setting, str(a.evaluations), f"{a.deviation:.2g}", f"{a.end_deviation:.2g}", shown(a.seconds))
                for a in accuracy
            ]
            columns = ("loop", "integrator", "RHS evaluations", "max deviation (m)", "end deviation (m)", "wall time")
            _table("integrator settings against Dormand-Prince at 1e-10 (P0, circle)", columns, cells, lines)
            record["accuracy"] = [a.to_dict() for a in accuracy]
        _record(args, lines, record, console)
        return 0
    names = [c.strip() for c in args.controllers.split(",") if c.strip()] if args.controllers else None
    with console.status("benchmarking") as status:
        rows = bench(
            preset=args.preset,
            repeat=args.repeat,
            batch=args.batch,
            sim_seconds=args.sim_seconds,
            controllers=names,
            hydraulic_valve=args.hydraulic_valve,
            progress=lambda label: status.update(f"benchmarking: {label}"),
        )
    header = f"{date.today().isoformat()}, {_cpu_model()}, median of {args.repeat}"
    table = Table(title=header, title_justify="left")
    for column in ("group", "what", "median", "min", "max / p99", "target"):
        table.add_column(column)
    lines = [f"# servohex bench\n\n{header}\n", "| group | what | median | min | max / p99 | target | how |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        row = (r.group, r.name, shown(r.median), shown(r.low), shown(r.high), shown(r.target) if r.target else "", r.note)
        table.add_row(*row[:-1])
        lines.append("| " + " | ".join(row) + " |")
    Console(highlight=False).print(table)
    check = cost_order(rows)
    if check is not None:
        Console(highlight=False, soft_wrap=True).print(check.line())
        lines.append(f"\n{check.line()}")
    bench_record = {
        "date": date.today().isoformat(),
        "cpu": _cpu_model(),
        "repeat": args.repeat,
        "rows": [r.to_dict() for r in rows],
        "checks": [] if check is None else [check.to_dict()],
    }
    _record(args, lines, bench_record, console)
    return 0
