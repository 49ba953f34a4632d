"""``servohex info``: the shipped presets, the model catalogue and the version."""

from __future__ import annotations

import argparse

from rich.console import Console
from rich.table import Table

NAME = "info"
HELP = "list the shipped presets, the models (and which this version implements), the controllers, and the version"
EXAMPLE = "servohex info"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """No options."""


def run(args: argparse.Namespace) -> int:
    from .. import __version__, load, presets
    from ..models import MODELS

    console = Console(highlight=False)
    console.print(f"servohex {__version__}")

    table = Table(title="presets (servohex.load(name), --preset NAME)", title_justify="left")
    for column in ("name", "legs", "actuator", "description"):
        table.add_column(column)
    for name in presets():
        cfg = load(name)
        table.add_row(name, f"{cfg.n_legs} {cfg.leg_type}", cfg.actuator, cfg.description)
    console.print(table)

    table = Table(title="models", title_justify="left")
    for column in ("name", "part", "in Python", "description"):
        table.add_column(column)
    for model in MODELS:
        table.add_row(model.name, model.kind, "yes" if model.available else "not yet", model.description)
    console.print(table)

    from .. import _core

    table = Table(title="controllers (servohex run --controller NAME)", title_justify="left")
    for column in ("name", "model it is based on (Hahn Table 2)", "sensors"):
        table.add_column(column)
    for name, model, sensors in _core.simulation_names()["controller_catalogue"]:
        table.add_row(name, model, ", ".join(sensors))
    console.print(table)
    return 0
