"""A measured record: the valve commands applied to a rig and what its sensors gave, read
from a CSV file, a Parquet file (a servohex result or a logger's table) or a mapping of
columns, converted to SI units.

Columns, named as the columns of a servohex result (:meth:`servohex.Result.columns`):

- ``t``: sample times, equally spaced (the rig's sample time).
- ``u_0`` ... ``u_{n-1}``: the valve command of each leg, held from its sample to the next
  (V for the pneumatic valves, A for a servovalve, m for a proportional valve's spool).
- ``z_k``: actuator displacements, ``p_i_k`` / ``p_ii_k``: chamber pressures (absolute),
  per leg, each series for all legs or for none.
- ``acceleration_x`` ... ``acceleration_psi``: table acceleration p0_ddot (optional).

A record of one actuator (the bench) may drop the leg suffix: ``u``, ``z``, ``p_i``,
``p_ii``. Names are case-insensitive; other columns are ignored. As in trajectory files
(``signals/trajectory_csv.rs``) a header cell may carry the unit, ``z [mm]``, ``z (mm)`` or
``z/mm`` (not ``z_mm``: the underscore separates the leg); without a unit a column is SI.
In a Parquet table the unit may instead be the field metadata ``unit``, as servohex writes.

>>> import numpy as np
>>> from servohex.identification import read_measured
>>> t = np.arange(20) * 1e-3
>>> rec = read_measured({"t [ms]": t * 1e3, "u [V]": np.ones(20), "z [mm]": np.full(20, 100.0)})
>>> rec.n_legs, rec.ts, float(rec.z[0, 0]), rec.command_unit
(1, 0.001, 0.1, 'V')
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _core, files
from ..result import DOF

__all__ = ["CHANNELS", "MeasuredRecord", "read_measured"]

Array = NDArray[np.float64]

CHANNELS = ("z", "p_i", "p_ii", "acceleration")
"""The measured series a model is fitted to."""

MAX_BYTES = 256 << 20
"""Largest file read (bytes), as for trajectory files."""
MAX_SAMPLES = 1_000_000
"""Most rows of a record."""
MAX_COLUMNS = 1000
"""Most columns of a CSV record's header line."""
MIN_SAMPLES = 10
"""Fewest rows of a record."""
SPACING_TOLERANCE = 1e-3
"""Largest deviation of a time step from the median step, relative to it."""

# unit (lower case) -> (kind, factor to SI)
_UNITS: dict[str, tuple[str, float]] = {
    "s": ("time", 1.0),
    "ms": ("time", 1e-3),
    "us": ("time", 1e-6),
    "µs": ("time", 1e-6),
    "min": ("time", 60.0),
    "m": ("length", 1.0),
    "cm": ("length", 1e-2),
    "mm": ("length", 1e-3),
    "um": ("length", 1e-6),
    "µm": ("length", 1e-6),
    "pa": ("pressure", 1.0),
    "hpa": ("pressure", 1e2),
    "kpa": ("pressure", 1e3),
    "mpa": ("pressure", 1e6),
    "mbar": ("pressure", 1e2),
    "bar": ("pressure", 1e5),
    "v": ("voltage", 1.0),
    "mv": ("voltage", 1e-3),
    "a": ("current", 1.0),
    "ma": ("current", 1e-3),
    "m/s^2": ("acceleration", 1.0),
    "m/s²": ("acceleration", 1.0),
    "mm/s^2": ("acceleration", 1e-3),
    "g": ("acceleration", 9.80665),
    "rad/s^2": ("angular acceleration", 1.0),
    "rad/s²": ("angular acceleration", 1.0),
    "deg/s^2": ("angular acceleration", math.pi / 180.0),
}
_KIND_UNITS = {kind: ", ".join(u for u, (k, _) in _UNITS.items() if k == kind) for kind in {k for k, _ in _UNITS.values()}}
_SI = {"time": "s", "length": "m", "pressure": "Pa", "acceleration": "m/s^2", "angular acceleration": "rad/s^2"}
# the command's unit kind -> the plant's command unit
COMMAND_KINDS = {"voltage": "V", "current": "A", "length": "m"}

_NAME = re.compile(r"^(t|time|u|z|p_ii|p_i|acceleration_(?:x|y|z|phi|theta|psi))(?:_(\d+))?$")


@dataclass(frozen=True)
class MeasuredRecord:
    """Measured time series in SI units; N samples, n legs. Series that were not measured
    are None."""

    t: Array
    """Sample times (s), shape (N,), from 0 (the first sample's time subtracted)."""
    u: Array
    """Valve commands per leg (``command_unit``), shape (N, n)."""
    command_unit: str
    """``"V"``, ``"A"`` or ``"m"``."""
    z: Array | None = None
    """Actuator displacements (m), shape (N, n)."""
    p_i: Array | None = None
    """Chamber-I pressures (Pa, absolute), shape (N, n)."""
    p_ii: Array | None = None
    """Chamber-II pressures (Pa, absolute), shape (N, n)."""
    acceleration: Array | None = None
    """Table acceleration p0_ddot (m/s^2, rad/s^2), shape (N, 6)."""
    source: str = "columns"
    """Where it came from (a path, or ``"columns"``)."""
    columns: dict[str, list[str]] = field(default_factory=dict)
    """Per channel the column names read, in column order (for messages and reports)."""

    @property
    def n_legs(self) -> int:
        return int(self.u.shape[1])

    @property
    def ts(self) -> float:
        """Sample time (s): the median time step."""
        return float(np.median(np.diff(self.t)))

    def channels(self) -> list[str]:
        """The measured channels of :data:`CHANNELS`."""
        return [c for c in CHANNELS if getattr(self, c) is not None]

    def lead_in(self) -> int:
        """Samples before the command first changes (at least 1): the rig at rest, whose
        mean gives the start of a simulation."""
        changed = np.flatnonzero(np.any(self.u != self.u[0], axis=1))
        return int(changed[0]) if changed.size and changed[0] > 0 else 1


def read_measured(source: str | os.PathLike[str] | Mapping[str, Any] | Any) -> MeasuredRecord:
    """Reads a measured record from a ``.csv`` or ``.parquet`` file, a servohex
    :class:`~servohex.Result`, or a mapping of column names to 1-D arrays (see the module
    documentation).

    Raises:
        FileError: a file that cannot be read, malformed CSV (naming the line and column), a
            value that is not a number.
        ArgumentError: a missing column (named), a unit of the wrong kind or an unknown one
            (naming the column and the units allowed), non-finite values, times not
            increasing or not equally spaced, too few or too many rows.
        FileNotFoundError: no such file.
    """
    from ..result import Result

    if isinstance(source, MeasuredRecord):
        return source
    if isinstance(source, Result):
        return _from_result(source, "result")
    if isinstance(source, Mapping):
        return _from_columns({str(k): (v, None) for k, v in source.items()}, "columns")
    if not isinstance(source, (str, os.PathLike)):
        raise _core.ArgumentError(f"argument: measured is a {type(source).__name__}; expected a .csv or .parquet path, a Result or a mapping of columns")
    path = Path(source)
    if not path.exists():
        raise FileNotFoundError(2, "No such file or directory", str(path))
    if not path.is_file():
        raise files.error(path, "is not a regular file")
    if path.stat().st_size > MAX_BYTES:
        raise files.error(path, f"is {path.stat().st_size} bytes long; a measured record is at most {MAX_BYTES} bytes")
    suffix = path.suffix.lower()
    if suffix == ".parquet":
        return _from_parquet(path)
    if suffix in (".csv", ".txt"):
        return _from_csv(path)
    raise files.error(path, f"has the suffix {path.suffix!r}; expected .csv or .parquet")


def _from_result(result: Any, source: str) -> MeasuredRecord:
    n = result.n_legs
    return _checked(
        t=np.asarray(result.t, dtype=np.float64),
        u=np.asarray(result.u, dtype=np.float64),
        command_unit=result.command_unit,
        series={"z": result.z, "p_i": result.p_i, "p_ii": result.p_ii, "acceleration": result.acceleration},
        source=source,
        columns={
            "u": [f"u_{i}" for i in range(n)],
            "z": [f"z_{i}" for i in range(n)],
            "p_i": [f"p_i_{i}" for i in range(n)],
            "p_ii": [f"p_ii_{i}" for i in range(n)],
            "acceleration": [f"acceleration_{d}" for d in DOF],
        },
    )


def _from_parquet(path: Path) -> MeasuredRecord:
    import pyarrow.parquet as pq

    try:
        schema = pq.read_schema(path)
    except Exception as exc:  # pyarrow's ArrowInvalid, OSError, ... on a damaged or foreign file
        raise files.error(path, f"not a readable Parquet file ({' '.join(str(exc).split())})") from None
    if b"servohex.format" in (schema.metadata or {}):
        from ..result import Result

        return _from_result(Result.load(path), str(path))
    try:
        table = pq.read_table(path)
    except Exception as exc:  # as above
        raise files.error(path, f"not a readable Parquet file ({' '.join(str(exc).split())})") from None
    columns: dict[str, tuple[Any, str | None]] = {}
    for name in table.column_names:
        meta = table.schema.field(name).metadata or {}
        unit = meta.get(b"unit")
        column = table.column(name)
        if column.null_count:
            raise files.error(path, f"column {name!r} has {column.null_count} missing values")
        try:
            values = column.to_numpy()
        except Exception:  # a column of strings or nested values: not one of ours unless named so
            values = None
        columns[name] = (values, None if unit is None else unit.decode("utf-8", "replace"))
    return _from_columns(columns, str(path))


def _from_csv(path: Path) -> MeasuredRecord:
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise files.error(path, f"is not UTF-8 text (byte {exc.start})") from None
    lines = [(k + 1, line) for k, line in enumerate(text.splitlines()) if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise files.error(path, "is empty: expected a header line and rows of numbers")
    first = lines[0][1]
    delimiter = next((d for d in (",", ";", "\t") if d in first), None)
    if delimiter is None:
        raise files.error(path, f"line {lines[0][0]}: no field separator (',', ';' or tab) in the header line")
    rows = list(csv.reader(io.StringIO("\n".join(line for _, line in lines)), delimiter=delimiter))
    header = [cell.strip() for cell in rows[0]]
    if len(header) > MAX_COLUMNS:
        raise files.error(path, f"line {lines[0][0]}: the header has {len(header)} columns; a record has at most {MAX_COLUMNS}")
    if len(rows) - 1 > MAX_SAMPLES:
        raise files.error(path, f"has {len(rows) - 1} rows; a record has at most {MAX_SAMPLES}")
    wanted = [k for k, cell in enumerate(header) if _NAME.match(_split_unit(cell)[0])]
    data = np.empty((len(rows) - 1, len(wanted)), dtype=np.float64)  # the columns read only
    for r, row in enumerate(rows[1:]):
        line_no = lines[r + 1][0]
        if len(row) != len(header):
            raise files.error(path, f"line {line_no}: {len(row)} fields, the header has {len(header)}")
        for c, k in enumerate(wanted):
            cell = row[k].strip()
            try:
                data[r, c] = float(cell)
            except ValueError:
                hint = " (a decimal comma? use a point)" if re.fullmatch(r"-?\d+,\d+", cell) else ""
                raise files.error(path, f"line {line_no}, column {header[k]!r}: {cell!r} is not a number{hint}") from None
    return _from_columns({header[k]: (data[:, c], None) for c, k in enumerate(wanted)}, str(path))


def _split_unit(cell: str) -> tuple[str, str | None]:
    """``"z_0 [mm]"`` -> ``("z_0", "mm")``; the name in lower case."""
    cell = cell.strip()
    for open_, close in (("[", "]"), ("(", ")")):
        if cell.endswith(close) and open_ in cell:
            at = cell.rfind(open_)
            unit = cell[at + 1 : -1].strip()
            return cell[:at].strip().lower(), unit or None
    if "/" in cell:
        name, _, unit = cell.partition("/")
        return name.strip().lower(), unit.strip() or None
    return cell.lower(), None


def _factor(column: str, unit: str | None, kinds: tuple[str, ...]) -> tuple[str, float]:
    """The unit kind and the factor to SI of a column of one of ``kinds``; no unit: SI of
    the first kind."""
    if unit is None:
        return kinds[0], 1.0
    found = _UNITS.get(unit.strip().lower())
    allowed = "; ".join(f"{k}: {_KIND_UNITS[k]}" for k in kinds)
    if found is None:
        raise _core.ArgumentError(f"argument: column {column!r}: unknown unit {unit!r}; expected {allowed}")
    if found[0] not in kinds:
        raise _core.ArgumentError(f"argument: column {column!r}: unit {unit!r} is {found[0]!r}, not {' or '.join(kinds)}; expected {allowed}")
    return found


def _from_columns(columns: Mapping[str, tuple[Any, str | None]], source: str) -> MeasuredRecord:
    # name -> (column as given, leg or None, values, unit)
    found: dict[str, list[tuple[str, int | None, Any, str | None]]] = {}
    for given, (values, meta_unit) in columns.items():
        name, unit = _split_unit(given)
        m = _NAME.match(name)
        if m is None:
            continue
        base = "t" if m.group(1) == "time" else m.group(1)
        leg = None if m.group(2) is None else int(m.group(2))
        if base.startswith("acceleration_") and leg is not None:
            raise _core.ArgumentError(f"argument: column {given!r}: the table acceleration has no leg index")
        found.setdefault(base, []).append((given, leg, values, unit if unit is not None else meta_unit))
    for entries in found.values():
        keys = [leg for _, leg, _, _ in entries]
        if len(set(keys)) != len(keys):
            twice = [g for g, leg, _, _ in entries if keys.count(leg) > 1]
            raise _core.ArgumentError(f"argument: columns {twice} name the same series twice")
    if "t" not in found:
        raise _core.ArgumentError(f"argument: {source}: no time column 't' (or 'time'); columns found: {list(columns)}")
    if "u" not in found:
        raise _core.ArgumentError(f"argument: {source}: no command column 'u_0' ('u' for one actuator); columns found: {list(columns)}")
    legs_u = sorted(-1 if leg is None else leg for _, leg, _, _ in found["u"])
    if legs_u == [-1]:
        n, suffixed = 1, False
    elif -1 in legs_u:
        raise _core.ArgumentError("argument: columns 'u' and 'u_k' together: name the legs u_0 ... u_{n-1}, or use 'u' alone for one actuator")
    else:
        n, suffixed = len(legs_u), True
        if legs_u != list(range(n)):
            missing = sorted(set(range(max(legs_u) + 1)) - set(legs_u))
            raise _core.ArgumentError(f"argument: {source}: command column 'u_{missing[0]}' is missing (found u_{', u_'.join(map(str, legs_u))})")

    def vector(given: str, values: Any) -> Array:
        try:
            a = np.asarray(values, dtype=np.float64)
        except (TypeError, ValueError):
            raise _core.ArgumentError(f"argument: column {given!r} does not hold numbers") from None
        if a.ndim != 1:
            raise _core.ArgumentError(f"argument: column {given!r} has shape {a.shape}, expected (N,)")
        bad = ~np.isfinite(a)
        if bad.any():
            k = int(np.argmax(bad))
            raise _core.ArgumentError(f"argument: column {given!r} holds the non-finite value {a[k]} at row {k}")
        return a

    (t_given, _, t_values, t_unit) = found["t"][0]
    _, t_factor = _factor(t_given, t_unit, ("time",))
    t = vector(t_given, t_values) * t_factor
    if not MIN_SAMPLES <= t.size <= MAX_SAMPLES:
        raise _core.ArgumentError(f"argument: {source}: {t.size} samples; a record has {MIN_SAMPLES} to {MAX_SAMPLES}")
    read: dict[str, list[str]] = {}

    def legs(base: str, kinds: tuple[str, ...]) -> tuple[Array, str] | None:
        entries = found.get(base)
        if not entries:
            return None
        by_leg = {(0 if e[1] is None else e[1]): e for e in entries}
        if any(e[1] is None for e in entries) == suffixed:
            example = f"{base}_0" if suffixed else base
            raise _core.ArgumentError(f"argument: column {entries[0][0]!r}: name it {example!r} like the command columns")
        missing = [f"{base}_{i}" if suffixed else base for i in range(n) if i not in by_leg]
        if missing:
            raise _core.ArgumentError(f"argument: {source}: column {missing[0]!r} is missing ({base} is measured on some legs only; give all {n} or none)")
        extra = sorted(set(by_leg) - set(range(n)))
        if extra:
            raise _core.ArgumentError(f"argument: {source}: column {by_leg[extra[0]][0]!r}: leg {extra[0]} has no command column u_{extra[0]}")
        out, kind_seen = [], None
        for i in range(n):
            given, _, values, unit = by_leg[i]
            kind, factor = _factor(given, unit, kinds)
            if kind_seen is not None and kind != kind_seen:
                raise _core.ArgumentError(f"argument: column {given!r}: unit of kind {kind!r}, but {by_leg[0][0]!r} is {kind_seen!r}")
            kind_seen = kind
            a = vector(given, values)
            if a.size != t.size:
                raise _core.ArgumentError(f"argument: column {given!r} has {a.size} values, 't' has {t.size}")
            out.append(a * factor)
        read[base] = [by_leg[i][0] for i in range(n)]
        return np.ascontiguousarray(np.column_stack(out)), str(kind_seen)

    command = legs("u", ("voltage", "current", "length"))
    assert command is not None  # "u" was found above
    u, command_kind = command
    series: dict[str, Any] = {}
    for base in ("z", "p_i", "p_ii"):
        got = legs(base, ("length",) if base == "z" else ("pressure",))
        series[base] = None if got is None else got[0]
    acc_names = [f"acceleration_{d}" for d in DOF]
    present = [name for name in acc_names if name in found]
    if present and len(present) != 6:
        raise _core.ArgumentError(f"argument: {source}: column {min(set(acc_names) - set(present))!r} is missing (the table acceleration needs all six)")
    if present:
        cols = []
        for k, name in enumerate(acc_names):
            given, _, values, unit = found[name][0]
            kinds = ("acceleration",) if k < 3 else ("angular acceleration",)
            _, factor = _factor(given, unit, kinds)
            a = vector(given, values)
            if a.size != t.size:
                raise _core.ArgumentError(f"argument: column {given!r} has {a.size} values, 't' has {t.size}")
            cols.append(a * factor)
        series["acceleration"] = np.ascontiguousarray(np.column_stack(cols))
        read["acceleration"] = [found[name][0][0] for name in acc_names]
    return _checked(t=t, u=u, command_unit=COMMAND_KINDS[command_kind], series=series, source=source, columns=read)


def _checked(*, t: Array, u: Array, command_unit: str, series: Mapping[str, Any], source: str, columns: dict[str, list[str]]) -> MeasuredRecord:
    if t.size < MIN_SAMPLES:
        raise _core.ArgumentError(f"argument: {source}: {t.size} samples; a record has at least {MIN_SAMPLES}")
    step = np.diff(t)
    if not np.all(step > 0):
        k = int(np.argmax(~(step > 0)))
        raise _core.ArgumentError(f"argument: {source}: column 't' is not increasing: t[{k}] = {t[k]:g} s, t[{k + 1}] = {t[k + 1]:g} s")
    ts = float(np.median(step))
    off = np.abs(step - ts) > SPACING_TOLERANCE * ts
    if off.any():
        k = int(np.argmax(off))
        raise _core.ArgumentError(
            f"argument: {source}: column 't' is not equally spaced: step {step[k]:g} s at row {k + 1}, the sample time is {ts:g} s "
            f"(allowed: within {SPACING_TOLERANCE:g} of it)"
        )
    values = {c: None if series.get(c) is None else np.ascontiguousarray(series[c], dtype=np.float64) for c in CHANNELS}
    if all(v is None for v in values.values()):
        raise _core.ArgumentError(f"argument: {source}: no measured output: expected z_k, p_i_k, p_ii_k or acceleration_x ... acceleration_psi columns")
    return MeasuredRecord(
        t=np.ascontiguousarray(t - t[0]),
        u=np.ascontiguousarray(u, dtype=np.float64),
        command_unit=command_unit,
        source=source,
        columns=columns,
        **values,
    )
