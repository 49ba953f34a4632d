"""Sensitivity of the reproduced conclusions to the estimated preset values.

Most values of the shipped presets are estimates: the seeds give equations, not numbers.
Each value line of a preset ends in a comment that starts with ``source:`` or
``estimate:``, the latter with ``range a–b`` where a plausible range is known
(:func:`preset_values` reads them). Where a conclusion of ``docs/reproduction.md`` rests on
such an estimate, :func:`sweep` reruns the conclusion with the estimate moved over a list
of values and reports the conclusion's metric per value:

>>> from servohex import sensitivity
>>> s = sensitivity.sweep("nanua", "hydraulic.proportional_valve.natural_frequency", [942.0, 1571.0])
>>> [row["holds"] for row in s.rows]  # FORCE settles faster than RATE?
[False, True]
>>> print(s.markdown())  # doctest: +SKIP

Two conclusions are known (:data:`CONCLUSIONS`), with the run settings of
:func:`servohex.reproduce.nanua` and :func:`servohex.reproduce.hahn2005`:

- ``"nanua"``: on Nanua's 2 mm step of the table height, FORCE (proportional valve) reaches
  its final height sooner than RATE (two-stage servovalve).
- ``"hahn"``: on the earthquake, q_x (Hahn eq. 25a) orders the four controller classes as in
  Hahn Fig. 6b: PD < CF-RM < MS < FL-RMNP.

The moved value enters the plant and the model-based controllers alike (the machine is
different, and its designer knows it), so a sweep asks whether the conclusion would hold on
a machine with that value, not whether a controller is robust to a wrong model.

``python -m servohex.sensitivity`` reruns the sweeps of :data:`DOCUMENTED` and prints the
tables of ``docs/reproduction.md``.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import os
import re
import sys
import time
import tomllib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _core, reproduce, signals as _signals
from .compare import Case, Progress, cases, run_cases
from .config import Config, load
from .quality import quality, step_metrics
from .result import Result

__all__ = [
    "CONCLUSIONS",
    "DOCUMENTED",
    "HAHN",
    "HAHN_ORDER",
    "MARKERS",
    "MAX_LEVELS",
    "NANUA",
    "NANUA_TAIL",
    "Conclusion",
    "PresetValue",
    "Sweep",
    "SweepSpec",
    "preset_values",
    "sweep",
]

MARKERS = ("source:", "estimate:")
"""How the comment of every numeric value line of a preset starts."""

MAX_LEVELS = 20
"""Most values one :func:`sweep` accepts (each value costs a full set of runs)."""

NANUA_TAIL = 0.1
"""Window at the end of a Nanua step run (s) over which the height must stay within the
reach band (peak to peak <= band · |step|); a run that moves more has not settled (a limit
cycle, or a slow oscillation), and its reach time does not count."""

HAHN_ORDER = ("PD", "CF-RM", "MS", "FL-RMNP")
"""Hahn's q_x order on the earthquake, worst first (Fig. 6b: 26.8, 53.2, 72.8, 301)."""

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_RANGE = re.compile(rf"\brange ({_NUMBER})–({_NUMBER})")
_HAS_NUMBER = re.compile(rf"(?<![A-Za-z_]){_NUMBER}")
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')


# --- the marking of the presets ------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class PresetValue:
    """One line of a preset file that holds a number."""

    key: str
    """Dotted key; an element line of a multi-line array adds its index:
    ``geometry.base_joints[2]``."""
    line: int
    """Line number in the file (1-based)."""
    marker: str | None
    """``"source"`` or ``"estimate"`` when the line's comment starts with one of
    :data:`MARKERS`, else None."""
    note: str
    """The comment after the marker (the whole comment when there is no marker)."""
    range: tuple[float, float] | None
    """(a, b) of ``range a–b`` in the note, None without one."""
    value: Any
    """The value of a single-line ``key = value``; None for the lines of a multi-line
    array."""


def preset_values(preset: str | os.PathLike[str]) -> list[PresetValue]:
    """Every line of the preset ``preset`` (a shipped preset name or a TOML path) that holds
    a number, with its marker, note and range.

    Raises:
        ArgumentError: an unknown preset name (listing the shipped ones).
        FileError: a path that cannot be read.
    """
    path = _preset_path(preset)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise _core.FileError(f"file: {path}: cannot read the preset: {exc}") from None
    out = []
    table, array_key, depth, element = "", "", 0, 0
    for number, raw in enumerate(text.splitlines(), start=1):
        code, comment = _split_comment(raw)
        code = code.strip()
        if not code:
            continue
        if depth == 0 and code.startswith("["):
            table = code.strip("[]").strip() + "."
            continue
        if depth == 0:
            name, _, value_text = code.partition("=")
            line_key = array_key = table + name.strip()
            value, depth, element = _scalar(code), _depth(value_text), 0
        else:
            value_text, value = code, None
            depth += _depth(code)
            line_key = f"{array_key}[{element}]"
            element += 1
        if _HAS_NUMBER.search(_STRING.sub("", value_text)):
            marker = next((m.rstrip(":") for m in MARKERS if comment.startswith(m)), None)
            note = comment[len(marker) + 1 :].strip() if marker else comment
            match = _RANGE.search(note)
            out.append(
                PresetValue(
                    key=line_key, line=number, marker=marker, note=note, range=None if match is None else (float(match[1]), float(match[2])), value=value
                )
            )
    return out


def _preset_path(preset: str | os.PathLike[str]) -> Path:
    text = str(preset)
    if isinstance(preset, os.PathLike) or text.endswith(".toml") or os.sep in text:
        return Path(preset)
    if text not in _core.preset_names():
        raise _core.ArgumentError(f"argument: preset {text!r} is not shipped; shipped presets: {', '.join(_core.preset_names())}")
    return Path(__file__).parent / "presets" / f"{text}.toml"


def _split_comment(line: str) -> tuple[str, str]:
    # the first '#' outside a double-quoted string starts the comment
    inside = False
    for k, ch in enumerate(line):
        if ch == '"' and (k == 0 or line[k - 1] != "\\"):
            inside = not inside
        elif ch == "#" and not inside:
            return line[:k], line[k + 1 :].strip()
    return line, ""


def _depth(code: str) -> int:
    plain = _STRING.sub("", code)
    return plain.count("[") - plain.count("]")


def _scalar(code: str) -> Any:
    try:
        parsed = tomllib.loads(code)
    except tomllib.TOMLDecodeError:
        return None  # the opening line of a multi-line array
    return next(iter(parsed.values()))


# --- conclusions -----------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Conclusion:
    """A finding of ``docs/reproduction.md`` as something that can be rerun: the runs it
    needs on a config, and how their results decide it."""

    name: str
    claim: str
    """The finding, in words."""
    preset: str
    """The preset the finding was made on."""
    columns: tuple[tuple[str, str, str], ...]
    """(metric key, header with unit, format) of :meth:`Sweep.markdown`."""
    runs: Callable[[Config], dict[str, dict[str, Any]]]
    """config -> {run label: :func:`servohex.simulate` arguments}."""
    judge: Callable[[Mapping[str, Result]], dict[str, Any]]
    """{run label: result} -> metrics, with ``holds`` (bool) and ``note`` (str)."""


def _defaults(function: Callable[..., Any], *names: str) -> dict[str, Any]:
    # the run settings a reproduction function uses by default, so that both stay one
    parameters = inspect.signature(function).parameters
    return {n: parameters[n].default for n in names}


_NANUA = _defaults(reproduce.nanua, "plant", "t_end", "substeps", "settle", "band")
_HAHN = _defaults(reproduce.hahn2005, "plant", "t_end")


def _nanua_runs(config: Config) -> dict[str, dict[str, Any]]:
    step = _signals.step(home=config)
    valves = dict(reproduce.NANUA_CONTROLLERS)
    settings = {k: _NANUA[k] for k in ("plant", "t_end", "substeps", "settle")}
    return {name: {"config": config, "signal": step, "controller": name, "hydraulic_valve": valves[name], **settings} for name in ("RATE", "FORCE")}


def _nanua_judge(results: Mapping[str, Result]) -> dict[str, Any]:
    band = _NANUA["band"]
    out: dict[str, Any] = {}
    notes = []
    for name, r in results.items():
        reach, swing = None, math.nan
        if r.status != "completed":
            notes.append(f"{name} {r.status}: {r.error}")
        else:
            m = step_metrics(r, band=band)
            swing = float(np.ptp(r.pose[r.t >= r.t[-1] - NANUA_TAIL, 2]))
            if swing <= band * abs(m.step):
                reach = m.reach_final_time
            else:
                notes.append(f"{name} not settled")
        out[f"{name.lower()}_reach"] = math.nan if reach is None else reach
        out[f"{name.lower()}_swing"] = swing
    rate, force = out["rate_reach"], out["force_reach"]
    out["shorter"] = 100.0 * (1.0 - force / rate) if math.isfinite(rate) and math.isfinite(force) else math.nan
    out["holds"] = bool(math.isfinite(out["shorter"]) and out["shorter"] > 0.0)
    out["note"] = "; ".join(notes)
    return out


NANUA = Conclusion(
    name="nanua",
    claim=(
        "Nanua's step (+2 mm in z): FORCE on the proportional valve reaches its own final height (±2 % of the step) "
        "sooner than RATE on the two-stage servovalve (Nanua: 0.058 s against 0.122 s)"
    ),
    preset="nanua-hydraulic",
    columns=(
        ("rate_reach", "RATE reach (s)", "{:.3f}"),
        ("force_reach", "FORCE reach (s)", "{:.3f}"),
        ("shorter", "FORCE shorter by (%)", "{:.0f}"),
        ("rate_swing", "RATE p-p, last 0.1 s (µm)", "µm"),
        ("force_swing", "FORCE p-p, last 0.1 s (µm)", "µm"),
    ),
    runs=_nanua_runs,
    judge=_nanua_judge,
)
"""Nanua's reach times: per run the reach time of z within ±2 % of the step of its own
final value (:func:`servohex.quality.step_metrics`, ``reach_final_time``), counted only when
z has settled (:data:`NANUA_TAIL`); ``holds``: both settled and FORCE's reach time is the
shorter."""


def _hahn_runs(config: Config) -> dict[str, dict[str, Any]]:
    planned = cases(config, signals=["earthquake"], controllers=list(HAHN_ORDER), plant=_HAHN["plant"], t_end=_HAHN["t_end"])
    return {c.label: dict(c.arguments) for c in planned}


def _hahn_judge(results: Mapping[str, Result]) -> dict[str, Any]:
    q = {name: (quality(r).q_x if r.status == "completed" and len(r.t) >= 2 else math.nan) for name, r in results.items()}
    out: dict[str, Any] = {f"q_x_{name}": value for name, value in q.items()}
    finite = {n: v for n, v in q.items() if math.isfinite(v)}
    order = tuple(sorted(finite, key=finite.__getitem__))
    out["order"] = " < ".join(order)
    out["holds"] = order == HAHN_ORDER
    out["note"] = "; ".join(f"{n} {r.status}: {r.error}" for n, r in results.items() if r.status != "completed")
    return out


HAHN = Conclusion(
    name="hahn",
    claim="Hahn's earthquake (16 s, x, y, z) on NMNPLV: q_x orders PD < CF-RM < MS < FL-RMNP, as in Hahn Fig. 6b",
    preset="hahn-map",
    columns=(*((f"q_x_{n}", f"q_x {n}", "{:.1f}") for n in HAHN_ORDER), ("order", "order of q_x", "{}")),
    runs=_hahn_runs,
    judge=_hahn_judge,
)
"""Hahn's classes on the earthquake: q_x (Hahn eq. 25a, :func:`servohex.quality`) of PD, CF-RM,
MS and FL-RMNP, one controller of each class of Hahn's figures; ``holds``: the order is
:data:`HAHN_ORDER`."""

CONCLUSIONS = {c.name: c for c in (NANUA, HAHN)}
"""The conclusions :func:`sweep` knows, by name."""


# --- sweeps ---------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Sweep:
    """A conclusion rerun with one preset value moved (see :func:`sweep`)."""

    conclusion: Conclusion
    key: str
    """The moved value's dotted key."""
    scaled: tuple[str, ...]
    """Keys moved in proportion to it."""
    base: float
    """Its value in the config the sweep started from."""
    estimate: PresetValue | None
    """Its line in the conclusion's preset (marker, note, range), None without one."""
    rows: list[dict[str, Any]]
    """Per value: ``value``, the RK4 ``substeps`` its runs took (each count once) and the
    conclusion's metrics, ``holds`` among them."""
    results: list[dict[str, Result]]
    """Per value: {run label: result}."""
    wall_time: float
    """Wall-clock time of all runs (s)."""

    def markdown(self) -> str:
        """The rows as a Markdown table: the value, the conclusion's metrics, the RK4 substeps
        the runs took, whether the conclusion holds; the base value in bold."""
        columns = self.conclusion.columns
        head = [self.key, *(h for _, h, _ in columns), "RK4 substeps", "holds"]
        align = ["---:", *("---" if f == "{}" else "---:" for _, _, f in columns), "---:", "---"]
        lines = ["| " + " | ".join(head) + " |", "|" + "|".join(align) + "|"]
        for row in self.rows:
            value = f"{row['value']:g}"
            cells = [f"**{value}**" if row["value"] == self.base else value]
            cells += [_cell(row[k], f) for k, _, f in columns]
            cells.append(", ".join(map(str, row["substeps"])) or "—")
            cells.append(("yes" if row["holds"] else "**no**") + (f" ({row['note']})" if row["note"] else ""))
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines)


def _cell(value: Any, form: str) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return "—"
    if form == "µm":
        return f"{value * 1e6:.3g}"
    return form.format(value)


def sweep(
    conclusion: Conclusion | str,
    key: str,
    values: Sequence[float],
    *,
    config: Config | str | os.PathLike[str] | None = None,
    scaled: Sequence[str] = (),
    progress: Progress | None = None,
) -> Sweep:
    """Reruns ``conclusion`` (a :class:`Conclusion` or a name of :data:`CONCLUSIONS`) once
    for each of ``values`` of the numeric config value ``key``, all runs in parallel
    (:func:`servohex.simulate_many`).

    Args:
        conclusion: what to rerun.
        key: dotted key of a number in the config, e.g. ``"pneumatic.valve.natural_frequency"``.
        values: the values of ``key`` (in its units), at most :data:`MAX_LEVELS`.
        config: the config to start from; default the conclusion's preset.
        scaled: keys that move in proportion to ``key`` (each multiplied by value / base),
            e.g. ``friction.static_force`` with ``friction.coulomb``, or ``payload.inertia``
            with ``payload.mass``.
        progress: called as batches of runs finish (see :data:`servohex.compare.Progress`).

    Returns:
        A :class:`Sweep`: per value the conclusion's metrics and whether it holds.

    Raises:
        ArgumentError: an unknown conclusion, a key that is not a number of the config, no
            values, too many, a non-finite one, or a scaled key that is missing or whose
            base value is 0.
        ConfigError: a value outside what the config accepts (naming the field and range).
    """
    begin = time.perf_counter()
    if isinstance(conclusion, str):
        if conclusion not in CONCLUSIONS:
            raise _core.ArgumentError(f"argument: conclusion {conclusion!r} is not known; known: {', '.join(CONCLUSIONS)}")
        conclusion = CONCLUSIONS[conclusion]
    cfg = config if isinstance(config, Config) else load(conclusion.preset if config is None else config)
    tree = cfg.to_dict()
    base = _number_at(tree, key, "key")
    levels = _levels(values)
    factors = {}
    for other in scaled:
        current = _value_at(tree, other, "scaled key")
        if base == 0.0:
            raise _core.ArgumentError(f"argument: {key} = 0 in the config: scaled keys {list(scaled)} cannot move in proportion to it")
        factors[other] = np.asarray(current, dtype=np.float64)
    configs = [cfg.replace({key: v, **{k: (f * (v / base)).tolist() for k, f in factors.items()}}) for v in levels]
    planned = [Case(f"{key}={v!r}", label, arguments) for v, c in zip(levels, configs, strict=True) for label, arguments in conclusion.runs(c).items()]
    results = run_cases(planned, progress=progress)
    per_level = [{label: r for (tag, label), r in results.items() if tag == f"{key}={v!r}"} for v in levels]
    rows = [{"value": v, "substeps": _substeps(runs), **conclusion.judge(runs)} for v, runs in zip(levels, per_level, strict=True)]
    marked = next((p for p in preset_values(conclusion.preset) if p.key == key), None)
    return Sweep(
        conclusion=conclusion, key=key, scaled=tuple(scaled), base=base, estimate=marked, rows=rows, results=per_level, wall_time=time.perf_counter() - begin
    )


def _substeps(runs: Mapping[str, Result]) -> tuple[int, ...]:
    """The RK4 substeps the runs of one level took, each count once: a moved value can make
    the start check raise them (``simulation.step_check = "raise"``)."""
    return tuple(sorted({int(r.options["substeps"]) for r in runs.values() if r.options.get("substeps") is not None}))


def _value_at(tree: Mapping[str, Any], key: str, what: str) -> Any:
    node: Any = tree
    for part in str(key).split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise _core.ArgumentError(f"argument: {what} {key!r} is not in the config")
        node = node[part]
    return node


def _number_at(tree: Mapping[str, Any], key: str, what: str) -> float:
    value = _value_at(tree, key, what)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _core.ArgumentError(f"argument: {what} {key!r} holds {value!r}; a sweep moves a single number")
    return float(value)


def _levels(values: Sequence[float]) -> list[float]:
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
        raise _core.ArgumentError(f"argument: values = {values!r}: expected a list of numbers")
    if not 1 <= len(values) <= MAX_LEVELS:
        raise _core.ArgumentError(f"argument: values has {len(values)} entries; expected 1 to {MAX_LEVELS}")
    levels = []
    for v in values:
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise _core.ArgumentError(f"argument: values holds {v!r}; expected numbers") from None
        if not math.isfinite(x):
            raise _core.ArgumentError(f"argument: values holds {v!r}; expected finite numbers")
        levels.append(x)
    if len(set(levels)) != len(levels):
        raise _core.ArgumentError(f"argument: values {levels} repeat a value")
    return levels


# --- the sweeps of docs/reproduction.md -------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """One documented sweep: the arguments of :func:`sweep`, and overrides of the preset it
    starts from (``base``, e.g. a retuning at another valve)."""

    conclusion: str
    key: str
    values: tuple[float, ...]
    scaled: tuple[str, ...] = ()
    base: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def run(self, progress: Progress | None = None) -> Sweep:
        """:func:`sweep` with these arguments."""
        start = CONCLUSIONS[self.conclusion].preset
        config = load(start).replace(dict(self.base)) if self.base else None
        return sweep(self.conclusion, self.key, self.values, config=config, scaled=self.scaled, progress=progress)


DOCUMENTED = (
    SweepSpec("nanua", "hydraulic.proportional_valve.natural_frequency", (628.0, 942.0, 1257.0, 1400.0, 1571.0, 3142.0, 6283.0)),
    SweepSpec("nanua", "hydraulic.proportional_valve.damping", (0.5, 0.7, 0.85, 1.0)),
    SweepSpec("nanua", "control.force.force_bandwidth", (1000.0, 2000.0, 3000.0, 4000.0), base={"hydraulic.proportional_valve.natural_frequency": 942.0}),
    SweepSpec(
        "nanua",
        "control.force.force_bandwidth",
        (500.0, 800.0, 1000.0, 1200.0),
        base={"hydraulic.proportional_valve.natural_frequency": 942.0, "control.force.natural_frequency": 300.0},
    ),
    SweepSpec("nanua", "hydraulic.servovalve.natural_frequency", (628.0, 942.0, 1257.0)),
    SweepSpec("nanua", "hydraulic.leakage", (1e-12, 2e-12, 5e-12, 1e-11)),
    SweepSpec("hahn", "pneumatic.valve.natural_frequency", (377.0, 503.0, 628.0, 785.0)),
    SweepSpec("hahn", "pneumatic.valve.damping", (0.6, 0.7, 0.9)),
    SweepSpec("hahn", "friction.coulomb", (20.0, 30.0, 45.0, 60.0), scaled=("friction.static_force",)),
    SweepSpec("hahn", "friction.viscous", (5.0, 20.0, 40.0, 50.0)),
    SweepSpec("hahn", "pneumatic.dead_volume_i", (2e-6, 5e-6, 1e-5), scaled=("pneumatic.dead_volume_ii",)),
    SweepSpec("hahn", "payload.mass", (5.0, 20.0, 45.0, 70.0), scaled=("payload.inertia",)),
    SweepSpec("hahn", "pneumatic.supply_pressure", (6e5, 6.5e5, 7e5)),
)
"""The sweeps whose tables ``docs/reproduction.md`` shows (``python -m
servohex.sensitivity``): each estimate a conclusion rests on, over at least its plausible
range (the preset's ``range a–b``) with the preset value among the levels; the proportional
valve also beyond it, towards an ideal valve; and FORCE's force loop retuned at the
servovalve's 150 Hz, with the preset's task-space poles and with faster ones."""


def main(argv: Sequence[str] | None = None) -> int:
    """Runs :data:`DOCUMENTED` and prints each sweep's table (Markdown) with its wall time;
    progress on stderr."""
    del argv
    begin = time.perf_counter()
    for spec in DOCUMENTED:
        s = spec.run(progress=lambda done, total, *_, key=spec.key: print(f"  {key}: {done}/{total} runs", file=sys.stderr, flush=True))
        base = ", ".join(f"{k} = {v:g}" for k, v in spec.base.items())
        scaled = f", moving {', '.join(spec.scaled)} in proportion" if spec.scaled else ""
        print(f"### {spec.conclusion}: {spec.key}{scaled}" + (f" (at {base})" if base else ""))
        if s.estimate is not None:
            print(f"\npreset line {s.estimate.line}: {s.estimate.marker}: {s.estimate.note}")
        print()
        print(s.markdown())
        print(f"\n{len(s.rows)} levels, {sum(len(r) for r in s.results)} runs, {s.wall_time:.1f} s\n")
    print(f"total {time.perf_counter() - begin:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
