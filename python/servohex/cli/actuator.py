"""``servohex actuator``: one actuator of a preset on the bench, driven by a valve step."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from rich.console import Console

from ._arguments import add_hydraulic_valve, add_preset

NAME = "actuator"
HELP = "run one actuator of a preset on the bench (a valve step moving a mass) and plot it"
EXAMPLE = "servohex actuator --preset hahn-map --step 0.5 --out out/bench"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_preset(parser)
    parser.add_argument(
        "--step",
        type=float,
        default=0.5,
        metavar="U",
        help="valve command after the step, as a fraction of the full command, -1..1 (default: %(default)s)",
    )
    parser.add_argument("--t-step", type=float, default=0.01, metavar="S", help="time of the step in s (default: %(default)s)")
    parser.add_argument("--t-end", type=float, default=0.5, metavar="S", help="end time in s (default: %(default)s)")
    parser.add_argument("--leg", type=int, default=0, help="leg whose actuator and piston are used (default: %(default)s)")
    parser.add_argument("--mass", type=float, default=10.0, metavar="KG", help="load mass in kg (default: %(default)s)")
    parser.add_argument(
        "--inclination",
        type=float,
        default=0.0,
        metavar="RAD",
        help="axis angle above the horizontal in rad, |angle| <= pi/2; 1.570796 lifts the load (default: %(default)s)",
    )
    parser.add_argument("--valve", choices=("LV", "TV"), default="LV", help="pneumatic valve model (default: %(default)s)")
    parser.add_argument("--chambers", choices=("thermal", "hahn"), default="thermal", help="pneumatic chamber model (default: %(default)s)")
    add_hydraulic_valve(parser, "hydraulic valve model")
    parser.add_argument("--out", type=Path, metavar="DIR", help="write actuator.png and actuator.csv into DIR (default: write nothing)")


def run(args: argparse.Namespace) -> int:
    from .. import load
    from ..actuator import actuator_bench, plot_actuator_bench
    from . import fail

    cfg = load(args.preset)
    console = Console(highlight=False)
    with console.status("running the bench"):
        result = actuator_bench(
            cfg,
            leg=args.leg,
            command=args.step,
            t_end=args.t_end,
            t_step=args.t_step,
            mass=args.mass,
            inclination=args.inclination,
            valve=args.valve,
            chambers=args.chambers,
            hydraulic_valve=args.hydraulic_valve or "servovalve",
        )
    console.print(
        f"{cfg.name}: {result.kind} actuator of leg {args.leg}, moving mass {result.moving_mass:g} kg, RK4 step {result.dt:.3g} s, {len(result.t)} samples",
        soft_wrap=True,
    )
    if len(result.t):
        lines = [
            f"position z       {result.z[0]:.6f} -> {result.z[-1]:.6f} m",
            f"peak velocity    {np.max(np.abs(result.zdot)):.4g} m/s",
            f"pressures        p_I {result.p_i[-1] * 1e-5:.4g} bar, p_II {result.p_ii[-1] * 1e-5:.4g} bar (final, absolute)",
            f"end-stop events  {len(result.events)}",
        ]
        for line in lines:
            console.print(line, soft_wrap=True)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        figure = plot_actuator_bench(result, args.out / "actuator.png")
        table = args.out / "actuator.csv"
        series = ("t", "z", "zdot", "p_i", "p_ii", "temp_i", "temp_ii", "spool", "command", "force", "friction", "end_stop")
        names = [n for n in series if getattr(result, n) is not None]
        columns = np.column_stack([getattr(result, n) for n in names])
        np.savetxt(table, columns, delimiter=",", header=",".join(names), comments="")
        console.print(f"wrote {figure} and {table}", soft_wrap=True)
    if result.status != "completed":
        fail(f"actuator bench {result.status} at t = {result.failure_time} s: {result.message}")
        return 1
    return 0
