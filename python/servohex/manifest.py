"""The record of a study folder: what a study (``compare``, ``reproduce``) was asked to do,
which of its runs are finished and saved, and whether it is complete.

A study writes ``manifest.json`` into its folder when it starts (state ``"incomplete"``),
saves each run's result to ``results/`` as soon as the run is finished and lists it in the
manifest, records the figures and tables it writes, and sets the state to ``"complete"``
only when everything is written. Every file goes through :func:`servohex.files.atomic`,
so an interrupted or killed study leaves finished files and a manifest that says what is
missing. ``resume=True`` loads the finished runs and runs only the rest; it refuses a
folder whose study was started with other arguments.

>>> from servohex import reproduce
>>> study = reproduce.hahn2005("out/hahn", signals=["circle"], controllers=["PD", "MS"])  # Ctrl-C ...
>>> study = reproduce.hahn2005("out/hahn", signals=["circle"], controllers=["PD", "MS"], resume=True)
"""

from __future__ import annotations

import concurrent.futures
import datetime
import hashlib
import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import _core, files
from .config import Config, load
from .result import Result
from .signals import Signal
from .simulation import _plain

if TYPE_CHECKING:
    from .compare import Case

__all__ = ["FORMAT", "NAME", "RESULTS", "Manifest", "config_digest", "file_name", "result_file", "signal_spec", "wait_for"]

NAME = "manifest.json"
"""File name of the manifest in a study folder."""
FORMAT = "servohex.study/1"
"""Format tag of the manifest."""
RESULTS = "results"
"""Subfolder of the run results."""


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def config_digest(config: Config) -> str:
    """SHA-256 (hex) of the TOML of ``config``: two configurations with equal digests are
    the same parameter set."""
    return hashlib.sha256(config.to_toml().encode("utf-8")).hexdigest()


def file_name(text: str) -> str:
    """``text`` with every character that is not a letter, digit, ``-``, ``_`` or ``.``
    replaced by ``_`` (labels such as ``"FL-RMNP poles x1.5"`` as file names)."""
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in text)


def result_file(signal: str, label: str) -> str:
    """Where a study keeps the result of run (``signal``, ``label``), relative to its folder:
    ``results/<signal>__<label>.parquet``."""
    return f"{RESULTS}/{file_name(signal)}__{file_name(label)}.parquet"


def signal_spec(signal: Signal) -> dict[str, Any]:
    """What decides a command input, as JSON types: ``kind``, ``duration`` (s), ``params``
    (as a :class:`~servohex.Result` records them)."""
    spec: dict[str, Any] = _plain({"kind": signal.kind, "duration": signal.duration, "params": signal.params})
    return spec


class Manifest:
    """The manifest of one study folder (see the module documentation). Create it with
    :meth:`open`."""

    def __init__(self, folder: Path, data: dict[str, Any], notes: list[str]) -> None:
        self.folder = folder
        """The study folder."""
        self.notes = notes
        """What opening found, in words (runs loaded from disk, files run again)."""
        self._data = data

    # --- opening -----------------------------------------------------------------------

    @classmethod
    def open(cls, folder: str | os.PathLike[str], *, study: str, arguments: Mapping[str, Any], config: Config, planned: int, resume: bool = False) -> Manifest:
        """The manifest of ``study`` with ``arguments`` (JSON-able, everything that decides
        the runs) on ``config`` in ``folder``, ``planned`` runs in all.

        Without ``resume`` a new study starts: the files a finished earlier study listed are
        removed, a fresh manifest written. With ``resume`` the existing manifest is taken
        up.

        Raises:
            ArgumentError: without ``resume``, the folder holds an incomplete study (resume
                it or remove the folder); with ``resume``, the folder has no manifest, or
                its study or arguments differ (both values named).
            FileError: the manifest is not a readable servohex study manifest.
        """
        folder = Path(folder)
        path = folder / NAME
        wanted = {"study": study, "arguments": _plain(dict(arguments)), "config": {"name": config.name, "sha256": config_digest(config)}}
        old = cls._read(path) if path.exists() else None
        if resume:
            if old is None:
                raise _core.ArgumentError(f"argument: resume: {folder} has no {NAME}, so there is no study to resume; start it without resume")
            differences = _differences(old, wanted)
            if differences:
                raise _core.ArgumentError(
                    f"argument: resume: the {old['study']} study in {folder} was started with other arguments: {'; '.join(differences)}; "
                    "repeat the original arguments, or start the new study in another folder"
                )
            old["planned"] = planned
            manifest = cls(folder, old, [])
        else:
            if old is not None and old["state"] != "complete":
                done = len(old["runs"])
                raise _core.ArgumentError(
                    f"argument: {folder} holds an incomplete {old['study']} study ({done} of {old['planned']} runs saved); "
                    "resume it (--resume, resume=True), or remove the folder to start over"
                )
            if old is not None:
                for name in [r["file"] for r in old["runs"]] + list(old["files"]):
                    (folder / name).unlink(missing_ok=True)
            data = {
                "format": FORMAT,
                **wanted,
                "state": "incomplete",
                "planned": planned,
                "runs": [],
                "files": [],
                "versions": {"servohex": _core.__version__},
                "started": _now(),
                "updated": _now(),
            }
            manifest = cls(folder, data, [])
        (folder / RESULTS).mkdir(parents=True, exist_ok=True)
        manifest._data["state"] = "incomplete"
        manifest._write()
        return manifest

    @staticmethod
    def _read(path: Path) -> dict[str, Any]:
        try:
            data = json.loads(path.read_bytes().decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise files.error(path, f"not a study manifest: not JSON text ({exc})") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            found = data.get("format") if isinstance(data, dict) else type(data).__name__
            raise files.error(path, f"not a study manifest of this version (format {found!r}, expected {FORMAT!r})")
        kinds = {"study": str, "arguments": dict, "config": dict, "state": str, "planned": int, "runs": list, "files": list}
        for key, kind in kinds.items():
            if not isinstance(data.get(key), kind):
                raise files.error(path, f"manifest entry {key!r} = {data.get(key)!r}: expected a JSON {kind.__name__}")
        if data["state"] not in ("incomplete", "complete"):
            raise files.error(path, f"manifest state {data['state']!r}: expected 'incomplete' or 'complete'")
        for run in data["runs"]:
            if not (isinstance(run, dict) and all(isinstance(run.get(k), str) for k in ("signal", "label", "file", "status"))):
                raise files.error(path, f"manifest run {run!r}: expected signal, label, file and status")
            if Path(run["file"]).is_absolute() or ".." in Path(run["file"]).parts:
                raise files.error(path, f"manifest run file {run['file']!r}: expected a path inside the study folder")
        if not all(isinstance(f, str) and not Path(f).is_absolute() and ".." not in Path(f).parts for f in data["files"]):
            raise files.error(path, "manifest files: expected paths inside the study folder")
        return data

    # --- runs ----------------------------------------------------------------------------

    @property
    def path(self) -> Path:
        """Path of ``manifest.json``."""
        return self.folder / NAME

    @property
    def saved(self) -> int:
        """Finished runs saved in the folder."""
        return len(self._data["runs"])

    @property
    def planned(self) -> int:
        """Runs of the study in all."""
        return int(self._data["planned"])

    @property
    def complete(self) -> bool:
        """Whether the study is complete (every run saved, every file written)."""
        return bool(self._data["state"] == "complete")

    def finished(self, cases: Sequence[Case]) -> dict[tuple[str, str], Result]:
        """The saved results of ``cases``, loaded from the folder, keyed by (signal, label).
        A run the manifest lists whose file is gone is dropped from the manifest (it runs
        again, with a note).

        Raises:
            FileError: a saved result does not load, or is not the run of its case (its
                configuration, signal, plant or controller differ).
        """
        wanted = {(c.signal, c.label): c for c in cases}
        out: dict[tuple[str, str], Result] = {}
        kept = []
        for run in self._data["runs"]:
            key = (run["signal"], run["label"])
            path = self.folder / run["file"]
            if key not in wanted:
                raise files.error(self.path, f"lists the run {key} that is not part of this study")
            if not path.is_file():
                self.notes.append(f"{run['file']} was listed as finished but is missing: it runs again")
                continue
            try:
                result = Result.load(path)
            except _core.FileError as exc:
                raise files.error(path, f"{str(exc).removeprefix(f'file {path}: ')}; remove it and resume to run it again") from None
            difference = _mismatch(result, wanted[key])
            if difference:
                raise files.error(path, f"is not the run {key} of this study ({difference}); remove it and resume to run it again")
            out[key] = result
            kept.append(run)
        if len(kept) != len(self._data["runs"]):
            self._data["runs"] = kept
            self._write()
        if out:
            self.notes.append(f"resumed: {len(out)} of {self.planned} runs loaded from {self.folder / RESULTS}")
        return out

    def record(self, finished: Sequence[tuple[Case, Result]]) -> list[Path]:
        """Saves the ``finished`` results of a batch to ``results/<signal>__<label>.parquet``,
        all at once (a thread each: writing Parquet and syncing the file release the GIL),
        then lists the saved ones in the manifest (written once); returns their paths.

        A Ctrl-C while they are written lets them finish, lists them, then raises; a second
        one stops at once, listing those already written. A save that fails (a full disk, a
        result of the wrong shape) fails the batch once the others are written and listed.
        """
        name = {(c.signal, c.label): result_file(c.signal, c.label) for c, _ in finished}
        saved: list[tuple[Case, Result]] = []
        interrupt: KeyboardInterrupt | None = None
        failure: BaseException | None = None
        stopped = False
        pool = concurrent.futures.ThreadPoolExecutor(max_workers=max(1, len(finished)))
        try:
            todo = list(finished)
            while todo:
                futures = [(pool.submit(result.save, self.folder / name[(case.signal, case.label)]), (case, result)) for case, result in todo]
                todo = []
                for future, pair in futures:
                    try:
                        interrupt = wait_for(future, interrupt)
                    except KeyboardInterrupt:
                        stopped = True
                        raise
                    error = future.exception()
                    if error is None:
                        saved.append(pair)
                    elif isinstance(error, KeyboardInterrupt):
                        # the save itself was stopped (a Ctrl-C reaches only this thread, so
                        # only a save run here could be): once is written again, twice stops
                        stopped = interrupt is not None
                        if stopped:
                            raise error
                        interrupt = error
                        todo.append(pair)
                    elif failure is None:
                        failure = error
        finally:
            pool.shutdown(wait=not stopped, cancel_futures=stopped)
            if saved:
                done = {(case.signal, case.label) for case, _ in saved}
                runs = [r for r in self._data["runs"] if (r["signal"], r["label"]) not in done]
                runs += [{"signal": c.signal, "label": c.label, "file": name[(c.signal, c.label)], "status": r.status} for c, r in saved]
                self._data["runs"] = runs
                self._write()
        if interrupt is not None:
            raise interrupt
        if failure is not None:
            raise failure
        return [self.folder / name[(case.signal, case.label)] for case, _ in saved]

    def result_path(self, key: tuple[str, str]) -> Path:
        """Where the result of run ``key`` = (signal, label) is saved.

        Raises:
            KeyError: the run is not saved.
        """
        for run in self._data["runs"]:
            if (run["signal"], run["label"]) == key:
                path: Path = self.folder / run["file"]
                return path
        raise KeyError(key)

    # --- the rest of the study ------------------------------------------------------------

    def wrote(self, paths: Iterable[str | os.PathLike[str]]) -> None:
        """Lists files (figures, tables) the study wrote in the folder."""
        names = list(self._data["files"])
        for p in paths:
            name = Path(p).resolve().relative_to(self.folder.resolve()).as_posix()
            if name not in names:
                names.append(name)
        self._data["files"] = names
        self._write()

    def finish(self) -> None:
        """Marks the study complete: call when every run is saved and every file written."""
        self._data["state"] = "complete"
        self._write()

    def interrupted(self, exc: KeyboardInterrupt) -> KeyboardInterrupt:
        """``exc`` with this manifest attached (``exc.manifest``) and a note saying what is
        saved, for the caller to re-raise."""
        exc.manifest = self  # type: ignore[attr-defined]
        exc.add_note(f"{self.saved} of {self.planned} runs saved in {self.folder}; resume=True finishes the rest")
        return exc

    def _write(self) -> None:
        self._data["updated"] = _now()
        files.write_json(self.path, self._data)


def wait_for(future: concurrent.futures.Future[Any], interrupt: KeyboardInterrupt | None) -> KeyboardInterrupt | None:
    """Waits until ``future`` is done and returns the Ctrl-C that came meanwhile (to be raised
    once the work is done; else ``interrupt``); a second one, with ``interrupt`` already
    set, is raised at once."""
    while not future.done():
        try:
            concurrent.futures.wait([future])
        except KeyboardInterrupt as exc:
            if interrupt is not None:
                raise
            interrupt = exc
    return interrupt


def _differences(old: Mapping[str, Any], wanted: Mapping[str, Any]) -> list[str]:
    out = []
    if old["study"] != wanted["study"]:
        out.append(f"study {old['study']!r} there, {wanted['study']!r} now")
    if old["config"].get("sha256") != wanted["config"]["sha256"]:
        out.append(
            f"configuration {old['config'].get('name')!r} (SHA-256 {str(old['config'].get('sha256'))[:12]}...) there, "
            f"{wanted['config']['name']!r} ({wanted['config']['sha256'][:12]}...) now"
        )
    a, b = old["arguments"], wanted["arguments"]
    out.extend(f"{key} {a.get(key)!r} there, {b.get(key)!r} now" for key in dict.fromkeys([*a, *b]) if a.get(key) != b.get(key))
    return out


def _mismatch(result: Result, case: Case) -> str | None:
    """What differs between a saved result and the run ``case`` describes, or None."""
    args = case.arguments
    config = args["config"] if isinstance(args["config"], Config) else load(args["config"])
    for key in ("controller", "plant"):
        # a controller object of your own is known by its case's label
        wanted = args.get(key) if key == "plant" or isinstance(args.get(key), str) or args.get(key) is None else case.label
        if wanted is not None and str(getattr(result, key)).upper() != str(wanted).upper():
            return f"{key} {getattr(result, key)}, expected {wanted}"
    if hashlib.sha256(result.config_toml.encode("utf-8")).hexdigest() != config_digest(config):
        return "another configuration"
    saved = {k: result.signal.get(k) for k in ("kind", "duration", "params")}
    wanted = signal_spec(args["signal"])
    if saved != wanted:
        return f"signal {saved}, expected {wanted}"
    return None
