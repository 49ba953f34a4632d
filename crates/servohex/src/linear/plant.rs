//! The plant linearised by forward-mode AD: A = ∂f/∂x, B = ∂f/∂u, C = ∂h/∂x, D = ∂h/∂u at
//! (x_c, u_c), one `Dual64` evaluation of [`Plant::rhs_dual`] and [`Plant::outputs_dual`]
//! per state and per input (see the [module doc](super) for the kinks).

use super::channels::{flatten, output_channels, output_count, output_layout, Field};
use super::{Channel, LinearSystem, SpoolSlope};
use crate::actuator::SpoolSide;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::{DualState, Plant, State};
use nalgebra::{DMatrix, DVector, Vector6};
use num_dual::Dual64;

/// The derivatives of a plant at one point on one side of the spool kink, with the values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Jacobians {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    /// f(x_c, u_c).
    pub f: DVector<f64>,
    /// h(x_c, u_c), in the order of [`output_channels`].
    pub y: DVector<f64>,
}

impl Jacobians {
    /// The mean of the two one-sided derivatives (the values are the same).
    fn mean(&self, other: &Jacobians) -> Jacobians {
        let avg = |p: &DMatrix<f64>, q: &DMatrix<f64>| (p + q) * 0.5;
        Jacobians { a: avg(&self.a, &other.a), b: avg(&self.b, &other.b), c: avg(&self.c, &other.c), d: avg(&self.d, &other.d), ..self.clone() }
    }

    fn same_derivatives(&self, other: &Jacobians) -> bool {
        self.a == other.a && self.b == other.b && self.c == other.c && self.d == other.d
    }
}

/// A, B, C, D of `plant` at (x_c, u_c), the valve edges on `side` at a centred spool.
pub(crate) fn jacobians(plant: &dyn Plant, x_c: &State, u_c: &LegVector<f64>, side: SpoolSide) -> Result<Jacobians> {
    let (nx, nu) = (plant.n_states(), plant.n_legs());
    let ny = output_count(nu);
    let mut j = Jacobians {
        a: DMatrix::zeros(nx, nx),
        b: DMatrix::zeros(nx, nu),
        c: DMatrix::zeros(ny, nx),
        d: DMatrix::zeros(ny, nu),
        f: DVector::zeros(nx),
        y: DVector::zeros(ny),
    };
    columns(plant, x_c, u_c, side, 0..nx + nu, &mut j)?;
    Ok(j)
}

/// The columns `directions` (states 0..nx, then inputs) of `j` on `side`, with the values.
fn columns(plant: &dyn Plant, x_c: &State, u_c: &LegVector<f64>, side: SpoolSide, directions: impl Iterator<Item = usize>, j: &mut Jacobians) -> Result<()> {
    let (nx, nu) = (plant.n_states(), plant.n_legs());
    let mut dx = DualState::zeros();
    for k in directions {
        let (x, u) = seeded(x_c, u_c, nx, k);
        plant.rhs_dual(&x, &u, side, &mut dx)?;
        let y = flatten(&plant.outputs_dual(&x, &u)?, nu);
        let (rates, outputs) = if k < nx { (&mut j.a, &mut j.c) } else { (&mut j.b, &mut j.d) };
        let col = if k < nx { k } else { k - nx };
        for r in 0..nx {
            rates[(r, col)] = dx[r].eps;
        }
        for (r, v) in y.iter().enumerate() {
            outputs[(r, col)] = v.eps;
        }
        j.f = DVector::from_fn(nx, |r, _| dx[r].re);
        j.y = DVector::from_iterator(y.len(), y.iter().map(|v| v.re));
    }
    check_finite(plant, j)
}

// (x_c, u_c) as duals along direction k: states 0..nx, then inputs
fn seeded(x_c: &State, u_c: &LegVector<f64>, nx: usize, k: usize) -> (DualState, LegVector<Dual64>) {
    let seed = |value: f64, at: usize| Dual64::new(value, if at == k { 1.0 } else { 0.0 });
    (DualState::from_fn(|i, _| seed(x_c[i], i)), LegVector::from_fn(|i, _| seed(u_c[i], nx + i)))
}

/// The columns `directions` (states) of A = ∂f/∂x of `plant` at (x_c, u_c) on `side` alone
/// (no inputs, no outputs), into `a` (n_states × n_states): one [`Plant::rhs_dual`] per
/// direction. Entries are as computed, non-finite ones included.
pub(crate) fn rate_columns(plant: &dyn Plant, x_c: &State, u_c: &LegVector<f64>, side: SpoolSide, directions: &[usize], a: &mut DMatrix<f64>) -> Result<()> {
    let nx = plant.n_states();
    let mut dx = DualState::zeros();
    for &k in directions {
        let (x, u) = seeded(x_c, u_c, nx, k);
        plant.rhs_dual(&x, &u, side, &mut dx)?;
        for r in 0..nx {
            a[(r, k)] = dx[r].eps;
        }
    }
    Ok(())
}

// a non-finite derivative names its entry: a law with an infinite slope at the point
fn check_finite(plant: &dyn Plant, j: &Jacobians) -> Result<()> {
    let states = plant.state_names();
    let outputs = output_channels(plant.n_legs());
    let column = |c: usize| if c < states.len() { states[c].clone() } else { format!("leg{}_u", c - states.len()) };
    for (m, rows, is_rate) in [(&j.a, 0, true), (&j.b, states.len(), true), (&j.c, 0, false), (&j.d, states.len(), false)] {
        if let Some(k) = m.iter().position(|v| !v.is_finite()) {
            let (r, c) = (k % m.nrows(), k / m.nrows());
            let row = if is_rate { format!("d/dt {}", states[r]) } else { outputs[r].name.clone() };
            return Err(Error::Argument(format!(
                "plant {}: the derivative of {row} by {} is {} at the operating point (a law with an infinite slope there, e.g. a chamber pressure equal to a line pressure)",
                plant.name(),
                column(rows + c),
                m[(r, c)]
            )));
        }
    }
    Ok(())
}

/// The derivatives on the extend branch and, where a spool sits exactly centred, on the
/// retract branch too.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Branches {
    pub extend: Jacobians,
    pub retract: Option<Jacobians>,
}

impl Branches {
    /// Both branches of `plant` at (x_c, u_c), the retract one only where a spool is centred.
    /// There the branches differ only along the directions that open the spool (a nonzero
    /// derivative of its output, the opening the edges see): along every other one the edges'
    /// areas stay zero with zero derivative on both branches, so only those columns are
    /// evaluated again.
    pub fn of(plant: &dyn Plant, x_c: &State, u_c: &LegVector<f64>) -> Result<Branches> {
        let extend = jacobians(plant, x_c, u_c, SpoolSide::Extend)?;
        let centred: Vec<usize> =
            output_layout(plant.n_legs()).iter().enumerate().filter(|(r, (f, _))| *f == Field::Spool && extend.y[*r] == 0.0).map(|(r, _)| r).collect();
        if centred.is_empty() {
            return Ok(Branches { extend, retract: None });
        }
        let nx = plant.n_states();
        let opens = |k: usize| centred.iter().any(|&r| if k < nx { extend.c[(r, k)] != 0.0 } else { extend.d[(r, k - nx)] != 0.0 });
        let mut retract = extend.clone();
        columns(plant, x_c, u_c, SpoolSide::Retract, (0..nx + plant.n_legs()).filter(|&k| opens(k)), &mut retract)?;
        Ok(Branches { extend, retract: Some(retract) })
    }

    /// Whether the two branches differ: a spool at its kink.
    pub fn kink(&self) -> bool {
        self.retract.as_ref().is_some_and(|r| !self.extend.same_derivatives(r))
    }

    /// The derivatives on `side`.
    pub fn on(&self, side: SpoolSide) -> &Jacobians {
        match (side, &self.retract) {
            (SpoolSide::Retract, Some(r)) => r,
            _ => &self.extend,
        }
    }

    /// The derivatives with `slope`.
    pub fn sloped(&self, slope: SpoolSlope) -> Jacobians {
        match slope {
            SpoolSlope::Extend => self.extend.clone(),
            SpoolSlope::Retract => self.on(SpoolSide::Retract).clone(),
            SpoolSlope::Mean => self.extend.mean(self.on(SpoolSide::Retract)),
        }
    }
}

/// A plant state name as a channel name: without its unit suffix and with `_` for `.`, so that
/// every name is an identifier ("x [m]" → "x", "leg0.p_i" → "leg0_p_i"; python-control
/// refuses dots in signal names).
fn channel_name(name: &str) -> String {
    name.split(" [").next().unwrap_or(name).replace('.', "_")
}

/// The state channels of a plant.
pub(crate) fn state_channels(plant: &dyn Plant) -> Vec<Channel> {
    plant.state_names().iter().zip(plant.state_units()).map(|(name, unit)| Channel::new(channel_name(name), unit)).collect()
}

/// The operating point must be off the end stops (their contact law switches there).
pub(crate) fn check_free(plant: &dyn Plant, x_c: &State, u_c: &LegVector<f64>) -> Result<()> {
    let o = plant.outputs(x_c, u_c)?;
    if let Some(i) = (0..plant.n_legs()).find(|&i| o.contact[i] != 0) {
        return Err(Error::Argument(format!(
            "leg {i}: z = {:.4} m is in an end stop at the operating point; the contact law switches there, so the linear model would be one-sided",
            o.z[i]
        )));
    }
    Ok(())
}

/// `plant` linearised at the state `x_c` and the valve commands `u_c` (continuous time), with
/// `slope` at a centred spool. Inputs are the valve commands `leg{i}_u` in the plant's
/// command unit, outputs those of [`output_channels`].
pub fn linearize_plant(plant: &dyn Plant, x_c: &State, u_c: &LegVector<f64>, slope: SpoolSlope) -> Result<LinearSystem> {
    check_free(plant, x_c, u_c)?;
    let branches = Branches::of(plant, x_c, u_c)?;
    Ok(open_system(plant, x_c, u_c, &branches, slope))
}

/// The continuous-time system of `branches` with `slope`.
pub(crate) fn open_system(plant: &dyn Plant, x_c: &State, u_c: &LegVector<f64>, branches: &Branches, slope: SpoolSlope) -> LinearSystem {
    let n = plant.n_legs();
    let j = branches.sloped(slope);
    let unit = plant.command().unit();
    // ∂z/∂p0: the z rows of C over the pose columns
    let z_row = output_layout(n).iter().position(|(f, _)| *f == Field::Z).expect("the outputs have leg positions");
    let leg_map = j.c.view((z_row, 0), (n, 6)).into_owned();
    LinearSystem {
        plant: plant.name(),
        controller: None,
        sample_time: None,
        states: state_channels(plant),
        inputs: (0..n).map(|i| Channel::new(format!("leg{i}_u"), unit)).collect(),
        outputs: output_channels(n),
        x_c: DVector::from_fn(plant.n_states(), |k, _| x_c[k]),
        u_c: DVector::from_fn(n, |i, _| u_c[i]),
        y_c: j.y.clone(),
        f_c: j.f.clone(),
        a: j.a,
        b: j.b,
        c: j.c,
        d: j.d,
        pose: Vector6::from_fn(|k, _| x_c[k]),
        leg_map,
        slope,
        kink: branches.kink(),
    }
}
