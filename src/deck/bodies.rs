//! `[[body]]` and `[[point_mass]]`: rigid bodies with their own nodes, and masses added to a
//! connection point, with their inertia tensors checked.

use nalgebra::{Matrix3, UnitQuaternion};

use crate::solver::model::Model;

use super::checks::{finite3, invalid, positive, unit, DeckError, KeyedCheck};
use super::points::Points;
use super::types::{BodyDeck, InertiaDeck, PointMassDeck};

/// Adds every body to `model`, each with its node.
pub(crate) fn add_bodies(model: &mut Model, bodies: &[BodyDeck]) -> Result<(), DeckError> {
    for (i, b) in bodies.iter().enumerate() {
        let key = format!("body[{i}] '{}'", b.name);
        let mass = positive(b.mass).key(format!("{key}.mass"))?;
        let inertia = matrix(&b.inertia);
        if (inertia - inertia.transpose()).abs().max() > 1e-12 * inertia.abs().max()
            || inertia.cholesky().is_none()
        {
            return Err(invalid(
                format!("{key}.inertia"),
                "must be symmetric positive definite",
            ));
        }
        let orientation = match &b.orientation {
            None => UnitQuaternion::identity(),
            Some(o) => UnitQuaternion::from_axis_angle(
                &nalgebra::Unit::new_normalize(unit(&format!("{key}.orientation.axis"), &o.axis)?),
                o.angle_deg.to_radians(),
            ),
        };
        let centre = finite3(&format!("{key}.position"), &b.position)?;
        let reference = match &b.reference {
            Some(r) => finite3(&format!("{key}.reference"), r)?,
            None => centre,
        };
        model.add_body(&b.name, mass, inertia, centre, reference, orientation);
    }
    Ok(())
}

/// Adds every point mass to the node of its connection point.
pub(crate) fn add_point_masses(
    model: &mut Model,
    masses: &[PointMassDeck],
    points: &Points,
) -> Result<(), DeckError> {
    for (i, pm) in masses.iter().enumerate() {
        let key = format!("point_mass[{i}]");
        let node = points.node(
            model,
            &format!("{key}.at"),
            "a mass on the ground has no effect; attach it to a part",
        )?;
        let mass = positive(pm.mass).key(format!("{key}.mass"))?;
        let inertia = match &pm.inertia {
            Some(i) => semi_definite(&format!("{key}.inertia"), i)?,
            None => Matrix3::zeros(),
        };
        let offset = finite3(&format!("{key}.offset"), &pm.offset)?;
        model.add_point_mass(node, mass, offset, inertia);
    }
    Ok(())
}

fn matrix(i: &InertiaDeck) -> Matrix3<f64> {
    match i {
        InertiaDeck::Principal(p) => Matrix3::from_diagonal(&(*p).into()),
        InertiaDeck::Full(m) => Matrix3::from_fn(|r, c| m[r][c]),
    }
}

/// A symmetric positive semi-definite inertia tensor (a point mass may have none).
fn semi_definite(key: &str, i: &InertiaDeck) -> Result<Matrix3<f64>, DeckError> {
    let m = matrix(i);
    let scale = m.abs().max();
    let symmetric = (m - m.transpose()).abs().max() <= 1e-12 * scale;
    let ok = m.iter().all(|v| v.is_finite())
        && symmetric
        && m.symmetric_eigenvalues()
            .iter()
            .all(|&e| e >= -1e-12 * scale);
    if ok {
        Ok(m)
    } else {
        Err(invalid(key, "must be symmetric positive semi-definite"))
    }
}
