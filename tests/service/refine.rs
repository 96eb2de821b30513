//! Threshold refinement over HTTP with the real solver (cheap numerics): a 7-point frequency grid
//! refined to 0.01 Hz where thrust crosses a weight, checked against the points it stored (the
//! bracket's ends lie on either side of the weight) and against a fine grid at the tolerance's
//! step; and the refinement requests the service refuses, each naming its field.

use std::collections::BTreeSet;
use std::time::Duration;

use serde_json::{json, Value};

use crate::common::{cheap, databases, frequency_sweep, start, Server};

const GRID_HZ: [f64; 7] = [12.5, 13.0, 13.5, 14.0, 14.5, 15.0, 15.5];

/// Mean thrust of each done row, by frequency.
fn thrusts(results: &Value) -> Vec<(f64, f64)> {
    results["rows"]
        .as_array()
        .expect("rows")
        .iter()
        .filter(|r| r["status"] == "done")
        .map(|r| {
            (
                r["params"]["frequency_hz"].as_f64().expect("frequency"),
                r["outputs"]["mean_thrust_gf"].as_f64().expect("thrust"),
            )
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_refined_sweep_closes_in_on_the_threshold_and_agrees_with_a_fine_grid() {
    for db in databases("refine_threshold").await {
        let server = start(&db.url, |_| {}).await;
        // Two points first, for a weight whose crossing lies between 13.5 and 14 Hz, away from
        // both. The refined sweep finds them in the cache and solves its other five grid points,
        // so refinement starts while the grid is still running.
        let grid = server.submit(&frequency_sweep("grid", &[13.5, 14.0])).await;
        server.wait(grid, Duration::from_secs(120)).await;
        let (_, rows) = server.get(&format!("/api/sweeps/{grid}/results")).await;
        let at = |hz: f64, rows: &[(f64, f64)]| {
            rows.iter()
                .find(|(f, _)| *f == hz)
                .map(|(_, t)| *t)
                .expect("point")
        };
        let grid_rows = thrusts(&rows);
        let weight_g = 0.3 * at(13.5, &grid_rows) + 0.7 * at(14.0, &grid_rows);
        let mut body = frequency_sweep("refined", &GRID_HZ);
        body["refine"] = json!({"output": "margin_gf", "weight_g": weight_g,
                                "parameter": "frequency_hz", "tolerance": 0.01, "max_points": 40});
        let id = server.submit(&body).await;
        let done = server.wait(id, Duration::from_secs(120)).await;
        assert_eq!(done["counts"]["failed"], 0, "{}: {done}", db.name);
        let (_, report) = server.get(&format!("/api/sweeps/{id}/feasibility")).await;
        let refined = report["refined"].as_array().expect("refined");
        assert_eq!(refined.len(), 1, "{}: {report}", db.name);
        let t = &refined[0];
        let (lo, hi) = (
            t["bracket"][0].as_f64().unwrap(),
            t["bracket"][1].as_f64().unwrap(),
        );
        let value = t["value"].as_f64().unwrap();
        assert_eq!(t["converged"], true, "{t}");
        assert!(13.5 < lo && lo <= value && value <= hi && hi < 14.0, "{t}");
        assert!(hi - lo < 0.01, "{t}");
        // At most 8 more points reach 0.01 Hz from the grid's 0.5 Hz.
        let added = t["points"].as_u64().unwrap();
        eprintln!("{}: {added} points added: {value} in [{lo}, {hi}]", db.name);
        assert!(added <= 8, "{}: {added} points added", db.name);
        assert_eq!(done["points"].as_u64(), Some(7 + added), "{done}");
        // The bracket's ends are stored points on either side of the weight.
        let (_, rows) = server.get(&format!("/api/sweeps/{id}/results")).await;
        let rows_all = thrusts(&rows);
        assert!(
            at(lo, &rows_all) < weight_g && weight_g < at(hi, &rows_all),
            "{rows}"
        );
        let hashes: BTreeSet<&str> = rows["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["hash"].as_str().unwrap())
            .collect();
        assert_eq!(hashes.len() as u64, 7 + added, "a design stored twice");
        let crossing =
            fine_grid_crossing(&server, frequency_sweep("fine", &[]), value, weight_g).await;
        assert!(
            (crossing - value).abs() <= 0.01,
            "fine grid {crossing}, refined {value}"
        );
        server.stop().await;
    }
}

/// The crossing of `weight_g` on a fine grid of whole hundredths of a hertz around `value`
/// (±0.04 Hz): the sweep `body` (its `vary` replaced) solved, and the weight interpolated linearly
/// between the two neighbours that straddle it.
async fn fine_grid_crossing(server: &Server, mut body: Value, value: f64, weight_g: f64) -> f64 {
    let centre = (value * 100.0).round();
    let fine: Vec<f64> = (-4..=4).map(|k| (centre + f64::from(k)) / 100.0).collect();
    body["vary"] = json!({"frequency_hz": fine});
    let fine_id = server.submit(&body).await;
    server.wait(fine_id, Duration::from_secs(300)).await;
    let (_, fine_rows) = server
        .get(&format!("/api/sweeps/{fine_id}/results?sort=frequency_hz"))
        .await;
    thrusts(&fine_rows)
        .windows(2)
        .find(|w| (w[0].1 - weight_g) * (w[1].1 - weight_g) <= 0.0)
        .map(|w| w[0].0 + (weight_g - w[0].1) * (w[1].0 - w[0].0) / (w[1].1 - w[0].1))
        .expect("the fine grid crosses the weight")
}

/// The issue's anchor, with the seed's own numerics (no cheap settings): from the paper's 7-point
/// climb grid (12.5–15.5 Hz), the 23.2 g threshold to 0.01 Hz in at most 15 solves in all (a
/// fresh store, so none comes from the cache), agreeing with a fine grid at 0.01 Hz to the
/// tolerance. SQLite only: the backends' part is the test above.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_seed_climb_threshold_to_a_hundredth_of_a_hertz_takes_at_most_15_solves() {
    let db = databases("refine_seed").await.swap_remove(0);
    let server = start(&db.url, |c| c.workers = Some(2)).await;
    let seed_sweep =
        |name: &str| json!({"name": name, "base": "seed", "vary": {"frequency_hz": GRID_HZ}});
    let mut body = seed_sweep("climb, refined");
    body["refine"] = json!({"output": "margin_gf", "weight_g": 23.2, "parameter": "frequency_hz",
                            "tolerance": 0.01, "max_points": 40});
    let (status, submitted) = server.post("/api/sweeps", &body).await;
    assert_eq!(
        (status, &submitted["cached"]),
        (201, &json!(0)),
        "{submitted}"
    );
    let id = submitted["id"].as_i64().expect("id");
    let done = server.wait(id, Duration::from_secs(600)).await;
    let solves = done["points"].as_u64().expect("points");
    let (_, report) = server.get(&format!("/api/sweeps/{id}/feasibility")).await;
    let t = &report["refined"][0];
    let value = t["value"].as_f64().expect("value");
    let (lo, hi) = (
        t["bracket"][0].as_f64().expect("lo"),
        t["bracket"][1].as_f64().expect("hi"),
    );
    eprintln!("seed: {solves} solves, threshold {value} Hz in [{lo}, {hi}]");
    assert!(solves <= 15, "{solves} solves: {report}");
    assert_eq!(t["converged"], true, "{t}");
    assert!(hi - lo < 0.01 && lo <= value && value <= hi, "{t}");
    let crossing = fine_grid_crossing(&server, seed_sweep("fine"), value, 23.2).await;
    eprintln!("seed: fine grid crossing {crossing} Hz");
    assert!(
        (crossing - value).abs() <= 0.01,
        "fine grid {crossing}, refined {value}"
    );
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn refinement_requests_are_checked() {
    for db in databases("refine_requests").await {
        let server = start(&db.url, |c| {
            c.workers = Some(0);
            c.max_points_per_sweep = 50;
        })
        .await;
        let refine = json!({"output": "margin_gf", "weight_g": 23.2, "parameter": "frequency_hz",
                            "tolerance": 0.01, "max_points": 20});
        let with = |f: &dyn Fn(&mut Value)| {
            let mut body = json!({"name": "r", "base": "seed", "overrides": cheap(),
                                  "vary": {"frequency_hz": GRID_HZ}, "refine": refine.clone()});
            f(&mut body);
            body
        };
        let cases: Vec<(&str, Value)> = vec![
            (
                "refine.parameter",
                with(&|b| b["refine"]["parameter"] = json!("aspect_ratio")),
            ),
            (
                "refine",
                with(&|b| {
                    b["doe"] = json!("latin_hypercube");
                    b["samples"] = json!(5);
                    b["vary"] = json!({"frequency_hz": {"start": 12.0, "stop": 15.0, "count": 2}});
                }),
            ),
            (
                "refine.tolerance",
                with(&|b| b["refine"]["tolerance"] = json!(0)),
            ),
            (
                "refine.tolerance",
                with(&|b| b["refine"]["tolerance"] = json!(-0.5)),
            ),
            (
                "refine.max_points",
                with(&|b| b["refine"]["max_points"] = json!(44)),
            ),
            (
                "refine.output",
                with(&|b| b["refine"]["output"] = json!("lift_gf")),
            ),
            (
                "refine.target",
                with(&|b| b["refine"]["output"] = json!("mean_thrust_gf")),
            ),
            (
                "refine.weight_g",
                with(&|b| b["refine"]["weight_g"] = json!(-1)),
            ),
            (
                "refine.parameter",
                with(&|b| {
                    b["vary"] = json!({"elements": [4, 7]});
                    b["refine"]["parameter"] = json!("elements");
                }),
            ),
        ];
        for (field, body) in cases {
            let (status, v) = server.post("/api/sweeps", &body).await;
            assert_eq!(status, 422, "{}: {body} → {v}", db.name);
            assert_eq!(v["error"]["field"], field, "{}: {body} → {v}", db.name);
        }
        let (_, list) = server.get("/api/sweeps").await;
        assert_eq!(
            list["sweeps"].as_array().map(Vec::len),
            Some(0),
            "nothing stored: {list}"
        );
        // A valid one is taken.
        let (status, v) = server.post("/api/sweeps", &with(&|_| {})).await;
        assert_eq!(status, 201, "{v}");
        server.stop().await;
    }
}
