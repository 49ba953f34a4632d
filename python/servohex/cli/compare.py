"""``servohex compare``: several controllers on one plant following one or more command
inputs; Hahn's quality indices, the figures of Hahn sec. 4 and a table under ``--out``."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from ._arguments import add_preset
from ._progress import run_progress

NAME = "compare"
HELP = "run several controllers on one plant and command inputs; write q_x/q_xdd table, Hahn-style figures and results"
EXAMPLE = "servohex compare --preset hahn-map --signal earthquake --controllers PD,MS,CF-RM,FL-RMNP --out out/compare"


def _names(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated names")
    return names


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..compare import HAHN_REPRESENTATIVES, SIGNALS

    add_preset(parser)
    parser.add_argument(
        "--plant", metavar="NAME", help="plant (default: NMNPLV for a pneumatic preset, NMHY for a hydraulic one)"
    )
    parser.add_argument(
        "--signal",
        type=_names,
        default=["earthquake"],
        metavar="S[,S...]",
        help=f"command inputs with their defaults, comma-separated: {', '.join(SIGNALS)} (default: earthquake)",
    )
    parser.add_argument(
        "--controllers",
        type=_names,
        default=list(HAHN_REPRESENTATIVES),
        metavar="C[,C...]",
        help=f"controllers, comma-separated; names this version does not have are skipped with a note "
        f"(default: {','.join(HAHN_REPRESENTATIVES)})",
    )
    parser.add_argument("--t-end", type=float, metavar="S", help="end time of every run in s (default: each signal's duration)")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="directory for the results, figures and table")


def run(args: argparse.Namespace) -> int:
    from .. import load
    from ..compare import build_signal, compare
    from . import fail

    cfg = load(args.preset)
    plant = args.plant or ("NMNPLV" if cfg.actuator == "pneumatic" else "NMHY")
    signals = [build_signal(s, cfg) for s in args.signal]  # unknown names fail before any run
    console = Console(highlight=False)
    with run_progress(console, f"{cfg.name}: {plant}") as progress:
        comparison = compare(cfg, signals=signals, controllers=args.controllers, plant=plant, t_end=args.t_end, progress=progress)
    for name in comparison.skipped:
        console.print(f"note: controller {name} is not registered in this version; skipped", soft_wrap=True)
    paths = comparison.write(args.out)
    for row in comparison.rows():
        state = row["status"] + ("" if not row["error"] else f" ({row['error']})")
        console.print(
            f"{row['signal']:<13} {row['controller']:<10} q_x {row['q_x']:9.4g}  q_xdd {row['q_xdd']:9.4g}  "
            f"CPU median {row['cpu_median_us']:.3g} us  {state}",
            soft_wrap=True,
        )
    console.print(f"{len(comparison.results)} runs in {comparison.wall_time:.1f} s; wrote {len(paths)} files under {args.out}", soft_wrap=True)
    failed = [f"{sig} + {label}" for (sig, label), r in comparison.results.items() if r.status != "completed"]
    if failed:
        fail(f"{len(failed)} of {len(comparison.results)} runs stopped early ({', '.join(failed)}); see {args.out / 'quality.md'}")
        return 1
    return 0
