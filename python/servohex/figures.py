"""Figures that compare runs, laid out as in the seeds (matplotlib, no pyplot: PNG through
Agg, no display needed).

- :func:`tracking` — Hahn Figs. 6a, 7a, 8b: column 1 the desired signals, then one column
  per run; rows the six DOF and their six accelerations; ``errors=True`` gives the layout of
  Figs. 6b, 7b, 8a: desired minus actual, one column per run, each on its own scale with
  its largest error written in the panel.
- :func:`spatial` — Hahn Fig. 10: the 3-D path of the table point P0, desired and actual,
  one panel per run, the same x, y, z ranges in every panel.
- :func:`frequency_responses` — a sine sweep read against frequency: magnitude and phase
  per DOF of :func:`servohex.frequency_response`, one colour per run.
- :func:`quality_bars` — Hahn Fig. 11: q_x and q_xdd per signal and controller.
- :func:`step_responses` — Nanua Figs. 5–10: x, y, z of the table after a step command,
  one column per run.

Every function takes runs as an ordered mapping label -> :class:`servohex.Result`, returns
the matplotlib Figure and saves it to ``path`` when given (atomically, PNG with a palette:
:func:`save`).

Units: translations in mm, rotations in mrad, their accelerations in m/s² and rad/s², as in
the terminal output and tables of the commands. A DOF that the command input leaves at rest
(:data:`servohex.quality.UNCOMMANDED_TOLERANCE`) is said to be at rest rather than drawn as
a flat line, and a motion or error below :data:`TINY` (round-off of the exact kinematics) is
written as "< 1e-9 m" rather than drawn as if it were motion. Long series are thinned for
drawing to a min/max envelope of :data:`MAX_POINTS` samples (every peak kept).
"""

from __future__ import annotations

import dataclasses
import math
import os
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np

from . import files
from .quality import UNCOMMANDED_TOLERANCE
from .result import DOF, DOF_UNITS, Result

__all__ = ["MAX_POINTS", "PNG_COLOURS", "TINY", "frequency_responses", "quality_bars", "save", "spatial", "step_responses", "tracking"]

# pose shown in mm and mrad, accelerations in SI
_POSE_SCALE = 1e3
_POSE_UNITS = ("mm", "mm", "mm", "mrad", "mrad", "mrad")
_ACC_UNITS = ("m/s²", "m/s²", "m/s²", "rad/s²", "rad/s²", "rad/s²")
_SYMBOLS = ("x", "y", "z", "φ", "θ", "ψ")
MAX_POINTS = 1600
"""Samples drawn per line at most: longer series are thinned to the minimum and maximum of
each of MAX_POINTS / 2 equal stretches (a panel is a few hundred pixels wide)."""
PNG_COLOURS = 128
"""Colours of the palette PNG figures are written with (:func:`save`)."""
TINY = 1e-9
"""Motions and errors below this (m, rad; m/s², rad/s² for accelerations) are round-off: they
are written as "< 1e-9 m", not drawn."""


def _thin(t: Any, y: Any) -> tuple[Any, Any]:
    """``t``, ``y`` thinned to the min/max envelope of :data:`MAX_POINTS` samples."""
    n = len(t)
    if n <= MAX_POINTS:
        return t, y
    buckets = MAX_POINTS // 2
    size = n // buckets
    block = np.asarray(y[: buckets * size]).reshape(buckets, size)
    base = np.arange(buckets) * size
    index = np.sort(np.stack([base + np.argmin(block, axis=1), base + np.argmax(block, axis=1)], axis=1), axis=1).reshape(-1)
    index = np.concatenate([index, [n - 1]])
    return t[index], y[index]


def _peaks(t: Any, y: Any, buckets: int = 400) -> tuple[Any, Any]:
    """The envelope of |y|: its largest value in each of ``buckets`` equal stretches, at the
    stretch's middle time (for a log scale, where the zero crossings of y would be spikes)."""
    n = len(t)
    if n < 2 * buckets:
        return t, np.abs(y)
    size = n // buckets
    block = np.abs(np.asarray(y[: buckets * size])).reshape(buckets, size)
    return np.asarray(t[: buckets * size]).reshape(buckets, size).mean(axis=1), block.max(axis=1)


def _at_rest(series: Any) -> bool:
    """Whether a reference coordinate stays at its initial value (as the quality indices
    count a DOF uncommanded)."""
    return len(series) == 0 or float(np.ptp(series)) <= UNCOMMANDED_TOLERANCE * max(1.0, abs(float(series[0])))


def _below(unit: str) -> str:
    """The text written instead of a round-off motion: "< 1e-9 m"."""
    return f"< {TINY:.0e}".replace("e-0", "e-") + f" {unit}"


_BOX = {"boxstyle": "square,pad=0.15", "facecolor": "white", "edgecolor": "none", "alpha": 0.8}


def save(fig: Any, path: str | os.PathLike[str] | None) -> Any:
    """Saves ``fig`` to ``path`` atomically (none: not saved) and returns it. A PNG is
    written with a palette of :data:`PNG_COLOURS` colours (Pillow's fast octree), a third
    of the size of the full-colour image for line figures, drawn at the figure's own dpi and
    face colour (the ``savefig.*`` settings do not apply); other formats as matplotlib writes
    them (:func:`servohex.files.save_figure`)."""
    if path is None:
        return fig
    path = Path(path)
    if path.suffix.lower() != ".png":
        files.save_figure(fig, path)
        return fig
    from matplotlib import rc_context
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    # the pixels straight from Agg's buffer: through savefig they were encoded as a full-colour
    # PNG and decoded again before the palette (0.1-0.2 s a grid figure); glyphs unhinted, which
    # at these sizes looks the same and halves the cost of a text (most of a grid's drawing)
    own = fig.canvas  # a pyplot or GUI figure keeps its canvas
    canvas: Any = FigureCanvasAgg(fig)
    try:
        with rc_context({"text.hinting": "none"}):
            canvas.draw()
        full = Image.fromarray(np.asarray(canvas.buffer_rgba()))
    finally:
        fig.set_canvas(own)
    palette = full.convert("RGB").quantize(colors=PNG_COLOURS, method=Image.Quantize.FASTOCTREE)
    with files.atomic(path) as f:
        palette.save(f, format="png")
    return fig


def tracking(
    runs: Mapping[str, Result],
    *,
    errors: bool = False,
    title: str | None = None,
    path: str | os.PathLike[str] | None = None,
) -> Any:
    """Hahn Figs. 6a/7a/8b (``errors=False``: column 1 the desired signals of the first run,
    then per run its actual outputs with the desired ones drawn faintly behind, one y scale
    per row across the run columns) or Figs. 6b/7b/8a (``errors=True``: one column per run
    of desired minus actual, each panel on its own scale with its largest error written in
    it, so that the errors of the good controllers are seen beside the bad ones). All runs
    should follow the same command input. Rows 1–6: x, y, z (mm), φ, θ, ψ (mrad); rows 7–12:
    their second time derivatives (m/s², rad/s²). The tracking figure leaves out the DOFs the
    input leaves at rest (their motion is their error, in the errors figure) and says so in
    its title; the errors figure marks them in the row label. A motion or error below
    :data:`TINY` is written, not drawn.

    The panels of a column are stacked in one matplotlib Axes (:func:`_grid`): the Axes of the
    figure are its columns, and the artists of the panel in row r, column c have the gid
    ``"panel r c"`` (its tick labels ``"ticks r c"``, its row label ``"label r c"``)."""
    from matplotlib.figure import Figure

    if not runs:
        raise ValueError("runs is empty: expected at least one Result to draw")
    labels = list(runs)
    first = runs[labels[0]]
    lead = 0 if errors else 1  # the desired column
    resting = [k for k in range(6) if _at_rest(first.pose_ref[:, k])]
    # the tracking figure leaves out the DOFs the input leaves at rest: what they do anyway is
    # their error, drawn in the errors figure
    shown = [r for r in range(12) if errors or r % 6 not in resting] or list(range(12))
    panels = [[_Panel() for _ in range(lead + len(labels))] for _ in shown]
    for r, row in enumerate(shown):
        k, acc = row % 6, row >= 6
        scale = 1.0 if acc else _POSE_SCALE
        unit = _ACC_UNITS[k] if acc else _POSE_UNITS[k]
        si = _ACC_UNITS[k] if acc else DOF_UNITS[k]
        sym = _SYMBOLS[k] + ("̈" if acc else "")
        rest = k in resting
        if not errors:
            if rest:
                panels[r][0].note = "at rest"
            else:
                desired = (first.acceleration_ref if acc else first.pose_ref)[:, k]
                panels[r][0].lines.append((*_thin(first.t, desired * scale), {"color": "0.2"}))
            panels[r][0].label = f"{sym}_d ({unit})"
        for c, label in enumerate(labels, start=lead):
            run = runs[label]
            ref = (run.acceleration_ref if acc else run.pose_ref)[:, k]
            act = (run.acceleration if acc else run.pose)[:, k]
            panel = panels[r][c]
            error = ref - act
            # the largest finite error (a series with none is drawn, and _grid says so)
            finite = np.abs(error[np.isfinite(error)])
            largest = float(finite.max()) if len(finite) else (math.nan if len(error) else 0.0)
            if errors:
                if largest < TINY:
                    panel.note = _below(si)
                    continue
                panel.lines.append((*_thin(run.t, error * scale), {"color": "C3"}))
                if math.isfinite(largest):
                    panel.corner = f"max {largest * scale:.3g} {unit}"
            elif rest and largest < TINY:
                panel.note = _below(si)
            else:
                if not rest:
                    panel.lines.append((*_thin(run.t, ref * scale), {"color": "0.75"}))
                panel.lines.append((*_thin(run.t, act * scale), {"color": "C0"}))
        what = f"{sym}_d − {sym}" if errors else sym
        panels[r][lead].label = f"{what} ({unit})" + ("\nat rest" if errors and rest else "")
    titles = [] if errors else ["desired"]
    for label in labels:
        run = runs[label]
        titles.append(label + ("" if run.status == "completed" else f"\n(stopped at {run.error_time:.3g} s)"))
    cols = len(titles)
    kind = first.signal.get("kind", "signal")
    what = "control errors (desired − actual), each run on its own scale" if errors else "tracking and decoupling"
    heading = title or f"{first.config.name}, {first.plant}: {what}, {kind}"
    if not errors and len(shown) < 12:
        heading += f"\n{', '.join(_SYMBOLS[k] for k in resting)} at rest in the input, not shown (what they do anyway: the errors figure)"
    width = 1.2 + 2.2 * cols
    # the heading wrapped to the figure's width (about 11 characters an inch at 12 pt), and
    # room above the panels for it and for two-line column titles
    heading = "\n".join(textwrap.fill(line, width=int(11 * width)) for line in heading.split("\n"))
    room = 0.65 + 0.25 * (heading.count("\n") + 1) + 0.2 * max(t.count("\n") for t in titles)
    height = 0.75 + room + 1.15 * len(shown)
    fig = Figure(figsize=(width, height), dpi=80)
    fig.subplots_adjust(left=1.0 / width, right=1.0 - 0.2 / width, bottom=0.6 / height, top=1.0 - room / height, wspace=0.45)
    # a run that stopped at its first sample still gets a time axis (of 1 s)
    span = (0.0, max([float(r.t[-1]) for r in runs.values() if len(r.t) and r.t[-1] > 0] or [1.0]))
    # the errors figure: every panel on its own scale; the tracking figure: its run columns
    # on one scale per row
    _grid(fig, panels, titles, span=span, shared=len(titles) if errors else lead)
    fig.suptitle(heading)
    return save(fig, path)


@dataclasses.dataclass
class _Panel:
    """What one panel of :func:`_grid` shows: ``lines`` (t, y, style), or a ``note`` in its
    middle instead; a ``corner`` text (top left) and the row ``label`` left of it."""

    lines: list[tuple[Any, Any, dict[str, Any]]] = dataclasses.field(default_factory=list)
    note: str | None = None
    corner: str | None = None
    label: str | None = None


_GAP = 0.3
"""Space between the panels of a column of :func:`_grid` (panel heights)."""
_TICK = 3.5
"""Length of the y tick marks and their labels' distance from the panel (points)."""
_DIGIT = 4.2
"""Width of a character of an x-small tick label (points, DejaVu Sans at 6.9 pt): the row
labels of :func:`_grid` stand clear of the longest tick label of their column."""


def _scale(lines: Sequence[tuple[Any, Any, dict[str, Any]]]) -> tuple[float, float] | None:
    """The y range of a panel showing ``lines``: their finite values with a margin of 5 % each
    side (matplotlib's default), a flat line widened; none without finite values."""
    from matplotlib.ticker import MaxNLocator

    finite = [y[np.isfinite(y)] for _, y, _ in lines]
    finite = [y for y in finite if len(y)]
    if not finite:
        return None
    lo, hi = MaxNLocator().nonsingular(min(float(y.min()) for y in finite), max(float(y.max()) for y in finite))
    margin = 0.05 * (hi - lo)
    return lo - margin, hi + margin


@dataclasses.dataclass(frozen=True)
class _Ticks:
    """The y ticks of a panel of :func:`_grid`: values, their labels and the formatter's
    offset text (empty without one)."""

    values: list[float]
    labels: list[str]
    offset: str


def _ticks(lo: float, hi: float) -> _Ticks:
    """Ticks of a panel spanning ``lo``..``hi``: :class:`~matplotlib.ticker.MaxNLocator` (two
    bins) and :class:`~matplotlib.ticker.ScalarFormatter`, which writes values below 1e-3 or
    from 1e4 with an offset text, so that a label stays short."""
    from matplotlib.ticker import MaxNLocator, ScalarFormatter

    values = [float(v) for v in MaxNLocator(nbins=2).tick_values(lo, hi) if lo <= v <= hi]
    formatter = ScalarFormatter()
    formatter.set_powerlimits((-3, 4))
    formatter.create_dummy_axis()
    cast(Any, formatter.axis).set_view_interval(lo, hi)  # its offset is chosen from the panel's range
    return _Ticks(values, list(formatter.format_ticks(values)), formatter.get_offset())


def _grid(
    fig: Any,
    panels: Sequence[Sequence[_Panel]],
    titles: Sequence[str],
    *,
    span: tuple[float, float],
    shared: int,
    xlabel: str = "time t (s)",
    log: bool = False,
) -> None:
    """Draws ``panels`` (rows × columns) into ``fig`` as one Axes per column, the column's
    panels stacked in it, each mapped onto its own band of y (``_GAP`` apart): an Axes per
    panel, with its own tick objects, was most of a reproduction's drawing; stacked, the
    errors figure of four runs draws 2.1× and the tracking figure 2.7× faster
    (docs/performance.md, 2026-12-18). The time axis is the Axes' own (tick labels under
    the last row, grid lines in every panel); the y ticks of a panel are placed as its scale
    gives them (:func:`_ticks`) and drawn as texts, grid lines and tick marks. Columns from
    ``shared`` on have one y scale per row, labelled in the first of them that draws the
    row; the others each panel its own. A panel with lines but no finite value says so.
    ``log``: the x axis (``xlabel``, over ``span``) is logarithmic, with grid lines at 1, 2
    and 5 of each decade."""
    from matplotlib.collections import LineCollection
    from matplotlib.markers import TICKLEFT
    from matplotlib.ticker import FixedLocator, LogLocator, MaxNLocator, NullLocator
    from matplotlib.transforms import offset_copy

    rows, cols = len(panels), len(titles)
    top = rows + (rows - 1) * _GAP
    locator = LogLocator(subs=(1.0, 2.0, 5.0)) if log else MaxNLocator(nbins=3)
    times = [x for x in locator.tick_values(*span) if span[0] <= x <= span[1]]
    own = [[_scale(p.lines) for p in row] for row in panels]
    # a panel with lines but no finite value says so
    notes = [
        [p.note if p.note is not None or not p.lines or band is not None else "no finite values" for p, band in zip(row, bands, strict=True)]
        for row, bands in zip(panels, own, strict=True)
    ]
    scales = [[None if notes[r][c] is not None else own[r][c] for c in range(cols)] for r in range(rows)]
    labelled = [[scales[r][c] is not None for c in range(cols)] for r in range(rows)]
    for r in range(rows):
        drawn = [c for c in range(shared, cols) if scales[r][c] is not None]
        row = _scale([line for c in drawn for line in panels[r][c].lines])
        scales[r][shared:] = [row if c in drawn else None for c in range(shared, cols)]
        labelled[r][shared:] = [c == drawn[0] if drawn else False for c in range(shared, cols)]
    ticks = [[_ticks(*band) if band is not None else None for band in row] for row in scales]
    axes = fig.subplots(1, cols, squeeze=False)[0]
    for c, ax in enumerate(axes):
        if log:
            ax.set_xscale("log")
            ax.xaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))  # few minor ticks: each costs
        else:
            ax.xaxis.set_major_locator(FixedLocator(times))
        ax.set_xlim(*span)
        ax.set_ylim(0.0, top)
        ax.yaxis.set_major_locator(NullLocator())
        ax.tick_params(axis="x", labelsize="x-small")
        for spine in ax.spines.values():
            spine.set_visible(False)
        shown = [ticks[r][c] for r in range(rows) if labelled[r][c]]
        # a fixed position (placing it measures the axes), above an offset text of the top row
        head = ticks[0][c]
        ax.set_title(titles[c], y=1.0, pad=15.0 if labelled[0][c] and head is not None and head.offset else 6.0)
        ax.set_xlabel(xlabel)
        longest = max((len(label) for t in shown if t is not None for label in t.labels), default=0)
        left = ax.get_yaxis_transform()  # x in axes fractions, y in the bands
        beside = offset_copy(left, fig=fig, x=-_TICK, units="points")
        outside = offset_copy(left, fig=fig, x=-(2 * _TICK + _DIGIT * max(longest, 6)), units="points")
        frames, grid, marks = [], [], []
        for r in range(rows):
            base = (rows - 1 - r) * (1.0 + _GAP)
            panel, band, tick = panels[r][c], scales[r][c], ticks[r][c]
            gid = f"panel {r} {c}"
            frames.append([(span[0], base), (span[1], base), (span[1], base + 1.0), (span[0], base + 1.0), (span[0], base)])
            grid += [[(x, base), (x, base + 1.0)] for x in times]
            if panel.label is not None:
                ax.text(
                    0.0,
                    base + 0.5,
                    panel.label,
                    transform=outside,
                    rotation=90,
                    rotation_mode="anchor",
                    ha="center",
                    va="bottom",
                    fontsize="small",
                    gid=f"label {r} {c}",
                )
            if notes[r][c] is not None:
                ax.text(0.5, base + 0.5, notes[r][c], transform=left, ha="center", va="center", fontsize="small", color="0.35", gid=gid)
            if band is None or tick is None:
                continue
            lo, hi = band
            for t, y, style in panel.lines:
                ax.plot(t, base + (y - lo) / (hi - lo), gid=gid, **{"lw": 0.8, **style})
            if panel.corner is not None:
                ax.text(0.02, base + 0.95, panel.corner, transform=left, ha="left", va="top", fontsize="x-small", bbox=_BOX, gid=gid)
            at = [base + (v - lo) / (hi - lo) for v in tick.values]
            grid += [[(span[0], y), (span[1], y)] for y in at]
            marks += at
            if not labelled[r][c]:
                continue  # labelled in the first column of the shared scale
            for y, text in zip(at, tick.labels, strict=True):
                ax.text(0.0, y, text, transform=beside, ha="right", va="center", fontsize="x-small", gid=f"ticks {r} {c}")
            if tick.offset:
                ax.text(0.0, base + 1.0, tick.offset, transform=left, ha="left", va="bottom", fontsize="x-small", gid=f"ticks {r} {c}")
        ax.add_collection(LineCollection(grid, colors="0.85", linewidths=0.5, zorder=0.5), autolim=False)
        # the frames on the Axes' edges: not clipped to half their width
        ax.add_collection(LineCollection(frames, colors="black", linewidths=0.8, zorder=2.5, clip_on=False), autolim=False)
        ax.plot([0.0] * len(marks), marks, transform=left, ls="none", marker=TICKLEFT, ms=_TICK, mew=0.8, color="black", clip_on=False)


def spatial(
    runs: Mapping[str, Result],
    *,
    title: str | None = None,
    path: str | os.PathLike[str] | None = None,
) -> Any:
    """Hahn Fig. 10: the path of the table point P0 (x, y, z offsets from the home pose, mm)
    per run, desired (grey, dashed) and actual (colour), every panel with the same ranges
    (those of all runs together); an axis the input leaves at rest and no run moves more
    than :data:`TINY` along is labelled so."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    if not runs:
        raise ValueError("runs is empty: expected at least one Result to draw")
    labels = list(runs)
    n = len(labels)
    ncols = min(n, 4)
    nrows = math.ceil(n / ncols)
    # fixed margins: the constrained layout engine measured every 3-D axis's ticks, a third
    # of the figure's cost
    width, height = 3.6 * ncols, 3.6 * nrows + 0.6
    fig = Figure(figsize=(width, height))
    fig.subplots_adjust(left=0.1 / width, right=1.0 - 0.6 / width, bottom=0.2 / height, top=1.0 - 0.8 / height, wspace=0.2, hspace=0.15)
    paths = {}
    for label in labels:
        run = runs[label]
        home = np.asarray(run.signal.get("home") or np.zeros(6), dtype=np.float64)[:3]
        paths[label] = ((run.pose_ref[:, :3] - home) * _POSE_SCALE, (run.pose[:, :3] - home) * _POSE_SCALE)
    every = np.vstack([np.vstack(p) for p in paths.values()]) if paths else np.zeros((1, 3))
    low, high = every.min(axis=0), every.max(axis=0)
    still = (high - low) < TINY * _POSE_SCALE
    middle, half = (low + high) / 2, np.maximum((high - low) / 2 * 1.05, 0.5)
    names = [f"{d} (mm{', at rest' if still[k] else ''})" for k, d in enumerate("xyz")]
    for j, label in enumerate(labels):
        ref, act = paths[label]
        step = max(1, math.ceil(len(ref) / MAX_POINTS))
        ax = fig.add_subplot(nrows, ncols, j + 1, projection="3d")
        ax.plot(ref[::step, 0], ref[::step, 1], ref[::step, 2], color="0.5", ls="--", lw=0.7, label="desired")
        ax.plot(act[::step, 0], act[::step, 1], act[::step, 2], color=f"C{j % 10}", lw=0.8, label="actual")
        ax.set_xlim(middle[0] - half[0], middle[0] + half[0])
        ax.set_ylim(middle[1] - half[1], middle[1] + half[1])
        ax.set_zlim(middle[2] - half[2], middle[2] + half[2])
        ax.set_xlabel(names[0], fontsize="small")
        ax.set_ylabel(names[1], fontsize="small")
        ax.set_zlabel(names[2], fontsize="small")
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(nbins=4))  # few ticks: each costs
        ax.tick_params(labelsize="x-small")
        ax.set_title(label, fontsize="medium")
        if j == 0:
            ax.legend(loc="upper left", fontsize="x-small")
    first = runs[labels[0]]
    fig.suptitle(title or f"{first.config.name}, {first.plant}: spatial motion of the table, {first.signal.get('kind', 'signal')}")
    return save(fig, path)


def frequency_responses(
    runs: Mapping[str, Result],
    *,
    threshold: float = 0.9,
    title: str | None = None,
    path: str | os.PathLike[str] | None = None,
) -> Any:
    """A sine sweep (or a noise run) read against frequency: magnitude (dB) and phase (deg)
    of the closed loop from the reference pose to the pose, per DOF, one colour per run, from
    :func:`servohex.frequency_response` (H1 estimate, drawn where the coherence is at least
    ``threshold`` in two neighbouring bins or more). A DOF the input does not move is said to
    be at rest."""
    from matplotlib.figure import Figure

    from .linear import frequency_response

    if not runs:
        raise ValueError("runs is empty: expected at least one Result to draw")
    labels = list(runs)
    # rows magnitude and phase, a column per DOF (_grid), each panel on its own scale
    panels = [[_Panel() for _ in range(6)] for _ in range(2)]
    for j, label in enumerate(labels):
        run = runs[label]
        if len(run.t) < 16:
            continue
        fr = frequency_response(run, threshold=threshold)
        keep = fr.band & (fr.frequency[:, None] > 0)
        # a coherent bin alone between incoherent ones draws no line, so it would only set the
        # panel's range: drawn are bins with a coherent neighbour
        paired = np.zeros_like(keep)
        paired[1:] |= keep[:-1]
        paired[:-1] |= keep[1:]
        keep &= paired
        with np.errstate(divide="ignore"):
            magnitude = np.where(keep, 20.0 * np.log10(fr.magnitude), np.nan)
        phase = np.where(keep, fr.phase, np.nan)
        for k in range(6):
            if keep[:, k].any():
                panels[0][k].lines.append((fr.frequency[1:], magnitude[1:, k], {"color": f"C{j % 10}", "lw": 1.0, "label": label}))
                panels[1][k].lines.append((fr.frequency[1:], phase[1:, k], {"color": f"C{j % 10}", "lw": 1.0}))
    for k in range(6):
        if not panels[0][k].lines:
            panels[0][k].note = "at rest"
    panels[0][0].label = "|pose / reference| (dB)"
    panels[1][0].label = "phase (deg)"
    drawn = [f[np.isfinite(y)] for row in panels for p in row for f, y, _ in p.lines]
    drawn = [f for f in drawn if len(f)]
    span = (min(float(f[0]) for f in drawn), max(float(f[-1]) for f in drawn)) if drawn else (1.0, 10.0)
    if span[1] <= span[0]:
        span = (span[0] / 2.0, span[0] * 2.0)
    # fixed margins (room for the legend below, the title above)
    fig = Figure(figsize=(16.0, 6.5))
    fig.subplots_adjust(left=0.055, right=0.99, bottom=0.19, top=0.88, wspace=0.32)
    _grid(fig, panels, _SYMBOLS, span=span, shared=6, xlabel="frequency (Hz)", log=True)
    # one entry per run, from whichever DOF it moved
    entries = {name: handle for ax in fig.axes for handle, name in zip(*ax.get_legend_handles_labels(), strict=True)}
    if entries:
        names = [name for name in labels if name in entries]
        fig.legend([entries[name] for name in names], names, ncols=min(len(labels), 8), fontsize="small", loc="lower center")
    first = runs[labels[0]]
    fig.suptitle(
        title or f"{first.config.name}, {first.plant}: closed-loop frequency response per DOF, {first.signal.get('kind', 'signal')} (coherence ≥ {threshold:g})"
    )
    return save(fig, path)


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
    width, height = max(6.0, 1.2 + 0.35 * len(signals) * len(labels)), 7.0
    legend_rows = math.ceil(len(labels) / 10)
    # fixed margins (room for the signal names and the legend's rows below): the constrained
    # layout engine measured every axis's ticks, half of the figure's cost
    fig = Figure(figsize=(width, height))
    fig.subplots_adjust(left=0.9 / width, right=1.0 - 0.2 / width, bottom=(0.6 + 0.25 * legend_rows) / height, top=1.0 - 0.6 / height, hspace=0.08)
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
    fig.legend(handles, names, ncols=min(len(labels), 10), fontsize="small", loc="lower center")
    fig.suptitle(title or "quality indices (Hahn eq. 25a, Hahn eq. 25b); larger is better")
    return save(fig, path)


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
            ax.plot(*_thin(run.t, (run.pose_ref[:, k] - start[k]) * _POSE_SCALE), color="0.5", ls="--", lw=0.8, label="command")
            ax.plot(*_thin(run.t, (run.pose[:, k] - start[k]) * _POSE_SCALE), color=f"C{c}", lw=1.0, label="table")
            ax.axvline(step_time, color="0.7", lw=0.5, ls=":")
            ax.grid(True, lw=0.3)
            if c == 0:
                ax.set_ylabel(f"{DOF[k]} − {DOF[k]}(0) (mm)")
        axes[0, c].set_title(label)
        axes[-1, c].set_xlabel("time t (s)")
    axes[0, 0].legend(loc="best", fontsize="small")
    first = runs[labels[0]]
    fig.suptitle(title or f"{first.config.name}, {first.plant}: step response")
    return save(fig, path)
