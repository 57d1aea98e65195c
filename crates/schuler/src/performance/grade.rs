//! Accuracy grades of seed Table 3.2 (§3.8.3): high, medium and low accuracy INS, with the
//! gyro and accelerometer levels "compatible with the standards".
//!
//! | grade  | INS CEP rate | gyroscopes  | accelerometers |
//! |--------|--------------|-------------|----------------|
//! | high   | ≤ 10⁻¹ nmi/h | ≤ 10⁻³ deg/h | ≤ 10⁻⁷ g      |
//! | medium | ≈ 1 nmi/h    | ≈ 10⁻² deg/h | ≈ 10⁻⁶ g      |
//! | low    | ≥ 10 nmi/h   | ≥ 10⁻¹ deg/h | ≥ 10⁻⁵ g      |
//!
//! The text (§3.8.3) says "in the order of 0.1 nmi/h or better", "in the order of 1 nmi/h",
//! "in the order of 10 nmi/h or worse": a value is classified by its **order of magnitude**,
//! i.e. by the nearest of the three nominal decades on a log scale. The boundaries are the
//! geometric midpoints √10 × nominal: high below 10^−0.5 ≈ 0.316 nmi/h, medium up to
//! 10^0.5 ≈ 3.16 nmi/h, low above (gyros: 3.16·10⁻³ and 3.16·10⁻² deg/h; accelerometers
//! 3.16·10⁻⁷ and 3.16·10⁻⁶ g).

use super::M_S_PER_NMI_H;
use crate::error::{check_finite, Error, Result};

/// Accuracy grade of Table 3.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Grade {
    /// CEP rate in the order of 0.1 nmi/h or better.
    High,
    /// In the order of 1 nmi/h.
    Medium,
    /// In the order of 10 nmi/h or worse.
    Low,
}

impl Grade {
    /// Lower-case name: "high", "medium", "low".
    pub fn name(self) -> &'static str {
        match self {
            Grade::High => "high",
            Grade::Medium => "medium",
            Grade::Low => "low",
        }
    }

    /// Nominal CEP rate of the grade in Table 3.2, nmi/h (0.1, 1, 10).
    pub fn nominal_cep_rate_nmi_h(self) -> f64 {
        match self {
            Grade::High => 0.1,
            Grade::Medium => 1.0,
            Grade::Low => 10.0,
        }
    }
}

/// Grade of `value` ≥ 0 whose medium nominal is `medium` (same unit; high is medium/10, low is
/// medium·10): nearest decade on a log scale, boundaries medium/√10 and medium·√10.
fn by_decade(arg: &'static str, value: f64, medium: f64) -> Result<Grade> {
    check_finite(arg, &[value])?;
    if value < 0.0 {
        return Err(Error::OutOfRange {
            arg,
            message: format!("must be >= 0, got {value}"),
        });
    }
    let root10 = 10f64.sqrt();
    Ok(if value < medium / root10 {
        Grade::High
    } else if value < medium * root10 {
        Grade::Medium
    } else {
        Grade::Low
    })
}

/// Grade of an INS by its free-inertial CEP rate `rate` (m/s, ≥ 0).
pub fn classify_cep_rate(rate: f64) -> Result<Grade> {
    by_decade("rate", rate, M_S_PER_NMI_H)
}

/// Grade of a gyro by its bias `bias` (rad/s, magnitude ≥ 0); medium nominal 0.01 deg/h.
pub fn classify_gyro_bias(bias: f64) -> Result<Grade> {
    by_decade("bias", bias, 1e-2_f64.to_radians() / 3600.0)
}

/// Grade of an accelerometer by its bias `bias` (m/s², ≥ 0); medium nominal 10⁻⁶ g with
/// g = 9.80665 m/s² (the table rounds it to 9.8; the decade is the same).
pub fn classify_accel_bias(bias: f64) -> Result<Grade> {
    by_decade("bias", bias, 1e-6 * 9.806_65)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cep_rate_decades() {
        let nmi_h = M_S_PER_NMI_H;
        assert_eq!(classify_cep_rate(0.0).unwrap(), Grade::High);
        assert_eq!(classify_cep_rate(0.1 * nmi_h).unwrap(), Grade::High);
        assert_eq!(classify_cep_rate(0.31 * nmi_h).unwrap(), Grade::High);
        assert_eq!(classify_cep_rate(0.32 * nmi_h).unwrap(), Grade::Medium);
        assert_eq!(classify_cep_rate(1.0 * nmi_h).unwrap(), Grade::Medium);
        assert_eq!(classify_cep_rate(3.16 * nmi_h).unwrap(), Grade::Medium);
        assert_eq!(classify_cep_rate(3.17 * nmi_h).unwrap(), Grade::Low);
        assert_eq!(classify_cep_rate(100.0 * nmi_h).unwrap(), Grade::Low);
        assert!(classify_cep_rate(-1.0).is_err());
        assert!(classify_cep_rate(f64::NAN).is_err());
    }

    #[test]
    fn sensor_decades() {
        let dph = 1f64.to_radians() / 3600.0;
        assert_eq!(classify_gyro_bias(1e-3 * dph).unwrap(), Grade::High);
        assert_eq!(classify_gyro_bias(1e-2 * dph).unwrap(), Grade::Medium);
        assert_eq!(classify_gyro_bias(1e-1 * dph).unwrap(), Grade::Low);
        let g = 9.806_65;
        assert_eq!(classify_accel_bias(1e-7 * g).unwrap(), Grade::High);
        assert_eq!(classify_accel_bias(1e-6 * g).unwrap(), Grade::Medium);
        assert_eq!(classify_accel_bias(1e-5 * g).unwrap(), Grade::Low);
    }
}
