"""The points of a study's design: which value each factor takes in each run.

``grid`` crosses every level of every factor (a range takes ``points`` levels). The sampled
designs draw ``samples`` points in the unit cube of the continuous factors and map each
coordinate onto its factor's range (on its scale): ``random`` (independent uniform),
``lhs`` (Latin hypercube: each factor's range cut into ``samples`` strata, one point per
stratum) and ``sobol`` (scrambled Sobol' sequence), both from :mod:`scipy.stats.qmc`. Each
sampled point is crossed with every combination of the factors that have levels. The same
spec and seed give the same points.

>>> from servohex.study import designs, spec
>>> s = spec.parse({"base": "hahn-map", "design": "lhs", "samples": 4, "factors": [
...     {"key": "payload.mass", "range": [10.0, 30.0]}, {"key": "controller", "levels": ["PD", "MS"]}]})
>>> points = designs.points(s)
>>> len(points), sorted(points[0])
(8, ['controller', 'payload.mass'])
"""

from __future__ import annotations

import itertools
import warnings
from typing import Any

import numpy as np

from .spec import Spec

__all__ = ["points", "unit_points"]


def unit_points(design: str, n: int, dimensions: int, seed: int) -> np.ndarray:
    """``n`` points of ``design`` (``"random"``, ``"lhs"`` or ``"sobol"``) in [0, 1)^dimensions,
    shape (n, dimensions)."""
    from scipy.stats import qmc

    rng = np.random.default_rng(seed)
    if design == "random":
        return rng.random((n, dimensions))
    engine = qmc.LatinHypercube(d=dimensions, rng=rng) if design == "lhs" else qmc.Sobol(d=dimensions, scramble=True, rng=rng)
    with warnings.catch_warnings():
        # Sobol' balance needs a power of 2 points; other counts are still a valid sample
        warnings.simplefilter("ignore", UserWarning)
        out: np.ndarray = engine.random(n)
    return out


def points(spec: Spec) -> list[dict[str, Any]]:
    """Every run's factor values, in run order: sample-major, the discrete combinations
    (in the order of the factors and their levels) inside."""
    if spec.design == "grid":
        grid = [f.grid_levels() for f in spec.factors]
        return [dict(zip((f.key for f in spec.factors), combo, strict=True)) for combo in itertools.product(*grid)]
    continuous = [f for f in spec.factors if f.continuous]
    discrete = [f for f in spec.factors if not f.continuous]
    combos = [dict(zip((f.key for f in discrete), c, strict=True)) for c in itertools.product(*(f.grid_levels() for f in discrete))]
    if not continuous:
        return combos
    cube = unit_points(spec.design, int(spec.samples or 0), len(continuous), spec.seed)
    out = []
    for row in cube:
        sampled = {f.key: f.at(float(u)) for f, u in zip(continuous, row, strict=True)}
        out += [{**sampled, **c} for c in combos]
    order = [f.key for f in spec.factors]
    return [{k: p[k] for k in order} for p in out]
