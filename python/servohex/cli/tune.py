"""``servohex tune``: a controller's design parameters (those the core declares tunable)
optimised with Optuna's TPE for an objective of the quality metrics; every trial a row of the
catalogue under ``--out``, the best parameters written as a config fragment (``best.toml``).
The same command again resumes (or, with a larger ``--budget``, extends) the tuning."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rich.console import Console

from ._arguments import add_preset
from .study import add_cluster, study_progress

NAME = "tune"
HELP = "tune a controller's design parameters (Optuna TPE) for an objective of q_x, q_xdd, step metrics ...; writes best.toml"
EXAMPLE = 'servohex tune --preset hahn-map --controller FL-RMNP --signal sine_sweep --objective "sqrt(q_x*q_xdd)" --budget 200 --out out/tune'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..study.spec import SIGNALS

    add_preset(parser)
    parser.add_argument(
        "--controller", required=True, metavar="C", help="a built-in controller (see 'servohex info'); its tunable parameters come from the core"
    )
    parser.add_argument("--signal", default="sine_sweep", metavar="S", help=f"command input with its defaults: {', '.join(SIGNALS)} (default: %(default)s)")
    parser.add_argument("--plant", metavar="NAME", help="plant (default: the preset's)")
    parser.add_argument("--t-end", type=float, metavar="S", help="end time of every trial in s (default: the signal's duration)")
    parser.add_argument("--objective", default="sqrt(q_x*q_xdd)", metavar="EXPR", help="expression of metrics to optimise (default: %(default)s)")
    parser.add_argument("--minimize", action="store_true", help="minimise the objective (default: maximise)")
    parser.add_argument("--constraint", action="append", default=[], metavar="C", help='a constraint on metrics, e.g. "q_xdd >= 0.0257"; repeatable')
    parser.add_argument("--budget", type=int, default=200, metavar="N", help="trials in all, the preset's own design the first (default: %(default)s)")
    parser.add_argument("--parameters", metavar="P[,P...]", help="tunable parameters to search, comma-separated (default: all of the controller's)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the sampler (default: %(default)s)")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="folder of the catalogue and best.toml")
    add_cluster(parser)


def run(args: argparse.Namespace) -> int:
    from ..study import tuning

    console = Console(highlight=False, stderr=True)
    parameters = None if args.parameters is None else [p.strip() for p in args.parameters.split(",") if p.strip()]
    try:
        with study_progress(console, f"tune {args.controller}") as progress:
            t = tuning.tune(
                args.preset,
                controller=args.controller,
                out=args.out,
                signal=args.signal,
                plant=args.plant,
                t_end=args.t_end,
                objective=args.objective,
                direction="minimize" if args.minimize else "maximize",
                constraints=args.constraint,
                budget=args.budget,
                parameters=parameters,
                seed=args.seed,
                cluster=args.cluster,
                batch=args.batch,
                progress=progress,
            )
    except KeyboardInterrupt:
        print(f"servohex: interrupted: the finished trials are saved in {args.out}; the same command resumes", file=sys.stderr)
        return 130
    from . import fail

    design, best = t.design, t.best
    out = Console(highlight=False)
    out.print(f"{t.trials} trials ({t.ran} run now) in {t.wall_time:.1f} s" + ("" if best is None else f"; best: trial {best['trial']}"), soft_wrap=True)
    for label, row in (("preset design", design), ("best", best)):
        if row:
            out.print(
                f"  {label:<13} objective {row['objective']:.6g}  q_x {row['q_x']:.6g}  q_xdd {row['q_xdd']:.6g}  feasible {row['feasible']}", soft_wrap=True
            )
    if best is None:
        fail(f"none of the {t.trials} trials completed and met the constraints; see {args.out / 'catalogue'}")
        return 1
    out.print(f"wrote {t.fragment_path}", soft_wrap=True)
    return 0
