"""``servohex kinematics``: inverse kinematics, stroke margins, conditioning and the forward-
kinematics round trip at one pose."""

from __future__ import annotations

import argparse

import numpy as np
from rich.console import Console
from rich.table import Table

from ._arguments import add_preset

NAME = "kinematics"
HELP = "leg displacements, stroke margins, Jacobian condition and FK round trip at a pose"
EXAMPLE = "servohex kinematics --preset hahn-map --pose 0.01 0 0.52 0 0.05 0"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_preset(parser)
    parser.add_argument(
        "--pose",
        nargs=6,
        type=float,
        metavar=("X", "Y", "Z", "PHI", "THETA", "PSI"),
        help="table pose: position of P0 in m, Bryant angles in rad (default: the home pose)",
    )
    parser.add_argument("--degrees", action="store_true", help="read PHI THETA PSI in degrees")


def run(args: argparse.Namespace) -> int:
    from .. import Platform, PoseError, load
    from . import fail

    cfg = load(args.preset)
    platform = Platform(cfg)
    pose = platform.home_pose if args.pose is None else np.array(args.pose, dtype=float)
    if args.degrees:
        pose[3:] = np.radians(pose[3:])
    report = platform.check_pose(pose)

    console = Console(highlight=False)
    console.print(f"{cfg.name}: {platform.n_legs} {cfg.leg_type} legs, stroke {platform.stroke:g} m")
    position = ", ".join(f"{v:.6g}" for v in pose[:3])
    angles = ", ".join(f"{v:.6g}" for v in pose[3:])
    console.print(f"pose (x, y, z) = ({position}) m, (phi, theta, psi) = ({angles}) rad", soft_wrap=True)

    table = Table()
    for column in ("leg", "z (m)", "stroke margin (m)", "nearest end", "status"):
        table.add_column(column, justify="right")
    outside = {v["leg"]: v for v in report["violations"]}
    for i, (z, margin) in enumerate(zip(report["z"], report["stroke_margin"], strict=True)):
        end = "z = 0" if z < platform.stroke - z else "z = stroke"
        status = f"outside by {outside[i]['amount']:.6f} m" if i in outside else "ok"
        table.add_row(str(i), f"{z:.6f}", f"{margin:.6f}", end, status)
    console.print(table)
    lines = [
        f"smallest stroke margin  {report['min_margin']:.6f} m",
        f"Jacobian condition      {report['condition']:.4g}  (J_t6, rotations scaled by the table joint radius)",
        f"singularity margin      {report['singularity_margin']:.4g}  (smallest singular value of that J_t6)",
    ]
    for line in lines:
        console.print(line, soft_wrap=True)

    if report["violations"]:
        v = report["violations"][0]
        message = f"leg {v['leg']} is outside its stroke: z = {v['z']:.6f} m exceeds {v['limit']} by {v['amount']:.6f} m"
        fail(PoseError(f"pose: {message}"))
        return 1
    solved = platform.forward_kinematics(report["z"], guess=platform.home_pose)
    error = float(np.linalg.norm(solved - pose))
    console.print(f"FK round trip error     {error:.3e}  (|FK(IK(pose)) - pose|, FK started at the home pose)", soft_wrap=True)
    return 0
