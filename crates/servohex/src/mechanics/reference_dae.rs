//! NM-DAE: the same 1 + 2n bodies in full coordinates, joint constraints and Lagrange
//! multipliers (Hahn sec. 2.1: the DAE that NM is projected from). It is written
//! independently of NM (it uses neither the leg Jacobians nor NM's projection) and serves as
//! the oracle for NM and as the model that yields joint loads. Not a hot path: it uses
//! `DMatrix` and dense LU.
//!
//! # Coordinates
//!
//! Body 0 is the table, body 1 + 2i the housing and body 2 + 2i the piston of leg i. Each body
//! has its centre-of-mass position x_c and rotation A^{R,body}; its velocity coordinates are
//! (ẋ_c, ω), both in R: 6 (1 + 2n) = 78 coordinates for n = 6. Body frames follow the config:
//! the housing frame has its origin at B_i, z along the leg, x along the second axis of the
//! base universal joint; the piston frame has its origin at S_i and the housing's axes (UPS)
//! or the table universal joint's (UPU).
//!
//! # Joints (position-level constraints φ(q) = 0, parent → child)
//!
//! | joint | bodies | rows |
//! |---|---|---|
//! | universal at B_i | ground → housing | o_h − B_i (3), a1 · x_h (1) |
//! | prismatic (UPS) | housing → piston | y_h·z_p, z_h·x_p, x_h·y_p (3), (o_p − o_h)·x_h, ·y_h (2) |
//! | cylindrical (UPU) | housing → piston | z_h·x_p, z_h·y_p (2), (o_p − o_h)·x_h, ·y_h (2) |
//! | spherical (UPS) | piston → table | o_p − (r + A a_i) (3) |
//! | universal (UPU) | piston → table | o_p − (r + A a_i) (3), (A c_i) · x_p (1) |
//!
//! 12 rows per leg (4 + 5 + 3 or 4 + 4 + 4): 72 for n = 6. The velocity constraint matrix G
//! (φ̇ = G v) and the velocity-product term γ = Ġ v are obtained from φ by forward-mode AD
//! along the rigid motions x_c(t) = x_c + t v, A(t) = exp(t ω̃) A (which have zero
//! accelerations): G column by column with dual numbers, γ = φ̈ with hyper-dual numbers.
//!
//! # Equations
//!
//! Newton–Euler per body: m ẍ_c = m g + F_a + (Gᵀλ)_trans, I^R ω̇ + ω × I^R ω = τ_a + (Gᵀλ)_rot,
//! with the leg force F_i acting along u_i on the piston (at S_i) and −u_i on the housing (at
//! B_i); with G v̇ = −γ this is the KKT system
//!
//! [M  −Gᵀ; G  0] [v̇; λ] = [f; −γ],
//!
//! solved by LU. A consistent state is built from the table pose and velocity: positions from
//! the joint geometry, leg velocities from G_legs v_legs = −G_table v_table (square, 12n × 12n).

use crate::config::LegType;
use crate::error::{Error, Result};
use crate::geometry::{c, rotation, skew};
use crate::kinematics::LegVector;
use crate::platform::{Body, Platform};
use nalgebra::{DMatrix, DVector, Matrix3, RealField, Vector3, Vector6};
use num_dual::{Dual64, HyperDual64};

/// |axis × leg| below which a universal joint counts as locked.
const MIN_JOINT_SINE: f64 = 1e-6;

/// Index of the housing of leg i among the bodies.
pub fn housing_index(i: usize) -> usize {
    1 + 2 * i
}

/// Index of the piston of leg i among the bodies.
pub fn piston_index(i: usize) -> usize {
    2 + 2 * i
}

/// Position, orientation, velocity and mass properties of one body, all in R.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Origin of the body frame (its joint point): P0, B_i or S_i (m).
    pub origin: Vector3<f64>,
    /// A^{R,body}: columns are the body axes in R.
    pub rotation: Matrix3<f64>,
    /// Centre of mass (m).
    pub com: Vector3<f64>,
    /// Velocity of the centre of mass (m/s).
    pub com_velocity: Vector3<f64>,
    /// Angular velocity (rad/s).
    pub omega: Vector3<f64>,
    /// Mass (kg).
    pub mass: f64,
    /// Inertia about the centre of mass, in R (kg m²).
    pub inertia: Matrix3<f64>,
    /// Centre of mass in the body frame (m).
    com_local: Vector3<f64>,
}

impl BodyState {
    fn new(body: &Body, origin: Vector3<f64>, rotation: Matrix3<f64>) -> BodyState {
        BodyState {
            origin,
            rotation,
            com: origin + rotation * body.com,
            com_velocity: Vector3::zeros(),
            omega: Vector3::zeros(),
            mass: body.mass,
            inertia: rotation * body.inertia * rotation.transpose(),
            com_local: body.com,
        }
    }

    /// Kinetic energy ½ m |ẋ_c|² + ½ ωᵀ I ω (J).
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.mass * self.com_velocity.norm_squared() + 0.5 * self.omega.dot(&(self.inertia * self.omega))
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum JointKind {
    BaseUniversal,
    Prismatic,
    Cylindrical,
    Spherical,
    TableUniversal,
}

impl JointKind {
    fn rows(self) -> usize {
        match self {
            JointKind::BaseUniversal | JointKind::Cylindrical | JointKind::TableUniversal => 4,
            JointKind::Prismatic => 5,
            JointKind::Spherical => 3,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Joint {
    kind: JointKind,
    leg: usize,
    /// None: the ground.
    parent: Option<usize>,
    child: usize,
    /// First constraint row.
    row: usize,
}

fn joints(platform: &Platform) -> Vec<Joint> {
    let mut out = Vec::with_capacity(3 * platform.n);
    let mut row = 0;
    let (middle, top) = match platform.leg_type {
        LegType::Ups => (JointKind::Prismatic, JointKind::Spherical),
        LegType::Upu => (JointKind::Cylindrical, JointKind::TableUniversal),
    };
    for i in 0..platform.n {
        for (kind, parent, child) in
            [(JointKind::BaseUniversal, None, housing_index(i)), (middle, Some(housing_index(i)), piston_index(i)), (top, Some(piston_index(i)), 0)]
        {
            out.push(Joint { kind, leg: i, parent, child, row });
            row += kind.rows();
        }
    }
    out
}

/// A body pose in a scalar type that may carry derivatives.
struct Pose<T: RealField + Copy> {
    origin: Vector3<T>,
    rotation: Matrix3<T>,
}

/// The pose of `b` after the rigid motion (v, ω) for the time t:
/// x_c + t v, (I + t ω̃ + t² ω̃²/2) A; exact up to second order in t, which is all that dual and
/// hyper-dual numbers see.
fn moved<T: RealField + Copy>(b: &BodyState, v: &Vector3<T>, w: &Vector3<T>, t: T) -> Pose<T> {
    let wx = skew(w);
    let rot = (Matrix3::identity() + wx * t + wx * wx * (t * t * c::<T>(0.5))) * b.rotation.map(c::<T>);
    let com = b.com.map(c::<T>) + v * t;
    Pose { origin: com - rot * b.com_local.map(c::<T>), rotation: rot }
}

fn ground<T: RealField + Copy>() -> Pose<T> {
    Pose { origin: Vector3::zeros(), rotation: Matrix3::identity() }
}

/// φ of one joint; returns the rows in the first `kind.rows()` entries.
fn residual<T: RealField + Copy>(platform: &Platform, j: &Joint, parent: &Pose<T>, child: &Pose<T>) -> [T; 5] {
    let i = j.leg;
    let mut r = [T::zero(); 5];
    let col = |p: &Pose<T>, k: usize| p.rotation.column(k).into_owned();
    match j.kind {
        JointKind::BaseUniversal => {
            let d = child.origin - platform.base_joints[i].map(c::<T>);
            r[..3].copy_from_slice(d.as_slice());
            r[3] = platform.base_axes[i].map(c::<T>).dot(&col(child, 0));
        }
        JointKind::Prismatic => {
            let (h, p) = (parent, child);
            r[0] = col(h, 1).dot(&col(p, 2));
            r[1] = col(h, 2).dot(&col(p, 0));
            r[2] = col(h, 0).dot(&col(p, 1));
            let d = p.origin - h.origin;
            r[3] = d.dot(&col(h, 0));
            r[4] = d.dot(&col(h, 1));
        }
        JointKind::Cylindrical => {
            let (h, p) = (parent, child);
            r[0] = col(h, 2).dot(&col(p, 0));
            r[1] = col(h, 2).dot(&col(p, 1));
            let d = p.origin - h.origin;
            r[2] = d.dot(&col(h, 0));
            r[3] = d.dot(&col(h, 1));
        }
        JointKind::Spherical | JointKind::TableUniversal => {
            let (p, t) = (parent, child);
            let d = p.origin - (t.origin + t.rotation * platform.table_joints[i].map(c::<T>));
            r[..3].copy_from_slice(d.as_slice());
            if j.kind == JointKind::TableUniversal {
                r[3] = (t.rotation * platform.table_axes[i].map(c::<T>)).dot(&col(p, 0));
            }
        }
    }
    r
}

/// A consistent configuration of all bodies: positions and orientations from the table pose
/// through the joint geometry, velocities from the velocity constraints.
#[derive(Debug, Clone)]
pub struct Assembly {
    /// Number of legs n.
    pub n: usize,
    /// 1 + 2n bodies: table, then housing and piston of each leg.
    pub bodies: Vec<BodyState>,
    /// Largest |φ| of the position constraints at the assembled configuration (m or 1).
    pub position_residual: f64,
    /// Largest |G v| of the velocity constraints at the assembled velocities.
    pub velocity_residual: f64,
    joints: Vec<Joint>,
    /// G (12n × 6(1 + 2n)).
    g: DMatrix<f64>,
}

impl Assembly {
    /// Kinetic energy of all bodies (J).
    pub fn kinetic_energy(&self) -> f64 {
        self.bodies.iter().map(BodyState::kinetic_energy).sum()
    }

    /// Gravitational potential energy Σ m g z_c relative to the base plane z = 0 (J).
    pub fn potential_energy(&self, gravity: f64) -> f64 {
        self.bodies.iter().map(|b| b.mass * gravity * b.com.z).sum()
    }

    /// Number of coordinates 6 (1 + 2n) and of constraints 12 n.
    pub fn sizes(&self) -> (usize, usize) {
        (self.g.ncols(), self.g.nrows())
    }
}

fn frame_from(axis: &Vector3<f64>, u: &Vector3<f64>, leg: usize, which: &str) -> Result<Matrix3<f64>> {
    let x = axis.cross(u);
    let s = x.norm();
    if !(s > MIN_JOINT_SINE) {
        return Err(Error::Pose(format!("leg {leg}: the {which} universal joint is in gimbal lock (sine {s:.3e})")));
    }
    let x = x / s;
    Ok(Matrix3::from_columns(&[x, u.cross(&x), *u]))
}

/// Positions of all bodies at the table pose p0 (velocities zero).
fn place_bodies(platform: &Platform, p0: &Vector6<f64>) -> Result<Vec<BodyState>> {
    let r = Vector3::new(p0[0], p0[1], p0[2]);
    let a = rotation(p0[3], p0[4], p0[5]);
    let mut bodies = vec![BodyState::new(&platform.table, r, a)];
    for i in 0..platform.n {
        let s = r + a * platform.table_joints[i];
        let l = s - platform.base_joints[i];
        let len = l.norm();
        if !(len > 1e-12) {
            return Err(Error::Pose(format!("leg {i} has zero length: base and table joints coincide")));
        }
        let u = l / len;
        let housing = frame_from(&platform.base_axes[i], &u, i, "base")?;
        let piston = match platform.leg_type {
            LegType::Ups => housing,
            LegType::Upu => frame_from(&(a * platform.table_axes[i]), &u, i, "table")?,
        };
        bodies.push(BodyState::new(&platform.housings[i], platform.base_joints[i], housing));
        bodies.push(BodyState::new(&platform.pistons[i], s, piston));
    }
    Ok(bodies)
}

fn pose_of<T: RealField + Copy>(bodies: &[BodyState], b: Option<usize>, moving: Option<(usize, &Vector3<T>, &Vector3<T>)>, t: T) -> Pose<T> {
    match b {
        None => ground(),
        Some(k) => {
            let zero = Vector3::zeros();
            let (v, w) = match moving {
                Some((m, v, w)) if m == k => (*v, *w),
                _ => (zero, zero),
            };
            moved(&bodies[k], &v, &w, t)
        }
    }
}

/// G: ∂φ/∂(ẋ_c, ω) column by column with dual numbers.
fn constraint_jacobian(platform: &Platform, bodies: &[BodyState], joints: &[Joint]) -> DMatrix<f64> {
    let rows: usize = joints.iter().map(|j| j.kind.rows()).sum();
    let mut g = DMatrix::zeros(rows, 6 * bodies.len());
    let t = Dual64::new(0.0, 1.0);
    for j in joints {
        for b in [j.parent, Some(j.child)].into_iter().flatten() {
            for k in 0..6 {
                let mut v = Vector3::<Dual64>::zeros();
                let mut w = Vector3::<Dual64>::zeros();
                if k < 3 {
                    v[k] = Dual64::from_re(1.0);
                } else {
                    w[k - 3] = Dual64::from_re(1.0);
                }
                let mv = Some((b, &v, &w));
                let parent = pose_of(bodies, j.parent, mv, t);
                let child = pose_of(bodies, Some(j.child), mv, t);
                let r = residual(platform, j, &parent, &child);
                for (q, rq) in r.iter().take(j.kind.rows()).enumerate() {
                    g[(j.row + q, 6 * b + k)] = rq.eps;
                }
            }
        }
    }
    g
}

/// γ = Ġ v = φ̈ along the rigid motions of all bodies (zero accelerations), by hyper-duals.
fn velocity_product(platform: &Platform, bodies: &[BodyState], joints: &[Joint], rows: usize) -> DVector<f64> {
    let mut gamma = DVector::zeros(rows);
    let t = HyperDual64::new(0.0, 1.0, 1.0, 0.0);
    let conv = |x: &Vector3<f64>| x.map(HyperDual64::from_re);
    let pose = |b: Option<usize>| match b {
        None => ground(),
        Some(k) => moved(&bodies[k], &conv(&bodies[k].com_velocity), &conv(&bodies[k].omega), t),
    };
    for j in joints {
        let r = residual(platform, j, &pose(j.parent), &pose(Some(j.child)));
        for (q, rq) in r.iter().take(j.kind.rows()).enumerate() {
            gamma[j.row + q] = rq.eps1eps2;
        }
    }
    gamma
}

fn position_residual(platform: &Platform, bodies: &[BodyState], joints: &[Joint]) -> f64 {
    let mut worst = 0.0f64;
    for j in joints {
        let r = residual::<f64>(platform, j, &pose_of(bodies, j.parent, None, 0.0), &pose_of(bodies, Some(j.child), None, 0.0));
        for rq in r.iter().take(j.kind.rows()) {
            worst = worst.max(rq.abs());
        }
    }
    worst
}

/// Builds the consistent configuration at table pose p0 and velocity v0 = (ṙ in R, ω in L0).
pub fn assemble(platform: &Platform, p0: &Vector6<f64>, v0: &Vector6<f64>) -> Result<Assembly> {
    crate::geometry::check_pose_values("p0", p0)?;
    crate::geometry::check_velocity_values("v0", v0)?;
    let mut bodies = place_bodies(platform, p0)?;
    let joints = joints(platform);
    let position_residual = position_residual(platform, &bodies, &joints);
    let g = constraint_jacobian(platform, &bodies, &joints);
    let rows = g.nrows();
    // table velocity prescribed
    let a = bodies[0].rotation;
    let w = a * Vector3::new(v0[3], v0[4], v0[5]);
    let rdot = Vector3::new(v0[0], v0[1], v0[2]);
    bodies[0].com_velocity = rdot + w.cross(&(bodies[0].com - bodies[0].origin));
    bodies[0].omega = w;
    let mut v_table = DVector::zeros(6);
    v_table.rows_mut(0, 3).copy_from(&bodies[0].com_velocity);
    v_table.rows_mut(3, 3).copy_from(&w);
    let g_table = g.columns(0, 6);
    let g_legs = g.columns(6, g.ncols() - 6).into_owned();
    let rhs = -(g_table * &v_table);
    let v_legs = g_legs.lu().solve(&rhs).ok_or_else(|| {
        Error::Mechanics(format!("NM-DAE: the leg velocity constraints are singular at p0 = {:?} (a leg is at a singular configuration)", p0.as_slice()))
    })?;
    for (k, b) in bodies.iter_mut().enumerate().skip(1) {
        let o = 6 * (k - 1);
        b.com_velocity = Vector3::new(v_legs[o], v_legs[o + 1], v_legs[o + 2]);
        b.omega = Vector3::new(v_legs[o + 3], v_legs[o + 4], v_legs[o + 5]);
    }
    let mut v = DVector::zeros(g.ncols());
    for (k, b) in bodies.iter().enumerate() {
        v.rows_mut(6 * k, 3).copy_from(&b.com_velocity);
        v.rows_mut(6 * k + 3, 3).copy_from(&b.omega);
    }
    let velocity_residual = (&g * &v).amax();
    debug_assert_eq!(rows, 12 * platform.n);
    Ok(Assembly { n: platform.n, bodies, position_residual, velocity_residual, joints, g })
}

/// Force and moment a joint exerts on its distal body, in R.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLoad {
    /// Force on the distal body (N).
    pub force: Vector3<f64>,
    /// Moment on the distal body about the joint centre (N m).
    pub moment: Vector3<f64>,
}

/// The loads of the three joints of one leg, each on its distal body (base → table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegLoads {
    /// Universal joint at B_i, on the housing; moment about B_i.
    pub base: JointLoad,
    /// Prismatic (UPS) or cylindrical (UPU) joint, on the piston; moment about S_i. The
    /// actuator force along the leg is not part of it.
    pub middle: JointLoad,
    /// Spherical (UPS) or universal (UPU) joint at S_i, on the table; moment about S_i.
    pub top: JointLoad,
}

/// Result of one NM-DAE evaluation.
#[derive(Debug, Clone)]
pub struct DaeSolution {
    /// Table acceleration v̇0 = (r̈ of P0 in R, ω̇ in L0).
    pub v0_dot: Vector6<f64>,
    /// Per body: (ẍ_c, ω̇), both in R.
    pub body_accelerations: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Joint loads per leg.
    pub joint_loads: Vec<LegLoads>,
    /// Lagrange multipliers λ (12n): Gᵀλ are the constraint forces on the bodies.
    pub multipliers: DVector<f64>,
    /// Largest |G v̇ + γ| of the solution (acceleration constraints).
    pub acceleration_residual: f64,
    /// The configuration it was solved at.
    pub assembly: Assembly,
}

fn check_forces(platform: &Platform, leg_forces: &[f64]) -> Result<()> {
    if leg_forces.len() != platform.n {
        return Err(Error::Argument(format!("leg_forces has {} entries, the platform has {} legs", leg_forces.len(), platform.n)));
    }
    super::check_leg_forces(platform, leg_forces)
}

/// Mass matrix diag(m I, I^R) and forces (m g + F_a, τ_a − ω × I ω) of every body.
fn newton_euler(platform: &Platform, asm: &Assembly, leg_forces: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let nb = asm.bodies.len();
    let mut m = DMatrix::zeros(6 * nb, 6 * nb);
    let mut f = DVector::zeros(6 * nb);
    let g = Vector3::new(0.0, 0.0, -platform.gravity);
    for (k, b) in asm.bodies.iter().enumerate() {
        for d in 0..3 {
            m[(6 * k + d, 6 * k + d)] = b.mass;
        }
        m.view_mut((6 * k + 3, 6 * k + 3), (3, 3)).copy_from(&b.inertia);
        f.rows_mut(6 * k, 3).copy_from(&(g * b.mass));
        f.rows_mut(6 * k + 3, 3).copy_from(&(-b.omega.cross(&(b.inertia * b.omega))));
    }
    for (i, &fi) in leg_forces.iter().enumerate() {
        let (h, p) = (&asm.bodies[housing_index(i)], &asm.bodies[piston_index(i)]);
        let u = (p.origin - h.origin).normalize();
        let on_piston = u * fi;
        let mut add = |k: usize, b: &BodyState, force: Vector3<f64>| {
            let tau = (b.origin - b.com).cross(&force);
            for d in 0..3 {
                f[6 * k + d] += force[d];
                f[6 * k + 3 + d] += tau[d];
            }
        };
        add(piston_index(i), p, on_piston);
        add(housing_index(i), h, -on_piston);
    }
    (m, f)
}

/// NM-DAE forward dynamics at table pose p0 and velocity v0 with leg forces F (N, one per
/// leg): the table acceleration in the convention of v0, every body's acceleration and the
/// joint loads.
pub fn forward_dynamics(platform: &Platform, p0: &Vector6<f64>, v0: &Vector6<f64>, leg_forces: &[f64]) -> Result<DaeSolution> {
    check_forces(platform, leg_forces)?;
    let asm = assemble(platform, p0, v0)?;
    let (m, f) = newton_euler(platform, &asm, leg_forces);
    let rows = asm.g.nrows();
    let gamma = velocity_product(platform, &asm.bodies, &asm.joints, rows);
    let nc = asm.g.ncols();
    let size = nc + rows;
    let mut kkt = DMatrix::zeros(size, size);
    kkt.view_mut((0, 0), (nc, nc)).copy_from(&m);
    kkt.view_mut((0, nc), (nc, rows)).copy_from(&(-asm.g.transpose()));
    kkt.view_mut((nc, 0), (rows, nc)).copy_from(&asm.g);
    let mut rhs = DVector::zeros(size);
    rhs.rows_mut(0, nc).copy_from(&f);
    rhs.rows_mut(nc, rows).copy_from(&(-&gamma));
    let sol = kkt.full_piv_lu().solve(&rhs).ok_or_else(|| Error::Mechanics(format!("NM-DAE: the KKT matrix is singular at p0 = {:?}", p0.as_slice())))?;
    let vdot = sol.rows(0, nc).into_owned();
    let lambda = sol.rows(nc, rows).into_owned();
    let acceleration_residual = (&asm.g * &vdot + &gamma).amax();
    let body_accelerations: Vec<_> = (0..asm.bodies.len())
        .map(|k| (Vector3::new(vdot[6 * k], vdot[6 * k + 1], vdot[6 * k + 2]), Vector3::new(vdot[6 * k + 3], vdot[6 * k + 4], vdot[6 * k + 5])))
        .collect();
    // table: r̈_P0 = ẍ_c − α × ρ − ω × (ω × ρ), ω̇ in L0 = Aᵀ α
    let t = &asm.bodies[0];
    let rho = t.com - t.origin;
    let (acc, alpha) = body_accelerations[0];
    let r_dd = acc - alpha.cross(&rho) - t.omega.cross(&t.omega.cross(&rho));
    let w_dot = t.rotation.tr_mul(&alpha);
    let v0_dot = Vector6::new(r_dd.x, r_dd.y, r_dd.z, w_dot.x, w_dot.y, w_dot.z);
    let joint_loads = joint_loads(&asm, &lambda);
    Ok(DaeSolution { v0_dot, body_accelerations, joint_loads, multipliers: lambda, acceleration_residual, assembly: asm })
}

fn joint_loads(asm: &Assembly, lambda: &DVector<f64>) -> Vec<LegLoads> {
    let load = |j: &Joint, centre: Vector3<f64>| {
        let k = j.child;
        let rows = j.kind.rows();
        let block = asm.g.view((j.row, 6 * k), (rows, 6));
        let gen = block.transpose() * lambda.rows(j.row, rows);
        let force = Vector3::new(gen[0], gen[1], gen[2]);
        let tau_c = Vector3::new(gen[3], gen[4], gen[5]);
        JointLoad { force, moment: tau_c + (asm.bodies[k].com - centre).cross(&force) }
    };
    (0..asm.n)
        .map(|i| {
            let b = asm.bodies[housing_index(i)].origin;
            let s = asm.bodies[piston_index(i)].origin;
            let js = &asm.joints[3 * i..3 * i + 3];
            LegLoads { base: load(&js[0], b), middle: load(&js[1], s), top: load(&js[2], s) }
        })
        .collect()
}

/// Joint loads per leg at (p0, v0) with leg forces F (N): [`forward_dynamics`]'s loads.
pub fn joint_forces(platform: &Platform, p0: &Vector6<f64>, v0: &Vector6<f64>, leg_forces: &[f64]) -> Result<Vec<LegLoads>> {
    Ok(forward_dynamics(platform, p0, v0, leg_forces)?.joint_loads)
}

/// Leg forces (N) that hold p0 at rest against gravity, from the full-coordinate equations:
/// with v = 0 and v̇ = 0, 0 = f_g + Gᵀλ + B F. The leg rows give λ = −G_legs⁻ᵀ (f_g,legs + B F);
/// the table rows then give H F = w with H = G_tableᵀ G_legs⁻ᵀ B, which is solved exactly
/// for n = 6 and in the least-norm sense for n > 6.
pub fn static_leg_forces(platform: &Platform, p0: &Vector6<f64>) -> Result<LegVector<f64>> {
    let n = platform.n;
    let asm = assemble(platform, p0, &Vector6::zeros())?;
    let (_, f_g) = newton_euler(platform, &asm, &vec![0.0; n]);
    let nc = asm.g.ncols();
    // B: generalised forces of unit leg forces
    let mut bmat = DMatrix::zeros(nc, n);
    for i in 0..n {
        let mut unit = vec![0.0; n];
        unit[i] = 1.0;
        let (_, fi) = newton_euler(platform, &asm, &unit);
        bmat.set_column(i, &(fi - &f_g));
    }
    let g_table = asm.g.columns(0, 6).into_owned();
    let g_legs_t = asm.g.columns(6, nc - 6).transpose();
    let mut rhs = DMatrix::zeros(nc - 6, n + 1);
    rhs.view_mut((0, 0), (nc - 6, n)).copy_from(&bmat.rows(6, nc - 6));
    rhs.set_column(n, &f_g.rows(6, nc - 6));
    let y = g_legs_t.lu().solve(&rhs).ok_or_else(|| Error::Mechanics(format!("NM-DAE statics: singular leg constraints at p0 = {:?}", p0.as_slice())))?;
    let h = g_table.transpose() * y.columns(0, n);
    let w = f_g.rows(0, 6) - g_table.transpose() * y.column(n);
    let hht = &h * h.transpose();
    let z = hht.lu().solve(&w).ok_or_else(|| Error::Mechanics(format!("NM-DAE statics: the legs cannot hold p0 = {:?} (singular pose)", p0.as_slice())))?;
    let f = h.transpose() * z;
    let mut out = LegVector::zeros();
    for i in 0..n {
        out[i] = f[i];
    }
    Ok(out)
}
