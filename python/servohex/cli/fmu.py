"""``servohex fmu export``: a plant or a built-in controller of a preset as an FMI 2.0 FMU,
written to ``--out`` (atomically), with a line on what it holds."""

from __future__ import annotations

import argparse
import zipfile
from collections import Counter
from pathlib import Path
from xml.etree import ElementTree

from rich.console import Console

from ._arguments import add_preset

NAME = "fmu"
HELP = "export a plant or a controller as an FMI 2.0 FMU (co-simulation; model exchange for plants) for Simulink, OpenModelica, Dymola, FMPy, ..."
EXAMPLE = "servohex fmu export --preset hahn-map --plant NMNPLV --out plant.fmu"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    actions = parser.add_subparsers(title="actions", dest="action", required=True, metavar="ACTION")
    export = actions.add_parser(
        "export",
        help="write the FMU of a plant or of a built-in controller",
        description="Write the FMU of a plant (inputs: valve commands; outputs: measurements) or of a built-in controller "
        "(inputs: measurements and reference; outputs: commands). docs/fmi.md lists its variables.",
        epilog=f"examples:\n  {EXAMPLE}\n  servohex fmu export --preset hahn-map --controller FL-RMNP --out fl-rmnp.fmu",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_preset(export)
    what = export.add_mutually_exclusive_group(required=True)
    what.add_argument("--plant", metavar="NAME", help="the plant, as for 'servohex run' (see 'servohex info')")
    what.add_argument("--controller", metavar="NAME", help="a built-in controller, as for 'servohex run'")
    export.add_argument("--out", type=Path, required=True, metavar="PATH", help="the .fmu file to write, e.g. plant.fmu")
    export.add_argument("--ts", type=float, metavar="S", help="sample time in s, the FMU's internal step (default: the preset's)")
    export.add_argument("--integrator", choices=("rk4", "dopri5"), default="rk4", help="a plant's integrator over one sample (default: %(default)s)")
    export.add_argument("--substeps", type=int, metavar="N", help="RK4 steps per sample (default: the preset's)")
    export.add_argument(
        "--hydraulic-valve",
        choices=("servovalve", "proportional"),
        help="valve of a hydraulic plant (default: the servovalve, command: current) or the one a controller drives (default: the one its command drives)",
    )
    export.add_argument("--chambers", choices=("thermal", "hahn"), help="chamber equations of a pneumatic plant (default: the plant's)")
    export.add_argument("--friction", choices=("stribeck", "viscous", "off"), help="friction law of a plant (default: the plant's)")
    export.add_argument("--end-stops", action=argparse.BooleanOptionalAction, default=None, help="whether a plant's end stops act (default: the plant's)")


def run(args: argparse.Namespace) -> int:
    from .. import fmu, load

    path = fmu.export(
        load(args.preset),
        path=args.out,
        plant=args.plant,
        controller=args.controller,
        ts=args.ts,
        integrator=args.integrator,
        substeps=args.substeps,
        hydraulic_valve=args.hydraulic_valve,
        chambers=args.chambers,
        friction=args.friction,
        end_stops=args.end_stops,
    )
    with zipfile.ZipFile(path) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
        binaries = [n.split("/")[1] for n in archive.namelist() if n.startswith("binaries/")]
    counts = Counter(v.get("causality", "local") for v in root.iter("ScalarVariable"))
    interfaces = " and ".join(e.tag for e in root if e.tag in ("CoSimulation", "ModelExchange"))
    Console(highlight=False).print(
        f"wrote {path}: {root.get('modelName')}, FMI 2.0 {interfaces} for {', '.join(binaries)}; "
        f"{counts['input']} inputs, {counts['output']} outputs, {counts['parameter']} parameters",
        soft_wrap=True,
    )
    return 0
