"""Figures of a study's catalogue (matplotlib without pyplot, PNG through Agg, written
atomically as :mod:`servohex.figures` does).

- :func:`main_effects` — the mean of a metric at each level of each factor (a continuous
  factor cut into quantile bins), the runs' spread behind it.
- :func:`interactions` — for each pair of factors, the mean of the metric over the first,
  one line per level (or bin) of the second: parallel lines mean no interaction.
- :func:`response_surface` — the metric over one continuous factor (points and the binned
  mean) or over two (a filled contour of the points, Delaunay-interpolated), one line or
  panel per level of a discrete factor if there is one.
- :func:`distribution` — box plots of the metric per level of a discrete factor (the
  robustness of each controller over a Monte Carlo), several studies side by side (e.g. the
  controllers designed on each machine against designed on the nominal one).
- :func:`convergence` — a tuning's objective per trial and the best feasible one so far.

Runs that did not complete, or whose metric is not finite, are left out. :func:`plot_study`
draws them all for a study folder.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import files
from .catalogue import Catalogue
from .metrics import column

__all__ = ["convergence", "distribution", "interactions", "main_effects", "plot_study", "response_surface"]

BINS = 5
"""Bins of a continuous factor in the effect and interaction plots."""
PANELS = 4
"""Panels per row of the main-effects figure."""


def _figure(rows: int, cols: int, size: tuple[float, float]) -> Any:
    from matplotlib.figure import Figure

    return Figure(figsize=(size[0] * cols, size[1] * rows), layout="constrained")


def _save(fig: Any, path: str | os.PathLike[str] | None) -> Any:
    if path is not None:
        files.save_figure(fig, path)
    return fig


def _usable(rows: Sequence[Mapping[str, Any]], metric: str) -> list[Mapping[str, Any]]:
    return [r for r in rows if r.get("status") == "completed" and isinstance(r.get(metric), float) and math.isfinite(r[metric])]


def _levels(rows: Sequence[Mapping[str, Any]], factor: str, continuous: bool) -> tuple[list[str], list[int]]:
    """Labels of the levels (or bins) of ``factor`` and each row's level index."""
    values = [r[factor] for r in rows]
    if not continuous:
        labels = list(dict.fromkeys(str(v) for v in values))
        return labels, [labels.index(str(v)) for v in values]
    x = np.asarray(values, dtype=np.float64)
    edges = np.unique(np.quantile(x, np.linspace(0.0, 1.0, BINS + 1)))
    index = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, max(0, len(edges) - 2))
    labels = [f"{edges[k]:.3g}–{edges[k + 1]:.3g}" for k in range(max(1, len(edges) - 1))]
    return labels, [int(i) for i in index]


def main_effects(
    rows: Sequence[Mapping[str, Any]], factors: Mapping[str, bool], metric: str, *, title: str = "", path: str | os.PathLike[str] | None = None
) -> Any:
    """One panel per factor (``factors``: name -> continuous): the runs' ``metric`` at each
    level, and the mean joined by a line."""
    rows = _usable(rows, metric)
    cols = max(1, min(PANELS, len(factors)))
    lines = max(1, math.ceil(len(factors) / cols))
    fig = _figure(lines, cols, (3.2, 3.0))
    axes = fig.subplots(lines, cols, squeeze=False).ravel()
    for ax in axes[len(factors) :]:
        ax.set_visible(False)
    for ax, (factor, continuous) in zip(axes, factors.items(), strict=False):
        labels, index = _levels(rows, factor, continuous)
        y = np.asarray([r[metric] for r in rows], dtype=np.float64)
        idx = np.asarray(index)
        ax.plot(idx, y, ".", color="0.75", markersize=4)
        means = [float(np.mean(y[idx == k])) if np.any(idx == k) else math.nan for k in range(len(labels))]
        ax.plot(range(len(labels)), means, "o-", color="C0")
        ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=7)
        ax.set_xlabel(factor, fontsize=8)
        ax.set_ylabel(metric)
    fig.suptitle(title or f"main effects on {metric}")
    return _save(fig, path)


def interactions(
    rows: Sequence[Mapping[str, Any]], factors: Mapping[str, bool], metric: str, *, title: str = "", path: str | os.PathLike[str] | None = None
) -> Any:
    """One panel per pair of factors (a, b): the mean of ``metric`` over the levels of a, one
    line per level of b."""
    rows = _usable(rows, metric)
    names = list(factors)
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]
    fig = _figure(1, max(1, len(pairs)), (3.4, 3.0))
    axes = fig.subplots(1, max(1, len(pairs)), squeeze=False)[0]
    y = np.asarray([r[metric] for r in rows], dtype=np.float64)
    for ax, (a, b) in zip(axes, pairs, strict=False):
        labels_a, ia = _levels(rows, a, factors[a])
        labels_b, ib = _levels(rows, b, factors[b])
        ia_, ib_ = np.asarray(ia), np.asarray(ib)
        for k, label in enumerate(labels_b):
            means = [float(np.mean(y[(ia_ == j) & (ib_ == k)])) if np.any((ia_ == j) & (ib_ == k)) else math.nan for j in range(len(labels_a))]
            ax.plot(range(len(labels_a)), means, "o-", label=f"{b} {label}")
        ax.set_xticks(range(len(labels_a)), labels_a, rotation=30, ha="right", fontsize=7)
        ax.set_xlabel(a, fontsize=8)
        ax.set_ylabel(metric)
        ax.legend(fontsize=6)
    fig.suptitle(title or f"interactions on {metric}")
    return _save(fig, path)


def response_surface(
    rows: Sequence[Mapping[str, Any]],
    x: str,
    metric: str,
    *,
    y: str | None = None,
    by: str | None = None,
    title: str = "",
    path: str | os.PathLike[str] | None = None,
) -> Any:
    """``metric`` over the continuous factor ``x`` (and ``y``: a contour), separately for
    each level of the discrete factor ``by``."""
    rows = _usable(rows, metric)
    groups = list(dict.fromkeys(str(r[by]) for r in rows)) if by else [""]
    if y is None:
        fig = _figure(1, 1, (5.0, 3.6))
        ax = fig.subplots()
        for k, g in enumerate(groups):
            sel = [r for r in rows if not by or str(r[by]) == g]
            xs = np.asarray([r[x] for r in sel], dtype=np.float64)
            zs = np.asarray([r[metric] for r in sel], dtype=np.float64)
            order = np.argsort(xs)
            ax.plot(xs[order], zs[order], "o-", color=f"C{k}", markersize=3, label=g or None)
        ax.set_xlabel(x)
        ax.set_ylabel(metric)
        if by:
            ax.legend(fontsize=7)
    else:
        fig = _figure(1, len(groups), (4.2, 3.6))
        axes = fig.subplots(1, len(groups), squeeze=False)[0]
        for ax, g in zip(axes, groups, strict=True):
            sel = [r for r in rows if not by or str(r[by]) == g]
            xs, ys, zs = (np.asarray([r[k] for r in sel], dtype=np.float64) for k in (x, y, metric))
            if len(sel) >= 3 and np.ptp(xs) > 0 and np.ptp(ys) > 0:
                filled = ax.tricontourf(xs, ys, zs, levels=12, cmap="viridis")
                fig.colorbar(filled, ax=ax, label=metric)
            ax.plot(xs, ys, "k.", markersize=3)
            ax.set_xlabel(x, fontsize=8)
            ax.set_ylabel(y, fontsize=8)
            ax.set_title(g, fontsize=9)
    fig.suptitle(title or f"{metric} over {x}" + (f" and {y}" if y else ""))
    return _save(fig, path)


def distribution(
    rows: Sequence[Mapping[str, Any]] | Mapping[str, Sequence[Mapping[str, Any]]],
    factor: str,
    metric: str,
    *,
    title: str = "",
    path: str | os.PathLike[str] | None = None,
) -> Any:
    """Box plots of ``metric`` per level of ``factor`` (whiskers 5–95 %, the runs as dots);
    ``rows`` a study's rows, or several studies' rows by label, drawn side by side per level.
    A metric that spreads over more than a decade is drawn on a log axis."""
    studies = {"": rows} if not isinstance(rows, Mapping) else dict(rows)
    usable = {label: _usable(r, metric) for label, r in studies.items()}
    labels = list(dict.fromkeys(str(r.get(factor)) for rs in usable.values() for r in rs))
    fig = _figure(1, 1, (max(4.0, 1.2 * len(labels) * max(1, len(studies)) ** 0.5), 3.6))
    ax = fig.subplots()
    width = 0.8 / len(studies)
    values = []
    for j, (study, rs) in enumerate(usable.items()):
        data = [np.asarray([r[metric] for r in rs if str(r.get(factor)) == g], dtype=np.float64) for g in labels]
        at = np.arange(1, len(labels) + 1) + (j - (len(studies) - 1) / 2) * width
        shown = [(x, d) for x, d in zip(at, data, strict=True) if d.size]
        if not shown:
            continue
        boxes = ax.boxplot([d for _, d in shown], positions=[x for x, _ in shown], widths=0.8 * width, whis=(5, 95), showfliers=False, patch_artist=True)
        for box in boxes["boxes"]:
            box.set_facecolor(f"C{j}" if study else "white")
            box.set_alpha(0.35 if study else 1.0)
        for x, d in shown:
            ax.plot(np.full(d.size, x) + np.linspace(-0.3, 0.3, d.size) * width, d, ".", color=f"C{j}" if study else "C1", markersize=3)
            values.append(d)
        if study:
            ax.plot([], [], "s", color=f"C{j}", alpha=0.5, label=study)
    ax.set_xticks(range(1, len(labels) + 1), labels)
    every = np.concatenate(values) if values else np.zeros(0)
    if every.size and every.min() > 0 and every.max() > 10 * every.min():
        ax.set_yscale("log")
    if len(studies) > 1:
        ax.legend(fontsize=7)
    ax.set_xlabel(factor)
    ax.set_ylabel(metric)
    fig.suptitle(title or f"{metric} per {factor}")
    return _save(fig, path)


def convergence(rows: Sequence[Mapping[str, Any]], *, direction: str = "maximize", title: str = "", path: str | os.PathLike[str] | None = None) -> Any:
    """A tuning's objective per trial (feasible dark, infeasible light, trial 0 the preset's
    design marked) and the best feasible objective so far."""
    done = sorted((r for r in rows if isinstance(r.get("objective"), float) and math.isfinite(r["objective"])), key=lambda r: r["trial"])
    fig = _figure(1, 1, (5.5, 3.4))
    ax = fig.subplots()
    feasible = [r for r in done if r.get("feasible")]
    other = [r for r in done if not r.get("feasible")]
    ax.plot([r["trial"] for r in other], [r["objective"] for r in other], ".", color="0.8", label="infeasible")
    ax.plot([r["trial"] for r in feasible], [r["objective"] for r in feasible], ".", color="C0", label="feasible")
    best, line = None, []
    pick = max if direction == "maximize" else min
    for r in feasible:
        best = r["objective"] if best is None else pick(best, r["objective"])
        line.append((r["trial"], best))
    if line:
        ax.step([t for t, _ in line], [b for _, b in line], where="post", color="C3", label="best so far")
    design = [r for r in done if r["trial"] == 0]
    if design:
        ax.plot([0], [design[0]["objective"]], "s", color="k", label="preset design")
    ax.set_xlabel("trial")
    ax.set_ylabel("objective")
    ax.legend(fontsize=7)
    fig.suptitle(title or "tuning")
    return _save(fig, path)


def plot_study(
    folder: str | os.PathLike[str],
    *,
    metric: str | None = None,
    out: str | os.PathLike[str] | None = None,
    against: Sequence[str | os.PathLike[str]] = (),
) -> list[Path]:
    """Draws the figures of the study in ``folder`` into ``out`` (default ``folder/figures``):
    for a tuning ``convergence.png``; for a study ``main_effects.png``; ``interactions.png`` with two or more factors; ``surface.png``
    for the first one or two continuous factors; ``distribution_<factor>.png`` for a discrete
    controller or plant factor, with the same factor of the studies in ``against`` side by
    side (labelled by their names). Returns the paths.

    Raises:
        FileError: the folder holds no study.
        ArgumentError: ``metric`` is not one of the study's metrics.
    """
    from .. import _core

    catalogue = Catalogue(folder)
    described = catalogue.describe()
    spec = described["spec"]
    target = Path(out) if out is not None else Path(folder) / "figures"
    if described["kind"] == "tune":
        target.mkdir(parents=True, exist_ok=True)
        path = target / "convergence.png"
        title = f"{spec['controller']} on {spec['signal']}: {spec['direction']} {spec['objective']}"
        convergence(catalogue.rows(), direction=spec["direction"], title=title, path=path)
        return [path]
    metrics = [column(m) for m in spec.get("metrics", [])]
    chosen = metric or (metrics[0] if metrics else "objective")
    rows = catalogue.rows()
    if rows and chosen not in rows[0]:
        raise _core.ArgumentError(f"argument: metric {chosen!r} is not a column of the catalogue; metrics: {', '.join(metrics)}")
    factors = {f["key"]: "range" in f for f in spec.get("factors", [])}
    factors = {k: c for k, c in factors.items() if not all(r.get(k) == rows[0].get(k) for r in rows)} if rows else factors
    target.mkdir(parents=True, exist_ok=True)
    name = spec.get("name", "study")
    paths = []
    if factors:
        paths.append(target / "main_effects.png")
        main_effects(rows, factors, chosen, title=f"{name}: main effects on {chosen}", path=paths[-1])
    if len(factors) >= 2 and len(factors) <= 6:
        paths.append(target / "interactions.png")
        interactions(rows, factors, chosen, title=f"{name}: interactions on {chosen}", path=paths[-1])
    continuous = [k for k, c in factors.items() if c]
    discrete = [k for k, c in factors.items() if not c]
    if continuous:
        paths.append(target / "surface.png")
        by = discrete[0] if discrete else None
        response_surface(rows, continuous[0], chosen, y=continuous[1] if len(continuous) > 1 else None, by=by, path=paths[-1])
    others = {Catalogue(o).describe()["spec"].get("name", str(o)): Catalogue(o).rows() for o in against}
    for key in discrete:
        if key in ("controller", "plant"):
            paths.append(target / f"distribution_{key}.png")
            shown: Sequence[Mapping[str, Any]] | dict[str, Sequence[Mapping[str, Any]]] = {name: rows, **others} if others else rows
            distribution(shown, key, chosen, title=f"{', '.join([name, *others])}: {chosen} per {key}", path=paths[-1])
    return paths
