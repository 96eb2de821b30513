//! The web page in a real browser: Debian's chromium, driven by playwright-core
//! (tests/browser/check.mjs), against a server this test starts with a small sweep still running.
//! The script checks each view (list, detail with live progress, sorting, plots, feasibility,
//! the form's errors, cancel, keyboard reach, the first-load budget, no console errors) and saves
//! screenshots at 1280×800 and 390×844 under target/screenshots/.

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde_json::{json, Value};

use crate::common::{cheap, databases, start, Server};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The server's API token: the page must ask for it once and send it as a bearer header.
const TOKEN: &str = "browser-check-token";

/// Chromium's path when the browser, Node and playwright-core are all here; None (skip) when one
/// is missing outside CI. In CI a missing piece fails the test: .ci/run installs them.
fn browser() -> Option<PathBuf> {
    let chromium =
        PathBuf::from(std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into()));
    let node = std::process::Command::new("node")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    let playwright = Path::new(ROOT).join("tests/browser/node_modules/playwright-core");
    let missing: Vec<&str> = [
        (!chromium.exists()).then_some("chromium (apt-get install chromium chromium-driver)"),
        (!node).then_some("node (apt-get install nodejs)"),
        (!playwright.exists()).then_some("playwright-core (cd tests/browser && npm ci)"),
    ]
    .into_iter()
    .flatten()
    .collect();
    if missing.is_empty() {
        return Some(chromium);
    }
    let message = format!("the browser test needs {}", missing.join(", "));
    assert!(std::env::var("CI").is_err(), "{message}");
    eprintln!("skipped: {message}");
    None
}

/// Submits a sweep with the token; its id.
async fn submit(server: &Server, body: Value) -> i64 {
    let r = server
        .client
        .post(server.url("/api/sweeps"))
        .bearer_auth(TOKEN)
        .json(&body)
        .send()
        .await
        .expect("POST");
    assert_eq!(r.status().as_u16(), 201);
    let created: Value = r.json().await.expect("json");
    created["id"].as_i64().expect("id")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_works_in_a_real_browser() {
    let Some(chromium) = browser() else {
        return;
    };
    let db = databases("browser").await.remove(0);
    let server = start(&db.url, |c| c.api_token = Some(TOKEN.into())).await;
    // The paper's numerics, so the sweep takes several seconds and is still running when the
    // page first shows it, and the form's sweep queues behind it.
    let id = submit(
        &server,
        json!({"name": "hover test", "base": "seed",
               "vary": {"frequency_hz": [12.0, 13.0, 14.0, 15.0]}}),
    )
    .await;
    // Two parameters for the margin map: thrust crosses 23.2 g between 13 and 14 Hz.
    let map = submit(
        &server,
        json!({"name": "hover map", "base": "seed", "overrides": cheap(),
               "vary": {"frequency_hz": [12.0, 13.0, 14.0, 15.0],
                        "aspect_ratio": [3.8, 4.12, 4.4]}}),
    )
    .await;
    let screenshots = Path::new(ROOT).join("target/screenshots");
    let base = server.base.clone();
    let run = tokio::task::spawn_blocking(move || {
        std::process::Command::new("node")
            .arg(Path::new(ROOT).join("tests/browser/check.mjs"))
            .env("FLAPSWEEP_URL", base)
            .env("FLAPSWEEP_SWEEP_ID", id.to_string())
            .env("FLAPSWEEP_MAP_SWEEP_ID", map.to_string())
            .env("SCREENSHOT_DIR", screenshots)
            .env("CHROMIUM", chromium)
            .env("FLAPSWEEP_API_TOKEN", TOKEN)
            .output()
    });
    let out = tokio::time::timeout(Duration::from_secs(600), run)
        .await
        .expect("the browser checks finish within 10 minutes")
        .expect("join")
        .expect("node runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}");
    assert!(
        out.status.success(),
        "browser checks failed:\n{stdout}\n{stderr}"
    );
    server.stop().await;
}
