"""``servohex reproduce``: the simulation studies of the seed papers on the shipped presets,
with figures and tables under ``--out``."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from rich.console import Console

from ._progress import run_progress

NAME = "reproduce"
HELP = "rerun a study of the seeds: hahn2005 (sec. 4, all inputs x controllers) or nanua (the height step)"
EXAMPLE = "servohex reproduce hahn2005 --out out/hahn2005"

STUDIES = ("hahn2005", "nanua")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("study", choices=STUDIES, help="hahn2005: Hahn 2005 sec. 4 on hahn-map; nanua: Nanua's step on nanua-hydraulic")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="directory for the results, figures and tables")


def run(args: argparse.Namespace) -> int:
    from .. import reproduce

    console = Console(highlight=False)
    start = time.perf_counter()
    with run_progress(console, args.study) as progress:
        study = getattr(reproduce, args.study)(args.out, progress=progress)
    for note in study.notes:
        console.print(f"note: {note}", soft_wrap=True)
    table = "summary.md" if args.study == "hahn2005" else "step.md"
    console.print(f"wrote {len(study.paths)} files under {args.out} (table: {args.out / table}) in {time.perf_counter() - start:.1f} s", soft_wrap=True)
    return 0
