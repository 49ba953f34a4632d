"""Runs paced to the wall clock: sample k starts at t0 + k ts, and every sample's timing is
measured against its deadline t0 + (k + 1) ts; the commands come from the run's controller or,
with ``controller="udp"``, from another process over UDP (a controller under test, hardware in
the loop).

>>> import servohex as sx
>>> result, report = sx.realtime("hahn-map", signal=sx.signals.circle(), controller="PD", duration=0.05)
>>> report.samples, len(result.t)
(51, 51)
>>> report.wall_time >= 0.05  # sample 50 starts 50 ms after sample 0
True

Pacing does not change the physics: the Result equals that of :func:`servohex.simulate` with
the same arguments (``t_end`` = ``duration``), except for the timing fields. Before each
sample the loop sleeps until ``spin`` (200 us by default) before its start, then spins on the
clock; a sample that starts late runs at once (none is skipped). The core (Rust, without the
GIL) measures each sample's start error (actual start - t0 - k ts) and the time of its own
work; :class:`RealtimeReport` gives p50, p99 and maximum of both and the counts of late
samples (their step finished after the deadline) and overruns (they started after it).

With ``controller="udp"`` the simulation sends a measurement packet to ``udp_peer`` at the start
of every sample and waits until ``command_deadline`` after it (default ts / 2) for the command
packet that answers it; a command that has not arrived by then is missing and the last one is
held (zero before the first). The packet format and a client are in docs/realtime.md.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

from . import _core
from .config import Config
from .result import Result
from .signals import Signal
from .simulation import _DEFAULTS, _OPTIONS, _describe, _number, _result

__all__ = ["UDP", "RealtimeReport", "realtime"]

UDP = "udp"
"""The ``controller`` of a run whose commands come from a UDP peer."""

# simulate()'s options that realtime() forwards as they are: the end time is the duration, and
# signal, plant and controller are its own arguments
_FORWARDED = _OPTIONS - {"signal", "plant", "controller", "t_end"}


@dataclass(frozen=True)
class RealtimeReport:
    """Timing of a paced run (see :func:`realtime`). For a run that completed with a UDP peer:
    ``commands_applied + commands_missing == samples == packets_sent`` and ``packets_received ==
    commands_applied + commands_stale + packets_rejected``. Percentiles are nearest-rank from a
    histogram with bins 0.5 % wide (at most 0.5 % above the exact value); maxima are exact."""

    samples: int
    """Samples run, settle phase included."""
    sample_time: float
    """ts (s)."""
    late: int
    """Samples whose step finished after their deadline t0 + (k + 1) ts."""
    overruns: int
    """Samples that started after their own deadline (the loop a whole period behind)."""
    start_error_p50: float
    """Median of start - (t0 + k ts) (s)."""
    start_error_p99: float
    """99th percentile of the start error (s)."""
    start_error_max: float
    """Largest start error (s)."""
    compute_p50: float
    """Median of a sample's own work: measure, send, step the plant (s); the wait for a UDP
    command not included."""
    compute_p99: float
    """99th percentile of that work (s)."""
    compute_max: float
    """Longest (s)."""
    wall_time: float
    """From t0 to the end of the last sample (s)."""
    spin: float
    """How long before each start the loop stopped sleeping and spun (s)."""
    udp_local: str | None
    """The simulation's address (``IP:port``); None without a UDP peer."""
    udp_peer: str | None
    """The peer's address; None without one."""
    command_deadline: float | None
    """How long after a sample's start its command could arrive (s); None without a peer."""
    packets_sent: int
    """Measurement packets sent (0 without a peer, as the other counts)."""
    packets_received: int
    """Datagrams read."""
    commands_applied: int
    """Commands that arrived by their deadline and were applied."""
    commands_missing: int
    """Samples whose command had not arrived by the deadline: the last command held."""
    commands_stale: int
    """Well-formed answers to an earlier sample (the peer was late), dropped."""
    packets_rejected: int
    """Datagrams rejected: wrong magic, version, length, counts or sequence, non-finite values,
    another sender."""
    first_rejection: str | None
    """Why the first one was rejected."""


def realtime(
    config: Config | str | os.PathLike[str],
    *,
    signal: Signal,
    duration: float,
    plant: str | None = None,
    controller: str | Any | None = None,
    udp_bind: str | None = None,
    udp_peer: str | None = None,
    command_deadline: float | None = None,
    spin: float | None = None,
    raise_on_error: bool = True,
    **options: Any,
) -> tuple[Result, RealtimeReport]:
    """Runs ``controller`` on ``plant`` following ``signal``, paced to the wall clock.

    Args:
        config, signal, plant: as for :func:`servohex.simulate`.
        duration: run time (s, 0 < duration <= 86400): the end time of the run; a settle phase
            runs before it and is paced too.
        controller: a controller name or object as for :func:`servohex.simulate` (default: the
            config's), or ``"udp"``: the commands come from ``udp_peer``.
        udp_bind: the simulation's address, ``"IP:port"`` (port 0: any free one); default: an
            ephemeral port on the loopback address for a loopback peer, else on every address
            of the peer's family.
        udp_peer: the peer's address ``"IP:port"``, for ``controller="udp"``: measurement
            packets go there, and only its datagrams are read as commands.
        command_deadline: how long after a sample's start its command may arrive (s, at most
            1 s); default ts / 2. Longer than ts, a slow peer makes samples late instead of
            missing.
        spin: the loop sleeps until ``spin`` before each sample's start, then spins (s, 0 to
            0.01; default 2e-4: a sleeping thread wakes 50-120 us late on a loaded machine);
            0 only sleeps.
        raise_on_error: as for :func:`servohex.simulate`.
        **options: the other options of :func:`servohex.simulate` (``ts``, ``integrator``,
            ``substeps``, ``settle``, ``sensors``, ...), but not ``t_end``.

    Returns:
        The :class:`servohex.Result` (controller ``"external"`` for a UDP run) and the
        :class:`RealtimeReport`.

    Raises:
        SimulationError: the run stopped early, or the UDP link broke (``err.result`` and
            ``err.report`` hold what was done).
        KeyboardInterrupt: Ctrl-C stopped the run within a sample (``err.result``,
            ``err.report``; ``status == "interrupted"``).
        ArgumentError: an option out of range, an address that does not parse or cannot be
            bound, ``controller="udp"`` without ``udp_peer`` or a peer with another controller,
            and the errors of :func:`servohex.simulate`.
    """
    udp = isinstance(controller, str) and controller.strip().lower() == UDP
    if udp and udp_peer is None:
        raise _core.ArgumentError('argument: controller = "udp" needs udp_peer, the "IP:port" of the process that sends the commands')
    if not udp and udp_peer is not None:
        raise _core.ArgumentError(f'argument: udp_peer = {udp_peer!r} given with controller = {controller!r}: commands from a UDP peer need controller = "udp"')
    unknown = sorted(set(options) - _FORWARDED)
    if unknown:
        raise _core.ArgumentError(f"argument: unknown realtime() arguments {unknown}; it takes those of simulate() but t_end (the duration is the end time)")
    paced = _core.realtime_options(
        duration=_number(duration, "duration"),
        spin=None if spin is None else _number(spin, "spin"),
        udp_bind=None if udp_bind is None else str(udp_bind),
        udp_peer=None if udp_peer is None else str(udp_peer),
        command_deadline=None if command_deadline is None else _number(command_deadline, "command_deadline"),
    )
    described = {name: _DEFAULTS[name] for name in _FORWARDED if name in _DEFAULTS} | options
    spec, context = _describe(config, signal=signal, plant=plant, controller=None if udp else controller, t_end=_number(duration, "duration"), **described)
    raw, timing = _core.realtime(spec, paced)
    if udp:
        context["options"]["controller"] = raw["controller"]
    result, error = _result(raw, context)
    report = RealtimeReport(**timing)
    if error is not None:
        setattr(error, "report", report)  # noqa: B010 - an attribute the exception type does not declare
        if raise_on_error or not isinstance(error, _core.SimulationError):
            raise error
    return result, report
