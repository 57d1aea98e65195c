//! Output quantization (seed §3.3.2 f and the paragraph after it): the two digitizations the
//! seed contrasts.
//!
//! - [`QuantMode::Accumulating`] — frequency-output sensors (RLG/FOG pulse counting, V/F
//!   converters): the true increment is accumulated and whole LSBs are emitted, the remainder
//!   carried. The *cumulative* output error equals the carried remainder, `|r| ≤ ½ LSB`
//!   forever.
//! - [`QuantMode::Independent`] — a per-sample A/D conversion of the rate: each sample is
//!   rounded on its own; the errors (≈ uniform, variance `LSB²/12` for inputs that are busy on
//!   the LSB scale) add up, so the variance of the cumulative error grows linearly with time.

/// How a sensor's output is digitized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QuantMode {
    /// No quantization.
    None,
    /// Carry-the-remainder on the increment; `lsb` in increment units (rad or m/s).
    Accumulating { lsb: f64 },
    /// Independent rounding of each rate sample; `lsb` in rate units (rad/s or m/s²).
    Independent { lsb: f64 },
}

/// Accumulating quantizer state: the carried remainder (increment units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Accumulator {
    /// True cumulative input minus cumulative output, always in `[−½ LSB, ½ LSB]`.
    pub remainder: f64,
}

impl Accumulator {
    /// Adds the true increment `x` and returns the emitted whole-LSB increment.
    #[inline]
    pub fn push(&mut self, x: f64, lsb: f64) -> f64 {
        let total = self.remainder + x;
        let out = (total / lsb).round() * lsb;
        self.remainder = total - out;
        out
    }
}

/// Independent rounding of one sample to the nearest multiple of `lsb`.
#[inline]
pub fn round_to(x: f64, lsb: f64) -> f64 {
    (x / lsb).round() * lsb
}
