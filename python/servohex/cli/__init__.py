"""The ``servohex`` command line. Each subcommand is a module of this package with ``NAME``,
``HELP``, ``EXAMPLE``, ``add_arguments(parser)`` and ``run(args) -> int``; add a module to
``COMMANDS`` to add a subcommand."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .._core import ServohexError
from . import actuator, bench, compare, fmu, identify, info, kinematics, linear, realtime, report, reproduce, run, study, tune

COMMANDS = (info, kinematics, actuator, run, realtime, compare, reproduce, report, study, tune, bench, fmu, linear, identify)

PROG = "servohex"


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line and exit with status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{PROG}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``servohex`` and all its subcommands."""
    parser = _Parser(
        prog=PROG,
        description="Simulation and control of parallel robots driven by servopneumatic and servohydraulic actuators.",
        epilog="examples:\n  servohex info\n  servohex kinematics --preset hahn-map --pose 0 0 0.52 0 0.05 0\n"
        "  servohex actuator --preset nanua-hydraulic --step 0.5 --out out/bench\n"
        "  servohex run --preset hahn-map --plant NMNPLV --controller PD --signal earthquake --t-end 16 --out out/\n"
        "  servohex compare --preset hahn-map --signal earthquake --controllers PD,MS,CF-RM,FL-RMNP --out out/compare\n"
        "  servohex reproduce hahn2005 --out out/hahn2005\n"
        "  servohex fmu export --preset hahn-map --plant NMNPLV --out plant.fmu",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    parser.add_argument(
        "--plugin",
        action="append",
        default=[],
        metavar="PATH",
        help="load a controller plugin (shared library, docs/controllers.md) before the command; its controller is then known by name; repeatable",
    )
    sub = parser.add_subparsers(title="commands", dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        p = sub.add_parser(
            command.NAME,
            help=command.HELP,
            description=command.HELP,
            epilog=f"example:\n  {command.EXAMPLE}",
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        command.add_arguments(p)
        p.set_defaults(run=command.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command line; returns the exit status (0 ok, 1 error, 2 usage error)."""
    args = build_parser().parse_args(argv)
    try:
        from ..simulation import load_plugin

        for path in args.plugin:
            load_plugin(path)
        return int(args.run(args) or 0)
    except (ServohexError, OSError, ValueError) as exc:
        fail(exc)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


def fail(exc: BaseException | str) -> None:
    """Prints one line ``servohex: error: ...`` on stderr."""
    text = str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}"
    print(f"{PROG}: error: {' '.join(text.split())}", file=sys.stderr)
