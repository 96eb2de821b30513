//! The flapping-wing vehicle: its design parameters (`design`), the thin-section analysis that
//! turns the vein layout into beam sections (`thin_section`), the model builder that turns a design
//! into the paper's multibody model with lifting surfaces (`builder`), and the hover simulation to
//! periodic steady state with its cycle-averaged outputs (`simulate`). Pure like the solver: no I/O,
//! progress and cancellation go through a callback.

pub mod builder;
pub mod design;
pub mod simulate;
pub mod thin_section;

use thiserror::Error;

/// Why a design could not be built or simulated.
#[derive(Debug, Error)]
pub enum VehicleError {
    #[error("{field} = {value}: must be {allowed}")]
    Field {
        field: String,
        value: String,
        allowed: String,
    },
    #[error("unknown design field '{0}'")]
    UnknownField(String),
    #[error("invalid design: {0}")]
    Parse(String),
    #[error("building the model: {0}")]
    Model(String),
    #[error(transparent)]
    Solve(#[from] crate::solver::error::SolveError),
    #[error("the wing's motion diverged at t = {time_s} s (loads or pitch no longer finite); more steps per cycle or more hinge damping may help")]
    Diverged { time_s: f64 },
    #[error("cancelled after {steps} steps")]
    Cancelled { steps: usize },
}
