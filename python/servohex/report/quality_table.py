"""The quality table of a report: one row per run, Hahn's quality indices (Hahn eq. 25a,
Hahn eq. 25b), the largest tracking error per DOF, end-stop entries, valve saturation and
what the legs drew from the supply."""

from __future__ import annotations

import html
import math

from .._core import ArgumentError
from ..quality import quality
from ..result import DOF, Result
from .timeplots import SYMBOLS

ROUND_OFF = 1e-9
"""Errors below this (m, rad) are the round-off of a coordinate the run leaves at rest."""
HEADER = (
    "run",
    "status",
    "q_x (1/(m s))",
    "q_ẍ (1/(m/s))",
    *(f"max |e {s}| ({'mm' if k < 3 else 'mrad'})" for k, s in enumerate(SYMBOLS)),
    "end-stop entries",
    "valve saturated (s)",
    "supply drawn",
)


def _number(value: float | None, digits: int = 4) -> str:
    if value is None or math.isnan(value):
        return "–"
    if math.isinf(value):
        return "∞"
    return f"{value:.{digits}g}"


def _error(value: float) -> str:
    """A largest error (m or rad) in mm or mrad; round-off below 1e-9 m (rad) is no motion."""
    return f"< {ROUND_OFF * 1e3:g}" if value < ROUND_OFF else _number(value * 1e3, 3)


def row(label: str, result: Result) -> list[str]:
    """The cells of ``result``'s row, as text."""
    try:
        q = quality(result)
    except ArgumentError:  # fewer than two samples: no index to give
        indices = ["–", "–", *("–" for _ in DOF)]
        supply = "–"
    else:
        indices = [_number(q.q_x), _number(q.q_xdd), *(_error(q.pose.max[d]) for d in DOF)]
        supply = "–" if q.consumption is None else f"{q.consumption:.3g} {q.consumption_unit}"
    status = result.status if result.error is None else f"{result.status}: {result.error}"
    entries = sum(1 for e in result.events if e.contact != 0)
    return [label, status, *indices, str(entries), f"{result.saturation_time():.3g}", supply]


def html_table(labels: list[str], results: list[Result]) -> str:
    """The table as HTML (escaped text)."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in HEADER)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row(label, r)) + "</tr>" for label, r in zip(labels, results, strict=True))
    return f'<table id="quality"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'
