//! The `flapsweep section` input: a rigid 2D section, its run settings and its prescribed pitch and
//! plunge (docs/aero.md), validated with errors that name the key, and translated into an
//! [`aero::simulate::SectionCase`](crate::aero::simulate::SectionCase).

use serde::{Deserialize, Serialize};

use crate::aero::coefficients::CoefficientModel;
use crate::aero::peters::MAX_STATES;
use crate::aero::section::{SectionData, WakeForcing};
use crate::aero::simulate::{SectionCase, Signal};
use crate::solver::functions::Table;

use super::checks::{
    count, finite, from_text, invalid, non_negative, positive, DeckError, KeyedCheck,
};
use super::types::CoefficientsDeck;

/// `[section]`: the rigid 2D section and its aerodynamic model (docs/aero.md).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SectionBlock {
    /// `semichord`: half the chord, b (length), > 0.
    pub semichord: f64,
    /// `freestream`: free-stream speed (length/time), ≥ 0.
    pub freestream: f64,
    /// `air_density`: air density ρ (mass/length³), > 0.
    pub air_density: f64,
    /// `pivot`: pitch axis, in semichords aft of midchord (Theodorsen's a); default 0.
    #[serde(default)]
    pub pivot: f64,
    /// `coefficients`: the aerofoil coefficient model; default `"thin_airfoil"`.
    #[serde(default)]
    pub coefficients: CoefficientsDeck,
    /// `inflow_states`: number of Peters inflow states, 1 … 10; default 6.
    #[serde(default = "default_states")]
    pub inflow_states: usize,
    /// `wake_speed_floor`: lower bound of the wake convection speed (length/time), ≥ 0;
    /// default 5 % of `freestream`.
    pub wake_speed_floor: Option<f64>,
    /// `wake_forcing`: what drives the inflow states, `"kinematic"` (default) or
    /// `"circulation"`.
    #[serde(default)]
    pub wake_forcing: WakeForcing,
}

fn default_states() -> usize {
    6
}

/// `[run]`: the duration and step of the time integration.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RunBlock {
    /// `t_end`: end time, > 0.
    pub t_end: f64,
    /// `dt`: fixed time step, > 0 and not above `t_end`.
    pub dt: f64,
}

/// `motion.pitch`: the prescribed pitch angle θ about the pivot (nose-up positive), by `kind`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PitchDeck {
    /// `kind = "sinusoid"`: offset + amplitude·sin(2πft + phase).
    Sinusoid {
        /// `amplitude_deg`: amplitude, degrees.
        amplitude_deg: f64,
        /// `frequency_hz`: frequency f, cycles per unit time (Hz in SI), ≥ 0.
        frequency_hz: f64,
        /// `phase_deg`: phase, degrees; default 0.
        #[serde(default)]
        phase_deg: f64,
        /// `offset_deg`: mean angle, degrees; default 0.
        #[serde(default)]
        offset_deg: f64,
    },
    /// `kind = "step"`: 0 before `at`, `amplitude_deg` after, over `rise_s` by a smooth ramp.
    Step {
        /// `amplitude_deg`: the angle after the step, degrees.
        amplitude_deg: f64,
        /// `at`: start of the change (time); default 0.
        #[serde(default)]
        at: f64,
        /// `rise_s`: duration of the change (time), ≥ 0; default 0 (a jump).
        #[serde(default)]
        rise_s: f64,
    },
    /// `kind = "ramp"`: rate·(t − start) after `start`, 0 before.
    Ramp {
        /// `rate_deg_s`: pitch rate, degrees per unit time.
        rate_deg_s: f64,
        /// `start`: start time; default 0.
        #[serde(default)]
        start: f64,
    },
    /// `kind = "table"`: piecewise linear.
    Table {
        /// `points_deg`: rows `[t, deg]`, times increasing.
        points_deg: Vec<[f64; 2]>,
    },
}

/// `motion.plunge`: the prescribed plunge h of the pivot (length, positive downward), by `kind`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PlungeDeck {
    /// `kind = "sinusoid"`: offset + amplitude·sin(2πft + phase).
    Sinusoid {
        /// `amplitude`: amplitude (length).
        amplitude: f64,
        /// `frequency_hz`: frequency f, cycles per unit time (Hz in SI), ≥ 0.
        frequency_hz: f64,
        /// `phase_deg`: phase, degrees; default 0.
        #[serde(default)]
        phase_deg: f64,
        /// `offset`: mean plunge (length); default 0.
        #[serde(default)]
        offset: f64,
    },
    /// `kind = "step"`: 0 before `at`, `amplitude` after, over `rise_s` by a smooth ramp.
    Step {
        /// `amplitude`: the plunge after the step (length).
        amplitude: f64,
        /// `at`: start of the change (time); default 0.
        #[serde(default)]
        at: f64,
        /// `rise_s`: duration of the change (time), ≥ 0; default 0 (a jump).
        #[serde(default)]
        rise_s: f64,
    },
    /// `kind = "ramp"`: rate·(t − start) after `start`, 0 before (a step in angle of attack).
    Ramp {
        /// `rate`: plunge speed (length/time).
        rate: f64,
        /// `start`: start time; default 0.
        #[serde(default)]
        start: f64,
    },
    /// `kind = "table"`: piecewise linear.
    Table {
        /// `points`: rows `[t, h]`, times increasing.
        points: Vec<[f64; 2]>,
    },
}

/// `[motion]`: the prescribed pitch and plunge, each optional (absent: zero).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MotionBlock {
    /// `pitch`: the pitch angle; default none (0).
    pub pitch: Option<PitchDeck>,
    /// `plunge`: the plunge; default none (0).
    pub plunge: Option<PlungeDeck>,
}

/// A `flapsweep section` deck: a rigid 2D section, its run settings and its prescribed motion.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SectionDeck {
    /// `title`: shown in plots and output; default empty.
    #[serde(default)]
    pub title: String,
    /// `[section]` (required): the section and its aerodynamics.
    pub section: SectionBlock,
    /// `[run]` (required): duration and time step.
    pub run: RunBlock,
    /// `[motion]`: the prescribed pitch and plunge; default none (at rest).
    #[serde(default)]
    pub motion: MotionBlock,
}

fn pitch(what: &str, p: &Option<PitchDeck>) -> Result<Signal, DeckError> {
    Ok(match p {
        None => Signal::Zero,
        Some(PitchDeck::Sinusoid {
            amplitude_deg,
            frequency_hz,
            phase_deg,
            offset_deg,
        }) => Signal::Sinusoid {
            amplitude: finite(*amplitude_deg)
                .key(format!("{what}.amplitude_deg"))?
                .to_radians(),
            frequency_hz: non_negative(*frequency_hz).key(format!("{what}.frequency_hz"))?,
            phase_rad: finite(*phase_deg)
                .key(format!("{what}.phase_deg"))?
                .to_radians(),
            offset: finite(*offset_deg)
                .key(format!("{what}.offset_deg"))?
                .to_radians(),
        },
        Some(PitchDeck::Step {
            amplitude_deg,
            at,
            rise_s,
        }) => Signal::Step {
            amplitude: finite(*amplitude_deg)
                .key(format!("{what}.amplitude_deg"))?
                .to_radians(),
            at_s: finite(*at).key(format!("{what}.at"))?,
            rise_s: non_negative(*rise_s).key(format!("{what}.rise_s"))?,
        },
        Some(PitchDeck::Ramp { rate_deg_s, start }) => Signal::Ramp {
            rate: finite(*rate_deg_s)
                .key(format!("{what}.rate_deg_s"))?
                .to_radians(),
            start_s: finite(*start).key(format!("{what}.start"))?,
        },
        Some(PitchDeck::Table { points_deg }) => {
            let rad: Vec<[f64; 2]> = points_deg
                .iter()
                .map(|p| [p[0], p[1].to_radians()])
                .collect();
            Signal::Table(Table::new(&rad, &format!("{what}.points_deg"))?)
        }
    })
}

fn plunge(what: &str, p: &Option<PlungeDeck>) -> Result<Signal, DeckError> {
    Ok(match p {
        None => Signal::Zero,
        Some(PlungeDeck::Sinusoid {
            amplitude,
            frequency_hz,
            phase_deg,
            offset,
        }) => Signal::Sinusoid {
            amplitude: finite(*amplitude).key(format!("{what}.amplitude"))?,
            frequency_hz: non_negative(*frequency_hz).key(format!("{what}.frequency_hz"))?,
            phase_rad: finite(*phase_deg)
                .key(format!("{what}.phase_deg"))?
                .to_radians(),
            offset: finite(*offset).key(format!("{what}.offset"))?,
        },
        Some(PlungeDeck::Step {
            amplitude,
            at,
            rise_s,
        }) => Signal::Step {
            amplitude: finite(*amplitude).key(format!("{what}.amplitude"))?,
            at_s: finite(*at).key(format!("{what}.at"))?,
            rise_s: non_negative(*rise_s).key(format!("{what}.rise_s"))?,
        },
        Some(PlungeDeck::Ramp { rate, start }) => Signal::Ramp {
            rate: finite(*rate).key(format!("{what}.rate"))?,
            start_s: finite(*start).key(format!("{what}.start"))?,
        },
        Some(PlungeDeck::Table { points }) => {
            Signal::Table(Table::new(points, &format!("{what}.points"))?)
        }
    })
}

impl SectionDeck {
    /// Parses TOML, or JSON when the text starts with '{'; the values are checked by
    /// [`build`](Self::build).
    pub fn parse(text: &str) -> Result<Self, DeckError> {
        from_text(text)
    }

    /// Validates the deck: the case and its coefficient model.
    pub fn build(&self) -> Result<(SectionCase, Box<dyn CoefficientModel>), DeckError> {
        let s = &self.section;
        let states = count(s.inflow_states, 1, MAX_STATES).key("section.inflow_states")?;
        let freestream = non_negative(s.freestream).key("section.freestream")?;
        let t_end = positive(self.run.t_end).key("run.t_end")?;
        let dt = positive(self.run.dt).key("run.dt")?;
        if dt > t_end {
            return Err(invalid(
                "run.dt",
                format!("({dt}) exceeds run.t_end ({t_end})"),
            ));
        }
        let case = SectionCase {
            data: SectionData {
                semichord: positive(s.semichord).key("section.semichord")?,
                air_density: positive(s.air_density).key("section.air_density")?,
                wake_forcing: s.wake_forcing,
            },
            freestream,
            pivot: finite(s.pivot).key("section.pivot")?,
            inflow_states: states,
            t_end,
            dt,
            pitch: pitch("motion.pitch", &self.motion.pitch)?,
            plunge: plunge("motion.plunge", &self.motion.plunge)?,
            wake_speed_floor: match s.wake_speed_floor {
                Some(v) => non_negative(v).key("section.wake_speed_floor")?,
                None => 0.05 * freestream,
            },
        };
        Ok((case, s.coefficients.build("section.coefficients")?))
    }
}
