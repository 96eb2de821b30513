//! The main wing's section meshed for the finite-element cross-sectional analysis
//! (`crate::section`): the same parts as `thin_section` (membrane strip, veins, the sleeve on the
//! rod), each a structured mesh of 6-node triangles, joined into one conforming mesh about the rod
//! axis (x₂ = y chordwise, x₃ = z normal, as in `thin_section`).
//!
//! The parts are thin, so the mesh is structured instead of Delaunay: the membrane and the sleeve
//! one quadratic element through their thickness (which holds a thin wall's linear
//! through-thickness bending and torsion strains exactly), at least 48 elements along the chord
//! (some twenty times longer than thick in the seed) and 32 around the sleeve; a vein four
//! elements through its thickness and at least eight across its width (its torsion within 2.5e-3
//! of Saint-Venant's), its base sharing the membrane's surface nodes. The membrane starts at the
//! sleeve's outer surface, its first nodes on the sleeve's arc, so the two meet conformingly; a
//! vein that reaches over the sleeve is cut at the membrane's start.
//!
//! Choices the thin sums make too, kept so that the two models differ only in the section
//! analysis, except where veins cross (`vein_extents`: one sheet thickness, not two): a vein
//! crossing the section obliquely is cut over w/cos θ and carries E cos⁴θ along the span with its
//! own shear modulus; its material is orthotropic in the beam's axes with that spanwise modulus,
//! the vein's shear modulus G₁₂ = G₁₃, and in the section's plane the membrane's isotropic
//! constants scaled to the vein's shear modulus (E₂ = E₃ = 2(1 + ν)G, G₂₃ = G, and the
//! membrane's ν for all three Poisson ratios). The in-plane constants only set the Poisson and
//! in-plane warping terms, which a design does not give.

use std::collections::HashMap;

use crate::section::material::{Elasticity, Material};
use crate::section::mesh::{Element, Mesh};
use crate::section::SectionError;

/// The membrane and the sleeve around the rod.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Membrane {
    /// Thickness, m.
    pub thickness_m: f64,
    /// Young's modulus, Pa.
    pub modulus_pa: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
}

/// A vein where it crosses the section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VeinCut {
    /// Chordwise centre y, m.
    pub y_m: f64,
    /// +1 on the membrane's side of section axis 3, −1 on the other.
    pub side: f64,
    /// Width of the cut, m.
    pub width_m: f64,
    /// Thickness, m.
    pub thickness_m: f64,
    /// Spanwise modulus, Pa.
    pub modulus_pa: f64,
    /// Shear modulus, Pa.
    pub shear_modulus_pa: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
}

/// A wing section: chord, the rod's radius, the membrane and the veins crossing it.
#[derive(Debug, Clone, PartialEq)]
pub struct WingSection {
    /// Chord from the rod axis to the trailing edge, m.
    pub chord_m: f64,
    /// The rod's radius: the sleeve's inner radius, m.
    pub rod_radius_m: f64,
    /// The membrane (and sleeve).
    pub membrane: Membrane,
    /// The veins.
    pub veins: Vec<VeinCut>,
}

/// Elements around the sleeve.
const SLEEVE_ELEMENTS: usize = 32;
/// Membrane elements along the chord, at least.
const CHORD_ELEMENTS: usize = 48;
/// Elements across a vein's width and through its thickness, at least.
const VEIN_ACROSS: usize = 8;
const VEIN_THROUGH: usize = 4;

/// Nodes by a key, made once.
struct Nodes {
    positions: Vec<[f64; 2]>,
    keys: HashMap<(usize, usize, usize), usize>,
}

impl Nodes {
    fn at(&mut self, key: (usize, usize, usize), position: [f64; 2]) -> usize {
        let positions = &mut self.positions;
        *self.keys.entry(key).or_insert_with(|| {
            positions.push(position);
            positions.len() - 1
        })
    }
}

/// The two 6-node triangles of a 9-node quadrilateral: corners counterclockwise, midsides of
/// edges 1–2, 2–3, 3–4, 4–1, centre; split along the diagonal 1–3.
fn split(c: [usize; 4], m: [usize; 4], centre: usize) -> [[usize; 6]; 2] {
    [
        [c[0], c[1], c[2], m[0], m[1], centre],
        [c[0], c[2], c[3], centre, m[2], m[3]],
    ]
}

/// Each vein with the chordwise extent it covers, cut at the membrane's start `y0` and the
/// trailing edge. Veins are cut from one carbon sheet, so where two overlap on the same side
/// there is one thickness of sheet, not two: the overlap goes to the vein nearer the leading edge
/// and the other starts where it ends (the thin sums count the overlap twice).
fn vein_extents(s: &WingSection, y0: f64) -> Vec<(VeinCut, f64, f64)> {
    let mut veins: Vec<(VeinCut, f64, f64)> = s
        .veins
        .iter()
        .map(|v| {
            let (a, b) = (v.y_m - 0.5 * v.width_m, v.y_m + 0.5 * v.width_m);
            (*v, a.max(y0), b.min(s.chord_m))
        })
        .filter(|(_, a, b)| b - a > 1e-3 * (s.chord_m - y0))
        .collect();
    veins.sort_by(|p, q| p.0.side.total_cmp(&q.0.side).then(p.1.total_cmp(&q.1)));
    let mut merged: Vec<(VeinCut, f64, f64)> = Vec::with_capacity(veins.len());
    for (v, a, b) in veins {
        let start = match merged.last() {
            Some((w, _, d)) if w.side == v.side => a.max(*d),
            _ => a,
        };
        if b - start > 1e-3 * (s.chord_m - y0) {
            merged.push((v, start, b));
        }
    }
    merged
}

/// The chordwise corner columns from the membrane's start `y0` to the trailing edge: the veins'
/// edges, and between them elements no longer than the membrane's or a vein's spacing.
fn chord_columns(
    s: &WingSection,
    y0: f64,
    veins: &[(VeinCut, f64, f64)],
    tolerance: f64,
) -> Vec<f64> {
    let mut breaks = vec![y0, s.chord_m];
    for (_, a, b) in veins {
        breaks.extend([*a, *b]);
    }
    breaks.sort_by(f64::total_cmp);
    breaks.dedup_by(|b, a| *b - *a <= tolerance);
    let membrane_h = (s.chord_m - y0) / CHORD_ELEMENTS as f64;
    let mut columns = vec![y0];
    for pair in breaks.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let finest_vein = veins
            .iter()
            .filter(|(_, c, d)| *c <= a + tolerance && b <= *d + tolerance)
            .map(|(v, _, _)| v.width_m / VEIN_ACROSS as f64)
            .fold(membrane_h, f64::min);
        let n = ((b - a) / finest_vein).ceil().max(1.0) as usize;
        for k in 1..n {
            columns.push(a + (b - a) * k as f64 / n as f64);
        }
        columns.push(b);
    }
    columns
}

/// The membrane's material (also the sleeve's), then each vein's (module doc).
fn materials(s: &WingSection, veins: &[(VeinCut, f64, f64)]) -> Vec<Material> {
    let mut materials = vec![Material {
        name: "membrane".into(),
        elasticity: Elasticity::Isotropic {
            youngs_modulus_pa: s.membrane.modulus_pa,
            poisson_ratio: s.membrane.poisson_ratio,
        },
        density_kg_m3: s.membrane.density_kg_m3,
    }];
    let nu = s.membrane.poisson_ratio;
    for (k, (v, _, _)) in veins.iter().enumerate() {
        let e_plane = 2.0 * (1.0 + nu) * v.shear_modulus_pa;
        materials.push(Material {
            name: format!("vein {}", k + 1),
            elasticity: Elasticity::Orthotropic {
                moduli_pa: [v.modulus_pa, e_plane, e_plane],
                shear_moduli_pa: [v.shear_modulus_pa; 3],
                poisson_ratios: [nu; 3],
            },
            density_kg_m3: v.density_kg_m3,
        });
    }
    materials
}

/// Adds an element pair's two triangles of `material`.
fn push(tris: [[usize; 6]; 2], material: usize, elements: &mut Vec<Element>) {
    for tri in tris {
        elements.push(Element {
            nodes: tri,
            region: material,
            material,
            orientation_rad: 0.0,
            ply_angle_rad: 0.0,
        });
    }
}

/// The sleeve: `SLEEVE_ELEMENTS` curved sectors one quadratic element thick from `r_in` to
/// `r_in + t`, nodes keyed (usize::MAX, half sector, radial level 0..=2). Sector 0 spans the
/// membrane's end, ±`half_angle`, and shares its outer nodes with the membrane's first column
/// (`membrane_point(0, level)`); the rest share the circle evenly.
fn add_sleeve(
    nodes: &mut Nodes,
    elements: &mut Vec<Element>,
    (r_in, t, half_angle): (f64, f64, f64),
    membrane_point: &dyn Fn(usize, usize) -> [f64; 2],
) {
    let step = (2.0 * std::f64::consts::PI - 2.0 * half_angle) / (SLEEVE_ELEMENTS - 1) as f64;
    let angle = |j: usize| -> f64 {
        // j counts half sectors from −half_angle.
        if j <= 2 {
            -half_angle + half_angle * j as f64
        } else {
            half_angle + 0.5 * step * (j - 2) as f64
        }
    };
    let last_j = 2 * SLEEVE_ELEMENTS;
    for sector in 0..SLEEVE_ELEMENTS {
        let mut node = |j: usize, level: usize| {
            // The sleeve's end meets its start; its outer nodes in sector 0 are the membrane's.
            let j = if j == last_j { 0 } else { j };
            if level == 2 && j <= 2 {
                return nodes.at((0, 0, j), membrane_point(0, j));
            }
            let radius = r_in + 0.5 * t * level as f64;
            let (sin, cos) = angle(j).sin_cos();
            nodes.at((usize::MAX, j, level), [radius * cos, radius * sin])
        };
        let (a, m, b) = (2 * sector, 2 * sector + 1, 2 * sector + 2);
        let c = [node(a, 0), node(a, 2), node(b, 2), node(b, 0)];
        let mids = [node(a, 1), node(m, 2), node(b, 1), node(m, 0)];
        push(split(c, mids, node(m, 1)), 0, elements);
    }
}

/// The conforming mesh of the section and its materials (0 the membrane, 1 + k vein k), or why
/// it cannot be meshed: no membrane behind the sleeve (or a part without thickness).
pub fn wing_mesh(s: &WingSection) -> Result<(Mesh, Vec<Material>), SectionError> {
    let t = s.membrane.thickness_m;
    let r_in = s.rod_radius_m;
    let r_out = r_in + t;
    let half_angle = (0.5 * t / r_out).asin();
    let y0 = r_out * half_angle.cos();
    if !(t > 0.0 && r_in > 0.0 && s.chord_m > y0 + t) {
        return Err(SectionError::Input(format!(
            "the chord {} m leaves no membrane behind the sleeve (outer radius {r_out} m)",
            s.chord_m
        )));
    }
    let veins = vein_extents(s, y0);
    let tolerance = 1e-9 * s.chord_m;
    let columns = chord_columns(s, y0, &veins, tolerance);
    let mut nodes = Nodes {
        positions: Vec::new(),
        keys: HashMap::new(),
    };
    let mut elements = Vec::new();
    // Membrane: key (0, fine column, level 0..=2 from z = −t/2 to t/2). The first column lies on
    // the sleeve's outer arc.
    let fine_y = |j: usize| {
        if j.is_multiple_of(2) {
            columns[j / 2]
        } else {
            0.5 * (columns[j / 2] + columns[j / 2 + 1])
        }
    };
    let membrane_point = |j: usize, level: usize| {
        let z = (level as f64 - 1.0) * 0.5 * t;
        let y = if j == 0 {
            (r_out * r_out - z * z).sqrt()
        } else {
            fine_y(j)
        };
        [y, z]
    };
    for k in 0..columns.len() - 1 {
        let mut node = |j: usize, level: usize| nodes.at((0, j, level), membrane_point(j, level));
        let (l, m, r) = (2 * k, 2 * k + 1, 2 * k + 2);
        let c = [node(l, 0), node(r, 0), node(r, 2), node(l, 2)];
        let mids = [node(m, 0), node(r, 1), node(m, 2), node(l, 1)];
        push(split(c, mids, node(m, 1)), 0, &mut elements);
    }
    // Veins: key (1 + vein, fine column, row from the bottom), the row on the membrane shared.
    for (index, (v, a, b)) in veins.iter().enumerate() {
        let first = columns.iter().position(|y| (y - a).abs() <= tolerance);
        let last = columns.iter().position(|y| (y - b).abs() <= tolerance);
        let (Some(first), Some(last)) = (first, last) else {
            return Err(SectionError::Input(format!(
                "the vein at y = {} m did not fall on the grid",
                v.y_m
            )));
        };
        let rows = 2 * VEIN_THROUGH;
        let (base, membrane_level) = if v.side > 0.0 {
            (0.5 * t, 2)
        } else {
            (-0.5 * t - v.thickness_m, 0)
        };
        let shared_row = if v.side > 0.0 { 0 } else { rows };
        let mut node = |j: usize, row: usize| {
            if row == shared_row {
                nodes.at((0, j, membrane_level), membrane_point(j, membrane_level))
            } else {
                let z = base + v.thickness_m * row as f64 / rows as f64;
                nodes.at((1 + index, j, row), [fine_y(j), z])
            }
        };
        for k in first..last {
            for layer in 0..VEIN_THROUGH {
                let (l, m, r) = (2 * k, 2 * k + 1, 2 * k + 2);
                let (lo, mid, hi) = (2 * layer, 2 * layer + 1, 2 * layer + 2);
                let c = [node(l, lo), node(r, lo), node(r, hi), node(l, hi)];
                let mids = [node(m, lo), node(r, mid), node(m, hi), node(l, mid)];
                push(split(c, mids, node(m, mid)), 1 + index, &mut elements);
            }
        }
    }
    add_sleeve(
        &mut nodes,
        &mut elements,
        (r_in, t, half_angle),
        &membrane_point,
    );
    let materials = materials(s, &veins);
    let mut region_names = vec!["membrane and sleeve".to_string()];
    region_names.extend((1..materials.len()).map(|k| format!("vein {k}")));
    Ok((
        Mesh {
            nodes: nodes.positions,
            elements,
            region_names,
        },
        materials,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::section::analyse;
    use crate::vehicle::builder::{fe_wing_section, wing_section_properties};
    use crate::vehicle::design::Design;

    /// Where thin-wall theory holds, the analysis of the meshed seed wing section agrees with
    /// the thin sums: EA and the two bending stiffnesses about the rod (the Euler–Bernoulli
    /// stiffness, no shear force) within 2 %, at x = 0.1, 0.6 and 0.85 of the span (three, two
    /// and one veins, none overlapping), both wings. Mesh: this module's (48 membrane elements along the chord,
    /// 32 around the sleeve, veins 8 × 4). The thin sums count the 30 µm where the membrane
    /// strip and the sleeve overlap twice, and the sleeve's EI without its (t/r)²/4.
    #[test]
    fn seed_sections_agree_with_the_thin_sums() {
        let d = Design::default();
        for x in [0.1, 0.6, 0.85] {
            for side in [1.0, -1.0] {
                let thin = wing_section_properties(&d, x, side);
                let section = fe_wing_section(&d, x, side);
                let (mesh, materials) = wing_mesh(&section).unwrap();
                let p = analyse(&mesh, &materials, faer::Par::Seq).unwrap();
                let eb = p.euler_bernoulli_stiffness;
                let pairs = [
                    ("EA", eb[(0, 0)], thin.ea),
                    ("EI flap", eb[(2, 2)], thin.ei_flap),
                    ("EI lag", eb[(3, 3)], thin.ei_lag),
                    ("ES_y", -eb[(0, 3)], thin.es_y),
                ];
                eprintln!(
                    "x = {x}, side {side}: {} veins, {} elements",
                    section.veins.len(),
                    mesh.elements.len()
                );
                for (name, fe, thin) in pairs {
                    let error = fe / thin - 1.0;
                    eprintln!("  {name}: fe {fe:.5e}, thin {thin:.5e}, {error:+.2e}");
                    assert!(
                        error.abs() < 0.02,
                        "x = {x}, side {side}, {name}: {error:e}"
                    );
                }
            }
        }
    }

    /// Where two seed veins cross (x = 0.475: the veins leaving the root at ½ and ¾ chord
    /// overlap by 0.83 mm), the mesh has one thickness of sheet and the thin sums two. A
    /// consistency check of that rule: the analysis's EA equals the thin sums' less the E·A of
    /// the overlap, worked out here from the veins' extents, to 1e-3.
    #[test]
    fn crossing_veins_are_one_sheet_thick() {
        let d = Design::default();
        let x = 0.475;
        let thin = wing_section_properties(&d, x, 1.0);
        let section = fe_wing_section(&d, x, 1.0);
        let mut veins = section.veins.clone();
        veins.sort_by(|a, b| (a.y_m - 0.5 * a.width_m).total_cmp(&(b.y_m - 0.5 * b.width_m)));
        let (first, second) = (veins[0], veins[1]);
        let overlap = (first.y_m + 0.5 * first.width_m) - (second.y_m - 0.5 * second.width_m);
        assert!(overlap > 5e-4, "the veins do not cross here: {overlap}");
        let twice = second.modulus_pa * second.thickness_m * overlap;
        let (mesh, materials) = wing_mesh(&section).unwrap();
        let p = analyse(&mesh, &materials, faer::Par::Seq).unwrap();
        let ea = p.euler_bernoulli_stiffness[(0, 0)];
        let error = ea / (thin.ea - twice) - 1.0;
        eprintln!(
            "overlap {:.3} mm: fe EA {ea:.5e}, thin {:.5e} less {twice:.4e}: {error:+.2e}",
            1e3 * overlap,
            thin.ea
        );
        assert!(error.abs() < 1e-3, "{error:e}");
    }

    /// A lone vein's torsion: the seed's vein rectangle (1 mm across, 0.2 mm thick) on a
    /// membrane and sleeve 1e-5 as stiff, meshed as the wing's veins are (8 × 4 elements),
    /// against Saint-Venant's series for a rectangle, GJ = G·(w t³/3)·(1 − (192/π⁵)(t/w)
    /// Σ tanh(nπw/2t)/n⁵) over odd n (Timoshenko & Goodier §109), the torsion with the shear
    /// free, 1/F₄₄. The closed sleeve's Bredt torsion, 2πGr³t, is why the membrane must be this
    /// soft: at 1e-2 it adds 4 %. Measured +2.5e-3 (4 × 2 elements: +1.5e-2; 12 × 4: +1.0e-3);
    /// the thin sums' w t³/3 is 14 % above the series at this aspect.
    #[test]
    fn a_vein_rectangle_twists_as_saint_venant_says() {
        let d = Design::default();
        let (w, t, g) = (1e-3, 0.2e-3, 5e9);
        let section = WingSection {
            chord_m: 0.03,
            rod_radius_m: 0.5e-3,
            membrane: Membrane {
                thickness_m: 30e-6,
                modulus_pa: 1e-5 * g,
                poisson_ratio: d.membrane_poisson,
                density_kg_m3: 1400.0,
            },
            veins: vec![VeinCut {
                y_m: 0.015,
                side: 1.0,
                width_m: w,
                thickness_m: t,
                modulus_pa: 70e9,
                shear_modulus_pa: g,
                density_kg_m3: 1550.0,
            }],
        };
        let (mesh, materials) = wing_mesh(&section).unwrap();
        let p = analyse(&mesh, &materials, faer::Par::Seq).unwrap();
        let gj = 1.0 / p.compliance[(3, 3)];
        let series: f64 = (0..50)
            .map(|k| {
                let n = (2 * k + 1) as f64;
                (n * std::f64::consts::PI * w / (2.0 * t)).tanh() / n.powi(5)
            })
            .sum();
        let saint_venant =
            g * w * t.powi(3) / 3.0 * (1.0 - 192.0 / std::f64::consts::PI.powi(5) * t / w * series);
        let error = gj / saint_venant - 1.0;
        eprintln!("vein GJ {gj:.5e}, Saint-Venant {saint_venant:.5e}: {error:+.2e}");
        assert!(error.abs() < 5e-3, "{error:e}");
    }
}
