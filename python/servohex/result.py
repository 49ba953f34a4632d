"""The result of a simulation run: time series as numpy arrays, what the run was, how it
went, and exact storage as Parquet.

>>> import servohex as sx
>>> cfg = sx.load("hahn-map")
>>> result = sx.simulate(cfg, signal=sx.signals.circle(turns=1), t_end=3.0)
>>> result.pose.shape, result.u.shape
((3001, 6), (3001, 6))
>>> path = result.save("circle.parquet")
>>> again = sx.Result.load(path)
>>> again.labels()["controller"], again.units()["p_i_0"]
('PD', 'Pa')

Shapes: N recorded samples (every ``decimation``-th controller sample, t = 0 included),
n legs. Pose-like series have the six columns (x, y, z, phi, theta, psi) in m and rad; the
velocity, acceleration and jerk series are time derivatives of those pose coordinates
(p0_dot, p0_ddot, p0_dddot), not v0.

The Parquet file has one float64 column per series and component (``t``, ``pose_x`` ...
``pose_psi``, ``pose_ref_x`` ..., ``u_0`` ... ``u_{n-1}``, ``p_i_0`` ...), each with its unit
in the field metadata and byte-stream-split, and the string columns of :data:`LABELS`
(``preset``, ``plant``, ``controller``, ``signal``), so that a folder of results reads as one
table (``read_parquet('results/*.parquet')`` in DuckDB or polars); the schema metadata holds the configuration (``servohex.config``,
TOML), the versions (``servohex.versions``: servohex, numpy and python of the run, pyarrow of the
writer) and everything
else about the run (``servohex.result``, JSON). :meth:`Result.load` reads it back exactly:
the arrays bit for bit, the metadata equal. Files are written atomically (complete under the
final name or not at all) with Parquet page checksums and ``servohex.checksum``, the SHA-256
of the other servohex metadata; :meth:`Result.load` verifies both and that data and metadata
agree, and raises :class:`servohex.FileError` for any file that is not a sound result.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from . import _core, files
from .config import Config

__all__ = ["LABELS", "EndStopEvent", "Result"]

Array = NDArray[np.float64]

DOF = ("x", "y", "z", "phi", "theta", "psi")
"""Names of the six pose coordinates, in column order."""
DOF_UNITS = ("m", "m", "m", "rad", "rad", "rad")

_POSE_SERIES = {
    "pose": "",
    "pose_ref": "",
    "velocity": "/s",
    "velocity_ref": "/s",
    "acceleration": "/s^2",
    "acceleration_ref": "/s^2",
    "jerk_ref": "/s^3",
}
# unit per leg series; None: the unit of the command (u) or of the supply (supply_flow)
_LEG_SERIES = {"u": None, "z": "m", "p_i": "Pa", "p_ii": "Pa", "spool": "m", "force": "N", "supply_flow": None}
_FORMAT = "servohex.result/4"
"""Format of the files :meth:`Result.save` writes: /2 added page checksums and
``servohex.checksum`` (SHA-256 of the other servohex metadata) to /1; /3 stores the unit of
the supply flow as the plant gave it (``supply_unit``); /4 adds the string columns of
:data:`LABELS` (the same value in every row, dictionary-encoded) so that a folder of results
can be queried as one table, and writes the float columns byte-stream-split (a third smaller,
read back bit for bit). /1, /2 and /3 are still read: the supply unit of /1 and /2 is that of
the valves their command unit belongs to (V: air, kg/s; A or m: oil, m^3/s)."""
_FORMATS = ("servohex.result/1", "servohex.result/2", "servohex.result/3", _FORMAT)
LABELS = ("preset", "plant", "controller", "signal")
"""String columns of every result file (format /4): the configuration's name, the plant, the
controller and the command input's kind, so that
``SELECT controller, max(abs(pose_x - pose_ref_x)) FROM read_parquet('results/*.parquet') GROUP BY ALL``
works across a folder (DuckDB, polars)."""
# the supply unit of a file written before /3, from its command unit
_LEGACY_SUPPLY_UNIT = {"V": "kg/s", "A": "m^3/s", "m": "m^3/s"}
_KEYS = {
    "config": b"servohex.config",
    "versions": b"servohex.versions",
    "result": b"servohex.result",
    "format": b"servohex.format",
    "checksum": b"servohex.checksum",
}
_COMMAND_UNITS = ("V", "A", "m")
_SUPPLY_UNITS = ("kg/s", "m^3/s")
_STATUSES = ("completed", "failed", "interrupted")


class EndStopEvent(NamedTuple):
    """A piston entering or leaving an end stop, as seen at a controller sample."""

    time: float
    """Time of the first sample that saw it (s)."""
    leg: int
    """Leg index, 0-based."""
    contact: int
    """-1: entered the lower stop (z = 0); +1: entered the upper stop (z = stroke); 0: left
    the stop it was in."""


@dataclasses.dataclass(frozen=True, eq=False)
class Result:
    """One simulation run (see :func:`servohex.simulate`).

    A run that stopped early (``status == "failed"``) holds everything recorded up to the
    failure; ``error`` says what went wrong and ``error_time`` when.
    """

    plant: str
    """Plant name, e.g. ``"NMNPLV"``."""
    controller: str
    """Controller name, e.g. ``"PD"``."""
    n_legs: int
    t: Array
    """Sample times (s), shape (N,)."""
    pose: Array
    """Table pose p0 (m, rad), shape (N, 6)."""
    pose_ref: Array
    """Reference pose, shape (N, 6)."""
    velocity: Array
    """p0_dot (m/s, rad/s), shape (N, 6)."""
    velocity_ref: Array
    """Reference p0_dot, shape (N, 6)."""
    acceleration: Array
    """p0_ddot (m/s², rad/s²), shape (N, 6)."""
    acceleration_ref: Array
    """Reference p0_ddot, shape (N, 6)."""
    jerk_ref: Array
    """Reference p0_dddot (m/s³, rad/s³), shape (N, 6)."""
    u: Array
    """Valve commands computed at each sample and held until the next (``command_unit``),
    shape (N, n)."""
    z: Array
    """Actuator displacements (m), shape (N, n)."""
    p_i: Array
    """Chamber-I pressures (Pa, absolute), shape (N, n)."""
    p_ii: Array
    """Chamber-II pressures (Pa, absolute), shape (N, n)."""
    spool: Array
    """Spool positions seen by the control edges (m), shape (N, n)."""
    force: Array
    """Leg forces on the table along the legs (N, positive extending): pressure force minus
    friction plus end stop, shape (N, n)."""
    supply_flow: Array
    """What each leg draws from the supply line with the command ``u`` of the same sample
    (``supply_unit``: air mass flow in kg/s for the pneumatic plants, oil volume flow in m³/s
    for the hydraulic ones; negative when a chamber blows back), NaN for a plant without a
    supply model (LMLP), shape (N, n)."""
    events: list[EndStopEvent]
    """End-stop contacts in time order."""
    command_unit: str
    """Unit of ``u``: ``"V"`` (pneumatic valve), ``"A"`` (servovalve), ``"m"`` (proportional
    valve)."""
    supply_unit: str
    """Unit of ``supply_flow``: ``"kg/s"`` (air, pneumatic valve) or ``"m^3/s"`` (oil,
    hydraulic valves), from the plant."""
    controller_time_median: float
    """Median CPU time of one controller step (s)."""
    controller_time_p99: float
    """99th percentile of the CPU time of one controller step (s)."""
    wall_time: float
    """Wall-clock time of the run (s)."""
    real_time_factor: float
    """Simulated seconds per wall-clock second."""
    t_reached: float
    """Last sample time reached (s)."""
    status: str
    """``"completed"`` or ``"failed"``."""
    error: str | None
    """Why the run stopped early (names the time, the quantity and its value), else None."""
    error_time: float | None
    """When it stopped early (s), else None."""
    config_toml: str
    """The parameter set of the run, as TOML; :attr:`config` parses it."""
    signal: dict[str, Any]
    """The command input: ``kind``, ``duration`` (s), ``home`` (6,) and ``params``."""
    options: dict[str, Any]
    """The run options: ``t_end``, ``ts``, ``integrator``, ``substeps``, ``inertia``
    (``"exact"`` or ``"interpolated"``; absent in files written before it existed), ``rtol``, ``atol``,
    ``h_min``, ``decimation``, ``settle`` (s run before t = 0; 0 in files written before it
    existed), ``hydraulic_valve``, ``sensors``, ``sensor_seed``, ``pose_from_fk``."""
    integrator_stats: dict[str, int]
    """``evaluations`` of the plant's right-hand side, ``accepted_steps``,
    ``rejected_steps``."""
    versions: dict[str, str]
    """Versions of servohex, numpy and python that produced the run (a saved file's metadata
    adds the pyarrow that wrote it)."""

    # --- derived ---------------------------------------------------------------------

    @property
    def config(self) -> Config:
        """The parameter set of the run."""
        return Config.from_toml(self.config_toml)

    @property
    def pose_error(self) -> Array:
        """pose - pose_ref (m, rad), shape (N, 6)."""
        return self.pose - self.pose_ref

    def summary(self) -> dict[str, Any]:
        """Plain numbers about the run (JSON-ready):

        ``plant``, ``controller``, ``config`` (name), ``signal`` (kind), ``status``,
        ``error``, ``error_time``, ``t_end`` and ``t_reached`` (s), ``samples``;
        ``max_error`` and ``rms_error``: per DOF name, max |pose - pose_ref| and its RMS
        over the recorded samples, in ``units`` (m, rad); ``end_stop_events`` (list of
        dicts) and ``end_stop_entries`` (how many entered a stop); ``wall_time`` (s),
        ``real_time_factor``, ``controller_time_median`` and ``controller_time_p99`` (s);
        ``integrator_stats``; ``command_unit``, ``valve_limit`` (:meth:`valve_limit`) and
        ``valve_saturation_time`` (:meth:`saturation_time`, s).
        """
        err = self.pose_error
        empty = len(self.t) == 0
        max_error = {d: (float("nan") if empty else float(np.max(np.abs(err[:, k])))) for k, d in enumerate(DOF)}
        rms_error = {d: (float("nan") if empty else float(np.sqrt(np.mean(err[:, k] ** 2)))) for k, d in enumerate(DOF)}
        return {
            "plant": self.plant,
            "controller": self.controller,
            "config": self.config.name,
            "signal": self.signal.get("kind"),
            "status": self.status,
            "error": self.error,
            "error_time": self.error_time,
            "t_end": self.options.get("t_end"),
            "t_reached": self.t_reached,
            "samples": len(self.t),
            "max_error": max_error,
            "rms_error": rms_error,
            "units": dict(zip(DOF, DOF_UNITS, strict=True)),
            "end_stop_events": [e._asdict() for e in self.events],
            "end_stop_entries": sum(1 for e in self.events if e.contact != 0),
            "wall_time": self.wall_time,
            "real_time_factor": self.real_time_factor,
            "controller_time_median": self.controller_time_median,
            "controller_time_p99": self.controller_time_p99,
            "integrator_stats": dict(self.integrator_stats),
            "command_unit": self.command_unit,
            "valve_limit": self.valve_limit(),
            "valve_saturation_time": self.saturation_time(),
        }

    def valve_limit(self) -> float:
        """The largest valve command the valves follow (``command_unit``): the pneumatic
        valve's ``command_max`` (V), the servovalve's ``rated_current`` (A) or the
        proportional valve's ``spool_max`` (m) of the configuration."""
        d = self.config.to_dict()
        if self.command_unit == "V":
            return float(d["pneumatic"]["valve"]["command_max"])
        if self.command_unit == "A":
            return float(d["hydraulic"]["servovalve"]["rated_current"])
        return float(d["hydraulic"]["spool_max"])

    def saturation_time(self) -> float:
        """How long (s) at least one leg's valve command was at or beyond :meth:`valve_limit`:
        the recorded samples where it was, times the sample spacing."""
        if len(self.t) < 2:
            return 0.0
        saturated = np.any(np.abs(self.u) >= self.valve_limit() * (1.0 - 1e-12), axis=1)
        return float(np.count_nonzero(saturated) * np.median(np.diff(self.t)))

    # --- tables ----------------------------------------------------------------------

    def columns(self) -> dict[str, Array]:
        """The time series as flat columns, name -> shape (N,): ``t``, ``pose_x`` ...
        ``pose_psi``, the same for every pose-like series, then ``u_0`` ... ``u_{n-1}`` and
        likewise for ``z``, ``p_i``, ``p_ii``, ``spool``, ``force``, ``supply_flow``. These
        are the Parquet columns."""
        out: dict[str, Array] = {"t": self.t}
        for name in _POSE_SERIES:
            a = getattr(self, name)
            for k, d in enumerate(DOF):
                out[f"{name}_{d}"] = a[:, k]
        for name in _LEG_SERIES:
            a = getattr(self, name)
            for i in range(self.n_legs):
                out[f"{name}_{i}"] = a[:, i]
        return out

    def units(self) -> dict[str, str]:
        """The unit of every column of :meth:`columns` (as in the Parquet field metadata):
        ``t`` s, ``pose_x`` m, ``pose_phi`` rad, ``velocity_x`` m/s, ``u_0`` the command unit,
        ``p_i_0`` Pa, ``supply_flow_0`` the supply unit ..."""
        return {name: _unit(name, self.command_unit, self.supply_unit) for name in self.columns()}

    def labels(self) -> dict[str, str]:
        """What the run was, by the names of :data:`LABELS`: ``preset`` (the configuration's
        name), ``plant``, ``controller``, ``signal`` (the command input's kind)."""
        return {"preset": self.config.name, "plant": self.plant, "controller": self.controller, "signal": str(self.signal.get("kind", ""))}

    def to_pandas(self) -> Any:
        """The :meth:`columns` as a pandas DataFrame indexed by ``t`` (s), with
        ``attrs["units"]`` (column -> unit, :meth:`units`) and the :meth:`labels` in ``attrs``.

        Raises:
            ImportError: pandas is not installed (``pip install pandas``); :meth:`columns`
                gives the same data as a dict of numpy arrays without it.
        """
        pd = _optional("pandas", "pandas", "Result.to_pandas")
        cols = self.columns()
        t = cols.pop("t")
        frame = pd.DataFrame(cols, index=pd.Index(t, name="t"))
        frame.attrs.update(self.labels())
        frame.attrs["units"] = self.units()
        return frame

    def to_dataframe(self) -> Any:
        """The same as :meth:`to_pandas`."""
        return self.to_pandas()

    def to_polars(self) -> Any:
        """The :meth:`columns` (``t`` first) and the :meth:`labels` as string columns, as a
        polars DataFrame; polars keeps no units: :meth:`units` has them.

        Raises:
            ImportError: polars is not installed (``pip install polars``).
        """
        pl = _optional("polars", "polars", "Result.to_polars")
        n = len(self.t)
        return pl.DataFrame({**self.columns(), **{k: [v] * n for k, v in self.labels().items()}})

    def to_xarray(self) -> Any:
        """The run as an xarray Dataset: time ``t`` (s) as the coordinate, one variable per
        series (``pose``, ``pose_ref`` ... over ``dof`` = x ... psi; ``u``, ``z``, ``p_i`` ...
        over ``leg`` = 0 ... n-1), each with its unit in ``attrs["units"]`` (pose-like series:
        per DOF in ``attrs["dof_units"]``, the first three m-based, the rest rad-based); the
        :meth:`labels` and ``command_unit`` in the Dataset's ``attrs``.

        Raises:
            ImportError: xarray is not installed (``pip install xarray``).
        """
        xr = _optional("xarray", "xarray", "Result.to_xarray")
        data: dict[str, Any] = {}
        for name, suffix in _POSE_SERIES.items():
            units = [base + suffix for base in DOF_UNITS]
            data[name] = (("t", "dof"), getattr(self, name), {"units": f"{units[0]} or {units[3]}", "dof_units": units})
        for name in _LEG_SERIES:
            data[name] = (("t", "leg"), getattr(self, name), {"units": _unit(f"{name}_0", self.command_unit, self.supply_unit)})
        coords = {"t": ("t", self.t, {"units": "s", "long_name": "time"}), "dof": list(DOF), "leg": np.arange(self.n_legs)}
        return xr.Dataset(data, coords=coords, attrs={**self.labels(), "command_unit": self.command_unit, "supply_unit": self.supply_unit})

    def to_control(self) -> Any:
        """The run as a python-control ``TimeResponseData``: inputs the reference pose
        (``x_ref`` ... ``psi_ref``), outputs the pose (``x`` ... ``psi``), m and rad, over ``t``
        (s); ``control.timeplot`` and the like take it.

        Raises:
            ImportError: python-control is not installed (``pip install control``).
        """
        ct = _optional("control", "control", "Result.to_control")
        return ct.TimeResponseData(
            self.t,
            self.pose.T,
            inputs=self.pose_ref.T,
            output_labels=list(DOF),
            input_labels=[f"{d}_ref" for d in DOF],
            title=f"{self.config.name}: {self.plant} + {self.controller}, {self.signal.get('kind', 'signal')}",
            sysname=f"{self.plant}+{self.controller}",
        )

    def report(self, path: str | os.PathLike[str]) -> Path:
        """The interactive 3-D report of this run as one self-contained HTML file
        (:func:`servohex.report.write`); returns its path."""
        from .report import write

        return write(self, path)

    # --- files -----------------------------------------------------------------------

    def _metadata(self) -> dict[str, Any]:
        return {
            "plant": self.plant,
            "controller": self.controller,
            "n_legs": self.n_legs,
            "events": [list(e) for e in self.events],
            "command_unit": self.command_unit,
            "supply_unit": self.supply_unit,
            "controller_time_median": self.controller_time_median,
            "controller_time_p99": self.controller_time_p99,
            "wall_time": self.wall_time,
            "real_time_factor": self.real_time_factor,
            "t_reached": self.t_reached,
            "status": self.status,
            "error": self.error,
            "error_time": self.error_time,
            "signal": self.signal,
            "options": self.options,
            "integrator_stats": self.integrator_stats,
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Writes the run to a Parquet file (see the module documentation) atomically (a
        temporary file renamed when complete, :func:`servohex.files.atomic`), with page
        checksums and a checksum of the metadata; returns the path.

        Needs pyarrow.

        Raises:
            ArgumentError: a series has the wrong shape (the file could not be read back).
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        path = Path(path)
        n = len(self.t)
        for name, width in [*((s, 6) for s in _POSE_SERIES), *((s, self.n_legs) for s in _LEG_SERIES)]:
            shape = np.shape(getattr(self, name))
            if shape != (n, width):
                raise _core.ArgumentError(f"argument: Result.{name} has shape {shape}, expected ({n}, {width}) (samples, columns)")
        fields, arrays = [], []
        for name, values in self.columns().items():
            fields.append(pa.field(name, pa.float64(), nullable=False, metadata={"unit": _unit(name, self.command_unit, self.supply_unit)}))
            arrays.append(pa.array(np.ascontiguousarray(values), type=pa.float64()))
        floats = [f.name for f in fields]
        for name, value in self.labels().items():
            fields.append(pa.field(name, pa.string(), nullable=False))
            arrays.append(pa.array([value] * n, type=pa.string()))
        metadata = {
            _KEYS["format"]: _FORMAT.encode(),
            _KEYS["config"]: self.config_toml.encode("utf-8"),
            _KEYS["versions"]: json.dumps({**self.versions, "pyarrow": pa.__version__}).encode("utf-8"),
            _KEYS["result"]: json.dumps(self._metadata()).encode("utf-8"),
        }
        metadata[_KEYS["checksum"]] = _checksum(metadata).encode()
        table = pa.Table.from_arrays(arrays, schema=pa.schema(fields, metadata=metadata))
        with files.atomic(path) as f:
            # byte-stream-split floats: zstd then finds the exponent and high mantissa bytes of
            # neighbouring samples side by side (a third smaller, about 4x faster to write)
            pq.write_table(table, f, compression="zstd", write_page_checksum=True, use_dictionary=list(LABELS), use_byte_stream_split=floats)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Result:
        """Reads a run written by :meth:`save`, checking the page and metadata checksums and
        that data and metadata agree.

        Raises:
            FileError: the file is not a readable Parquet file, not a servohex result, or
                damaged: a checksum does not match, a column is missing, extra, of the wrong
                type or holds non-finite values, the metadata is malformed or contradicts the
                data. The message names the file and what is wrong; ``.path`` is the file.
            FileNotFoundError: no such file.
        """
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(2, "No such file or directory", str(path))
        if not path.is_file():
            raise files.error(path, "is not a regular file")
        return _Reader(path).result(cls)

    # --- figures ---------------------------------------------------------------------

    def plot(self, path: str | os.PathLike[str] | None = None, *, versus: Result | None = None) -> Any:
        """A figure of the run: the six DOF against their references (translations in mm,
        rotations in mrad), their errors (pose − reference), the valve commands with their
        limit and the chamber pressures (bar) per leg; end-stop entries marked. With
        ``versus`` (another run of the same command input, e.g. PD beside the controller
        under test) the errors of both are drawn as the envelope of |pose − reference| (its
        peak in each 1/400 of the run) on a log scale, so that both are seen whatever their size. Saved to ``path`` when given (format from the
        suffix). Returns the matplotlib Figure. Needs matplotlib (no pyplot, no display)."""
        from matplotlib.figure import Figure

        from .figures import TINY, _peaks, _thin, save

        fig = Figure(figsize=(15.0, 9.0), layout="constrained")
        grid = fig.add_gridspec(6, 3)
        units = ("mm", "mm", "mm", "mrad", "mrad", "mrad")
        pose_axes = [fig.add_subplot(grid[k, 0]) for k in range(6)]
        error_axes = [fig.add_subplot(grid[k, 1], sharex=pose_axes[0]) for k in range(6)]
        u_ax = fig.add_subplot(grid[0:2, 2], sharex=pose_axes[0])
        pi_ax = fig.add_subplot(grid[2:4, 2], sharex=pose_axes[0])
        pii_ax = fig.add_subplot(grid[4:6, 2], sharex=pose_axes[0])
        runs = [self] if versus is None else [self, versus]
        for k in range(6):
            ax, eax = pose_axes[k], error_axes[k]
            ax.plot(*_thin(self.t, self.pose_ref[:, k] * 1e3), color="0.35", ls="--", lw=1.0, label="reference")
            ax.plot(*_thin(self.t, self.pose[:, k] * 1e3), color="C0", lw=1.0, label=f"table, {self.controller}")
            ax.set_ylabel(f"{DOF[k]} ({units[k]})")
            for j, run in enumerate(runs):
                err = run.pose_error[:, k] * 1e3
                if versus is None:
                    eax.plot(*_thin(run.t, err), color="C3", lw=0.8)
                else:
                    t, peak = _peaks(run.t, err)
                    eax.semilogy(t, np.maximum(peak, TINY * 1e3), color=("C0", "C1")[j], lw=0.9, label=run.controller)
            eax.set_ylabel(f"{'|error|' if versus is not None else 'error'} ({units[k]})")
            for e in self.events:
                if e.contact != 0:
                    ax.axvline(e.time, color="C3", lw=0.6, ls=":")
        limit = self.valve_limit()
        for i in range(self.n_legs):
            u_ax.plot(*_thin(self.t, self.u[:, i]), lw=0.7, color=f"C{i % 10}", label=f"leg {i}")
            pi_ax.plot(*_thin(self.t, self.p_i[:, i] * 1e-5), lw=0.7, color=f"C{i % 10}")
            pii_ax.plot(*_thin(self.t, self.p_ii[:, i] * 1e-5), lw=0.7, color=f"C{i % 10}")
        for sign in (-1.0, 1.0):
            u_ax.axhline(sign * limit, color="0.3", lw=0.6, ls="--")
        u_ax.set_ylabel(f"valve command ({self.command_unit})")
        u_ax.set_title(f"valve commands, limit ±{limit:g} {self.command_unit} (saturated {self.saturation_time():.3g} s)", fontsize="small")
        pi_ax.set_ylabel("p_I (bar, abs.)")
        pii_ax.set_ylabel("p_II (bar, abs.)")
        u_ax.legend(loc="upper right", fontsize="x-small", ncols=3)
        for ax in [*pose_axes, *error_axes, u_ax, pi_ax, pii_ax]:
            ax.grid(True, lw=0.3)
            ax.tick_params(labelsize="x-small")
        for ax in (pose_axes[-1], error_axes[-1], pii_ax):
            ax.set_xlabel("time t (s)")
        pose_axes[0].legend(loc="best", fontsize="x-small")
        pose_axes[0].set_title("pose and reference", fontsize="small")
        error_axes[0].set_title("tracking error, pose − reference" if versus is None else "peak |pose − reference|, log scale", fontsize="small")
        if versus is not None:
            error_axes[0].legend(loc="best", fontsize="x-small")
        title = f"{self.config.name}: {self.plant} + {self.controller}" + ("" if versus is None else f" (beside {versus.controller})")
        title += f", {self.signal.get('kind', 'signal')}"
        if self.status != "completed":
            title += f" (stopped at t = {self.error_time:.4g} s)"
        fig.suptitle(title)
        return save(fig, path)

    def __repr__(self) -> str:
        state = self.status if self.error is None else f"{self.status} at t = {self.error_time:g} s"
        return f"<Result {self.plant} + {self.controller}, {self.signal.get('kind', 'signal')}: {len(self.t)} samples to t = {self.t_reached:g} s, {state}>"


def _unit(column: str, command_unit: str, supply_unit: str) -> str:
    if column == "t":
        return "s"
    for name, suffix in _POSE_SERIES.items():
        for d, base in zip(DOF, DOF_UNITS, strict=True):
            if column == f"{name}_{d}":
                return base + suffix
    name = column.rsplit("_", 1)[0]
    unit = _LEG_SERIES.get(name)
    if name == "supply_flow":
        return supply_unit
    return command_unit if unit is None else unit


def _stack(cols: list[Array], width: int) -> Array:
    if not cols:
        return np.zeros((0, width))
    return np.ascontiguousarray(np.column_stack(cols), dtype=np.float64)


def _optional(module: str, package: str, what: str) -> Any:
    """``import module``, or an ImportError naming the pip package that provides it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(f"{what} needs {module}: pip install {package}") from exc


def _checksum(metadata: dict[bytes, bytes]) -> str:
    """SHA-256 (hex) of the servohex metadata other than the checksum, each entry framed by
    its key and length."""
    digest = hashlib.sha256()
    for key in (_KEYS["format"], _KEYS["config"], _KEYS["versions"], _KEYS["result"]):
        value = metadata.get(key, b"")
        digest.update(b"%s %d\n" % (key, len(value)))
        digest.update(value)
    return digest.hexdigest()


def _number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _count(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and x >= 0


# servohex.result entries: key -> (check, what is expected)
_INFO: dict[str, tuple[Callable[[Any], bool], str]] = {
    "plant": (lambda v: isinstance(v, str) and v != "", "a plant name"),
    "controller": (lambda v: isinstance(v, str) and v != "", "a controller name"),
    "n_legs": (lambda v: _count(v) and v >= 1, "an integer >= 1"),
    "events": (lambda v: isinstance(v, list), "a list of [time, leg, contact]"),
    "command_unit": (lambda v: v in _COMMAND_UNITS, f"one of {', '.join(_COMMAND_UNITS)}"),
    "supply_unit": (lambda v: v in _SUPPLY_UNITS, f"one of {', '.join(_SUPPLY_UNITS)}"),
    "controller_time_median": (_number, "a number (s)"),
    "controller_time_p99": (_number, "a number (s)"),
    "wall_time": (_number, "a number (s)"),
    "real_time_factor": (_number, "a number"),
    "t_reached": (_number, "a number (s)"),
    "status": (lambda v: v in _STATUSES, f"one of {', '.join(_STATUSES)}"),
    "error": (lambda v: v is None or isinstance(v, str), "a message or null"),
    "error_time": (lambda v: v is None or _number(v), "a time (s) or null"),
    "signal": (lambda v: isinstance(v, dict) and isinstance(v.get("kind"), str), "a dict with a kind"),
    "options": (lambda v: isinstance(v, dict) and _number(v.get("t_end")), "a dict with t_end"),
    "integrator_stats": (
        lambda v: isinstance(v, dict) and all(_count(v.get(k)) for k in ("evaluations", "accepted_steps", "rejected_steps")),
        "a dict of evaluations, accepted_steps, rejected_steps (integers >= 0)",
    ),
}


class _Reader:
    """Reads and checks one result file; every problem is a FileError naming the file."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def error(self, what: str) -> _core.FileError:
        return files.error(self.path, what)

    def result(self, cls: type[Result]) -> Result:
        table = self.table()
        meta = table.schema.metadata or {}
        fmt = self.format(meta)
        config_toml = self.text(meta, "config")
        info = self.json(meta, "result", dict)
        versions = self.json(meta, "versions", dict)
        if not all(isinstance(k, str) and isinstance(v, str) for k, v in versions.items()):
            raise self.error("metadata servohex.versions: expected names -> version strings")
        # the file's pyarrow is its writer's, not the run's: it stays in the file
        versions.pop("pyarrow", None)
        if fmt in _FORMATS[:2] and "supply_unit" not in info and info.get("command_unit") in _LEGACY_SUPPLY_UNIT:
            info["supply_unit"] = _LEGACY_SUPPLY_UNIT[info["command_unit"]]
        for key, (ok, expected) in _INFO.items():
            if key not in info:
                raise self.error(f"metadata servohex.result has no {key!r}")
            if not ok(info[key]):
                raise self.error(f"metadata servohex.result {key} = {info[key]!r}: expected {expected}")
        if (info["status"] == "completed") != (info["error"] is None):
            raise self.error(
                f"metadata servohex.result: status {info['status']!r} with error {info['error']!r} (a completed run has no error, others have one)"
            )
        try:
            config = Config.from_toml(config_toml)
        except _core.ServohexError as exc:
            raise self.error(f"metadata servohex.config does not load: {exc}") from None
        n = info["n_legs"]
        if config.n_legs != n:
            raise self.error(f"metadata servohex.result n_legs = {n} but its configuration has {config.n_legs} legs")
        labels = {"preset": config.name, "plant": info["plant"], "controller": info["controller"], "signal": str(info["signal"]["kind"])}
        if fmt != _FORMAT:  # written before the label columns; a copy relabelled since may hold them
            labels = {k: v for k, v in labels.items() if k in table.column_names}
        columns = self.columns(table, n, info["command_unit"], info["supply_unit"], labels)
        events = []
        for e in info["events"]:
            if not (
                isinstance(e, list) and len(e) == 3 and _number(e[0]) and math.isfinite(e[0]) and isinstance(e[1], int) and 0 <= e[1] < n and e[2] in (-1, 0, 1)
            ):
                raise self.error(f"metadata servohex.result: end-stop event {e!r}: expected [time (s), leg 0..{n - 1}, contact -1/0/1]")
            events.append(EndStopEvent(float(e[0]), int(e[1]), int(e[2])))
        t = columns["t"]
        if len(t) and not t[-1] <= info["t_reached"]:
            raise self.error(f"the last sample t = {t[-1]:g} s is after t_reached = {info['t_reached']:g} s of the metadata")
        series: dict[str, Array] = {"t": t}
        for name in _POSE_SERIES:
            series[name] = _stack([columns[f"{name}_{d}"] for d in DOF], 6)
        for name in _LEG_SERIES:
            series[name] = _stack([columns[f"{name}_{i}"] for i in range(n)], n)
        return cls(
            plant=info["plant"],
            controller=info["controller"],
            n_legs=n,
            events=events,
            command_unit=info["command_unit"],
            supply_unit=info["supply_unit"],
            controller_time_median=info["controller_time_median"],
            controller_time_p99=info["controller_time_p99"],
            wall_time=info["wall_time"],
            real_time_factor=info["real_time_factor"],
            t_reached=info["t_reached"],
            status=info["status"],
            error=info["error"],
            error_time=info["error_time"],
            config_toml=config_toml,
            signal=info["signal"],
            # files written before the settle phase existed started from the equilibrium
            options={"settle": 0.0, **info["options"]},
            integrator_stats=info["integrator_stats"],
            versions=versions,
            **series,
        )

    def table(self) -> Any:
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(self.path, page_checksum_verification=True)
        except Exception as exc:  # pyarrow's ArrowInvalid, OSError, ... on a damaged or foreign file
            text = " ".join(str(exc).split()) or type(exc).__name__
            raise self.error(f"not a readable Parquet file, or damaged ({text})") from None
        try:
            table.column_names  # noqa: B018 - reading the names decodes them, which is the check
        except UnicodeDecodeError as exc:
            raise self.error(f"a column name is not UTF-8 text ({exc.object!r}): damaged") from None
        return table

    def format(self, meta: dict[bytes, bytes]) -> str:
        if _KEYS["format"] not in meta:
            raise self.error("not a servohex result file (its Parquet metadata has no servohex.format; written by another program?)")
        fmt = self.text(meta, "format")
        if fmt not in _FORMATS:
            raise self.error(f"format {fmt!r} is not one this version reads ({', '.join(_FORMATS)})")
        if fmt != "servohex.result/1":
            stored = meta.get(_KEYS["checksum"])
            if stored is None:
                raise self.error(f"format {fmt} without servohex.checksum: damaged")
            if stored != _checksum(meta).encode():
                raise self.error("the metadata does not match its checksum servohex.checksum: damaged or changed after it was written")
        elif _KEYS["checksum"] in meta:
            raise self.error(f"format {fmt} has no checksum, but the file holds one: damaged")
        return fmt

    def text(self, meta: dict[bytes, bytes], key: str) -> str:
        if _KEYS[key] not in meta:
            raise self.error(f"metadata has no servohex.{key}")
        try:
            return meta[_KEYS[key]].decode("utf-8")
        except UnicodeDecodeError as exc:
            raise self.error(f"metadata servohex.{key} is not UTF-8 text (byte {exc.start})") from None

    def json(self, meta: dict[bytes, bytes], key: str, kind: type) -> Any:
        try:
            value = json.loads(self.text(meta, key))
        except json.JSONDecodeError as exc:
            raise self.error(f"metadata servohex.{key} is not valid JSON ({exc})") from None
        if not isinstance(value, kind):
            raise self.error(f"metadata servohex.{key} is a JSON {type(value).__name__}, expected an object")
        return value

    def columns(self, table: Any, n: int, command_unit: str, supply_unit: str, labels: dict[str, str]) -> dict[str, Array]:
        """The float columns by name, checked; ``labels``: the string columns the file must
        hold (:data:`LABELS`, format /4) and their value in every row."""
        import pyarrow as pa
        import pyarrow.compute as pc

        expected = ["t", *(f"{s}_{d}" for s in _POSE_SERIES for d in DOF), *(f"{s}_{i}" for s in _LEG_SERIES for i in range(n))]
        names = table.column_names
        if len(set(names)) != len(names):
            twice = sorted({c for c in names if names.count(c) > 1})
            raise self.error(f"columns {twice} appear more than once")
        missing = [c for c in [*expected, *labels] if c not in names]
        extra = [c for c in names if c not in {*expected, *labels}]
        if missing or extra:
            legs = sorted({int(c[2:]) for c in names if c.startswith("u_") and c[2:].isdigit()})
            found = f"leg columns u_0 ... u_{legs[-1]} ({len(legs)} legs)" if legs else "no leg columns"
            what = ", ".join(
                p
                for p in (
                    f"missing {missing[:6]}{' ...' if len(missing) > 6 else ''}" if missing else "",
                    f"unexpected {extra[:6]}{' ...' if len(extra) > 6 else ''}" if extra else "",
                )
                if p
            )
            raise self.error(f"columns do not match the metadata n_legs = {n} ({what}; the file has {found})")
        for name, value in labels.items():
            column = table.column(name)
            if table.schema.field(name).type != pa.string():
                raise self.error(f"column {name!r} is {table.schema.field(name).type}, expected string")
            if column.null_count or (len(column) and not pc.all(pc.equal(column, value)).as_py()):
                raise self.error(f"column {name!r} does not hold {value!r} (the metadata's) in every row")
        out: dict[str, Array] = {}
        for name in expected:
            field = table.schema.field(name)
            if field.type != pa.float64():
                raise self.error(f"column {name!r} is {field.type}, expected double (float64)")
            unit = (field.metadata or {}).get(b"unit")
            want = _unit(name, command_unit, supply_unit)
            if unit != want.encode():
                raise self.error(f"column {name!r} has unit {unit!r}, expected {want!r}")
            column = table.column(name)
            if column.null_count:
                raise self.error(f"column {name!r} has {column.null_count} missing values")
            values = np.ascontiguousarray(column.to_numpy(), dtype=np.float64)
            bad = ~np.isfinite(values)
            if name.startswith("supply_flow_"):
                bad &= ~np.isnan(values)  # NaN: a plant without a supply model
            if bad.any():
                k = int(np.argmax(bad))
                raise self.error(f"column {name!r} holds the non-finite value {values[k]} at row {k}")
            out[name] = values
        t = out["t"]
        if len(t) > 1 and not np.all(np.diff(t) > 0):
            k = int(np.argmax(~(np.diff(t) > 0)))
            raise self.error(f"column 't' is not increasing: t[{k}] = {t[k]:g} s, t[{k + 1}] = {t[k + 1]:g} s")
        return out
