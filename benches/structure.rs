//! Structural-solver benchmarks: one dynamic step of a tip-loaded cantilever at 8, 32 and 128
//! elements (54, 198 and 774 DOF), its parts (assembly, factorisation), and the static roll-up.
//! docs/performance.md records the figures; run with `cargo bench --bench structure`.
// criterion_main! defines a public `main` that cannot carry a doc comment.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

use flapsweep::deck::{Analysis, Deck};
use flapsweep::solver::analysis::{solve_static, DynamicSettings, Integrator, StaticSettings};
use flapsweep::solver::beam;
use flapsweep::solver::sparse::SparseLu;
use flapsweep::solver::system::{Coefficients, State, System};

const CANTILEVER: &str = include_str!("../configs/decks/cantilever-step.toml");
const ROLLUP: &str = include_str!("../configs/decks/rollup.toml");

fn cantilever(elements: usize) -> (System, State, DynamicSettings) {
    let mut deck = Deck::parse(CANTILEVER).expect("cantilever deck");
    deck.beams[0].elements = elements;
    let md = deck.build().expect("valid deck");
    let Analysis::Dynamic { mut settings, .. } = md.analysis else {
        panic!("dynamic deck expected")
    };
    settings.rho_inf = 0.8;
    let system = System::new(md.model, Vec::new());
    let state = State::reference(&system.model);
    (system, state, settings)
}

fn dynamic_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("dynamic_step");
    for elements in [8usize, 32, 128] {
        let (mut system, mut state, settings) = cantilever(elements);
        let mut integrator =
            Integrator::new(&mut system, &mut state, &settings).expect("initial state");
        // Leave the start-up transient so steps take their usual number of iterations.
        for _ in 0..50 {
            integrator.step(&mut system, &mut state).expect("step");
        }
        group.bench_with_input(
            BenchmarkId::from_parameter(6 * (elements + 1)),
            &elements,
            |b, _| b.iter(|| black_box(integrator.step(&mut system, &mut state).expect("step"))),
        );
    }
    group.finish();
}

fn step_parts(c: &mut Criterion) {
    let (mut system, state, _) = cantilever(8);
    let tangents = vec![nalgebra::Matrix3::identity(); system.node_count()];
    let coeffs = Coefficients {
        row_scale: 1e-6,
        mass: 1e6,
        damping: 1e3,
        stiffness: 1.0,
        rotation_tangent: Some(&tangents),
        time: 0.1,
        load_factor: 1.0,
        inertia: true,
        first_order_rate: 0.0,
    };
    c.bench_function("assemble_residual_and_matrix/54", |b| {
        b.iter(|| system.assemble(black_box(&state), &coeffs, true))
    });
    c.bench_function("assemble_residual_only/54", |b| {
        b.iter(|| system.assemble(black_box(&state), &coeffs, false))
    });
    let element = system.model.elements[3].clone();
    let z = nalgebra::Vector6::zeros();
    let (xa, xb) = (
        state.position[3],
        state.position[4] + nalgebra::Vector3::new(0.0, 0.01, 0.0),
    );
    let (ra, rb) = (state.rotation[3], state.rotation[4]);
    c.bench_function("beam_element_forces_and_tangent", |b| {
        b.iter(|| {
            black_box(beam::evaluate(
                &element,
                &beam::NodeView {
                    x: &xa,
                    r: &ra,
                    v: &z,
                },
                &beam::NodeView {
                    x: &xb,
                    r: &rb,
                    v: &z,
                },
                true,
            ))
        })
    });
    system.assemble(&state, &coeffs, true);
    let mut lu = SparseLu::new(&system.pattern);
    c.bench_function("sparse_lu_factor/54", |b| {
        b.iter(|| lu.factor(black_box(&system.values)).expect("regular"))
    });
    let mut rhs = system.residual.clone();
    c.bench_function("sparse_lu_solve/54", |b| {
        b.iter(|| lu.solve(black_box(&mut rhs)))
    });
}

fn static_rollup(c: &mut Criterion) {
    let md = Deck::parse(ROLLUP)
        .expect("roll-up deck")
        .build()
        .expect("valid deck");
    let Analysis::Static(settings) = md.analysis else {
        panic!("static deck expected")
    };
    let settings: StaticSettings = settings;
    c.bench_function("static_rollup_full_circle/66", |b| {
        b.iter(|| {
            let mut system = System::new(md.model.clone(), Vec::new());
            let mut state = State::reference(&system.model);
            black_box(
                solve_static(&mut system, &mut state, &settings, |_, _, _| {}).expect("roll-up"),
            )
        })
    });
}

criterion_group!(benches, dynamic_step, step_parts, static_rollup);
criterion_main!(benches);
