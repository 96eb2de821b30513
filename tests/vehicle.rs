//! The vehicle: design validation and overrides, the model builder against hand-computed masses,
//! symmetry of the hover simulation, and the `simulate` command.

use std::process::Command;

use flapsweep::vehicle::builder::{build, wing_section_properties};
use flapsweep::vehicle::design::Design;
use flapsweep::vehicle::simulate::simulate;
use flapsweep::vehicle::VehicleError;

fn seed_path() -> String {
    format!("{}/configs/vehicles/seed.toml", env!("CARGO_MANIFEST_DIR"))
}

fn overrides(pairs: &[(&str, serde_json::Value)]) -> serde_json::Map<String, serde_json::Value> {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect()
}

/// A coarse but complete design for quick runs: 6 elements, 24 stations, 200 steps per cycle.
fn coarse() -> Design {
    Design::default()
        .with_overrides(&overrides(&[
            ("elements", 6.into()),
            ("aero_stations", 24.into()),
            ("steps_per_cycle", 200.into()),
            ("min_cycles", 2.into()),
            ("max_cycles", 2.into()),
        ]))
        .expect("valid coarse design")
}

#[test]
fn seed_config_is_the_default_design() {
    let text = std::fs::read_to_string(seed_path()).expect("seed config");
    let seed = Design::from_toml(&text).expect("valid seed");
    assert_eq!(seed, Design::default());
}

#[test]
fn invalid_fields_are_named_with_value_and_range() {
    let base = Design::default();
    let cases = [
        ("frequency_hz", serde_json::json!(-3.0), "frequency_hz = -3"),
        ("aspect_ratio", serde_json::json!(0.5), "aspect_ratio = 0.5"),
        (
            "control_roll_deg",
            serde_json::json!(90.0),
            "control_roll_deg = 90",
        ),
        ("elements", serde_json::json!(1), "elements = 1"),
        (
            "steps_per_cycle",
            serde_json::json!(100),
            "steps_per_cycle = 100",
        ),
        (
            "vein_layout",
            serde_json::json!("five_region"),
            "vein_layout = \"five_region\"",
        ),
    ];
    for (field, value, expected) in cases {
        let err = base
            .with_overrides(&overrides(&[(field, value)]))
            .expect_err(field);
        let text = err.to_string();
        assert!(text.starts_with(expected), "{field}: {text}");
        assert!(text.contains("must be"), "{field}: {text}");
    }
    match base.with_overrides(&overrides(&[("frequency", 3.into())])) {
        Err(VehicleError::UnknownField(name)) => assert_eq!(name, "frequency"),
        other => panic!("{other:?}"),
    }
    // A wrong type is a parse error that names the override.
    let err = base
        .with_overrides(&overrides(&[("frequency_hz", "fast".into())]))
        .expect_err("string frequency");
    assert!(err.to_string().contains("frequency_hz"), "{err}");
    assert!(Design::from_toml("frequency_hz = 10\nwingspan = 3\n").is_err());
}

#[test]
fn assignments_parse_numbers_booleans_and_names() {
    let (k, v) = Design::parse_assignment("frequency_hz=14").expect("number");
    assert_eq!((k.as_str(), v), ("frequency_hz", serde_json::json!(14)));
    let (_, v) = Design::parse_assignment("rigid_wing = true").expect("bool");
    assert_eq!(v, serde_json::json!(true));
    let (_, v) = Design::parse_assignment("vein_layout=none").expect("name");
    assert_eq!(v, serde_json::json!("none"));
    assert!(Design::parse_assignment("frequency_hz").is_err());
    let d = Design::default()
        .with_overrides(&overrides(&[("frequency_hz", 14.into())]))
        .expect("valid");
    assert_eq!(d.frequency_hz, 14.0);
}

/// The planform's area is R²/AR by definition of the aspect ratio (midpoint sum over 20 000
/// strips, 1e-6), and the rod's mass per wing is ρπr²·span (hand computed, 1e-12).
#[test]
fn planform_area_and_rod_mass() {
    let d = Design::default();
    let span = d.span_m();
    let n = 20_000;
    let area: f64 = (0..n)
        .map(|i| d.chord_m((i as f64 + 0.5) / n as f64) * span / n as f64)
        .sum();
    let r = d.wing_length_mm * 1e-3;
    assert!(
        (area - r * r / d.aspect_ratio).abs() < 1e-6 * area,
        "{area}"
    );
    let vm = build(&d).expect("model");
    let right = &vm.wings[0];
    let rod_mass: f64 = right
        .rod_nodes
        .iter()
        .map(|&i| vm.model.nodes[i].inertia.mass)
        .sum();
    let expected = 1550.0 * std::f64::consts::PI * 0.25e-6 * span;
    assert!(
        (rod_mass - expected).abs() < 1e-12,
        "{rod_mass} vs {expected}"
    );
    // The veins are where the preset says: three in the root third, two in the middle, one outboard.
    let veins_at = |x: f64| {
        let with = wing_section_properties(&d, x, 1.0).ea;
        let bare = wing_section_properties(
            &d.with_overrides(&overrides(&[("vein_layout", "none".into())]))
                .expect("valid"),
            x,
            1.0,
        )
        .ea;
        let one = 70e9 * 1e-3 * 0.2e-3;
        ((with - bare) / one).round() as i64
    };
    let counts: Vec<i64> = [0.15, 0.5, 0.85].iter().map(|&x| veins_at(x)).collect();
    assert_eq!(counts, [3, 2, 1], "veins crossing at 15, 50, 85 % span");
}

/// A symmetric design at zero control input: both wings mirror each other, so the mean roll and
/// yaw moments vanish up to the Newton tolerance (1e-6 of the peak pitch moment), and the run
/// produces lift.
#[test]
fn symmetric_hover_has_no_roll_or_yaw() {
    let d = coarse();
    let result = simulate(&d, &mut |_| true, &|| false).expect("run");
    let s = &result.summary;
    let scale = s.peak_moment_nmm.pitch;
    assert!(scale > 0.0);
    assert!(s.mean_moment_nmm.roll.abs() < 1e-6 * scale, "{s:?}");
    assert!(s.mean_moment_nmm.yaw.abs() < 1e-6 * scale, "{s:?}");
    assert!(s.mean_thrust_gf > 1.0, "{s:?}");
    assert_eq!(result.diagnostics.steps, 400);
}

#[test]
fn simulate_command_prints_the_documented_json() {
    let out = Command::new(env!("CARGO_BIN_EXE_flapsweep"))
        .args([
            "simulate",
            &seed_path(),
            "--json",
            "--quiet",
            "--set",
            "elements=4",
            "--set",
            "aero_stations=12",
            "--set",
            "max_cycles=2",
            "--set",
            "min_cycles=2",
        ])
        .output()
        .expect("run flapsweep");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let summary = &json["summary"];
    for key in [
        "mean_thrust_gf",
        "power_mw",
        "tip_displacement_mm",
        "pitch_amplitude_deg",
    ] {
        assert!(summary[key].is_number(), "{key}: {summary}");
    }
    for axis in ["roll", "pitch", "yaw"] {
        assert!(summary["mean_moment_nmm"][axis].is_number(), "{axis}");
    }
    let bad = Command::new(env!("CARGO_BIN_EXE_flapsweep"))
        .args(["simulate", &seed_path(), "--set", "frequency_hz=-1"])
        .output()
        .expect("run flapsweep");
    assert!(!bad.status.success());
    let message = String::from_utf8_lossy(&bad.stderr);
    assert!(message.contains("frequency_hz = -1"), "{message}");
}
