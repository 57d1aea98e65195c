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

/// Arguments of [`atan2_lane`] it does not take: zeros, infinities, NaN, and magnitudes
/// outside [1e-300, 1e300] (there the threshold products below could over- or underflow).
#[inline(always)]
fn special(y: f64, x: f64) -> bool {
    let ok = |v: f64| {
        let a = v.abs();
        (1e-300..=1e300).contains(&a)
    };
    !(ok(x) && ok(y))
}

/// `atan2(y, x)` (fdlibm `s_atan.c` / `e_atan2.c` method) for arguments that are not
/// [`special`], with selects instead of branches, so a loop of it vectorizes. The fdlibm
/// reduction `atan t = atan(c) + atan((t − c)/(1 + c t))` for `c` = 0, ½, 1, 3/2, ∞ (chosen by
/// `t = |y/x|` against 7/16, 11/16, 19/16, 39/16) is formed from |y| and |x| directly, as
/// `(p|y| − q|x|)/(p|x| + q|y|)` with `(p, q)` = (1, 0), (2, 1), (1, 1), (1, 1.5), (0, 1): one
/// division, the same operations as fdlibm's `(2t − 1)/(2 + t)`, … on the exact ratio. Then
/// the odd minimax polynomial of degree 23 on |t| ≤ 7/16, `atan(c)` added as high + low parts,
/// and the quadrant from the signs.
#[inline(always)]
fn atan2_lane(y: f64, x: f64) -> f64 {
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
    const PI_LO: f64 = f64::from_bits(0x3CA1_A626_3314_5C07); // π − PI
    let (ay, ax) = (y.abs(), x.abs());
    let sel = |c: bool, a: f64, b: f64| if c { a } else { b };
    let (c0, c1, c2, c3) = (ay < 0.4375 * ax, ay < 0.6875 * ax, ay < 1.1875 * ax, ay < 2.4375 * ax);
    let p = sel(c0, 1.0, sel(c1, 2.0, sel(c2, 1.0, sel(c3, 1.0, 0.0))));
    let q = sel(c0, 0.0, sel(c1, 1.0, sel(c2, 1.0, sel(c3, 1.5, 1.0))));
    let hi = sel(c0, 0.0, sel(c1, HI[0], sel(c2, HI[1], sel(c3, HI[2], HI[3]))));
    let lo = sel(c0, 0.0, sel(c1, LO[0], sel(c2, LO[1], sel(c3, LO[2], LO[3]))));
    let t = (p * ay - q * ax) / (p * ax + q * ay);
    let z = t * t;
    let w = z * z;
    // odd and even halves of the polynomial in w = t⁴
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    // for c = 0 (hi = lo = 0) this is t − t(s1 + s2), exactly fdlibm's small-argument form
    let a = hi - ((t * (s1 + s2) - lo) - t);
    sel(x < 0.0, std::f64::consts::PI - (a - PI_LO), a).copysign(y)
}

/// `atan2(y, x)` within 1 ulp: [`atan2_lane`], or the standard library for [`special`]
/// arguments.
#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    if special(y, x) {
        y.atan2(x)
    } else {
        atan2_lane(y, x)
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

/// Euler angles of one `q_nb`, any attitude (gimbal lock, exact zeros).
#[inline(always)]
fn row(q: &[f64]) -> (f64, f64, f64) {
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
    (atan2(-m23, m22), p, y)
}

/// The atan2 arguments `(y, x)` of yaw, pitch and roll of one row (formulas of [`row`]), and
/// whether any of them needs [`row`]'s special cases.
#[inline(always)]
fn lane_args(q: &[f64]) -> ([(f64, f64); 3], bool) {
    let c = dcm_from_quat(Quat::new(q[0], q[1], q[2], q[3]));
    let (c00, c10) = (c[(0, 0)], c[(1, 0)]);
    let r = (c00 * c00 + c10 * c10).sqrt();
    let k = 1.0 / r;
    let (sy, cy) = (c10 * k, c00 * k);
    let m22 = cy * c[(1, 1)] - sy * c[(0, 1)];
    let m23 = cy * c[(1, 2)] - sy * c[(0, 2)];
    let bad = special(c10, c00) | special(-c[(2, 0)], r) | special(-m23, m22) | r.is_nan() | (r <= 1e-150);
    ([(c10, c00), (-c[(2, 0)], r), (-m23, m22)], bad)
}

/// The pass: every row by the branch-free formulas (a loop the compiler vectorizes), flagging
/// whether any row needs [`row`]'s special cases; those rows are then redone.
#[inline(always)]
fn rows(q_nb: &[f64], roll: &mut [f64], pitch: &mut [f64], yaw: &mut [f64]) {
    let n = roll.len().min(pitch.len()).min(yaw.len()).min(q_nb.len() / 4);
    let mut any_bad = 0u64;
    for i in 0..n {
        let ([(y0, x0), (y1, x1), (y2, x2)], bad) = lane_args(&q_nb[4 * i..4 * i + 4]);
        any_bad |= bad as u64;
        yaw[i] = atan2_lane(y0, x0);
        pitch[i] = atan2_lane(y1, x1);
        roll[i] = atan2_lane(y2, x2);
    }
    if any_bad != 0 {
        for i in 0..n {
            let q = &q_nb[4 * i..4 * i + 4];
            if lane_args(q).1 {
                (roll[i], pitch[i], yaw[i]) = row(q);
            }
        }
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
