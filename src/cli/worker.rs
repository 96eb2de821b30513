//! `flapsweep worker`: the worker pool without the API. A stateless process that opens an
//! existing store (never creating or migrating one), claims points of its own solver version,
//! solves them on its rayon pool and stores the results, until SIGTERM or SIGINT (it drains: running
//! points finish or are given back) or, with `--exit-when-idle`, until it has held no point for
//! that long. `--metrics-bind` serves its own `/metrics`.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Args;
use tokio::sync::Notify;
use tracing::info;

use flapsweep::service::metrics::{Fleet, Metrics};
use flapsweep::service::worker::{
    owner_name, FsiSolver, WorkerPool, WorkerSettings, DEFAULT_LEASE_S, MAX_CONCURRENCY,
};
use flapsweep::store::Store;
use flapsweep::sweep::solver_version;

#[derive(Args)]
pub struct WorkerArgs {
    /// The store: postgres://… shared by machines, or an existing SQLite file shared by processes
    /// of one machine.
    #[arg(long, env = "FLAPSWEEP_DATABASE", value_name = "URL")]
    pub database: String,
    /// Points solved at once [default: the cores].
    #[arg(long, env = "FLAPSWEEP_CONCURRENCY")]
    pub concurrency: Option<usize>,
    /// The lease of a claim, s; renewed every third of it, at most a second apart.
    #[arg(long, default_value_t = DEFAULT_LEASE_S)]
    pub lease_s: f64,
    /// Exit (0) once no point has been held for this many seconds: a pilot job's end.
    #[arg(long, value_name = "SECONDS")]
    pub exit_when_idle: Option<f64>,
    /// Serve this worker's /metrics at ADDR:PORT.
    #[arg(long, value_name = "ADDR:PORT")]
    pub metrics_bind: Option<SocketAddr>,
    /// How long running points may finish after SIGTERM before they are given back, s.
    #[arg(long, default_value_t = 30.0)]
    pub shutdown_grace_s: f64,
    /// Attempts after which a point whose worker keeps being lost is failed.
    #[arg(long, default_value_t = 3)]
    pub max_attempts: i64,
    /// Queue poll interval when no point is running, s.
    #[arg(long, default_value_t = 1.0)]
    pub poll_s: f64,
}

/// Runs the worker until it is told to stop or has been idle long enough.
pub fn run(args: &WorkerArgs) -> Result<()> {
    check(args)?;
    let concurrency = args.concurrency.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    // Two async threads for the claims, heartbeats and metrics; the solves run on rayon's.
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    runtime.block_on(work(args, concurrency))
}

/// The settings a worker refuses before it touches the database.
fn check(args: &WorkerArgs) -> Result<()> {
    let positive = |name: &str, v: f64| {
        anyhow::ensure!(
            v.is_finite() && v > 0.0,
            "--{name}: {v} is not a positive number of seconds"
        );
        Ok(())
    };
    positive("lease-s", args.lease_s)?;
    positive("poll-s", args.poll_s)?;
    positive("shutdown-grace-s", args.shutdown_grace_s)?;
    if let Some(idle) = args.exit_when_idle {
        positive("exit-when-idle", idle)?;
    }
    if let Some(n) = args.concurrency {
        anyhow::ensure!(
            (1..=MAX_CONCURRENCY).contains(&n),
            "--concurrency: {n} is not 1 to {MAX_CONCURRENCY}"
        );
    }
    anyhow::ensure!(args.max_attempts >= 1, "--max-attempts: must be at least 1");
    Ok(())
}

async fn work(args: &WorkerArgs, concurrency: usize) -> Result<()> {
    let store = Store::open(&args.database)
        .await
        .with_context(|| format!("opening the store {}", redacted(&args.database)))?;
    let metrics = Arc::new(Metrics::default());
    let owner = owner_name();
    if let Some(addr) = args.metrics_bind {
        serve_metrics(addr, store.clone(), metrics.clone(), concurrency).await?;
    }
    let pool = WorkerPool::start(
        store.clone(),
        Arc::new(FsiSolver {
            store_histories: true,
        }),
        WorkerSettings {
            workers: concurrency,
            lease_s: args.lease_s,
            max_attempts: args.max_attempts,
            poll_s: args.poll_s,
            owner: owner.clone(),
        },
        // Nothing in this process queues points: the pool polls.
        Arc::new(Notify::new()),
        metrics,
    )
    .context("starting the solver threads")?;
    info!(owner, concurrency, solver_version = %solver_version(), backend = ?store.backend(), "worker started");
    let idle = async {
        let Some(limit) = args.exit_when_idle else {
            return std::future::pending::<()>().await;
        };
        let limit = Duration::from_secs_f64(limit);
        loop {
            tokio::time::sleep(Duration::from_millis(250)).await;
            if pool.idle_for().is_some_and(|d| d >= limit) {
                info!(idle_s = limit.as_secs_f64(), "idle: exiting");
                return;
            }
        }
    };
    tokio::select! {
        () = flapsweep::service::shutdown_signal() => info!("stopping: draining"),
        () = idle => {}
    }
    pool.shutdown(Duration::from_secs_f64(args.shutdown_grace_s))
        .await;
    store.close().await;
    info!(owner, "worker stopped");
    Ok(())
}

/// The database URL without its password, for messages.
fn redacted(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(scheme), Some(at)) if at > scheme => {
            let user_info = &url[scheme + 3..at];
            match user_info.split_once(':') {
                Some((user, _)) => format!("{}{user}:***{}", &url[..scheme + 3], &url[at..]),
                None => url.to_string(),
            }
        }
        _ => url.to_string(),
    }
}

/// `/metrics` (this worker's solves and the store's queue) and `/healthz` at `addr`.
async fn serve_metrics(
    addr: SocketAddr,
    store: Store,
    metrics: Arc<Metrics>,
    concurrency: usize,
) -> Result<()> {
    use axum::routing::get;
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .with_context(|| format!("--metrics-bind: cannot listen on {addr}"))?;
    let app = axum::Router::new()
        .route(
            "/metrics",
            get(move || async move {
                let read = async {
                    let fleet = Fleet {
                        live: store.live_workers().await?,
                        results_last_minute: store.results_within(60.0).await?,
                    };
                    Ok::<_, flapsweep::store::StoreError>((store.totals().await?, fleet))
                };
                match read.await {
                    Ok((totals, fleet)) => (
                        axum::http::StatusCode::OK,
                        metrics.render(&totals, concurrency, &fleet),
                    ),
                    Err(e) => (
                        axum::http::StatusCode::SERVICE_UNAVAILABLE,
                        format!("# the store does not answer: {e}\n"),
                    ),
                }
            }),
        )
        .route("/healthz", get(|| async { "ok\n" }));
    info!(%addr, "serving this worker's metrics");
    tokio::spawn(async move {
        if let Err(e) = axum::serve(listener, app).await {
            tracing::warn!(error = %e, "the metrics endpoint stopped");
        }
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{check, redacted, WorkerArgs};

    #[test]
    fn settings_out_of_range_are_refused_by_name() {
        let args = |concurrency, lease_s| WorkerArgs {
            database: "sqlite://x.db".into(),
            concurrency,
            lease_s,
            exit_when_idle: None,
            metrics_bind: None,
            shutdown_grace_s: 30.0,
            max_attempts: 3,
            poll_s: 1.0,
        };
        assert!(check(&args(Some(8), 6.0)).is_ok());
        let message = |a| check(&a).expect_err("refused").to_string();
        assert!(message(args(Some(0), 6.0)).starts_with("--concurrency: 0 is not 1 to 1024"));
        assert!(message(args(Some(5000), 6.0)).starts_with("--concurrency: 5000"));
        assert!(message(args(None, f64::NAN)).starts_with("--lease-s: NaN"));
    }

    #[test]
    fn passwords_stay_out_of_messages() {
        assert_eq!(
            redacted("postgres://flap:s3cret@db:5432/sweeps"),
            "postgres://flap:***@db:5432/sweeps"
        );
        assert_eq!(
            redacted("postgres://flap@db/sweeps"),
            "postgres://flap@db/sweeps"
        );
        assert_eq!(redacted("sqlite://x.db"), "sqlite://x.db");
    }
}
