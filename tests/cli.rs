//! The command line: results on success, a message and a non-zero exit status on bad input.

use std::process::Command;

fn flapsweep() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flapsweep"))
}

fn deck_path(name: &str) -> String {
    format!("{}/configs/decks/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn solve_writes_documented_json() {
    let out = std::env::temp_dir().join(format!("flapsweep-cli-{}.json", std::process::id()));
    let status = flapsweep()
        .args(["solve", &deck_path("rollup.toml"), "--quiet", "--out"])
        .arg(&out)
        .status()
        .expect("run flapsweep");
    assert!(status.success());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("output file")).expect("JSON");
    std::fs::remove_file(&out).ok();
    assert_eq!(json["analysis"], "static");
    assert_eq!(json["steps"].as_array().map(Vec::len), Some(20));
    for key in ["position", "displacement", "rotation"] {
        assert_eq!(
            json["probes"]["tip"][key].as_array().map(Vec::len),
            Some(20),
            "{key}"
        );
    }
    for key in ["steps", "newton_iterations", "wall_time_s"] {
        assert!(json["diagnostics"][key].is_number(), "{key}");
    }
}

#[test]
fn modal_output_has_frequencies_and_shapes() {
    let output = flapsweep()
        .args(["solve", &deck_path("cantilever-modes.toml"), "--quiet"])
        .output()
        .expect("run");
    assert!(output.status.success());
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON on stdout");
    assert_eq!(
        json["modes"]["frequencies_hz"].as_array().map(Vec::len),
        Some(8)
    );
    assert_eq!(
        json["modes"]["shapes"]["tip"].as_array().map(Vec::len),
        Some(8)
    );
}

#[test]
fn bad_input_exits_non_zero_with_a_message() {
    let missing = flapsweep()
        .args(["solve", "no/such/deck.toml"])
        .output()
        .expect("run");
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("cannot read deck"));

    let bad = std::env::temp_dir().join(format!("flapsweep-bad-{}.toml", std::process::id()));
    std::fs::write(&bad, "[analysis]\ntype = \"static\"\nload_steps = -1\n").expect("write");
    let output = flapsweep().arg("solve").arg(&bad).output().expect("run");
    std::fs::remove_file(&bad).ok();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("load_steps"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// A model that cannot converge reports where, not a panic: a free beam (no joint) under a force
/// has no static equilibrium.
#[test]
fn singular_model_reports_diagnostics() {
    let text = std::fs::read_to_string(deck_path("rollup.toml")).expect("deck");
    let start = text.find("[[joint]]").expect("joint block");
    let end = text.find("[[load]]").expect("load block");
    let free = format!("{}{}", &text[..start], &text[end..]);
    let path = std::env::temp_dir().join(format!("flapsweep-free-{}.toml", std::process::id()));
    std::fs::write(&path, free).expect("write");
    let output = flapsweep()
        .args(["solve", "--quiet"])
        .arg(&path)
        .output()
        .expect("run");
    std::fs::remove_file(&path).ok();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("error:") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

#[test]
fn section_command_writes_documented_series() {
    let path = format!(
        "{}/configs/sections/theodorsen-pitch.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let output = flapsweep()
        .args(["section", &path, "--quiet"])
        .output()
        .expect("run");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON on stdout");
    let n = json["t"].as_array().map(Vec::len).expect("t");
    assert!(n > 1000);
    for key in ["lift", "drag", "moment", "lambda0", "alpha_eff_deg"] {
        assert_eq!(json[key].as_array().map(Vec::len), Some(n), "{key}");
    }
    let bad = std::env::temp_dir().join(format!("flapsweep-section-{}.toml", std::process::id()));
    std::fs::write(&bad, "[section]\nsemichord = 1.0\nfreestream = 1.0\nair_density = 1.0\ninflow_states = 12\n[run]\nt_end = 1.0\ndt = 0.1\n").expect("write");
    let output = flapsweep().arg("section").arg(&bad).output().expect("run");
    std::fs::remove_file(&bad).ok();
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("section.inflow_states"));
}

#[test]
fn aeroelastic_deck_runs_from_the_command_line() {
    let output = flapsweep()
        .args(["solve", &deck_path("aeroelastic-wing.toml"), "--quiet"])
        .output()
        .expect("run");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    assert!(json["aero_probes"]["tip_section"]["alpha_deg"]
        .as_array()
        .is_some_and(|a| !a.is_empty()));
}
