//! The ranges of signal parameters and samples, and the checks that hold them.
//!
//! Every signal constructor checks each parameter against its range before anything is
//! sized from it, and every count derived from the parameters (grid points, FFT length,
//! samples, poses checked) against a cap. A value outside is an [`Error::Argument`] naming the
//! parameter, the value and the range; a defect of a file is an [`Error::File`].
//!
//! | quantity | range |
//! |---|---|
//! | lengths of signals, times | 0 ≤ t ≤ [`MAX_DURATION`] = 10⁶ s (11.6 days) |
//! | ramps, periods, move, rise and approach times, steps between samples | ≥ [`MIN_TIME`] = 1 µs |
//! | positions, offsets, radii, amplitudes, home coordinates | \|x\| ≤ [`MAX_POSITION`] = 10 m or rad |
//! | velocities | \|v\| ≤ [`MAX_VELOCITY`] = 10³ m/s or rad/s |
//! | accelerations (commanded or of the ground) | \|a\| ≤ [`MAX_ACCELERATION`] = 10⁶ m/s² or rad/s² |
//! | the peak a synthetic ground motion is scaled to | ≥ [`MIN_PEAK_ACCELERATION`] = 10⁻⁹ m/s² |
//! | jerks | \|j\| ≤ [`MAX_JERK`] = 10⁹ m/s³ or rad/s³ |
//! | frequencies | ≤ [`MAX_FREQUENCY`] = 10⁴ Hz |
//! | samples of a trajectory or a record, grid points of a signal | ≤ [`MAX_SAMPLES`] = 10⁶ |
//! | poses evaluated in one call (sampling, feasibility) | ≤ [`MAX_EVALUATIONS`] = 10⁷ |
//!
//! The bounds lie far outside anything a motion table does (a table moves by centimetres at
//! up to a few m/s and tens of m/s², up to some hundred Hz); they keep the arithmetic of every
//! signal finite, bound the memory a signal takes (a grid point or sample holds pose,
//! velocity, acceleration and jerk: 192 bytes, so at most about 200 MB), and catch values
//! given in the wrong unit (millimetres read as metres).

use super::ensure;
use crate::error::Result;
use nalgebra::Vector6;

/// Longest signal, latest time (s).
pub const MAX_DURATION: f64 = 1e6;
/// Shortest ramp, period, move, rise or approach time, and shortest step between samples (s).
pub const MIN_TIME: f64 = 1e-6;
/// Largest position, offset, radius or amplitude (m or rad) and largest home coordinate.
pub const MAX_POSITION: f64 = 10.0;
/// Largest velocity of a tabulated sample (m/s or rad/s).
pub const MAX_VELOCITY: f64 = 1e3;
/// Largest acceleration: of a tabulated sample, of a sweep, of an earthquake limit, of a
/// ground-motion sample (m/s² or rad/s²).
pub const MAX_ACCELERATION: f64 = 1e6;
/// Smallest peak of a synthetic ground acceleration (m/s²): below a nano-g no instrument
/// records motion, and a record scaled to round-off (subnormal numbers) has no shape left to
/// scale back up to the earthquake's limits.
pub const MIN_PEAK_ACCELERATION: f64 = 1e-9;
/// Largest jerk of a tabulated sample (m/s³ or rad/s³).
pub const MAX_JERK: f64 = 1e9;
/// Largest frequency (Hz).
pub const MAX_FREQUENCY: f64 = 1e4;
/// Most samples of a trajectory or a record, most grid points of a signal.
pub const MAX_SAMPLES: usize = 1_000_000;
/// Most poses evaluated in one call ([`super::sample_all`], [`super::check_feasibility`]).
pub const MAX_EVALUATIONS: usize = 10_000_000;

/// A number as messages show it: plain for ordinary magnitudes, `1.6e301` style (at most
/// seven significant digits) otherwise.
pub(crate) fn show(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-3..1e5).contains(&a) {
        let text = format!("{v:.6e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        format!("{}e{exponent}", mantissa.trim_end_matches('0').trim_end_matches('.'))
    } else {
        format!("{v}")
    }
}

/// `lo <= v <= hi` (NaN fails): `name = v: expected lo ..= hi (unit)`.
pub(crate) fn in_range(name: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
    ensure(v >= lo && v <= hi, name, show(v), &format!("{} ..= {} ({unit})", show(lo), show(hi)))
}

/// `0 < v <= hi` (NaN fails).
pub(crate) fn positive(name: &str, v: f64, hi: f64, unit: &str) -> Result<()> {
    ensure(v > 0.0 && v <= hi, name, show(v), &format!("> 0 and <= {} ({unit})", show(hi)))
}

/// A time parameter that sets a rate: `MIN_TIME <= v <= MAX_DURATION` (s).
pub(crate) fn time_span(name: &str, v: f64) -> Result<()> {
    in_range(name, v, MIN_TIME, MAX_DURATION, "s")
}

/// The length of a signal derived from its parameters: at most [`MAX_DURATION`].
pub(crate) fn total_length(name: &str, length: f64, from: &str) -> Result<()> {
    ensure(length <= MAX_DURATION, name, show(length), &format!("a signal of at most {} s ({from})", show(MAX_DURATION)))
}

/// A pose given as the home of a signal: six finite numbers, each |x| <= [`MAX_POSITION`].
pub(crate) fn home_pose(name: &str, p: &Vector6<f64>) -> Result<()> {
    ensure(p.iter().all(|x| x.abs() <= MAX_POSITION), name, format!("{:?}", p.as_slice()), &format!("six finite numbers, each |x| <= {MAX_POSITION} (m, rad)"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_value_and_range() {
        let e = in_range("a.b", f64::NAN, 0.0, 1e6, "s").unwrap_err().to_string();
        assert_eq!(e, "argument: a.b = NaN: expected 0 ..= 1e6 (s)");
        let e = positive("r", 0.0, 10.0, "m").unwrap_err().to_string();
        assert_eq!(e, "argument: r = 0: expected > 0 and <= 10 (m)");
        assert_eq!((show(1.5999999999999998e301), show(-2.5e-7), show(0.25)), ("1.6e301".into(), "-2.5e-7".into(), "0.25".into()));
        assert!(positive("r", 10.0, 10.0, "m").is_ok() && in_range("t", 1e-6, 1e-6, 1.0, "s").is_ok());
        let e = total_length("s length", 2e6, "a + b").unwrap_err().to_string();
        assert!(e.contains("s length = 2e6") && e.contains("at most 1e6 s (a + b)"), "{e}");
        assert!(home_pose("h", &Vector6::new(0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0)).is_err());
    }
}
