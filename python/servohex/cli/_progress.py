"""A progress bar for batches of runs, shared by the commands that run many simulations."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn


@contextmanager
def run_progress(console: Console, description: str) -> Iterator[Callable[[int, int], None]]:
    """A live bar with runs done / all and the elapsed time (refreshed while the core runs
    without the GIL); yields the ``progress(done, total)`` callback of
    :func:`servohex.compare.run_cases`."""
    columns = (SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("runs"), TimeElapsedColumn())
    with Progress(*columns, console=console, transient=False) as bar:
        task = bar.add_task(description, total=None)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield update
