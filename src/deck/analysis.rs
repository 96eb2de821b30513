//! `[analysis]`: the solver settings a deck asks for, validated. Which keys a type accepts is
//! settled by the tagged [`AnalysisDeck`]; this file checks their values and fills the defaults.

use crate::solver::analysis::{DynamicSettings, NewtonSettings, StaticSettings};

use super::checks::{at_least, invalid, positive, range, DeckError, KeyedCheck};
use super::types::{AnalysisDeck, DynamicDeck, ModalDeck, StaticDeck};

/// The analysis a deck asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Analysis {
    /// A static solve with these settings.
    Static(StaticSettings),
    /// A dynamic solve.
    Dynamic {
        /// End time, step, ρ∞ and Newton controls.
        settings: DynamicSettings,
        /// Record every n-th step (n ≥ 1; t = 0 is always recorded).
        output_every: usize,
    },
    /// A modal analysis.
    Modal {
        /// Number of modes reported, lowest first (≥ 1).
        modes: usize,
        /// Some: linearise about the static state reached with these settings.
        about_static: Option<StaticSettings>,
    },
}

/// An optional count of at least 1 under `analysis.KEY`, or its default.
fn count_or(key: &str, n: Option<usize>, default: usize) -> Result<usize, DeckError> {
    match n {
        Some(n) => at_least(n, 1).key(format!("analysis.{key}")),
        None => Ok(default),
    }
}

fn newton(
    max_iterations: Option<usize>,
    tolerance: Option<f64>,
    defaults: NewtonSettings,
) -> Result<NewtonSettings, DeckError> {
    Ok(NewtonSettings {
        max_iterations: count_or("max_iterations", max_iterations, defaults.max_iterations)?,
        tolerance: match tolerance {
            Some(t) => positive(t).key("analysis.tolerance")?,
            None => defaults.tolerance,
        },
    })
}

fn static_settings(a: &StaticDeck) -> Result<StaticSettings, DeckError> {
    let d = StaticSettings::default();
    Ok(StaticSettings {
        load_steps: count_or("load_steps", a.load_steps, d.load_steps)?,
        max_cutbacks: a.max_cutbacks.unwrap_or(d.max_cutbacks),
        time: a.time.unwrap_or(0.0),
        newton: newton(a.max_iterations, a.tolerance, d.newton)?,
    })
}

fn required(key: &str, v: Option<f64>) -> Result<f64, DeckError> {
    let key = format!("analysis.{key}");
    let v = v.ok_or_else(|| invalid(&key, "is required for a dynamic analysis"))?;
    positive(v).key(key)
}

fn dynamic(a: &DynamicDeck) -> Result<Analysis, DeckError> {
    let d = DynamicSettings::default();
    let t_end = required("t_end", a.t_end)?;
    let dt = required("dt", a.dt)?;
    if dt > t_end {
        return Err(invalid(
            "analysis.dt",
            format!("({dt}) exceeds t_end ({t_end})"),
        ));
    }
    Ok(Analysis::Dynamic {
        settings: DynamicSettings {
            t_end,
            dt,
            rho_inf: range(a.rho_inf.unwrap_or(d.rho_inf), 0.0, 1.0).key("analysis.rho_inf")?,
            newton: newton(a.max_iterations, a.tolerance, d.newton)?,
        },
        output_every: count_or("output_every", a.output_every, 1)?,
    })
}

fn modal(a: &ModalDeck) -> Result<Analysis, DeckError> {
    let modes = count_or("modes", a.modes, 6)?;
    let about_static = match a.about.as_deref() {
        None | Some("reference") => {
            // The static keys are accepted by the modal type for `about = "static"` only.
            for (key, present) in [
                ("load_steps", a.load_steps.is_some()),
                ("max_cutbacks", a.max_cutbacks.is_some()),
            ] {
                if present {
                    return Err(invalid(
                        format!("analysis.{key}"),
                        "does not apply to a modal analysis about the reference",
                    ));
                }
            }
            None
        }
        Some("static") => Some(static_settings(&StaticDeck {
            load_steps: a.load_steps,
            max_cutbacks: a.max_cutbacks,
            time: a.time,
            max_iterations: a.max_iterations,
            tolerance: a.tolerance,
        })?),
        Some(other) => {
            return Err(invalid(
                "analysis.about",
                format!("'{other}': expected \"reference\" or \"static\""),
            ))
        }
    };
    Ok(Analysis::Modal {
        modes,
        about_static,
    })
}

/// Validates `[analysis]`.
pub fn analysis(a: &AnalysisDeck) -> Result<Analysis, DeckError> {
    match a {
        AnalysisDeck::Static(s) => Ok(Analysis::Static(static_settings(s)?)),
        AnalysisDeck::Dynamic(d) => dynamic(d),
        AnalysisDeck::Modal(m) => modal(m),
    }
}
