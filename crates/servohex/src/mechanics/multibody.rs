//! NM: the table, n housings and n pistons projected onto the six table coordinates
//! (Hahn eq. 1a, Hahn eq. 1b, Hahn eq. 2c, Hahn eq. 2d, Hahn eq. 2e, Hahn eq. 4a, Hahn eq. 4b,
//! Hahn eq. 4c, Hahn eq. 4d).
//!
//! # Method
//!
//! The loops are closed analytically: every body's velocity is a linear map of v0, obtained
//! from the table-joint velocity Ṡ_i = ṙ + ω × A a_i through the joint kinematics of the leg, so
//! there is no constraint drift and no stabilisation parameter. Body b has a reference point
//! O_b (the joint point it hangs on), mass m, first moment h = m c and inertia I_O about O_b;
//! its kinetic energy is T = ½ m|v_O|² + v_O·(ω × h) + ½ ωᵀ I_O ω and its Newton–Euler
//! equations about O_b are F = m a_O + α × h + ω × (ω × h), τ_O = I_O α + ω × I_O ω + h × a_O.
//! With v_O = J_O v0, ω_b = J_ω v0 and the velocity-product accelerations (the accelerations
//! at v̇0 = 0), projecting with J_Oᵀ, J_ωᵀ gives
//!
//! M = Σ_b [J_O; J_ω]ᵀ Λ_b [J_O; J_ω],  q_G = Σ_b J_Oᵀ F_b + J_ωᵀ τ_b  (at v̇0 = 0),
//! q_W = −Σ_b [J_Oᵀ (m_b g) + J_ωᵀ (h_b × g)],
//!
//! with Λ_b the spatial inertia about O_b. This is what Hahn eq. 2c, Hahn eq. 2d, Hahn eq. 2e
//! spell out term by term with J_ri and J_t6. The printed Hahn eq. 2d and Hahn eq. 2e are
//! OCR-damaged (broken brackets, "J_t0" for J_t6, t̄_ti products whose operands are lost), so
//! the physics is implemented from the projection above rather than transcribed. Hahn eq. 2c is
//! legible and has the same structure as q_W here: the housing weight enters through J_riᵀ as a
//! torque about B_i, the piston weight through [I; r̃_SiP0 A^{L0R}] as a force at S_i. As
//! printed it has no torque of the piston weight about S_i, which vanishes only if the piston's
//! centre of mass is at S_i; NM keeps that term (and general centres of mass and inertia
//! tensors in the body frames).
//!
//! # Legs
//!
//! Housing i turns about the fixed base joint B_i in a universal joint (first axis a1 fixed in
//! R, second axis e_x = a1 × u/|a1 × u| fixed in the housing); its rate is
//! ω_h = W_h Ṡ with W_h = (a1 e_xᵀ/s − e_x e_yᵀ)/L, s = |a1 × u| (see
//! [`crate::kinematics::leg`]). Its angular acceleration follows from differentiating
//! ω_h × u = u̇ and ω_h = μ a1 + ν e_x (e_x turning with the housing):
//! α_h = K(ü − ω_h × u̇ − ν (ω_h × e_x) × u) + ν ω_h × e_x with K the same map as in W_h.
//!
//! The piston has its origin at S_i. UPS (Hahn): it slides without turning relative to the
//! housing, ω_p = ω_h. UPU (Nanua): a universal joint at the table (first axis c1 = A c_i
//! fixed in the table, second axis f_x fixed in the piston) gives
//! ω_p = ω_0 + μ c1 + ν f_x = W_p Ṡ + u (n_pᵀ ω_0), n_p = u − (c1ᵀu / |c1 × u|) f_y: the
//! table drives the piston's spin about the leg axis (the cylindrical joint lets it turn
//! relative to the housing). Each leg therefore contributes through Ṡ_i (3 columns) and, for
//! UPU, the spin rate n_pᵀ ω_0 (one more).
//!
//! # Relation to Nanua's compact form
//!
//! Nanua (Nanua eq. 12, Nanua eq. 13, Nanua eq. 14, Nanua eq. 15, Nanua eq. 16, Nanua eq. 17,
//! Nanua eq. 18 and appendix A) eliminates the joint force F_i3 of each limb with
//! a_i3 = D_i F_i3 + d_i and obtains a 6×6 system for the table of the same kind as this one:
//! Σ R D_i⁻¹ Rᵀ corresponds to Σ J_Sᵀ M_SS J_S with the leg effective masses M_SS,
//! and the J_i2z term of Nanua eq. 17 to the spin row n_p. Nanua's limbs are axisymmetric
//! (centres of mass on the axis, equal transverse inertias); the housing's own spin inertia is
//! left out of Nanua eq. a1, and Nanua eq. 16 equates the piston's spin acceleration with the
//! table's angular acceleration about the limb axis, which is exact only when the table joint's
//! fixed axis is perpendicular to the limb (c1ᵀu = 0, so n_p = u). NM keeps general tensors,
//! the housing spin ω_hᵀu = (a1ᵀu/s) e_xᵀu̇ and the exact n_p, so it reduces to Nanua's form for
//! axisymmetric limbs with those two approximations.
//!
//! # Evaluation
//!
//! Per leg the terms are formed in the leg body's own frame (x, y, u), where its inertia is
//! constant and W = [[0, −1, 0], [1, 0, 0], [κ, 0, 0]] / L is sparse (κ = aᵀu / |a × u| for the
//! universal joint's fixed axis a): an effective mass M_SS at S_i (3×3), a bias force and a
//! weight force at S_i, rotated once into R and mapped through Ṡ_i = [I, −(A a_i)˜] (ṙ, ω^R).
//! A UPS leg's housing and piston share frame and rates, so they are one local body. The sum
//! is mapped to v0 at the end with ω^R = A ω^{L0}. The velocities and bias accelerations come
//! from [`LegMotion`], checked against the kinematics room's Jacobians and their AD time
//! derivatives in the unit tests.
//!
//! Everything is generic over the scalar; with f64 it allocates nothing. For f64 on a machine
//! with AVX and FMA the sums over the legs run in the lane kernel (`multibody_lanes`),
//! every leg in a SIMD lane, the same terms in the same order per leg; `leg_sums`
//! is their scalar form, which dual numbers (the AD linearisation, the start's stability
//! check), other machines and any pose the kernel leaves to it (gimbal lock) take.

use super::inertia::JointInertia;
use super::reduced::{gravity_vector, rm_terms};
use super::Dynamics;
use crate::config::LegType;
use crate::error::{Error, Result};
use crate::geometry::{c, MAX_LEGS};
use crate::kinematics::leg::UNIVERSAL_JOINT_MIN_SINE;
use crate::kinematics::InverseKinematics;
use crate::platform::Platform;
use nalgebra::{Matrix3, RealField, Vector3, Vector6};
#[cfg(target_arch = "x86_64")]
use std::any::Any;

/// Velocities and velocity-product accelerations of the two bodies of one leg, all in R.
///
/// "Bias" is the value of an acceleration at v̇0 = 0 (the J̇ v0 term of a = J v̇0 + J̇ v0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegMotion<T: RealField + Copy> {
    /// Leg length L (m).
    pub length: T,
    /// Unit vector u of the leg, base → table.
    pub unit: Vector3<T>,
    /// Ṡ: velocity of the table joint centre (m/s).
    pub top_velocity: Vector3<T>,
    /// Bias of S̈: ω_0 × (ω_0 × A a_i) (m/s²).
    pub top_bias: Vector3<T>,
    /// ż = uᵀ Ṡ (m/s).
    pub z_dot: T,
    /// A^{R L_i} of the housing: columns e_x, e_y, u.
    pub housing_frame: Matrix3<T>,
    /// W_h with ω_h = W_h Ṡ (1/m).
    pub housing_map: Matrix3<T>,
    /// ω_h (rad/s).
    pub housing_omega: Vector3<T>,
    /// Bias of the housing's angular acceleration (rad/s²).
    pub housing_bias: Vector3<T>,
    /// A^{R, piston}: equals `housing_frame` for UPS legs.
    pub piston_frame: Matrix3<T>,
    /// W_p with ω_p = W_p Ṡ + u (n_pᵀ ω_0) (1/m).
    pub piston_map: Matrix3<T>,
    /// n_p (zero for UPS legs): the spin the table imposes on a UPU piston.
    pub piston_spin: Vector3<T>,
    /// ω_p (rad/s).
    pub piston_omega: Vector3<T>,
    /// Bias of the piston's angular acceleration (rad/s²).
    pub piston_bias: Vector3<T>,
}

/// A universal joint between a parent with the fixed axis `a` and a child whose z axis is the
/// leg axis u and whose x axis is x = a × u / s, s = |a × u|; y = u × x.
struct UniversalJoint<T: RealField + Copy> {
    a: Vector3<T>,
    u: Vector3<T>,
    x: Vector3<T>,
    y: Vector3<T>,
    s: T,
}

impl<T: RealField + Copy> UniversalJoint<T> {
    #[inline]
    fn new(a: Vector3<T>, u: Vector3<T>, leg: usize, which: &str) -> Result<Self> {
        let axu = a.cross(&u);
        let s = axu.norm();
        if !(s > c(UNIVERSAL_JOINT_MIN_SINE)) {
            return Err(Error::Pose(format!(
                "leg {leg}: the {which} universal joint is in gimbal lock (leg axis parallel to its fixed \
                 axis, sine {:.3e})",
                super::to_f64(s)
            )));
        }
        let x = axu * (T::one() / s);
        let y = u.cross(&x);
        Ok(UniversalJoint { a, u, x, y, s })
    }

    /// The relative rate μ a + ν x whose cross product with u is w (components of w along u
    /// are ignored): μ = xᵀw / s, ν = −yᵀw.
    #[inline]
    fn rate(&self, w: &Vector3<T>) -> Vector3<T> {
        self.a * (self.x.dot(w) / self.s) - self.x * self.y.dot(w)
    }

    /// The matrix of [`Self::rate`]: a xᵀ / s − x yᵀ.
    #[inline]
    fn rate_matrix(&self) -> Matrix3<T> {
        self.a * (self.x.transpose() / self.s) - self.x * self.y.transpose()
    }

    /// Angular velocity and its bias of the child, given the parent's angular velocity (its
    /// angular acceleration is a generalised acceleration, zero in the bias), the rate of u
    /// relative to the parent `w_rel` = u̇ − ω_par × u, u̇ and the bias of ü.
    ///
    /// ω = ω_par + μ a + ν x; differentiating (ȧ = ω_par × a, ẋ = ω × x) and ω × u = u̇:
    /// (μ̇ a + ν̇ x) × u = ü − ω × u̇ − e × u with e = μ ȧ + ν ẋ, so α = rate(·) + e.
    #[inline]
    fn child_motion(&self, w_par: &Vector3<T>, w_rel: &Vector3<T>, udot: &Vector3<T>, udd: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
        let mu = self.x.dot(w_rel) / self.s;
        let nu = -self.y.dot(w_rel);
        let omega = w_par + self.a * mu + self.x * nu;
        let e = w_par.cross(&self.a) * mu + omega.cross(&self.x) * nu;
        let rhs = udd - omega.cross(udot) - e.cross(&self.u);
        (omega, self.rate(&rhs) + e)
    }

    #[inline]
    fn frame(&self) -> Matrix3<T> {
        Matrix3::from_columns(&[self.x, self.y, self.u])
    }
}

/// Motion of leg `i` with table joint arm A a_i = `arm`, unit vector `u` and length `l`, for
/// table velocity ṙ = `rdot`, ω_0 in R = `w0` and table rotation `a`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn leg_motion<T: RealField + Copy>(
    platform: &Platform,
    a: &Matrix3<T>,
    i: usize,
    arm: &Vector3<T>,
    u: &Vector3<T>,
    l: T,
    rdot: &Vector3<T>,
    w0: &Vector3<T>,
) -> Result<LegMotion<T>> {
    let u = *u;
    let inv_l = T::one() / l;
    let sdot = rdot + w0.cross(arm);
    let beta = w0.cross(&w0.cross(arm));
    let zdot = u.dot(&sdot);
    let udot = (sdot - u * zdot) * inv_l;
    // ü = (I − u uᵀ) S̈ / L − u |u̇|² − 2 u̇ ż / L, at S̈ = β
    let udd = (beta - u * u.dot(&beta)) * inv_l - u * udot.norm_squared() - udot * (c::<T>(2.0) * zdot * inv_l);
    let base = UniversalJoint::new(platform.base_axes[i].map(c::<T>), u, i, "base")?;
    let (wh, ah) = base.child_motion(&Vector3::zeros(), &udot, &udot, &udd);
    let housing_frame = base.frame();
    let housing_map = base.rate_matrix() * inv_l;
    let (piston_frame, piston_map, piston_spin, wp, ap) = match platform.leg_type {
        LegType::Ups => (housing_frame, housing_map, Vector3::zeros(), wh, ah),
        LegType::Upu => {
            let c1 = a * platform.table_axes[i].map(c::<T>);
            let top = UniversalJoint::new(c1, u, i, "table")?;
            let w_rel = udot - w0.cross(&u);
            let (wp, ap) = top.child_motion(w0, &w_rel, &udot, &udd);
            let spin = u - top.y * (c1.dot(&u) / top.s);
            (top.frame(), top.rate_matrix() * inv_l, spin, wp, ap)
        }
    };
    Ok(LegMotion {
        length: l,
        unit: u,
        top_velocity: sdot,
        top_bias: beta,
        z_dot: zdot,
        housing_frame,
        housing_map,
        housing_omega: wh,
        housing_bias: ah,
        piston_frame,
        piston_map,
        piston_spin,
        piston_omega: wp,
        piston_bias: ap,
    })
}

/// Velocities and bias accelerations of every leg's housing and piston at the pose of `ik`
/// and velocity v0; entries ≥ n are zero.
pub fn leg_motions<T: RealField + Copy>(platform: &Platform, ik: &InverseKinematics<T>, v0: &Vector6<T>) -> Result<[LegMotion<T>; MAX_LEGS]> {
    crate::geometry::check_velocity_values("v0", v0)?;
    let (z3, zm) = (Vector3::zeros(), Matrix3::zeros());
    let empty = LegMotion {
        length: T::zero(),
        unit: z3,
        top_velocity: z3,
        top_bias: z3,
        z_dot: T::zero(),
        housing_frame: zm,
        housing_map: zm,
        housing_omega: z3,
        housing_bias: z3,
        piston_frame: zm,
        piston_map: zm,
        piston_spin: z3,
        piston_omega: z3,
        piston_bias: z3,
    };
    let mut out = [empty; MAX_LEGS];
    let rdot = Vector3::new(v0[0], v0[1], v0[2]);
    let w0 = ik.rotation * Vector3::new(v0[3], v0[4], v0[5]);
    for (i, slot) in out.iter_mut().enumerate().take(ik.n) {
        let leg = &ik.legs[i];
        *slot = leg_motion(platform, &ik.rotation, i, &leg.arm, &leg.unit, leg.length, &rdot, &w0)?;
    }
    Ok(out)
}

/// Mass properties, in a leg body's own frame (x, y, u), of what turns with the rate
/// ω = W Ṡ, W = [[0, −1, 0], [1, 0, 0], [κ, 0, 0]] / L: the frame of a universal joint whose
/// first axis a has the components (0, s, a·u) there, κ = a·u / s. `mass` and `first_moment`
/// belong to the part with its origin at S_i (the piston); `inertia` is about the joint
/// points (B_i for the housing, S_i for the piston); `weight_moment` is Σ m c of everything
/// (the torque of the weights about the joint points is weight_moment × g).
struct LocalBody<T: RealField + Copy> {
    mass: T,
    first_moment: Vector3<T>,
    inertia: Matrix3<T>,
    weight_moment: Vector3<T>,
}

/// Local-frame terms of a leg body: effective mass at S (M_SS), bias force at S, weight
/// force at S and the bias torque τ (about the joint points), from the sparse W.
struct LocalTerms<T: RealField + Copy> {
    mass: Matrix3<T>,
    bias: Vector3<T>,
    weight: Vector3<T>,
    torque: Vector3<T>,
}

/// Wᵀ t for the sparse W of [`LocalBody`].
#[inline]
fn w_transpose<T: RealField + Copy>(kappa: T, inv_l: T, t: &Vector3<T>) -> Vector3<T> {
    Vector3::new(t.y + kappa * t.z, -t.x, T::zero()) * inv_l
}

/// M_SS = m I + Wᵀ h̃ − h̃ W + Wᵀ J W,  τ = J α + ω × J ω + h × β,
/// F = m β + α × h + ω × (ω × h),  bias = F + Wᵀ τ,  weight = m g + Wᵀ (h_w × g),
/// with ω, α, β, g in the body frame.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn local_terms<T: RealField + Copy>(
    b: &LocalBody<T>,
    kappa: T,
    inv_l: T,
    w: &Vector3<T>,
    alpha: &Vector3<T>,
    beta: &Vector3<T>,
    g: &Vector3<T>,
) -> LocalTerms<T> {
    let (m, h, j) = (b.mass, b.first_moment, b.inertia);
    let il2 = inv_l * inv_l;
    // Wᵀ J W (J symmetric): only the upper-left 2×2 block, from W's columns (0, 1, κ)/L and
    // (−1, 0, 0)/L
    let wjw00 = (j[(1, 1)] + c::<T>(2.0) * kappa * j[(1, 2)] + kappa * kappa * j[(2, 2)]) * il2;
    let wjw01 = -(j[(1, 0)] + kappa * j[(2, 0)]) * il2;
    let wjw11 = j[(0, 0)] * il2;
    // K = h̃ W: columns h × (0, 1, κ)/L, h × (−1, 0, 0)/L, 0
    let k0 = Vector3::new(h.y * kappa - h.z, -h.x * kappa, h.x) * inv_l;
    let k1 = Vector3::new(T::zero(), -h.z, h.y) * inv_l;
    let two = c::<T>(2.0);
    // M = m I + Wᵀ J W − K − Kᵀ
    let m00 = m + wjw00 - two * k0.x;
    let m01 = wjw01 - k0.y - k1.x;
    let m02 = -k0.z;
    let m11 = m + wjw11 - two * k1.y;
    let m12 = -k1.z;
    let mass = Matrix3::new(m00, m01, m02, m01, m11, m12, m02, m12, m);
    let jw = j * w;
    let torque = j * alpha + w.cross(&jw) + h.cross(beta);
    let force = beta * m + alpha.cross(&h) + w.cross(&w.cross(&h));
    let bias = force + w_transpose(kappa, inv_l, &torque);
    let weight = g * m + w_transpose(kappa, inv_l, &b.weight_moment.cross(g));
    LocalTerms { mass, bias, weight, torque }
}

/// R S Rᵀ for a symmetric S: R S once, then the six distinct entries of (R S) Rᵀ.
#[inline(always)]
fn rotated<T: RealField + Copy>(r: &Matrix3<T>, s: &Matrix3<T>) -> Matrix3<T> {
    let rs = r * s;
    let e = |i: usize, j: usize| rs[(i, 0)] * r[(j, 0)] + rs[(i, 1)] * r[(j, 1)] + rs[(i, 2)] * r[(j, 2)];
    let (a01, a02, a12) = (e(0, 1), e(0, 2), e(1, 2));
    Matrix3::new(e(0, 0), a01, a02, a01, e(1, 1), a12, a02, a12, e(2, 2))
}

/// NM at (p0, v0): M, q_G, q_W (Hahn eq. 1b, Hahn eq. 2c, Hahn eq. 2d, Hahn eq. 2e) and J_t6.
///
/// Fails for an inadmissible pose or velocity ([`crate::geometry::check_pose_values`],
/// [`crate::geometry::check_velocity_values`]) and for poses where a leg has zero length or a
/// universal joint is in gimbal lock ([`crate::error::Error::Pose`]).
pub fn nm_dynamics<T: RealField + Copy>(platform: &Platform, p0: &Vector6<T>, v0: &Vector6<T>) -> Result<Dynamics<T>> {
    super::dynamics(platform, super::Model::Nm, p0, v0)
}

/// The legs' shares of M, q_G and q_W in the coordinates (ṙ, ω in R), summed over the legs:
/// M_tt, M_tr, M_rr the blocks of M, q_t, q_r of q_G, f_t, f_r of the weight forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LegSums<T: RealField + Copy> {
    pub m_tt: Matrix3<T>,
    pub m_tr: Matrix3<T>,
    pub m_rr: Matrix3<T>,
    pub q_t: Vector3<T>,
    pub q_r: Vector3<T>,
    pub f_t: Vector3<T>,
    pub f_r: Vector3<T>,
}

/// NM terms at the pose of `ik`; the velocity is checked by the caller
/// ([`super::dynamics`]).
pub(crate) fn nm_terms<T: RealField + Copy>(platform: &Platform, ik: &InverseKinematics<T>, v0: &Vector6<T>) -> Result<Dynamics<T>> {
    let a = ik.rotation;
    let mut out = rm_terms(platform, ik, v0);
    let rdot = Vector3::new(v0[0], v0[1], v0[2]);
    let w0 = a * Vector3::new(v0[3], v0[4], v0[5]);
    let g = gravity_vector::<T>(platform);
    let s = match lane_sums(platform, ik, &rdot, &w0, &g) {
        Some(s) => s,
        None => leg_sums(platform, ik, &rdot, &w0, &g)?,
    };
    // ω in R = A ω in L0: M += Tᵀ M' T, q += Tᵀ q' with T = diag(I, A) (Ṫ v0 = 0).
    let m_tr_a = s.m_tr * a;
    let m_rr_a = a.transpose() * s.m_rr * a;
    let mut add = nalgebra::Matrix6::<T>::zeros();
    add.fixed_view_mut::<3, 3>(0, 0).copy_from(&s.m_tt);
    add.fixed_view_mut::<3, 3>(0, 3).copy_from(&m_tr_a);
    add.fixed_view_mut::<3, 3>(3, 0).copy_from(&m_tr_a.transpose());
    add.fixed_view_mut::<3, 3>(3, 3).copy_from(&m_rr_a);
    out.mass += add;
    let q_r_l = a.tr_mul(&s.q_r);
    let f_r_l = a.tr_mul(&s.f_r);
    out.bias += Vector6::new(s.q_t.x, s.q_t.y, s.q_t.z, q_r_l.x, q_r_l.y, q_r_l.z);
    out.weight -= Vector6::new(s.f_t.x, s.f_t.y, s.f_t.z, f_r_l.x, f_r_l.y, f_r_l.z);
    Ok(out)
}

/// The lane kernel's sums ([`super::multibody_lanes`]) when the scalar is f64 and the kernel
/// takes the pose; None otherwise (dual numbers, a machine without one, a pose for the scalar
/// loop to refuse).
#[cfg(target_arch = "x86_64")]
#[inline]
fn lane_sums<T: RealField + Copy>(platform: &Platform, ik: &InverseKinematics<T>, rdot: &Vector3<T>, w0: &Vector3<T>, g: &Vector3<T>) -> Option<LegSums<T>> {
    let f64_of = |v: &Vector3<T>| (v as &dyn Any).downcast_ref::<Vector3<f64>>().copied();
    let ik = (ik as &dyn Any).downcast_ref::<InverseKinematics<f64>>()?;
    let sums = super::multibody_lanes::leg_sums(platform, ik, &f64_of(rdot)?, &f64_of(w0)?, &f64_of(g)?)?;
    let mut out: Option<LegSums<T>> = None;
    *(&mut out as &mut dyn Any).downcast_mut::<Option<LegSums<f64>>>()? = Some(sums);
    out
}

#[cfg(not(target_arch = "x86_64"))]
#[inline]
fn lane_sums<T: RealField + Copy>(_: &Platform, _: &InverseKinematics<T>, _: &Vector3<T>, _: &Vector3<T>, _: &Vector3<T>) -> Option<LegSums<T>> {
    None
}

/// The legs' sums, leg after leg, for any scalar: the reference of the lane kernel.
pub(super) fn leg_sums<T: RealField + Copy>(
    platform: &Platform,
    ik: &InverseKinematics<T>,
    rdot: &Vector3<T>,
    w0: &Vector3<T>,
    g: &Vector3<T>,
) -> Result<LegSums<T>> {
    let (legs, a) = (&ik.legs, ik.rotation);
    let (rdot, w0, g) = (*rdot, *w0, *g);
    let upu = platform.leg_type == LegType::Upu;
    let (mut m_tt, mut m_tr, mut m_rr) = (Matrix3::<T>::zeros(), Matrix3::<T>::zeros(), Matrix3::<T>::zeros());
    let (mut q_t, mut q_r) = (Vector3::<T>::zeros(), Vector3::<T>::zeros());
    let (mut f_t, mut f_r) = (Vector3::<T>::zeros(), Vector3::<T>::zeros());
    for (i, leg) in legs.iter().enumerate().take(platform.n) {
        let lm = leg_motion(platform, &a, i, &leg.arm, &leg.unit, leg.length, &rdot, &w0)?;
        let inv_l = T::one() / leg.length;
        let u = leg.unit;
        let housing = JointInertia::<T>::about_origin(&platform.housings[i]);
        let piston = JointInertia::<T>::about_origin(&platform.pistons[i]);
        let hf = lm.housing_frame;
        let to_h = |v: &Vector3<T>| hf.tr_mul(v);
        let a1 = platform.base_axes[i].map(c::<T>);
        let kappa_h = a1.dot(&u) / a1.dot(&hf.column(1));
        let (m_ss, f_s, g_s) = if !upu {
            // UPS: housing and piston share frame and rates; one local body.
            let body = LocalBody {
                mass: piston.mass,
                first_moment: piston.first_moment,
                inertia: housing.inertia + piston.inertia,
                weight_moment: housing.first_moment + piston.first_moment,
            };
            let t = local_terms(&body, kappa_h, inv_l, &to_h(&lm.housing_omega), &to_h(&lm.housing_bias), &to_h(&lm.top_bias), &to_h(&g));
            (rotated(&hf, &t.mass), hf * t.bias, hf * t.weight)
        } else {
            let zero = T::zero();
            let hb = LocalBody { mass: zero, first_moment: Vector3::zeros(), inertia: housing.inertia, weight_moment: housing.first_moment };
            let th = local_terms(&hb, kappa_h, inv_l, &to_h(&lm.housing_omega), &to_h(&lm.housing_bias), &to_h(&lm.top_bias), &to_h(&g));
            let pf = lm.piston_frame;
            let to_p = |v: &Vector3<T>| pf.tr_mul(v);
            let c1 = a * platform.table_axes[i].map(c::<T>);
            let kappa_p = c1.dot(&u) / c1.dot(&pf.column(1));
            let pb = LocalBody { mass: piston.mass, first_moment: piston.first_moment, inertia: piston.inertia, weight_moment: piston.first_moment };
            let tp = local_terms(&pb, kappa_p, inv_l, &to_p(&lm.piston_omega), &to_p(&lm.piston_bias), &to_p(&lm.top_bias), &to_p(&g));
            // the spin row n_p = u − κ_p f_y: ω_p = W_p Ṡ + u ν, ν = n_pᵀ ω_0
            let (h, j) = (piston.first_moment, piston.inertia);
            let jz = Vector3::new(j[(0, 2)], j[(1, 2)], j[(2, 2)]);
            let m_sn = pf * (Vector3::new(-h.y, h.x, zero) + w_transpose(kappa_p, inv_l, &jz));
            let n = lm.piston_spin;
            // y nᵀ + n yᵀ + m_νν n nᵀ with y = arm × m_Sν, as one symmetric rank-2 update
            let y = leg.arm.cross(&m_sn) + n * (j[(2, 2)] * c::<T>(0.5));
            m_tr += m_sn * n.transpose();
            m_rr += y * n.transpose() + n * y.transpose();
            q_r += n * tp.torque.z;
            f_r += n * h.cross(&to_p(&g)).z;
            // the housing's terms live in its x-y plane (no mass at S, Wᵀ has no z row)
            let (hx, hy) = (hf.column(0).into_owned(), hf.column(1).into_owned());
            let (a00, a01, a11) = (th.mass[(0, 0)], th.mass[(0, 1)], th.mass[(1, 1)]);
            let hxy = hx * a01 + hy * a11;
            let m_h = (hx * a00 + hy * a01) * hx.transpose() + hxy * hy.transpose();
            (m_h + pf * tp.mass * pf.transpose(), hx * th.bias.x + hy * th.bias.y + pf * tp.bias, hx * th.weight.x + hy * th.weight.y + pf * tp.weight)
        };
        // Leg Jacobian rows: Ṡ = [I, X] (ṙ, ω), X = −skew(arm). rᵀ X = (arm × r)ᵀ for any row r,
        // and Xᵀ Y = skew(arm) Y has the columns arm × Y e_k: six cross products instead of two
        // general 3×3 products (the same products and sums, without the zeros of X).
        let arm = leg.arm;
        let m_ss_x = Matrix3::from_rows(&[
            arm.cross(&m_ss.row(0).transpose()).transpose(),
            arm.cross(&m_ss.row(1).transpose()).transpose(),
            arm.cross(&m_ss.row(2).transpose()).transpose(),
        ]);
        m_tt += m_ss;
        m_tr += m_ss_x;
        m_rr += Matrix3::from_columns(&[
            arm.cross(&m_ss_x.column(0).into_owned()),
            arm.cross(&m_ss_x.column(1).into_owned()),
            arm.cross(&m_ss_x.column(2).into_owned()),
        ]);
        q_t += f_s;
        q_r += leg.arm.cross(&f_s);
        f_t += g_s;
        f_r += leg.arm.cross(&g_s);
    }
    Ok(LegSums { m_tt, m_tr, m_rr, q_t, q_r, f_t, f_r })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::geometry::t0;
    use crate::kinematics::{inverse_kinematics, jacobian, leg_frames, leg_jacobians};
    use approx::assert_relative_eq;
    use num_dual::Dual64;

    fn platforms() -> Vec<Platform> {
        ["hahn-map", "nanua-hydraulic"].iter().map(|n| Platform::new(&Config::preset(n).unwrap()).unwrap()).collect()
    }

    fn state(p: &Platform) -> (Vector6<f64>, Vector6<f64>) {
        let p0 = p.home_pose + Vector6::new(0.021, -0.013, 0.017, 0.05, -0.04, 0.07);
        let v0 = Vector6::new(0.4, -0.7, 0.3, 1.2, -0.8, 1.5);
        (p0, v0)
    }

    #[test]
    fn velocities_and_frames_match_the_kinematics_room() {
        for p in platforms() {
            let (p0, v0) = state(&p);
            let ik = inverse_kinematics(&p, &p0).unwrap();
            let lj = leg_jacobians(&p, &ik).unwrap();
            let lf = leg_frames(&p, &ik).unwrap();
            let lm = leg_motions(&p, &ik, &v0).unwrap();
            let w0 = ik.rotation * Vector3::new(v0[3], v0[4], v0[5]);
            for i in 0..p.n {
                assert_relative_eq!(lm[i].housing_frame, lf[i].housing, epsilon = 1e-14);
                assert_relative_eq!(lm[i].piston_frame, lf[i].piston, epsilon = 1e-14);
                assert_relative_eq!(lm[i].top_velocity, lj[i].top * v0, epsilon = 1e-13);
                assert_relative_eq!(lm[i].housing_omega, lj[i].housing_omega * v0, epsilon = 1e-13);
                assert_relative_eq!(lm[i].piston_omega, lj[i].piston_omega * v0, epsilon = 1e-13);
                // the linear maps reproduce the rates
                assert_relative_eq!(lm[i].housing_map * lm[i].top_velocity, lm[i].housing_omega, epsilon = 1e-13);
                let spin = lm[i].unit * lm[i].piston_spin.dot(&w0);
                assert_relative_eq!(lm[i].piston_map * lm[i].top_velocity + spin, lm[i].piston_omega, epsilon = 1e-13);
            }
        }
    }

    /// The analytic bias accelerations equal d/dt of the kinematics room's Jacobians along
    /// ṗ0 = T0 v0 (forward-mode AD), i.e. J̇ v0.
    #[test]
    fn bias_accelerations_equal_the_derivative_of_the_jacobians() {
        for p in platforms() {
            let (p0, v0) = state(&p);
            let p0_dot = t0(&p0).unwrap() * v0;
            let pd: Vector6<Dual64> = Vector6::from_fn(|k, _| Dual64::new(p0[k], p0_dot[k]));
            let ikd = inverse_kinematics(&p, &pd).unwrap();
            let ljd = leg_jacobians(&p, &ikd).unwrap();
            let vd = v0.map(Dual64::from_re);
            let ik = inverse_kinematics(&p, &p0).unwrap();
            let lm = leg_motions(&p, &ik, &v0).unwrap();
            for i in 0..p.n {
                let eps = |m: &nalgebra::Matrix3x6<Dual64>| (m * vd).map(|x| x.eps);
                assert_relative_eq!(lm[i].top_bias, eps(&ljd[i].top), epsilon = 1e-12);
                assert_relative_eq!(lm[i].housing_bias, eps(&ljd[i].housing_omega), epsilon = 1e-11);
                assert_relative_eq!(lm[i].piston_bias, eps(&ljd[i].piston_omega), epsilon = 1e-11);
            }
        }
    }

    /// The inline leg geometry of the hot path is the kinematics room's J_t6, z and ż.
    #[test]
    fn inline_geometry_matches_the_kinematics_room() {
        for p in platforms() {
            let (p0, v0) = state(&p);
            let ik = inverse_kinematics(&p, &p0).unwrap();
            let d = nm_dynamics(&p, &p0, &v0).unwrap();
            assert_relative_eq!(d.jacobian, jacobian(&ik), epsilon = 1e-14);
            assert_relative_eq!(d.z, ik.z, epsilon = 1e-14);
            assert_relative_eq!(d.z_dot, jacobian(&ik) * v0, epsilon = 1e-14);
        }
    }

    /// ½ v0ᵀ M v0 is the kinetic energy of the bodies, from their own velocities.
    #[test]
    fn mass_matrix_gives_the_kinetic_energy_of_all_bodies() {
        for p in platforms() {
            let (p0, v0) = state(&p);
            let ik = inverse_kinematics(&p, &p0).unwrap();
            let d = nm_dynamics(&p, &p0, &v0).unwrap();
            let lm = leg_motions(&p, &ik, &v0).unwrap();
            let a = ik.rotation;
            let w_l = Vector3::new(v0[3], v0[4], v0[5]);
            let rdot = Vector3::new(v0[0], v0[1], v0[2]);
            let ke = |body: &crate::platform::Body, origin_v: Vector3<f64>, w: Vector3<f64>, frame: &Matrix3<f64>| {
                let vc = origin_v + w.cross(&(frame * body.com));
                0.5 * body.mass * vc.norm_squared() + 0.5 * w.dot(&(frame * body.inertia * frame.transpose() * w))
            };
            let mut t = ke(&p.table, rdot, a * w_l, &a);
            for (i, leg) in lm.iter().enumerate().take(p.n) {
                t += ke(&p.housings[i], Vector3::zeros(), leg.housing_omega, &leg.housing_frame);
                t += ke(&p.pistons[i], leg.top_velocity, leg.piston_omega, &leg.piston_frame);
            }
            assert_relative_eq!(0.5 * v0.dot(&(d.mass * v0)), t, max_relative = 1e-13);
        }
    }
}
