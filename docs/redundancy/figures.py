"""The studies of docs/redundancy.md: run with ``python3 docs/redundancy/figures.py``; writes the
PNGs next to this file and prints the tables of the page (Markdown)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import servohex as sx
from servohex import redundancy
from servohex.files import save_figure

OUT = Path(__file__).parent
PRESETS = ["hahn-map", "hahn-map-7", "hahn-map-8"]
CONTROLLERS = ["PD", "CF-RM", "FL-RMNP"]


def air(r):
    """Air drawn from the supply (g)."""
    return 1e3 * float(np.trapezoid(np.nansum(r.supply_flow, axis=1), r.t))


def rms_internal(r):
    lam = redundancy.internal_forces(r)
    return float(np.sqrt(np.mean(np.sum(lam**2, axis=1)))) if lam.shape[1] else 0.0


def table():
    runs = [{"config": p, "signal": s, "controller": c} for s in (sx.signals.earthquake(), sx.signals.ball()) for p in PRESETS for c in CONTROLLERS]
    results = sx.simulate_many(runs)
    print("| signal | preset | controller | q_x | q_xdd | air (g) | rms internal force (N) |")
    print("|---|---|---|---|---|---|---|")
    for run, r in zip(runs, results, strict=True):
        q = sx.quality(r)
        print(f"| {run['signal'].kind} | {run['config']} | {run['controller']} | {q.q_x:.1f} | {q.q_xdd:.3f} | {air(r):.1f} | {rms_internal(r):.1f} |")
    return runs, results


def internal_forces_figure(runs, results):
    fig, ax = plt.subplots(figsize=(6.0, 2.6), dpi=100)
    for run, r in zip(runs, results, strict=True):
        if run["config"] == "hahn-map-8" and run["signal"].kind == "earthquake":
            lam = redundancy.internal_forces(r)
            ax.plot(r.t, lam[:, 0], lw=0.8, label=f"{run['controller']}, mode 0")
    ax.set(xlabel="t (s)", ylabel="internal force (N)", title="hahn-map-8, earthquake, no prestress commanded")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, OUT / "internal_forces_pd.png")


def modes_figure():
    fig, axes = plt.subplots(1, 2, figsize=(6.0, 2.4), dpi=100, sharey=True)
    for ax, name in zip(axes, ["hahn-map-7", "hahn-map-8"], strict=True):
        basis, legs = redundancy.modes(name)
        n = basis.shape[0]
        width = 0.8 / basis.shape[1]
        for k in range(basis.shape[1]):
            ax.bar(np.arange(n) + k * width, basis[:, k], width, label=f"mode {k} (leg {legs[k]} pushes)")
        ax.set(xticks=np.arange(n), xlabel="leg", title=name)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("leg force per N of mode")
    fig.tight_layout()
    save_figure(fig, OUT / "internal_force_modes.png")


def prestress_step_figure():
    hold = sx.signals.step(height=0.0, duration=0.5)
    step = {"t": [0.2, 0.2001], "values": [[0.0, 0.0], [400.0, 0.0]]}
    fig, ax = plt.subplots(figsize=(6.0, 2.4), dpi=100)
    for c in ["CF-RM", "FL-RMNP", "PD", "MS"]:
        r = sx.simulate("hahn-map-8", signal=hold, controller=c, prestress=step)
        ax.plot(r.t, redundancy.internal_forces(r)[:, 0], lw=0.9, label=c)
    ax.set(xlim=(0.18, 0.32), xlabel="t (s)", ylabel="mode 0 (N)", title="hahn-map-8 at home: a 400 N step in the internal force")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, OUT / "prestress_step.png")


def prestress_reversals():
    print("| controller | prestress (N) | q_x earthquake | q_x ball | prestress rms error (N) |")
    print("|---|---|---|---|---|")
    for c in ["CF-RM", "FL-RMNP"]:
        for lam in (None, [400.0, 400.0], [-400.0, -400.0]):
            q = []
            err = np.nan
            for s in (sx.signals.earthquake(), sx.signals.ball()):
                r = sx.simulate("hahn-map-8", signal=s, controller=c, prestress=lam)
                q.append(sx.quality(r).q_x)
                if lam is not None and s.kind == "earthquake":
                    err = redundancy.prestress_error(r)[0]
            print(f"| {c} | {'none' if lam is None else lam} | {q[0]:.1f} | {q[1]:.1f} | {err:.1f} |")


def failure_figure():
    quake = sx.signals.earthquake()
    cases = [
        ("hahn-map-8", None, "8 legs, fault-free"),
        ("hahn-map-8", {"leg": 0, "time": 4.0, "mode": "vented", "told": True}, "8 legs, leg 0 vented, told"),
        ("hahn-map-8", {"leg": 0, "time": 4.0, "mode": "vented"}, "8 legs, leg 0 vented, not told"),
        ("hahn-map", {"leg": 0, "time": 4.0, "mode": "vented"}, "6 legs, leg 0 vented, not told"),
    ]
    results = sx.simulate_many([{"config": p, "failure": f} for p, f, _ in cases], signal=quake, controller="FL-RMNP", raise_on_error=False)
    fig, ax = plt.subplots(figsize=(6.0, 2.6), dpi=100)
    print("| case | q_x | end-stop contacts | peak chamber pressure (bar) | status |")
    print("|---|---|---|---|---|")
    for (_, _, label), r in zip(cases, results, strict=True):
        e = np.abs(r.pose - r.pose_ref).sum(axis=1)
        ax.semilogy(r.t, e, lw=0.7, label=label)
        peak = max(np.max(r.p_i), np.max(r.p_ii)) / 1e5
        print(f"| {label} | {sx.quality(r).q_x:.1f} | {len(r.events)} | {peak:.2f} | {r.status} |")
    ax.set(xlabel="t (s)", ylabel="sum |p0_d - p0| (m, rad)", title="FL-RMNP on the earthquake, a leg vented at 4 s")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, OUT / "failed_leg.png")
    print("| mode (leg 0 at 4 s, 8 legs, FL-RMNP) | told | q_x | status |")
    print("|---|---|---|---|")
    modes = [(m, t) for m in ("stuck", "closed", "vented") for t in (False, True)]
    results = sx.simulate_many(
        [{"failure": {"leg": 0, "time": 4.0, "mode": m, "told": t}} for m, t in modes],
        config="hahn-map-8",
        signal=quake,
        controller="FL-RMNP",
        raise_on_error=False,
    )
    for (m, t), r in zip(modes, results, strict=True):
        print(f"| {m} | {t} | {sx.quality(r).q_x:.1f} | {r.status}{'' if r.error is None else ': ' + r.error.split(':', 1)[-1].strip()[:90]} |")


if __name__ == "__main__":
    runs, results = table()
    internal_forces_figure(runs, results)
    modes_figure()
    prestress_step_figure()
    prestress_reversals()
    failure_figure()
