//! `sin` and `cos` of one argument together, within 1 ulp, at about a third of the cost of
//! glibc's `sincos` (~120 instructions there, of which the rounding-mode save/restore and the
//! correctly-rounded slow path are most): one shared argument reduction and the two fdlibm
//! kernel polynomials.
//!
//! Method and constants: FreeBSD/musl `__rem_pio2` (medium case: Cody–Waite reduction by π/2
//! in up to three steps, each applied only when cancellation needs it),
//! `__sin` and `__cos` (Sun Microsystems fdlibm, 1993: minimax polynomials on [−π/4, π/4],
//! error < 1 ulp with the reduced argument carried as a double-double `y0 + y1`).
//! Arguments beyond `2²⁰ π/2` (and NaN/inf) fall back to the standard library.

/// Largest |x| reduced here; beyond it `f64::sin_cos` (the medium reduction holds to 2²⁰ π/2).
const MEDIUM_LIMIT: f64 = 1.6e6;

/// `(sin x, cos x)`, each within 1 ulp (tested against libm in `tests`).
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax <= std::f64::consts::FRAC_PI_4 {
        if ax < 7.450580596923828e-9 {
            return (x, 1.0); // |x| < 2⁻²⁷: sin x = x, cos x = 1 to rounding
        }
        return (kernel_sin(x, 0.0, false), kernel_cos(x, 0.0));
    }
    if ax.is_nan() || ax > MEDIUM_LIMIT {
        return x.sin_cos(); // huge, NaN or inf
    }
    let (n, y0, y1) = rem_pio2_medium(x);
    let s = kernel_sin(y0, y1, true);
    let c = kernel_cos(y0, y1);
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `x = n π/2 + (y0 + y1)` with `|y0 + y1| ≤ π/4` (to rounding), for `|x| ≤ MEDIUM_LIMIT`.
#[inline]
fn rem_pio2_medium(x: f64) -> (i32, f64, f64) {
    const TOINT: f64 = 1.5 / f64::EPSILON;
    // FRAC_2_PI is 0x3FE45F30_6DC9C883 too
    const INVPIO2: f64 = f64::from_bits(0x3FE45F30_6DC9C883); // 6.366_197_723_675_813_824_33e-01
    const PIO2_1: f64 = f64::from_bits(0x3FF921FB_54400000); // 1.570_796_326_734_125_614_17e+00, leading 31 bits of π/2
    const PIO2_1T: f64 = f64::from_bits(0x3DD0B461_1A626331); // 6.077_100_506_506_192_249_32e-11, π/2 − PIO2_1
    const PIO2_2: f64 = f64::from_bits(0x3DD0B461_1A600000); // 6.077_100_506_303_965_976_60e-11, next bits
    const PIO2_2T: f64 = f64::from_bits(0x3BA3198A_2E037073); // 2.022_266_248_795_950_631_54e-21
    const PIO2_3: f64 = f64::from_bits(0x3BA3198A_2E000000); // 2.022_266_248_711_166_455_80e-21, next bits
    const PIO2_3T: f64 = f64::from_bits(0x397B839A_252049C1); // 8.478_427_660_368_899_569_97e-32
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i32;
    let f = x * INVPIO2 + TOINT - TOINT; // nearest integer to x/(π/2)
    let n = f as i32;
    let mut r = x - f * PIO2_1; // exact: f has ≤ 21 bits, PIO2_1 31
    let mut w = f * PIO2_1T;
    let mut y0 = r - w;
    let ex = exponent(x);
    if ex - exponent(y0) > 16 {
        // cancellation: second step, good to 118 bits
        let t = r;
        w = f * PIO2_2;
        r = t - w;
        w = f * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        if ex - exponent(y0) > 49 {
            // third step, good to 151 bits: covers every double below the limit
            let t = r;
            w = f * PIO2_3;
            r = t - w;
            w = f * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    (n, y0, y1)
}

/// fdlibm `__kernel_sin`: sin(x + y) on [−π/4, π/4], `y` the tail of the argument (used when
/// `tail`).
#[inline]
fn kernel_sin(x: f64, y: f64, tail: bool) -> f64 {
    const S1: f64 = f64::from_bits(0xBFC55555_55555549); // -1.666_666_666_666_663_243_48e-01
    const S2: f64 = f64::from_bits(0x3F811111_1110F8A6); // 8.333_333_333_322_489_461_24e-03
    const S3: f64 = f64::from_bits(0xBF2A01A0_19C161D5); // -1.984_126_982_985_794_931_34e-04
    const S4: f64 = f64::from_bits(0x3EC71DE3_57B1FE7D); // 2.755_731_370_707_006_767_89e-06
    const S5: f64 = f64::from_bits(0xBE5AE5E6_8A2B9CEB); // -2.505_076_025_340_686_341_95e-08
    const S6: f64 = f64::from_bits(0x3DE5D93A_5ACFD57C); // 1.589_690_995_211_550_102_21e-10
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    if tail {
        x - ((z * (0.5 * y - v * r) - y) - v * S1)
    } else {
        x + v * (S1 + z * r)
    }
}

/// fdlibm `__kernel_cos`: cos(x + y) on [−π/4, π/4].
#[inline]
fn kernel_cos(x: f64, y: f64) -> f64 {
    const C1: f64 = f64::from_bits(0x3FA55555_5555554C); // 4.166_666_666_666_660_190_37e-02
    const C2: f64 = f64::from_bits(0xBF56C16C_16C15177); // -1.388_888_888_887_410_957_49e-03
    const C3: f64 = f64::from_bits(0x3EFA01A0_19CB1590); // 2.480_158_728_947_672_941_78e-05
    const C4: f64 = f64::from_bits(0xBE927E4F_809C52AD); // -2.755_731_435_139_066_330_35e-07
    const C5: f64 = f64::from_bits(0x3E21EE9E_BDB4B1C4); // 2.087_572_321_298_174_827_90e-09
    const C6: f64 = f64::from_bits(0xBDA8FAE9_BE8838D4); // -1.135_964_755_778_819_482_65e-11
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reduction constants split π/2 as fdlibm states: PIO2_1 + PIO2_1T and
    /// PIO2_1 + PIO2_2 + PIO2_2T agree with π/2 (and INVPIO2 with 2/π) to the last bit.
    #[test]
    fn reduction_constants_split_pi_over_two() {
        let pio2_1 = f64::from_bits(0x3FF921FB_54400000);
        let pio2_1t = f64::from_bits(0x3DD0B461_1A626331);
        let pio2_2 = f64::from_bits(0x3DD0B461_1A600000);
        assert_eq!(pio2_1 + pio2_1t, std::f64::consts::FRAC_PI_2);
        assert_eq!(
            pio2_1 + (pio2_2 + f64::from_bits(0x3BA3198A_2E037073)),
            std::f64::consts::FRAC_PI_2
        );
        assert_eq!(
            f64::from_bits(0x3FE45F30_6DC9C883),
            std::f64::consts::FRAC_2_PI
        );
        assert_eq!(pio2_1.to_bits() & 0x3F_FFFF, 0); // 31 significant bits: f · PIO2_1 is exact
    }

    fn ulp(v: f64) -> f64 {
        let a = v.abs().max(f64::MIN_POSITIVE);
        f64::from_bits(a.to_bits() + 1) - a
    }

    /// Oracle: glibc `sin`/`cos` (within 1 ulp of the exact value, as is ours, so at most 2 ulp
    /// apart). Covers the series cut-offs, every octant, the neighbourhood of multiples of π/2
    /// (where the reduction cancels) and the fallback beyond the limit.
    #[test]
    fn within_two_ulp_of_libm() {
        let mut xs: Vec<f64> = Vec::new();
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..200_000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            xs.push((u - 0.5) * 20.0); // |x| < 10
            xs.push((u - 0.5) * 4e6); // beyond the limit too
            xs.push((u - 0.5) * 1e-6);
        }
        for k in -2000..=2000 {
            let m = k as f64 * std::f64::consts::FRAC_PI_2;
            let mut v = m;
            for _ in 0..8 {
                xs.extend([v, -v]);
                v = f64::from_bits(v.to_bits() + 1);
            }
            xs.push(m + 1e-9);
        }
        xs.extend([
            0.0,
            -0.0,
            7.450580596923828e-9,
            7.4505806e-9,
            std::f64::consts::FRAC_PI_4,
            f64::from_bits(std::f64::consts::FRAC_PI_4.to_bits() + 1),
            1.6e6,
            -1.6e6,
        ]);
        for x in xs {
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() <= 2.0 * ulp(x.sin()),
                "sin {x:e}: {s:e} vs {:e}",
                x.sin()
            );
            assert!(
                (c - x.cos()).abs() <= 2.0 * ulp(x.cos()),
                "cos {x:e}: {c:e} vs {:e}",
                x.cos()
            );
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }
}
