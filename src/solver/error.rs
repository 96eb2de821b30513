//! Typed errors of the numerical core, each carrying what a user needs to act on it.

use thiserror::Error;

/// A model that cannot be built or analysed as given.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    #[error("{what}: {problem}")]
    Invalid { what: String, problem: String },
}

impl ModelError {
    pub fn invalid(what: impl Into<String>, problem: impl Into<String>) -> Self {
        ModelError::Invalid {
            what: what.into(),
            problem: problem.into(),
        }
    }
}

/// Where Newton's method stopped, for diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonReport {
    pub iterations: usize,
    /// ∞-norm of the residual at each iteration (scaled equations).
    pub residual_norms: Vec<f64>,
    /// Weighted norm of each Newton correction.
    pub increment_norms: Vec<f64>,
    /// Human-readable name of the equation with the largest residual at the last iteration.
    pub worst_dof: String,
}

/// Failure of an analysis.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SolveError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(
        "Newton did not converge at {stage} after {} iterations; residual norms {:?}; increment norms {:?}; largest residual in {}",
        report.iterations, report.residual_norms, report.increment_norms, report.worst_dof
    )]
    NotConverged { stage: String, report: NewtonReport },
    #[error("the iteration matrix is singular at {stage}: is the model under-constrained (a free body or beam, or a joint that leaves a motion unresisted)?")]
    Singular { stage: String },
    #[error("the state became non-finite at {stage}")]
    NonFinite { stage: String },
    #[error("static load stepping failed: the load-factor increment fell below {min_increment:e} at load factor {load_factor}: {last_failure}")]
    CutBackExhausted {
        load_factor: f64,
        min_increment: f64,
        /// The failure of the last attempt (part of the message, so not a `source`).
        last_failure: Box<SolveError>,
    },
    #[error("modal analysis failed: {0}")]
    Modal(String),
}
