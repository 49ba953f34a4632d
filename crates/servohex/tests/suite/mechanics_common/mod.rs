//! Helpers shared by the mechanics integration tests: presets, a small deterministic random
//! generator and random admissible states.
#![allow(dead_code)]

use nalgebra::{Vector3, Vector6};
use servohex::kinematics::{check_pose, LegVector};
use servohex::{Config, Platform};

pub const PRESETS: [&str; 2] = ["hahn-map", "nanua-hydraulic"];

pub fn platform(name: &str) -> Platform {
    Platform::new(&Config::preset(name).unwrap()).unwrap()
}

/// A leg-force scale of the preset's actuators (N): about the force at full pressure.
pub fn force_scale(name: &str) -> f64 {
    match name {
        "hahn-map" => 1.0e3,
        _ => 4.0e4,
    }
}

/// splitmix64: small, deterministic, good enough for test sampling.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [−a, a].
    pub fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.unit() - 1.0)
    }

    /// A vector with uniformly random direction and length uniform in [0, max].
    pub fn ball(&mut self, max: f64) -> Vector3<f64> {
        loop {
            let v = Vector3::new(self.sym(1.0), self.sym(1.0), self.sym(1.0));
            let n = v.norm();
            if n > 1e-3 && n <= 1.0 {
                return v / n * (max * self.unit());
            }
        }
    }

    /// A pose within ±50 mm and ±0.08 rad of home whose legs are all inside their stroke.
    pub fn pose(&mut self, p: &Platform) -> Vector6<f64> {
        loop {
            let d = Vector6::new(self.sym(0.05), self.sym(0.05), self.sym(0.05), self.sym(0.08), self.sym(0.08), self.sym(0.08));
            let p0 = p.home_pose + d;
            if let Ok(r) = check_pose(p, &p0) {
                if r.violations.is_empty() {
                    return p0;
                }
            }
        }
    }

    /// v0 with |ṙ| ≤ 1 m/s and |ω| ≤ 2 rad/s.
    pub fn velocity(&mut self) -> Vector6<f64> {
        let v = self.ball(1.0);
        let w = self.ball(2.0);
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }

    /// Leg forces uniform in ±scale for the first n legs.
    pub fn forces(&mut self, n: usize, scale: f64) -> LegVector<f64> {
        let mut f = LegVector::zeros();
        for i in 0..n {
            f[i] = self.sym(scale);
        }
        f
    }
}

/// max |a − b| / max |b| over the entries.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let diff = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    diff / scale
}

/// A 7- or 8-leg variant of hahn-map: extra legs on the same circles.
pub fn redundant_hahn_config(n: usize) -> Config {
    assert!(n == 7 || n == 8);
    let mut cfg = Config::preset("hahn-map").unwrap();
    let g = &mut cfg.geometry;
    let extra = [(30.0f64, 80.0f64, 120.0f64), (-100.0, -60.0, -10.0)];
    for &(base_deg, top_deg, axis_deg) in extra.iter().take(n - 6) {
        let (b, t) = (base_deg.to_radians(), top_deg.to_radians());
        g.base_joints.push([0.251 * b.cos(), 0.251 * b.sin(), 0.0]);
        g.table_joints.push([0.217 * t.cos(), 0.217 * t.sin(), 0.0]);
        let a = axis_deg.to_radians();
        g.base_joint_axes.push([a.cos(), a.sin(), 0.0]);
    }
    cfg
}

/// The platform of [`redundant_hahn_config`].
pub fn redundant_hahn(n: usize) -> Platform {
    Platform::new(&redundant_hahn_config(n)).unwrap()
}
