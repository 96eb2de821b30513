//! Aerodynamics on beams: blade-element lifting surfaces coupled to the structure, against closed
//! forms of quasi-steady rotor theory and linear static aeroelasticity.

mod common;

use std::f64::consts::PI;

use common::{build, deck, last};
use flapsweep::aero::surface::LiftingSurface;
use flapsweep::deck::Analysis;
use flapsweep::solver::analysis::solve_dynamic;
use flapsweep::solver::system::{State, System};

/// A rigid wing revolving at Ω = 2π·10 rad/s at a fixed 45° pitch (Dickinson's revolving-wing
/// setting). In steady revolution the 2D inflow vanishes and blade-element theory gives, exactly for
/// a rectangular wing from the axis to R with midpoint strips, lift T = ½ρΩ²c C_L(45°) Σ rᵢ² Δr and
/// drag torque Q = ½ρΩ²c C_D(45°) Σ rᵢ³ Δr. The drive joint's multipliers carry T (vertical force)
/// and Q (the prescribed angle's torque). Tolerance 0.5 % over the last 0.1 s (after a 0.2 s spin-up).
#[test]
fn revolving_wing_matches_quasi_steady_blade_element_theory() {
    let d = deck("revolving-wing.toml");
    let md = build(&d);
    assert_eq!(md.surfaces.len(), 1);
    let Analysis::Dynamic { settings, .. } = md.analysis.clone() else {
        panic!("dynamic deck")
    };
    let s = &md.surfaces[0];
    let surface = LiftingSurface::new(
        s.spec.clone(),
        md.air.clone(),
        s.coefficients.build("wing").expect("model"),
    )
    .expect("surface");
    let mut system = System::new(md.model.clone(), vec![Box::new(surface)]);
    let mut state = State::reference(&system.model);
    let (mut sum_t, mut sum_q, mut count) = (0.0, 0.0, 0.0);
    solve_dynamic(&mut system, &mut state, &settings, |t, _, s| {
        if t > 0.4 {
            sum_t += s.multipliers[2];
            sum_q += s.multipliers[5];
            count += 1.0;
        }
    })
    .expect("dynamic run");
    let (rho, omega, c, r_tip, n): (f64, f64, f64, f64, usize) =
        (1.225, 2.0 * PI * 10.0, 0.02, 0.1, 50);
    let cl = 0.225 + 1.58 * (2.13 * 45.0f64 - 7.2).to_radians().sin();
    let cd = 1.92 - 1.55 * (2.04 * 45.0f64 - 9.82).to_radians().cos();
    let dr = r_tip / n as f64;
    let (s2, s3): (f64, f64) = (0..n)
        .map(|i| (i as f64 + 0.5) * dr)
        .fold((0.0, 0.0), |(a, b), r| (a + r * r * dr, b + r * r * r * dr));
    let thrust = 0.5 * rho * omega * omega * c * cl * s2;
    let torque = 0.5 * rho * omega * omega * c * cd * s3;
    // Mid-span section: lift per span ½ρ(Ωr)²cC_L upward (+z), drag against the motion (−y).
    let (_, k) = md.aero_probes["mid"];
    let r = s.spec.stations[k].s;
    let f = system
        .provider::<LiftingSurface>(0)
        .expect("the surface is provider 0")
        .outputs()[k]
        .force;
    let q = 0.5 * rho * (omega * r).powi(2) * c;
    assert!(
        (f.z - q * cl).abs() < 5e-3 * q * cl,
        "section lift {} vs {}",
        f.z,
        q * cl
    );
    assert!(
        (f.y + q * cd).abs() < 5e-3 * q * cd,
        "section drag {} vs {}",
        f.y,
        -q * cd
    );
    // Whole wing through the drive's multipliers: the hinge carries the thrust (point equation z)
    // and the drag torque (the prescribed angle's equation); their signs follow the equations'
    // orientation, so magnitudes are compared.
    let (t_mean, q_mean) = (sum_t / count, sum_q / count);
    assert!(
        (t_mean.abs() - thrust).abs() < 5e-3 * thrust,
        "thrust {t_mean} vs {thrust}"
    );
    assert!(
        (q_mean.abs() - torque).abs() < 5e-3 * torque,
        "torque {q_mean} vs {torque}"
    );
}

/// A clamped straight wing in a steady stream at a small incidence α0, elastic axis 0.15 c behind
/// the quarter chord: linear static aeroelasticity (e.g. Hodges & Pierce, Introduction to
/// Structural Dynamics and Aeroelasticity, §3.1) gives the twist θ(y) = α0[tan λL sin λy + cos λy − 1]
/// with λ² = q c e a0/GJ, so the tip twist α0(1/cos λL − 1) grows without bound as q approaches the
/// divergence pressure q_D = π²GJ/(4L²c e a0). Checked at q/q_D = 0.3, 0.6 and 0.9 (thin airfoil,
/// a0 = 2π, α0 = 0.1° so that even at 0.9 q_D the section stays within the linear range; flap
/// bending made stiff for the same reason): tip twist within 1.5 %, growing with q.
#[test]
fn static_aeroelastic_twist_and_divergence_trend() {
    let (gj, c, e, l) = (10.0, 0.1, 0.15 * 0.1, 1.0);
    let a0 = 2.0 * PI;
    let q_d = PI * PI * gj / (4.0 * l * l * c * e * a0);
    let alpha0 = 0.1f64.to_radians();
    let mut previous = 0.0;
    for ratio in [0.3, 0.6, 0.9] {
        let q = ratio * q_d;
        let speed = (2.0 * q).sqrt(); // ρ = 1
        let mut d = deck("aeroelastic-wing.toml");
        if let Some(air) = d.air.as_mut() {
            air.velocity = [speed * alpha0.cos(), 0.0, speed * alpha0.sin()];
        }
        d.surfaces[0].wake_speed_floor = Some(0.05 * speed);
        let out = common::run(&d);
        // Twist about the bent span axis: the chord (reference direction +x) tilts its trailing
        // edge down by the twist, whatever the bending slope (a rotation about x).
        let rv = last(&out.probes["tip"].rotation);
        let rel =
            nalgebra::UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(rv[0], rv[1], rv[2]));
        let chord = rel * nalgebra::Vector3::x();
        let twist = -chord.z.asin();
        let lambda = (q * c * e * a0 / gj).sqrt();
        let exact = alpha0 * (1.0 / (lambda * l).cos() - 1.0);
        assert!(
            (twist - exact).abs() < 0.015 * exact,
            "q/q_D = {ratio}: tip twist {twist} vs {exact}"
        );
        assert!(twist > previous);
        previous = twist;
    }
}
