"""Figures that compare runs, laid out as in the seeds (matplotlib, no pyplot: PNG through
Agg, no display needed).

- :func:`tracking` — Hahn Figs. 6a, 7a, 8b: column 1 the desired signals, then one column
  per run; rows the six DOF and their six accelerations; ``errors=True`` gives the layout of
  Figs. 6b, 7b, 8a with desired minus actual in the run columns.
- :func:`spatial` — Hahn Fig. 10: the 3-D path of the table point P0, desired and actual,
  one panel per run.
- :func:`quality_bars` — Hahn Fig. 11: q_x and q_xdd per signal and controller.
- :func:`step_responses` — Nanua Figs. 5–10: x, y, z of the table after a step command,
  one column per run.

Every function takes runs as an ordered mapping label -> :class:`servohex.Result`, returns
the matplotlib Figure and saves it to ``path`` when given (atomically:
:func:`servohex.files.save_figure`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import files
from .result import DOF, Result

__all__ = ["quality_bars", "spatial", "step_responses", "tracking"]

# pose shown in mm and mrad, accelerations in SI
_POSE_SCALE = 1e3
_POSE_UNITS = ("mm", "mm", "mm", "mrad", "mrad", "mrad")
_ACC_UNITS = ("m/s²", "m/s²", "m/s²", "rad/s²", "rad/s²", "rad/s²")
_SYMBOLS = ("x", "y", "z", "φ", "θ", "ψ")
_MAX_POINTS = 3000  # samples drawn per line; longer series are thinned evenly


def _stride(n: int) -> int:
    return max(1, math.ceil(n / _MAX_POINTS))


def _save(fig: Any, path: str | os.PathLike[str] | None) -> Any:
    if path is not None:
        files.save_figure(fig, path)
    return fig


def tracking(
    runs: Mapping[str, Result],
    *,
    errors: bool = False,
    title: str | None = None,
    path: str | os.PathLike[str] | None = None,
) -> Any:
    """Hahn Figs. 6a/7a/8b (``errors=False``: actual outputs, the desired ones drawn faintly
    behind) or Figs. 6b/7b/8a (``errors=True``: desired minus actual). Column 1 shows the
    desired signals of the first run; all runs should follow the same command input.
    Rows 1–6: x, y, z (mm), φ, θ, ψ (mrad); rows 7–12: their second time derivatives (m/s²,
    rad/s²). One time axis for all; one y scale per row across the run columns."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    if not runs:
        raise ValueError("runs is empty: expected at least one Result to draw")
    labels = list(runs)
    first = runs[labels[0]]
    cols = 1 + len(labels)
    # a fixed grid: 12 x (1 + runs) axes make the constrained layout engine slow
    width = 1.2 + 2.2 * cols
    fig = Figure(figsize=(width, 15.0))
    fig.subplots_adjust(left=1.0 / width, right=1.0 - 0.2 / width, bottom=0.04, top=0.94, hspace=0.25, wspace=0.45)
    axes = fig.subplots(12, cols, sharex=True, squeeze=False)
    for r in range(12):
        for c in range(2, cols):
            axes[r, c].sharey(axes[r, 1])
            axes[r, c].tick_params(labelleft=False)
    s = _stride(len(first.t))
    for r in range(12):
        k, acc = r % 6, r >= 6
        scale = 1.0 if acc else _POSE_SCALE
        unit = _ACC_UNITS[k] if acc else _POSE_UNITS[k]
        sym = _SYMBOLS[k] + ("̈" if acc else "")
        desired = (first.acceleration_ref if acc else first.pose_ref)[:, k] * scale
        axes[r, 0].plot(first.t[::s], desired[::s], color="0.2", lw=0.8)
        axes[r, 0].set_ylabel(f"{sym}_d ({unit})")
        for c, label in enumerate(labels, start=1):
            run = runs[label]
            rs = _stride(len(run.t))
            ref = (run.acceleration_ref if acc else run.pose_ref)[:, k] * scale
            act = (run.acceleration if acc else run.pose)[:, k] * scale
            ax = axes[r, c]
            if errors:
                ax.plot(run.t[::rs], (ref - act)[::rs], color="C3", lw=0.8)
            else:
                ax.plot(run.t[::rs], ref[::rs], color="0.75", lw=0.8)
                ax.plot(run.t[::rs], act[::rs], color="C0", lw=0.8)
        what = f"{sym}_d − {sym}" if errors else sym
        axes[r, 1].set_ylabel(f"{what} ({unit})", fontsize="small")
    for ax in axes.reshape(-1):
        ax.grid(True, lw=0.3)
        ax.tick_params(labelsize="x-small")
        ax.yaxis.set_major_locator(MaxNLocator(nbins=3))
    axes[0, 0].set_title("desired")
    for c, label in enumerate(labels, start=1):
        run = runs[label]
        note = "" if run.status == "completed" else f"\n(stopped at {run.error_time:.3g} s)"
        axes[0, c].set_title(label + note)
    for c in range(cols):
        axes[-1, c].set_xlabel("time t (s)")
    kind = first.signal.get("kind", "signal")
    what = "control errors (desired − actual)" if errors else "tracking and decoupling"
    fig.suptitle(title or f"{first.config.name}, {first.plant}: {what}, {kind}")
    return _save(fig, path)


def spatial(
    runs: Mapping[str, Result],
    *,
    title: str | None = None,
    path: str | os.PathLike[str] | None = None,
) -> Any:
    """Hahn Fig. 10: the path of the table point P0 (x, y, z offsets from the home pose, mm)
    per run, desired (grey, dashed) and actual (colour)."""
    from matplotlib.figure import Figure

    if not runs:
        raise ValueError("runs is empty: expected at least one Result to draw")
    labels = list(runs)
    n = len(labels)
    ncols = min(n, 4)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(3.6 * ncols, 3.6 * nrows + 0.6), layout="constrained")
    for j, label in enumerate(labels):
        run = runs[label]
        home = np.asarray(run.signal.get("home") or np.zeros(6), dtype=np.float64)[:3]
        s = _stride(len(run.t))
        ref = (run.pose_ref[::s, :3] - home) * _POSE_SCALE
        act = (run.pose[::s, :3] - home) * _POSE_SCALE
        ax = fig.add_subplot(nrows, ncols, j + 1, projection="3d")
        ax.plot(ref[:, 0], ref[:, 1], ref[:, 2], color="0.5", ls="--", lw=0.7, label="desired")
        ax.plot(act[:, 0], act[:, 1], act[:, 2], color=f"C{j % 10}", lw=0.8, label="actual")
        ax.set_xlabel("x (mm)", fontsize="small")
        ax.set_ylabel("y (mm)", fontsize="small")
        ax.set_zlabel("z (mm)", fontsize="small")
        ax.tick_params(labelsize="x-small")
        ax.set_title(label, fontsize="medium")
        if j == 0:
            ax.legend(loc="upper left", fontsize="x-small")
    first = runs[labels[0]]
    fig.suptitle(title or f"{first.config.name}, {first.plant}: spatial motion of the table, {first.signal.get('kind', 'signal')}")
    return _save(fig, path)


def quality_bars(
    rows: Sequence[Mapping[str, Any]],
    *,
    title: str | None = None,
    path: str | os.PathLike[str] | None = None,
) -> Any:
    """Hahn Fig. 11: grouped bars of ``q_x`` (top) and ``q_xdd`` (bottom), one group per
    ``signal``, one bar per ``controller`` (keys of each row, as in
    :meth:`servohex.compare.Comparison.rows`); logarithmic scale. A row whose index is not a
    positive finite number (a failed run) gets no bar."""
    from matplotlib.figure import Figure

    signals = list(dict.fromkeys(str(r["signal"]) for r in rows))
    labels = list(dict.fromkeys(str(r["controller"]) for r in rows))
    value = {(str(r["signal"]), str(r["controller"])): r for r in rows}
    fig = Figure(figsize=(max(6.0, 1.2 + 0.35 * len(signals) * len(labels)), 7.0), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    width = 0.8 / max(1, len(labels))
    x = np.arange(len(signals))
    for ax, key, name in ((axes[0], "q_x", "q_x (1/(m s))"), (axes[1], "q_xdd", "q_ẍ (1/(m/s))")):
        for j, label in enumerate(labels):
            heights = []
            for sig in signals:
                row = value.get((sig, label), {})
                v = row.get(key)
                if isinstance(v, (int, float)) and math.isfinite(v) and v > 0 and row.get("status") == "completed":
                    heights.append(float(v))
                else:
                    heights.append(np.nan)
            ax.bar(x - 0.4 + width * (j + 0.5), heights, width, label=label, color=f"C{j % 10}")
        ax.set_yscale("log")
        ax.set_ylabel(name)
        ax.grid(True, axis="y", lw=0.3, which="both")
    axes[1].set_xticks(x, signals)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, ncols=min(len(labels), 10), fontsize="small", loc="outside lower center")
    fig.suptitle(title or "quality indices (Hahn eq. 25a, Hahn eq. 25b); larger is better")
    return _save(fig, path)


def step_responses(
    runs: Mapping[str, Result],
    *,
    step_time: float,
    title: str | None = None,
    path: str | os.PathLike[str] | None = None,
) -> Any:
    """Nanua Figs. 5–10: x, y, z of the table (mm, offsets from the start pose) against time
    for each run (one column per run, shared axes per row), the commanded pose dashed and
    the step time marked."""
    from matplotlib.figure import Figure

    if not runs:
        raise ValueError("runs is empty: expected at least one Result to draw")
    labels = list(runs)
    fig = Figure(figsize=(1.0 + 3.4 * len(labels), 7.0), layout="constrained")
    axes = fig.subplots(3, len(labels), sharex=True, sharey="row", squeeze=False)
    for c, label in enumerate(labels):
        run = runs[label]
        start = run.pose_ref[0]
        for k in range(3):
            ax = axes[k, c]
            ax.plot(run.t, (run.pose_ref[:, k] - start[k]) * _POSE_SCALE, color="0.5", ls="--", lw=0.8, label="command")
            ax.plot(run.t, (run.pose[:, k] - start[k]) * _POSE_SCALE, color=f"C{c}", lw=1.0, label="table")
            ax.axvline(step_time, color="0.7", lw=0.5, ls=":")
            ax.grid(True, lw=0.3)
            if c == 0:
                ax.set_ylabel(f"{DOF[k]} − {DOF[k]}(0) (mm)")
        axes[0, c].set_title(label)
        axes[-1, c].set_xlabel("time t (s)")
    axes[0, 0].legend(loc="best", fontsize="small")
    first = runs[labels[0]]
    fig.suptitle(title or f"{first.config.name}, {first.plant}: step response")
    return _save(fig, path)
