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

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SectionBlock {
    pub semichord: f64,
    pub freestream: f64,
    pub air_density: f64,
    #[serde(default)]
    pub pivot: f64,
    #[serde(default)]
    pub coefficients: CoefficientsDeck,
    #[serde(default = "default_states")]
    pub inflow_states: usize,
    pub wake_speed_floor: Option<f64>,
    #[serde(default)]
    pub wake_forcing: WakeForcing,
}

fn default_states() -> usize {
    6
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RunBlock {
    pub t_end: f64,
    pub dt: f64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PitchDeck {
    Sinusoid {
        amplitude_deg: f64,
        frequency_hz: f64,
        #[serde(default)]
        phase_deg: f64,
        #[serde(default)]
        offset_deg: f64,
    },
    Step {
        amplitude_deg: f64,
        #[serde(default)]
        at: f64,
        #[serde(default)]
        rise_s: f64,
    },
    Ramp {
        rate_deg_s: f64,
        #[serde(default)]
        start: f64,
    },
    Table {
        points_deg: Vec<[f64; 2]>,
    },
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PlungeDeck {
    Sinusoid {
        amplitude: f64,
        frequency_hz: f64,
        #[serde(default)]
        phase_deg: f64,
        #[serde(default)]
        offset: f64,
    },
    Step {
        amplitude: f64,
        #[serde(default)]
        at: f64,
        #[serde(default)]
        rise_s: f64,
    },
    Ramp {
        rate: f64,
        #[serde(default)]
        start: f64,
    },
    Table {
        points: Vec<[f64; 2]>,
    },
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MotionBlock {
    pub pitch: Option<PitchDeck>,
    pub plunge: Option<PlungeDeck>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SectionDeck {
    #[serde(default)]
    pub title: String,
    pub section: SectionBlock,
    pub run: RunBlock,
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
