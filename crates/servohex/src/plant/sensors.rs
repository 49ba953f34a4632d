//! Sensors: what a controller may read of the plant, each optionally with sample-and-hold,
//! quantisation and white noise (fixed seed).
//!
//! A measured value is y_k = q(x(t_h) + n_k) where t_h is the last hold instant (every
//! `hold` samples), n_k ~ N(0, σ²) drawn from a seeded generator, and q rounds to multiples of
//! the quantum. With the defaults (σ = 0, quantum 0, hold 1) a sensor is ideal.
//!
//! The table pose and velocity are measured directly by default; with
//! [`SensorChain::with_pose_from_forward_kinematics`] they are computed from the measured leg
//! displacements and velocities instead (Hahn eq. 3b): p0 = t_t⁻¹(z) by Newton from the last
//! solution, v0 = J_t6⁻¹ ż (least squares for n > 6), as on a machine with leg encoders only.

use super::Outputs;
use crate::error::{Error, Result};
use crate::geometry::pose_rate;
use crate::kinematics::{forward_kinematics, inverse_kinematics, jacobian, FkOptions, LegVector};
use crate::platform::Platform;
use nalgebra::{Matrix6, Vector6};

/// A quantity a controller can ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SensorKind {
    /// Actuator displacements z (m).
    ActuatorPosition,
    /// Actuator velocities ż (m/s).
    ActuatorVelocity,
    /// Actuator accelerations z̈ (m/s²).
    ActuatorAcceleration,
    /// Chamber pressures p_I, p_II (Pa).
    ChamberPressure,
    /// Spool positions (m).
    SpoolPosition,
    /// Table pose p0, measured directly (m, rad).
    TablePose,
    /// Table velocity v0 and pose rate ṗ0.
    TableVelocity,
    /// Table accelerations v̇0, p̈0.
    TableAcceleration,
}

impl SensorKind {
    /// The short key of options and files: z, z_dot, z_ddot, pressure, spool, pose, velocity,
    /// acceleration.
    pub fn key(self) -> &'static str {
        match self {
            SensorKind::ActuatorPosition => "z",
            SensorKind::ActuatorVelocity => "z_dot",
            SensorKind::ActuatorAcceleration => "z_ddot",
            SensorKind::ChamberPressure => "pressure",
            SensorKind::SpoolPosition => "spool",
            SensorKind::TablePose => "pose",
            SensorKind::TableVelocity => "velocity",
            SensorKind::TableAcceleration => "acceleration",
        }
    }

    /// The kind with key `key`, or an error listing the keys.
    pub fn from_key(key: &str) -> Result<SensorKind> {
        ALL_SENSORS.iter().copied().find(|k| k.key() == key).ok_or_else(|| {
            let keys: Vec<&str> = ALL_SENSORS.iter().map(|k| k.key()).collect();
            Error::Argument(format!("sensor \"{key}\" is not supported; supported: {}", keys.join(", ")))
        })
    }

    /// Name used in messages.
    pub fn name(self) -> &'static str {
        match self {
            SensorKind::ActuatorPosition => "actuator position z",
            SensorKind::ActuatorVelocity => "actuator velocity zdot",
            SensorKind::ActuatorAcceleration => "actuator acceleration zddot",
            SensorKind::ChamberPressure => "chamber pressures",
            SensorKind::SpoolPosition => "spool position",
            SensorKind::TablePose => "table pose",
            SensorKind::TableVelocity => "table velocity",
            SensorKind::TableAcceleration => "table acceleration",
        }
    }
}

/// Every sensor kind.
pub const ALL_SENSORS: &[SensorKind] = &[
    SensorKind::ActuatorPosition,
    SensorKind::ActuatorVelocity,
    SensorKind::ActuatorAcceleration,
    SensorKind::ChamberPressure,
    SensorKind::SpoolPosition,
    SensorKind::TablePose,
    SensorKind::TableVelocity,
    SensorKind::TableAcceleration,
];

/// Checks that a plant provides every sensor a controller needs.
pub fn require(plant_name: &str, available: &[SensorKind], needed: &[SensorKind]) -> Result<()> {
    for s in needed {
        if !available.contains(s) {
            return Err(Error::Argument(format!("plant {plant_name} has no {} sensor, which the controller needs", s.name())));
        }
    }
    Ok(())
}

/// Imperfections of one sensor kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSpec {
    /// Standard deviation of additive white noise (sensor units).
    pub noise: f64,
    /// Quantisation step (sensor units); 0 for none.
    pub quantum: f64,
    /// Sample-and-hold: a new value every `hold` controller samples (≥ 1).
    pub hold: usize,
}

impl Default for SensorSpec {
    fn default() -> Self {
        SensorSpec { noise: 0.0, quantum: 0.0, hold: 1 }
    }
}

impl SensorSpec {
    /// Validates the spec, naming `kind` in the message.
    pub fn validate(&self, kind: SensorKind) -> Result<()> {
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return Err(Error::Argument(format!("{} noise = {}: expected a finite value >= 0", kind.name(), self.noise)));
        }
        if !(self.quantum.is_finite() && self.quantum >= 0.0) {
            return Err(Error::Argument(format!("{} quantum = {}: expected a finite value >= 0", kind.name(), self.quantum)));
        }
        if self.hold == 0 {
            return Err(Error::Argument(format!("{} hold = 0: expected an integer >= 1", kind.name())));
        }
        Ok(())
    }
}

/// What a controller reads at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurements {
    pub z: LegVector<f64>,
    pub z_dot: LegVector<f64>,
    pub z_ddot: LegVector<f64>,
    pub p_i: LegVector<f64>,
    pub p_ii: LegVector<f64>,
    pub spool: LegVector<f64>,
    /// Table pose p0.
    pub pose: Vector6<f64>,
    /// v0.
    pub velocity: Vector6<f64>,
    /// ṗ0.
    pub pose_rate: Vector6<f64>,
    /// v̇0.
    pub velocity_rate: Vector6<f64>,
    /// p̈0.
    pub pose_acceleration: Vector6<f64>,
}

impl Measurements {
    /// Ideal measurements of the plant outputs.
    pub fn ideal(o: &Outputs) -> Measurements {
        Measurements {
            z: o.z,
            z_dot: o.z_dot,
            z_ddot: o.z_ddot,
            p_i: o.p_i,
            p_ii: o.p_ii,
            spool: o.spool,
            pose: o.pose,
            velocity: o.velocity,
            pose_rate: o.pose_rate,
            velocity_rate: o.velocity_rate,
            pose_acceleration: o.pose_acceleration,
        }
    }
}

/// Seeded Gaussian noise (xorshift64* with Box–Muller), reproducible across platforms.
#[derive(Debug, Clone)]
pub struct NoiseSource {
    state: u64,
    spare: Option<f64>,
}

impl NoiseSource {
    /// A generator with a fixed seed.
    pub fn new(seed: u64) -> NoiseSource {
        NoiseSource { state: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1, spare: None }
    }

    fn uniform(&mut self) -> f64 {
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        let r = self.state.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((r >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A standard normal sample.
    pub fn normal(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }
}

/// The sensor chain of a run: applies noise, quantisation and hold per sensor kind.
#[derive(Debug, Clone)]
pub struct SensorChain {
    specs: [SensorSpec; 8],
    noise: NoiseSource,
    held: Option<Measurements>,
    sample: usize,
    /// Platform whose forward kinematics gives the pose from z, and the last solution.
    pose_from_fk: Option<(Platform, Option<Vector6<f64>>)>,
}

impl SensorChain {
    /// Ideal sensors.
    pub fn ideal() -> SensorChain {
        SensorChain { specs: [SensorSpec::default(); 8], noise: NoiseSource::new(1), held: None, sample: 0, pose_from_fk: None }
    }

    /// Sensors with the given imperfections (kinds not listed are ideal) and noise seed.
    pub fn new(specs: &[(SensorKind, SensorSpec)], seed: u64) -> Result<SensorChain> {
        let mut chain = SensorChain::ideal();
        chain.noise = NoiseSource::new(seed);
        for (kind, spec) in specs {
            spec.validate(*kind)?;
            chain.specs[index(*kind)] = *spec;
        }
        Ok(chain)
    }

    /// Pose and velocity from the forward kinematics of the measured z and ż.
    pub fn with_pose_from_forward_kinematics(mut self, platform: &Platform) -> SensorChain {
        self.pose_from_fk = Some((platform.clone(), None));
        self
    }

    /// The measurements a controller reads at this sample; fails when the forward kinematics
    /// of the measured leg displacements fails.
    pub fn measure(&mut self, outputs: &Outputs) -> Result<Measurements> {
        let truth = Measurements::ideal(outputs);
        // ideal sensors (no noise, no quantum, a new value every sample) see the truth
        if self.pose_from_fk.is_none() && self.specs.iter().all(|s| *s == SensorSpec::default()) {
            self.sample += 1;
            return Ok(truth);
        }
        let previous = self.held.unwrap_or(truth);
        let mut m = truth;
        let k = self.sample;
        self.sample += 1;
        macro_rules! apply {
            ($kind:expr, $($field:ident),+) => {{
                let spec = self.specs[index($kind)];
                if k % spec.hold != 0 {
                    $( m.$field = previous.$field; )+
                } else {
                    $( for v in m.$field.iter_mut() { *v = self.corrupt(*v, &spec); } )+
                }
            }};
        }
        apply!(SensorKind::ActuatorPosition, z);
        apply!(SensorKind::ActuatorVelocity, z_dot);
        apply!(SensorKind::ActuatorAcceleration, z_ddot);
        apply!(SensorKind::ChamberPressure, p_i, p_ii);
        apply!(SensorKind::SpoolPosition, spool);
        apply!(SensorKind::TablePose, pose);
        apply!(SensorKind::TableVelocity, velocity, pose_rate);
        apply!(SensorKind::TableAcceleration, velocity_rate, pose_acceleration);
        if let Some((platform, last)) = &mut self.pose_from_fk {
            let guess = last.unwrap_or(platform.home_pose);
            // a piston pressed into an end stop lies slightly outside [0, stroke]
            let options = FkOptions { stroke_tolerance: 0.05 * platform.stroke, ..FkOptions::default() };
            let pose = forward_kinematics(platform, &m.z.as_slice()[..platform.n], &guess, &options)?.pose;
            let j = jacobian(&inverse_kinematics(platform, &pose)?);
            let jtj: Matrix6<f64> = j.transpose() * j;
            let velocity = jtj
                .lu()
                .solve(&(j.transpose() * m.z_dot))
                .ok_or_else(|| Error::ForwardKinematics(format!("J_t6 is singular at the measured pose {:?}", pose.as_slice())))?;
            m.pose = pose;
            m.velocity = velocity;
            m.pose_rate = pose_rate(&pose, &velocity)?;
            *last = Some(pose);
        }
        self.held = Some(m);
        Ok(m)
    }

    fn corrupt(&mut self, v: f64, spec: &SensorSpec) -> f64 {
        let noisy = if spec.noise > 0.0 { v + spec.noise * self.noise.normal() } else { v };
        if spec.quantum > 0.0 {
            (noisy / spec.quantum).round() * spec.quantum
        } else {
            noisy
        }
    }
}

fn index(kind: SensorKind) -> usize {
    ALL_SENSORS.iter().position(|k| *k == kind).expect("every kind is listed")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_standard_normal_and_reproducible() {
        let mut a = NoiseSource::new(7);
        let xs: Vec<f64> = (0..20_000).map(|_| a.normal()).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.05, "mean {mean} var {var}");
        let mut b = NoiseSource::new(7);
        assert_eq!(b.normal(), xs[0]);
    }

    // NMNPLV's outputs at a displaced pose, moving
    fn moving_outputs() -> (Platform, Outputs) {
        use crate::actuator::HydraulicValveKind;
        use crate::config::Config;
        let cfg = Config::preset("hahn-map").unwrap();
        let plant = super::super::build(&cfg, "NMNPLV", HydraulicValveKind::Servovalve).unwrap();
        let platform = Platform::new(&cfg).unwrap();
        let pose = platform.home_pose + Vector6::new(0.02, -0.01, 0.015, 0.03, -0.02, 0.05);
        let mut x = plant.equilibrium(&pose).unwrap();
        for (k, v) in [0.1, -0.2, 0.05, 0.3, -0.4, 0.2].iter().enumerate() {
            x[6 + k] = *v;
        }
        (platform, plant.outputs(&x, &LegVector::zeros()).unwrap())
    }

    #[test]
    fn ideal_sensors_see_the_truth_and_an_imperfect_kind_changes_its_own_fields() {
        let (_, out) = moving_outputs();
        let mut ideal = SensorChain::ideal();
        for _ in 0..3 {
            assert_eq!(ideal.measure(&out).unwrap(), Measurements::ideal(&out));
        }
        let quantum = 1e3;
        let mut coarse = SensorChain::new(&[(SensorKind::ChamberPressure, SensorSpec { quantum, ..Default::default() })], 1).unwrap();
        let m = coarse.measure(&out).unwrap();
        let truth = Measurements::ideal(&out);
        assert_eq!((m.z, m.pose, m.velocity_rate), (truth.z, truth.pose, truth.velocity_rate));
        for i in 0..6 {
            let p = m.p_i[i];
            assert!(p != out.p_i[i] && (p / quantum).round() * quantum == p && (p - out.p_i[i]).abs() <= 0.5 * quantum, "leg {i}: {p} from {}", out.p_i[i]);
        }
    }

    #[test]
    fn pose_from_forward_kinematics_equals_the_true_pose() {
        let (platform, out) = moving_outputs();
        let m = SensorChain::ideal().with_pose_from_forward_kinematics(&platform).measure(&out).unwrap();
        assert!((m.pose - out.pose).amax() < 1e-10, "{:e}", (m.pose - out.pose).amax());
        assert!((m.velocity - out.velocity).amax() < 1e-9);
        assert!((m.pose_rate - out.pose_rate).amax() < 1e-9);
        // legs beyond their stroke: forward kinematics fails and says so
        let mut bad = out;
        bad.z[0] = 2.0 * platform.stroke;
        let err = SensorChain::ideal().with_pose_from_forward_kinematics(&platform).measure(&bad).unwrap_err();
        assert!(matches!(err, Error::ForwardKinematics(_)), "{err}");
    }

    #[test]
    fn bad_sensor_spec_names_the_sensor() {
        let err = SensorChain::new(&[(SensorKind::ActuatorPosition, SensorSpec { hold: 0, ..Default::default() })], 1).unwrap_err().to_string();
        assert!(err.contains("actuator position"), "{err}");
    }
}
