//! flapsweep: design-space exploration for flexible flapping-wing micro aerial vehicles.
//!
//! [`solver`] is the pure numerical core (multibody dynamics) and [`aero`] the unsteady
//! aerodynamics; [`deck`] reads and validates model decks (and the 2D section deck) and turns them
//! into solver models; [`run`] drives an analysis of a deck and collects its results for output;
//! [`plot`] draws them as SVG; [`vehicle`] is the parametric flapping-wing vehicle (design,
//! sections, model builder, hover simulation); [`sweep`] expands sweep requests into design points
//! and judges feasibility; [`store`] is the only place with SQL; [`service`] is the HTTP server and
//! its worker pool.

pub mod aero;
pub mod deck;
pub mod plot;
pub mod run;
pub mod service;
pub mod solver;
pub mod store;
pub mod sweep;
pub mod vehicle;
