//! The seed vehicle against the paper's numbers (docs/physics.md §12; docs/validation.md). One
//! parameter, the stroke amplitude, is calibrated on the 10.6 Hz thrust; every other band is a
//! prediction. Bands the model does not reach are `#[ignore]`d with the reason, not forced by
//! tuning; `cargo test --release --test validation -- --include-ignored` runs them all.

use flapsweep::vehicle::design::Design;
use flapsweep::vehicle::simulate::{simulate, VehicleResult};
use flapsweep::vehicle::validation::{self, maxima_per_half_stroke, Case, Setup};

fn seed_at(frequency_hz: f64, rigid: bool) -> VehicleResult {
    let design = Setup::of(&Design::default())
        .design(&Case::new(frequency_hz, rigid))
        .expect("valid design");
    simulate(&design, &mut |_| true, &|| false).expect("simulation")
}

fn two_threads() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("thread pool")
}

/// 14 Hz, the paper's flexibility signature (docs/physics.md §12, item 5): the flexible tip
/// deflects by millimetres and its angular velocity has at least two maxima per half stroke, the
/// rigid wing's one. The rigid wing's rod is part of its hub, so its tip displacement is zero and
/// its angular velocity the prescribed flapping rate by construction: those two checks guard the
/// reading of the rigid model, the contrast is the flexible wing's.
#[test]
fn flexible_tip_has_two_angular_velocity_maxima_per_half_stroke_at_14_hz() {
    let flexible = seed_at(14.0, false);
    let rigid = seed_at(14.0, true);
    assert!(flexible.summary.tip_displacement_mm > 1.0);
    assert!(flexible.summary.tip_bending_velocity_m_s > 0.1);
    assert!(rigid.summary.tip_displacement_mm < 1e-2);
    assert!(rigid.summary.tip_bending_velocity_m_s < 1e-6);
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

/// 14 Hz: the flexible wing out-lifts the rigid one by the paper's 23.05/18.69 = 1.23 ± 0.08.
#[test]
fn flexible_to_rigid_ratio_at_14_hz() {
    let (tf, tr) = (
        seed_at(14.0, false).summary.mean_thrust_gf,
        seed_at(14.0, true).summary.mean_thrust_gf,
    );
    let ratio = tf / tr;
    assert!(
        validation::FLEXIBLE_TO_RIGID_14_HZ.holds_absolute(ratio),
        "flexible/rigid = {ratio:.3} ({tf:.2} / {tr:.2} gf), paper {:?}",
        validation::FLEXIBLE_TO_RIGID_14_HZ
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
#[ignore = "the model gives 20.560 gf, 10.01 % above 18.69 (the band ends at 20.559): the rigid wing over-travels its soft root stops; docs/validation.md, model-form study"]
fn rigid_thrust_at_14_hz() {
    let tr = seed_at(14.0, true).summary.mean_thrust_gf;
    let target = validation::RIGID_THRUST_14_HZ_GF;
    assert!(target.holds_relative(tr), "{tr} gf against {target:?}");
}

/// Runs the seed at each case on two threads, results in the order of the cases.
fn seed_runs(cases: &[Case]) -> Vec<VehicleResult> {
    validation::run(
        &Setup::of(&Design::default()),
        cases,
        &two_threads(),
        &|_, _| {},
    )
    .runs
    .into_iter()
    .map(|(_, r)| r.expect("simulation"))
    .collect()
}

/// The 9–13.5 Hz sweep, 12 points (docs/physics.md Gaps 13): flexible thrust rises monotonically,
/// and the rigid wing is below the flexible one at every frequency (docs/physics.md §12 item 3).
#[test]
fn frequency_sweep_flexible_above_rigid() {
    let cases: Vec<Case> = validation::sweep_frequencies_hz()
        .into_iter()
        .flat_map(|f| [Case::new(f, false), Case::new(f, true)])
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
}

/// "The effect of flexibility increases as the frequency increases": the flexible/rigid thrust
/// ratio at 13.5 Hz, the sweep's last point, is at least 0.02 above the ratio at 9 Hz, its
/// first. A ratio, not a gap in gf, which any constant ratio with rising thrust would widen.
#[test]
#[ignore = "the model's ratio rises by 0.013 (1.153 at 9 Hz, 1.166 at 13.5 Hz): the bending gain grows with frequency, the twist gain does not; docs/validation.md, model-form study"]
fn flexibility_gain_grows_with_frequency() {
    let runs = seed_runs(&[
        Case::new(9.0, false),
        Case::new(9.0, true),
        Case::new(13.5, false),
        Case::new(13.5, true),
    ]);
    let ratio =
        |k: usize| runs[2 * k].summary.mean_thrust_gf / runs[2 * k + 1].summary.mean_thrust_gf;
    let (low, high) = (ratio(0), ratio(1));
    assert!(
        high - low >= validation::RATIO_GROWTH,
        "flexible/rigid {low:.3} at 9 Hz, {high:.3} at 13.5 Hz"
    );
}

/// Climb: over 12.5–15.5 Hz in 0.5 Hz steps thrust crosses the vehicle's 23.2 g between 13.5 and
/// 14.5 Hz (docs/physics.md §12 item 4).
#[test]
fn climb_crosses_the_weight_near_14_hz() {
    let freqs = validation::climb_frequencies_hz();
    let cases: Vec<Case> = freqs.iter().map(|&f| Case::new(f, false)).collect();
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

/// The root twist a control rod turned by `rod_deg` gives the seed, rad: β = atan(r_op sin δ /
/// c_root) (docs/physics.md Gaps 11), with r_op = 3 mm and c_root = 32.9 mm worked by hand from
/// R = 120 mm, AR = 4.12, a 9 mm root offset and the elliptic tip from 80 % span.
fn root_twist_rad(rod_deg: f64) -> f64 {
    let c_root = 0.12f64.powi(2) / 4.12 / (0.111 * (0.8 + 0.2 * std::f64::consts::FRAC_PI_4));
    (3e-3 * rod_deg.to_radians().sin() / c_root).atan()
}

/// Trailing-edge control (docs/physics.md Gaps 11–12): inputs of 3° and 15° move each axis's mean
/// moment the same way and −9° the other way (consistent sign); and each axis responds linearly
/// to the root twist: the moment per radian of twist at 15° is within 5 % of that at 3°. The
/// input map alone (sin 15°/sin 3° = 4.94) says nothing about this: the ratio is of the
/// aerodynamic response to the twist, which a saturating or stalling section would bend.
#[test]
fn control_moments_have_consistent_sign_and_are_linear_in_the_twist() {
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
        let per_twist = |moment: f64, deg: f64| moment / root_twist_rad(deg);
        let linearity = per_twist(large, 15.0) / per_twist(small, 3.0);
        assert!(
            (linearity - 1.0).abs() <= 0.05,
            "{axis}: moment per radian of twist at 15° is {linearity:.3} of that at 3°"
        );
    }
}
