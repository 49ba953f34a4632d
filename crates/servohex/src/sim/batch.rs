//! Many runs in parallel (rayon): parameter studies, controller comparisons.

use super::run::RunResult;
use rayon::prelude::*;

/// Runs `job(k)` for k = 0..count on all cores and returns the results in order of k.
/// Each job builds its own plant, controller and signal, so runs share nothing mutable.
pub fn simulate_many<F>(count: usize, job: F) -> Vec<RunResult>
where
    F: Fn(usize) -> RunResult + Sync + Send,
{
    (0..count).into_par_iter().map(job).collect()
}
