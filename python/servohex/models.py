"""The catalogue of model names (as in Hahn 2005 and Nanua) and which of them this version
implements. A model counts as available when the Python entry point that runs it exists."""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from . import _core

__all__ = ["MODELS", "Model"]


@dataclass(frozen=True)
class Model:
    """One model: its name, what part of the plant it describes, and one line on it."""

    name: str
    kind: str
    description: str
    #: ``"module:attr.attr"`` inside the servohex package of the function or method that
    #: runs it from Python; None while no Python entry point exists
    entry_point: str | None

    @property
    def available(self) -> bool:
        """Whether this installed version runs the model from Python."""
        if self.entry_point is None:
            return False
        module, _, attrs = self.entry_point.partition(":")
        try:
            obj: object = importlib.import_module(f"servohex.{module}")
        except ImportError:
            return False
        for attr in attrs.split("."):
            obj = getattr(obj, attr, None)
            if obj is None:
                return False
        return True


_PARTS: tuple[Model, ...] = (
    Model("IK/FK", "kinematics", "inverse and forward kinematics, J_t6, stroke and conditioning checks (Hahn eq. 3)", "platform:Platform.forward_kinematics"),
    Model("NM", "mechanics", "13 rigid bodies (table, housings, pistons) projected onto the table's 6 DOF (Hahn eq. 4)", "platform:Platform.forward_dynamics"),
    Model("RM", "mechanics", "the table alone as one rigid body, legs massless (Hahn eq. 7, Hahn eq. 8)", "platform:Platform.forward_dynamics"),
    Model("LM", "mechanics", "linearisation of RM or NM about an equilibrium (Hahn eq. 9)", "platform:Platform.linearize"),
    Model("NM-DAE", "mechanics", "reference: the same 13 bodies in full coordinates with Lagrange multipliers", "platform:Platform.joint_forces"),
    Model("TV", "pneumatic valve", "5/3 proportional valve, spool follows the command without lag (Hahn eq. 10a)", "actuator:actuator_bench"),
    Model("LV", "pneumatic valve", "5/3 proportional valve with second-order spool dynamics (Hahn eq. 10b)", "actuator:actuator_bench"),
    Model("NP", "pneumatics", "nonlinear chambers and orifice mass flows (Hahn eq. 11, Hahn eq. 12, Hahn eq. 13, Hahn eq. 14)", "actuator:actuator_bench"),
    Model("LP", "pneumatics", "load pressure linearised about an operating point (Hahn eq. 15)", "simulation:simulate"),
    Model("servovalve", "hydraulic valve", "two-stage flow-control servovalve, current command (Nanua app. B)", "actuator:actuator_bench"),
    Model("proportional", "hydraulic valve", "proportional valve, spool-position command (Nanua app. B)", "actuator:actuator_bench"),
    Model("hydraulic", "hydraulics", "cylinder chambers with oil compressibility and orifice flows (Nanua appendix B)", "actuator:actuator_bench"),
)

MODELS: tuple[Model, ...] = _PARTS + tuple(
    Model(name, "plant", description, "simulation:simulate") for name, description, *_ in _core.simulation_names()["plant_catalogue"]
)
"""The parts, then every plant as the core's registry describes it."""
