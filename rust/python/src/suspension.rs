//! Bindings of the suspension engine: `forcespace._core.Suspension` and `random_packing`.
//! No physics here: numpy ↔ Rust, errors → ValueError, the GIL released around stepping.

use forcespace_cell::Vec2;
use forcespace_suspension::{self as fs, Dashpot, DtRule, Integrator, Outcome, Params, RotationStresslet, Simulation, State, Stiffness};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::cell::points_from;
use crate::errors::value_error;

fn vec2_array(v: &[Vec2]) -> Array2<f64> {
    let mut a = Array2::zeros((v.len(), 2));
    for (k, p) in v.iter().enumerate() {
        a[[k, 0]] = p.x;
        a[[k, 1]] = p.y;
    }
    a
}

/// Seeded random non-overlapping bidisperse packing: `(positions (n,2), radii (n,), L)`.
#[pyfunction]
#[pyo3(signature = (n, phi, seed, margin = 5e-3))]
fn random_packing<'py>(py: Python<'py>, n: usize, phi: f64, seed: u64, margin: f64) -> PyResult<Bound<'py, PyDict>> {
    let p = py.detach(|| fs::random_packing(n, phi, seed, margin)).map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("positions", vec2_array(&p.positions).into_pyarray(py))?;
    d.set_item("radii", Array1::from(p.radii.clone()).into_pyarray(py))?;
    d.set_item("l", p.l)?;
    Ok(d)
}

/// A running stress-controlled simulation (see `forcespace.simulate` for the documented API).
#[pyclass(name = "Suspension", module = "forcespace._core")]
pub struct PySuspension {
    inner: Simulation,
}

#[pymethods]
impl PySuspension {
    #[new]
    #[pyo3(signature = (stress, positions, radii, lx, ly, *, strain = 0.0, time = 0.0, step = 0, kn = None,
        contact_pairs = None, contact_stretch = None, delta = 1e-3, h_max = 0.5, repulsion = true,
        lambda_ = 0.02, mu_f = 1.0, kt_ratio = 0.5, kn_fixed = None, kn_initial = None, max_overlap = 0.03,
        stiffness_window = 200, integrator = "euler", disp_max = 1e-3, dt_max = 0.05, skin = 0.15,
        jam_eta = 1e7, jam_steps = 5000, record_every = 0.01, dashpot = "relaxation",
        contact_relaxation_time = 1e-3, dt_rule = "lfdem", rotation_stresslet = "yh", threads = 1,
        min_shear_rate = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        stress: f64,
        positions: PyReadonlyArray2<'_, f64>,
        radii: PyReadonlyArray1<'_, f64>,
        lx: f64,
        ly: f64,
        strain: f64,
        time: f64,
        step: u64,
        kn: Option<f64>,
        contact_pairs: Option<PyReadonlyArray2<'_, i64>>,
        contact_stretch: Option<PyReadonlyArray2<'_, f64>>,
        delta: f64,
        h_max: f64,
        repulsion: bool,
        lambda_: f64,
        mu_f: f64,
        kt_ratio: f64,
        kn_fixed: Option<f64>,
        kn_initial: Option<f64>,
        max_overlap: f64,
        stiffness_window: u64,
        integrator: &str,
        disp_max: f64,
        dt_max: f64,
        skin: f64,
        jam_eta: f64,
        jam_steps: u64,
        record_every: f64,
        dashpot: &str,
        contact_relaxation_time: f64,
        dt_rule: &str,
        rotation_stresslet: &str,
        threads: usize,
        min_shear_rate: f64,
    ) -> PyResult<Self> {
        let mut p = Params::new(stress);
        p.delta = delta;
        p.h_max = h_max;
        p.repulsion = repulsion;
        p.lambda = lambda_;
        p.mu_f = mu_f;
        p.kt_ratio = kt_ratio;
        p.stiffness = match kn_fixed {
            Some(k) => Stiffness::Fixed(k),
            None => Stiffness::Auto { kn: kn_initial.unwrap_or(1000.0 * stress.max(1.0)), max_overlap, window: stiffness_window },
        };
        p.integrator = match integrator {
            "euler" => Integrator::Euler,
            "pc" => Integrator::PredictorCorrector,
            other => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "integrator must be 'euler' or 'pc' (predictor-corrector), got {other:?}"
                )));
            }
        };
        p.dashpot = match dashpot {
            "relaxation" => Dashpot::Relaxation { time: contact_relaxation_time },
            "lubrication" => Dashpot::Lubrication,
            other => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "dashpot must be 'relaxation' (LF_DEM's contact relaxation time) or 'lubrication' (lubrication frozen at contact), got {other:?}"
                )));
            }
        };
        p.dt_rule = match dt_rule {
            "lfdem" => DtRule::Lfdem,
            "rim" => DtRule::RimSpeed,
            other => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "dt_rule must be 'lfdem' (non-affine and sliding speeds) or 'rim' (rim speeds too), got {other:?}"
                )));
            }
        };
        p.rotation_stresslet = match rotation_stresslet {
            "yh" => RotationStresslet::Yh,
            "ym" => RotationStresslet::Ym,
            other => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "rotation_stresslet must be 'yh' (reciprocal theorem) or 'ym' (LF_DEM), got {other:?}"
                )));
            }
        };
        p.threads = threads;
        p.min_shear_rate = min_shear_rate;
        p.disp_max = disp_max;
        p.dt_max = dt_max;
        p.skin = skin;
        p.jam_eta = jam_eta;
        p.jam_steps = jam_steps;
        let pos = points_from(&positions, "positions")?;
        let rad: Vec<f64> = radii.as_array().iter().copied().collect();
        let mut contacts = Vec::new();
        if let (Some(cp), Some(cs)) = (contact_pairs, contact_stretch) {
            let cp = cp.as_array();
            let cs = cs.as_array();
            if cp.nrows() != cs.nrows() || cp.ncols() != 2 || cs.ncols() != 2 {
                return Err(pyo3::exceptions::PyValueError::new_err("contact_pairs and contact_stretch must both have shape (m, 2)"));
            }
            for k in 0..cp.nrows() {
                let (i, j) = (cp[[k, 0]], cp[[k, 1]]);
                if i < 0 || j < 0 || i as usize >= pos.len() || j as usize >= pos.len() || i >= j {
                    return Err(pyo3::exceptions::PyValueError::new_err(format!("contact_pairs[{k}] = ({i}, {j}) must satisfy 0 <= i < j < n")));
                }
                contacts.push((i as usize, j as usize, Vec2::new(cs[[k, 0]], cs[[k, 1]])));
            }
        }
        let kn0 = kn.unwrap_or_else(|| fs::initial_kn(&p));
        let st = State { lx, ly, strain, time, step, positions: pos, radii: rad, kn: kn0, contacts };
        let inner = Simulation::new(p, st, record_every).map_err(value_error)?;
        Ok(PySuspension { inner })
    }

    /// Steps (GIL released) until strain ≥ target, `max_steps` steps, jamming or a stall;
    /// returns "reached", "steps", "jammed" or "stalled".
    fn advance(&mut self, py: Python<'_>, target: f64, max_steps: u64) -> PyResult<&'static str> {
        let sim = &mut self.inner;
        let out = py.detach(|| sim.advance(target, max_steps)).map_err(value_error)?;
        Ok(match out {
            Outcome::Reached => "reached",
            Outcome::Steps => "steps",
            Outcome::Jammed => "jammed",
            Outcome::Stalled => "stalled",
        })
    }

    /// Time-series rows recorded since the last call, as a dict of 1D arrays.
    fn take_records<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let recs = self.inner.take_records();
        let d = PyDict::new(py);
        macro_rules! col {
            ($name:expr, $f:expr) => {
                d.set_item($name, recs.iter().map($f).collect::<Array1<f64>>().into_pyarray(py))?;
            };
        }
        col!("strain", |r| r.strain);
        col!("time", |r| r.time);
        col!("shear_rate", |r| r.gdot);
        col!("viscosity", |r| r.eta);
        col!("viscosity_hydro", |r| r.eta_hydro);
        col!("viscosity_contact", |r| r.eta_contact);
        col!("viscosity_repulsion", |r| r.eta_rep);
        col!("viscosity_dashpot", |r| r.eta_dashpot);
        col!("sigma_xx", |r| r.sigma[0]);
        col!("shear_stress", |r| r.sigma[1]);
        col!("sigma_yy", |r| r.sigma[2]);
        col!("particle_pressure", |r| r.pressure);
        col!("mu", |r| r.mu);
        col!("N1", |r| r.n1);
        col!("contact_number", |r| r.z);
        col!("frictional_fraction", |r| r.frictional_fraction);
        col!("max_overlap", |r| r.max_overlap);
        col!("min_gap", |r| r.min_gap);
        col!("dt", |r| r.dt);
        col!("kn", |r| r.kn);
        col!("solve_residual", |r| r.residual);
        col!("stress_error", |r| r.stress_error);
        col!("coulomb_ratio", |r| r.coulomb);
        Ok(d)
    }

    /// The current configuration with every interacting pair (force of i on j by kind).
    fn snapshot<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = &mut self.inner;
        let s = py.detach(|| sim.snapshot()).map_err(value_error)?;
        let d = PyDict::new(py);
        d.set_item("positions", vec2_array(&s.positions).into_pyarray(py))?;
        d.set_item("radii", Array1::from(s.radii.clone()).into_pyarray(py))?;
        d.set_item("cell", (s.cell[0], s.cell[1], s.cell[2]))?;
        let mut pairs = Array2::<i64>::zeros((s.pairs.len(), 2));
        for (k, &(i, j)) in s.pairs.iter().enumerate() {
            pairs[[k, 0]] = i as i64;
            pairs[[k, 1]] = j as i64;
        }
        d.set_item("pairs", pairs.into_pyarray(py))?;
        d.set_item("contact_normal", vec2_array(&s.contact_normal).into_pyarray(py))?;
        d.set_item("contact_tangential", vec2_array(&s.contact_tangential).into_pyarray(py))?;
        d.set_item("repulsion", vec2_array(&s.repulsion).into_pyarray(py))?;
        d.set_item("lubrication", vec2_array(&s.lubrication).into_pyarray(py))?;
        d.set_item("dashpot", vec2_array(&s.dashpot).into_pyarray(py))?;
        d.set_item("contact_state", Array1::from(s.contact_state.clone()).into_pyarray(py))?;
        d.set_item("velocities", vec2_array(&s.velocities).into_pyarray(py))?;
        d.set_item("angular_velocities", Array1::from(s.omegas.clone()).into_pyarray(py))?;
        d.set_item("drag", vec2_array(&s.drag).into_pyarray(py))?;
        d.set_item("strain", s.strain)?;
        d.set_item("shear_rate", s.gdot)?;
        Ok(d)
    }

    /// The checkpoint: everything needed to continue the run.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let st = self.inner.state();
        let d = PyDict::new(py);
        d.set_item("positions", vec2_array(&st.positions).into_pyarray(py))?;
        d.set_item("radii", Array1::from(st.radii.clone()).into_pyarray(py))?;
        d.set_item("lx", st.lx)?;
        d.set_item("ly", st.ly)?;
        d.set_item("strain", st.strain)?;
        d.set_item("time", st.time)?;
        d.set_item("step", st.step)?;
        d.set_item("kn", st.kn)?;
        let mut cp = Array2::<i64>::zeros((st.contacts.len(), 2));
        let mut cs = Array2::<f64>::zeros((st.contacts.len(), 2));
        for (k, &(i, j, xi)) in st.contacts.iter().enumerate() {
            cp[[k, 0]] = i as i64;
            cp[[k, 1]] = j as i64;
            cs[[k, 0]] = xi.x;
            cs[[k, 1]] = xi.y;
        }
        d.set_item("contact_pairs", cp.into_pyarray(py))?;
        d.set_item("contact_stretch", cs.into_pyarray(py))?;
        Ok(d)
    }

    /// Accumulated strain.
    #[getter]
    fn strain(&self) -> f64 {
        self.inner.state().strain
    }

    /// Wall seconds in (pair search + symbolic, assembly, factorization, solves, the rest), and
    /// the number of symbolic analyses.
    fn timings(&self) -> ([f64; 5], u64) {
        (self.inner.timings.as_array(), self.inner.rebuilds)
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySuspension>()?;
    m.add_function(wrap_pyfunction!(random_packing, m)?)?;
    Ok(())
}
