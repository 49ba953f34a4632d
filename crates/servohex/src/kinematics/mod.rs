//! Kinematics of the platform (Hahn Comment 1: Hahn eq. 3a, Hahn eq. 3b, Hahn eq. 3c,
//! Hahn eq. 3d; Nanua appendix A).
//!
//! - [`inverse`]: z = t_t(p0), leg vectors and unit vectors, J_t6 with ż = J_t6 v0, J̇_t6 v0;
//! - [`leg`]: orientation and angular velocity of the housing and the piston of each leg
//!   (universal joint at the base; spherical or universal joint at the table);
//! - [`forward`]: p0 = t_t^{-1}(z) by damped Newton (Hahn eq. 3b);
//! - [`workspace`]: stroke limits, Jacobian conditioning, trajectory checks.
//!
//! Leg arrays have capacity [`crate::geometry::MAX_LEGS`]; only the first `platform.n` entries are used,
//! the rest are zero, so that n = 6, 7 and 8 share one allocation-free code path.

pub mod forward;
pub mod inverse;
pub mod leg;
pub mod workspace;

pub use forward::{forward_kinematics, FkOptions, FkSolution};
pub use inverse::{inverse_kinematics, jacobian, jacobian_dot_v, leg_geometry, set_jacobian_row, InverseKinematics, LegGeometry};
pub use leg::{leg_frames, leg_jacobians, LegFrames, LegJacobians};
pub use workspace::{check_pose, check_trajectory, jacobian_condition, PoseReport, StrokeViolation};

use nalgebra::{SMatrix, SVector};

/// One value per leg (entries ≥ n are zero).
pub type LegVector<T> = SVector<T, { crate::geometry::MAX_LEGS }>;
/// One row per leg and one column per table DOF (rows ≥ n are zero).
pub type LegMatrix<T> = SMatrix<T, { crate::geometry::MAX_LEGS }, 6>;
