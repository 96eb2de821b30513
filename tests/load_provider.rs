//! The interface through which state-dependent loads (the aerodynamics) enter the Newton iteration:
//! loads and their Jacobians are evaluated at every iteration from the current state.

mod common;

use nalgebra::{Matrix6, Vector6};

use flapsweep::run::run_deck;
use flapsweep::solver::system::{AppliedLoads, LoadJacobian, LoadProvider, State};

/// A linear spring and dashpot from the tip node to its reference position: F = −k (x − x₀) − c ẋ.
struct TipSpring {
    node: usize,
    reference: nalgebra::Vector3<f64>,
    stiffness: f64,
    damping: f64,
    evaluations: std::sync::Arc<std::sync::atomic::AtomicUsize>,
}

impl LoadProvider for TipSpring {
    fn couplings(&self) -> Vec<(usize, usize)> {
        vec![(self.node, self.node)]
    }

    fn evaluate(&mut self, _time: f64, state: &State, _rate: f64, out: &mut AppliedLoads) {
        self.evaluations
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let x = state.position[self.node] - self.reference;
        let v = state.velocity[self.node];
        let f = -self.stiffness * x - self.damping * nalgebra::Vector3::new(v[0], v[1], v[2]);
        out.force[self.node] += Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0);
        let mut dq = Matrix6::zeros();
        let mut dv = Matrix6::zeros();
        for i in 0..3 {
            dq[(i, i)] = -self.stiffness;
            dv[(i, i)] = -self.damping;
        }
        out.jacobian.push(LoadJacobian {
            row: self.node,
            col: self.node,
            dq,
            dv,
            da: Matrix6::zeros(),
        });
    }
}

/// Static: a cantilever (EI = 1, L = 1) with a tip spring k under a small tip force P deflects by
/// P/(k + 3EI/L³) (linear beam theory, shear correction 3EI/(GA L²) = 7.5e-4 included); the
/// consistent Jacobian makes Newton converge in at most 3 iterations per step.
#[test]
fn provider_spring_static_deflection() {
    let mut d = common::deck("cantilever-step.toml");
    d.analysis = flapsweep::deck::Deck::parse("[analysis]\ntype = \"static\"\n")
        .unwrap()
        .analysis;
    d.beams[0].elements = 64;
    d.loads[0].force = Some([0.0, 1e-4, 0.0]);
    d.loads[0].time = None;
    let md = common::build(&d);
    let tip = md.probes["tip"];
    let evaluations = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let spring = TipSpring {
        node: tip,
        reference: md.model.nodes[tip].position,
        stiffness: 5.0,
        damping: 0.0,
        evaluations: evaluations.clone(),
    };
    let out = run_deck(&md, vec![Box::new(spring)], &mut |_| {}).expect("static run");
    let deflection = out.probes["tip"].displacement[0][1];
    // Timoshenko cantilever compliance L³/3EI + L/GA (GA = 4e3).
    let beam_stiffness = 1.0 / (1.0 / 3.0 + 1.0 / 4e3);
    let exact = 1e-4 / (5.0 + beam_stiffness);
    assert!(
        (deflection - exact).abs() < 1e-3 * exact,
        "{deflection} vs {exact}"
    );
    assert!(
        out.diagnostics.newton_iterations <= 3,
        "{:?}",
        out.diagnostics
    );
    assert!(evaluations.load(std::sync::atomic::Ordering::Relaxed) >= 1);
}

/// Dynamic: a dashpot at the tip removes energy, so after the suddenly applied force the tip
/// settles to its static deflection (within 2 %) instead of oscillating about it undamped.
#[test]
fn provider_damper_settles_dynamics() {
    let mut d = common::deck("cantilever-step.toml");
    d.loads[0].force = Some([0.0, 1e-3, 0.0]);
    let flapsweep::deck::AnalysisDeck::Dynamic(a) = &mut d.analysis else {
        panic!("dynamic deck")
    };
    a.t_end = Some(6.0);
    a.dt = Some(2e-3);
    let md = common::build(&d);
    let tip = md.probes["tip"];
    let damper = TipSpring {
        node: tip,
        reference: md.model.nodes[tip].position,
        stiffness: 0.0,
        damping: 2.0,
        evaluations: Default::default(),
    };
    let out = run_deck(&md, vec![Box::new(damper)], &mut |_| {}).expect("dynamic run");
    let y = out.probes["tip"].displacement.last().expect("steps")[1];
    let static_deflection = 1e-3 / (1.0 / (1.0 / 3.0 + 1.0 / 4e3));
    assert!(
        (y - static_deflection).abs() < 0.02 * static_deflection,
        "{y} vs {static_deflection}"
    );
}
