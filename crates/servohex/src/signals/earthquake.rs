//! Modified earthquake in the three translational DOF of the table (Hahn sec. 4, Figs. 6, 10c:
//! "modified" earthquake signals, no desired rotations).
//!
//! A ground acceleration per direction — a recorded one ([`super::read_at2`]) or, by default,
//! a synthetic one ([`synthetic_ground_motion`]) — is turned into a table trajectory that a
//! lab machine can follow, in seven documented steps (parameters of [`EarthquakeParams`]):
//!
//! 1. **Time scale.** The record's time step becomes `time_scale` × dt (table time =
//!    `time_scale` × record time; 1 keeps the record's frequencies, 0.5 doubles them).
//! 2. **Window.** A window of `duration` s of table time is cut from the record, starting at
//!    `start` (record time) or, when `start` is `None`, where the window holds the largest
//!    energy Σ∫a² of the three components (one start for all, so they stay synchronous). A
//!    record shorter than the window is extended by rest.
//! 3. **Acceleration baseline and taper.** A least-squares polynomial of degree
//!    `baseline_order` in time (0: the mean; 1, the default: offset and linear drift of the
//!    accelerometer) is fitted to each windowed component and subtracted; then the first and
//!    last `taper` s are multiplied by a cosine (Tukey) taper.
//! 4. **Band-pass.** Zero-phase Butterworth magnitude of order n = `filter_order` between
//!    f_lo and f_hi = `band` (Hz), applied in the frequency domain to the record embedded in
//!    quiet padding (≥ max(2 s, 4/f_lo) on each side):
//!    |H(f)| = (f/f_lo)ⁿ / √(1 + (f/f_lo)²ⁿ) · 1 / √(1 + (f/f_hi)²ⁿ).
//!    The high-pass side removes the drift that double integration of a recorded accelerogram
//!    produces (and the low frequencies the stroke cannot hold); the low-pass side keeps the
//!    command within the bandwidth of the machine. Defaults 0.5–16 Hz, n = 4.
//! 5. **Integration.** Displacement D(f) = −A(f) H(f) / (2πf)² and its derivatives
//!    (i2πf)^q D(f), q = 1..3, are transformed back exactly (no numerical differentiation) onto
//!    a grid of step ≤ `grid_step` (the record step divided by a power of two).
//! 6. **Displacement baseline.** The displacement is multiplied by the C³ window of
//!    [`super::blend::window`] with ramps of `ramp` s (Leibniz rule for the derivatives), so
//!    displacement, velocity, acceleration and jerk are exactly zero at t = 0 and at the end.
//! 7. **Scaling.** Each DOF is multiplied by the largest factor that keeps
//!    max |x_i| ≤ `displacement_limit[i]` and max |ẍ_i| ≤ `acceleration_limit[i]` (maxima over
//!    the grid and 7 points inside each grid interval); one of the two limits is then reached
//!    (reported in [`EarthquakeReport::binding`]). Defaults: ±60 mm and ±6 m/s² in x and y,
//!    ±60 mm and ±20 m/s² in z (Hahn Figs. 6a–b, see PARAMETERS.md).
//!
//! Between grid points the trajectory is the septic Hermite interpolant of
//! [`super::Tabulated`] through the exact grid values of pose, velocity, acceleration and
//! jerk: C³, with derivatives consistent with the pose by construction. Poses are offsets
//! from `home` in x, y, z; the orientation stays at home.

use super::at2::GroundMotion;
use super::at2::MAX_RECORD_STEP;
use super::blend::window;
use super::fft::{fft, signed_index};
use super::jet::Jet;
use super::limits::{
    home_pose, in_range, positive, show, time_span, MAX_ACCELERATION, MAX_DURATION, MAX_FREQUENCY, MAX_POSITION, MAX_SAMPLES, MIN_PEAK_ACCELERATION, MIN_TIME,
};
use super::tabulated::Tabulated;
use super::{ensure, Reference, Signal};
use crate::error::{Error, Result};
use nalgebra::{Complex, Vector6};
use std::f64::consts::{PI, TAU};

/// Largest FFT length of the processing (points; 2²³, 134 MB per transform buffer).
pub const MAX_FFT: usize = 1 << 23;
/// Largest `time_scale` (table time per record time).
pub const MAX_TIME_SCALE: f64 = 1e3;
/// Range of the damping ratios ζ_g, ζ_f of the synthetic record.
pub const MIN_DAMPING: f64 = 1e-3;
/// See [`MIN_DAMPING`].
pub const MAX_DAMPING: f64 = 100.0;

/// Parameters of the synthetic ground acceleration: a stationary Clough–Penzien process
/// (Kanai–Tajimi ground filter followed by a second-order high-pass) by the spectral
/// representation with a fixed seed, modulated by a Jennings envelope.
///
/// One-sided spectral density (up to a constant):
/// S(ω) = (ω_g⁴ + 4ζ_g²ω_g²ω²) / ((ω_g² − ω²)² + 4ζ_g²ω_g²ω²) · ω⁴ / ((ω_f² − ω²)² + 4ζ_f²ω_f²ω²).
/// Sample: a(t) = e(t) Σ_k √(2 S(ω_k) Δω) cos(ω_k t + φ_k), ω_k = kΔω ≤ 2π f_max, phases φ_k
/// uniform from a SplitMix64 stream (so the record is the same on every platform), evaluated
/// by one FFT. Envelope (Jennings type): e = (t/t₁)² for t < t₁, 1 up to t₂, e^{−c(t−t₂)} after.
/// The record is finally scaled to the peak `peak_acceleration`. The envelope's kinks do not
/// reach the table command: steps 4–6 of the earthquake processing make it C³ regardless.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SyntheticParams {
    /// Seed of the phases; components x, y, z use independent streams derived from it.
    /// Default 2005.
    pub seed: u64,
    /// Record length (s). Default 16.
    pub length: f64,
    /// Sample step (s). Default 0.005.
    pub dt: f64,
    /// Ground frequency ω_g (rad/s). Default 15.6 (firm soil, the classic Kanai–Tajimi value).
    pub ground_frequency: f64,
    /// Ground damping ζ_g. Default 0.6.
    pub ground_damping: f64,
    /// Clough–Penzien high-pass frequency ω_f (rad/s). Default 1.56 (0.1 ω_g).
    pub filter_frequency: f64,
    /// Clough–Penzien high-pass damping ζ_f. Default 0.6.
    pub filter_damping: f64,
    /// Highest frequency of the sum f_max (Hz). Default 25.
    pub max_frequency: f64,
    /// End of the quadratic build-up t₁ (s). Default 1.5.
    pub rise: f64,
    /// End of the strong phase t₂ (s). Default 6.5.
    pub strong_end: f64,
    /// Decay rate c of the coda (1/s). Default 0.35.
    pub decay: f64,
    /// Peak ground acceleration of each component (m/s²). Default 2.94 (0.3 g).
    pub peak_acceleration: f64,
}

impl Default for SyntheticParams {
    fn default() -> Self {
        SyntheticParams {
            seed: 2005,
            length: 16.0,
            dt: 0.005,
            ground_frequency: 15.6,
            ground_damping: 0.6,
            filter_frequency: 1.56,
            filter_damping: 0.6,
            max_frequency: 25.0,
            rise: 1.5,
            strong_end: 6.5,
            decay: 0.35,
            peak_acceleration: 0.3 * super::at2::STANDARD_GRAVITY,
        }
    }
}

// SplitMix64 (Steele, Lea, Flood 2014): a tiny, portable, well-mixed stream
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    // uniform in [0, 1)
    fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One component (0 = x, 1 = y, 2 = z) of the synthetic ground acceleration.
pub fn synthetic_ground_motion(p: &SyntheticParams, component: usize) -> Result<GroundMotion> {
    let name = |field: &str| format!("earthquake.synthetic.{field}");
    time_span(&name("length"), p.length)?;
    in_range(&name("dt"), p.dt, MIN_TIME, MAX_RECORD_STEP, "s")?;
    let max_rate = TAU * MAX_FREQUENCY;
    positive(&name("ground_frequency"), p.ground_frequency, max_rate, "rad/s")?;
    positive(&name("filter_frequency"), p.filter_frequency, max_rate, "rad/s")?;
    in_range(&name("ground_damping"), p.ground_damping, MIN_DAMPING, MAX_DAMPING, "")?;
    in_range(&name("filter_damping"), p.filter_damping, MIN_DAMPING, MAX_DAMPING, "")?;
    time_span(&name("rise"), p.rise)?;
    positive(&name("decay"), p.decay, 1.0 / MIN_TIME, "1/s")?;
    in_range(&name("peak_acceleration"), p.peak_acceleration, MIN_PEAK_ACCELERATION, MAX_ACCELERATION, "m/s²")?;
    let nyquist = 0.5 / p.dt;
    ensure(
        p.max_frequency > 0.0 && p.max_frequency < nyquist && p.max_frequency <= MAX_FREQUENCY,
        &name("max_frequency"),
        show(p.max_frequency),
        &format!("0 < f_max < the Nyquist frequency 1/(2 dt) = {} and <= {} (Hz)", show(nyquist), show(MAX_FREQUENCY)),
    )?;
    ensure(
        p.strong_end >= p.rise && p.strong_end <= MAX_DURATION,
        &name("strong_end"),
        show(p.strong_end),
        &format!(">= rise = {} and <= {} (s)", show(p.rise), show(MAX_DURATION)),
    )?;
    ensure(component < 3, "earthquake.synthetic component", component, "0, 1 or 2 (x, y, z)")?;
    let n = (p.length / p.dt).round();
    ensure(
        n >= 16.0 && n <= MAX_SAMPLES as f64,
        &name("length"),
        show(p.length),
        &format!("16 ..= {MAX_SAMPLES} samples of dt = {} s (here {})", show(p.dt), show(n)),
    )?;
    let n = n as usize;
    let nfft = (2 * n).next_power_of_two();
    let dw = TAU / (nfft as f64 * p.dt);
    let (wg, zg, wf, zf) = (p.ground_frequency, p.ground_damping, p.filter_frequency, p.filter_damping);
    let spectrum = |w: f64| {
        let w2 = w * w;
        let ground = (wg.powi(4) + 4.0 * zg * zg * wg * wg * w2) / ((wg * wg - w2).powi(2) + 4.0 * zg * zg * wg * wg * w2);
        let high_pass = w2 * w2 / ((wf * wf - w2).powi(2) + 4.0 * zf * zf * wf * wf * w2);
        ground * high_pass
    };
    let mut rng = SplitMix64(p.seed ^ (component as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03));
    let mut buf = vec![Complex::new(0.0, 0.0); nfft];
    for (k, x) in buf.iter_mut().enumerate().take(nfft / 2).skip(1) {
        let phase = TAU * rng.next_f64();
        let w = k as f64 * dw;
        if w <= TAU * p.max_frequency {
            *x = Complex::from_polar((2.0 * spectrum(w) * dw).sqrt(), phase);
        }
    }
    fft(&mut buf, true);
    let envelope = |t: f64| {
        if t < p.rise {
            (t / p.rise).powi(2)
        } else if t <= p.strong_end {
            1.0
        } else {
            (-p.decay * (t - p.strong_end)).exp()
        }
    };
    let mut acc: Vec<f64> = (0..n).map(|j| buf[j].re * envelope(j as f64 * p.dt)).collect();
    let peak = acc.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    if !(peak.is_finite() && peak > 0.0) {
        return Err(Error::Argument(format!(
            "earthquake.synthetic: the record has no motion (peak {}): no frequency of the spectrum with a weight \
             lies below max_frequency = {} Hz (frequency step {} Hz); raise max_frequency or length, or check the \
             spectrum parameters",
            show(peak),
            show(p.max_frequency),
            show(dw / TAU)
        )));
    }
    acc.iter_mut().for_each(|a| *a *= p.peak_acceleration / peak);
    let name = format!("synthetic Clough-Penzien, seed {}, component {}", p.seed, ["x", "y", "z"][component]);
    GroundMotion::new(name, p.dt, acc)
}

/// Where the ground acceleration comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum EarthquakeSource {
    /// Three synthetic components (default).
    Synthetic(SyntheticParams),
    /// Recorded components for x, y, z (e.g. from [`super::read_at2`]); a missing component
    /// leaves that DOF at home. Present components must share their time step.
    Records([Option<GroundMotion>; 3]),
}

impl Default for EarthquakeSource {
    fn default() -> Self {
        EarthquakeSource::Synthetic(SyntheticParams::default())
    }
}

/// Parameters of [`Earthquake`]; the steps they control are in the module documentation.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EarthquakeParams {
    /// The ground acceleration. Default synthetic.
    pub source: EarthquakeSource,
    /// Length of the command (s, table time). Default 16 (Hahn sec. 4: t_end = 16 s).
    pub duration: f64,
    /// Start of the window in the record (s, record time); `None`: the most energetic window.
    /// Default `None`.
    pub start: Option<f64>,
    /// Table time per record time (> 0). Default 1.
    pub time_scale: f64,
    /// Degree of the polynomial baseline removed from the acceleration (0..=3). Default 1.
    pub baseline_order: usize,
    /// Cosine taper at both ends of the acceleration window (s, table time). Default 1.
    pub taper: f64,
    /// Band-pass corner frequencies [f_lo, f_hi] (Hz, table time). Default [0.5, 16].
    pub band: [f64; 2],
    /// Butterworth order n of each side of the band-pass (1..=8). Default 4.
    pub filter_order: u32,
    /// Ramps of the displacement window (s). Default 1.
    pub ramp: f64,
    /// Largest |x|, |y|, |z| offset from home (m). Default [0.06, 0.06, 0.06].
    pub displacement_limit: [f64; 3],
    /// Largest |ẍ|, |ÿ|, |z̈| (m/s²). Default [6, 6, 20].
    pub acceleration_limit: [f64; 3],
    /// Largest step of the interpolation grid (s). Default 0.0025.
    pub grid_step: f64,
}

impl Default for EarthquakeParams {
    fn default() -> Self {
        EarthquakeParams {
            source: EarthquakeSource::default(),
            duration: 16.0,
            start: None,
            time_scale: 1.0,
            baseline_order: 1,
            taper: 1.0,
            band: [0.5, 16.0],
            filter_order: 4,
            ramp: 1.0,
            displacement_limit: [0.06, 0.06, 0.06],
            acceleration_limit: [6.0, 6.0, 20.0],
            grid_step: 0.0025,
        }
    }
}

/// Which limit fixed the scale of a DOF.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BindingLimit {
    /// max |x_i| reached `displacement_limit[i]`.
    Displacement,
    /// max |ẍ_i| reached `acceleration_limit[i]`.
    Acceleration,
    /// The DOF has no motion (no record, or a limit of zero).
    Off,
}

impl BindingLimit {
    /// "displacement", "acceleration" or "off".
    pub fn as_str(&self) -> &'static str {
        match self {
            BindingLimit::Displacement => "displacement",
            BindingLimit::Acceleration => "acceleration",
            BindingLimit::Off => "off",
        }
    }
}

/// What the processing did.
#[derive(Debug, Clone, PartialEq)]
pub struct EarthquakeReport {
    /// Names of the x, y, z records (empty for a missing one).
    pub names: [String; 3],
    /// Start of the window in the record (s, record time).
    pub start: f64,
    /// Scale factor of step 7 per DOF (the processed displacement in m is multiplied by it).
    pub scale: [f64; 3],
    /// The limit that fixed each factor.
    pub binding: [BindingLimit; 3],
    /// max |x_i| after scaling (m).
    pub peak_displacement: [f64; 3],
    /// max |ẍ_i| after scaling (m/s²).
    pub peak_acceleration: [f64; 3],
    /// Step of the interpolation grid (s).
    pub grid_step: f64,
}

/// The modified earthquake; see the module documentation.
pub struct Earthquake {
    table: Tabulated,
    report: EarthquakeReport,
    params: EarthquakeParams,
}

impl Earthquake {
    /// Processes the source (steps 1–7) into a table trajectory about `home`.
    pub fn new(home: Vector6<f64>, params: EarthquakeParams) -> Result<Earthquake> {
        home_pose("earthquake.home", &home)?;
        let records: [Option<GroundMotion>; 3] = match &params.source {
            EarthquakeSource::Synthetic(s) => {
                [Some(synthetic_ground_motion(s, 0)?), Some(synthetic_ground_motion(s, 1)?), Some(synthetic_ground_motion(s, 2)?)]
            }
            EarthquakeSource::Records(r) => r.clone(),
        };
        let (table, report) = process(home, &records, &params)?;
        Ok(Earthquake { table, report, params })
    }

    /// What the processing did (window start, scale factors, binding limits, peaks).
    pub fn report(&self) -> &EarthquakeReport {
        &self.report
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &EarthquakeParams {
        &self.params
    }
}

impl Signal for Earthquake {
    fn sample(&self, t: f64) -> Reference {
        self.table.sample(t)
    }
    fn duration(&self) -> f64 {
        self.table.duration()
    }
}

fn check_params(p: &EarthquakeParams) -> Result<()> {
    time_span("earthquake.duration", p.duration)?;
    positive("earthquake.time_scale", p.time_scale, MAX_TIME_SCALE, "table time per record time")?;
    time_span("earthquake.grid_step", p.grid_step)?;
    in_range("earthquake.taper", p.taper, 0.0, MAX_DURATION, "s")?;
    ensure(
        p.ramp >= MIN_TIME && 2.0 * p.ramp <= p.duration,
        "earthquake.ramp",
        show(p.ramp),
        &format!("{} <= ramp <= duration / 2 = {} (s)", show(MIN_TIME), show(p.duration / 2.0)),
    )?;
    let [lo, hi] = p.band;
    positive("earthquake.band[0]", lo, MAX_FREQUENCY, "Hz")?;
    ensure(hi > lo && hi <= MAX_FREQUENCY, "earthquake.band[1]", show(hi), &format!("> band[0] = {} and <= {} (Hz)", show(lo), show(MAX_FREQUENCY)))?;
    ensure((1..=8).contains(&p.filter_order), "earthquake.filter_order", p.filter_order, "1..=8")?;
    ensure(p.baseline_order <= 3, "earthquake.baseline_order", p.baseline_order, "0..=3")?;
    for i in 0..3 {
        in_range(&format!("earthquake.displacement_limit[{i}]"), p.displacement_limit[i], 0.0, MAX_POSITION, "m")?;
        in_range(&format!("earthquake.acceleration_limit[{i}]"), p.acceleration_limit[i], 0.0, MAX_ACCELERATION, "m/s²")?;
    }
    if let Some(s) = p.start {
        in_range("earthquake.start", s, 0.0, MAX_DURATION, "s, record time")?;
    }
    Ok(())
}

// steps 1-7 of the module documentation
fn process(home: Vector6<f64>, records: &[Option<GroundMotion>; 3], p: &EarthquakeParams) -> Result<(Tabulated, EarthquakeReport)> {
    check_params(p)?;
    let present: Vec<&GroundMotion> = records.iter().flatten().collect();
    let first = present.first().ok_or_else(|| Error::Argument("earthquake.source: no record given; expected at least one of x, y, z".into()))?;
    let dt = first.dt;
    if let Some(other) = present.iter().find(|g| (g.dt - dt).abs() > 1e-9 * dt) {
        return Err(Error::Argument(format!(
            "earthquake.source: records have different time steps ({} s for {}, {} s for {}); resample them to one",
            dt, first.name, other.dt, other.name
        )));
    }
    // 1. time scale
    let dtp = dt * p.time_scale;
    let [f_lo, f_hi] = p.band;
    ensure(f_hi < 0.5 / dtp, "earthquake.band[1]", show(f_hi), &format!("< the record's Nyquist frequency 1/(2 dt time_scale) = {} (Hz)", show(0.5 / dtp)))?;
    // 2. window
    let n_w = (p.duration / dtp).round();
    ensure(
        n_w >= 16.0 && n_w <= MAX_SAMPLES as f64,
        "earthquake.duration",
        show(p.duration),
        &format!("16 ..= {MAX_SAMPLES} record steps of dt time_scale = {} s ({} ..= {} s)", show(dtp), show(16.0 * dtp), show(MAX_SAMPLES as f64 * dtp)),
    )?;
    let n_w = n_w as usize;
    let n_r = present.iter().map(|g| g.acceleration.len()).max().unwrap_or(0);
    let i0 = match p.start {
        Some(s) => {
            let i = (s / dt).round() as usize;
            ensure(i + 1 < n_r, "earthquake.start", s, &format!("< the record length {} (s)", dt * (n_r - 1) as f64))?;
            i
        }
        None => strongest_window(&present, n_w),
    };
    // sizes, computed in f64 and checked before anything is allocated: quiet padding on both
    // sides, the FFT length n, the refinement m of the output grid
    let n_pad = (f64::max(2.0, 4.0 / f_lo) / dtp).ceil();
    let n = (n_w as f64 + 2.0 * n_pad).log2().ceil().exp2();
    let ratio = dtp / (p.grid_step * (1.0 + 1e-12));
    let m = if ratio <= 1.0 { 1.0 } else { ratio.log2().ceil().exp2() };
    let points = n_w as f64 * m + 1.0;
    ensure(
        points <= MAX_SAMPLES as f64,
        "earthquake.grid_step",
        show(p.grid_step),
        &format!(
            "a grid of at most {MAX_SAMPLES} points over the duration {} s (this step gives {} points of {} s)",
            show(p.duration),
            show(points),
            show(dtp / m)
        ),
    )?;
    ensure(
        n * m <= MAX_FFT as f64,
        "earthquake.band[0]",
        show(f_lo),
        &format!(
            "a transform of at most {MAX_FFT} points: the padding of max(2 s, 4 / band[0]) = {} s on each side of the window \
             at the grid step {} s needs {} points; raise band[0] or grid_step",
            show(n_pad * dtp),
            show(dtp / m),
            show(n * m)
        ),
    )?;
    let (n_pad, m) = (n_pad as usize, m as usize);
    let n = (n_w + 2 * n_pad).next_power_of_two();
    let h = dtp / m as f64;
    let n_out = n_w * m + 1;
    let length = n_w as f64 * dtp;
    let mut pose = vec![Vector6::zeros(); n_out];
    let mut vel = vec![Vector6::zeros(); n_out];
    let mut acc = vec![Vector6::zeros(); n_out];
    let mut jerk = vec![Vector6::zeros(); n_out];
    for (dof, rec) in records.iter().enumerate() {
        let Some(rec) = rec else { continue };
        // 3. acceleration baseline and taper
        let end = (i0 + n_w).min(rec.acceleration.len());
        if i0 >= end {
            continue;
        }
        let seg = remove_baseline(&rec.acceleration[i0..end], p.baseline_order);
        let n_taper = ((p.taper / dtp).round() as usize).min(seg.len() / 2);
        let mut buf = vec![Complex::new(0.0, 0.0); n];
        for (j, a) in seg.iter().enumerate() {
            let from_end = seg.len() - 1 - j;
            let k = j.min(from_end);
            let taper = if k < n_taper { 0.5 * (1.0 - (PI * k as f64 / n_taper as f64).cos()) } else { 1.0 };
            buf[n_pad + j] = Complex::new(a * taper, 0.0);
        }
        // 4. band-pass, 5. integration
        fft(&mut buf, false);
        let period = n as f64 * dtp;
        let order = p.filter_order as i32;
        let mut disp = vec![Complex::new(0.0, 0.0); n];
        for k in 1..n {
            if k == n / 2 {
                continue; // Nyquist bin: far outside the band
            }
            let f = signed_index(k, n) / period;
            let af = f.abs();
            let hp = (af / f_lo).powi(order) / (1.0 + (af / f_lo).powi(2 * order)).sqrt();
            let lp = 1.0 / (1.0 + (af / f_hi).powi(2 * order)).sqrt();
            let w = TAU * f;
            disp[k] = -buf[k] * (hp * lp / (w * w));
        }
        let mut derivs = [vec![0.0; n_out], vec![0.0; n_out], vec![0.0; n_out], vec![0.0; n_out]];
        for (q, out) in derivs.iter_mut().enumerate() {
            let mut fine = vec![Complex::new(0.0, 0.0); n * m];
            for k in 1..n {
                if k == n / 2 {
                    continue;
                }
                let idx = signed_index(k, n);
                let iw = Complex::new(0.0, TAU * idx / period);
                let y = disp[k] * iw.powi(q as i32) / n as f64;
                let slot = if k < n / 2 { k } else { n * m - (n - k) };
                fine[slot] = y;
            }
            fft(&mut fine, true);
            for (j, o) in out.iter_mut().enumerate() {
                *o = fine[n_pad * m + j].re;
            }
        }
        // 6. displacement baseline: C³ window, Leibniz rule through jets
        for j in 0..n_out {
            let t = j as f64 * h;
            let w = window(t, length, p.ramp);
            let x = Jet::new(derivs[0][j], derivs[1][j], derivs[2][j], derivs[3][j]) * w;
            pose[j][dof] = x.v;
            vel[j][dof] = x.d1;
            acc[j][dof] = x.d2;
            jerk[j][dof] = x.d3;
        }
    }
    let mut table = Tabulated::on_grid(home, 0.0, h, pose, vel, acc, jerk);
    // 7. scaling
    let peaks = table.peaks(8);
    let mut scale = [0.0; 3];
    let mut binding = [BindingLimit::Off; 3];
    for i in 0..3 {
        let (dmax, amax) = (peaks[i][0], peaks[i][2]);
        let (dl, al) = (p.displacement_limit[i], p.acceleration_limit[i]);
        let Some(rec) = &records[i] else { continue };
        if dl == 0.0 || al == 0.0 {
            continue;
        }
        if !(dmax > 0.0 && amax > 0.0 && dmax.is_finite() && amax.is_finite()) {
            return Err(Error::Argument(format!(
                "earthquake: the {} record '{}' has no motion left after processing (peak displacement {} m, peak \
                 acceleration {} m/s²) in the window of {} s from {} s and the band {}–{} Hz; choose another start, \
                 duration or band, or set its displacement_limit or acceleration_limit to 0 to switch it off",
                ["x", "y", "z"][i],
                rec.name,
                show(dmax),
                show(amax),
                show(p.duration),
                show(i0 as f64 * dt),
                show(f_lo),
                show(f_hi)
            )));
        }
        let (kd, ka) = (dl / dmax, al / amax);
        if !(kd.is_finite() && ka.is_finite()) {
            return Err(Error::Argument(format!(
                "earthquake: the {} record '{}' is too small to scale to its limits (peak displacement {} m, peak acceleration \
                 {} m/s² after processing): scale the record up, or set its displacement_limit or acceleration_limit to 0",
                ["x", "y", "z"][i],
                rec.name,
                show(dmax),
                show(amax)
            )));
        }
        (scale[i], binding[i]) = if kd <= ka { (kd, BindingLimit::Displacement) } else { (ka, BindingLimit::Acceleration) };
    }
    for i in 0..3 {
        table.scale_dof(i, scale[i]);
    }
    let report = EarthquakeReport {
        names: [0, 1, 2].map(|i| records[i].as_ref().map(|r| r.name.clone()).unwrap_or_default()),
        start: i0 as f64 * dt,
        scale,
        binding,
        peak_displacement: [0, 1, 2].map(|i| peaks[i][0] * scale[i]),
        peak_acceleration: [0, 1, 2].map(|i| peaks[i][2] * scale[i]),
        grid_step: h,
    };
    Ok((table, report))
}

// start index of the n_w-sample window holding the most energy Σ a² of all components
fn strongest_window(records: &[&GroundMotion], n_w: usize) -> usize {
    let n_r = records.iter().map(|g| g.acceleration.len()).max().unwrap_or(0);
    if n_r <= n_w {
        return 0;
    }
    let mut prefix = vec![0.0; n_r + 1];
    for k in 0..n_r {
        let e: f64 = records.iter().map(|g| g.acceleration.get(k).map_or(0.0, |a| a * a)).sum();
        prefix[k + 1] = prefix[k] + e;
    }
    (0..=n_r - n_w).max_by(|&a, &b| (prefix[a + n_w] - prefix[a]).total_cmp(&(prefix[b + n_w] - prefix[b])).then(b.cmp(&a))).unwrap_or(0)
}

// samples minus their least-squares polynomial of the given degree in u ∈ [-1, 1]
fn remove_baseline(seg: &[f64], degree: usize) -> Vec<f64> {
    let n = seg.len();
    let deg = degree.min(n.saturating_sub(1));
    let u = |j: usize| if n > 1 { 2.0 * j as f64 / (n - 1) as f64 - 1.0 } else { 0.0 };
    let m = deg + 1;
    let mut ata = nalgebra::DMatrix::<f64>::zeros(m, m);
    let mut atb = nalgebra::DVector::<f64>::zeros(m);
    for (j, a) in seg.iter().enumerate() {
        let x = u(j);
        let powers: Vec<f64> = (0..m).map(|k| x.powi(k as i32)).collect();
        for r in 0..m {
            atb[r] += powers[r] * a;
            for c in 0..m {
                ata[(r, c)] += powers[r] * powers[c];
            }
        }
    }
    let coef = ata.lu().solve(&atb).unwrap_or_else(|| nalgebra::DVector::zeros(m));
    seg.iter()
        .enumerate()
        .map(|(j, a)| {
            let x = u(j);
            a - (0..m).map(|k| coef[k] * x.powi(k as i32)).sum::<f64>()
        })
        .collect()
}
