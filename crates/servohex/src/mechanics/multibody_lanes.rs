//! NM's sums over the legs (see [`super::multibody`], Method and Evaluation; Hahn eq. 2c,
//! Hahn eq. 2d, Hahn eq. 2e) for f64, every leg in its own SIMD lane ([`crate::lanes`]).
//!
//! The same terms as [`super::multibody`]'s leg loop, written once per operation for all legs:
//! the leg's motion (Ṡ, its bias, the universal joints' rates and their biases), the local
//! body terms in the leg frame, their rotation into R and the leg's share of M, q_G and q_W in
//! the coordinates (ṙ, ω in R). A platform's 6–8 legs fill the eight lanes; an unused lane
//! repeats leg 0's geometry with no mass, so it adds exact zeros. The kernel runs where the
//! machine has AVX and FMA (detected at run time; the eight lanes are two registers);
//! elsewhere, and for any pose it would refuse (a universal joint in gimbal lock), the scalar
//! loop runs and gives its result or its error. Against the scalar loop the sums agree to
//! rounding (unit test: 1e-14 relative, both leg types and 6–8 legs).

use super::multibody::LegSums;
use crate::config::LegType;
use crate::kinematics::leg::UNIVERSAL_JOINT_MIN_SINE;
use crate::kinematics::InverseKinematics;
use crate::lanes::{Avx, Lanes, LANES, M3, V3};
use crate::platform::Platform;
use nalgebra::Vector3;

/// The sums of the legs' terms, from the lane kernel on a machine with AVX and FMA; None
/// elsewhere or where the scalar loop must decide (see the module).
pub(super) fn leg_sums(platform: &Platform, ik: &InverseKinematics<f64>, rdot: &Vector3<f64>, w0: &Vector3<f64>, g: &Vector3<f64>) -> Option<LegSums<f64>> {
    let t = Avx::detect()?;
    #[target_feature(enable = "avx,fma")]
    fn run(t: Avx, legs: &Legs) -> Option<LegSums<f64>> {
        sums(t, legs)
    }
    // SAFETY: `run` needs AVX and FMA, which `t` proves this machine has.
    unsafe { run(t, &Legs::gather(platform, ik, rdot, w0, g)) }
}

/// Mass properties per lane about the body's joint point (m, h = m c, I_O).
struct Props {
    mass: Lanes,
    first_moment: V3,
    inertia: M3,
}

/// Bodies' mass, centre of mass and inertia about it, gathered lane by lane.
struct Bodies {
    mass: [f64; LANES],
    com: [[f64; LANES]; 3],
    inertia: [[[f64; LANES]; 3]; 3],
}

impl Bodies {
    /// Lane i from `bodies[i]`, none (zero mass) past the `n` legs.
    #[inline]
    fn gather(n: usize, bodies: &[crate::platform::Body; LANES]) -> Bodies {
        let mut out = Bodies { mass: [0.0; LANES], com: [[0.0; LANES]; 3], inertia: [[[0.0; LANES]; 3]; 3] };
        for (i, b) in bodies.iter().enumerate().take(n) {
            out.mass[i] = b.mass;
            for r in 0..3 {
                out.com[r][i] = b.com[r];
                for k in 0..3 {
                    out.inertia[k][r][i] = b.inertia[(r, k)];
                }
            }
        }
        out
    }

    /// The mass properties about the joint points by the parallel-axis theorem, as
    /// `JointInertia` does for one body: I_O = I_c + m (|c|² I − c cᵀ).
    #[inline(always)]
    fn about_origin(&self, t: Avx) -> Props {
        let (m, c) = (Lanes::load(t, &self.mass), V3::load(t, &self.com));
        let mc = c.scale(m);
        let (c2, cols) = (c.dot(&c), M3::load(t, &self.inertia).cols);
        // I_c + m |c|² I − (m c) cᵀ, column by column
        let (mut i0, mut i1, mut i2) = (mc.scale(-c.x) + cols[0], mc.scale(-c.y) + cols[1], mc.scale(-c.z) + cols[2]);
        i0.x = m.mul_add(c2, i0.x);
        i1.y = m.mul_add(c2, i1.y);
        i2.z = m.mul_add(c2, i2.z);
        Props { mass: m, first_moment: mc, inertia: M3 { cols: [i0, i1, i2] } }
    }
}

/// A kernel's inputs, gathered lane by lane before it runs: the legs' geometry at the pose of
/// the inverse kinematics, the table's motion and gravity in R, the bodies.
struct Legs {
    n: usize,
    leg_type: LegType,
    arm: [[f64; LANES]; 3],
    unit: [[f64; LANES]; 3],
    length: [f64; LANES],
    base_axis: [[f64; LANES]; 3],
    /// The table joint's fixed axis in R (UPU legs; zero for UPS legs).
    table_axis: [[f64; LANES]; 3],
    rdot: Vector3<f64>,
    w0: Vector3<f64>,
    g: Vector3<f64>,
    housing: Bodies,
    piston: Bodies,
}

impl Legs {
    /// Lanes past the n legs repeat leg 0's geometry, with no mass.
    #[inline]
    fn gather(platform: &Platform, ik: &InverseKinematics<f64>, rdot: &Vector3<f64>, w0: &Vector3<f64>, g: &Vector3<f64>) -> Legs {
        let n = platform.n;
        let zero = [[0.0; LANES]; 3];
        let mut legs = Legs {
            n,
            leg_type: platform.leg_type,
            arm: zero,
            unit: zero,
            length: [0.0; LANES],
            base_axis: zero,
            table_axis: zero,
            rdot: *rdot,
            w0: *w0,
            g: *g,
            housing: Bodies::gather(n, &platform.housings),
            piston: Bodies::gather(n, &platform.pistons),
        };
        let upu = platform.leg_type == LegType::Upu;
        for i in 0..LANES {
            let k = if i < n { i } else { 0 };
            let geometry = &ik.legs[k];
            legs.length[i] = geometry.length;
            for r in 0..3 {
                legs.arm[r][i] = geometry.arm[r];
                legs.unit[r][i] = geometry.unit[r];
                legs.base_axis[r][i] = platform.base_axes[k][r];
            }
            if upu {
                let table_axis = ik.rotation * platform.table_axes[k];
                for r in 0..3 {
                    legs.table_axis[r][i] = table_axis[r];
                }
            }
        }
        legs
    }
}

/// Mass properties per lane, as [`super::multibody`]'s local body: `mass` and `first_moment`
/// of the part with its origin at S_i, `inertia` about the joint points, `weight_moment` Σ m c.
struct Body {
    mass: Lanes,
    first_moment: V3,
    inertia: M3,
    weight_moment: V3,
}

/// The local terms of [`super::multibody`]: M_SS, bias force, weight force (at S) and the bias
/// torque, in the leg body's frame.
struct Local {
    mass: [[Lanes; 3]; 3],
    bias: V3,
    weight: V3,
    torque: V3,
}

/// Wᵀ t for the sparse W = [[0, −1, 0], [1, 0, 0], [κ, 0, 0]] / L.
#[inline(always)]
fn w_transpose(zero: Lanes, kappa: Lanes, inv_l: Lanes, t: &V3) -> V3 {
    V3::new(kappa.mul_add(t.z, t.y) * inv_l, -t.x * inv_l, zero)
}

/// M_SS = m I + Wᵀ h̃ − h̃ W + Wᵀ J W, τ = J α + ω × J ω + h × β,
/// F = m β + α × h + ω × (ω × h), bias = F + Wᵀ τ, weight = m g + Wᵀ (h_w × g).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn local(t: Avx, b: &Body, kappa: Lanes, inv_l: Lanes, w: &V3, alpha: &V3, beta: &V3, g: &V3) -> Local {
    let (m, h, j) = (b.mass, &b.first_moment, &b.inertia);
    let il2 = inv_l * inv_l;
    let (zero, two) = (Lanes::splat(t, 0.0), Lanes::splat(t, 2.0));
    let wjw00 = (kappa * kappa).mul_add(j.at(2, 2), (two * kappa).mul_add(j.at(1, 2), j.at(1, 1))) * il2;
    let wjw01 = -kappa.mul_add(j.at(2, 0), j.at(1, 0)) * il2;
    let wjw11 = j.at(0, 0) * il2;
    let k0 = V3::new(h.y.mul_add(kappa, -h.z) * inv_l, -(h.x * kappa) * inv_l, h.x * inv_l);
    let k1 = V3::new(zero, -h.z * inv_l, h.y * inv_l);
    let m00 = (-two).mul_add(k0.x, m + wjw00);
    let m01 = wjw01 - k0.y - k1.x;
    let m02 = -k0.z;
    let m11 = (-two).mul_add(k1.y, m + wjw11);
    let m12 = -k1.z;
    let jw = j.mul(w);
    let torque = j.mul(alpha) + w.cross(&jw) + h.cross(beta);
    let force = beta.scale(m) + alpha.cross(h) + w.cross(&w.cross(h));
    let bias = force + w_transpose(zero, kappa, inv_l, &torque);
    let weight = g.scale(m) + w_transpose(zero, kappa, inv_l, &b.weight_moment.cross(g));
    Local { mass: [[m00, m01, m02], [m01, m11, m12], [m02, m12, m]], bias, weight, torque }
}

/// A universal joint per lane: fixed axis a, leg axis u, x = a × u / s, y = u × x, s = |a × u|.
struct Joint {
    a: V3,
    u: V3,
    x: V3,
    y: V3,
    s: Lanes,
}

impl Joint {
    #[inline(always)]
    fn new(t: Avx, a: V3, u: V3) -> Joint {
        let axu = a.cross(&u);
        let s = axu.dot(&axu).sqrt();
        let x = axu.scale(Lanes::splat(t, 1.0) / s);
        let y = u.cross(&x);
        Joint { a, u, x, y, s }
    }

    /// μ a + ν x with μ = xᵀw / s, ν = −yᵀw.
    #[inline(always)]
    fn rate(&self, w: &V3) -> V3 {
        self.a.scale(self.x.dot(w) / self.s) - self.x.scale(self.y.dot(w))
    }

    /// The child's ω and the bias of its α, as [`super::multibody`]'s universal joint; the
    /// parent's ω is `w_par` (None: at rest).
    #[inline(always)]
    fn child_motion(&self, w_par: Option<&V3>, w_rel: &V3, udot: &V3, udd: &V3) -> (V3, V3) {
        let mu = self.x.dot(w_rel) / self.s;
        let nu = -self.y.dot(w_rel);
        let own = self.x.scale_add(nu, &self.a.scale(mu));
        let omega = match w_par {
            Some(w) => *w + own,
            None => own,
        };
        let turn = omega.cross(&self.x).scale(nu);
        let e = match w_par {
            Some(w) => w.cross(&self.a).scale_add(mu, &turn),
            None => turn,
        };
        let rhs = *udd - omega.cross(udot) - e.cross(&self.u);
        (omega, self.rate(&rhs) + e)
    }

    /// The frame (x, y, u) as the columns of a rotation.
    #[inline(always)]
    fn frame(&self) -> M3 {
        M3 { cols: [self.x, self.y, self.u] }
    }
}

/// The rows of a matrix given by its columns (its transpose).
#[inline(always)]
fn transposed(m: &M3) -> M3 {
    let [c0, c1, c2] = &m.cols;
    M3 { cols: [V3::new(c0.x, c1.x, c2.x), V3::new(c0.y, c1.y, c2.y), V3::new(c0.z, c1.z, c2.z)] }
}

/// R S Rᵀ for a symmetric S given by its entries.
#[inline(always)]
fn rotated(r: &M3, s: &[[Lanes; 3]; 3]) -> M3 {
    // R S by columns, then (R S Rᵀ)_(i, k) = row i of R S · row k of R
    let rs = M3 { cols: [r.mul(&V3::new(s[0][0], s[1][0], s[2][0])), r.mul(&V3::new(s[0][1], s[1][1], s[2][1])), r.mul(&V3::new(s[0][2], s[1][2], s[2][2]))] };
    let (a, b) = (transposed(&rs), transposed(r));
    let (a00, a01, a02) = (a.cols[0].dot(&b.cols[0]), a.cols[0].dot(&b.cols[1]), a.cols[0].dot(&b.cols[2]));
    let (a11, a12, a22) = (a.cols[1].dot(&b.cols[1]), a.cols[1].dot(&b.cols[2]), a.cols[2].dot(&b.cols[2]));
    M3 { cols: [V3::new(a00, a01, a02), V3::new(a01, a11, a12), V3::new(a02, a12, a22)] }
}

/// v wᵀ by columns.
#[inline(always)]
fn outer(v: &V3, w: &V3) -> M3 {
    M3 { cols: [v.scale(w.x), v.scale(w.y), v.scale(w.z)] }
}

/// The legs' sums; None if a universal joint of a leg is at or past gimbal lock.
#[inline(always)]
fn sums(t: Avx, legs: &Legs) -> Option<LegSums<f64>> {
    let n = legs.n;
    let (arm, u) = (V3::load(t, &legs.arm), V3::load(t, &legs.unit));
    let (rdot, w0, g) = (V3::splat(t, &legs.rdot), V3::splat(t, &legs.w0), V3::splat(t, &legs.g));
    let inv_l = Lanes::splat(t, 1.0) / Lanes::load(t, &legs.length);
    // the leg's motion (multibody::leg_motion)
    let sdot = rdot + w0.cross(&arm);
    let beta = w0.cross(&w0.cross(&arm));
    let zdot = u.dot(&sdot);
    let udot = u.scale_add(-zdot, &sdot).scale(inv_l);
    let udd = (u.scale_add(-u.dot(&beta), &beta)).scale(inv_l) - u.scale(udot.dot(&udot)) - udot.scale(Lanes::splat(t, 2.0) * zdot * inv_l);
    let base = Joint::new(t, V3::load(t, &legs.base_axis), u);
    if !base.s.first_above(n, UNIVERSAL_JOINT_MIN_SINE) {
        return None;
    }
    let (wh, ah) = base.child_motion(None, &udot, &udot, &udd);
    let hf = base.frame();
    let kappa_h = base.a.dot(&u) / base.a.dot(&base.y);
    let (hp, pp) = (legs.housing.about_origin(t), legs.piston.about_origin(t));
    let (w_h, a_h, b_h, g_h) = (hf.tr_mul(&wh), hf.tr_mul(&ah), hf.tr_mul(&beta), hf.tr_mul(&g));
    let (m_ss, f_s, g_s, spin) = match legs.leg_type {
        LegType::Ups => {
            // housing and piston share frame and rates: one local body
            let body =
                Body { mass: pp.mass, first_moment: pp.first_moment, inertia: hp.inertia + pp.inertia, weight_moment: hp.first_moment + pp.first_moment };
            let lt = local(t, &body, kappa_h, inv_l, &w_h, &a_h, &b_h, &g_h);
            (rotated(&hf, &lt.mass), hf.mul(&lt.bias), hf.mul(&lt.weight), None)
        }
        LegType::Upu => {
            let zero = Lanes::splat(t, 0.0);
            let hb = Body { mass: zero, first_moment: V3::new(zero, zero, zero), inertia: hp.inertia, weight_moment: hp.first_moment };
            let th = local(t, &hb, kappa_h, inv_l, &w_h, &a_h, &b_h, &g_h);
            let top = Joint::new(t, V3::load(t, &legs.table_axis), u);
            if !top.s.first_above(n, UNIVERSAL_JOINT_MIN_SINE) {
                return None;
            }
            let w_rel = udot - w0.cross(&u);
            let (wp, ap) = top.child_motion(Some(&w0), &w_rel, &udot, &udd);
            let c1u = top.a.dot(&u);
            let spin = top.y.scale_add(-(c1u / top.s), &u);
            let pf = top.frame();
            let kappa_p = c1u / top.a.dot(&top.y);
            let pb = Body { mass: pp.mass, first_moment: pp.first_moment, inertia: pp.inertia, weight_moment: pp.first_moment };
            let g_p = pf.tr_mul(&g);
            let tp = local(t, &pb, kappa_p, inv_l, &pf.tr_mul(&wp), &pf.tr_mul(&ap), &pf.tr_mul(&beta), &g_p);
            // the spin row n_p = u − κ_p f_y: ω_p = W_p Ṡ + u ν, ν = n_pᵀ ω_0
            let (h, j) = (&pb.first_moment, &pb.inertia);
            let jz = V3::new(j.at(0, 2), j.at(1, 2), j.at(2, 2));
            let m_sn = pf.mul(&(V3::new(-h.y, h.x, zero) + w_transpose(zero, kappa_p, inv_l, &jz)));
            let y = spin.scale_add(j.at(2, 2) * Lanes::splat(t, 0.5), &arm.cross(&m_sn));
            let q_spin = spin.scale(tp.torque.z);
            let f_spin = spin.scale(h.cross(&g_p).z);
            // the housing's terms live in its x-y plane (no mass at S, Wᵀ has no z row)
            let (hx, hy) = (&hf.cols[0], &hf.cols[1]);
            let [[a00, a01, _], [_, a11, _], _] = th.mass;
            let hxx = hy.scale_add(a01, &hx.scale(a00));
            let hxy = hy.scale_add(a11, &hx.scale(a01));
            let m_h = M3 { cols: [hxy.scale_add(hy.x, &hxx.scale(hx.x)), hxy.scale_add(hy.y, &hxx.scale(hx.y)), hxy.scale_add(hy.z, &hxx.scale(hx.z))] };
            let f_s = hy.scale_add(th.bias.y, &hx.scale_add(th.bias.x, &pf.mul(&tp.bias)));
            let g_s = hy.scale_add(th.weight.y, &hx.scale_add(th.weight.x, &pf.mul(&tp.weight)));
            (m_h + rotated(&pf, &tp.mass), f_s, g_s, Some((spin, m_sn, y, q_spin, f_spin)))
        }
    };
    // Ṡ = [I, X] (ṙ, ω), X = −skew(arm): the rows of M_SS X are arm × (rows of M_SS), the
    // columns of Xᵀ M_SS X are arm × (columns of M_SS X)
    let rows = M3 { cols: [arm.cross(&m_ss.cols[0]), arm.cross(&m_ss.cols[1]), arm.cross(&m_ss.cols[2])] };
    let mut m_tr = transposed(&rows);
    let mut m_rr = M3 { cols: [arm.cross(&m_tr.cols[0]), arm.cross(&m_tr.cols[1]), arm.cross(&m_tr.cols[2])] };
    let mut q_r = arm.cross(&f_s);
    let mut f_r = arm.cross(&g_s);
    if let Some((n_p, m_sn, y, q_spin, f_spin)) = spin {
        m_tr += outer(&m_sn, &n_p);
        m_rr += outer(&y, &n_p) + outer(&n_p, &y);
        q_r += q_spin;
        f_r += f_spin;
    }
    Some(LegSums { m_tt: m_ss.sum(), m_tr: m_tr.sum(), m_rr: m_rr.sum(), q_t: f_s.sum(), q_r: q_r.sum(), f_t: g_s.sum(), f_r: f_r.sum() })
}

#[cfg(test)]
mod tests {
    use super::super::multibody::leg_sums as scalar_sums;
    use super::*;
    use crate::config::Config;
    use crate::kinematics::inverse_kinematics;
    use nalgebra::Vector6;

    /// Largest |a − b| over the sums, relative to the largest entry of M's blocks, of q_G's
    /// and of the weight forces' (a leg's share is cancelled by the others' in some entries).
    fn gap(a: &LegSums<f64>, b: &LegSums<f64>) -> f64 {
        let m = [(a.m_tt - b.m_tt), (a.m_tr - b.m_tr), (a.m_rr - b.m_rr)].iter().map(|d| d.abs().max()).fold(0.0, f64::max);
        let m_scale = [b.m_tt, b.m_tr, b.m_rr].iter().map(|d| d.abs().max()).fold(0.0, f64::max);
        let v = |x: [Vector3<f64>; 2], y: [Vector3<f64>; 2]| {
            let d = (x[0] - y[0]).abs().max().max((x[1] - y[1]).abs().max());
            d / y[0].abs().max().max(y[1].abs().max()).max(1e-300)
        };
        (m / m_scale).max(v([a.q_t, a.q_r], [b.q_t, b.q_r])).max(v([a.f_t, a.f_r], [b.f_t, b.f_r]))
    }

    /// The kernel gives the scalar loop's sums to rounding, on UPS and UPU legs and on 6, 7 and
    /// 8 legs (where the machine has it).
    #[test]
    fn lane_kernels_give_the_scalar_sums() {
        let mut checked = 0;
        for name in ["hahn-map", "hahn-map-7", "hahn-map-8", "nanua-hydraulic"] {
            let p = Platform::new(&Config::preset(name).unwrap()).unwrap();
            for k in 0..40 {
                let t = k as f64;
                let dp = Vector6::new(
                    0.02 * t.sin(),
                    -0.015 * (1.3 * t).cos(),
                    0.018 * (0.7 * t).sin(),
                    0.06 * (1.1 * t).cos(),
                    -0.05 * (0.9 * t).sin(),
                    0.08 * (1.7 * t).sin(),
                );
                let ik = inverse_kinematics(&p, &(p.home_pose + dp)).unwrap();
                let rdot = Vector3::new(0.4 * t.cos(), -0.7, 0.3 * (2.0 * t).sin());
                let w0 = ik.rotation * Vector3::new(1.2, -0.8 * t.cos(), 1.5 * t.sin());
                let g = Vector3::new(0.0, 0.0, -p.gravity);
                let reference = scalar_sums(&p, &ik, &rdot, &w0, &g).unwrap();
                if let Some(s) = leg_sums(&p, &ik, &rdot, &w0, &g) {
                    assert!(gap(&s, &reference) < 1e-14, "{name}: {:e}", gap(&s, &reference));
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, if Avx::detect().is_some() { 160 } else { 0 });
    }

    /// A leg at gimbal lock is left to the scalar loop, which names it.
    #[test]
    fn a_pose_the_scalar_loop_refuses_is_not_taken() {
        let mut p = Platform::new(&Config::preset("hahn-map").unwrap()).unwrap();
        let ik = inverse_kinematics(&p, &p.home_pose).unwrap();
        p.base_axes[3] = ik.legs[3].unit;
        let (z, g) = (Vector3::zeros(), Vector3::new(0.0, 0.0, -p.gravity));
        assert!(leg_sums(&p, &ik, &z, &z, &g).is_none());
        let err = scalar_sums(&p, &ik, &z, &z, &g).unwrap_err().to_string();
        assert!(err.contains("leg 3") && err.contains("gimbal lock"), "{err}");
    }
}
