"""sx.realtime and ``servohex realtime``: a run paced to the wall clock is the run sx.simulate
gives; with a UDP peer (a thread of this test on 127.0.0.1) every command the peer sent in time
is the command recorded, and what it sends wrong is counted. Timing is never asserted beyond
what pacing guarantees (sample k does not start before k ts): the machine may be loaded, so
the UDP tests give the peer a generous command deadline and check the counts for consistency.
The packet codec and the histogram are tested in the core (crates/servohex/src/sim/realtime.rs)."""

import _thread
import socket
import struct
import threading
import time

import numpy as np
import pytest

import servohex as sx
from servohex.cli import main

HEADER = struct.Struct("<4sIQdII")  # magic, version, sequence, time, n_legs, values that follow
ARRAYS = ("t", "pose", "pose_ref", "velocity", "acceleration", "u", "z", "p_i", "p_ii", "spool", "force", "supply_flow")


@pytest.fixture(scope="module")
def hahn():
    return sx.load("hahn-map")


def command(sequence, time_, u, *, magic=b"SXC1", version=1, n_legs=None):
    u = np.asarray(u, dtype="<f8")
    n = len(u) if n_legs is None else n_legs
    return HEADER.pack(magic, version, sequence, time_, n, n) + u.tobytes()


class Peer(threading.Thread):
    """A controller in another process, here a thread: it answers every measurement packet with
    u_i = 0.05 sin(2 pi 5 t + i) - 10 z_dot_i (V), different at every sample, and remembers what
    it read and sent. ``before(k, sim, sock)`` may send other datagrams before the answer; the
    samples in ``skip`` get none."""

    def __init__(self, before=None, skip=()):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.address = f"127.0.0.1:{self.sock.getsockname()[1]}"
        self.before, self.skip = before, frozenset(skip)
        self.read = {}  # sequence -> (time, z)
        self.sent = {}  # sequence -> u
        self.done = threading.Event()

    def run(self):
        while not self.done.is_set():
            try:
                data, sim = self.sock.recvfrom(4096)
            except TimeoutError:
                continue
            magic, version, k, t, n, count = HEADER.unpack_from(data)
            assert (magic, version, count, len(data)) == (b"SXM1", 1, 4 * n + 30, 272 + 32 * n)
            values = np.frombuffer(data, dtype="<f8", offset=HEADER.size)
            z, z_dot = values[:n], values[n : 2 * n]
            u = 0.05 * np.sin(2 * np.pi * 5 * t + np.arange(n)) - 10.0 * z_dot
            if self.before is not None:
                self.before(k, sim, self.sock)
            self.read[k] = (t, z.copy())
            if k not in self.skip:
                self.sock.sendto(command(k, t, u), sim)
                self.sent[k] = u

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.done.set()
        self.join(timeout=5)
        self.sock.close()


def consistent(report):
    assert 0 <= report.overruns <= report.late <= report.samples, "a sample that starts after its deadline ends after it"
    for name in ("start_error", "compute"):
        p50, p99, top = (getattr(report, f"{name}_{q}") for q in ("p50", "p99", "max"))
        assert 0 <= p50 <= p99 <= top, name
    assert report.compute_max < report.wall_time
    if report.udp_peer is not None:
        assert report.commands_applied + report.commands_missing == report.samples == report.packets_sent
        assert report.packets_received == report.commands_applied + report.commands_stale + report.packets_rejected


def test_a_paced_pd_run_takes_its_duration_and_is_the_run_simulate_gives(hahn):
    signal = sx.signals.circle()
    start = time.perf_counter()
    result, report = sx.realtime(hahn, signal=signal, controller="PD", duration=0.3)
    elapsed = time.perf_counter() - start
    assert report.samples == 301 and len(result.t) == 301
    # pacing: sample 300 starts no earlier than 300 sample times after sample 0
    assert report.wall_time >= 0.3 and elapsed >= report.wall_time
    assert result.wall_time == report.wall_time and result.status == "completed"
    assert (report.sample_time, report.spin) == (1e-3, 2e-4)
    assert report.udp_peer is None and report.command_deadline is None and report.first_rejection is None
    assert report.packets_sent == report.packets_received == report.commands_applied == report.packets_rejected == 0
    consistent(report)
    reference = sx.simulate(hahn, signal=signal, controller="PD", t_end=0.3)
    for name in ARRAYS:
        assert getattr(result, name).tobytes() == getattr(reference, name).tobytes(), name
    assert (result.plant, result.controller, result.options, result.events) == (reference.plant, reference.controller, reference.options, reference.events)


def test_a_udp_peer_commands_every_sample_it_answers_in_time(hahn):
    skipped = (0, 50, 120)
    with Peer(skip=skipped) as peer:
        result, report = sx.realtime(hahn, signal=sx.signals.circle(), controller="udp", udp_peer=peer.address, command_deadline=0.02, duration=0.2)
    consistent(report)
    assert report.samples == len(result.t) == 201 and result.status == "completed"
    assert (result.controller, result.options["controller"], report.udp_peer) == ("external", "external", peer.address)
    assert report.udp_local.startswith("127.0.0.1:") and report.command_deadline == 0.02
    assert report.packets_rejected == 0 and report.first_rejection is None
    # the peer read what the run recorded (ideal sensors), to the bit
    assert peer.read, "the peer got no measurement packet"
    for k, (t, z) in peer.read.items():
        assert result.t[k] == t and result.z[k].tobytes() == z.tobytes(), k
    # each sample applied the peer's answer, or held the command before it when the answer was late
    fresh = 0
    for k in range(report.samples):
        held = result.u[k - 1] if k > 0 else np.zeros(6)
        if k in peer.sent and result.u[k].tobytes() == peer.sent[k].tobytes():
            fresh += 1
        else:
            assert result.u[k].tobytes() == held.tobytes(), f"sample {k}: neither the peer's command nor the one held"
    assert fresh == report.commands_applied > 0
    assert report.commands_missing == report.samples - fresh >= len(skipped)
    assert not result.u[0].any(), "the command held before the first: zero, valves centred"


def test_malformed_datagrams_are_counted_and_the_run_goes_on(hahn):
    stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stranger.bind(("127.0.0.1", 0))
    u = np.zeros(6)

    def bad(k, sim, sock):
        if k == 2:
            sock.sendto(command(k, 0.0, u, magic=b"XXXX"), sim)
        elif k == 4:
            sock.sendto(command(k, 0.0, [0.0, 0.0, np.nan, 0.0, 0.0, 0.0]), sim)
        elif k == 6:
            sock.sendto(command(k, 0.0, u[:5]), sim)  # a well-formed packet for 5 legs
        elif k == 8:
            sock.sendto(b"hello", sim)
        elif k == 10:
            stranger.sendto(command(k, 0.0, u), sim)  # a command from another sender
        elif k == 12:
            sock.sendto(command(11, 0.0, u), sim)  # for the sample before: stale

    with Peer(before=bad) as peer:
        result, report = sx.realtime(hahn, signal=sx.signals.circle(), controller="udp", udp_peer=peer.address, command_deadline=0.02, duration=0.05)
    stranger.close()
    consistent(report)
    assert result.status == "completed" and report.samples == 51
    assert report.packets_rejected == 5
    assert report.first_rejection == 'command packet: magic "XXXX": expected "SXC1"'
    assert report.commands_stale >= 1
    assert np.isfinite(result.u).all()


@pytest.mark.parametrize(
    ("options", "named"),
    [
        ({"duration": 0.0}, "duration = 0 s"),
        ({"duration": 1e6}, "duration = 1000000 s"),
        ({"duration": "long"}, "duration = 'long'"),
        ({"duration": 0.1, "spin": 0.5}, "spin = 0.5 s"),
        ({"duration": 0.1, "controller": "udp"}, "udp_peer"),
        ({"duration": 0.1, "controller": "udp", "udp_peer": "nonsense"}, 'udp_peer = "nonsense": expected IP:port'),
        ({"duration": 0.1, "controller": "PD", "udp_peer": "127.0.0.1:9001"}, "udp_peer = '127.0.0.1:9001' given with controller = 'PD'"),
        ({"duration": 0.1, "controller": "udp", "udp_peer": "127.0.0.1:9001", "command_deadline": 5.0}, "command_deadline = 5 s"),
        ({"duration": 0.1, "command_deadline": 0.01}, "command_deadline = 0.01 s given without udp_peer"),
        ({"duration": 0.1, "controller": "udp", "udp_peer": "127.0.0.1:9001", "udp_bind": "127.0.0.1:x"}, 'udp_bind = "127.0.0.1:x"'),
        ({"duration": 0.1, "controller": "udp", "udp_peer": "127.0.0.1:9001", "udp_bind": "192.0.2.1:0"}, "udp_bind = 192.0.2.1:0: cannot bind"),
        ({"duration": 0.1, "t_end": 1.0}, "unknown realtime() arguments ['t_end']"),
    ],
)
def test_a_bad_option_is_an_argument_error_naming_it(hahn, options, named):
    with pytest.raises(sx.ArgumentError, match="argument: ") as err:
        sx.realtime(hahn, signal=sx.signals.circle(), **options)
    assert named in str(err.value)


def test_ctrl_c_stops_the_run_with_its_partial_result_and_report(hahn, ctrl_c):
    timer = threading.Timer(0.2, _thread.interrupt_main)
    timer.start()
    with pytest.raises(KeyboardInterrupt) as err:
        sx.realtime(hahn, signal=sx.signals.circle(), controller="PD", duration=2.0)
    timer.cancel()
    result, report = err.value.result, err.value.report
    assert result.status == "interrupted"
    assert 0 < report.samples == len(result.t) < 2001
    consistent(report)


def test_the_command_prints_the_deadline_table_and_writes_the_result(tmp_path, capsys):
    out = tmp_path / "paced" / "result.parquet"
    assert main(["realtime", "--controller", "PD", "--signal", "circle", "--duration", "0.1", "--out", str(out)]) == 0
    shown = capsys.readouterr().out
    for line in ("NMNPLV + PD, 101 samples of 1 ms", "start error", "step compute", "late samples", "overruns", "p99", "us"):
        assert line in shown, line
    saved = sx.Result.load(out)
    assert len(saved.t) == 101 and saved.controller == "PD" and sorted(p.name for p in out.parent.iterdir()) == ["result.parquet"]


def test_the_command_with_a_udp_peer_prints_the_exchange(capsys):
    with Peer() as peer:
        status = main(["realtime", "--signal", "circle", "--duration", "0.05", "--udp-peer", peer.address, "--command-deadline", "0.02"])
    assert status == 0
    shown = capsys.readouterr().out
    assert f"<-> {peer.address}, command deadline 20 ms" in shown and "NMNPLV + external, 51 samples" in shown
    assert "measurement packets sent" in shown and "commands missing (last held)" in shown


def test_the_command_names_a_bad_option_in_one_line(capsys):
    assert main(["realtime", "--duration", "1", "--udp-peer", "127.0.0.1"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ['servohex: error: argument: udp_peer = "127.0.0.1": expected IP:port, e.g. 127.0.0.1:9001 or [::1]:9001']
