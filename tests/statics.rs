//! Static verification against closed forms and published benchmarks.

mod common;

use std::f64::consts::{PI, TAU};

use common::{deck, last, run};
use flapsweep::deck::AnalysisDeck;

/// A straight cantilever rolled into a full circle by an end moment M = 2π EI/L: every load step
/// lies on the exact arc of radius EI/M (Euler's elastica, constant curvature). Requirement: tip
/// within 1e-6·L with at most 10 elements. Measured: ~1e-14·L (constant curvature is exact on SE(3)).
#[test]
fn rollup_full_circle_is_exact() {
    let d = deck("rollup.toml");
    assert_eq!(d.beams[0].elements, 10);
    let out = run(&d);
    let length = 10.0;
    let tip = &out.probes["tip"];
    assert_eq!(out.steps.len(), 20);
    for (k, f) in out.steps.iter().enumerate() {
        let theta = TAU * f;
        let radius = length / theta;
        let exact = [radius * theta.sin(), radius * (1.0 - theta.cos()), 0.0];
        let x = tip.position[k];
        let err = ((x[0] - exact[0]).powi(2) + (x[1] - exact[1]).powi(2) + x[2].powi(2)).sqrt();
        assert!(
            err < 1e-6 * length,
            "load factor {f}: tip {x:?}, exact {exact:?}, error {err:e}"
        );
        // The tip section turns by θ about z; the reported rotation vector is continuous past π.
        let r = tip.rotation[k];
        assert!(
            (r[2] - theta).abs() < 1e-9 && r[0].abs() < 1e-9 && r[1].abs() < 1e-9,
            "{f}: {r:?}"
        );
    }
    // Closed circle: the tip is back at the clamp, and the mid-span node is at the top.
    let end = last(&tip.position);
    assert!(
        end.iter().map(|v| v * v).sum::<f64>().sqrt() < 1e-6 * length,
        "{end:?}"
    );
    let mid = last(&out.probes["mid"].position);
    assert!(
        (mid[1] - length / PI).abs() < 1e-6 * length && mid[0].abs() < 1e-6 * length,
        "{mid:?}"
    );
}

/// Beyond a full turn: M = 4π EI/L rolls the beam twice around a circle of radius L/(4π); with
/// 10 elements each element turns 72°, still well below the π limit of an element-relative log.
#[test]
fn rollup_two_turns() {
    let mut d = deck("rollup.toml");
    d.loads[0].moment = Some([0.0, 0.0, 2.0 * 62.83185307179586]);
    let AnalysisDeck::Static(a) = &mut d.analysis else {
        panic!("static deck")
    };
    a.load_steps = Some(40);
    let out = run(&d);
    let tip = &out.probes["tip"];
    for (k, f) in out.steps.iter().enumerate() {
        let theta = 2.0 * TAU * f;
        let radius = 10.0 / theta;
        let x = tip.position[k];
        let err = ((x[0] - radius * theta.sin()).powi(2)
            + (x[1] - radius * (1.0 - theta.cos())).powi(2))
        .sqrt();
        assert!(err < 1e-8, "load factor {f}: error {err:e}");
    }
    assert!((last(&tip.rotation)[2] - 2.0 * TAU).abs() < 1e-9);
}

/// BeamDyn's isotropic roll-up regression case (OpenFAST r-test bd_isotropic_rollup): tip moment
/// 4π N·m on the same beam gives θ = 72°, tip at R sin θ = 7.568267 m along the axis and
/// R(1 − cos θ) = 5.498668 m across (R = EI/M = 7.9577 m); BeamDyn with order 15 is 1e-5 m off.
#[test]
fn rollup_beamdyn_case() {
    let mut d = deck("rollup.toml");
    d.loads[0].moment = Some([0.0, 0.0, 4.0 * PI]);
    let out = run(&d);
    let tip = last(&out.probes["tip"].position);
    assert!((tip[0] - 7.56826729).abs() < 1e-6, "{tip:?}");
    assert!((tip[1] - 5.49866805).abs() < 1e-6, "{tip:?}");
}

/// Large deflection of a cantilever under a dead tip force perpendicular to it, against the
/// inextensible elastica θ'' + (PL²/EI) cos θ = 0, θ(0) = 0, θ'(1) = 0, integrated here by shooting
/// with RK4 (10⁴ steps, independent of the finite elements); the PL²/EI = 1 values are also those of
/// Mattiasson (1981), Table 1: tip deflection 0.30172 L, shortening 0.05643 L, rotation 0.46135 rad.
/// The beam is nearly inextensible and unshearable (EA = GA = 1e7·EI/L²); tolerance 2e-4·L with
/// 32 elements.
#[test]
fn cantilever_large_deflection_dead_load() {
    let mut d = deck("cantilever-step.toml");
    d.analysis = flapsweep::deck::Deck::parse("[analysis]\ntype = \"static\"\nload_steps = 10\n")
        .unwrap()
        .analysis;
    d.beams[0].elements = 32;
    let s = &mut d.beams[0].section;
    s.EA = Some(1e7);
    s.GA2 = Some(1e7);
    s.GA3 = Some(1e7);
    for k in [1.0, 3.0, 10.0] {
        d.loads[0].force = Some([0.0, k, 0.0]);
        d.loads[0].time = None;
        let out = run(&d);
        let tip = last(&out.probes["tip"].displacement);
        let rot = last(&out.probes["tip"].rotation)[2];
        let (v, u, theta) = elastica(k);
        assert!(
            (tip[1] - v).abs() < 2e-4,
            "PL²/EI={k}: deflection {} vs {v}",
            tip[1]
        );
        assert!(
            (-tip[0] - u).abs() < 2e-4,
            "PL²/EI={k}: shortening {} vs {u}",
            -tip[0]
        );
        assert!(
            (rot - theta).abs() < 5e-4,
            "PL²/EI={k}: rotation {rot} vs {theta}"
        );
        if k == 1.0 {
            assert!(
                (v - 0.30172).abs() < 2e-5
                    && (u - 0.05643).abs() < 2e-5
                    && (theta - 0.46135).abs() < 2e-5
            );
        }
    }
}

/// Elastica by shooting on the tip angle: returns (deflection, shortening, tip rotation) over L.
fn elastica(load: f64) -> (f64, f64, f64) {
    let integrate = |tip_angle: f64| -> (f64, f64, f64) {
        // Integrate from the tip (s = 1, θ = tip_angle, θ' = 0) to the root; return θ(0), x, y.
        let n = 10_000;
        let h = 1.0 / n as f64;
        let f = |th: f64, w: f64| [w, -load * th.cos(), th.cos(), th.sin()];
        let mut y = [tip_angle, 0.0, 0.0, 0.0];
        for _ in 0..n {
            let step = |y: [f64; 4], k: [f64; 4], c: f64| {
                [
                    y[0] - c * k[0],
                    y[1] - c * k[1],
                    y[2] - c * k[2],
                    y[3] - c * k[3],
                ]
            };
            let k1 = f(y[0], y[1]);
            let y2 = step(y, k1, 0.5 * h);
            let k2 = f(y2[0], y2[1]);
            let y3 = step(y, k2, 0.5 * h);
            let k3 = f(y3[0], y3[1]);
            let y4 = step(y, k3, h);
            let k4 = f(y4[0], y4[1]);
            for i in 0..4 {
                y[i] -= h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        // y[2], y[3]: x and y of the root relative to the tip (negative).
        (y[0], -y[2], -y[3])
    };
    let (mut lo, mut hi) = (0.0, std::f64::consts::FRAC_PI_2);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if integrate(mid).0 > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let theta = 0.5 * (lo + hi);
    let (_, x, y) = integrate(theta);
    (y, 1.0 - x, theta)
}

/// The 45° bend (Bathe & Bolourchi 1979; R = 100, unit square section, E = 1e7) under an
/// out-of-plane dead tip force of 600. Reference: the Reissner rod equations for this continuum
/// problem (n = F, m' = −x' × F, x' = RΓ, R' = RK~ with linear material laws), integrated here by
/// RK4 shooting on the root moment; independent of the finite elements. Converged tip displacement
/// (−23.5606, ∓13.6047, 53.4755): the lateral sign depends on the side the bend curves to. Published
/// 8-element values scatter around it: Bathe & Bolourchi (−23.5, 13.4, 53.4); Kynema's LSFE run
/// (GJ = EI) reports (−23.65, 13.72, 53.58). Tolerances: 0.5 % with 8 elements, 2e-4 relative with 64,
/// and second-order mesh convergence.
#[test]
fn curved_bend_out_of_plane_load() {
    let reference = rod_45_degree_bend();
    let mut errors = Vec::new();
    for n in [8, 16, 32, 64] {
        let mut d = deck("curved-45.toml");
        d.beams[0].elements = n;
        let u = last(&run(&d).probes["tip"].displacement);
        let err = (0..3)
            .map(|i| (u[i] - reference[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let size = reference.iter().map(|v| v * v).sum::<f64>().sqrt();
        if n == 8 {
            for i in 0..3 {
                assert!(
                    (u[i] - reference[i]).abs() < 5e-3 * reference[i].abs(),
                    "8 elements: {u:?} vs {reference:?}"
                );
            }
        }
        if n == 64 {
            assert!(err < 2e-4 * size, "64 elements: {u:?} vs {reference:?}");
        }
        errors.push(err);
    }
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (1.8..2.3).contains(&order),
            "mesh convergence order {order} from errors {errors:?}"
        );
    }
}

/// Tip displacement of the 45° bend from the rod equations (see `curved_bend_out_of_plane_load`).
fn rod_45_degree_bend() -> [f64; 3] {
    use nalgebra::{Matrix3, Vector3};
    let radius = 100.0;
    // Reference frame at the root: e1 = +x (tangent), e2 = +z, e3 = e1 × e2 = −y. With R' = R K~ the
    // tangent changes by e1' = K3 e2 − K2 e3; it turns towards +y = −e3, so K0 = (0, 1/R, 0).
    let r0 = Matrix3::from_columns(&[Vector3::x(), Vector3::z(), -Vector3::y()]);
    let rod = common::Rod {
        length: radius * PI / 4.0,
        root_frame: r0,
        reference_curvature: Vector3::new(0.0, 1.0 / radius, 0.0),
        stiffness: [1e7, 4.166667e6, 4.166667e6, 8.333e5, 833333.333, 833333.333],
    };
    let tip0 = Vector3::new(
        radius * (PI / 4.0).sin(),
        radius * (1.0 - (PI / 4.0).cos()),
        0.0,
    );
    (rod.tip_position(Vector3::new(0.0, 0.0, 600.0)) - tip0).into()
}

/// A pretwisted cantilever (90° of uniform twist over its length, EI2 = 25 EI3) under a tip force
/// across it, large enough to bend it by a third of its length. Reference: the Reissner rod equations
/// with the twisted reference frame (K0 = (τ, 0, 0)) integrated by RK4 shooting. Tolerance 1e-3 of
/// the tip displacement with 32 elements, and second-order mesh convergence.
#[test]
fn twisted_cantilever_large_deflection() {
    use nalgebra::{Matrix3, Vector3};
    let d = deck("twisted-cantilever.toml");
    let section = &d.beams[0].section;
    let rod = common::Rod {
        length: 12.0,
        root_frame: Matrix3::identity(),
        reference_curvature: Vector3::new(PI / 2.0 / 12.0, 0.0, 0.0),
        stiffness: [
            section.EA.unwrap(),
            section.GA2.unwrap(),
            section.GA3.unwrap(),
            section.GJ.unwrap(),
            section.EI2.unwrap(),
            section.EI3.unwrap(),
        ],
    };
    let force = d.loads[0].force.expect("tip force");
    let reference =
        rod.tip_position(Vector3::new(force[0], force[1], force[2])) - Vector3::new(12.0, 0.0, 0.0);
    assert!(
        reference.norm() > 3.0,
        "the case must be nonlinear: {reference:?}"
    );
    let mut errors = Vec::new();
    for n in [8, 16, 32] {
        let mut d = deck("twisted-cantilever.toml");
        d.beams[0].elements = n;
        let u = last(&run(&d).probes["tip"].displacement);
        let err = (Vector3::new(u[0], u[1], u[2]) - reference).norm();
        errors.push(err);
        if n == 32 {
            assert!(err < 1e-3 * reference.norm(), "{u:?} vs {reference:?}");
        }
    }
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((1.8..2.3).contains(&order), "order {order} from {errors:?}");
    }
}

/// Linear checks of lumped loads and masses: a uniform load q gives qL⁴/(8EI) + qL²/(2GA) at the tip
/// and a tip point mass under gravity mgL³/(3EI) + mgL/GA (Timoshenko cantilever); 1e-3 relative with
/// 64 elements (lumping a uniform load on linear elements is exact for the nodal work, so the error
/// is the O(h²) discretisation).
#[test]
fn distributed_load_and_point_mass_under_gravity() {
    let mut d = deck("cantilever-step.toml");
    d.analysis = flapsweep::deck::Deck::parse("[analysis]\ntype = \"static\"\n")
        .unwrap()
        .analysis;
    d.beams[0].elements = 64;
    d.loads.clear();
    let extra = flapsweep::deck::Deck::parse(
        "[analysis]\ntype = \"static\"\n[[distributed_load]]\nbeam = \"beam\"\nforce_per_length = [0.0, 1e-4, 0.0]\n",
    )
    .unwrap();
    d.distributed_loads = extra.distributed_loads;
    let (ei, ga) = (1.0, 4e3);
    let u = last(&run(&d).probes["tip"].displacement)[1];
    let exact = 1e-4 / (8.0 * ei) + 1e-4 / (2.0 * ga);
    assert!(
        (u - exact).abs() < 1e-3 * exact,
        "distributed: {u} vs {exact}"
    );

    let mut d = deck("cantilever-step.toml");
    d.analysis = flapsweep::deck::Deck::parse("[analysis]\ntype = \"static\"\n")
        .unwrap()
        .analysis;
    d.beams[0].elements = 64;
    d.beams[0].section.mass_per_length = Some(0.0);
    d.beams[0].section.inertia = Some([0.0; 3]);
    d.loads.clear();
    d.gravity = [0.0, -9.81, 0.0];
    let extra = flapsweep::deck::Deck::parse(
        "[analysis]\ntype = \"static\"\n[[point_mass]]\nat = \"beam:tip\"\nmass = 1e-5\n",
    )
    .unwrap();
    d.point_masses = extra.point_masses;
    let u = last(&run(&d).probes["tip"].displacement)[1];
    let w = -9.81e-5;
    let exact = w / (3.0 * ei) + w / ga;
    assert!(
        (u - exact).abs() < 1e-3 * exact.abs(),
        "point mass: {u} vs {exact}"
    );
}

/// Automatic cut-back: the full circle in a single load step fails from the straight state and is
/// recovered by halving the increment; the result is the same exact circle.
#[test]
fn static_cut_back_recovers_from_one_load_step() {
    let mut d = deck("rollup.toml");
    let AnalysisDeck::Static(a) = &mut d.analysis else {
        panic!("static deck")
    };
    a.load_steps = Some(1);
    let out = run(&d);
    assert!(
        out.diagnostics.cutbacks > 0,
        "expected cut-backs: {:?}",
        out.diagnostics
    );
    let tip = last(&out.probes["tip"].position);
    assert!(
        tip.iter().map(|v| v * v).sum::<f64>().sqrt() < 1e-6 * 10.0,
        "{tip:?}"
    );
}

/// The uniform twist rate of a 50 mm beam of section `props`, clamped at one end with the other
/// free to shorten, under an end torque about its axis, rad/m. The element strains are exact for
/// uniform twist, so the answer is exact to the Newton tolerance.
fn twist_rate_under_end_torque(
    props: &flapsweep::vehicle::thin_section::SectionProperties,
    torque: f64,
) -> f64 {
    use flapsweep::solver::analysis::{solve_static, NewtonSettings, StaticSettings};
    use flapsweep::solver::functions::TimeFunction;
    use flapsweep::solver::model::{
        BeamSpec, Endpoint, Joint, JointKind, Model, PointLoad, ReferenceLine,
    };
    use flapsweep::solver::system::{State, System};
    use nalgebra::{Matrix3, Vector3};

    let length = 0.05;
    let mut model = Model::default();
    let beam = model
        .add_beam(&BeamSpec {
            graded_sections: Vec::new(),
            name: "strip".into(),
            line: ReferenceLine::Polyline(vec![Vector3::zeros(), Vector3::new(length, 0.0, 0.0)]),
            elements: 4,
            section_axis2: Some(Vector3::y()),
            twist_rad: Vec::new(),
            section: props.to_section(0.0),
            stations: Vec::new(),
        })
        .expect("beam");
    let nodes = model.beams[beam].nodes.clone();
    model.joints.push(Joint {
        name: "clamp".into(),
        kind: JointKind::Clamp,
        a: Endpoint::Ground,
        b: Endpoint::Node(nodes[0]),
        point: Vector3::zeros(),
        frame: Matrix3::identity(),
    });
    let tip = *nodes.last().expect("tip");
    model.point_loads.push(PointLoad {
        node: tip,
        force: Vector3::zeros(),
        moment: Vector3::new(torque, 0.0, 0.0),
        follower: false,
        time: TimeFunction::Constant,
    });
    let mut system = System::new(model, Vec::new());
    let mut state = State::reference(&system.model);
    let settings = StaticSettings {
        load_steps: 10,
        max_cutbacks: 8,
        time: 0.0,
        newton: NewtonSettings {
            max_iterations: 30,
            tolerance: 1e-12,
        },
    };
    solve_static(&mut system, &mut state, &settings, |_, _, _| {}).expect("static solve");
    state.rotation[tip].scaled_axis().x / length
}

/// A 30 mm × 30 µm PET strip (E = 4 GPa, G = 1.45 GPa) with its reference line at `y_m` across
/// its width of `b`: its centre at y_m = 0, its edge (the vehicle's leading-edge hinge) at b/2.
fn pet_strip(y_m: f64, b: f64) -> flapsweep::vehicle::thin_section::SectionProperties {
    use flapsweep::vehicle::thin_section::{Material, SectionProperties, Strip};
    SectionProperties::of(
        &[Strip {
            y_m,
            z_m: 0.0,
            width_m: b,
            thickness_m: 30e-6,
            material: Material {
                modulus_pa: 4e9,
                shear_modulus_pa: 1.45e9,
                density_kg_m3: 1400.0,
            },
        }],
        None,
    )
}

/// Large twist of a free thin strip (the trapeze effect) about its centreline, under an end torque
/// M: the twist rate κ solves M = GJκ + (Etb⁵/360)κ³ (Buckley 1914; GJ = Gbt³/3), to 1e-6. The
/// same torque on the same strip without the trapeze terms twists it at M/GJ, 22 times faster,
/// also to 1e-6: the solver's own linear answer, not a number the test divides out.
#[test]
fn thin_strip_twist_stiffens_cubically() {
    let (b, t, e, g): (f64, f64, f64, f64) = (0.03, 30e-6, 4e9, 1.45e9);
    let gj = g * b * t.powi(3) / 3.0;
    let cubic = e * t * b.powi(5) / 360.0;
    let kappa_target: f64 = 1.0;
    let torque = gj * kappa_target + cubic * kappa_target.powi(3);
    let kappa = twist_rate_under_end_torque(&pet_strip(0.0, b), torque);
    assert!(
        (kappa - kappa_target).abs() < 1e-6 * kappa_target,
        "κ = {kappa} rad/m, expected {kappa_target}"
    );
    let mut linear = pet_strip(0.0, b);
    linear.wagner = Default::default();
    let kappa_linear = twist_rate_under_end_torque(&linear, torque);
    let expected = torque / gj;
    assert!(
        (kappa_linear - expected).abs() < 1e-6 * expected,
        "without the trapeze terms κ = {kappa_linear} rad/m, expected M/GJ = {expected}"
    );
}

/// The vehicle's own configuration: a strip hinged at its edge (the leading-edge rod) with only
/// the quartic trapeze term kept, as `wing_section_properties` keeps it. By hand, a fibre at y
/// from the edge stretches by ½y²κ², so the energy per length is ½Et∫₀ᶜ(½y²κ²)²dy = Etc⁵κ⁴/40
/// and the torque M = GJκ + Etc⁵κ³/10. The solver's twist rate under that torque matches the κ
/// it was made from to 1e-6.
#[test]
fn edge_hinged_strip_with_the_quartic_term_twists_as_etc5_over_10() {
    use flapsweep::solver::model::WagnerTerms;
    let (c, t, e, g): (f64, f64, f64, f64) = (0.03, 30e-6, 4e9, 1.45e9);
    let mut props = pet_strip(0.5 * c, c);
    props.wagner = WagnerTerms {
        d: props.wagner.d,
        ..WagnerTerms::default()
    };
    let gj = g * c * t.powi(3) / 3.0;
    let kappa_target: f64 = 0.5;
    let torque = gj * kappa_target + e * t * c.powi(5) * kappa_target.powi(3) / 10.0;
    let kappa = twist_rate_under_end_torque(&props, torque);
    assert!(
        (kappa - kappa_target).abs() < 1e-6 * kappa_target,
        "κ = {kappa} rad/m, expected {kappa_target}"
    );
}
