//! `flapsweep worker` processes on one store: an API that solves nothing (`--workers 0`), worker
//! processes that share its points, one killed with -9 and one drained by SIGTERM, every point
//! stored once with the worker that solved it; a worker of another solver version leaves points
//! alone; and the stores a worker refuses, without writing to them.

use std::collections::BTreeMap;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use sqlx::Row;

use crate::common::{cheap, databases, start, Server};

/// The default lease (`service::worker::DEFAULT_LEASE_S`), which these tests run with.
const LEASE_S: f64 = 6.0;

/// A worker process; its log is kept (piped) only when `log`, since a pipe nobody reads would
/// block it once full.
fn worker(database: &str, extra: &[&str], log: bool) -> Child {
    Command::new(env!("CARGO_BIN_EXE_flapsweep"))
        .args([
            "worker",
            "--database",
            database,
            "--concurrency",
            "1",
            "--poll-s",
            "0.2",
        ])
        .args(extra)
        .env_remove("FLAPSWEEP_DATABASE")
        .env("RUST_LOG", "flapsweep=info")
        .stdout(Stdio::null())
        .stderr(if log { Stdio::piped() } else { Stdio::null() })
        .spawn()
        .expect("flapsweep worker starts")
}

fn worker_output(database: &str, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flapsweep"))
        .args(["worker", "--database", database])
        .args(extra)
        .env_remove("FLAPSWEEP_DATABASE")
        .output()
        .expect("flapsweep worker runs")
}

/// A cheap sweep of `n` points over frequency.
fn sweep_of(name: &str, n: usize) -> Value {
    let frequencies: Vec<f64> = (0..n).map(|i| 9.0 + 5.0 * i as f64 / n as f64).collect();
    json!({"name": name, "overrides": cheap(), "vary": {"frequency_hz": frequencies}})
}

async fn pool(url: &str) -> sqlx::AnyPool {
    sqlx::any::install_default_drivers();
    let url = if url.starts_with("sqlite://") {
        format!("{url}?mode=rw")
    } else {
        url.to_string()
    };
    sqlx::AnyPool::connect(&url)
        .await
        .expect("the test reads the store")
}

/// Results per worker process id, read from the `worker` field of the results (host-PID-time).
async fn shares(server: &Server, id: i64) -> (usize, BTreeMap<u32, usize>) {
    let (_, page) = server
        .get(&format!("/api/sweeps/{id}/results?limit=1000"))
        .await;
    let mut done = 0;
    let mut by_pid = BTreeMap::new();
    for row in page["rows"].as_array().expect("rows") {
        if row["status"] != "done" {
            continue;
        }
        done += 1;
        let worker = row["outputs"]["worker"]
            .as_str()
            .expect("a worker recorded");
        let pid: u32 = worker
            .rsplit('-')
            .nth(1)
            .and_then(|p| p.parse().ok())
            .expect("host-pid-time");
        *by_pid.entry(pid).or_insert(0) += 1;
    }
    (done, by_pid)
}

async fn completed(server: &Server, id: i64) -> bool {
    server.get(&format!("/api/sweeps/{id}")).await.1["status"] == "completed"
}

fn signal(child: &Child, name: &str) {
    let status = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
}

/// Three workers on PostgreSQL (and two on one SQLite file) share a 60-point (20-point) sweep of
/// an API with no workers. One is killed with -9 once it has stored a result and holds a point;
/// one is stopped with SIGTERM and exits 0. Every point ends done with exactly one result row,
/// each worker's share is in the results' `worker` field, and the killed worker's point is done
/// within 1.5 leases plus 4 s of the kill (the reaper runs every half lease; the 4 s are a cheap
/// point's solve and the claim poll on a loaded machine).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn workers_share_a_sweep_and_survive_kill_and_drain() {
    for db in databases("workers").await {
        let (n, count) = if db.name == "postgres" {
            (60, 3)
        } else {
            (20, 2)
        };
        let server = start(&db.url, |c| c.workers = Some(0)).await;
        let id = server.submit(&sweep_of("shared", n)).await;
        let mut workers: Vec<Child> = (0..count).map(|_| worker(&db.url, &[], false)).collect();
        let store = pool(&db.url).await;
        // The API's /metrics lists every worker pool once they have registered.
        wait_for_live_workers(&server, count, db.name).await;
        let held = point_held_after_a_result(&server, &store, id, workers[0].id(), db.name).await;
        signal(&workers[0], "KILL");
        let killed_at = Instant::now();
        let _ = workers[0].wait();
        if count == 3 {
            signal(&workers[1], "TERM");
            let status = workers[1].wait().expect("wait");
            assert!(
                status.success(),
                "{}: a drained worker exits 0: {status}",
                db.name
            );
        }
        let rerun_s = seconds_until_done(&server, &store, id, held, killed_at, db.name).await;
        eprintln!(
            "{}: the killed worker's point was done {rerun_s:.1} s after the kill",
            db.name
        );
        assert!(
            rerun_s <= 1.5 * LEASE_S + 4.0,
            "{}: the killed worker's point took {rerun_s:.1} s",
            db.name
        );
        let (done, by_pid) = shares(&server, id).await;
        assert_eq!(done, n, "{}", db.name);
        assert_eq!(by_pid.values().sum::<usize>(), n);
        for w in &workers {
            assert!(
                by_pid.get(&w.id()).copied().unwrap_or(0) > 0,
                "{}: worker {} has no share: {by_pid:?}",
                db.name,
                w.id()
            );
        }
        let rows: i64 = sqlx::query(
            "SELECT COUNT(*) AS n FROM results WHERE point_hash IN (SELECT point_hash FROM points WHERE sweep_id = $1)",
        )
        .bind(id)
        .fetch_one(&store)
        .await
        .expect("count")
        .try_get("n")
        .expect("n");
        assert_eq!(rows, n as i64, "{}: one result row per point", db.name);
        for w in &mut workers {
            if matches!(w.try_wait(), Ok(None)) {
                signal(w, "TERM");
                let _ = w.wait();
            }
        }
        store.close().await;
        server.stop().await;
    }
}

/// Waits until the API's /metrics counts `count` live worker pools.
async fn wait_for_live_workers(server: &Server, count: usize, db: &str) {
    let live = format!("flapsweep_live_workers {count}\n");
    let started = Instant::now();
    while !server.text("/metrics").await.contains(&live) {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "{db}: {live} never shown"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// The id of a point `victim` holds once it has stored a result of sweep `id`.
async fn point_held_after_a_result(
    server: &Server,
    store: &sqlx::AnyPool,
    id: i64,
    victim: u32,
    db: &str,
) -> i64 {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        assert!(
            Instant::now() < deadline,
            "{db}: the victim never held a point"
        );
        let (_, by_pid) = shares(server, id).await;
        let rows = sqlx::query(
            "SELECT id FROM points WHERE sweep_id = $1 AND status = 'running' AND lease_owner LIKE $2",
        )
        .bind(id)
        .bind(format!("%-{victim}-%"))
        .fetch_all(store)
        .await
        .expect("query");
        if by_pid.get(&victim).copied().unwrap_or(0) > 0 && !rows.is_empty() {
            return rows[0].try_get::<i64, _>("id").expect("id");
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Seconds from `since` until point `held` is done, after which it waits for the whole sweep.
async fn seconds_until_done(
    server: &Server,
    store: &sqlx::AnyPool,
    id: i64,
    held: i64,
    since: Instant,
    db: &str,
) -> f64 {
    let mut rerun_s = None;
    while rerun_s.is_none() || !completed(server, id).await {
        assert!(
            since.elapsed() < Duration::from_secs(120),
            "{db}: the sweep stalled"
        );
        if rerun_s.is_none() {
            let status: String = sqlx::query("SELECT status FROM points WHERE id = $1")
                .bind(held)
                .fetch_one(store)
                .await
                .expect("query")
                .try_get("status")
                .expect("status");
            if status == "done" {
                rerun_s = Some(since.elapsed().as_secs_f64());
            }
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    rerun_s.unwrap_or(f64::INFINITY)
}

/// Points submitted under another solver version are left queued by a worker of this one, which
/// says so in its log, serves its own /metrics (`--metrics-bind`) while it idles, and exits 0
/// once idle for `--exit-when-idle`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_leaves_other_versions_points_alone() {
    let db = databases("worker_version").await.remove(0);
    let server = start(&db.url, |c| c.workers = Some(0)).await;
    let id = server.submit(&sweep_of("old", 3)).await;
    let store = pool(&db.url).await;
    sqlx::query("UPDATE points SET solver_version = '0.0.0+another' WHERE sweep_id = $1")
        .bind(id)
        .execute(&store)
        .await
        .expect("update");
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port();
    let bind = format!("127.0.0.1:{port}");
    let child = worker(
        &db.url,
        &["--exit-when-idle", "6", "--metrics-bind", &bind],
        true,
    );
    // Its own /metrics while it idles: the three points queued, and itself among the live pools.
    let client = reqwest::Client::new();
    let started = Instant::now();
    let metrics = loop {
        let text = match client.get(format!("http://{bind}/metrics")).send().await {
            Ok(r) => r.text().await.unwrap_or_default(),
            Err(_) => String::new(),
        };
        if text.contains("flapsweep_live_workers 1\n") {
            break text;
        }
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "no metrics at {bind}: {text}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert!(metrics.contains("flapsweep_queue_depth 3\n"), "{metrics}");
    let out = child.wait_with_output_ok();
    assert!(out.status.success(), "{}", out.log);
    assert!(out.log.contains("another solver version"), "{}", out.log);
    let (_, v) = server.get(&format!("/api/sweeps/{id}")).await;
    assert_eq!(v["counts"]["queued"], 3, "{v}");
    store.close().await;
    server.stop().await;
}

/// A URL of no known database, an unreachable PostgreSQL, a missing SQLite file, a file without
/// the schema and one of an older schema each exit non-zero naming the problem, and none is
/// written to (the missing file is not created, the others keep their bytes).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_refuses_stores_it_cannot_work_on() {
    let dir = tempfile::tempdir().expect("tempdir");
    let missing = dir.path().join("missing.db");
    let empty = dir.path().join("empty.db");
    std::fs::write(&empty, b"").expect("empty file");
    let older = dir.path().join("older.db");
    let older_url = format!("sqlite://{}", older.display());
    {
        // Built without the store, which puts its files in WAL mode: in the default rollback
        // journal mode the file's bytes are all of its content, so no later reader's checkpoint
        // can change them, and no closed pool's connection has to let go of the file first.
        use sqlx::Connection;
        let mut conn = sqlx::SqliteConnection::connect(&format!("{older_url}?mode=rwc"))
            .await
            .expect("the older file");
        sqlx::migrate!("./migrations/sqlite")
            .run(&mut conn)
            .await
            .expect("the current schema");
        sqlx::query("DELETE FROM _sqlx_migrations WHERE version = (SELECT MAX(version) FROM _sqlx_migrations)")
            .execute(&mut conn)
            .await
            .expect("an older schema");
        conn.close().await.expect("closed");
    }
    let before = |p: &std::path::Path| std::fs::read(p).expect("bytes");
    let (empty_bytes, older_bytes) = (before(&empty), before(&older));
    let cases = [
        (
            "http://example.com/db".to_string(),
            "unsupported database URL",
        ),
        (
            "postgres://nobody@127.0.0.1:1/none".to_string(),
            "opening the store postgres://nobody@127.0.0.1:1/none",
        ),
        (
            format!("sqlite://{}", missing.display()),
            "no SQLite database at",
        ),
        (
            format!("sqlite://{}", empty.display()),
            "no flapsweep schema",
        ),
        (older_url.clone(), "the database's schema is at migration"),
    ];
    for (url, expected) in cases {
        let out = worker_output(&url, &[]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{url}: {stderr}");
        assert!(stderr.contains(expected), "{url}: {stderr}");
    }
    assert!(!missing.exists(), "a worker created the missing database");
    assert_eq!(before(&empty), empty_bytes);
    assert_eq!(before(&older), older_bytes);
    let out = worker_output(&older_url, &["--lease-s", "0"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--lease-s: 0 is not a positive"));
}

/// A child's exit status and its standard error.
struct Finished {
    status: std::process::ExitStatus,
    log: String,
}

trait WaitOk {
    fn wait_with_output_ok(self) -> Finished;
}

impl WaitOk for Child {
    fn wait_with_output_ok(self) -> Finished {
        let out = self.wait_with_output().expect("the worker exits");
        Finished {
            status: out.status,
            log: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }
}
