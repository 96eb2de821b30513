//! `[[load]]` and `[[distributed_load]]`: prescribed point and distributed loads with their time
//! functions.

use crate::solver::model::{DistributedLoad, Model, PointLoad};

use super::checks::{finite3, invalid, DeckError};
use super::functions::time_function;
use super::points::Points;
use super::types::{DistributedLoadDeck, LoadDeck};

/// Adds every point load to the node of its connection point.
pub(crate) fn add_point_loads(
    model: &mut Model,
    loads: &[LoadDeck],
    points: &Points,
) -> Result<(), DeckError> {
    for (i, l) in loads.iter().enumerate() {
        let key = format!("load[{i}]");
        let node = points.node(
            model,
            &format!("{key}.at"),
            "a load cannot act on the ground",
        )?;
        if l.force.is_none() && l.moment.is_none() {
            return Err(invalid(&key, "needs `force` or `moment`"));
        }
        model.point_loads.push(PointLoad {
            node,
            force: finite3(&format!("{key}.force"), &l.force.unwrap_or([0.0; 3]))?,
            moment: finite3(&format!("{key}.moment"), &l.moment.unwrap_or([0.0; 3]))?,
            follower: l.follower,
            time: time_function(&format!("{key}.time"), &l.time)?,
        });
    }
    Ok(())
}

/// Adds every distributed load over the whole of its beam.
pub(crate) fn add_distributed_loads(
    model: &mut Model,
    loads: &[DistributedLoadDeck],
) -> Result<(), DeckError> {
    for (i, d) in loads.iter().enumerate() {
        let key = format!("distributed_load[{i}]");
        let mesh = model
            .beam(&d.beam)
            .ok_or_else(|| invalid(format!("{key}.beam"), format!("no beam named '{}'", d.beam)))?;
        if d.force_per_length.is_none() && d.moment_per_length.is_none() {
            return Err(invalid(
                &key,
                "needs `force_per_length` or `moment_per_length`",
            ));
        }
        let load = DistributedLoad {
            elements: mesh.elements.clone(),
            force_per_length: finite3(
                &format!("{key}.force_per_length"),
                &d.force_per_length.unwrap_or([0.0; 3]),
            )?,
            moment_per_length: finite3(
                &format!("{key}.moment_per_length"),
                &d.moment_per_length.unwrap_or([0.0; 3]),
            )?,
            time: time_function(&format!("{key}.time"), &d.time)?,
        };
        model.distributed_loads.push(load);
    }
    Ok(())
}
