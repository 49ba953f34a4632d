//! A run paced to the wall clock: sample k of a [`Simulation`] starts at wall time
//! t0 + k·T_s, and each sample's timing is measured against its deadline, optionally with the
//! commands coming from a peer process over UDP (hardware in the loop, a controller written in
//! another language).
//!
//! Pacing: before sample k the loop sleeps until `spin` (default [`DEFAULT_SPIN`] = 200 µs)
//! before its start t0 + k·T_s, then spins on the clock to it. A sleeping thread wakes late by
//! the scheduler's latency, 50–120 µs on a loaded Linux machine of this project (measured: p50
//! 68 µs, p99 94 µs, max 115 µs for 0.8 ms sleeps at load 1.4 on 2 cores), so 200 µs of spin
//! covers it with margin while the thread sleeps through most of the period (about 20 % of one
//! core at T_s = 1 ms); `spin` = 0 only sleeps. The loop never skips a sample: one that starts
//! late is run at once, so the loop catches up as long as a step takes less than T_s.
//!
//! Lateness, per sample k (times from [`Instant`], monotonic):
//! - start error: actual start − (t0 + k·T_s) (≥ 0; the sleep's overshoot, or how far the loop is
//!   behind);
//! - step compute time: the time of the sample's own work (measure, send, step the plant),
//!   without the wait for a UDP command;
//! - late: the sample's step finished after its deadline t0 + (k+1)·T_s;
//! - overrun: the sample started after its own deadline (the loop is a whole period behind).
//!
//! Percentiles (p50, p99, nearest rank) come from a log-scale histogram with bins 0.5 % wide
//! from 10 ns up ([`Spread`]): fixed memory for runs of any length, reported values at most
//! 0.5 % above the exact ones; the maximum is exact.
//!
//! UDP exchange ([`UdpOptions`]): the simulation has no controller of its own
//! ([`Run::open_loop`]). At the start of sample k it sends a measurement packet with sequence k
//! to the peer, then waits for the command packet answering sequence k until its command
//! deadline (start + `command_deadline`, default T_s / 2: the peer gets half the period, the
//! plant's step the other half). A command that has not arrived by then is missing: the last
//! command is held (zero, valves centred, before the first) and counted. Only datagrams from
//! the peer's address are read as commands. A well-formed answer to an earlier sample (the peer
//! was late) is stale: dropped and counted. Anything else is rejected and counted, the first
//! reason kept: wrong magic, version, length or counts, non-finite values, a leg count other
//! than the plant's, a sequence not sent yet, another sender.
//! A thread of the link blocks on the socket and hands each datagram to the pacing thread over
//! a channel, whose timed wait ends at the deadline to within the scheduler's latency; a
//! socket's own read timeout counts in kernel ticks (1–10 ms), too coarse for T_s = 1 ms.
//!
//! Packet format (little-endian, 8-byte aligned values; n = number of legs):
//!
//! | bytes          | type     | measurement packet            | command packet                 |
//! |----------------|----------|-------------------------------|--------------------------------|
//! | 0..4           | [u8; 4]  | magic `SXM1`                  | magic `SXC1`                   |
//! | 4..8           | u32      | version = 1                   | version = 1                    |
//! | 8..16          | u64      | sequence k (sample index)     | the sequence it answers        |
//! | 16..24         | f64      | sample time t_k (s)           | a finite time (echo t_k)       |
//! | 24..28         | u32      | n                             | n                              |
//! | 28..32         | u32      | values that follow: 4n + 30   | values that follow: n          |
//! | 32..           | f64 × n  | z (m)                         | u, the plant's command (V, A or m) |
//! |                | f64 × n  | ż (m/s)                       |                                |
//! |                | f64 × n  | p_I (Pa)                      |                                |
//! |                | f64 × n  | p_II (Pa)                     |                                |
//! |                | f64 × 6  | table pose p0 (m, rad)        |                                |
//! |                | f64 × 6  | table velocity ṗ0 (m/s, rad/s)|                                |
//! |                | f64 × 6  | reference pose                |                                |
//! |                | f64 × 6  | reference velocity ṗ0         |                                |
//! |                | f64 × 6  | reference acceleration p̈0     |                                |
//! | total          |          | 272 + 32n (464 for 6 legs)    | 32 + 8n (80 for 6 legs)        |
//!
//! The measurements are what the sensors give (noise, quantisation and hold applied); the
//! sequence counts the paced samples from 0, settle phase included (its times are negative).

use super::run::RunResult;
use super::simulation::{Observation, Simulation};
use super::spec::Run;
use crate::error::{Error, Result};
use crate::geometry::MAX_LEGS;
use crate::kinematics::LegVector;
use crate::signals::Signal;
use nalgebra::Vector6;
use std::io::ErrorKind;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Longest paced run (s): one day.
pub const MAX_DURATION: f64 = 86_400.0;
/// Default spin before each sample's start (s).
pub const DEFAULT_SPIN: f64 = 2.0e-4;
/// Longest spin (s).
pub const MAX_SPIN: f64 = 1.0e-2;
/// Longest command deadline (s): a peer slower than this is no peer of a real-time loop.
pub const MAX_COMMAND_DEADLINE: f64 = 1.0;
/// Magic of a measurement packet.
pub const MEASUREMENT_MAGIC: [u8; 4] = *b"SXM1";
/// Magic of a command packet.
pub const COMMAND_MAGIC: [u8; 4] = *b"SXC1";
/// Version of both packets.
pub const PACKET_VERSION: u32 = 1;
/// Bytes of the header of both packets: magic, version, sequence, time, n, values.
pub const HEADER_BYTES: usize = 32;

/// How a run is paced, and where its commands come from.
#[derive(Debug, Clone, PartialEq)]
pub struct RealtimeOptions {
    /// Run time to pace (s): the samples with t_k ≤ `duration` (a settle phase before them).
    pub duration: f64,
    /// The loop sleeps until this long before each sample's start, then spins (s).
    pub spin: f64,
    /// Commands from a UDP peer instead of the simulation's controller.
    pub udp: Option<UdpOptions>,
}

/// The UDP link of a paced run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UdpOptions {
    /// Local address the simulation sends from and receives on (port 0: any free port).
    pub bind: SocketAddr,
    /// The peer: measurement packets go there, and only its datagrams are commands.
    pub peer: SocketAddr,
    /// How long after a sample's start its command may arrive (s); `None`: T_s / 2.
    pub command_deadline: Option<f64>,
}

impl RealtimeOptions {
    /// Options from their textual form: addresses as `IP:port` (`[IPv6]:port`). Without
    /// `udp_bind`, the simulation binds an ephemeral port on the loopback address when the
    /// peer is a loopback address, else on every address of the peer's family.
    pub fn parse(duration: f64, spin: Option<f64>, udp_bind: Option<&str>, udp_peer: Option<&str>, command_deadline: Option<f64>) -> Result<RealtimeOptions> {
        let udp = match udp_peer {
            None => {
                if let Some(bind) = udp_bind {
                    return Err(Error::Argument(format!(
                        "udp_bind = \"{bind}\" given without udp_peer: expected both, or neither for a run with its own controller"
                    )));
                }
                if let Some(d) = command_deadline {
                    return Err(Error::Argument(format!("command_deadline = {d} s given without udp_peer: it applies to commands from a UDP peer")));
                }
                None
            }
            Some(peer) => {
                let peer = address("udp_peer", peer)?;
                let bind = match udp_bind {
                    Some(bind) => address("udp_bind", bind)?,
                    None => SocketAddr::new(default_bind(peer.ip()), 0),
                };
                Some(UdpOptions { bind, peer, command_deadline })
            }
        };
        let options = RealtimeOptions { duration, spin: spin.unwrap_or(DEFAULT_SPIN), udp };
        options.check()?;
        Ok(options)
    }

    /// Ok when every option is admissible; the error names the first that is not.
    pub fn check(&self) -> Result<()> {
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= MAX_DURATION) {
            return Err(Error::Argument(format!("duration = {} s: expected 0 s < duration <= {MAX_DURATION} s", self.duration)));
        }
        if !(self.spin.is_finite() && self.spin >= 0.0 && self.spin <= MAX_SPIN) {
            return Err(Error::Argument(format!("spin = {} s: expected 0 s <= spin <= {MAX_SPIN} s", self.spin)));
        }
        if let Some(udp) = &self.udp {
            if udp.peer.port() == 0 || udp.peer.ip().is_unspecified() {
                return Err(Error::Argument(format!("udp_peer = {}: expected an address with a host and a port other than 0", udp.peer)));
            }
            if udp.bind.is_ipv4() != udp.peer.is_ipv4() {
                return Err(Error::Argument(format!(
                    "udp_bind = {} and udp_peer = {}: expected addresses of one family (both IPv4 or both IPv6)",
                    udp.bind, udp.peer
                )));
            }
            if let Some(d) = udp.command_deadline {
                if !(d.is_finite() && d > 0.0 && d <= MAX_COMMAND_DEADLINE) {
                    return Err(Error::Argument(format!("command_deadline = {d} s: expected 0 s < command_deadline <= {MAX_COMMAND_DEADLINE} s")));
                }
            }
        }
        Ok(())
    }
}

// "IP:port" => the address, or the error naming the option
fn address(option: &str, text: &str) -> Result<SocketAddr> {
    text.trim().parse().map_err(|_| Error::Argument(format!("{option} = \"{text}\": expected IP:port, e.g. 127.0.0.1:9001 or [::1]:9001")))
}

// loopback stays on loopback; another peer is reached from every address of its family
fn default_bind(peer: IpAddr) -> IpAddr {
    match (peer.is_loopback(), peer) {
        (true, _) => peer,
        (false, IpAddr::V4(_)) => IpAddr::V4(Ipv4Addr::UNSPECIFIED),
        (false, IpAddr::V6(_)) => IpAddr::V6(Ipv6Addr::UNSPECIFIED),
    }
}

/// p50, p99 (nearest rank) and maximum of a time per sample (s); NaN when no sample ran.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

/// Timing of a paced run.
#[derive(Debug, Clone, PartialEq)]
pub struct RealtimeReport {
    /// T_s (s).
    pub sample_time: f64,
    /// The spin before each sample's start (s).
    pub spin: f64,
    /// Samples run, settle phase included.
    pub samples: usize,
    /// Samples whose step finished after their deadline t0 + (k+1)·T_s.
    pub late: usize,
    /// Samples that started after their own deadline (the loop a whole period behind).
    pub overruns: usize,
    /// Start time − t0 − k·T_s (s).
    pub start_error: Spread,
    /// The sample's own work: measure, send, step (s); without the wait for a UDP command.
    pub compute: Spread,
    /// From t0 to the end of the last sample (s).
    pub wall_time: f64,
    /// The UDP exchange, for a run with a UDP peer.
    pub udp: Option<UdpReport>,
}

/// Counts of a UDP exchange. For a run that completed: `applied + missing = samples = sent`,
/// `received = applied + stale + rejected` (datagrams read, from any sender).
#[derive(Debug, Clone, PartialEq)]
pub struct UdpReport {
    /// The local address the simulation used.
    pub local: SocketAddr,
    pub peer: SocketAddr,
    /// The command deadline after each sample's start (s).
    pub command_deadline: f64,
    /// Measurement packets sent.
    pub sent: usize,
    /// Datagrams read.
    pub received: usize,
    /// Commands that arrived by their deadline and were applied.
    pub applied: usize,
    /// Samples whose command had not arrived by its deadline (the last command held).
    pub missing: usize,
    /// Well-formed answers to an earlier sample, dropped.
    pub stale: usize,
    /// Datagrams rejected as malformed or from another sender.
    pub rejected: usize,
    /// Why the first one was rejected.
    pub first_rejection: Option<String>,
}

/// A paced run: everything recorded (as [`super::simulate`] returns it: a failure, an
/// interruption or a broken UDP link in `result.error`) and its timing.
#[derive(Debug, Clone)]
pub struct Realtime {
    pub result: RunResult,
    pub report: RealtimeReport,
}

/// Paces `run`: under its own controller, or (with `options.udp`) without it, its commands from
/// the peer. `Err` only when it cannot start (options, the socket); see [`pace`].
pub fn pace_run(run: Run, signal: Arc<dyn Signal>, options: &RealtimeOptions, stop: &AtomicBool) -> Result<Realtime> {
    options.check()?;
    let simulation = match options.udp {
        Some(_) => run.open_loop(signal)?,
        None => run.simulation(signal)?,
    };
    pace(simulation, options, stop)
}

/// Paces `simulation` from its next sample until it ends or its next sample is past
/// `options.duration`; stops with [`Error::Interrupted`] in the result once `stop` is set
/// (looked at every sample). With `options.udp` the simulation must have no controller, without
/// it one. `Err` only when it cannot start.
pub fn pace(mut simulation: Simulation, options: &RealtimeOptions, stop: &AtomicBool) -> Result<Realtime> {
    options.check()?;
    if simulation.ended() {
        return Err(Error::Argument("the simulation has ended: reset() it before pacing it".into()));
    }
    let ts = simulation.options().sample_time;
    let mut link = match (&options.udp, simulation.controller()) {
        (Some(udp), None) => Some(Link::open(udp, ts, simulation.plant().n_legs())?),
        (None, Some(_)) => None,
        (Some(udp), Some(c)) => {
            return Err(Error::Argument(format!(
                "udp_peer = {} and the simulation's controller {}: expected one source of commands (a simulation without a controller for a UDP peer)",
                udp.peer,
                c.name()
            )))
        }
        (None, None) => return Err(Error::Argument("this simulation has no controller: pacing it needs udp_peer to give its commands".into())),
    };
    let spin = Duration::from_secs_f64(options.spin);
    let last = options.duration + 1e-9 * ts;
    let mut timing = Timing::default();
    let t0 = Instant::now();
    let mut k: u64 = 0;
    let outcome = loop {
        if simulation.ended() || simulation.time() > last {
            break Ok(());
        }
        if stop.load(Ordering::Relaxed) {
            break Err(Error::Interrupted { time: simulation.time() });
        }
        let start = t0 + Duration::from_secs_f64(k as f64 * ts);
        let deadline = t0 + Duration::from_secs_f64((k + 1) as f64 * ts);
        wait_until(start, spin);
        let began = Instant::now();
        let compute = match &mut link {
            None => simulation.step(None).map(|()| began.elapsed()),
            Some(link) => link.exchange(&mut simulation, k, start),
        };
        match compute {
            Ok(compute) => timing.add(began.saturating_duration_since(start), compute, Instant::now() > deadline, began > deadline),
            Err(e) => break Err(e),
        }
        k += 1;
    };
    let wall_time = t0.elapsed().as_secs_f64();
    let mut result = simulation.into_result();
    if let (Err(e), None) = (outcome, &result.error) {
        result.error = Some(e);
    }
    result.wall_time = wall_time;
    let report = RealtimeReport {
        sample_time: ts,
        spin: options.spin,
        samples: timing.samples,
        late: timing.late,
        overruns: timing.overruns,
        start_error: timing.start_error.spread(),
        compute: timing.compute.spread(),
        wall_time,
        udp: link.as_ref().map(Link::report),
    };
    Ok(Realtime { result, report })
}

// sleep to `spin` before `target`, then spin to it: a sleeping thread wakes tens of µs late
fn wait_until(target: Instant, spin: Duration) {
    if let Some(ahead) = target.checked_duration_since(Instant::now()) {
        if ahead > spin {
            std::thread::sleep(ahead - spin);
        }
        while Instant::now() < target {
            std::hint::spin_loop();
        }
    }
}

#[derive(Default)]
struct Timing {
    samples: usize,
    late: usize,
    overruns: usize,
    start_error: Histogram,
    compute: Histogram,
}

impl Timing {
    fn add(&mut self, start_error: Duration, compute: Duration, late: bool, overrun: bool) {
        self.samples += 1;
        self.late += usize::from(late);
        self.overruns += usize::from(overrun);
        self.start_error.add(start_error.as_secs_f64());
        self.compute.add(compute.as_secs_f64());
    }
}

/// Smallest resolved time (s): bin 0 holds [0, RESOLUTION].
const RESOLUTION: f64 = 1.0e-8;
/// Relative width of a bin.
const BIN_WIDTH: f64 = 0.005;
/// Times above this (s) share the last bin (their maximum stays exact).
const LONGEST: f64 = 1.0e3;

/// Times on a log scale: bin i ≥ 1 holds (R·(1+w)^(i−1), R·(1+w)^i] with R = [`RESOLUTION`],
/// w = [`BIN_WIDTH`]; about 5,100 bins (41 kB) for any number of samples.
#[derive(Debug, Clone)]
struct Histogram {
    counts: Vec<u64>,
    n: u64,
    max: f64,
}

impl Default for Histogram {
    fn default() -> Self {
        let bins = ((LONGEST / RESOLUTION).ln() / BIN_WIDTH.ln_1p()).ceil() as usize + 1;
        Histogram { counts: vec![0; bins], n: 0, max: f64::NAN }
    }
}

impl Histogram {
    fn add(&mut self, x: f64) {
        let last = self.counts.len() - 1;
        let bin = if x <= RESOLUTION { 0 } else { ((x / RESOLUTION).ln() / BIN_WIDTH.ln_1p()).ceil() as usize };
        self.counts[bin.min(last)] += 1;
        self.n += 1;
        self.max = if self.max.is_nan() { x } else { self.max.max(x) };
    }

    // nearest rank: the upper edge of the bin of the ceil(q·n)-th smallest time, at most the maximum
    fn quantile(&self, q: f64) -> f64 {
        if self.n == 0 {
            return f64::NAN;
        }
        let rank = ((q * self.n as f64).ceil() as u64).clamp(1, self.n);
        let mut seen = 0;
        for (bin, &count) in self.counts.iter().enumerate() {
            seen += count;
            if seen >= rank {
                return (RESOLUTION * (BIN_WIDTH.ln_1p() * bin as f64).exp()).min(self.max);
            }
        }
        self.max
    }

    fn spread(&self) -> Spread {
        Spread { p50: self.quantile(0.5), p99: self.quantile(0.99), max: self.max }
    }
}

/// What the simulation sends at sample k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasurementPacket {
    /// Sample index k of the paced run.
    pub sequence: u64,
    /// Sample time t_k (s).
    pub time: f64,
    pub n_legs: usize,
    /// Measured z (m), ż (m/s), p_I, p_II (Pa); entries past `n_legs` are zero.
    pub z: LegVector<f64>,
    pub z_dot: LegVector<f64>,
    pub p_i: LegVector<f64>,
    pub p_ii: LegVector<f64>,
    /// Measured table pose p0 (m, rad) and ṗ0 (m/s, rad/s).
    pub pose: Vector6<f64>,
    pub pose_rate: Vector6<f64>,
    /// Reference pose, ṗ0, p̈0.
    pub pose_ref: Vector6<f64>,
    pub velocity_ref: Vector6<f64>,
    pub acceleration_ref: Vector6<f64>,
}

/// What the peer answers: the command for the sample `sequence`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandPacket {
    /// The sequence of the measurement packet it answers.
    pub sequence: u64,
    /// A finite time (s), e.g. the answered packet's.
    pub time: f64,
    pub n_legs: usize,
    /// Commands in the plant's unit (V, A or m); entries past `n_legs` are zero.
    pub u: LegVector<f64>,
}

impl MeasurementPacket {
    /// Values after the header: z, ż, p_I, p_II and five 6-vectors.
    fn values(n_legs: usize) -> usize {
        4 * n_legs + 30
    }

    /// Bytes of the packet for `n_legs` legs.
    pub fn size(n_legs: usize) -> usize {
        HEADER_BYTES + 8 * Self::values(n_legs)
    }

    /// The packet of sample `sequence`: the measurements and the reference of `o`.
    pub fn new(sequence: u64, o: &Observation, n_legs: usize) -> MeasurementPacket {
        let m = &o.measurements;
        let mask = |v: &LegVector<f64>| LegVector::from_fn(|i, _| if i < n_legs { v[i] } else { 0.0 });
        MeasurementPacket {
            sequence,
            time: o.time,
            n_legs,
            z: mask(&m.z),
            z_dot: mask(&m.z_dot),
            p_i: mask(&m.p_i),
            p_ii: mask(&m.p_ii),
            pose: m.pose,
            pose_rate: m.pose_rate,
            pose_ref: o.reference.pose,
            velocity_ref: o.reference.velocity,
            acceleration_ref: o.reference.acceleration,
        }
    }

    /// Appends the packet's bytes to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        header(out, MEASUREMENT_MAGIC, self.sequence, self.time, self.n_legs, Self::values(self.n_legs));
        for v in [&self.z, &self.z_dot, &self.p_i, &self.p_ii] {
            v.iter().take(self.n_legs).for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
        }
        for v in [&self.pose, &self.pose_rate, &self.pose_ref, &self.velocity_ref, &self.acceleration_ref] {
            v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
        }
    }

    /// The packet in `bytes`, or the error saying what is wrong with it.
    pub fn decode(bytes: &[u8]) -> Result<MeasurementPacket> {
        let mut r = Reader::header(bytes, "measurement", MEASUREMENT_MAGIC, Self::values)?;
        let (sequence, time, n_legs) = (r.sequence, r.time, r.n_legs);
        let (z, z_dot, p_i, p_ii) = (r.legs("z")?, r.legs("z_dot")?, r.legs("p_I")?, r.legs("p_II")?);
        let (pose, pose_rate) = (r.vector6("pose")?, r.vector6("pose rate")?);
        let (pose_ref, velocity_ref, acceleration_ref) = (r.vector6("reference pose")?, r.vector6("reference velocity")?, r.vector6("reference acceleration")?);
        Ok(MeasurementPacket { sequence, time, n_legs, z, z_dot, p_i, p_ii, pose, pose_rate, pose_ref, velocity_ref, acceleration_ref })
    }
}

impl CommandPacket {
    /// Bytes of the packet for `n_legs` legs.
    pub fn size(n_legs: usize) -> usize {
        HEADER_BYTES + 8 * n_legs
    }

    /// Appends the packet's bytes to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        header(out, COMMAND_MAGIC, self.sequence, self.time, self.n_legs, self.n_legs);
        self.u.iter().take(self.n_legs).for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
    }

    /// The packet in `bytes`, or the error saying what is wrong with it.
    pub fn decode(bytes: &[u8]) -> Result<CommandPacket> {
        let mut r = Reader::header(bytes, "command", COMMAND_MAGIC, |n| n)?;
        let u = r.legs("u")?;
        Ok(CommandPacket { sequence: r.sequence, time: r.time, n_legs: r.n_legs, u })
    }
}

// the 32-byte header of either packet
fn header(out: &mut Vec<u8>, magic: [u8; 4], sequence: u64, time: f64, n_legs: usize, values: usize) {
    out.extend_from_slice(&magic);
    out.extend_from_slice(&PACKET_VERSION.to_le_bytes());
    out.extend_from_slice(&sequence.to_le_bytes());
    out.extend_from_slice(&time.to_le_bytes());
    // n_legs <= MAX_LEGS: both fit a u32
    out.extend_from_slice(&(n_legs as u32).to_le_bytes());
    out.extend_from_slice(&(values as u32).to_le_bytes());
}

// reads a packet whose header has been checked: every f64 after it, checked finite
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    what: &'static str,
    sequence: u64,
    time: f64,
    n_legs: usize,
}

impl<'a> Reader<'a> {
    // magic, version, counts and length checked in this order, the counts capped before use
    fn header(bytes: &'a [u8], what: &'static str, magic: [u8; 4], values: impl Fn(usize) -> usize) -> Result<Reader<'a>> {
        let bad = |message: String| Err(Error::Argument(format!("{what} packet: {message}")));
        if bytes.len() < HEADER_BYTES {
            return bad(format!("{} bytes: shorter than the {HEADER_BYTES}-byte header", bytes.len()));
        }
        let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
        if bytes[..4] != magic {
            return bad(format!("magic {:?}: expected {:?}", String::from_utf8_lossy(&bytes[..4]), String::from_utf8_lossy(&magic)));
        }
        if word(4) != PACKET_VERSION {
            return bad(format!("version {}: expected {PACKET_VERSION}", word(4)));
        }
        let (n_legs, count) = (word(24) as usize, word(28) as usize);
        if !(1..=MAX_LEGS).contains(&n_legs) {
            return bad(format!("n_legs = {n_legs}: expected 1..={MAX_LEGS}"));
        }
        if count != values(n_legs) {
            return bad(format!("{count} values: expected {} for {n_legs} legs", values(n_legs)));
        }
        if bytes.len() != HEADER_BYTES + 8 * count {
            return bad(format!("{} bytes: expected {} for {n_legs} legs", bytes.len(), HEADER_BYTES + 8 * count));
        }
        let sequence = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes"));
        let time = f64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
        if !time.is_finite() {
            return bad(format!("time = {time}: expected a finite value"));
        }
        Ok(Reader { bytes, at: HEADER_BYTES, what, sequence, time, n_legs })
    }

    fn value(&mut self, name: &str, i: usize) -> Result<f64> {
        let x = f64::from_le_bytes(self.bytes[self.at..self.at + 8].try_into().expect("the length was checked"));
        self.at += 8;
        if !x.is_finite() {
            return Err(Error::Argument(format!("{} packet: {name}[{i}] = {x}: expected finite values", self.what)));
        }
        Ok(x)
    }

    fn legs(&mut self, name: &str) -> Result<LegVector<f64>> {
        let mut v = LegVector::zeros();
        for i in 0..self.n_legs {
            v[i] = self.value(name, i)?;
        }
        Ok(v)
    }

    fn vector6(&mut self, name: &str) -> Result<Vector6<f64>> {
        let mut v = Vector6::zeros();
        for i in 0..6 {
            v[i] = self.value(name, i)?;
        }
        Ok(v)
    }
}

// what a datagram read while waiting for the command of the current sample is
#[derive(Debug)]
enum Datagram {
    Current(LegVector<f64>),
    Stale,
}

/// What the receiving thread hands over: a datagram and its sender, or why the socket broke.
type Received = std::io::Result<(Vec<u8>, SocketAddr)>;

/// How often the receiving thread looks whether the run has ended (s).
const RECEIVER_POLL: f64 = 0.01;

/// The simulation's end of the UDP exchange. A thread of its own blocks on the socket and hands
/// every datagram over a channel: waiting on the channel ends at the deadline to within the
/// scheduler's latency, where a socket's own read timeout counts in kernel ticks (1–10 ms).
struct Link {
    socket: UdpSocket,
    local: SocketAddr,
    peer: SocketAddr,
    deadline: Duration,
    n_legs: usize,
    out: Vec<u8>,
    datagrams: Receiver<Received>,
    closing: Arc<AtomicBool>,
    receiver: Option<JoinHandle<()>>,
    /// The command applied last, held while none arrives.
    u: LegVector<f64>,
    sent: usize,
    received: usize,
    applied: usize,
    missing: usize,
    stale: usize,
    rejected: usize,
    first_rejection: Option<String>,
}

impl Link {
    fn open(udp: &UdpOptions, ts: f64, n_legs: usize) -> Result<Link> {
        let unusable = |e: std::io::Error| Error::Argument(format!("udp_bind = {}: cannot bind: {e}", udp.bind));
        let socket = UdpSocket::bind(udp.bind).map_err(unusable)?;
        let local = socket.local_addr().map_err(unusable)?;
        let listening = socket.try_clone().map_err(unusable)?;
        listening.set_read_timeout(Some(Duration::from_secs_f64(RECEIVER_POLL))).map_err(unusable)?;
        let closing = Arc::new(AtomicBool::new(false));
        let (hand_over, datagrams) = mpsc::channel();
        let receiver = {
            let closing = closing.clone();
            std::thread::Builder::new()
                .name("servohex-udp".into())
                .spawn(move || receive(&listening, &hand_over, &closing))
                .map_err(|e| Error::Argument(format!("udp_bind = {}: cannot start the receiving thread: {e}", udp.bind)))?
        };
        Ok(Link {
            socket,
            local,
            peer: udp.peer,
            deadline: Duration::from_secs_f64(udp.command_deadline.unwrap_or(0.5 * ts)),
            n_legs,
            out: Vec::with_capacity(MeasurementPacket::size(MAX_LEGS)),
            datagrams,
            closing,
            receiver: Some(receiver),
            u: LegVector::zeros(),
            sent: 0,
            received: 0,
            applied: 0,
            missing: 0,
            stale: 0,
            rejected: 0,
            first_rejection: None,
        })
    }

    // one sample: measurement k out, its command in (or the last one held), the plant stepped;
    // => the time of the work, without the wait
    fn exchange(&mut self, simulation: &mut Simulation, k: u64, start: Instant) -> Result<Duration> {
        let began = Instant::now();
        let o = *simulation.observe()?;
        self.out.clear();
        MeasurementPacket::new(k, &o, self.n_legs).encode(&mut self.out);
        self.socket
            .send_to(&self.out, self.peer)
            .map_err(|e| Error::Simulation { time: o.time, message: format!("UDP send from {} to {} failed: {e}", self.local, self.peer) })?;
        self.sent += 1;
        let mut work = began.elapsed();
        if self.await_command(k, start + self.deadline, o.time)? {
            self.applied += 1;
        } else {
            self.missing += 1;
        }
        let stepping = Instant::now();
        simulation.step(Some(&self.u))?;
        work += stepping.elapsed();
        Ok(work)
    }

    // reads datagrams until the command of sample k (=> true, self.u set) or `until` (=> false)
    fn await_command(&mut self, k: u64, until: Instant, time: f64) -> Result<bool> {
        loop {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(false);
            }
            let (bytes, from) = match self.datagrams.recv_timeout(left) {
                Ok(Ok(got)) => got,
                Err(RecvTimeoutError::Timeout) => return Ok(false),
                Ok(Err(e)) => return Err(Error::Simulation { time, message: format!("UDP receive on {}: {e}", self.local) }),
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(Error::Simulation { time, message: format!("UDP receive on {}: the receiving thread ended", self.local) })
                }
            };
            self.received += 1;
            match self.classify(&bytes, from, k) {
                Ok(Datagram::Current(u)) => {
                    self.u = u;
                    return Ok(true);
                }
                Ok(Datagram::Stale) => self.stale += 1,
                Err(reason) => {
                    self.rejected += 1;
                    self.first_rejection.get_or_insert(reason);
                }
            }
        }
    }

    // a datagram => the command of sample k, a stale one, or why it is none
    fn classify(&self, bytes: &[u8], from: SocketAddr, k: u64) -> std::result::Result<Datagram, String> {
        if from != self.peer {
            return Err(format!("a datagram from {from}, not from udp_peer = {}", self.peer));
        }
        let c = CommandPacket::decode(bytes).map_err(|e| match e {
            Error::Argument(message) => message,
            other => other.to_string(),
        })?;
        if c.n_legs != self.n_legs {
            return Err(format!("command packet: n_legs = {}: the plant has {} legs", c.n_legs, self.n_legs));
        }
        match c.sequence {
            s if s == k => Ok(Datagram::Current(c.u)),
            s if s < k => Ok(Datagram::Stale),
            s => Err(format!("command packet: sequence {s} answers a measurement not sent yet (the current sample is {k})")),
        }
    }

    fn report(&self) -> UdpReport {
        UdpReport {
            local: self.local,
            peer: self.peer,
            command_deadline: self.deadline.as_secs_f64(),
            sent: self.sent,
            received: self.received,
            applied: self.applied,
            missing: self.missing,
            stale: self.stale,
            rejected: self.rejected,
            first_rejection: self.first_rejection.clone(),
        }
    }
}

impl Drop for Link {
    // the receiving thread sees `closing` within RECEIVER_POLL
    fn drop(&mut self) {
        self.closing.store(true, Ordering::Relaxed);
        if let Some(receiver) = self.receiver.take() {
            let _ = receiver.join();
        }
    }
}

// the receiving thread: every datagram to the channel until the link closes or the socket breaks
fn receive(socket: &UdpSocket, hand_over: &Sender<Received>, closing: &AtomicBool) {
    // larger than any command packet: a longer datagram is read truncated and rejected by length
    let mut buf = [0u8; 256];
    while !closing.load(Ordering::Relaxed) {
        let got = match socket.recv_from(&mut buf) {
            Ok((len, from)) => Ok((buf[..len].to_vec(), from)),
            // the poll timeout, a signal, or the ICMP echo of a packet sent while the peer was not listening
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted | ErrorKind::ConnectionRefused | ErrorKind::ConnectionReset
                ) =>
            {
                continue
            }
            Err(e) => Err(e),
        };
        let broken = got.is_err();
        if hand_over.send(got).is_err() || broken {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::{Circle, CircleParams};
    use crate::sim::RunSpec;
    use crate::Config;

    fn measurement(n_legs: usize) -> MeasurementPacket {
        let legs = |base: f64| LegVector::from_fn(|i, _| if i < n_legs { base + i as f64 * 0.25 } else { 0.0 });
        let six = |base: f64| Vector6::from_fn(|i, _| base - i as f64 * 1.5e-3);
        MeasurementPacket {
            sequence: 0x0102_0304_0506_0708,
            time: -0.125,
            n_legs,
            z: legs(0.1),
            z_dot: legs(-0.3),
            p_i: legs(3.2e5),
            p_ii: legs(4.1e5),
            pose: six(0.5),
            pose_rate: six(0.01),
            pose_ref: six(0.52),
            velocity_ref: six(-0.02),
            acceleration_ref: six(9.0),
        }
    }

    fn command(n_legs: usize, sequence: u64) -> CommandPacket {
        CommandPacket { sequence, time: 0.004, n_legs, u: LegVector::from_fn(|i, _| if i < n_legs { 1.5 - 0.7 * i as f64 } else { 0.0 }) }
    }

    fn bytes_of(c: &CommandPacket) -> Vec<u8> {
        let mut out = Vec::new();
        c.encode(&mut out);
        out
    }

    fn f64_at(bytes: &[u8], at: usize) -> f64 {
        f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap())
    }

    fn rejection(bytes: &[u8]) -> String {
        CommandPacket::decode(bytes).unwrap_err().to_string()
    }

    #[test]
    fn a_measurement_packet_has_the_documented_layout_and_reads_back_exactly() {
        for n in [6, 3, MAX_LEGS] {
            let m = measurement(n);
            let mut out = Vec::new();
            m.encode(&mut out);
            assert_eq!(out.len(), MeasurementPacket::size(n));
            assert_eq!(out.len(), 272 + 32 * n);
            assert_eq!(MeasurementPacket::decode(&out).unwrap(), m);
            // the table of the module doc, offset by offset
            assert_eq!(&out[..4], b"SXM1");
            assert_eq!(u32::from_le_bytes(out[4..8].try_into().unwrap()), 1);
            assert_eq!(u64::from_le_bytes(out[8..16].try_into().unwrap()), 0x0102_0304_0506_0708);
            assert_eq!(f64_at(&out, 16), -0.125);
            assert_eq!(u32::from_le_bytes(out[24..28].try_into().unwrap()) as usize, n);
            assert_eq!(u32::from_le_bytes(out[28..32].try_into().unwrap()) as usize, 4 * n + 30);
            assert_eq!(f64_at(&out, 32 + 8 * (n - 1)), m.z[n - 1]);
            assert_eq!(f64_at(&out, 32 + 8 * n), m.z_dot[0]);
            assert_eq!(f64_at(&out, 32 + 16 * n), m.p_i[0]);
            assert_eq!(f64_at(&out, 32 + 24 * n), m.p_ii[0]);
            assert_eq!(f64_at(&out, 32 + 32 * n + 16), m.pose[2]);
            assert_eq!(f64_at(&out, 80 + 32 * n), m.pose_rate[0]);
            assert_eq!(f64_at(&out, 128 + 32 * n), m.pose_ref[0]);
            assert_eq!(f64_at(&out, 176 + 32 * n), m.velocity_ref[0]);
            assert_eq!(f64_at(&out, 264 + 32 * n), m.acceleration_ref[5]);
        }
        assert_eq!(MeasurementPacket::size(6), 464);
    }

    #[test]
    fn a_command_packet_has_the_documented_layout_and_reads_back_exactly() {
        for n in [1, 6, MAX_LEGS] {
            let c = command(n, 41);
            let out = bytes_of(&c);
            assert_eq!(out.len(), CommandPacket::size(n));
            assert_eq!(CommandPacket::decode(&out).unwrap(), c);
            assert_eq!(&out[..4], b"SXC1");
            assert_eq!(u64::from_le_bytes(out[8..16].try_into().unwrap()), 41);
            assert_eq!(f64_at(&out, 16), 0.004);
            assert_eq!(u32::from_le_bytes(out[28..32].try_into().unwrap()) as usize, n);
            assert_eq!(f64_at(&out, 32 + 8 * (n - 1)), c.u[n - 1]);
        }
        assert_eq!(CommandPacket::size(6), 80);
        // signed zeros and subnormals go through unchanged
        let mut c = command(2, 0);
        (c.u[0], c.u[1]) = (-0.0, f64::MIN_POSITIVE / 4.0);
        let back = CommandPacket::decode(&bytes_of(&c)).unwrap();
        assert_eq!((back.u[0].to_bits(), back.u[1].to_bits()), (c.u[0].to_bits(), c.u[1].to_bits()));
    }

    #[test]
    fn a_malformed_packet_is_rejected_with_what_is_wrong() {
        let good = bytes_of(&command(6, 7));
        let with = |at: usize, patch: &[u8]| {
            let mut b = good.clone();
            b[at..at + patch.len()].copy_from_slice(patch);
            b
        };
        let cases: [(Vec<u8>, &str); 11] = [
            (good[..20].to_vec(), "20 bytes: shorter than the 32-byte header"),
            (with(0, b"SXM1"), "magic \"SXM1\": expected \"SXC1\""),
            (with(4, &2u32.to_le_bytes()), "version 2: expected 1"),
            (with(24, &0u32.to_le_bytes()), "n_legs = 0: expected 1..=8"),
            (with(24, &9u32.to_le_bytes()), "n_legs = 9"),
            (with(24, &u32::MAX.to_le_bytes()), "n_legs = 4294967295"),
            (with(28, &5u32.to_le_bytes()), "5 values: expected 6 for 6 legs"),
            ([good.clone(), vec![0]].concat(), "81 bytes: expected 80 for 6 legs"),
            (good[..72].to_vec(), "72 bytes: expected 80"),
            (with(32 + 16, &f64::NAN.to_le_bytes()), "u[2] = NaN: expected finite values"),
            (with(16, &f64::INFINITY.to_le_bytes()), "time = inf: expected a finite value"),
        ];
        for (bytes, expected) in cases {
            let err = rejection(&bytes);
            assert!(err.contains("command packet") && err.contains(expected), "{err} (expected {expected})");
        }
        // a measurement packet is not a command, and the other way round
        let mut m = Vec::new();
        measurement(6).encode(&mut m);
        assert!(rejection(&m).contains("magic \"SXM1\""));
        let err = MeasurementPacket::decode(&good).unwrap_err().to_string();
        assert!(err.contains("measurement packet: magic \"SXC1\": expected \"SXM1\""), "{err}");
        let mut nan = measurement(6);
        nan.p_ii[4] = f64::NEG_INFINITY;
        m.clear();
        nan.encode(&mut m);
        assert!(MeasurementPacket::decode(&m).unwrap_err().to_string().contains("p_II[4] = -inf"));
    }

    #[test]
    fn percentiles_are_within_half_a_percent_above_the_exact_ones() {
        let mut h = Histogram::default();
        assert!(h.spread().p50.is_nan() && h.spread().max.is_nan());
        assert!(h.counts.len() < 5200, "{}", h.counts.len());
        // 10,000 times from 1 µs to about 2 ms, in a scrambled order
        let times: Vec<f64> = (0..10_000u64).map(|k| 1e-6 * (1.0 + ((k * 7919) % 10_000) as f64 / 5.0)).collect();
        times.iter().for_each(|&t| h.add(t));
        let mut sorted = times.clone();
        sorted.sort_by(f64::total_cmp);
        let exact = |q: f64| sorted[(q * sorted.len() as f64).ceil() as usize - 1];
        let s = h.spread();
        for (got, q) in [(s.p50, 0.5), (s.p99, 0.99)] {
            assert!(got >= exact(q) && got <= exact(q) * (1.0 + BIN_WIDTH), "q = {q}: {got} vs {}", exact(q));
        }
        assert_eq!(s.max, sorted[sorted.len() - 1]);
        assert_eq!(h.quantile(1.0), s.max);
        // zeros (reported as the resolution) and a huge outlier
        let mut z = Histogram::default();
        (0..99).for_each(|_| z.add(0.0));
        z.add(5e3);
        assert_eq!((z.spread().p50, z.spread().p99, z.spread().max), (RESOLUTION, RESOLUTION, 5e3));
    }

    #[test]
    fn options_name_the_bad_one_and_its_range() {
        let parse = |d: f64, spin: Option<f64>, bind: Option<&str>, peer: Option<&str>, deadline: Option<f64>| {
            RealtimeOptions::parse(d, spin, bind, peer, deadline).map_err(|e| e.to_string())
        };
        let ok = parse(10.0, None, None, Some("127.0.0.1:9001"), None).unwrap();
        assert_eq!(ok.spin, DEFAULT_SPIN);
        let udp = ok.udp.unwrap();
        assert_eq!((udp.bind.to_string(), udp.peer.to_string(), udp.command_deadline), ("127.0.0.1:0".into(), "127.0.0.1:9001".into(), None));
        assert_eq!(parse(1.0, None, None, Some("10.1.2.3:9001"), None).unwrap().udp.unwrap().bind.to_string(), "0.0.0.0:0");
        assert_eq!(parse(1.0, None, None, Some("[::1]:9001"), Some(0.5)).unwrap().udp.unwrap().bind.to_string(), "[::1]:0");
        assert!(parse(1.0, Some(0.0), None, None, None).unwrap().udp.is_none());
        for (result, expected) in [
            (parse(0.0, None, None, None, None), "duration = 0 s: expected 0 s < duration <= 86400 s"),
            (parse(f64::NAN, None, None, None, None), "duration = NaN s"),
            (parse(86_401.0, None, None, None, None), "duration = 86401 s"),
            (parse(1.0, Some(-1e-6), None, None, None), "spin = -0.000001 s: expected 0 s <= spin <= 0.01 s"),
            (parse(1.0, Some(0.5), None, None, None), "spin = 0.5 s"),
            (parse(1.0, None, None, Some("localhost:9001"), None), "udp_peer = \"localhost:9001\": expected IP:port"),
            (parse(1.0, None, None, Some("127.0.0.1"), None), "udp_peer = \"127.0.0.1\": expected IP:port"),
            (parse(1.0, None, Some("127.0.0.1:x"), Some("127.0.0.1:9001"), None), "udp_bind = \"127.0.0.1:x\""),
            (parse(1.0, None, None, Some("127.0.0.1:0"), None), "udp_peer = 127.0.0.1:0: expected an address with a host and a port other than 0"),
            (parse(1.0, None, None, Some("0.0.0.0:9001"), None), "udp_peer = 0.0.0.0:9001"),
            (parse(1.0, None, Some("[::]:0"), Some("127.0.0.1:9001"), None), "expected addresses of one family"),
            (parse(1.0, None, Some("127.0.0.1:9000"), None, None), "udp_bind = \"127.0.0.1:9000\" given without udp_peer"),
            (parse(1.0, None, None, None, Some(0.01)), "command_deadline = 0.01 s given without udp_peer"),
            (parse(1.0, None, None, Some("127.0.0.1:9001"), Some(0.0)), "command_deadline = 0 s: expected 0 s < command_deadline <= 1 s"),
            (parse(1.0, None, None, Some("127.0.0.1:9001"), Some(2.0)), "command_deadline = 2 s"),
        ] {
            let err = result.unwrap_err();
            assert!(err.contains(expected), "{err} (expected {expected})");
        }
    }

    fn run(t_end: f64, controller: &str) -> (Run, Arc<dyn Signal>) {
        let cfg = Config::preset("hahn-map").unwrap();
        let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
        let signal: Arc<dyn Signal> = Arc::new(Circle::new(home, CircleParams::default()).unwrap());
        let spec = RunSpec { controller: Some(controller.into()), t_end: Some(t_end), ..RunSpec::default() };
        (spec.build(&cfg, signal.as_ref()).unwrap(), signal)
    }

    #[test]
    fn a_paced_run_counts_its_samples_and_stops_when_asked() {
        let (r, signal) = run(0.05, "PD");
        let options = RealtimeOptions::parse(0.05, None, None, None, None).unwrap();
        let done = pace_run(r, signal.clone(), &options, &AtomicBool::new(false)).unwrap();
        let rep = &done.report;
        assert!(done.result.error.is_none(), "{:?}", done.result.error);
        assert_eq!((rep.samples, done.result.recording.t.len()), (51, 51));
        assert!(rep.wall_time >= 0.05 && done.result.wall_time == rep.wall_time, "sample 50 starts at t0 + 50 T_s");
        assert!(rep.late <= rep.samples && rep.overruns <= rep.late && rep.udp.is_none());
        for s in [rep.start_error, rep.compute] {
            assert!(0.0 <= s.p50 && s.p50 <= s.p99 && s.p99 <= s.max, "{s:?}");
        }
        // set before the start: stopped at the first sample, as an interruption
        let (r, _) = run(0.05, "PD");
        let stopped = pace_run(r, signal, &options, &AtomicBool::new(true)).unwrap();
        assert_eq!(stopped.report.samples, 0);
        assert_eq!(stopped.result.error, Some(Error::Interrupted { time: 0.0 }));
    }

    #[test]
    fn a_simulation_needs_exactly_one_source_of_commands() {
        let (r, signal) = run(0.05, "PD");
        let udp = RealtimeOptions::parse(0.05, None, None, Some("127.0.0.1:9"), None).unwrap();
        let err = pace(r.simulation(signal.clone()).unwrap(), &udp, &AtomicBool::new(false)).unwrap_err().to_string();
        assert!(err.contains("controller PD") && err.contains("one source of commands"), "{err}");
        let (r, _) = run(0.05, "PD");
        let local = RealtimeOptions::parse(0.05, None, None, None, None).unwrap();
        let err = pace(r.open_loop(signal).unwrap(), &local, &AtomicBool::new(false)).unwrap_err().to_string();
        assert!(err.contains("no controller") && err.contains("udp_peer"), "{err}");
    }

    #[test]
    fn a_udp_peer_commands_every_sample_it_answers_and_its_bad_datagrams_are_counted() {
        let peer = UdpSocket::bind("127.0.0.1:0").unwrap();
        let address = peer.local_addr().unwrap().to_string();
        peer.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        // the peer answers sample k with u = 0.001 k on every leg, and before samples 3 and 5 sends
        // a truncated command and one for an earlier sample
        let client = std::thread::spawn(move || {
            let mut buf = [0u8; 1024];
            let mut answered = Vec::new();
            while let Ok((len, from)) = peer.recv_from(&mut buf) {
                let m = MeasurementPacket::decode(&buf[..len]).unwrap();
                let k = m.sequence;
                if k == 3 {
                    peer.send_to(&bytes_of(&command(6, 3))[..40], from).unwrap();
                }
                if k == 5 {
                    peer.send_to(&bytes_of(&command(6, 1)), from).unwrap();
                }
                let mut c = CommandPacket { sequence: k, time: m.time, n_legs: m.n_legs, u: LegVector::zeros() };
                (0..m.n_legs).for_each(|i| c.u[i] = 1e-3 * k as f64);
                peer.send_to(&bytes_of(&c), from).unwrap();
                answered.push((k, m.time, m.z[0]));
                if k == 20 {
                    break;
                }
            }
            answered
        });
        let (r, signal) = run(0.02, "PD");
        let options = RealtimeOptions::parse(0.02, None, None, Some(&address), Some(0.5)).unwrap();
        let done = pace_run(r, signal, &options, &AtomicBool::new(false)).unwrap();
        let answered = client.join().unwrap();
        let (rec, udp) = (&done.result.recording, done.report.udp.clone().unwrap());
        assert!(done.result.error.is_none(), "{:?}", done.result.error);
        assert_eq!(done.result.controller, "external");
        assert_eq!((done.report.samples, udp.sent, answered.len()), (21, 21, 21));
        // the peer read what was recorded, and every command it sent in time is the one recorded
        for (k, time, z0) in &answered {
            assert_eq!((rec.t[*k as usize], rec.z[*k as usize][0]), (*time, *z0));
        }
        assert_eq!(udp.applied + udp.missing, 21);
        assert_eq!(udp.received, udp.applied + udp.stale + udp.rejected);
        assert_eq!(udp.rejected, 1);
        assert!(udp.first_rejection.as_deref().unwrap().contains("40 bytes: expected 80 for 6 legs"), "{:?}", udp.first_rejection);
        assert!(udp.stale >= 1, "the answer to sample 1 sent again before sample 5 is stale");
        let fresh = (0..21).filter(|&k| rec.u[k][0] == 1e-3 * k as f64 && rec.u[k][5] == 1e-3 * k as f64).count();
        assert_eq!(fresh, udp.applied);
        assert_eq!(udp.local.ip().to_string(), "127.0.0.1");
    }

    #[test]
    fn a_datagram_from_another_sender_or_for_a_future_sample_is_no_command() {
        let udp = UdpOptions { bind: "127.0.0.1:0".parse().unwrap(), peer: "127.0.0.1:9".parse().unwrap(), command_deadline: None };
        let link = Link::open(&udp, 1e-3, 6).unwrap();
        assert_eq!(link.deadline, Duration::from_micros(500), "half the sample time by default");
        let good = bytes_of(&command(6, 4));
        let other: SocketAddr = "127.0.0.1:10".parse().unwrap();
        assert!(link.classify(&good, other, 4).unwrap_err().contains("from 127.0.0.1:10, not from udp_peer = 127.0.0.1:9"));
        assert!(matches!(link.classify(&good, udp.peer, 4), Ok(Datagram::Current(u)) if u == command(6, 4).u));
        assert!(matches!(link.classify(&good, udp.peer, 5), Ok(Datagram::Stale)));
        assert!(link.classify(&good, udp.peer, 3).unwrap_err().contains("sequence 4 answers a measurement not sent yet"));
        assert!(link.classify(&bytes_of(&command(3, 4)), udp.peer, 4).unwrap_err().contains("n_legs = 3: the plant has 6 legs"));
    }
}
