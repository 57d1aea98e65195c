//! Scale factors, input-axis misalignments and biases of a cluster of `N` sensors (seed
//! §3.4.1, Eqs. 3.1–3.4).
//!
//! Forward model, rows `i = 1..N`, input `z_in` a body-frame 3-vector (rad/s or m/s²):
//!
//! `z_out = M z_in + b`, with row `m_i = (1 + s_i) (a_i + μ_i)`,
//!
//! `a_i` the nominal unit input axis (body frame), `s_i` the scale-factor error, `μ_i` the
//! misalignment (small angles, rad: for a triad with `a_i = e_i`, `μ_i` holds the off-diagonal
//! `m_ij` of Fig. 3.4) and `b` the *output* bias (the output at zero input).
//!
//! The seed prints Eq. 3.1 as `z_out = M (z_in + b_z)`, i.e. an input-referred bias, while
//! calling `b_z` the "sensor output biases"; the two agree with `b = M b_z`. Eq. 3.3
//! (`z_in = M⁻¹ z_out − b_z`) is the inverse of the printed Eq. 3.1. Here the bias is the
//! output bias throughout, and the compensation is `z_in = M† (z_out − b)` (Eq. 3.4 with
//! `b_z = M† b`).

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// Builds `M` (N×3, row-major) from nominal axes (N×3), scale-factor errors (N,
/// dimensionless) and misalignments (N×3, rad): `m_i = (1 + s_i)(a_i + μ_i)`.
pub fn build_m(axes: &[f64], scale: &[f64], misalignment: &[f64]) -> Result<Vec<f64>> {
    let n = crate::error::check_rows("axes", axes, 3)?;
    expect_len("scale_factor", scale, n)?;
    expect_len("misalignment", misalignment, 3 * n)?;
    let mut m = vec![0.0; 3 * n];
    for i in 0..n {
        for j in 0..3 {
            m[3 * i + j] = (1.0 + scale[i]) * (axes[3 * i + j] + misalignment[3 * i + j]);
        }
    }
    Ok(m)
}

/// Unit input axes of `n ≥ 3` sensors on a cone about body `z`, at the half-angle
/// `acos(1/√3) = 54.7356°` and azimuths `2πk/n`: for this angle `Σ a_i a_iᵀ = (n/3) I`
/// (isotropic, e.g. the 6-sensor dodecahedral-class skewed cluster). Row-major N×3.
pub fn cone_axes(n: usize) -> Result<Vec<f64>> {
    if n < 3 {
        return Err(Error::OutOfRange { arg: "n", message: format!("a skewed cluster needs n >= 3 sensors, got {n}") });
    }
    let c = (1.0f64 / 3.0).sqrt();
    let s = (2.0f64 / 3.0).sqrt();
    let mut a = Vec::with_capacity(3 * n);
    for k in 0..n {
        let az = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        a.extend_from_slice(&[s * az.cos(), s * az.sin(), c]);
    }
    Ok(a)
}

/// Moore–Penrose pseudo-inverse `M†` (3×N, row-major) of `M` (N×3), refusing rank < 3.
pub fn pseudo_inverse(m: &[f64]) -> Result<Vec<f64>> {
    let n = crate::error::check_rows("m", m, 3)?;
    let mm = DMatrix::from_row_slice(n, 3, m);
    let svd = mm.clone().svd(true, true);
    let smax = svd.singular_values.max();
    if n < 3 || svd.singular_values.min() <= 1e-12 * smax {
        return Err(Error::OutOfRange { arg: "m", message: "input axes must span 3-D (rank 3)".into() });
    }
    let p = svd.pseudo_inverse(1e-12 * smax).map_err(|e| Error::OutOfRange { arg: "m", message: e.to_string() })?;
    let mut out = vec![0.0; 3 * n];
    for r in 0..3 {
        for c in 0..n {
            out[r * n + c] = p[(r, c)];
        }
    }
    Ok(out)
}

/// Compensation of Eq. 3.4 with output bias: `z_in = M† (z_out − b)` for rows of `z_out`
/// (n×N, row-major); returns n×3 body-frame inputs.
pub fn compensate(m: &[f64], bias: &[f64], z_out: &[f64]) -> Result<Vec<f64>> {
    let nsens = crate::error::check_rows("m", m, 3)?;
    expect_len("bias", bias, nsens)?;
    let rows = crate::error::check_rows("z_out", z_out, nsens)?;
    let p = DMatrix::from_row_slice(3, nsens, &pseudo_inverse(m)?);
    let b = DVector::from_column_slice(bias);
    let mut out = Vec::with_capacity(3 * rows);
    for r in 0..rows {
        let z = DVector::from_column_slice(&z_out[r * nsens..(r + 1) * nsens]) - &b;
        let x = &p * z;
        out.extend_from_slice(x.as_slice());
    }
    Ok(out)
}

/// Refuses a slice whose length is not `n`, naming the argument.
pub(crate) fn expect_len(arg: &'static str, v: &[f64], n: usize) -> Result<()> {
    if v.len() == n {
        Ok(())
    } else {
        Err(Error::Shape { arg, expected: format!("length {n}"), got: format!("length {}", v.len()) })
    }
}
