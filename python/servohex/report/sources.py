"""The runs a report shows: results in memory, result files, and folders of result files
(``servohex compare --out`` or ``reproduce`` folders, study folders: their ``results/``)."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core, files
from ..platform import Platform
from ..result import Result

Source = Result | str | os.PathLike[str]

RESULTS_FOLDER = "results"
"""Where a compare, reproduce or study folder keeps its result files."""


@dataclasses.dataclass(frozen=True)
class Run:
    """One run of a report and where it came from."""

    result: Result
    path: Path | None
    """The file it was read from; None for a result given in memory."""
    index: int
    """Its position among the report's runs, 0-based."""

    def name(self) -> str:
        """How messages name it: its file, else ``results[index]``."""
        return f"file {self.path}" if self.path is not None else f"results[{self.index}]"

    def error(self, what: str) -> _core.ServohexError:
        """The error about this run: a :class:`servohex.FileError` for a file, else an
        :class:`servohex.ArgumentError`."""
        if self.path is not None:
            return files.error(self.path, what)
        return _core.ArgumentError(f"argument: {self.name()}: {what}")


def result_files(folder: Path) -> list[Path]:
    """The result files of ``folder``: its ``*.parquet``, else those of its ``results/``,
    sorted by name; temporaries of unfinished writes left out.

    Raises:
        FileError: there are none.
    """
    for where in (folder, folder / RESULTS_FOLDER):
        found = sorted(p for p in where.glob("*.parquet") if p.is_file() and not files.is_temporary(p))
        if found:
            return found
    err = _core.FileError(
        f"folder {folder}: holds no result files (expected *.parquet, or {RESULTS_FOLDER}/*.parquet as servohex compare, reproduce and study write)"
    )
    err.path = str(folder)
    raise err


def runs(results: Source | Iterable[Source], limit: int) -> list[Run]:
    """The runs of ``results`` (a result, a path, or several of them), at most ``limit``,
    each with at least one recorded sample, all of one platform.

    Raises:
        FileNotFoundError: a path that does not exist.
        FileError: a folder without result files, a file that is not a sound result, a run
            without samples or of another platform than the first (the message names the file).
        ArgumentError: no runs, more than ``limit``, or such a result given in memory.
        TypeError: an entry that is neither a Result nor a path.
    """
    items: list[Any] = [results] if isinstance(results, Result | str | os.PathLike) else list(results)
    if not items:
        raise _core.ArgumentError("argument: results is empty: expected a servohex.Result, result files or a folder of them")
    entries: list[Result | Path] = []
    for item in items:
        if isinstance(item, Result):
            entries.append(item)
        elif isinstance(item, str | os.PathLike):
            path = Path(item)
            if not path.exists():
                raise FileNotFoundError(2, "No such file or directory", str(path))
            entries.extend(result_files(path) if path.is_dir() else [path])
        else:
            raise TypeError(f"results: expected a servohex.Result or a path, got {type(item).__name__}")
    if len(entries) > limit:
        raise _core.ArgumentError(f"argument: results holds {len(entries)} runs; a report shows at most {limit} side by side: pass a selection")
    out = [Run(e, None, k) if isinstance(e, Result) else Run(Result.load(e), e, k) for k, e in enumerate(entries)]
    for run in out:
        if len(run.result.t) == 0:
            raise run.error("holds no recorded samples: nothing to show")
    _same_platform(out)
    return out


# what has to agree for runs to stand side by side in one box under one camera
_GEOMETRY = ("leg_type", "base_joints", "table_joints", "length_at_zero", "stroke")


def _same_platform(runs: list[Run]) -> None:
    first = runs[0]
    reference = Platform(first.result.config).geometry()
    for run in runs[1:]:
        geometry = Platform(run.result.config).geometry()
        differ = [k for k in _GEOMETRY if not _equal(geometry[k], reference[k])]
        if differ:
            raise run.error(
                f"its platform (config {run.result.config.name!r}) differs from that of {first.name()} (config {first.result.config.name!r}) in "
                f"{', '.join(differ)}: a report shows runs of one platform side by side under one camera; write one report per platform"
            )


def _equal(a: Any, b: Any) -> bool:
    return bool(np.array_equal(np.asarray(a), np.asarray(b)))
