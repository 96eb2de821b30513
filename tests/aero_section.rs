//! Verification of the 2D unsteady aerodynamics (Peters inflow + section loads) against
//! Theodorsen's and Wagner's classical solutions and the model's own frequency response.

use std::f64::consts::{PI, TAU};

use flapsweep::aero::coefficients::{CoefficientModel, Dickinson, ThinAirfoil};
use flapsweep::aero::peters::PetersInflow;
use flapsweep::aero::section::{SectionData, WakeForcing};
use flapsweep::aero::simulate::{run, SectionCase, SectionHistory, Signal};

/// Theodorsen's function C(k) = F + iG, from docs/physics.md §4 (Hankel functions, scipy), which agrees
/// with the classical tables (e.g. Bisplinghoff, Ashley & Halfman, Aeroelasticity, Table 5-1).
const THEODORSEN: [(f64, f64, f64); 4] = [
    (0.1, 0.8319, -0.1723),
    (0.2, 0.7276, -0.1886),
    (0.5, 0.5979, -0.1507),
    (1.0, 0.5394, -0.1003),
];

fn case(states: usize, k: f64, pitch: Signal, plunge: Signal) -> SectionCase {
    // b = U = ρ = 1, so k = ω and time is in semichord transit times; 30 cycles, 400 steps each.
    let omega = k;
    let period = TAU / omega;
    SectionCase {
        data: SectionData {
            semichord: 1.0,
            air_density: 1.0,
            wake_forcing: WakeForcing::Kinematic,
        },
        freestream: 1.0,
        pivot: 0.0,
        inflow_states: states,
        t_end: 30.0 * period,
        dt: period / 400.0,
        pitch,
        plunge,
        wake_speed_floor: 0.05,
    }
}

fn sinusoid(amplitude: f64, k: f64) -> Signal {
    Signal::Sinusoid {
        amplitude,
        frequency_hz: k / TAU,
        phase_rad: 0.0,
        offset: 0.0,
    }
}

/// Complex amplitude of a periodic signal at ω over the last `cycles` whole cycles (trapezoidal
/// Fourier projection on a uniform grid), relative to e^{iωt}.
fn amplitude(t: &[f64], y: &[f64], omega: f64, cycles: f64) -> (f64, f64) {
    let dt = t[1] - t[0];
    let n = ((cycles * TAU / omega) / dt).round() as usize;
    let start = t.len() - 1 - n;
    let (mut re, mut im) = (0.0, 0.0);
    for i in start..t.len() - 1 {
        // Midpoint rule on each interval.
        let tm = 0.5 * (t[i] + t[i + 1]);
        let ym = 0.5 * (y[i] + y[i + 1]);
        re += ym * (omega * tm).cos() * dt;
        im -= ym * (omega * tm).sin() * dt;
    }
    let scale = 2.0 / (n as f64 * dt);
    (re * scale, im * scale)
}

fn cmul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

fn cabs(a: (f64, f64)) -> f64 {
    a.0.hypot(a.1)
}

fn phase_deg(a: (f64, f64)) -> f64 {
    a.1.atan2(a.0).to_degrees()
}

fn simulate(c: &SectionCase, model: &dyn CoefficientModel) -> SectionHistory {
    run(c, model, &mut |_| {}).expect("section run")
}

/// Harmonic pitch about midchord and harmonic plunge, Peters N = 8: lift amplitude within 2 % and
/// phase within 1° of Theodorsen, L = πρb²(ḧ + Uθ̇ − baθ̈) + 2πρUbC(k)[ḣ + Uθ + b(½ − a)θ̇], at
/// k = 0.1, 0.2, 0.5, 1. Amplitudes 0.5° and 0.005 b keep the nonlinear terms below 1e-4.
#[test]
fn peters_matches_theodorsen_lift() {
    for &(k, f, g) in &THEODORSEN {
        let ck = (f, g);
        // Pitch θ = θ0 e^{ikt} (a = 0): L/θ0 = πik·(1) + 2πC(k)(1 + ½ik) (b = U = ρ = 1, h = 0).
        let theta0 = 0.5f64.to_radians();
        let h = simulate(&case(8, k, sinusoid(theta0, k), Signal::Zero), &ThinAirfoil);
        let got = amplitude(&h.t, &h.lift, k, 10.0);
        // sin(ωt) = Im e^{iωt}: the response to sin is the imaginary part, so compare against
        // θ0·H·(−i) where H is the transfer function.
        let transfer = {
            let circ = cmul((2.0 * PI * ck.0, 2.0 * PI * ck.1), (1.0, 0.5 * k));
            (circ.0, circ.1 + PI * k)
        };
        let exact = cmul((theta0 * transfer.0, theta0 * transfer.1), (0.0, -1.0));
        assert!(
            (cabs(got) / cabs(exact) - 1.0).abs() < 0.02,
            "pitch k={k}: |L| {} vs {}",
            cabs(got),
            cabs(exact)
        );
        assert!(
            (phase_deg(got) - phase_deg(exact)).abs() < 1.0,
            "pitch k={k}: phase {} vs {}",
            phase_deg(got),
            phase_deg(exact)
        );

        // Plunge h = h0 e^{ikt} (down positive): L/h0 = π(−k²) + 2πC(k)(ik).
        let h0 = 0.005;
        let hp = simulate(&case(8, k, Signal::Zero, sinusoid(h0, k)), &ThinAirfoil);
        let got = amplitude(&hp.t, &hp.lift, k, 10.0);
        let transfer = {
            let circ = cmul((2.0 * PI * ck.0, 2.0 * PI * ck.1), (0.0, k));
            (circ.0 - PI * k * k, circ.1)
        };
        let exact = cmul((h0 * transfer.0, h0 * transfer.1), (0.0, -1.0));
        assert!(
            (cabs(got) / cabs(exact) - 1.0).abs() < 0.02,
            "plunge k={k}: |L| {} vs {}",
            cabs(got),
            cabs(exact)
        );
        assert!(
            (phase_deg(got) - phase_deg(exact)).abs() < 1.0,
            "plunge k={k}: phase {} vs {}",
            phase_deg(got),
            phase_deg(exact)
        );
    }
}

/// The time-domain inflow reproduces the state equations' own frequency response
/// λ0/w₃/₄ = ½ik bᵀ(I + ikA)⁻¹c to 1e-3 (harmonic plunge, N = 4, 6, 8, k = 0.1 … 1).
#[test]
fn time_domain_reproduces_state_space_frequency_response() {
    for states in [4, 6, 8] {
        let inflow = PetersInflow::new(states).unwrap();
        for &(k, _, _) in &THEODORSEN {
            let h0 = 0.005;
            let h = simulate(
                &case(states, k, Signal::Zero, sinusoid(h0, k)),
                &ThinAirfoil,
            );
            let lam = amplitude(&h.t, &h.lambda0, k, 10.0);
            // w₃/₄ = ḣ = h0 k cos(kt): complex amplitude (h0 k, 0).
            let ratio = (lam.0 / (h0 * k), lam.1 / (h0 * k));
            let exact = inflow.frequency_response(k);
            let err = ((ratio.0 - exact.0).powi(2) + (ratio.1 - exact.1).powi(2)).sqrt();
            assert!(err < 1e-3, "N={states} k={k}: {ratio:?} vs {exact:?}");
        }
    }
}

/// The error of 1 − λ0/w against Theodorsen's C(k) shrinks as N grows from 2 to 8 (largest error
/// over k = 0.1 … 1), and at N = 8 it is below 1.5 % of |C|.
#[test]
fn error_against_theodorsen_shrinks_with_states() {
    let worst = |n: usize| {
        let p = PetersInflow::new(n).unwrap();
        THEODORSEN
            .iter()
            .map(|&(k, f, g)| {
                let (re, im) = p.frequency_response(k);
                ((1.0 - re - f).powi(2) + (-im - g).powi(2)).sqrt() / f.hypot(g)
            })
            .fold(0.0, f64::max)
    };
    let errors: Vec<f64> = [2, 4, 6, 8].iter().map(|&n| worst(n)).collect();
    for w in errors.windows(2) {
        assert!(w[1] < w[0], "errors {errors:?}");
    }
    assert!(errors[3] < 0.015, "{errors:?}");
}

/// Indicial response: a plunge ramp ḣ = const is a step in angle of attack without pitch rate. The
/// circulatory lift over its final value follows Wagner's function, here R. T. Jones' (1938)
/// approximation φ(s) = 1 − 0.165 e^{−0.0455 s} − 0.335 e^{−0.3 s} (s = Ut/b), itself within about
/// 0.5 % of the exact function. Tolerance 0.02 (absolute in φ) for s in [1, 30] with N = 8; φ(0⁺) is
/// ½ bᵀA⁻¹c ≈ 0.5 (exactly Wagner's ½ as N → ∞).
#[test]
fn step_response_follows_wagner() {
    let rate = 1e-3;
    let c = SectionCase {
        t_end: 40.0,
        dt: 0.01,
        ..case(8, 0.1, Signal::Zero, Signal::Ramp { rate, start_s: 0.0 })
    };
    let h = simulate(&c, &ThinAirfoil);
    let steady = 2.0 * PI * rate; // 2πρUb·w with w = ḣ
    for (t, l) in h.t.iter().zip(&h.lift) {
        if *t < 1.0 || *t > 30.0 {
            continue;
        }
        let jones = 1.0 - 0.165 * (-0.0455 * t).exp() - 0.335 * (-0.3 * t).exp();
        assert!(
            (l / steady - jones).abs() < 0.02,
            "s = {t}: {} vs {jones}",
            l / steady
        );
    }
    let first = h.lift[1] / steady;
    assert!((first - 0.5).abs() < 0.01, "φ(0⁺) = {first}");
}

/// The steady limit equals the coefficient model exactly: a section held at a fixed angle in a
/// steady stream (λ → 0) gives lift ½ρU²c C_L(α) and drag ½ρU²c C_D(α), to 1e-9 relative once the
/// inflow transient has decayed. Checked for the Dickinson fits at 30° and the thin airfoil at 4°.
#[test]
fn steady_limit_equals_coefficient_model() {
    let models: [(&dyn CoefficientModel, f64); 2] = [(&Dickinson, 30.0), (&ThinAirfoil, 4.0)];
    for (model, deg) in models {
        let alpha = f64::to_radians(deg);
        let c = SectionCase {
            t_end: 400.0,
            dt: 0.05,
            ..case(
                6,
                0.1,
                Signal::Step {
                    amplitude: alpha,
                    at_s: 0.0,
                    rise_s: 2.0,
                },
                Signal::Zero,
            )
        };
        let h = simulate(&c, model);
        let coefficients = model.coefficients(alpha);
        let q = 0.5 * 1.0 * 1.0 * 2.0; // ½ρU²c
        let lift = *h.lift.last().unwrap();
        let drag = *h.drag.last().unwrap();
        assert!(
            (lift - q * coefficients.lift).abs() < 1e-9 * q * coefficients.lift.abs(),
            "{model:?}: lift {lift} vs {}",
            q * coefficients.lift
        );
        assert!(
            (drag - q * coefficients.drag).abs() < 1e-9 * q * (1.0 + coefficients.drag.abs()),
            "{model:?}: drag {drag} vs {}",
            q * coefficients.drag
        );
        assert!(h.lambda0.last().unwrap().abs() < 1e-10);
    }
}

/// Wagner's function in Jones' approximation, W(s) = 1 − 0.165e^(−0.0455s) − 0.335e^(−0.3s).
fn jones(s: f64) -> f64 {
    1.0 - 0.165 * (-0.0455 * s).exp() - 0.335 * (-0.3 * s).exp()
}

/// The circulation forcing against Duhamel superposition on the static lift curve (the
/// state-space model of Taha, Hajj & Beran 2014). A plunge started at a constant rate ḣ is a step
/// in angle, α = atan(ḣ/U), with the relative speed V = √(U² + ḣ²) convecting the wake, s = Vt/b.
/// After it, Duhamel's circulatory lift is W(s)·½ρV²c·C_L(α) and its circulation deficit
/// (1 − W(s))·Γ_qs. Both models shed a wake for the bound circulation of the static curve, so
/// where both apply they must agree on it:
/// - Dickinson's curve at 45°: Peters' induced inflow, which stands for that deficit, is
///   λ0 = (1 − W(s))·w_f with w_f = V·C_L(45°)/(2π), to 0.02 of w_f for s in [1, 30] (N = 8; the
///   tolerance of `step_response_follows_wagner`);
/// - the thin airfoil at 3°, where the static curve's slope is 2π and the lift follows from the
///   circulation alone: lift = W(s)·½ρV²c·C_L(3°) to 0.02 of the static lift.
///
/// Beyond the inflow the two models part: Duhamel takes 2πλ0/V off C_L, the section here takes
/// off about C_L′(α)·λ0/V by evaluating the curve at the effective angle; docs/aero.md gives the
/// difference at flapping angles.
#[test]
fn circulation_forcing_follows_duhamel_superposition() {
    let plunge_at = |deg: f64| {
        let rate = f64::to_radians(deg).tan();
        let c = SectionCase {
            data: SectionData {
                semichord: 1.0,
                air_density: 1.0,
                wake_forcing: WakeForcing::Circulation,
            },
            t_end: 30.0,
            dt: 0.01,
            ..case(8, 0.1, Signal::Zero, Signal::Ramp { rate, start_s: 0.0 })
        };
        ((1.0 + rate * rate).sqrt(), c)
    };
    let (speed, c) = plunge_at(45.0);
    let h = simulate(&c, &Dickinson);
    let w_f = speed * Dickinson.coefficients(45f64.to_radians()).lift / (2.0 * PI);
    for (t, l0) in h.t.iter().zip(&h.lambda0) {
        let s = speed * t;
        if (1.0..=30.0).contains(&s) {
            let expected = 1.0 - jones(s);
            assert!(
                (l0 / w_f - expected).abs() < 0.02,
                "Dickinson 45°, s = {s}: λ0/w_f = {} vs 1 − W = {expected}",
                l0 / w_f
            );
        }
    }
    let (speed, c) = plunge_at(3.0);
    let h = simulate(&c, &ThinAirfoil);
    // ½ρV²c with ρ = 1, c = 2b = 2.
    let steady = speed * speed * ThinAirfoil.coefficients(3f64.to_radians()).lift;
    for (t, lift) in h.t.iter().zip(&h.lift) {
        let s = speed * t;
        if (1.0..=30.0).contains(&s) {
            assert!(
                (lift / steady - jones(s)).abs() < 0.02,
                "thin airfoil 3°, s = {s}: {} vs W = {}",
                lift / steady,
                jones(s)
            );
        }
    }
}
