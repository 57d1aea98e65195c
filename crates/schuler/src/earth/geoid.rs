//! Geoid heights from a global latitude/longitude grid (seed §3.5.3.2 "Geoid Models", Fig. 3.6).
//!
//! The geoid height (undulation) `N` is the height of the geoid above the WGS84 ellipsoid,
//! measured along the ellipsoid normal, in metres. An ellipsoidal height `h` (what GNSS gives)
//! and the orthometric height `H` (height above the geoid, "above mean sea level") are related by
//! `h = H + N`, i.e. `H = h − N`.
//!
//! The grid holds `N` at the nodes of a regular, global grid: row `r` at geodetic latitude
//! `lat0 + r·dlat` with `lat0 = −π/2` and row `rows − 1` at `+π/2` (south to north), column `c` at
//! longitude `lon0 + c·dlon` with `cols·dlon = 2π` (no duplicated seam column). Two interpolators:
//!
//! * [`Interpolation::Bilinear`]: the 2×2 cell corners; exact for `a + b·x + c·y + d·x·y`.
//! * [`Interpolation::Cubic`]: tensor-product 4-point Lagrange cubic over the 4×4 nodes around the
//!   cell; it passes through the nodes (continuous across cells) and reproduces every polynomial
//!   of degree ≤ 3 in each grid coordinate exactly; its error is O(h⁴) for a smooth field.
//!
//! Stencils reaching beyond a pole use the node on the other side of the pole: the point at
//! latitude `−π/2 − δ`, longitude `λ` is the point at `−π/2 + δ`, `λ + π`, so row `−k` reads row
//! `k` half a turn away (hence `cols` must be even), and likewise at the north pole. Longitudes
//! wrap modulo 2π, so any finite longitude is accepted.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::error::{check_latitude, Error, Result};

/// Interpolation scheme of [`GeoidGrid`] evaluations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Bilinear over the 2×2 nodes of the cell (O(h²) error, continuous, kinked slope).
    Bilinear,
    /// Tensor-product 4-point Lagrange cubic over the 4×4 nodes around the cell (O(h⁴) error).
    Cubic,
}

impl Interpolation {
    /// Parses `"bilinear"` or `"cubic"`; anything else is refused naming `arg`.
    pub fn parse(arg: &'static str, name: &str) -> Result<Self> {
        match name {
            "bilinear" => Ok(Self::Bilinear),
            "cubic" => Ok(Self::Cubic),
            other => Err(Error::OutOfRange {
                arg,
                message: format!("interpolation must be \"cubic\" or \"bilinear\", got {other:?}"),
            }),
        }
    }
}

/// Layout of a global grid: `rows × cols` nodes, row `r` at latitude `lat0 + r·dlat` (rad),
/// column `c` at longitude `lon0 + c·dlon` (rad). Row-major storage: node `(r, c)` is
/// `values[r·cols + c]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridLayout {
    /// Number of latitude rows (south pole to north pole inclusive).
    pub rows: usize,
    /// Number of longitude columns (one full turn, seam column not repeated).
    pub cols: usize,
    /// Latitude of row 0, rad; must be −π/2.
    pub lat0: f64,
    /// Longitude of column 0, rad (any value; e.g. −π or 0).
    pub lon0: f64,
    /// Latitude spacing, rad; must equal π/(rows − 1).
    pub dlat: f64,
    /// Longitude spacing, rad; must equal 2π/cols.
    pub dlon: f64,
}

/// A global grid of geoid heights `N` (m above the WGS84 ellipsoid), interpolated at any
/// geodetic latitude in [−π/2, π/2] and any finite longitude.
#[derive(Debug, Clone, PartialEq)]
pub struct GeoidGrid {
    layout: GridLayout,
    /// Node values in m, row-major, f32: grid heights carry ≤ 5 significant digits (mm of 100 m).
    values: Vec<f32>,
}

/// Relative tolerance on the spacing metadata (a layout given in degrees and converted to radians
/// is consistent to ~1e-15; 1e-9 still catches every off-by-one in `rows` or `cols`).
const LAYOUT_RTOL: f64 = 1e-9;

fn layout_error(message: String) -> Error {
    Error::OutOfRange {
        arg: "layout",
        message,
    }
}

impl GeoidGrid {
    /// Builds a grid from its layout and its `rows·cols` node values (m, row-major, south row
    /// first). Refuses (never panics) fewer than 2 rows or 4 columns, an odd column count, a
    /// spacing that does not tile pole-to-pole and one full turn, a first row not at −π/2, a
    /// wrong number of values and non-finite values.
    pub fn new(layout: GridLayout, values: Vec<f32>) -> Result<Self> {
        let GridLayout {
            rows,
            cols,
            lat0,
            lon0,
            dlat,
            dlon,
        } = layout;
        if rows < 2 || cols < 4 || cols % 2 != 0 {
            return Err(layout_error(format!(
                "need rows >= 2 and an even cols >= 4 (pole reflection reads the column half a turn away), got rows = {rows}, cols = {cols}"
            )));
        }
        if !(lat0.is_finite() && (lat0 + FRAC_PI_2).abs() <= LAYOUT_RTOL) {
            return Err(layout_error(format!(
                "lat0 must be -pi/2 rad (row 0 at the south pole), got {lat0}"
            )));
        }
        if !lon0.is_finite() {
            return Err(layout_error(format!("lon0 must be finite, got {lon0}")));
        }
        let dlat_expected = PI / (rows - 1) as f64;
        if !(dlat.is_finite() && (dlat - dlat_expected).abs() <= LAYOUT_RTOL * dlat_expected) {
            return Err(layout_error(format!(
                "dlat must be pi/(rows - 1) = {dlat_expected} rad for {rows} rows from pole to pole, got {dlat}"
            )));
        }
        let dlon_expected = TAU / cols as f64;
        if !(dlon.is_finite() && (dlon - dlon_expected).abs() <= LAYOUT_RTOL * dlon_expected) {
            return Err(layout_error(format!(
                "dlon must be 2 pi/cols = {dlon_expected} rad for {cols} columns over one turn, got {dlon}"
            )));
        }
        let n = rows * cols;
        if values.len() != n {
            return Err(Error::Shape {
                arg: "values",
                expected: format!("rows * cols = {rows} * {cols} = {n} values"),
                got: format!("{} values", values.len()),
            });
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                arg: "values",
                index,
                value: f64::from(values[index]),
            });
        }
        // Store the exact spacings so that node positions do not drift over thousands of rows.
        let layout = GridLayout {
            dlat: dlat_expected,
            dlon: dlon_expected,
            ..layout
        };
        Ok(Self { layout, values })
    }

    /// The grid layout (spacings as π/(rows − 1) and 2π/cols exactly).
    pub fn layout(&self) -> &GridLayout {
        &self.layout
    }

    /// The node values in m, row-major, south row first.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// Geoid height `N` (m above the WGS84 ellipsoid) at geodetic latitude `lat` (rad, in
    /// [−π/2, π/2]) and longitude `lon` (rad, any finite value, wraps). Refuses NaN, infinity and
    /// |lat| > π/2.
    pub fn height(&self, lat: f64, lon: f64, method: Interpolation) -> Result<f64> {
        check_latitude("lat", lat)?;
        if !lon.is_finite() {
            return Err(Error::NonFinite {
                arg: "lon",
                index: 0,
                value: lon,
            });
        }
        Ok(self.eval(lat, lon, method))
    }

    /// Batched [`GeoidGrid::height`]: `out[k] = N(lat[k], lon[k])` (m). All three slices must have
    /// the same length; the first bad input is reported with its index. Allocates nothing.
    pub fn heights_into(
        &self,
        lat: &[f64],
        lon: &[f64],
        method: Interpolation,
        out: &mut [f64],
    ) -> Result<()> {
        check_same_len("lon", lat.len(), lon.len())?;
        check_same_len("out", lat.len(), out.len())?;
        check_inputs(lat, lon)?;
        for ((o, &la), &lo) in out.iter_mut().zip(lat).zip(lon) {
            *o = self.eval(la, lo, method);
        }
        Ok(())
    }

    /// Batched [`GeoidGrid::height`] returning a new vector.
    pub fn heights(&self, lat: &[f64], lon: &[f64], method: Interpolation) -> Result<Vec<f64>> {
        let mut out = vec![0.0; lat.len()];
        self.heights_into(lat, lon, method, &mut out)?;
        Ok(out)
    }

    /// Orthometric heights `H = h − N(lat, lon)` (m above the geoid) from ellipsoidal heights `h`
    /// (m above the WGS84 ellipsoid), element by element into `out`.
    pub fn ellipsoidal_to_orthometric_into(
        &self,
        lat: &[f64],
        lon: &[f64],
        h: &[f64],
        method: Interpolation,
        out: &mut [f64],
    ) -> Result<()> {
        self.shift_heights(lat, lon, ("h", h), -1.0, method, out)
    }

    /// Ellipsoidal heights `h = H + N(lat, lon)` (m above the WGS84 ellipsoid) from orthometric
    /// heights `H` (m above the geoid), element by element into `out`.
    pub fn orthometric_to_ellipsoidal_into(
        &self,
        lat: &[f64],
        lon: &[f64],
        height_msl: &[f64],
        method: Interpolation,
        out: &mut [f64],
    ) -> Result<()> {
        self.shift_heights(lat, lon, ("height_msl", height_msl), 1.0, method, out)
    }

    /// `out[k] = x[k] + sign·N(lat[k], lon[k])` after checking every input.
    fn shift_heights(
        &self,
        lat: &[f64],
        lon: &[f64],
        (arg, x): (&'static str, &[f64]),
        sign: f64,
        method: Interpolation,
        out: &mut [f64],
    ) -> Result<()> {
        check_same_len(arg, lat.len(), x.len())?;
        crate::error::check_finite(arg, x)?;
        self.heights_into(lat, lon, method, out)?;
        for (o, &v) in out.iter_mut().zip(x) {
            *o = v + sign * *o;
        }
        Ok(())
    }

    /// Interpolates at a checked position (finite lon, |lat| ≤ π/2).
    fn eval(&self, lat: f64, lon: f64, method: Interpolation) -> f64 {
        let (row, y, col, x) = self.cell(lat, lon);
        match method {
            Interpolation::Bilinear => {
                let v = |dr: i64, dc: i64| self.node(row + dr, col + dc);
                (1.0 - y) * ((1.0 - x) * v(0, 0) + x * v(0, 1))
                    + y * ((1.0 - x) * v(1, 0) + x * v(1, 1))
            }
            Interpolation::Cubic => {
                let wx = lagrange4(x);
                let wy = lagrange4(y);
                let mut sum = 0.0;
                for (dr, wr) in (-1..=2).zip(wy) {
                    let mut line = 0.0;
                    for (dc, wc) in (-1..=2).zip(wx) {
                        line += wc * self.node(row + dr, col + dc);
                    }
                    sum += wr * line;
                }
                sum
            }
        }
    }

    /// The cell holding the point: south-west node `(row, col)` and fractions `y, x ∈ [0, 1]`
    /// towards north and east. `row ≤ rows − 2`, so a point on the north pole sits at `y = 1`.
    fn cell(&self, lat: f64, lon: f64) -> (i64, f64, i64, f64) {
        let l = &self.layout;
        let fy = (lat - l.lat0) / l.dlat;
        let row = (fy.floor() as i64).clamp(0, l.rows as i64 - 2);
        let y = (fy - row as f64).clamp(0.0, 1.0);
        // Reduce the longitude offset to [0, 2π) first so huge longitudes keep their precision.
        let fx = (lon - l.lon0).rem_euclid(TAU) / l.dlon;
        let col = fx.floor() as i64;
        let x = (fx - col as f64).clamp(0.0, 1.0);
        (row, y, col, x)
    }

    /// Node value (m) at possibly out-of-range indices: columns wrap modulo `cols`, rows beyond
    /// a pole are reflected across it onto the column half a turn away.
    fn node(&self, row: i64, col: i64) -> f64 {
        let rows = self.layout.rows as i64;
        let cols = self.layout.cols as i64;
        let (r, c) = if row < 0 {
            (-row, col + cols / 2)
        } else if row > rows - 1 {
            (2 * (rows - 1) - row, col + cols / 2)
        } else {
            (row, col)
        };
        // Stencils reach at most 2 rows past a pole; with rows >= 2 a second reflection is only
        // needed for rows == 2, where clamping gives the same node as reflecting again.
        let r = r.clamp(0, rows - 1);
        let c = c.rem_euclid(cols);
        f64::from(self.values[(r * cols + c) as usize])
    }
}

/// Weights of the 4-point Lagrange cubic through nodes at −1, 0, 1, 2 evaluated at `t ∈ [0, 1]`:
/// `p(t) = Σ w_k f(k − 1)`, exact for cubics; `w = (0, 1, 0, 0)` at `t = 0`, `(0, 0, 1, 0)` at 1.
fn lagrange4(t: f64) -> [f64; 4] {
    let (tp1, tm1, tm2) = (t + 1.0, t - 1.0, t - 2.0);
    [
        -t * tm1 * tm2 / 6.0,
        tp1 * tm1 * tm2 / 2.0,
        -tp1 * t * tm2 / 2.0,
        tp1 * t * tm1 / 6.0,
    ]
}

fn check_same_len(arg: &'static str, n: usize, got: usize) -> Result<()> {
    if n == got {
        Ok(())
    } else {
        Err(Error::Shape {
            arg,
            expected: format!("length {n} (one value per latitude)"),
            got: format!("length {got}"),
        })
    }
}

/// Refuses the first NaN/infinite or |lat| > π/2 entry, naming its index.
fn check_inputs(lat: &[f64], lon: &[f64]) -> Result<()> {
    crate::error::check_finite("lat", lat)?;
    crate::error::check_finite("lon", lon)?;
    if let Some(i) = lat.iter().position(|v| v.abs() > FRAC_PI_2) {
        return Err(Error::OutOfRange {
            arg: "lat",
            message: format!(
                "latitude must lie in [-pi/2, pi/2] rad, got {} at index {i}",
                lat[i]
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A global grid with `rows` rows and `cols` columns sampled from `f(lat, lon)` (rad).
    fn sampled(rows: usize, cols: usize, lon0: f64, f: impl Fn(f64, f64) -> f64) -> GeoidGrid {
        let dlat = PI / (rows - 1) as f64;
        let dlon = TAU / cols as f64;
        let mut values = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            for c in 0..cols {
                values.push(f(-FRAC_PI_2 + r as f64 * dlat, lon0 + c as f64 * dlon) as f32);
            }
        }
        let layout = GridLayout {
            rows,
            cols,
            lat0: -FRAC_PI_2,
            lon0,
            dlat,
            dlon,
        };
        GeoidGrid::new(layout, values).unwrap()
    }

    /// Smooth on the sphere, poles included: degree-1 and degree-2 spherical harmonics (m).
    fn smooth(lat: f64, lon: f64) -> f64 {
        let (x, y, z) = (lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin());
        30.0 * z + 20.0 * x - 10.0 * y
            + 15.0 * x * z
            + 8.0 * (x * x - y * y)
            + 5.0 * (3.0 * z * z - 1.0)
    }

    fn deg(d: f64) -> f64 {
        d.to_radians()
    }

    /// Cubic reproduces every polynomial of degree ≤ 3 in lat and in lon exactly (to the f32
    /// rounding of the nodes, 1e-5 m at 40 m) when the stencil stays off the poles and the seam.
    #[test]
    fn cubic_reproduces_bicubic_polynomials() {
        // Nodes every 2°; lon0 = -180° puts the seam far from the test longitudes.
        let p = |lat: f64, lon: f64| {
            let (u, v) = (lat, lon);
            1.0 + 2.0 * u - 3.0 * v + u * v + 0.5 * u * u * u - 0.7 * v * v * v
                + 0.3 * u * u * v * v * v
        };
        let g = sampled(91, 180, -PI, p);
        for &(la, lo) in &[
            (10.3, 20.7),
            (-45.1, -100.9),
            (77.77, 160.01),
            (-80.5, 3.3),
            (0.0, 0.0),
        ] {
            let (lat, lon) = (deg(la), deg(lo));
            let got = g.height(lat, lon, Interpolation::Cubic).unwrap();
            assert!(
                (got - p(lat, lon)).abs() < 1e-5,
                "{la} {lo}: {got} vs {}",
                p(lat, lon)
            );
        }
    }

    /// Bilinear is exact on bilinear functions and passes through the nodes.
    #[test]
    fn bilinear_reproduces_bilinear_functions() {
        let p = |lat: f64, lon: f64| 3.0 - 2.0 * lat + 1.5 * lon + 0.8 * lat * lon;
        let g = sampled(91, 180, -PI, p);
        for &(la, lo) in &[
            (10.3, 20.7),
            (-45.1, -100.9),
            (88.5, 170.1),
            (-88.9, -179.2),
            (4.0, 6.0),
        ] {
            let (lat, lon) = (deg(la), deg(lo));
            let got = g.height(lat, lon, Interpolation::Bilinear).unwrap();
            assert!(
                (got - p(lat, lon)).abs() < 1e-5,
                "{la} {lo}: {got} vs {}",
                p(lat, lon)
            );
        }
    }

    /// On a field smooth on the sphere (spherical harmonics), the errors obey the interpolation
    /// bounds everywhere: poles, seam and all. With h = 2° = 0.0349 rad and |∂⁴f| ≲ 4·1e2 m:
    /// cubic error ≤ 2·(9/16)/24·h⁴·|∂⁴f| ≈ 3e-5 m; bilinear ≤ 2·h²/8·|∂²f| ≈ 3e-2 m.
    #[test]
    fn smooth_field_within_interpolation_bounds_everywhere() {
        let g = sampled(91, 180, 0.0, smooth);
        let (mut max_cubic, mut max_bilinear) = (0.0_f64, 0.0_f64);
        for i in 0..=180 {
            for j in 0..=360 {
                let lat = deg(-90.0 + i as f64 * 1.0 - 0.37 * (i % 2) as f64).max(-FRAC_PI_2);
                let lon = deg(-180.0 + j as f64 * 1.0 + 0.29);
                let exact = smooth(lat, lon);
                max_cubic = max_cubic
                    .max((g.height(lat, lon, Interpolation::Cubic).unwrap() - exact).abs());
                max_bilinear = max_bilinear
                    .max((g.height(lat, lon, Interpolation::Bilinear).unwrap() - exact).abs());
            }
        }
        assert!(max_cubic < 1e-4, "cubic max error {max_cubic}");
        assert!(max_bilinear < 5e-2, "bilinear max error {max_bilinear}");
        assert!(
            max_cubic * 20.0 < max_bilinear,
            "cubic {max_cubic} should beat bilinear {max_bilinear}"
        );
    }

    /// Values at nodes are the node values, for both schemes (cubic passes through the nodes).
    #[test]
    fn nodes_are_reproduced() {
        let g = sampled(19, 36, deg(-180.0), smooth);
        for (r, c) in [(0, 0), (3, 7), (18, 35), (9, 18), (17, 0)] {
            let lat = -FRAC_PI_2 + r as f64 * g.layout().dlat;
            let lon = deg(-180.0) + c as f64 * g.layout().dlon;
            let node = f64::from(g.values()[r * 36 + c]);
            for m in [Interpolation::Cubic, Interpolation::Bilinear] {
                assert!(
                    (g.height(lat.clamp(-FRAC_PI_2, FRAC_PI_2), lon, m).unwrap() - node).abs()
                        < 1e-12
                );
            }
        }
    }

    /// Longitude wraps: λ, λ ± 2π, λ + 20π give the same value, and values just either side of the
    /// grid seam (lon0) and of ±180° / 0°–360° agree to the field's slope times the step.
    #[test]
    fn longitude_wraps_continuously() {
        for lon0 in [0.0, -PI] {
            let g = sampled(91, 180, lon0, smooth);
            for m in [Interpolation::Cubic, Interpolation::Bilinear] {
                for &la in &[-60.0, 0.0, 33.3, 89.0] {
                    let lat = deg(la);
                    for &lo in &[0.0, 1e-9, 179.99, 180.0, -180.0, 359.999, 123.4] {
                        let lon = deg(lo);
                        let a = g.height(lat, lon, m).unwrap();
                        for k in [-1.0, 1.0, 10.0] {
                            let b = g.height(lat, lon + k * TAU, m).unwrap();
                            assert!((a - b).abs() < 1e-9, "wrap {lo} + {k} turns: {a} vs {b}");
                        }
                    }
                    // Across 0 = 360° and across ±180°: a 1e-7 rad step moves N by ≤ 1e-7·|∂N/∂λ|.
                    for seam in [0.0, PI] {
                        let east = g.height(lat, seam + 1e-7, m).unwrap();
                        let west = g.height(lat, seam - 1e-7, m).unwrap();
                        assert!(
                            (east - west).abs() < 1e-4,
                            "seam {seam} lat {la}: {west} vs {east}"
                        );
                        let exact = smooth(lat, seam);
                        assert!((east - exact).abs() < 5e-2, "seam value {east} vs {exact}");
                    }
                }
            }
        }
    }

    /// At the poles the value does not depend on longitude and matches the field; stencils
    /// crossing the pole read valid nodes (no panic) for every longitude, both grid origins.
    #[test]
    fn poles_are_single_valued_and_in_range() {
        for lon0 in [0.0, -PI] {
            let g = sampled(91, 180, lon0, smooth);
            for pole in [-FRAC_PI_2, FRAC_PI_2] {
                let exact = smooth(pole, 0.0);
                for j in 0..72 {
                    let lon = deg(-180.0 + 5.0 * j as f64 + 0.1);
                    for m in [Interpolation::Cubic, Interpolation::Bilinear] {
                        let v = g.height(pole, lon, m).unwrap();
                        assert!(
                            (v - exact).abs() < 1e-5,
                            "pole {pole} lon {lon}: {v} vs {exact}"
                        );
                        // Just inside the pole: close to the field (cubic), finite for both.
                        let near = g.height(pole - pole.signum() * 1e-3, lon, m).unwrap();
                        assert!((near - smooth(pole - pole.signum() * 1e-3, lon)).abs() < 5e-2);
                    }
                }
            }
        }
        // The smallest grid: 2 rows (the poles only) and 4 columns.
        let tiny = sampled(2, 4, 0.0, |lat, _| lat);
        for lat in [-FRAC_PI_2, -0.3, 0.0, 1.2, FRAC_PI_2] {
            for m in [Interpolation::Cubic, Interpolation::Bilinear] {
                assert!(tiny.height(lat, 2.0, m).unwrap().is_finite());
            }
        }
    }

    /// Batched evaluation equals a loop of single evaluations and reports the bad index.
    #[test]
    fn batch_equals_loop_and_refuses_bad_input() {
        let g = sampled(46, 90, 0.0, smooth);
        let lat: Vec<f64> = (0..50)
            .map(|k| deg(-90.0 + 3.6 * k as f64))
            .map(|v| v.min(FRAC_PI_2))
            .collect();
        let lon: Vec<f64> = (0..50).map(|k| deg(-700.0 + 29.0 * k as f64)).collect();
        let batch = g.heights(&lat, &lon, Interpolation::Cubic).unwrap();
        for k in 0..50 {
            assert_eq!(
                batch[k],
                g.height(lat[k], lon[k], Interpolation::Cubic).unwrap()
            );
        }
        let h: Vec<f64> = (0..50).map(|k| 100.0 * k as f64).collect();
        let mut big_h = vec![0.0; 50];
        let mut back = vec![0.0; 50];
        g.ellipsoidal_to_orthometric_into(&lat, &lon, &h, Interpolation::Cubic, &mut big_h)
            .unwrap();
        g.orthometric_to_ellipsoidal_into(&lat, &lon, &big_h, Interpolation::Cubic, &mut back)
            .unwrap();
        for k in 0..50 {
            assert!((big_h[k] - (h[k] - batch[k])).abs() < 1e-12);
            assert!((back[k] - h[k]).abs() < 1e-9);
        }

        let mut bad_lat = lat.clone();
        bad_lat[7] = 1.6;
        let e = g.heights(&bad_lat, &lon, Interpolation::Cubic).unwrap_err();
        assert!(
            matches!(e, Error::OutOfRange { arg: "lat", .. }) && e.to_string().contains("index 7"),
            "{e}"
        );
        let mut nan_lon = lon.clone();
        nan_lon[3] = f64::NAN;
        assert!(matches!(
            g.heights(&lat, &nan_lon, Interpolation::Cubic),
            Err(Error::NonFinite {
                arg: "lon",
                index: 3,
                ..
            })
        ));
        assert!(matches!(
            g.heights(&lat, &lon[..49], Interpolation::Cubic),
            Err(Error::Shape { arg: "lon", .. })
        ));
        assert!(matches!(
            g.height(f64::NAN, 0.0, Interpolation::Cubic),
            Err(Error::OutOfRange { arg: "lat", .. })
        ));
        assert!(matches!(
            g.height(0.0, f64::INFINITY, Interpolation::Cubic),
            Err(Error::NonFinite { arg: "lon", .. })
        ));
        assert!(Interpolation::parse("method", "spline")
            .unwrap_err()
            .to_string()
            .contains("spline"));
        assert_eq!(
            Interpolation::parse("method", "cubic").unwrap(),
            Interpolation::Cubic
        );
    }

    /// Inconsistent layouts and values are refused with an error, never a panic.
    #[test]
    fn bad_grids_are_refused() {
        let ok = GridLayout {
            rows: 19,
            cols: 36,
            lat0: -FRAC_PI_2,
            lon0: 0.0,
            dlat: PI / 18.0,
            dlon: TAU / 36.0,
        };
        let n = 19 * 36;
        assert!(GeoidGrid::new(ok, vec![0.0; n]).is_ok());
        let bad_layouts = [
            GridLayout {
                rows: 1,
                dlat: PI,
                ..ok
            },
            GridLayout {
                cols: 2,
                dlon: PI,
                ..ok
            },
            GridLayout {
                cols: 35,
                dlon: TAU / 35.0,
                ..ok
            },
            GridLayout { lat0: 0.0, ..ok },
            GridLayout {
                lat0: FRAC_PI_2,
                ..ok
            },
            GridLayout {
                dlat: PI / 19.0,
                ..ok
            },
            GridLayout {
                dlat: -PI / 18.0,
                ..ok
            },
            GridLayout {
                dlon: TAU / 35.0,
                ..ok
            },
            GridLayout {
                dlon: f64::NAN,
                ..ok
            },
            GridLayout {
                lon0: f64::INFINITY,
                ..ok
            },
        ];
        for layout in bad_layouts {
            let n = layout.rows * layout.cols;
            assert!(
                matches!(
                    GeoidGrid::new(layout, vec![0.0; n]),
                    Err(Error::OutOfRange { arg: "layout", .. })
                ),
                "{layout:?}"
            );
        }
        assert!(matches!(
            GeoidGrid::new(ok, vec![0.0; n - 1]),
            Err(Error::Shape { arg: "values", .. })
        ));
        let mut values = vec![0.0; n];
        values[5] = f32::NAN;
        assert!(matches!(
            GeoidGrid::new(ok, values),
            Err(Error::NonFinite {
                arg: "values",
                index: 5,
                ..
            })
        ));
    }
}
