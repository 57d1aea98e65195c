//! The one error type of the core. Every fallible public function returns [`Result`].

use thiserror::Error;

/// Errors of the schuler core. Input errors name the argument and the expected form so the
/// bindings can pass the message through unchanged.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// An argument has the wrong length or shape.
    #[error("`{arg}` must have {expected}, got {got}")]
    Shape {
        arg: &'static str,
        expected: String,
        got: String,
    },
    /// An argument holds NaN or infinity.
    #[error("`{arg}` must be finite, got {value} at index {index}")]
    NonFinite {
        arg: &'static str,
        index: usize,
        value: f64,
    },
    /// An argument lies outside its domain (e.g. |lat| > π/2).
    #[error("`{arg}` out of range: {message}")]
    OutOfRange { arg: &'static str, message: String },
    /// An iterative algorithm did not converge.
    #[error("{what} did not converge: {message}")]
    NoConvergence { what: &'static str, message: String },
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

/// Refuses NaN and infinity in `values`, naming `arg` and the first bad index.
pub fn check_finite(arg: &'static str, values: &[f64]) -> Result<()> {
    if all_finite(values) {
        return Ok(());
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            arg,
            index,
            value: values[index],
        }),
    }
}

/// Whether every value is finite: `0 · x` is 0 for finite `x` and NaN for NaN/±inf, and eight
/// independent sums let the loop vectorise (no early exit): ~0.3 instructions per value on
/// long slices, against ~4 for `position`.
#[inline]
fn all_finite(values: &[f64]) -> bool {
    if values.len() < 16 {
        return values.iter().all(|v| v.is_finite()); // single items: no set-up cost
    }
    let mut acc = [0.0f64; 8];
    let chunks = values.chunks_exact(8);
    let tail = chunks.remainder();
    for c in chunks {
        for k in 0..8 {
            acc[k] += 0.0 * c[k];
        }
    }
    let t: f64 = tail.iter().map(|v| 0.0 * v).sum();
    (acc.iter().sum::<f64>() + t) == 0.0
}

/// Refuses a geodetic latitude outside [−π/2, π/2] (and NaN).
pub fn check_latitude(arg: &'static str, lat: f64) -> Result<()> {
    if lat.is_finite() && lat.abs() <= std::f64::consts::FRAC_PI_2 {
        Ok(())
    } else {
        Err(Error::OutOfRange {
            arg,
            message: format!("latitude must lie in [-pi/2, pi/2] rad, got {lat}"),
        })
    }
}

/// Refuses a slice whose length is not a multiple of `width` (row-major (n, width) data).
pub fn check_rows(arg: &'static str, values: &[f64], width: usize) -> Result<usize> {
    if values.len().is_multiple_of(width) {
        Ok(values.len() / width)
    } else {
        Err(Error::Shape {
            arg,
            expected: format!("a length that is a multiple of {width} (rows of {width})"),
            got: format!("length {}", values.len()),
        })
    }
}

/// Refuses a slice whose length is not `len`.
pub fn check_len(arg: &'static str, values: &[f64], len: usize) -> Result<()> {
    if values.len() == len {
        Ok(())
    } else {
        Err(Error::Shape {
            arg,
            expected: format!("length {len}"),
            got: format!("length {}", values.len()),
        })
    }
}

/// Refuses a row-major slice that is not exactly `n` rows of `width`.
pub fn check_n_rows(arg: &'static str, values: &[f64], width: usize, n: usize) -> Result<()> {
    let rows = check_rows(arg, values, width)?;
    if rows == n {
        Ok(())
    } else {
        Err(Error::Shape {
            arg,
            expected: format!("{n} rows of {width}"),
            got: format!("{rows} rows"),
        })
    }
}
