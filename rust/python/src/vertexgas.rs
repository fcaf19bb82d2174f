//! Bindings of the vertexgas engine (`forcespace._core`): numpy in and out, errors mapped once,
//! the GIL released around long work, Ctrl-C polled between chunks. The documented Python API
//! is `forcespace.vertexgas`.

use forcespace_cell::Vec2;
use forcespace_vertexgas::estimators::{staged, uniform};
use forcespace_vertexgas::{Potential, Settings, Shape, Simulation, SweepMode, Table, default_levels, gamma_box};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use crate::cell::points_from;
use crate::errors::{Error, Result};

/// Worker pools by thread count, built once per process and shared by every call (a pool costs
/// a thread spawn per worker; the Monte Carlo calls it once per chunk of sweeps).
static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();

/// The shared pool of `threads` workers (results do not depend on it: one random stream per
/// checkerboard cell and sweep).
fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>> {
    if threads == 0 {
        return Err(Error::parameter("threads must be >= 1, got 0"));
    }
    let mut pools = POOLS.get_or_init(|| Mutex::new(HashMap::new())).lock().unwrap_or_else(|e| e.into_inner());
    if let Some(p) = pools.get(&threads) {
        return Ok(Arc::clone(p));
    }
    let p = Arc::new(rayon::ThreadPoolBuilder::new().num_threads(threads).build()?);
    pools.insert(threads, Arc::clone(&p));
    Ok(p)
}

fn mode_of(mode: &str) -> Result<SweepMode> {
    match mode {
        "checkerboard" => Ok(SweepMode::Checkerboard),
        "sequential" => Ok(SweepMode::Sequential),
        _ => Err(Error::parameter(format!("mode must be 'checkerboard' or 'sequential', got {mode:?}"))),
    }
}

fn points_array(p: &[Vec2]) -> Array2<f64> {
    let mut a = Array2::zeros((p.len(), 2));
    for (k, v) in p.iter().enumerate() {
        a[[k, 0]] = v.x;
        a[[k, 1]] = v.y;
    }
    a
}

/// The pair potential (see `forcespace.potential.PairPotential`).
#[pyclass(name = "VertexGasPotential", module = "forcespace._core", frozen, skip_from_py_object)]
pub struct PyPotential {
    inner: Potential,
}

fn fermi_of(h_co: Option<f64>, steepness: f64) -> Option<(f64, f64)> {
    h_co.map(|h| (h, steepness))
}

/// The potential with an optional hard wall and, with `compile`, its compiled table (`levels`:
/// `(extent, spacing)` pairs, default `default_levels(range)`).
fn finish(p: Potential, wall: Option<f64>, compile: bool, levels: Option<Vec<(f64, f64)>>) -> Result<Potential> {
    let p = match wall {
        Some(w) => p.with_wall(w)?,
        None => p,
    };
    if !compile {
        return Ok(p);
    }
    let lv = levels.unwrap_or_else(|| default_levels(p.range()));
    Ok(p.compile(&lv)?)
}

/// A compiled table's levels [(extent, dx, dy)] (h units), inner radius (h units) and size (bytes).
type CompiledInfo = (Vec<(f64, f64, f64)>, f64, usize);

#[pymethods]
impl PyPotential {
    /// V2 tabulated on nodes x0 + i dx, y0 + j dy; values (nx, ny), first index x; bilinear.
    #[staticmethod]
    /// `wall`: V = V_CAP for |h| < wall; `compile`: evaluate through the compiled table
    /// (`levels` = [(extent, spacing), ...], default the engine's `default_levels(range)`).
    #[pyo3(signature = (x0, dx, y0, dy, values, range, h_hc=None, h_co=None, steepness=3.0, wall=None, compile=false, levels=None))]
    #[allow(clippy::too_many_arguments)]
    fn table(
        x0: f64,
        dx: f64,
        y0: f64,
        dy: f64,
        values: PyReadonlyArray2<'_, f64>,
        range: f64,
        h_hc: Option<f64>,
        h_co: Option<f64>,
        steepness: f64,
        wall: Option<f64>,
        compile: bool,
        levels: Option<Vec<(f64, f64)>>,
    ) -> Result<Self> {
        let v = values.as_array();
        let (nx, ny) = (v.nrows(), v.ncols());
        let flat: Vec<f64> = v.iter().cloned().collect();
        let t = Table::new(x0, dx, nx, y0, dy, ny, flat)?;
        let inner = Potential::new(Shape::Table(t), h_hc, fermi_of(h_co, steepness), range)?;
        Ok(PyPotential { inner: finish(inner, wall, compile, levels)? })
    }

    /// The compiled table's levels [(extent, dx, dy)], inner radius and bytes, or None.
    fn compiled_info(&self) -> Option<CompiledInfo> {
        self.inner.compiled().map(|c| (c.levels().to_vec(), c.inner(), c.bytes()))
    }

    /// The hard-wall radius, if any.
    #[getter]
    fn wall(&self) -> Option<f64> {
        self.inner.wall()
    }

    /// Isotropic Gaussian V2 = amplitude exp(-|h|²/(2 width²)).
    #[staticmethod]
    #[pyo3(signature = (amplitude, width, range, h_hc=None, h_co=None, steepness=3.0))]
    fn gaussian(
        amplitude: f64,
        width: f64,
        range: f64,
        h_hc: Option<f64>,
        h_co: Option<f64>,
        steepness: f64,
    ) -> Result<Self> {
        let inner = Potential::new(Shape::Gaussian { amplitude, width }, h_hc, fermi_of(h_co, steepness), range)?;
        Ok(PyPotential { inner })
    }

    /// Anisotropic Gaussian with widths w1 along (cos θ, sin θ) and w2 across.
    #[staticmethod]
    #[pyo3(signature = (amplitude, w1, w2, theta, range, h_hc=None, h_co=None, steepness=3.0))]
    #[allow(clippy::too_many_arguments)]
    fn anisotropic_gaussian(
        amplitude: f64,
        w1: f64,
        w2: f64,
        theta: f64,
        range: f64,
        h_hc: Option<f64>,
        h_co: Option<f64>,
        steepness: f64,
    ) -> Result<Self> {
        let inner = Potential::new(
            Shape::AnisotropicGaussian { amplitude, w1, w2, theta },
            h_hc,
            fermi_of(h_co, steepness),
            range,
        )?;
        Ok(PyPotential { inner })
    }

    /// Only the hard core (and cut-off), V2 = 0; `range = 0` with no core is the ideal gas.
    #[staticmethod]
    #[pyo3(signature = (range=0.0, h_hc=None, h_co=None, steepness=3.0))]
    fn zero(range: f64, h_hc: Option<f64>, h_co: Option<f64>, steepness: f64) -> Result<Self> {
        let inner = Potential::new(Shape::Zero, h_hc, fermi_of(h_co, steepness), range)?;
        Ok(PyPotential { inner })
    }

    /// V at separations h (n, 2).
    fn eval<'py>(&self, py: Python<'py>, h: PyReadonlyArray2<'py, f64>) -> Result<Bound<'py, PyArray1<f64>>> {
        let pts = points_from(&h, "h")?;
        let v: Array1<f64> = pts.iter().map(|p| self.inner.eval(*p)).collect();
        Ok(v.into_pyarray(py))
    }

    #[getter]
    fn range(&self) -> f64 {
        self.inner.range()
    }
}

/// A vertex-gas Monte Carlo simulation (see `forcespace.vertexgas.VertexGas`).
#[pyclass(name = "VertexGasSimulation", module = "forcespace._core")]
pub struct PySimulation {
    inner: Simulation,
    pool: Arc<rayon::ThreadPool>,
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (potential, mu, s, sigma, pressure, lam, step, box_step, box_every, mode, seed, threads, images=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        potential: &PyPotential,
        mu: f64,
        s: PyReadonlyArray2<'_, f64>,
        sigma: f64,
        pressure: f64,
        lam: f64,
        step: f64,
        box_step: f64,
        box_every: u64,
        mode: &str,
        seed: u64,
        threads: usize,
        images: bool,
    ) -> Result<Self> {
        let pts = points_from(&s, "s")?;
        let settings =
            Settings { sigma, pressure, lambda: lam, step, box_step, box_every, mode: mode_of(mode)?, seed, images };
        let pool = pool(threads)?;
        let inner = pool.install(|| Simulation::new(potential.inner.clone(), settings, mu, &pts))?;
        Ok(PySimulation { inner, pool })
    }

    /// Runs sweeps in chunks of `chunk` with the GIL released; between chunks, on the calling
    /// thread, Ctrl-C is polled and `callback(done)` called. Returns a dict of the trace;
    /// `interrupted` is True (and `error` the exception) if Ctrl-C or the callback stopped it.
    #[pyo3(signature = (n_sweeps, sample_every, tune, chunk, callback=None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        n_sweeps: u64,
        sample_every: u64,
        tune: bool,
        chunk: u64,
        callback: Option<Py<PyAny>>,
    ) -> Result<Bound<'py, PyDict>> {
        let p = Arc::clone(&self.pool);
        let chunk = chunk.max(1);
        let mut tr = forcespace_vertexgas::Trace::default();
        let mut done = 0u64;
        let mut err: Option<PyErr> = None;
        while done < n_sweeps {
            let n = chunk.min(n_sweeps - done);
            let sim = &mut self.inner;
            let part = py.detach(|| p.install(|| sim.run(n, sample_every, tune, u64::MAX, &mut |_| true)));
            tr.sweep.extend(part.sweep);
            tr.energy.extend(part.energy);
            tr.mu.extend(part.mu);
            tr.area.extend(part.area);
            tr.translate_attempted += part.translate_attempted;
            tr.translate_accepted += part.translate_accepted;
            tr.pairs += part.pairs;
            tr.box_attempted += part.box_attempted;
            tr.box_accepted += part.box_accepted;
            done += n;
            if let Err(e) = py.check_signals() {
                err = Some(e);
                break;
            }
            if let Some(cb) = &callback {
                if let Err(e) = cb.call1(py, (done,)) {
                    err = Some(e);
                    break;
                }
            }
        }
        let d = PyDict::new(py);
        d.set_item("sweep", Array1::from(tr.sweep).into_pyarray(py))?;
        d.set_item("energy", Array1::from(tr.energy).into_pyarray(py))?;
        d.set_item("mu", Array1::from(tr.mu).into_pyarray(py))?;
        d.set_item("area", Array1::from(tr.area).into_pyarray(py))?;
        d.set_item("translate_attempted", tr.translate_attempted)?;
        d.set_item("translate_accepted", tr.translate_accepted)?;
        d.set_item("pairs", tr.pairs)?;
        d.set_item("box_attempted", tr.box_attempted)?;
        d.set_item("box_accepted", tr.box_accepted)?;
        d.set_item("interrupted", err.is_some())?;
        if let Some(e) = err {
            d.set_item("error", e.into_value(py))?;
        }
        Ok(d)
    }

    /// Scaled coordinates s (n, 2) in [0, 1)².
    fn scaled<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_array(&self.inner.state.scaled()).into_pyarray(py)
    }
    /// Heights h = Γ s (n, 2).
    fn heights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_array(&self.inner.state.heights()).into_pyarray(py)
    }
    #[getter]
    fn mu(&self) -> f64 {
        self.inner.state.bx.mu()
    }
    #[getter]
    fn energy(&self) -> f64 {
        self.inner.energy()
    }
    #[getter]
    fn step(&self) -> f64 {
        self.inner.step()
    }
    #[getter]
    fn box_step(&self) -> f64 {
        self.inner.box_step()
    }
    /// The pair energy of the current configuration (same scaled coordinates s) in the box
    /// Γ(mu) (the affine deformation of a box move, without making it); errors when the range
    /// does not fit that box (without images) or the image sum is unaffordable (with images).
    fn energy_at(&self, py: Python<'_>, mu: f64) -> Result<f64> {
        let p = Arc::clone(&self.pool);
        let sim = &self.inner;
        let bx = forcespace_vertexgas::ForceBox::new(mu, sim.state.bx.sigma())?;
        if sim.settings().images {
            forcespace_vertexgas::state::check_images(&bx, sim.potential())?;
        } else {
            forcespace_vertexgas::state::check_range(&bx, sim.potential())?;
        }
        let st = sim.state.affine_to(bx);
        Ok(py.detach(|| p.install(|| forcespace_vertexgas::state::total_energy(&st.bx, sim.potential(), &st.t))))
    }

    /// The pair energy recomputed from scratch.
    fn full_energy(&self, py: Python<'_>) -> f64 {
        let p = Arc::clone(&self.pool);
        let sim = &self.inner;
        py.detach(|| p.install(|| sim.full_energy()))
    }
}

/// Γ(μ) (columns Γx, Γy).
#[pyfunction]
fn vg_gamma_box<'py>(py: Python<'py>, mu: f64, sigma: f64) -> Result<Bound<'py, PyArray2<f64>>> {
    let g = gamma_box(mu, sigma)?;
    let a = Array2::from_shape_vec((2, 2), vec![g[(0, 0)], g[(0, 1)], g[(1, 0)], g[(1, 1)]]).expect("2x2");
    Ok(a.into_pyarray(py))
}

/// Pair energies of n_mc uniform configurations at each μ: (len(mus), n_mc); `images`: the
/// image sum where the range exceeds half the box's smallest width.
#[pyfunction]
#[pyo3(signature = (potential, mus, sigma, nv, n_mc, seed, threads, images=false))]
#[allow(clippy::too_many_arguments)]
fn vg_uniform_energies<'py>(
    py: Python<'py>,
    potential: &PyPotential,
    mus: PyReadonlyArray1<'py, f64>,
    sigma: f64,
    nv: usize,
    n_mc: usize,
    seed: u64,
    threads: usize,
    images: bool,
) -> Result<Bound<'py, PyArray2<f64>>> {
    let mus: Vec<f64> = mus.as_array().to_vec();
    let p = pool(threads)?;
    let pot = potential.inner.clone();
    let out =
        py.detach(|| p.install(|| uniform::uniform_energies_grid_with(&pot, &mus, sigma, nv, n_mc, seed, images)))?;
    let mut a = Array2::zeros((mus.len(), n_mc));
    for (k, row) in out.iter().enumerate() {
        for (n, v) in row.iter().enumerate() {
            a[[k, n]] = *v;
        }
    }
    Ok(a.into_pyarray(py))
}

/// Energies sampled at each λ for each μ: (len(mus), len(lambdas), n_samples).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn vg_sample_stages<'py>(
    py: Python<'py>,
    potential: &PyPotential,
    mus: PyReadonlyArray1<'py, f64>,
    sigma: f64,
    nv: usize,
    lambdas: PyReadonlyArray1<'py, f64>,
    n_equil: u64,
    n_samples: usize,
    thin: u64,
    step: f64,
    mode: &str,
    seed: u64,
    threads: usize,
) -> Result<Bound<'py, numpy::PyArray3<f64>>> {
    let mus: Vec<f64> = mus.as_array().to_vec();
    let st = staged::StageSettings {
        lambdas: lambdas.as_array().to_vec(),
        n_equil,
        n_samples,
        thin,
        step,
        mode: mode_of(mode)?,
        seed,
    };
    let p = pool(threads)?;
    let pot = potential.inner.clone();
    let out = py.detach(|| p.install(|| staged::sample_stages_grid(&pot, &mus, sigma, nv, &st)))?;
    let k = st.lambdas.len();
    let mut a = numpy::ndarray::Array3::zeros((mus.len(), k, n_samples));
    for (i, stages) in out.iter().enumerate() {
        for (j, s) in stages.iter().enumerate() {
            for (n, v) in s.iter().enumerate() {
                a[[i, j, n]] = *v;
            }
        }
    }
    Ok(a.into_pyarray(py))
}

/// Eq. 28 and its bootstrap error from energies u.
#[pyfunction]
fn vg_eps_eq28(u: PyReadonlyArray1<'_, f64>, n_boot: usize, seed: u64) -> (f64, f64) {
    let u = u.as_array().to_vec();
    (uniform::eps_eq28(&u), uniform::eps_eq28_error(&u, n_boot, seed))
}

/// Staged ε and its block-bootstrap error; join = "bar" or "ti".
#[pyfunction]
fn vg_eps_staged(
    lambdas: PyReadonlyArray1<'_, f64>,
    samples: PyReadonlyArray2<'_, f64>,
    join: &str,
    block: usize,
    n_boot: usize,
    seed: u64,
) -> Result<(f64, f64)> {
    let join = match join {
        "bar" => staged::Join::Bar,
        "ti" => staged::Join::Ti,
        _ => return Err(Error::parameter(format!("join must be 'bar' or 'ti', got {join:?}"))),
    };
    let l = lambdas.as_array().to_vec();
    let s = samples.as_array();
    if s.nrows() != l.len() || s.ncols() < 2 {
        return Err(Error::parameter(format!(
            "samples must have shape (len(lambdas) = {}, n >= 2), got {:?}",
            l.len(),
            s.shape()
        )));
    }
    let rows: Vec<Vec<f64>> = s.rows().into_iter().map(|r| r.to_vec()).collect();
    Ok(staged::eps_staged(&l, &rows, join, block, n_boot, seed))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPotential>()?;
    m.add_class::<PySimulation>()?;
    m.add_function(wrap_pyfunction!(vg_gamma_box, m)?)?;
    m.add_function(wrap_pyfunction!(vg_uniform_energies, m)?)?;
    m.add_function(wrap_pyfunction!(vg_sample_stages, m)?)?;
    m.add_function(wrap_pyfunction!(vg_eps_eq28, m)?)?;
    m.add_function(wrap_pyfunction!(vg_eps_staged, m)?)?;
    Ok(())
}
