//! Model decks: the documented TOML/JSON input format (docs/deck.md) that describes a model and an
//! analysis, parsed and validated (every error names the key, the problem and what was expected)
//! and translated into a solver [`Model`](crate::solver::model::Model) plus analysis settings.
//!
//! [`types`] holds the serde types and [`checks`] the value checks and [`DeckError`]; `build`
//! runs the stages (`points`, `beams`, `bodies`, `joints`, `loads`, `aero`, `analysis`), each
//! using only the checks, the types and the helpers below it. [`section`] is the separate
//! `flapsweep section` deck; [`coefficients`] builds the aerofoil model both decks name.

mod aero;
mod analysis;
mod beams;
mod bodies;
mod build;
pub mod checks;
pub mod coefficients;
mod functions;
mod joints;
mod loads;
mod points;
pub mod section;
pub mod types;

pub use aero::SurfaceDeck;
pub use analysis::Analysis;
pub use build::ModelDeck;
pub use checks::DeckError;
pub use types::*;

impl Deck {
    /// Parses TOML, or JSON when the text starts with '{'.
    pub fn parse(text: &str) -> Result<Self, DeckError> {
        checks::from_text(text)
    }
}
