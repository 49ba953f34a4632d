"""``servohex info``: the shipped presets, the model catalogue, the plants and controllers (with
what each plant name contains and the command each controller writes), and the version; with
``--preset P``, which plants and controllers P can host and why it cannot host the others."""

from __future__ import annotations

import argparse

from rich.console import Console
from rich.table import Table

NAME = "info"
HELP = "list the presets, models, plants and controllers (with --preset: which the preset can host, and why not), and the version"
EXAMPLE = "servohex info --preset nanua-hydraulic"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--preset",
        metavar="P",
        help="a preset name or TOML path: mark the plants and controllers it can host, with the reason for the others",
    )


def run(args: argparse.Namespace) -> int:
    from .. import __version__, load, presets
    from ..models import MODELS
    from ..simulation import controller_catalogue, plant_catalogue, plants

    console = Console(highlight=False)
    if not console.is_terminal:  # a pipe or a file: wide rows, not words broken over lines
        console = Console(highlight=False, width=240)
    console.print(f"servohex {__version__}")

    table = Table(title="presets (servohex.load(name), --preset NAME)", title_justify="left")
    for column in ("name", "legs", "actuator", "description"):
        table.add_column(column)
    for name in presets():
        preset = load(name)
        table.add_row(name, f"{preset.n_legs} {preset.leg_type}", preset.actuator, preset.description)
    console.print(table)

    table = Table(title="models", title_justify="left")
    for column in ("name", "part", "in Python", "description"):
        table.add_column(column)
    for model in MODELS:
        table.add_row(model.name, model.kind, "yes" if model.available else "not yet", model.description)
    console.print(table)

    cfg = None if args.preset is None else load(args.preset)
    hosted = None if cfg is None else plants(cfg)
    title = "plants (servohex run --plant NAME; options --chambers, --friction, --end-stops)"
    table = Table(title=title if cfg is None else f"{title}, on {cfg.name}", title_justify="left")
    for column in ("name", "actuators", "defaults: chambers, friction, end stops", "contains") + (() if cfg is None else ("on this preset",)):
        table.add_column(column)
    for p in plant_catalogue():
        defaults = f"{p.chambers or '-'}, {p.friction}, {'on' if p.end_stops else 'off'}"
        row = [p.name, p.medium, defaults, p.description]
        if hosted is not None:
            row.append(("yes (default)" if p.name == hosted[0] else "yes") if p.name in hosted else f"no: needs a {p.medium} preset")
        table.add_row(*row)
    console.print(table)

    title = "controllers (servohex run --controller NAME)"
    table = Table(title=title if cfg is None else f"{title}, on {cfg.name}", title_justify="left")
    for column in ("name", "writes", "model it is based on (Hahn Table 2)", "sensors") + (() if cfg is None else ("on this preset",)):
        table.add_column(column)
    for c in controller_catalogue(cfg):
        row = [c.name, f"{c.command} ({c.unit})", c.model, ", ".join(c.sensors)]
        if cfg is not None:
            row.append("yes" if c.reason is None else f"no: {c.reason}")
        table.add_row(*row)
    console.print(table)
    return 0
