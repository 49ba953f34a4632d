"""``servohex report``: one self-contained HTML file (works offline) with a 3-D view of the
platform animated along each run, linked time plots and the quality table
(:mod:`servohex.report`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

NAME = "report"
HELP = "write an interactive HTML report (3-D platform animation, linked time plots, quality table) of result files or a compare/study folder"
EXAMPLE = "servohex report out/compare --out report.html"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..report import MAX_RESULTS

    parser.add_argument(
        "results",
        nargs="+",
        type=Path,
        metavar="RESULT",
        help="result files (.parquet, from 'servohex run', compare, reproduce or a study) or folders of them (their *.parquet, else results/*.parquet); "
        f"at most {MAX_RESULTS} runs of one platform, shown side by side",
    )
    parser.add_argument("--out", type=Path, required=True, metavar="PATH", help="the HTML file to write")


def run(args: argparse.Namespace) -> int:
    from .. import report
    from . import fail

    try:
        path = report.write(args.results, args.out)
    except ImportError as exc:  # plotly missing: the message says what to install
        fail(exc)
        return 1
    Console(highlight=False).print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)", soft_wrap=True)
    return 0
