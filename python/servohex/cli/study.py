"""``servohex study``: studies from a spec file (``run``), SQL on their catalogue (``query``),
and their figures (``plot``). Each finished run is written to the catalogue at once; after
Ctrl-C or a lost worker the same ``run`` command runs only what is missing."""

from __future__ import annotations

import argparse
import contextlib
import csv
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

NAME = "study"
HELP = "run a study from a spec (factors x design on all cores or a Dask cluster), query its catalogue with SQL, plot its effects"
EXAMPLE = 'servohex study run study.toml --out out/study && servohex study query out/study "SELECT controller, avg(q_x) FROM runs GROUP BY 1"'


def add_cluster(parser: argparse.ArgumentParser) -> None:
    """``--cluster`` and ``--batch``, shared with ``servohex tune``."""
    parser.add_argument(
        "--cluster",
        metavar="C",
        help="run on a Dask cluster: local (a LocalCluster of one worker per core), local:N (N workers) or tcp://HOST:PORT (default: this machine's cores)",
    )
    parser.add_argument("--batch", type=int, metavar="N", help="runs per batch on this machine's cores (default: one per core)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    run = sub.add_parser("run", help="run (or resume) the study of a spec file", description="run (or resume) the study of a spec file")
    run.add_argument("spec", type=Path, help="the study spec (TOML; see docs/studies.md)")
    run.add_argument("--out", type=Path, required=True, metavar="DIR", help="study folder: study.json, catalogue/ (one Parquet row per run), results/")
    add_cluster(run)
    query = sub.add_parser("query", help="SQL on a study's catalogue (DuckDB; the table is runs)", description="SQL on a study's catalogue")
    query.add_argument("folder", type=Path, metavar="DIR", help="the study folder")
    query.add_argument("sql", help='the query, e.g. "SELECT controller, avg(q_x) FROM runs GROUP BY controller"')
    query.add_argument("--csv", action="store_true", help="print the answer as CSV instead of a table")
    plot = sub.add_parser("plot", help="main effects, interactions and response surfaces of a study", description="figures of a study's catalogue")
    plot.add_argument("folder", type=Path, metavar="DIR", help="the study folder")
    plot.add_argument("--metric", default=None, metavar="M", help="the metric column to plot (default: the study's first metric)")
    plot.add_argument("--out", type=Path, metavar="DIR", help="where the PNG files go (default: DIR/figures)")
    plot.add_argument(
        "--against", type=Path, action="append", default=[], metavar="DIR", help="another study whose distributions are drawn beside this one's; repeatable"
    )


@contextlib.contextmanager
def study_progress(console: Console, description: str) -> Iterator[Callable[[Any], None]]:
    """A live bar with runs done / all, failures, rate and time left, shown from the first
    report on (a spec refused before anything runs prints only its error); yields the
    ``progress`` callback of :func:`servohex.study.run` and :func:`servohex.study.tuning.tune`."""
    with contextlib.ExitStack() as stack:
        shown: dict[str, Any] = {}

        def update(p: Any) -> None:
            if not shown:
                columns = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[line]}"), TimeElapsedColumn())
                shown["bar"] = stack.enter_context(Progress(*columns, console=console, transient=False))
                shown["task"] = shown["bar"].add_task(description, total=p.total, line="")
            shown["bar"].update(shown["task"], completed=p.done, total=p.total, line=p.line())

        yield update


def run(args: argparse.Namespace) -> int:
    return {"run": _run, "query": _query, "plot": _plot}[args.action](args)


def _run(args: argparse.Namespace) -> int:
    from .. import study
    from . import fail

    console = Console(highlight=False, stderr=True)
    try:
        with study_progress(console, f"study {args.spec.name}") as progress:
            s = study.run(args.spec, args.out, cluster=args.cluster, batch=args.batch, progress=progress)
    except KeyboardInterrupt:
        done = len(study.Catalogue(args.out).done())
        print(f"servohex: interrupted: {done} runs saved in {args.out}; to finish: servohex study run {args.spec} --out {args.out}", file=sys.stderr)
        return 130
    console.print(
        f"{s.planned} runs: {s.ran} run now, {s.loaded} found finished, {s.failed} failed; {s.wall_time:.1f} s; catalogue {s.folder / 'catalogue'}",
        soft_wrap=True,
    )
    if s.lost:
        fail(f"{len(s.lost)} runs lost with their workers; run the same command again to finish them")
        return 1
    return 0


def _query(args: argparse.Namespace) -> int:
    from ..study import Catalogue

    catalogue = Catalogue(args.folder)
    catalogue.describe()
    names, rows = catalogue.query(args.sql)
    if args.csv:
        writer = csv.writer(sys.stdout)
        writer.writerow(names)
        writer.writerows(rows)
        return 0
    table = Table(*names)
    for row in rows:
        table.add_row(*(f"{v:.6g}" if isinstance(v, float) else str(v) for v in row))
    Console(highlight=False).print(table)
    return 0


def _plot(args: argparse.Namespace) -> int:
    from ..study import plots

    paths = plots.plot_study(args.folder, metric=args.metric, out=args.out, against=args.against)
    for p in paths:
        print(p)
    return 0
