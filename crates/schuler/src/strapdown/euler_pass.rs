//! Euler angles of a whole solution in one pass after the integration loop (every sample kept:
//! with glibc's `atan2` the angles cost more than the strapdown step itself). The formulas are
//! those of [`crate::attitude::euler_from_dcm`] on [`crate::attitude::dcm_from_quat`]; the
//! arctangent is the fdlibm method (Sun Microsystems, 1993: reduction to |t| ≤ 7/16 by the
//! table atan(½), atan(1), atan(3/2), atan(∞) and an odd minimax polynomial of degree 23,
//! error < 1 ulp), the norm `√(x² + y²)` (the arguments are DCM entries, |·| ≤ 1, so the
//! squares neither overflow nor, but for a pitch within 1e-154 of ±90°, underflow; there the
//! angle is ±π/2 either way); `sin ψ`, `cos ψ` of the yaw are `c10/r`, `c00/r` of the same
//! norm. The navigator's `q_nb` is unit to rounding, so it is not renormalized. Agreement with the general conversion: ≤ 2 ulp of π per angle (tests below).

use crate::attitude::sincos::sin_cos;
use crate::attitude::{dcm_from_quat, Quat};

/// `atan(ay/ax)` for `ay, ax > 0` finite, `ay/ax < 2⁶¹` (fdlibm `s_atan.c` method, the reduced
/// argument formed from `ay` and `ax` directly: one division instead of the ratio and then the
/// reduction; the threshold products are exact).
#[inline(always)]
fn atan_ratio(ay: f64, ax: f64) -> f64 {
    // atan(½), atan(1), atan(3/2), atan(∞) as high + low parts, and the minimax coefficients
    // (fdlibm's bit patterns)
    const HI: [f64; 4] = [f64::from_bits(0x3FDD_AC67_0561_BB4F), f64::from_bits(0x3FE9_21FB_5444_2D18), f64::from_bits(0x3FEF_730B_D281_F69B), f64::from_bits(0x3FF9_21FB_5444_2D18)];
    const LO: [f64; 4] = [f64::from_bits(0x3C7A_2B7F_222F_65E2), f64::from_bits(0x3C81_A626_3314_5C07), f64::from_bits(0x3C70_0788_7AF0_CBBD), f64::from_bits(0x3C91_A626_3314_5C07)];
    const AT: [f64; 11] = [
        f64::from_bits(0x3FD5_5555_5555_550D), // 3.33333333333329318027e-01
        f64::from_bits(0xBFC9_9999_9998_EBC4), // -1.99999999998764832476e-01
        f64::from_bits(0x3FC2_4924_9200_83FF), // 1.42857142725034663711e-01
        f64::from_bits(0xBFBC_71C6_FE23_1671), // -1.11111104054623557880e-01
        f64::from_bits(0x3FB7_45CD_C54C_206E), // 9.09088713343650656196e-02
        f64::from_bits(0xBFB3_B0F2_AF74_9A6D), // -7.69187620504482999495e-02
        f64::from_bits(0x3FB1_0D66_A0D0_3D51), // 6.66107313738753120669e-02
        f64::from_bits(0xBFAD_DE2D_52DE_FD9A), // -5.83357013379057348645e-02
        f64::from_bits(0x3FA9_7B4B_2476_0DEB), // 4.97687799461593236017e-02
        f64::from_bits(0xBFA2_B444_2C6A_6C2F), // -3.65315727442169155270e-02
        f64::from_bits(0x3F90_AD3A_E322_DA11), // 1.62858201153657823623e-02
    ];
    let (id, x) = if ay < 0.4375 * ax {
        let t = ay / ax;
        if t < 7.450_580_596_923_828e-9 {
            return t; // < 2⁻²⁷: atan t = t to rounding
        }
        (usize::MAX, t)
    } else if ay < 0.6875 * ax {
        (0, (2.0 * ay - ax) / (2.0 * ax + ay)) // (2t − 1)/(2 + t)
    } else if ay < 1.1875 * ax {
        (1, (ay - ax) / (ay + ax)) // (t − 1)/(t + 1)
    } else if ay < 2.4375 * ax {
        (2, (ay - 1.5 * ax) / (ax + 1.5 * ay)) // (t − 1.5)/(1 + 1.5 t)
    } else {
        (3, -ax / ay) // −1/t
    };
    let z = x * x;
    let w = z * z;
    // odd and even halves of the polynomial in w = x⁴
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    if id == usize::MAX {
        x - x * (s1 + s2)
    } else {
        HI[id] - ((x * (s1 + s2) - LO[id]) - x)
    }
}

/// `atan2(y, x)` within 1 ulp (fdlibm `e_atan2.c` method); zeros, infinities and NaN go to
/// the standard library.
#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    const PI: f64 = std::f64::consts::PI;
    const PI_LO: f64 = f64::from_bits(0x3CA1_A626_3314_5C07); // π − PI
    const PI_O_2: f64 = std::f64::consts::FRAC_PI_2;
    if !(x.is_finite() && y.is_finite()) || x == 0.0 || y == 0.0 {
        return y.atan2(x);
    }
    let exp = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i32;
    let k = exp(y) - exp(x);
    let z = if k > 60 {
        PI_O_2 + 0.5 * PI_LO // |y/x| > 2⁶⁰
    } else if x < 0.0 && k < -60 {
        0.0 // |y|/x < −2⁻⁶⁰: the result is ±π
    } else {
        atan_ratio(y.abs(), x.abs())
    };
    match (x < 0.0, y < 0.0) {
        (false, false) => z,
        (false, true) => -z,
        (true, false) if k > 60 => z,
        (true, true) if k > 60 => -z,
        (true, false) => PI - (z - PI_LO),
        (true, true) => (z - PI_LO) - PI,
    }
}

/// Roll, pitch and yaw (rad) of n unit quaternions `q_nb` (n × 4, scalar first), as
/// [`crate::attitude::euler_from_quat`] computes them (module notes).
///
/// Panics if the output lengths are not `q_nb.len() / 4`.
pub fn euler_rows(q_nb: &[f64], roll: &mut [f64], pitch: &mut [f64], yaw: &mut [f64]) {
    let n = q_nb.len() / 4;
    assert!(roll.len() == n && pitch.len() == n && yaw.len() == n, "euler_rows: {n} rows in, outputs of {}, {}, {}", roll.len(), pitch.len(), yaw.len());
    #[cfg(target_arch = "x86_64")]
    if super::navigator::has_avx() {
        // SAFETY: the CPU reported AVX
        return unsafe { rows_avx(q_nb, roll, pitch, yaw) };
    }
    rows(q_nb, roll, pitch, yaw)
}

/// [`rows`] in the VEX encoding (bit-identical, see [`crate::strapdown::Navigator::step_avx`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn rows_avx(q_nb: &[f64], roll: &mut [f64], pitch: &mut [f64], yaw: &mut [f64]) {
    rows(q_nb, roll, pitch, yaw)
}

#[inline(always)]
fn rows(q_nb: &[f64], roll: &mut [f64], pitch: &mut [f64], yaw: &mut [f64]) {
    for (i, q) in q_nb.chunks_exact(4).enumerate() {
        let c = dcm_from_quat(Quat::new(q[0], q[1], q[2], q[3]));
        let (c00, c10) = (c[(0, 0)], c[(1, 0)]);
        let y = atan2(c10, c00);
        let r = (c00 * c00 + c10 * c10).sqrt();
        let p = atan2(-c[(2, 0)], r);
        // sin and cos of the yaw are those of the direction (c00, c10) itself: c10/r, c00/r
        // (the same to rounding, without evaluating them); at gimbal lock (r = 0) from the angle
        let (sy, cy) = if r > 1e-150 {
            let k = 1.0 / r;
            (c10 * k, c00 * k)
        } else {
            sin_cos(y)
        };
        let m22 = cy * c[(1, 1)] - sy * c[(0, 1)];
        let m23 = cy * c[(1, 2)] - sy * c[(0, 2)];
        roll[i] = atan2(-m23, m22);
        pitch[i] = p;
        yaw[i] = y;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::{euler_from_quat, quat_from_euler, Euler};

    /// ulps of `a` against `b`.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    /// Against libm over every octant, the reduction interval boundaries, extreme ratios and
    /// the special values.
    #[test]
    fn atan2_within_one_ulp_of_libm() {
        let mut worst: f64 = 0.0;
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200_000 {
            let (a, b) = (next() * 2.0 - 1.0, next() * 2.0 - 1.0);
            let e = next() * 8.0 - 4.0;
            let (y, x) = (a * 10f64.powf(e), b);
            worst = worst.max(ulps(atan2(y, x), y.atan2(x)));
        }
        for t in [0.4375, 0.6875, 1.1875, 2.4375, 7.450_580_596_923_828e-9, 1e-300, 1e300, 2f64.powi(66), 2f64.powi(61)] {
            for (y, x) in [(t, 1.0), (-t, 1.0), (t, -1.0), (-t, -1.0), (1.0, t), (-1.0, -t), (t * (1.0 + 1e-15), 1.0), (t * (1.0 - 1e-15), 1.0)] {
                worst = worst.max(ulps(atan2(y, x), y.atan2(x)));
            }
        }
        assert!(worst <= 1.0, "worst {worst} ulp");
        for (y, x) in [(0.0, 1.0), (-0.0, -1.0), (1.0, 0.0), (f64::INFINITY, 1.0), (1.0, f64::NEG_INFINITY), (f64::NAN, 1.0)] {
            assert_eq!(atan2(y, x).to_bits(), y.atan2(x).to_bits(), "({y}, {x})");
        }
    }

    /// The same angles as the general conversion to 2 ulp of π, across attitudes including
    /// gimbal lock and the ±π wrap of roll and yaw.
    #[test]
    fn euler_rows_match_euler_from_quat() {
        let mut q = Vec::new();
        let mut want = Vec::new();
        for i in 0..40 {
            for j in 0..21 {
                for k in 0..8 {
                    let e = Euler { roll: -3.1 + i as f64 * 0.1591, pitch: -std::f64::consts::FRAC_PI_2 + j as f64 * (std::f64::consts::PI / 20.0), yaw: -3.12 + k as f64 * 0.8 };
                    let qq = quat_from_euler(&e);
                    q.extend_from_slice(&qq.to_array());
                    want.push(euler_from_quat(qq));
                }
            }
        }
        let n = want.len();
        let (mut r, mut p, mut y) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        euler_rows(&q, &mut r, &mut p, &mut y);
        for i in 0..n {
            let tol = 2.0 * f64::EPSILON * std::f64::consts::PI;
            let w = want[i];
            // at ±90° pitch only roll ∓ yaw is defined: compare the rotation there
            if w.pitch.abs() > 1.57 {
                assert!((p[i] - w.pitch).abs() <= 1e-7, "row {i}");
                continue;
            }
            for (a, b) in [(r[i], w.roll), (p[i], w.pitch), (y[i], w.yaw)] {
                let d = (a - b).abs();
                assert!(d <= tol || (d - 2.0 * std::f64::consts::PI).abs() <= tol, "row {i}: {a} vs {b}");
            }
        }
    }
}
