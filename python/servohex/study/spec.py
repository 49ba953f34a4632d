"""A study as data: the base configuration, the factors with their levels or ranges, the
design that picks their combinations, the metrics to keep, and whether full results are kept.

A spec is a TOML file or the same structure as a dict::

    name = "supply-payload"
    base = "hahn-map"            # a preset name or a TOML parameter file
    controller = "PD"            # the defaults of every run; factors override them
    signal = "circle"
    t_end = 1.0
    design = "lhs"               # grid | random | lhs | sobol
    samples = 16                 # points of a sampled design
    seed = 1
    metrics = ["q_x", "q_xdd", "max:p_i"]
    keep = "metrics"             # metrics | results (full results, every `decimation`-th sample)

    [signal_params]              # parameters of the default signal
    radius = 0.03

    [options]                    # further servohex.simulate() arguments of every run
    substeps = 4

    [[factors]]
    key = "pneumatic.supply_pressure"
    levels = [6e5, 7e5]

    [[factors]]
    key = "payload.mass"
    range = [0.8, 1.2]           # continuous: sampled, or `points` levels in a grid
    scale = "normal"             # lin (uniform) | log (log-uniform) | normal (truncated to the range)
    sd = 0.1                     # of a normal factor; its mean defaults to the range's middle
    relative = true              # the range multiplies the base value
    scaled = ["payload.inertia"] # keys moved in proportion
    model_error = true           # the machine carries it; the controllers are designed on the base value

A factor's ``key`` is a dotted config key, ``controller``, ``plant``, ``signal``, or
``signal.<parameter>``. ``estimates = "all"`` (or a list of keys) adds a continuous factor for
each value the base preset marks ``estimate:`` with a ``range a–b``
(:func:`servohex.sensitivity.preset_values`), controller design tables excepted.

Model errors: a run's plant is the machine of its configuration; by default its named
controller is designed on the same configuration. A config factor with ``model_error = true``
changes the machine only: the controllers are designed on the base value
(:func:`servohex.simulate`'s ``design``). ``designed_on = "base"`` makes every config factor
(the estimates included) a model error: every controller is designed on the base config.

Designs: ``grid`` crosses all levels (a range needs ``points``); ``random``, ``lhs`` (Latin
hypercube) and ``sobol`` (scrambled, :mod:`scipy.stats.qmc`) draw ``samples`` points of the
continuous factors, each crossed with every combination of the factors that have levels, so
that e.g. every controller meets the same sampled machines.

:func:`parse` checks the whole spec, and :func:`servohex.study.plan` every run's
configuration, before anything runs; a bad entry raises :class:`SpecError` naming the field,
the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .. import _core, files, signals as _signals
from ..simulation import _OPTIONS

__all__ = ["DESIGNS", "KEEP", "MAX_RUNS", "SIGNALS", "Factor", "Spec", "SpecError", "load", "parse"]

DESIGNS = ("grid", "random", "lhs", "sobol")
"""Designs a spec may name."""
KEEP = ("metrics", "results")
"""What a study keeps of each run: the catalogue row only, or also the full result."""
SIGNALS = ("earthquake", "sine_sweep", "circle", "ball", "cylinder", "cube_corners", "step")
"""Command inputs a study may run, by their :mod:`servohex.signals` function names."""
MAX_RUNS = 100_000
"""Most runs one study plans (checked before any is built)."""
MAX_FACTORS = 64
"""Most factors of one study."""

_TOP = {
    "name",
    "description",
    "base",
    "plant",
    "controller",
    "signal",
    "signal_params",
    "t_end",
    "options",
    "design",
    "samples",
    "seed",
    "metrics",
    "keep",
    "decimation",
    "factors",
    "estimates",
    "designed_on",
}
_FACTOR = {"key", "levels", "range", "points", "scale", "mean", "sd", "relative", "scaled", "model_error"}
SCALES = ("lin", "log", "normal")
"""How a range is sampled: uniform, log-uniform, or a normal distribution truncated to it."""
DESIGNED_ON = ("machine", "base")
"""What the named controllers are designed on: each run's config (except its model-error
factors), or the base config."""
# simulate() arguments that a study sets itself
_OWN = {"plant", "controller", "signal", "t_end"}


class SpecError(_core.ArgumentError):
    """A study spec that cannot run: ``field`` names the entry (``factors[1].range``),
    ``value`` its value, the message what is allowed."""

    field: str
    value: str


def _error(field: str, value: Any, expected: str) -> SpecError:
    err = SpecError(f"study spec: {field} = {value!r}: {expected}")
    err.field, err.value = field, repr(value)
    return err


@dataclasses.dataclass(frozen=True)
class Factor:
    """One factor of a study (see the module documentation)."""

    key: str
    levels: tuple[Any, ...] | None = None
    """Discrete values (any TOML value), or None for a range."""
    range: tuple[float, float] | None = None
    """(lo, hi) of a continuous factor."""
    points: int | None = None
    """Levels of a range in a grid design (evenly spaced on its scale)."""
    scale: str = "lin"
    """How a range is sampled (:data:`SCALES`): ``"lin"`` uniform, ``"log"`` log-uniform,
    ``"normal"`` normal with ``mean`` and ``sd``, truncated to the range."""
    mean: float | None = None
    sd: float | None = None
    """Mean and standard deviation of a ``"normal"`` factor (before truncation)."""
    relative: bool = False
    """The values multiply the base value (a factor), instead of replacing it."""
    scaled: tuple[str, ...] = ()
    """Config keys moved in proportion to this one (value / base)."""
    model_error: bool = False
    """The machine carries the value, the controllers are designed on the base value."""

    @property
    def kind(self) -> str:
        """``"controller"``, ``"plant"``, ``"signal"``, ``"signal_param"`` or ``"config"``."""
        if self.key in ("controller", "plant", "signal"):
            return self.key
        return "signal_param" if self.key.startswith("signal.") else "config"

    @property
    def continuous(self) -> bool:
        return self.range is not None

    def grid_levels(self) -> tuple[Any, ...]:
        """The levels a grid takes: ``levels``, or ``points`` values over ``range``."""
        if self.levels is not None:
            return self.levels
        assert self.range is not None and self.points is not None
        return tuple(self.at((k / (self.points - 1)) if self.points > 1 else 0.5) for k in range(self.points))

    def at(self, u: float) -> float:
        """The value at the fraction ``u`` in [0, 1] of the range, on its scale."""
        assert self.range is not None
        lo, hi = self.range
        if self.scale == "normal":
            from scipy.stats import truncnorm

            assert self.mean is not None and self.sd is not None
            a, b = (lo - self.mean) / self.sd, (hi - self.mean) / self.sd
            return float(truncnorm.ppf(min(max(u, 0.0), 1.0), a, b, loc=self.mean, scale=self.sd))
        if self.scale == "log":
            sign = -1.0 if lo < 0 else 1.0
            a, b = math.log(abs(lo)), math.log(abs(hi))
            return sign * math.exp(a + u * (b - a))
        return lo + u * (hi - lo)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"key": self.key}
        if self.levels is not None:
            out["levels"] = list(self.levels)
        if self.range is not None:
            out["range"] = list(self.range)
            out["scale"] = self.scale
        if self.scale == "normal":
            out["mean"], out["sd"] = self.mean, self.sd
        if self.points is not None:
            out["points"] = self.points
        if self.relative:
            out["relative"] = True
        if self.scaled:
            out["scaled"] = list(self.scaled)
        if self.model_error:
            out["model_error"] = True
        return out


@dataclasses.dataclass(frozen=True)
class Spec:
    """A validated study spec (see the module documentation); :func:`parse` makes one."""

    name: str
    base: str
    factors: tuple[Factor, ...]
    design: str = "grid"
    samples: int | None = None
    seed: int = 1
    plant: str | None = None
    controller: str | None = None
    signal: str = "circle"
    signal_params: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    t_end: float | None = None
    options: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    metrics: tuple[str, ...] = ("q_x", "q_xdd")
    keep: str = "metrics"
    decimation: int = 1
    description: str = ""
    designed_on: str = "machine"

    def to_dict(self) -> dict[str, Any]:
        """The spec as plain data (what ``study.json`` of a study folder records)."""
        out: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "base": self.base,
            "design": self.design,
            "seed": self.seed,
            "signal": self.signal,
            "signal_params": dict(self.signal_params),
            "options": dict(self.options),
            "metrics": list(self.metrics),
            "keep": self.keep,
            "decimation": self.decimation,
            "factors": [f.to_dict() for f in self.factors],
        }
        if self.designed_on != "machine":
            out["designed_on"] = self.designed_on
        for key in ("samples", "plant", "controller", "t_end"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        return out


def load(source: str | os.PathLike[str] | Mapping[str, Any] | Spec) -> Spec:
    """A spec from a TOML file path, a dict of the same structure, or a :class:`Spec`.

    Raises:
        SpecError: the spec is not valid (see :func:`parse`).
        FileError: the file cannot be read or is not TOML.
    """
    if isinstance(source, Spec):
        return source
    if isinstance(source, Mapping):
        return parse(source)
    path = Path(source)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise files.error(path, exc.strerror or str(exc)) from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise files.error(path, f"not a TOML study spec: {exc}") from None
    base = data.get("base")
    # a base file named relative to the spec is found next to it
    if isinstance(base, str) and base.endswith(".toml") and not Path(base).is_absolute():
        data["base"] = str(path.parent / base)
    return parse(data)


def parse(data: Mapping[str, Any]) -> Spec:
    """Checks a spec given as plain data (every field, the factor keys against the base
    configuration, the names of controllers, plants, signals and metrics) and returns it.

    Raises:
        SpecError: naming the first bad field.
    """
    from ..config import load as load_config
    from ..simulation import controllers, plants
    from .metrics import check_metric

    if not isinstance(data, Mapping):
        raise _error("spec", type(data).__name__, "a table (dict) of study fields")
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise _error(unknown[0], data[unknown[0]], f"not a study field; known: {', '.join(sorted(_TOP))}")
    name = _text(data.get("name", "study"), "name")
    base = _text(data.get("base", "hahn-map"), "base")
    try:
        config = load_config(base)
    except (_core.ConfigError, _core.FileError) as exc:
        raise _error("base", base, f"a preset name or a TOML parameter file ({exc})") from None
    tree = config.to_dict()
    known_plants = plants(config)
    known_controllers = controllers(config)
    plant = data.get("plant")
    if plant is not None:
        plant = _choice(plant, known_plants, "plant")
    controller = data.get("controller")
    if controller is not None:
        controller = _choice(controller, known_controllers, "controller")
    signal = _choice(data.get("signal", "circle"), SIGNALS, "signal")
    signal_params = _table(data.get("signal_params", {}), "signal_params")
    for key in signal_params:
        _signal_parameter(signal, key, f"signal_params.{key}")
    t_end = data.get("t_end")
    if t_end is not None:
        t_end = _positive(t_end, "t_end")
    options = _table(data.get("options", {}), "options")
    for key in options:
        if key in _OWN or key not in _OPTIONS:
            allowed = sorted(_OPTIONS - _OWN - {"signal"})
            raise _error(f"options.{key}", options[key], f"a servohex.simulate() option other than {sorted(_OWN)}: one of {', '.join(allowed)}")
    design = _choice(data.get("design", "grid"), DESIGNS, "design")
    samples = data.get("samples")
    if design != "grid":
        if samples is None:
            raise _error("samples", None, f"the number of points of the {design} design, 1 to {MAX_RUNS}")
        samples = _count(samples, "samples", MAX_RUNS)
    elif samples is not None:
        raise _error("samples", samples, "absent with design = 'grid' (a grid takes every level)")
    seed = _count(data.get("seed", 1), "seed", 2**63 - 1, low=0)
    metrics = data.get("metrics", ["q_x", "q_xdd"])
    if isinstance(metrics, str) or not isinstance(metrics, Sequence) or not metrics:
        raise _error("metrics", metrics, "a non-empty list of metric names")
    for k, m in enumerate(metrics):
        check_metric(m, f"metrics[{k}]", _error)
    if len(set(metrics)) != len(metrics):
        raise _error("metrics", list(metrics), "each metric once")
    keep = _choice(data.get("keep", "metrics"), KEEP, "keep")
    decimation = _count(data.get("decimation", 1), "decimation", 10**6)
    factors = _factors(data.get("factors", []), tree, known_plants, known_controllers, signal, design)
    factors += _estimates(data.get("estimates"), base, tree, factors, design)
    designed_on = _choice(data.get("designed_on", "machine"), DESIGNED_ON, "designed_on")
    if len(factors) > MAX_FACTORS:
        raise _error("factors", f"{len(factors)} factors", f"at most {MAX_FACTORS}")
    spec = Spec(
        name=name,
        description=_description(data.get("description", "")),
        base=base,
        factors=tuple(factors),
        design=design,
        samples=samples,
        seed=seed,
        plant=plant,
        controller=controller,
        signal=signal,
        signal_params=signal_params,
        t_end=t_end,
        options=options,
        metrics=tuple(str(m) for m in metrics),
        keep=keep,
        decimation=decimation,
        designed_on=designed_on,
    )
    count = planned_count(spec)
    if count > MAX_RUNS:
        raise _error("factors", f"{count} runs", f"a study of at most {MAX_RUNS} runs")
    return spec


def planned_count(spec: Spec) -> int:
    """Runs the spec plans: the product of the discrete factors' levels, times the samples
    of a sampled design (computed without building any run)."""
    count = 1
    for f in spec.factors:
        if spec.design == "grid" or not f.continuous:
            count *= len(f.levels) if f.levels is not None else int(f.points or 0)
    if spec.design != "grid" and any(f.continuous for f in spec.factors):
        count *= int(spec.samples or 0)
    return count


def _factors(raw: Any, tree: Mapping[str, Any], plants: Sequence[str], controllers: Sequence[str], signal: str, design: str) -> list[Factor]:
    if not isinstance(raw, Sequence) or isinstance(raw, (str, bytes)):
        raise _error("factors", raw, "a list of factor tables ([[factors]])")
    out: list[Factor] = []
    for k, entry in enumerate(raw):
        where = f"factors[{k}]"
        if not isinstance(entry, Mapping):
            raise _error(where, entry, "a table with key and levels or range")
        unknown = sorted(set(entry) - _FACTOR)
        if unknown:
            raise _error(f"{where}.{unknown[0]}", entry[unknown[0]], f"not a factor field; known: {', '.join(sorted(_FACTOR))}")
        key = _text(entry.get("key"), f"{where}.key")
        if any(f.key == key for f in out):
            raise _error(f"{where}.key", key, "a key no other factor has")
        levels, rng = entry.get("levels"), entry.get("range")
        if (levels is None) == (rng is None):
            raise _error(where, key, "exactly one of levels (a list) and range ([lo, hi])")
        relative = entry.get("relative", False)
        if not isinstance(relative, bool):
            raise _error(f"{where}.relative", relative, "true or false")
        scaled = entry.get("scaled", [])
        if isinstance(scaled, str) or not isinstance(scaled, Sequence):
            raise _error(f"{where}.scaled", scaled, "a list of config keys")
        factor_kind = Factor(key).kind
        if factor_kind != "config" and (relative or scaled):
            raise _error(f"{where}.key", key, "relative and scaled apply to config keys only")
        model_error = entry.get("model_error", False)
        if not isinstance(model_error, bool):
            raise _error(f"{where}.model_error", model_error, "true or false")
        if factor_kind != "config" and model_error:
            raise _error(f"{where}.model_error", model_error, "a model error is a config value the machine carries (a config key), not a name")
        if factor_kind == "signal_param":
            _signal_parameter(signal, key.removeprefix("signal."), f"{where}.key")
        base_value = _config_value(tree, key, f"{where}.key") if factor_kind == "config" else None
        numeric = _is_number(base_value) or (relative and _numbers(base_value))
        if (relative or scaled or rng is not None) and factor_kind == "config" and not numeric:
            raise _error(f"{where}.key", key, f"a numeric config value for a range, relative or scaled factor (it holds {base_value!r})")
        for s_key in scaled:
            current = _config_value(tree, str(s_key), f"{where}.scaled")
            if not _numbers(current):
                raise _error(f"{where}.scaled", s_key, f"a numeric config value (it holds {current!r})")
            if isinstance(base_value, (int, float)) and float(base_value) == 0.0:
                raise _error(f"{where}.key", key, "a base value other than 0: scaled keys move in proportion to it")
        parsed_levels = None
        if levels is not None:
            if isinstance(levels, (str, bytes)) or not isinstance(levels, Sequence) or not levels:
                raise _error(f"{where}.levels", levels, "a non-empty list of values")
            parsed_levels = tuple(levels)
            for j, level in enumerate(parsed_levels):
                _check_level(factor_kind, level, f"{where}.levels[{j}]", plants, controllers, relative)
            if len(set(map(repr, parsed_levels))) != len(parsed_levels):
                raise _error(f"{where}.levels", list(levels), "each level once")
            if any(entry.get(k) is not None for k in ("points", "scale", "mean", "sd")):
                raise _error(where, key, "points, scale, mean and sd apply to a range, not to levels")
        parsed_range = None
        points = None
        scale = "lin"
        mean = sd = None
        if rng is not None:
            if factor_kind in ("controller", "plant", "signal"):
                raise _error(f"{where}.range", rng, f"levels: the {factor_kind} is a name")
            if not (isinstance(rng, Sequence) and len(rng) == 2 and all(_is_number(v) and math.isfinite(float(v)) for v in rng)):
                raise _error(f"{where}.range", rng, "[lo, hi]: two finite numbers")
            lo, hi = float(rng[0]), float(rng[1])
            if not lo < hi:
                raise _error(f"{where}.range", rng, "lo < hi")
            scale = _choice(entry.get("scale", "lin"), SCALES, f"{where}.scale")
            if scale == "log" and lo * hi <= 0:
                raise _error(f"{where}.range", rng, "ends of one sign, neither 0, on a log scale")
            if scale == "normal":
                if design == "grid":
                    raise _error(f"{where}.scale", scale, "lin or log in a grid design: a normal factor is sampled (random, lhs or sobol)")
                sd = _positive(entry.get("sd"), f"{where}.sd")
                raw_mean = entry.get("mean", 0.5 * (lo + hi))
                if not (_is_number(raw_mean) and lo <= float(raw_mean) <= hi):
                    raise _error(f"{where}.mean", raw_mean, f"a number in the range [{lo}, {hi}]")
                mean = float(raw_mean)
            elif entry.get("mean") is not None or entry.get("sd") is not None:
                raise _error(where, key, "mean and sd apply to scale = 'normal'")
            parsed_range = (lo, hi)
            if entry.get("points") is not None:
                points = _count(entry["points"], f"{where}.points", MAX_RUNS)
            elif design == "grid":
                raise _error(f"{where}.points", None, "the number of levels of the range in a grid design")
        out.append(Factor(key, parsed_levels, parsed_range, points, scale, mean, sd, relative, tuple(str(s) for s in scaled), model_error))
    return out


def _estimates(raw: Any, base: str, tree: Mapping[str, Any], factors: list[Factor], design: str) -> list[Factor]:
    from ..sensitivity import preset_values

    if raw is None:
        return []
    if design == "grid":
        raise _error("estimates", raw, "a sampled design (random, lhs or sobol): the estimates are ranges")
    marked = {p.key: p for p in preset_values(base) if p.marker == "estimate" and p.range is not None and _is_number(p.value)}
    if raw == "all":
        keys = [k for k in marked if not k.startswith("control.")]
    elif isinstance(raw, Sequence) and not isinstance(raw, str):
        keys = [str(k) for k in raw]
        for k in keys:
            if k not in marked:
                raise _error("estimates", k, f"a value that {base} marks 'estimate:' with a range; those are: {', '.join(marked)}")
    else:
        raise _error("estimates", raw, "'all' or a list of keys the base preset marks 'estimate:' with a range")
    taken = {k for f in factors for k in (f.key, *f.scaled)}
    out = []
    for k in keys:
        if k in taken:
            continue
        lo, hi = marked[k].range  # type: ignore[misc]
        _config_value(tree, k, "estimates")
        if lo < hi:
            out.append(Factor(k, range=(lo, hi)))
    return out


def _check_level(kind: str, level: Any, where: str, plants: Sequence[str], controllers: Sequence[str], relative: bool) -> None:
    if kind == "controller":
        _choice(level, controllers, where)
    elif kind == "plant":
        _choice(level, plants, where)
    elif kind == "signal":
        _choice(level, SIGNALS, where)
    elif relative and not (_is_number(level) and math.isfinite(float(level))):
        raise _error(where, level, "a finite number (a factor on the base value)")


def _signal_parameter(signal: str, name: str, where: str) -> None:
    params = [p for p in inspect.signature(getattr(_signals, signal)).parameters if p != "home"]
    if name not in params:
        raise _error(where, name, f"a parameter of signals.{signal}: {', '.join(params)}")


def _config_value(tree: Mapping[str, Any], key: str, where: str) -> Any:
    node: Any = tree
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise _error(where, key, "a dotted key of the base configuration (e.g. payload.mass), controller, plant, signal or signal.<parameter>")
        node = node[part]
    return node


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _numbers(x: Any) -> bool:
    if isinstance(x, list):
        return bool(x) and all(_numbers(v) for v in x)
    return _is_number(x)


def _text(x: Any, where: str) -> str:
    if not isinstance(x, str) or not x.strip():
        raise _error(where, x, "a non-empty string")
    return x


def _description(x: Any) -> str:
    if not isinstance(x, str):
        raise _error("description", x, "a string")
    return x


def _choice(x: Any, allowed: Sequence[str], where: str) -> str:
    if isinstance(x, str):
        for a in allowed:
            if x.strip().replace("-", "_").upper() == a.replace("-", "_").upper():
                return a
    raise _error(where, x, f"one of {', '.join(allowed)}")


def _table(x: Any, where: str) -> dict[str, Any]:
    if not isinstance(x, Mapping):
        raise _error(where, x, "a table")
    return {str(k): v for k, v in x.items()}


def _positive(x: Any, where: str) -> float:
    if not _is_number(x) or not (math.isfinite(float(x)) and float(x) > 0):
        raise _error(where, x, "a finite number > 0")
    return float(x)


def _count(x: Any, where: str, top: int, *, low: int = 1) -> int:
    if isinstance(x, bool) or not isinstance(x, int) or not low <= x <= top:
        raise _error(where, x, f"an integer from {low} to {top}")
    return int(x)
