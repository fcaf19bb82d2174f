//! The time-series writer: one [`Record`] row per recorded step, and the record grid that
//! decides which steps are recorded.

use crate::eval::Eval;
use crate::protocol::{Control, Drive, Protocol};
use crate::stress::Sym2;

/// One row of the time series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// Strain γ.
    pub strain: f64,
    /// Time.
    pub time: f64,
    /// γ̇ (F0/(6πη0a²)).
    pub gdot: f64,
    /// η_r = σ_xy/γ̇ and its four additive parts (η = hydro + dashpot + contact + repulsion):
    pub eta: f64,
    /// the rate-proportional response (solvent and lubrication of the flow) without the dashpots;
    pub eta_hydro: f64,
    /// the contact springs and the lubrication their forces induce, without the dashpots;
    pub eta_contact: f64,
    /// the repulsion and the lubrication it induces, without the dashpots;
    pub eta_rep: f64,
    /// the contact dashpots (whatever drives them).
    pub eta_dashpot: f64,
    /// Total stress `[xx, xy, yy]` (σ0).
    pub sigma: Sym2,
    /// Pressure `−(σxx+σyy)/2`.
    pub pressure: f64,
    /// μ = σ_xy/P.
    pub mu: f64,
    /// N1 = σ_xx − σ_yy.
    pub n1: f64,
    /// Contact number Z = 2 contacts/N.
    pub z: f64,
    /// Fraction of contacts that are frictional (tangential force > 0).
    pub frictional_fraction: f64,
    /// Largest overlap (reduced).
    pub max_overlap: f64,
    /// Smallest reduced gap.
    pub min_gap: f64,
    /// Time step taken from here.
    pub dt: f64,
    /// k_n.
    pub kn: f64,
    /// Largest solve residual.
    pub residual: f64,
    /// |σ_xy(recomputed) − σ|/σ.
    pub stress_error: f64,
    /// Largest |F_t|/(μ_f F_n).
    pub coulomb: f64,
    /// Protocol strain Γ (strain along the imposed direction; = `strain` for a steady run).
    pub protocol_strain: f64,
    /// The protocol's clock (Γ, or cycles for oscillatory shear).
    pub clock: f64,
    /// The imposed value of the step: σ (σ0) under stress control, γ̇ under rate control.
    pub imposed: f64,
}

/// Where a recorded step started: its strain γ, time (6πη0a²/F0), protocol strain Γ and the
/// protocol's clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moment {
    /// Strain γ.
    pub strain: f64,
    /// Time.
    pub time: f64,
    /// Protocol strain Γ.
    pub protocol_strain: f64,
    /// The protocol's clock.
    pub clock: f64,
}

/// The row of a step that started at `at`, took `dt`, evaluated `e` at its start and left
/// stiffness `kn` (F0/a), for `n` particles.
pub fn row(e: &Eval, at: Moment, dt: f64, kn: f64, n: usize) -> Record {
    let n = n as f64;
    let sxy = e.sigma_total[1];
    let pressure = -(e.sigma_total[0] + e.sigma_total[2]) / 2.0;
    let [d_rate, d_contact, d_rep] = e.dashpot_columns;
    // The implicit spring increments of each column belong to the contact part.
    let [i_rate, _, i_rep] = e.implicit_columns;
    // η_r = σ/γ̇ with σ the imposed stress (stress control) or the measured one (rate
    // control); the stress error compares the recomputed σ_xy with the imposed stress, or
    // under rate control with the stress of the three solved columns.
    let (eta, stress_error) = match e.control {
        Control::Stress(s) => (s / e.gdot, (sxy - s).abs() / s.abs()),
        Control::Rate(_) => {
            let cols = e.gdot * e.sigma_rate[1] + e.sigma_contact[1] + e.sigma_rep[1];
            (sxy / e.gdot, (sxy - cols).abs() / sxy.abs().max(f64::MIN_POSITIVE))
        }
    };
    Record {
        strain: at.strain,
        time: at.time,
        gdot: e.gdot,
        eta,
        eta_hydro: e.sigma_rate[1] - d_rate[1] - i_rate[1],
        eta_contact: (e.sigma_contact[1] - d_contact[1] + e.gdot * i_rate[1] + i_rep[1]) / e.gdot,
        eta_rep: (e.sigma_rep[1] - d_rep[1] - i_rep[1]) / e.gdot,
        eta_dashpot: e.parts.dashpot[1] / e.gdot,
        sigma: e.sigma_total,
        pressure,
        mu: sxy / pressure,
        n1: e.sigma_total[0] - e.sigma_total[2],
        z: 2.0 * e.n_contacts as f64 / n,
        frictional_fraction: if e.n_contacts > 0 { e.n_frictional as f64 / e.n_contacts as f64 } else { 0.0 },
        max_overlap: e.max_overlap,
        min_gap: e.min_gap,
        dt,
        kn,
        residual: e.residual.unwrap_or(f64::NAN),
        stress_error,
        coulomb: e.max_coulomb,
        protocol_strain: at.protocol_strain,
        clock: at.clock,
        imposed: e.control.value(),
    }
}

/// Which steps are recorded: every `record_every` of the protocol's clock (the regular grid),
/// and wherever the protocol records densely in between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordGrid {
    /// Spacing of the regular grid (clock units).
    pub record_every: f64,
    /// The clock of the next recorded step (first step at or past it).
    pub next_record: f64,
    /// The next point of the regular grid; `next_record` may come earlier where the protocol
    /// records densely.
    pub next_regular: f64,
}

impl RecordGrid {
    /// A grid of spacing `record_every` whose next row is at clock `next` (also the regular
    /// grid's next point).
    pub fn new(record_every: f64, next: f64) -> RecordGrid {
        RecordGrid { record_every, next_record: next, next_regular: next }
    }

    /// Restarts the grid at clock `next`.
    pub fn restart(&mut self, next: f64) {
        self.next_record = next;
        self.next_regular = next;
    }

    /// Whether a step starting at clock `c0` is recorded.
    pub fn due(&self, c0: f64) -> bool {
        c0 >= self.next_record - 1e-12
    }

    /// Moves the grid past a step recorded at clock `c0` under `protocol`.
    pub fn advance(&mut self, c0: f64, protocol: &Protocol) {
        if self.next_regular <= c0 + 1e-12 {
            let k = ((c0 + 1e-12 - self.next_regular) / self.record_every).floor() + 1.0;
            self.next_regular += k * self.record_every;
        }
        self.next_record = protocol.next_record(c0, self.next_regular);
    }
}
