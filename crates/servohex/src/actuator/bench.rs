//! Single-actuator bench: one actuator of the config (pneumatic or hydraulic, whichever the
//! config has) moves a mass along its axis, commanded by a valve input signal, integrated by
//! fixed-step RK4.
//!
//! Mechanics of the bench (z along the actuator axis, positive extending):
//!
//!   m ż̇ = F_p(x_A) − F_f(ż) + F_stop(z, ż) − m g sin(θ),
//!
//! with the moving mass m = load mass + piston-and-rod mass of the chosen leg (from the
//! config, leg overrides included), the inclination θ of the axis above the horizontal
//! (θ = π/2: a vertical actuator lifting the load) and the gravity of the config. With
//! `blocked` the piston is held at z0 (ż = 0), as on a test stand with a locked rod.
//!
//! The command is given as a fraction of the full valve command (±1 = `command_max` volts of
//! the pneumatic valve, the rated current of the servovalve, or `spool_max` metres for the
//! proportional valve); the valve models saturate it at ±1 as the hardware does. Within an
//! RK4 step the command is held at its value at the start of the step (zero-order hold).
//!
//! Run time is N = ⌈t_end/dt⌉ steps of dt; the last recorded time is N dt ≥ t_end. The
//! default dt is the config's sample_time/substeps, divided by the smallest integer that
//! keeps h λ ≤ 2.5 for the stiffest mode λ of the bench: the valve, friction at rest
//! (slope d_k + F_S/v_ε), the end-stop contact, the gas or oil column of a chamber at its end
//! stop, and for hydraulics the orifice feedback inside the root regularisation
//! ([`HydraulicModel::orifice_rate_bound`], the stiffest by far in the Nanua preset).

use super::end_stop::{self, Contact, EndStopModel};
use super::friction::{self, FrictionModel};
use super::hydraulic::HydraulicModel;
use super::pneumatic::{ChamberFormulation, PneumaticModel};
use super::servovalve::HydraulicValveKind;
use super::valve::ValveDynamics;
use super::Actuator;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::platform::Platform;

/// Largest number of RK4 steps of one bench run.
pub const MAX_STEPS: usize = 50_000_000;
/// Largest number of recorded samples of one bench run.
pub const MAX_RECORDS: usize = 5_000_000;

/// Valve input of the bench, as a fraction of the full command.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandSignal {
    /// `before` until `time` (s), `after` from then on.
    Step { time: f64, before: f64, after: f64 },
    /// Sampled series: `values[k]` on [k dt, (k+1) dt), the last value held afterwards.
    Samples { dt: f64, values: Vec<f64> },
}

impl CommandSignal {
    /// A step from 0 to `value` at `time`.
    pub fn step(time: f64, value: f64) -> CommandSignal {
        CommandSignal::Step { time, before: 0.0, after: value }
    }

    /// The command fraction at time t.
    pub fn at(&self, t: f64) -> f64 {
        match self {
            CommandSignal::Step { time, before, after } => {
                if t < *time {
                    *before
                } else {
                    *after
                }
            }
            CommandSignal::Samples { dt, values } => {
                let k = (t / dt + 1e-9).floor();
                let k = if k < 0.0 { 0 } else { (k as usize).min(values.len() - 1) };
                values[k]
            }
        }
    }

    fn validate(&self) -> Result<()> {
        match self {
            CommandSignal::Step { time, before, after } => {
                if !(time.is_finite() && before.is_finite() && after.is_finite()) {
                    return Err(Error::Argument(format!(
                        "command step: time = {time}, before = {before}, after = {after}: expected finite values"
                    )));
                }
            }
            CommandSignal::Samples { dt, values } => {
                if !(dt.is_finite() && *dt > 0.0) {
                    return Err(Error::Argument(format!("command samples: dt = {dt} s: expected a finite value > 0")));
                }
                if values.is_empty() {
                    return Err(Error::Argument("command samples: no values (expected at least one)".into()));
                }
                if let Some((k, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(Error::Argument(format!("command samples: value[{k}] = {v}: expected finite values")));
                }
            }
        }
        Ok(())
    }
}

/// What to run on the bench.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchSpec {
    /// Leg whose actuator and piston mass are used (0-based).
    pub leg: usize,
    /// Load mass moved by the piston (kg), ≥ 0; the piston mass of the leg is added.
    pub mass: f64,
    /// Inclination θ of the actuator axis above the horizontal (rad), |θ| ≤ π/2.
    pub inclination: f64,
    /// Valve command as a fraction of the full command.
    pub command: CommandSignal,
    /// End time (s).
    pub t_end: f64,
    /// RK4 step (s); `None`: simulation.sample_time / simulation.substeps of the config,
    /// divided by the smallest integer that keeps RK4 stable on the stiffest mode of the
    /// bench (see the module doc).
    pub dt: Option<f64>,
    /// Record every k-th step (k ≥ 1).
    pub record_every: usize,
    /// Initial piston position (m), 0 ≤ z0 ≤ stroke; `None`: mid-stroke.
    pub z0: Option<f64>,
    /// Initial piston velocity (m/s).
    pub zdot0: f64,
    /// Initial chamber pressures (p_I, p_II) (Pa); `None`: p_II at the mean of supply and
    /// return/exhaust pressure and p_I such that the pressure force holds the gravity load.
    pub initial_pressures: Option<[f64; 2]>,
    /// Hold the piston at z0.
    pub blocked: bool,
    /// Pneumatic valve model (LV is the plant default).
    pub valve_dynamics: ValveDynamics,
    /// Pneumatic chamber formulation (thermal is the plant default).
    pub formulation: ChamberFormulation,
    /// Hydraulic valve (servovalve is the default).
    pub hydraulic_valve: HydraulicValveKind,
}

impl BenchSpec {
    /// A run of `t_end` seconds with the given command and the defaults of every other field:
    /// leg 0, 10 kg load, horizontal, config step size, every step recorded, mid-stroke at rest,
    /// balanced pressures, LV valve, thermal chambers, servovalve.
    pub fn new(command: CommandSignal, t_end: f64) -> BenchSpec {
        BenchSpec {
            leg: 0,
            mass: 10.0,
            inclination: 0.0,
            command,
            t_end,
            dt: None,
            record_every: 1,
            z0: None,
            zdot0: 0.0,
            initial_pressures: None,
            blocked: false,
            valve_dynamics: ValveDynamics::Lv,
            formulation: ChamberFormulation::Thermal,
            hydraulic_valve: HydraulicValveKind::Servovalve,
        }
    }
}

/// The medium of the actuator on the bench.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActuatorKind {
    Pneumatic,
    Hydraulic,
}

/// A piston entering or leaving an end stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// Time of the crossing, interpolated within the step (s).
    pub t: f64,
    /// The stop (`Lower` at z = 0, `Upper` at z = stroke).
    pub stop: Contact,
    /// true when the piston enters the stop, false when it leaves it.
    pub entering: bool,
}

/// How the run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum BenchStatus {
    Completed,
    /// The state became non-physical (non-finite, non-positive pressure, temperature or
    /// volume) at time t; the series end at the last good sample.
    Failed { t: f64, message: String },
}

/// Time series of a bench run, one entry per recorded step.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchResult {
    pub kind: ActuatorKind,
    pub status: BenchStatus,
    /// Moving mass m (kg).
    pub moving_mass: f64,
    /// RK4 step (s).
    pub dt: f64,
    /// Time (s).
    pub t: Vec<f64>,
    /// Piston position z (m).
    pub z: Vec<f64>,
    /// Piston velocity ż (m/s).
    pub zdot: Vec<f64>,
    /// Chamber pressures (Pa).
    pub p_i: Vec<f64>,
    pub p_ii: Vec<f64>,
    /// Chamber temperatures (K); empty for a hydraulic actuator.
    pub temp_i: Vec<f64>,
    pub temp_ii: Vec<f64>,
    /// Spool position (m).
    pub spool: Vec<f64>,
    /// Command in valve units (V, A or m), before saturation.
    pub command: Vec<f64>,
    /// Pressure force F_p (N).
    pub force: Vec<f64>,
    /// Friction force F_f (N), opposing ż.
    pub friction: Vec<f64>,
    /// End-stop force (N).
    pub end_stop: Vec<f64>,
    /// Contacts with the end stops.
    pub events: Vec<ContactEvent>,
}

/// Runs the bench.
pub fn run(cfg: &Config, spec: &BenchSpec) -> Result<BenchResult> {
    cfg.validate()?;
    spec.command.validate()?;
    let n = cfg.n_legs();
    if spec.leg >= n {
        return Err(Error::Argument(format!("leg = {}: expected a leg index 0..{}", spec.leg, n - 1)));
    }
    if !(spec.mass.is_finite() && spec.mass >= 0.0) {
        return Err(Error::Argument(format!("mass = {} kg: expected a finite value >= 0", spec.mass)));
    }
    if !(spec.inclination.is_finite() && spec.inclination.abs() <= std::f64::consts::FRAC_PI_2 + 1e-12) {
        return Err(Error::Argument(format!("inclination = {} rad: expected |inclination| <= pi/2", spec.inclination)));
    }
    if !(spec.t_end.is_finite() && spec.t_end > 0.0) {
        return Err(Error::Argument(format!("t_end = {} s: expected a finite value > 0", spec.t_end)));
    }
    let platform = Platform::new(cfg)?;
    let moving_mass = spec.mass + platform.pistons[spec.leg].mass;
    let dt = match spec.dt {
        Some(h) => h,
        None => default_step(cfg, spec, moving_mass)?,
    };
    if !(dt.is_finite() && dt > 0.0 && dt <= spec.t_end) {
        return Err(Error::Argument(format!("dt = {dt} s: expected 0 < dt <= t_end = {} s", spec.t_end)));
    }
    let steps = (spec.t_end / dt - 1e-9).ceil().max(1.0);
    if steps > MAX_STEPS as f64 {
        return Err(Error::Argument(format!("t_end / dt = {steps:.0} steps: expected at most {MAX_STEPS}")));
    }
    let steps = steps as usize;
    if spec.record_every == 0 || steps / spec.record_every + 2 > MAX_RECORDS {
        return Err(Error::Argument(format!(
            "record_every = {}: expected >= 1 and at most {MAX_RECORDS} records ({steps} steps)",
            spec.record_every
        )));
    }
    let stroke = cfg.leg.stroke;
    let z0 = spec.z0.unwrap_or(0.5 * stroke);
    if !(z0.is_finite() && (0.0..=stroke).contains(&z0)) {
        return Err(Error::Argument(format!("z0 = {z0} m: expected 0 <= z0 <= leg.stroke = {stroke} m")));
    }
    if !spec.zdot0.is_finite() || (spec.blocked && spec.zdot0 != 0.0) {
        return Err(Error::Argument(format!(
            "zdot0 = {} m/s: expected a finite value (0 for a blocked piston)",
            spec.zdot0
        )));
    }
    let load = moving_mass * cfg.gravity * spec.inclination.sin();
    let bench = Bench {
        friction: FrictionModel::new(&cfg.friction),
        stops: EndStopModel::new(&cfg.end_stops, stroke),
        mass: moving_mass,
        load,
        blocked: spec.blocked,
        dt,
        steps,
        record_every: spec.record_every,
        z0,
        zdot0: spec.zdot0,
    };

    if cfg.pneumatic.is_some() {
        let m = PneumaticModel::new(cfg, spec.valve_dynamics, spec.formulation)?;
        let (p_s, p_r) = (m.supply_pressure, m.exhaust_pressure);
        let [p_i, p_ii] = initial_pressures(spec, load, p_s, p_r, m.ambient_pressure, m.area_i, m.area_ii)?;
        let s = m.rest_state(p_i, p_ii).to_array();
        Ok(bench.simulate(&m, ActuatorKind::Pneumatic, &s, &spec.command))
    } else {
        let m = HydraulicModel::new(cfg, spec.hydraulic_valve)?;
        let (p_s, p_r) = (m.supply_pressure, m.return_pressure);
        let [p_i, p_ii] = initial_pressures(spec, load, p_s, p_r, m.ambient_pressure, m.area_i, m.area_ii)?;
        let s = m.rest_state(p_i, p_ii).to_array();
        Ok(bench.simulate(&m, ActuatorKind::Hydraulic, &s, &spec.command))
    }
}

/// RK4 is stable on a mode of rate λ for h λ below about 2.78; the default step keeps
/// h λ_max ≤ 2.5.
const RK4_STABLE_PRODUCT: f64 = 2.5;

/// The config step sample_time/substeps, divided by the smallest integer that makes RK4
/// stable on the stiffest mode of the bench: valve, friction at rest (slope d_k + F_S/v_ε),
/// end-stop contact, the gas or oil column of a chamber at its end stop, and (hydraulic) the
/// orifice feedback inside the root regularisation ([`HydraulicModel::orifice_rate_bound`]).
fn default_step(cfg: &Config, spec: &BenchSpec, mass: f64) -> Result<f64> {
    let step = cfg.simulation.sample_time / cfg.simulation.substeps as f64;
    let f = &cfg.friction;
    let e = &cfg.end_stops;
    let mut rate: f64 = 0.0;
    if mass > 0.0 {
        rate = rate.max((f.viscous + f.static_force / f.smoothing_velocity) / mass);
        rate = rate.max((e.stiffness / mass).sqrt()).max(e.damping / mass);
    }
    if cfg.pneumatic.is_some() {
        let m = PneumaticModel::new(cfg, spec.valve_dynamics, spec.formulation)?;
        if spec.valve_dynamics == ValveDynamics::Lv {
            rate = rate.max(m.valve.natural_frequency * (1.0 + m.valve.damping));
        }
        if mass > 0.0 {
            let k = m.polytropic_exponent * m.supply_pressure
                * (m.area_i * m.area_i / m.dead_volume_i).max(m.area_ii * m.area_ii / m.dead_volume_ii);
            rate = rate.max((k / mass).sqrt());
        }
    } else {
        let m = HydraulicModel::new(cfg, spec.hydraulic_valve)?;
        rate = rate.max(m.valve.natural_frequency * (1.0 + m.valve.damping)).max(m.orifice_rate_bound());
        if mass > 0.0 {
            let k = m.bulk_modulus * m.area_i.max(m.area_ii).powi(2) / m.dead_volume;
            rate = rate.max((k / mass).sqrt());
        }
    }
    let bound = RK4_STABLE_PRODUCT / rate;
    Ok(if step <= bound { step } else { step / (step / bound).ceil() })
}

/// Given pressures, or p_II = (p_high + p_low)/2 and p_I from A_I (p_I − p_a) − A_II (p_II − p_a) = load.
fn initial_pressures(spec: &BenchSpec, load: f64, p_high: f64, p_low: f64, p_a: f64, a_i: f64, a_ii: f64) -> Result<[f64; 2]> {
    if let Some(p) = spec.initial_pressures {
        if !(p[0].is_finite() && p[1].is_finite() && p[0] > 0.0 && p[1] > 0.0) {
            return Err(Error::Argument(format!("initial_pressures = {p:?} Pa: expected finite values > 0")));
        }
        return Ok(p);
    }
    let p_ii = 0.5 * (p_high + p_low);
    let p_i = p_a + (load + a_ii * (p_ii - p_a)) / a_i;
    if !(p_low..=p_high).contains(&p_i) {
        return Err(Error::Argument(format!(
            "the gravity load {load:.1} N needs p_I = {p_i:.0} Pa with p_II = {p_ii:.0} Pa, outside [{p_low}, {p_high}] Pa: \
             reduce mass or inclination, or give initial_pressures"
        )));
    }
    Ok([p_i, p_ii])
}

const MAX_STATE: usize = 8;

struct Bench {
    friction: FrictionModel,
    stops: EndStopModel,
    mass: f64,
    load: f64,
    blocked: bool,
    dt: f64,
    steps: usize,
    record_every: usize,
    z0: f64,
    zdot0: f64,
}

impl Bench {
    /// (z, ż, x_A) rates for the command u (valve units).
    #[inline]
    fn rates<A: Actuator>(&self, act: &A, x: &[f64; MAX_STATE], u: f64) -> [f64; MAX_STATE] {
        let mut dx = [0.0; MAX_STATE];
        let (z, v) = (x[0], x[1]);
        act.rates(&x[2..], z, v, u, &mut dx[2..]);
        if !self.blocked {
            let f = act.pressure_force(&x[2..]) - friction::force(&self.friction, v) + end_stop::force(&self.stops, z, v) - self.load;
            dx[0] = v;
            dx[1] = f / self.mass;
        }
        dx
    }

    fn rk4<A: Actuator>(&self, act: &A, x: &[f64; MAX_STATE], u: f64) -> [f64; MAX_STATE] {
        let h = self.dt;
        let k1 = self.rates(act, x, u);
        let k2 = self.rates(act, &axpy(x, 0.5 * h, &k1), u);
        let k3 = self.rates(act, &axpy(x, 0.5 * h, &k2), u);
        let k4 = self.rates(act, &axpy(x, h, &k3), u);
        let mut out = *x;
        for i in 0..MAX_STATE {
            out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out
    }

    fn simulate<A: Actuator>(&self, act: &A, kind: ActuatorKind, s0: &[f64], command: &CommandSignal) -> BenchResult {
        let mut x = [0.0; MAX_STATE];
        x[0] = self.z0;
        x[1] = self.zdot0;
        x[2..2 + A::N_STATES].copy_from_slice(&s0[..A::N_STATES]);
        let records = self.steps / self.record_every + 2;
        let thermal = kind == ActuatorKind::Pneumatic;
        let mut r = BenchResult {
            kind,
            status: BenchStatus::Completed,
            moving_mass: self.mass,
            dt: self.dt,
            t: Vec::with_capacity(records),
            z: Vec::with_capacity(records),
            zdot: Vec::with_capacity(records),
            p_i: Vec::with_capacity(records),
            p_ii: Vec::with_capacity(records),
            temp_i: Vec::with_capacity(if thermal { records } else { 0 }),
            temp_ii: Vec::with_capacity(if thermal { records } else { 0 }),
            spool: Vec::with_capacity(records),
            command: Vec::with_capacity(records),
            force: Vec::with_capacity(records),
            friction: Vec::with_capacity(records),
            end_stop: Vec::with_capacity(records),
            events: Vec::new(),
        };
        let full = act.full_command();
        let mut u = command.at(0.0) * full;
        self.record(act, &mut r, 0.0, &x, u, thermal);
        let mut contact = end_stop::contact(&self.stops, x[0]);
        for k in 0..self.steps {
            let t = k as f64 * self.dt;
            u = command.at(t) * full;
            let next = self.rk4(act, &x, u);
            let t_next = (k + 1) as f64 * self.dt;
            if let Err(message) = physical(act, kind, &next) {
                r.status = BenchStatus::Failed { t: t_next, message };
                return r;
            }
            let c_next = end_stop::contact(&self.stops, next[0]);
            if c_next != contact {
                self.contact_events(&mut r, t, x[0], next[0], contact, c_next);
                contact = c_next;
            }
            x = next;
            if (k + 1) % self.record_every == 0 || k + 1 == self.steps {
                let u_next = command.at(t_next) * full;
                self.record(act, &mut r, t_next, &x, u_next, thermal);
            }
        }
        r
    }

    fn contact_events(&self, r: &mut BenchResult, t: f64, z0: f64, z1: f64, from: Contact, to: Contact) {
        let cross = |level: f64| t + self.dt * ((level - z0) / (z1 - z0)).clamp(0.0, 1.0);
        let level = |c: Contact| if c == Contact::Lower { 0.0 } else { self.stops.stroke };
        if from != Contact::Free {
            r.events.push(ContactEvent { t: cross(level(from)), stop: from, entering: false });
        }
        if to != Contact::Free {
            r.events.push(ContactEvent { t: cross(level(to)), stop: to, entering: true });
        }
    }

    fn record<A: Actuator>(&self, act: &A, r: &mut BenchResult, t: f64, x: &[f64; MAX_STATE], u: f64, thermal: bool) {
        let s = &x[2..];
        let (p_i, p_ii) = act.pressures(s);
        r.t.push(t);
        r.z.push(x[0]);
        r.zdot.push(x[1]);
        r.p_i.push(p_i);
        r.p_ii.push(p_ii);
        if thermal {
            r.temp_i.push(s[2]);
            r.temp_ii.push(s[3]);
        }
        r.spool.push(act.spool(s, u));
        r.command.push(u);
        r.force.push(act.pressure_force(s));
        r.friction.push(friction::force(&self.friction, x[1]));
        r.end_stop.push(end_stop::force(&self.stops, x[0], x[1]));
    }
}

fn axpy(x: &[f64; MAX_STATE], a: f64, y: &[f64; MAX_STATE]) -> [f64; MAX_STATE] {
    std::array::from_fn(|i| x[i] + a * y[i])
}

/// Checks that a state is physical; the message names the first offending quantity.
fn physical<A: Actuator>(act: &A, kind: ActuatorKind, x: &[f64; MAX_STATE]) -> std::result::Result<(), String> {
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        let name = if i < 2 { ["z", "zdot"][i] } else { A::STATE_NAMES.get(i - 2).copied().unwrap_or("?") };
        return Err(format!("{name} is not finite ({})", x[i]));
    }
    let s = &x[2..];
    match kind {
        ActuatorKind::Pneumatic => {
            for (k, name) in [(0, "p_i"), (1, "p_ii"), (2, "temp_i"), (3, "temp_ii")] {
                if s[k] <= 0.0 {
                    return Err(format!("{name} = {} is not positive", s[k]));
                }
            }
        }
        ActuatorKind::Hydraulic => {}
    }
    let (v_i, v_ii) = act.volumes(x[0]);
    if v_i <= 0.0 || v_ii <= 0.0 {
        return Err(format!(
            "a chamber volume is not positive (V_I = {v_i:.3e} m³, V_II = {v_ii:.3e} m³ at z = {:.6} m): the piston went \
             through an end stop",
            x[0]
        ));
    }
    Ok(())
}
