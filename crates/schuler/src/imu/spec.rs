//! Sensor specifications in the units datasheets quote them in (deg/h, deg/√h, µg, m/s/√h,
//! ppm, µrad), and their conversion to the SI [`SensorModel`] — all through
//! [`crate::imu::units`].
//!
//! Conventions of the fields (see `docs/imu.md` for the full table):
//! - `*_turn_on_*` are the `√P_0` and `*_turn_on_delta_*` the `√ΔP` of Eq. 3.9;
//! - `bias_instability_*` is the 1/f coefficient `B` (two-sided PSD `B²/(2π f)`, one-sided `B²/(π f)`, Allan floor `0.664 B`, over
//!   `[flicker_f_lo_hz, flicker_f_hi_hz]`);
//! - the random-noise intensities (`arw_deg_rt_h`/`vrw_m_s_rt_h`, `bias_instability_*`,
//!   `gm_sigma_*`, `gm_tau_s`, `bias_rw_*`, `scale_rw_ppm_rt_h`) have one entry per sensor
//!   (`vec![x; n]` for a cluster of equal sensors; the Python/TOML layer broadcasts a scalar);
//!   the 1/f band `[flicker_f_lo_hz, flicker_f_hi_hz]` is one per cluster;
//! - the gyro nonlinearity `k2_ppm_per_dps` is the relative error per deg/s of input
//!   (`y = s (1 + k2 s)` with `s` in deg/s), the accelerometer `k2_ug_per_g2` the usual
//!   second-order coefficient (`y = s + k2 s²`, µg per g²).

use super::faults::{Fault, FaultKind, SensorKind};
use super::quantization::QuantMode;
use super::simulate::{HarmonicTerm, ImuModel, SensorModel};
use super::stability::TurnOnSpec;
use super::units::{self as u, DEG, G0};
use crate::error::{Error, Result};

/// How the output is digitized (see [`QuantMode`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum QuantKind {
    /// No quantization.
    #[default]
    None,
    /// Frequency output / carry the remainder (LSB of the increment).
    Accumulating,
    /// Independent A/D rounding of each rate sample (LSB of the rate).
    Independent,
}

/// One harmonic error term, amplitude in the cluster's datasheet unit (deg/h or µg).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HarmonicSpec {
    /// Sensor index.
    pub sensor: usize,
    /// Amplitude (deg/h for gyros, µg for accelerometers).
    pub amplitude: f64,
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Phase at t = 0, rad.
    pub phase_rad: f64,
}

/// Gyro cluster specification in datasheet units. Vectors have one entry per sensor
/// (`N = axes.len()/3`), matrices are row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct GyroSpec {
    /// Nominal unit input axes, body frame (N×3).
    pub axes: Vec<f64>,
    /// Fixed bias, deg/h (N).
    pub bias_dph: Vec<f64>,
    /// Fixed scale-factor error, ppm (N).
    pub scale_factor_ppm: Vec<f64>,
    /// Fixed misalignment `μ_i`, µrad (N×3; off-diagonals for a triad).
    pub misalignment_urad: Vec<f64>,
    /// Scale-factor sign asymmetry, ppm (N).
    pub asymmetry_ppm: Vec<f64>,
    /// Quadratic nonlinearity, ppm per deg/s (N).
    pub k2_ppm_per_dps: Vec<f64>,
    /// Cubic nonlinearity, ppm per (deg/s)² (N).
    pub k3_ppm_per_dps2: Vec<f64>,
    /// Dead zone (lock-in) half-width, deg/h (N).
    pub dead_zone_dph: Vec<f64>,
    /// Input range, deg/s (infinity for none).
    pub range_dps: f64,
    /// Angle random walk, deg/√h (N).
    pub arw_deg_rt_h: Vec<f64>,
    /// Bias instability (1/f coefficient B), deg/h (N).
    pub bias_instability_dph: Vec<f64>,
    /// 1/f band lower edge, Hz.
    pub flicker_f_lo_hz: f64,
    /// 1/f band upper edge, Hz.
    pub flicker_f_hi_hz: f64,
    /// Gauss–Markov bias σ, deg/h (N).
    pub gm_sigma_dph: Vec<f64>,
    /// Gauss–Markov correlation time, s (N).
    pub gm_tau_s: Vec<f64>,
    /// Bias (rate) random walk, deg/h/√h (N).
    pub bias_rw_dph_rt_h: Vec<f64>,
    /// Harmonic terms (amplitude in deg/h).
    pub harmonics: Vec<HarmonicSpec>,
    /// Digitization.
    pub quant_mode: QuantKind,
    /// Increment LSB (accumulating mode), µrad.
    pub lsb_urad: f64,
    /// Rate LSB (independent mode), deg/s.
    pub lsb_dps: f64,
    /// Bias temperature coefficient, deg/h per K (N).
    pub bias_tc_dph_per_k: Vec<f64>,
    /// Scale-factor temperature coefficient, ppm per K (N).
    pub scale_tc_ppm_per_k: Vec<f64>,
    /// Calibration reference temperature, °C.
    pub temp_ref_c: f64,
    /// g-sensitivity, deg/h per g of `f_b` (N×3).
    pub g_sens_dph_per_g: Vec<f64>,
    /// g²-sensitivity, deg/h per g² over `[fx², fy², fz², fx fy, fy fz, fz fx]` (N×6).
    pub g2_sens_dph_per_g2: Vec<f64>,
    /// Turn-on bias repeatability `√P_0`, deg/h.
    pub bias_turn_on_dph: f64,
    /// Bias change per turn-on `√ΔP`, deg/h.
    pub bias_turn_on_delta_dph: f64,
    /// Turn-on scale-factor repeatability, ppm.
    pub scale_turn_on_ppm: f64,
    /// Scale-factor change per turn-on, ppm.
    pub scale_turn_on_delta_ppm: f64,
    /// Turn-on misalignment repeatability (per angle), µrad.
    pub misalignment_turn_on_urad: f64,
    /// Misalignment change per turn-on, µrad.
    pub misalignment_turn_on_delta_urad: f64,
    /// In-run scale-factor random walk, ppm/√h (N).
    pub scale_rw_ppm_rt_h: Vec<f64>,
}

/// Accelerometer cluster specification in datasheet units (see [`GyroSpec`]).
#[derive(Clone, Debug, PartialEq)]
pub struct AccelSpec {
    /// Nominal unit input axes, body frame (N×3).
    pub axes: Vec<f64>,
    /// Fixed bias, µg (N).
    pub bias_ug: Vec<f64>,
    /// Fixed scale-factor error, ppm (N).
    pub scale_factor_ppm: Vec<f64>,
    /// Fixed misalignment, µrad (N×3).
    pub misalignment_urad: Vec<f64>,
    /// Scale-factor sign asymmetry, ppm (N).
    pub asymmetry_ppm: Vec<f64>,
    /// Second-order nonlinearity, µg/g² (N).
    pub k2_ug_per_g2: Vec<f64>,
    /// Third-order nonlinearity, µg/g³ (N).
    pub k3_ug_per_g3: Vec<f64>,
    /// Dead zone half-width, µg (N).
    pub dead_zone_ug: Vec<f64>,
    /// Input range, g (infinity for none).
    pub range_g: f64,
    /// Velocity random walk, m/s/√h (N).
    pub vrw_m_s_rt_h: Vec<f64>,
    /// Bias instability (1/f coefficient B), µg (N).
    pub bias_instability_ug: Vec<f64>,
    /// 1/f band lower edge, Hz.
    pub flicker_f_lo_hz: f64,
    /// 1/f band upper edge, Hz.
    pub flicker_f_hi_hz: f64,
    /// Gauss–Markov bias σ, µg (N).
    pub gm_sigma_ug: Vec<f64>,
    /// Gauss–Markov correlation time, s (N).
    pub gm_tau_s: Vec<f64>,
    /// Bias random walk, µg/√h (N).
    pub bias_rw_ug_rt_h: Vec<f64>,
    /// Harmonic terms (amplitude in µg).
    pub harmonics: Vec<HarmonicSpec>,
    /// Digitization.
    pub quant_mode: QuantKind,
    /// Increment LSB (accumulating mode), mm/s.
    pub lsb_mm_s: f64,
    /// Rate LSB (independent mode), µg.
    pub lsb_ug: f64,
    /// Bias temperature coefficient, µg per K (N).
    pub bias_tc_ug_per_k: Vec<f64>,
    /// Scale-factor temperature coefficient, ppm per K (N).
    pub scale_tc_ppm_per_k: Vec<f64>,
    /// Calibration reference temperature, °C.
    pub temp_ref_c: f64,
    /// Rotation-rate sensitivity, µg per deg/s of `w_b` (N×3).
    pub rate_sens_ug_per_dps: Vec<f64>,
    /// Position of each accelerometer from the cluster reference point, body frame, m (N×3).
    pub lever_arm_m: Vec<f64>,
    /// Unit hinge axis, body frame (N×3).
    pub hinge_axis: Vec<f64>,
    /// Proof-mass offset from the hinge line, m (N).
    pub hinge_offset_m: Vec<f64>,
    /// Turn-on bias repeatability `√P_0`, µg.
    pub bias_turn_on_ug: f64,
    /// Bias change per turn-on `√ΔP`, µg.
    pub bias_turn_on_delta_ug: f64,
    /// Turn-on scale-factor repeatability, ppm.
    pub scale_turn_on_ppm: f64,
    /// Scale-factor change per turn-on, ppm.
    pub scale_turn_on_delta_ppm: f64,
    /// Turn-on misalignment repeatability (per angle), µrad.
    pub misalignment_turn_on_urad: f64,
    /// Misalignment change per turn-on, µrad.
    pub misalignment_turn_on_delta_urad: f64,
    /// In-run scale-factor random walk, ppm/√h (N).
    pub scale_rw_ppm_rt_h: Vec<f64>,
}

/// What a configured fault does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultSpecKind {
    /// Output stuck at the last increment.
    Stuck,
    /// Bias step of `step` (deg/h or µg).
    BiasStep,
    /// Dropped samples.
    Dropout,
}

/// One fault in datasheet units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultSpec {
    /// Cluster.
    pub cluster: SensorKind,
    /// Sensor index.
    pub sensor: usize,
    /// Fault type.
    pub kind: FaultSpecKind,
    /// Start, s from the first sample.
    pub t_start_s: f64,
    /// End, s (infinity for permanent).
    pub t_end_s: f64,
    /// Bias step (deg/h for gyros, µg for accelerometers); ignored otherwise.
    pub step: f64,
}

/// A whole IMU in datasheet units.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuSpec {
    /// Gyros.
    pub gyro: GyroSpec,
    /// Accelerometers.
    pub accel: AccelSpec,
    /// Faults.
    pub faults: Vec<FaultSpec>,
    /// Turn-on index of Eq. 3.9.
    pub turn_on: u32,
}

const TRIAD: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

impl GyroSpec {
    /// Error-free triad (all parameters zero, no range limit).
    pub fn ideal_triad() -> Self {
        Self::ideal(&TRIAD).expect("3x3")
    }
    /// Error-free cluster with the given unit axes (N×3).
    pub fn ideal(axes: &[f64]) -> Result<Self> {
        let n = crate::error::check_rows("axes", axes, 3)?;
        let z = |w: usize| vec![0.0; w * n];
        Ok(GyroSpec {
            axes: axes.to_vec(), bias_dph: z(1), scale_factor_ppm: z(1), misalignment_urad: z(3),
            asymmetry_ppm: z(1), k2_ppm_per_dps: z(1), k3_ppm_per_dps2: z(1), dead_zone_dph: z(1),
            range_dps: f64::INFINITY, arw_deg_rt_h: z(1), bias_instability_dph: z(1),
            flicker_f_lo_hz: 1e-3, flicker_f_hi_hz: 1.0, gm_sigma_dph: z(1), gm_tau_s: vec![100.0; n],
            bias_rw_dph_rt_h: z(1), harmonics: Vec::new(), quant_mode: QuantKind::None, lsb_urad: 0.0,
            lsb_dps: 0.0, bias_tc_dph_per_k: z(1), scale_tc_ppm_per_k: z(1), temp_ref_c: 25.0,
            g_sens_dph_per_g: z(3), g2_sens_dph_per_g2: z(6), bias_turn_on_dph: 0.0,
            bias_turn_on_delta_dph: 0.0, scale_turn_on_ppm: 0.0, scale_turn_on_delta_ppm: 0.0,
            misalignment_turn_on_urad: 0.0, misalignment_turn_on_delta_urad: 0.0, scale_rw_ppm_rt_h: z(1),
        })
    }

    /// Converts to the SI model (rad/s, 1/(rad/s), …) through [`crate::imu::units`].
    pub fn to_model(&self) -> Result<SensorModel> {
        let n = crate::error::check_rows("axes", &self.axes, 3)?;
        check_axes(&self.axes)?;
        for (arg, v, w) in [
            ("bias_dph", &self.bias_dph, 1), ("scale_factor_ppm", &self.scale_factor_ppm, 1),
            ("misalignment_urad", &self.misalignment_urad, 3), ("asymmetry_ppm", &self.asymmetry_ppm, 1),
            ("k2_ppm_per_dps", &self.k2_ppm_per_dps, 1), ("k3_ppm_per_dps2", &self.k3_ppm_per_dps2, 1),
            ("dead_zone_dph", &self.dead_zone_dph, 1), ("bias_tc_dph_per_k", &self.bias_tc_dph_per_k, 1),
            ("scale_tc_ppm_per_k", &self.scale_tc_ppm_per_k, 1), ("g_sens_dph_per_g", &self.g_sens_dph_per_g, 3),
            ("g2_sens_dph_per_g2", &self.g2_sens_dph_per_g2, 6),
        ] {
            shape(arg, v, w, n)?;
        }
        for (arg, v) in [
            ("arw_deg_rt_h", &self.arw_deg_rt_h), ("bias_instability_dph", &self.bias_instability_dph),
            ("gm_sigma_dph", &self.gm_sigma_dph), ("gm_tau_s", &self.gm_tau_s),
            ("bias_rw_dph_rt_h", &self.bias_rw_dph_rt_h), ("scale_rw_ppm_rt_h", &self.scale_rw_ppm_rt_h),
        ] {
            per_sensor_nonneg(arg, v, n)?;
        }
        for (arg, v) in [
            ("range_dps", self.range_dps), ("lsb_urad", self.lsb_urad),
            ("lsb_dps", self.lsb_dps), ("bias_turn_on_dph", self.bias_turn_on_dph),
            ("bias_turn_on_delta_dph", self.bias_turn_on_delta_dph), ("scale_turn_on_ppm", self.scale_turn_on_ppm),
            ("scale_turn_on_delta_ppm", self.scale_turn_on_delta_ppm),
            ("misalignment_turn_on_urad", self.misalignment_turn_on_urad),
            ("misalignment_turn_on_delta_urad", self.misalignment_turn_on_delta_urad),
        ] {
            nonneg(arg, v)?;
        }
        positive_each("gm_tau_s", &self.gm_tau_s)?;
        let mut m = SensorModel::ideal(&self.axes)?;
        m.m = super::cluster::build_m(&self.axes, &map(&self.scale_factor_ppm, u::ppm), &map(&self.misalignment_urad, u::urad))?;
        m.bias = map(&self.bias_dph, u::dph);
        m.asymmetry = map(&self.asymmetry_ppm, u::ppm);
        m.k2 = map(&self.k2_ppm_per_dps, |x| u::ppm(x) / DEG);
        m.k3 = map(&self.k3_ppm_per_dps2, |x| u::ppm(x) / (DEG * DEG));
        m.dead_zone = map(&self.dead_zone_dph, u::dph);
        m.range = u::dps(self.range_dps);
        m.white = map(&self.arw_deg_rt_h, u::deg_rt_h);
        m.flicker_b = map(&self.bias_instability_dph, u::dph);
        m.flicker_f_lo = self.flicker_f_lo_hz;
        m.flicker_f_hi = self.flicker_f_hi_hz;
        m.gm_sigma = map(&self.gm_sigma_dph, u::dph);
        m.gm_tau = self.gm_tau_s.clone();
        m.bias_rw = map(&self.bias_rw_dph_rt_h, u::dph_rt_h);
        m.harmonics = harmonics(&self.harmonics, u::dph);
        m.quant = quant(self.quant_mode, u::urad(self.lsb_urad), u::dps(self.lsb_dps))?;
        m.bias_tc = map(&self.bias_tc_dph_per_k, u::dph);
        m.scale_tc = map(&self.scale_tc_ppm_per_k, u::ppm);
        m.temp_ref = self.temp_ref_c;
        m.sens1 = map(&self.g_sens_dph_per_g, |x| u::dph(x) / G0);
        m.sens2 = map(&self.g2_sens_dph_per_g2, |x| u::dph(x) / (G0 * G0));
        m.turn_on = TurnOnSpec {
            bias0: u::dph(self.bias_turn_on_dph), bias_delta: u::dph(self.bias_turn_on_delta_dph),
            scale0: u::ppm(self.scale_turn_on_ppm), scale_delta: u::ppm(self.scale_turn_on_delta_ppm),
            mis0: u::urad(self.misalignment_turn_on_urad), mis_delta: u::urad(self.misalignment_turn_on_delta_urad),
        };
        m.scale_rw = map(&self.scale_rw_ppm_rt_h, u::ppm_rt_h);
        Ok(m)
    }
}

impl AccelSpec {
    /// Error-free triad (all parameters zero, no range limit).
    pub fn ideal_triad() -> Self {
        Self::ideal(&TRIAD).expect("3x3")
    }
    /// Error-free cluster with the given unit axes (N×3).
    pub fn ideal(axes: &[f64]) -> Result<Self> {
        let n = crate::error::check_rows("axes", axes, 3)?;
        let z = |w: usize| vec![0.0; w * n];
        Ok(AccelSpec {
            axes: axes.to_vec(), bias_ug: z(1), scale_factor_ppm: z(1), misalignment_urad: z(3),
            asymmetry_ppm: z(1), k2_ug_per_g2: z(1), k3_ug_per_g3: z(1), dead_zone_ug: z(1),
            range_g: f64::INFINITY, vrw_m_s_rt_h: z(1), bias_instability_ug: z(1), flicker_f_lo_hz: 1e-3,
            flicker_f_hi_hz: 1.0, gm_sigma_ug: z(1), gm_tau_s: vec![100.0; n], bias_rw_ug_rt_h: z(1),
            harmonics: Vec::new(), quant_mode: QuantKind::None, lsb_mm_s: 0.0, lsb_ug: 0.0,
            bias_tc_ug_per_k: z(1), scale_tc_ppm_per_k: z(1), temp_ref_c: 25.0, rate_sens_ug_per_dps: z(3),
            lever_arm_m: z(3), hinge_axis: z(3), hinge_offset_m: z(1), bias_turn_on_ug: 0.0,
            bias_turn_on_delta_ug: 0.0, scale_turn_on_ppm: 0.0, scale_turn_on_delta_ppm: 0.0,
            misalignment_turn_on_urad: 0.0, misalignment_turn_on_delta_urad: 0.0, scale_rw_ppm_rt_h: z(1),
        })
    }

    /// Converts to the SI model (m/s², 1/(m/s²), …) through [`crate::imu::units`].
    pub fn to_model(&self) -> Result<SensorModel> {
        let n = crate::error::check_rows("axes", &self.axes, 3)?;
        check_axes(&self.axes)?;
        for (arg, v, w) in [
            ("bias_ug", &self.bias_ug, 1), ("scale_factor_ppm", &self.scale_factor_ppm, 1),
            ("misalignment_urad", &self.misalignment_urad, 3), ("asymmetry_ppm", &self.asymmetry_ppm, 1),
            ("k2_ug_per_g2", &self.k2_ug_per_g2, 1), ("k3_ug_per_g3", &self.k3_ug_per_g3, 1),
            ("dead_zone_ug", &self.dead_zone_ug, 1), ("bias_tc_ug_per_k", &self.bias_tc_ug_per_k, 1),
            ("scale_tc_ppm_per_k", &self.scale_tc_ppm_per_k, 1), ("rate_sens_ug_per_dps", &self.rate_sens_ug_per_dps, 3),
            ("lever_arm_m", &self.lever_arm_m, 3), ("hinge_axis", &self.hinge_axis, 3),
            ("hinge_offset_m", &self.hinge_offset_m, 1),
        ] {
            shape(arg, v, w, n)?;
        }
        for (arg, v) in [
            ("vrw_m_s_rt_h", &self.vrw_m_s_rt_h), ("bias_instability_ug", &self.bias_instability_ug),
            ("gm_sigma_ug", &self.gm_sigma_ug), ("gm_tau_s", &self.gm_tau_s),
            ("bias_rw_ug_rt_h", &self.bias_rw_ug_rt_h), ("scale_rw_ppm_rt_h", &self.scale_rw_ppm_rt_h),
        ] {
            per_sensor_nonneg(arg, v, n)?;
        }
        for (arg, v) in [
            ("range_g", self.range_g), ("lsb_mm_s", self.lsb_mm_s),
            ("lsb_ug", self.lsb_ug), ("bias_turn_on_ug", self.bias_turn_on_ug),
            ("bias_turn_on_delta_ug", self.bias_turn_on_delta_ug), ("scale_turn_on_ppm", self.scale_turn_on_ppm),
            ("scale_turn_on_delta_ppm", self.scale_turn_on_delta_ppm),
            ("misalignment_turn_on_urad", self.misalignment_turn_on_urad),
            ("misalignment_turn_on_delta_urad", self.misalignment_turn_on_delta_urad),
        ] {
            nonneg(arg, v)?;
        }
        positive_each("gm_tau_s", &self.gm_tau_s)?;
        let mut m = SensorModel::ideal(&self.axes)?;
        m.m = super::cluster::build_m(&self.axes, &map(&self.scale_factor_ppm, u::ppm), &map(&self.misalignment_urad, u::urad))?;
        m.bias = map(&self.bias_ug, u::ug);
        m.asymmetry = map(&self.asymmetry_ppm, u::ppm);
        m.k2 = map(&self.k2_ug_per_g2, |x| u::ug(x) / (G0 * G0));
        m.k3 = map(&self.k3_ug_per_g3, |x| u::ug(x) / (G0 * G0 * G0));
        m.dead_zone = map(&self.dead_zone_ug, u::ug);
        m.range = u::g(self.range_g);
        m.white = map(&self.vrw_m_s_rt_h, u::m_s_rt_h);
        m.flicker_b = map(&self.bias_instability_ug, u::ug);
        m.flicker_f_lo = self.flicker_f_lo_hz;
        m.flicker_f_hi = self.flicker_f_hi_hz;
        m.gm_sigma = map(&self.gm_sigma_ug, u::ug);
        m.gm_tau = self.gm_tau_s.clone();
        m.bias_rw = map(&self.bias_rw_ug_rt_h, u::ug_rt_h);
        m.harmonics = harmonics(&self.harmonics, u::ug);
        m.quant = quant(self.quant_mode, u::mm_s(self.lsb_mm_s), u::ug(self.lsb_ug))?;
        m.bias_tc = map(&self.bias_tc_ug_per_k, u::ug);
        m.scale_tc = map(&self.scale_tc_ppm_per_k, u::ppm);
        m.temp_ref = self.temp_ref_c;
        m.sens1 = map(&self.rate_sens_ug_per_dps, |x| u::ug(x) / DEG);
        m.lever_arm = self.lever_arm_m.clone();
        m.hinge_axis = self.hinge_axis.clone();
        m.hinge_offset = self.hinge_offset_m.clone();
        m.turn_on = TurnOnSpec {
            bias0: u::ug(self.bias_turn_on_ug), bias_delta: u::ug(self.bias_turn_on_delta_ug),
            scale0: u::ppm(self.scale_turn_on_ppm), scale_delta: u::ppm(self.scale_turn_on_delta_ppm),
            mis0: u::urad(self.misalignment_turn_on_urad), mis_delta: u::urad(self.misalignment_turn_on_delta_urad),
        };
        m.scale_rw = map(&self.scale_rw_ppm_rt_h, u::ppm_rt_h);
        Ok(m)
    }
}

impl ImuSpec {
    /// Error-free IMU with orthogonal triads.
    pub fn ideal() -> Self {
        ImuSpec { gyro: GyroSpec::ideal_triad(), accel: AccelSpec::ideal_triad(), faults: Vec::new(), turn_on: 0 }
    }

    /// Converts to the SI [`ImuModel`].
    pub fn to_model(&self) -> Result<ImuModel> {
        let faults = self
            .faults
            .iter()
            .map(|f| {
                let step = match f.cluster {
                    SensorKind::Gyro => u::dph(f.step),
                    SensorKind::Accel => u::ug(f.step),
                };
                if !step.is_finite() {
                    return Err(Error::NonFinite { arg: "faults.step", index: f.sensor, value: f.step });
                }
                let kind = match f.kind {
                    FaultSpecKind::Stuck => FaultKind::Stuck,
                    FaultSpecKind::BiasStep => FaultKind::BiasStep(step),
                    FaultSpecKind::Dropout => FaultKind::Dropout,
                };
                Ok(Fault { kind_of_sensor: f.cluster, sensor: f.sensor, kind, t_start: f.t_start_s, t_end: f.t_end_s })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(ImuModel { gyro: self.gyro.to_model()?, accel: self.accel.to_model()?, faults, turn_on: self.turn_on })
    }
}

fn map(v: &[f64], f: impl Fn(f64) -> f64) -> Vec<f64> {
    v.iter().map(|x| f(*x)).collect()
}

fn harmonics(h: &[HarmonicSpec], f: impl Fn(f64) -> f64) -> Vec<HarmonicTerm> {
    h.iter()
        .map(|h| HarmonicTerm { sensor: h.sensor, amplitude: f(h.amplitude), freq_hz: h.freq_hz, phase: h.phase_rad })
        .collect()
}

fn quant(kind: QuantKind, lsb_increment: f64, lsb_rate: f64) -> Result<QuantMode> {
    Ok(match kind {
        QuantKind::None => QuantMode::None,
        QuantKind::Accumulating => {
            positive("lsb (increment, accumulating mode)", lsb_increment)?;
            QuantMode::Accumulating { lsb: lsb_increment }
        }
        QuantKind::Independent => {
            positive("lsb (rate, independent mode)", lsb_rate)?;
            QuantMode::Independent { lsb: lsb_rate }
        }
    })
}

fn shape(arg: &'static str, v: &[f64], w: usize, n: usize) -> Result<()> {
    if v.len() != w * n {
        let expected = if w == 1 { format!("length {n} (one per sensor)") } else { format!("{n} rows of {w}") };
        return Err(Error::Shape { arg, expected, got: format!("{} values", v.len()) });
    }
    crate::error::check_finite(arg, v)
}

fn nonneg(arg: &'static str, v: f64) -> Result<()> {
    if v >= 0.0 && !v.is_nan() {
        Ok(())
    } else {
        Err(Error::OutOfRange { arg, message: format!("must be >= 0, got {v}") })
    }
}

/// A per-sensor noise intensity: `n` values (one per sensor), each finite and >= 0.
fn per_sensor_nonneg(arg: &'static str, v: &[f64], n: usize) -> Result<()> {
    shape(arg, v, 1, n)?; // also refuses NaN and inf, naming the sensor index
    match v.iter().position(|x| *x < 0.0) {
        Some(i) => Err(Error::OutOfRange { arg, message: format!("must be >= 0, got {} for sensor {i}", v[i]) }),
        None => Ok(()),
    }
}

fn positive_each(arg: &'static str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !(*x > 0.0 && x.is_finite())) {
        Some(i) => Err(Error::OutOfRange { arg, message: format!("must be > 0, got {} for sensor {i}", v[i]) }),
        None => Ok(()),
    }
}

fn positive(arg: &'static str, v: f64) -> Result<()> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(Error::OutOfRange { arg, message: format!("must be > 0, got {v}") })
    }
}

fn check_axes(axes: &[f64]) -> Result<()> {
    crate::error::check_finite("axes", axes)?;
    for (i, a) in axes.chunks(3).enumerate() {
        let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if (norm - 1.0).abs() > 1e-6 {
            return Err(Error::OutOfRange { arg: "axes", message: format!("row {i} must be a unit vector, has norm {norm}") });
        }
    }
    Ok(())
}
