//! The aerofoil coefficient model a deck names (`coefficients = "thin_airfoil"`, `"dickinson"` or
//! a table), built into an [`aero::coefficients`](crate::aero::coefficients) model.

use crate::aero::coefficients::{CoefficientModel, Dickinson, TableModel, ThinAirfoil};

use super::checks::{invalid, DeckError};
use super::types::CoefficientsDeck;

impl CoefficientsDeck {
    /// The model, or an error naming `key`.
    pub fn build(&self, key: &str) -> Result<Box<dyn CoefficientModel>, DeckError> {
        match self {
            CoefficientsDeck::Named(name) => match name.as_str() {
                "thin_airfoil" => Ok(Box::new(ThinAirfoil)),
                "dickinson" => Ok(Box::new(Dickinson)),
                other => Err(invalid(
                    key,
                    format!("'{other}': expected \"thin_airfoil\", \"dickinson\" or {{ table = [[alpha_deg, cl, cd, cm], ...] }}"),
                )),
            },
            CoefficientsDeck::Table { table } => Ok(Box::new(
                TableModel::new(table).map_err(|e| invalid(format!("{key}.table"), e))?,
            )),
        }
    }
}
