//! The seed vehicle against the paper's numbers (docs/physics.md §12; docs/validation.md). One
//! parameter, the stroke amplitude, is calibrated on the 10.6 Hz thrust; every other band is a
//! prediction. Bands the model does not reach are `#[ignore]`d with the reason, as the issue asks,
//! not forced by tuning.

use flapsweep::vehicle::design::Design;
use flapsweep::vehicle::simulate::{simulate, VehicleResult};
use flapsweep::vehicle::validation::{self, Case};

fn seed_at(frequency_hz: f64, rigid: bool) -> VehicleResult {
    let case = Case {
        frequency_hz,
        rigid,
    };
    let design = case.design(&Design::default()).expect("valid design");
    simulate(&design, &mut |_| true, &|| false).expect("simulation")
}

fn two_threads() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("thread pool")
}

/// Maxima of |ω_tip| above 20 % of the cycle's peak in each half stroke of the last cycle (half
/// strokes split where the stroke angle turns).
fn maxima_per_half_stroke(r: &VehicleResult) -> Vec<usize> {
    let n = r.design.steps_per_cycle;
    let h = &r.history;
    let len = h.t_s.len();
    let stroke = &h.stroke_deg[len - n..];
    let w: Vec<f64> = h.tip_angular_velocity_rad_s[len - n..]
        .iter()
        .map(|v| v.abs())
        .collect();
    let peak = w.iter().fold(0.0f64, |m, v| m.max(*v));
    let mut counts = Vec::new();
    let mut current = 0;
    for i in 1..n - 1 {
        let turning = (stroke[i] - stroke[i - 1]) * (stroke[i + 1] - stroke[i]) < 0.0;
        if turning {
            counts.push(current);
            current = 0;
        }
        if w[i] > w[i - 1] && w[i] >= w[i + 1] && w[i] > 0.2 * peak {
            current += 1;
        }
    }
    counts
}

/// 14 Hz: the flexible wing out-lifts the rigid one by the paper's 23.05/18.69 = 1.23 ± 0.08; the
/// flexible tip deflects by millimetres while the rigid one stays within 1e-2 mm of rigid flapping;
/// the flexible tip's angular velocity has at least two maxima per half stroke, the rigid wing's
/// one (docs/physics.md §12, items 2 and 5). The rigid wing's rod is part of its hub, so its tip
/// displacement is zero and its angular velocity the prescribed flapping rate by construction:
/// those two checks guard the reading of the rigid model, the contrast is the flexible wing's.
#[test]
fn flexible_and_rigid_wings_at_14_hz() {
    let flexible = seed_at(14.0, false);
    let rigid = seed_at(14.0, true);
    let (tf, tr) = (
        flexible.summary.mean_thrust_gf,
        rigid.summary.mean_thrust_gf,
    );
    assert!(tr < tf, "rigid {tr} gf must be below flexible {tf} gf");
    let ratio = tf / tr;
    assert!(
        validation::FLEXIBLE_TO_RIGID_14_HZ.holds_absolute(ratio),
        "flexible/rigid = {ratio:.3} ({tf:.2} / {tr:.2} gf), paper {:?}",
        validation::FLEXIBLE_TO_RIGID_14_HZ
    );
    assert!(flexible.summary.tip_displacement_mm > 1.0);
    assert!(rigid.summary.tip_displacement_mm < 1e-2);
    let flexible_maxima = maxima_per_half_stroke(&flexible);
    let rigid_maxima = maxima_per_half_stroke(&rigid);
    assert!(
        flexible_maxima.iter().all(|&c| c >= 2),
        "flexible: {flexible_maxima:?}"
    );
    assert!(
        rigid_maxima.iter().all(|&c| c <= 1),
        "rigid: {rigid_maxima:?}"
    );
}

/// 10.6 Hz flexible: 12.5 gf ± 5 % (the paper's computation; 12.8 gf measured).
#[test]
fn hover_thrust_at_10_6_hz() {
    let t = seed_at(10.6, false).summary.mean_thrust_gf;
    let target = validation::FLEXIBLE_THRUST_10_6_HZ_GF;
    assert!(target.holds_relative(t), "{t} gf against {target:?}");
}

/// 14 Hz flexible: 23.05 gf ± 10 % (the paper's computation).
#[test]
fn flexible_thrust_at_14_hz() {
    let tf = seed_at(14.0, false).summary.mean_thrust_gf;
    let target = validation::FLEXIBLE_THRUST_14_HZ_GF;
    assert!(target.holds_relative(tf), "{tf} gf against {target:?}");
}

/// 14 Hz rigid: 18.69 gf ± 10 % (the paper's computation).
#[test]
#[ignore = "the model gives 20.62 gf, 10.3 % above 18.69 (20.64 gf when run to six cycles; converged in steps, stations and inflow states): docs/validation.md"]
fn rigid_thrust_at_14_hz() {
    let tr = seed_at(14.0, true).summary.mean_thrust_gf;
    let target = validation::RIGID_THRUST_14_HZ_GF;
    assert!(target.holds_relative(tr), "{tr} gf against {target:?}");
}

/// Runs the seed at each case on two threads, results in the order of the cases.
fn seed_runs(cases: &[Case]) -> Vec<VehicleResult> {
    validation::run(&Design::default(), cases, &two_threads(), &|_, _| {})
        .runs
        .into_iter()
        .map(|(_, r)| r.expect("simulation"))
        .collect()
}

/// The 9–13.5 Hz sweep, 12 points (docs/physics.md Gaps 13): flexible thrust rises monotonically, the
/// rigid wing is below the flexible one at every frequency, and the gap grows with frequency (the
/// last point's gap larger than the first's; docs/physics.md §12 item 3).
#[test]
fn frequency_sweep_flexible_above_rigid() {
    let cases: Vec<Case> = validation::sweep_frequencies_hz()
        .into_iter()
        .flat_map(|frequency_hz| {
            [false, true].map(|rigid| Case {
                frequency_hz,
                rigid,
            })
        })
        .collect();
    let runs = seed_runs(&cases);
    let thrust: Vec<(f64, f64)> = runs
        .chunks(2)
        .map(|p| (p[0].summary.mean_thrust_gf, p[1].summary.mean_thrust_gf))
        .collect();
    for w in thrust.windows(2) {
        assert!(w[1].0 > w[0].0, "flexible thrust must rise: {thrust:?}");
    }
    assert!(
        thrust.iter().all(|(f, r)| r < f),
        "rigid below flexible: {thrust:?}"
    );
    let gap = |i: usize| thrust[i].0 - thrust[i].1;
    assert!(gap(11) > gap(0), "the gap grows: {thrust:?}");
}

/// Climb: over 12.5–15.5 Hz in 0.5 Hz steps thrust crosses the vehicle's 23.2 g between 13.5 and
/// 14.5 Hz (docs/physics.md §12 item 4).
#[test]
fn climb_crosses_the_weight_near_14_hz() {
    let freqs = validation::climb_frequencies_hz();
    let cases: Vec<Case> = freqs
        .iter()
        .map(|&frequency_hz| Case {
            frequency_hz,
            rigid: false,
        })
        .collect();
    let runs = seed_runs(&cases);
    let weight = validation::VEHICLE_MASS_G;
    let crossing = runs
        .windows(2)
        .position(|w| w[0].summary.mean_thrust_gf < weight && w[1].summary.mean_thrust_gf >= weight)
        .map(|i| freqs[i]);
    assert!(
        crossing.is_some_and(|f| {
            (validation::CLIMB_ONSET_HZ - 0.5..validation::CLIMB_ONSET_HZ + 0.5).contains(&f)
        }),
        "crossing after {crossing:?} Hz"
    );
}

/// Mean (roll, pitch, yaw) moments of the seed at 10.6 Hz with one control input set.
fn control_moments(cases: &[(&str, f64)]) -> Vec<[f64; 3]> {
    use rayon::prelude::*;
    two_threads().install(|| {
        cases
            .par_iter()
            .map(|&(field, deg)| {
                let mut o = serde_json::Map::new();
                o.insert(field.into(), deg.into());
                let design = Design::default().with_overrides(&o).expect("valid");
                let m = simulate(&design, &mut |_| true, &|| false)
                    .expect("simulation")
                    .summary
                    .mean_moment_nmm;
                [m.roll, m.pitch, m.yaw]
            })
            .collect()
    })
}

/// Trailing-edge control (docs/physics.md Gaps 11–12): inputs of 3° and 15° move the axis's mean moment
/// the same way and −9° the other way (consistent sign); roll and yaw respond nearly linearly, the
/// 15° change within 20 % of five times the 3° one.
#[test]
fn control_inputs_give_moments_of_consistent_sign() {
    let axes = ["control_roll_deg", "control_pitch_deg", "control_yaw_deg"];
    let mut cases = vec![("control_roll_deg", 0.0)];
    for a in axes {
        cases.extend([(a, 3.0), (a, 15.0), (a, -9.0)]);
    }
    let m = control_moments(&cases);
    let base = m[0];
    for (k, axis) in axes.iter().enumerate() {
        let d = |j: usize| m[1 + 3 * k + j][k] - base[k];
        let (small, large, negative) = (d(0), d(1), d(2));
        assert!(
            small * large > 0.0 && small * negative < 0.0,
            "{axis}: changes {small:.4}, {large:.4}, {negative:.4} N·mm"
        );
        if *axis != "control_pitch_deg" {
            let ratio = large / small;
            assert!((4.0..=6.0).contains(&ratio), "{axis}: 15°/3° = {ratio:.2}");
        }
    }
}

/// The pitch moment's response to the symmetric twist is nearly linear too (issue 4).
#[test]
fn pitch_control_is_nearly_linear() {
    let m = control_moments(&[
        ("control_pitch_deg", 0.0),
        ("control_pitch_deg", 3.0),
        ("control_pitch_deg", 15.0),
    ]);
    let ratio = (m[2][1] - m[0][1]) / (m[1][1] - m[0][1]);
    assert!((4.0..=6.0).contains(&ratio), "15°/3° = {ratio:.2}");
}
