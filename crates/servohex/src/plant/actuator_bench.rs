//! The actuator bench as a one-leg plant: one actuator of the config (pneumatic or hydraulic,
//! whichever the config has) moving a mass along its axis, without a table.
//!
//! Mechanics of the bench (z along the actuator axis, positive extending):
//!
//!   m z̈ = F_p(x_A) − F_f(ż) + F_stop(z, ż) − m g sin(θ),
//!
//! with the moving mass m = load mass + piston-and-rod mass of the chosen leg (from the
//! config, leg overrides included), the inclination θ of the axis above the horizontal
//! (θ = π/2: a vertical actuator lifting the load) and the gravity of the config; F_p is the
//! pressure force, F_f the friction (viscous plus smoothed Stribeck, [`friction::force`]) and
//! F_stop the end stops ([`end_stop::force`]). With `blocked` the piston is held at z0
//! (ż = 0), as on a test stand with a locked rod.
//!
//! State layout: x = (z, ż, a) with a the actuator's state in its own order
//! ([`crate::actuator::Actuator::STATE_NAMES`]), the same per-leg block as in [`super::ActuatedPlant`].
//!
//! The bench has no table: the pose, velocity and acceleration fields of its [`Outputs`] are
//! zero and it offers the actuator's sensors only. Its start belongs to the bench:
//! [`Plant::equilibrium`] ignores the pose and returns the start state of the
//! [`BenchSetup`] (z0, ż0, chamber pressures, valve centred, chambers at the supply
//! temperature). Without given pressures p_II is the mean of the line pressures and p_I holds
//! the gravity load: A_I (p_I − p_a) − A_II (p_II − p_a) = m g sin(θ).

use super::actuated::RestActuator;
use super::{Medium, Outputs, Plant, SensorKind, State, STROKE_MARGIN};
use crate::actuator::{
    end_stop, friction, ChamberFormulation, CommandKind, EndStopModel, FrictionModel, HydraulicModel, HydraulicValveKind, PneumaticModel, ValveDynamics,
};
use crate::config::Valid;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::platform::Platform;
use nalgebra::Vector6;
use num_dual::Dual64;

/// What the bench mounts and how it starts; [`BenchSetup::default`]: leg 0, 10 kg load,
/// horizontal, mid-stroke at rest, balanced pressures, LV valve, thermal chambers,
/// servovalve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchSetup {
    /// Leg whose actuator and piston mass are used (0-based).
    pub leg: usize,
    /// Load mass moved by the piston (kg), ≥ 0; the piston mass of the leg is added.
    pub mass: f64,
    /// Inclination θ of the actuator axis above the horizontal (rad), |θ| ≤ π/2.
    pub inclination: f64,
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

impl Default for BenchSetup {
    fn default() -> BenchSetup {
        BenchSetup {
            leg: 0,
            mass: 10.0,
            inclination: 0.0,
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

/// What the bench needs of an actuator beyond what every plant needs (`RestActuator`: rest state,
/// line pressures, command, supply flow).
pub trait BenchActuator: RestActuator {
    /// The working fluid.
    const MEDIUM: Medium;
    /// Piston areas (A_I, A_II) (m²).
    fn areas(&self) -> (f64, f64);
    /// Ambient pressure on the rod ends (Pa).
    fn ambient(&self) -> f64;
    /// Chamber temperatures (T_I, T_II) (K) of a flat state; `None` for oil.
    fn temperatures(&self, x: &[f64]) -> Option<(f64, f64)>;
    /// Fastest rate of the actuator's own dynamics (1/s) on a moving mass m (kg): the valve,
    /// the gas or oil column of a chamber at its end stop, √(k/m), and for oil the orifice
    /// feedback inside the root regularisation ([`HydraulicModel::orifice_rate_bound`]).
    fn fastest_rate(&self, mass: f64) -> f64;
}

impl BenchActuator for PneumaticModel {
    const MEDIUM: Medium = Medium::Pneumatic;
    fn areas(&self) -> (f64, f64) {
        (self.area_i, self.area_ii)
    }
    fn ambient(&self) -> f64 {
        self.ambient_pressure
    }
    fn temperatures(&self, x: &[f64]) -> Option<(f64, f64)> {
        Some((x[2], x[3]))
    }
    fn fastest_rate(&self, mass: f64) -> f64 {
        let mut rate: f64 = 0.0;
        if self.dynamics == ValveDynamics::Lv {
            rate = self.valve.natural_frequency * (1.0 + self.valve.damping);
        }
        // gas spring n p_S A²/V0 of the chamber at its stop
        let k = self.polytropic_exponent
            * self.supply_pressure
            * (self.area_i * self.area_i / self.dead_volume_i).max(self.area_ii * self.area_ii / self.dead_volume_ii);
        rate.max((k / mass).sqrt())
    }
}

impl BenchActuator for HydraulicModel {
    const MEDIUM: Medium = Medium::Hydraulic;
    fn areas(&self) -> (f64, f64) {
        (self.area_i, self.area_ii)
    }
    fn ambient(&self) -> f64 {
        self.ambient_pressure
    }
    fn temperatures(&self, _x: &[f64]) -> Option<(f64, f64)> {
        None
    }
    fn fastest_rate(&self, mass: f64) -> f64 {
        // oil column β A²/V0 of the chamber at its stop
        let k = self.bulk_modulus * self.area_i.max(self.area_ii).powi(2) / self.dead_volume;
        (self.valve.natural_frequency * (1.0 + self.valve.damping)).max(self.orifice_rate_bound()).max((k / mass).sqrt())
    }
}

/// The bench's readings at one state and valve command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchReadings {
    /// Piston position z (m) and velocity ż (m/s).
    pub z: f64,
    pub zdot: f64,
    /// Chamber pressures (Pa).
    pub p_i: f64,
    pub p_ii: f64,
    /// Chamber temperatures (K); `None` for oil.
    pub temperatures: Option<(f64, f64)>,
    /// Spool position seen by the orifices (m).
    pub spool: f64,
    /// Pressure force F_p (N), positive extending.
    pub pressure_force: f64,
    /// Friction force F_f (N), opposing ż.
    pub friction: f64,
    /// End-stop force F_stop (N).
    pub end_stop: f64,
}

impl BenchReadings {
    /// Force on the piston along +z: F_p − F_f + F_stop (N).
    #[inline]
    pub fn force(&self) -> f64 {
        self.pressure_force - self.friction + self.end_stop
    }
}

/// Sensors of the bench: those of the actuator.
const BENCH_SENSORS: &[SensorKind] =
    &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity, SensorKind::ActuatorAcceleration, SensorKind::ChamberPressure, SensorKind::SpoolPosition];

/// One actuator of kind `A` pushing a mass (see the module doc).
#[derive(Debug, Clone)]
pub struct ActuatorBench<A: BenchActuator> {
    pub actuator: A,
    pub friction: FrictionModel,
    pub end_stop: EndStopModel,
    /// Moving mass m (kg).
    pub mass: f64,
    /// Gravity load m g sin(θ) along −z (N).
    pub load: f64,
    pub blocked: bool,
    start: State,
}

impl ActuatorBench<PneumaticModel> {
    /// The bench with the pneumatic actuator of a config with a `[pneumatic]` section.
    pub fn pneumatic(cfg: Valid<'_>, setup: &BenchSetup) -> Result<Self> {
        Self::new(cfg, PneumaticModel::of(cfg, setup.valve_dynamics, setup.formulation)?, setup)
    }
}

impl ActuatorBench<HydraulicModel> {
    /// The bench with the hydraulic actuator of a config with a `[hydraulic]` section.
    pub fn hydraulic(cfg: Valid<'_>, setup: &BenchSetup) -> Result<Self> {
        Self::new(cfg, HydraulicModel::of(cfg, setup.hydraulic_valve)?, setup)
    }
}

impl<A: BenchActuator> ActuatorBench<A> {
    fn new(cfg: Valid<'_>, actuator: A, s: &BenchSetup) -> Result<Self> {
        let n = cfg.n_legs();
        if s.leg >= n {
            return Err(Error::Argument(format!("leg = {}: expected a leg index 0..{}", s.leg, n - 1)));
        }
        if !(s.mass.is_finite() && s.mass >= 0.0) {
            return Err(Error::Argument(format!("mass = {} kg: expected a finite value >= 0", s.mass)));
        }
        if !(s.inclination.is_finite() && s.inclination.abs() <= std::f64::consts::FRAC_PI_2 + 1e-12) {
            return Err(Error::Argument(format!("inclination = {} rad: expected |inclination| <= pi/2", s.inclination)));
        }
        // > 0: the config's piston masses are (Config::validate)
        let mass = s.mass + Platform::of(cfg).pistons[s.leg].mass;
        let stroke = cfg.leg.stroke;
        let z0 = s.z0.unwrap_or(0.5 * stroke);
        if !(z0.is_finite() && (0.0..=stroke).contains(&z0)) {
            return Err(Error::Argument(format!("z0 = {z0} m: expected 0 <= z0 <= leg.stroke = {stroke} m")));
        }
        if !s.zdot0.is_finite() || (s.blocked && s.zdot0 != 0.0) {
            return Err(Error::Argument(format!("zdot0 = {} m/s: expected a finite value (0 for a blocked piston)", s.zdot0)));
        }
        let load = mass * cfg.gravity * s.inclination.sin();
        let [p_i, p_ii] = match s.initial_pressures {
            Some(p) if p[0].is_finite() && p[1].is_finite() && p[0] > 0.0 && p[1] > 0.0 => p,
            Some(p) => return Err(Error::Argument(format!("initial_pressures = {p:?} Pa: expected finite values > 0"))),
            None => holding_pressures(&actuator, load)?,
        };
        let mut start = State::zeros();
        start[0] = z0;
        start[1] = s.zdot0;
        actuator.rest(p_i, p_ii, &mut start.as_mut_slice()[2..2 + A::N_STATES]);
        Ok(ActuatorBench {
            actuator,
            friction: FrictionModel::new(&cfg.friction),
            end_stop: EndStopModel::new(&cfg.end_stops, stroke),
            mass,
            load,
            blocked: s.blocked,
            start,
        })
    }

    /// Fastest rate of the bench (1/s): the actuator's ([`BenchActuator::fastest_rate`]),
    /// friction at rest (d_k + F_S/v_ε)/m and the end-stop contact, √(k/m) and c/m.
    pub fn fastest_rate(&self) -> f64 {
        let (f, e, m) = (&self.friction, &self.end_stop, self.mass);
        let friction = (f.viscous + f.static_force / f.smoothing_velocity) / m;
        self.actuator.fastest_rate(m).max(friction).max((e.stiffness / m).sqrt()).max(e.damping / m)
    }

    /// The rate of the friction mode at the start (1/s): (∂F_f/∂ż)/m at the start velocity
    /// (forward-mode AD of [`friction::force`]; (d_k + F_S/v_ε)/m at rest), 0 for a blocked
    /// piston.
    pub fn friction_rate_at_start(&self) -> f64 {
        if self.blocked {
            return 0.0;
        }
        friction::force(&self.friction, Dual64::new(self.start[1], 1.0)).eps / self.mass
    }

    /// What the bench shows at state x and valve command u (V, A or m).
    #[inline]
    pub fn readings(&self, x: &State, u: f64) -> BenchReadings {
        let (z, zdot) = (x[0], x[1]);
        let xa = &x.as_slice()[2..2 + A::N_STATES];
        let (p_i, p_ii) = self.actuator.pressures(xa);
        BenchReadings {
            z,
            zdot,
            p_i,
            p_ii,
            temperatures: self.actuator.temperatures(xa),
            spool: self.actuator.spool(xa, u),
            pressure_force: self.actuator.pressure_force(xa),
            friction: friction::force(&self.friction, zdot),
            end_stop: end_stop::force(&self.end_stop, z, zdot),
        }
    }

    // z̈ = (F − m g sin θ)/m, 0 when blocked
    #[inline]
    fn acceleration(&self, force: f64) -> f64 {
        if self.blocked {
            0.0
        } else {
            (force - self.load) / self.mass
        }
    }
}

/// p_II at the mean of the line pressures, p_I from A_I (p_I − p_a) − A_II (p_II − p_a) = load;
/// an error when p_I leaves the line pressures.
fn holding_pressures<A: BenchActuator>(actuator: &A, load: f64) -> Result<[f64; 2]> {
    let (high, sum) = (actuator.supply(), actuator.pressure_sum());
    let low = sum - high;
    let ((a_i, a_ii), p_a) = (actuator.areas(), actuator.ambient());
    let p_ii = 0.5 * sum;
    let p_i = p_a + (load + a_ii * (p_ii - p_a)) / a_i;
    if !(low..=high).contains(&p_i) {
        return Err(Error::Argument(format!(
            "the gravity load {load:.1} N needs p_I = {p_i:.0} Pa with p_II = {p_ii:.0} Pa, outside [{low}, {high}] Pa: reduce mass or inclination, or give initial_pressures"
        )));
    }
    Ok([p_i, p_ii])
}

fn leg0(v: f64) -> LegVector<f64> {
    let mut l = LegVector::zeros();
    l[0] = v;
    l
}

impl<A: BenchActuator> Plant for ActuatorBench<A> {
    fn name(&self) -> String {
        format!("{} actuator bench", A::MEDIUM.name())
    }

    fn n_legs(&self) -> usize {
        1
    }

    fn n_states(&self) -> usize {
        2 + A::N_STATES
    }

    fn state_names(&self) -> Vec<String> {
        ["z [m]", "zdot [m/s]"].iter().chain(A::STATE_NAMES).map(|s| s.to_string()).collect()
    }

    fn state_units(&self) -> Vec<&'static str> {
        ["m", "m/s"].iter().chain(A::STATE_UNITS).copied().collect()
    }

    fn command(&self) -> CommandKind {
        self.actuator.command()
    }

    fn full_command(&self) -> f64 {
        self.actuator.full_command()
    }

    fn equilibrium(&self, _pose: &Vector6<f64>) -> Result<State> {
        Ok(self.start)
    }

    // (z, ż, x_A, u) => (ż, z̈, ẋ_A)
    #[inline]
    fn rhs(&self, x: &State, u: &LegVector<f64>, dx: &mut State) -> Result<()> {
        let (z, zdot) = (x[0], x[1]);
        let xa = &x.as_slice()[2..2 + A::N_STATES];
        self.actuator.rates(xa, z, zdot, u[0], &mut dx.as_mut_slice()[2..2 + A::N_STATES]);
        let force = self.actuator.pressure_force(xa) - friction::force(&self.friction, zdot) + end_stop::force(&self.end_stop, z, zdot);
        dx[0] = if self.blocked { 0.0 } else { zdot };
        dx[1] = self.acceleration(force);
        Ok(())
    }

    fn outputs(&self, x: &State, u: &LegVector<f64>) -> Result<Outputs> {
        let r = self.readings(x, u[0]);
        if let Some((t_i, t_ii)) = r.temperatures {
            for (name, t) in [("temp_i", t_i), ("temp_ii", t_ii)] {
                if !(t > 0.0) {
                    return Err(Error::Argument(format!("{name} = {t} K is not positive")));
                }
            }
        }
        let force = r.force();
        let zero = Vector6::zeros();
        let mut contact = [0; crate::geometry::MAX_LEGS];
        contact[0] = match end_stop::contact(&self.end_stop, r.z) {
            end_stop::Contact::Lower => -1,
            end_stop::Contact::Upper => 1,
            end_stop::Contact::Free => 0,
        };
        Ok(Outputs {
            pose: zero,
            pose_rate: zero,
            pose_acceleration: zero,
            velocity: zero,
            velocity_rate: zero,
            z: leg0(r.z),
            z_dot: leg0(r.zdot),
            z_ddot: leg0(self.acceleration(force)),
            p_i: leg0(r.p_i),
            p_ii: leg0(r.p_ii),
            spool: leg0(r.spool),
            force: leg0(force),
            contact,
        })
    }

    fn supply_flow(&self, x: &State, u: &LegVector<f64>) -> LegVector<f64> {
        let mut flow = LegVector::from_element(f64::NAN);
        flow[0] = self.actuator.supply_flow(&x.as_slice()[2..2 + A::N_STATES], u[0]);
        flow
    }

    fn sensors(&self) -> &'static [SensorKind] {
        BENCH_SENSORS
    }

    /// Positive chamber pressures and the piston within the stroke up to [`STROKE_MARGIN`];
    /// the pressures have no upper bound here, since a bench may start a chamber above the
    /// supply pressure ([`BenchSetup::initial_pressures`]).
    fn admissible(&self, o: &Outputs) -> Result<()> {
        for (name, p) in [("p_i", o.p_i[0]), ("p_ii", o.p_ii[0])] {
            if !(p > 0.0) {
                return Err(Error::Argument(format!("{name} = {p} Pa is not positive")));
            }
        }
        let stroke = self.end_stop.stroke;
        let (z_lo, z_hi) = (-STROKE_MARGIN * stroke, (1.0 + STROKE_MARGIN) * stroke);
        if !(o.z[0] >= z_lo && o.z[0] <= z_hi) {
            return Err(Error::Argument(format!(
                "piston position z = {:.4} m left the physical range [{z_lo:.4}, {z_hi:.4}] m (stroke {stroke} m, {:.0} % margin for the end stops' deformation)",
                o.z[0],
                100.0 * STROKE_MARGIN
            )));
        }
        Ok(())
    }
}
