//! The seed vehicle (configs/vehicles/seed.toml): one time step two cycles into the run, the parts
//! of a step (structure assembly, both lifting surfaces, the sparse LU), and a whole design point
//! to periodic steady state. docs/performance.md records the figures and the split; run with
//! `cargo bench --bench vehicle`.
// criterion_main! defines a public `main` that cannot carry a doc comment.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};

use flapsweep::solver::analysis::Integrator;
use flapsweep::solver::sparse::SparseLu;
use flapsweep::solver::system::{AppliedLoads, Coefficients, LoadProvider, State, System};
use flapsweep::vehicle::builder::build;
use flapsweep::vehicle::design::Design;
use flapsweep::vehicle::simulate::{dynamic_settings, simulate, system_of};

fn step_and_parts(c: &mut Criterion) {
    let design = Design::default();
    let mut vm = build(&design).expect("seed model");
    let mut system = system_of(&mut vm);
    let mut state = State::reference(&system.model);
    let settings = dynamic_settings(&design);
    let mut integrator = Integrator::new(&mut system, &mut state, &settings).expect("start");
    // Two cycles in: past the fade-in, wings bent and pitching.
    for _ in 0..2 * design.steps_per_cycle {
        integrator.step(&mut system, &mut state).expect("step");
    }
    let time = integrator.time();
    {
        let mut group = c.benchmark_group("vehicle_step");
        group.sample_size(30);
        group.bench_function("seed", |b| {
            b.iter(|| black_box(integrator.step(&mut system, &mut state).expect("step")))
        });
        group.finish();
    }
    let tangents = vec![nalgebra::Matrix3::identity(); system.node_count()];
    let coeffs = Coefficients {
        row_scale: 1e-6,
        mass: 1.0 / (0.25 * design.time_step_s() * design.time_step_s()),
        damping: 1.0 / (0.5 * design.time_step_s()),
        stiffness: 1.0,
        rotation_tangent: Some(&tangents),
        time,
        load_factor: 1.0,
        inertia: true,
        first_order_rate: 1.0 / design.time_step_s(),
    };
    let mut structure = System::new(vm.model.clone(), Vec::new());
    c.bench_function("vehicle_parts/structure_assemble_matrix", |b| {
        b.iter(|| structure.assemble(black_box(&state), &coeffs, true))
    });
    c.bench_function("vehicle_parts/structure_assemble_residual", |b| {
        b.iter(|| structure.assemble(black_box(&state), &coeffs, false))
    });
    let mut surfaces = build(&design).expect("seed model").surfaces;
    for s in surfaces.iter_mut() {
        s.initialize(time, &state);
    }
    let mut out = AppliedLoads {
        force: vec![nalgebra::Vector6::zeros(); vm.model.nodes.len()],
        jacobian: Vec::new(),
        want_jacobian: true,
    };
    c.bench_function("vehicle_parts/surfaces_evaluate_with_jacobian", |b| {
        b.iter(|| {
            out.jacobian.clear();
            for s in surfaces.iter_mut() {
                s.evaluate(time, &state, coeffs.first_order_rate, &mut out);
            }
            black_box(out.jacobian.len())
        })
    });
    out.want_jacobian = false;
    c.bench_function("vehicle_parts/surfaces_evaluate_residual", |b| {
        b.iter(|| {
            for s in surfaces.iter_mut() {
                s.evaluate(time, &state, coeffs.first_order_rate, &mut out);
            }
            black_box(out.force[0])
        })
    });
    system.assemble(&state, &coeffs, true);
    let mut lu = SparseLu::new(&system.pattern);
    c.bench_function("vehicle_parts/sparse_lu_factor", |b| {
        b.iter(|| lu.factor(black_box(&system.values)).expect("regular"))
    });
    let mut rhs = system.residual.clone();
    c.bench_function("vehicle_parts/sparse_lu_solve", |b| {
        b.iter(|| lu.solve(black_box(&mut rhs)))
    });
}

fn design_point(c: &mut Criterion) {
    let design = Design::default();
    let mut group = c.benchmark_group("vehicle_design_point");
    group.sample_size(10);
    group.bench_function("seed_10_6_hz", |b| {
        b.iter(|| black_box(simulate(&design, &mut |_| true, &|| false).expect("run")))
    });
    group.finish();
}

criterion_group!(benches, step_and_parts, design_point);
criterion_main!(benches);
