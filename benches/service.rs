//! Sweep service throughput (docs/performance.md), over real HTTP and a real SQLite file (and
//! PostgreSQL when FLAPSWEEP_TEST_POSTGRES_URL is set):
//! - overhead: points per second through submit → claim → store → done, with an evaluator that
//!   costs nothing (used only here), so only the queue, the store and the HTTP layer are timed;
//! - the real solver: seed-vehicle design points per minute at full numerics;
//! - browsing a 10 000-point sweep: a page of results and each plot, as the web page asks for
//!   them (each must answer within 1 s);
//! - on PostgreSQL, the queue's capacity: zero-cost points per second through K worker pools
//!   claiming at once, and lease renewals per second, from which the number of workers one
//!   database serves is estimated.
//!
//! A whole sweep is the unit, seconds long, so this is a plain timing harness rather than
//! criterion's many-sample loop. `cargo bench --bench service [overhead|browse|solver|capacity]…`
//! (every section when none is named).

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use flapsweep::service::metrics::Metrics;
use flapsweep::service::warm::Start;
use flapsweep::service::worker::{Evaluator, FsiSolver, WorkerPool, WorkerSettings};
use flapsweep::service::{self, ServerConfig};
use flapsweep::store::{ResultRecord, Store};
use flapsweep::sweep::solver_version;
use flapsweep::vehicle::design::Design;
use flapsweep::vehicle::VehicleError;
use serde_json::{json, Value};

/// Returns a fixed result at once.
struct ZeroCost;

impl Evaluator for ZeroCost {
    fn evaluate(
        &self,
        design: &Design,
        _: &Start,
        _: &AtomicBool,
    ) -> Result<ResultRecord, VehicleError> {
        Ok(ResultRecord {
            solver_version: solver_version(),
            mean_thrust_gf: design.frequency_hz,
            vehicle_mass_g: 23.0,
            periodic: true,
            ..ResultRecord::default()
        })
    }
}

/// Returns a fixed result at once whose thrust grows with frequency and aspect ratio, so that a
/// two-parameter sweep has a feasibility boundary to draw.
struct ZeroCostGrid;

impl Evaluator for ZeroCostGrid {
    fn evaluate(
        &self,
        design: &Design,
        _: &Start,
        _: &AtomicBool,
    ) -> Result<ResultRecord, VehicleError> {
        Ok(ResultRecord {
            solver_version: solver_version(),
            mean_thrust_gf: design.frequency_hz * design.aspect_ratio / 4.12,
            mean_roll_nmm: 0.1 * design.aspect_ratio,
            vehicle_mass_g: 23.0,
            periodic: true,
            ..ResultRecord::default()
        })
    }
}

/// A running server and its base URL.
struct Running {
    base: String,
    stop: tokio::sync::oneshot::Sender<()>,
    task: tokio::task::JoinHandle<Result<(), service::ServiceError>>,
}

async fn serve(database: &str, evaluator: Arc<dyn Evaluator>, workers: usize) -> Running {
    let config = ServerConfig {
        bind: "127.0.0.1:0".into(),
        database: database.into(),
        workers: Some(workers),
        poll_s: 0.05,
        max_points_per_sweep: 100_000,
        ..ServerConfig::default()
    };
    let (addr_tx, addr_rx) = tokio::sync::oneshot::channel();
    let (stop, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let task = tokio::spawn(service::run(
        config,
        evaluator,
        move |a| {
            let _ = addr_tx.send(a);
        },
        async move {
            let _ = stop_rx.await;
        },
    ));
    let base = format!("http://{}", addr_rx.await.expect("server starts"));
    Running { base, stop, task }
}

/// Submits `body`; the new sweep's id.
async fn submit(client: &reqwest::Client, base: &str, body: &Value) -> i64 {
    let created: Value = client
        .post(format!("{base}/api/sweeps"))
        .json(body)
        .send()
        .await
        .expect("submit")
        .json()
        .await
        .expect("json");
    created["id"].as_i64().expect("id")
}

/// Submits `body` and waits until the sweep is completed; its id.
async fn run_sweep(client: &reqwest::Client, base: &str, body: &Value) -> i64 {
    let id = submit(client, base, body).await;
    loop {
        let v: Value = client
            .get(format!("{base}/api/sweeps/{id}"))
            .send()
            .await
            .expect("poll")
            .json()
            .await
            .expect("json");
        if v["status"] == "completed" {
            assert_eq!(v["counts"]["failed"], 0, "{v}");
            return id;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// A 100 × 100 sweep of frequency and aspect ratio and a Latin hypercube of as many points
/// (zero-cost points), then the requests the web page makes while browsing them.
async fn browse_big_sweep(database: &str) {
    let server = serve(database, Arc::new(ZeroCostGrid), 1).await;
    let client = reqwest::Client::new();
    let grid = json!({"name": "big", "vary": {
        "frequency_hz": {"start": 9, "stop": 14, "count": 100},
        "aspect_ratio": {"start": 3.5, "stop": 5, "count": 100}}});
    let id = run_sweep(&client, &server.base, &grid).await;
    let requests = [
        ("sweep list (the page polls it)", "/api/sweeps"),
        (
            "results page (50 rows, sorted, filtered)",
            "results?limit=50&offset=200&sort=mean_thrust_gf&order=desc&filter=aspect_ratio:ge:4",
        ),
        ("CSV of all rows", "results?format=csv&limit=100000"),
        ("feasibility", "feasibility?weight_g=12"),
        ("plot.svg (100 lines)", "plot.svg?weight_g=12"),
        (
            "plot.svg, series and filter",
            "plot.svg?x=frequency_hz&series=aspect_ratio&filter=aspect_ratio:le:3.6",
        ),
        ("margin.svg", "margin.svg?weight_g=12"),
        ("moments.svg", "moments.svg?x=aspect_ratio"),
    ];
    time_requests(&client, &server.base, id, "10 000-point sweep", &requests).await;
    // Every value distinct: no grid to walk, a line per point.
    let lhs = json!({"name": "big-lhs", "doe": "latin_hypercube", "samples": 10_000, "seed": 7,
        "vary": {"frequency_hz": {"start": 9, "stop": 14, "count": 2},
                 "aspect_ratio": {"start": 3.5, "stop": 5, "count": 2}}});
    let id = run_sweep(&client, &server.base, &lhs).await;
    let requests = [
        ("plot.svg (a line per point)", "plot.svg?weight_g=12"),
        ("margin.svg", "margin.svg?weight_g=12"),
    ];
    time_requests(
        &client,
        &server.base,
        id,
        "10 000-point Latin hypercube",
        &requests,
    )
    .await;
    let _ = server.stop.send(());
    server.task.await.expect("task").expect("server");
}

/// Each request five times (paths relative to the sweep, or absolute): the median and the
/// answer's size.
async fn time_requests(
    client: &reqwest::Client,
    base: &str,
    id: i64,
    label: &str,
    requests: &[(&str, &str)],
) {
    for (what, path) in requests {
        let url = match path.strip_prefix('/') {
            Some(_) => format!("{base}{path}"),
            None => format!("{base}/api/sweeps/{id}/{path}"),
        };
        let mut times = Vec::new();
        let mut bytes = 0;
        for _ in 0..5 {
            let start = Instant::now();
            let r = client.get(&url).send().await.expect("GET");
            assert_eq!(r.status().as_u16(), 200, "{path}");
            bytes = r.bytes().await.expect("body").len();
            times.push(start.elapsed().as_secs_f64());
        }
        println!(
            "{label}, {what}: median of 5: {:.0} ms ({} kB)",
            1e3 * median(times),
            bytes / 1000
        );
    }
}

/// Runs one sweep through a fresh server and returns its wall time from submission to completion.
async fn sweep_time(
    database: &str,
    evaluator: Arc<dyn Evaluator>,
    workers: usize,
    body: Value,
) -> Duration {
    let server = serve(database, evaluator, workers).await;
    let client = reqwest::Client::new();
    let start = Instant::now();
    run_sweep(&client, &server.base, &body).await;
    let elapsed = start.elapsed();
    let _ = server.stop.send(());
    server.task.await.expect("task").expect("server");
    elapsed
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    // `cargo bench` passes --bench; `cargo test --benches` would pass nothing: run either way.
    let named: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let run = |section: &str| named.is_empty() || named.iter().any(|n| n == section);
    // RUST_LOG (e.g. sqlx=debug: every statement with its time) shows where a figure goes.
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let dir = tempfile::tempdir().expect("tempdir");
    let mut databases = vec![("sqlite", None::<String>)];
    if let Ok(url) = std::env::var("FLAPSWEEP_TEST_POSTGRES_URL") {
        if !url.is_empty() {
            databases.push(("postgres", Some(url)));
        }
    }
    let points = 500;
    let frequencies: Vec<f64> = (0..points)
        .map(|i| 9.0 + 5.0 * i as f64 / points as f64)
        .collect();
    for (name, url) in databases.iter().filter(|_| run("overhead")) {
        let mut rates = Vec::new();
        for run in 0..3 {
            let database = match url {
                Some(u) => {
                    // A fresh schema per run, so the cache starts empty.
                    let schema = format!("flapsweep_bench_{run}");
                    create_schema(u, &schema).await;
                    format!("{u}?options=-c%20search_path%3D{schema}")
                }
                None => format!(
                    "sqlite://{}",
                    dir.path().join(format!("bench-{run}.db")).display()
                ),
            };
            let body = json!({"name": "overhead", "vary": {"frequency_hz": frequencies}});
            let t = sweep_time(&database, Arc::new(ZeroCost), 1, body).await;
            rates.push(points as f64 / t.as_secs_f64());
        }
        println!(
            "service overhead, {name}: {points} zero-cost points, median of 3 runs: {:.0} points/s \
             (runs: {:?})",
            median(rates.clone()),
            rates.iter().map(|r| r.round()).collect::<Vec<_>>()
        );
    }
    if run("browse") {
        browse_big_sweep(&format!("sqlite://{}", dir.path().join("big.db").display())).await;
    }
    // The real solver: four seed-vehicle points around hover, full numerics.
    for workers in [1, 2].into_iter().filter(|_| run("solver")) {
        let database = format!(
            "sqlite://{}",
            dir.path().join(format!("solver-{workers}.db")).display()
        );
        let body = json!({"name": "seed", "base": "seed",
                          "vary": {"frequency_hz": [10.0, 10.6, 11.2, 11.8]}});
        let t = sweep_time(
            &database,
            Arc::new(FsiSolver {
                store_histories: true,
            }),
            workers,
            body,
        )
        .await;
        println!(
            "real solver, seed vehicle, {workers} worker(s): 4 points in {:.1} s = {:.1} points/min",
            t.as_secs_f64(),
            4.0 * 60.0 / t.as_secs_f64()
        );
    }
    if let Some(url) = databases
        .iter()
        .find_map(|(_, u)| u.as_ref())
        .filter(|_| run("capacity"))
    {
        queue_capacity(url).await;
    }
}

/// Zero-cost points per second through `pools` worker pools of one solver each, every pool with
/// its own connections as a separate process has, all claiming from one sweep at once.
async fn claim_rate(database: &str, base: &str, pools: usize, points: usize) -> f64 {
    let body = json!({"name": format!("capacity {pools}"),
                      "vary": {"frequency_hz": (0..points)
                          .map(|i| 20.0 + pools as f64 + i as f64 * 1e-4).collect::<Vec<_>>()}});
    let id = submit(&reqwest::Client::new(), base, &body).await;
    let store = Store::open(database).await.expect("store");
    let start = Instant::now();
    let mut running = Vec::new();
    for i in 0..pools {
        let settings = WorkerSettings {
            workers: 1,
            lease_s: flapsweep::service::worker::DEFAULT_LEASE_S,
            max_attempts: 3,
            poll_s: 0.05,
            owner: format!("capacity-{pools}-{i}"),
        };
        let pool_store = Store::open(database).await.expect("store");
        let wake = Arc::new(tokio::sync::Notify::new());
        let metrics = Arc::new(Metrics::default());
        running.push(
            WorkerPool::start(pool_store, Arc::new(ZeroCost), settings, wake, metrics)
                .expect("pool"),
        );
    }
    loop {
        let sweep = store.sweep(id).await.expect("sweep").expect("exists");
        if sweep.counts.done == points as i64 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let rate = points as f64 / start.elapsed().as_secs_f64();
    for pool in running {
        pool.shutdown(Duration::from_secs(5)).await;
    }
    rate
}

/// Lease renewals per second with `clients` renewing at once, each over its own connection.
async fn heartbeat_rate(database: &str, clients: usize, seconds: f64) -> f64 {
    let store = Store::open(database).await.expect("store");
    let claimed = store
        .claim("heartbeat-bench", &solver_version(), clients, 600.0)
        .await
        .expect("claim");
    assert_eq!(claimed.len(), clients, "queued points to renew");
    let deadline = Instant::now() + Duration::from_secs_f64(seconds);
    let mut tasks = Vec::new();
    for claim in claimed {
        let store = Store::open(database).await.expect("store");
        tasks.push(tokio::spawn(async move {
            let mut n = 0u64;
            while Instant::now() < deadline {
                assert!(store
                    .heartbeat(&claim, "heartbeat-bench", 600.0)
                    .await
                    .expect("beat"));
                n += 1;
            }
            n
        }));
    }
    let mut total = 0;
    for t in tasks {
        total += t.await.expect("task");
    }
    total as f64 / seconds
}

/// The queue's capacity on PostgreSQL and the cluster it would serve. The database shares this
/// machine's two cores with the pools that load it, so the capacities are lower bounds for a
/// database on its own machine.
async fn queue_capacity(url: &str) {
    // Solved as a worker solves it: on a one-thread rayon pool, off the async threads.
    let seed_point_s = tokio::task::spawn_blocking(|| {
        let design =
            Design::from_toml(include_str!("../configs/vehicles/seed.toml")).expect("seed");
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        let start = Instant::now();
        pool.install(|| {
            FsiSolver {
                store_histories: true,
            }
            .evaluate(&design, &Start::default(), &AtomicBool::new(false))
            .expect("seed point")
        });
        start.elapsed().as_secs_f64()
    })
    .await
    .expect("solve");
    println!("queue capacity: one seed point solved in {seed_point_s:.2} s");
    create_schema(url, "flapsweep_bench_capacity").await;
    let database = format!("{url}?options=-c%20search_path%3Dflapsweep_bench_capacity");
    let api = serve(&database, Arc::new(ZeroCost), 0).await;
    let points = 3000;
    let mut best = 0.0_f64;
    for pools in [1, 2, 4, 8, 16] {
        let rate = claim_rate(&database, &api.base, pools, points).await;
        best = best.max(rate);
        println!(
            "queue capacity, postgres: {pools} pools claiming at once: {rate:.0} points/s \
             ({points} zero-cost points)"
        );
    }
    // Points to hold while renewing: a small sweep left queued (no pool runs it).
    let body = json!({"name": "heartbeats",
                      "vary": {"frequency_hz": (0..16).map(|i| 40.0 + i as f64).collect::<Vec<_>>()}});
    submit(&reqwest::Client::new(), &api.base, &body).await;
    let beats = heartbeat_rate(&database, 16, 3.0).await;
    println!("queue capacity, postgres: 16 leases renewed at once: {beats:.0} renewals/s");
    // A solver busy on a point of t seconds asks the database for 1/t point cycles (claim, cache
    // check, result, status) and one lease renewal a second; the database is saturated when the
    // cluster's demand reaches the capacities above.
    let renewal_period_s = 1.0;
    let solvers = 1.0 / (1.0 / (seed_point_s * best) + 1.0 / (renewal_period_s * beats));
    println!(
        "queue capacity, postgres: one database serves about {solvers:.0} solvers busy on seed \
         points of {seed_point_s:.2} s ({best:.0} point cycles/s, {beats:.0} renewals/s)"
    );
    let _ = api.stop.send(());
    api.task.await.expect("task").expect("server");
}

async fn create_schema(url: &str, schema: &str) {
    use sqlx::Connection;
    let mut conn = sqlx::PgConnection::connect(url).await.expect("postgres");
    sqlx::raw_sql(&format!(
        "DROP SCHEMA IF EXISTS {schema} CASCADE; CREATE SCHEMA {schema};"
    ))
    .execute(&mut conn)
    .await
    .expect("schema");
}
