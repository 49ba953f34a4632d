"""``servohex identify``: config parameters of a preset fitted to a measured record (CSV or
Parquet) by output-error least squares, on the single-actuator bench or a full plant run open
loop from the measured commands; the fit report (markdown, JSON), the figures and the
identified parameter set written under ``--out``."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from ._arguments import add_hydraulic_valve, add_preset
from ._progress import elapsed_status

NAME = "identify"
HELP = "fit config parameters to a measured record (commands, displacements, pressures) and report their confidence intervals"
EXAMPLE = "servohex identify bench.csv --preset hahn-map --plant bench --params friction.viscous,friction.coulomb --out out/identify"


def _assignments(text: str) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        if not sep:
            raise argparse.ArgumentTypeError(f"{item!r}: expected KEY=VALUE")
        try:
            out[key.strip()] = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{item!r}: {value!r} is not a number") from None
    return out


def _names(text: str) -> list[str]:
    names = [p.strip() for p in text.split(",") if p.strip()]
    if not names:
        raise argparse.ArgumentTypeError("expected comma-separated names")
    return names


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("measured", type=Path, help="the record: .csv or .parquet (a servohex result, or columns t, u_k, z_k, p_i_k, p_ii_k with units)")
    add_preset(parser)
    parser.add_argument(
        "--plant",
        default="bench",
        metavar="NAME",
        help="'bench' (one actuator, a one-leg record) or a plant as for 'servohex run', simulated open loop from the commands (default: %(default)s)",
    )
    parser.add_argument(
        "--params", type=_names, required=True, metavar="K1,K2", help="dotted config keys to fit, e.g. friction.coulomb,pneumatic.valve.natural_frequency"
    )
    parser.add_argument("--start", type=_assignments, metavar="K=V,...", help="start values of some of the fitted keys (default: the preset's)")
    parser.add_argument("--outputs", type=_names, metavar="S1,S2", help="measured series to fit: z, p_i, p_ii, acceleration (default: all in the record)")
    parser.add_argument(
        "--noise", type=_assignments, metavar="S=SIGMA,...", help="noise level per series in SI units, e.g. z=5e-6,p_i=500 (default: estimated)"
    )
    parser.add_argument("--confidence", type=float, default=0.95, help="level of the confidence intervals (default: %(default)s)")
    parser.add_argument(
        "--max-evaluations",
        type=int,
        default=200,
        metavar="N",
        help="residual evaluations per fit round at most (SciPy's max_nfev); each iteration adds p finite-difference simulations, "
        "p the fitted parameters and start-state values (default: %(default)s)",
    )
    parser.add_argument("--leg", type=int, help="bench: the preset's leg whose actuator is used (default: 0)")
    parser.add_argument("--mass", type=float, metavar="KG", help="bench: load mass in kg (default: 10)")
    parser.add_argument("--inclination", type=float, metavar="RAD", help="bench: axis angle above the horizontal in rad (default: 0)")
    parser.add_argument("--chambers", choices=("thermal", "hahn"), help="pneumatic chamber equations (default: the model's)")
    add_hydraulic_valve(parser, "hydraulic valve model")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="write fit.md, fit.json, fit.png, residuals.png and identified.toml into DIR")


def run(args: argparse.Namespace) -> int:
    from .. import identify, load

    cfg = load(args.preset)
    console = Console(highlight=False)
    options: dict[str, Any] = {
        "leg": args.leg,
        "mass": args.mass,
        "inclination": args.inclination,
        "chambers": args.chambers,
        "hydraulic_valve": args.hydraulic_valve,
    }
    state = {"simulations": 0}

    def progress(simulations: int, _elapsed: float) -> None:
        state["simulations"] = simulations

    with elapsed_status(console, "fitting", lambda s: f"fitting: {state['simulations']} simulations, {s:.1f} s elapsed"):
        fit = identify(
            args.measured,
            cfg,
            params=args.params,
            plant=args.plant,
            start=args.start,
            outputs=args.outputs,
            noise=args.noise,
            confidence=args.confidence,
            max_evaluations=args.max_evaluations,
            progress=progress,
            **options,
        )
    console.print(f"{cfg.name}: {fit.model}", soft_wrap=True)
    table = Table(title=f"identified parameters ({100 * fit.confidence:g} % intervals)")
    for column in ("key", "start", "identified", f"{100 * fit.confidence:g} % interval", "note"):
        table.add_column(column)
    for p in fit.parameters:
        if p.value is not None and p.interval is not None:
            note = "" if p.linear else "approximate: the model is nonlinear over it (fit.md)"
            table.add_row(p.key, f"{p.start:.4g}", f"{p.value:.4g} {p.unit}", f"{p.interval[0]:.4g} … {p.interval[1]:.4g}", note)
        else:
            table.add_row(p.key, f"{p.start:.4g}", "not identifiable", "-", p.reason.split(":")[0] + " (fit.md says along what)")
    console.print(table)
    iteration = "-" if math.isnan(fit.iteration_time_median) else f"{1e3 * fit.iteration_time_median:.3g} ms"
    console.print(
        f"{fit.iterations} iterations, {fit.evaluations} simulations in {fit.wall_time:.3g} s; one iteration {iteration}, "
        f"one simulation {1e3 * fit.simulation_time_median:.3g} ms (medians); residual variance {fit.residual_variance:.3g}",
        soft_wrap=True,
    )
    first, last = fit.rounds[0]["residual_variance"], fit.rounds[-1]["residual_variance"]
    if last > 2.0 * first:
        console.print(
            f"[yellow]holding the parameters that are not identifiable at their start values raised the residual variance from {first:.3g} to {last:.3g}; "
            "the intervals of the others assume those values (fit.md)[/yellow]",
            soft_wrap=True,
        )
    written = fit.save(args.out)
    console.print("wrote " + ", ".join(str(p) for p in written), soft_wrap=True)
    if not fit.converged:
        from . import fail

        fail(f"the fit did not converge: {fit.message} (raise --max-evaluations or start nearer)")
        return 1
    return 0
