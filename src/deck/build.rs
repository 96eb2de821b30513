//! `Deck::build`: validates a parsed deck and translates it into a solver [`Model`] with its
//! analysis, probes and lifting surfaces, one stage per table kind. Beams are meshed first (with a
//! node at every station a connection point names), then bodies, so that joints, loads, probes and
//! point masses can resolve their points to nodes.

use std::collections::BTreeMap;

use crate::aero::surface::Air;
use crate::solver::model::Model;

use super::aero::{aero_probes, air, surfaces, SurfaceDeck};
use super::analysis::{analysis, Analysis};
use super::beams::add_beams;
use super::bodies::{add_bodies, add_point_masses};
use super::checks::{finite3, invalid, DeckError};
use super::joints::add_joints;
use super::loads::{add_distributed_loads, add_point_loads};
use super::points::Points;
use super::types::{Deck, ProbeDeck};

/// A validated deck: the model, its analysis, its probes (name → node), its lifting surfaces and
/// their probes (name → surface index, station index).
#[derive(Debug, Clone)]
pub struct ModelDeck {
    /// The deck's `title`.
    pub title: String,
    /// The solver model: nodes, beams, bodies, joints, loads and gravity.
    pub model: Model,
    /// The validated analysis settings.
    pub analysis: Analysis,
    /// Each `[[probe]]`'s node index, by name.
    pub probes: BTreeMap<String, usize>,
    /// The `[air]` (still air at density 1.225 without the table).
    pub air: Air,
    /// The lifting surfaces, in deck order.
    pub surfaces: Vec<SurfaceDeck>,
    /// Each `[[aero_probe]]`'s (surface index, station index), by name.
    pub aero_probes: BTreeMap<String, (usize, usize)>,
}

impl Deck {
    /// Validates the deck and builds the model.
    pub fn build(&self) -> Result<ModelDeck, DeckError> {
        let analysis = analysis(&self.analysis)?;
        let mut model = Model {
            gravity: finite3("gravity", &self.gravity)?,
            ..Model::default()
        };
        self.check_part_names()?;
        let points = Points::parse(self)?;
        add_beams(&mut model, &self.beams, &points)?;
        add_bodies(&mut model, &self.bodies)?;
        add_joints(&mut model, &self.joints, &points)?;
        add_point_loads(&mut model, &self.loads, &points)?;
        let probes = probes(&model, &self.probes, &points)?;
        add_point_masses(&mut model, &self.point_masses, &points)?;
        add_distributed_loads(&mut model, &self.distributed_loads)?;
        if model.nodes.is_empty() {
            return Err(invalid(
                "deck",
                "defines no beam and no body: nothing to analyse",
            ));
        }
        let air = air(&self.air)?;
        let surfaces = surfaces(&model, &self.surfaces, &air)?;
        let aero_probes = aero_probes(&self.aero_probes, &surfaces, &probes)?;
        Ok(ModelDeck {
            title: self.title.clone(),
            model,
            analysis,
            probes,
            air,
            surfaces,
            aero_probes,
        })
    }

    /// Beam and body names share the connection-point namespace, so they must be unique across
    /// both and must not read as "ground" or "BEAM:station".
    fn check_part_names(&self) -> Result<(), DeckError> {
        let usable = |name: &str| !name.is_empty() && !name.contains(':') && name != "ground";
        let mut names = BTreeMap::new();
        for (i, b) in self.beams.iter().enumerate() {
            if !usable(&b.name) {
                return Err(invalid(
                    format!("beam[{i}].name"),
                    format!(
                        "'{}' is not a usable name (non-empty, no ':', not \"ground\")",
                        b.name
                    ),
                ));
            }
            if names.insert(b.name.clone(), format!("beam[{i}]")).is_some() {
                return Err(invalid(
                    format!("beam[{i}].name"),
                    format!("'{}' is used twice", b.name),
                ));
            }
        }
        for (i, b) in self.bodies.iter().enumerate() {
            if !usable(&b.name) {
                return Err(invalid(
                    format!("body[{i}].name"),
                    format!("'{}' is not a usable name", b.name),
                ));
            }
            if let Some(prev) = names.insert(b.name.clone(), format!("body[{i}]")) {
                return Err(invalid(
                    format!("body[{i}].name"),
                    format!("'{}' is already used by {prev}", b.name),
                ));
            }
        }
        Ok(())
    }
}

/// Each probe's node, by name.
fn probes(
    model: &Model,
    decks: &[ProbeDeck],
    points: &Points,
) -> Result<BTreeMap<String, usize>, DeckError> {
    let mut probes = BTreeMap::new();
    for (i, p) in decks.iter().enumerate() {
        let key = format!("probe[{i}]");
        let node = points.node(
            model,
            &format!("{key}.at"),
            "the ground does not move; probe a part",
        )?;
        if probes.insert(p.name.clone(), node).is_some() {
            return Err(invalid(
                format!("{key}.name"),
                format!("'{}' is used twice", p.name),
            ));
        }
    }
    Ok(probes)
}
