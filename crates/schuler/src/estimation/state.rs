//! The error-state layout: named blocks of states, each state with its name and SI unit.
//!
//! Every layout starts with the navigation errors at fixed indices (the convention of
//! [`crate::estimation`], `docs/estimation.md`):
//!
//! | indices | names | unit | meaning |
//! |---|---|---|---|
//! | 0..3 | `dr_n`, `dr_e`, `dr_d` | m | `δr_n = r_est − r_true`, NED metres |
//! | 3..6 | `dv_n`, `dv_e`, `dv_d` | m/s | `δv_n = v_est − v_true` |
//! | 6..9 | `phi_n`, `phi_e`, `phi_d` | rad | `c_nb_true = exp([φ×]) c_nb_est` |
//!
//! followed by optional sensor-error blocks in the order they were added (a block appears at
//! most once). Sensor errors are "measured minus true": a gyro reads
//! `w̃_ib_b = (I + diag(s_g)) w_ib_b + b_g + (GM part) + n_g`, an accelerometer triad likewise.

use std::ops::Range;

use crate::{Error, Result};

/// Index of the first position, velocity and attitude state (fixed in every layout).
pub const POS: usize = 0;
/// Index of the first velocity-error state.
pub const VEL: usize = 3;
/// Index of the first attitude-error state.
pub const ATT: usize = 6;
/// Number of navigation-error states (position, velocity, attitude).
pub const NAV_STATES: usize = 9;

/// How a bias block evolves in time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BiasModel {
    /// `ḃ = 0` (a turn-on bias: only an initial variance).
    RandomConstant,
    /// `ḃ = w`, `w` white (the bias random walk; PSD from the spec).
    RandomWalk,
    /// First-order Gauss–Markov `ḃ = −b/τ + w`, `τ` per axis (s), `E[w w] = 2σ²/τ`.
    GaussMarkov {
        /// Correlation time per axis, s.
        tau: [f64; 3],
    },
}

/// What a block of states is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BlockKind {
    /// `δr_n`, m.
    Position,
    /// `δv_n`, m/s.
    Velocity,
    /// `φ`, rad.
    Attitude,
    /// Gyro bias (turn-on and random walk), body axes, rad/s.
    GyroBias(BiasModel),
    /// Accelerometer bias (turn-on and random walk), body axes, m/s².
    AccelBias(BiasModel),
    /// A second, correlated gyro bias (Gauss–Markov; the simulator's GM and 1/f terms), rad/s.
    GyroMarkov(BiasModel),
    /// A second, correlated accelerometer bias (Gauss–Markov), m/s².
    AccelMarkov(BiasModel),
    /// Gyro scale-factor errors, dimensionless (random constant plus optional random walk).
    GyroScale,
    /// Accelerometer scale-factor errors, dimensionless.
    AccelScale,
    /// The altimeter loop's accumulated down-acceleration correction (the navigator's `b` of
    /// [`crate::strapdown::VerticalChannel::Altimeter`]), m/s². Its true value is 0.
    AltimeterLoop,
}

impl BlockKind {
    /// `(prefix, unit, len)` of the block's states.
    fn naming(&self) -> (&'static str, &'static str, usize) {
        match self {
            BlockKind::Position => ("dr", "m", 3),
            BlockKind::Velocity => ("dv", "m/s", 3),
            BlockKind::Attitude => ("phi", "rad", 3),
            BlockKind::GyroBias(_) => ("bg", "rad/s", 3),
            BlockKind::AccelBias(_) => ("ba", "m/s^2", 3),
            BlockKind::GyroMarkov(_) => ("bgm", "rad/s", 3),
            BlockKind::AccelMarkov(_) => ("bam", "m/s^2", 3),
            BlockKind::GyroScale => ("sg", "1", 3),
            BlockKind::AccelScale => ("sa", "1", 3),
            BlockKind::AltimeterLoop => ("b_alt", "m/s^2", 1),
        }
    }

    /// The same kind of block, whatever its model parameters (for look-up).
    fn same_slot(&self, other: &BlockKind) -> bool {
        std::mem::discriminant(self) == std::mem::discriminant(other)
    }
}

/// One block: its kind and where it sits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// What the block is.
    pub kind: BlockKind,
    /// First state index.
    pub start: usize,
    /// Number of states.
    pub len: usize,
}

impl Block {
    /// The indices of the block.
    pub fn range(&self) -> Range<usize> {
        self.start..self.start + self.len
    }
}

/// An ordered set of blocks: position, velocity, attitude, then the optional blocks.
#[derive(Debug, Clone, PartialEq)]
pub struct StateLayout {
    blocks: Vec<Block>,
    n: usize,
}

impl Default for StateLayout {
    fn default() -> Self {
        Self::nav()
    }
}

impl StateLayout {
    /// The 9 navigation-error states alone.
    pub fn nav() -> StateLayout {
        let blocks = vec![
            Block { kind: BlockKind::Position, start: POS, len: 3 },
            Block { kind: BlockKind::Velocity, start: VEL, len: 3 },
            Block { kind: BlockKind::Attitude, start: ATT, len: 3 },
        ];
        StateLayout { blocks, n: NAV_STATES }
    }

    /// Appends a block (builder style). Errors: the block is already there, or is one of the
    /// navigation blocks, or a Gauss–Markov `tau` is not positive and finite.
    pub fn with(mut self, kind: BlockKind) -> Result<StateLayout> {
        if matches!(kind, BlockKind::Position | BlockKind::Velocity | BlockKind::Attitude) || self.block(&kind).is_some() {
            return Err(Error::OutOfRange { arg: "layout", message: format!("block {kind:?} is already in the layout") });
        }
        if let BlockKind::GyroBias(m) | BlockKind::AccelBias(m) | BlockKind::GyroMarkov(m) | BlockKind::AccelMarkov(m) = kind {
            if let BiasModel::GaussMarkov { tau } = m {
                if !tau.iter().all(|t| t.is_finite() && *t > 0.0) {
                    return Err(Error::OutOfRange { arg: "tau", message: format!("Gauss-Markov correlation times must be positive and finite (s), got {tau:?}") });
                }
            }
        }
        let len = kind.naming().2;
        self.blocks.push(Block { kind, start: self.n, len });
        self.n += len;
        Ok(self)
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false (the navigation states are always there).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The blocks in order.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// The block of this kind (model parameters ignored), if present.
    pub fn block(&self, kind: &BlockKind) -> Option<&Block> {
        self.blocks.iter().find(|b| b.kind.same_slot(kind))
    }

    /// The indices of the block of this kind, if present.
    pub fn range(&self, kind: &BlockKind) -> Option<Range<usize>> {
        self.block(kind).map(|b| b.range())
    }

    /// State names (`dr_n`, ..., `phi_d`, `bg_x`, ..., `b_alt`): NED components are `_n`,
    /// `_e`, `_d`, body components `_x`, `_y`, `_z`.
    pub fn names(&self) -> Vec<String> {
        let mut out = Vec::with_capacity(self.n);
        for b in &self.blocks {
            let (prefix, _, len) = b.kind.naming();
            if len == 1 {
                out.push(prefix.to_string());
                continue;
            }
            let axes = match b.kind {
                BlockKind::Position | BlockKind::Velocity | BlockKind::Attitude => ["n", "e", "d"],
                _ => ["x", "y", "z"],
            };
            out.extend(axes.iter().map(|a| format!("{prefix}_{a}")));
        }
        out
    }

    /// The SI unit of every state (`m`, `m/s`, `rad`, `rad/s`, `m/s^2`, `1`).
    pub fn units(&self) -> Vec<&'static str> {
        self.blocks.iter().flat_map(|b| std::iter::repeat_n(b.kind.naming().1, b.len)).collect()
    }

    /// `"name unit"` for every state, e.g. `"dr_n m"`, `"bg_x rad/s"` (the `state_names` of
    /// results).
    pub fn labels(&self) -> Vec<String> {
        self.names().into_iter().zip(self.units()).map(|(n, u)| format!("{n} {u}")).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nav_indices_fixed_and_blocks_appended() {
        let l = StateLayout::nav()
            .with(BlockKind::GyroBias(BiasModel::RandomConstant))
            .unwrap()
            .with(BlockKind::AccelBias(BiasModel::RandomWalk))
            .unwrap()
            .with(BlockKind::AltimeterLoop)
            .unwrap();
        assert_eq!(l.len(), 16);
        assert_eq!(l.range(&BlockKind::Position), Some(0..3));
        assert_eq!(l.range(&BlockKind::Velocity), Some(3..6));
        assert_eq!(l.range(&BlockKind::Attitude), Some(6..9));
        assert_eq!(l.range(&BlockKind::GyroBias(BiasModel::RandomWalk)), Some(9..12));
        assert_eq!(l.range(&BlockKind::AltimeterLoop), Some(15..16));
        let lab = l.labels();
        assert_eq!(lab[0], "dr_n m");
        assert_eq!(lab[4], "dv_e m/s");
        assert_eq!(lab[8], "phi_d rad");
        assert_eq!(lab[9], "bg_x rad/s");
        assert_eq!(lab[14], "ba_z m/s^2");
        assert_eq!(lab[15], "b_alt m/s^2");
    }

    #[test]
    fn duplicate_and_bad_blocks_refused() {
        let l = StateLayout::nav().with(BlockKind::GyroScale).unwrap();
        assert!(l.clone().with(BlockKind::GyroScale).is_err());
        assert!(l.clone().with(BlockKind::Attitude).is_err());
        assert!(l.with(BlockKind::GyroMarkov(BiasModel::GaussMarkov { tau: [1.0, 0.0, 1.0] })).is_err());
    }
}
