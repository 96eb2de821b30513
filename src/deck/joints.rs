//! `[[joint]]`: the joints between ground, beam stations and bodies. Which keys a joint type
//! accepts is settled by the tagged [`JointDeck`]; this file checks the points and values.

use nalgebra::{Matrix3, Vector3};

use crate::solver::model::{frame_with_axis, Endpoint, Joint, JointKind, Model};

use super::checks::{finite3, invalid, non_negative, unit, DeckError, KeyedCheck};
use super::functions::motion;
use super::points::Points;
use super::types::{JointDeck, RevoluteDeck};

/// Adds every joint to `model`; the beams and bodies must be in it.
pub(crate) fn add_joints(
    model: &mut Model,
    joints: &[JointDeck],
    points: &Points,
) -> Result<(), DeckError> {
    for (i, j) in joints.iter().enumerate() {
        let joint = joint(model, i, j, points)?;
        model.joints.push(joint);
    }
    Ok(())
}

fn joint(model: &Model, i: usize, j: &JointDeck, points: &Points) -> Result<Joint, DeckError> {
    let key = format!("joint[{i}]");
    let p = j.points();
    let a = points.endpoint(model, &format!("{key}.a"))?;
    let b = points.endpoint(model, &format!("{key}.b"))?;
    if a == b {
        return Err(invalid(&key, "a and b are the same point"));
    }
    let Endpoint::Node(b_node) = b else {
        return Err(invalid(
            format!("{key}.b"),
            "must not be the ground (put the ground in `a`)",
        ));
    };
    let point = match &p.at {
        Some(at) => finite3(&format!("{key}.at"), at)?,
        None => model.nodes[b_node].position,
    };
    let (kind, frame) = match j {
        JointDeck::Clamp(_) if a != Endpoint::Ground => {
            return Err(invalid(
                format!("{key}.a"),
                "a clamp attaches to \"ground\"; use type = \"rigid\" between two parts",
            ))
        }
        JointDeck::Clamp(_) => (JointKind::Clamp, Matrix3::identity()),
        JointDeck::Rigid(_) => (JointKind::Rigid, Matrix3::identity()),
        JointDeck::Spherical(_) => (JointKind::Spherical, Matrix3::identity()),
        JointDeck::Revolute(r) => revolute(&key, r)?,
    };
    Ok(Joint {
        name: p.name.unwrap_or(key),
        kind,
        a,
        b,
        point,
        frame,
    })
}

/// A revolute's kind and its frame (axis 1 along the hinge axis).
fn revolute(key: &str, r: &RevoluteDeck) -> Result<(JointKind, Matrix3<f64>), DeckError> {
    let axis_key = format!("{key}.axis");
    let axis: Vector3<f64> = unit(
        &axis_key,
        &r.axis
            .ok_or_else(|| invalid(&axis_key, "is required for a revolute joint"))?,
    )?;
    let prescribed = match &r.prescribed {
        Some(m) => Some(motion(&format!("{key}.prescribed"), m)?),
        None => None,
    };
    let stiffness = non_negative(r.stiffness.unwrap_or(0.0)).key(format!("{key}.stiffness"))?;
    let damping = non_negative(r.damping.unwrap_or(0.0)).key(format!("{key}.damping"))?;
    if prescribed.is_some() && (stiffness > 0.0 || damping > 0.0) {
        return Err(invalid(
            key,
            "a prescribed revolute cannot also have a spring or damper",
        ));
    }
    let kind = JointKind::Revolute {
        stiffness,
        damping,
        prescribed,
        stop: None,
    };
    Ok((kind, frame_with_axis(&axis)))
}
