//! Measures of a recorded run, the one place where they are computed (the Python package
//! reads them through the bindings):
//! - [`mod@quality`]: Hahn's quality indices q_x and q_ẍ (Hahn eq. 25a, Hahn eq. 25b) over a time window,
//!   the per-DOF errors they sum, the [`decoupling`] of the uncommanded DOFs and the supply
//!   consumption;
//! - [`mod@step_info`]: the characteristics of a sampled step response, named and defined as
//!   python-control's `step_info`;
//! - [`step`]: a run's response to a step command (Nanua's experiment): `step_info` of the
//!   response, the reach times against the final value and the command, cross-coupling.
//!
//! Every input is checked where it enters ([`samples`]); sums over samples are pairwise
//! ([`sums`]), equal to numpy's `np.sum` bit for bit.

pub mod decoupling;
pub mod quality;
pub mod samples;
pub mod step;
pub mod step_info;
pub mod sums;

pub use decoupling::{Decoupling, Uncommanded, UNCOMMANDED_TOLERANCE};
pub use quality::{quality, window, DofErrors, Quality};
pub use samples::{check_length, Samples, MAX_SAMPLES};
pub use step::{step_metrics, StepCommand, StepMetrics};
pub use step_info::{step_info, StepInfo, StepInfoOptions};
