//! Batched forms of every conversion over flat row-major slices: `n × 3` (vectors), `n × 4`
//! (scalar-first quaternions), `n × 9` (3×3 DCMs, row-major: `[c11, c12, c13, c21, …]`), and `n`
//! (one Euler angle per slice). Each function validates its input (length, finite values, unit
//! quaternions within [`UNIT_TOLERANCE`](super::UNIT_TOLERANCE), rotation matrices via [`check_dcm`]) and writes into
//! `out`, allocating nothing per item. On error `out` may be partly written.
//!
//! nalgebra matrices are column-major: rows are read with `Matrix3::from_row_slice` and written
//! back row by row.

use nalgebra::{Matrix3, Vector3};

use super::bortz::bortz_rate;
use super::dcm::{check_dcm, dcm_from_quat, quat_from_dcm};
use super::euler::{dcm_from_euler, euler_from_dcm, quat_from_euler, Euler};
use super::quaternion::{quat_multiply, Quat};
use super::rotvec::{dcm_from_rotvec, quat_from_rotvec, rotvec_from_dcm, rotvec_from_quat};
use crate::error::{check_finite, check_rows};
use crate::{Error, Result};

/// Number of rows of a finite row-major input of `width` columns.
fn input_rows(arg: &'static str, data: &[f64], width: usize) -> Result<usize> {
    let n = check_rows(arg, data, width)?;
    check_finite(arg, data)?;
    Ok(n)
}

fn same_rows(arg: &'static str, n: usize, got: usize, width: usize) -> Result<()> {
    if n == got {
        Ok(())
    } else {
        Err(Error::Shape {
            arg,
            expected: format!("{n} rows of {width} (the row count of the other inputs)"),
            got: format!("{got} rows"),
        })
    }
}

fn output_len(out: &[f64], n: usize, width: usize) -> Result<()> {
    same_rows("out", n, out.len() / width, width)?;
    if !out.len().is_multiple_of(width) {
        return Err(Error::Shape {
            arg: "out",
            expected: format!("length {}", n * width),
            got: format!("length {}", out.len()),
        });
    }
    Ok(())
}

/// Checks `input` (rows of `win`, finite) and `out` (as many rows of `wout`), then calls
/// `f(row index, input row, output row)` row by row: the loop every unary batch shares.
#[inline]
fn map_rows(
    arg: &'static str,
    input: &[f64],
    (win, wout): (usize, usize),
    out: &mut [f64],
    mut f: impl FnMut(usize, &[f64], &mut [f64]) -> Result<()>,
) -> Result<()> {
    let n = input_rows(arg, input, win)?;
    output_len(out, n, wout)?;
    for (i, (s, o)) in input
        .chunks_exact(win)
        .zip(out.chunks_exact_mut(wout))
        .enumerate()
    {
        f(i, s, o)?;
    }
    Ok(())
}

/// Prefixes a per-item error with its row index.
fn at_row(i: usize, e: Error) -> Error {
    match e {
        Error::OutOfRange { arg, message } => Error::OutOfRange {
            arg,
            message: format!("row {i}: {message}"),
        },
        other => other,
    }
}

fn read_quat(s: &[f64]) -> Quat {
    Quat::new(s[0], s[1], s[2], s[3])
}

fn read_unit_quat(arg: &'static str, i: usize, s: &[f64]) -> Result<Quat> {
    read_quat(s).unit_checked(arg).map_err(|e| at_row(i, e))
}

fn read_dcm(arg: &'static str, i: usize, s: &[f64]) -> Result<Matrix3<f64>> {
    let c = Matrix3::from_row_slice(s);
    check_dcm(arg, &c).map_err(|e| at_row(i, e))?;
    Ok(c)
}

fn write_quat(out: &mut [f64], q: Quat) {
    out.copy_from_slice(&q.to_array());
}

fn write_dcm(out: &mut [f64], c: &Matrix3<f64>) {
    for r in 0..3 {
        for k in 0..3 {
            out[3 * r + k] = c[(r, k)];
        }
    }
}

fn write_vec(out: &mut [f64], v: &Vector3<f64>) {
    out.copy_from_slice(v.as_slice());
}

fn euler_rows(roll: &[f64], pitch: &[f64], yaw: &[f64]) -> Result<usize> {
    let n = input_rows("roll", roll, 1)?;
    same_rows("pitch", n, input_rows("pitch", pitch, 1)?, 1)?;
    same_rows("yaw", n, input_rows("yaw", yaw, 1)?, 1)?;
    Ok(n)
}

fn write_euler(i: usize, e: Euler, roll: &mut [f64], pitch: &mut [f64], yaw: &mut [f64]) {
    roll[i] = e.roll;
    pitch[i] = e.pitch;
    yaw[i] = e.yaw;
}

fn euler_outputs(n: usize, roll: &[f64], pitch: &[f64], yaw: &[f64]) -> Result<()> {
    for (name, s) in [("roll_out", roll), ("pitch_out", pitch), ("yaw_out", yaw)] {
        same_rows(name, n, s.len(), 1)?;
    }
    Ok(())
}

/// `c_nb = Rz(yaw) Ry(pitch) Rx(roll)` for each of `n` angle triples (rad, slices of length n);
/// `out` is n × 9 row-major (`v_n = c_nb · v_b`).
pub fn dcm_from_euler_batch(
    roll: &[f64],
    pitch: &[f64],
    yaw: &[f64],
    out: &mut [f64],
) -> Result<()> {
    let n = euler_rows(roll, pitch, yaw)?;
    output_len(out, n, 9)?;
    let angles = roll.iter().zip(pitch).zip(yaw);
    for (o, ((&roll, &pitch), &yaw)) in out.chunks_exact_mut(9).zip(angles) {
        write_dcm(o, &dcm_from_euler(&Euler { roll, pitch, yaw }));
    }
    Ok(())
}

/// `q_nb` (n × 4, scalar first, `q0 ≥ 0`) of n Z-Y-X angle triples (rad).
pub fn quat_from_euler_batch(
    roll: &[f64],
    pitch: &[f64],
    yaw: &[f64],
    out: &mut [f64],
) -> Result<()> {
    let n = euler_rows(roll, pitch, yaw)?;
    output_len(out, n, 4)?;
    let angles = roll.iter().zip(pitch).zip(yaw);
    for (o, ((&roll, &pitch), &yaw)) in out.chunks_exact_mut(4).zip(angles) {
        write_quat(o, quat_from_euler(&Euler { roll, pitch, yaw }));
    }
    Ok(())
}

/// Z-Y-X Euler angles (rad, three slices of length n) of n row-major DCMs `c_nb` (n × 9).
pub fn euler_from_dcm_batch(
    c_nb: &[f64],
    roll: &mut [f64],
    pitch: &mut [f64],
    yaw: &mut [f64],
) -> Result<()> {
    let n = input_rows("c_nb", c_nb, 9)?;
    euler_outputs(n, roll, pitch, yaw)?;
    for (i, s) in c_nb.chunks_exact(9).enumerate() {
        write_euler(
            i,
            euler_from_dcm(&read_dcm("c_nb", i, s)?),
            roll,
            pitch,
            yaw,
        );
    }
    Ok(())
}

/// Z-Y-X Euler angles (rad) of n unit quaternions `q_nb` (n × 4, scalar first).
pub fn euler_from_quat_batch(
    q: &[f64],
    roll: &mut [f64],
    pitch: &mut [f64],
    yaw: &mut [f64],
) -> Result<()> {
    let n = input_rows("q", q, 4)?;
    euler_outputs(n, roll, pitch, yaw)?;
    for (i, s) in q.chunks_exact(4).enumerate() {
        write_euler(
            i,
            euler_from_dcm(&dcm_from_quat(read_unit_quat("q", i, s)?)),
            roll,
            pitch,
            yaw,
        );
    }
    Ok(())
}

/// Unit quaternions (n × 4, `q0 ≥ 0`) of n row-major rotation matrices `c` (n × 9).
pub fn quat_from_dcm_batch(c: &[f64], out: &mut [f64]) -> Result<()> {
    map_rows("c", c, (9, 4), out, |i, s, o| {
        write_quat(o, quat_from_dcm(&read_dcm("c", i, s)?));
        Ok(())
    })
}

/// Row-major DCMs (n × 9) of n unit quaternions `q` (n × 4), `c · v = q ⊗ v ⊗ q*`.
pub fn dcm_from_quat_batch(q: &[f64], out: &mut [f64]) -> Result<()> {
    map_rows("q", q, (4, 9), out, |i, s, o| {
        write_dcm(o, &dcm_from_quat(read_unit_quat("q", i, s)?));
        Ok(())
    })
}

/// Unit quaternions (n × 4) of n rotation vectors `rv` (n × 3, rad): `q = exp(rv)`.
pub fn quat_from_rotvec_batch(rv: &[f64], out: &mut [f64]) -> Result<()> {
    map_rows("rv", rv, (3, 4), out, |_, s, o| {
        write_quat(o, quat_from_rotvec(&Vector3::from_column_slice(s)));
        Ok(())
    })
}

/// Rotation vectors (n × 3, rad, angle ≤ π) of n unit quaternions `q` (n × 4).
pub fn rotvec_from_quat_batch(q: &[f64], out: &mut [f64]) -> Result<()> {
    map_rows("q", q, (4, 3), out, |i, s, o| {
        write_vec(o, &rotvec_from_quat(read_unit_quat("q", i, s)?));
        Ok(())
    })
}

/// Row-major DCMs (n × 9) of n rotation vectors `rv` (n × 3, rad): `c = exp([rv×])`.
pub fn dcm_from_rotvec_batch(rv: &[f64], out: &mut [f64]) -> Result<()> {
    map_rows("rv", rv, (3, 9), out, |_, s, o| {
        write_dcm(o, &dcm_from_rotvec(&Vector3::from_column_slice(s)));
        Ok(())
    })
}

/// Rotation vectors (n × 3, rad, angle ≤ π) of n row-major rotation matrices `c` (n × 9).
pub fn rotvec_from_dcm_batch(c: &[f64], out: &mut [f64]) -> Result<()> {
    map_rows("c", c, (9, 3), out, |i, s, o| {
        write_vec(o, &rotvec_from_dcm(&read_dcm("c", i, s)?));
        Ok(())
    })
}

/// Hamilton products `p ⊗ q` row by row (n × 4 each; any finite quaternions).
pub fn quat_multiply_batch(p: &[f64], q: &[f64], out: &mut [f64]) -> Result<()> {
    let n = input_rows("p", p, 4)?;
    same_rows("q", n, input_rows("q", q, 4)?, 4)?;
    output_len(out, n, 4)?;
    for ((a, b), o) in p
        .chunks_exact(4)
        .zip(q.chunks_exact(4))
        .zip(out.chunks_exact_mut(4))
    {
        write_quat(o, quat_multiply(read_quat(a), read_quat(b)));
    }
    Ok(())
}

/// Conjugates `[q0, −q1, −q2, −q3]` row by row (n × 4; any finite quaternions).
pub fn quat_conjugate_batch(q: &[f64], out: &mut [f64]) -> Result<()> {
    map_rows("q", q, (4, 4), out, |_, s, o| {
        write_quat(o, read_quat(s).conjugate());
        Ok(())
    })
}

/// `q / |q|` row by row (n × 4); refuses a zero-norm row, naming `q` and the row.
pub fn quat_normalize_batch(q: &[f64], out: &mut [f64]) -> Result<()> {
    map_rows("q", q, (4, 4), out, |i, s, o| {
        write_quat(
            o,
            read_quat(s)
                .normalize_named("q")
                .map_err(|e| at_row(i, e))?,
        );
        Ok(())
    })
}

/// Rotated vectors `q ⊗ v ⊗ q*` (n × 3, units of `v`) of n unit quaternions `q` (n × 4) and
/// vectors `v` (n × 3): with `q = q_nb`, `v_n = q_nb ⊗ v_b ⊗ q_nb*`.
pub fn quat_rotate_batch(q: &[f64], v: &[f64], out: &mut [f64]) -> Result<()> {
    let n = input_rows("q", q, 4)?;
    same_rows("v", n, input_rows("v", v, 3)?, 3)?;
    output_len(out, n, 3)?;
    for (i, ((a, b), o)) in q
        .chunks_exact(4)
        .zip(v.chunks_exact(3))
        .zip(out.chunks_exact_mut(3))
        .enumerate()
    {
        write_vec(
            o,
            &read_unit_quat("q", i, a)?.rotate(&Vector3::from_column_slice(b)),
        );
    }
    Ok(())
}

/// Bortz rates `ρ̇ = ω + f_Bortz(ρ, ω)` (n × 3, rad/s) of n rotation vectors `rho` (n × 3, rad,
/// `|ρ| < 2π`) and body rates `omega` (n × 3, rad/s); see [`bortz_rate`].
pub fn bortz_rate_batch(rho: &[f64], omega: &[f64], out: &mut [f64]) -> Result<()> {
    let n = input_rows("rho", rho, 3)?;
    same_rows("omega", n, input_rows("omega", omega, 3)?, 3)?;
    output_len(out, n, 3)?;
    for (i, ((a, b), o)) in rho
        .chunks_exact(3)
        .zip(omega.chunks_exact(3))
        .zip(out.chunks_exact_mut(3))
        .enumerate()
    {
        let r = bortz_rate(
            &Vector3::from_column_slice(a),
            &Vector3::from_column_slice(b),
        )
        .map_err(|e| at_row(i, e))?;
        write_vec(o, &r);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A non-symmetric DCM must come out row-major, not transposed (nalgebra is column-major).
    #[test]
    fn row_major_layout_is_kept() {
        let e = Euler {
            roll: 0.1,
            pitch: 0.2,
            yaw: 1.3,
        };
        let c = dcm_from_euler(&e);
        let mut out = [0.0; 9];
        dcm_from_euler_batch(&[e.roll], &[e.pitch], &[e.yaw], &mut out).unwrap();
        assert_eq!(out[1], c[(0, 1)]);
        assert_eq!(out[3], c[(1, 0)]);
        assert_ne!(out[1], out[3]);
        let mut q = [0.0; 4];
        quat_from_dcm_batch(&out, &mut q).unwrap();
        assert_eq!(Quat::from_array(q), quat_from_dcm(&c));
        let mut rpy = ([0.0], [0.0], [0.0]);
        euler_from_dcm_batch(&out, &mut rpy.0, &mut rpy.1, &mut rpy.2).unwrap();
        assert!((rpy.2[0] - 1.3).abs() < 1e-15);
    }

    #[test]
    fn errors_name_argument_and_row() {
        let mut out = [0.0; 8];
        let q = [1.0, 0.0, 0.0, 0.0, 1.1, 0.0, 0.0, 0.0];
        let e = dcm_from_quat_batch(&q, &mut [0.0; 18])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`q`") && e.contains("row 1"), "{e}");
        let e = quat_normalize_batch(&[0.0; 8], &mut out)
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 0"), "{e}");
        let e = quat_multiply_batch(&q, &q[..4], &mut out)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`q`"), "{e}");
        let e = quat_from_rotvec_batch(&[0.0, f64::NAN, 0.0], &mut [0.0; 4])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`rv`") && e.contains("finite"), "{e}");
        let e = rotvec_from_dcm_batch(&[1.0; 8], &mut [0.0; 3])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`c`") && e.contains("multiple of 9"), "{e}");
        let e = dcm_from_euler_batch(&[0.0], &[0.0, 1.0], &[0.0], &mut [0.0; 9])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`pitch`"), "{e}");
        let e = bortz_rate_batch(&[7.0, 0.0, 0.0], &[0.0; 3], &mut [0.0; 3])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`rho`") && e.contains("row 0"), "{e}");
        assert!(quat_from_rotvec_batch(&[0.0; 3], &mut [0.0; 5]).is_err());
    }
}
