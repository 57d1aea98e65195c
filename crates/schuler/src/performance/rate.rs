//! CEP rate (seed §3.8.2): the time rate of change of CEP, fitted by least squares over a
//! record of CEP(t).

use crate::error::{check_finite, check_len, Error, Result};

/// Which straight line is fitted to CEP(t).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RateFit {
    /// `CEP(t) ≈ k (t − t_0)`: a line through the origin at the first time `t_0` (the INS is
    /// initialised on the truth, CEP(t_0) = 0). `k = Σ τ c / Σ τ²`, τ = t − t_0. The default.
    ThroughOrigin,
    /// `CEP(t) ≈ c_0 + k (t − t_0)`: ordinary least squares with an offset.
    WithOffset,
}

/// A fitted CEP rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CepRate {
    /// Slope k, m/s (divide by [`super::M_S_PER_NMI_H`] for nmi/h).
    pub rate: f64,
    /// Offset c_0 at t_0, m (0 for [`RateFit::ThroughOrigin`]).
    pub offset: f64,
    /// RMS of the residuals `CEP − fit`, m.
    pub rms_residual: f64,
}

/// Least-squares CEP rate of `cep` (m) sampled at times `t` (s, strictly increasing, same
/// length, at least 2 samples; 3 with an offset).
pub fn cep_rate(t: &[f64], cep: &[f64], fit: RateFit) -> Result<CepRate> {
    check_len("cep", cep, t.len())?;
    check_finite("t", t)?;
    check_finite("cep", cep)?;
    let need = if fit == RateFit::WithOffset { 3 } else { 2 };
    if t.len() < need {
        return Err(Error::Shape {
            arg: "t",
            expected: format!("at least {need} samples"),
            got: format!("{}", t.len()),
        });
    }
    if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
        return Err(Error::OutOfRange {
            arg: "t",
            message: format!(
                "must increase strictly, got {} then {} at index {}",
                t[i],
                t[i + 1],
                i + 1
            ),
        });
    }
    let t0 = t[0];
    let (rate, offset) = match fit {
        RateFit::ThroughOrigin => {
            let (mut stc, mut stt) = (0.0, 0.0);
            for (&ti, &ci) in t.iter().zip(cep) {
                let tau = ti - t0;
                stc += tau * ci;
                stt += tau * tau;
            }
            (stc / stt, 0.0)
        }
        RateFit::WithOffset => {
            let n = t.len() as f64;
            let tm = t.iter().map(|&x| x - t0).sum::<f64>() / n;
            let cm = cep.iter().sum::<f64>() / n;
            let (mut sxy, mut sxx) = (0.0, 0.0);
            for (&ti, &ci) in t.iter().zip(cep) {
                let dx = ti - t0 - tm;
                sxy += dx * (ci - cm);
                sxx += dx * dx;
            }
            let k = sxy / sxx;
            (k, cm - k * tm)
        }
    };
    let ss: f64 = t
        .iter()
        .zip(cep)
        .map(|(&ti, &ci)| (ci - offset - rate * (ti - t0)).powi(2))
        .sum();
    Ok(CepRate {
        rate,
        offset,
        rms_residual: (ss / t.len() as f64).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_line() {
        let t: Vec<f64> = (0..11).map(|k| 100.0 + 10.0 * k as f64).collect();
        let c: Vec<f64> = t.iter().map(|&x| 0.5 * (x - 100.0)).collect();
        let r = cep_rate(&t, &c, RateFit::ThroughOrigin).unwrap();
        assert!((r.rate - 0.5).abs() < 1e-15 && r.rms_residual < 1e-12);
        let c2: Vec<f64> = c.iter().map(|x| x + 7.0).collect();
        let r2 = cep_rate(&t, &c2, RateFit::WithOffset).unwrap();
        assert!((r2.rate - 0.5).abs() < 1e-14 && (r2.offset - 7.0).abs() < 1e-12);
    }

    #[test]
    fn through_origin_on_a_parabola() {
        // c = τ² on τ = 0..T uniformly: k = Σ τ³ / Σ τ², continuous limit 3T/4.
        let n = 100_001;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
        let c: Vec<f64> = t.iter().map(|x| x * x).collect();
        let r = cep_rate(&t, &c, RateFit::ThroughOrigin).unwrap();
        assert!((r.rate - 0.75).abs() < 1e-4, "{}", r.rate);
    }

    #[test]
    fn refuses_bad_times() {
        assert!(cep_rate(&[0.0, 0.0], &[1.0, 2.0], RateFit::ThroughOrigin).is_err());
        assert!(cep_rate(&[0.0], &[1.0], RateFit::ThroughOrigin).is_err());
        assert!(cep_rate(&[0.0, 1.0], &[1.0, 2.0], RateFit::WithOffset).is_err());
        assert!(cep_rate(&[0.0, 1.0], &[1.0], RateFit::ThroughOrigin).is_err());
    }
}
