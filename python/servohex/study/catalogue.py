"""The catalogue of a study folder: one Parquet dataset with one row per finished run.

A study folder holds::

    study.json                   what the study is (its spec as plain data), and its version
    catalogue/<run_id>.parquet   one file per finished run: its row (factors, metrics, status,
                                 error, timings, versions), written atomically when it finishes
    results/<run_id>.parquet     the full result of the run, where the spec keeps results

The folder ``catalogue/`` is the dataset: ``pyarrow.dataset``, DuckDB's ``read_parquet`` and
polars read it whole. A file per run makes each row durable the moment its run is finished:
a study that is interrupted, or whose worker dies, leaves every finished row and no partial
one, and running it again runs only the runs without a row. A finished study of many runs is
compacted (:meth:`Catalogue.compact`): its row files become one ``part-<n>.parquet`` file
(written before the row files go, so a crash in between leaves rows twice, never none; a
run's row is read once, a row file's before a part's). :meth:`Catalogue.query` runs SQL
on the rows with DuckDB, the table named ``runs``:

>>> from servohex.study import Catalogue
>>> cat = Catalogue("out/study")  # a folder written by servohex.study.run
>>> cat.query("SELECT controller, avg(q_x) AS q_x FROM runs GROUP BY controller")  # doctest: +SKIP
"""

from __future__ import annotations

import datetime
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .. import _core, files
from .runs import Outcome

__all__ = ["FORMAT", "NAME", "ROWS", "Catalogue"]

NAME = "study.json"
"""What the study is, in its folder."""
ROWS = "catalogue"
"""The Parquet dataset of the rows."""
RESULTS = "results"
"""Full results, where kept."""
FORMAT = "servohex.catalogue/1"
PART = "part-"
"""Name prefix of a compacted file of many rows."""
COMPACT_FILES = 100
"""A study that finishes with at least this many row files is compacted."""


class Catalogue:
    """The catalogue of the study folder ``folder`` (see the module documentation)."""

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        self.folder = Path(folder)

    @property
    def rows_folder(self) -> Path:
        return self.folder / ROWS

    # --- the study it belongs to ---------------------------------------------------------

    def describe(self) -> dict[str, Any]:
        """The contents of ``study.json``.

        Raises:
            FileError: the folder holds no study, or a file that is not one.
        """
        path = self.folder / NAME
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise files.error(path, "no such file: the folder holds no study (servohex study run SPEC --out DIR writes one)") from None
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise files.error(path, f"not a study description ({exc})") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise files.error(
                path, f"not a study description of this version (format {data.get('format') if isinstance(data, dict) else None!r}, expected {FORMAT!r})"
            )
        return data

    def open(self, kind: str, spec: Mapping[str, Any], planned: int) -> None:
        """Starts the study in its folder, or takes up the one there if it is the same.

        Raises:
            ArgumentError: the folder holds another study (the first differing field named).
        """
        wanted = json.loads(json.dumps(dict(spec)))
        if (self.folder / NAME).exists():
            old = self.describe()
            if old.get("kind") != kind or old.get("spec") != wanted:
                difference = _first_difference(old.get("spec", {}), wanted) if old.get("kind") == kind else f"a {old.get('kind')} there, a {kind} now"
                raise _core.ArgumentError(
                    f"argument: {self.folder} holds another study ({difference}); run the same spec to resume it, or choose another --out"
                )
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        data = {
            "format": FORMAT,
            "kind": kind,
            "spec": wanted,
            "planned": planned,
            "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "servohex": _core.__version__,
        }
        files.write_json(self.folder / NAME, data)

    # --- rows ------------------------------------------------------------------------------

    def row_files(self) -> list[Path]:
        """The files of one row each (not yet compacted)."""
        return sorted(p for p in self.rows_folder.glob("[0-9]*.parquet") if not files.is_temporary(p)) if self.rows_folder.is_dir() else []

    def parts(self) -> list[Path]:
        """The compacted files of many rows."""
        return sorted(p for p in self.rows_folder.glob(f"{PART}*.parquet") if not files.is_temporary(p)) if self.rows_folder.is_dir() else []

    def done(self) -> set[str]:
        """Run ids that have a row (finished: completed, failed or rejected)."""
        import pyarrow.parquet as pq

        ids = {p.stem for p in self.row_files()}
        for part in self.parts():
            ids.update(str(v) for v in pq.read_table(part, columns=["run_id"]).column("run_id").to_pylist())
        return ids

    def compact(self) -> Path | None:
        """Merges every row file (and earlier parts) into one new part file, then removes
        them; returns the part's path, or None when there is nothing to merge. The rows read
        back the same."""
        import pyarrow.parquet as pq

        singles, parts = self.row_files(), self.parts()
        if len(singles) + len(parts) < 2:
            return None
        table = self.table()
        number = 1 + max((int(p.stem.removeprefix(PART)) for p in parts if p.stem.removeprefix(PART).isdigit()), default=0)
        path = self.rows_folder / f"{PART}{number:06d}.parquet"
        with files.atomic(path) as f:
            pq.write_table(table, f)
        for old in singles + parts:
            old.unlink(missing_ok=True)
        return path

    def record(self, outcome: Outcome) -> Path:
        """Writes the row (and the result, where kept) of a finished run, atomically; returns
        the row's path. A run recorded twice (a task a dying worker had finished) keeps one
        row, the last."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        run_id = str(outcome.row["run_id"])
        if outcome.result is not None:
            (self.folder / RESULTS).mkdir(parents=True, exist_ok=True)
            outcome.result.save(self.folder / RESULTS / f"{run_id}.parquet")
        self.rows_folder.mkdir(parents=True, exist_ok=True)
        path = self.rows_folder / f"{run_id}.parquet"
        with files.atomic(path) as f:
            pq.write_table(pa.Table.from_pylist([outcome.row]), f)
        return path

    def table(self) -> Any:
        """Every row as one ``pyarrow.Table`` (columns unified over the files), in run order,
        each run once."""
        import pyarrow as pa
        import pyarrow.compute as pc
        import pyarrow.parquet as pq

        # parts first: a run's row file, where it also has one, is the later record and wins
        tables = [pq.read_table(p) for p in [*self.parts(), *self.row_files()]]
        if not tables:
            return pa.table({})
        table = pa.concat_tables(tables, promote_options="permissive")
        ids = table.column("run_id").to_pylist()
        last = {run_id: k for k, run_id in enumerate(ids)}
        if len(last) < len(ids):
            table = table.take(sorted(last.values()))
        return table.take(pc.sort_indices(table, [("index", "ascending")])) if "index" in table.column_names else table

    def rows(self) -> list[dict[str, Any]]:
        """Every row as a dict, in run order."""
        rows: list[dict[str, Any]] = self.table().to_pylist()
        return rows

    def query(self, sql: str) -> tuple[list[str], list[tuple[Any, ...]]]:
        """Runs ``sql`` with DuckDB on the rows (the table ``runs``); returns the column names
        and the rows of its answer.

        Raises:
            ArgumentError: the SQL does not run (DuckDB's message), or duckdb is missing.
        """
        try:
            import duckdb
        except ImportError:
            raise _core.ArgumentError("argument: study query needs duckdb: pip install 'servohex[study]'") from None
        con = duckdb.connect()
        try:
            globs = [(f"{PART}*.parquet", self.parts()), ("[0-9]*.parquet", self.row_files())]
            sources = [str(self.rows_folder / pattern).replace("'", "''") for pattern, found in globs if found]
            if sources:
                listed = ", ".join(f"'{p}'" for p in sources)
                # each run once: its row file before a part that also holds it
                con.execute(
                    f"CREATE VIEW runs AS SELECT * EXCLUDE (filename) FROM read_parquet([{listed}], union_by_name = true, filename = true) "
                    f"QUALIFY row_number() OVER (PARTITION BY run_id ORDER BY position('{PART}' IN filename) > 0) = 1"
                )
            else:
                con.execute("CREATE VIEW runs AS SELECT NULL AS run_id WHERE false")
            try:
                cursor = con.execute(sql)
            except duckdb.Error as exc:
                raise _core.ArgumentError(f"argument: query: {exc}") from None
            names = [d[0] for d in cursor.description or []]
            return names, [tuple(r) for r in cursor.fetchall()]
        finally:
            con.close()


def _first_difference(old: Mapping[str, Any], new: Mapping[str, Any]) -> str:
    for key in dict.fromkeys([*old, *new]):
        if old.get(key) != new.get(key):
            return f"{key} {old.get(key)!r} there, {new.get(key)!r} now"
    return "same spec"
