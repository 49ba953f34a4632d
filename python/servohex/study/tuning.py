"""Automatic tuning: Optuna's TPE sampler over the design parameters a controller declares
tunable in the core (:mod:`servohex.study.tunables`), every trial a run of the study executor
(local cores or a Dask cluster) and a row of the catalogue.

The objective is an expression of metrics (:mod:`servohex.study.metrics`) such as
``sqrt(q_x*q_xdd)``, maximised or minimised; constraints such as ``q_xdd >= 0.0257`` make a
trial infeasible when violated (TPE's constrained mode, ``Trial.set_constraint``: an infeasible trial is never
the best, and the sampler learns where the feasible region is). The first trial is the
configuration's own design, so that the tuned design is never worse than the preset's on
the objective. Trials run in batches of the executor's parallelism (TPE's constant liar
keeps a batch's trials apart). Rerunning the same command resumes: the trials of the
catalogue are given back to the sampler and only the rest of the budget runs; a larger
budget extends a finished tuning.

>>> from servohex.study import tuning
>>> t = tuning.tune("hahn-map", controller="PD", signal="circle", t_end=0.3, budget=4, out="out/tune-pd")
>>> t.trials, t.best["trial"] >= 0
(4, True)
>>> print(t.fragment_path.read_text())  # doctest: +SKIP
"""

from __future__ import annotations

import ast
import dataclasses
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .. import _core, files
from ..config import Config, load
from ..simulation import controller_name, controllers
from .catalogue import Catalogue
from .executors import Executor, executor
from .metrics import QUALITY, STEP, check_metric, column
from .runner import Progress, _progress
from .runs import Outcome, entry
from .spec import SIGNALS, SpecError, _choice, _error
from .tunables import Tunable, apply, design_values, fragment, tunable

__all__ = ["MAX_BUDGET", "Objective", "Tuning", "tune"]

MAX_BUDGET = 100_000
"""Most trials of one tuning."""

_FUNCTIONS: dict[str, Callable[..., float]] = {"sqrt": math.sqrt, "log": math.log, "exp": math.exp, "abs": abs, "min": min, "max": max}
_OPERATORS: dict[type, Callable[[float, float], float]] = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}


@dataclasses.dataclass(frozen=True)
class Objective:
    """An expression of metrics to optimise, and constraints on metrics.

    >>> o = Objective.parse("sqrt(q_x*q_xdd)", constraints=["q_xdd >= 0.02"])
    >>> o.value({"q_x": 100.0, "q_xdd": 0.04}), o.violations({"q_x": 100.0, "q_xdd": 0.04})
    (2.0, [-0.02])
    """

    expression: str
    direction: str = "maximize"
    constraints: tuple[str, ...] = ()
    metrics: tuple[str, ...] = ()
    """The metrics the expression and the constraints name."""

    @classmethod
    def parse(cls, expression: str, *, direction: str = "maximize", constraints: Sequence[str] = ()) -> Objective:
        """Checks the expression (numbers, metric names, + - * / **, sqrt log exp abs min max)
        and constraints (``expression >= expression`` or ``<=``).

        Raises:
            SpecError: naming the objective or constraint and what it may contain.
        """
        names: list[str] = []
        _check(expression, "objective", names, comparison=False)
        for k, c in enumerate(constraints):
            _check(c, f"constraints[{k}]", names, comparison=True)
        direction = _choice(direction, ("maximize", "minimize"), "direction")
        return cls(expression, direction, tuple(constraints), tuple(dict.fromkeys(names)))

    def value(self, metrics: Mapping[str, float]) -> float:
        """The objective for a run's metrics (NaN where a metric is NaN or the arithmetic fails)."""
        return _evaluate(self.expression, metrics)

    def violations(self, metrics: Mapping[str, float]) -> list[float]:
        """Per constraint: <= 0 when it holds (Optuna's convention), the amount it misses by
        otherwise; +inf where it cannot be evaluated."""
        out = []
        for c in self.constraints:
            node = ast.parse(c, mode="eval").body
            assert isinstance(node, ast.Compare)
            left = _node(node.left, metrics)
            right = _node(node.comparators[0], metrics)
            miss = right - left if isinstance(node.ops[0], (ast.GtE, ast.Gt)) else left - right
            out.append(miss if math.isfinite(miss) else math.inf)
        return out


def _metric_name(identifier: str) -> str | None:
    for m in (*QUALITY, *STEP):
        if identifier == column(m):
            return m
    if identifier.startswith("max_"):
        return "max:" + identifier[4:]
    return None


def _check(text: str, where: str, names: list[str], *, comparison: bool) -> None:
    allowed = "numbers, metric names, + - * / **, and sqrt, log, exp, abs, min, max"
    if not isinstance(text, str):
        raise _error(where, text, f"an expression of {allowed}")
    try:
        tree = ast.parse(text, mode="eval").body
    except SyntaxError:
        raise _error(where, text, f"an expression of {allowed}") from None
    if comparison:
        if not (isinstance(tree, ast.Compare) and len(tree.ops) == 1 and isinstance(tree.ops[0], (ast.GtE, ast.LtE, ast.Gt, ast.Lt))):
            raise _error(where, text, "a comparison 'expression >= expression' or '<='")
    elif isinstance(tree, ast.Compare):
        raise _error(where, text, "an expression, not a comparison (constraints go into --constraint)")
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            metric = _metric_name(node.id)
            if node.id in _FUNCTIONS:
                continue
            if metric is None:
                raise _error(where, text, f"{node.id!r} is neither a metric ({', '.join(QUALITY + STEP)}, max_<series>) nor a function")
            check_metric(metric, where, _error)
            names.append(metric)
        elif isinstance(node, ast.Call):
            if not (isinstance(node.func, ast.Name) and node.func.id in _FUNCTIONS) or node.keywords:
                raise _error(where, text, f"calls of {', '.join(_FUNCTIONS)} only")
        elif isinstance(node, ast.BinOp):
            if type(node.op) not in _OPERATORS:
                raise _error(where, text, f"an expression of {allowed}")
        elif isinstance(node, ast.UnaryOp):
            if not isinstance(node.op, (ast.USub, ast.UAdd)):
                raise _error(where, text, f"an expression of {allowed}")
        elif isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise _error(where, text, f"an expression of {allowed}")
        elif not isinstance(node, (ast.Compare, ast.Load, ast.cmpop, ast.operator, ast.unaryop)):
            raise _error(where, text, f"an expression of {allowed}")


def _evaluate(text: str, metrics: Mapping[str, float]) -> float:
    return _node(ast.parse(text, mode="eval").body, metrics)


def _node(node: ast.AST, metrics: Mapping[str, float]) -> float:
    try:
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return float(node.value)
        if isinstance(node, ast.Name):
            return float(metrics[_metric_name(node.id) or node.id])
        if isinstance(node, ast.UnaryOp):
            v = _node(node.operand, metrics)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.BinOp):
            return float(_OPERATORS[type(node.op)](_node(node.left, metrics), _node(node.right, metrics)))
        if isinstance(node, ast.Call):
            assert isinstance(node.func, ast.Name)
            return float(_FUNCTIONS[node.func.id](*(_node(a, metrics) for a in node.args)))
    except (ValueError, ZeroDivisionError, OverflowError, TypeError):
        return math.nan
    raise AssertionError(f"unchecked expression node {ast.dump(node)}")


@dataclasses.dataclass(frozen=True)
class Tuning:
    """What :func:`tune` found."""

    folder: Path
    controller: str
    objective: Objective
    parameters: tuple[Tunable, ...]
    trials: int
    """Trials in the catalogue (this call's and those resumed)."""
    ran: int
    best: dict[str, Any] | None
    """The catalogue row of the best feasible trial: ``trial``, the parameter values, the
    metrics, ``objective``; None when no trial completed and met the constraints."""
    design: dict[str, Any]
    """The row of trial 0, the configuration's own design."""
    values: dict[str, Any]
    """The best parameter values, by name (none without a feasible trial)."""
    config: Config
    """The configuration with the best values."""
    fragment_path: Path | None
    """``best.toml``: the changed keys as a config fragment (None without a feasible trial)."""
    wall_time: float


def tune(
    config: Config | str | os.PathLike[str],
    *,
    controller: str,
    out: str | os.PathLike[str],
    signal: str = "sine_sweep",
    signal_params: Mapping[str, Any] | None = None,
    plant: str | None = None,
    t_end: float | None = None,
    options: Mapping[str, Any] | None = None,
    objective: str = "sqrt(q_x*q_xdd)",
    direction: str = "maximize",
    constraints: Sequence[str] = (),
    budget: int = 200,
    parameters: Sequence[str] | None = None,
    seed: int = 1,
    cluster: Any = None,
    batch: int | None = None,
    progress: Callable[[Progress], None] | None = None,
) -> Tuning:
    """Tunes ``controller`` on ``config`` following ``signal`` with ``budget`` trials.

    Args:
        config: a Config, a preset name or a TOML path.
        controller: a built-in controller (its tunable parameters come from the core).
        out: the folder of the catalogue (``catalogue/``, ``study.json``) and ``best.toml``.
        signal, signal_params: the command input (:data:`servohex.study.spec.SIGNALS`) and
            its parameters.
        plant, t_end, options: as for :func:`servohex.simulate`.
        objective, direction, constraints: see :class:`Objective`.
        budget: trials in all, the configuration's own design (trial 0) included.
        parameters: names of the tunable parameters to search (default all of the
            controller's); the others keep the configuration's design.
        seed: seed of the sampler.
        cluster: where the trials run (:func:`servohex.study.executors.executor`).
        batch: trials per batch on local cores (default one per core).
        progress: called after every finished trial.

    Raises:
        SpecError: a bad objective, constraint, parameter name, signal or budget.
        ArgumentError: an unknown controller, one without tunable parameters or that the
            configuration cannot host; ``out`` holds another study.
    """
    import optuna

    begin = time.perf_counter()
    cfg = config if isinstance(config, Config) else load(config)
    name = controller_name(controller)
    if name not in controllers(cfg):
        raise _core.ArgumentError(f"argument: controller {name} cannot run on {cfg.name}; it hosts {', '.join(controllers(cfg))}")
    params = tunable(name)
    if parameters is not None:
        known = {p.name for p in params}
        for k, p_name in enumerate(parameters):
            if p_name not in known:
                raise _error(f"parameters[{k}]", p_name, f"a tunable parameter of {name}: {', '.join(sorted(known))}")
        params = [p for p in params if p.name in set(parameters)]
    if not params:
        raise _core.ArgumentError(f"argument: controller {name} declares no tunable parameters")
    goal = Objective.parse(objective, direction=direction, constraints=constraints)
    signal = _choice(signal, SIGNALS, "signal")
    if isinstance(budget, bool) or not isinstance(budget, int) or not 1 <= budget <= MAX_BUDGET:
        raise _error("budget", budget, f"an integer from 1 to {MAX_BUDGET}")
    metrics = tuple(dict.fromkeys(("q_x", "q_xdd", *goal.metrics)))
    run_options = dict(options or {})
    described = {
        "base": cfg.to_toml(),
        "controller": name,
        "signal": signal,
        "signal_params": dict(signal_params or {}),
        "plant": plant,
        "t_end": t_end,
        "options": run_options,
        "objective": goal.expression,
        "direction": goal.direction,
        "constraints": list(goal.constraints),
        "parameters": [p.name for p in params],
        "seed": seed,
    }
    catalogue = Catalogue(out)
    catalogue.open("tune", described, budget)
    distributions = {p.name: _distribution(p) for p in params}
    sampler = optuna.samplers.TPESampler(seed=seed, multivariate=True, constant_liar=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="maximize" if goal.direction == "maximize" else "minimize", sampler=sampler)
    rows = {int(r["trial"]): r for r in catalogue.rows()}
    design = design_values(cfg, params)
    # the sampler numbers trials by their count: a trial lost earlier stays a failed one
    for number in range(max(rows, default=-1) + 1):
        study.add_trial(_frozen(rows.get(number), params, distributions, design))
    if 0 not in rows:
        study.enqueue_trial({p.name: _flip(p, design[p.name]) for p in params})
    runner = executor(cluster, batch=batch)
    own = not isinstance(cluster, Executor)
    session = time.perf_counter()
    ran = 0

    def trial_entry(trial: Any) -> dict[str, Any]:
        values = {p.name: _flip(p, trial.params[p.name]) for p in params}
        try:
            tuned = apply(cfg, params, values)
        except _core.ConfigError as exc:
            raise SpecError(f"tune: trial {trial.number} {values}: {exc}") from None
        e = entry(
            trial.number,
            values,
            tuned,
            plant=plant,
            controller=name,
            signal=signal,
            signal_params=signal_params or {},
            t_end=t_end,
            options=run_options,
        )
        return e.to_dict()

    try:
        attempts = 0
        while len(rows) < budget and attempts < 2 * budget:
            size = min(runner.parallelism, budget - len(rows))
            trials = [study.ask(distributions) for _ in range(size)]
            attempts += size
            by_number = {t.number: t for t in trials}
            finished: dict[int, Outcome] = {}

            def done(outcome: Outcome, finished: dict[int, Outcome] = finished) -> None:
                nonlocal ran
                number = int(outcome.row["index"])
                metric_values = {m: float(outcome.row[column(m)]) for m in metrics}
                value = goal.value(metric_values) if outcome.row["status"] == "completed" else math.nan
                violation = goal.violations(metric_values) if goal.constraints else []
                outcome.row.update({"trial": number, "objective": value, "feasible": bool(math.isfinite(value) and all(v <= 0 for v in violation))})
                outcome.row.update({f"violation_{k}": v for k, v in enumerate(violation)})
                catalogue.record(outcome)
                finished[number] = outcome
                rows[number] = outcome.row
                ran += 1
                if progress is not None:
                    progress(_progress(len(rows), budget, sum(1 for r in rows.values() if r["status"] != "completed"), ran, time.perf_counter() - session))

            runner.run([trial_entry(t) for t in trials], metrics, "metrics", 1, done)
            for number, trial in by_number.items():
                outcome = finished.get(number)
                if outcome is None or not math.isfinite(outcome.row["objective"]):
                    study.tell(trial, state=optuna.trial.TrialState.FAIL)
                    continue
                for k in range(len(goal.constraints)):
                    trial.set_constraint(f"c{k}", outcome.row[f"violation_{k}"])
                study.tell(trial, outcome.row["objective"])
    finally:
        if own:
            runner.close()
    feasible = [r for r in rows.values() if r.get("feasible")]
    sign = 1.0 if goal.direction == "maximize" else -1.0
    best = max(feasible, key=lambda r: (sign * r["objective"], -r["trial"])) if feasible else None
    values = {p.name: best[p.name] for p in params} if best is not None else {}
    path = Path(out) / "best.toml"
    if best is not None:
        lines = [
            f"{name} on {cfg.name}, {signal}: best of {len(rows)} trials (TPE, seed {seed}), trial {best['trial']}",
            f"objective {goal.direction} {goal.expression} = {best['objective']:.6g}"
            + (f" subject to {', '.join(goal.constraints)}" if goal.constraints else ""),
            "metrics: " + ", ".join(f"{m} {best[column(m)]:.6g}" for m in metrics),
        ]
        files.write_text(path, fragment(cfg, params, values, comment=lines))
    else:
        path.unlink(missing_ok=True)
    return Tuning(
        folder=Path(out),
        controller=name,
        objective=goal,
        parameters=tuple(params),
        trials=len(rows),
        ran=ran,
        best=best,
        design=rows.get(0, {}),
        values=values,
        config=apply(cfg, params, values),
        fragment_path=path if best is not None else None,
        wall_time=time.perf_counter() - begin,
    )


def _distribution(p: Tunable) -> Any:
    import optuna

    if p.kind == "switch":
        return optuna.distributions.CategoricalDistribution([False, True])
    lo, hi = (abs(p.hi), abs(p.lo)) if p.lo < 0 and p.scale == "log" else (p.lo, p.hi)
    return optuna.distributions.FloatDistribution(lo, hi, log=p.scale == "log")


def _flip(p: Tunable, x: Any) -> Any:
    """Parameter value <-> sampler value (its own inverse): a log range of negative values is
    sampled by its magnitude."""
    if p.kind == "switch":
        return bool(x)
    return -float(x) if p.lo < 0 and p.scale == "log" else float(x)


def _frozen(row: Mapping[str, Any] | None, params: Sequence[Tunable], distributions: Mapping[str, Any], design: Mapping[str, Any]) -> Any:
    """A trial of the catalogue (or, for a trial without a row, a failed one) for the sampler."""
    import optuna

    values = {p.name: _flip(p, (design if row is None else row)[p.name]) for p in params}
    ok = row is not None and row["status"] == "completed" and math.isfinite(row["objective"])
    constraints = (
        {} if not ok or row is None else {f"c{k.removeprefix('violation_')}": row[k] for k in row if k.startswith("violation_") and row[k] is not None}
    )
    return optuna.trial.create_trial(
        params=values,
        distributions=dict(distributions),
        value=row["objective"] if ok and row is not None else None,
        state=optuna.trial.TrialState.COMPLETE if ok else optuna.trial.TrialState.FAIL,
        constraints=constraints or None,
    )
