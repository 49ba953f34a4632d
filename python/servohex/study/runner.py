"""Running a study: plan it, skip what its folder already holds, execute the rest, write each
finished run to the catalogue at once, and report progress.

>>> from servohex import study
>>> spec = {"base": "hahn-map", "controller": "PD", "signal": "circle", "t_end": 0.2,
...         "factors": [{"key": "control.pd.kp", "levels": [5.0, 10.0]}]}
>>> s = study.run(spec, "out/kp")
>>> s.ran, s.loaded, s.failed
(2, 0, 0)
>>> study.run(spec, "out/kp").loaded  # the same command again: nothing left to run
2
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from .catalogue import COMPACT_FILES, Catalogue
from .executors import Executor, executor
from .runs import Outcome, plan
from .spec import Spec, load

__all__ = ["Progress", "Study", "run"]


@dataclasses.dataclass(frozen=True)
class Progress:
    """Where a study stands, after each finished run."""

    done: int
    """Runs with a row, those loaded from the folder included."""
    total: int
    failed: int
    """Runs that stopped early or were rejected, of ``done``."""
    rate: float
    """Runs per second finished since this session started (NaN before the first)."""
    eta: float
    """Estimated seconds left at that rate (NaN before the first)."""

    def line(self) -> str:
        """``12/40 runs, 1 failed, 3.1 runs/s, 9 s left``."""
        rate = "" if math.isnan(self.rate) else f", {self.rate:.3g} runs/s"
        eta = "" if math.isnan(self.eta) else f", {self.eta:.0f} s left"
        return f"{self.done}/{self.total} runs, {self.failed} failed{rate}{eta}"


@dataclasses.dataclass(frozen=True)
class Study:
    """What :func:`run` did."""

    folder: Path
    spec: Spec
    planned: int
    ran: int
    """Runs executed by this call."""
    loaded: int
    """Runs found finished in the folder."""
    failed: int
    """Rows with a status other than ``completed``, over the whole study."""
    lost: tuple[str, ...]
    """Run ids whose workers died too often; running the study again runs them."""
    wall_time: float

    @property
    def complete(self) -> bool:
        return self.loaded + self.ran == self.planned

    @property
    def catalogue(self) -> Catalogue:
        return Catalogue(self.folder)


def run(
    spec: Spec | Mapping[str, Any] | str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    cluster: Any = None,
    batch: int | None = None,
    progress: Callable[[Progress], None] | None = None,
) -> Study:
    """Runs the study ``spec`` (a :class:`Spec`, its dict, or a TOML file) into the folder
    ``out``, on this machine's cores or on the Dask cluster ``cluster``
    (:mod:`servohex.study.executors`; or an :class:`~servohex.study.executors.Executor`,
    which the caller closes). A folder that holds the same study is resumed: only
    the runs without a row run. ``progress`` is called after every finished run.

    Raises:
        SpecError: the spec, or the configuration of one of its runs, is not valid (before
            anything runs).
        ArgumentError: ``out`` holds another study; a bad ``cluster``.
    """
    begin = time.perf_counter()
    spec = load(spec)
    entries = plan(spec)
    catalogue = Catalogue(out)
    catalogue.open("study", spec.to_dict(), len(entries))
    done = catalogue.done()
    planned_ids = {e.run_id for e in entries}
    todo = [e.to_dict() for e in entries if e.run_id not in done]
    loaded = len(done & planned_ids)
    failed = sum(1 for r in catalogue.rows() if r.get("status") != "completed") if loaded else 0
    counts = {"ran": 0, "failed": failed}
    session = time.perf_counter()

    def finished(outcome: Outcome) -> None:
        catalogue.record(outcome)
        counts["ran"] += 1
        counts["failed"] += outcome.row["status"] != "completed"
        if progress is not None:
            progress(_progress(loaded + counts["ran"], len(entries), counts["failed"], counts["ran"], time.perf_counter() - session))

    if progress is not None:
        progress(_progress(loaded, len(entries), failed, 0, 0.0))
    own = not isinstance(cluster, Executor)
    runner = executor(cluster, batch=batch)
    try:
        lost = runner.run(todo, spec.metrics, spec.keep, spec.decimation, finished) if todo else []
    finally:
        if own:
            runner.close()
    if not lost and len(catalogue.done() & planned_ids) == len(entries) and len(catalogue.row_files()) >= COMPACT_FILES:
        catalogue.compact()
    return Study(
        folder=Path(out),
        spec=spec,
        planned=len(entries),
        ran=counts["ran"],
        loaded=loaded,
        failed=counts["failed"],
        lost=tuple(lost),
        wall_time=time.perf_counter() - begin,
    )


def _progress(done: int, total: int, failed: int, ran: int, elapsed: float) -> Progress:
    rate = ran / elapsed if ran and elapsed > 0 else math.nan
    return Progress(done, total, failed, rate, (total - done) / rate if rate == rate else math.nan)
