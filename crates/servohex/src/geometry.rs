//! Poses, Bryant angles and the kinematic matrices of the table (Hahn eq. 2a, Hahn eq. 2b).
//!
//! Frames: inertial R at the base centre, z up. Table frame L0 at the reference point P0.
//! Pose p0 = (x, y, z, φ, θ, ψ) (Hahn eq. 2a) with Bryant (Cardan x-y'-z'') angles,
//! A^{RL0} = Rx(φ) Ry(θ) Rz(ψ). Velocity v0 = (ṙ in R, ω in L0); ṗ0 = T0(p0) v0 with
//! T0 = diag(I3, H0 A^{RL0}) (Hahn eq. 2b).
//!
//! Everything here is generic over the scalar so that num-dual types differentiate it.

use crate::error::{Error, Result};
use nalgebra::{Matrix3, RealField, Vector3, Vector6};

/// Largest number of legs a platform may have (6 non-redundant, 7 and 8 redundant): the
/// capacity of every per-leg array, so that n = 6, 7 and 8 share one allocation-free code path.
pub const MAX_LEGS: usize = 8;

/// |cos θ| below this is treated as the Bryant-angle singularity θ = ±90°.
pub const BRYANT_SINGULARITY_COS: f64 = 1e-6;

/// Largest |x|, |y|, |z| of a pose (m): far beyond any platform, small enough that every
/// square and product of the kinematics stays finite.
pub const MAX_POSITION: f64 = 1e3;
/// Largest |φ|, |θ|, |ψ| of a pose (rad): one full turn either way (a larger value is most
/// likely an angle in degrees).
pub const MAX_ANGLE: f64 = 2.0 * std::f64::consts::PI;
/// Largest |ṙ| component of a table velocity v0 (m/s).
pub const MAX_LINEAR_VELOCITY: f64 = 1e3;
/// Largest |ω| component of a table velocity v0 (rad/s).
pub const MAX_ANGULAR_VELOCITY: f64 = 1e3;

/// Names of the six pose coordinates p0 = (x, y, z, φ, θ, ψ).
pub const POSE_NAMES: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];
/// Names of the six velocity coordinates v0 = (ṙ in R, ω in L0).
pub const VELOCITY_NAMES: [&str; 6] = ["x_dot", "y_dot", "z_dot", "omega_x", "omega_y", "omega_z"];

/// Converts an f64 constant into the scalar type.
#[inline(always)]
pub fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

/// The f64 value of a scalar (the real part of a dual number); NaN if it has none.
#[inline(always)]
pub fn to_f64<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

/// A pose p0 enters the kinematics only if every coordinate is finite, |x|, |y|, |z| ≤
/// [`MAX_POSITION`] and |φ|, |θ|, |ψ| ≤ [`MAX_ANGLE`]; the error names `what`, the
/// coordinate, its value and the allowed range.
#[inline]
pub fn check_pose_values<T: RealField + Copy>(what: &str, p0: &Vector6<T>) -> Result<()> {
    // every right-hand side checks its state: the comparisons alone (NaN fails them), the
    // message only for the coordinate that fails
    let bounds = |k: usize| if k < 3 { (MAX_POSITION, "m", "1000 m") } else { (MAX_ANGLE, "rad", "2 pi rad") };
    match (0..6).find(|&k| !(to_f64(p0[k]).abs() <= bounds(k).0)) {
        None => Ok(()),
        Some(k) => {
            let (_, unit, bound) = bounds(k);
            Err(Error::Pose(format!("{what}[{k}] ({}) = {} {unit}: expected a finite value with |{}| <= {bound}", POSE_NAMES[k], to_f64(p0[k]), POSE_NAMES[k])))
        }
    }
}

/// A velocity v0 = (ṙ in R, ω in L0) enters the mechanics only if every component is finite
/// and within [`MAX_LINEAR_VELOCITY`] resp. [`MAX_ANGULAR_VELOCITY`].
#[inline]
pub fn check_velocity_values<T: RealField + Copy>(what: &str, v0: &Vector6<T>) -> Result<()> {
    let bounds = |k: usize| if k < 3 { (MAX_LINEAR_VELOCITY, "m/s") } else { (MAX_ANGULAR_VELOCITY, "rad/s") };
    match (0..6).find(|&k| !(to_f64(v0[k]).abs() <= bounds(k).0)) {
        None => Ok(()),
        Some(k) => {
            let (limit, unit) = bounds(k);
            Err(Error::Argument(format!(
                "{what}[{k}] ({}) = {} {unit}: expected a finite value with |{}| <= {limit} {unit}",
                VELOCITY_NAMES[k],
                to_f64(v0[k]),
                VELOCITY_NAMES[k]
            )))
        }
    }
}

/// Skew-symmetric matrix: `skew(a) * b = a × b` (Hahn's tilde operator).
#[inline]
pub fn skew<T: RealField + Copy>(a: &Vector3<T>) -> Matrix3<T> {
    let z = T::zero();
    Matrix3::new(z, -a.z, a.y, a.z, z, -a.x, -a.y, a.x, z)
}

/// A^{RL0} = Rx(φ) Ry(θ) Rz(ψ): maps vectors from L0 to R.
#[inline]
pub fn rotation<T: RealField + Copy>(phi: T, theta: T, psi: T) -> Matrix3<T> {
    let (s1, c1) = phi.sin_cos();
    let (s2, c2) = theta.sin_cos();
    let (s3, c3) = psi.sin_cos();
    Matrix3::new(c2 * c3, -c2 * s3, s2, c1 * s3 + s1 * s2 * c3, c1 * c3 - s1 * s2 * s3, -s1 * c2, s1 * s3 - c1 * s2 * c3, s1 * c3 + c1 * s2 * s3, c1 * c2)
}

/// Translation and rotation part of a pose.
#[inline]
pub fn split_pose<T: RealField + Copy>(p0: &Vector6<T>) -> (Vector3<T>, Matrix3<T>) {
    (Vector3::new(p0[0], p0[1], p0[2]), rotation(p0[3], p0[4], p0[5]))
}

/// H0^{-1}(η): ω in R from the angle rates, ω^R = H0^{-1} η̇ (Hahn eq. 2b).
#[inline]
pub fn h0_inverse<T: RealField + Copy>(phi: T, theta: T) -> Matrix3<T> {
    let (s1, c1) = phi.sin_cos();
    let (s2, c2) = theta.sin_cos();
    let (z, o) = (T::zero(), T::one());
    Matrix3::new(o, z, s2, z, c1, -s1 * c2, z, s1, c1 * c2)
}

/// H0(η): η̇ = H0 ω^R (Hahn eq. 2b). Fails near θ = ±90°.
#[inline]
pub fn h0<T: RealField + Copy>(phi: T, theta: T) -> Result<Matrix3<T>> {
    let (s1, c1) = phi.sin_cos();
    let (s2, c2) = theta.sin_cos();
    check_bryant(c2, theta)?;
    let (z, o) = (T::zero(), T::one());
    Ok(Matrix3::new(o, s1 * s2 / c2, -c1 * s2 / c2, z, c1, s1, z, -s1 / c2, c1 / c2))
}

/// η̇ = K(η) ω^{L0}, K = H0 A^{RL0}: the lower-right block of T0 (Hahn eq. 2b).
#[inline]
pub fn angle_rates_from_body<T: RealField + Copy>(theta: T, psi: T) -> Result<Matrix3<T>> {
    let (s2, c2) = theta.sin_cos();
    let (s3, c3) = psi.sin_cos();
    check_bryant(c2, theta)?;
    let z = T::zero();
    Ok(Matrix3::new(c3 / c2, -s3 / c2, z, s3, c3, z, -c3 * s2 / c2, s2 * s3 / c2, T::one()))
}

/// ω^{L0} = K^{-1}(η) η̇, the inverse of [`angle_rates_from_body`]; never singular.
#[inline]
pub fn body_rates_from_angles<T: RealField + Copy>(theta: T, psi: T) -> Matrix3<T> {
    let (s2, c2) = theta.sin_cos();
    let (s3, c3) = psi.sin_cos();
    let z = T::zero();
    Matrix3::new(c2 * c3, s3, z, -c2 * s3, c3, z, s2, z, T::one())
}

/// ṗ0 = T0(p0) v0 (Hahn eq. 2b) by its blocks: ṙ as it is, η̇ = K(η) ω^{L0}
/// ([`angle_rates_from_body`]); fails near θ = ±90° as [`t0`] does.
#[inline]
pub fn pose_rate<T: RealField + Copy>(p0: &Vector6<T>, v0: &Vector6<T>) -> Result<Vector6<T>> {
    let eta_dot = angle_rates_from_body(p0[4], p0[5])? * Vector3::new(v0[3], v0[4], v0[5]);
    Ok(Vector6::new(v0[0], v0[1], v0[2], eta_dot.x, eta_dot.y, eta_dot.z))
}

/// T0(p0) = diag(I3, H0 A^{RL0}) as a 6×6 matrix: ṗ0 = T0 v0 (Hahn eq. 2b).
pub fn t0<T: RealField + Copy>(p0: &Vector6<T>) -> Result<nalgebra::Matrix6<T>> {
    let k = angle_rates_from_body(p0[4], p0[5])?;
    let mut t = nalgebra::Matrix6::identity();
    t.fixed_view_mut::<3, 3>(3, 3).copy_from(&k);
    Ok(t)
}

/// v0 from ṗ0: v0 = T0^{-1} ṗ0 (never singular).
pub fn velocity_from_pose_rate<T: RealField + Copy>(p0: &Vector6<T>, p0_dot: &Vector6<T>) -> Vector6<T> {
    let k_inv = body_rates_from_angles(p0[4], p0[5]);
    let w = k_inv * Vector3::new(p0_dot[3], p0_dot[4], p0_dot[5]);
    Vector6::new(p0_dot[0], p0_dot[1], p0_dot[2], w.x, w.y, w.z)
}

fn check_bryant<T: RealField + Copy>(cos_theta: T, theta: T) -> Result<()> {
    if cos_theta.abs() < c(BRYANT_SINGULARITY_COS) {
        return Err(Error::Pose(format!(
            "theta = {:.6} rad is at the Bryant-angle singularity (|cos theta| < {:e}); \
             keep theta away from ±pi/2",
            to_f64(theta),
            BRYANT_SINGULARITY_COS
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rotation_is_rx_ry_rz() {
        let (a, b, g) = (0.3, -0.2, 0.7);
        let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), a);
        let ry = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), b);
        let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), g);
        let expected = (rx * ry * rz).into_inner();
        assert_relative_eq!(rotation(a, b, g), expected, epsilon = 1e-14);
    }

    #[test]
    fn angle_rate_maps_are_inverse_and_match_h0() {
        let (phi, theta, psi) = (0.4, -0.3, 1.1);
        let k = angle_rates_from_body(theta, psi).unwrap();
        let k_inv = body_rates_from_angles(theta, psi);
        assert_relative_eq!(k * k_inv, Matrix3::identity(), epsilon = 1e-13);
        let h = h0(phi, theta).unwrap();
        assert_relative_eq!(h * h0_inverse(phi, theta), Matrix3::identity(), epsilon = 1e-13);
        // K = H0 A^{RL0}
        assert_relative_eq!(h * rotation(phi, theta, psi), k, epsilon = 1e-13);
    }

    #[test]
    fn angular_velocity_matches_finite_difference_of_rotation() {
        let eta = Vector3::new(0.2, 0.5, -0.4);
        let eta_dot = Vector3::new(0.7, -1.1, 0.3);
        let h = 1e-6;
        let a = |e: Vector3<f64>| rotation(e.x, e.y, e.z);
        let a_dot = (a(eta + eta_dot * h) - a(eta - eta_dot * h)) / (2.0 * h);
        // Ȧ = A skew(ω^{L0})
        let w_skew = a(eta).transpose() * a_dot;
        let w = Vector3::new(w_skew[(2, 1)], w_skew[(0, 2)], w_skew[(1, 0)]);
        let expected = body_rates_from_angles(eta.y, eta.z) * eta_dot;
        assert_relative_eq!(w, expected, epsilon = 1e-8);
    }

    #[test]
    fn bryant_singularity_is_an_error_naming_theta() {
        let err = h0(0.1, std::f64::consts::FRAC_PI_2).unwrap_err();
        assert!(err.to_string().contains("theta"), "{err}");
        assert!(t0(&Vector6::new(0.0, 0.0, 0.5, 0.0, -std::f64::consts::FRAC_PI_2, 0.0)).is_err());
    }

    #[test]
    fn pose_and_velocity_values_are_bounded_and_finite() {
        let ok = Vector6::new(MAX_POSITION, -MAX_POSITION, 0.5, MAX_ANGLE, 0.0, -MAX_ANGLE);
        assert!(check_pose_values("p0", &ok).is_ok());
        for (k, bad) in [(0, f64::INFINITY), (2, f64::NAN), (1, MAX_POSITION * (1.0 + 1e-12)), (4, -MAX_ANGLE * (1.0 + 1e-12)), (5, f64::NAN)] {
            let mut p = ok;
            p[k] = bad;
            let err = check_pose_values("p0", &p).unwrap_err().to_string();
            assert!(err.contains(&format!("p0[{k}] ({})", POSE_NAMES[k])) && err.contains("expected a finite value"), "{err}");
        }
        let v = Vector6::new(MAX_LINEAR_VELOCITY, 0.0, 0.0, 0.0, -MAX_ANGULAR_VELOCITY, 0.0);
        assert!(check_velocity_values("v0", &v).is_ok());
        let mut w = v;
        w[3] = f64::NEG_INFINITY;
        let err = check_velocity_values("v0", &w).unwrap_err().to_string();
        assert!(err.contains("v0[3] (omega_x) = -inf rad/s"), "{err}");
    }
}
