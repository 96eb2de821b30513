//! `[air]`, `[[aero]]` and `[[aero_probe]]`: the air, the lifting surfaces laid out as strips on
//! their beams, and the air stations whose state is recorded.

use std::collections::BTreeMap;

use nalgebra::Vector3;

use crate::aero::peters::MAX_STATES;
use crate::aero::surface::{strips, Air, StripLayout, SurfaceSpec};
use crate::solver::functions::{Table, TimeFunction};
use crate::solver::model::Model;

use super::checks::{
    at_least, count, finite3, invalid, non_negative, positive, range, DeckError, KeyedCheck,
};
use super::functions::{span_function, time_function};
use super::types::{default_air_density, AeroDeck, AeroProbeDeck, AirDeck, CoefficientsDeck};

/// A validated lifting surface, ready to become a load provider.
#[derive(Debug, Clone)]
pub struct SurfaceDeck {
    /// The surface laid out on its beam: name, stations, inflow states, wake settings.
    pub spec: SurfaceSpec,
    /// The coefficient model, validated and rebuilt for each run.
    pub coefficients: CoefficientsDeck,
}

/// The air; none is still air at the default density.
pub(crate) fn air(a: &Option<AirDeck>) -> Result<Air, DeckError> {
    Ok(match a {
        None => Air {
            density: default_air_density(),
            velocity: Vector3::zeros(),
            gust_velocity: Vector3::zeros(),
            gust_time: TimeFunction::Constant,
        },
        Some(a) => Air {
            density: positive(a.density).key("air.density")?,
            velocity: finite3("air.velocity", &a.velocity)?,
            gust_velocity: finite3("air.gust_velocity", &a.gust_velocity)?,
            gust_time: time_function("air.gust_time", &a.gust_time)?,
        },
    })
}

/// Lays out every surface on its beam of `model`.
pub(crate) fn surfaces(
    model: &Model,
    decks: &[AeroDeck],
    air: &Air,
) -> Result<Vec<SurfaceDeck>, DeckError> {
    let mut surfaces = Vec::with_capacity(decks.len());
    for (i, a) in decks.iter().enumerate() {
        if decks[..i].iter().any(|o| o.name == a.name) {
            return Err(invalid(
                format!("aero[{i}].name"),
                format!("'{}' is used twice", a.name),
            ));
        }
        surfaces.push(surface(model, &format!("aero[{i}] '{}'", a.name), a, air)?);
    }
    Ok(surfaces)
}

fn surface(model: &Model, key: &str, a: &AeroDeck, air: &Air) -> Result<SurfaceDeck, DeckError> {
    if model.beam(&a.beam).is_none() {
        return Err(invalid(
            format!("{key}.beam"),
            format!("no beam named '{}'", a.beam),
        ));
    }
    at_least(a.stations, 1).key(format!("{key}.stations"))?;
    count(a.inflow_states, 1, MAX_STATES).key(format!("{key}.inflow_states"))?;
    let chord = span_function(&format!("{key}.chord"), &a.chord)?;
    let twist = match &a.twist_deg {
        Some(t) => span_function(&format!("{key}.twist_deg"), t)?,
        None => Table::new(&[[0.0, 0.0]], "twist")?,
    };
    let fraction = range(a.reference_line_chord_fraction, 0.0, 1.0)
        .key(format!("{key}.reference_line_chord_fraction"))?;
    // Validate the coefficient model now; it is rebuilt for each run.
    a.coefficients.build(&format!("{key}.coefficients"))?;
    let normal_sign = match a.normal_sign {
        1 => 1.0,
        -1 => -1.0,
        other => {
            return Err(invalid(
                format!("{key}.normal_sign"),
                format!("must be 1 or -1, got {other}"),
            ))
        }
    };
    let layout = StripLayout {
        count: a.stations,
        chord: &|s| chord.value(s),
        twist: &|s| twist.value(s).to_radians(),
        reference_chord_fraction: fraction,
        normal_sign,
    };
    let stations = strips(model, &a.beam, &layout).map_err(|e| invalid(key, e))?;
    let floor = match a.wake_speed_floor {
        Some(v) => non_negative(v).key(format!("{key}.wake_speed_floor"))?,
        None => 0.05 * air.velocity.norm(),
    };
    Ok(SurfaceDeck {
        spec: SurfaceSpec {
            name: a.name.clone(),
            stations,
            inflow_states: a.inflow_states,
            wake_speed_floor: floor,
            wake_forcing: a.wake_forcing,
        },
        coefficients: a.coefficients.clone(),
    })
}

/// Each aero probe's (surface index, nearest station index), by name; `probes` holds the
/// structural probes' names, which aero probes must not reuse.
pub(crate) fn aero_probes(
    decks: &[AeroProbeDeck],
    surfaces: &[SurfaceDeck],
    probes: &BTreeMap<String, usize>,
) -> Result<BTreeMap<String, (usize, usize)>, DeckError> {
    let mut aero_probes = BTreeMap::new();
    for (i, p) in decks.iter().enumerate() {
        let key = format!("aero_probe[{i}]");
        let k = surfaces
            .iter()
            .position(|s| s.spec.name == p.aero)
            .ok_or_else(|| {
                invalid(
                    format!("{key}.aero"),
                    format!("no aero surface named '{}'", p.aero),
                )
            })?;
        let s = range(p.s, 0.0, 1.0).key(format!("{key}.s"))?;
        let stations = &surfaces[k].spec.stations;
        let length = stations.iter().map(|s| s.width).sum::<f64>();
        let nearest = (0..stations.len())
            .min_by(|&x, &y| {
                (stations[x].s / length - s)
                    .abs()
                    .total_cmp(&(stations[y].s / length - s).abs())
            })
            .unwrap_or(0);
        if aero_probes.insert(p.name.clone(), (k, nearest)).is_some()
            || probes.contains_key(&p.name)
        {
            return Err(invalid(
                format!("{key}.name"),
                format!("'{}' is used twice", p.name),
            ));
        }
    }
    Ok(aero_probes)
}
