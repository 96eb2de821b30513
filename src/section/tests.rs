//! Verification of the section analysis against closed forms, published tables and the
//! thin-walled formulas; each test states its reference and its mesh.

use std::f64::consts::PI;

use faer::Par;

use super::geometry::{path_regions, solid_region, Layer, PathLine, Shape, Side};
use super::material::{Elasticity, Material};
use super::mesh::{mesh, Region};
use super::mesh_file::{read_vabs, write_vabs};
use super::{analyse, SectionError, SectionProperties};

fn isotropic(name: &str, e: f64, nu: f64, density: f64) -> Material {
    Material {
        name: name.into(),
        elasticity: Elasticity::Isotropic {
            youngs_modulus_pa: e,
            poisson_ratio: nu,
        },
        density_kg_m3: density,
    }
}

fn solve(regions: &[Region], materials: &[Material]) -> Result<SectionProperties, SectionError> {
    let m = mesh(regions)?;
    analyse(&m, materials, Par::Seq)
}

fn rectangle(width: f64, height: f64, centre: [f64; 2], rotation_rad: f64, h: f64) -> Region {
    let shape = Shape::Rectangle {
        centre,
        width,
        height,
        rotation_rad,
    };
    solid_region("rectangle", &shape, 0, (0.0, 0.0), h).unwrap()
}

/// Saint-Venant's torsion constant of an a × b rectangle (a ≥ b) by its series (Timoshenko &
/// Goodier, Theory of Elasticity, 3rd ed., §109, eq. 168): J = ab³/3 [1 − (192/π⁵)(b/a)
/// Σ_{n odd} tanh(nπa/2b)/n⁵].
fn saint_venant_j(a: f64, b: f64) -> f64 {
    let sum: f64 = (0..50)
        .map(|k| {
            let n = (2 * k + 1) as f64;
            (n * PI * a / (2.0 * b)).tanh() / n.powi(5)
        })
        .sum();
    a * b.powi(3) / 3.0 * (1.0 - 192.0 / PI.powi(5) * (b / a) * sum)
}

/// Torsion of rectangles of aspect 1, 2, 4 and 10 against Saint-Venant's series, 0.1 %; axial
/// and bending stiffness against EA and EI exactly (the mesh is straight-sided, so quadratic
/// elements integrate them exactly). Mesh: element size b/4 (b the short side).
#[test]
fn rectangle_torsion_matches_saint_venant() {
    let (e, nu) = (70e9, 0.3);
    let g = e / (2.0 * (1.0 + nu));
    let steel = [isotropic("aluminium", e, nu, 2700.0)];
    for aspect in [1.0, 2.0, 4.0, 10.0] {
        let b = 0.01;
        let a = aspect * b;
        let p = solve(&[rectangle(a, b, [0.0, 0.0], 0.0, b / 8.0)], &steel).unwrap();
        let j = p.stiffness[(3, 3)] / g;
        let reference = saint_venant_j(a, b);
        let error = j / reference - 1.0;
        eprintln!("aspect {aspect}: J = {j:.6e}, Saint-Venant {reference:.6e}, error {error:+.2e}");
        assert!(error.abs() < 1e-3, "aspect {aspect}: error {error:e}");
        assert!((p.stiffness[(0, 0)] / (e * a * b) - 1.0).abs() < 1e-9);
        let ei_flap = e * a * b.powi(3) / 12.0;
        let ei_lag = e * b * a.powi(3) / 12.0;
        assert!((p.euler_bernoulli_stiffness[(2, 2)] / ei_flap - 1.0).abs() < 1e-9);
        assert!((p.euler_bernoulli_stiffness[(3, 3)] / ei_lag - 1.0).abs() < 1e-9);
    }
}

fn annulus(inner: f64, outer: f64, h: f64) -> Region {
    let shape = Shape::Annulus {
        centre: [0.0, 0.0],
        inner_radius: inner,
        outer_radius: outer,
    };
    solid_region("tube", &shape, 0, (0.0, 0.0), h).unwrap()
}

fn symmetric_positive_definite(k: &nalgebra::Matrix6<f64>) -> bool {
    (k - k.transpose()).abs().max() <= 1e-12 * k.abs().max() && k.cholesky().is_some()
}

/// A thick-walled tube (R_o = 20 mm, R_i = 12 mm): EA = Eπ(R_o² − R_i²), EI = Eπ(R_o⁴ − R_i⁴)/4
/// and GJ = Gπ(R_o⁴ − R_i⁴)/2 (the circle does not warp), converging as the mesh refines, within
/// 0.1 % at the element size (R_o − R_i)/4 with the midside nodes on the circles.
#[test]
fn thick_tube_converges_to_its_closed_forms() {
    let (e, nu) = (70e9, 0.3);
    let g = e / (2.0 * (1.0 + nu));
    let (ri, ro) = (0.012, 0.02);
    let alu = [isotropic("aluminium", e, nu, 2700.0)];
    let ea = e * PI * (ro * ro - ri * ri);
    let ei = e * PI * (ro.powi(4) - ri.powi(4)) / 4.0;
    let gj = g * PI * (ro.powi(4) - ri.powi(4)) / 2.0;
    let mut previous = f64::INFINITY;
    for divisions in [1.0, 2.0, 4.0] {
        let p = solve(&[annulus(ri, ro, (ro - ri) / divisions)], &alu).unwrap();
        assert!(symmetric_positive_definite(&p.stiffness));
        let errors = [
            p.stiffness[(0, 0)] / ea - 1.0,
            p.stiffness[(3, 3)] / gj - 1.0,
            p.stiffness[(4, 4)] / ei - 1.0,
            p.stiffness[(5, 5)] / ei - 1.0,
        ];
        let worst = errors.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        eprintln!(
            "h = (Ro − Ri)/{divisions}: EA, GJ, EI₂, EI₃ errors {:+.2e} {:+.2e} {:+.2e} {:+.2e}",
            errors[0], errors[1], errors[2], errors[3]
        );
        assert!(worst < previous, "no convergence at (Ro − Ri)/{divisions}");
        previous = worst;
        if divisions == 4.0 {
            assert!(worst < 1e-3, "{errors:?}");
        }
    }
}

/// The shear stiffness of a thick isotropic tube against VABS (Chen, Yu & Capellaro 2010, Wind
/// Energy 13:497–516, Table: E = 73 GPa, ν = 0.33, R_o = 0.3 m, R_i = 0.1 m): kGA = 4.682e9 N,
/// EA = 1.835e10 N, EI = 4.587e8 N·m². Cowper's shear coefficient (1966, J. Appl. Mech.
/// 33:335–340) for the same tube, k = 6(1+ν)(1+m²)²/[(7+6ν)(1+m²)² + (20+12ν)m²], m = R_i/R_o,
/// is 5.6 % higher: it averages the shear strain over the section instead of taking the energy
/// of the flexure solution, which is what the 6×6 stiffness carries. Mesh: element size 25 mm.
#[test]
fn tube_shear_stiffness_matches_vabs() {
    let (e, nu) = (73e9, 0.33);
    let p = solve(
        &[annulus(0.1, 0.3, 0.025)],
        &[isotropic("al", e, nu, 2800.0)],
    )
    .unwrap();
    let vabs = [
        (0, 1.835e10),
        (1, 4.682e9),
        (2, 4.682e9),
        (4, 4.587e8),
        (5, 4.587e8),
    ];
    for (i, reference) in vabs {
        let error = p.stiffness[(i, i)] / reference - 1.0;
        eprintln!(
            "K{i}{i} = {:.5e}, VABS {reference:.4e}: {error:+.2e}",
            p.stiffness[(i, i)]
        );
        // VABS's table has four digits.
        assert!(error.abs() < 5e-4, "K{i}{i}: {error:e}");
    }
    let m: f64 = 1.0 / 3.0;
    let cowper = 6.0 * (1.0 + nu) * (1.0 + m * m).powi(2)
        / ((7.0 + 6.0 * nu) * (1.0 + m * m).powi(2) + (20.0 + 12.0 * nu) * m * m);
    let ga = e / (2.0 * (1.0 + nu)) * PI * (0.09 - 0.01);
    let k = p.stiffness[(1, 1)] / ga;
    eprintln!("shear coefficient {k:.5}, Cowper {cowper:.5}");
    assert!((cowper / k - 1.0 - 0.056).abs() < 0.005);
}

/// A doubly symmetric mesh of a w × h rectangle centred on the origin: one quadrant meshed, then
/// mirrored about both axes, so the discrete section has the symmetry of the rectangle.
fn symmetric_rectangle(w: f64, h: f64, size: f64) -> super::mesh::Mesh {
    let quadrant = mesh(&[rectangle(w / 2.0, h / 2.0, [w / 4.0, h / 4.0], 0.0, size)]).unwrap();
    let mut nodes: Vec<[f64; 2]> = Vec::new();
    let mut index = std::collections::HashMap::new();
    let mut elements = Vec::new();
    for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
        let ids: Vec<usize> = quadrant
            .nodes
            .iter()
            .map(|p| {
                let q = [sx * p[0], sy * p[1]];
                let key = ((q[0] * 1e12).round() as i64, (q[1] * 1e12).round() as i64);
                *index.entry(key).or_insert_with(|| {
                    nodes.push(q);
                    nodes.len() - 1
                })
            })
            .collect();
        for e in &quadrant.elements {
            let mut n = e.nodes.map(|i| ids[i]);
            // A single mirror turns the corners clockwise: swap two, and their midsides.
            if sx * sy < 0.0 {
                n.swap(1, 2);
                n.swap(3, 5);
            }
            elements.push(super::mesh::Element { nodes: n, ..*e });
        }
    }
    super::mesh::Mesh {
        nodes,
        elements,
        region_names: quadrant.region_names,
    }
}

/// The centres of a rectangle moved to (30, −20) mm and turned by 30°: on a mesh with the
/// rectangle's symmetry, the tension, shear and mass centres are at its centre to 1e-9 of its
/// size, the principal axis of the larger bending stiffness lies along its short side (120°),
/// and the principal stiffnesses are E·hw³/12 and E·wh³/12. Mesh: element size 1 mm on
/// 20 × 5 mm, mirrored from one quadrant.
#[test]
fn centres_of_a_moved_and_turned_rectangle_are_its_centre() {
    let (w, h) = (0.02, 0.005);
    let centre = [0.03, -0.02];
    let angle = 30f64.to_radians();
    let e = 200e9;
    let mut m = symmetric_rectangle(w, h, 0.001);
    let (s, c) = angle.sin_cos();
    for p in m.nodes.iter_mut() {
        *p = [
            centre[0] + c * p[0] - s * p[1],
            centre[1] + s * p[0] + c * p[1],
        ];
    }
    let p = analyse(&m, &[isotropic("steel", e, 0.3, 7850.0)], Par::Seq).unwrap();
    for (name, c) in [
        ("tension", p.tension_centre_m),
        ("shear", p.shear_centre_m),
        ("mass", p.mass_centre_m),
    ] {
        let miss = (c[0] - centre[0]).hypot(c[1] - centre[1]) / w;
        eprintln!("{name} centre {c:?}: off by {miss:.1e} of the width");
        assert!(miss < 1e-9, "{name} centre {c:?}");
    }
    let expected = (angle + PI / 2.0).rem_euclid(PI);
    assert!((p.principal_axis_rad.rem_euclid(PI) - expected).abs() < 1e-9);
    let [larger, smaller] = p.principal_bending_stiffness_n_m2;
    assert!((larger / (e * h * w.powi(3) / 12.0) - 1.0).abs() < 1e-9);
    assert!((smaller / (e * w * h.powi(3) / 12.0) - 1.0).abs() < 1e-9);
    assert!((p.mass[(0, 0)] / (7850.0 * w * h) - 1.0).abs() < 1e-12);
}

/// The rigid motions are removed exactly: the warping's gauge (which unknowns are pinned) follows
/// the element order, and reversing it changes no entry of the stiffness beyond round-off.
#[test]
fn stiffness_does_not_depend_on_the_gauge() {
    let region = rectangle(0.01, 0.004, [0.002, 0.001], 0.3, 0.001);
    let carbon = super::material::tests::carbon();
    let mut m = mesh(&[Region {
        ply_angle_rad: 0.4,
        ..region
    }])
    .unwrap();
    let first = analyse(&m, std::slice::from_ref(&carbon), Par::Seq).unwrap();
    m.elements.reverse();
    let second = analyse(&m, &[carbon], Par::Seq).unwrap();
    let scale = first.stiffness.abs().max();
    assert!((first.stiffness - second.stiffness).abs().max() < 1e-9 * scale);
    assert!(symmetric_positive_definite(&first.stiffness));
    // The 0.4 rad layup couples extension with twist and shear with bending.
    assert!(
        first.stiffness[(0, 3)].abs()
            > 1e-3 * (first.stiffness[(0, 0)] * first.stiffness[(3, 3)]).sqrt()
    );
}

#[test]
fn bad_sections_are_refused_by_name() {
    let steel = [isotropic("steel", 200e9, 0.3, 7850.0)];
    let a = rectangle(0.01, 0.01, [0.0, 0.0], 0.0, 0.002);
    let mut b = rectangle(0.01, 0.01, [0.005, 0.0], 0.0, 0.002);
    b.name = "plate".into();
    match solve(&[a.clone(), b], &steel) {
        Err(SectionError::Overlap { first, second, .. }) => {
            assert_eq!((first.as_str(), second.as_str()), ("rectangle", "plate"))
        }
        other => panic!("{other:?}"),
    }
    let flat = Shape::Polygon {
        points: vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]],
        holes: vec![],
    };
    let flat = solid_region("flat", &flat, 0, (0.0, 0.0), 0.1).unwrap();
    assert!(matches!(mesh(&[flat]), Err(SectionError::Region { region, .. }) if region == "flat"));
    let fine = rectangle(1.0, 1.0, [0.0, 0.0], 0.0, 1e-4);
    assert!(matches!(
        mesh(&[fine]),
        Err(SectionError::TooManyElements { .. })
    ));
    let mut apart = rectangle(0.01, 0.01, [0.05, 0.0], 0.0, 0.002);
    apart.name = "apart".into();
    let e = solve(&[a.clone(), apart], &steel).unwrap_err().to_string();
    assert!(e.contains("pieces") && e.contains("apart"), "{e}");
    let soft = [isotropic("rubber", 1e6, 0.7, 1000.0)];
    assert!(
        matches!(solve(std::slice::from_ref(&a), &soft), Err(SectionError::Material { material, .. }) if material == "rubber")
    );
    let mut m = mesh(&[a]).unwrap();
    let e0 = &mut m.elements[7];
    e0.nodes.swap(1, 2);
    e0.nodes.swap(3, 5);
    match analyse(&m, &steel, Par::Seq) {
        Err(SectionError::InvertedElement {
            element, region, ..
        }) => {
            assert_eq!((element, region.as_str()), (7, "rectangle"))
        }
        other => panic!("{other:?}"),
    }
    // Meshes read from files reach the analysis unchecked by the mesher.
    let e0 = &mut m.elements[7];
    e0.nodes.swap(1, 2);
    e0.nodes.swap(3, 5);
    let mut stray = m.clone();
    stray.nodes.push([1.0, 1.0]);
    let e = analyse(&stray, &steel, Par::Seq).unwrap_err().to_string();
    assert!(e.contains(&format!("node {}", m.nodes.len())), "{e}");
    let mut missing = m.clone();
    missing.elements[3].nodes[4] = m.nodes.len();
    let e = analyse(&missing, &steel, Par::Seq).unwrap_err().to_string();
    assert!(e.contains("element 3") && e.contains("node"), "{e}");
    let thick = path_regions(
        "wall",
        &PathLine::Points {
            points: vec![[0.0, 0.0], [0.01, 0.0], [0.01, 0.001]],
            closed: false,
        },
        Side::Left,
        &[Layer {
            material: 0,
            thickness_m: 0.005,
            ply_angle_rad: 0.0,
        }],
        0.001,
    )
    .unwrap_err()
    .to_string();
    assert!(
        thick.contains("\"wall\"") && thick.contains("fold"),
        "{thick}"
    );
}

/// The layered composite pipe of Yu & Hodges (2005, "Generalized Timoshenko theory of the
/// variational asymptotic beam sectional analysis", J. Am. Helicopter Soc. 50(1):46–55), as the
/// preVABS documentation tabulates it (example "pipe", reference column [YU2005]): two flat walls
/// (x₃ = ±0.3…0.5 in, x₂ = −1…1 in) and two half circles (centres x₂ = ±1 in, radii 0.3…0.5 in),
/// each of two 0.1 in layers of E₁ = 20.59 Msi, E₂ = E₃ = 1.42 Msi, G = 0.87 Msi, ν = 0.42;
/// the walls [0°, 90°] and the half circles [−45°, 45°] from the outside in, the layup angle
/// measured about the outward normal of a clockwise contour. Units lb and in. Mesh: element
/// size 0.025 in, four elements through each layer. The same mesh is also written as a VABS
/// input file, read back by `read_vabs` and analysed: the file carries VABS's θ₁ and θ₃, so a
/// reader that took them otherwise would miss the table's couplings.
#[test]
fn composite_pipe_matches_vabs() {
    let pipe = Material {
        name: "pipe".into(),
        elasticity: Elasticity::Orthotropic {
            moduli_pa: [20.59e6, 1.42e6, 1.42e6],
            shear_moduli_pa: [0.87e6; 3],
            poisson_ratios: [0.42; 3],
        },
        density_kg_m3: 1.0,
    };
    let layers = |outer_deg: f64, inner_deg: f64| {
        [outer_deg, inner_deg].map(|deg: f64| Layer {
            material: 0,
            thickness_m: 0.1,
            ply_angle_rad: deg.to_radians(),
        })
    };
    let h = 0.025;
    let wall = |name: &str, from: [f64; 2], to: [f64; 2]| {
        let line = PathLine::Points {
            points: vec![from, to],
            closed: false,
        };
        path_regions(name, &line, Side::Right, &layers(0.0, 90.0), h).unwrap()
    };
    let arc = |name: &str, centre_x: f64, from_rad: f64| {
        let line = PathLine::Arc {
            centre: [centre_x, 0.0],
            radius: 0.5,
            from_rad,
            to_rad: from_rad - PI,
        };
        path_regions(name, &line, Side::Right, &layers(-45.0, 45.0), h).unwrap()
    };
    let mut regions = wall("top", [-1.0, 0.5], [1.0, 0.5]);
    regions.extend(arc("right", 1.0, PI / 2.0));
    regions.extend(wall("bottom", [1.0, -0.5], [-1.0, -0.5]));
    regions.extend(arc("left", -1.0, -PI / 2.0));
    let m = mesh(&regions).unwrap();
    // The same mesh through a VABS input file: written, read back and analysed again.
    let vabs = write_vabs(&m, std::slice::from_ref(&pipe));
    let file = read_vabs(&vabs).unwrap();
    assert_eq!(
        (file.mesh.nodes.len(), file.mesh.elements.len()),
        (m.nodes.len(), m.elements.len())
    );
    let reference = [
        ((0, 0), 1.03890e7),
        ((1, 1), 7.84299e5),
        ((2, 2), 3.29002e5),
        ((0, 3), 9.82878e4),
        ((1, 4), -8.18782e3),
        ((2, 5), -5.18541e4),
        ((3, 3), 6.86973e5),
        ((4, 4), 1.88236e6),
        ((5, 5), 5.38972e6),
    ];
    eprintln!("{} elements", m.elements.len());
    for (how, (mesh, materials)) in [
        ("meshed", (&m, std::slice::from_ref(&pipe))),
        (
            "through a VABS file",
            (&file.mesh, file.materials.as_slice()),
        ),
    ] {
        let p = analyse(mesh, materials, Par::Seq).unwrap();
        assert!(symmetric_positive_definite(&p.stiffness));
        for ((i, j), value) in reference {
            let error = p.stiffness[(i, j)] / value - 1.0;
            eprintln!(
                "{how}: K{}{} = {:.5e}, VABS {value:.5e}: {error:+.2e}",
                i + 1,
                j + 1,
                p.stiffness[(i, j)]
            );
            // Halving the element size moves no entry by more than 0.12 % (docs/sections.md).
            assert!(error.abs() < 5e-3, "{how}: K{}{}: {error:e}", i + 1, j + 1);
        }
    }
}

/// As a wall gets thin, the analysis approaches the thin-section sums of `vehicle::thin_section`:
/// a membrane strip 20 mm wide 6 mm behind the origin, and a sleeve of mean radius 0.5 mm around
/// the origin, at t/w (or t/r) = 0.1, 0.03 and 0.01. EA, ES_y and EI agree exactly for the strip; its GJ
/// differs by Saint-Venant's first correction, 1 − 0.630 t/w (Timoshenko & Goodier §109); the
/// sleeve's GJ, EI and shear stiffness differ by O((t/r)²), its shear coefficient tending to the
/// thin circle's ½. Mesh: element size t/2 for the strip, t/2 for the sleeve.
#[test]
fn thin_walls_approach_the_thin_section_sums() {
    use crate::vehicle::thin_section::{
        Material as ThinMaterial, SectionProperties as Thin, Sleeve, Strip,
    };
    let (e, nu) = (3e9, 0.35);
    let g = e / (2.0 * (1.0 + nu));
    let film = [isotropic("film", e, nu, 1400.0)];
    let thin_film = ThinMaterial {
        modulus_pa: e,
        shear_modulus_pa: g,
        density_kg_m3: 1400.0,
    };
    let (w, y) = (0.02, 0.006);
    let mut previous = f64::INFINITY;
    for ratio in [0.1, 0.03, 0.01] {
        let t = ratio * w;
        let p = solve(&[rectangle(w, t, [y, 0.0], 0.0, t / 2.0)], &film).unwrap();
        let thin = Thin::of(
            &[Strip {
                y_m: y,
                z_m: 0.0,
                width_m: w,
                thickness_m: t,
                material: thin_film,
            }],
            None,
        );
        let k = &p.stiffness;
        let eb = &p.euler_bernoulli_stiffness;
        assert!((k[(0, 0)] / thin.ea - 1.0).abs() < 1e-9);
        assert!((p.tension_centre_m[0] * eb[(0, 0)] / thin.es_y - 1.0).abs() < 1e-9);
        assert!((eb[(2, 2)] / thin.ei_flap - 1.0).abs() < 1e-8);
        // Torsional stiffness with the shear free, 1/F₄₄: the sums' GJ stands for it. The 6×6
        // about the origin also carries the shear–twist coupling of the strip's offset
        // (K₄₄ = GJ + kGA·y² there), which the thin sums leave out (docs/sections.md).
        let gj_gap = 1.0 - 1.0 / p.compliance[(3, 3)] / thin.gj;
        // Consistency check of that coupling (the shift of the reference point, not an
        // independent reference): about the origin K₄₄ = GJ + y²K₃₃ for the strip whose shear
        // centre is at (y, 0).
        let shifted = 1.0 / p.compliance[(3, 3)] + y * y * k[(2, 2)];
        eprintln!(
            "strip t/w = {ratio}: K₄₄ about the origin = {:.3} GJ, {:+.1e} from GJ + y²K₃₃; \
             K₃₃ = {:.3} GA",
            k[(3, 3)] * p.compliance[(3, 3)],
            k[(3, 3)] / shifted - 1.0,
            k[(2, 2)] / (g * w * t)
        );
        assert!((k[(3, 3)] / shifted - 1.0).abs() < 1e-4);
        eprintln!(
            "strip t/w = {ratio}: 1 − GJ/GJ_thin = {gj_gap:.4e} = {:.4} t/w",
            gj_gap / ratio
        );
        assert!((gj_gap / ratio - 0.630).abs() < 0.03, "{gj_gap}");
        assert!(gj_gap < previous);
        previous = gj_gap;
    }
    let r = 5e-4;
    let mut previous = f64::INFINITY;
    for ratio in [0.1, 0.03, 0.01] {
        let t = ratio * r;
        let p = solve(&[annulus(r - t / 2.0, r + t / 2.0, t / 2.0)], &film).unwrap();
        let sleeve = Sleeve {
            radius_m: r,
            thickness_m: t,
            material: thin_film,
        };
        let thin = Thin::of(&[], Some(&sleeve));
        let k = &p.stiffness;
        let gaps = [
            k[(0, 0)] / thin.ea - 1.0,
            k[(1, 1)] / thin.ga_chord - 1.0,
            k[(3, 3)] / thin.gj - 1.0,
            k[(4, 4)] / thin.ei_flap - 1.0,
        ];
        let worst = gaps.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        eprintln!(
            "sleeve t/r = {ratio}: EA, GA, GJ, EI gaps {:?}",
            gaps.map(|g| format!("{g:+.2e}"))
        );
        assert!(gaps[0].abs() < 1e-6);
        // The exact ring has EI = Eπ(r³t + rt³/4): the thin ring's EI is (t/r)²/4 short.
        assert!(
            (gaps[3] / (0.25 * ratio * ratio) - 1.0).abs() < 0.01,
            "{gaps:?}"
        );
        assert!(worst < 2.0 * ratio, "{gaps:?}");
        assert!(worst < previous);
        previous = worst;
    }
}

/// Mesh convergence of the torsion constant of a 2:1 rectangle (Saint-Venant's series as the
/// reference) at element sizes b/2, b/4, b/8 and b/16: the error falls by about 2⁴ per halving,
/// the rate of the energy of quadratic elements (h²ᵖ, p = 2); the test asks for better than 2³
/// on average.
#[test]
fn torsion_error_falls_at_the_rate_of_quadratic_elements() {
    let (b, e, nu) = (0.01, 70e9, 0.3);
    let g = e / (2.0 * (1.0 + nu));
    let reference = saint_venant_j(2.0 * b, b);
    let errors: Vec<f64> = [2.0, 4.0, 8.0, 16.0]
        .iter()
        .map(|d| {
            let p = solve(
                &[rectangle(2.0 * b, b, [0.0, 0.0], 0.0, b / d)],
                &[isotropic("aluminium", e, nu, 2700.0)],
            )
            .unwrap();
            let error = p.stiffness[(3, 3)] / g / reference - 1.0;
            eprintln!("h = b/{d}: J error {error:+.3e}");
            error
        })
        .collect();
    let rate = (errors[0] / errors[3]).log2() / 3.0;
    eprintln!("observed rate: error ∝ h^{rate:.2}");
    assert!(
        errors.iter().all(|e| *e > 0.0),
        "displacement elements are stiff: {errors:?}"
    );
    assert!(rate > 3.0, "rate {rate}");
}

/// An ellipse turned by 15°: GJ = Gπa³b³/(a² + b²) (Timoshenko & Goodier §107), EA = Eπab, and
/// the larger bending stiffness about its minor axis (at 105°). Mesh: 0.5 mm on a = 10, b = 4 mm,
/// midside nodes on the ellipse.
#[test]
fn ellipse_torsion_matches_its_closed_form() {
    let (a, b, e, nu) = (0.01, 0.004, 70e9, 0.33);
    let g = e / (2.0 * (1.0 + nu));
    let shape = Shape::Ellipse {
        centre: [0.0, 0.0],
        semi_axes: [a, b],
        rotation_rad: 15f64.to_radians(),
    };
    let region = solid_region("core", &shape, 0, (0.0, 0.0), 0.0005).unwrap();
    let p = solve(&[region], &[isotropic("aluminium", e, nu, 2700.0)]).unwrap();
    let gj = g * PI * a.powi(3) * b.powi(3) / (a * a + b * b);
    let errors = [
        p.stiffness[(0, 0)] / (e * PI * a * b) - 1.0,
        p.stiffness[(3, 3)] / gj - 1.0,
    ];
    eprintln!(
        "ellipse EA, GJ errors {:+.2e} {:+.2e}",
        errors[0], errors[1]
    );
    assert!(errors.iter().all(|v| v.abs() < 1e-4), "{errors:?}");
    let axis = p.principal_axis_rad.rem_euclid(PI).to_degrees();
    assert!((axis - 105.0).abs() < 1e-6, "{axis}");
}
