"""Where a study's runs execute.

- :class:`Local` (the default): batches of :func:`servohex.simulate_many` on this machine's
  cores (the core's threads, the GIL released); no service needed.
- :class:`Dask`: one task per run on a Dask distributed cluster: ``local`` or ``local:N``
  starts a :class:`distributed.LocalCluster` of N single-threaded worker processes (default
  one per core), ``tcp://HOST:PORT`` connects to a running scheduler, and a
  :class:`distributed.Client` is used as given. Workers receive the runs as plain data
  (:meth:`~servohex.study.runs.RunEntry.to_dict`: configuration TOML, names, numbers) and build
  them; every worker needs servohex installed. Outcomes come back as they finish. A task whose
  worker dies is run again by the scheduler on another worker; a run whose workers keep dying
  is left out (``lost``) and runs again when the study is resumed.

Both call ``on_outcome`` in the process that runs the study, once per finished run, as soon as
it is finished; the study writes it to the catalogue there and then.
"""

from __future__ import annotations

import abc
import importlib
import os
import uuid
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from .. import _core
from .runs import Outcome, execute

__all__ = ["Dask", "Executor", "Local", "executor"]

OnOutcome = Callable[[Outcome], None]


class Executor(abc.ABC):
    """What runs a study's entries (see the module documentation)."""

    @property
    @abc.abstractmethod
    def parallelism(self) -> int:
        """Runs that execute at the same time."""

    @abc.abstractmethod
    def run(self, entries: Sequence[Mapping[str, Any]], metrics: Sequence[str], keep: str, decimation: int, on_outcome: OnOutcome) -> list[str]:
        """Runs ``entries``, calling ``on_outcome`` as each finishes; returns the run ids that
        were lost (their workers died too often)."""

    @abc.abstractmethod
    def close(self) -> None:
        """Releases what the executor started (a local Dask cluster)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Local(Executor):
    """:func:`servohex.simulate_many` in batches of ``batch`` runs (default: one per core)."""

    def __init__(self, batch: int | None = None) -> None:
        if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int) or batch < 1):
            raise _core.ArgumentError(f"argument: batch = {batch!r}: expected an integer >= 1")
        self.batch = batch or os.cpu_count() or 1

    @property
    def parallelism(self) -> int:
        return self.batch

    def run(self, entries: Sequence[Mapping[str, Any]], metrics: Sequence[str], keep: str, decimation: int, on_outcome: OnOutcome) -> list[str]:
        for start in range(0, len(entries), self.batch):
            try:
                outcomes = execute(entries[start : start + self.batch], metrics, keep, decimation)
            except KeyboardInterrupt as exc:
                for outcome in getattr(exc, "outcomes", []):
                    on_outcome(outcome)
                raise
            for outcome in outcomes:
                on_outcome(outcome)
        return []

    def close(self) -> None:
        """Nothing to release: the runs used this process's threads."""
        return None

    def __repr__(self) -> str:
        return f"Local(batch={self.batch})"


def _execute_one(entry: Mapping[str, Any], metrics: Sequence[str], keep: str, decimation: int) -> Outcome:
    # the task a Dask worker runs: one entry on the worker's own cores
    return execute([entry], metrics, keep, decimation)[0]


def _distributed() -> Any:
    # the module, untyped: dask distributed ships no complete annotations
    try:
        return importlib.import_module("distributed")
    except ImportError:
        raise _core.ArgumentError("argument: --cluster needs dask distributed: pip install 'servohex[study]'") from None


class Dask(Executor):
    """One task per run on a Dask distributed cluster (see the module documentation)."""

    def __init__(self, cluster: Any) -> None:
        distributed = _distributed()
        self._cluster: Any = None
        self.client: Any
        if isinstance(cluster, distributed.Client):
            self.client = cluster
            self._own_client = False
            return
        text = str(cluster)
        if text == "local" or text.startswith("local:"):
            count = text.partition(":")[2] or str(os.cpu_count() or 1)
            if not count.isdigit() or not 1 <= int(count) <= 1024:
                raise _core.ArgumentError(f"argument: cluster {text!r}: expected local or local:N with N workers, 1 to 1024")
            self._cluster = distributed.LocalCluster(n_workers=int(count), threads_per_worker=1, processes=True, dashboard_address=None)
            self.client = distributed.Client(self._cluster)
        elif text.startswith(("tcp://", "tls://")):
            try:
                self.client = distributed.Client(text, timeout="10s")
            except OSError as exc:
                raise _core.ArgumentError(f"argument: cluster {text!r}: cannot reach the scheduler ({exc})") from None
        else:
            raise _core.ArgumentError(f"argument: cluster {text!r}: expected local, local:N or tcp://HOST:PORT")
        self._own_client = True

    @property
    def parallelism(self) -> int:
        return max(1, int(sum(self.client.nthreads().values())))

    def run(self, entries: Sequence[Mapping[str, Any]], metrics: Sequence[str], keep: str, decimation: int, on_outcome: OnOutcome) -> list[str]:
        distributed = _distributed()
        tag = uuid.uuid4().hex[:8]
        futures = {
            self.client.submit(_execute_one, dict(e), list(metrics), keep, decimation, key=f"servohex-{e['run_id']}-{tag}", pure=False): e["run_id"]
            for e in entries
        }
        lost = []
        try:
            for future in distributed.as_completed(futures):
                try:
                    outcome = future.result()
                except distributed.KilledWorker:
                    lost.append(futures[future])
                    continue
                on_outcome(outcome)
        finally:
            for future in futures:
                future.cancel()
        return lost

    def close(self) -> None:
        if self._own_client:
            self.client.close()
        if self._cluster is not None:
            self._cluster.close()

    def __repr__(self) -> str:
        return f"Dask({self.client.scheduler.address if self.client.scheduler else '?'})"


def executor(cluster: Any = None, *, batch: int | None = None) -> Executor:
    """:class:`Local` without ``cluster``, ``cluster`` itself if it is an :class:`Executor`,
    else :class:`Dask` on it."""
    if isinstance(cluster, Executor):
        return cluster
    return Local(batch) if cluster is None else Dask(cluster)
