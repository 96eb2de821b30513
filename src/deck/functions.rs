//! Functions of time and span in a deck: load time functions, prescribed joint motions and
//! spanwise tables, validated into the solver's [`TimeFunction`], [`Motion`] and [`Table`].

use crate::solver::functions::{Motion, MotionKind, Table, TimeFunction};

use super::checks::{invalid, non_negative, DeckError, KeyedCheck};
use super::types::{MotionDeck, SpanTable, TimeDeck};

/// A time function under `key`; none is a constant 1.
pub(crate) fn time_function(key: &str, t: &Option<TimeDeck>) -> Result<TimeFunction, DeckError> {
    Ok(match t {
        None | Some(TimeDeck::Constant) => TimeFunction::Constant,
        Some(TimeDeck::Ramp { duration }) => TimeFunction::Ramp {
            duration_s: non_negative(*duration).key(format!("{key}.duration"))?,
        },
        Some(TimeDeck::Step { at }) => TimeFunction::Step { at_s: *at },
        Some(TimeDeck::Sinusoid {
            amplitude,
            frequency_hz,
            phase_deg,
            offset,
        }) => TimeFunction::Sinusoid {
            amplitude: *amplitude,
            frequency_hz: non_negative(*frequency_hz).key(format!("{key}.frequency_hz"))?,
            phase_rad: phase_deg.to_radians(),
            offset: *offset,
        },
        Some(TimeDeck::Table { points }) => {
            TimeFunction::Table(Table::new(points, &format!("{key}.points"))?)
        }
    })
}

/// A prescribed joint angle under `key`, degrees in the deck, radians in the model.
pub(crate) fn motion(key: &str, m: &MotionDeck) -> Result<Motion, DeckError> {
    let ramp = |ramp_s: f64| non_negative(ramp_s).key(format!("{key}.ramp_s"));
    Ok(match m {
        MotionDeck::Sinusoid {
            amplitude_deg,
            frequency_hz,
            phase_deg,
            offset_deg,
            ramp_s,
        } => Motion {
            kind: MotionKind::Sinusoid {
                amplitude_rad: amplitude_deg.to_radians(),
                frequency_hz: non_negative(*frequency_hz).key(format!("{key}.frequency_hz"))?,
                phase_rad: phase_deg.to_radians(),
                offset_rad: offset_deg.to_radians(),
            },
            ramp_s: ramp(*ramp_s)?,
        },
        MotionDeck::Rate { rate_rad_s, ramp_s } => Motion {
            kind: MotionKind::Rate {
                rate_rad_s: *rate_rad_s,
            },
            ramp_s: ramp(*ramp_s)?,
        },
        MotionDeck::Table { points_deg, ramp_s } => {
            let rad: Vec<[f64; 2]> = points_deg
                .iter()
                .map(|p| [p[0], p[1].to_radians()])
                .collect();
            Motion {
                kind: MotionKind::Table(Table::new(&rad, &format!("{key}.points_deg"))?),
                ramp_s: ramp(*ramp_s)?,
            }
        }
    })
}

/// A spanwise table (s/L, value) or a constant under `key`.
pub(crate) fn span_function(key: &str, t: &SpanTable) -> Result<Table, DeckError> {
    match t {
        SpanTable::Constant(v) => Table::new(&[[0.0, *v], [1.0, *v]], key).map_err(DeckError::from),
        SpanTable::Table(points) => {
            if points.iter().any(|p| !(0.0..=1.0).contains(&p[0])) {
                return Err(invalid(key, "span positions are fractions s/L in [0, 1]"));
            }
            Table::new(points, key).map_err(DeckError::from)
        }
    }
}
