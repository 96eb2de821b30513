//! A cantilever built in code, without a deck (`cargo run --example cantilever`): a 1 m beam
//! clamped at one end, a small tip force, and the static deflection against Euler–Bernoulli's
//! P L³/(3 E I). The two-node element's constant curvature puts n elements' tip at (1 − 1/(4n²)).

use flapsweep::prelude::*;
use flapsweep::solver::functions::TimeFunction;
use flapsweep::solver::model::{BeamSpec, Endpoint, Joint, JointKind, PointLoad};
use flapsweep::solver::model::{ReferenceLine, Section};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

fn main() -> Result<(), SolveError> {
    let (length_m, ei_nm2, force_n, elements) = (1.0, 1.0e3, 1.0, 8);
    // EA, GA₂, GA₃, GJ, EI₂, EI₃; the shear stiffness high so that bending dominates.
    let stiffness = Matrix6::from_diagonal(&Vector6::new(1e7, 1e9, 1e9, 5e2, ei_nm2, ei_nm2));
    let mass = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, 1e-4, 5e-5, 5e-5));
    let (damping_s, wagner) = (Vector6::zeros(), None);
    let mut model = Model::default();
    let beam = model.add_beam(&BeamSpec {
        name: "cantilever".into(),
        line: ReferenceLine::Polyline(vec![Vector3::zeros(), Vector3::x() * length_m]),
        elements,
        section_axis2: Some(Vector3::y()),
        twist_rad: Vec::new(),
        section: Section {
            stiffness,
            mass,
            damping_s,
            wagner,
        },
        graded_sections: Vec::new(),
        stations: Vec::new(),
    })?;
    let (root, tip) = (model.beams[beam].nodes[0], model.nodes.len() - 1);
    model.joints.push(Joint {
        name: "clamp".into(),
        kind: JointKind::Clamp,
        a: Endpoint::Ground,
        b: Endpoint::Node(root),
        point: Vector3::zeros(),
        frame: Matrix3::identity(),
    });
    model.point_loads.push(PointLoad {
        node: tip,
        force: Vector3::z() * force_n,
        moment: Vector3::zeros(),
        follower: false,
        time: TimeFunction::Constant,
    });
    let mut system = System::new(model, Vec::new());
    let mut state = State::reference(&system.model);
    let settings = StaticSettings::default();
    solve_static(&mut system, &mut state, &settings, |_, _, _| {})?;
    let closed_form = force_n * length_m.powi(3) / (3.0 * ei_nm2);
    let meshed = closed_form * (1.0 - 0.25 / (elements * elements) as f64);
    println!("tip deflection {:.6e} m", state.position[tip].z);
    println!("P L³/(3EI) = {closed_form:.6e} m; × (1 − 1/4n²) = {meshed:.6e} m");
    Ok(())
}
