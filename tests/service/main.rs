//! The sweep service end to end: real HTTP on a random port, real SQLite files, and PostgreSQL when
//! FLAPSWEEP_TEST_POSTGRES_URL is set. Points use cheap numerics (`common::cheap`) so the suite
//! stays fast; the physics of a point is tested in tests/validation.rs.

mod baselines;
mod browser;
mod common;
mod durability;
mod page;
mod refine;
mod requests;
mod store;
mod warm;
mod workers;

use std::collections::BTreeSet;
use std::time::Duration;

use common::{databases, frequency_sweep, start};
use flapsweep::store::Store;
use serde::Deserialize;
use serde_json::{json, Value};

pub(crate) const MINUTE: Duration = Duration::from_secs(60);

/// Submit → complete → results, on every backend: four frequencies, all done, thrust rising with
/// frequency (a physical check that the rows carry the right outputs: thrust grows with the square
/// of the flapping speed), the CSV export, sorting, filtering, and one point in full.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn submit_complete_and_read_results() {
    for db in databases("submit").await {
        let server = start(&db.url, |_| {}).await;
        let id = server
            .submit(&frequency_sweep("hover", &[9.0, 10.5, 12.0, 13.5]))
            .await;
        let sweep = server.wait(id, MINUTE).await;
        assert_eq!(sweep["status"], "completed", "{}: {sweep}", db.name);
        assert_eq!(sweep["counts"]["done"], 4, "{}: {sweep}", db.name);
        assert_eq!(sweep["progress"], 1.0);

        let (status, results) = server.get(&format!("/api/sweeps/{id}/results")).await;
        assert_eq!(status, 200);
        let rows = results["rows"].as_array().expect("rows");
        assert_eq!(rows.len(), 4);
        let thrust: Vec<f64> = rows
            .iter()
            .map(|r| r["outputs"]["mean_thrust_gf"].as_f64().expect("thrust"))
            .collect();
        assert!(
            thrust.windows(2).all(|w| w[1] > w[0]),
            "{}: thrust must rise with frequency: {thrust:?}",
            db.name
        );
        // The mechanism outputs are stored on both backends: a geometric angle between the chord
        // and the stroke, and a flexible tip's elastic speed.
        for r in rows {
            let geometric = r["outputs"]["mid_stroke_geometric_aoa_deg"].as_f64();
            let bending = r["outputs"]["tip_bending_velocity_m_s"].as_f64();
            assert!(
                geometric.is_some_and(|a| a > 0.0 && a < 90.0) && bending.is_some_and(|v| v > 0.0),
                "{}: {r}",
                db.name
            );
        }

        let (_, sorted) = server
            .get(&format!(
                "/api/sweeps/{id}/results?sort=mean_thrust_gf&order=desc&limit=2"
            ))
            .await;
        let top: Vec<f64> = sorted["rows"]
            .as_array()
            .expect("rows")
            .iter()
            .map(|r| r["params"]["frequency_hz"].as_f64().expect("f"))
            .collect();
        assert_eq!(top, vec![13.5, 12.0]);
        assert_eq!(sorted["total"], 4);

        let (_, filtered) = server
            .get(&format!(
                "/api/sweeps/{id}/results?filter=frequency_hz:ge:10,frequency_hz:lt:13"
            ))
            .await;
        assert_eq!(filtered["total"], 2, "{filtered}");

        let csv = server
            .text(&format!("/api/sweeps/{id}/results?format=csv"))
            .await;
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 5, "{csv}");
        assert!(lines[0].starts_with("point_id,index,hash,status,frequency_hz,mean_thrust_gf"));
        assert!(lines[1].contains(",done,9.0,"), "{}", lines[1]);

        let r = server
            .client
            .get(server.url(&format!(
                "/api/sweeps/{id}/plot.svg?x=frequency_hz&y=mean_thrust_gf&weight_g=12"
            )))
            .send()
            .await
            .expect("plot");
        assert_eq!(r.status().as_u16(), 200);
        assert_eq!(
            r.headers()["content-type"].to_str().ok(),
            Some("image/svg+xml")
        );
        let svg = r.text().await.expect("svg");
        assert!(
            svg.starts_with("<svg") && svg.contains("weight 12 g"),
            "{svg:.200}"
        );

        let hash = rows[0]["hash"].as_str().expect("hash");
        let (status, point) = server.get(&format!("/api/points/{hash}")).await;
        assert_eq!(status, 200);
        assert_eq!(point["design"]["frequency_hz"], 9.0);
        assert_eq!(
            point["result"]["mean_thrust_gf"],
            rows[0]["outputs"]["mean_thrust_gf"]
        );
        // The last cycle's histories: 300 samples per cycle.
        assert_eq!(
            point["history"]["thrust_gf"].as_array().map(Vec::len),
            Some(300)
        );
        server.stop().await;
    }
}

/// A sweep of the aspect ratio at constant area (`planform_hold = "area"`): each point keeps the
/// area and takes the length √(AR·S), so the points' designs differ in aspect ratio only and the
/// more slender wing is the longer one (R = √(3·3495.1) = 102.4 mm and √(6·3495.1) = 144.8 mm,
/// hand computed); both are solved.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn aspect_ratio_sweeps_at_constant_area() {
    for db in databases("constant_area").await {
        let server = start(&db.url, |_| {}).await;
        let mut overrides = common::cheap();
        overrides["planform_hold"] = json!("area");
        overrides["wing_area_mm2"] = json!(3495.1);
        let id = server
            .submit(&json!({
                "name": "aspect ratio at constant area",
                "overrides": overrides,
                "vary": {"aspect_ratio": [3.0, 6.0]},
            }))
            .await;
        let sweep = server.wait(id, MINUTE).await;
        assert_eq!(sweep["counts"]["done"], 2, "{}: {sweep}", db.name);
        let (_, results) = server.get(&format!("/api/sweeps/{id}/results")).await;
        for row in results["rows"].as_array().expect("rows") {
            let hash = row["hash"].as_str().expect("hash");
            let (_, point) = server.get(&format!("/api/points/{hash}")).await;
            let design = flapsweep::vehicle::design::Design::deserialize(&point["design"])
                .expect("a design");
            let expected_mm = if design.aspect_ratio == 3.0 {
                102.397_754
            } else {
                144.812_292
            };
            assert_eq!(design.wing_area_mm2, Some(3495.1));
            assert!(
                (design.wing_length() - expected_mm).abs() < 1e-6,
                "{}: AR {} gives {} mm",
                db.name,
                design.aspect_ratio,
                design.wing_length()
            );
            assert!((design.wing_area() - 3495.1).abs() < 1e-9);
        }
        server.stop().await;
    }
}

/// `section_model` is a sweep parameter like any other, on every backend: a sweep over both
/// models solves two points, each row and each point's design say which model it ran, and each
/// stored thrust is the one the library gives for that point's design (so the worker built the
/// finite-element sections for the fe point, whose thrust differs from the thin one's). The CSV
/// export carries the model as a column.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn section_model_is_a_sweep_parameter() {
    for db in databases("section_model").await {
        let server = start(&db.url, |_| {}).await;
        let id = server
            .submit(&json!({
                "name": "section models",
                "overrides": common::cheap(),
                "vary": {"section_model": ["thin", "fe"]},
            }))
            .await;
        let sweep = server.wait(id, MINUTE).await;
        assert_eq!(sweep["counts"]["done"], 2, "{}: {sweep}", db.name);
        let (_, results) = server.get(&format!("/api/sweeps/{id}/results")).await;
        let mut thrust_by_model = std::collections::BTreeMap::new();
        for row in results["rows"].as_array().expect("rows") {
            let model = row["params"]["section_model"].as_str().expect("model");
            let (_, point) = server
                .get(&format!(
                    "/api/points/{}",
                    row["hash"].as_str().expect("hash")
                ))
                .await;
            assert_eq!(point["design"]["section_model"], model, "{}", db.name);
            let design = flapsweep::vehicle::design::Design::deserialize(&point["design"])
                .expect("a design");
            let direct = flapsweep::vehicle::simulate::simulate(&design, &mut |_| true, &|| false)
                .expect("the point's design runs")
                .summary
                .mean_thrust_gf;
            let stored = row["outputs"]["mean_thrust_gf"].as_f64().expect("thrust");
            assert!(
                (stored - direct).abs() <= 1e-9 * direct,
                "{}: {model}: stored {stored}, library {direct}",
                db.name
            );
            thrust_by_model.insert(model.to_string(), stored);
        }
        let (thin, fe) = (thrust_by_model["thin"], thrust_by_model["fe"]);
        assert!((fe / thin - 1.0).abs() > 1e-3, "{}: {thin} {fe}", db.name);
        let csv = server
            .text(&format!("/api/sweeps/{id}/results?format=csv"))
            .await;
        assert!(
            csv.lines()
                .next()
                .is_some_and(|h| h.contains(",section_model,")),
            "{csv}"
        );
        assert!(csv.contains(",fe,") && csv.contains(",thin,"), "{csv}");
        server.stop().await;
    }
}

/// A resubmitted or overlapping sweep reuses finished points: the second sweep starts with the
/// three shared points done, only the two new ones are solved, and no result is stored twice.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn overlapping_sweeps_reuse_cached_points() {
    for db in databases("cache").await {
        let server = start(&db.url, |_| {}).await;
        let first = server
            .submit(&frequency_sweep("a", &[9.0, 10.0, 11.0]))
            .await;
        server.wait(first, MINUTE).await;
        let (status, second) = server
            .post(
                "/api/sweeps",
                &frequency_sweep("b", &[9.0, 10.0, 11.0, 12.0, 13.0]),
            )
            .await;
        assert_eq!(status, 201);
        assert_eq!(second["cached"], 3, "{}: {second}", db.name);
        let id = second["id"].as_i64().expect("id");
        let done = server.wait(id, MINUTE).await;
        assert_eq!(done["counts"]["done"], 5);
        let metrics = server.text("/metrics").await;
        assert!(
            metrics.contains("flapsweep_solves_total{outcome=\"ok\"} 5\n"),
            "{}: five solves, not eight:\n{metrics}",
            db.name
        );
        assert!(metrics.contains("flapsweep_results 5\n"), "{metrics}");
        let (_, results) = server.get(&format!("/api/sweeps/{id}/results")).await;
        let store = Store::connect(&db.url).await.expect("store");
        for row in results["rows"].as_array().expect("rows") {
            let hash = row["hash"].as_str().expect("hash");
            assert_eq!(store.result_rows(hash).await.expect("count"), 1);
        }
        store.close().await;
        server.stop().await;
    }
}

/// Cancelling stops a sweep: its queued points are cancelled at once, the running one stops at its
/// next time step, nothing is left queued or running; resubmitting it resumes from what finished.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_then_resume() {
    for db in databases("cancel").await {
        let server = start(&db.url, |_| {}).await;
        let freqs: Vec<f64> = (0..16).map(|i| 9.0 + 0.3 * i as f64).collect();
        let body = frequency_sweep("long", &freqs);
        let id = server.submit(&body).await;
        // Let at least one point finish.
        loop {
            let (_, v) = server.get(&format!("/api/sweeps/{id}")).await;
            if v["counts"]["done"].as_i64() >= Some(1) {
                break;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        let (status, cancelled) = server
            .post(&format!("/api/sweeps/{id}/cancel"), &json!({}))
            .await;
        assert_eq!(status, 200, "{cancelled}");
        assert_eq!(cancelled["status"], "cancelled");
        tokio::time::sleep(Duration::from_millis(500)).await;
        let (_, v) = server.get(&format!("/api/sweeps/{id}")).await;
        let c = &v["counts"];
        assert_eq!(c["queued"], 0, "{}: {v}", db.name);
        assert_eq!(c["running"], 0, "{}: {v}", db.name);
        let done = c["done"].as_i64().expect("done");
        assert!((1..16).contains(&done), "{v}");
        assert_eq!(c["cancelled"].as_i64(), Some(16 - done), "{v}");
        // Resume: the same sweep again.
        let (status, again) = server.post("/api/sweeps", &body).await;
        assert_eq!(status, 201);
        // The point running at the cancel may have finished into the cache before its next
        // heartbeat told it to stop; it is a valid result and is reused.
        let cached = again["cached"].as_i64().expect("cached");
        assert!(cached == done || cached == done + 1, "{done} done: {again}");
        let again = server
            .wait(again["id"].as_i64().expect("id"), 2 * MINUTE)
            .await;
        assert_eq!(again["counts"]["done"], 16);
        // A finished sweep is left as it is: cancelling it is a conflict naming its status.
        let again_id = again["id"].as_i64().expect("id");
        let (status, e) = server
            .post(&format!("/api/sweeps/{again_id}/cancel"), &json!({}))
            .await;
        assert_eq!(status, 409, "{e}");
        assert_eq!(e["error"]["field"], "status");
        assert!(e["error"]["message"]
            .as_str()
            .unwrap_or("")
            .contains("already completed"));
        let (_, still) = server.get(&format!("/api/sweeps/{again_id}")).await;
        assert_eq!(still["status"], "completed", "{still}");
        assert_eq!(still["counts"]["done"], 16);
        let (status, _) = server
            .post(&format!("/api/sweeps/{id}/cancel"), &json!({}))
            .await;
        assert_eq!(status, 409, "a cancelled sweep stays cancelled");
        // Deleting the first sweep keeps the results as cache.
        let r = server
            .client
            .delete(server.url(&format!("/api/sweeps/{id}")))
            .send()
            .await
            .expect("delete");
        assert_eq!(r.status().as_u16(), 204);
        let (status, _) = server.get(&format!("/api/sweeps/{id}")).await;
        assert_eq!(status, 404);
        let (_, third) = server.post("/api/sweeps", &body).await;
        assert_eq!(third["cached"], 16);
        server.stop().await;
    }
}

/// Eight clients submit overlapping sweeps at once: every submission is accepted with its own id,
/// all complete, and each distinct design is stored exactly once.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn concurrent_submissions() {
    for db in databases("concurrent").await {
        let server = start(&db.url, |c| c.workers = Some(2)).await;
        let mut tasks = Vec::new();
        for k in 0..8 {
            let client = server.client.clone();
            let url = server.url("/api/sweeps");
            // Sweeps k and k+1 share a frequency: 9 distinct designs in all.
            let body = frequency_sweep(
                &format!("c{k}"),
                &[9.0 + 0.5 * k as f64, 9.5 + 0.5 * k as f64],
            );
            tasks.push(tokio::spawn(async move {
                let r = client.post(url).json(&body).send().await.expect("POST");
                assert_eq!(r.status().as_u16(), 201);
                r.json::<Value>().await.expect("json")["id"]
                    .as_i64()
                    .expect("id")
            }));
        }
        let mut ids = BTreeSet::new();
        for t in tasks {
            ids.insert(t.await.expect("task"));
        }
        assert_eq!(ids.len(), 8);
        let mut hashes = BTreeSet::new();
        for &id in &ids {
            server.wait(id, 2 * MINUTE).await;
            let (_, r) = server.get(&format!("/api/sweeps/{id}/results")).await;
            for row in r["rows"].as_array().expect("rows") {
                assert_eq!(row["status"], "done", "{}: {row}", db.name);
                hashes.insert(row["hash"].as_str().expect("hash").to_string());
            }
        }
        assert_eq!(hashes.len(), 9);
        let store = Store::connect(&db.url).await.expect("store");
        for h in &hashes {
            assert_eq!(store.result_rows(h).await.expect("count"), 1, "{h}");
        }
        assert_eq!(store.totals().await.expect("totals").results, 9);
        store.close().await;
        server.stop().await;
    }
}

/// Feasibility from stored thrusts, checked by hand: margins, verdicts and climb acceleration per
/// point, and the crossing frequency interpolated linearly between the two points that straddle
/// the weight; without weight_g each design's own mass model is used.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn feasibility_thresholds() {
    for db in databases("feasibility").await {
        let server = start(&db.url, |_| {}).await;
        let id = server
            .submit(&frequency_sweep("climb", &[12.0, 13.0, 14.0, 15.0]))
            .await;
        server.wait(id, MINUTE).await;
        let (_, results) = server.get(&format!("/api/sweeps/{id}/results")).await;
        let thrust: Vec<(f64, f64, f64)> = results["rows"]
            .as_array()
            .expect("rows")
            .iter()
            .map(|r| {
                (
                    r["params"]["frequency_hz"].as_f64().expect("f"),
                    r["outputs"]["mean_thrust_gf"].as_f64().expect("t"),
                    r["outputs"]["vehicle_mass_g"].as_f64().expect("m"),
                )
            })
            .collect();
        // A weight between the 13 and 14 Hz thrusts, so the crossing is there.
        let weight = 0.5 * (thrust[1].1 + thrust[2].1);
        let (status, f) = server
            .get(&format!("/api/sweeps/{id}/feasibility?weight_g={weight}"))
            .await;
        assert_eq!(status, 200, "{f}");
        let expected = 13.0 + (weight - thrust[1].1) / (thrust[2].1 - thrust[1].1);
        let t = &f["thresholds"];
        assert_eq!(t.as_array().map(Vec::len), Some(1), "{f}");
        assert_eq!(t[0]["parameter"], "frequency_hz");
        assert_eq!(t[0]["direction"], "rising");
        assert!(
            (t[0]["value"].as_f64().expect("value") - expected).abs() < 1e-9,
            "{f}"
        );
        let p = &f["points"][3];
        let margin = thrust[3].1 - weight;
        assert!((p["margin_gf"].as_f64().expect("m") - margin).abs() < 1e-9);
        assert!((p["margin_pct"].as_f64().expect("p") - 100.0 * margin / weight).abs() < 1e-9);
        assert!(
            (p["climb_acceleration_m_s2"].as_f64().expect("a") - 9.80665 * margin / weight).abs()
                < 1e-9
        );
        assert_eq!(p["verdict"], "climb");
        assert_eq!(f["points"][0]["verdict"], "insufficient");
        // A margin of 100 % asks for twice the weight: no point climbs.
        let (_, m) = server
            .get(&format!(
                "/api/sweeps/{id}/feasibility?weight_g={weight}&margin_pct=100"
            ))
            .await;
        assert_eq!(m["climbing_points"], 0, "{m}");
        // The vehicle's own mass model.
        let (_, own) = server.get(&format!("/api/sweeps/{id}/feasibility")).await;
        assert_eq!(own["points"][0]["weight_g"].as_f64(), Some(thrust[0].2));
        assert!(
            (thrust[0].2 - 23.14).abs() < 0.05,
            "seed mass {}",
            thrust[0].2
        );
        server.stop().await;
    }
}

/// Server-sent events report progress and end with the final state.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn progress_events_end_with_the_final_state() {
    let db = databases("events").await.remove(0);
    let server = start(&db.url, |_| {}).await;
    let id = server.submit(&frequency_sweep("sse", &[9.0, 10.0])).await;
    let mut r = server
        .client
        .get(server.url(&format!("/api/sweeps/{id}/events")))
        .send()
        .await
        .expect("events");
    assert_eq!(
        r.headers()["content-type"].to_str().ok(),
        Some("text/event-stream")
    );
    let mut text = String::new();
    let deadline = tokio::time::Instant::now() + MINUTE;
    while !text.contains("event: end") {
        let chunk = tokio::time::timeout_at(deadline, r.chunk())
            .await
            .expect("events arrive in time")
            .expect("chunk")
            .expect("stream open until end");
        text.push_str(&String::from_utf8_lossy(&chunk));
    }
    let end = text
        .split("event: end\ndata: ")
        .nth(1)
        .and_then(|s| s.lines().next())
        .expect("end data");
    let v: Value = serde_json::from_str(end).expect("json");
    assert_eq!(v["status"], "completed");
    assert_eq!(v["counts"]["done"], 2);
    server.stop().await;
}

/// With a token configured, writing endpoints need it and reading ones do not; a non-loopback
/// address without a token is refused at start.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn token_guards_writes() {
    let db = databases("token").await.remove(0);
    let server = start(&db.url, |c| c.api_token = Some("s3cret".into())).await;
    let body = frequency_sweep("t", &[10.0]);
    let (status, v) = server.post("/api/sweeps", &body).await;
    assert_eq!(status, 401, "{v}");
    assert_eq!(v["error"]["field"], "authorization");
    let r = server
        .client
        .post(server.url("/api/sweeps"))
        .bearer_auth("wrong")
        .json(&body)
        .send()
        .await
        .expect("POST");
    assert_eq!(r.status().as_u16(), 401);
    let r = server
        .client
        .post(server.url("/api/sweeps"))
        .bearer_auth("s3cret")
        .json(&body)
        .send()
        .await
        .expect("POST");
    assert_eq!(r.status().as_u16(), 201);
    let (status, _) = server.get("/api/sweeps").await;
    assert_eq!(status, 200);
    server.stop().await;

    let config = flapsweep::service::ServerConfig {
        bind: "0.0.0.0:0".into(),
        database: db.url.clone(),
        ..Default::default()
    };
    let refused = flapsweep::service::run(
        config,
        std::sync::Arc::new(flapsweep::service::worker::FsiSolver::default()),
        |_| {},
        async {},
    )
    .await;
    assert!(
        matches!(
            refused,
            Err(flapsweep::service::ServiceError::OpenWithoutToken(_))
        ),
        "{refused:?}"
    );
}

/// Health, metrics and the OpenAPI document answer.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_metrics_and_openapi() {
    let db = databases("health").await.remove(0);
    let server = start(&db.url, |_| {}).await;
    let (status, h) = server.get("/healthz").await;
    assert_eq!(status, 200);
    assert_eq!(h["status"], "ok");
    assert_eq!(h["database"], "sqlite");
    let metrics = server.text("/metrics").await;
    for series in [
        "flapsweep_queue_depth 0",
        "flapsweep_points{status=\"done\"} 0",
        "flapsweep_solve_seconds_count 0",
    ] {
        assert!(metrics.contains(series), "{series} missing:\n{metrics}");
    }
    let (status, doc) = server.get("/api/openapi.json").await;
    assert_eq!(status, 200);
    let paths = doc["paths"].as_object().expect("paths");
    for path in [
        "/api/sweeps",
        "/api/sweeps/{id}",
        "/api/sweeps/{id}/cancel",
        "/api/sweeps/{id}/events",
        "/api/sweeps/{id}/results",
        "/api/sweeps/{id}/feasibility",
        "/api/sweeps/{id}/plot.svg",
        "/api/points/{hash}",
        "/healthz",
        "/metrics",
    ] {
        assert!(
            paths.contains_key(path),
            "{path} missing from the OpenAPI document"
        );
    }
    server.stop().await;
}

/// The routes, the OpenAPI document and docs/api.md agree: every operation docs/api.md heads a
/// section with is in the document and nothing else is, and every documented operation is
/// routed (none falls through to the 404 for unknown paths or the 405 for unknown methods).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_route_is_documented() {
    let db = databases("routes").await.remove(0);
    let server = start(&db.url, |c| c.api_token = Some("s3cret".into())).await;
    let (_, doc) = server.get("/api/openapi.json").await;
    let mut documented = BTreeSet::new();
    for (path, item) in doc["paths"].as_object().expect("paths") {
        for method in item.as_object().expect("path item").keys() {
            documented.insert(format!("{} {path}", method.to_uppercase()));
        }
    }
    let api_md = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/api.md"))
        .expect("docs/api.md");
    let mut headed = BTreeSet::new();
    for line in api_md.lines().filter(|l| l.starts_with("## ")) {
        for part in line.split('`').skip(1).step_by(2) {
            if part.starts_with("GET ") || part.starts_with("POST ") || part.starts_with("DELETE ")
            {
                headed.insert(part.to_string());
            }
        }
    }
    assert_eq!(documented, headed, "OpenAPI document against docs/api.md");
    for operation in &documented {
        let (method, path) = operation.split_once(' ').expect("METHOD PATH");
        let path = path
            .replace("{id}", "999999")
            .replace("{hash}", &"0".repeat(64))
            .replace("{name}", "none");
        let method = reqwest::Method::from_bytes(method.as_bytes()).expect("method");
        let r = server
            .client
            .request(method, server.url(&path))
            .send()
            .await
            .expect("request");
        let status = r.status().as_u16();
        let body: Value = r.json().await.unwrap_or(Value::Null);
        assert_ne!(status, 405, "{operation}: {body}");
        assert_ne!(
            body["error"]["field"], "path",
            "{operation} is not routed: {body}"
        );
    }
    // The token guards the writing methods only: another method is still a plain 405.
    let r = server
        .client
        .delete(server.url("/api/sweeps"))
        .send()
        .await
        .expect("DELETE");
    assert_eq!(r.status().as_u16(), 405);
    let r = server
        .client
        .get(server.url("/api/sweeps/1/cancel"))
        .send()
        .await
        .expect("GET");
    assert_eq!(r.status().as_u16(), 405);
    server.stop().await;
}
