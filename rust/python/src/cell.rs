//! Bindings of the periodic-cell crate: `forcespace._core.Cell`.

use forcespace_cell::{Cell, CellList, Vec2};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors::{Error, Result};

/// Points of an `(n, 2)` float array.
pub(crate) fn points_from(arr: &PyReadonlyArray2<'_, f64>, name: &str) -> Result<Vec<Vec2>> {
    let a = arr.as_array();
    if a.ncols() != 2 {
        return Err(Error::parameter(format!("{name} must have shape (n, 2), got {:?}", a.shape())));
    }
    let mut out = Vec::with_capacity(a.nrows());
    for (k, row) in a.rows().into_iter().enumerate() {
        if !(row[0].is_finite() && row[1].is_finite()) {
            return Err(Error::parameter(format!("{name}[{k}] is not finite: ({}, {})", row[0], row[1])));
        }
        out.push(Vec2::new(row[0], row[1]));
    }
    Ok(out)
}

/// Pairs `(i, j)` as an `(m, 2)` int64 array.
pub(crate) fn pairs_array(pairs: &[(usize, usize)]) -> Array2<i64> {
    let mut a = Array2::<i64>::zeros((pairs.len(), 2));
    for (k, &(i, j)) in pairs.iter().enumerate() {
        a[[k, 0]] = i as i64;
        a[[k, 1]] = j as i64;
    }
    a
}

/// Points as an `(n, 2)` float64 array.
pub(crate) fn to_array(points: &[Vec2]) -> Array2<f64> {
    let mut a = Array2::zeros((points.len(), 2));
    for (k, p) in points.iter().enumerate() {
        a[[k, 0]] = p.x;
        a[[k, 1]] = p.y;
    }
    a
}

fn offsets_to_array(off: &[[i32; 2]]) -> Array2<i32> {
    let mut a = Array2::zeros((off.len(), 2));
    for (k, o) in off.iter().enumerate() {
        a[[k, 0]] = o[0];
        a[[k, 1]] = o[1];
    }
    a
}

/// A periodic parallelogram cell (see `forcespace.Cell` for the documented Python API).
#[pyclass(name = "Cell", module = "forcespace._core", frozen)]
pub struct PyCell {
    pub(crate) inner: Cell,
}

/// Wrapped points (or minimum images) and their lattice offsets.
type ImageArrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i32>>);

type PairArrays<'py> = (
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<i32>>,
);

#[pymethods]
impl PyCell {
    /// Cell from lattice vectors a = (ax, ay), b = (bx, by).
    #[new]
    fn new(ax: f64, ay: f64, bx: f64, by: f64) -> Result<Self> {
        Ok(PyCell { inner: Cell::new(Vec2::new(ax, ay), Vec2::new(bx, by))? })
    }

    /// Lees–Edwards box: a = (lx, 0), b = (strain·ly mod lx, ly).
    #[staticmethod]
    fn lees_edwards(lx: f64, ly: f64, strain: f64) -> Result<Self> {
        Ok(PyCell { inner: Cell::lees_edwards(lx, ly, strain)? })
    }

    /// Lattice vectors as a 2×2 array whose columns are a and b.
    fn matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let (a, b) = (self.inner.a(), self.inner.b());
        let m = Array2::from_shape_vec((2, 2), vec![a.x, b.x, a.y, b.y]).expect("2x2");
        m.into_pyarray(py)
    }

    #[getter]
    fn area(&self) -> f64 {
        self.inner.area()
    }

    #[getter]
    fn max_cutoff(&self) -> f64 {
        self.inner.max_cutoff()
    }

    #[getter]
    fn widths(&self) -> (f64, f64) {
        let w = self.inner.widths();
        (w[0], w[1])
    }

    /// Wrap points: `box_domain=False` into the parallelogram, `True` into the box aligned with a.
    /// Returns (wrapped (n,2), offsets (n,2) int32) with wrapped = r + n_a a + n_b b.
    fn wrap<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
        box_domain: bool,
    ) -> Result<ImageArrays<'py>> {
        let pts = points_from(&points, "points")?;
        let (w, o): (Vec<Vec2>, Vec<[i32; 2]>) =
            pts.iter().map(|p| if box_domain { self.inner.wrap_box(*p) } else { self.inner.wrap(*p) }).unzip();
        Ok((to_array(&w).into_pyarray(py), offsets_to_array(&o).into_pyarray(py)))
    }

    /// Exact minimum image of differences d (n,2). Returns (images (n,2), offsets (n,2)).
    fn minimum_image<'py>(&self, py: Python<'py>, d: PyReadonlyArray2<'py, f64>) -> Result<ImageArrays<'py>> {
        let pts = points_from(&d, "d")?;
        let (w, o): (Vec<Vec2>, Vec<[i32; 2]>) = pts.iter().map(|p| self.inner.minimum_image(*p)).unzip();
        Ok((to_array(&w).into_pyarray(py), offsets_to_array(&o).into_pyarray(py)))
    }

    /// All pairs i < j within `cutoff` (cell list). Returns (i, j, d, r, offsets).
    fn pairs_within<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
        cutoff: f64,
    ) -> Result<PairArrays<'py>> {
        let pts = points_from(&points, "points")?;
        let cell = self.inner.clone();
        let pairs = py.detach(move || CellList::new(&cell, cutoff, &pts).map(|l| l.pairs()))?;
        let i: Array1<i64> = pairs.iter().map(|p| p.i as i64).collect();
        let j: Array1<i64> = pairs.iter().map(|p| p.j as i64).collect();
        let d: Vec<Vec2> = pairs.iter().map(|p| p.d).collect();
        let r: Array1<f64> = pairs.iter().map(|p| p.r).collect();
        let o: Vec<[i32; 2]> = pairs.iter().map(|p| p.offset).collect();
        Ok((
            i.into_pyarray(py),
            j.into_pyarray(py),
            to_array(&d).into_pyarray(py),
            r.into_pyarray(py),
            offsets_to_array(&o).into_pyarray(py),
        ))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCell>()?;
    Ok(())
}
