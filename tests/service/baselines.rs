//! Baselines end to end: a completed sweep pinned under a name, later sweeps compared with it
//! point by point (by varied values, whatever the sweep's name), the copy outliving its sweep,
//! the request errors; and `flapsweep regress --server`, whose drift table must be the one the
//! in-process run prints.

use std::process::{Command, Output};

use serde_json::{json, Value};

use crate::common::{cheap, databases, frequency_sweep, start, Server};
use crate::MINUTE;

/// A sweep's results by frequency: (frequency, output) → value, read from the results endpoint.
async fn outputs_by_frequency(server: &Server, id: i64, output: &str) -> Vec<(f64, f64)> {
    let (_, page) = server.get(&format!("/api/sweeps/{id}/results")).await;
    page["rows"]
        .as_array()
        .expect("rows")
        .iter()
        .map(|r| {
            (
                r["params"]["frequency_hz"].as_f64().expect("frequency"),
                r["outputs"][output].as_f64().expect("output"),
            )
        })
        .collect()
}

fn rows_where(comparison: &Value, frequency: f64) -> Vec<&Value> {
    comparison["rows"]
        .as_array()
        .expect("rows")
        .iter()
        .filter(|r| r["params"]["frequency_hz"].as_f64() == Some(frequency))
        .collect()
}

/// Pinned at 10 and 12 Hz with the thrust's tolerance 0.001 gf + 1 % and every other output's
/// zero. The same sweep resubmitted under another name (answered from the cache) compares with
/// no drift over 2 points × 16 outputs, and with `all=true` each thrust row carries the value of
/// both sweeps' results and the tolerance worked by hand. A sweep at 10 and 14 Hz with the film's
/// modulus at 3 GPa: at 10 Hz the thrust moves by less than 1 % (within) while outputs held to
/// zero drift; 12 Hz is missing and 14 Hz new. Deleting the pinned sweep changes nothing; deleting
/// the baseline makes it unknown.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pinned_baselines_compare_point_by_point() {
    for db in databases("baselines").await {
        let server = start(&db.url, |_| {}).await;
        let first = server.submit(&frequency_sweep("a", &[10.0, 12.0])).await;
        server.wait(first, MINUTE).await;
        let tolerances = json!({"default": {"abs": 0.0, "rel": 0.0},
                                "outputs": {"mean_thrust_gf": {"abs": 0.001, "rel": 0.01}}});
        let (status, pinned) = server
            .post(
                "/api/baselines",
                &json!({"name": "a-base", "sweep_id": first, "tolerances": tolerances}),
            )
            .await;
        assert_eq!(status, 201, "{}: {pinned}", db.name);
        assert_eq!(pinned["points"], 2);
        assert_eq!(pinned["tolerances"]["mean_thrust_gf"]["rel"], 0.01);
        assert_eq!(pinned["tolerances"]["power_mw"]["abs"], 0.0);
        let (_, list) = server.get("/api/baselines").await;
        assert_eq!(list["baselines"][0]["name"], "a-base", "{list}");

        let again = server
            .submit(&frequency_sweep("a again", &[12.0, 10.0]))
            .await;
        server.wait(again, MINUTE).await;
        let (status, same) = server
            .get(&format!("/api/sweeps/{again}/compare?baseline=a-base"))
            .await;
        assert_eq!(status, 200, "{same}");
        assert_eq!(
            (same["compared"].as_i64(), same["drifted"].as_i64()),
            (Some(32), Some(0)),
            "{same}"
        );
        assert_eq!(same["rows"].as_array().map(Vec::len), Some(0));
        let (_, all) = server
            .get(&format!(
                "/api/sweeps/{again}/compare?baseline=a-base&all=true"
            ))
            .await;
        assert_eq!(all["total"], 32);
        for (f, thrust) in outputs_by_frequency(&server, first, "mean_thrust_gf").await {
            let row = rows_where(&all, f)
                .into_iter()
                .find(|r| r["output"] == "mean_thrust_gf")
                .expect("a thrust row");
            assert_eq!(row["base"].as_f64(), Some(thrust));
            assert_eq!(row["now"].as_f64(), Some(thrust));
            let allowed = row["allowed"].as_f64().expect("allowed");
            assert!((allowed - (0.001 + 0.01 * thrust.abs())).abs() < 1e-12);
            assert_eq!(row["verdict"], "within");
        }

        let mut changed = frequency_sweep("stiffer film", &[10.0, 14.0]);
        changed["overrides"]["membrane_modulus_gpa"] = json!(3.0);
        let changed = server.submit(&changed).await;
        server.wait(changed, MINUTE).await;
        assert_eq!(server.delete(&format!("/api/sweeps/{first}")).await, 204);
        let (status, drift) = server
            .get(&format!("/api/sweeps/{changed}/compare?baseline=a-base"))
            .await;
        assert_eq!(status, 200, "{drift}");
        let base = outputs_by_frequency(&server, again, "mean_thrust_gf").await;
        let now = outputs_by_frequency(&server, changed, "mean_thrust_gf").await;
        let at = |points: &[(f64, f64)], f: f64| points.iter().find(|p| p.0 == f).map(|p| p.1);
        let (b, n) = (
            at(&base, 10.0).expect("10 Hz"),
            at(&now, 10.0).expect("10 Hz"),
        );
        assert!(
            n != b && (n - b).abs() <= 0.001 + 0.01 * b.abs(),
            "{b} → {n}"
        );
        let at_10 = rows_where(&drift, 10.0);
        assert!(
            at_10.iter().all(|r| r["output"] != "mean_thrust_gf"),
            "{drift}"
        );
        assert!(at_10
            .iter()
            .any(|r| r["output"] == "power_mw" && r["verdict"] == "drifted"));
        let whole = |f: f64| {
            rows_where(&drift, f)
                .iter()
                .map(|r| (r["output"].clone(), r["verdict"].clone()))
                .collect::<Vec<_>>()
        };
        assert_eq!(whole(12.0), [(Value::Null, json!("missing"))]);
        assert_eq!(whole(14.0), [(Value::Null, json!("new"))]);

        assert_eq!(server.delete("/api/baselines/a-base").await, 204);
        let (status, gone) = server
            .get(&format!("/api/sweeps/{changed}/compare?baseline=a-base"))
            .await;
        assert_eq!((status, &gone["error"]["field"]), (404, &json!("baseline")));
        server.stop().await;
    }
}

/// Every rejected baseline request answers its status with the field: a name taken, a name that
/// cannot go into a path, a negative tolerance, a tolerance of no output, an unknown key, a sweep
/// that does not exist or has not completed; a comparison without a baseline, with a bad `all`,
/// with an unknown baseline, or of a sweep still running.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn baseline_requests_are_checked() {
    let db = databases("baseline_errors").await.remove(0);
    let server = start(&db.url, |_| {}).await;
    let done = server.submit(&frequency_sweep("a", &[10.0])).await;
    server.wait(done, MINUTE).await;
    let (status, _) = server
        .post("/api/baselines", &json!({"name": "b", "sweep_id": done}))
        .await;
    assert_eq!(status, 201);
    let long = server
        .submit(&json!({"name": "long", "overrides": cheap(),
                        "vary": {"frequency_hz": {"start": 9.0, "stop": 14.0, "count": 12}}}))
        .await;
    let cases = [
        (json!({"name": "b", "sweep_id": done}), 409, "name"),
        (json!({"name": "a b", "sweep_id": done}), 422, "name"),
        (json!({"name": "", "sweep_id": done}), 422, "name"),
        (
            json!({"name": "c", "sweep_id": done, "tolerances": {"default": {"abs": -1.0, "rel": 0.0}}}),
            422,
            "tolerances.default",
        ),
        (
            json!({"name": "c", "sweep_id": done, "tolerances": {"default": {"abs": 0.0, "rel": 0.0},
                   "outputs": {"thrust": {"abs": 1.0, "rel": 0.0}}}}),
            422,
            "tolerances.outputs.thrust",
        ),
        (
            json!({"name": "c", "sweep_id": done, "colour": 1}),
            422,
            "colour",
        ),
        (json!({"name": "c", "sweep_id": 999}), 404, "sweep_id"),
        (json!({"name": "c", "sweep_id": long}), 409, "sweep_id"),
    ];
    for (body, status, field) in cases {
        let (got, v) = server.post("/api/baselines", &body).await;
        assert_eq!(
            (got, v["error"]["field"].as_str()),
            (status, Some(field)),
            "{body}: {v}"
        );
    }
    for (query, status, field) in [
        (format!("/api/sweeps/{done}/compare"), 400, "baseline"),
        (
            format!("/api/sweeps/{done}/compare?baseline=b&all=maybe"),
            400,
            "all",
        ),
        (
            format!("/api/sweeps/{done}/compare?baseline=nope"),
            404,
            "baseline",
        ),
        (format!("/api/sweeps/{long}/compare?baseline=b"), 409, "id"),
        ("/api/sweeps/x/compare?baseline=b".to_string(), 400, "id"),
    ] {
        let (got, v) = server.get(&query).await;
        assert_eq!(
            (got, v["error"]["field"].as_str()),
            (status, Some(field)),
            "{query}: {v}"
        );
    }
    let (_, list) = server.get("/api/baselines").await;
    assert_eq!(
        list["baselines"].as_array().map(Vec::len),
        Some(1),
        "{list}"
    );
    server.stop().await;
}

fn regress(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flapsweep"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("regress")
        .args(args)
        .output()
        .expect("flapsweep runs")
}

/// The drift table: its rows and its closing count, without the header naming the baseline.
fn table(out: &Output) -> Vec<String> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| l.starts_with('|') || l.contains(" drifted, ") || l.starts_with("no drift"))
        .map(str::to_string)
        .collect()
}

/// The quick suite with the film's modulus changed, in this process and on a server (twice: the
/// second time every point comes from its cache): the same drift table, row for row and digit
/// for digit, and exit 1 each time. Baselines written from both paths (`--update`) hold the same
/// designs and bit-identical outputs. Unchanged on the server it has no drift. A `--set` of a
/// field a sweep varies cannot go to a server and exits 2 naming it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn regress_over_http_prints_the_in_process_table() {
    for db in databases("regress_server").await {
        let server = start(&db.url, |c| c.workers = Some(2)).await;
        let base = server.base.clone();
        let dir = tempfile::tempdir().expect("temp dir");
        let written = [
            dir.path().join("local.json"),
            dir.path().join("remote.json"),
        ];
        let paths = written.clone();
        let runs = tokio::task::spawn_blocking(move || {
            let suite = "configs/regression/quick.toml";
            let set = ["--set", "membrane_modulus_gpa=3.0"];
            let local = regress(&[&[suite][..], &set].concat());
            let remote = regress(&[&[suite, "--server", &base][..], &set].concat());
            let cached = regress(&[&[suite, "--server", &base][..], &set].concat());
            let clean = regress(&[suite, "--server", &base]);
            let varied = regress(&[suite, "--server", &base, "--set", "vein_layout=none"]);
            let [to_local, to_remote] = paths.map(|p| p.to_string_lossy().into_owned());
            for args in [
                vec![suite, "--update", "--baseline", &to_local],
                vec![
                    suite,
                    "--server",
                    &base,
                    "--update",
                    "--baseline",
                    &to_remote,
                ],
            ] {
                assert_eq!(regress(&args).status.code(), Some(0), "{args:?}");
            }
            (local, remote, cached, clean, varied)
        })
        .await
        .expect("regress runs");
        let (local, remote, cached, clean, varied) = runs;
        assert_eq!(local.status.code(), Some(1));
        assert!(table(&local).len() > 3, "{:?}", table(&local));
        for run in [&remote, &cached] {
            assert_eq!(
                run.status.code(),
                Some(1),
                "{}",
                String::from_utf8_lossy(&run.stderr)
            );
            assert_eq!(table(run), table(&local), "{}", db.name);
        }
        assert_eq!(
            clean.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&clean.stdout)
        );
        assert_eq!(
            table(&clean),
            ["no drift: 7 points within their tolerances"]
        );
        let message = String::from_utf8_lossy(&varied.stderr);
        assert_eq!(varied.status.code(), Some(2), "{message}");
        assert!(
            message.contains("--set vein_layout: sweep 'veins and roll' varies"),
            "{message}"
        );
        server.stop().await;
    }
}
