//! The queue survives its server: kill -9 in the middle of a sweep and start again, and the sweep
//! completes with no point lost and none stored twice; a graceful stop gives running points back.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use flapsweep::store::Store;
use serde_json::Value;

use crate::common::{databases, frequency_sweep, start};

/// `flapsweep serve` as a child process on a random port.
struct Process {
    child: Child,
    base: String,
}

fn spawn(database: &str, config: &std::path::Path) -> Process {
    let mut child = Command::new(env!("CARGO_BIN_EXE_flapsweep"))
        .args(["serve", "--bind", "127.0.0.1:0", "--workers", "1"])
        .arg("--database")
        .arg(database)
        .arg("--config")
        .arg(config)
        .env_remove("FLAPSWEEP_BIND")
        .env_remove("FLAPSWEEP_DATABASE")
        .env_remove("FLAPSWEEP_WORKERS")
        .env_remove("FLAPSWEEP_API_TOKEN")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("flapsweep serve starts");
    let stdout = child.stdout.take().expect("stdout");
    let mut line = String::new();
    BufReader::new(stdout)
        .read_line(&mut line)
        .expect("the server prints its address");
    let base = line
        .trim()
        .strip_prefix("listening on ")
        .unwrap_or_else(|| panic!("unexpected first line: {line}"))
        .to_string();
    Process { child, base }
}

async fn get_json(client: &reqwest::Client, url: String) -> Value {
    client
        .get(url)
        .send()
        .await
        .expect("GET")
        .json()
        .await
        .expect("json")
}

async fn sweep(client: &reqwest::Client, base: &str, id: i64) -> Value {
    get_json(client, format!("{base}/api/sweeps/{id}")).await
}

/// The sweep once completed, or as it is after a minute.
async fn until_completed(client: &reqwest::Client, base: &str, id: i64) -> Value {
    let mut done = Value::Null;
    for _ in 0..600 {
        done = sweep(client, base, id).await;
        if done["status"] == "completed" {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    done
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killed_server_resumes_without_loss_or_duplicates() {
    for db in databases("kill").await {
        let dir = tempfile::tempdir().expect("tempdir");
        let config = dir.path().join("server.toml");
        // Short leases so the restarted server reaps the dead one's claim within a second.
        std::fs::write(
            &config,
            format!(
                "lease_s = 1.0\npoll_s = 0.1\nmax_attempts = 5\nvehicles_dir = \"{}/configs/vehicles\"\n",
                env!("CARGO_MANIFEST_DIR")
            ),
        )
        .expect("config");
        let client = reqwest::Client::new();
        let freqs: Vec<f64> = (0..10).map(|i| 9.0 + 0.5 * i as f64).collect();
        let mut first = spawn(&db.url, &config);
        let r = client
            .post(format!("{}/api/sweeps", first.base))
            .json(&frequency_sweep("durable", &freqs))
            .send()
            .await
            .expect("POST");
        assert_eq!(r.status().as_u16(), 201);
        let id = r.json::<Value>().await.expect("json")["id"]
            .as_i64()
            .expect("id");
        // Wait for some points to finish, then kill -9 while one is running.
        loop {
            let v = sweep(&client, &first.base, id).await;
            if v["counts"]["done"].as_i64() >= Some(3) && v["counts"]["running"] == 1 {
                break;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        first.child.kill().expect("SIGKILL");
        let _ = first.child.wait();

        let store = Store::connect(&db.url).await.expect("store");
        let before = store.sweep(id).await.expect("read").expect("sweep");
        assert!(
            before.counts.done >= 3 && before.counts.done < 10,
            "{before:?}"
        );
        let mut second = spawn(&db.url, &config);
        let done = until_completed(&client, &second.base, id).await;
        second.child.kill().expect("stop");
        let _ = second.child.wait();
        assert_eq!(done["status"], "completed", "{}: {done}", db.name);
        assert_eq!(done["counts"]["done"], 10, "{}: {done}", db.name);
        assert_eq!(done["counts"]["failed"], 0, "{}: {done}", db.name);
        let points = store.points(id).await.expect("points");
        assert_eq!(points.len(), 10);
        for p in &points {
            assert_eq!(p.status, "done");
            assert_eq!(
                store.result_rows(&p.hash).await.expect("count"),
                1,
                "{}",
                p.hash
            );
        }
        assert_eq!(store.totals().await.expect("totals").results, 10);
        store.close().await;
    }
}

/// A graceful stop with a short deadline cancels the running point and gives it back to the
/// queue with its attempt uncounted; the next server finishes the sweep.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn graceful_stop_releases_running_points() {
    let db = databases("graceful").await.remove(0);
    let server = start(&db.url, |c| c.shutdown_grace_s = 0.01).await;
    let id = server
        .submit(&frequency_sweep("stop", &[9.0, 10.0, 11.0, 12.0]))
        .await;
    loop {
        let (_, v) = server.get(&format!("/api/sweeps/{id}")).await;
        if v["counts"]["running"] == 1 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    server.stop().await;
    let store = Store::connect(&db.url).await.expect("store");
    let points = store.points(id).await.expect("points");
    assert!(
        points
            .iter()
            .all(|p| p.status == "queued" || p.status == "done"),
        "{points:?}"
    );
    assert!(points
        .iter()
        .filter(|p| p.status == "queued")
        .all(|p| p.attempts == 0));
    store.close().await;
    let server = start(&db.url, |_| {}).await;
    let v = server.wait(id, Duration::from_secs(60)).await;
    assert_eq!(v["counts"]["done"], 4);
    server.stop().await;
}

/// An open event stream does not hold a shutdown back: the stream ends, the workers drain, and
/// the server stops within its grace period.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn open_event_stream_does_not_block_shutdown() {
    let db = databases("sse_stop").await.remove(0);
    let server = start(&db.url, |c| c.shutdown_grace_s = 0.5).await;
    // 40 points take about 12 s, longer than the stop is given below.
    let freqs: Vec<f64> = (0..40).map(|i| 9.0 + 0.1 * i as f64).collect();
    let id = server.submit(&frequency_sweep("watched", &freqs)).await;
    let mut events = server
        .client
        .get(server.url(&format!("/api/sweeps/{id}/events")))
        .send()
        .await
        .expect("events");
    assert!(events.chunk().await.expect("first event").is_some());
    tokio::time::timeout(Duration::from_secs(5), server.stop())
        .await
        .expect("the server stops although a client is still listening");
    // The stream was closed by the server.
    while let Ok(Some(_)) = events.chunk().await {}
    let store = Store::connect(&db.url).await.expect("store");
    let sweep = store.sweep(id).await.expect("read").expect("sweep");
    assert_eq!(sweep.counts.running, 0, "{sweep:?}");
    store.close().await;
}

/// Threshold refinement survives its server too: kill -9 while a refined point runs, start again,
/// and the refinement completes, converged, with every design stored once and one result each.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killed_server_resumes_a_refinement_without_adding_a_point_twice() {
    for db in databases("kill_refine").await {
        let dir = tempfile::tempdir().expect("tempdir");
        let config = dir.path().join("server.toml");
        std::fs::write(&config, "lease_s = 1.0\npoll_s = 0.1\nmax_attempts = 5\n").expect("config");
        let client = reqwest::Client::new();
        let grid = [12.5, 13.0, 13.5, 14.0, 14.5, 15.0, 15.5];
        let mut first = spawn(&db.url, &config);
        let post = |body: Value| {
            let (client, base) = (client.clone(), first.base.clone());
            async move {
                let r = client
                    .post(format!("{base}/api/sweeps"))
                    .json(&body)
                    .send()
                    .await
                    .expect("POST");
                assert_eq!(r.status().as_u16(), 201);
                r.json::<Value>().await.expect("json")["id"]
                    .as_i64()
                    .expect("id")
            }
        };
        // The grid first, for a weight between its 13.5 and 14 Hz points; the refined sweep then
        // finds its grid in the cache and spends its time refining.
        let plain = post(frequency_sweep("grid", &grid)).await;
        while sweep(&client, &first.base, plain).await["status"] != "completed" {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        let rows = get_json(
            &client,
            format!("{}/api/sweeps/{plain}/results", first.base),
        )
        .await;
        let thrust = |hz: f64| {
            rows["rows"]
                .as_array()
                .expect("rows")
                .iter()
                .find(|r| r["params"]["frequency_hz"] == hz)
                .and_then(|r| r["outputs"]["mean_thrust_gf"].as_f64())
                .expect("thrust")
        };
        let weight_g = 0.5 * (thrust(13.5) + thrust(14.0));
        let mut body = frequency_sweep("refined", &grid);
        body["refine"] = serde_json::json!({"output": "margin_gf", "weight_g": weight_g,
            "parameter": "frequency_hz", "tolerance": 0.001, "max_points": 30});
        let id = post(body).await;
        // Kill -9 while a refined point runs, after at least one is done.
        loop {
            let v = sweep(&client, &first.base, id).await;
            assert_ne!(
                v["status"], "completed",
                "refinement ended before the kill: {v}"
            );
            if v["counts"]["done"].as_i64() >= Some(8) && v["counts"]["running"] == 1 {
                break;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        first.child.kill().expect("SIGKILL");
        let _ = first.child.wait();
        let mut second = spawn(&db.url, &config);
        let done = until_completed(&client, &second.base, id).await;
        let report = get_json(
            &client,
            format!("{}/api/sweeps/{id}/feasibility", second.base),
        )
        .await;
        second.child.kill().expect("stop");
        let _ = second.child.wait();
        assert_eq!(done["status"], "completed", "{}: {done}", db.name);
        assert_eq!(
            report["refined"][0]["converged"], true,
            "{}: {report}",
            db.name
        );
        let store = Store::connect(&db.url).await.expect("store");
        let points = store.points(id).await.expect("points");
        let added = report["refined"][0]["points"].as_u64().expect("added");
        assert_eq!(points.len() as u64, 7 + added, "{}: {report}", db.name);
        let hashes: std::collections::BTreeSet<&str> =
            points.iter().map(|p| p.hash.as_str()).collect();
        assert_eq!(
            hashes.len(),
            points.len(),
            "{}: a design stored twice",
            db.name
        );
        for p in &points {
            assert_eq!(p.status, "done", "{}", db.name);
            assert_eq!(
                store.result_rows(&p.hash).await.expect("count"),
                1,
                "{}",
                p.hash
            );
        }
        store.close().await;
    }
}
