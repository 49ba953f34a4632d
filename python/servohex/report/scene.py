"""The 3-D view of one run: the platform at a sequence of frames along the run.

The legs run from the base joints B_i (fixed in R) to the table joints S_i, which the core
places at each recorded pose (:meth:`servohex.Platform.geometry`: the piston frames' origins,
S_i = r + A_RL0 a_i, Hahn eq. 3a). Each frame also carries what colours and marks a leg: its
force F_i, its chamber pressure difference p_I - p_II, whether it was in an end stop and
whether its valve was saturated at any sample since the previous frame (so that a short
contact between two frames is not lost).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..platform import Platform
from ..result import Result
from . import valves

Array = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class Scene:
    """The platform of one run at F frames, n legs."""

    samples: NDArray[np.int64]
    """Index of each frame's recorded sample, shape (F,)."""
    t: Array
    """Frame times (s), shape (F,)."""
    base_joints: Array
    """B_i in R (m), shape (n, 3)."""
    table_joints: Array
    """S_i in R at each frame (m), shape (F, n, 3)."""
    force: Array
    """Leg forces at each frame (N), shape (F, n)."""
    pressure_difference: Array
    """p_I - p_II at each frame (Pa), shape (F, n)."""
    end_stop: NDArray[np.bool_]
    """Leg in an end stop at a sample since the previous frame, shape (F, n)."""
    saturated: NDArray[np.bool_]
    """Valve at its command limit at a sample since the previous frame, shape (F, n)."""


def frame_samples(n_samples: int, frames: int) -> NDArray[np.int64]:
    """Indices of at most ``frames`` recorded samples, evenly spread, the first and the last
    included (all of them when there are no more than ``frames``)."""
    if n_samples <= frames:
        return np.arange(n_samples, dtype=np.int64)
    return np.unique(np.rint(np.linspace(0, n_samples - 1, frames)).astype(np.int64))


def in_end_stop(result: Result) -> NDArray[np.bool_]:
    """Per sample and leg, whether the piston is in an end stop, from the recorded events,
    shape (N, n)."""
    contact = np.zeros((len(result.t), result.n_legs), dtype=np.int8)
    for event in result.events:
        k = int(np.searchsorted(result.t, event.time, side="left"))
        contact[k:, event.leg] = event.contact
    return np.not_equal(contact, 0)


def build(result: Result, platform: Platform, frames: int) -> Scene:
    """The platform of ``result`` at at most ``frames`` frames (:func:`frame_samples`)."""
    samples = frame_samples(len(result.t), frames)
    geometry = platform.geometry()
    joints = np.array([[body["origin"] for body in platform.geometry(result.pose[k])["pistons"]] for k in samples], dtype=np.float64)
    # frame j stands for the samples after frame j-1 up to its own
    starts = np.concatenate(([0], samples[:-1] + 1))
    return Scene(
        samples=samples,
        t=result.t[samples],
        base_joints=np.asarray(geometry["base_joints"], dtype=np.float64),
        table_joints=joints.reshape(len(samples), result.n_legs, 3),
        force=result.force[samples],
        pressure_difference=(result.p_i - result.p_ii)[samples],
        end_stop=np.logical_or.reduceat(in_end_stop(result), starts, axis=0),
        saturated=np.logical_or.reduceat(valves.saturated(result), starts, axis=0),
    )


def rounded(values: Array, digits: int = 4) -> list[Any]:
    """``values`` rounded to ``digits`` significant digits of their largest magnitude, as
    nested lists for JSON (a plot needs no more, and the file stays small)."""
    values = np.asarray(values, dtype=np.float64)
    scale = float(np.max(np.abs(values))) if values.size else 0.0
    if scale == 0.0:
        return np.zeros_like(values).tolist()  # type: ignore[no-any-return]
    decimals = digits - 1 - int(np.floor(np.log10(scale)))
    return np.round(values, decimals).tolist()  # type: ignore[no-any-return]


def to_json(scene: Scene) -> dict[str, Any]:
    """The frames as the report's script reads them: lengths in mm, forces in kN,
    pressures in bar, marks as lists of 0-based leg indices per frame."""
    return {
        "t": scene.t.tolist(),
        "base": rounded(scene.base_joints * 1e3, 6),
        "joints": rounded(scene.table_joints.reshape(len(scene.t), -1) * 1e3, 6),
        "force": rounded(scene.force * 1e-3),
        "dp": rounded(scene.pressure_difference * 1e-5),
        "end_stop": [np.flatnonzero(row).tolist() for row in scene.end_stop],
        "saturated": [np.flatnonzero(row).tolist() for row in scene.saturated],
    }


def bounds(scenes: list[Scene]) -> tuple[Array, Array]:
    """Lowest and highest corner (m) of the box that holds every joint of ``scenes``."""
    points = np.concatenate([np.concatenate([s.base_joints, s.table_joints.reshape(-1, 3)]) for s in scenes])
    return points.min(axis=0), points.max(axis=0)
