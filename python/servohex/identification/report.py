"""The fit report of an identification: JSON data, markdown, the figures of the measured
against the simulated series and of the residuals, and the identified config as TOML; every
file written atomically (:mod:`servohex.files`)."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import files

if TYPE_CHECKING:
    from .fit import Channel, Identification, ParameterEstimate

__all__ = ["plot_fit", "plot_residuals", "report_dict", "report_markdown", "write_all"]

# series -> (display factor, display unit)
_DISPLAY = {"z": (1e3, "mm"), "p_i": (1e-5, "bar"), "p_ii": (1e-5, "bar"), "acceleration": (1.0, "")}


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def report_dict(fit: Identification) -> dict[str, Any]:
    """JSON-ready: the parameters (start, value, standard error, interval, identifiable and
    why not), the correlations, the singular values, the channels with their noise levels and
    residual RMS, the optimiser's outcome and the cost."""
    return {
        "source": fit.source,
        "model": fit.model,
        "sensitivities": fit.sensitivities,
        "confidence": fit.confidence,
        "parameters": [
            {
                "key": p.key,
                "unit": p.unit,
                "range": [p.range.lo, p.range.hi],
                "scale": p.scale,
                "start": p.start,
                "value": p.value,
                "std": p.std,
                "interval": None if p.interval is None else list(p.interval),
                "identifiable": p.identifiable,
                "reason": p.reason,
                "linearity": None if p.linearity is None else [_finite(x) for x in p.linearity],
                "linear": p.linear,
            }
            for p in fit.parameters
        ],
        "initial_state": [
            {"key": p.key, "unit": p.unit, "start": p.start, "value": p.value, "std": p.std, "identifiable": p.identifiable} for p in fit.initial_state
        ],
        "identified": fit.identified,
        "correlation": fit.correlation.tolist(),
        "singular_values": fit.singular_values.tolist(),
        "singular_vectors": fit.singular_vectors.tolist(),
        "singular_keys": fit.singular_keys,
        "condition_number": _finite(fit.condition_number),
        "residual_variance": fit.residual_variance,
        "samples": fit.samples,
        "channels": [
            {
                "column": c.name,
                "header": c.header,
                "unit": c.unit,
                "noise": c.noise,
                "noise_estimated": c.noise_estimated,
                "rms_start": c.rms_start,
                "rms_fitted": c.rms_fitted,
            }
            for c in fit.channels
        ],
        "converged": fit.converged,
        "message": fit.message,
        "rounds": fit.rounds,
        "evaluations": fit.evaluations,
        "failed_trials": fit.failed_trials,
        "iterations": fit.iterations,
        "wall_time": fit.wall_time,
        "simulation_time_median": fit.simulation_time_median,
        "iteration_time_median": _finite(fit.iteration_time_median),
    }


def _g(x: float | None, digits: int = 4) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def _note(p: ParameterEstimate) -> str:
    if p.linear or p.linearity is None:
        return f"{p.scale} scale"
    lo, hi = p.linearity
    return (
        f"{p.scale} scale; **interval approximate**: at its ends the cost rises {lo:.3g} and {hi:.3g} times the linearised amount "
        "(the model is nonlinear in the parameters over it)"
    )


def report_markdown(fit: Identification) -> str:
    """The fit report as a markdown page."""
    pct = f"{100 * fit.confidence:g} %"
    lines = [
        "# Identification",
        "",
        f"- record: `{fit.source}`, {fit.t.size} samples over {fit.t[-1]:.4g} s",
        f"- model: {fit.model}",
        f"- sensitivities: {fit.sensitivities}",
        f"- optimiser: SciPy least_squares (trf, bounds from the core's validation ranges): {fit.message}" + ("" if fit.converged else " **(not converged)**"),
        f"- {fit.iterations} iterations, {fit.evaluations} simulations, {fit.wall_time:.3g} s; one simulation {1e3 * fit.simulation_time_median:.3g} ms, "
        f"one iteration {1e3 * fit.iteration_time_median:.3g} ms (medians)",
        f"- failed trials: {fit.failed_trials} trial points whose simulation failed (each given a large finite residual, so that the optimiser stepped back)",
        f"- residual variance s² = {fit.residual_variance:.4g} of the weighted residuals ({fit.samples} entries; about 1 when the noise levels are right)",
        "",
        "## Parameters",
        "",
        f"| key | unit | start | identified | std. error | {pct} interval | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for p in fit.parameters:
        if p.identifiable and p.interval is not None:
            lines.append(f"| `{p.key}` | {p.unit} | {_g(p.start)} | {_g(p.value)} | {_g(p.std, 2)} | {_g(p.interval[0])} … {_g(p.interval[1])} | {_note(p)} |")
        else:
            lines.append(f"| `{p.key}` | {p.unit} | {_g(p.start)} | not identifiable | - | - | {p.reason}; kept at the start value |")
    if fit.initial_state:
        lines += ["", "Start state, fitted with them (from the record's lead-in):", ""]
        lines += [f"- `{p.key}`: {_g(p.start, 7)} → {_g(p.value, 7)} {p.unit} (std. error {_g(p.std, 2)})" for p in fit.initial_state]
    if fit.identified:
        lines += ["", "## Correlations", "", "| | " + " | ".join(f"`{k}`" for k in fit.identified) + " |", "|---" * (len(fit.identified) + 1) + "|"]
        for k, row in zip(fit.identified, fit.correlation, strict=True):
            lines.append(f"| `{k}` | " + " | ".join(f"{c:+.3f}" for c in row) + " |")
    lines += [
        "",
        "## Identifiability",
        "",
        "Singular values of the scaled Jacobian at the optimum with every requested parameter: "
        + ", ".join(f"{s:.4g}" for s in fit.singular_values)
        + f" (condition number {_g(_finite(fit.condition_number))}).",
        "",
    ]
    for number, rnd in enumerate(fit.rounds, start=1):
        flagged = ", ".join(f"`{x}`" for x in rnd["not_identifiable"]) or "none"
        fitted = ", ".join(f"`{x}`" for x in rnd["fitted"]) or "none (every one held at its start value)"
        lines.append(f"- round {number}: fitted {fitted}; residual variance {rnd['residual_variance']:.4g}; not identifiable: {flagged}")
    first, last = fit.rounds[0]["residual_variance"], fit.rounds[-1]["residual_variance"]
    if last > 2.0 * first:
        lines += [
            "",
            f"Holding the parameters that are not identifiable at their start values raised the residual variance from {first:.4g} to {last:.4g}: "
            "the record needs a combination of them other than the start's. Fit one of each confounded group with the others held at known values "
            "(data sheet, a separate test).",
        ]
    lines += [
        "",
        "## Channels",
        "",
        "| column | in the record | unit | noise sigma | RMS residual, start | RMS residual, identified |",
        "|---|---|---|---|---|---|",
    ]
    for c in fit.channels:
        lines.append(
            f"| `{c.name}` | `{c.header}` | {c.unit} | {c.noise:.3g}{' (estimated)' if c.noise_estimated else ''} | {c.rms_start:.3g} | {c.rms_fitted:.3g} |"
        )
    lines += ["", "![measured and simulated](fit.png)", "", "![residuals](residuals.png)", ""]
    return "\n".join(lines)


def _shown(fit: Identification) -> list[Channel]:
    """Per series the column that moves most."""
    out: dict[str, Channel] = {}
    for c in fit.channels:
        if c.series not in out or np.ptp(c.measured) > np.ptp(out[c.series].measured):
            out[c.series] = c
    return list(out.values())


def _label(c: Channel) -> tuple[float, str]:
    factor, unit = _DISPLAY[c.series]
    return factor, unit or c.unit


def plot_fit(fit: Identification, path: str | os.PathLike[str]) -> Path:
    """Measured against simulated (start and identified values), one panel per series."""
    from matplotlib.figure import Figure

    shown = _shown(fit)
    fig = Figure(figsize=(7.0, 1.9 * len(shown) + 0.6), dpi=80, layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(shown), 1, sharex=True))
    for ax, c in zip(axes, shown, strict=True):
        factor, unit = _label(c)
        ax.plot(fit.t, c.measured * factor, ".", ms=1.5, color="0.55", label="measured")
        ax.plot(fit.t, c.start * factor, "--", lw=0.9, color="C1", label="start values")
        ax.plot(fit.t, c.fitted * factor, lw=1.0, color="C0", label="identified")
        ax.set_ylabel(f"{c.name} ({unit})")
        ax.grid(True, lw=0.3)
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time t (s)")
    fig.suptitle(f"identification: {fit.model.split(':')[0]}")
    return files.save_figure(fig, path)


def plot_residuals(fit: Identification, path: str | os.PathLike[str]) -> Path:
    """Weighted residuals (simulated - measured) / sigma over time per series, and their
    histogram over every fitted column against the normal density of variance s^2."""
    from matplotlib.figure import Figure

    shown = _shown(fit)
    fig = Figure(figsize=(7.0, 1.6 * len(shown) + 2.2), dpi=80, layout="constrained")
    axes = fig.subplots(len(shown) + 1, 1)
    for ax, c in zip(axes[:-1], shown, strict=True):
        ax.plot(fit.t, (c.fitted - c.measured) / c.noise, lw=0.6, color="C0")
        ax.axhline(0.0, color="0.3", lw=0.5)
        ax.set_ylabel(f"{c.name} / sigma")
        ax.grid(True, lw=0.3)
    axes[-2].set_xlabel("time t (s)")
    r = np.concatenate([(c.fitted - c.measured) / c.noise for c in fit.channels])
    ax = axes[-1]
    ax.hist(r, bins=60, density=True, color="C0", alpha=0.6, label="weighted residuals")
    s = math.sqrt(fit.residual_variance)
    x = np.linspace(-4 * s, 4 * s, 200)
    ax.plot(x, np.exp(-0.5 * (x / s) ** 2) / (s * math.sqrt(2 * math.pi)), color="C3", lw=1.0, label=f"normal, s = {s:.3g}")
    ax.set_xlabel("(simulated - measured) / sigma")
    ax.legend(loc="best", fontsize="small")
    fig.suptitle("residuals at the identified values")
    return files.save_figure(fig, path)


def write_all(fit: Identification, out: str | os.PathLike[str]) -> list[Path]:
    """``fit.md``, ``fit.json``, ``fit.png``, ``residuals.png``, ``identified.toml`` in
    ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return [
        files.write_text(out / "fit.md", report_markdown(fit)),
        files.write_json(out / "fit.json", report_dict(fit)),
        plot_fit(fit, out / "fit.png"),
        plot_residuals(fit, out / "residuals.png"),
        files.write_text(out / "identified.toml", fit.config.to_toml()),
    ]
