//! Aerodynamics benchmarks: the 2D section load model, one evaluation of a 125-station lifting
//! surface, and one time step of the flapping wing (configs/decks/flapping-wing.toml) with and
//! without its lifting surface. docs/performance.md records the figures; run with
//! `cargo bench --bench aero`.
// criterion_main! defines a public `main` that cannot carry a doc comment.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};

use flapsweep::aero::coefficients::Dickinson;
use flapsweep::aero::peters::PetersInflow;
use flapsweep::aero::section::{loads, SectionData, SectionMotion, WakeForcing};
use flapsweep::aero::surface::LiftingSurface;
use flapsweep::deck::{Analysis, Deck, ModelDeck};
use flapsweep::solver::analysis::Integrator;
use flapsweep::solver::system::{AppliedLoads, LoadProvider, State, System};

const WING: &str = include_str!("../configs/decks/flapping-wing.toml");

fn wing() -> ModelDeck {
    Deck::parse(WING)
        .expect("wing deck")
        .build()
        .expect("valid deck")
}

fn surface(md: &ModelDeck) -> LiftingSurface {
    let s = &md.surfaces[0];
    LiftingSurface::new(
        s.spec.clone(),
        md.air.clone(),
        s.coefficients.build("wing").expect("model"),
    )
    .expect("surface")
}

fn section(c: &mut Criterion) {
    let inflow = PetersInflow::new(6).expect("states");
    let data = SectionData {
        semichord: 0.0145,
        air_density: 1.225,
        wake_forcing: WakeForcing::Circulation,
    };
    let m = SectionMotion {
        u0: 5.0,
        w_qc: 3.0,
        rate: 20.0,
        w0_dot: 100.0,
        rate_dot: 1000.0,
    };
    let induced = 0.01;
    c.bench_function("section_loads_with_derivatives", |b| {
        b.iter(|| black_box(loads(&data, &inflow, &Dickinson, black_box(&m), induced)))
    });
}

fn flapping_step(c: &mut Criterion) {
    let md = wing();
    let Analysis::Dynamic { settings, .. } = md.analysis else {
        panic!("dynamic deck expected")
    };
    let mut group = c.benchmark_group("flapping_wing_step");
    for (name, with_aero) in [("structure_only", false), ("with_125_stations", true)] {
        let providers: Vec<Box<dyn LoadProvider>> = if with_aero {
            vec![Box::new(surface(&md))]
        } else {
            Vec::new()
        };
        let mut system = System::new(md.model.clone(), providers);
        let mut state = State::reference(&system.model);
        let mut integrator =
            Integrator::new(&mut system, &mut state, &settings).expect("initial state");
        // Into the stroke, past the ramp's start, so steps are representative.
        for _ in 0..300 {
            integrator.step(&mut system, &mut state).expect("step");
        }
        group.bench_function(name, |b| {
            b.iter(|| black_box(integrator.step(&mut system, &mut state).expect("step")))
        });
    }
    group.finish();
}

/// Evaluations at a state of the flapping wing 300 steps into its run (mid-stroke of the fade-in,
/// wing bent and twisted, every station moving).
fn surface_evaluation(c: &mut Criterion) {
    let md = wing();
    let Analysis::Dynamic { settings, .. } = md.analysis else {
        panic!("dynamic deck expected")
    };
    let mut system = System::new(md.model.clone(), vec![Box::new(surface(&md))]);
    let mut state = State::reference(&system.model);
    let mut integrator =
        Integrator::new(&mut system, &mut state, &settings).expect("initial state");
    for _ in 0..300 {
        integrator.step(&mut system, &mut state).expect("step");
    }
    let time = integrator.time();
    let mut s = surface(&md);
    s.initialize(time, &state);
    let rate = settings.dt.recip();
    let mut out = AppliedLoads {
        force: vec![nalgebra::Vector6::zeros(); md.model.nodes.len()],
        jacobian: Vec::new(),
        want_jacobian: true,
    };
    c.bench_function("surface_evaluate_125_stations", |b| {
        b.iter(|| {
            out.jacobian.clear();
            s.evaluate(time, &state, rate, &mut out);
            black_box(out.jacobian.len())
        })
    });
    out.want_jacobian = false;
    c.bench_function("surface_residual_125_stations", |b| {
        b.iter(|| {
            s.evaluate(time, &state, rate, &mut out);
            black_box(out.force[0])
        })
    });
}

criterion_group!(benches, section, surface_evaluation, flapping_step);
criterion_main!(benches);
