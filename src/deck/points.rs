//! Connection points (`"ground"`, `"BODY"`, `"BEAM:root"`, `"BEAM:tip"`,
//! `"BEAM:s=<arc length>"`): parsed once from every joint, load, probe and point mass before the
//! beams are meshed (a named station becomes a node), then resolved to model endpoints.

use crate::solver::model::{Endpoint, Model};

use super::checks::{invalid, DeckError};
use super::types::Deck;

/// A connection point named in a deck.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum PointRef {
    Ground,
    Beam { beam: String, s: Station },
    Body(String),
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Station {
    Root,
    Tip,
    Arc(f64),
}

fn parse_point(key: &str, text: &str) -> Result<PointRef, DeckError> {
    if text == "ground" {
        return Ok(PointRef::Ground);
    }
    let Some((beam, where_)) = text.split_once(':') else {
        return Ok(PointRef::Body(text.to_string()));
    };
    let s = match where_ {
        "root" => Station::Root,
        "tip" => Station::Tip,
        other => match other.strip_prefix("s=").map(str::parse::<f64>) {
            Some(Ok(s)) if s.is_finite() => Station::Arc(s),
            _ => {
                return Err(invalid(
                    key,
                    format!("'{text}': expected \"ground\", a body name, \"BEAM:root\", \"BEAM:tip\" or \"BEAM:s=<arc length>\""),
                ))
            }
        },
    };
    Ok(PointRef::Beam {
        beam: beam.to_string(),
        s,
    })
}

/// Every connection point of a deck, by the key that names it (e.g. "joint[0].a").
pub(crate) struct Points(Vec<(String, PointRef)>);

impl Points {
    /// Parses every connection point and checks that the beams and bodies it names exist.
    pub(crate) fn parse(deck: &Deck) -> Result<Self, DeckError> {
        let mut texts: Vec<(String, String)> = Vec::new();
        for (i, j) in deck.joints.iter().enumerate() {
            let p = j.points();
            texts.push((format!("joint[{i}].a"), p.a));
            texts.push((format!("joint[{i}].b"), p.b));
        }
        for (i, l) in deck.loads.iter().enumerate() {
            texts.push((format!("load[{i}].at"), l.at.clone()));
        }
        for (i, p) in deck.probes.iter().enumerate() {
            texts.push((format!("probe[{i}].at"), p.at.clone()));
        }
        for (i, p) in deck.point_masses.iter().enumerate() {
            texts.push((format!("point_mass[{i}].at"), p.at.clone()));
        }
        let refs = texts
            .into_iter()
            .map(|(key, text)| parse_point(&key, &text).map(|r| (key, r)))
            .collect::<Result<Vec<_>, _>>()?;
        for (key, r) in &refs {
            match r {
                PointRef::Beam { beam, .. } if !deck.beams.iter().any(|b| &b.name == beam) => {
                    return Err(invalid(key, format!("no beam named '{beam}'")))
                }
                PointRef::Body(body) if !deck.bodies.iter().any(|b| &b.name == body) => {
                    return Err(invalid(
                        key,
                        format!("'{body}' is neither \"ground\", a body, nor BEAM:<station>"),
                    ))
                }
                _ => {}
            }
        }
        Ok(Points(refs))
    }

    /// The arc-length stations named on `beam`, with the key naming each.
    pub(crate) fn stations_on<'a>(
        &'a self,
        beam: &'a str,
    ) -> impl Iterator<Item = (&'a str, f64)> + 'a {
        self.0.iter().filter_map(move |(key, r)| match r {
            PointRef::Beam {
                beam: b,
                s: Station::Arc(s),
            } if b == beam => Some((key.as_str(), *s)),
            _ => None,
        })
    }

    /// The endpoint of the connection point parsed under `key`, once the model has its nodes.
    pub(crate) fn endpoint(&self, model: &Model, key: &str) -> Result<Endpoint, DeckError> {
        let (_, r) = self
            .0
            .iter()
            .find(|(k, _)| k == key)
            .ok_or_else(|| invalid(key, "connection point missing from the parsed list"))?;
        Ok(match r {
            PointRef::Ground => Endpoint::Ground,
            PointRef::Body(name) => Endpoint::Node(
                model
                    .body(name)
                    .ok_or_else(|| invalid(key, format!("no body '{name}'")))?,
            ),
            PointRef::Beam { beam, s } => {
                let mesh = model
                    .beam(beam)
                    .ok_or_else(|| invalid(key, format!("no beam '{beam}'")))?;
                let node = match s {
                    Station::Root => mesh.nodes.first().copied(),
                    Station::Tip => mesh.nodes.last().copied(),
                    Station::Arc(s) => mesh.node_at(*s),
                };
                Endpoint::Node(node.ok_or_else(|| invalid(key, "station not found in the mesh"))?)
            }
        })
    }

    /// The node of the connection point under `key`; `on_ground` says why the ground will not do.
    pub(crate) fn node(
        &self,
        model: &Model,
        key: &str,
        on_ground: &str,
    ) -> Result<usize, DeckError> {
        match self.endpoint(model, key)? {
            Endpoint::Node(n) => Ok(n),
            Endpoint::Ground => Err(invalid(key, on_ground)),
        }
    }
}
