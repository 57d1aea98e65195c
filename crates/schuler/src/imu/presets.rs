//! Named IMU specifications in datasheet units.
//!
//! **Seed grades.** `table3.1-*` (gyros only; accelerometers ideal, since Table 3.1 covers
//! gyroscopes) take the geometric middle of each order-of-magnitude range of Table 3.1:
//! scale factor (part/part → ppm) as the fixed-pattern scale-factor repeatability
//! `scale_turn_on_ppm`, "bias stability" (deg/h) as the turn-on bias `bias_turn_on_dph`, "bias
//! drift" (deg/√h, the unit of an angle random walk) as `arw_deg_rt_h`, and the upper end of
//! "max. input" (10² deg/s) as the range. `table3.2-*` take gyro (deg/h) and accelerometer
//! (g → µg) bias levels of Table 3.2 as turn-on biases, nothing else: medium at the table's
//! ≈ 10⁻² deg/h, 10⁻⁶ g; high and low, whose bands are open-ended (≤ 10⁻³, ≥ 10⁻¹ deg/h), half a
//! decade inside their bands (10⁻³·⁵ and 10⁻⁰·⁵ deg/h). Why not the printed edges: a stationary
//! 2 h Monte Carlo with sensors exactly at 10⁻¹ deg/h, 10⁻⁵ g gives a CEP rate of 8.9 nmi/h,
//! short of the INS row's "≥ 10 nmi/h" — the sensor and INS rows of Table 3.2 do not meet at the
//! band edges, so an edge-valued preset is not representative of its grade.
//!
//! Note on Table 3.1: its deg/√s column does not follow from its deg/√h column
//! (1 deg/√h = 1/60 deg/√s): 10⁻²–10⁻¹ deg/√h is 1.7·10⁻⁴–1.7·10⁻³ deg/√s, not the printed
//! 10⁻⁵–10⁻⁴ (intermediate), and 1–10 deg/√h is 1.7·10⁻²–1.7·10⁻¹ deg/√s, not 10⁻⁴–10⁻³
//! (moderate). The deg/√h column is used.
//!
//! **Typical IMUs.** `consumer-mems`, `industrial-mems`, `tactical-fog`, `navigation-rlg` are
//! *representative datasheet-class values* of those product classes (orders of magnitude a
//! datasheet of the class quotes), not any one product.

use super::faults::SensorKind;
use super::spec::{AccelSpec, GyroSpec, ImuSpec, QuantKind};
use crate::error::{Error, Result};

/// Names of the presets, in a stable order.
pub const PRESET_NAMES: [&str; 11] = [
    "ideal",
    "table3.1-inertial",
    "table3.1-intermediate",
    "table3.1-moderate",
    "table3.2-high",
    "table3.2-medium",
    "table3.2-low",
    "consumer-mems",
    "industrial-mems",
    "tactical-fog",
    "navigation-rlg",
];

/// All preset names.
pub fn preset_names() -> Vec<&'static str> {
    PRESET_NAMES.to_vec()
}

/// Geometric middle of a decade range `[10^a, 10^b]`.
fn mid(a: f64, b: f64) -> f64 {
    10f64.powf(0.5 * (a + b))
}

fn table31(sf: (f64, f64), bias: (f64, f64), drift: (f64, f64)) -> ImuSpec {
    let mut s = ImuSpec::ideal();
    let g = &mut s.gyro;
    g.scale_turn_on_ppm = mid(sf.0, sf.1) * 1e6;
    g.bias_turn_on_dph = mid(bias.0, bias.1);
    g.arw_deg_rt_h = vec![mid(drift.0, drift.1); 3];
    g.range_dps = 1e2;
    s
}

fn table32(gyro_dph: f64, accel_g: f64) -> ImuSpec {
    let mut s = ImuSpec::ideal();
    s.gyro.bias_turn_on_dph = gyro_dph;
    s.accel.bias_turn_on_ug = accel_g * 1e6;
    s
}

#[allow(clippy::too_many_arguments)]
/// The typical IMUs are triads of equal sensors: every per-sensor noise intensity is one value
/// repeated three times (the Python layer shows it as that scalar).
fn typical(
    g: (f64, f64, f64, f64, f64, f64, f64), // turn-on bias dph, instability dph, ARW, SF ppm, mis µrad, range dps, g-sens dph/g
    a: (f64, f64, f64, f64, f64, f64),      // turn-on bias µg, instability µg, VRW, SF ppm, mis µrad, range g
    quant: (QuantKind, f64, f64),           // mode, gyro LSB (µrad or dps), accel LSB (mm/s or µg)
    rrw_dph_rt_h: f64,
    arw_ug_rt_h: f64,
) -> ImuSpec {
    let mut s = ImuSpec::ideal();
    let gy: &mut GyroSpec = &mut s.gyro;
    gy.bias_turn_on_dph = g.0;
    gy.bias_instability_dph = vec![g.1; 3];
    gy.arw_deg_rt_h = vec![g.2; 3];
    gy.scale_turn_on_ppm = g.3;
    gy.misalignment_turn_on_urad = g.4;
    gy.range_dps = g.5;
    gy.g_sens_dph_per_g = vec![g.6, 0.0, 0.0, 0.0, g.6, 0.0, 0.0, 0.0, g.6];
    gy.bias_rw_dph_rt_h = vec![rrw_dph_rt_h; 3];
    let ac: &mut AccelSpec = &mut s.accel;
    ac.bias_turn_on_ug = a.0;
    ac.bias_instability_ug = vec![a.1; 3];
    ac.vrw_m_s_rt_h = vec![a.2; 3];
    ac.scale_turn_on_ppm = a.3;
    ac.misalignment_turn_on_urad = a.4;
    ac.range_g = a.5;
    ac.bias_rw_ug_rt_h = vec![arw_ug_rt_h; 3];
    gy.quant_mode = quant.0;
    ac.quant_mode = quant.0;
    match quant.0 {
        QuantKind::Accumulating => {
            gy.lsb_urad = quant.1;
            ac.lsb_mm_s = quant.2;
        }
        QuantKind::Independent => {
            gy.lsb_dps = quant.1;
            ac.lsb_ug = quant.2;
        }
        QuantKind::None => {}
    }
    s
}

/// The preset called `name` (see the module doc for sources).
pub fn preset(name: &str) -> Result<ImuSpec> {
    Ok(match name {
        "ideal" => ImuSpec::ideal(),
        // Table 3.1: scale factor part/part, bias stability deg/h, bias drift deg/√h (log10 ranges).
        "table3.1-inertial" => table31((-6.0, -4.0), (-4.0, -2.0), (-4.0, -3.0)),
        "table3.1-intermediate" => table31((-4.0, -3.0), (-2.0, 1.0), (-2.0, -1.0)),
        "table3.1-moderate" => table31((-3.0, -2.0), (1.0, 2.0), (0.0, 1.0)),
        // Table 3.2: gyroscopes deg/h, accelerometers g (high/low half a decade inside their
        // open-ended bands; see the module doc).
        "table3.2-high" => table32(10f64.powf(-3.5), 10f64.powf(-7.5)),
        "table3.2-medium" => table32(1e-2, 1e-6),
        "table3.2-low" => table32(10f64.powf(-0.5), 10f64.powf(-4.5)),
        // Representative datasheet-class values.
        "consumer-mems" => typical(
            (1800.0, 10.0, 0.5, 10000.0, 10000.0, 2000.0, 360.0),
            (40000.0, 100.0, 0.09, 5000.0, 10000.0, 16.0),
            (QuantKind::Independent, 0.061, 488.0),
            0.0,
            0.0,
        ),
        "industrial-mems" => typical(
            (200.0, 5.0, 0.3, 2000.0, 1000.0, 500.0, 36.0),
            (2000.0, 15.0, 0.04, 1000.0, 1000.0, 8.0),
            (QuantKind::Independent, 0.001, 10.0),
            0.0,
            0.0,
        ),
        "tactical-fog" => typical(
            (0.5, 0.05, 0.012, 100.0, 100.0, 490.0, 0.5),
            (1000.0, 20.0, 0.02, 300.0, 100.0, 10.0),
            (QuantKind::Accumulating, 0.5, 0.05),
            0.0,
            0.0,
        ),
        "navigation-rlg" => typical(
            (0.003, 0.0015, 0.002, 5.0, 10.0, 400.0, 0.0),
            (25.0, 5.0, 0.004, 40.0, 20.0, 20.0),
            (QuantKind::Accumulating, 5.0, 0.05),
            0.0,
            0.0,
        ),
        _ => {
            return Err(Error::OutOfRange {
                arg: "name",
                message: format!("unknown IMU preset {name:?}; known: {}", preset_names().join(", ")),
            })
        }
    })
}

/// Which cluster a name refers to ("gyro"/"accel"), for configs.
pub fn sensor_kind(name: &str) -> Result<SensorKind> {
    match name {
        "gyro" => Ok(SensorKind::Gyro),
        "accel" => Ok(SensorKind::Accel),
        _ => Err(Error::OutOfRange { arg: "cluster", message: format!("must be \"gyro\" or \"accel\", got {name:?}") }),
    }
}
