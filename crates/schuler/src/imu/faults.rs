//! Sensor faults for later detection (seed §3.3.3): stuck output, bias step, dropped samples.
//! Faulty samples stay finite (no NaN); each output sample carries a flag word.

/// Flag bit: the sample was dropped (output increment set to 0).
pub const FLAG_DROPPED: u8 = 1;
/// Flag bit: the output is stuck at the last good increment.
pub const FLAG_STUCK: u8 = 2;
/// Flag bit: a bias-step fault is active.
pub const FLAG_BIAS_STEP: u8 = 4;
/// Flag bit: the output saturated at its range limit.
pub const FLAG_SATURATED: u8 = 8;

/// Which cluster a fault or parameter refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorKind {
    /// Gyroscopes (output rad/s, increments rad).
    Gyro,
    /// Accelerometers (output m/s², increments m/s).
    Accel,
}

/// What goes wrong.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// The output repeats the last increment before the fault.
    Stuck,
    /// A bias step of the given size (SI rate units: rad/s or m/s²) is added.
    BiasStep(f64),
    /// Samples are lost: the output is 0 and flagged.
    Dropout,
}

/// One fault of one sensor, active for sample times `t_start ≤ t_k < t_end` (s, with
/// `t_k = k·dt` the start of sample `k`, counted from the simulator's first sample).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// Cluster.
    pub kind_of_sensor: SensorKind,
    /// Sensor index within the cluster.
    pub sensor: usize,
    /// Fault type.
    pub kind: FaultKind,
    /// Start time, s.
    pub t_start: f64,
    /// End time, s (`f64::INFINITY` for a permanent fault).
    pub t_end: f64,
}

impl Fault {
    /// Whether the fault is active at sample time `t`.
    #[inline]
    pub fn active(&self, t: f64) -> bool {
        t >= self.t_start && t < self.t_end
    }
}
