"""``servohex bench``: how fast the installed build runs on this machine (see
:mod:`servohex.bench`); optionally written as Markdown and JSON."""

from __future__ import annotations

import argparse
import json
import platform as host
import subprocess
from datetime import date
from pathlib import Path

from rich.console import Console
from rich.table import Table

from .. import files
from ._arguments import add_hydraulic_valve, add_preset

NAME = "bench"
HELP = "time kinematics, mechanics, closed-loop runs and every controller step of the installed build; check the controllers' cost order"
EXAMPLE = "servohex bench --repeat 5 --out out/bench"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_preset(parser)
    parser.add_argument("--repeat", type=int, default=5, metavar="N", help="repetitions per figure; the median is shown (default: %(default)s)")
    parser.add_argument("--batch", type=int, default=10_000, metavar="B", help="poses per batched call (default: %(default)s)")
    parser.add_argument("--sim-seconds", type=float, default=1.0, metavar="S", help="simulated time per closed-loop run, s (default: %(default)s)")
    parser.add_argument("--controllers", metavar="A,B", help="controllers to time in the loop (default: all that build on the preset)")
    add_hydraulic_valve(parser, "valve of NMHY for the controller loop of a hydraulic preset")
    parser.add_argument("--out", type=Path, metavar="DIR", help="also write bench.md and bench.json here")


def _cpu_model() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return host.processor() or "unknown CPU"
    return next((line.split(":", 1)[1].strip() for line in out.splitlines() if line.startswith("Model name")), "unknown CPU")


def run(args: argparse.Namespace) -> int:
    from ..bench import bench, cost_order, shown

    console = Console(highlight=False, stderr=True)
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
        cells = (r.group, r.name, shown(r.median), shown(r.low), shown(r.high), shown(r.target) if r.target else "", r.note)
        table.add_row(*cells[:-1])
        lines.append("| " + " | ".join(cells) + " |")
    Console(highlight=False).print(table)
    check = cost_order(rows)
    if check is not None:
        Console(highlight=False, soft_wrap=True).print(check.line())
        lines.append(f"\n{check.line()}")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        files.write_text(args.out / "bench.md", "\n".join(lines) + "\n")
        record = {
            "date": date.today().isoformat(),
            "cpu": _cpu_model(),
            "repeat": args.repeat,
            "rows": [r.to_dict() for r in rows],
            "checks": [] if check is None else [check.to_dict()],
        }
        files.write_text(args.out / "bench.json", json.dumps(record, indent=2, allow_nan=True) + "\n")
        console.print(f"wrote {args.out / 'bench.md'} and {args.out / 'bench.json'}")
    return 0
