//! `[[beam]]` and `[beam.section]`: reference lines, the stations other tables name on them, and
//! sectional stiffness, mass and damping, validated into solver [`BeamSpec`]s.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::solver::model::{BeamSpec, Model, ReferenceLine, Section};

use super::checks::{finite3, invalid, non_negative, positive, unit, DeckError, KeyedCheck};
use super::points::Points;
use super::types::{BeamDeck, Damping, SectionDeck};

/// Meshes every beam into `model`, with a node at each station a connection point names.
pub(crate) fn add_beams(
    model: &mut Model,
    beams: &[BeamDeck],
    points: &Points,
) -> Result<(), DeckError> {
    for (i, b) in beams.iter().enumerate() {
        let key = format!("beam[{i}] '{}'", b.name);
        let line = reference_line(&key, b)?;
        let stations = stations(&line, &b.name, points)?;
        let spec = BeamSpec {
            graded_sections: Vec::new(),
            name: b.name.clone(),
            line,
            elements: b.elements,
            section_axis2: match &b.section_axis2 {
                Some(a) => Some(unit(&format!("{key}.section_axis2"), a)?),
                None => None,
            },
            twist_rad: b.twist_deg.iter().map(|d| d.to_radians()).collect(),
            section: section(&format!("{key}.section"), &b.section)?,
            stations,
        };
        model.add_beam(&spec)?;
    }
    Ok(())
}

fn reference_line(key: &str, b: &BeamDeck) -> Result<ReferenceLine, DeckError> {
    match (&b.points, &b.arc) {
        (Some(_), Some(_)) => Err(invalid(key, "give either `points` or `arc`, not both")),
        (None, None) => Err(invalid(key, "needs a reference line: `points` or `arc`")),
        (Some(p), None) => {
            let pts = p
                .iter()
                .enumerate()
                .map(|(k, x)| finite3(&format!("{key}.points[{k}]"), x))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(ReferenceLine::Polyline(pts))
        }
        (None, Some(a)) => {
            let center = finite3(&format!("{key}.arc.center"), &a.center)?;
            let start = finite3(&format!("{key}.arc.start"), &a.start)?;
            if let Some(r) = a.radius {
                let actual = (start - center).norm();
                if (r - actual).abs() > 1e-9 * r.abs().max(actual) {
                    return Err(invalid(
                        format!("{key}.arc.radius"),
                        format!("{r} differs from |start − center| = {actual}"),
                    ));
                }
            }
            Ok(ReferenceLine::Arc {
                center,
                start,
                sweep_rad: a.sweep_deg.to_radians(),
                normal: finite3(&format!("{key}.arc.normal"), &a.normal)?,
            })
        }
    }
}

/// The arc-length stations named on beam `name`, each checked to lie on the line.
fn stations(line: &ReferenceLine, name: &str, points: &Points) -> Result<Vec<f64>, DeckError> {
    let length = match line {
        ReferenceLine::Polyline(p) => p.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>(),
        ReferenceLine::Arc {
            center,
            start,
            sweep_rad,
            ..
        } => (start - center).norm() * sweep_rad.abs(),
    };
    points
        .stations_on(name)
        .map(|(key, s)| {
            if s < 0.0 || s > length * (1.0 + 1e-12) {
                Err(invalid(
                    key,
                    format!("s={s} lies outside beam '{name}' (length {length})"),
                ))
            } else {
                Ok(s)
            }
        })
        .collect()
}

fn section(key: &str, s: &SectionDeck) -> Result<Section, DeckError> {
    Ok(Section {
        stiffness: stiffness(key, s)?,
        mass: mass(key, s)?,
        damping_s: damping(key, &s.damping)?,
        wagner: None,
    })
}

/// The 6×6 sectional stiffness: the six engineering constants or a full matrix.
fn stiffness(key: &str, s: &SectionDeck) -> Result<Matrix6<f64>, DeckError> {
    let engineering = [s.EA, s.GA2, s.GA3, s.GJ, s.EI2, s.EI3];
    match (&s.stiffness, engineering.iter().any(Option::is_some)) {
        (Some(_), true) => Err(invalid(
            key,
            "give either EA..EI3 or a full `stiffness` matrix, not both",
        )),
        (Some(k), false) => {
            let m = Matrix6::from_fn(|r, c| k[r][c]);
            let key = format!("{key}.stiffness");
            if (m - m.transpose()).abs().max() > 1e-9 * m.abs().max() {
                return Err(invalid(key, "must be symmetric"));
            }
            if m.iter().any(|v| !v.is_finite()) {
                return Err(invalid(key, "entries must be finite"));
            }
            if m.cholesky().is_none() {
                return Err(invalid(key, "must be positive definite"));
            }
            Ok(m)
        }
        (None, _) => {
            let names = ["EA", "GA2", "GA3", "GJ", "EI2", "EI3"];
            let mut d = Vector6::zeros();
            for (i, (name, v)) in names.iter().zip(engineering).enumerate() {
                let v = v.ok_or_else(|| {
                    invalid(
                        format!("{key}.{name}"),
                        "is missing: give all of EA, GA2, GA3, GJ, EI2, EI3, or a 6×6 `stiffness`",
                    )
                })?;
                d[i] = positive(v).key(format!("{key}.{name}"))?;
            }
            Ok(Matrix6::from_diagonal(&d))
        }
    }
}

/// The 6×6 sectional mass about the reference line: engineering values or a full matrix.
fn mass(key: &str, s: &SectionDeck) -> Result<Matrix6<f64>, DeckError> {
    let engineering = s.mass_per_length.is_some() || s.inertia.is_some() || s.mass_centre.is_some();
    if let Some(m) = &s.mass {
        if engineering {
            return Err(invalid(
                key,
                "give either mass_per_length/inertia/mass_centre or a full `mass` matrix, not both",
            ));
        }
        return Ok(Matrix6::from_fn(|r, c| m[r][c]));
    }
    let mpl =
        non_negative(s.mass_per_length.unwrap_or(0.0)).key(format!("{key}.mass_per_length"))?;
    let inertia = s.inertia.unwrap_or([0.0; 3]);
    for (i, v) in inertia.iter().enumerate() {
        non_negative(*v).key(format!("{key}.inertia[{i}]"))?;
    }
    let c = s.mass_centre.unwrap_or([0.0; 2]);
    let n = crate::solver::model::NodeInertia::from_centre(
        mpl,
        Vector3::new(0.0, c[0], c[1]),
        Matrix3::from_diagonal(&Vector3::from(inertia)),
    );
    let st = crate::solver::lie::skew(&n.first_moment);
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * mpl));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-st));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&st);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&n.inertia);
    Ok(m)
}

fn damping(key: &str, d: &Option<Damping>) -> Result<Vector6<f64>, DeckError> {
    Ok(match d {
        None => Vector6::zeros(),
        Some(Damping::Uniform(m)) => {
            Vector6::from_element(non_negative(*m).key(format!("{key}.damping"))?)
        }
        Some(Damping::PerStrain(m)) => {
            for (i, v) in m.iter().enumerate() {
                non_negative(*v).key(format!("{key}.damping[{i}]"))?;
            }
            Vector6::from_column_slice(m)
        }
    })
}
