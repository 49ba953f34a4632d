//! Parameter sets: TOML files deserialised with serde, then validated value by value.
//!
//! All values are SI (m, kg, s, Pa absolute, K, V). Parsing is strict: unknown keys, values
//! of the wrong type, integers out of range and arrays of the wrong length are rejected with
//! the key's name or the line and column; every range check names the dotted field, the
//! value and the allowed range ([`validate`]). Presets ship inside the Python package
//! (`python/servohex/presets`) and are compiled into the library ([`presets`]) so the Rust
//! side can load them by name too.

mod presets;
mod validate;

pub use presets::{preset_names, preset_toml};
pub use validate::{scalar_rules, ScalarRule, Valid};

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::io::Read;
use std::path::Path;

/// Largest parameter text or file (bytes); the presets are about 10 kB.
pub const MAX_TOML_BYTES: usize = 1 << 20;

/// 3-vector in a config file.
pub type Vec3 = [f64; 3];
/// 3×3 matrix in a config file, row by row.
pub type Mat3 = [[f64; 3]; 3];

/// A complete, validated parameter set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Short name (the preset name for shipped presets).
    pub name: String,
    /// One line on what this machine is.
    #[serde(default)]
    pub description: String,
    /// Gravitational acceleration, acting along −z of the inertial frame R (m/s²).
    pub gravity: f64,
    pub geometry: Geometry,
    pub table: RigidBody,
    /// Optional payload rigidly fixed to the table; added to the table body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<RigidBody>,
    pub leg: Leg,
    /// Per-leg replacements of the housing and piston bodies.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub leg_overrides: Vec<LegOverride>,
    /// Servopneumatic actuators (Hahn); exactly one of `pneumatic`, `hydraulic` is present.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pneumatic: Option<Pneumatic>,
    /// Servohydraulic actuators (Nanua).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hydraulic: Option<Hydraulic>,
    /// Friction of each actuator (viscous plus Stribeck).
    pub friction: Friction,
    /// End stops at z = 0 and z = stroke.
    pub end_stops: EndStops,
    pub simulation: Simulation,
    /// Controller parameters.
    pub control: Control,
}

/// Joint type of a leg, named from base to table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LegType {
    /// Universal joint at the base, prismatic joint, spherical joint at the table (Hahn).
    #[serde(rename = "UPS")]
    Ups,
    /// Universal joints at both ends, cylindrical joint between them (Nanua).
    #[serde(rename = "UPU")]
    Upu,
}

/// Joint layout of the platform.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    pub leg_type: LegType,
    /// Base joint centres B_i in R (m); one row per leg, 6 ≤ n ≤ 8.
    pub base_joints: Vec<Vec3>,
    /// Table joint centres P_i in L0, relative to the reference point P0 (m).
    pub table_joints: Vec<Vec3>,
    /// Fixed (first) axis of each base universal joint, in R; need not be unit length.
    pub base_joint_axes: Vec<Vec3>,
    /// Fixed (first) axis of each table universal joint, in L0 (UPU legs only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub table_joint_axes: Vec<Vec3>,
    /// Home pose p0 = (x, y, z, phi, theta, psi) (m, rad; Bryant angles).
    pub home_pose: [f64; 6],
}

/// Mass properties of one rigid body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidBody {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, in the body frame (kg m²).
    pub inertia: Mat3,
}

/// What all legs share: lengths, stroke and the two moving bodies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Leg {
    /// Distance from base joint centre to table joint centre at z = 0 (m).
    pub length_at_zero: f64,
    /// Actuator stroke (m): 0 ≤ z ≤ stroke.
    pub stroke: f64,
    /// Cylinder housing: body frame origin at the base joint centre, z along the leg
    /// (base → table), x along the housing-side universal-joint axis.
    pub housing: RigidBody,
    /// Piston with rod: body frame origin at the table joint centre, axes as the housing's
    /// (UPS) or from the table universal joint (UPU).
    pub piston: RigidBody,
}

/// Replaces the housing and/or piston of one leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegOverride {
    /// Leg index, 0-based.
    pub leg: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub housing: Option<RigidBody>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub piston: Option<RigidBody>,
}

/// Servopneumatic cylinder, 5/3 proportional valve and air supply (Hahn sec. 2.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pneumatic {
    /// Supply pressure p_S (Pa, absolute).
    pub supply_pressure: f64,
    /// Exhaust pressure p_R (Pa, absolute).
    pub exhaust_pressure: f64,
    /// Ambient pressure acting on open rod ends (Pa, absolute).
    pub ambient_pressure: f64,
    /// Supply and chamber gas temperature T_S (K).
    pub temperature: f64,
    /// Specific gas constant R (J/(kg K)).
    pub gas_constant: f64,
    /// Isentropic exponent κ.
    pub kappa: f64,
    /// Polytropic exponent of the chamber processes (κ for isentropic, 1 for isothermal).
    pub polytropic_exponent: f64,
    /// Piston diameter (m).
    pub bore: f64,
    /// Rod diameter on the chamber-I side (m); 0 for a single-rod cylinder.
    pub rod_diameter_i: f64,
    /// Rod diameter on the chamber-II side (m).
    pub rod_diameter_ii: f64,
    /// Dead volume of chamber I at z = 0 (m³).
    pub dead_volume_i: f64,
    /// Dead volume of chamber II at z = stroke (m³).
    pub dead_volume_ii: f64,
    pub valve: PneumaticValve,
}

/// 5/3 proportional valve: LV (Hahn eq. 10b) or TV (Hahn eq. 10a), orifices (Hahn eq. 12c,
/// Hahn eq. 12d), flow (Hahn eq. 12e).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PneumaticValve {
    /// Valve gain k_v: spool displacement per command (m/V).
    pub gain: f64,
    /// Command saturation |u| ≤ u_max (V).
    pub command_max: f64,
    /// Spool stroke limit |x_v| ≤ x_v,max (m).
    pub spool_max: f64,
    /// Natural frequency ω_v (rad/s) of LV.
    pub natural_frequency: f64,
    /// Damping ratio ζ_v of LV.
    pub damping: f64,
    /// Diameter d_n of the control edges, A_n = π d_n |x_v| (m).
    pub edge_diameter: f64,
    /// Discharge coefficient α_D of the control edges.
    pub discharge_coefficient: f64,
    /// Flow function value ψ0 below the critical pressure ratio (Hahn eq. 12e).
    pub psi0: f64,
    /// Critical pressure ratio p_crit (Hahn eq. 12e).
    pub critical_pressure_ratio: f64,
    /// Underlap of each control edge (m); 0 is the zero-overlap valve of Hahn.
    pub underlap: f64,
}

/// Servohydraulic cylinder and valves (Nanua appendix B).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hydraulic {
    /// Supply pressure p_s (Pa).
    pub supply_pressure: f64,
    /// Return pressure p_r (Pa).
    pub return_pressure: f64,
    /// Cavitation floor: chamber pressures are kept above it by the fluid model (Pa).
    pub cavitation_pressure: f64,
    /// Ambient pressure on the exposed rod end (Pa, absolute): the reference of the cylinder
    /// force F = A_I (p_I − p_a) − A_II (p_II − p_a), read by the plant and by FORCE.
    pub ambient_pressure: f64,
    /// Effective bulk modulus β (Pa).
    pub bulk_modulus: f64,
    /// Piston diameter (m).
    pub bore: f64,
    /// Rod diameter (m), on the retracting chamber's side.
    pub rod_diameter: f64,
    /// Dead volume of each chamber at its end stop (m³).
    pub dead_volume: f64,
    /// Orifice flow gain K_s of Q = K_s x_s √Δp (m² / (s √Pa)) (Nanua eq. b2).
    pub flow_gain: f64,
    /// Internal leakage coefficient K_l (m³/(s Pa)) (Nanua eq. b2).
    pub leakage: f64,
    /// Pressure difference below which √Δp is regularised (Pa).
    pub sqrt_regularisation: f64,
    /// Maximum spool opening, shared by both valves (m).
    pub spool_max: f64,
    pub servovalve: Servovalve,
    pub proportional_valve: ProportionalValve,
}

/// Two-stage flow-control servovalve (Moog Type 30 class), spool-position feedback.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Servovalve {
    /// Rated current (A); |i| ≤ rated current.
    pub rated_current: f64,
    /// Natural frequency of the current → spool dynamics (rad/s).
    pub natural_frequency: f64,
    /// Damping ratio of the current → spool dynamics.
    pub damping: f64,
}

/// Proportional valve: spool position commanded directly, second-order lag.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProportionalValve {
    /// Natural frequency (rad/s).
    pub natural_frequency: f64,
    /// Damping ratio.
    pub damping: f64,
}

/// Friction per actuator: viscous plus Stribeck, smoothed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Viscous coefficient d_k (N s/m).
    pub viscous: f64,
    /// Coulomb force F_C (N).
    pub coulomb: f64,
    /// Static (breakaway) force F_S ≥ F_C (N).
    pub static_force: f64,
    /// Stribeck velocity v_S (m/s).
    pub stribeck_velocity: f64,
    /// Velocity scale of the tanh that smooths the sign at zero velocity (m/s).
    pub smoothing_velocity: f64,
}

/// Stiff spring–damper end stops at z = 0 and z = stroke.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndStops {
    /// Contact stiffness (N/m).
    pub stiffness: f64,
    /// Contact damping (N s/m).
    pub damping: f64,
}

/// Defaults of the sampled-data loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    /// Controller sample time T_s (s).
    pub sample_time: f64,
    /// Fixed-step RK4 substeps per sample.
    pub substeps: usize,
    /// How the mechanics' M and q_G + q_W enter the right-hand side within a sample; a
    /// config without the key has [`Inertia::Exact`].
    #[serde(default)]
    pub inertia: Inertia,
    /// What a run does when its start check finds `substeps` too few for RK4 to keep a mode
    /// of the plant from growing; a config without the key has [`StepCheck::Refuse`].
    #[serde(default)]
    pub step_check: StepCheck,
}

/// What a run does with the configured RK4 `simulation.substeps` when they are too few for a
/// mode of the plant at the start (`simulation.step_check`; [`crate::sim::stability`]).
/// A count given with the run (`RunSpec::substeps`, `substeps=`, `--substeps`) is always
/// taken as it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StepCheck {
    /// The run is refused ([`crate::Error::UnstableStep`], naming the fewest that pass).
    #[default]
    Refuse,
    /// The run takes the fewest substeps, no fewer than `simulation.substeps`, that the check
    /// passes (on the pneumatic presets the friction at rest sets them: its slope
    /// d_k + F_S/v_ε grows with the friction estimates); the result records them.
    Raise,
}

/// How the mechanics' mass matrix M and its velocity-product and weight terms q_G + q_W
/// (Hahn eq. 1b) enter the plant's right-hand side within one controller sample
/// [t_k, t_k + T_s] (`simulation.inertia`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Inertia {
    /// Evaluated at every state the integrator asks for.
    #[default]
    Exact,
    /// Evaluated at the sample's start x_k and at its Euler-predicted end
    /// x_k + T_s f(x_k, u_k), and taken linearly in time between them; the legs' kinematics,
    /// the actuators, the friction and the end stops stay exact at every evaluation. NM's
    /// projection of the 1 + 2n bodies then costs two evaluations a sample instead of one per
    /// integrator stage. The terms change with the pose and the velocity, whose second time
    /// derivatives over a sample set the error (about 1e-8 m on the presets' loops,
    /// docs/performance.md).
    Interpolated,
}

crate::names::named_options!(Inertia, "inertia", { Inertia::Exact => "exact", Inertia::Interpolated => "interpolated" });

/// Controller parameters, one table per controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Control {
    pub pd: PdGains,
    /// MS (Hahn eq. 20); pneumatic actuators only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ms: Option<MsDesign>,
    /// PVG (Hahn sec. 3); pneumatic actuators only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pvg: Option<PvgDesign>,
    /// CF-RM, CF-NM and CF-LM (Hahn eq. 22a, Hahn eq. 22b, Hahn eq. 22c, Hahn eq. 22d);
    /// pneumatic actuators only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cf: Option<CfDesign>,
    /// FL-RMNP (Hahn eq. 23a, Hahn eq. 23b, Hahn eq. 23c, Hahn eq. 23d, Hahn eq. 23e,
    /// Hahn eq. 23f); pneumatic actuators only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fl: Option<FlDesign>,
    /// SM on RMNP with a boundary layer; pneumatic actuators only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sm: Option<SmDesign>,
    /// Nanua's FORCE and FORCE-FF (Nanua eq. 10, Nanua eq. 11); hydraulic actuators only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<ForceDesign>,
}

/// Nanua's force-based scheme: task-space PD through J_t6⁻ᵀ (Nanua eq. 10) designed as a
/// second-order error dynamics per DOF on the diagonal of the mass matrix at home, and a
/// proportional force loop to the spool (Nanua eq. 11).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceDesign {
    /// Natural frequency of the task-space error dynamics (rad/s, > 0).
    pub natural_frequency: f64,
    /// Damping ratio of the task-space error dynamics (> 0).
    pub damping: f64,
    /// Force-loop bandwidth (rad/s, > 0): the spool gain k_f follows from it and the valve's
    /// force-rate gain at home.
    pub force_bandwidth: f64,
}

/// MS: closed-loop poles of the leg-space linear model (valve → force rate, air springs,
/// leg-space mass matrix), see `control::multi_sensor`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MsDesign {
    /// Three real closed-loop poles (rad/s, < 0), the same for every leg-space mode.
    pub poles: [f64; 3],
}

/// PVG: closed-loop poles of the leg-space linear model with the LV valve, and the poles
/// of the spool-velocity observer, see `control::pole_placement_valve`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PvgDesign {
    /// Five real closed-loop poles (rad/s, < 0), the same for every leg-space mode.
    pub poles: [f64; 5],
    /// Two real poles of the valve observer (rad/s, < 0).
    pub observer_poles: [f64; 2],
}

/// CF: poles of the decoupled error dynamics ë + K2 ė + K1 e = 0 and of the pressure loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CfDesign {
    /// Two real poles per DOF (rad/s, < 0), rows x, y, z, phi, theta, psi.
    pub poles: [[f64; 2]; 6],
    /// Pole of the linearised force (pressure) loop of Hahn eq. 22d at rest in the home pose
    /// (rad/s, < 0).
    pub pressure_pole: f64,
}

/// FL-RMNP: poles of the third-order error dynamics e⃛ + K3 ë + K2 ė + K1 e = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlDesign {
    /// Three real poles per DOF (rad/s, < 0), rows x, y, z, phi, theta, psi.
    pub poles: [[f64; 3]; 6],
    /// Where the third normal-form state Φ3 = p̈0 comes from: false = the RMNP model from the
    /// measured pressures (Hahn eq. 23f), true = the table acceleration sensor.
    pub measured_acceleration: bool,
}

/// SM on RMNP: sliding surface σ = ë + C2 ė + C1 e, reaching law σ̇ = −ρ σ − K sat(σ/Φ)
/// with the switching gain K from the uncertainty bounds and the boundary layer Φ from the
/// bandwidth of the dynamics RMNP leaves out (`control::sliding_mode`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmDesign {
    /// Two real poles per DOF of the motion on the surface (rad/s, < 0), rows x, y, z, phi,
    /// theta, psi.
    pub surface_poles: [[f64; 2]; 6],
    /// −ρ: pole of the proportional part of the reaching law (rad/s, < 0); it must be slower
    /// than the boundary layer's −λ_Φ.
    pub reaching_pole: f64,
    /// δ: the table + payload mass and inertia of the plant may be (1 ± δ) times the
    /// configured ones; the switching gain covers that and the leg inertia RM leaves out
    /// (relative, 0 ≤ δ < 1).
    pub mass_uncertainty: f64,
    /// Φ3 = p̈0 from the table acceleration sensor (true) or the RMNP model (false), as for FL.
    pub measured_acceleration: bool,
}

/// PD on the actuator displacements: u_i = k_p (z_d,i − z_i) + k_d (ż_d,i − ż_i).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdGains {
    /// Proportional gain (valve command per metre: V/m, A/m or m/m).
    pub kp: f64,
    /// Derivative gain (valve command per m/s).
    pub kd: f64,
}

impl Config {
    /// Parses and validates a TOML parameter set. A syntax error, an unknown key or a value of
    /// the wrong type is an [`Error::Config`] on the field `"toml"` whose value gives the line
    /// and column.
    pub fn from_toml(text: &str) -> Result<Config> {
        parse(text, None)
    }

    /// Reads, parses and validates a TOML parameter file. A file that cannot be read (missing,
    /// a directory, no permission, larger than [`MAX_TOML_BYTES`]) is an [`Error::File`]; one
    /// that is not UTF-8 text or not a valid parameter set is an [`Error::Config`] whose value
    /// names the path and the place.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Config> {
        let path = path.as_ref();
        let shown = path.display();
        let io = |e: std::io::Error| {
            Error::file(
                &shown,
                match e.kind() {
                    std::io::ErrorKind::NotFound => "no such file".to_string(),
                    std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
                    _ => e.to_string(),
                },
            )
        };
        if std::fs::metadata(path).map_err(io)?.is_dir() {
            return Err(Error::file(&shown, "is a directory, expected a TOML parameter file"));
        }
        let mut bytes = Vec::new();
        std::fs::File::open(path).and_then(|f| f.take(MAX_TOML_BYTES as u64 + 1).read_to_end(&mut bytes)).map_err(io)?;
        if bytes.len() > MAX_TOML_BYTES {
            return Err(Error::file(&shown, format!("larger than {MAX_TOML_BYTES} bytes: not a parameter file")));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let line = e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1;
            Error::config("toml", format!("{shown}, line {line}, byte {at}"), "UTF-8 text (the file is not a TOML text file)")
        })?;
        parse(&text, Some(&shown.to_string()))
    }

    /// Loads a shipped preset by name.
    pub fn preset(name: &str) -> Result<Config> {
        let text = preset_toml(name).ok_or_else(|| Error::config("preset", name, format!("one of {}", preset_names().join(", "))))?;
        Config::from_toml(text)
    }

    /// Writes the parameter set as TOML (comments of the source file are not kept).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a Config always serialises")
    }

    /// Returns a copy with `dotted.key = value` replaced (value given as TOML, e.g. `"40.0"`,
    /// `"[0, 0, 0.5, 0, 0, 0]"`, `"\"UPS\""`), validated again.
    pub fn replace(&self, overrides: &[(&str, &str)]) -> Result<Config> {
        let mut root = toml::Table::try_from(self).expect("a Config always serialises");
        for (key, value_text) in overrides {
            let value = parse_toml_value(key, value_text)?;
            set_dotted(&mut root, key, value)?;
            // a wrong type or an unknown key is reported with the key replaced, not with a
            // position in the rewritten document
            toml::Value::Table(root.clone()).try_into::<Config>().map_err(|e| Error::config(*key, value_text, e.message().to_string()))?;
        }
        let text = toml::to_string(&root).expect("a TOML table always serialises");
        Config::from_toml(&text)
    }

    /// Number of legs n.
    pub fn n_legs(&self) -> usize {
        self.geometry.base_joints.len()
    }
}

/// Parses `text` strictly (see the module doc) and validates it; errors give the line and
/// column, after `source` if given.
fn parse(text: &str, source: Option<&str>) -> Result<Config> {
    let place = |span: Option<std::ops::Range<usize>>| {
        let at = span.map_or(0, |s| s.start);
        let (line, column) = line_and_column(text, at);
        match source {
            Some(path) => format!("{path}, line {line}, column {column}"),
            None => format!("line {line}, column {column}"),
        }
    };
    if text.len() > MAX_TOML_BYTES {
        return Err(Error::config("toml", format!("{} bytes", text.len()), format!("at most {MAX_TOML_BYTES} bytes of TOML")));
    }
    let cfg: Config = toml::from_str(text).map_err(|e| Error::config("toml", place(e.span()), e.message().to_string()))?;
    // serde fills a fixed-size array from the first entries of a longer one: compare the
    // lengths of every array of the text with those of the parsed config
    let table: toml::Table = toml::from_str(text).map_err(|e| Error::config("toml", place(e.span()), e.message().to_string()))?;
    let canonical = toml::Table::try_from(&cfg).expect("a Config always serialises");
    array_lengths(&toml::Value::Table(table), &toml::Value::Table(canonical), "")?;
    cfg.validate()?;
    Ok(cfg)
}

/// 1-based line and column (in characters) of byte offset `at` of `text`.
fn line_and_column(text: &str, at: usize) -> (usize, usize) {
    let mut end = at.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Every array of `given` has the length of the same array of `parsed` (keys absent from
/// `parsed` are empty optional tables and are skipped).
fn array_lengths(given: &toml::Value, parsed: &toml::Value, path: &str) -> Result<()> {
    match (given, parsed) {
        (toml::Value::Table(g), toml::Value::Table(p)) => {
            for (key, value) in g {
                if let Some(q) = p.get(key) {
                    let sub = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
                    array_lengths(value, q, &sub)?;
                }
            }
        }
        (toml::Value::Array(g), toml::Value::Array(p)) => {
            if g.len() != p.len() {
                return Err(Error::config(path, format!("{} entries", g.len()), format!("an array of {} entries", p.len())));
            }
            for (k, (a, b)) in g.iter().zip(p).enumerate() {
                array_lengths(a, b, &format!("{path}[{k}]"))?;
            }
        }
        _ => {}
    }
    Ok(())
}

fn parse_toml_value(key: &str, text: &str) -> Result<toml::Value> {
    let doc = format!("v = {text}");
    let mut table: toml::Table = toml::from_str(&doc).map_err(|e| Error::config(key, text, format!("a TOML value ({})", e.message())))?;
    Ok(table.remove("v").expect("parsed key v"))
}

fn set_dotted(root: &mut toml::Table, key: &str, value: toml::Value) -> Result<()> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = root;
    for (depth, part) in parts.iter().enumerate() {
        let last = depth + 1 == parts.len();
        if last {
            table.insert((*part).to_string(), value);
            return Ok(());
        }
        let entry = table.entry((*part).to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(Error::config(key, *part, "a path through tables (this part is a value, not a table)")),
        };
    }
    Err(Error::config(key, "", "a non-empty dotted key"))
}
