"""Linear models of a plant, or of its sampled-data loop with a controller, about rest in a
pose; poles, damping and natural frequencies per DOF; Bode plots; frequency responses
estimated from runs.

>>> import servohex as sx
>>> cfg = sx.load("hahn-map")
>>> plant = sx.linearize(cfg, plant="NMNPLV")
>>> plant.A.shape, plant.B.shape, plant.dt
((48, 48), (48, 6), 0.0)
>>> loop = sx.linearize(cfg, plant="NMNPLV", controller="PD")
>>> loop.dt, loop.inputs[:2]
(0.001, ('ref_x', 'ref_y'))
>>> modes = loop.dof_modes()["z"]  # the poles that move the table in z, slowest first

The plant (continuous time, ``dt == 0``): d/dt (x - x_c) = A (x - x_c) + B (u - u_c) + f_c and
y - y_c = C (x - x_c) + D (u - u_c), with the plant's states (``states``, e.g. ``x``,
``omega_x``, ``leg0_p_i``), one valve command per leg as inputs (``leg0_u`` ...) and every
output the loop and the sensors see (``outputs``: the pose ``x`` ... ``psi``, its derivatives
``x_dot``, ``x_ddot``, the velocity ``v0_x`` ..., and per leg ``leg0_z``, ``leg0_p_i``,
``leg0_spool``, ``leg0_force`` ...), all in SI units (``state_units``, ``input_units``,
``output_units``). The derivatives are exact (forward-mode automatic differentiation through
the plant's own right-hand side, in the Rust core); f_c is zero at a rest. At a centred
zero-overlap valve the flows have a kink: ``slope="mean"`` (default) takes the mean of the
two one-sided derivatives, ``"extend"`` and ``"retract"`` one of them, and ``kink`` says
whether they differed.

The loop (discrete time, ``dt`` = the controller's sample time): the controller reads ideal
sensors at every sample and its command is held (zero-order hold), as in
:func:`servohex.simulate`; x_{k+1} - x_c = A (x_k - x_c) + B (r_k - r_c) + f_c. Its inputs
are the reference pose and its first three derivatives (``ref_x`` ... ``ref_psi_dddot``),
its outputs those of the plant followed by the commands ``leg0_u`` ...; with a static valve
(TV) the command held over the last sample is a state too (``leg0_u_held``). The
controllers with a memoryless, smooth law are linearised (:data:`SMOOTH_CONTROLLERS`); PVG
(an observer with states of its own) and SM (a switching law) are refused with the reason.

Per DOF: a mode belongs to the DOF or leg whose states take the largest share of it
(participation factors: |w_i v_i| of the left and right eigenvectors, which do not depend on
the units); :meth:`LinearModel.dof_modes`. The open loop of a DOF is the plant driven by the
DOF command w_d, the valve commands of the legs in proportion to their velocities for a pose
rate in d (u = L_d w_d, L_d the column of dz/dp0 scaled to a largest entry of 1), read at the
pose coordinate d; the closed loop of a DOF is the reference of d (pose and derivatives of
one sinusoid) to the pose coordinate d. :meth:`LinearModel.dof_response` gives both exactly.

:func:`frequency_response` estimates the same from a run (a sine sweep or a noise input):
H1 = S_ry / S_rr (Welch cross- and auto-spectra of reference and pose, per DOF) with the
coherence |S_ry|² / (S_rr S_yy); on a sweep the frequency axis replaces time.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import os
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core, files
from .config import Config, load
from .result import DOF, DOF_UNITS
from .signals import Signal

__all__ = ["NEUTRAL", "SMOOTH_CONTROLLERS", "FrequencyResponse", "LinearModel", "LinearRun", "Mode", "frequency_response", "linearize"]

Array = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

SMOOTH_CONTROLLERS = ("PD", "MS", "CF-NM", "CF-RM", "CF-LM", "FL-RMNP", "FL-LMLP", "GS-LMLP", "RATE", "FORCE", "FORCE-FF")
"""The controllers whose loop :func:`linearize` linearises: memoryless, with a smooth law."""

NEUTRAL = "neutral"
"""The group of the neutral modes (s = 0; for a loop z = 1): the air masses of closed chambers,
the integration of a valve command into a position. A repeated zero eigenvalue has no unique
eigenvectors, so these modes are given to no DOF or leg."""

_SLOPES = ("mean", "extend", "retract")
_LEG = re.compile(r"^leg(\d+)_")
# below this fraction of the fastest mode a pole counts as zero (neutral)
_ZERO = 1e-9


@dataclasses.dataclass(frozen=True)
class Mode:
    """One pole of a linear model, as a continuous-time pole s (for a discrete model
    s = ln(z) / dt of its pole z)."""

    pole: complex
    """s (1/s); -inf for a pure delay of a discrete model (z = 0)."""
    natural_frequency: float
    """omega_n = |s| (rad/s); 0 for a neutral mode, inf for a pure delay."""
    damping: float
    """zeta = -Re(s) / |s|; NaN for a neutral mode (s = 0)."""
    group: str
    """The DOF (``"x"`` ... ``"psi"``) or leg (``"leg0"`` ...) whose states take the largest
    share of the mode; :data:`NEUTRAL` for s = 0."""
    share: float
    """That share of the participation factors, 0 to 1 (NaN for a neutral mode)."""

    @property
    def frequency_hz(self) -> float:
        """omega_n / (2 pi) (Hz)."""
        return self.natural_frequency / (2.0 * math.pi)


@dataclasses.dataclass(frozen=True, eq=False)
class LinearModel:
    """A linear model about an operating point (see the module documentation); build it with
    :func:`linearize`. Arrays are float64; names are identifiers, as python-control wants them."""

    plant: str
    controller: str | None
    """The controller of a closed loop; None for the plant alone."""
    dt: float
    """0 for continuous time (the plant), the sample time (s) for discrete time (the loop):
    python-control's convention."""
    A: Array
    """State matrix, shape (nx, nx)."""
    B: Array
    """Input matrix, shape (nx, nu)."""
    C: Array
    """Output matrix, shape (ny, nx)."""
    D: Array
    """Feedthrough, shape (ny, nu)."""
    states: tuple[str, ...]
    state_units: tuple[str, ...]
    inputs: tuple[str, ...]
    input_units: tuple[str, ...]
    outputs: tuple[str, ...]
    output_units: tuple[str, ...]
    x_c: Array
    """Operating state, shape (nx,)."""
    u_c: Array
    """Operating input, shape (nu,): the valve commands that hold the rest (plant) or the
    reference at rest (loop)."""
    y_c: Array
    """Operating output, shape (ny,)."""
    f_c: Array
    """Drift at the operating point, shape (nx,): dx/dt (plant) or x_{k+1} - x_k (loop);
    zero at a rest."""
    pose: Array
    """Operating pose p0 (m, rad), shape (6,)."""
    leg_map: Array
    """dz/dp0 = J_t6 T0^-1 at the operating pose, shape (n, 6)."""
    slope: str
    """The derivative taken at a centred spool: ``"mean"``, ``"extend"`` or ``"retract"``."""
    kink: bool
    """Whether a spool sits at its kink and the one-sided derivatives differ there."""

    @property
    def n_legs(self) -> int:
        """Number of legs n."""
        return int(self.leg_map.shape[0])

    def to_control(self) -> Any:
        """The model as a python-control ``StateSpace`` (``pip install control``) with the
        state, input and output names and ``dt``."""
        try:
            control = importlib.import_module("control")
        except ImportError as exc:
            raise ImportError("LinearModel.to_control() needs python-control: pip install control") from exc
        name = self.plant if self.controller is None else f"{self.plant}_{self.controller}".replace("-", "_")
        return control.ss(self.A, self.B, self.C, self.D, self.dt, states=list(self.states), inputs=list(self.inputs), outputs=list(self.outputs), name=name)

    def to_scipy(self) -> Any:
        """The model as a ``scipy.signal.StateSpace`` (discrete with ``dt`` for the loop)."""
        from scipy import signal

        if self.dt > 0:
            return signal.StateSpace(self.A, self.B, self.C, self.D, dt=self.dt)
        return signal.StateSpace(self.A, self.B, self.C, self.D)

    def poles(self) -> ComplexArray:
        """Eigenvalues of A: s-plane poles (plant), z-plane poles (loop), shape (nx,)."""
        return np.asarray(np.linalg.eigvals(self.A), dtype=np.complex128)

    def modes(self) -> list[Mode]:
        """Every pole as a :class:`Mode` with the DOF or leg it belongs to, by natural
        frequency."""
        from scipy import linalg

        values, left, right = linalg.eig(self.A, left=True, right=True)
        participation = np.abs(np.conj(left) * right)
        participation /= np.maximum(participation.sum(axis=0), np.finfo(float).tiny)
        groups, owner = self._groups()
        share = np.array([participation[owner == g].sum(axis=0) for g in range(len(groups))])
        s = self._continuous(np.asarray(values, dtype=np.complex128))
        finite = np.abs(s[np.isfinite(s)])
        top = float(finite.max()) if finite.size else 0.0
        out = []
        for k in range(len(s)):
            g = int(np.argmax(share[:, k]))
            out.append(_mode(complex(s[k]), top, groups[g], float(share[g, k])))
        return sorted(out, key=lambda m: (m.natural_frequency, m.pole.imag))

    def dof_modes(self) -> dict[str, list[Mode]]:
        """:meth:`modes` by DOF, ``"x"`` ... ``"psi"`` (the legs' own modes and the neutral
        ones left out)."""
        modes = self.modes()
        return {d: [m for m in modes if m.group == d] for d in DOF}

    def dof_response(self, frequencies: ArrayLike) -> ComplexArray:
        """The exact frequency response per DOF at ``frequencies`` (Hz), shape (F, 6): the
        open loop (plant) from the DOF command w_d to the pose coordinate d, or the closed
        loop (loop) from the reference of d to the pose coordinate d (see the module
        documentation); NaN at a pole (f = 0 with a neutral mode)."""
        f = np.asarray(frequencies, dtype=np.float64).reshape(-1)
        w = 2.0 * math.pi * f
        points = np.exp(1j * w * self.dt) if self.dt > 0 else 1j * w
        out = np.zeros((len(f), 6), dtype=np.complex128)
        rows = [self.outputs.index(d) for d in DOF]
        if self.controller is None:
            scale = np.abs(self.leg_map).max(axis=0)
            columns = self.leg_map / np.where(scale > 0, scale, 1.0)
            b, d_ = self.B @ columns, self.D @ columns
            # (input column, power of j omega) per DOF
            weights = [[(k, 0)] for k in range(6)]
        else:
            b, d_ = self.B, self.D
            weights = [[(self.inputs.index(f"ref_{dof}{suffix}"), m) for m, suffix in enumerate(("", "_dot", "_ddot", "_dddot"))] for dof in DOF]
        eye = np.eye(self.A.shape[0])
        for i, p in enumerate(points):
            try:
                g = self.C[rows] @ np.linalg.solve(p * eye - self.A, b) + d_[rows]
            except np.linalg.LinAlgError:
                # on a pole (f = 0 and a neutral mode): no finite response
                out[i] = np.nan
                continue
            for k in range(6):
                out[i, k] = sum(g[k, j] * (1j * w[i]) ** m for j, m in weights[k])
        return out

    def bandwidth(self, frequencies: ArrayLike | None = None) -> Array:
        """The -3 dB bandwidth per DOF of a loop (Hz), shape (6,): the lowest frequency at which
        |H_d| of :meth:`dof_response` falls below 1/sqrt(2) of its value at the lowest
        frequency (default grid 0.1 Hz to 0.45/dt, log-spaced); NaN if it does not within the
        grid."""
        if self.controller is None:
            raise _core.ArgumentError("argument: bandwidth() is that of a closed loop; linearize with a controller")
        f = np.asarray(np.logspace(-1.0, math.log10(0.45 / self.dt), 400) if frequencies is None else frequencies, dtype=np.float64)
        mag = np.abs(self.dof_response(f))
        out = np.full(6, np.nan)
        for k in range(6):
            below = np.flatnonzero(mag[:, k] < mag[0, k] / math.sqrt(2.0))
            if below.size:
                out[k] = f[below[0]]
        return out

    def simulate(self, signal: Signal, t_end: float | None = None) -> LinearRun:
        """The loop's response to a command input (discrete models only): the reference of
        ``signal`` sampled at t_k = k dt, the model run from its operating point.

        Returns:
            A :class:`LinearRun` with ``t``, ``pose``, ``pose_ref`` and every output, which
            :func:`frequency_response` reads like a :class:`servohex.Result`.
        """
        if not self.dt > 0:
            raise _core.ArgumentError("argument: simulate() runs the discrete closed loop; linearize with a controller (the plant: servohex.simulate)")
        end = signal.duration if t_end is None else float(t_end)
        steps = round(end / self.dt)
        if not (end > 0 and steps < 10_000_000):
            raise _core.ArgumentError(f"argument: t_end = {end}: expected > 0 s and at most 10^7 samples of {self.dt} s")
        t = np.asarray(np.arange(steps + 1) * self.dt, dtype=np.float64)
        ref = signal.sample(t)
        r = np.hstack([ref.pose, ref.velocity, ref.acceleration, ref.jerk]) - self.u_c
        x = np.zeros(self.A.shape[0])
        y = np.empty((len(t), self.C.shape[0]))
        for k in range(len(t)):
            y[k] = self.C @ x + self.D @ r[k]
            x = self.A @ x + self.B @ r[k] + self.f_c
        y += self.y_c
        rows = [self.outputs.index(d) for d in DOF]
        return LinearRun(t=t, pose=y[:, rows], pose_ref=ref.pose, outputs=y, output_names=self.outputs)

    def table(self) -> list[dict[str, Any]]:
        """One row per mode: ``group``, ``real``, ``imag`` (of s, 1/s), ``natural_frequency``
        (rad/s), ``frequency_hz``, ``damping``, ``share``."""
        return [
            {
                "group": m.group,
                "real": m.pole.real,
                "imag": m.pole.imag,
                "natural_frequency": m.natural_frequency,
                "frequency_hz": m.frequency_hz,
                "damping": m.damping,
                "share": m.share,
            }
            for m in self.modes()
        ]

    def plot_poles(self, path: str | os.PathLike[str] | None = None) -> Any:
        """The pole map in the s-plane (for the loop s = ln(z)/dt, its Nyquist frequency
        marked), one colour per DOF, the legs' own modes grey; saved to ``path`` if given."""
        from matplotlib.figure import Figure

        fig = Figure(figsize=(7.5, 5.5), layout="constrained")
        ax = fig.subplots()
        shown = [m for m in self.modes() if math.isfinite(m.pole.real)]
        for m in shown:
            if m.group in DOF:
                ax.plot(m.pole.real, m.pole.imag, "x", color=f"C{DOF.index(m.group)}", ms=7)
            elif m.group == NEUTRAL:
                ax.plot(0.0, 0.0, "o", mfc="none", color="k", ms=8)
            else:
                ax.plot(m.pole.real, m.pole.imag, ".", color="0.55", ms=6)
        for k, d in enumerate(DOF):
            ax.plot([], [], "x", color=f"C{k}", label=d)
        ax.plot([], [], ".", color="0.55", label="legs (valves, chambers)")
        ax.plot([], [], "o", mfc="none", color="k", label="neutral (s = 0)")
        if self.dt > 0:
            nyquist = math.pi / self.dt
            for sign in (1, -1):
                ax.axhline(sign * nyquist, color="0.7", lw=0.6, ls="--")
        ax.axvline(0.0, color="0.3", lw=0.6)
        ax.set_xscale("symlog", linthresh=1.0)
        ax.set_yscale("symlog", linthresh=1.0)
        reach = max([abs(m.pole.real) for m in shown] + [abs(m.pole.imag) for m in shown] + [10.0])
        right = max([m.pole.real for m in shown] + [0.0])
        ax.set_xlim(-2.0 * reach, max(10.0, 2.0 * right))
        ax.set_ylim(-2.0 * reach, 2.0 * reach)
        ax.set_xlabel("Re s (1/s)")
        ax.set_ylabel("Im s (rad/s)")
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper left", fontsize="small", ncols=2)
        fig.suptitle(f"{self._title()}: poles" + (" (s = ln z / T_s)" if self.dt > 0 else ""))
        return _save(fig, path)

    def plot_bode(self, path: str | os.PathLike[str] | None = None, *, frequencies: ArrayLike | None = None) -> Any:
        """The Bode plot per DOF (:meth:`dof_response`): magnitude (dB) and phase (deg)
        against frequency (Hz); saved to ``path`` if given."""
        f = _frequencies(self.dt) if frequencies is None else np.asarray(frequencies, dtype=np.float64)
        h = self.dof_response(f)
        fig = _bode_figure(f, {self._label(): h}, self._units())
        fig.suptitle(f"{self._title()}: " + ("open loop, DOF command to pose" if self.controller is None else "closed loop, reference to pose"))
        return _save(fig, path)

    # --- internals -------------------------------------------------------------------

    def _groups(self) -> tuple[list[str], NDArray[np.int64]]:
        """The groups (DOF, then legs) and the group of every state."""
        groups = list(DOF) + [f"leg{i}" for i in range(self.n_legs)]
        owner = np.empty(len(self.states), dtype=np.int64)
        for k, name in enumerate(self.states):
            leg = _LEG.match(name)
            owner[k] = 6 + int(leg.group(1)) if leg else k % 6
        return groups, owner

    def _continuous(self, values: ComplexArray) -> ComplexArray:
        if not self.dt > 0:
            return values
        # z = 0 (a pure delay) has s = -inf
        out = np.full(values.shape, complex(-np.inf, 0.0), dtype=np.complex128)
        nonzero = np.abs(values) > 0
        out[nonzero] = np.log(values[nonzero]) / self.dt
        return out

    def _title(self) -> str:
        return self.plant if self.controller is None else f"{self.plant} + {self.controller}"

    def _label(self) -> str:
        return "linear model" if self.controller is None else self.controller

    def _units(self) -> tuple[str, ...]:
        if self.controller is not None:
            return tuple(f"{u}/{u}" for u in DOF_UNITS)
        return tuple(f"{u}/{self.input_units[0]}" for u in DOF_UNITS)

    def __repr__(self) -> str:
        kind = "continuous" if self.dt == 0 else f"discrete, dt = {self.dt:g} s"
        return f"<LinearModel {self._title()}: {len(self.states)} states, {len(self.inputs)} inputs, {len(self.outputs)} outputs, {kind}>"


@dataclasses.dataclass(frozen=True, eq=False)
class LinearRun:
    """The response of a discrete linear model to a command input
    (:meth:`LinearModel.simulate`), shaped like a :class:`servohex.Result` where they
    overlap."""

    t: Array
    """Sample times (s), shape (N,)."""
    pose: Array
    """p0 (m, rad), shape (N, 6)."""
    pose_ref: Array
    """The reference pose, shape (N, 6)."""
    outputs: Array
    """Every output of the model (its ``outputs``), shape (N, ny)."""
    output_names: tuple[str, ...]


@dataclasses.dataclass(frozen=True, eq=False)
class FrequencyResponse:
    """A frequency response per DOF estimated from a run (:func:`frequency_response`)."""

    frequency: Array
    """Frequencies (Hz), shape (F,)."""
    response: ComplexArray
    """H1 = S_xy / S_xx per DOF, shape (F, 6); NaN for a DOF the input does not excite."""
    coherence: Array
    """|S_xy|² / (S_xx S_yy) per DOF, 0 to 1, shape (F, 6)."""
    threshold: float
    """The coherence above which the estimate is trusted (:attr:`band`)."""
    inputs: str
    outputs: str

    @property
    def band(self) -> NDArray[np.bool_]:
        """Where the coherence is at least ``threshold``, shape (F, 6)."""
        return np.asarray(np.nan_to_num(self.coherence) >= self.threshold)

    @property
    def magnitude(self) -> Array:
        """|H| per DOF, shape (F, 6)."""
        return np.asarray(np.abs(self.response), dtype=np.float64)

    @property
    def phase(self) -> Array:
        """The phase of H per DOF (deg, unwrapped along frequency), shape (F, 6)."""
        return np.asarray(np.degrees(np.unwrap(np.angle(np.nan_to_num(self.response)), axis=0)), dtype=np.float64)

    def plot(self, path: str | os.PathLike[str] | None = None, *, model: LinearModel | None = None, title: str | None = None) -> Any:
        """Magnitude (dB) and phase (deg) per DOF against frequency, the estimate drawn where
        the coherence is at least ``threshold``, the coherence in a third row; with ``model``
        its exact response (:meth:`LinearModel.dof_response`) drawn behind. Saved to
        ``path`` if given."""
        curves: dict[str, ComplexArray] = {}
        if model is not None:
            curves["linear model"] = model.dof_response(self.frequency)
        curves["estimate"] = np.where(self.band, self.response, np.nan)
        fig = _bode_figure(self.frequency, curves, tuple(f"{u}/{u}" for u in DOF_UNITS), coherence=self.coherence)
        fig.suptitle(title or f"frequency response {self.inputs} to {self.outputs} (H1, coherence >= {self.threshold:g})")
        return _save(fig, path)


def linearize(
    config: Config | str | os.PathLike[str],
    *,
    plant: str | None = None,
    at: ArrayLike | None = None,
    controller: str | None = None,
    ts: float | None = None,
    slope: str = "mean",
    hydraulic_valve: str | None = None,
    chambers: str | None = None,
    friction: str | None = None,
    end_stops: bool | None = None,
) -> LinearModel:
    """The plant of ``config`` linearised about rest in a pose, or with ``controller`` its
    sampled-data loop (see the module documentation).

    Args:
        config: a :class:`servohex.Config`, or a preset name or TOML path.
        plant: plant name, as for :func:`servohex.simulate` (default NMNPLV for a pneumatic
            config, NMHY for a hydraulic one).
        at: the operating pose p0, shape (6,) (default: the home pose). The operating point is
            rest there: v0 = 0, the chamber pressures of the plant's equilibrium and the valve
            commands that hold them.
        controller: a controller of :data:`SMOOTH_CONTROLLERS` closes the loop (discrete
            time); None linearises the plant alone (continuous time).
        ts: the loop's sample time (s); default ``simulation.sample_time`` of the config.
        slope: the derivative at a centred spool: ``"mean"``, ``"extend"`` or ``"retract"``.
        hydraulic_valve, chambers, friction, end_stops: plant options, as for
            :func:`servohex.simulate`.

    Raises:
        ArgumentError: an unknown name, a controller that cannot be linearised (the reason
            named), an operating point in an end stop or where the controller saturates.
        ConfigError: the config cannot host the plant or the controller.
    """
    cfg = config if isinstance(config, Config) else load(config)
    if slope not in _SLOPES:
        raise _core.ArgumentError(f"argument: slope = {slope!r}: expected one of {', '.join(_SLOPES)}")
    pose = None if at is None else np.ascontiguousarray(np.asarray(at, dtype=np.float64).reshape(-1))
    raw = _core.linear_model(
        cfg._inner,
        plant=None if plant is None else str(plant),
        controller=None if controller is None else str(controller),
        pose=pose,
        slope=slope,
        sample_time=None if ts is None else float(ts),
        hydraulic_valve=hydraulic_valve,
        chambers=chambers,
        friction=friction,
        end_stops=end_stops,
    )

    def names(pairs: list[tuple[str, str]]) -> tuple[tuple[str, ...], tuple[str, ...]]:
        return tuple(n for n, _ in pairs), tuple(u for _, u in pairs)

    (states, state_units), (inputs, input_units), (outputs, output_units) = names(raw["states"]), names(raw["inputs"]), names(raw["outputs"])
    return LinearModel(
        plant=raw["plant"],
        controller=raw["controller"],
        dt=0.0 if raw["dt"] is None else float(raw["dt"]),
        A=raw["a"],
        B=raw["b"],
        C=raw["c"],
        D=raw["d"],
        states=states,
        state_units=state_units,
        inputs=inputs,
        input_units=input_units,
        outputs=outputs,
        output_units=output_units,
        x_c=raw["x_c"],
        u_c=raw["u_c"],
        y_c=raw["y_c"],
        f_c=raw["f_c"],
        pose=raw["pose"],
        leg_map=raw["leg_map"],
        slope=raw["slope"],
        kink=bool(raw["kink"]),
    )


def frequency_response(
    result: Any,
    *,
    inputs: str = "pose_ref",
    outputs: str = "pose",
    nperseg: int | None = None,
    threshold: float = 0.9,
) -> FrequencyResponse:
    """The frequency response per DOF of a run: H1 = S_xy / S_xx from Welch cross- and
    auto-spectra (Hann window, half overlap, mean removed per segment) of ``inputs`` and
    ``outputs``, DOF by DOF, with the coherence |S_xy|² / (S_xx S_yy).

    Args:
        result: a :class:`servohex.Result` (or a :class:`LinearRun`) of a sine sweep or a
            noise input; its samples must be equally spaced.
        inputs, outputs: the series, shape (N, 6) each (default the reference pose and the
            pose: the closed loop).
        nperseg: samples per segment (default: a power of two near 1 s, at most N); the
            frequency resolution is 1 / (nperseg dt).
        threshold: the coherence from which :attr:`FrequencyResponse.band` trusts the estimate.

    A sweep that moves several DOF at once at the same frequency couples them into each
    other's estimate (the coherence does not show it: the coupled part is linear in the
    input); sweep one DOF at a time for clean per-DOF responses.
    """
    from scipy import signal

    t = np.asarray(result.t, dtype=np.float64)
    x = np.asarray(getattr(result, inputs), dtype=np.float64)
    y = np.asarray(getattr(result, outputs), dtype=np.float64)
    if t.ndim != 1 or len(t) < 16 or x.shape != (len(t), 6) or y.shape != (len(t), 6):
        raise _core.ArgumentError(f"argument: expected t (N,) with N >= 16 and {inputs}, {outputs} of shape (N, 6); got {t.shape}, {x.shape}, {y.shape}")
    steps = np.diff(t)
    dt = float(np.median(steps))
    if not (dt > 0 and np.all(np.abs(steps - dt) <= 1e-6 * dt)):
        raise _core.ArgumentError("argument: the samples of the run are not equally spaced")
    if not (0.0 < threshold <= 1.0):
        raise _core.ArgumentError(f"argument: threshold = {threshold}: expected 0 < threshold <= 1")
    n = len(t)
    segment = min(n, 2 ** round(math.log2(1.0 / dt))) if nperseg is None else int(nperseg)
    if not (8 <= segment <= n):
        raise _core.ArgumentError(f"argument: nperseg = {segment}: expected 8 to the {n} samples of the run")
    fs = 1.0 / dt
    kwargs: dict[str, Any] = {"fs": fs, "nperseg": segment, "window": "hann", "detrend": "constant"}
    f, _ = signal.welch(x[:, 0], **kwargs)
    h = np.full((len(f), 6), np.nan, dtype=np.complex128)
    coh = np.full((len(f), 6), np.nan)
    for k in range(6):
        _, sxx = signal.welch(x[:, k], **kwargs)
        if not np.any(sxx > 0) or np.ptp(x[:, k]) == 0:
            continue
        _, syy = signal.welch(y[:, k], **kwargs)
        _, sxy = signal.csd(x[:, k], y[:, k], **kwargs)
        with np.errstate(divide="ignore", invalid="ignore"):
            h[:, k] = sxy / sxx
            coh[:, k] = np.abs(sxy) ** 2 / (sxx * syy)
    return FrequencyResponse(frequency=np.asarray(f, dtype=np.float64), response=h, coherence=coh, threshold=float(threshold), inputs=inputs, outputs=outputs)


# --- helpers --------------------------------------------------------------------------


def _mode(s: complex, top: float, group: str, share: float) -> Mode:
    if not math.isfinite(s.real):
        return Mode(pole=s, natural_frequency=math.inf, damping=1.0, group=group, share=share)
    wn = abs(s)
    if wn <= _ZERO * top:
        # a repeated zero eigenvalue has no unique eigenvectors: the mode belongs to no DOF
        return Mode(pole=0j, natural_frequency=0.0, damping=math.nan, group=NEUTRAL, share=math.nan)
    return Mode(pole=s, natural_frequency=wn, damping=-s.real / wn, group=group, share=share)


def _frequencies(dt: float) -> Array:
    """0.1 Hz to 100 Hz, or to the Nyquist frequency of a discrete model."""
    top = 100.0 if dt == 0 else min(100.0, 0.45 / dt)
    return np.asarray(np.logspace(-1.0, math.log10(top), 300), dtype=np.float64)


def _bode_figure(f: Array, curves: Mapping[str, ComplexArray], units: Sequence[str], *, coherence: Array | None = None) -> Any:
    from matplotlib.figure import Figure

    rows = 3 if coherence is not None else 2
    fig = Figure(figsize=(16.0, 3.0 * rows + 1.0), layout="constrained")
    axes = fig.subplots(rows, 6, sharex=True, squeeze=False)
    for c, (label, h) in enumerate(curves.items()):
        with np.errstate(divide="ignore"):
            mag = 20.0 * np.log10(np.abs(h))
        phase = np.degrees(np.unwrap(np.angle(np.nan_to_num(h)), axis=0))
        phase = np.where(np.isnan(h), np.nan, phase)
        style: dict[str, Any] = {"color": "0.55", "lw": 2.0} if label == "linear model" and len(curves) > 1 else {"color": f"C{c}", "lw": 1.0}
        for k in range(6):
            axes[0, k].semilogx(f, mag[:, k], label=label, **style)
            axes[1, k].semilogx(f, phase[:, k], **style)
    for k, d in enumerate(DOF):
        axes[0, k].set_title(d)
        axes[0, k].set_ylabel(f"|H| (dB, {units[k]})" if k == 0 else "")
        axes[1, k].set_ylabel("phase (deg)" if k == 0 else "")
        if coherence is not None:
            axes[2, k].semilogx(f, coherence[:, k], color="0.3", lw=0.8)
            axes[2, k].set_ylim(0.0, 1.05)
            axes[2, k].set_ylabel("coherence" if k == 0 else "")
        axes[-1, k].set_xlabel("frequency (Hz)")
        for ax in axes[:, k]:
            ax.grid(True, which="both", lw=0.3)
    axes[0, 0].legend(loc="best", fontsize="small")
    return fig


def _save(fig: Any, path: str | os.PathLike[str] | None) -> Any:
    if path is not None:
        files.save_figure(fig, path)
    return fig
