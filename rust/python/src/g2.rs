//! Bindings of the g2 pair-histogram kernel of `forcespace-analysis`: `forcespace._core.pair_histogram`.

use forcespace_analysis::g2::{BinGrid, pair_histogram as kernel};
use forcespace_cell::{Cell, Vec2};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::cell::points_from;
use crate::errors::{Error, Result};

/// Ordered-pair counts of the minimum images `h_j − h_i` (i ≠ j) of `points` (n, 2) in the cell
/// whose lattice vectors are the columns of `gamma` (2, 2).
///
/// `grid = "cartesian"`: `p0` = half width, `n0` = bins per side, counts (n0, n0), axis 0 = d_x.
/// `grid = "polar"`: `p0` = r_max, `n0` = rings, `n1` = sectors of θ ∈ [−π, π), counts (n0, n1).
/// Returns `(counts (int64), bin areas (float64), cell area)`.
#[pyfunction]
#[pyo3(signature = (gamma, points, grid, p0, n0, n1 = 1))]
#[allow(clippy::type_complexity)]
fn pair_histogram<'py>(
    py: Python<'py>,
    gamma: PyReadonlyArray2<'py, f64>,
    points: PyReadonlyArray2<'py, f64>,
    grid: &str,
    p0: f64,
    n0: usize,
    n1: usize,
) -> Result<(Bound<'py, PyArray2<i64>>, Bound<'py, PyArray2<f64>>, f64)> {
    let g = gamma.as_array();
    if g.shape() != [2, 2] {
        return Err(Error::parameter(format!("gamma must have shape (2, 2), got {:?}", g.shape())));
    }
    let cell = Cell::from_gamma(Vec2::new(g[[0, 0]], g[[1, 0]]), Vec2::new(g[[0, 1]], g[[1, 1]]))?;
    let pts = points_from(&points, "points")?;
    let bins = match grid {
        "cartesian" => BinGrid::cartesian(p0, n0),
        "polar" => BinGrid::polar(p0, n0, n1),
        other => return Err(Error::parameter(format!("grid must be 'cartesian' or 'polar', got {other:?}"))),
    }?;
    let hist = py.detach(move || kernel(&cell, &pts, &bins))?;
    let shape = hist.grid.shape();
    let counts = Array2::from_shape_vec((shape[0], shape[1]), hist.counts.iter().map(|&c| c as i64).collect())
        .expect("grid shape");
    let areas = Array2::from_shape_vec((shape[0], shape[1]), hist.grid.bin_areas()).expect("grid shape");
    Ok((counts.into_pyarray(py), areas.into_pyarray(py), hist.area))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(pair_histogram, m)?)?;
    Ok(())
}
