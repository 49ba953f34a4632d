"""``servohex realtime``: one run paced to the wall clock, under a controller of the preset or
with its commands from a UDP peer, and its deadline statistics as a table; the Result written
to ``--out`` (Parquet, atomically).

The core paces the run on a thread of its own without the GIL; this thread keeps the spinner
current and Ctrl-C stops the run within a sample, its partial result written like a finished
one with status "interrupted".
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console
from rich.table import Table

from ..realtime import UDP, RealtimeReport, realtime
from ._arguments import add_hydraulic_valve, add_preset
from ._progress import elapsed_status
from .run import SIGNALS, _signal

NAME = "realtime"
HELP = "run a simulation paced to the wall clock, its commands from a controller or a UDP peer; print the deadline statistics"
EXAMPLE = "servohex realtime --preset hahn-map --controller PD --signal circle --duration 10 --out out/realtime.parquet"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_preset(parser)
    parser.add_argument("--plant", metavar="NAME", help="plant, as for 'servohex run' (default: the preset's)")
    parser.add_argument(
        "--controller",
        metavar="NAME",
        help="controller, as for 'servohex run', or 'udp' for commands from --udp-peer (default: udp with --udp-peer, else the preset's)",
    )
    parser.add_argument("--signal", choices=SIGNALS, default="circle", help="command input, with its defaults (default: %(default)s)")
    parser.add_argument(
        "--signal-param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a parameter of the signal as a Python literal, e.g. radius=0.03; repeatable (see help(servohex.signals.<name>))",
    )
    parser.add_argument("--duration", type=float, required=True, metavar="S", help="run time in s, paced to the wall clock (at most one day)")
    parser.add_argument("--ts", type=float, metavar="S", help="controller sample time in s, the pacing period (default: the preset's)")
    parser.add_argument("--settle", type=float, default=0.0, metavar="S", help="settle time in s before t = 0, paced too (default: %(default)g)")
    add_hydraulic_valve(parser, "valve of the hydraulic plants")
    parser.add_argument(
        "--udp-peer",
        metavar="IP:PORT",
        help="the process that gives the commands: each sample a measurement packet goes there and its command packet is awaited (docs/realtime.md)",
    )
    parser.add_argument(
        "--udp-bind",
        metavar="IP:PORT",
        help="the simulation's address (default: a free port on loopback for a loopback peer, else on every address)",
    )
    parser.add_argument(
        "--command-deadline",
        type=float,
        metavar="S",
        help="how long after a sample's start its command may arrive, in s; a later one is missing and the last command held (default: ts/2)",
    )
    parser.add_argument(
        "--spin",
        type=float,
        metavar="S",
        help="sleep until this long before each sample's start, then spin, in s; 0 only sleeps (default: 0.0002)",
    )
    parser.add_argument("--force", action="store_true", help="run even if the reference fails the feasibility check (stroke, singularity, speed)")
    parser.add_argument("--out", type=Path, metavar="PATH", help="write the Result to this Parquet file, e.g. result.parquet (default: write nothing)")


def run(args: argparse.Namespace) -> int:
    from .. import SimulationError, load, signals
    from . import fail

    cfg = load(args.preset)
    controller = args.controller or (UDP if args.udp_peer is not None else None)
    signal = _signal(signals, args.signal, args.signal_param, cfg)
    if not args.force:
        signals.feasibility(cfg, signal)
    console = Console(highlight=False)
    source = f"commands from {args.udp_peer}" if controller == UDP else (controller or "the preset's controller")
    console.print(f"{cfg.name}: {args.signal} for {args.duration:g} s paced to the wall clock, {source}", soft_wrap=True)

    error: BaseException | None = None
    with elapsed_status(console, f"running {args.duration:g} s", lambda s: f"running {args.duration:g} s in real time: {s:.1f} s elapsed", every=0.2):
        try:
            result, report = realtime(
                cfg,
                signal=signal,
                duration=args.duration,
                plant=args.plant,
                controller=controller,
                udp_bind=args.udp_bind,
                udp_peer=args.udp_peer,
                command_deadline=args.command_deadline,
                spin=args.spin,
                ts=args.ts,
                settle=args.settle,
                hydraulic_valve=args.hydraulic_valve,
            )
        except (SimulationError, KeyboardInterrupt) as exc:
            if getattr(exc, "report", None) is None:
                raise
            error, result, report = exc, exc.result, exc.report  # type: ignore[union-attr]

    console.print(f"{result.plant} + {result.controller}, {report.samples} samples of {report.sample_time * 1e3:g} ms in {report.wall_time:.3f} s")
    console.print(timing_table(report))
    if report.command_deadline is not None:  # a run with a UDP peer
        console.print(f"UDP {report.udp_local} <-> {report.udp_peer}, command deadline {report.command_deadline * 1e3:g} ms", soft_wrap=True)
        console.print(udp_table(report))
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        console.print(f"wrote {result.save(args.out)}", soft_wrap=True)
    if isinstance(error, KeyboardInterrupt):
        console.print(f'interrupted at t = {result.t_reached:g} s; the partial result is marked status "interrupted"')
        return 130
    if error is not None:
        fail(error)
        return 1
    return 0


def timing_table(report: RealtimeReport) -> Table:
    """Start error and step compute time (p50, p99, max in µs), late samples and overruns."""
    table = Table(title="deadlines", title_justify="left")
    for column in ("", "p50", "p99", "max", "unit"):
        table.add_column(column, justify="left" if column in ("", "unit") else "right")
    for label, name in (("start error", "start_error"), ("step compute", "compute")):
        table.add_row(label, *(f"{getattr(report, f'{name}_{q}') * 1e6:.1f}" for q in ("p50", "p99", "max")), "us")
    table.add_row("late samples", "", "", str(report.late), f"of {report.samples}")
    table.add_row("overruns", "", "", str(report.overruns), f"of {report.samples}")
    return table


def udp_table(report: RealtimeReport) -> Table:
    """The counts of the UDP exchange."""
    table = Table()
    table.add_column("UDP")
    table.add_column("count", justify="right")
    for label, count in (
        ("measurement packets sent", report.packets_sent),
        ("datagrams received", report.packets_received),
        ("commands applied", report.commands_applied),
        ("commands missing (last held)", report.commands_missing),
        ("stale commands (dropped)", report.commands_stale),
        ("rejected datagrams", report.packets_rejected),
    ):
        table.add_row(label, str(count))
    if report.first_rejection is not None:
        table.caption = f"first rejection: {report.first_rejection}"
    return table
