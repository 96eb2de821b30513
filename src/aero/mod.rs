//! Unsteady two-dimensional aerodynamics: Peters finite-state inflow, steady coefficient models,
//! the section load model, the rigid-section simulation behind `flapsweep section`, and the
//! blade-element lifting surface that loads a beam. Pure numerics, like the structural solver.

pub mod coefficients;
pub mod peters;
pub mod section;
pub mod simulate;
pub mod surface;
