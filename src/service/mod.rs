//! The sweep service: its configuration (configs/server.toml, then FLAPSWEEP_* variables, then
//! command-line flags), the HTTP API (`http`, with its token layer `auth`, errors `error`, typed
//! queries `query`, submissions `submit` and answers `views`), the pure computations of the
//! results endpoints (`results`), the OpenAPI document (`openapi`), the worker pool (`worker`)
//! and the metrics (`metrics`). `run` wires them to a store and serves until the shutdown future
//! resolves.

pub mod auth;
pub mod charts;
pub mod compare;
pub mod error;
pub mod guard;
pub mod http;
pub mod metrics;
pub mod openapi;
pub mod query;
pub mod refine;
pub mod results;
pub mod submit;
pub mod vehicles;
pub mod views;
pub mod warm;
pub mod web;
mod wire;
pub mod worker;

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use serde::Deserialize;
use thiserror::Error;
use tokio::sync::Notify;
use tracing::info;

use crate::deck::checks;
use crate::service::worker::{Evaluator, WorkerPool, WorkerSettings};
use crate::store::{Store, StoreError};

/// Why the server could not start or stopped serving.
#[derive(Debug, Error)]
pub enum ServiceError {
    /// The config file could not be read or is not valid TOML for [`ServerConfig`].
    #[error("reading {path}: {message}")]
    Config {
        /// The config file.
        path: String,
        /// The I/O or TOML error.
        message: String,
    },
    /// A setting is out of range (`bind` not `ADDR:PORT`, a zero count, a non-positive time).
    #[error("{field}: {message}")]
    Setting {
        /// The setting's name in configs/server.toml.
        field: String,
        /// What is wrong with its value.
        message: String,
    },
    /// `bind` is not a loopback address and no API token is set.
    #[error("refusing to bind {0}, which is not a loopback address, without an API token (set api_token or FLAPSWEEP_API_TOKEN)")]
    OpenWithoutToken(SocketAddr),
    /// The listening socket could not be bound.
    #[error("binding {addr}: {source}")]
    Bind {
        /// The address asked for.
        addr: SocketAddr,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Connecting to or migrating the database failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The rayon pool of the solver threads could not be built.
    #[error("starting the solver pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
    /// The HTTP server failed while serving (or reading its bound address).
    #[error("serving HTTP: {0}")]
    Serve(std::io::Error),
}

/// Everything the server reads at start.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServerConfig {
    /// `ADDR:PORT` to listen on; a non-loopback address needs `api_token`.
    pub bind: String,
    /// `sqlite://PATH` (created and migrated at start), a file path, or `postgres://…`.
    pub database: String,
    /// Points solved at once; 0 serves the API alone (`flapsweep worker` processes solve);
    /// default: cores − 1 (at least 1).
    pub workers: Option<usize>,
    /// Bearer token required by writing endpoints when set.
    pub api_token: Option<String>,
    /// Largest number of points one sweep may expand to (more is a 422).
    pub max_points_per_sweep: usize,
    /// Largest request body, bytes (more is a 413).
    pub body_limit_bytes: usize,
    /// Length of a claim's lease, s; renewed every third of it, at least once a second.
    pub lease_s: f64,
    /// Attempts after which a point whose worker keeps being lost is failed.
    pub max_attempts: i64,
    /// Interval of the queue poll when nothing wakes the workers, s.
    pub poll_s: f64,
    /// How long running points may finish after a shutdown signal before they are released.
    pub shutdown_grace_s: f64,
    /// A directory of vehicle configs (`NAME.toml`) offered as named base designs beside the
    /// embedded seed; a file named like an embedded design replaces it. Read at start.
    pub vehicles_dir: Option<PathBuf>,
    /// Keep each point's last-cycle histories with its result.
    pub store_histories: bool,
    /// Host names (without port) the service answers to besides the loopback names; a request
    /// naming another `Host` is refused (DNS rebinding).
    pub allowed_hosts: Vec<String>,
    /// Largest work of one point, in multiples of the seed design point's work (time steps ×
    /// the cost of a step, which grows with the elements and the stations); more is a 422.
    pub max_work_per_point: f64,
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self {
            bind: "127.0.0.1:8080".into(),
            database: "sqlite://flapsweep.db".into(),
            workers: None,
            api_token: None,
            max_points_per_sweep: 10_000,
            body_limit_bytes: 1 << 20,
            lease_s: worker::DEFAULT_LEASE_S,
            max_attempts: 3,
            poll_s: 1.0,
            shutdown_grace_s: 30.0,
            vehicles_dir: None,
            store_histories: true,
            allowed_hosts: Vec::new(),
            max_work_per_point: 20.0,
        }
    }
}

/// Values given on the command line or in the environment; `None` keeps the file's value.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--bind` or `FLAPSWEEP_BIND`.
    pub bind: Option<String>,
    /// `--database` or `FLAPSWEEP_DATABASE`.
    pub database: Option<String>,
    /// `--workers` or `FLAPSWEEP_WORKERS`.
    pub workers: Option<usize>,
    /// `FLAPSWEEP_API_TOKEN`; an empty token means none.
    pub api_token: Option<String>,
    /// `--vehicles` or `FLAPSWEEP_VEHICLES`.
    pub vehicles_dir: Option<PathBuf>,
    /// `--allowed-hosts` or `FLAPSWEEP_ALLOWED_HOSTS`, added to the file's.
    pub allowed_hosts: Vec<String>,
}

impl ServerConfig {
    /// The file (if it exists; a missing default file is not an error), then `overrides`.
    pub fn load(file: &Path, required: bool, overrides: &Overrides) -> Result<Self, ServiceError> {
        let mut config = match std::fs::read_to_string(file) {
            Ok(text) => toml::from_str(&text).map_err(|e| ServiceError::Config {
                path: file.display().to_string(),
                message: e.to_string(),
            })?,
            Err(e) if !required && e.kind() == std::io::ErrorKind::NotFound => Self::default(),
            Err(e) => {
                return Err(ServiceError::Config {
                    path: file.display().to_string(),
                    message: e.to_string(),
                })
            }
        };
        if let Some(v) = &overrides.bind {
            config.bind = v.clone();
        }
        if let Some(v) = &overrides.database {
            config.database = v.clone();
        }
        if let Some(v) = overrides.workers {
            config.workers = Some(v);
        }
        if let Some(v) = &overrides.api_token {
            config.api_token = Some(v.clone());
        }
        if let Some(v) = &overrides.vehicles_dir {
            config.vehicles_dir = Some(v.clone());
        }
        config
            .allowed_hosts
            .extend(overrides.allowed_hosts.iter().cloned());
        if config.api_token.as_deref() == Some("") {
            config.api_token = None;
        }
        config.check()?;
        Ok(config)
    }

    fn check(&self) -> Result<(), ServiceError> {
        let bad = |field: &str, message: String| {
            Err(ServiceError::Setting {
                field: field.into(),
                message,
            })
        };
        if self.bind.parse::<SocketAddr>().is_err() {
            return bad("bind", format!("'{}' is not ADDR:PORT", self.bind));
        }
        let at_least_one = |field: &str, n: usize| match checks::at_least(n, 1) {
            Ok(_) => Ok(()),
            Err(_) => bad(field, "must be at least 1".into()),
        };
        at_least_one("max_points_per_sweep", self.max_points_per_sweep)?;
        if let Some(n) = self.workers.filter(|n| *n > worker::MAX_CONCURRENCY) {
            return bad(
                "workers",
                format!(
                    "{n} is more than {} points at once",
                    worker::MAX_CONCURRENCY
                ),
            );
        }
        for (i, host) in self.allowed_hosts.iter().enumerate() {
            // A name, or an IPv6 address in brackets; no port (requests are matched without it).
            let name = !host.is_empty()
                && host
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '.' || c == '-');
            let ipv6 = host.len() > 2
                && host.starts_with('[')
                && host.ends_with(']')
                && host[1..host.len() - 1]
                    .chars()
                    .all(|c| c.is_ascii_hexdigit() || c == ':' || c == '.');
            if !(name || ipv6) {
                return bad(
                    &format!("allowed_hosts[{i}]"),
                    format!(
                        "'{host}' is not a host name without a port (letters, digits, '.', '-'; \
                         IPv6 in brackets)"
                    ),
                );
            }
        }
        for (field, v) in [
            ("max_work_per_point", self.max_work_per_point),
            ("lease_s", self.lease_s),
            ("poll_s", self.poll_s),
            ("shutdown_grace_s", self.shutdown_grace_s),
        ] {
            if checks::positive(v).is_err() {
                return bad(field, format!("{v} must be a positive number of seconds"));
            }
        }
        at_least_one(
            "max_attempts",
            usize::try_from(self.max_attempts).unwrap_or(0),
        )
    }

    /// The configured host names and, when the service listens on one address that is not
    /// loopback, that address: clients reach it by its number.
    pub fn allowed_hosts_with_bind(&self) -> Vec<String> {
        let mut hosts = self.allowed_hosts.clone();
        if let Ok(addr) = self.bind.parse::<SocketAddr>() {
            let ip = addr.ip();
            if !ip.is_loopback() && !ip.is_unspecified() {
                hosts.push(match ip {
                    std::net::IpAddr::V4(v4) => v4.to_string(),
                    std::net::IpAddr::V6(v6) => format!("[{v6}]"),
                });
            }
        }
        hosts
    }

    /// Workers to run: the setting, or cores − 1.
    pub fn worker_count(&self) -> usize {
        self.workers.unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get().saturating_sub(1))
                .unwrap_or(1)
                .max(1)
        })
    }
}

/// Serves `config` until `shutdown` resolves, then drains the workers. `on_listening` receives
/// the bound address (port 0 picks a free one).
pub async fn run(
    config: ServerConfig,
    evaluator: Arc<dyn Evaluator>,
    on_listening: impl FnOnce(SocketAddr),
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> Result<(), ServiceError> {
    let addr: SocketAddr = config.bind.parse().map_err(|_| ServiceError::Setting {
        field: "bind".into(),
        message: format!("'{}' is not ADDR:PORT", config.bind),
    })?;
    if !addr.ip().is_loopback() && config.api_token.is_none() {
        return Err(ServiceError::OpenWithoutToken(addr));
    }
    let vehicles = Arc::new(vehicles::Catalogue::load(config.vehicles_dir.as_deref())?);
    for v in vehicles.all() {
        info!(name = %v.name, source = %v.source, "offering base design");
    }
    let store = Store::connect(&config.database).await?;
    let workers = config.worker_count();
    let wake = Arc::new(Notify::new());
    let metrics = Arc::new(metrics::Metrics::default());
    let owner = worker::owner_name();
    let pool = if workers == 0 {
        info!("no workers: this server answers the API and solves nothing");
        None
    } else {
        Some(WorkerPool::start(
            store.clone(),
            evaluator,
            WorkerSettings {
                workers,
                lease_s: config.lease_s,
                max_attempts: config.max_attempts,
                poll_s: config.poll_s,
                owner: owner.clone(),
            },
            wake.clone(),
            metrics.clone(),
        )?)
    };
    let grace = Duration::from_secs_f64(config.shutdown_grace_s);
    // One signal fans out to the HTTP server (stop accepting), open event streams (end) and the
    // workers (stop claiming, drain), all at once: an open stream must not hold the drain back.
    let (stopping_tx, stopping) = tokio::sync::watch::channel(false);
    let stopping_tx = Arc::new(stopping_tx);
    {
        let stopping_tx = stopping_tx.clone();
        tokio::spawn(async move {
            shutdown.await;
            let _ = stopping_tx.send(true);
        });
    }
    let state = http::AppState {
        store: store.clone(),
        config: Arc::new(config),
        wake,
        metrics,
        workers,
        stopping: stopping.clone(),
        vehicles,
    };
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .map_err(|source| ServiceError::Bind { addr, source })?;
    let local = listener.local_addr().map_err(ServiceError::Serve)?;
    info!(%local, workers, backend = ?store.backend(), owner, "listening");
    on_listening(local);
    let mut http_stop = stopping.clone();
    let served = axum::serve(listener, http::router(state)).with_graceful_shutdown(async move {
        let _ = http_stop.wait_for(|s| *s).await;
    });
    let http = async {
        let r = served.await;
        // Should the server fail, the workers stop too.
        let _ = stopping_tx.send(true);
        r
    };
    let mut pool_stop = stopping.clone();
    let drain = async move {
        let _ = pool_stop.wait_for(|s| *s).await;
        if let Some(pool) = pool {
            info!("stopping: no more claims; draining the workers");
            pool.shutdown(grace).await;
        }
    };
    let (served, ()) = tokio::join!(http, drain);
    store.close().await;
    served.map_err(ServiceError::Serve)
}

/// Resolves on SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {}
        _ = terminate => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_out_of_range_name_their_field() {
        assert!(ServerConfig::default().check().is_ok());
        let field = |config: ServerConfig| match config.check() {
            Err(ServiceError::Setting { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let wide = ServerConfig {
            workers: Some(worker::MAX_CONCURRENCY + 1),
            ..ServerConfig::default()
        };
        assert_eq!(field(wide), "workers");
        let no_lease = ServerConfig {
            lease_s: 0.0,
            ..ServerConfig::default()
        };
        assert_eq!(field(no_lease), "lease_s");
    }
}
