//! `flapsweep regress` end to end on the quick suite (configs/regression/quick.toml, seven cheap
//! points): drift is found and named, the job count changes nothing, and a broken input exits 2
//! without writing a baseline. The `--server` path is tested against a running service in
//! tests/service/baselines.rs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn regress(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flapsweep"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("regress")
        .args(args)
        .output()
        .expect("flapsweep runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// (test cases, failures) of a JUnit report, read with an XML parser: an unparsable report
/// fails the test.
fn junit_counts(xml: &str) -> (usize, usize) {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let (mut cases, mut failures) = (0, 0);
    loop {
        match reader.read_event().expect("the JUnit report parses") {
            Event::Start(e) | Event::Empty(e) => match e.name().as_ref() {
                b"testcase" => cases += 1,
                b"failure" => failures += 1,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
    }
    (cases, failures)
}

/// The quick suite against its checked-in baseline: no drift, exit 0. With the film's modulus
/// changed from 4 to 3 GPa in every point (`--set`, identities kept), exit 1, the table names
/// the thrust among the outputs that drifted, the JUnit report parses with one test case per
/// point and output (7 points × 16 outputs) and one failure per drifted row of the table, and the
/// Markdown report holds the table and its plots.
#[test]
fn a_changed_design_drifts_and_an_unchanged_one_does_not() {
    let clean = regress(&["configs/regression/quick.toml"]);
    assert_eq!(clean.status.code(), Some(0), "{}", text(&clean.stdout));
    assert!(text(&clean.stdout).contains("no drift: 7 points"));

    let dir = tempfile::tempdir().expect("temp dir");
    let junit = dir.path().join("quick.xml");
    let markdown = dir.path().join("report.md");
    let changed = regress(&[
        "configs/regression/quick.toml",
        "--set",
        "membrane_modulus_gpa=3.0",
        "--junit",
        junit.to_str().expect("path"),
        "--markdown",
        markdown.to_str().expect("path"),
    ]);
    let table = text(&changed.stdout);
    assert_eq!(changed.status.code(), Some(1), "{table}");
    assert!(table.contains("| mean_thrust_gf |"), "{table}");
    let drifted_rows = table
        .lines()
        .filter(|l| l.starts_with("| ") && l.ends_with(" drifted |"))
        .count();
    assert!(drifted_rows > 7, "{table}");
    let (cases, failures) = junit_counts(&std::fs::read_to_string(&junit).expect("report"));
    assert_eq!(cases, 7 * 16);
    assert_eq!(failures, drifted_rows);
    // The Markdown report holds the same table and links plots that exist.
    let report = std::fs::read_to_string(&markdown).expect("report");
    assert!(report.contains("| hover | frequency_hz=10.6, rigid_wing=false | mean_thrust_gf |"));
    let thrust_plot = dir
        .path()
        .join("report-plots/hover-frequency-hz-mean-thrust-gf.svg");
    assert!(
        report.contains("(report-plots/hover-frequency-hz-mean-thrust-gf.svg)"),
        "{report}"
    );
    assert!(std::fs::read_to_string(thrust_plot)
        .expect("plot")
        .starts_with("<svg"));
}

/// Regressions run cold, so the job count changes nothing: the baselines written with one job
/// and with two hold bit-identical outputs (the JSON numbers round-trip exactly).
#[test]
fn one_job_and_two_give_identical_numbers() {
    let dir = tempfile::tempdir().expect("temp dir");
    let outputs = |jobs: &str| {
        let path = dir.path().join(format!("jobs-{jobs}.json"));
        let run = regress(&[
            "configs/regression/quick.toml",
            "--update",
            "--jobs",
            jobs,
            "--baseline",
            path.to_str().expect("path"),
        ]);
        assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
        let baseline: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).expect("baseline")).expect("json");
        baseline["points"]
            .as_array()
            .expect("points")
            .iter()
            .map(|p| (p["params"].clone(), p["outputs"].clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(outputs("1"), outputs("2"));
}

/// A corrupted baseline, the baseline of another suite, a tolerance for an output that does not
/// exist, a point of unbounded cost and a server that cannot be reached each exit 2 with a
/// message naming the file, the key, the field or the URL, and none writes a baseline (the corrupted one is left as it was, even with
/// --update).
#[test]
fn broken_inputs_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = |name: &str| dir.path().join(name);
    let arg = |p: &PathBuf| p.to_str().expect("path").to_string();

    let corrupt = path("corrupt.json");
    std::fs::write(&corrupt, "{\"suite\": \"quick\", \"points\": [").expect("write");
    for extra in [&[][..], &["--update"][..]] {
        let mut args = vec![
            "configs/regression/quick.toml".to_string(),
            "--baseline".into(),
        ];
        args.push(arg(&corrupt));
        args.extend(extra.iter().map(|s| s.to_string()));
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let run = regress(&refs);
        assert_eq!(run.status.code(), Some(2));
        assert!(
            text(&run.stderr).contains("corrupt.json"),
            "{}",
            text(&run.stderr)
        );
        assert_eq!(
            std::fs::read_to_string(&corrupt).expect("still there"),
            "{\"suite\": \"quick\", \"points\": ["
        );
    }

    let suite = std::fs::read_to_string(repo("configs/regression/quick.toml")).expect("suite");
    let other = path("other.toml");
    std::fs::write(
        &other,
        suite.replace("name = \"quick\"", "name = \"other\""),
    )
    .expect("write");
    let run = regress(&[&arg(&other), "--baseline", "configs/baselines/quick.json"]);
    assert_eq!(run.status.code(), Some(2));
    assert!(
        text(&run.stderr).contains("it is the baseline of 'quick', not of 'other'"),
        "{}",
        text(&run.stderr)
    );

    let unknown = path("unknown.toml");
    std::fs::write(
        &unknown,
        suite.replace(
            "default = { abs = 1e-9, rel = 1e-6 }",
            "default = { abs = 1e-9, rel = 1e-6 }\noutputs = { thrust = { abs = 0.1, rel = 0.0 } }",
        ),
    )
    .expect("write");
    let fresh = path("fresh.json");
    let run = regress(&[&arg(&unknown), "--update", "--baseline", &arg(&fresh)]);
    assert_eq!(run.status.code(), Some(2));
    assert!(
        text(&run.stderr).contains("tolerances.outputs.thrust: not an output"),
        "{}",
        text(&run.stderr)
    );
    assert!(!fresh.exists(), "no baseline may be written");

    // A point costing hundreds of seed points is refused before anything runs, naming the field
    // that drives its cost (work is bounded as in the service).
    let costly = path("costly.toml");
    std::fs::write(
        &costly,
        suite
            .replace("steps_per_cycle = 300", "steps_per_cycle = 100000")
            .replace("elements = 4", "elements = 100"),
    )
    .expect("write");
    let run = regress(&[&arg(&costly), "--update", "--baseline", &arg(&fresh)]);
    assert_eq!(run.status.code(), Some(2));
    assert!(
        text(&run.stderr)
            .contains("seed points of work, more than 20 (mostly through steps_per_cycle)"),
        "{}",
        text(&run.stderr)
    );
    assert!(!fresh.exists(), "no baseline may be written");

    // Port 9 (discard) on the loopback: nothing listens there.
    let run = regress(&[
        "configs/regression/quick.toml",
        "--server",
        "http://127.0.0.1:9",
        "--update",
        "--baseline",
        &arg(&fresh),
    ]);
    assert_eq!(run.status.code(), Some(2));
    assert!(
        text(&run.stderr).contains("cannot reach the server at http://127.0.0.1:9/healthz"),
        "{}",
        text(&run.stderr)
    );
    assert!(!fresh.exists(), "no baseline may be written");
}
