//! Bindings of the core's geoid grid: a `GeoidGrid` class holding the grid once, so that each
//! evaluation passes only the query points (no copy of the ~2 M-node grid per call).

use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use schuler::earth::geoid::{GeoidGrid as CoreGrid, GridLayout, Interpolation};

use crate::convert::{slice1, to_py_err, vec_to_py};

/// A global grid of geoid heights N (m above the WGS84 ellipsoid); see the core's `GeoidGrid`.
#[pyclass(frozen, name = "GeoidGrid", module = "schuler._core")]
pub struct PyGeoidGrid {
    grid: CoreGrid,
}

fn method_of(name: &str) -> PyResult<Interpolation> {
    Interpolation::parse("method", name).map_err(to_py_err)
}

#[pymethods]
impl PyGeoidGrid {
    /// `values`: (rows, cols) float64 N in m, row 0 at lat0 = -pi/2, column 0 at lon0 (rad);
    /// `dlat` = pi/(rows-1), `dlon` = 2 pi/cols (rad).
    #[new]
    #[pyo3(signature = (values, *, lat0, lon0, dlat, dlon))]
    fn new(
        values: PyReadonlyArray2<'_, f64>,
        lat0: f64,
        lon0: f64,
        dlat: f64,
        dlon: f64,
    ) -> PyResult<Self> {
        let shape = values.shape();
        let (rows, cols) = (shape[0], shape[1]);
        // Read in logical (row-major) order whatever the memory layout: `as_slice` would accept a
        // Fortran-ordered array and hand over its columns as rows.
        let nodes: Vec<f32> = values.as_array().iter().map(|&v| v as f32).collect();
        let layout = GridLayout {
            rows,
            cols,
            lat0,
            lon0,
            dlat,
            dlon,
        };
        let grid = CoreGrid::new(layout, nodes).map_err(to_py_err)?;
        Ok(Self { grid })
    }

    #[getter]
    fn rows(&self) -> usize {
        self.grid.layout().rows
    }
    #[getter]
    fn cols(&self) -> usize {
        self.grid.layout().cols
    }
    #[getter]
    fn lat0(&self) -> f64 {
        self.grid.layout().lat0
    }
    #[getter]
    fn lon0(&self) -> f64 {
        self.grid.layout().lon0
    }
    #[getter]
    fn dlat(&self) -> f64 {
        self.grid.layout().dlat
    }
    #[getter]
    fn dlon(&self) -> f64 {
        self.grid.layout().dlon
    }

    /// N (m) at 1-D lat, lon (rad) of equal length; the GIL is released during the evaluation.
    #[pyo3(signature = (lat, lon, method = "cubic"))]
    fn heights<'py>(
        &self,
        py: Python<'py>,
        lat: PyReadonlyArray1<'py, f64>,
        lon: PyReadonlyArray1<'py, f64>,
        method: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = method_of(method)?;
        let (la, lo) = (slice1("lat", &lat)?, slice1("lon", &lon)?);
        let out = py
            .detach(|| self.grid.heights(la, lo, m))
            .map_err(to_py_err)?;
        Ok(vec_to_py(py, out))
    }

    /// H = h - N (m above the geoid) from ellipsoidal heights h (m), 1-D arrays of equal length.
    #[pyo3(signature = (lat, lon, h, method = "cubic"))]
    fn ellipsoidal_to_orthometric<'py>(
        &self,
        py: Python<'py>,
        lat: PyReadonlyArray1<'py, f64>,
        lon: PyReadonlyArray1<'py, f64>,
        h: PyReadonlyArray1<'py, f64>,
        method: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = method_of(method)?;
        let (la, lo, x) = (slice1("lat", &lat)?, slice1("lon", &lon)?, slice1("h", &h)?);
        let mut out = vec![0.0; la.len()];
        py.detach(|| {
            self.grid
                .ellipsoidal_to_orthometric_into(la, lo, x, m, &mut out)
        })
        .map_err(to_py_err)?;
        Ok(vec_to_py(py, out))
    }

    /// h = H + N (m above the WGS84 ellipsoid) from orthometric heights H (m), 1-D arrays.
    #[pyo3(signature = (lat, lon, height_msl, method = "cubic"))]
    fn orthometric_to_ellipsoidal<'py>(
        &self,
        py: Python<'py>,
        lat: PyReadonlyArray1<'py, f64>,
        lon: PyReadonlyArray1<'py, f64>,
        height_msl: PyReadonlyArray1<'py, f64>,
        method: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = method_of(method)?;
        let (la, lo, x) = (
            slice1("lat", &lat)?,
            slice1("lon", &lon)?,
            slice1("height_msl", &height_msl)?,
        );
        let mut out = vec![0.0; la.len()];
        py.detach(|| {
            self.grid
                .orthometric_to_ellipsoidal_into(la, lo, x, m, &mut out)
        })
        .map_err(to_py_err)?;
        Ok(vec_to_py(py, out))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGeoidGrid>()?;
    Ok(())
}
