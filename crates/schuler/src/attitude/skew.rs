//! The skew-symmetric (cross-product) matrix.

use nalgebra::{Matrix3, Vector3};

/// Returns `[v×]`, the matrix with `[v×] · w = v × w` for every `w`:
/// `[[0, −v3, v2], [v3, 0, −v1], [−v2, v1, 0]]` (same units as `v`).
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skew_times_w_is_cross_product() {
        let v = Vector3::new(0.3, -1.2, 2.5);
        let w = Vector3::new(-0.7, 0.4, 1.1);
        assert!((skew(&v) * w - v.cross(&w)).amax() < 1e-15);
        assert_eq!(skew(&v).transpose(), -skew(&v));
    }
}
