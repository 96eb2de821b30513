//! The flapping-wing vehicle: its design parameters (`design`), the thin-section analysis that
//! turns the vein layout into beam sections (`thin_section`), the same section as a mesh for the
//! finite-element section analysis (`fe_section`), the model builder that turns a design
//! into the paper's multibody model with lifting surfaces (`builder`), the hover simulation to
//! periodic steady state with its cycle-averaged outputs (`simulate`), the end state a neighbouring
//! design can start from (`periodic`), and the paper's validation
//! cases and numbers (`validation`). Pure like the solver: no I/O; progress and cancellation go
//! through a callback, parallelism through the pool the caller passes.

pub mod builder;
pub mod design;
pub mod fe_section;
pub mod periodic;
pub mod simulate;
pub mod thin_section;
pub mod validation;

use thiserror::Error;

/// Why a design could not be built or simulated.
#[derive(Debug, Error)]
pub enum VehicleError {
    /// A design field has a value it does not allow (`Design::validate`).
    #[error("{field} = {value}: must be {allowed}")]
    Field {
        /// The field's name.
        field: String,
        /// The value given, as text.
        value: String,
        /// What the field allows.
        allowed: String,
    },
    /// An override names a field the design does not have.
    #[error("unknown design field '{0}'")]
    UnknownField(String),
    /// A config or an override could not be read: TOML or JSON syntax, a value of the wrong type,
    /// or an assignment that is not `name=value`.
    #[error("invalid design: {0}")]
    Parse(String),
    /// The multibody model or a lifting surface could not be built from the design.
    #[error("building the model: {0}")]
    Model(String),
    /// The finite-element analysis of a main-wing section failed (`section_model = "fe"`).
    // The cause is in the message and not a `source`, so that a chain printed whole (anyhow's
    // `{:#}`) does not repeat it.
    #[error(
        "section_model = fe: the main wing's section at {span_fraction:.4} of the span: {error}"
    )]
    Section {
        /// Span fraction of the section.
        span_fraction: f64,
        /// What the mesh or the analysis refused.
        error: crate::section::SectionError,
    },
    /// No stroke amplitude gives the calibration point's thrust.
    #[error("no stroke amplitude up to {largest_deg}° gives {target_gf} gf at 10.6 Hz: the most it gives is {best_gf:.2} gf at {best_deg:.1}°")]
    Calibration {
        /// The thrust sought, gf.
        target_gf: f64,
        /// The largest amplitude allowed, deg.
        largest_deg: f64,
        /// The amplitude that came closest, deg.
        best_deg: f64,
        /// Its thrust, gf.
        best_gf: f64,
    },
    /// The solver failed, e.g. Newton did not converge in a time step.
    #[error(transparent)]
    Solve(#[from] crate::solver::error::SolveError),
    /// The aerodynamic force or moment, or the pitch at 75 % span, became non-finite.
    #[error("the wing's motion diverged at t = {time_s} s (loads or pitch no longer finite); more steps per cycle or more hinge damping may help")]
    Diverged {
        /// Simulated time of the step, s.
        time_s: f64,
    },
    /// The progress callback or the cancel check stopped the run.
    #[error("cancelled after {steps} steps")]
    Cancelled {
        /// Time steps completed before it stopped.
        steps: usize,
    },
}
