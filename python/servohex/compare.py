"""Controllers compared on the same plant and command inputs: runs in parallel, Hahn's
quality indices, figures in the layout of Hahn sec. 4, and a table.

>>> import servohex as sx
>>> from servohex import compare
>>> c = compare.compare("hahn-map", signals=["circle"], controllers=["PD", "MS"], t_end=1.0)
>>> [row["controller"] for row in c.rows()]
['PD', 'MS']
>>> paths = c.write("out/compare")

Controller names follow :func:`servohex.simulation.controller_name` (case-insensitive); an
unknown name is an error listing the registered ones.

With ``out``, :func:`compare` keeps a study folder (:mod:`servohex.manifest`): each run's
result is saved as soon as its batch returns, the manifest says what is finished, and
``resume=True`` runs only what an interrupted comparison left.
"""

from __future__ import annotations

import concurrent.futures
import csv
import dataclasses
import functools
import math
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from . import _core, figures, files, signals as _signals, user_controller
from .config import Config, load
from .manifest import RESULTS, Manifest, file_name, result_file, signal_spec, wait_for
from .quality import Quality, quality
from .result import Result
from .signals import Signal
from .simulation import plants, simulate_many

__all__ = [
    "BATCH_PER_CORE",
    "HAHN_REPRESENTATIVES",
    "SIGNALS",
    "Case",
    "Comparison",
    "Timings",
    "Write",
    "build_signal",
    "cases",
    "compare",
    "run_cases",
    "saved_results",
    "table_paths",
    "write_all",
    "write_table",
]

HAHN_REPRESENTATIVES = ("PD", "MS", "CF-RM", "FL-RMNP")
"""One controller of each of the four classes that Hahn's Figs. 6–8 show."""

SIGNALS = ("earthquake", "sine_sweep", "circle", "ball", "cylinder", "cube_corners")
"""Command inputs of Hahn sec. 4 by the names of their :mod:`servohex.signals` functions."""

Progress = Callable[[int, int, str], None]
"""Called with (done, in all, what): ``what`` is ``"runs"`` after each batch of parallel
runs, ``"files"`` after each figure or table written."""


def build_signal(name: str, config: Config) -> Signal:
    """The command input ``name`` (one of :data:`SIGNALS`, ``-`` and ``_`` alike) with its
    defaults, placed at the home pose of ``config``.

    Raises:
        ArgumentError: an unknown name, listing the allowed ones.
    """
    key = name.strip().replace("-", "_")
    if key not in SIGNALS:
        raise _core.ArgumentError(f"argument: signal {name!r} is not one of {', '.join(SIGNALS)}")
    build: Callable[..., Signal] = getattr(_signals, key)
    return build(home=config)


@dataclasses.dataclass
class Timings:
    """Where the wall-clock time of a study went (s): running the simulations, saving their
    results, drawing the figures, writing the tables."""

    simulate: float = 0.0
    results: float = 0.0
    figures: float = 0.0
    tables: float = 0.0

    def line(self) -> str:
        """The timings in words, for a command's summary."""
        return (
            f"simulating {self.simulate:.1f} s, saving results {self.results:.1f} s, drawing figures {self.figures:.1f} s, writing tables {self.tables:.1f} s"
        )


@dataclasses.dataclass(frozen=True)
class Case:
    """One run of a comparison: the ``signal`` name, the ``label`` it is shown under
    (usually the controller name), and the :func:`servohex.simulate` arguments."""

    signal: str
    label: str
    arguments: Mapping[str, Any]


BATCH_PER_CORE = 4
"""Runs per core in a batch of :func:`run_cases`. A batch waits for its slowest run while the
other cores idle: the 66 runs of
``reproduce.hahn2005`` simulated in 12.8–15.4 s in batches of one run per core, 12.8–14.0 s
with four per core (2-core Xeon, one process, three interleaved rounds). Progress is shown,
and a Ctrl-C keeps the finished runs, either way."""


def run_cases(
    cases: Sequence[Case],
    *,
    progress: Progress | None = None,
    batch: int | None = None,
    manifest: Manifest | None = None,
    timings: Timings | None = None,
) -> dict[tuple[str, str], Result]:
    """Runs all ``cases`` with :func:`servohex.simulate_many`, ``batch`` at a time (default: a
    quarter of those still to run, at least one run per core and at most
    :data:`BATCH_PER_CORE` per core), calling ``progress`` after each batch. A run that stops
    early comes back with ``status == "failed"`` and what it recorded; bad arguments raise.

    With a ``manifest`` (:class:`servohex.manifest.Manifest`) the runs it lists as finished
    are loaded from the study folder instead of run, and each batch's results are saved as
    soon as the batch returns, in a thread while the next batch runs. ``timings`` adds the
    time spent simulating and the time spent waiting for the saving.

    Returns the results keyed by (signal, label), in the order of ``cases``.

    Raises:
        ArgumentError: two cases with the same (signal, label), or a bad simulate argument.
        KeyboardInterrupt: the runs were interrupted (Ctrl-C); with a manifest the runs
            that had finished are saved (those the core stopped are not).
    """
    keys = [(c.signal, c.label) for c in cases]
    if len(set(keys)) != len(keys):
        raise _core.ArgumentError(f"argument: cases repeat a (signal, label) pair: {sorted(k for k in keys if keys.count(k) > 1)}")
    results: dict[tuple[str, str], Result] = {} if manifest is None else manifest.finished(cases)
    todo = [c for c in cases if (c.signal, c.label) not in results]
    cores = os.cpu_count() or 1
    # four batches or more where there are four runs per core to go; one to BATCH_PER_CORE per core
    size = max(1, batch or min(BATCH_PER_CORE * cores, max(cores, math.ceil(len(todo) / 4))))
    clock = Timings() if timings is None else timings
    if progress is not None:
        progress(len(results), len(cases), "runs")
    # a batch's files are written while the next batch runs (the core, Parquet writing and
    # fsync release the GIL); the study waits for them before it saves the next
    saver = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="servohex-save")
    saving: concurrent.futures.Future[Any] | None = None
    try:
        for start in range(0, len(todo), size):
            chunk = todo[start : start + size]
            begin = time.perf_counter()
            try:
                batch_results = simulate_many([dict(c.arguments) for c in chunk], raise_on_error=False)
            except KeyboardInterrupt as exc:
                # the core stopped the batch: keep the runs that had finished (complete or failed)
                done = getattr(exc, "results", None) or []
                _saved(saving, clock)
                _keep([(c, r) for c, r in zip(chunk, done, strict=False) if r.status != "interrupted"], results, manifest)
                raise
            clock.simulate += time.perf_counter() - begin
            _saved(saving, clock)
            finished = list(zip(chunk, batch_results, strict=True))
            results.update({(c.signal, c.label): r for c, r in finished})
            saving = None if manifest is None else saver.submit(manifest.record, finished)
            if progress is not None:
                progress(len(results), len(cases), "runs")
        _saved(saving, clock)
    except BaseException as exc:
        # a second Ctrl-C stops at once; anything else lets the files being written finish
        saver.shutdown(wait=not isinstance(exc, KeyboardInterrupt))
        raise
    saver.shutdown()
    return {k: results[k] for k in keys}


def _saved(saving: concurrent.futures.Future[Any] | None, clock: Timings) -> None:
    """Waits for the files of the batch before (:meth:`Manifest.record` in the saver thread),
    adding the wait to ``clock.results``, and raises its error; a Ctrl-C while waiting lets
    them be written, then raises (a second one stops at once)."""
    if saving is None:
        return
    begin = time.perf_counter()
    try:
        interrupt = wait_for(saving, None)
        saving.result()
    finally:
        clock.results += time.perf_counter() - begin
    if interrupt is not None:
        raise interrupt


def _keep(finished: Sequence[tuple[Case, Result]], results: dict[tuple[str, str], Result], manifest: Manifest | None) -> None:
    """Adds the ``finished`` runs of a batch to ``results`` and saves them
    (:meth:`Manifest.record`: a Ctrl-C while saving lets the batch be saved, then raises)."""
    for case, result in finished:
        results[(case.signal, case.label)] = result
    if manifest is not None:
        manifest.record(finished)


@dataclasses.dataclass(frozen=True)
class Write:
    """One step of writing a study's files: ``make()`` writes ``paths``."""

    paths: tuple[Path, ...]
    make: Callable[[], object]


def write_all(
    writes: Sequence[Write], *, progress: Progress | None = None, manifest: Manifest | None = None, timings: Timings | None = None, workers: int | None = None
) -> list[Path]:
    """Runs ``writes``, calling ``progress(done, in all, "files")`` after each and listing
    each in ``manifest``; returns the paths written, in the order of ``writes``.

    The figures (steps that write PNG files) are drawn by ``workers`` processes at once
    (default: one per core; forked, so they share the results in memory; one at a time
    where processes cannot be forked), the tables by this process after them. ``timings``
    adds the wall-clock time of each part."""
    total = sum(len(w.paths) for w in writes)
    drawn = [w for w in writes if any(p.suffix == ".png" for p in w.paths)]
    rest = [w for w in writes if w not in drawn]
    count = 0

    def finished(w: Write) -> None:
        nonlocal count
        count += len(w.paths)
        if manifest is not None:
            manifest.wrote(w.paths)
        if progress is not None:
            progress(count, total, "files")

    begin = time.perf_counter()
    n = min(len(drawn), max(1, workers or os.cpu_count() or 1))
    if n > 1 and "fork" in multiprocessing.get_all_start_methods():
        _PENDING[:] = drawn
        try:
            with multiprocessing.get_context("fork").Pool(n, initializer=_ignore_interrupts) as pool:
                for k in pool.imap(_make, range(len(drawn))):
                    finished(drawn[k])
        finally:
            _PENDING.clear()
    else:
        for w in drawn:
            w.make()
            finished(w)
    middle = time.perf_counter()
    for w in rest:
        w.make()
        finished(w)
    if timings is not None:
        timings.figures += middle - begin
        timings.tables += time.perf_counter() - middle
    return [p for w in writes for p in w.paths]


_PENDING: list[Write] = []
"""The figures :func:`write_all` has its forked workers draw, by index."""


def _make(k: int) -> int:
    _PENDING[k].make()
    return k


def _ignore_interrupts() -> None:
    # Ctrl-C reaches the whole process group: this process stops the workers (Pool.terminate)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@dataclasses.dataclass(frozen=True)
class Comparison:
    """Results of several controllers on the same plant and command inputs."""

    config: str
    """Name of the parameter set."""
    plant: str
    signals: tuple[str, ...]
    labels: tuple[str, ...]
    """Run labels (controller names) in column order."""
    results: dict[tuple[str, str], Result]
    """(signal, label) -> Result, failed runs included."""
    qualities: dict[tuple[str, str], Quality | None]
    """(signal, label) -> :func:`servohex.quality`, None where a run recorded fewer than two
    samples."""
    wall_time: float
    """Wall-clock time of all runs (s)."""
    paths: tuple[Path, ...] = ()
    """Files written under ``out`` of :func:`compare` (none without it)."""
    notes: tuple[str, ...] = ()
    """What the study folder showed, in words (runs loaded on resume)."""
    timings: Timings = dataclasses.field(default_factory=Timings)
    """Where the time went (simulating, saving results, figures, tables)."""

    @classmethod
    def of(
        cls, config: str, plant: str, results: Mapping[tuple[str, str], Result], *, wall_time: float = math.nan, timings: Timings | None = None
    ) -> Comparison:
        """The comparison of ``results`` keyed by (signal, label), rated with
        :func:`servohex.quality`."""
        return cls(
            config=config,
            plant=plant,
            signals=tuple(dict.fromkeys(k[0] for k in results)),
            labels=tuple(dict.fromkeys(k[1] for k in results)),
            results=dict(results),
            qualities={k: _quality_or_none(r) for k, r in results.items()},
            wall_time=wall_time,
            timings=Timings() if timings is None else timings,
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

    def write(
        self,
        out: str | os.PathLike[str],
        *,
        figure_labels: Sequence[str] | None = None,
        stem: str = "quality",
        progress: Progress | None = None,
    ) -> list[Path]:
        """Writes under ``out``: ``results/<signal>__<label>.parquet`` for every run, and the
        figures and tables of :meth:`writes`; returns the paths written. (:func:`compare`
        with ``out`` saves the results as they finish instead.)"""
        out = Path(out)
        (out / RESULTS).mkdir(parents=True, exist_ok=True)
        saves = [Write((p,), functools.partial(result.save, p)) for (sig, label), result in self.results.items() for p in [out / result_file(sig, label)]]
        return write_all(saves + self.writes(out, figure_labels=figure_labels, stem=stem), progress=progress)

    def writes(
        self, out: str | os.PathLike[str], *, figure_labels: Sequence[str] | None = None, stem: str = "quality", notes: Sequence[str] = ()
    ) -> list[Write]:
        """The figures and tables under ``out`` as :class:`Write` steps: per signal
        ``<signal>_tracking.png`` (Hahn Figs. 6a/7a/8b), ``<signal>_errors.png`` (Figs.
        6b/7b/8a, each run on its own scale) and ``<signal>_spatial.png`` (Fig. 10) for
        ``figure_labels`` (default: all labels), and for the sine sweep
        ``sine_sweep_frequency_response.png`` (magnitude and phase per DOF,
        :func:`servohex.figures.frequency_responses`); ``<stem>.png`` (Fig. 11) and the table
        ``<stem>.csv`` and ``<stem>.md`` over all runs, with ``notes``."""
        out = Path(out)
        steps = []
        shown = list(self.labels if figure_labels is None else [lb for lb in figure_labels if lb in self.labels])
        for sig in self.signals:
            runs = {lb: self.results[(sig, lb)] for lb in shown if (sig, lb) in self.results}
            if not runs:
                continue
            base = out / file_name(sig)
            drawings: list[tuple[str, Callable[..., Any]]] = [
                ("tracking", functools.partial(figures.tracking, runs)),
                ("errors", functools.partial(figures.tracking, runs, errors=True)),
                ("spatial", functools.partial(figures.spatial, runs)),
            ]
            if sig == "sine_sweep":
                drawings.append(("frequency_response", functools.partial(figures.frequency_responses, runs)))
            for suffix, draw in drawings:
                path = Path(f"{base}_{suffix}.png")
                steps.append(Write((path,), functools.partial(draw, path=path)))
        rows = self.rows()
        title = f"{self.config}, {self.plant}: quality indices (Hahn eq. 25a, Hahn eq. 25b)"
        steps.append(Write((out / f"{stem}.png",), lambda: figures.quality_bars(rows, title=title, path=out / f"{stem}.png")))
        table = f"{self.config}, {self.plant}: quality per controller and command input"
        stem_path = out / stem
        steps.append(Write(table_paths(stem_path), lambda: write_table(rows, stem_path, title=table, notes=notes)))
        return steps


def cases(
    config: Config,
    *,
    signals: Sequence[str | Signal],
    controllers: Sequence[Any],
    plant: str,
    t_end: float | None = None,
    **options: Any,
) -> list[Case]:
    """One :class:`Case` per command input and controller (signal-major order), labelled by
    the controller name; ``signals`` are names of :data:`SIGNALS` or built signals,
    ``controllers`` entries as :func:`servohex.user_controller.per_run` takes them (names,
    ``'file.py:Name'``, classes, controller objects)."""
    built = [(s.replace("-", "_"), build_signal(s, config)) if isinstance(s, str) else (s.kind, s) for s in signals]
    # a registered name given twice (in any case) runs once; two controllers of one name are an error
    entries: dict[str, tuple[Any, Callable[[], Any]]] = {}
    for c in controllers:
        label, make = user_controller.per_run(c, config)
        if label in entries and not (isinstance(c, str) and isinstance(entries[label][0], str) and ":" not in c):
            raise _core.ArgumentError(f"argument: two controllers are named {label}; give each its own name")
        entries.setdefault(label, (c, make))
    return [
        Case(name, label, {"config": config, "signal": sig, "plant": plant, "controller": make(), "t_end": t_end, **options})
        for name, sig in built
        for label, (_, make) in entries.items()
    ]


def compare(
    config: Config | str | os.PathLike[str] = "hahn-map",
    *,
    signals: Sequence[str | Signal] = ("earthquake",),
    controllers: Sequence[Any] = HAHN_REPRESENTATIVES,
    plant: str | None = None,
    t_end: float | None = None,
    progress: Progress | None = None,
    out: str | os.PathLike[str] | None = None,
    resume: bool = False,
    no_results: bool = False,
    **options: Any,
) -> Comparison:
    """Runs every controller on ``plant`` of ``config`` for every command input, in
    parallel, and rates each run with :func:`servohex.quality`.

    Args:
        config: a Config, or a preset name or TOML path.
        signals: names of :data:`SIGNALS` (with their defaults) or built signals.
        controllers: controller names (:func:`servohex.simulation.controller_name`), or
            controllers of your own beside them (:mod:`servohex.user_controller`): a class
            (called with the config for every run), an object or function, or
            ``"file.py:Name"``.
        plant: plant name; default the config's default plant
            (:func:`servohex.simulation.plants`).
        t_end: end time of every run (s); default each signal's duration.
        progress: called with (done, in all, ``"runs"``/``"files"``) as batches finish and
            files are written.
        out: the study folder: each run's result is saved there as soon as it is finished,
            with ``manifest.json`` saying what is done, then the figures and tables of
            :meth:`Comparison.writes`; the manifest says ``"complete"`` at the end. Without
            it nothing is written (see :meth:`Comparison.write`).
        resume: with ``out``, finish an interrupted comparison: load the runs it saved, run
            the rest.
        no_results: with ``out``, write the figures and tables only, no result files (a
            comparison stopped then resumes from nothing).
        **options: further :func:`servohex.simulate` arguments for every run (e.g.
            ``decimation=N``: record every N-th sample).

    Raises:
        ArgumentError: an unknown controller or signal name, a bad simulate argument;
            ``resume`` without a study in ``out``, or of one with other arguments; a new
            comparison into a folder that holds an incomplete one.
        KeyboardInterrupt: interrupted (Ctrl-C); with ``out`` the finished runs are saved,
            the manifest says ``"incomplete"`` and ``exc.manifest`` is the
            :class:`~servohex.manifest.Manifest`.
    """
    cfg = config if isinstance(config, Config) else load(config)
    plant = plant or plants(cfg)[0]
    if not controllers:
        raise _core.ArgumentError("argument: controllers is empty: expected at least one controller name")
    planned = cases(cfg, signals=signals, controllers=list(controllers), plant=plant, t_end=t_end, **options)
    names = list(dict.fromkeys(c.label for c in planned))
    start = time.perf_counter()
    timings = Timings()
    if out is None:
        results = run_cases(planned, progress=progress, timings=timings)
        return Comparison.of(cfg.name, plant, results, wall_time=time.perf_counter() - start, timings=timings)
    arguments = {
        "signals": [signal_spec(c.arguments["signal"]) for c in planned[:: len(names)]],
        "controllers": names,
        "plant": plant,
        "t_end": t_end,
        "options": options,
        **({"results": False} if no_results else {}),
    }
    manifest = Manifest.open(out, study="compare", arguments=arguments, config=cfg, planned=len(planned), resume=resume)
    try:
        results = run_cases(planned, progress=progress, manifest=None if no_results else manifest, timings=timings)
        comparison = Comparison.of(cfg.name, plant, results, wall_time=time.perf_counter() - start, timings=timings)
        notes = [*manifest.notes, f"{len(results)} runs, {_state(manifest)}" + ("; results not kept" if no_results else "")]
        paths = write_all(comparison.writes(out, notes=notes), progress=progress, manifest=manifest, timings=timings)
        manifest.finish()
    except KeyboardInterrupt as exc:
        raise manifest.interrupted(exc) from None
    saved = saved_results(manifest, results, no_results)
    return dataclasses.replace(comparison, paths=tuple(saved + paths), notes=tuple(manifest.notes))


def saved_results(manifest: Manifest, results: Mapping[tuple[str, str], Result], no_results: bool) -> list[Path]:
    """The result files of a finished study: those the manifest lists, or none with
    ``no_results`` (its empty ``results`` folder removed)."""
    if no_results:
        folder = manifest.folder / RESULTS
        if folder.is_dir() and not any(folder.iterdir()):
            folder.rmdir()
        return []
    return [manifest.result_path(k) for k in results]


def _state(manifest: Manifest) -> str:
    resumed = next((n for n in manifest.notes if n.startswith("resumed")), None)
    return "complete" + ("" if resumed is None else f" ({resumed})")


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
    csv_path, md_path = table_paths(stem)
    keys = [k for k, _, _ in columns]
    with files.atomic(csv_path, "w", newline="", encoding="utf-8") as out:
        w = csv.DictWriter(out, fieldnames=keys, extrasaction="ignore")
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
            v = row.get(k)
            if v is None or (isinstance(v, float) and math.isnan(v)):
                cells.append("—")  # missing or not a number
            else:
                cells.append(f.format(v).replace("|", "\\|"))
        lines.append("| " + " | ".join(cells) + " |")
    files.write_text(md_path, "\n".join(lines) + "\n")
    return [csv_path, md_path]


def table_paths(stem: str | os.PathLike[str]) -> tuple[Path, Path]:
    """The files :func:`write_table` writes for ``stem``: ``<stem>.csv``, ``<stem>.md``."""
    stem = Path(stem)
    return stem.with_name(stem.name + ".csv"), stem.with_name(stem.name + ".md")
