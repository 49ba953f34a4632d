"""Progress and interruption of the commands that run many simulations (``compare``,
``reproduce``): a live bar for runs and then for the files written, and the one line that
says how to resume after Ctrl-C."""

from __future__ import annotations

import shlex
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT)."""


@contextmanager
def elapsed_status(console: Console, initial: str, line: Callable[[float], str], every: float = 0.1) -> Iterator[None]:
    """A status line that says ``line(seconds elapsed)`` every ``every`` s while the block runs
    (the core runs without the GIL, so a thread can update it)."""
    done = threading.Event()
    start = time.perf_counter()
    with console.status(initial) as status:

        def tick() -> None:
            while not done.wait(every):
                status.update(line(time.perf_counter() - start))

        threading.Thread(target=tick, name="servohex-progress", daemon=True).start()
        try:
            yield
        finally:
            done.set()


@contextmanager
def run_progress(console: Console, description: str) -> Iterator[Callable[[int, int, str], None]]:
    """A live bar with done / all, what is counted (runs, then files) and the elapsed time
    (refreshed while the core runs without the GIL); yields the ``progress(done, total,
    what)`` callback of :func:`servohex.compare.run_cases` and
    :func:`servohex.compare.write_all`."""
    columns = (
        SpinnerColumn(),
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[what]}"),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=console, transient=False) as bar:
        tasks: dict[str, object] = {}

        def update(done: int, total: int, what: str) -> None:
            if what not in tasks:
                label = description if not tasks else f"{description}: writing"
                tasks[what] = bar.add_task(label, total=total, what=what)
            bar.update(tasks[what], completed=done, total=total)  # type: ignore[arg-type]

        yield update


def interrupted(exc: KeyboardInterrupt, command: Sequence[str]) -> int:
    """Prints the one line after Ctrl-C: what the study folder holds and the command that
    finishes it (``command`` plus ``--resume``); returns :data:`INTERRUPTED`."""
    manifest = getattr(exc, "manifest", None)
    if manifest is None:
        print("servohex: interrupted", file=sys.stderr)
        return INTERRUPTED
    again = " ".join(shlex.quote(str(a)) for a in [*command, "--resume"])
    print(
        f"servohex: interrupted: {manifest.saved} of {manifest.planned} runs saved in {manifest.folder} "
        f"(incomplete, see {manifest.path.name}); to finish: {again}",
        file=sys.stderr,
    )
    return INTERRUPTED
