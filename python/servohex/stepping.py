"""A run stepped sample by sample, as MuJoCo's ``mj_step`` or gymnasium's ``step``.

>>> import numpy as np
>>> import servohex as sx
>>> sim = sx.Simulation("hahn-map", signal=sx.signals.circle(), t_end=0.1)  # no controller
>>> while not sim.ended:
...     y, r = sim.measurements(), sim.reference()
...     u = 20.0 * (np.asarray(sim.leg_reference(r.pose)) - y.z)  # a P law on the legs, in V
...     sim.step(u)
>>> result = sim.result()
>>> float(result.t[-1]), result.controller
(0.1, 'external')

With ``controller=`` (a name as in :func:`servohex.simulate`, or a controller object of your own,
:mod:`servohex.user_controller`) the simulation steps its controller: ``step()`` without a
command, ``advance(n)``, ``advance_to(t)``; stepped to its end it gives the same
:class:`servohex.Result` as :func:`servohex.simulate` with the same arguments, to the last bit.
``step(u)`` applies ``u`` instead of the controller's command for that sample.

The time of the next sample is ``time``; a run with ``settle`` > 0 starts at ``-settle`` (the
reference held at its start pose, not recorded). ``state()`` / ``set_state()`` save and restore
the plant state between samples (branching a run: what was recorded from the restored time on
is dropped; the controller keeps its own state), ``copy()`` branches everything, controller
included. Failures raise :class:`servohex.SimulationError` as in :func:`servohex.simulate`; the
run has then ended and ``result()`` holds everything up to the failure.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .config import Config
from .platform import Platform
from .result import Result
from .signals import Signal
from .simulation import _DEFAULTS, _config, _describe, _result
from .user_controller import MEASURED, SENSORS, Measurements, Reference

__all__ = ["RunState", "Simulation"]

RunState = _core.RunState
"""The state of a run between samples: ``time`` (s), ``x`` (plant state, in the order of
:attr:`Simulation.state_names`), ``u`` (command held over the last sample), ``contact`` (end
stop per leg: -1, 0, +1). ``RunState(time, x, u, contact)`` builds one."""


class Simulation:
    """A run to step yourself; the arguments are those of :func:`servohex.simulate`, except
    that ``controller=None`` means no controller: every :meth:`step` needs the command."""

    def __init__(self, config: Config | str | os.PathLike[str], *, signal: Signal, controller: str | Any | None = None, **options: Any) -> None:
        unknown = sorted(set(options) - set(_DEFAULTS))
        if unknown:
            raise _core.ArgumentError(f"argument: unknown Simulation arguments {unknown}")
        external = controller is None
        self._config = _config(config)
        spec, self._context = _describe(self._config, signal=signal, **{**_DEFAULTS, **options, "controller": controller})
        if external:
            self._context["options"]["controller"] = "external"
        self._inner = _core.Simulation(spec, external=external)
        self._platform: Platform | None = None

    @property
    def time(self) -> float:
        """Time of the next sample (s)."""
        return self._inner.time

    @property
    def ended(self) -> bool:
        """Whether the run has ended (its last sample done, or a failure)."""
        return self._inner.ended

    @property
    def remaining(self) -> int:
        """Samples left, the one at t_end included."""
        return self._inner.remaining

    @property
    def n_legs(self) -> int:
        return self._inner.n_legs

    @property
    def state_names(self) -> list[str]:
        """Names of the plant state entries (:attr:`RunState.x`)."""
        return self._inner.state_names

    @property
    def sensors(self) -> list[str]:
        """The sensor keys the plant provides."""
        return self._inner.sensors

    def measurements(self) -> Measurements:
        """What the sensors give at the next sample (measured once per sample: noise is
        drawn once), fields and units in :data:`servohex.user_controller.MEASURED`; fields of
        sensors the plant lacks are NaN."""
        _, measured, _ = self._inner.observe()
        provided = {f for key in self.sensors for f in SENSORS[key]}
        return Measurements({f: measured[f] if f in provided else np.full_like(measured[f], np.nan) for f in MEASURED})

    def reference(self) -> Reference:
        """The command input at the next sample (pose and its derivatives up to jerk)."""
        _, _, reference = self._inner.observe()
        return Reference(reference)

    def leg_reference(self, pose: ArrayLike) -> NDArray[np.float64]:
        """The actuator displacements z (m) of table pose ``pose`` (inverse kinematics, Hahn
        eq. 3a), e.g. of ``reference().pose``."""
        if self._platform is None:
            self._platform = Platform(self._config)
        return np.asarray(self._platform.inverse_kinematics(np.asarray(pose, dtype=float)), dtype=float)

    def step(self, u: ArrayLike | None = None) -> None:
        """One sample: the controller's command, or ``u`` (one per leg, in the plant's
        command unit) held while the plant is integrated to the next sample."""
        self._inner.step(None if u is None else np.ascontiguousarray(u, dtype=np.float64))

    def play(self, u: ArrayLike) -> int:
        """One sample per row of ``u`` (samples x legs, in the plant's command unit), each
        command held over its sample: an open-loop run from a tabulated command (measured
        valve inputs), looped in the core; returns the samples run. More rows than samples
        remain is an ArgumentError before any is run.

        >>> import numpy as np, servohex as sx
        >>> sim = sx.Simulation("hahn-map", controller=None, signal=sx.signals.circle(), t_end=0.05)
        >>> sim.play(np.full((50, 6), 0.2))  # 0.2 V on every valve for 50 ms
        50
        """
        a = np.asarray(u, dtype=np.float64)
        if a.ndim != 2:
            raise _core.ArgumentError(f"argument: u has shape {a.shape}; expected (samples, legs)")
        return self._inner.play(np.ascontiguousarray(a))

    def advance(self, n: int) -> int:
        """``n`` samples under the controller (more than remain is an ArgumentError); Ctrl-C
        raises KeyboardInterrupt and the run can go on."""
        return self._inner.advance(int(n))

    def advance_to(self, t: float) -> int:
        """Every sample with t_k <= ``t`` (s) under the controller; returns how many ran."""
        return self._inner.advance_to(float(t))

    def reset(self, state: RunState | None = None) -> None:
        """Back to the first sample (or to ``state``): plant at its equilibrium, controller
        reset, nothing recorded."""
        self._inner.reset(state)

    def state(self) -> RunState:
        """The state between samples (plant state, held command, contacts, sensors)."""
        return self._inner.state()

    def set_state(self, state: RunState) -> None:
        """Continues from ``state``; what was recorded from its time on is dropped."""
        self._inner.set_state(state)

    def copy(self) -> Simulation:
        """A second simulation in the same state, controller included. A Python controller
        cannot be copied (ArgumentError): use state()/set_state() and a second instance."""
        inner = self._inner.copy()
        if inner is None:
            raise _core.ArgumentError("argument: this simulation's controller cannot be copied; branch with state()/set_state() instead")
        twin = object.__new__(Simulation)
        twin._context, twin._config, twin._inner, twin._platform = self._context, self._config, inner, self._platform
        return twin

    def result(self) -> Result:
        """Everything recorded so far, as :func:`servohex.simulate` returns it (``status``
        "failed" after a failure, "completed" otherwise)."""
        result, _ = _result(self._inner.result(), self._context)
        return result
