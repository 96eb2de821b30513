//! Warm starts over HTTP with the real solver (cheap numerics, but the seed's three cycles from
//! rest): a warm-start sweep chains its points, each from the one solved before it, stops them
//! after two cycles, records where each started, and reaches the cold sweep's results; a cold
//! sweep of the same grid takes nothing from the warm one's cache.

use std::time::Duration;

use serde_json::{json, Value};

use crate::common::{cheap, databases, start};

const GRID_HZ: [f64; 9] = [13.0, 13.25, 13.5, 13.75, 14.0, 14.25, 14.5, 14.75, 15.0];

fn sweep(name: &str, warm_start: bool) -> Value {
    let mut overrides = cheap();
    overrides["min_cycles"] = json!(3);
    overrides["max_cycles"] = json!(8);
    json!({
        "name": name,
        "base": "seed",
        "overrides": overrides,
        "vary": {"frequency_hz": GRID_HZ},
        "warm_start": warm_start,
    })
}

/// The done rows of a results page, by index.
fn rows(results: &Value) -> Vec<Value> {
    let mut rows: Vec<Value> = results["rows"].as_array().expect("rows").clone();
    rows.sort_by_key(|r| r["index"].as_i64());
    assert!(rows.iter().all(|r| r["status"] == "done"), "{results}");
    rows
}

/// With one worker the chain is determined: point k starts from point k − 1, the nearest solved.
/// Thrust within 0.1 % of the cold run's, the other outputs within 1 % (the mean pitch moment, a
/// hundredth of a percent of its peak, against the peak).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_warm_start_sweep_chains_its_points_and_reaches_the_cold_results() {
    for db in databases("warm_start").await {
        let server = start(&db.url, |_| {}).await;
        let warm_id = server.submit(&sweep("warm", true)).await;
        server.wait(warm_id, Duration::from_secs(180)).await;
        let (status, cold) = server.post("/api/sweeps", &sweep("cold", false)).await;
        assert_eq!(status, 201, "{cold}");
        assert_eq!(
            cold["cached"], 0,
            "{}: a cold sweep took warm results: {cold}",
            db.name
        );
        let cold_id = cold["id"].as_i64().expect("id");
        server.wait(cold_id, Duration::from_secs(180)).await;
        let (_, warm_rows) = server.get(&format!("/api/sweeps/{warm_id}/results")).await;
        let (_, cold_rows) = server.get(&format!("/api/sweeps/{cold_id}/results")).await;
        let (warm_rows, cold_rows) = (rows(&warm_rows), rows(&cold_rows));
        assert_eq!(warm_rows.len(), GRID_HZ.len());
        for (k, (w, c)) in warm_rows.iter().zip(&cold_rows).enumerate() {
            let (wo, co) = (&w["outputs"], &c["outputs"]);
            assert_eq!(co["warm_start_from"], Value::Null, "{c}");
            assert_eq!(co["cycles"], 3, "{}: cold {c}", db.name);
            if k == 0 {
                assert_eq!(wo["warm_start_from"], Value::Null, "{w}");
                continue;
            }
            assert_eq!(
                wo["warm_start_from"],
                warm_rows[k - 1]["hash"],
                "{}: {w}",
                db.name
            );
            assert_eq!(wo["cycles"], 2, "{}: {w}", db.name);
            let value = |o: &Value, name: &str| o[name].as_f64().expect(name);
            for (name, limit, scale) in [
                ("mean_thrust_gf", 1e-3, "mean_thrust_gf"),
                ("mean_pitch_nmm", 1e-2, "peak_pitch_nmm"),
                ("peak_pitch_nmm", 1e-2, "peak_pitch_nmm"),
                ("power_mw", 1e-2, "power_mw"),
                ("tip_displacement_mm", 1e-2, "tip_displacement_mm"),
                ("pitch_amplitude_deg", 1e-2, "pitch_amplitude_deg"),
                ("mid_stroke_aoa_deg", 1e-2, "mid_stroke_aoa_deg"),
            ] {
                let difference = (value(wo, name) - value(co, name)).abs() / value(co, scale).abs();
                assert!(
                    difference <= limit,
                    "{} {} Hz {name}: warm {} cold {}",
                    db.name,
                    GRID_HZ[k],
                    wo[name],
                    co[name]
                );
            }
        }
        // The CSV names the source too.
        let csv = server
            .text(&format!("/api/sweeps/{warm_id}/results?format=csv"))
            .await;
        let source = warm_rows[0]["hash"].as_str().expect("hash");
        assert!(
            csv.lines()
                .next()
                .is_some_and(|h| h.contains(",warm_start_from,")),
            "{csv}"
        );
        assert!(csv.contains(&format!(",{source},")), "{csv}");
        // A warm-start sweep resubmitted takes the warm results from the cache.
        let (_, again) = server.post("/api/sweeps", &sweep("warm again", true)).await;
        assert_eq!(again["cached"], GRID_HZ.len(), "{}: {again}", db.name);
        server.stop().await;
    }
}
