//! A cantilever built in code, without a deck: a 1 m beam clamped at one end, a small tip force,
//! and the static deflection against Euler–Bernoulli's P L³/(3 E I). The two-node element's
//! constant curvature puts n elements' tip at (1 − 1/(4n²)) of it.
//!
//! Run with `cargo run --release --example cantilever`.

use flapsweep::prelude::*;
use flapsweep::solver::functions::TimeFunction;
use flapsweep::solver::model::{
    BeamSpec, Endpoint, Joint, JointKind, PointLoad, ReferenceLine, Section,
};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

fn main() -> Result<(), SolveError> {
    let (length_m, ei_nm2, force_n) = (1.0, 1.0e3, 1.0);
    // EA, GA₂, GA₃, GJ, EI₂, EI₃; the shear stiffness high so that bending dominates.
    let stiffness = Matrix6::from_diagonal(&Vector6::new(1e7, 1e9, 1e9, 5e2, ei_nm2, ei_nm2));
    let mass = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, 1e-4, 5e-5, 5e-5));
    let section = Section {
        stiffness,
        mass,
        damping_s: Vector6::zeros(),
        wagner: None,
    };
    let mut model = Model::default();
    let beam = model.add_beam(&BeamSpec {
        name: "cantilever".into(),
        line: ReferenceLine::Polyline(vec![Vector3::zeros(), Vector3::x() * length_m]),
        elements: 8, // n
        section_axis2: Some(Vector3::y()),
        twist_rad: Vec::new(),
        section,
        graded_sections: Vec::new(),
        stations: Vec::new(),
    })?;
    let nodes = model.beams[beam].nodes.clone();
    let tip = *nodes.last().expect("a beam has nodes");
    model.joints.push(Joint {
        name: "clamp".into(),
        kind: JointKind::Clamp,
        a: Endpoint::Ground,
        b: Endpoint::Node(nodes[0]),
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
    solve_static(
        &mut system,
        &mut state,
        &StaticSettings::default(),
        |_, _, _| {},
    )?;
    let computed = state.position[tip].z;
    let closed_form = force_n * length_m.powi(3) / (3.0 * ei_nm2);
    let meshed = closed_form * (1.0 - 1.0 / (4.0 * 8.0f64.powi(2)));
    println!("tip deflection {computed:.6e} m; P L³/(3EI) = {closed_form:.6e} m, × (1 − 1/4n²) = {meshed:.6e} m");
    Ok(())
}
