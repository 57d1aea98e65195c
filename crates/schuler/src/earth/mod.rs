//! The WGS84 earth model (seed §3.5): ellipsoid constants, radii of curvature, geodetic and
//! Cartesian coordinates, local frames, normal gravity, gravitation and the EGM96 geoid.

pub mod wgs84;
pub mod radii;
pub mod nav_rates;
pub mod ned_anchor;
pub mod geodetic;
pub mod local_frames;
pub mod normal_gravity;
pub mod gravitation;
pub mod geoid;

pub use wgs84::{Ellipsoid, WGS84_A, WGS84_GM, WGS84_INV_F, WGS84_OMEGA_IE};
