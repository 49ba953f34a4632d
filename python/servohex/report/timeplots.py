"""The time plots of one run, linked to the 3-D view by a time cursor (drawn by the page):
the pose against its reference, the tracking errors, the chamber pressures and the valve
commands.

Translations in mm, rotations in mrad (displacements from the signal's home pose), pressures
in bar (absolute), commands in the valve's unit (V, mA or mm) with its limits. A line of more
than ``points`` samples keeps, in each of ``points / 2`` equal stretches, its smallest and its
largest value (min-max decimation): every peak, the largest error included, stays in the plot.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..result import Result
from . import valves
from .scene import rounded

Array = NDArray[np.float64]

_DOF_COLOURS = ("#1f77b4", "#d62728", "#2ca02c")
LEG_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")
SYMBOLS = ("x", "y", "z", "φ", "θ", "ψ")
"""How the page names the coordinates of :data:`servohex.result.DOF`, in that order."""
ROWS = ("translation from home", "rotation from home", "translation error", "rotation error", "pressure, p_I solid, p_II dotted", "valve command")
_GAP = 0.035


def decimated(t: Array, y: Array, points: int) -> tuple[Array, Array]:
    """(t, y) reduced to at most ``points`` samples by min-max decimation (module doc); the
    first and the last sample kept."""
    n = len(t)
    if n <= points:
        return t, y
    buckets = max(1, (points - 2) // 2)
    size = -(-n // buckets)
    padded = np.concatenate([y, np.full(buckets * size - n, y[-1])]).reshape(buckets, size)
    offsets = np.arange(buckets) * size
    keep = np.concatenate(([0, n - 1], offsets + np.argmin(padded, axis=1), offsets + np.argmax(padded, axis=1)))
    keep = np.unique(np.minimum(keep, n - 1))
    return t[keep], y[keep]


def _line(t: Array, y: Array, points: int, row: int, **style: Any) -> dict[str, Any]:
    x, v = decimated(t, y, points)
    axes = {"xaxis": f"x{_suffix(row)}", "yaxis": f"y{_suffix(row)}", "legend": f"legend{_suffix(row)}"}
    return {"type": "scatter", "mode": "lines", "x": np.round(x, 7).tolist(), "y": rounded(v), "hoverinfo": "x+y+name", **axes, **style}


def _suffix(row: int) -> str:
    """plotly's name suffix of the axes and legend of ``row`` (1-based): x, x2, x3, ..."""
    return "" if row == 1 else str(row)


def figure(result: Result, points: int, t_end: float | None = None) -> dict[str, Any]:
    """The plotly figure (``data``, ``layout``) of ``result``'s time plots, one row per
    entry of :data:`ROWS` (rows 1-6), all on the time axis of row 1 (``xaxis``) from 0 to
    ``t_end`` (s; default the run's end: a page of several runs gives its longest run's, so
    that side by side the runs share one time axis); the page draws the time cursor over it."""
    t = result.t
    home = np.asarray(result.signal.get("home", result.pose_ref[0]), dtype=np.float64)
    factor, command_unit = valves.SHOWN[result.command_unit]
    u_max = result.valve_limit() * factor
    data: list[dict[str, Any]] = []
    for row, offset in ((1, 0), (2, 3)):
        for c, k in enumerate(range(offset, offset + 3)):
            name, colour = SYMBOLS[k], _DOF_COLOURS[c]
            data.append(_line(t, (result.pose[:, k] - home[k]) * 1e3, points, row, name=name, line={"color": colour, "width": 1.5}))
            ref = {"color": colour, "width": 1, "dash": "dash"}
            data.append(_line(t, (result.pose_ref[:, k] - home[k]) * 1e3, points, row, name=f"{name} ref", line=ref))
            data.append(_line(t, result.pose_error[:, k] * 1e3, points, row + 2, name=f"e {name}", line={"color": colour, "width": 1.5}))
    for i in range(result.n_legs):
        colour = LEG_COLOURS[i % len(LEG_COLOURS)]
        leg = {"name": f"leg {i + 1}", "legendgroup": f"leg{i}"}
        data.append(_line(t, result.p_i[:, i] * 1e-5, points, 5, line={"color": colour, "width": 1}, **leg))
        p_ii = {"color": colour, "width": 1, "dash": "dot"}
        data.append(_line(t, result.p_ii[:, i] * 1e-5, points, 5, line=p_ii, showlegend=False, **leg))
        data.append(_line(t, result.u[:, i] * factor, points, 6, line={"color": colour, "width": 1}, showlegend=False, **leg))
    t_end = float(t[-1]) if t_end is None else float(t_end)
    for sign in (1.0, -1.0):
        limit = _line(np.array([0.0, t_end]), np.array([sign * u_max] * 2), 2, 6, name="limit", legendgroup="limit", showlegend=sign > 0)
        data.append({**limit, "line": {"color": "#444", "width": 1, "dash": "dash"}})
    entries = [e for e in result.events if e.contact != 0]
    if entries:
        data.append(
            {
                "type": "scatter",
                "mode": "markers",
                "x": [e.time for e in entries],
                "y": [u_max * e.contact for e in entries],
                "text": [f"leg {e.leg + 1} {'upper' if e.contact > 0 else 'lower'} end stop" for e in entries],
                "name": "end stop",
                "xaxis": "x6",
                "yaxis": "y6",
                "legend": "legend6",
                "marker": {"symbol": "triangle-down", "color": "black", "size": 8},
                "hoverinfo": "x+text",
            }
        )
    units = ("mm", "mrad", "mm", "mrad", "bar", command_unit)
    height = 1.0 / len(ROWS)
    layout: dict[str, Any] = {
        "height": 170 * len(ROWS),
        "margin": {"l": 60, "r": 110, "t": 10, "b": 40},
        "hovermode": "closest",
        "font": {"size": 11},
    }
    for row, (title, unit) in enumerate(zip(ROWS, units, strict=True), start=1):
        top, n = 1.0 - (row - 1) * height, _suffix(row)
        last = row == len(ROWS)
        layout[f"xaxis{n}"] = {"anchor": f"y{n}", "showticklabels": last, "range": [0.0, t_end], **({"matches": "x"} if row > 1 else {})}
        if last:
            layout[f"xaxis{n}"]["title"] = {"text": "t (s)"}
        layout[f"yaxis{n}"] = {"domain": [top - height + _GAP, top], "title": {"text": f"{title} ({unit})", "font": {"size": 10}}, "zeroline": False}
        layout[f"legend{n}"] = {"y": top, "yanchor": "top", "x": 1.01, "font": {"size": 9}, "tracegroupgap": 0}
    return {"data": data, "layout": layout}
