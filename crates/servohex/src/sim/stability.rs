//! RK4's stability for the plant a run starts from.
//!
//! Fixed-step RK4 advances a mode ẋ = λ x by the factor R(hλ) per step,
//! R(z) = 1 + z + z²/2 + z³/6 + z⁴/24, where the plant advances it by e^{hλ}. A decaying mode
//! with |R(hλ)| > 1 grows instead (on the negative real axis beyond h|λ| = 2.785). A run with
//! such a mode need not blow up: where a nonlinearity bounds the mode it chatters, and the run
//! ends as if nothing were wrong. The friction at rest is that case on the pneumatic facility:
//! within ±v_ε the smoothed Stribeck law has the slope d_k + F_S/v_ε, the plant's fastest mode
//! (−5257 1/s on `hahn-map`). At twice the preset's Coulomb force RK4 × 2 gave FL-RMNP a q_x of
//! 98.7 on the earthquake against 165.8 at × 4 and × 8, and at three times RK4 × 4 gave it 85.0
//! against 103.3 at × 8 (`docs/performance.md`), with no error; × 6, the fewest substeps this
//! check accepts there, gives 103.4.
//!
//! So before the first sample the loop takes A = ∂f/∂x at the start state (forward-mode AD,
//! [`crate::linear`]) on both branches of a centred spool (the second branch only along the
//! directions that move a spool, [`Plant::spool_directions`]: elsewhere the branches agree),
//! splits it into the blocks of states that drive each other (its strongly connected
//! components: ordered by them A is block triangular, so its eigenvalues are the blocks'; a valve
//! drives its chambers but nothing drives it back, a temperature at rest drives nothing), balances
//! each block (diagonal scaling by powers of two, as LAPACK's `gebal`: the states mix pascals and
//! metres), finds its eigenvalues (real Schur form) and refuses the run when a mode has
//! |R(hλ)| > max(1, e^{h Re λ}) at h = [`STEP_MARGIN`] T_s / substeps (a growing mode of the
//! plant itself, an unstable open loop, is the physics, not the integrator; the margin covers
//! the modes' drift as the plant moves away from the start). The error
//! ([`Error::UnstableStep`]) gives the mode and the fewest substeps that keep every mode inside.
//! A config with `simulation.step_check = "raise"` ([`StepCheck::Raise`]; the pneumatic presets)
//! takes those instead of refusing, so that a friction estimate moved up its range gets the
//! step it needs; the result records the count ([`crate::sim::RunResult::substeps`]).
//!
//! What it does not see: modes that appear later in the run (an end stop's contact, a chamber
//! near a line pressure, where the adaptive Dormand–Prince is the safe choice); the modes of a
//! plant without forward-mode derivatives ([`Plant::has_derivatives`], the actuator bench, whose
//! default step has its own bound); Dormand–Prince, which controls its own step.

use super::run::{StepCheck, MAX_SUBSTEPS};
use crate::actuator::{CommandKind, SpoolSide};
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::linear::plant::rate_columns;
use crate::plant::{Plant, State, MAX_STATES};
use nalgebra::{Complex, DMatrix, Schur};

/// Iteration cap of the real Schur decomposition (per eigenvalue, as LAPACK's `hseqr`).
const SCHUR_ITERATIONS_PER_STATE: usize = 30;
/// Sweeps of the balancing (each halves or doubles a scale at most once per state).
const BALANCE_SWEEPS: usize = 64;
/// Largest factor the balancing scales a state by (2^512).
const SCALE_LIMIT: f64 = 1.340_780_792_994_259_7e154;
/// The real root of |R(z)| = 1 on the negative axis: RK4 is stable for a real mode λ < 0 while
/// h |λ| ≤ this.
pub const RK4_REAL_AXIS_LIMIT: f64 = 2.785_293_563_405_282;
/// Relative slack of the test |R(hλ)| ≤ max(1, e^{h Re λ}): round-off of the eigenvalues.
const SLACK: f64 = 1e-9;

/// RK4's amplification |R(z)| of one step.
pub fn rk4_amplification(z: Complex<f64>) -> f64 {
    let one = Complex::new(1.0, 0.0);
    (one + z * (one + z * (one / 2.0 + z * (one / 6.0 + z / 24.0)))).norm()
}

/// The step is checked as if this much longer: the modes are those of the start, and the plant
/// moves. Over the paths of Hahn's six inputs on `hahn-map` (the linearisation at 20 poses of
/// each) the fastest mode is at most 1.9 % faster than at the start (`docs/performance.md`).
pub const STEP_MARGIN: f64 = 1.05;

/// Whether RK4 at step `h` (times [`STEP_MARGIN`]) grows the mode λ where the plant does not.
pub fn grows(lambda: Complex<f64>, h: f64) -> bool {
    let h = h * STEP_MARGIN;
    rk4_amplification(lambda * h) > (h * lambda.re).exp().max(1.0) * (1.0 + SLACK)
}

/// The eigenvalues of A = ∂f/∂x of `plant` at (x, u) on both branches of a centred spool (1/s,
/// complex pairs both listed): all n of the first branch, then those of the second branch's
/// diagonal blocks ([`blocks`]) that differ from the first's. An error when A has a non-finite
/// entry or a block's Schur form does not converge (neither seen on the presets). The second
/// branch's A is the first's with the columns of [`Plant::spool_directions`] taken again (all of
/// them where the plant does not say).
pub fn modes(plant: &dyn Plant, x: &State, u: &LegVector<f64>) -> Result<Vec<Complex<f64>>> {
    let n = plant.n_states();
    let every: Vec<usize> = (0..n).collect();
    let mut extend = DMatrix::zeros(n, n);
    rate_columns(plant, x, u, SpoolSide::Extend, &every, &mut extend)?;
    let mut retract = extend.clone();
    rate_columns(plant, x, u, SpoolSide::Retract, &plant.spool_directions(x, u).unwrap_or(every), &mut retract)?;
    check_finite(plant, &extend)?;
    check_finite(plant, &retract)?;
    let first = blocks(&extend);
    let mut all = Vec::with_capacity(n);
    for b in &first {
        all.extend(eigenvalues(plant, b)?);
    }
    if retract != extend {
        for b in blocks(&retract) {
            if !first.contains(&b) {
                all.extend(eigenvalues(plant, &b)?);
            }
        }
    }
    Ok(all)
}

/// A diagonal block of A: the states of one strongly connected component and A on them.
#[derive(Debug, PartialEq)]
struct Block {
    states: Vec<usize>,
    a: DMatrix<f64>,
}

/// An error naming A's first non-finite entry, if it has one.
fn check_finite(plant: &dyn Plant, a: &DMatrix<f64>) -> Result<()> {
    let Some(k) = a.iter().position(|v| !v.is_finite()) else {
        return Ok(());
    };
    let (n, names) = (a.nrows(), plant.state_names());
    Err(Error::Argument(format!(
        "plant {}: the derivative of d/dt {} by {} is {} at the start, so RK4's stability cannot be checked; use the adaptive integrator (dopri5)",
        plant.name(),
        names[k % n],
        names[k / n],
        a[k]
    )))
}

/// A's diagonal blocks: state j drives state i where A_ij ≠ 0 (i ≠ j), and a block holds the
/// states that drive each other through such chains (a state in no cycle is a block of one).
/// Ordered by the blocks A is block triangular, so the blocks' eigenvalues are A's.
fn blocks(a: &DMatrix<f64>) -> Vec<Block> {
    const _: () = assert!(MAX_STATES <= 64, "the reach of a state is a 64-bit set");
    let n = a.nrows();
    debug_assert!(n <= MAX_STATES, "{n} states: a plant's state has at most {MAX_STATES}");
    // reach[i]: the states that state i drives, directly or through others (Warshall)
    let mut reach: Vec<u64> = (0..n).map(|i| (0..n).filter(|&j| j != i && a[(j, i)] != 0.0).fold(0, |r, j| r | 1 << j)).collect();
    for k in 0..n {
        for i in 0..n {
            if reach[i] >> k & 1 == 1 {
                reach[i] |= reach[k];
            }
        }
    }
    let mut placed = 0u64;
    let mut out = Vec::new();
    for i in 0..n {
        if placed >> i & 1 == 1 {
            continue;
        }
        let states: Vec<usize> = (0..n).filter(|&j| j == i || (reach[i] >> j & 1 == 1 && reach[j] >> i & 1 == 1)).collect();
        placed |= states.iter().fold(0, |m, &j| m | 1 << j);
        let a = DMatrix::from_fn(states.len(), states.len(), |r, c| a[(states[r], states[c])]);
        out.push(Block { states, a });
    }
    out
}

// the eigenvalues of one diagonal block, balanced first
fn eigenvalues(plant: &dyn Plant, block: &Block) -> Result<Vec<Complex<f64>>> {
    let m = block.states.len();
    if m == 1 {
        return Ok(vec![Complex::new(block.a[(0, 0)], 0.0)]);
    }
    let mut a = block.a.clone();
    balance(&mut a);
    let schur = Schur::try_new(a, f64::EPSILON, SCHUR_ITERATIONS_PER_STATE * m).ok_or_else(|| {
        Error::Argument(format!(
            "plant {}: the eigenvalues of its Jacobian at the start (the block of {} states from {}) did not converge in {} iterations, so RK4's stability cannot be checked; use the adaptive integrator (dopri5)",
            plant.name(),
            m,
            plant.state_names()[block.states[0]],
            SCHUR_ITERATIONS_PER_STATE * m
        ))
    })?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

/// Scales `a` to D⁻¹ A D (same eigenvalues) with D a diagonal of powers of two that bring each
/// state's row and column norms (off the diagonal) within a factor of two.
fn balance(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    for _ in 0..BALANCE_SWEEPS {
        let mut converged = true;
        for i in 0..n {
            let off = |v: f64, j: usize| if j == i { 0.0 } else { v.abs() };
            let c: f64 = a.column(i).iter().enumerate().map(|(j, v)| off(*v, j)).sum();
            let r: f64 = a.row(i).iter().enumerate().map(|(j, v)| off(*v, j)).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            // the scale stays within 2^±512, far from overflow and underflow of the entries
            let (mut f, mut cs) = (1.0, c);
            while cs < r / 2.0 && f < SCALE_LIMIT {
                (f, cs) = (f * 2.0, cs * 4.0);
            }
            while cs >= r * 2.0 && f > 1.0 / SCALE_LIMIT {
                (f, cs) = (f / 2.0, cs / 4.0);
            }
            if (c * f + r / f) < 0.95 * (c + r) {
                converged = false;
                a.column_mut(i).scale_mut(f);
                a.row_mut(i).scale_mut(1.0 / f);
            }
        }
        if converged {
            return;
        }
    }
}

/// The RK4 substeps per sample of `sample_time` a run takes from (x, u): `substeps` when they
/// keep every mode of `plant` there from growing where the plant's does not. Otherwise, with
/// [`StepCheck::Raise`], the fewest more that do; with [`StepCheck::Refuse`] (or when no count
/// up to [`MAX_SUBSTEPS`] does) [`Error::UnstableStep`], naming the mode, `substeps` and the
/// fewest that would. Plants without forward-mode derivatives are not checked (the module doc).
pub fn check_rk4(plant: &dyn Plant, x: &State, u: &LegVector<f64>, sample_time: f64, substeps: usize, rule: StepCheck) -> Result<usize> {
    if !plant.has_derivatives() {
        return Ok(substeps);
    }
    let modes = modes(plant, x, u)?;
    let h = sample_time / substeps as f64;
    let Some(worst) = modes.iter().copied().filter(|&l| grows(l, h)).max_by(|a, b| rk4_amplification(*a * h).total_cmp(&rk4_amplification(*b * h))) else {
        return Ok(substeps);
    };
    let least = (substeps + 1..=MAX_SUBSTEPS).find(|&n| !modes.iter().any(|&l| grows(l, sample_time / n as f64)));
    if let (StepCheck::Raise, Some(n)) = (rule, least) {
        return Ok(n);
    }
    let remedy = match least {
        Some(n) => format!("expected substeps >= {n} (h <= {:.4} ms), or the adaptive integrator (dopri5)", sample_time / n as f64 * 1e3),
        None => format!("no substeps up to {MAX_SUBSTEPS} keep it; use the adaptive integrator (dopri5)"),
    };
    let mode = if worst.im.abs() > 1e-9 * worst.norm() {
        format!("{:.0} ± {:.0}i 1/s ({:.1} Hz)", worst.re, worst.im.abs(), worst.im.abs() / std::f64::consts::TAU)
    } else {
        format!("{:.0} 1/s", worst.re)
    };
    let hint = if plant.command() == CommandKind::Voltage { " (at rest a pneumatic plant's fastest mode is its friction, slope d_k + F_S/v_ε)" } else { "" };
    let message = format!(
        "RK4 substeps = {substeps} (h = {:.4} ms) is unstable for the mode λ = {mode} of plant {} at the start{hint}: |R({STEP_MARGIN} hλ)| = {:.3} > 1 (the factor is a margin for the plant's motion), so the run would be wrong without failing; {remedy}",
        h * 1e3,
        plant.name(),
        rk4_amplification(worst * h * STEP_MARGIN)
    );
    Err(Error::UnstableStep { substeps, least, message })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_is_stable_up_to_its_real_axis_limit() {
        assert!((rk4_amplification(Complex::new(-RK4_REAL_AXIS_LIMIT, 0.0)) - 1.0).abs() < 1e-12);
        let m = STEP_MARGIN;
        assert!(!grows(Complex::new(-1.0, 0.0), 2.78 / m) && grows(Complex::new(-1.0, 0.0), 2.79 / m));
        // on the imaginary axis up to 2√2, where |R| = 1 again
        assert!(!grows(Complex::new(0.0, 1.0), 2.8 / m) && grows(Complex::new(0.0, 1.0), 2.9 / m));
        // a mode the plant grows is not the integrator's
        assert!(!grows(Complex::new(50.0, 0.0), 1e-3));
    }

    /// The second branch's A from the spool directions' columns alone is the whole second
    /// branch's A, on a spool state (LV, servovalve, proportional valve) and a spool that
    /// follows the command (TV), centred and open.
    #[test]
    fn the_spool_directions_carry_every_difference_of_the_branches() {
        use crate::actuator::HydraulicValveKind;
        use crate::config::Config;
        use crate::plant::build;
        use nalgebra::Vector6;
        for (preset, name, valve, spool_state) in [
            ("hahn-map", "NMNPLV", HydraulicValveKind::Servovalve, Some(4)),
            ("hahn-map", "NMNPTV", HydraulicValveKind::Servovalve, None),
            ("nanua-hydraulic", "NMHY", HydraulicValveKind::Servovalve, Some(2)),
            ("nanua-hydraulic", "NMHY", HydraulicValveKind::Proportional, Some(2)),
        ] {
            let cfg = Config::preset(preset).unwrap();
            let plant = build(&cfg, name, valve).unwrap();
            let (n, legs) = (plant.n_states(), plant.n_legs());
            let stride = (n - 12) / legs;
            let x0 = plant.equilibrium(&Vector6::from_column_slice(&cfg.geometry.home_pose)).unwrap();
            for opened in [0.0, 0.3] {
                // centred spools and commands, then every leg's spool state and command moved
                let (mut x, mut u) = (x0, LegVector::zeros());
                for i in 0..legs {
                    u[i] = opened * plant.full_command() * if i % 2 == 0 { 1.0 } else { -1.0 };
                    if let Some(j) = spool_state {
                        x[12 + i * stride + j] = if opened == 0.0 { 0.0 } else { 1e-5 * u[i].signum() };
                    }
                }
                let directions = plant.spool_directions(&x, &u).unwrap();
                let expected: Vec<usize> = spool_state.map(|j| (0..legs).map(|i| 12 + i * stride + j).collect()).unwrap_or_default();
                assert_eq!(directions, expected, "{name} {valve:?}");
                let every: Vec<usize> = (0..n).collect();
                let (mut extend, mut whole) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
                rate_columns(plant.as_ref(), &x, &u, SpoolSide::Extend, &every, &mut extend).unwrap();
                rate_columns(plant.as_ref(), &x, &u, SpoolSide::Retract, &every, &mut whole).unwrap();
                let mut by_columns = extend.clone();
                rate_columns(plant.as_ref(), &x, &u, SpoolSide::Retract, &directions, &mut by_columns).unwrap();
                assert_eq!(by_columns, whole, "{name} {valve:?} at {opened}");
                if opened == 0.0 && spool_state.is_some() {
                    assert_ne!(whole, extend, "{name} {valve:?}: the branches differ at a centred spool");
                }
            }
        }
    }

    // each of `p` within `tol` of its own one of `q` (nearest first), as many of both
    fn assert_same_spectrum(p: &[Complex<f64>], q: &[Complex<f64>], tol: f64, what: &str) {
        assert_eq!(p.len(), q.len(), "{what}");
        let mut left = q.to_vec();
        for l in p {
            let (k, d) = left.iter().enumerate().map(|(k, m)| (k, (l - m).norm())).min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
            assert!(d < tol, "{what}: {l} is {d:e} from the nearest of {left:?}");
            left.swap_remove(k);
        }
    }

    #[test]
    fn a_block_triangular_matrix_splits_into_its_cycles() {
        // 0 ⇄ 3 and 2 ⇄ 4 are cycles, 0 drives 2, 1 drives 3 and is driven by nothing
        let a = DMatrix::from_row_slice(
            5,
            5,
            &[-1.0, 0.0, 0.0, 2.0, 0.0, 0.0, -7.0, 0.0, 0.0, 0.0, 3.0, 0.0, -2.0, 0.0, 1.0, -4.0, 5.0, 0.0, -3.0, 0.0, 0.0, 0.0, -6.0, 0.0, 0.5],
        );
        let b = blocks(&a);
        let states: Vec<&[usize]> = b.iter().map(|b| b.states.as_slice()).collect();
        assert_eq!(states, [&[0, 3][..], &[1], &[2, 4]]);
        assert_eq!(b[2].a, DMatrix::from_row_slice(2, 2, &[-2.0, 1.0, -6.0, 0.5]));
        let by_blocks: Vec<Complex<f64>> = b.iter().flat_map(|b| b.a.complex_eigenvalues().iter().copied().collect::<Vec<_>>()).collect();
        assert_same_spectrum(&by_blocks, a.complex_eigenvalues().as_slice(), 1e-12, "5 states");
    }

    /// The modes by blocks are the eigenvalues of the whole Jacobian (balanced, one Schur form),
    /// at rest and in motion away from the chambers' equilibrium, and the blocks are smaller.
    #[test]
    fn the_modes_by_blocks_are_the_eigenvalues_of_the_whole_jacobian() {
        use crate::actuator::HydraulicValveKind;
        use crate::config::Config;
        use crate::plant::build;
        use nalgebra::Vector6;
        for (preset, name) in [("hahn-map", "NMNPLV"), ("hahn-map", "NMNPTV"), ("nanua-hydraulic", "NMHY")] {
            let cfg = Config::preset(preset).unwrap();
            let plant = build(&cfg, name, HydraulicValveKind::Proportional).unwrap();
            let n = plant.n_states();
            let rest = plant.equilibrium(&Vector6::from_column_slice(&cfg.geometry.home_pose)).unwrap();
            let mut moving = rest;
            for j in 0..n {
                moving[j] += if j < 6 {
                    0.01
                } else if j < 12 {
                    0.05
                } else {
                    0.02 * rest[j].abs().max(1e-3)
                } * if j % 3 == 0 { -1.0 } else { 1.0 };
            }
            let u = LegVector::from_fn(|i, _| if i < plant.n_legs() { 0.1 * plant.full_command() } else { 0.0 });
            for x in [rest, moving] {
                let every: Vec<usize> = (0..n).collect();
                let mut a = DMatrix::zeros(n, n);
                rate_columns(plant.as_ref(), &x, &u, SpoolSide::Extend, &every, &mut a).unwrap();
                let largest = blocks(&a).iter().map(|b| b.states.len()).max().unwrap();
                assert!(largest < n, "{name}: one block of {largest} states");
                let mut whole = a.clone();
                balance(&mut whole);
                let whole = whole.complex_eigenvalues();
                let scale = whole.iter().map(|l| l.norm()).fold(0.0, f64::max);
                assert_same_spectrum(
                    &modes(plant.as_ref(), &x, &u).unwrap()[..n],
                    whole.as_slice(),
                    1e-9 * scale,
                    &format!("{name}, largest block {largest} of {n}"),
                );
            }
        }
    }

    #[test]
    fn balancing_keeps_the_eigenvalues() {
        // states in pascals and metres: entries 12 orders apart
        let a = DMatrix::from_row_slice(3, 3, &[-2.0, 3.0e-6, 0.0, 1.0e6, -5.0, 4.0e5, 0.0, 2.0e-6, -9.0]);
        let mut b = a.clone();
        balance(&mut b);
        let ev = |m: DMatrix<f64>| {
            let mut v: Vec<f64> = m.complex_eigenvalues().iter().map(|c| c.re).collect();
            v.sort_by(f64::total_cmp);
            v
        };
        for (p, q) in ev(a.clone()).iter().zip(ev(b.clone())) {
            assert!((p - q).abs() < 1e-9 * p.abs().max(1.0), "{p} {q}");
        }
        assert!(b.amax() < 1e3, "{b}");
    }
}
