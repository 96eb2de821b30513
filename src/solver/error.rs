//! Typed errors of the numerical core, each carrying what a user needs to act on it.

use thiserror::Error;

/// A model that cannot be built or analysed as given.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// An input of the model is invalid.
    #[error("{what}: {problem}")]
    Invalid {
        /// The input, e.g. a deck path such as `beam 'wing'.elements`.
        what: String,
        /// What is wrong with it.
        problem: String,
    },
}

impl ModelError {
    /// A [`ModelError::Invalid`] for the input `what` with the reason `problem`.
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
    /// Full Newton iterations taken (the limit, when it did not converge).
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
    /// The model is invalid.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Newton reached `max_iterations` full iterations without converging at `stage` (in
    /// statics this triggers a cut-back; it is returned from a time step).
    #[error(
        "Newton did not converge at {stage} after {} iterations; residual norms {:?}; increment norms {:?}; largest residual in {}",
        report.iterations, report.residual_norms, report.increment_norms, report.worst_dof
    )]
    NotConverged {
        /// Where: `static load factor …` or `time …`.
        stage: String,
        /// The iterations' residual and increment norms.
        report: NewtonReport,
    },
    /// The iteration matrix could not be factorised at `stage`, or a static correction came out
    /// non-finite: usually an under-constrained model, or a node without mass when the initial
    /// accelerations are solved for.
    #[error("the iteration matrix is singular at {stage}: is the model under-constrained (a free body or beam, or a joint that leaves a motion unresisted)?")]
    Singular {
        /// Where: a static load factor, a time, or the initial accelerations.
        stage: String,
    },
    /// The state (statics) or a Newton correction (dynamics) became non-finite at `stage`.
    #[error("the state became non-finite at {stage}")]
    NonFinite {
        /// Where: `static load factor …` or `time …`.
        stage: String,
    },
    /// A static load step kept failing (no convergence or a non-finite state) until its load-factor
    /// increment had been halved `max_cutbacks` times.
    #[error("static load stepping failed: the load-factor increment fell below {min_increment:e} at load factor {load_factor}: {last_failure}")]
    CutBackExhausted {
        /// Load factor reached before the failing step.
        load_factor: f64,
        /// Smallest load-factor increment allowed.
        min_increment: f64,
        /// The failure of the last attempt (part of the message, so not a `source`).
        last_failure: Box<SolveError>,
    },
    /// The modal analysis failed: the SVD of the constraint Jacobian or the eigen-decomposition
    /// failed, or the reduced mass matrix is not positive definite (a free motion without mass).
    #[error("modal analysis failed: {0}")]
    Modal(String),
}
