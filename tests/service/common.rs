//! Test harness: a real server on a random loopback port over a real database (an SQLite file in
//! a temporary directory; PostgreSQL in a fresh schema when FLAPSWEEP_TEST_POSTGRES_URL is set),
//! and helpers to drive it over HTTP.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use flapsweep::service::worker::FsiSolver;
use flapsweep::service::{self, ServerConfig};
use serde_json::{json, Value};
use tokio::sync::oneshot;

/// A database for one test.
pub struct Database {
    pub name: &'static str,
    pub url: String,
    _dir: Option<tempfile::TempDir>,
}

/// SQLite always; PostgreSQL too when FLAPSWEEP_TEST_POSTGRES_URL is set, each test in a schema
/// of its own (dropped and created again at its start) so tests running at once do not see each
/// other and reruns leave nothing behind.
pub async fn databases(test: &str) -> Vec<Database> {
    let dir = tempfile::tempdir().expect("temporary directory");
    let mut out = vec![Database {
        name: "sqlite",
        url: format!("sqlite://{}", dir.path().join("flapsweep.db").display()),
        _dir: Some(dir),
    }];
    if let Ok(base) = std::env::var("FLAPSWEEP_TEST_POSTGRES_URL") {
        if !base.is_empty() {
            out.push(Database {
                name: "postgres",
                url: postgres_schema(&base, test).await,
                _dir: None,
            });
        }
    }
    out
}

async fn postgres_schema(base: &str, test: &str) -> String {
    use sqlx::Connection;
    let schema = format!("flapsweep_test_{test}");
    let mut conn = sqlx::PgConnection::connect(base)
        .await
        .expect("FLAPSWEEP_TEST_POSTGRES_URL must reach a PostgreSQL server");
    sqlx::raw_sql(&format!(
        "DROP SCHEMA IF EXISTS {schema} CASCADE; CREATE SCHEMA {schema};"
    ))
    .execute(&mut conn)
    .await
    .expect("creating a test schema");
    let sep = if base.contains('?') { '&' } else { '?' };
    format!("{base}{sep}options=-c%20search_path%3D{schema}")
}

/// Numerical settings that make a point take a few tenths of a second (4 elements, 10 stations,
/// 300 steps per cycle, 2 cycles) and stay stable over 9–14.5 Hz.
pub fn cheap() -> Value {
    json!({
        "elements": 4,
        "aero_stations": 10,
        "steps_per_cycle": 300,
        "min_cycles": 2,
        "max_cycles": 2,
    })
}

pub struct Server {
    pub base: String,
    pub client: reqwest::Client,
    stop: Option<oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<Result<(), service::ServiceError>>,
}

/// Starts a server in this process on `url` with one worker; `tweak` adjusts the settings.
pub async fn start(url: &str, tweak: impl FnOnce(&mut ServerConfig)) -> Server {
    let mut config = ServerConfig {
        bind: "127.0.0.1:0".into(),
        database: url.into(),
        workers: Some(1),
        lease_s: 2.0,
        poll_s: 0.1,
        shutdown_grace_s: 5.0,
        ..ServerConfig::default()
    };
    tweak(&mut config);
    let (addr_tx, addr_rx) = oneshot::channel::<SocketAddr>();
    let (stop, stop_rx) = oneshot::channel::<()>();
    let task = tokio::spawn(service::run(
        config,
        Arc::new(FsiSolver {
            store_histories: true,
        }),
        move |addr| {
            let _ = addr_tx.send(addr);
        },
        async move {
            let _ = stop_rx.await;
        },
    ));
    let addr = addr_rx.await.expect("the server starts");
    Server {
        base: format!("http://{addr}"),
        client: reqwest::Client::new(),
        stop: Some(stop),
        task,
    }
}

impl Server {
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    pub async fn get(&self, path: &str) -> (u16, Value) {
        let r = self.client.get(self.url(path)).send().await.expect("GET");
        let status = r.status().as_u16();
        (status, r.json().await.unwrap_or(Value::Null))
    }

    /// A GET whose body is text (CSV, metrics).
    pub async fn text(&self, path: &str) -> String {
        self.client
            .get(self.url(path))
            .send()
            .await
            .expect("GET")
            .text()
            .await
            .expect("text body")
    }

    pub async fn post(&self, path: &str, body: &Value) -> (u16, Value) {
        let r = self
            .client
            .post(self.url(path))
            .json(body)
            .send()
            .await
            .expect("POST");
        let status = r.status().as_u16();
        (status, r.json().await.unwrap_or(Value::Null))
    }

    /// A DELETE's status.
    pub async fn delete(&self, path: &str) -> u16 {
        let r = self
            .client
            .delete(self.url(path))
            .send()
            .await
            .expect("DELETE");
        r.status().as_u16()
    }

    /// Submits a sweep and returns its id (panics unless 201).
    pub async fn submit(&self, body: &Value) -> i64 {
        let (status, v) = self.post("/api/sweeps", body).await;
        assert_eq!(status, 201, "{v}");
        v["id"].as_i64().expect("id")
    }

    /// Polls a sweep until it is completed or cancelled.
    pub async fn wait(&self, id: i64, timeout: Duration) -> Value {
        let start = Instant::now();
        loop {
            let (_, v) = self.get(&format!("/api/sweeps/{id}")).await;
            if v["status"] == "completed" || v["status"] == "cancelled" {
                return v;
            }
            assert!(
                start.elapsed() < timeout,
                "sweep {id} not finished after {timeout:?}: {v}"
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    pub async fn stop(mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        self.task
            .await
            .expect("server task")
            .expect("server stops cleanly");
    }
}

/// A frequency sweep of the seed vehicle with cheap numerics.
pub fn frequency_sweep(name: &str, frequencies: &[f64]) -> Value {
    json!({
        "name": name,
        "base": "seed",
        "overrides": cheap(),
        "vary": {"frequency_hz": frequencies},
    })
}
