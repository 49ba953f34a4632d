"""Files written whole or not at all.

Every file servohex writes (results, summaries, tables, figures, manifests) goes through
:func:`atomic`: the content is written to a temporary file in the target's directory,
named ``.<name>.tmp-<pid>-<n>`` so that it is plainly not a finished file, flushed and
synced to disk, and only then renamed onto the final name (``os.replace``, atomic on POSIX
and Windows). A process killed while writing leaves at most such a temporary file, never a
truncated file under the final name; the next successful write of the same name removes
temporaries left by writers that no longer run.

>>> from servohex import files
>>> path = files.write_text("notes.md", "# notes\\n")
"""

from __future__ import annotations

import contextlib
import itertools
import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from . import _core

__all__ = ["TEMP_MARK", "atomic", "error", "is_temporary", "save_figure", "write_json", "write_text"]

TEMP_MARK = ".tmp-"
"""What the name of a temporary file holds between the final name and the writer's pid."""

_serial = itertools.count()


def _temporary(path: Path) -> Path:
    return path.with_name(f".{path.name}{TEMP_MARK}{os.getpid()}-{next(_serial)}")


def error(path: str | os.PathLike[str], what: str) -> _core.FileError:
    """The :class:`servohex.FileError` for a file that cannot be used: message
    ``file <path>: <what>``, attribute ``path``."""
    err = _core.FileError(f"file {path}: {what}")
    err.path = str(path)
    return err


def is_temporary(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names a temporary file of :func:`atomic` (finished or abandoned)."""
    name = Path(path).name
    return name.startswith(".") and TEMP_MARK in name


@contextmanager
def atomic(path: str | os.PathLike[str], mode: str = "wb", *, encoding: str | None = None, newline: str | None = None) -> Iterator[IO[Any]]:
    """Opens a temporary file next to ``path`` for writing (``mode`` ``"wb"`` or ``"w"``,
    with ``encoding``/``newline`` as for :func:`open`) and yields it; when the block ends
    without an exception the file is flushed, synced and renamed to ``path`` (replacing an
    older file), else it is removed and ``path`` left as it was.

    Raises:
        ValueError: ``mode`` is not a write mode.
        OSError: the directory does not exist or is not writable, the disk is full, ...
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode {mode!r}: expected 'w' or 'wb'")
    path = Path(path)
    temp = _temporary(path)
    fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    try:
        with open(fd, mode, encoding=encoding if mode == "w" else None, newline=newline if mode == "w" else None) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(temp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temp)
        raise
    _sync_directory(path.parent)
    _remove_abandoned(path)


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Writes ``text`` (UTF-8) to ``path`` through :func:`atomic`; returns the path."""
    with atomic(path, "w", encoding="utf-8", newline="") as f:
        f.write(text)
    return Path(path)


def write_json(path: str | os.PathLike[str], data: Any) -> Path:
    """Writes ``data`` as indented strict JSON (no NaN: :class:`ValueError` for non-finite
    floats) to ``path`` through :func:`atomic`; returns the path."""
    return write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def save_figure(fig: Any, path: str | os.PathLike[str]) -> Path:
    """Saves the matplotlib Figure ``fig`` to ``path`` (format from the suffix) through
    :func:`atomic`; returns the path."""
    path = Path(path)
    with atomic(path) as f:
        fig.savefig(f, format=path.suffix.lstrip(".").lower() or None)
    return path


def _sync_directory(directory: Path) -> None:
    # the rename itself reaches the disk only with the directory; not possible on Windows
    if os.name != "posix":
        return
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _remove_abandoned(path: Path) -> None:
    """Removes temporaries of ``path`` whose writer process no longer runs (POSIX only: the
    check needs ``kill(pid, 0)``)."""
    if os.name != "posix":
        return
    prefix = f".{path.name}{TEMP_MARK}"
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return
    for entry in entries:
        if not entry.name.startswith(prefix):
            continue
        pid_text = entry.name[len(prefix) :].split("-", 1)[0]
        if not pid_text.isdigit() or int(pid_text) == os.getpid() or _running(int(pid_text)):
            continue
        with contextlib.suppress(OSError):
            os.unlink(entry.path)


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's process
    return True
