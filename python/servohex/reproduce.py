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

from . import figures, signals as _signals
from .compare import HAHN_REPRESENTATIVES, SIGNALS, Case, Comparison, Progress, _file_name, available, cases, run_cases, write_table
from .config import Config, load
from .quality import quality, step_metrics
from .result import Result

__all__ = ["HAHN_CONTROLLERS", "NANUA_CONTROLLERS", "NANUA_SETTLE", "SWEEP_POLE_SCALES", "Study", "hahn2005", "nanua"]

HAHN_CONTROLLERS = ("PD", "MS", "PVG", "CF-LM", "CF-RM", "CF-NM", "FL-LMLP", "GS-LMLP", "FL-RMNP", "SM")
"""Wanted for :func:`hahn2005`: the controllers of Hahn Table 2 plus PD, MS, PVG and SM;
those the core does not register yet are skipped with a note."""

SWEEP_POLE_SCALES = (0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 3.0)
"""Factors on all ``[control.fl] poles`` of the preset scanned for the tuned sine sweep
(Hahn Fig. 9), mostly towards faster error dynamics for the fast command; even x3 keeps the
fastest pole (-180 rad/s) well below the 628 rad/s valve mode that FL-RMNP neglects."""

NANUA_CONTROLLERS = (("RATE", "servovalve"), ("FORCE", "proportional"), ("FORCE-FF", "proportional"))
"""Nanua's schemes and the hydraulic valve each drives: the rate-based scheme the two-stage
servovalve, the force-based ones the proportional valve."""

NANUA_SETTLE = 3.0
"""Settle time of :func:`nanua` (s): each scheme holds the home pose this long before
t = 0, so that the step starts from the closed loop's rest. On nanua-hydraulic RATE's
creep towards the standing error that opens the servovalves against the piston leakage
(+0.28 mm) is then 0.03 µm per 0.1 s (0.6 µm at 0.5 s, 0.1 µm at 2 s), FORCE's sag under
the weight (-0.20 mm) 0.004 µm: far below 1 % of the 2 mm step (20 µm)."""


@dataclasses.dataclass(frozen=True)
class Study:
    """What a reproduction produced."""

    rows: list[dict[str, Any]]
    """The summary table, one row per run."""
    results: dict[tuple[str, str], Result]
    """(signal, label) -> Result of every run."""
    notes: list[str]
    """What was skipped or chosen, in words."""
    paths: list[Path]
    """Files written."""
    wall_time: float
    """Wall-clock time of the study, runs and files (s)."""


def hahn2005(
    out: str | os.PathLike[str],
    *,
    config: Config | str | os.PathLike[str] = "hahn-map",
    plant: str = "NMNPLV",
    signals: Sequence[str] = SIGNALS,
    controllers: Sequence[str] = HAHN_CONTROLLERS,
    figure_controllers: Sequence[str] = HAHN_REPRESENTATIVES,
    sweep_scales: Sequence[float] = SWEEP_POLE_SCALES,
    t_end: float | None = None,
    progress: Progress | None = None,
) -> Study:
    """Hahn sec. 4 on ``plant`` of ``config``, written under ``out``.

    Every command input of ``signals`` (default all of :data:`~servohex.compare.SIGNALS`
    with their default durations: earthquake and sine sweep 16 s as in the paper) × every
    registered controller of ``controllers``, all in one parallel batch with the preset
    gains. The time-history figures (Figs. 6–8, 10) show ``figure_controllers``, the
    quality bars (Fig. 11) and ``summary.csv``/``summary.md`` all runs. When the sine sweep
    and FL-RMNP take part, FL-RMNP also runs the sweep with ``[control.fl] poles`` scaled
    by each of ``sweep_scales``; the scale with the largest √(q_x q_ẍ) of the completed
    runs is chosen (trajectory and acceleration tracking weighted alike: a factor gained in
    one index counts as much as the same factor lost in the other) (``sweep_tuning.csv``/``.md``, and ``sine_sweep_tuned_tracking.png`` in the
    layout of Fig. 9). ``t_end`` (s) shortens every run (for quick checks).
    """
    begin = time.perf_counter()
    out = Path(out)
    cfg = config if isinstance(config, Config) else load(config)
    present, missing = available(controllers)
    notes = [f"skipped, not registered in this core: {', '.join(missing)}"] if missing else []
    planned = cases(cfg, signals=signals, controllers=present, plant=plant, t_end=t_end)
    tuning = "sine_sweep" in [s.replace("-", "_") for s in signals] and "FL-RMNP" in present
    scan: dict[str, float] = {}
    if tuning:
        sweep = next(c.arguments["signal"] for c in planned if c.signal == "sine_sweep")
        poles = np.asarray(cfg.to_dict()["control"]["fl"]["poles"], dtype=np.float64)
        for scale in sorted({1.0, *map(float, sweep_scales)}):
            if scale == 1.0:
                scan["FL-RMNP"] = 1.0  # the preset run of the main table
                continue
            label = f"FL-RMNP poles x{scale:g}"
            scan[label] = float(scale)
            tuned = cfg.replace({"control.fl.poles": (poles * scale).tolist()})
            planned.append(Case("sine_sweep", label, {"config": tuned, "signal": sweep, "plant": plant, "controller": "FL-RMNP", "t_end": t_end}))
    results = run_cases(planned, progress=progress)
    main = {k: r for k, r in results.items() if k[1] in present}
    comparison = Comparison.of(cfg.name, plant, main, skipped=missing, wall_time=time.perf_counter() - begin)
    paths = comparison.write(out, figure_labels=figure_controllers, stem="quality")
    rows = comparison.rows()
    if tuning:
        scan_rows = []
        for label, scale in scan.items():
            r = results[("sine_sweep", label)]
            q = quality(r) if len(r.t) >= 2 else None
            scan_rows.append({
                "scale": scale,
                "poles": " ".join(f"{p:g}" for p in poles[0] * scale),
                "status": r.status,
                "q_x": math.nan if q is None else q.q_x,
                "q_xdd": math.nan if q is None else q.q_xdd,
                "error": r.error or "",
            })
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
            tuned_row = Comparison.of(cfg.name, plant, {("sine_sweep", best_label): results[("sine_sweep", best_label)]}).rows()[0]
            tuned_row["controller"] = f"FL-RMNP tuned (poles x{best['scale']:g})"
            rows.append(tuned_row)
            # Hahn Figs. 8b and 9 side by side: the preset run and every scanned scale
            fig9 = {(f"poles x{sc:g}" + (" (chosen)" if lb == best_label else "")): results[("sine_sweep", lb)] for lb, sc in scan.items()}
            path = out / "sine_sweep_tuned_tracking.png"
            figures.tracking(fig9, title=f"{cfg.name}, {plant}: FL-RMNP on the sine sweep, [control.fl] poles scaled (Hahn Fig. 9)", path=path)
            paths.append(path)
        else:
            notes.append("tuned sine sweep (Fig. 9): no scanned pole scale completed the sweep")
        for label in scan:
            if label != "FL-RMNP":
                paths.append(results[("sine_sweep", label)].save(out / "results" / f"sine_sweep__{_file_name(label)}.parquet"))
        paths += write_table(
            scan_rows,
            out / "sweep_tuning",
            title=f"{cfg.name}, {plant}: FL-RMNP on the sine sweep, [control.fl] poles scaled",
            columns=(("scale", "pole scale", "{:g}"), ("poles", "poles per DOF (rad/s)", "{}"), ("status", "status", "{}"),
                     ("q_x", "q_x (1/(m s))", "{:.4g}"), ("q_xdd", "q_ẍ (1/(m/s))", "{:.4g}"), ("error", "error", "{}")),
            notes=notes[-1:],
        )
    elapsed = time.perf_counter() - begin
    notes.append(f"{len(results)} runs, wall time {elapsed:.1f} s")
    paths += write_table(rows, out / "summary", title=f"{cfg.name}, {plant}: Hahn 2005 sec. 4 reproduced", notes=notes)
    return Study(rows=rows, results=results, notes=notes, paths=paths, wall_time=time.perf_counter() - begin)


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
) -> Study:
    """Nanua's step of the table height (:func:`servohex.signals.step` with its defaults:
    +2 mm at 0.1 s) on ``plant`` of ``config``, RK4 with ``substeps`` steps per 1 ms sample
    for ``t_end`` s, for each scheme of :data:`NANUA_CONTROLLERS` the core registers. Nanua's
    table is at rest when the step comes, so each run first settles for ``settle`` s with
    the home pose held (see :data:`NANUA_SETTLE` and ``settle`` of
    :func:`servohex.simulate`): the step starts from the closed loop's rest, standing error
    included, not from the plant's equilibrium with centred valves.

    Writes under ``out``: ``results/step__<controller>.parquet``, ``step_responses.png``
    (x, y, z per scheme) and ``step.csv``/``step.md`` with, per scheme, the reach times
    of z − z(t_s) after the step command t_s (first time within ``band`` of the step of the
    run's own final change, and of the step), the standing offset at t_s, overshoot,
    steady-state error (command − z at the end) and the largest motion in x and y (see
    :func:`servohex.quality.step_metrics`).
    """
    begin = time.perf_counter()
    out = Path(out)
    cfg = config if isinstance(config, Config) else load(config)
    wanted = NANUA_CONTROLLERS
    present, missing = available([n for n, _ in wanted])
    notes = [f"skipped, not registered in this core: {', '.join(missing)}"] if missing else []
    step = _signals.step(home=cfg)
    planned = [
        Case("step", name, {"config": cfg, "signal": step, "plant": plant, "controller": name, "hydraulic_valve": valve,
                            "t_end": t_end, "substeps": substeps, "settle": settle})
        for name, valve in wanted
        if name in present
    ]
    results = run_cases(planned, progress=progress)
    (out / "results").mkdir(parents=True, exist_ok=True)
    paths = [r.save(out / "results" / f"step__{label}.parquet") for (_, label), r in results.items()]
    rows = []
    for (_, label), r in results.items():
        m = step_metrics(r, band=band)
        rows.append({"controller": label, "valve": r.options["hydraulic_valve"], "status": r.status, **m.to_dict(), "error": r.error or ""})
    runs = {label: r for (_, label), r in results.items()}
    path = out / "step_responses.png"
    figures.step_responses(runs, step_time=float(step.params["time"]), path=path)
    paths.append(path)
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
    notes.append(f"step of {step.params['height']:g} m in z at t = {step.params['time']:g} s, after settling {settle:g} s at the home pose; "
                 "times and changes from the step command")
    paths += write_table(rows, out / "step", title=f"{cfg.name}, {plant}: Nanua's step, rate- against force-based control", columns=columns, notes=notes)
    return Study(rows=rows, results=results, notes=notes, paths=paths, wall_time=time.perf_counter() - begin)

