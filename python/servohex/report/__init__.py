"""An interactive report of one or several runs: one self-contained HTML file that works
offline.

>>> import servohex as sx
>>> from servohex import report
>>> result = sx.simulate("hahn-map", controller="PD", signal=sx.signals.circle(), t_end=0.5)
>>> path = report.write(result, "circle.html")

The page shows each run as a 3-D view of the platform (base, legs and table from the
config's geometry, the table joints placed by the core at each recorded pose), animated
along the run with play, pause, a time slider and a speed choice; the legs are coloured by
their force or chamber pressure difference, legs in an end stop and saturated valves are
marked. Beside it, time plots of the pose and its reference, the errors, the chamber
pressures and the valve commands carry a time cursor that follows the animation (a click
on a plot moves the animation there). Several runs stand side by side under one camera
(turning one view turns all), in one box and on one colour scale; the quality table
(:func:`servohex.quality`) closes the page.

The page carries plotly.js (from the ``plotly`` package) and its own script inline: no
network, no other file. A run is shown at at most :data:`MAX_FRAMES` frames; each line of
a time plot keeps at most :data:`MAX_POINTS` samples, fewer when several runs share the page
(min-max decimation, :mod:`servohex.report.timeplots`): a 16 s earthquake run at 1 kHz
makes 5.7 MB (plotly.js is 4.8 MB of it), four of them side by side 6.9 MB (docs/report.md).
"""

from __future__ import annotations

import html
import json
import math
import os
import re
from collections.abc import Iterable
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__, files
from ..platform import Platform
from . import quality_table, scene, sources, timeplots
from .sources import Run, Source

__all__ = ["MAX_FRAMES", "MAX_POINTS", "MAX_RESULTS", "write"]

MAX_FRAMES = 400
"""Frames of the 3-D animation per run, at most."""
MAX_POINTS = 2000
"""Samples per line of a time plot, at most (one run; several runs share
:data:`POINTS_PER_PAGE`)."""
POINTS_PER_PAGE = 4000
"""Samples per line summed over the runs of a page: each run's lines keep
``POINTS_PER_PAGE / runs`` samples, between :data:`MIN_POINTS` and :data:`MAX_POINTS`."""
MIN_POINTS = 600
MAX_RESULTS = 8
"""Runs of one report, at most: each 3-D view holds a WebGL context of the browser, which
keeps only a few (Chromium 16)."""


def write(results: Source | Iterable[Source], path: str | os.PathLike[str]) -> Path:
    """Writes the report of ``results`` to ``path`` (atomically, :func:`servohex.files.atomic`;
    missing parent folders are made); returns the path.

    Args:
        results: a :class:`servohex.Result`, a result file, a folder of result files (its
            ``*.parquet``, else its ``results/*.parquet``: a ``servohex compare --out``,
            ``reproduce`` or study folder), or a sequence of them; at most
            :data:`MAX_RESULTS` runs, all of one platform (same joints, leg length and stroke).
        path: the HTML file.

    Raises:
        FileNotFoundError: a path of ``results`` that does not exist.
        FileError: a folder without result files, a file that is not a sound servohex
            result, a run without samples or of another platform than the first; the
            message names the file.
        ArgumentError: no runs, too many, or a result in memory without samples or of
            another platform.
    """
    runs = sources.runs(results, MAX_RESULTS)
    path = Path(path)
    text = page(runs)
    path.parent.mkdir(parents=True, exist_ok=True)
    return files.write_text(path, text)


def labels(runs: list[Run]) -> list[str]:
    """A name per run: what tells the runs apart among controller, plant, command input and
    config (the controller at least), else the file name or the position."""
    fields = [(r.result.controller, r.result.plant, str(r.result.signal.get("kind")), r.result.config.name) for r in runs]
    varying = [k for k in range(4) if k == 0 or len({f[k] for f in fields}) > 1]
    names = [" · ".join(f[k] for k in varying) for f in fields]
    if len(set(names)) < len(names):
        names = [f"{n} · {r.path.stem if r.path is not None else f'#{r.index + 1}'}" for n, r in zip(names, runs, strict=True)]
    return names


def _polygon(points: np.ndarray[Any, Any]) -> list[int]:
    """The order of ``points`` (n, 3) around their centre in the xy plane: the outline of a
    joint circle."""
    centre = points.mean(axis=0)
    return np.argsort(np.arctan2(points[:, 1] - centre[1], points[:, 0] - centre[0])).tolist()  # type: ignore[no-any-return]


def _scene_layout(scenes: list[scene.Scene]) -> dict[str, Any]:
    """One box (mm) and camera for every 3-D view: the joints of all frames of all runs,
    with a margin, at equal scale on the three axes."""
    lo, hi = scene.bounds(scenes)
    centre, half = (lo + hi) / 2, (hi - lo) / 2 + 0.1 * float(np.max(hi - lo))
    extent = 2 * half
    axes = {}
    for k, name in enumerate("xyz"):
        span = [round(float(centre[k] + side * half[k]) * 1e3, 1) for side in (-1, 1)]
        axes[f"{name}axis"] = {"range": span, "title": {"text": f"{name} (mm)"}}
    ratio = {name: float(extent[k] / np.max(extent)) for k, name in enumerate("xyz")}
    return {
        "height": 430,
        "margin": {"l": 0, "r": 0, "t": 0, "b": 0},
        "showlegend": True,
        "legend": {"x": 0.0, "y": 1.0, "font": {"size": 10}},
        "scene": {**axes, "aspectmode": "manual", "aspectratio": ratio, "camera": {"eye": {"x": 1.25, "y": -1.25, "z": 0.7}}},
    }


def _points(n_runs: int) -> int:
    return min(MAX_POINTS, max(MIN_POINTS, POINTS_PER_PAGE // n_runs))


def data(runs: list[Run]) -> dict[str, Any]:
    """What the page's script reads (the JSON inside the page): per run its label, the 3-D
    frames (:func:`servohex.report.scene.to_json`) and the time plots' plotly figure; the 3-D
    layout, the colour scales and the longest run's end time."""
    names = labels(runs)
    scenes = [scene.build(r.result, Platform(r.result.config), MAX_FRAMES) for r in runs]
    points = _points(len(runs))
    force = max(float(np.max(np.abs(s.force))) for s in scenes) * 1e-3
    dp = max(float(np.max(np.abs(s.pressure_difference))) for s in scenes) * 1e-5
    table_joints = np.asarray(Platform(runs[0].result.config).geometry()["table_joints"], dtype=np.float64)
    t_end = max(float(r.result.t[-1]) for r in runs)
    return {
        "t_end": t_end,
        "scene": _scene_layout(scenes),
        "colour": {
            "force": {"max": _nice(force), "title": "leg force (kN)"},
            "dp": {"max": _nice(dp), "title": "p_I − p_II (bar)"},
        },
        "base_order": _polygon(scenes[0].base_joints),
        "table_order": _polygon(table_joints),
        "runs": [
            {"label": name, "n_legs": r.result.n_legs, "frames": scene.to_json(s), "plots": timeplots.figure(r.result, points, t_end)}
            for name, r, s in zip(names, runs, scenes, strict=True)
        ],
    }


def _nice(value: float) -> float:
    """``value`` rounded up to two significant digits, at least 1e-9 (a colour scale needs a
    span)."""
    if not value > 1e-9:
        return 1e-9
    step = 10.0 ** (math.floor(math.log10(value)) - 1)
    return math.ceil(value / step) * step


def _asset(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


def _script_text(text: str) -> str:
    """Script ``text`` safe inside a <script> element: no ``</`` or ``<!--`` to end it early."""
    return text.replace("</", "<\\/").replace("<!--", "<\\!--")


def _json_text(content: Any) -> str:
    """``content`` as JSON safe inside a <script type="application/json"> element: every
    ``<`` (in JSON only inside a string) written as the escape ``\\u003c``, so that no
    ``</script>`` or ``<!--`` ends it early and the text stays valid JSON."""
    return json.dumps(content, allow_nan=False, separators=(",", ":")).replace("<", "\\u003c")


def page(runs: list[Run]) -> str:
    """The HTML page of ``runs``.

    Raises:
        ImportError: plotly is not installed (``pip install 'servohex[report]'``).
    """
    try:
        from plotly.offline import get_plotlyjs
    except ImportError as exc:
        raise ImportError("servohex.report needs plotly, whose plotly.js it embeds: pip install 'servohex[report]' (or pip install plotly)") from exc

    content = data(runs)
    results = [r.result for r in runs]
    kinds = sorted({str(r.signal.get("kind")) for r in results})
    title = f"{results[0].config.name}: {', '.join(sorted({r.plant for r in results}))}, {', '.join(kinds)}"
    frames = "/".join(str(len(r["frames"]["t"])) for r in content["runs"])
    paths = [str(r.path) for r in runs if r.path is not None]
    subtitle = f"{len(runs)} run{'s' if len(runs) > 1 else ''}, {frames} frames" + (f"; files: {', '.join(paths)}" if paths else "")
    sections = "".join(
        f'<section class="run"><h2>{html.escape(run["label"])}</h2><div class="scene" id="scene-{k}"></div>'
        f'<p class="status" id="status-{k}"></p><div class="plots" id="plots-{k}"></div></section>'
        for k, run in enumerate(content["runs"])
    )
    values = {
        "TITLE": html.escape(title),
        "SUBTITLE": html.escape(subtitle),
        "T_END": repr(content["t_end"]),
        "CSS": _asset("report.css"),
        "PLOTLY": _script_text(get_plotlyjs()),
        "RUNS": sections,
        "TABLE": quality_table.html_table([r["label"] for r in content["runs"]], results),
        "FOOTER": html.escape(f"servohex {__version__}; translations in mm, rotations in mrad, pressures in bar (absolute), forces in kN"),
        "DATA": _json_text(content),
        "SCRIPT": _script_text(_asset("report.js")),
    }
    return re.sub(r"\{\{([A-Z_]+)\}\}", lambda m: values[m.group(1)], _asset("report.html"))
