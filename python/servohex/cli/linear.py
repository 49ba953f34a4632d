"""``servohex linear``: a plant of a preset linearised about rest in a pose, and with
``--controller`` its sampled-data loop; the pole maps, the Bode plots per DOF, the modes as
CSV tables, the matrices (``.npz``) and a summary written under ``--out``, the modes per DOF
printed."""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from ._arguments import add_hydraulic_valve, add_preset
from ._progress import elapsed_status

NAME = "linear"
HELP = "linearise a plant (and its loop with a controller) about rest in a pose; write pole maps, Bode plots per DOF and the modes"
EXAMPLE = "servohex linear --preset hahn-map --plant NMNPLV --controller MS --friction viscous --out out/linear"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_preset(parser)
    parser.add_argument("--plant", metavar="NAME", help="plant, as for 'servohex run' (default: NMNPLV for a pneumatic preset, NMHY for a hydraulic one)")
    parser.add_argument(
        "--controller",
        metavar="NAME",
        help="close the loop with this controller (memoryless with a smooth law: PD, MS, CF-NM, CF-RM, CF-LM, FL-RMNP, FL-LMLP, GS-LMLP, RATE, FORCE, "
        "FORCE-FF), linearised in discrete time at the sample time (default: the plant alone)",
    )
    parser.add_argument("--pose", type=float, nargs=6, metavar=("X", "Y", "Z", "PHI", "THETA", "PSI"), help="operating pose, m and rad (default: home)")
    parser.add_argument("--ts", type=float, metavar="S", help="the loop's sample time in s (default: the preset's)")
    parser.add_argument(
        "--slope",
        choices=("mean", "extend", "retract"),
        default="mean",
        help="derivative of the valve flows at a centred spool, where they have a kink (default: %(default)s of the two one-sided ones)",
    )
    add_hydraulic_valve(parser, "valve of the hydraulic plants")
    parser.add_argument("--chambers", choices=("thermal", "hahn"), help="chamber equations of a pneumatic plant (default: the plant's)")
    parser.add_argument(
        "--friction",
        choices=("stribeck", "viscous", "off"),
        help="friction law (default: the plant's; the smoothed Stribeck law is a large damping at rest, valid below its smoothing velocity, "
        "'viscous' gives the model of sliding motion)",
    )
    parser.add_argument("--end-stops", choices=("on", "off"), help="whether the end stops act (default: the plant's)")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="write the figures, tables, matrices and summary.json into DIR")


def run(args: argparse.Namespace) -> int:
    from .. import linearize, load

    cfg = load(args.preset)
    options: dict[str, Any] = {
        "plant": args.plant,
        "at": args.pose,
        "slope": args.slope,
        "hydraulic_valve": args.hydraulic_valve,
        "chambers": args.chambers,
        "friction": args.friction,
        "end_stops": None if args.end_stops is None else args.end_stops == "on",
    }
    console = Console(highlight=False)
    models = {"open": linearize(cfg, **options)}
    if args.controller is not None:
        models["closed"] = linearize(cfg, controller=args.controller, ts=args.ts, **options)
    title = models["open"].plant + ("" if args.controller is None else f" + {models['closed'].controller}")
    console.print(f"{cfg.name}: {title}, linearised about rest" + ("" if args.pose is None else " at the given pose"), soft_wrap=True)
    args.out.mkdir(parents=True, exist_ok=True)
    with elapsed_status(console, "writing figures", lambda s: f"writing figures and tables: {s:.1f} s elapsed"):
        written = [path for kind, model in models.items() for path in write_model(model, args.out, kind)]
        written.append(write_summary(models, args.out / "summary.json"))
    console.print(dof_table(models))
    console.print("wrote " + ", ".join(str(p) for p in written), soft_wrap=True)
    return 0


def write_model(model: Any, out: Path, kind: str) -> list[Path]:
    """``poles_{kind}.png``, ``bode_{kind}.png``, ``modes_{kind}.csv`` and ``model_{kind}.npz``
    (A, B, C, D, the names and units, dt) of one model, each atomically."""
    import numpy as np

    from .. import files

    paths = [out / f"poles_{kind}.png", out / f"bode_{kind}.png", out / f"modes_{kind}.csv", out / f"model_{kind}.npz"]
    model.plot_poles(paths[0])
    model.plot_bode(paths[1])
    rows = model.table()
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    files.write_text(paths[2], text.getvalue())
    payload: dict[str, Any] = {name: np.asarray(getattr(model, name)) for name in ("A", "B", "C", "D", "x_c", "u_c", "y_c", "f_c")}
    payload |= {name: np.array(getattr(model, name)) for name in ("states", "state_units", "inputs", "input_units", "outputs", "output_units")}
    payload["dt"] = np.float64(model.dt)
    with files.atomic(paths[3]) as f:
        np.savez(f, **payload)
    return paths


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def write_summary(models: dict[str, Any], path: Path) -> Path:
    """summary.json: per model its kind, size, kink and per DOF its modes (frequency in Hz,
    damping) and, for the loop, the -3 dB bandwidth."""
    from .. import files

    summary: dict[str, Any] = {}
    for kind, m in models.items():
        entry: dict[str, Any] = {
            "plant": m.plant,
            "controller": m.controller,
            "dt": m.dt,
            "states": len(m.states),
            "inputs": len(m.inputs),
            "outputs": len(m.outputs),
            "slope": m.slope,
            "kink": m.kink,
            "max_drift": float(abs(m.f_c).max()),
            "modes": {d: [{"frequency_hz": _finite(x.frequency_hz), "damping": _finite(x.damping)} for x in ms] for d, ms in m.dof_modes().items()},
        }
        if m.controller is not None:
            entry["bandwidth_hz"] = dict(zip(("x", "y", "z", "phi", "theta", "psi"), (_finite(float(b)) for b in m.bandwidth()), strict=True))
        summary[kind] = entry
    return files.write_text(path, json.dumps(summary, indent=2, allow_nan=False) + "\n")


def _modes(ms: list[Any], count: int = 3) -> str:
    shown = [m for m in ms if math.isfinite(m.natural_frequency)][:count]
    return ", ".join(f"{m.frequency_hz:.3g} Hz ζ {m.damping:.2f}" for m in shown) or "-"


def dof_table(models: dict[str, Any]) -> Table:
    """The slowest modes per DOF, open and closed loop, with the loop's bandwidth."""
    table = Table(title="modes per DOF (slowest first)")
    table.add_column("DOF")
    table.add_column("plant")
    closed = models.get("closed")
    if closed is not None:
        table.add_column(f"loop with {closed.controller}")
        table.add_column("bandwidth (-3 dB)")
    open_modes = models["open"].dof_modes()
    closed_modes = None if closed is None else closed.dof_modes()
    bandwidth = None if closed is None else closed.bandwidth()
    for k, d in enumerate(open_modes):
        row = [d, _modes(open_modes[d])]
        if closed_modes is not None and bandwidth is not None:
            row += [_modes(closed_modes[d]), "-" if not math.isfinite(bandwidth[k]) else f"{bandwidth[k]:.3g} Hz"]
        table.add_row(*row)
    return table
