//! Dynamic verification: energy conservation, time-step convergence, and rigid-body cases with
//! exact solutions.

mod common;

use std::f64::consts::PI;

use common::{build, deck};
use flapsweep::deck::Analysis;
use flapsweep::solver::analysis::{solve_dynamic, DynamicSettings};
use flapsweep::solver::system::{State, System};

fn dynamic_settings(name: &str) -> (flapsweep::deck::ModelDeck, DynamicSettings) {
    let md = build(&deck(name));
    let settings = match &md.analysis {
        Analysis::Dynamic { settings, .. } => *settings,
        other => panic!("{name} is not a dynamic deck: {other:?}"),
    };
    (md, settings)
}

/// Undamped free vibration after a suddenly applied constant tip force, ρ∞ = 1: the total energy
/// T + U − F·u_tip (the force is conservative) stays at its initial value 0. Generalized-α with
/// ρ∞ = 1 conserves energy exactly for linear systems and to O(h²) here (large deflection, 0.6 L
/// peak); tolerance 1e-4 of the peak strain energy over two periods, 2000 steps.
#[test]
fn undamped_vibration_conserves_energy() {
    let (md, settings) = dynamic_settings("cantilever-step.toml");
    let probe = md.probes["tip"];
    let force = md.model.point_loads[0].force;
    let x0 = md.model.nodes[probe].position;
    let energy_model = System::new(md.model.clone(), Vec::new());
    let mut system = System::new(md.model.clone(), Vec::new());
    let mut state = State::reference(&system.model);
    let mut energies = Vec::new();
    let mut peak_strain = 0.0f64;
    solve_dynamic(&mut system, &mut state, &settings, |_, _, s| {
        let strain = energy_model.strain_energy(s);
        peak_strain = peak_strain.max(strain);
        let work = force.dot(&(s.position[probe] - x0));
        energies.push(energy_model.kinetic_energy(s) + strain - work);
    })
    .expect("dynamic run");
    let drift = energies.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    assert!(
        peak_strain > 0.1,
        "the beam must deflect substantially (peak strain energy {peak_strain})"
    );
    assert!(
        drift < 1e-4 * peak_strain,
        "energy drift {drift:e} vs peak strain energy {peak_strain}"
    );
}

/// Second-order convergence in the time step: tip displacement at t = 0.5 for h, h/2, h/4 against a
/// run with h/32 (ρ∞ = 0.8), h = 1 ms (ωh ≤ 0.16 for the first axial mode, so all resolved modes
/// are in the asymptotic range); the observed order must lie in [1.8, 2.3].
#[test]
fn time_step_convergence_is_second_order() {
    let (md, base) = dynamic_settings("cantilever-step.toml");
    let probe = md.probes["tip"];
    let tip_at = |dt: f64| -> nalgebra::Vector3<f64> {
        let settings = DynamicSettings {
            t_end: 0.5,
            dt,
            rho_inf: 0.8,
            ..base
        };
        let mut system = System::new(md.model.clone(), Vec::new());
        let mut state = State::reference(&system.model);
        solve_dynamic(&mut system, &mut state, &settings, |_, _, _| {}).expect("dynamic run");
        state.position[probe]
    };
    let reference = tip_at(1e-3 / 32.0);
    let errors: Vec<f64> = [1e-3, 5e-4, 2.5e-4]
        .iter()
        .map(|&h| (tip_at(h) - reference).norm())
        .collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (1.8..2.3).contains(&order),
            "order {order} from errors {errors:?}"
        );
    }
}

/// Large-amplitude pendulum (a rigid body on a revolute joint under gravity) released from rest at
/// θ₀ = 120°: exact period T = 4 √(J_O/(m g d)) K(sin θ₀/2) with K the complete elliptic integral of
/// the first kind (computed by the arithmetic–geometric mean). The period is measured from the
/// zero crossing of the angular velocity at T/2; tolerance 1e-5 relative with h = 1 ms.
#[test]
fn pendulum_period_matches_elliptic_integral() {
    let (md, settings) = dynamic_settings("pendulum.toml");
    let (mass, d, g, theta0): (f64, f64, f64, f64) = (1.0, 1.0, 9.81, 120f64.to_radians());
    let inertia_about_hinge = 0.02 + mass * d * d;
    let k = (theta0 / 2.0).sin();
    let exact = 4.0 * (inertia_about_hinge / (mass * g * d)).sqrt() * elliptic_k(k);
    let (period, state) = pendulum_period(&md.model, &settings);
    assert!(
        (period - exact).abs() < 1e-5 * exact,
        "period {period} vs exact {exact}"
    );
    // The hinge holds: the mass centre stays at d from it.
    assert!((state.position[0].norm() - d).abs() < 1e-10);
}

/// Runs a pendulum deck and returns its period, from the first zero crossing of the angular
/// velocity from negative (swinging down) to positive, at t = T/2, with the final state.
fn pendulum_period(
    model: &flapsweep::solver::model::Model,
    settings: &DynamicSettings,
) -> (f64, State) {
    let mut system = System::new(model.clone(), Vec::new());
    let mut state = State::reference(&system.model);
    let mut history: Vec<(f64, f64)> = Vec::new();
    solve_dynamic(&mut system, &mut state, settings, |t, _, s| {
        history.push((t, s.velocity[0][5]))
    })
    .expect("dynamic run");
    let crossing = history
        .windows(2)
        .find(|w| w[0].0 > 0.1 && w[0].1 < 0.0 && w[1].1 >= 0.0)
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * (-w[0].1) / (w[1].1 - w[0].1))
        .expect("a half period within the run");
    (2.0 * crossing, state)
}

/// K(k) = π / (2 AGM(1, √(1 − k²))).
fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k * k).sqrt());
    for _ in 0..40 {
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        a = an;
        b = bn;
    }
    PI / (2.0 * a)
}

/// A rigid arm driven through a prescribed flapping angle φ(t) (75° amplitude, 10.6 Hz, smooth
/// ramp): the arm follows φ(t) to round-off, the driving torque (the angle multiplier) equals
/// J_O φ̈(t), and the hinge reaction equals m times the mass-centre acceleration
/// d(φ̈ e_t − φ̇² e_r), all exact rigid-body results. Tolerance 2e-3 of the peak torque (gen-α
/// acceleration accuracy at h = T/943).
#[test]
fn prescribed_flapping_torque_and_reaction() {
    let (md, settings) = dynamic_settings("flapping-arm.toml");
    let motion = match &md.model.joints[0].kind {
        flapsweep::solver::model::JointKind::Revolute {
            prescribed: Some(m),
            ..
        } => m.clone(),
        other => panic!("{other:?}"),
    };
    let (mass, d) = (0.1, 0.05);
    let j_o = 8e-5 + mass * d * d;
    let mut system = System::new(md.model.clone(), Vec::new());
    let mut state = State::reference(&system.model);
    let mut worst_angle = 0.0f64;
    let mut worst_torque = 0.0f64;
    let mut worst_force = 0.0f64;
    let mut peak_torque = 0.0f64;
    solve_dynamic(&mut system, &mut state, &settings, |t, _, s| {
        let phi = motion.angle(t);
        let (rate, accel) = motion.rate_and_acceleration(t);
        let angle = 2.0
            * s.rotation[0]
                .quaternion()
                .k
                .atan2(s.rotation[0].quaternion().w);
        worst_angle = worst_angle.max((angle - phi).abs());
        if t < 2.0 * settings.dt {
            return;
        }
        let torque = j_o * accel;
        peak_torque = peak_torque.max(torque.abs());
        worst_torque = worst_torque.max((s.multipliers[5] - torque).abs());
        let (er, et) = (
            nalgebra::Vector3::new(phi.cos(), phi.sin(), 0.0),
            nalgebra::Vector3::new(-phi.sin(), phi.cos(), 0.0),
        );
        let reaction = mass * d * (accel * et - rate * rate * er);
        let multipliers =
            nalgebra::Vector3::new(s.multipliers[0], s.multipliers[1], s.multipliers[2]);
        // Point constraint: x_b + R_b r_b − hinge = 0; its multiplier is the force on the arm's
        // equations, i.e. minus the reaction the hinge applies.
        worst_force = worst_force.max((-multipliers - reaction).norm());
    })
    .expect("dynamic run");
    assert!(worst_angle < 1e-9, "angle error {worst_angle:e}");
    assert!(
        worst_torque < 2e-3 * peak_torque,
        "torque error {worst_torque:e} vs peak {peak_torque}"
    );
    assert!(
        worst_force < 2e-3 * mass * d * peak_torque / j_o,
        "reaction error {worst_force:e}"
    );
}

/// A rigid body on a revolute joint with a torsional spring k, hit by a constant moment M from
/// t = 0: θ(t) = (M/k)(1 − cos ωt) with ω = √(k/J_O) exactly (linear: rotation about a fixed axis).
/// Tolerance 5e-4 of θ_static over three periods: with ρ∞ = 1 the phase error is about (ωh)²/12 per
/// radian, ωh = 0.01.
#[test]
fn sprung_revolute_oscillates_at_sqrt_k_over_j() {
    let (md, settings) = dynamic_settings("torsion-spring.toml");
    let (k, j_o, moment): (f64, f64, f64) = (3.0, 0.03, 0.3);
    let omega: f64 = (k / j_o).sqrt();
    let theta_static = moment / k;
    let mut system = System::new(md.model.clone(), Vec::new());
    let mut state = State::reference(&system.model);
    let mut worst = 0.0f64;
    solve_dynamic(&mut system, &mut state, &settings, |t, _, s| {
        let q = s.rotation[0].quaternion();
        let theta = 2.0 * q.k.atan2(q.w);
        let exact = theta_static * (1.0 - (omega * t).cos());
        worst = worst.max((theta - exact).abs());
    })
    .expect("dynamic run");
    assert!(
        worst < 5e-4 * theta_static,
        "worst angle error {worst:e} (θ_static {theta_static})"
    );
}

/// The same pendulum with the body's node at the hinge instead of its mass centre (so the mass
/// centre offset, first moment and parallel-axis terms carry the dynamics): same exact period.
#[test]
fn pendulum_with_offset_mass_centre() {
    let mut d = deck("pendulum.toml");
    d.bodies[0].reference = Some([0.0, 0.0, 0.0]);
    let md = build(&d);
    let Analysis::Dynamic { settings, .. } = md.analysis else {
        panic!("dynamic deck")
    };
    let inertia_about_hinge = 0.02 + 1.0;
    let exact =
        4.0 * (inertia_about_hinge / 9.81f64).sqrt() * elliptic_k((60f64).to_radians().sin());
    let (period, state) = pendulum_period(&md.model, &settings);
    assert!(
        (period - exact).abs() < 1e-5 * exact,
        "period {period} vs {exact}"
    );
    // The node stays at the hinge.
    assert!(state.position[0].norm() < 1e-10);
}

/// Stiffness-proportional damping μ makes each mode decay with damping ratio ζ = μω/2 (Rayleigh
/// damping C = μK). A small tip force is released at t = 0.5 s and the logarithmic decrement of the
/// tip's free vibration (peaks after t = 2 s, where the first mode dominates) is compared with
/// 2πζ/√(1 − ζ²), ω taken from the measured period. Tolerance 2 % of ζ.
#[test]
fn stiffness_proportional_damping_ratio() {
    let mut d = deck("cantilever-step.toml");
    let mu = 0.02;
    d.beams[0].section.damping = Some(flapsweep::deck::Damping::Uniform(mu));
    d.loads[0].force = Some([0.0, 1e-3, 0.0]);
    d.loads[0].time = Some(flapsweep::deck::TimeDeck::Table {
        points: vec![[0.0, 1.0], [0.5, 1.0], [0.501, 0.0]],
    });
    let flapsweep::deck::AnalysisDeck::Dynamic(a) = &mut d.analysis else {
        panic!("dynamic deck")
    };
    a.t_end = Some(12.0);
    let md = build(&d);
    let Analysis::Dynamic { settings, .. } = md.analysis else {
        panic!("dynamic deck")
    };
    let probe = md.probes["tip"];
    let mut system = System::new(md.model.clone(), Vec::new());
    let mut state = State::reference(&system.model);
    let mut y: Vec<(f64, f64)> = Vec::new();
    solve_dynamic(&mut system, &mut state, &settings, |t, _, s| {
        y.push((t, s.position[probe].y))
    })
    .expect("dynamic run");
    // Peaks by parabolic interpolation of local maxima.
    let peaks: Vec<(f64, f64)> = y
        .windows(3)
        .filter(|w| w[0].0 > 2.0 && w[1].1 > w[0].1 && w[1].1 >= w[2].1 && w[1].1 > 0.0)
        .map(|w| {
            let (a, b, c) = (w[0].1, w[1].1, w[2].1);
            let h = w[1].0 - w[0].0;
            let off = 0.5 * (a - c) / (a - 2.0 * b + c);
            (w[1].0 + off * h, b - 0.25 * (a - c) * off)
        })
        .collect();
    assert!(peaks.len() >= 4, "{peaks:?}");
    let (first, last) = (peaks[0], peaks[peaks.len() - 1]);
    let cycles = (peaks.len() - 1) as f64;
    let period = (last.0 - first.0) / cycles;
    let omega_d = std::f64::consts::TAU / period;
    let decrement = (first.1 / last.1).ln() / cycles;
    let zeta_measured = decrement / (std::f64::consts::TAU.powi(2) + decrement * decrement).sqrt();
    // ω_d = ω√(1 − ζ²) and ζ = μω/2 give ζ from ω_d.
    let zeta_exact = {
        let mut z = 0.5 * mu * omega_d;
        for _ in 0..20 {
            z = 0.5 * mu * omega_d / (1.0 - z * z).sqrt();
        }
        z
    };
    assert!(
        (zeta_measured - zeta_exact).abs() < 0.02 * zeta_exact,
        "ζ {zeta_measured} vs {zeta_exact} (ω_d {omega_d})"
    );
}

/// A beam spun up smoothly to Ω = 10 rad/s about a perpendicular axis through its root (prescribed
/// rate with ramp, hub and beam welded by a rigid joint): once steady, the tip moves on a circle at
/// Ω, and the centrifugal load stretches the beam by u(L) = ρΩ²L³/(3EA) (linear axial theory,
/// strain 3e-3). Structural damping removes the spin-up transient. Tolerance 2 % of the stretch.
#[test]
fn rotating_beam_centrifugal_stretch() {
    let (md, settings) = dynamic_settings("rotating-beam.toml");
    let (tip, hub) = (md.probes["tip"], md.probes["hub"]);
    let mut system = System::new(md.model.clone(), Vec::new());
    let mut state = State::reference(&system.model);
    let mut stretch = Vec::new();
    solve_dynamic(&mut system, &mut state, &settings, |t, _, s| {
        if t > 3.0 {
            stretch.push(s.position[tip].norm() - 1.0);
        }
    })
    .expect("dynamic run");
    let omega = 10.0;
    let exact = omega * omega / (3.0 * 1e4);
    let mean = stretch.iter().sum::<f64>() / stretch.len() as f64;
    assert!(
        (mean - exact).abs() < 0.02 * exact,
        "stretch {mean} vs {exact}"
    );
    // The hub turns at Ω: its angular velocity about z.
    assert!(
        (state.velocity[hub][5] - omega).abs() < 1e-6,
        "{}",
        state.velocity[hub][5]
    );
}

/// Stopping a step on the estimated remaining error (θ/(1 − θ)·|δ|, `NewtonSettings::tolerance`)
/// keeps the answer within the tolerance and saves iterations: the flapping wing with 125 stations
/// (its iterations contract linearly, about 0.1 per chord iteration), 801 steps at tolerance 1e-7
/// against 1e-12. Per-step errors may add up, so the tip position may differ by at most
/// 801 × 1e-7 × 0.1 m (the tolerance is relative to the model size, which the 0.1 m span bounds
/// from below); and five decades of tolerance must cost at least one chord iteration more in every
/// other step, which an estimate that stopped regardless of the tolerance would not.
#[test]
fn estimated_error_stop_keeps_the_tolerance() {
    let text = common::deck_text("flapping-wing.toml");
    let with_tolerance = |tol: f64| {
        let text = text.replace(
            "rho_inf = 0.8",
            &format!("rho_inf = 0.8\ntolerance = {tol}"),
        );
        let deck = flapsweep::deck::Deck::parse(&text).expect("deck with tolerance");
        common::run(&deck)
    };
    let loose = with_tolerance(1e-7);
    let tight = with_tolerance(1e-12);
    let (a, b) = (&loose.probes["tip"].position, &tight.probes["tip"].position);
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let steps = loose.diagnostics.steps;
    assert!(
        worst < steps as f64 * 1e-7 * 0.1,
        "tip position differs by {worst:e} m"
    );
    assert!(
        tight.diagnostics.chord_iterations >= loose.diagnostics.chord_iterations + steps / 2,
        "the tighter tolerance must take more iterations: {:?} vs {:?}",
        tight.diagnostics,
        loose.diagnostics
    );
}
