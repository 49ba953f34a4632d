"""How a run's valve commands are shown, and the samples at which a valve is saturated.

A command beyond the limit (:meth:`servohex.Result.valve_limit`) does not open the valve
further (the valve saturates at +-1 of its full command, as the hardware does; see
:mod:`servohex.actuator`); the built-in controllers clamp their commands to it, so a saturated
valve shows as |u_i| at the limit.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..result import Result

# how a command unit is shown: (factor, unit)
SHOWN = {"V": (1.0, "V"), "A": (1e3, "mA"), "m": (1e3, "mm")}
# a command this close to the limit (relative) counts as at the limit, as in Result.saturation_time
_AT_LIMIT = 1e-12


def saturated(result: Result) -> NDArray[np.bool_]:
    """Per sample and leg, whether the valve command is at (or beyond) its limit, shape (N, n):
    the samples that :meth:`servohex.Result.saturation_time` counts, per leg."""
    return np.abs(result.u) >= result.valve_limit() * (1.0 - _AT_LIMIT)
