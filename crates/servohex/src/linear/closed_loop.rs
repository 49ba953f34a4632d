//! The sampled-data loop of a plant and a memoryless controller, linearised as a discrete-time
//! system at the sample time T_s.
//!
//! The loop of [`crate::sim`]: at t_k the controller reads the ideal measurements
//! y_k = h(x_k, u_{k−1}) (the outputs with the command held over the last sample) and the
//! reference r_k, writes u_k = κ(y_k, r_k), and the plant runs over [t_k, t_k + T_s] with u_k
//! held. About the operating point (x_c, u_c, r_c at rest) with the plant's linear model
//! (A, B, C, D, [`super::plant`]), its zero-order hold (Φ, Γ, [`super::hold`]) and the
//! controller's gains (K_y, K_r, [`super::controller`]):
//!
//! ū_k = K_y (C x̄_k + D w̄_k) + K_r r̄_k + δu,  x̄_{k+1} = Φ x̄_k + Γ ū_k + φ,  w̄_{k+1} = ū_k,
//!
//! with w = u_{k−1} the held command (a state only when D ≠ 0: a static valve TV, whose spool
//! output follows the command), δu = κ(y_c, r_c) − u_c (zero when the operating point is a rest
//! of the loop; a hydraulic plant under RATE is not at its rest: RATE does not feed the piston
//! leakage) and φ = ∫₀^{T_s} e^{A τ} dτ f_c the plant's drift over a sample. The inputs are the
//! reference entries r = (p0, ṗ0, p̈0, p⃛0) (24, [`super::channels`]), the outputs the plant
//! outputs at t_k followed by the commands u_k. The model is exact for the linearised plant
//! under the hold; sensors are ideal (noise, quantisation and multi-sample holds are not part
//! of it; a pose from the forward kinematics of the legs equals the measured pose to first
//! order).
//!
//! At a kink of the plant (a centred spool) or of the controller ([`super::controller`]) the
//! loop is formed on each branch, with the plant's and the controller's derivatives of the same
//! branch, and the two loops are averaged ([`super::SpoolSlope::Mean`]): that is the central
//! difference of the loop's sample map. Averaging plant and controller separately is not: the
//! product of two means is not the mean of the products.
//!
//! Controllers: the memoryless ones with a smooth law, [`SMOOTH_CONTROLLERS`]. PVG keeps a
//! valve observer and the last command, states the [`Controller`] trait does not expose; SM
//! switches on its sliding surface; a registered controller's law is unknown here.

use super::channels::{output_channels, reference_channels, reference_vector};
use super::controller::controller_gains;
use super::hold::zero_order_hold;
use super::plant::{check_free, linearize_plant, open_system, Branches, Jacobians};
use super::{Channel, LinearSystem, SpoolSlope};
use crate::actuator::{HydraulicValveKind, SpoolSide};
use crate::config::Config;
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::{self, Measurements, Plant, PlantOptions, State};
use crate::signals::{Reference, Signal};
use crate::sim::RunSpec;
use nalgebra::{DMatrix, DVector, Vector6};

/// The controllers whose loop [`close_loop`] linearises: memoryless, with a smooth law.
pub const SMOOTH_CONTROLLERS: &[&str] = &["PD", "MS", "CF-NM", "CF-RM", "CF-LM", "FL-RMNP", "FL-LMLP", "GS-LMLP", "RATE", "FORCE", "FORCE-FF"];

/// Ok for a controller of [`SMOOTH_CONTROLLERS`], else the reason it cannot be linearised.
fn check_smooth(name: &str) -> Result<()> {
    if SMOOTH_CONTROLLERS.iter().any(|c| c.eq_ignore_ascii_case(name)) {
        return Ok(());
    }
    let why = match name.to_ascii_uppercase().as_str() {
        "PVG" => "its valve observer and last command are states that the controller interface does not expose",
        "SM" => "its switching term is not differentiable on the sliding surface, where the loop rests",
        _ => "its law is not known to be memoryless and smooth",
    };
    Err(Error::Argument(format!("controller {name} cannot be linearised: {why}; the closed loop is linearised for {}", SMOOTH_CONTROLLERS.join(", "))))
}

/// The loop of `plant` and `controller` at the sample time `sample_time` (s), linearised about
/// the plant state `x_c` with the held command `u_c` and the reference at rest in x_c's pose,
/// with `slope` at a centred spool (see the module doc).
pub fn close_loop(
    plant: &dyn Plant,
    controller: &mut dyn Controller,
    sample_time: f64,
    x_c: &State,
    u_c: &LegVector<f64>,
    slope: SpoolSlope,
) -> Result<LinearSystem> {
    check_smooth(controller.name())?;
    if !(sample_time.is_finite() && sample_time > 0.0) {
        return Err(Error::Argument(format!("sample_time = {sample_time} s: expected a finite value > 0")));
    }
    check_free(plant, x_c, u_c)?;
    let branches = Branches::of(plant, x_c, u_c)?;
    let open = open_system(plant, x_c, u_c, &branches, slope);
    let n = plant.n_legs();
    let reference = Reference::at_rest(open.pose);
    let y = Measurements::ideal(&plant.outputs(x_c, u_c)?);
    let gains = controller_gains(controller, n, &y, &reference)?;
    let full = plant.full_command();
    if let Some(i) = (0..n).find(|&i| !(gains.u[i].abs() < full)) {
        return Err(Error::Argument(format!(
            "controller {} saturates leg {i} at the operating point (u = {} {}, limit {full}): the saturated command has no derivative",
            controller.name(),
            gains.u[i],
            plant.command().unit()
        )));
    }
    // the held command is a state only where the outputs read it
    let held = branches.extend.d.iter().any(|v| *v != 0.0);
    let du = DVector::from_fn(n, |i, _| gains.u[i] - u_c[i]);
    // branch by branch (the plant's and the controller's slopes cancel on each), then the mean
    let sides: &[SpoolSide] = match slope {
        SpoolSlope::Extend => &[SpoolSide::Extend],
        SpoolSlope::Retract => &[SpoolSide::Retract],
        SpoolSlope::Mean if branches.kink() || gains.kink() => &[SpoolSide::Extend, SpoolSide::Retract],
        SpoolSlope::Mean => &[SpoolSide::Extend],
    };
    let loops = sides
        .iter()
        .map(|&side| {
            let (k_y, k_r) = gains.on(side);
            sampled(branches.on(side), k_y, k_r, &du, sample_time, held)
        })
        .collect::<Vec<_>>();
    let [a, b, c, d, f] = std::array::from_fn(|m| loops.iter().map(|l| &l[m]).sum::<DMatrix<f64>>() / loops.len() as f64);
    let unit = plant.command().unit();
    let mut states = open.states.clone();
    let mut x0 = open.x_c.clone();
    if held {
        states.extend((0..n).map(|i| Channel::new(format!("leg{i}_u_held"), unit)));
        x0 = DVector::from_iterator(x0.len() + n, open.x_c.iter().copied().chain(open.u_c.iter().copied()));
    }
    let mut outputs = output_channels(n);
    outputs.extend((0..n).map(|i| Channel::new(format!("leg{i}_u"), unit)));
    let y_c = DVector::from_iterator(open.y_c.len() + n, open.y_c.iter().copied().chain((0..n).map(|i| gains.u[i])));
    Ok(LinearSystem {
        controller: Some(controller.name().to_string()),
        sample_time: Some(sample_time),
        a,
        b,
        c,
        d,
        states,
        inputs: reference_channels(),
        outputs,
        x_c: x0,
        u_c: reference_vector(&reference),
        y_c,
        f_c: DVector::from_column_slice(f.as_slice()),
        kink: open.kink || gains.kink(),
        ..open
    })
}

/// The sampled loop on one branch: [A, B, C, D, f] of the module doc, f as a column.
fn sampled(j: &Jacobians, k_y: &DMatrix<f64>, k_r: &DMatrix<f64>, du: &DVector<f64>, ts: f64, held: bool) -> [DMatrix<f64>; 5] {
    let (nx, n, ny, nr) = (j.a.nrows(), j.b.ncols(), j.c.nrows(), k_r.ncols());
    // the hold of [B, f_c]: Γ and the drift φ over one sample
    let mut bf = DMatrix::zeros(nx, n + 1);
    bf.view_mut((0, 0), (nx, n)).copy_from(&j.b);
    bf.set_column(n, &j.f);
    let (phi, hold) = zero_order_hold(&j.a, &bf, ts);
    let gamma = hold.columns(0, n).into_owned();
    let (ky_c, ky_d) = (k_y * &j.c, k_y * &j.d);
    let w = if held { n } else { 0 };
    let mut a = DMatrix::zeros(nx + w, nx + w);
    a.view_mut((0, 0), (nx, nx)).copy_from(&(&phi + &gamma * &ky_c));
    let mut b = DMatrix::zeros(nx + w, nr);
    b.view_mut((0, 0), (nx, nr)).copy_from(&(&gamma * k_r));
    let mut c = DMatrix::zeros(ny + n, nx + w);
    c.view_mut((0, 0), (ny, nx)).copy_from(&j.c);
    c.view_mut((ny, 0), (n, nx)).copy_from(&ky_c);
    let mut d = DMatrix::zeros(ny + n, nr);
    d.view_mut((ny, 0), (n, nr)).copy_from(k_r);
    let mut f = DMatrix::zeros(nx + w, 1);
    f.view_mut((0, 0), (nx, 1)).copy_from(&(hold.column(n) + &gamma * du));
    if held {
        a.view_mut((0, nx), (nx, n)).copy_from(&(&gamma * &ky_d));
        a.view_mut((nx, 0), (n, nx)).copy_from(&ky_c);
        a.view_mut((nx, nx), (n, n)).copy_from(&ky_d);
        b.view_mut((nx, 0), (n, nr)).copy_from(k_r);
        c.view_mut((0, nx), (ny, n)).copy_from(&j.d);
        c.view_mut((ny, nx), (n, n)).copy_from(&ky_d);
        f.view_mut((nx, 0), (n, 1)).copy_from(du);
    }
    [a, b, c, d, f]
}

/// What to linearise; `None` takes the default of a run ([`crate::sim::spec`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinearSpec {
    /// Plant name (default: NMNPLV for a pneumatic config, NMHY for a hydraulic one).
    pub plant: Option<String>,
    pub plant_options: PlantOptions,
    /// The valve of a hydraulic plant (default: the one the controller's command drives; the
    /// servovalve for the plant alone).
    pub hydraulic_valve: Option<HydraulicValveKind>,
    /// A controller closes the loop (discrete time); `None` linearises the plant alone
    /// (continuous time).
    pub controller: Option<String>,
    /// The operating pose, rest there ([`Plant::operating_point`]); default the home pose.
    pub pose: Option<Vector6<f64>>,
    /// The derivative at a centred spool.
    pub slope: SpoolSlope,
    /// Sample time of the loop (s); default `[simulation] sample_time`.
    pub sample_time: Option<f64>,
}

/// The reference at rest in one pose: the signal a linearised loop holds.
struct Rest(Vector6<f64>);

impl Signal for Rest {
    fn sample(&self, _t: f64) -> Reference {
        Reference::at_rest(self.0)
    }
    fn duration(&self) -> f64 {
        0.0
    }
}

/// The plant of `config` (with a controller: the loop) linearised as `spec` says, about rest
/// in the operating pose.
pub fn linearize(config: &Config, spec: &LinearSpec) -> Result<LinearSystem> {
    let pose = spec.pose.unwrap_or_else(|| Vector6::from_column_slice(&config.geometry.home_pose));
    let Some(controller) = &spec.controller else {
        if let Some(ts) = spec.sample_time {
            return Err(Error::Argument(format!(
                "sample_time = {ts} s applies to a closed loop; without a controller the plant is linearised in continuous time"
            )));
        }
        let name = spec.plant.as_deref().unwrap_or_else(|| plant::default_plant(config).name);
        let p = plant::build_with(config, name, spec.hydraulic_valve.unwrap_or_default(), &spec.plant_options)?;
        let (x_c, u_c) = p.operating_point(&pose)?;
        return linearize_plant(p.as_ref(), &x_c, &u_c, spec.slope);
    };
    check_smooth(controller)?;
    let run_spec = RunSpec {
        plant: spec.plant.clone(),
        plant_options: spec.plant_options,
        hydraulic_valve: spec.hydraulic_valve,
        controller: Some(controller.clone()),
        sample_time: spec.sample_time,
        t_end: Some(spec.sample_time.unwrap_or(config.simulation.sample_time)),
        ..RunSpec::default()
    };
    let mut run = run_spec.build(config, &Rest(pose))?;
    let (x_c, u_c) = run.plant.operating_point(&pose)?;
    close_loop(run.plant.as_ref(), run.controller.as_mut(), run.resolved.options.sample_time, &x_c, &u_c, spec.slope)
}
