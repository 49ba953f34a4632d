"""Parameter identification: config parameters fitted to a measured record by output-error
least squares, with confidence intervals, correlations and an identifiability check.

>>> import servohex as sx
>>> from servohex.actuator import actuator_bench
>>> cfg = sx.load("hahn-map")
>>> u = [0.0] * 10 + [0.4] * 60 + [-0.4] * 60  # fractions of the full command
>>> truth = cfg.replace({"friction.viscous": 52.0})
>>> run = actuator_bench(truth, command=u, command_dt=1e-3, t_end=0.129, record_every=4)
>>> measured = {"t": run.t, "u [V]": run.command, "z": run.z, "p_i": run.p_i, "p_ii": run.p_ii}
>>> fit = sx.identify(measured, cfg, params=["friction.viscous"], noise={"z": 1e-6, "p_i": 100.0, "p_ii": 100.0})
>>> round(fit["friction.viscous"].value, 3)
52.0

Parts: :mod:`.record` reads the record (CSV, Parquet, a servohex Result), :mod:`.ranges`
gives each key's range from the core and its scaled coordinate, :mod:`.models` simulates the
bench or a full plant open loop from the measured commands, :mod:`.fit` fits and judges the
estimate, :mod:`.report` writes the report. See ``docs/identification.md``.
"""

from .fit import Channel, Identification, ParameterEstimate, identify, noise_level
from .models import BENCH
from .ranges import ParameterRange, fittable_keys, parameter_range
from .record import CHANNELS, MeasuredRecord, read_measured

__all__ = [
    "BENCH",
    "CHANNELS",
    "Channel",
    "Identification",
    "MeasuredRecord",
    "ParameterEstimate",
    "ParameterRange",
    "fittable_keys",
    "identify",
    "noise_level",
    "parameter_range",
    "read_measured",
]
