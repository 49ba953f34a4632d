"""``servohex reproduce``: the simulation studies of the seed papers on the shipped presets,
with figures and tables under ``--out``. Each run is saved as soon as it is finished, with
``manifest.json`` saying what is done; after Ctrl-C (exit status 130) ``--resume`` runs only
what is missing."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from rich.console import Console

from ._progress import interrupted, run_progress

NAME = "reproduce"
HELP = "rerun a study of the seeds: hahn2005 (sec. 4, all inputs x controllers) or nanua (the height step)"
EXAMPLE = "servohex reproduce hahn2005 --out out/hahn2005"

STUDIES = ("hahn2005", "nanua")


def _names(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated names")
    return names


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..compare import SIGNALS
    from ..reproduce import HAHN_CONTROLLERS

    parser.add_argument("study", choices=STUDIES, help="hahn2005: Hahn 2005 sec. 4 on hahn-map; nanua: Nanua's step on nanua-hydraulic")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="directory for the results, figures, tables and manifest.json")
    parser.add_argument(
        "--signals",
        "--signal",
        dest="signals",
        type=_names,
        metavar="S[,S...]",
        help=f"hahn2005 only: command inputs, comma-separated (default: all: {','.join(SIGNALS)})",
    )
    parser.add_argument(
        "--controllers",
        type=_names,
        metavar="C[,C...]",
        help=f"hahn2005 only: controllers, comma-separated, case-insensitive (default: {','.join(HAHN_CONTROLLERS)})",
    )
    parser.add_argument("--t-end", type=float, metavar="S", help="end time of every run in s (default: hahn2005 each signal's duration, nanua 0.5)")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="finish an interrupted study in --out (same arguments): load the runs it saved, run only the rest",
    )
    parser.add_argument(
        "--fair",
        action="store_true",
        help="also tune every controller (hahn2005: per command input, sqrt(q_x q_xdd); nanua: per proportional-valve bandwidth, the reach time) "
        "with the same optimiser and budget, and rank preset and tuned designs (fair.md)",
    )
    parser.add_argument(
        "--decimation",
        type=int,
        metavar="N",
        help="record every N-th controller sample (default: hahn2005 2, which halves the result files, nanua 1)",
    )
    parser.add_argument("--no-results", action="store_true", help="keep no result files, only the figures and tables (--resume then reruns everything)")
    parser.add_argument("--budget", type=int, metavar="N", help="trials per tuned controller with --fair (default: 40)")
    parser.add_argument("--cluster", metavar="C", help="with --fair: run the trials on a Dask cluster (local, local:N, tcp://HOST:PORT)")


def run(args: argparse.Namespace) -> int:
    from .. import ArgumentError, reproduce

    options = {}
    if args.study == "hahn2005":
        if args.signals is not None:
            options["signals"] = args.signals
        if args.controllers is not None:
            options["controllers"] = args.controllers
    elif args.signals is not None or args.controllers is not None:
        raise ArgumentError("argument: --signals and --controllers apply to hahn2005 only (nanua runs Nanua's three schemes on the step)")
    if args.t_end is not None:
        options["t_end"] = args.t_end
    if args.decimation is not None:
        options["decimation"] = args.decimation
    if args.no_results:
        options["no_results"] = True
    if (args.budget is not None or args.cluster is not None) and not args.fair:
        raise ArgumentError("argument: --budget and --cluster apply to --fair")
    if args.fair:
        budget = reproduce.FAIR_BUDGET if args.budget is None else args.budget
        options["fair"] = reproduce.nanua_fair(budget, cluster=args.cluster) if args.study == "nanua" else reproduce.Fair(budget=budget, cluster=args.cluster)
    command = ["servohex", "reproduce", args.study, "--out", args.out]
    for flag, key in (("--signals", "signals"), ("--controllers", "controllers")):
        if key in options:
            command += [flag, ",".join(options[key])]
    if "t_end" in options:
        command += ["--t-end", repr(options["t_end"])]
    if "decimation" in options:
        command += ["--decimation", str(options["decimation"])]
    if args.no_results:
        command += ["--no-results"]
    if args.fair:
        command += ["--fair", "--budget", str(options["fair"].budget), *(["--cluster", args.cluster] if args.cluster else [])]
    console = Console(highlight=False)
    start = time.perf_counter()
    try:
        with run_progress(console, args.study) as progress:
            study = getattr(reproduce, args.study)(args.out, progress=progress, resume=args.resume, **options)
    except KeyboardInterrupt as exc:
        return interrupted(exc, command)
    for note in study.notes:
        console.print(f"note: {note}", soft_wrap=True)
    table = "fair.md" if args.fair else "summary.md" if args.study == "hahn2005" else "step.md"
    console.print(f"wrote {len(study.paths)} files under {args.out} (table: {args.out / table}) in {time.perf_counter() - start:.1f} s", soft_wrap=True)
    console.print(f"time: {study.timings.line()}", soft_wrap=True)
    return 0
