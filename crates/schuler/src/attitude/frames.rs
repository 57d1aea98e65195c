//! Rotations and vectors typed by their frames, so that a frame mismatch does not compile
//! (the idea of the `sguaba` crate, kept small).
//!
//! `Rot<To, From>` is the DCM `c_<to><from>`: `v_to = c · v_from`. The inner letters cancel in
//! products, `Rot<A, B> * Rot<B, C> = Rot<A, C>` (`c_eb = c_en · c_nb`), and
//! `Rot<To, From> * Vec3<From> = Vec3<To>`:
//!
//! ```
//! use schuler::attitude::frames::{Body, Ecef, Ned, Rot, Vec3};
//! use schuler::attitude::Euler;
//! let c_nb: Rot<Ned, Body> = Rot::from_euler(&Euler { roll: 0.1, pitch: 0.2, yaw: 0.3 });
//! let c_en: Rot<Ecef, Ned> = Rot::identity();
//! let c_eb: Rot<Ecef, Body> = c_en * c_nb;
//! let v_b: Vec3<Body> = Vec3::new(1.0, 0.0, 0.0);
//! let v_e: Vec3<Ecef> = c_eb * v_b;
//! let back: Vec3<Body> = c_eb.transpose() * v_e;
//! assert!((back.inner() - v_b.inner()).amax() < 1e-15);
//! ```
//!
//! Multiplying in the wrong order (inner letters `b` and `e` do not cancel) is a type error:
//!
//! ```compile_fail
//! use schuler::attitude::frames::{Body, Ecef, Ned, Rot};
//! let c_nb: Rot<Ned, Body> = Rot::identity();
//! let c_en: Rot<Ecef, Ned> = Rot::identity();
//! let _wrong = c_nb * c_en;
//! ```
//!
//! and so is rotating a vector resolved in the wrong frame:
//!
//! ```compile_fail
//! use schuler::attitude::frames::{Body, Ned, Rot, Vec3};
//! let c_nb: Rot<Ned, Body> = Rot::identity();
//! let v_n: Vec3<Ned> = Vec3::new(0.0, 0.0, 1.0);
//! let _wrong = c_nb * v_n;
//! ```

use std::fmt;
use std::marker::PhantomData;
use std::ops::{Add, Mul, Neg, Sub};

use nalgebra::{Matrix3, Vector3};

use super::dcm::{check_dcm, dcm_from_quat, quat_from_dcm};
use super::euler::{dcm_from_euler, Euler};
use super::quaternion::Quat;
use super::rotvec::dcm_from_rotvec;
use crate::Result;

/// A coordinate frame marker with its one-letter name of `docs/conventions.md`.
pub trait Frame {
    /// The frame letter used in names like `c_nb`.
    const LETTER: char;
}

macro_rules! frame {
    ($(#[$doc:meta])* $name:ident, $letter:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum $name {}
        impl Frame for $name {
            const LETTER: char = $letter;
        }
    };
}

frame!(/// Earth-centred inertial, `i`.
    Eci, 'i');
frame!(/// Earth-centred Earth-fixed (WGS84), `e`.
    Ecef, 'e');
frame!(/// Local level North-East-Down, `n`.
    Ned, 'n');
frame!(/// Wander-azimuth local level, `w`.
    Wander, 'w');
frame!(/// Gimbaled platform (stable element), `p`.
    Platform, 'p');
frame!(/// Body / sensor axes (forward-right-down), `b`.
    Body, 'b');

/// The rotation `c_<to><from>`: `v_to = c · v_from`. Holds an orthonormal DCM.
pub struct Rot<To, From> {
    c: Matrix3<f64>,
    // fn() -> … keeps Rot Send + Sync + Copy whatever the markers are
    frames: PhantomData<fn() -> (To, From)>,
}

impl<To, From> Clone for Rot<To, From> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<To, From> Copy for Rot<To, From> {}

impl<To: Frame, From: Frame> fmt::Debug for Rot<To, From> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "c_{}{}{:?}", To::LETTER, From::LETTER, self.c)
    }
}

impl<To, From> Rot<To, From> {
    fn wrap(c: Matrix3<f64>) -> Self {
        Rot {
            c,
            frames: PhantomData,
        }
    }

    /// The identity rotation (frames `To` and `From` aligned).
    pub fn identity() -> Self {
        Self::wrap(Matrix3::identity())
    }

    /// Wraps the DCM `c` (`v_to = c · v_from`) after checking it is a rotation
    /// (see [`check_dcm`]); the error names `c`.
    pub fn from_dcm(c: Matrix3<f64>) -> Result<Self> {
        check_dcm("c", &c)?;
        Ok(Self::wrap(c))
    }

    /// Wraps the unit quaternion `q` (`v_to = q ⊗ v_from ⊗ q*`).
    pub fn from_quat(q: Quat) -> Self {
        Self::wrap(dcm_from_quat(q))
    }

    /// The rotation `exp([rv×])` of the rotation vector `rv` (rad).
    pub fn from_rotvec(rv: &Vector3<f64>) -> Self {
        Self::wrap(dcm_from_rotvec(rv))
    }

    /// The rotation `Rz(yaw) · Ry(pitch) · Rx(roll)` (intrinsic Z-Y-X, rad).
    pub fn from_euler(e: &Euler) -> Self {
        Self::wrap(dcm_from_euler(e))
    }

    /// The DCM `c` with `v_to = c · v_from`.
    pub fn dcm(&self) -> Matrix3<f64> {
        self.c
    }

    /// The unit quaternion (`q0 ≥ 0`) of the same rotation.
    pub fn quat(&self) -> Quat {
        quat_from_dcm(&self.c)
    }

    /// The inverse rotation `c_<from><to> = cᵀ`.
    pub fn transpose(&self) -> Rot<From, To> {
        Rot::wrap(self.c.transpose())
    }
}

impl<A, B, C> Mul<Rot<B, C>> for Rot<A, B> {
    type Output = Rot<A, C>;
    /// `c_ac = c_ab · c_bc`.
    fn mul(self, rhs: Rot<B, C>) -> Rot<A, C> {
        Rot::wrap(self.c * rhs.c)
    }
}

impl<To, From> Mul<Vec3<From>> for Rot<To, From> {
    type Output = Vec3<To>;
    /// `v_to = c · v_from`.
    fn mul(self, rhs: Vec3<From>) -> Vec3<To> {
        Vec3::from_inner(self.c * rhs.v)
    }
}

/// A 3-vector resolved in frame `F` (any unit; the type carries only the frame).
pub struct Vec3<F> {
    v: Vector3<f64>,
    frame: PhantomData<fn() -> F>,
}

impl<F> Clone for Vec3<F> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<F> Copy for Vec3<F> {}

impl<F: Frame> fmt::Debug for Vec3<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}_{}", self.v.as_slice(), F::LETTER)
    }
}

impl<F> PartialEq for Vec3<F> {
    fn eq(&self, other: &Self) -> bool {
        self.v == other.v
    }
}

impl<F> Vec3<F> {
    /// The vector `[x, y, z]` resolved in `F`.
    pub fn new(x: f64, y: f64, z: f64) -> Self {
        Self::from_inner(Vector3::new(x, y, z))
    }

    /// Tags a plain vector as resolved in `F`.
    pub fn from_inner(v: Vector3<f64>) -> Self {
        Vec3 {
            v,
            frame: PhantomData,
        }
    }

    /// The plain components.
    pub fn inner(&self) -> Vector3<f64> {
        self.v
    }
}

impl<F> Add for Vec3<F> {
    type Output = Vec3<F>;
    fn add(self, rhs: Self) -> Self {
        Self::from_inner(self.v + rhs.v)
    }
}

impl<F> Sub for Vec3<F> {
    type Output = Vec3<F>;
    fn sub(self, rhs: Self) -> Self {
        Self::from_inner(self.v - rhs.v)
    }
}

impl<F> Neg for Vec3<F> {
    type Output = Vec3<F>;
    fn neg(self) -> Self {
        Self::from_inner(-self.v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_and_transpose() {
        let c_nb: Rot<Ned, Body> = Rot::from_euler(&Euler {
            roll: 0.2,
            pitch: -0.1,
            yaw: 1.0,
        });
        let c_en: Rot<Ecef, Ned> = Rot::from_rotvec(&Vector3::new(0.3, 0.5, -0.2));
        let c_eb = c_en * c_nb;
        assert!((c_eb.dcm() - c_en.dcm() * c_nb.dcm()).amax() < 1e-15);
        let id: Rot<Body, Body> = c_nb.transpose() * c_nb;
        assert!((id.dcm() - Matrix3::identity()).amax() < 1e-15);
        let v_b: Vec3<Body> = Vec3::new(1.0, 2.0, 3.0);
        assert!(((c_eb * v_b).inner() - c_en.dcm() * (c_nb.dcm() * v_b.inner())).amax() < 1e-14);
        assert!(Rot::<Ned, Body>::from_dcm(Matrix3::identity() * 2.0).is_err());
        assert!((Rot::<Ned, Body>::from_quat(c_nb.quat()).dcm() - c_nb.dcm()).amax() < 1e-15);
        assert_eq!(format!("{:?}", v_b), "[1.0, 2.0, 3.0]_b");
    }
}
