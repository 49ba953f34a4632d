"""Controllers compared on the same plant and command inputs: runs in parallel, Hahn's
quality indices, figures in the layout of Hahn sec. 4, and a table.

>>> import servohex as sx
>>> from servohex import compare
>>> c = compare.compare("hahn-map", signals=["circle"], controllers=["PD", "MS"], t_end=1.0)
>>> [row["controller"] for row in c.rows()]
['PD', 'MS']
>>> paths = c.write("out/compare")

Controller names come from the registry (:func:`servohex.simulation.controllers`): a wanted
name the installed core does not have is skipped and listed in ``Comparison.skipped``, so
new controllers take part as soon as the core registers them.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from . import _core, figures, signals as _signals
from .config import Config, load
from .quality import Quality, quality
from .result import Result
from .signals import Signal
from .simulation import controllers as _registry, simulate_many

__all__ = [
    "HAHN_REPRESENTATIVES",
    "SIGNALS",
    "Case",
    "Comparison",
    "available",
    "build_signal",
    "cases",
    "compare",
    "run_cases",
    "write_table",
]

HAHN_REPRESENTATIVES = ("PD", "MS", "CF-RM", "FL-RMNP")
"""One controller of each of the four classes that Hahn's Figs. 6–8 show."""

SIGNALS = ("earthquake", "sine_sweep", "circle", "ball", "cylinder", "cube_corners")
"""Command inputs of Hahn sec. 4 by the names of their :mod:`servohex.signals` functions."""

Progress = Callable[[int, int], None]
"""Called with (runs done, runs in all) after each batch of parallel runs."""


def available(wanted: Iterable[str]) -> tuple[list[str], list[str]]:
    """``wanted`` controller names split into (those the core registers, those it does not),
    each in the given order."""
    have = set(_registry())
    names = list(dict.fromkeys(wanted))
    return [n for n in names if n in have], [n for n in names if n not in have]


def build_signal(name: str, config: Config) -> Signal:
    """The command input ``name`` (one of :data:`SIGNALS`, ``-`` and ``_`` alike) with its
    defaults, placed at the home pose of ``config``.

    Raises:
        ArgumentError: an unknown name, listing the allowed ones.
    """
    key = name.strip().replace("-", "_")
    if key not in SIGNALS:
        raise _core.ArgumentError(f"argument: signal {name!r} is not one of {', '.join(SIGNALS)}")
    return getattr(_signals, key)(home=config)


@dataclasses.dataclass(frozen=True)
class Case:
    """One run of a comparison: the ``signal`` name, the ``label`` it is shown under
    (usually the controller name), and the :func:`servohex.simulate` arguments."""

    signal: str
    label: str
    arguments: Mapping[str, Any]


def run_cases(cases: Sequence[Case], *, progress: Progress | None = None, batch: int | None = None) -> dict[tuple[str, str], Result]:
    """Runs all ``cases`` with :func:`servohex.simulate_many`, ``batch`` at a time (default:
    one per core), calling ``progress`` after each batch. A run that stops early comes back
    with ``status == "failed"`` and what it recorded; bad arguments raise.

    Returns the results keyed by (signal, label), in the order of ``cases``.

    Raises:
        ArgumentError: two cases with the same (signal, label), or a bad simulate argument.
    """
    keys = [(c.signal, c.label) for c in cases]
    if len(set(keys)) != len(keys):
        raise _core.ArgumentError(f"argument: cases repeat a (signal, label) pair: {sorted(k for k in keys if keys.count(k) > 1)}")
    size = max(1, batch or os.cpu_count() or 1)
    results: dict[tuple[str, str], Result] = {}
    for start in range(0, len(cases), size):
        chunk = cases[start : start + size]
        for case, result in zip(chunk, simulate_many([dict(c.arguments) for c in chunk], raise_on_error=False)):
            results[(case.signal, case.label)] = result
        if progress is not None:
            progress(len(results), len(cases))
    return results


@dataclasses.dataclass(frozen=True)
class Comparison:
    """Results of several controllers on the same plant and command inputs."""

    config: str
    """Name of the parameter set."""
    plant: str
    signals: tuple[str, ...]
    labels: tuple[str, ...]
    """Run labels (controller names) in column order."""
    skipped: tuple[str, ...]
    """Wanted controllers the core does not register."""
    results: dict[tuple[str, str], Result]
    """(signal, label) -> Result, failed runs included."""
    qualities: dict[tuple[str, str], Quality | None]
    """(signal, label) -> :func:`servohex.quality`, None where a run recorded fewer than two
    samples."""
    wall_time: float
    """Wall-clock time of all runs (s)."""

    @classmethod
    def of(cls, config: str, plant: str, results: Mapping[tuple[str, str], Result], *, skipped: Sequence[str] = (), wall_time: float = math.nan) -> Comparison:
        """The comparison of ``results`` keyed by (signal, label), rated with
        :func:`servohex.quality`."""
        return cls(
            config=config,
            plant=plant,
            signals=tuple(dict.fromkeys(k[0] for k in results)),
            labels=tuple(dict.fromkeys(k[1] for k in results)),
            skipped=tuple(skipped),
            results=dict(results),
            qualities={k: _quality_or_none(r) for k, r in results.items()},
            wall_time=wall_time,
        )

    def rows(self) -> list[dict[str, Any]]:
        """One row per run, in signal then label order: ``signal``, ``controller`` (the
        label), ``status``, ``q_x`` (1/(m s)), ``q_xdd`` (1/(m/s)), ``cpu_median_us`` and
        ``cpu_p99_us`` (controller CPU time per step, µs), ``consumption`` and
        ``consumption_unit`` (kg of air or m³ of oil), ``t_reached`` (s), ``error``."""
        out = []
        for key, result in self.results.items():
            q = self.qualities[key]
            out.append(
                {
                    "signal": key[0],
                    "controller": key[1],
                    "status": result.status,
                    "q_x": math.nan if q is None else q.q_x,
                    "q_xdd": math.nan if q is None else q.q_xdd,
                    "cpu_median_us": result.controller_time_median * 1e6,
                    "cpu_p99_us": result.controller_time_p99 * 1e6,
                    "consumption": math.nan if q is None or q.consumption is None else q.consumption,
                    "consumption_unit": "" if q is None else q.consumption_unit,
                    "t_reached": result.t_reached,
                    "error": result.error or "",
                }
            )
        return out

    def write(self, out: str | os.PathLike[str], *, figure_labels: Sequence[str] | None = None, stem: str = "quality") -> list[Path]:
        """Writes under ``out``: ``results/<signal>__<label>.parquet`` for every run; per
        signal ``<signal>_tracking.png`` (Hahn Figs. 6a/7a/8b), ``<signal>_errors.png``
        (Figs. 6b/7b/8a) and ``<signal>_spatial.png`` (Fig. 10) for ``figure_labels``
        (default: all labels); ``<stem>.png`` (Fig. 11) and the table ``<stem>.csv`` and
        ``<stem>.md`` over all runs. Returns the paths written."""
        out = Path(out)
        (out / "results").mkdir(parents=True, exist_ok=True)
        written = []
        for (sig, label), result in self.results.items():
            written.append(result.save(out / "results" / f"{_file_name(sig)}__{_file_name(label)}.parquet"))
        shown = list(self.labels if figure_labels is None else [lb for lb in figure_labels if lb in self.labels])
        for sig in self.signals:
            runs = {lb: self.results[(sig, lb)] for lb in shown if (sig, lb) in self.results}
            if not runs:
                continue
            base = out / _file_name(sig)
            for suffix, draw in (
                ("tracking", lambda p: figures.tracking(runs, path=p)),
                ("errors", lambda p: figures.tracking(runs, errors=True, path=p)),
                ("spatial", lambda p: figures.spatial(runs, path=p)),
            ):
                path = Path(f"{base}_{suffix}.png")
                draw(path)
                written.append(path)
        rows = self.rows()
        figures.quality_bars(rows, title=f"{self.config}, {self.plant}: quality indices (Hahn 25a, 25b)", path=out / f"{stem}.png")
        written.append(out / f"{stem}.png")
        title = f"{self.config}, {self.plant}: quality per controller and command input"
        notes = [f"skipped (not in this core's registry): {', '.join(self.skipped)}"] if self.skipped else []
        written += write_table(rows, out / stem, title=title, notes=notes)
        return written


def cases(
    config: Config,
    *,
    signals: Sequence[str | Signal],
    controllers: Sequence[str],
    plant: str,
    t_end: float | None = None,
    **options: Any,
) -> list[Case]:
    """One :class:`Case` per command input and controller (signal-major order), labelled by
    the controller name; ``signals`` are names of :data:`SIGNALS` or built signals."""
    built = [(s.replace("-", "_"), build_signal(s, config)) if isinstance(s, str) else (s.kind, s) for s in signals]
    return [
        Case(name, c, {"config": config, "signal": sig, "plant": plant, "controller": c, "t_end": t_end, **options})
        for name, sig in built
        for c in controllers
    ]


def compare(
    config: Config | str | os.PathLike[str] = "hahn-map",
    *,
    signals: Sequence[str | Signal] = ("earthquake",),
    controllers: Sequence[str] = HAHN_REPRESENTATIVES,
    plant: str = "NMNPLV",
    t_end: float | None = None,
    progress: Progress | None = None,
    **options: Any,
) -> Comparison:
    """Runs every controller on ``plant`` of ``config`` for every command input, in
    parallel, and rates each run with :func:`servohex.quality`.

    Args:
        config: a Config, or a preset name or TOML path.
        signals: names of :data:`SIGNALS` (with their defaults) or built signals.
        controllers: wanted controller names; those the core does not register are skipped
            (``Comparison.skipped``).
        plant: plant name.
        t_end: end time of every run (s); default each signal's duration.
        progress: called with (runs done, runs in all) as batches finish.
        **options: further :func:`servohex.simulate` arguments for every run.

    Raises:
        ArgumentError: no wanted controller is registered, an unknown signal name, or a bad
            simulate argument.
    """
    cfg = config if isinstance(config, Config) else load(config)
    present, missing = _registered(controllers)
    planned = cases(cfg, signals=signals, controllers=present, plant=plant, t_end=t_end, **options)
    start = time.perf_counter()
    results = run_cases(planned, progress=progress)
    return Comparison.of(cfg.name, plant, results, skipped=missing, wall_time=time.perf_counter() - start)


def _registered(controllers: Sequence[str]) -> tuple[list[str], list[str]]:
    present, missing = available(controllers)
    if not present:
        raise _core.ArgumentError(
            f"argument: controllers {list(controllers)}: none is registered; registered: {', '.join(_registry())}"
        )
    return present, missing


def _quality_or_none(result: Result) -> Quality | None:
    return quality(result) if len(result.t) >= 2 else None


_COLUMNS = (
    ("signal", "signal", "{}"),
    ("controller", "controller", "{}"),
    ("status", "status", "{}"),
    ("q_x", "q_x (1/(m s))", "{:.4g}"),
    ("q_xdd", "q_ẍ (1/(m/s))", "{:.4g}"),
    ("cpu_median_us", "CPU median (µs)", "{:.3g}"),
    ("cpu_p99_us", "CPU p99 (µs)", "{:.3g}"),
    ("consumption", "consumption", "{:.4g}"),
    ("consumption_unit", "unit", "{}"),
    ("t_reached", "t reached (s)", "{:.4g}"),
    ("error", "error", "{}"),
)


def write_table(
    rows: Sequence[Mapping[str, Any]],
    stem: str | os.PathLike[str],
    *,
    title: str,
    columns: Sequence[tuple[str, str, str]] = _COLUMNS,
    notes: Sequence[str] = (),
) -> list[Path]:
    """Writes ``rows`` as ``<stem>.csv`` (keys as header, full precision) and ``<stem>.md``
    (``columns``: (key, header with unit, format)); returns both paths."""
    stem = Path(stem)
    csv_path, md_path = stem.with_suffix(".csv"), stem.with_suffix(".md")
    keys = [k for k, _, _ in columns]
    with csv_path.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow({k: row.get(k, "") for k in keys})
    lines = [f"# {title}", ""]
    lines += [f"- {n}" for n in notes]
    if notes:
        lines.append("")
    lines.append("| " + " | ".join(h.replace("|", "\\|") for _, h, _ in columns) + " |")
    lines.append("|" + "|".join("---" if f == "{}" else "---:" for _, _, f in columns) + "|")
    for row in rows:
        cells = []
        for k, _, f in columns:
            v = row.get(k, "")
            if isinstance(v, float) and math.isnan(v):
                cells.append("—")
            elif v is None:
                cells.append("—")
            else:
                cells.append(f.format(v).replace("|", "\\|"))
        lines.append("| " + " | ".join(cells) + " |")
    md_path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return [csv_path, md_path]


def _file_name(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in text)
