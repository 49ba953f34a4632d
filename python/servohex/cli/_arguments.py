"""Options that several subcommands share, declared once."""

from __future__ import annotations

import argparse


def add_preset(parser: argparse.ArgumentParser) -> None:
    """``--preset P``: the machine, a preset name or a TOML path (default hahn-map)."""
    parser.add_argument(
        "--preset",
        default="hahn-map",
        metavar="P",
        help="preset name (see 'servohex info') or path to a TOML parameter file (default: %(default)s)",
    )


def add_hydraulic_valve(parser: argparse.ArgumentParser, what: str) -> None:
    """``--hydraulic-valve {servovalve,proportional}`` (default: the valve that reads the
    controller's command)."""
    parser.add_argument(
        "--hydraulic-valve",
        choices=("servovalve", "proportional"),
        help=f"{what} (default: the one that reads the controller's command: servovalve current for RATE, proportional spool position for FORCE and FORCE-FF)",
    )
