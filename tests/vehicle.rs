//! The vehicle: design validation and overrides, the model builder against hand-computed masses,
//! symmetry of the hover simulation, and the `simulate` command.

use std::process::Command;

use nalgebra::{Matrix3, Vector3};

use flapsweep::aero::surface::LiftingSurface;
use flapsweep::section::{analyse, shear_centre_m};
use flapsweep::solver::model::{Model, NodeInertia};
use flapsweep::solver::system::State;
use flapsweep::vehicle::builder::{build, fe_wing_section, span_inertia, wing_section_properties};
use flapsweep::vehicle::design::{Design, SectionModel, VeinLayout};
use flapsweep::vehicle::fe_section::wing_mesh;
use flapsweep::vehicle::simulate::simulate;
use flapsweep::vehicle::thin_section::{Material, SectionProperties, Strip};
use flapsweep::vehicle::VehicleError;

fn seed_path() -> String {
    format!("{}/configs/vehicles/seed.toml", env!("CARGO_MANIFEST_DIR"))
}

fn overrides(pairs: &[(&str, serde_json::Value)]) -> serde_json::Map<String, serde_json::Value> {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect()
}

/// A coarse but complete design for quick runs: 6 elements, 24 stations, 200 steps per cycle.
fn coarse() -> Design {
    Design::default()
        .with_overrides(&overrides(&[
            ("elements", 6.into()),
            ("aero_stations", 24.into()),
            ("steps_per_cycle", 200.into()),
            ("min_cycles", 2.into()),
            ("max_cycles", 2.into()),
        ]))
        .expect("valid coarse design")
}

#[test]
fn seed_config_is_the_default_design() {
    let text = std::fs::read_to_string(seed_path()).expect("seed config");
    let seed = Design::from_toml(&text).expect("valid seed");
    assert_eq!(seed, Design::default());
}

#[test]
fn invalid_fields_are_named_with_value_and_range() {
    let base = Design::default();
    let cases = [
        ("frequency_hz", serde_json::json!(-3.0), "frequency_hz = -3"),
        ("aspect_ratio", serde_json::json!(0.5), "aspect_ratio = 0.5"),
        (
            "control_roll_deg",
            serde_json::json!(90.0),
            "control_roll_deg = 90",
        ),
        ("elements", serde_json::json!(1), "elements = 1"),
        (
            "steps_per_cycle",
            serde_json::json!(100),
            "steps_per_cycle = 100",
        ),
        (
            "vein_layout",
            serde_json::json!("five_region"),
            "vein_layout = \"five_region\"",
        ),
    ];
    for (field, value, expected) in cases {
        let err = base
            .with_overrides(&overrides(&[(field, value)]))
            .expect_err(field);
        let text = err.to_string();
        assert!(text.starts_with(expected), "{field}: {text}");
        assert!(text.contains("must be"), "{field}: {text}");
    }
    match base.with_overrides(&overrides(&[("frequency", 3.into())])) {
        Err(VehicleError::UnknownField(name)) => assert_eq!(name, "frequency"),
        other => panic!("{other:?}"),
    }
    // A wrong type is a parse error that names the override.
    let err = base
        .with_overrides(&overrides(&[("frequency_hz", "fast".into())]))
        .expect_err("string frequency");
    assert!(err.to_string().contains("frequency_hz"), "{err}");
    assert!(Design::from_toml("frequency_hz = 10\nwingspan = 3\n").is_err());
}

#[test]
fn assignments_parse_numbers_booleans_and_names() {
    let (k, v) = Design::parse_assignment("frequency_hz=14").expect("number");
    assert_eq!((k.as_str(), v), ("frequency_hz", serde_json::json!(14)));
    let (_, v) = Design::parse_assignment("rigid_wing = true").expect("bool");
    assert_eq!(v, serde_json::json!(true));
    let (_, v) = Design::parse_assignment("vein_layout=none").expect("name");
    assert_eq!(v, serde_json::json!("none"));
    assert!(Design::parse_assignment("frequency_hz").is_err());
    let d = Design::default()
        .with_overrides(&overrides(&[("frequency_hz", 14.into())]))
        .expect("valid");
    assert_eq!(d.frequency_hz, 14.0);
}

/// Planforms worked by hand. A rectangle (`tip_taper_start = 1`) 110 mm long with the root 10 mm
/// off the axis and AR = 4.84 has S = 110²/4.84 = 2500 mm² over a 100 mm span: a 25 mm chord
/// everywhere. A wholly elliptic one (`tip_taper_start = 0`) with R = 100 mm, no root offset and
/// AR = 4 has S = 2500 mm² = c₀·100 mm·π/4: c₀ = 31.831 mm, and at 60 % span 0.8 c₀ = 25.465 mm.
#[test]
fn planform_chords_match_hand_computed_ones() {
    let rectangle = Design::default()
        .with_overrides(&overrides(&[
            ("wing_length_mm", 110.0.into()),
            ("root_offset_mm", 10.0.into()),
            ("aspect_ratio", 4.84.into()),
            ("tip_taper_start", 1.0.into()),
        ]))
        .expect("valid");
    for x in [0.0, 0.5, 0.99] {
        assert!((rectangle.chord_m(x) - 0.025).abs() < 1e-12, "{x}");
    }
    let ellipse = Design::default()
        .with_overrides(&overrides(&[
            ("wing_length_mm", 100.0.into()),
            ("root_offset_mm", 0.0.into()),
            ("aspect_ratio", 4.0.into()),
            ("tip_taper_start", 0.0.into()),
        ]))
        .expect("valid");
    assert!((ellipse.root_chord_m() - 31.830_988_618e-3).abs() < 1e-12);
    assert!((ellipse.chord_m(0.6) - 25.464_790_895e-3).abs() < 1e-12);
}

/// The 25 mm rectangle's wing mass by hand, per wing: the rod ρπr²·L = 1550·π·0.25e-6·0.1 =
/// 0.121737 g; the film from the rod's surface to the trailing edge, 1400·30e-6·24.5e-3·0.1 =
/// 0.1029 g; the sleeve around the rod, 1400·2π·0.515e-3·30e-6·0.1 = 0.013591 g; in all
/// 0.238227 g. One spanwise vein 1.0 × 0.2 mm adds 1550·2e-7·0.1 = 0.031 g, and the same vein
/// with its own density of 3100 kg/m³ twice that.
#[test]
fn wing_mass_matches_hand_computed_values() {
    let rectangle = |layout: serde_json::Value| {
        Design::default()
            .with_overrides(&overrides(&[
                ("wing_length_mm", 110.0.into()),
                ("root_offset_mm", 10.0.into()),
                ("aspect_ratio", 4.84.into()),
                ("tip_taper_start", 1.0.into()),
                ("vein_layout", layout),
            ]))
            .expect("valid")
    };
    let mass_g = |d: &Design| 1e3 * build(d).expect("model").wing_mass_kg;
    let bare = mass_g(&rectangle("none".into()));
    assert!((bare - 0.238_227_245).abs() < 1e-8, "{bare} g");
    let one_vein = serde_json::json!({"veins": [{"root_chord_fraction": 0.5, "angle_deg": 0.0}]});
    let with_vein = mass_g(&rectangle(one_vein));
    assert!((with_vein - bare - 0.031).abs() < 1e-8, "{with_vein} g");
    let heavy_vein = serde_json::json!({"veins": [
        {"root_chord_fraction": 0.5, "angle_deg": 0.0, "density_kg_m3": 3100.0}
    ]});
    let with_heavy = mass_g(&rectangle(heavy_vein));
    assert!((with_heavy - bare - 0.062).abs() < 1e-8, "{with_heavy} g");
}

/// Each vein's own rectangle and material replace the global ones for that vein only: a vein
/// 2 mm wide and 0.1 mm thick of 140 GPa adds E·w·t = 28 kN of axial stiffness where it crosses,
/// the same as the global 1.0 × 0.2 mm of 70 GPa needs twice the width to reach (hand computed).
#[test]
fn veins_carry_their_own_rectangle_and_material() {
    let layout = serde_json::json!({"veins": [
        {"root_chord_fraction": 0.3, "angle_deg": 0.0},
        {"root_chord_fraction": 0.6, "angle_deg": 0.0, "width_mm": 2.0, "thickness_mm": 0.1,
         "modulus_gpa": 140.0}
    ]});
    let d = Design::default()
        .with_overrides(&overrides(&[("vein_layout", layout)]))
        .expect("valid");
    let bare = Design::default()
        .with_overrides(&overrides(&[("vein_layout", "none".into())]))
        .expect("valid");
    let added =
        wing_section_properties(&d, 0.5, 1.0).ea - wing_section_properties(&bare, 0.5, 1.0).ea;
    let expected = 70e9 * 1e-3 * 0.2e-3 + 140e9 * 2e-3 * 0.1e-3;
    assert!((added - expected).abs() < 1e-9 * expected, "{added} N");
    let err = Design::default()
        .with_overrides(&overrides(&[(
            "vein_layout",
            serde_json::json!({"veins": [{"root_chord_fraction": 0.3, "angle_deg": 0.0, "thickness_mm": -1.0}]}),
        )]))
        .expect_err("negative thickness");
    assert!(
        err.to_string()
            .starts_with("vein_layout.veins[0].thickness_mm = -1"),
        "{err}"
    );
}

/// `planform_hold = "area"` keeps the area through an aspect-ratio change: at the seed's
/// S = 120²/4.12 = 3495.146 mm², AR = 6 gives R = √(6·3495.146) = 144.813 mm (hand computed) and
/// the chord integrated over the span gives S back (midpoint sum, 1e-6). Without the hold, the
/// length stays and the area falls to 2400 mm². The area is refused without the hold and
/// required with it.
#[test]
fn planform_hold_keeps_the_length_or_the_area() {
    let held = Design::default()
        .with_overrides(&overrides(&[
            ("planform_hold", "area".into()),
            ("wing_area_mm2", 3_495.145_631.into()),
            ("aspect_ratio", 6.0.into()),
        ]))
        .expect("valid");
    assert!((held.wing_length() - 144.813_237_6).abs() < 1e-6);
    let span = held.span_m();
    let n = 20_000;
    let area_mm2: f64 = (0..n)
        .map(|i| held.chord_m((i as f64 + 0.5) / n as f64) * span / n as f64)
        .sum::<f64>()
        * 1e6;
    assert!(
        (area_mm2 - 3_495.145_631).abs() < 1e-6 * 3495.0,
        "{area_mm2}"
    );
    let kept_length = Design::default()
        .with_overrides(&overrides(&[("aspect_ratio", 6.0.into())]))
        .expect("valid");
    assert!((kept_length.wing_area() - 2400.0).abs() < 1e-9);
    assert_eq!(kept_length.wing_length(), 120.0);
    for (pairs, expected) in [
        (
            vec![("wing_area_mm2", 3000.0.into())],
            "wing_area_mm2 = 3000: must be unset unless planform_hold = \"area\"",
        ),
        (
            vec![("planform_hold", "area".into())],
            "wing_area_mm2 = unset: must be one wing's area",
        ),
    ] {
        let err = Design::default()
            .with_overrides(&overrides(&pairs))
            .expect_err(expected);
        assert!(err.to_string().starts_with(expected), "{err}");
    }
}

/// The rod's mass per wing is ρπr²·span (hand computed, 1e-12), and the seed's veins cross where
/// its preset says.
#[test]
fn rod_mass_and_vein_regions() {
    let d = Design::default();
    let span = d.span_m();
    let vm = build(&d).expect("model");
    let right = &vm.wings[0];
    let rod_mass: f64 = right
        .rod_nodes
        .iter()
        .map(|&i| vm.model.nodes[i].inertia.mass)
        .sum();
    let expected = 1550.0 * std::f64::consts::PI * 0.25e-6 * span;
    assert!(
        (rod_mass - expected).abs() < 1e-12,
        "{rod_mass} vs {expected}"
    );
    // The veins are where the preset says: three in the root third, two in the middle, one outboard.
    let veins_at = |x: f64| {
        let with = wing_section_properties(&d, x, 1.0).ea;
        let bare = wing_section_properties(
            &d.with_overrides(&overrides(&[("vein_layout", "none".into())]))
                .expect("valid"),
            x,
            1.0,
        )
        .ea;
        let one = 70e9 * 1e-3 * 0.2e-3;
        ((with - bare) / one).round() as i64
    };
    let counts: Vec<i64> = [0.15, 0.5, 0.85].iter().map(|&x| veins_at(x)).collect();
    assert_eq!(counts, [3, 2, 1], "veins crossing at 15, 50, 85 % span");
}

/// A uniform flat plate (chord from a to c, thickness t, span L starting s0 from the node along
/// axis 1) has, about the node: m = ρt(c − a)L, first moment m(s0 + L/2, (a + c)/2, 0), and
/// J₁₁ = m(ȳ² + t²/12), J₂₂ = m(s̄² + t²/12), J₃₃ = m(s̄² + ȳ²), J₁₂ = −m(s0 + L/2)(a + c)/2,
/// with s̄² = s0² + s0L + L²/3 and ȳ² = (a² + ac + c²)/3 (hand integrated). The midpoint rule of
/// `span_inertia` with n samples is exact for the constant and linear terms and gives
/// s̄² − h²/12 (h = L/n) for the quadratic one, so with that term the comparison is exact up to
/// rounding: tolerance 1e-12 relative.
#[test]
fn span_inertia_of_a_uniform_plate() {
    let (a, c, t, rho, s0, l) = (1e-3, 0.03, 30e-6, 1400.0, 0.009, 0.111);
    let props = SectionProperties::of(
        &[Strip {
            y_m: 0.5 * (a + c),
            z_m: 0.0,
            width_m: c - a,
            thickness_m: t,
            material: Material {
                modulus_pa: 4e9,
                shear_modulus_pa: 1.5e9,
                density_kg_m3: rho,
            },
        }],
        None,
    );
    let got = span_inertia(
        &Matrix3::identity(),
        Vector3::new(s0, 0.0, 0.0),
        l,
        1000,
        &|_| props.inertia_per_length(),
    );
    let m = rho * t * (c - a) * l;
    let h = l / 1000.0;
    let s2 = s0 * s0 + s0 * l + l * l / 3.0 - h * h / 12.0;
    let y2 = (a * a + a * c + c * c) / 3.0;
    let expected = NodeInertia {
        mass: m,
        first_moment: Vector3::new(s0 + 0.5 * l, 0.5 * (a + c), 0.0) * m,
        inertia: Matrix3::new(
            m * (y2 + t * t / 12.0),
            -m * (s0 + 0.5 * l) * 0.5 * (a + c),
            0.0,
            -m * (s0 + 0.5 * l) * 0.5 * (a + c),
            m * (s2 + t * t / 12.0),
            0.0,
            0.0,
            0.0,
            m * (s2 + y2),
        ),
    };
    assert!((got.mass - m).abs() < 1e-12 * m);
    assert!(
        (got.first_moment - expected.first_moment).norm() < 1e-12 * expected.first_moment.norm()
    );
    let scale = expected.inertia.norm();
    assert!(
        (got.inertia - expected.inertia).norm() < 1e-12 * scale,
        "{} vs {}",
        got.inertia,
        expected.inertia
    );
}

/// Sum of the nodes' inertias about `at` (global axes, reference configuration).
fn inertia_about(model: &Model, nodes: &[usize], at: Vector3<f64>) -> NodeInertia {
    let mut out = NodeInertia::default();
    for &i in nodes {
        let node = &model.nodes[i];
        let r = node.orientation.to_rotation_matrix().into_inner();
        out.add(&node.inertia.moved(&r, node.position - at));
    }
    out
}

/// Global positions of a surface's air stations at rest.
fn station_points(model: &Model, surface: &LiftingSurface) -> Vec<Vector3<f64>> {
    let state = State::reference(model);
    surface
        .spec
        .stations
        .iter()
        .map(|st| {
            let [a, b] = st.nodes;
            let reference = state.position[a] * (1.0 - st.xi) + state.position[b] * st.xi;
            // Untwisted straight beams: every node has the root's frame at rest.
            let frame = state.rotation[a].to_rotation_matrix().into_inner();
            reference + frame * st.offset
        })
        .collect()
}

/// The rigid wing is the flexible one with rigid bodies for its beams: per wing one main-wing body
/// on the root attachment and the rod in the hub (36 DOF in all). Its air stations sit where the
/// flexible wing's do (exact geometry, 1e-12 m). Its mass, first moment and inertia tensor about
/// the root, integrated from the sections, are what the flexible wing's lumped nodes converge to:
/// within 3 % at 12 elements and 0.3 % at 48, closer at 48 than at 12. The left wing is the right
/// one's mirror image, P J P with P = diag(1, −1, 1) (exact up to rounding, 1e-12 relative).
#[test]
fn rigid_wing_is_rigid_bodies_with_the_flexible_wings_geometry_and_mass() {
    let rigid = build(&Design {
        rigid_wing: true,
        ..Design::default()
    })
    .expect("rigid model");
    assert_eq!(rigid.model.nodes.len(), 6);
    assert!(rigid.model.beams.is_empty());
    let flexible = |elements: usize| {
        build(&Design {
            elements,
            ..Design::default()
        })
        .expect("flexible model")
    };
    let flex12 = flexible(12);
    for (sr, sf) in rigid.surfaces.iter().zip(&flex12.surfaces) {
        let (pr, pf) = (
            station_points(&rigid.model, sr),
            station_points(&flex12.model, sf),
        );
        assert_eq!(pr.len(), pf.len());
        for (a, b) in pr.iter().zip(&pf) {
            assert!((a - b).norm() < 1e-12, "{a} vs {b}");
        }
        for (a, b) in sr.spec.stations.iter().zip(&sf.spec.stations) {
            assert_eq!((a.chord_axis, a.normal_axis), (b.chord_axis, b.normal_axis));
        }
    }
    let flex48 = flexible(48);
    let mut about_root = Vec::new();
    for side in 0..2 {
        let w = &rigid.wings[side];
        assert!(w.rod_nodes.is_empty());
        let root = rigid.model.nodes[w.wing_nodes[0]].position;
        let exact = inertia_about(&rigid.model, &w.wing_nodes, root);
        let errors: Vec<[f64; 3]> = [&flex12, &flex48]
            .into_iter()
            .map(|f| {
                let lumped = inertia_about(&f.model, &f.wings[side].wing_nodes, root);
                [
                    (lumped.mass / exact.mass - 1.0).abs(),
                    (lumped.first_moment - exact.first_moment).norm() / exact.first_moment.norm(),
                    (lumped.inertia - exact.inertia).norm() / exact.inertia.norm(),
                ]
            })
            .collect();
        for k in 0..3 {
            assert!(errors[0][k] < 3e-2 && errors[1][k] < 3e-3, "{errors:?}");
            assert!(errors[1][k] < errors[0][k], "{errors:?}");
        }
        about_root.push(exact);
    }
    let p = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    let (right, left) = (&about_root[0], &about_root[1]);
    assert!((left.mass - right.mass).abs() < 1e-12 * right.mass);
    assert!(
        (left.first_moment - p * right.first_moment).norm() < 1e-12 * right.first_moment.norm()
    );
    assert!((left.inertia - p * right.inertia * p).norm() < 1e-12 * right.inertia.norm());
}

/// A symmetric design at zero control input: both wings mirror each other, so the mean roll and
/// yaw moments vanish up to the Newton tolerance (1e-6 of the peak pitch moment), and the run
/// produces lift. With the finite-element sections the left wing's stiffness is the mirror image
/// of the right's, whose couplings of extension with flap bending and of chordwise shear with
/// twist change sign under the mirror: a sign wrong there makes the wings differ, and the moments
/// with them.
#[test]
fn symmetric_hover_has_no_roll_or_yaw() {
    for section_model in [SectionModel::Thin, SectionModel::Fe] {
        let d = Design {
            section_model,
            ..coarse()
        };
        let result = simulate(&d, &mut |_| true, &|| false).expect("run");
        let s = &result.summary;
        let scale = s.peak_moment_nmm.pitch;
        assert!(scale > 0.0);
        assert!(
            s.mean_moment_nmm.roll.abs() < 1e-6 * scale,
            "{section_model:?}: {s:?}"
        );
        assert!(
            s.mean_moment_nmm.yaw.abs() < 1e-6 * scale,
            "{section_model:?}: {s:?}"
        );
        assert!(s.mean_thrust_gf > 1.0, "{s:?}");
        assert_eq!(result.diagnostics.steps, 400);
    }
}

/// With `section_model = "fe"` each main-wing element carries the finite-element stiffness of
/// its midpoint's section, analysed here directly on each wing's own side, each entry to 1e-4 of
/// its diagonal's geometric mean. On the left wing that checks the builder's mirror of the right
/// wing's sections against the left wing's own mesh (a reference); on the right it is a plumbing
/// check. The seed and a design without veins, whose untapered sections repeat and are reused.
/// The rod, every node's mass and the trapeze term are the thin model's.
///
/// The design's stiffness scales (b bending, t twist) change how stiff a section is, not its
/// geometry: the scaled stiffness's shear centre is the unscaled one's, its extension and
/// bending compliances are 1/b of the unscaled ones and its twist compliance 1/t (a consistency
/// check of the scale rule, against the compliance, which the builder does not form).
#[test]
fn fe_sections_give_the_main_wing_its_stiffness_and_keep_the_mass() {
    let seed = Design {
        elements: 6,
        ..Design::default()
    };
    let veinless = Design {
        vein_layout: VeinLayout::Preset("none".into()),
        ..seed.clone()
    };
    for base in [seed, veinless] {
        let thin = build(&base).expect("thin model");
        let fe_design = Design {
            section_model: SectionModel::Fe,
            ..base.clone()
        };
        let fe = build(&fe_design).expect("fe model");
        let scaled = build(&Design {
            bending_stiffness_scale: 2.0,
            twist_stiffness_scale: 3.0,
            ..fe_design.clone()
        })
        .expect("scaled fe model");
        for (a, z) in thin.model.nodes.iter().zip(&fe.model.nodes) {
            assert_eq!(a.inertia, z.inertia);
        }
        for (side, name) in [(1.0, "right"), (-1.0, "left")] {
            let beam = |m: &Model, part: &str| {
                m.beams
                    .iter()
                    .find(|b| b.name == format!("{name} {part}"))
                    .expect("beam")
                    .elements
                    .clone()
            };
            for &e in &beam(&fe.model, "rod") {
                assert_eq!(fe.model.elements[e], thin.model.elements[e]);
            }
            for (i, &e) in beam(&fe.model, "wing").iter().enumerate() {
                let section = fe_wing_section(&base, (i as f64 + 0.5) / 6.0, side);
                let (mesh, materials) = wing_mesh(&section).expect("mesh");
                let direct = analyse(&mesh, &materials, faer::Par::Seq).expect("analysis");
                let k = direct.stiffness;
                let built = &fe.model.elements[e];
                check_fe_element(&built.stiffness, &k, &format!("{name} wing element {i}"));
                assert_eq!(built.wagner, thin.model.elements[e].wagner);
                if !section.veins.is_empty() {
                    let coupling =
                        |r: usize, c: usize| k[(r, c)].abs() / (k[(r, r)] * k[(c, c)]).sqrt();
                    // The couplings the mirror turns over are there, so a wrong sign in it fails
                    // the left wing.
                    assert!(coupling(0, 4) > 1e-3 && coupling(1, 3) > 1e-3, "{k}");
                    // The shear centre lies behind the rod, so the normal shear couples to the
                    // twist, and the scales have an offset to keep.
                    assert!(coupling(2, 3) > 1e-2, "{k}");
                    assert!(direct.shear_centre_m[0].abs() > 1e-3);
                }
                check_scales(
                    &built.stiffness,
                    &scaled.model.elements[e].stiffness,
                    (2.0, 3.0),
                    &format!("{name} wing element {i}"),
                );
            }
        }
    }
}

/// The builder's element stiffness against a direct analysis, entry by entry over the diagonal's
/// geometric mean. The left wing's mesh is not the right's mirror image to the last element (a
/// rectangle splits along the diagonal its node order gives), which moves the shear and twist
/// block, nearly singular, by 1.4e-5.
fn check_fe_element(built: &nalgebra::Matrix6<f64>, k: &nalgebra::Matrix6<f64>, what: &str) {
    let normal = |m: &nalgebra::Matrix6<f64>| {
        nalgebra::Matrix6::from_fn(|r, c| m[(r, c)] / (k[(r, r)] * k[(c, c)]).sqrt())
    };
    let error = (normal(built) - normal(k)).abs().max();
    assert!(error < 1e-4, "{what}: {error:e}");
}

/// The scaled stiffness's compliance against the unscaled one's: the shear centre (as the section
/// analysis defines it) kept to 1e-9 m, the extension and
/// bending block (rows 1, 5, 6) divided by b and the twist compliance by t, to 1e-9.
fn check_scales(
    unscaled: &nalgebra::Matrix6<f64>,
    scaled: &nalgebra::Matrix6<f64>,
    (b, t): (f64, f64),
    what: &str,
) {
    let f = unscaled.try_inverse().expect("positive definite");
    let g = scaled.try_inverse().expect("positive definite");
    let (before, after) = (shear_centre_m(&f), shear_centre_m(&g));
    for axis in 0..2 {
        assert!(
            (after[axis] - before[axis]).abs() < 1e-9,
            "{what}: shear centre {before:?} became {after:?}"
        );
    }
    for (r, c, factor) in [
        (0, 0, b),
        (4, 4, b),
        (5, 5, b),
        (0, 4, b),
        (0, 5, b),
        (3, 3, t),
    ] {
        let size = (f[(r, r)] * f[(c, c)]).sqrt();
        assert!(
            (g[(r, c)] * factor - f[(r, c)]).abs() < 1e-9 * size,
            "{what}: compliance ({r}, {c}): {} against {}",
            g[(r, c)] * factor,
            f[(r, c)]
        );
    }
}

#[test]
fn simulate_command_prints_the_documented_json() {
    let out = Command::new(env!("CARGO_BIN_EXE_flapsweep"))
        .args([
            "simulate",
            &seed_path(),
            "--json",
            "--quiet",
            "--set",
            "elements=4",
            "--set",
            "aero_stations=12",
            "--set",
            "max_cycles=2",
            "--set",
            "min_cycles=2",
        ])
        .output()
        .expect("run flapsweep");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let summary = &json["summary"];
    for key in [
        "mean_thrust_gf",
        "power_mw",
        "tip_displacement_mm",
        "pitch_amplitude_deg",
    ] {
        assert!(summary[key].is_number(), "{key}: {summary}");
    }
    for axis in ["roll", "pitch", "yaw"] {
        assert!(summary["mean_moment_nmm"][axis].is_number(), "{axis}");
    }
    let bad = Command::new(env!("CARGO_BIN_EXE_flapsweep"))
        .args(["simulate", &seed_path(), "--set", "frequency_hz=-1"])
        .output()
        .expect("run flapsweep");
    assert!(!bad.status.success());
    let message = String::from_utf8_lossy(&bad.stderr);
    assert!(message.contains("frequency_hz = -1"), "{message}");
}

/// The work bound counts the fe sections once per run: the seed's twelve add 0.571 G
/// instructions to a bound of 4000 steps of 11.85 M (docs/performance.md), 1.2046e-2 seed
/// points by hand; the rigid wing has no sections to analyse (a consistency check of the bound's
/// arithmetic against the measured figures it rests on).
#[test]
fn the_work_bound_counts_the_fe_sections() {
    let seed = Design::default();
    assert!((seed.work_relative_to_seed() - 1.0).abs() < 1e-12);
    let fe = Design {
        section_model: SectionModel::Fe,
        ..seed.clone()
    };
    assert!((fe.work_relative_to_seed() - 1.012046).abs() < 1e-6);
    let rigid = Design {
        rigid_wing: true,
        ..fe
    };
    assert!((rigid.work_relative_to_seed() - 1.0).abs() < 1e-12);
}
