"""``servohex compare``: several controllers on one plant following one or more command
inputs; Hahn's quality indices, the figures of Hahn sec. 4 and a table under ``--out``.
Each run is saved as soon as it is finished; after Ctrl-C (exit status 130) ``--resume``
runs only what is missing."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from ._arguments import add_preset
from ._progress import interrupted, run_progress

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
    parser.add_argument("--plant", metavar="NAME", help="plant (default: the preset's, NMNPLV for a pneumatic preset, NMHY for a hydraulic one)")
    parser.add_argument(
        "--signal",
        "--signals",
        dest="signal",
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
        help=(
            "controllers, comma-separated, case-insensitive, or your own as file.py:Name or module:Name (a class called with the config, "
            f"a controller object or function); an unknown name is an error (default: {','.join(HAHN_REPRESENTATIVES)})"
        ),
    )
    parser.add_argument("--t-end", type=float, metavar="S", help="end time of every run in s (default: each signal's duration)")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="directory for the results, figures, table and manifest.json")
    parser.add_argument("--decimation", type=int, default=1, metavar="N", help="record every N-th controller sample (default: %(default)s)")
    parser.add_argument("--no-results", action="store_true", help="keep no result files, only the figures and tables (--resume then reruns everything)")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="finish an interrupted comparison in --out (same arguments): load the runs it saved, run only the rest",
    )


def run(args: argparse.Namespace) -> int:
    from .. import load
    from ..compare import build_signal, compare
    from ..simulation import controller_name, plants
    from . import fail

    cfg = load(args.preset)
    plant = args.plant or plants(cfg)[0]
    signals = [build_signal(s, cfg) for s in args.signal]  # unknown names fail before any run
    controllers = [c if ":" in c else controller_name(c) for c in args.controllers]
    command = [
        "servohex",
        "compare",
        "--preset",
        args.preset,
        "--plant",
        plant,
        "--signal",
        ",".join(args.signal),
        "--controllers",
        ",".join(controllers),
        *(["--t-end", f"{args.t_end!r}"] if args.t_end is not None else []),
        *(["--decimation", str(args.decimation)] if args.decimation != 1 else []),
        *(["--no-results"] if args.no_results else []),
        "--out",
        args.out,
    ]
    console = Console(highlight=False)
    try:
        with run_progress(console, f"{cfg.name}: {plant}") as progress:
            comparison = compare(
                cfg,
                signals=signals,
                controllers=controllers,
                plant=plant,
                t_end=args.t_end,
                progress=progress,
                out=args.out,
                resume=args.resume,
                no_results=args.no_results,
                **({"decimation": args.decimation} if args.decimation != 1 else {}),
            )
    except KeyboardInterrupt as exc:
        return interrupted(exc, command)
    for note in comparison.notes:
        console.print(f"note: {note}", soft_wrap=True)
    for row in comparison.rows():
        state = row["status"] + ("" if not row["error"] else f" ({row['error']})")
        console.print(
            f"{row['signal']:<13} {row['controller']:<10} q_x {row['q_x']:9.4g}  q_xdd {row['q_xdd']:9.4g}  CPU median {row['cpu_median_us']:.3g} us  {state}",
            soft_wrap=True,
        )
    console.print(f"{len(comparison.results)} runs in {comparison.wall_time:.1f} s; wrote {len(comparison.paths)} files under {args.out}", soft_wrap=True)
    console.print(f"time: {comparison.timings.line()}", soft_wrap=True)
    failed = [f"{sig} + {label}" for (sig, label), r in comparison.results.items() if r.status != "completed"]
    if failed:
        fail(f"{len(failed)} of {len(comparison.results)} runs stopped early ({', '.join(failed)}); see {args.out / 'quality.md'}")
        return 1
    return 0
