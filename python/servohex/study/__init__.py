"""Studies at scale: parameter sweeps, Monte Carlo over estimates and model errors, automatic
tuning, on all local cores or a Dask cluster, with a queryable catalogue.

- :mod:`~servohex.study.spec` — a study as a TOML file or dict: base configuration, factors,
  design (grid, random, Latin hypercube, Sobol'), metrics, what to keep; checked whole before
  anything runs.
- :mod:`~servohex.study.runs`, :mod:`~servohex.study.executors` — the runs as plain data, and
  where they execute (local cores, Dask).
- :mod:`~servohex.study.catalogue` — one Parquet row per finished run, written at once; SQL
  with DuckDB.
- :mod:`~servohex.study.runner` — :func:`run`: plan, resume, execute, progress.
- :mod:`~servohex.study.plots` — main effects, interactions, response surfaces, distributions.
- :mod:`~servohex.study.tuning` — Optuna TPE over the design parameters that the core declares
  tunable (:func:`tunable`), through the same executors and catalogue.

>>> from servohex import study
>>> [p.name for p in study.tunable("PD")]
['control.pd.kp', 'control.pd.kd']
"""

from . import plots, tuning
from .catalogue import Catalogue
from .executors import Dask, Executor, Local
from .runner import Progress, Study, run
from .spec import Factor, Spec, SpecError, load, parse
from .tunables import Tunable, tunable

__all__ = [
    "Catalogue",
    "Dask",
    "Executor",
    "Factor",
    "Local",
    "Progress",
    "Spec",
    "SpecError",
    "Study",
    "Tunable",
    "load",
    "parse",
    "plots",
    "run",
    "tunable",
    "tuning",
]
