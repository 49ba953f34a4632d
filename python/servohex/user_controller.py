"""Controllers of your own, written in Python, in the loop of :func:`servohex.simulate`,
:func:`servohex.simulate_many`, :class:`servohex.Simulation` and :func:`servohex.compare.compare`.

A controller is any object with a ``step(t, measurements, reference)`` method, or a plain
function of the same arguments, that returns one valve command per leg (V for a pneumatic
plant, A or m for a hydraulic one: :attr:`Result.command_unit`). It declares the sensors it
reads in a ``sensors`` attribute, by the keys of :data:`SENSORS`; a plant that lacks one is an
error before the run, and the fields of sensors it did not declare are NaN. Optional
attributes: ``name`` (shown in results and tables; default the class or function name),
``command`` (``"voltage"``, ``"current"`` or ``"spool position"``: checked against the plant,
and a hydraulic plant takes the valve that reads it) and a ``reset()`` method, called when a
:class:`servohex.Simulation` starts again.

>>> import numpy as np
>>> import servohex as sx
>>> @sx.controller(sensors=("z", "z_dot"), name="HOLD-MID")
... def hold(t, y, r):
...     return np.zeros(len(y.z))
>>> result = sx.simulate("hahn-map", signal=sx.signals.circle(), controller=hold, t_end=0.05)
>>> result.controller, result.u.shape
('HOLD-MID', (51, 6))

At every sample the loop writes into the same :class:`Measurements` and :class:`Reference`
objects: their arrays are read-only and overwritten at the next sample, so copy what you keep.
Calling Python costs about a microsecond per sample on top of what the controller computes
(``servohex bench``, docs/performance.md).
"""

from __future__ import annotations

import copy as copy_module
import importlib
import importlib.util
import inspect
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol, TypeVar, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core

__all__ = ["MEASURED", "SENSORS", "Controller", "Measurements", "Reference", "controller", "label", "load", "per_run"]

SENSORS: dict[str, tuple[str, ...]] = {
    "z": ("z",),
    "z_dot": ("z_dot",),
    "z_ddot": ("z_ddot",),
    "pressure": ("p_i", "p_ii"),
    "spool": ("spool",),
    "pose": ("pose",),
    "velocity": ("velocity", "pose_rate"),
    "acceleration": ("velocity_rate", "pose_acceleration"),
}
"""Sensor keys (as in ``sensors=`` of :func:`servohex.simulate`) and the :class:`Measurements`
fields each one fills."""

MEASURED: dict[str, str] = {
    "z": "actuator displacements z (m), one per leg",
    "z_dot": "actuator velocities (m/s)",
    "z_ddot": "actuator accelerations (m/s^2)",
    "p_i": "chamber pressures p_I, absolute (Pa)",
    "p_ii": "chamber pressures p_II, absolute (Pa)",
    "spool": "spool positions (m)",
    "pose": "table pose p0 = (x, y, z, phi, theta, psi) (m, rad)",
    "velocity": "table velocity v0 = (r_dot in R, omega in L0) (m/s, rad/s)",
    "pose_rate": "pose rate p0_dot (m/s, rad/s)",
    "velocity_rate": "v0_dot (m/s^2, rad/s^2)",
    "pose_acceleration": "p0_ddot (m/s^2, rad/s^2)",
}
"""Every measured field with its meaning and unit."""

_LEG_FIELDS = ("z", "z_dot", "z_ddot", "p_i", "p_ii", "spool")
_REFERENCE_FIELDS = ("pose", "velocity", "acceleration", "jerk")


class Measurements:
    """What the sensors give at one sample (fields: :data:`MEASURED`); leg arrays have one
    entry per leg, pose arrays six. Fields of sensors the controller did not declare are NaN."""

    __slots__ = tuple(MEASURED)
    z: NDArray[np.float64]
    z_dot: NDArray[np.float64]
    z_ddot: NDArray[np.float64]
    p_i: NDArray[np.float64]
    p_ii: NDArray[np.float64]
    spool: NDArray[np.float64]
    pose: NDArray[np.float64]
    velocity: NDArray[np.float64]
    pose_rate: NDArray[np.float64]
    velocity_rate: NDArray[np.float64]
    pose_acceleration: NDArray[np.float64]

    def __init__(self, fields: dict[str, NDArray[np.float64]]) -> None:
        for name in MEASURED:
            setattr(self, name, fields[name])

    def __repr__(self) -> str:
        return "Measurements(" + ", ".join(f"{n}={getattr(self, n)!r}" for n in MEASURED) + ")"


class Reference:
    """The command input at one sample: ``pose`` p0 (m, rad), ``velocity`` p0_dot (m/s,
    rad/s), ``acceleration`` p0_ddot (m/s^2, rad/s^2), ``jerk`` (m/s^3, rad/s^3)."""

    __slots__ = _REFERENCE_FIELDS
    pose: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    jerk: NDArray[np.float64]

    def __init__(self, fields: dict[str, NDArray[np.float64]]) -> None:
        for name in _REFERENCE_FIELDS:
            setattr(self, name, fields[name])

    def __repr__(self) -> str:
        return "Reference(" + ", ".join(f"{n}={getattr(self, n)!r}" for n in _REFERENCE_FIELDS) + ")"


@runtime_checkable
class Controller(Protocol):
    """A controller object: ``step`` returns one command per leg; ``sensors`` lists what it
    reads (keys of :data:`SENSORS`)."""

    sensors: Sequence[str]

    def step(self, t: float, measurements: Measurements, reference: Reference) -> ArrayLike: ...


F = TypeVar("F", bound=Callable[..., Any])


def controller(*, sensors: Sequence[str], name: str | None = None, command: str | None = None) -> Callable[[F], F]:
    """Declares what a controller function reads (and optionally its name and command)::

    @sx.controller(sensors=("z", "z_dot"))
    def p_law(t, y, r): ...
    """

    def declare(f: F) -> F:
        f.sensors = tuple(sensors)  # type: ignore[attr-defined]
        if name is not None:
            f.name = name  # type: ignore[attr-defined]
        if command is not None:
            f.command = command  # type: ignore[attr-defined]
        return f

    return declare


class _Adapter:
    """What the core's Python controller reads: the callables, the declarations and the
    arrays it writes every sample (see crates/servohex-py/src/controller.rs)."""

    def __init__(self, obj: Any, n_legs: int) -> None:
        step = obj if _is_function(obj) else getattr(obj, "step", None)
        if not callable(step):
            raise _core.ArgumentError(
                f"argument: controller {obj!r} is neither a controller name, nor a function, nor an object with a step(t, measurements, reference) method"
            )
        self.step = step
        reset = None if _is_function(obj) else getattr(obj, "reset", None)
        if reset is not None and not callable(reset):
            raise _core.ArgumentError(f"argument: controller {obj!r} has a reset attribute that is not callable")
        self.reset = reset
        self.name = _name(obj)
        self.sensors = _declared_sensors(obj, self.name)
        command = getattr(obj, "command", None)
        if command is not None and not isinstance(command, str):
            raise _core.ArgumentError(f"argument: controller {self.name} declares command = {command!r}; expected 'voltage', 'current' or 'spool position'")
        self.command = command
        self.n_legs = n_legs
        measured = {f: np.full(n_legs if f in _LEG_FIELDS else 6, np.nan) for f in MEASURED}
        referenced = {f: np.full(6, np.nan) for f in _REFERENCE_FIELDS}
        filled = {f for key in self.sensors for f in SENSORS[key]}
        self.measured = [(f, a) for f, a in measured.items() if f in filled]
        self.referenced = list(referenced.items())
        for a in (*measured.values(), *referenced.values()):
            a.flags.writeable = False
        self.measurements = Measurements(measured)
        self.reference = Reference(referenced)


def _is_function(obj: Any) -> bool:
    return callable(obj) and not hasattr(obj, "step")


def label(obj: Any) -> str:
    """The name controller object ``obj`` is shown under (checked: not a registered one's)."""
    return _name(obj)


def load(spec: str) -> Any:
    """The controller named by ``spec``: ``"path/to/file.py:Name"`` or ``"package.module:Name"``
    (``Name`` a class, an object or a function), as ``servohex compare --controllers`` takes it."""
    where, _, attribute = spec.rpartition(":")
    if not where or not attribute.isidentifier():
        raise _core.ArgumentError(f"argument: controller {spec!r}: expected a name, or 'file.py:Name' / 'module:Name' for one of your own")
    try:
        if where.endswith(".py"):
            path = Path(where)
            if not path.is_file():
                raise _core.ArgumentError(f"argument: controller {spec!r}: no file {path}")
            found = importlib.util.spec_from_file_location(f"servohex_user_{path.stem}", path)
            if found is None or found.loader is None:
                raise _core.ArgumentError(f"argument: controller {spec!r}: {path} is not a Python module")
            module = importlib.util.module_from_spec(found)
            found.loader.exec_module(module)
        else:
            module = importlib.import_module(where)
    except _core.ArgumentError:
        raise
    except Exception as exc:
        raise _core.ArgumentError(f"argument: controller {spec!r}: importing {where} failed: {type(exc).__name__}: {exc}") from exc
    if not hasattr(module, attribute):
        raise _core.ArgumentError(f"argument: controller {spec!r}: {where} has no {attribute}")
    return getattr(module, attribute)


def per_run(entry: Any, config: Any) -> tuple[str, Callable[[], Any]]:
    """(label, make) for a controller entry of a study: a registered name (make returns it),
    a ``'file.py:Name'`` / ``'module:Name'`` spec (loaded, then as below), a class (called with
    ``config`` for every run), or a controller object or function (a deep copy for every run,
    since runs are parallel; a function is shared)."""
    if isinstance(entry, str) and ":" not in entry:
        name = next((c for c in _core.simulation_names()["controllers"] if c.upper() == entry.strip().upper()), None)
        if name is None:
            known = ", ".join(_core.simulation_names()["controllers"])
            raise _core.ArgumentError(f"argument: controller {entry!r} is not registered; known controllers: {known}; or give 'file.py:Name'")
        return name, lambda: name
    obj = load(entry) if isinstance(entry, str) else entry
    if inspect.isclass(obj):
        factory: Callable[[Any], Any] = obj
        first = factory(config)
        made = [first]
        return label(first), lambda: made.pop() if made else factory(config)
    if inspect.isfunction(obj) or inspect.ismethod(obj):
        return label(obj), lambda: obj
    name = label(obj)

    def copy() -> Any:
        try:
            return copy_module.deepcopy(obj)
        except Exception as exc:
            raise _core.ArgumentError(f"argument: controller {name} cannot be copied for parallel runs ({exc}); pass its class instead") from exc

    return name, copy


def _name(obj: Any) -> str:
    name = getattr(obj, "name", None)
    if name is None:
        name = getattr(obj, "__name__", None) if _is_function(obj) else type(obj).__name__
    if not isinstance(name, str) or not name:
        raise _core.ArgumentError(f"argument: controller {obj!r} has name = {name!r}; expected a non-empty string")
    taken = next((c for c in _core.simulation_names()["controllers"] if c.upper() == name.upper()), None)
    if taken is not None:
        raise _core.ArgumentError(f"argument: controller name {name!r} is the registered controller {taken}'s; give yours a name of its own")
    return name


def _declared_sensors(obj: Any, name: str) -> tuple[str, ...]:
    declared = getattr(obj, "sensors", None)
    if declared is None or isinstance(declared, str):
        raise _core.ArgumentError(
            f"argument: controller {name} declares no sensors: give it a sensors attribute (a tuple of keys of {', '.join(SENSORS)}), "
            'e.g. sensors = ("z", "z_dot"), or use @servohex.controller(sensors=...)'
        )
    keys = tuple(declared)
    unknown = [k for k in keys if k not in SENSORS]
    if unknown:
        raise _core.ArgumentError(f"argument: controller {name} declares unknown sensors {unknown}; known: {', '.join(SENSORS)}")
    return keys


def adapter(obj: Any, n_legs: int) -> _Adapter:
    """The adapter of controller object ``obj`` for a plant with ``n_legs`` legs (internal)."""
    return _Adapter(obj, n_legs)
