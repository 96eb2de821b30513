//! The web page as served (its files, deep links and security headers), the rules that keep other
//! sites from acting on the service, the named base designs, the plots and stored histories the
//! page shows, and the OpenAPI document checked by an independent OpenAPI 3.1 validator.

use std::collections::BTreeSet;
use std::time::Duration;

use serde_json::{json, Value};

use crate::common::{cheap, databases, start};

const MINUTE: Duration = Duration::from_secs(60);

/// The CSP the service sends (src/service/guard.rs), spelled out independently.
const CSP: &str = "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; \
                   connect-src 'self'; font-src 'self'; form-action 'self'; base-uri 'none'; \
                   frame-ancestors 'none'";

/// A response header as text ("" when absent).
fn header(r: &reqwest::Response, name: &str) -> String {
    r.headers()
        .get(name)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_string()
}

/// The page is one HTML document at `/` and at every deep link, with external scripts and styles
/// only (the CSP forbids inline ones), every file it references served, and a first load far under
/// 200 KB.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_is_served_with_its_files_and_a_strict_policy() {
    let db = databases("page").await.remove(0);
    let server = start(&db.url, |_| {}).await;
    let r = server
        .client
        .get(server.url("/"))
        .send()
        .await
        .expect("GET /");
    assert_eq!(r.status().as_u16(), 200);
    assert!(header(&r, "content-type").starts_with("text/html"));
    assert_eq!(header(&r, "content-security-policy"), CSP);
    assert_eq!(header(&r, "x-content-type-options"), "nosniff");
    let html = r.text().await.expect("html");
    for deep in ["/new", "/sweeps/12", &format!("/points/{}", "a".repeat(64))] {
        let page = server.text(deep).await;
        assert_eq!(page, html, "{deep} is the same page");
    }
    // No inline script, handler or style for the policy to block.
    let lower = html.to_ascii_lowercase();
    for tag in lower.split("<script").skip(1) {
        let open = tag.split('>').next().unwrap_or("");
        assert!(open.contains("src="), "an inline script: <script{open}>");
    }
    assert!(!lower.contains(" style="), "an inline style attribute");
    for word in lower.split_whitespace() {
        let handler = word.starts_with("on") && word.contains('=');
        assert!(!handler, "an inline event handler: {word}");
    }
    // Every file the page references is served, with its type.
    let referenced: BTreeSet<&str> = html
        .split(['"', '\''])
        .filter(|s| s.starts_with("/assets/"))
        .collect();
    assert!(referenced.len() >= 2, "{referenced:?}");
    for path in &referenced {
        let r = server
            .client
            .get(server.url(path))
            .send()
            .await
            .expect("asset");
        assert_eq!(r.status().as_u16(), 200, "{path}");
        assert_eq!(header(&r, "content-security-policy"), CSP);
        let kind = header(&r, "content-type");
        assert!(
            kind.starts_with("text/css") || kind.starts_with("text/javascript"),
            "{path}: {kind}"
        );
    }
    let (status, missing) = server.get("/assets/nothing.js").await;
    assert_eq!((status, &missing["error"]["field"]), (404, &json!("path")));
    server.stop().await;
}

/// The page's files fit the first-load budget, and a browser's current copy is revalidated
/// without a body.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_s_files_are_small_and_revalidated() {
    let db = databases("assets").await.remove(0);
    let server = start(&db.url, |_| {}).await;
    let html = server.text("/").await;
    let mut total = html.len();
    for path in html
        .split(['"', '\''])
        .filter(|s| s.starts_with("/assets/"))
    {
        total += server.text(path).await.len();
    }
    // Modules import one another, so what loads first is more than what the HTML names; the
    // whole of web/ bounds it (the browser check measures the real first load).
    assert!(
        total <= 200_000,
        "the HTML and its assets are {total} bytes"
    );
    let web = concat!(env!("CARGO_MANIFEST_DIR"), "/web");
    let all: u64 = std::fs::read_dir(web)
        .expect("web/")
        .filter_map(|e| e.ok()?.metadata().ok())
        .map(|m| m.len())
        .sum();
    assert!(
        all <= 200_000,
        "web/ holds {all} bytes; the first load may transfer 200 KB"
    );
    // A browser's copy that is still current costs a 304 without a body.
    let r = server
        .client
        .get(server.url("/assets/app.js"))
        .send()
        .await
        .expect("app.js");
    let etag = header(&r, "etag");
    assert!(etag.starts_with('"') && etag.len() > 2, "{etag}");
    let again = server
        .client
        .get(server.url("/assets/app.js"))
        .header("if-none-match", &etag)
        .send()
        .await
        .expect("revalidate");
    assert_eq!(again.status().as_u16(), 304);
    assert!(again.bytes().await.expect("body").is_empty());
    server.stop().await;
}

/// `allowed_hosts` adds names to the loopback ones; any other Host is refused, page and API alike.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_allowed_host_names_are_answered() {
    let db = databases("hosts").await.remove(0);
    let server = start(&db.url, |c| {
        c.allowed_hosts = vec!["Flaps.Lab.Example".into()]
    })
    .await;
    for (host, status) in [
        ("flaps.lab.example:8080", 200),
        ("localhost", 200),
        ("flaps.lab.example.evil.example", 403),
        ("evil.example", 403),
    ] {
        for path in ["/", "/api/sweeps"] {
            let r = server
                .client
                .get(server.url(path))
                .header("host", host)
                .send()
                .await
                .expect("GET");
            assert_eq!(r.status().as_u16(), status, "{host} {path}");
            if status == 403 {
                let body: Value = r.json().await.expect("json");
                assert_eq!(body["error"]["field"], "host");
            }
        }
    }
    server.stop().await;
}

/// The seed is embedded: a server whose configuration names no vehicles directory (as when it
/// starts outside the repository) still offers it. A directory adds designs.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn named_designs_are_embedded_or_come_from_a_directory() {
    let db = databases("vehicles").await.remove(0);
    let server = start(&db.url, |c| c.vehicles_dir = None).await;
    let (_, list) = server.get("/api/vehicles").await;
    assert_eq!(list["vehicles"][0]["name"], "seed", "{list}");
    assert_eq!(list["vehicles"][0]["source"], "embedded");
    assert_eq!(list["vehicles"][0]["design"]["frequency_hz"], 10.6);
    let id = server
        .submit(
            &json!({"name": "embedded", "base": "seed", "overrides": cheap(),
                        "vary": {"frequency_hz": [12.0]}}),
        )
        .await;
    assert_eq!(server.wait(id, MINUTE).await["counts"]["done"], 1);
    server.stop().await;

    let dir = tempfile::tempdir().expect("temporary directory");
    std::fs::write(
        dir.path().join("fast.toml"),
        "name = \"fast\"\nfrequency_hz = 14.0\n",
    )
    .expect("write");
    let server = start(&db.url, |c| c.vehicles_dir = Some(dir.path().to_path_buf())).await;
    let (_, list) = server.get("/api/vehicles").await;
    let names: Vec<&str> = list["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .filter_map(|v| v["name"].as_str())
        .collect();
    assert_eq!(names, ["fast", "seed"]);
    let (status, e) = server
        .post(
            "/api/sweeps",
            &json!({"name": "x", "base": "slow", "vary": {}}),
        )
        .await;
    assert_eq!((status, &e["error"]["field"]), (422, &json!("base")), "{e}");
    assert!(
        e["error"]["message"]
            .as_str()
            .unwrap_or("")
            .contains("fast, seed"),
        "{e}"
    );
    server.stop().await;
}

/// The binary itself, started in an empty directory with its default configuration lookup (no
/// configs/server.toml there, no configs/vehicles): it offers the embedded seed and a sweep on
/// `"base": "seed"` is accepted.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_binary_started_elsewhere_offers_the_seed() {
    use std::io::{BufRead, BufReader};
    let dir = tempfile::tempdir().expect("temporary directory");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_flapsweep"))
        .args([
            "serve",
            "--bind",
            "127.0.0.1:0",
            "--workers",
            "1",
            "--database",
        ])
        .arg(format!("sqlite://{}", dir.path().join("f.db").display()))
        .current_dir(dir.path())
        .env_remove("FLAPSWEEP_CONFIG")
        .env_remove("FLAPSWEEP_VEHICLES")
        .env_remove("FLAPSWEEP_API_TOKEN")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("flapsweep serve starts");
    let mut line = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut line)
        .expect("the server prints its address");
    let base = line
        .trim()
        .strip_prefix("listening on ")
        .unwrap_or_default()
        .to_string();
    let client = reqwest::Client::new();
    let vehicles: Value = client
        .get(format!("{base}/api/vehicles"))
        .send()
        .await
        .expect("GET")
        .json()
        .await
        .expect("json");
    let r = client
        .post(format!("{base}/api/sweeps"))
        .json(
            &json!({"name": "elsewhere", "base": "seed", "overrides": cheap(),
                      "vary": {"frequency_hz": [12.0]}}),
        )
        .send()
        .await
        .expect("POST");
    let status = r.status().as_u16();
    let _ = child.kill();
    let _ = child.wait();
    assert_eq!(vehicles["vehicles"][0]["source"], "embedded", "{vehicles}");
    assert_eq!(status, 201);
}

/// Points and ids of a finished two-parameter sweep, for the plot checks.
async fn two_parameter_sweep(server: &crate::common::Server, name: &str) -> (i64, Vec<Value>) {
    let id = server
        .submit(&json!({
            "name": name, "tags": ["<b>tag</b>"], "overrides": cheap(),
            "vary": {"frequency_hz": [12.0, 14.0], "aspect_ratio": [4.0, 4.4]},
        }))
        .await;
    let done = server.wait(id, 2 * MINUTE).await;
    assert_eq!(done["counts"]["done"], 4, "{done}");
    let (_, page) = server.get(&format!("/api/sweeps/{id}/results")).await;
    (id, page["rows"].as_array().expect("rows").clone())
}

/// The plots show one circle per selected point, follow the table's filters and escape the
/// names users give; the sweep carries its request and a seed every JSON client reads exactly.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plots_follow_the_filters_and_escape_names() {
    let db = databases("plots").await.remove(0);
    let server = start(&db.url, |_| {}).await;
    let (id, _) = two_parameter_sweep(&server, "<script>alert(1)</script>").await;
    let circles = |svg: &str| svg.matches("<circle").count();
    let plot = server.text(&format!("/api/sweeps/{id}/plot.svg")).await;
    assert_eq!(circles(&plot), 4, "one circle per point");
    assert!(
        plot.contains("&lt;script&gt;alert(1)&lt;/script&gt;"),
        "the name is escaped"
    );
    assert!(!plot.contains("<script"), "no script element in the SVG");
    let filtered = server
        .text(&format!(
            "/api/sweeps/{id}/plot.svg?x=frequency_hz&filter=frequency_hz:eq:12&series=aspect_ratio"
        ))
        .await;
    assert_eq!(circles(&filtered), 2);
    assert!(filtered.contains("aspect_ratio = 4.4"));
    for path in ["margin.svg?weight_g=23.2", "moments.svg?x=aspect_ratio"] {
        let r = server
            .client
            .get(server.url(&format!("/api/sweeps/{id}/{path}")))
            .send()
            .await
            .expect("plot");
        assert_eq!(r.status().as_u16(), 200, "{path}");
        let svg = r.text().await.expect("svg");
        assert!(
            svg.starts_with("<svg") && !svg.contains("<script"),
            "{path}"
        );
    }
    let (_, list) = server.get("/api/sweeps").await;
    let sweep = &list["sweeps"][0];
    assert_eq!(
        sweep["tags"][0], "<b>tag</b>",
        "stored as given; the page escapes it"
    );
    assert_eq!(sweep["request"]["vary"]["aspect_ratio"], json!([4.0, 4.4]));
    let seed = sweep["request"]["seed"].as_u64().expect("seed");
    assert_eq!(sweep["seed"].as_u64(), Some(seed));
    assert!(seed < 1 << 53, "seed {seed} beyond 2^53 − 1");

    server.stop().await;
}

/// The stored histories are the last cycle in full (300 samples of a 300-step cycle) for every
/// channel the page draws, and each history plot is drawn.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn histories_are_stored_for_every_channel() {
    let db = databases("histories").await.remove(0);
    let server = start(&db.url, |_| {}).await;
    let (_, rows) = two_parameter_sweep(&server, "histories").await;
    let hash = rows[0]["hash"].as_str().expect("hash");
    let (_, point) = server.get(&format!("/api/points/{hash}")).await;
    let history = point["history"].as_object().expect("history");
    for channel in [
        "t_s",
        "stroke_deg",
        "thrust_gf",
        "roll_nmm",
        "pitch_nmm",
        "yaw_nmm",
        "tip_displacement_mm",
        "pitch_75_deg",
        "tip_angular_velocity_rad_s",
    ] {
        let n = history[channel].as_array().map(Vec::len);
        assert_eq!(n, Some(300), "{channel}");
    }
    // The peak of the stored tip displacement is the summary's.
    let peak = history["tip_displacement_mm"]
        .as_array()
        .expect("tip")
        .iter()
        .filter_map(Value::as_f64)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let summary = point["result"]["tip_displacement_mm"]
        .as_f64()
        .expect("summary");
    assert!(
        (peak - summary).abs() <= 1e-12 * summary.abs(),
        "{peak} vs {summary}"
    );
    for channel in [
        "thrust_gf",
        "moments",
        "tip_displacement_mm",
        "pitch_75_deg",
        "tip_angular_velocity_rad_s",
    ] {
        let path = format!("/api/points/{hash}/history.svg?channel={channel}");
        let r = server
            .client
            .get(server.url(&path))
            .send()
            .await
            .expect("history");
        assert_eq!(r.status().as_u16(), 200, "{channel}");
    }
    let (status, e) = server
        .get(&format!("/api/points/{hash}/history.svg?channel=lift"))
        .await;
    assert_eq!(
        (status, &e["error"]["field"]),
        (400, &json!("channel")),
        "{e}"
    );
    server.stop().await;
}

/// Whether the OpenAPI checks must run: in CI always, elsewhere when Python has the validator.
fn python_validator() -> bool {
    let found = std::process::Command::new("python3")
        .args(["-c", "import openapi_spec_validator, jsonschema"])
        .status()
        .is_ok_and(|s| s.success());
    if !found {
        assert!(
            std::env::var("CI").is_err(),
            "CI needs python3 with openapi-spec-validator (pip install openapi-spec-validator)"
        );
        eprintln!(
            "skipped: python3 lacks openapi-spec-validator (pip install openapi-spec-validator)"
        );
    }
    found
}

/// The document passes an OpenAPI 3.1 validator (openapi-spec-validator, independent of the
/// code that writes it), and request bodies validate against its SweepRequest schema as the
/// server judges them: numeric and named level lists and both ranges pass; a range with both
/// `count` and `step`, a misspelt key, a negative count, too many tags and a seed beyond 2^53 − 1
/// fail, as they do at the server.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_openapi_document_validates_and_declares_the_limits() {
    if !python_validator() {
        return;
    }
    let db = databases("openapi31").await.remove(0);
    let server = start(&db.url, |_| {}).await;
    let (_, doc) = server.get("/api/openapi.json").await;
    let dir = tempfile::tempdir().expect("temporary directory");
    let doc_path = dir.path().join("openapi.json");
    std::fs::write(&doc_path, doc.to_string()).expect("write");
    let cheap = cheap();
    let valid = [
        json!({"name": "a", "base": {"frequency_hz": 12}, "tags": ["nightly", "ä".repeat(64)], "overrides": cheap}),
        json!({"name": "ä".repeat(200), "vary": {"frequency_hz": [10, 12.5]}, "overrides": cheap}),
        json!({"name": "a", "vary": {"vein_layout": ["none", "three_region"], "rigid_wing": [true]}, "overrides": cheap}),
        json!({"name": "a", "vary": {"frequency_hz": {"start": 9, "stop": 14, "count": 3}}, "overrides": cheap}),
        json!({"name": "a", "vary": {"frequency_hz": {"start": 9, "stop": 14, "step": 2.5}}, "seed": 9_007_199_254_740_991u64, "overrides": cheap}),
    ];
    let invalid = [
        json!({"name": "a", "vary": {"frequency_hz": {"start": 9, "stop": 14, "count": 6, "step": 1}}}),
        json!({"name": "a", "vary": {"frequency_hz": {"start": 9, "stop": 14, "cout": 6}}}),
        json!({"name": "a", "vary": {"frequency_hz": {"start": 9, "stop": 14, "count": -1}}}),
        json!({"name": "a", "tags": (0..33).map(|i| i.to_string()).collect::<Vec<_>>()}),
        json!({"name": "a", "seed": 9_007_199_254_740_992u64}),
        json!({"name": ""}),
        json!({"name": "a", "tags": [""]}),
        json!({"name": "a", "base": "../seed"}),
    ];
    let bodies = dir.path().join("bodies.json");
    std::fs::write(
        &bodies,
        json!({"valid": valid, "invalid": invalid}).to_string(),
    )
    .expect("write");
    let script = r##"
import json, sys
from openapi_spec_validator import validate
from jsonschema import Draft202012Validator
doc = json.load(open(sys.argv[1]))
validate(doc)
bodies = json.load(open(sys.argv[2]))
schema = {"$ref": "#/components/schemas/SweepRequest", "components": doc["components"]}
check = Draft202012Validator(schema)
for body in bodies["valid"]:
    errors = list(check.iter_errors(body))
    assert not errors, f"{body} should validate: {errors[0].message}"
for body in bodies["invalid"]:
    assert list(check.iter_errors(body)), f"{body} should not validate"
print("ok")
"##;
    let out = std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&doc_path)
        .arg(&bodies)
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // The server agrees on the same bodies.
    for body in &valid {
        let (status, e) = server.post("/api/sweeps", body).await;
        assert_eq!(status, 201, "{body}: {e}");
    }
    for body in &invalid {
        let (status, e) = server.post("/api/sweeps", body).await;
        assert!((400..500).contains(&status), "{body}: {e}");
    }
    server.stop().await;
}
