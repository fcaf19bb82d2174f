//! Estimators of the "energy" `ε(μ, N_v) = −ln ∫_{[0,1)^{2N_v}} Π ds_i e^{−U(s)}` (supplement
//! Eq. 26, U the pair energy of Eq. 24 in the box Γ(μ)):
//! * [`uniform`]: the paper's Eq. 28, `ε = −ln mean_n e^{−U_n}` over uniform configurations, by
//!   log-sum-exp, with a bootstrap error and its convergence with N_MC;
//! * [`staged`]: a λ-staged estimator with a controlled error: Metropolis chains at couplings
//!   `0 = λ_0 < … < λ_K = 1` (weight `e^{−λ U}`), joined by Bennett's acceptance ratio (default)
//!   or by thermodynamic integration `ε = ∫ ⟨U⟩_λ dλ` (trapezoid; valid for bounded potentials);
//!   block-bootstrap errors.
//!
//! [`stats`] holds the shared statistics.

pub mod staged;
pub mod stats;
pub mod uniform;
