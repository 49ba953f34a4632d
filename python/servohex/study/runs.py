"""The runs of a study as plain data, and how a worker executes them.

:func:`plan` turns a spec into :class:`RunEntry` items: each holds its configuration as TOML
text and the names and numbers of its :func:`servohex.simulate` call, nothing built, so that
an entry travels to a worker process or another machine as it is (a dict of JSON types,
:meth:`RunEntry.to_dict`) and the worker builds the run there. Each entry's ``run_id`` is its
position in the plan and a digest of what it runs: the same spec plans the same ids, and a
catalogue row whose id is not planned belongs to another study.

:func:`execute` runs a batch of entries on the cores of the process that calls it
(:func:`servohex.simulate_many`, the GIL released) and returns one catalogue row per entry,
with the metrics the spec asks for, status, error, timings and versions, and the full
:class:`servohex.Result` where the spec keeps it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import socket
import time
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np

from .. import _core, signals as _signals
from ..config import Config, load
from ..result import Result
from ..simulation import _plain, _versions, simulate, simulate_many
from . import designs
from .metrics import column, compute
from .spec import Spec, SpecError

__all__ = ["Outcome", "RunEntry", "entry", "execute", "plan"]


@dataclasses.dataclass(frozen=True)
class RunEntry:
    """One planned run, as plain data."""

    index: int
    run_id: str
    """``<index>-<digest>``: unique in the study, and the file name of its catalogue row."""
    factors: Mapping[str, Any]
    """The factor values of this run (as the design drew them; a relative factor's value is
    the factor, not the product)."""
    config_toml: str
    plant: str | None
    controller: str | None
    signal: str
    signal_params: Mapping[str, Any]
    t_end: float | None
    options: Mapping[str, Any]
    design_toml: str | None = None
    """The configuration the named controller is designed on, where it is not ``config_toml``
    (a model error: :func:`servohex.simulate`'s ``design``)."""

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self) | {"factors": dict(self.factors), "signal_params": dict(self.signal_params), "options": dict(self.options)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunEntry:
        return cls(**dict(data))

    def arguments(self) -> dict[str, Any]:
        """The :func:`servohex.simulate` arguments (the config and signal built here)."""
        config = Config.from_toml(self.config_toml)
        signal = getattr(_signals, self.signal)(home=config, **self.signal_params)
        args: dict[str, Any] = {"config": config, "signal": signal, **self.options}
        if self.design_toml is not None:
            args["design"] = Config.from_toml(self.design_toml)
        for key in ("plant", "controller", "t_end"):
            if getattr(self, key) is not None:
                args[key] = getattr(self, key)
        return args


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What a worker hands back for one entry: the catalogue row, and the result where kept."""

    row: dict[str, Any]
    result: Result | None


def plan(spec: Spec, base: Config | None = None) -> list[RunEntry]:
    """Every run of ``spec``, in run order, each configuration validated.

    Raises:
        SpecError: a run whose configuration the core rejects (naming the run, its factor
            values and the field).
    """
    config = base if base is not None else load(spec.base)
    tree = config.to_dict()
    entries = []
    for index, point in enumerate(designs.points(spec)):
        overrides: dict[str, Any] = {}
        modelled: dict[str, Any] = {}  # the overrides the controllers' design follows
        names = {"plant": spec.plant, "controller": spec.controller, "signal": spec.signal}
        params = dict(spec.signal_params)
        for f in spec.factors:
            value = point[f.key]
            if f.kind in names:
                names[f.kind] = value
            elif f.kind == "signal_param":
                params[f.key.removeprefix("signal.")] = value
            else:
                base_value = _at(tree, f.key)
                new = _times(base_value, value) if f.relative else value
                moved = {f.key: new}
                for key in f.scaled:
                    moved[key] = _times(_at(tree, key), float(value) if f.relative else float(value) / float(base_value))
                overrides.update(moved)
                if not (f.model_error or spec.designed_on == "base"):
                    modelled.update(moved)
        try:
            run_config = config.replace(overrides) if overrides else config
            design = None if modelled == overrides else config.replace(modelled) if modelled else config
        except _core.ConfigError as exc:
            err = SpecError(f"study spec: run {index} ({_shown(point)}): {exc}")
            err.field, err.value = getattr(exc, "field", "config"), getattr(exc, "value", "")
            raise err from None
        entries.append(
            entry(
                index,
                point,
                run_config,
                plant=names["plant"],
                controller=names["controller"],
                signal=str(names["signal"]),
                signal_params=params,
                t_end=spec.t_end,
                options=spec.options,
                design=design,
            )
        )
    return entries


def entry(
    index: int,
    factors: Mapping[str, Any],
    config: Config,
    *,
    plant: str | None,
    controller: str | None,
    signal: str,
    signal_params: Mapping[str, Any],
    t_end: float | None,
    options: Mapping[str, Any],
    design: Config | None = None,
) -> RunEntry:
    """The entry of run ``index`` with the factor values ``factors`` on ``config`` (its
    controller designed on ``design`` where given); its id digests everything the run depends
    on."""
    toml = config.to_toml()
    design_toml = None if design is None else design.to_toml()
    described = {
        "config": hashlib.sha256(toml.encode("utf-8")).hexdigest(),
        "plant": plant,
        "controller": controller,
        "signal": signal,
        "signal_params": dict(signal_params),
        "t_end": t_end,
        "options": dict(options),
    }
    if design_toml is not None:
        described["design"] = hashlib.sha256(design_toml.encode("utf-8")).hexdigest()
    digest = hashlib.sha256(json.dumps(_plain(described), sort_keys=True).encode("utf-8")).hexdigest()[:12]
    return RunEntry(
        index=index,
        run_id=f"{index:06d}-{digest}",
        factors=_plain(dict(factors)),
        config_toml=toml,
        plant=plant,
        controller=controller,
        signal=signal,
        signal_params=_plain(dict(signal_params)),
        t_end=t_end,
        options=_plain(dict(options)),
        design_toml=design_toml,
    )


def _at(tree: Mapping[str, Any], key: str) -> Any:
    node: Any = tree
    for part in key.split("."):
        node = node[part]
    return node


def _times(value: Any, factor: float) -> Any:
    if isinstance(value, list):
        return (np.asarray(value, dtype=np.float64) * float(factor)).tolist()
    return float(value) * float(factor)


def _shown(point: Mapping[str, Any]) -> str:
    return ", ".join(f"{k} = {v!r}" for k, v in point.items())


def execute(entries: Sequence[Mapping[str, Any]], metrics: Sequence[str], keep: str = "metrics", decimation: int = 1) -> list[Outcome]:
    """Runs ``entries`` (dicts of :meth:`RunEntry.to_dict`) in parallel on this process's
    cores and returns their outcomes in order. A run that stops early, or whose arguments the
    core rejects (a controller its configuration cannot host), is a row with status
    ``"failed"`` or ``"error"`` and its message; nothing is raised but Ctrl-C, whose
    ``KeyboardInterrupt`` carries the ``outcomes`` of the runs that had finished.
    """
    planned = [RunEntry.from_dict(e) for e in entries]
    started = time.time()
    built: list[dict[str, Any] | BaseException] = []
    for entry in planned:
        try:
            built.append(entry.arguments())
        except _core.ServohexError as exc:
            built.append(exc)
    runnable = [b for b in built if isinstance(b, dict)]
    results: Iterator[Result | BaseException]
    try:
        results = iter(simulate_many(runnable, raise_on_error=False))
    except KeyboardInterrupt as exc:
        # Ctrl-C: hand back the runs the core had finished, for the caller to keep
        done = iter(getattr(exc, "results", None) or [])
        ran = [(e, next(done, None)) for e, b in zip(planned, built, strict=True) if isinstance(b, dict)]
        exc.outcomes = [_outcome(e, r, metrics, keep, decimation, started) for e, r in ran if r is not None and r.status != "interrupted"]  # type: ignore[attr-defined]
        raise
    except (_core.ArgumentError, _core.ConfigError):
        # one bad run in the batch: describe each alone to find it, run the others
        results = iter([_alone(b) for b in runnable])
    out = []
    for entry, b in zip(planned, built, strict=True):
        outcome = next(results) if isinstance(b, dict) else b
        out.append(_outcome(entry, outcome, metrics, keep, decimation, started))
    return out


def _alone(arguments: dict[str, Any]) -> Result | BaseException:
    try:
        return simulate(**arguments, raise_on_error=False)
    except (_core.ArgumentError, _core.ConfigError) as exc:
        return exc


def _outcome(entry: RunEntry, outcome: Result | BaseException, metrics: Sequence[str], keep: str, decimation: int, started: float) -> Outcome:
    row: dict[str, Any] = {"run_id": entry.run_id, "index": entry.index}
    row.update({key: _cell(value) for key, value in entry.factors.items()})
    row.update({"plant": entry.plant or "", "controller": entry.controller or "", "signal": entry.signal})
    if isinstance(outcome, BaseException):
        row.update({"status": "error", "error": str(outcome), "t_reached": math.nan, "substeps": math.nan, "run_time": math.nan})
        row.update({column(m): math.nan for m in metrics})
        result = None
    else:
        result = outcome
        row.update({"plant": result.plant, "controller": result.controller})
        # the RK4 substeps the run took: a config's step_check may raise them run by run
        substeps = result.options.get("substeps")
        row.update({"status": result.status, "error": result.error or "", "t_reached": result.t_reached})
        row.update({"substeps": math.nan if substeps is None else float(substeps), "run_time": result.wall_time})
        row.update({column(m): v for m, v in compute(result, metrics).items()})
    versions = _versions()
    row.update(
        {
            "started": started,
            "finished": time.time(),
            "worker": f"{socket.gethostname()}:{os.getpid()}",
            "servohex": versions["servohex"],
            "numpy": versions["numpy"],
            "python": versions["python"],
        }
    )
    kept = result if keep == "results" and result is not None else None
    if kept is not None and decimation > 1:
        kept = _decimated(kept, decimation)
    return Outcome(row, kept)


def _cell(value: Any) -> Any:
    # a catalogue cell: numbers as floats, names as text, anything else as JSON text
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, float)):
        return float(value)
    return json.dumps(value)


def _decimated(result: Result, k: int) -> Result:
    arrays = {f.name: getattr(result, f.name)[::k] for f in dataclasses.fields(result) if isinstance(getattr(result, f.name), np.ndarray)}
    return dataclasses.replace(result, **arrays, options={**result.options, "decimation": int(result.options["decimation"]) * k})
