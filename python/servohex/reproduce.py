"""The simulation studies of the seeds, rerun on the shipped presets, with their figures and
tables.

- :func:`hahn2005` — Hahn sec. 4: every command input × every controller on NMNPLV with the
  preset gains held fixed across inputs, the figures of Figs. 6–8, 10 and 11, one summary
  table, and the tuned sine-sweep case of Fig. 9 (a scan of the FL pole scale).
- :func:`nanua` — Nanua's table-height step: RATE against FORCE and FORCE-FF on the
  hydraulic plant, the x, y, z responses (Nanua Figs. 5–10) and a table of reach times,
  overshoot, steady-state error and cross-coupling.

>>> from servohex import reproduce
>>> study = reproduce.nanua("out/nanua")
>>> names = [row["controller"] for row in study.rows]  # RATE, FORCE, FORCE-FF

Both keep their folder as a study folder (:mod:`servohex.manifest`): every run's result is
saved as soon as its batch returns, ``manifest.json`` says what is finished and whether the
study is complete, and ``resume=True`` finishes an interrupted study, running only what is
missing.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _core, figures, signals as _signals
from .compare import (
    HAHN_REPRESENTATIVES,
    SIGNALS,
    Case,
    Comparison,
    Progress,
    Timings,
    Write,
    cases,
    run_cases,
    saved_results,
    table_paths,
    write_all,
    write_table,
)
from .config import Config, load
from .manifest import Manifest
from .quality import quality, step_metrics
from .result import Result
from .simulation import controller_name, controllers as hosted_controllers

__all__ = [
    "FAIR_BUDGET",
    "FAIR_OBJECTIVE",
    "HAHN_CONTROLLERS",
    "HAHN_DECIMATION",
    "NANUA_CONTROLLERS",
    "NANUA_SETTLE",
    "NANUA_VALVE_FREQUENCIES",
    "SWEEP_POLE_SCALES",
    "Fair",
    "Study",
    "hahn2005",
    "nanua",
    "nanua_fair",
]

HAHN_CONTROLLERS = ("PD", "MS", "PVG", "CF-LM", "CF-RM", "CF-NM", "FL-LMLP", "GS-LMLP", "FL-RMNP", "SM")
"""The controllers of :func:`hahn2005`: those of Hahn Table 2 plus PD, MS, PVG and SM
(each must be registered: an unknown name is an error)."""

SWEEP_POLE_SCALES = (0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 3.0)
"""Factors on all ``[control.fl] poles`` of the preset scanned for the tuned sine sweep
(Hahn Fig. 9), mostly towards faster error dynamics for the fast command; even x3 keeps the
fastest pole (-180 rad/s) well below the 628 rad/s valve mode that FL-RMNP neglects."""

HAHN_DECIMATION = 2
"""Samples recorded by :func:`hahn2005` by default: every 2nd of the 1 ms controller samples
(500 Hz, far above the 16 Hz of the sine sweep), which halves the result files (about 200 MB
for the whole study). The quality indices move by less than 0.2 % (q_x in the fifth digit)
against recording every sample (``decimation=1``)."""

NANUA_CONTROLLERS = (("RATE", "servovalve"), ("FORCE", "proportional"), ("FORCE-FF", "proportional"))
"""Nanua's schemes and the hydraulic valve each drives: the rate-based scheme the two-stage
servovalve, the force-based ones the proportional valve."""

NANUA_SETTLE = 3.0
"""Settle time of :func:`nanua` (s): each scheme holds the home pose this long before
t = 0, so that the step starts from the closed loop's rest. On nanua-hydraulic RATE's
creep towards the standing error that opens the servovalves against the piston leakage
(+0.28 mm) is then 0.03 µm per 0.1 s (0.6 µm at 0.5 s, 0.1 µm at 2 s), FORCE's sag under
the weight (-0.20 mm) 0.004 µm: far below 1 % of the 2 mm step (20 µm)."""


FAIR_BUDGET = 40
"""Trials per controller and command input of a fair comparison (``--fair``): each is tuned
by the same optimiser (:func:`servohex.study.tuning.tune`, TPE, seed 1) with this budget."""

FAIR_OBJECTIVE = "sqrt(q_x*q_xdd)"
"""Objective of the fair comparison of :func:`hahn2005`: trajectory and acceleration
tracking weighted alike, as the Fig. 9 scan chooses."""

NANUA_VALVE_FREQUENCIES = (628.0, 942.0, 1257.0, 1571.0)
"""Natural frequencies of the proportional valve (rad/s) over which :func:`nanua` compares
the tuned schemes (``--fair``): the plausible range of the preset's estimate, 100–250 Hz."""


@dataclasses.dataclass(frozen=True)
class Fair:
    """How a fair comparison tunes: the same budget, objective, direction and constraints
    for every controller, on its own tunable parameters (:mod:`servohex.study.tunables`)."""

    budget: int = FAIR_BUDGET
    objective: str = FAIR_OBJECTIVE
    direction: str = "maximize"
    constraints: tuple[str, ...] = ()
    seed: int = 1
    cluster: Any = None

    def arguments(self) -> dict[str, Any]:
        return {"budget": self.budget, "objective": self.objective, "direction": self.direction, "constraints": list(self.constraints), "seed": self.seed}


@dataclasses.dataclass(frozen=True)
class Study:
    """What a reproduction produced."""

    rows: list[dict[str, Any]]
    """The summary table, one row per run."""
    results: dict[tuple[str, str], Result]
    """(signal, label) -> Result of every run."""
    notes: list[str]
    """What was chosen or loaded from an earlier attempt, in words."""
    paths: list[Path]
    """Files written (results first)."""
    wall_time: float
    """Wall-clock time of the study, runs and files (s)."""
    timings: Timings = dataclasses.field(default_factory=Timings)
    """Where the time went (simulating, saving results, figures, tables)."""


def hahn2005(
    out: str | os.PathLike[str],
    *,
    config: Config | str | os.PathLike[str] = "hahn-map",
    plant: str = "NMNPLV",
    signals: Sequence[str] = SIGNALS,
    controllers: Sequence[Any] = HAHN_CONTROLLERS,
    figure_controllers: Sequence[str] = HAHN_REPRESENTATIVES,
    sweep_scales: Sequence[float] = SWEEP_POLE_SCALES,
    t_end: float | None = None,
    progress: Progress | None = None,
    resume: bool = False,
    fair: Fair | None = None,
    decimation: int = HAHN_DECIMATION,
    no_results: bool = False,
) -> Study:
    """Hahn sec. 4 on ``plant`` of ``config``, written under ``out``.

    Every command input of ``signals`` (default all of :data:`~servohex.compare.SIGNALS`
    with their default durations: earthquake and sine sweep 16 s as in the paper) × every
    controller of ``controllers``, in parallel batches with the preset gains. The
    time-history figures (Figs. 6–8, 10) show ``figure_controllers``, the quality bars
    (Fig. 11) and ``summary.csv``/``summary.md`` all runs. When the sine sweep and FL-RMNP
    take part, FL-RMNP also runs the sweep with ``[control.fl] poles`` scaled by each of
    ``sweep_scales``; the scale with the largest √(q_x q_ẍ) of the completed runs is chosen
    (trajectory and acceleration tracking weighted alike: a factor gained in one index
    counts as much as the same factor lost in the other) (``sweep_tuning.csv``/``.md``, and
    ``sine_sweep_tuned_tracking.png`` in the layout of Fig. 9). ``t_end`` (s) shortens every
    run (for quick checks). Every run records every ``decimation``-th sample
    (:data:`HAHN_DECIMATION`); ``no_results=True`` keeps no result files, only the figures
    and tables (an interrupted study then resumes from nothing).

    ``out`` is a study folder (:mod:`servohex.manifest`): each run is saved to
    ``out/results`` as its batch returns; ``resume=True`` finishes an interrupted study
    with the same arguments, running only the runs it has not saved.

    With ``fair`` (:class:`Fair`) every controller is also tuned for every command input by
    the same optimiser with the same budget and objective (``out/fair/<signal>/<controller>``,
    each a tuning catalogue with its ``best.toml``, resumed by running again), and
    ``fair.csv``/``fair.md`` rank the controllers per input by the objective with the preset
    designs and with the tuned ones.

    Raises:
        ArgumentError: an unknown controller or signal name; ``resume`` without a study in
            ``out`` or of one with other arguments; a new study into a folder that holds
            an incomplete one.
        KeyboardInterrupt: interrupted (Ctrl-C): the finished runs are saved, the manifest
            says ``"incomplete"``, ``exc.manifest`` is the
            :class:`~servohex.manifest.Manifest`.
    """
    begin = time.perf_counter()
    out = Path(out)
    cfg = config if isinstance(config, Config) else load(config)
    shown = [controller_name(c) for c in figure_controllers]
    planned = cases(cfg, signals=signals, controllers=_controllers(controllers), plant=plant, t_end=t_end, decimation=decimation)
    names = list(dict.fromkeys(c.label for c in planned))
    signal_names = list(dict.fromkeys(c.signal for c in planned))
    tuning = "sine_sweep" in signal_names and "FL-RMNP" in names
    scan: dict[str, float] = {}
    poles = np.asarray(cfg.to_dict()["control"]["fl"]["poles"], dtype=np.float64)
    if tuning:
        sweep = next(c.arguments["signal"] for c in planned if c.signal == "sine_sweep")
        for scale in sorted({1.0, *map(float, sweep_scales)}):
            if scale == 1.0:
                scan["FL-RMNP"] = 1.0  # the preset run of the main table
                continue
            label = f"FL-RMNP poles x{scale:g}"
            scan[label] = float(scale)
            tuned = cfg.replace({"control.fl.poles": (poles * scale).tolist()})
            planned.append(
                Case("sine_sweep", label, {"config": tuned, "signal": sweep, "plant": plant, "controller": "FL-RMNP", "t_end": t_end, "decimation": decimation})
            )
    arguments: dict[str, Any] = {"signals": signal_names, "controllers": names, "plant": plant, "t_end": t_end, "sweep_scales": list(scan.values())}
    if decimation != 1:
        arguments["decimation"] = decimation
    if no_results:
        arguments["results"] = False
    if fair is not None:
        arguments["fair"] = fair.arguments()
    manifest = Manifest.open(out, study="hahn2005", arguments=arguments, config=cfg, planned=len(planned), resume=resume)
    timings = Timings()
    try:
        results = run_cases(planned, progress=progress, manifest=None if no_results else manifest, timings=timings)
        main = {k: r for k, r in results.items() if k[1] in names}
        comparison = Comparison.of(cfg.name, plant, main, wall_time=time.perf_counter() - begin)
        steps = comparison.writes(out, figure_labels=shown, stem="quality")
        rows = comparison.rows()
        notes = list(manifest.notes)
        if tuning:
            steps += _sweep_tuning(cfg.name, plant, out, results, scan, poles, rows, notes)
        notes.append(
            f"{len(results)} runs, complete; wall time of the runs {time.perf_counter() - begin:.1f} s"
            + (f"; one sample in {decimation} recorded" if decimation != 1 else "")
            + ("; results not kept" if no_results else "")
        )
        if fair is not None:
            from .study.tunables import tunable

            own = [n for n in names if n in hosted_controllers(cfg) and tunable(n)]
            # the tunings record as the main table does, so that their trial 0 is its run
            recorded = {"options": {"decimation": decimation}} if decimation != 1 else {}
            pairs = [(sig, cfg, name, {"plant": plant, "t_end": t_end, **recorded}) for sig in signal_names for name in own]
            fair_rows = _fair(out, pairs, fair, progress)
            steps.append(_fair_table(out / "fair", fair_rows, title=f"{cfg.name}, {plant}: preset against tuned designs, {fair.budget} trials each", fair=fair))
        summary = out / "summary"
        steps.append(Write(table_paths(summary), lambda: write_table(rows, summary, title=f"{cfg.name}, {plant}: Hahn 2005 sec. 4 reproduced", notes=notes)))
        paths = write_all(steps, progress=progress, manifest=manifest, timings=timings)
        manifest.finish()
    except KeyboardInterrupt as exc:
        raise manifest.interrupted(exc) from None
    saved = saved_results(manifest, results, no_results)
    return Study(rows=rows, results=results, notes=notes, paths=saved + paths, wall_time=time.perf_counter() - begin, timings=timings)


def _controllers(wanted: Sequence[Any]) -> list[Any]:
    # registered names as registered (case-insensitive, once each); controllers of your own as given
    entries = list(dict.fromkeys(controller_name(c) if isinstance(c, str) and ":" not in c else c for c in wanted))
    if not entries:
        raise _core.ArgumentError("argument: controllers is empty: expected at least one controller name")
    return entries


def _sweep_tuning(
    config: str,
    plant: str,
    out: Path,
    results: dict[tuple[str, str], Result],
    scan: dict[str, float],
    poles: np.ndarray,
    rows: list[dict[str, Any]],
    notes: list[str],
) -> list[Write]:
    """The tuned sine sweep (Hahn Fig. 9): the scan table, the chosen scale appended to
    ``rows`` and described in ``notes``, and the steps that write its figure and table."""
    steps = []
    scan_rows: list[dict[str, Any]] = []
    for label, scale in scan.items():
        r = results[("sine_sweep", label)]
        q = quality(r) if len(r.t) >= 2 else None
        scan_rows.append(
            {
                "scale": scale,
                "poles": " ".join(f"{p:g}" for p in poles[0] * scale),
                "status": r.status,
                "q_x": math.nan if q is None else q.q_x,
                "q_xdd": math.nan if q is None else q.q_xdd,
                "error": r.error or "",
            }
        )
    completed = [row for row in scan_rows if row["status"] == "completed" and math.isfinite(row["q_xdd"])]
    if completed:
        best = max(completed, key=lambda row: math.sqrt(row["q_x"] * row["q_xdd"]))
        best_label = next(lb for lb, sc in scan.items() if sc == best["scale"])
        preset = next(row for row in scan_rows if row["scale"] == 1.0)
        notes.append(
            f"tuned sine sweep (Fig. 9): of the pole scales {', '.join(f'x{sc:g}' for sc in scan.values())}: "
            f"x{best['scale']:g} (per DOF {best['poles']} rad/s) gives the largest sqrt(q_x q_xdd): "
            f"q_x {best['q_x']:.4g}, q_xdd {best['q_xdd']:.4g} (preset poles: q_x {preset['q_x']:.4g}, q_xdd {preset['q_xdd']:.4g})"
        )
        tuned_row = Comparison.of(config, plant, {("sine_sweep", best_label): results[("sine_sweep", best_label)]}).rows()[0]
        tuned_row["controller"] = f"FL-RMNP tuned (poles x{best['scale']:g})"
        rows.append(tuned_row)
        # Hahn Figs. 8b and 9 side by side: the preset run and the chosen scale (the table has them all)
        fig9 = {
            (f"poles x{sc:g}" + (" (chosen)" if lb == best_label else " (preset)")): results[("sine_sweep", lb)]
            for lb, sc in scan.items()
            if lb == best_label or sc == 1.0
        }
        path = out / "sine_sweep_tuned_tracking.png"
        title = f"{config}, {plant}: FL-RMNP on the sine sweep, [control.fl] poles scaled (Hahn Fig. 9)"
        steps.append(Write((path,), lambda: figures.tracking(fig9, title=title, path=path)))
    else:
        notes.append("tuned sine sweep (Fig. 9): no scanned pole scale completed the sweep")
    stem = out / "sweep_tuning"
    note = notes[-1:]
    steps.append(
        Write(
            table_paths(stem),
            lambda: write_table(
                scan_rows,
                stem,
                title=f"{config}, {plant}: FL-RMNP on the sine sweep, [control.fl] poles scaled",
                columns=(
                    ("scale", "pole scale", "{:g}"),
                    ("poles", "poles per DOF (rad/s)", "{}"),
                    ("status", "status", "{}"),
                    ("q_x", "q_x (1/(m s))", "{:.4g}"),
                    ("q_xdd", "q_ẍ (1/(m/s))", "{:.4g}"),
                    ("error", "error", "{}"),
                ),
                notes=note,
            ),
        )
    )
    return steps


def nanua(
    out: str | os.PathLike[str],
    *,
    config: Config | str | os.PathLike[str] = "nanua-hydraulic",
    plant: str = "NMHY",
    t_end: float = 0.5,
    substeps: int = 8,
    settle: float = NANUA_SETTLE,
    band: float = 0.02,
    progress: Progress | None = None,
    resume: bool = False,
    fair: Fair | None = None,
    valve_frequencies: Sequence[float] = NANUA_VALVE_FREQUENCIES,
    decimation: int = 1,
    no_results: bool = False,
) -> Study:
    """Nanua's step of the table height (:func:`servohex.signals.step` with its defaults:
    +2 mm at 0.1 s) on ``plant`` of ``config``, RK4 with ``substeps`` steps per 1 ms sample
    for ``t_end`` s, for each scheme of :data:`NANUA_CONTROLLERS`. Nanua's table is at rest
    when the step comes, so each run first settles for ``settle`` s with the home pose held
    (see :data:`NANUA_SETTLE` and ``settle`` of :func:`servohex.simulate`): the step starts
    from the closed loop's rest, standing error included, not from the plant's equilibrium
    with centred valves.

    Writes under ``out``: ``results/step__<controller>.parquet`` (each as soon as it is
    finished, with ``manifest.json``; ``resume=True`` finishes an interrupted study),
    ``step_responses.png`` (x, y, z per scheme) and ``step.csv``/``step.md`` with, per
    scheme, the reach times of z − z(t_s) after the step command t_s (first time within
    ``band`` of the step of the run's own final change, and of the step), the standing
    offset at t_s, overshoot, steady-state error (command − z at the end) and the largest
    motion in x and y (see :func:`servohex.quality.step_metrics`).

    With ``fair`` (:class:`Fair`; :func:`nanua_fair` gives Nanua's objective) each scheme is
    also tuned by the same optimiser with the same budget, the force-based ones at every
    proportional-valve natural frequency of ``valve_frequencies`` (rad/s) and RATE, whose
    servovalve does not change with them, once; ``fair.csv``/``fair.md`` list the reach
    times of the preset and the tuned designs.

    ``decimation`` and ``no_results`` as for :func:`hahn2005` (here every sample is recorded
    by default).

    Raises:
        ArgumentError: a scheme of :data:`NANUA_CONTROLLERS` is not registered; ``resume``
            without a study in ``out`` or of one with other arguments; a new study into a
            folder that holds an incomplete one.
        KeyboardInterrupt: interrupted (Ctrl-C), as for :func:`hahn2005`.
    """
    begin = time.perf_counter()
    out = Path(out)
    cfg = config if isinstance(config, Config) else load(config)
    wanted = [(controller_name(name), valve) for name, valve in NANUA_CONTROLLERS]
    step = _signals.step(home=cfg)
    options: dict[str, Any] = {"t_end": t_end, "substeps": substeps, "settle": settle}
    if decimation != 1:
        options["decimation"] = decimation
    planned = [
        Case("step", name, {"config": cfg, "signal": step, "plant": plant, "controller": name, "hydraulic_valve": valve, **options}) for name, valve in wanted
    ]
    arguments: dict[str, Any] = {"controllers": wanted, "plant": plant, **options, **({"results": False} if no_results else {})}
    if fair is not None:
        arguments["fair"] = {**fair.arguments(), "valve_frequencies": list(map(float, valve_frequencies))}
    manifest = Manifest.open(out, study="nanua", arguments=arguments, config=cfg, planned=len(planned), resume=resume)
    timings = Timings()
    try:
        results = run_cases(planned, progress=progress, manifest=None if no_results else manifest, timings=timings)
        rows = []
        for (_, label), r in results.items():
            m = step_metrics(r, band=band)
            rows.append({"controller": label, "valve": r.options["hydraulic_valve"], "status": r.status, **m.to_dict(), "error": r.error or ""})
        runs = {label: r for (_, label), r in results.items()}
        figure = out / "step_responses.png"
        pct = f"{100 * band:g} %"
        columns = (
            ("controller", "controller", "{}"),
            ("valve", "valve", "{}"),
            ("status", "status", "{}"),
            ("pre_step_offset", "offset at the step (m)", "{:.3g}"),
            ("reach_final_time", f"reach own final value ±{pct} (s)", "{:.4g}"),
            ("reach_command_time", f"reach command ±{pct} (s)", "{:.4g}"),
            ("overshoot", "overshoot (%)", "{:.3g}"),
            ("steady_state_error", "steady-state error (m)", "{:.3g}"),
            ("final_change", "final change (m)", "{:.4g}"),
            ("coupling_x", "max |x − x0| (m)", "{:.3g}"),
            ("coupling_y", "max |y − y0| (m)", "{:.3g}"),
            ("error", "error", "{}"),
        )
        notes = [
            *manifest.notes,
            f"step of {step.params['height']:g} m in z at t = {step.params['time']:g} s, after settling {settle:g} s at the home pose; "
            "times and changes from the step command",
            f"{len(results)} runs, complete",
        ]
        table = out / "step"
        title = f"{cfg.name}, {plant}: Nanua's step, rate- against force-based control"
        steps = [
            Write((figure,), lambda: figures.step_responses(runs, step_time=float(step.params["time"]), path=figure)),
            Write(table_paths(table), lambda: write_table(rows, table, title=title, columns=columns, notes=notes)),
        ]
        if fair is not None:
            settings = {"plant": plant, "signal_params": {}, "options": options}
            pairs = [("step", cfg, "RATE", {**settings, "options": {**options, "hydraulic_valve": "servovalve"}})]
            for f in valve_frequencies:
                at = cfg.replace({"hydraulic.proportional_valve.natural_frequency": float(f)})
                pairs += [(f"step@{f:g}", at, name, {**settings, "options": {**options, "hydraulic_valve": "proportional"}}) for name in ("FORCE", "FORCE-FF")]
            fair_rows = _fair(out, pairs, fair, progress)
            steps.append(
                _fair_table(
                    out / "fair", fair_rows, title=f"{cfg.name}, {plant}: Nanua's step, preset against tuned schemes, {fair.budget} trials each", fair=fair
                )
            )
        paths = write_all(steps, progress=progress, manifest=manifest, timings=timings)
        manifest.finish()
    except KeyboardInterrupt as exc:
        raise manifest.interrupted(exc) from None
    saved = saved_results(manifest, results, no_results)
    return Study(rows=rows, results=results, notes=notes, paths=saved + paths, wall_time=time.perf_counter() - begin, timings=timings)


def nanua_fair(budget: int = FAIR_BUDGET, *, band: float = 0.02, height: float = 0.002, cluster: Any = None) -> Fair:
    """The fair comparison of Nanua's schemes: the reach time of their own final height
    (``reach_final_time``) minimised, subject to the table having settled by the end of the
    run (``step_swing``, the peak-to-peak height over the last 0.1 s, within ``band`` of the
    ``height`` of the step)."""
    return Fair(budget=budget, objective="reach_final_time", direction="minimize", constraints=(f"step_swing <= {band * height!r}",), cluster=cluster)


def _fair(out: Path, pairs: Sequence[tuple[str, Config, str, dict[str, Any]]], fair: Fair, progress: Progress | None) -> list[dict[str, Any]]:
    """Tunes each (tag, config, controller, run settings) of ``pairs`` with ``fair`` into
    ``out/fair/<tag>/<controller>``; one row per pair with the preset design (trial 0) and
    the tuned one."""
    from .manifest import file_name
    from .study import tuning
    from .study.metrics import column

    rows = []
    total = len(pairs) * fair.budget
    for k, (tag, cfg, name, settings) in enumerate(pairs):
        signal = tag.split("@")[0]
        done_before = k * fair.budget

        def report(p: Any, done_before: int = done_before) -> None:
            if progress is not None:
                progress(done_before + p.done, total, "runs")

        t = tuning.tune(
            cfg,
            controller=name,
            out=out / "fair" / file_name(tag) / file_name(name),
            signal=signal,
            signal_params=settings.get("signal_params"),
            plant=settings.get("plant"),
            t_end=settings.get("t_end", settings.get("options", {}).get("t_end")),
            options={k: v for k, v in settings.get("options", {}).items() if k != "t_end"},
            objective=fair.objective,
            direction=fair.direction,
            constraints=fair.constraints,
            budget=fair.budget,
            seed=fair.seed,
            cluster=fair.cluster,
            progress=report,
        )
        metric = [column(m) for m in t.objective.metrics]
        row: dict[str, Any] = {"signal": tag, "controller": name}
        for label, r in (("preset", t.design), ("tuned", t.best or {})):
            row[f"{label}_objective"] = r.get("objective", math.nan) if r.get("feasible", False) else math.nan
            row.update({f"{label}_{m}": r.get(m, math.nan) for m in dict.fromkeys(["q_x", "q_xdd", *metric]) if m != fair.objective})
        row["trial"] = "—" if t.best is None else t.best["trial"]
        row["best"] = "no feasible trial" if t.fragment_path is None else t.fragment_path.relative_to(out).as_posix()
        rows.append(row)
    for label in ("preset", "tuned"):
        for tag in dict.fromkeys(r["signal"] for r in rows):
            same = [r for r in rows if r["signal"] == tag or (tag.startswith("step@") and r["signal"] == "step")]
            ranked = sorted(
                (r for r in same if math.isfinite(r[f"{label}_objective"])), key=lambda r: r[f"{label}_objective"], reverse=fair.direction == "maximize"
            )
            for place, r in enumerate(ranked, start=1):
                if r["signal"] == tag:
                    r[f"{label}_rank"] = place
    for r in rows:
        r.setdefault("preset_rank", 0)
        r.setdefault("tuned_rank", 0)
    return rows


def _fair_table(stem: Path, rows: list[dict[str, Any]], *, title: str, fair: Fair) -> Write:
    """The step that writes ``fair.csv``/``fair.md``."""
    columns = [("signal", "command input", "{}"), ("controller", "controller", "{}")]
    for label in ("preset", "tuned"):
        columns += [(f"{label}_objective", f"{label}: {fair.objective}", "{:.4g}"), (f"{label}_rank", f"{label}: rank", "{}")]
        columns += [
            (k, f"{label}: {k.removeprefix(label + '_')}", "{:.4g}")
            for k in rows[0]
            if k.startswith(label + "_") and k not in (f"{label}_objective", f"{label}_rank")
        ]
    columns += [("trial", "best trial", "{}"), ("best", "tuned design", "{}")]
    goal = f"{fair.direction} {fair.objective}" + (f" subject to {', '.join(fair.constraints)}" if fair.constraints else "")
    notes = [f"every controller tuned by TPE (seed {fair.seed}) with {fair.budget} trials, the preset's design the first: {goal}; rank 0: infeasible"]
    return Write(table_paths(stem), lambda: write_table(rows, stem, title=title, columns=tuple(columns), notes=notes))
