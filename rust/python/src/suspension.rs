//! Binding of the suspension engine's simulation: `forcespace._core.Suspension`. No physics
//! here: numpy ↔ Rust, errors classified once (`crate::errors`), the GIL released around
//! stepping. Its keywords are the engine's parameter table's (`crate::params`), its protocol is
//! read by `crate::protocol`, a checkpoint (the state written, and its contacts, pattern and
//! step history read back) by `crate::checkpoint`; the random packing is `crate::packing`.

use forcespace_cell::Vec2;
use forcespace_suspension::{self as fs, Carry, Outcome, Protocol, Simulation, State};
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::cell::{pairs_array, points_from, to_array};
use crate::checkpoint::{carry_from, contacts_from, pairs_from, state_dict};
use crate::errors::{Error, Result};
use crate::params::params_from;
use crate::protocol::protocol_from;

/// A running simulation (see `forcespace.simulate` for the documented API): steady shear at
/// the imposed `stress`, or the shear `protocol` (a dict of `forcespace.protocols`).
///
/// Keywords after the state are those of [`crate::params::simulator_parameters`] (their defaults: the engine's).
#[pyclass(name = "Suspension", module = "forcespace._core")]
pub struct PySuspension {
    inner: Simulation,
    /// Whether a protocol was given: the records then carry its columns.
    protocol: bool,
}

#[pymethods]
impl PySuspension {
    #[new]
    #[pyo3(signature = (stress, positions, radii, lx, ly, *, strain = 0.0, time = 0.0, step = 0, kn = None,
        contact_pairs = None, contact_stretch = None, record_every = None, next_record = None, protocol = None,
        protocol_strain = None, carry = None, pattern_pairs = None, pattern_disp = None, pattern_strain = None,
        **params))]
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
        record_every: Option<f64>,
        next_record: Option<f64>,
        protocol: Option<&Bound<'_, PyDict>>,
        protocol_strain: Option<f64>,
        carry: Option<&Bound<'_, PyDict>>,
        pattern_pairs: Option<PyReadonlyArray2<'_, i64>>,
        pattern_disp: Option<PyReadonlyArray2<'_, f64>>,
        pattern_strain: Option<f64>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> Result<Self> {
        let p = params_from(stress, params)?;
        let pos = points_from(&positions, "positions")?;
        let rad: Vec<f64> = radii.as_array().iter().copied().collect();
        let contacts = contacts_from(contact_pairs, contact_stretch, pos.len())?;
        let kn0 = kn.unwrap_or_else(|| fs::initial_kn(&p));
        let carry = match carry {
            Some(d) => carry_from(d)?,
            None => Carry::default(),
        };
        let pairs = pairs_from(contacts, pattern_pairs, pattern_disp, pattern_strain)?;
        let st = State { lx, ly, strain, time, step, positions: pos, radii: rad, kn: kn0, pairs, carry };
        let mut inner = Simulation::new(p, st, record_every.unwrap_or(fs::param_table::RECORD_EVERY_DEFAULT))?;
        if let Some(d) = protocol {
            inner.set_protocol(protocol_from(d)?, protocol_strain)?;
        } else if protocol_strain.is_some() {
            return Err(Error::parameter("protocol_strain needs a protocol"));
        }
        if let Some(next) = next_record {
            inner.set_next_record(next)?;
        }
        Ok(PySuspension { inner, protocol: protocol.is_some() })
    }

    /// Steps (GIL released) until the protocol's clock (the strain of a steady run, the
    /// protocol strain Γ, or cycles of an oscillation) ≥ target, `max_steps` steps, jamming or
    /// a stall; returns "reached", "steps", "jammed" or "stalled".
    fn advance(&mut self, py: Python<'_>, target: f64, max_steps: u64) -> Result<&'static str> {
        let sim = &mut self.inner;
        let out = py.detach(|| sim.advance(target, max_steps))?;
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
        if self.protocol {
            col!("protocol_strain", |r| r.protocol_strain);
            if self.inner.protocol().imposes_stress() {
                col!("imposed_stress", |r| r.imposed);
            } else {
                col!("imposed_shear_rate", |r| r.imposed);
            }
            if let Protocol::Oscillation(_) = self.inner.protocol() {
                col!("cycle", |r| r.clock);
            }
        }
        Ok(d)
    }

    /// The current configuration with every interacting pair (force of i on j by kind).
    fn snapshot<'py>(&mut self, py: Python<'py>) -> Result<Bound<'py, PyDict>> {
        let sim = &mut self.inner;
        let s = py.detach(|| sim.snapshot())?;
        let d = PyDict::new(py);
        d.set_item("positions", to_array(&s.positions).into_pyarray(py))?;
        d.set_item("radii", Array1::from(s.radii.clone()).into_pyarray(py))?;
        d.set_item("cell", (s.cell[0], s.cell[1], s.cell[2]))?;
        d.set_item("pairs", pairs_array(&s.pairs).into_pyarray(py))?;
        d.set_item("contact_normal", to_array(&s.contact_normal).into_pyarray(py))?;
        d.set_item("contact_tangential", to_array(&s.contact_tangential).into_pyarray(py))?;
        d.set_item("repulsion", to_array(&s.repulsion).into_pyarray(py))?;
        d.set_item("lubrication", to_array(&s.lubrication).into_pyarray(py))?;
        d.set_item("dashpot", to_array(&s.dashpot).into_pyarray(py))?;
        d.set_item("contact_state", Array1::from(s.contact_state.clone()).into_pyarray(py))?;
        d.set_item("velocities", to_array(&s.velocities).into_pyarray(py))?;
        d.set_item("angular_velocities", Array1::from(s.omegas.clone()).into_pyarray(py))?;
        d.set_item("drag", to_array(&s.drag).into_pyarray(py))?;
        d.set_item("strain", s.strain)?;
        d.set_item("shear_rate", s.gdot)?;
        Ok(d)
    }

    /// The checkpoint: everything needed to continue the run.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        state_dict(py, &self.inner.state())
    }

    /// Sets the tangential spring stretches of the current contacts from a snapshot's
    /// tangential contact forces (of i on j, F0) at its non-affine velocities `velocities`
    /// (n, 3: `Ux − γ̇y, Uy, ω + γ̇/2`) and shear rate `gdot`; returns how many were set
    /// (`Simulation::set_stretch_from_forces`).
    fn set_stretch_from_forces(
        &mut self,
        velocities: PyReadonlyArray2<'_, f64>,
        gdot: f64,
        pairs: PyReadonlyArray2<'_, i64>,
        tangential: PyReadonlyArray2<'_, f64>,
    ) -> Result<usize> {
        let v = velocities.as_array();
        if v.ncols() != 3 {
            return Err(Error::parameter(format!("velocities must have shape (n, 3), got {:?}", v.shape())));
        }
        let v: Vec<[f64; 3]> = v.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
        let (p, t) = (pairs.as_array(), tangential.as_array());
        if p.ncols() != 2 || t.ncols() != 2 || p.nrows() != t.nrows() {
            return Err(Error::parameter("pairs and tangential must both have shape (m, 2)".to_string()));
        }
        let mut forces = Vec::with_capacity(p.nrows());
        for k in 0..p.nrows() {
            let (i, j) = (p[[k, 0]], p[[k, 1]]);
            if i < 0 || j < 0 || i == j {
                return Err(Error::parameter(format!("pairs[{k}] = ({i}, {j}) must be two different particles >= 0")));
            }
            forces.push((i as usize, j as usize, Vec2::new(t[[k, 0]], t[[k, 1]])));
        }
        Ok(self.inner.set_stretch_from_forces(&v, gdot, &forces)?)
    }

    /// Accumulated strain (the Lees–Edwards cell's, signed).
    #[getter]
    fn strain(&self) -> f64 {
        self.inner.state().strain
    }

    /// Steps taken since the run began (a resumed run counts on from its checkpoint).
    #[getter]
    fn step(&self) -> u64 {
        self.inner.state().step
    }

    /// Simulated time, in t0 = η0/σ0 (a resumed run counts on from its checkpoint).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.state().time
    }

    /// Protocol strain Γ (strain along the imposed direction; = strain for a steady run).
    #[getter]
    fn protocol_strain(&self) -> f64 {
        self.inner.protocol_strain()
    }

    /// The protocol's clock: what `advance` counts to (strain, Γ or cycles).
    #[getter]
    fn clock(&self) -> f64 {
        self.inner.clock()
    }

    /// Wall seconds in (pair search + symbolic, assembly, factorization, solves, the rest), and
    /// the number of symbolic analyses.
    fn timings(&self) -> ([f64; 5], u64) {
        (self.inner.timings.as_array(), self.inner.rebuilds)
    }

    /// What the linear solves did (factorization reuse, `factor_reuse_tol`): a dict of
    /// `solves` (evaluations), `factorizations`, `pcg_solves` (solved with a reused
    /// factorization), `pcg_iterations` (all attempts), `pcg_failures` (attempts redone by a
    /// factorization) and `pcg_seconds` (wall seconds of the attempts, part of `solves` in
    /// `timings()`).
    fn solve_counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.solve_counts();
        let d = PyDict::new(py);
        d.set_item("solves", c.solves)?;
        d.set_item("factorizations", c.factorizations)?;
        d.set_item("pcg_solves", c.pcg_solves)?;
        d.set_item("pcg_iterations", c.pcg_iterations)?;
        d.set_item("pcg_failures", c.pcg_failures)?;
        d.set_item("pcg_seconds", c.pcg_seconds)?;
        Ok(d)
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySuspension>()?;
    Ok(())
}
