//! The store: the only module with SQL. Sweeps, their points (which are also the durable job
//! queue: a claim is a lease with an owner and an expiry, renewed by heartbeats and reaped when it
//! runs out) and the results, keyed by (point hash, solver version), which makes the results table
//! the cache that resubmitted and overlapping sweeps reuse.
//!
//! One code path serves SQLite (the default, embedded, in WAL mode) and PostgreSQL through sqlx's
//! `Any` driver with runtime queries: the SQL is written once with `$n` placeholders, which both
//! accept. Only the claim differs (`FOR UPDATE SKIP LOCKED` on PostgreSQL; SQLite serialises
//! writers, so its single `UPDATE … RETURNING` is already atomic), and each backend has its own
//! migrations folder because they generate row ids differently. Nullable columns are written
//! through `CASE WHEN flag THEN $n END` with a non-null bind: the `Any` driver types a bound NULL
//! differently from a bound value, and PostgreSQL rejects a cached statement whose parameter type
//! changes between executions.
//!
//! `records` holds the types that go in and come out, `result` the one definition of the result
//! columns, `sweeps` the sweeps and their points, `queue` the claim, lease and completion
//! statements, `refine` the transaction in which threshold refinement adds points, `baselines` the named copies of finished sweeps that later sweeps are compared
//! with, `warm` the sources of warm starts (the end states kept for a sweep's neighbours),
//! `workers` the registry of live worker pools.

mod baselines;
mod queue;
mod records;
mod refine;
mod result;
mod sweeps;
mod warm;
mod workers;

use std::collections::BTreeMap;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde_json::Value;
use sqlx::any::AnyPoolOptions;
use sqlx::{AnyPool, Executor, Row};
use thiserror::Error;

pub use baselines::{BaselinePoint, BaselineRecord, NewBaseline, Pinned, PinnedPoint};
pub use records::{
    Claimed, Counts, NewPoint, NewSweep, PointRecord, PointStatus, SweepRecord, SweepState, Totals,
};
pub use refine::{RefineInput, Refinement};
pub use result::{compared_output_names, Output, ResultRecord, OUTPUTS, OUTPUT_FIELDS};
pub use warm::{WarmCandidate, WARM_START_CANDIDATES};
pub use workers::{WorkerRecord, LIVE_WITHIN_S};

static SQLITE_MIGRATIONS: sqlx::migrate::Migrator = sqlx::migrate!("migrations/sqlite");
static POSTGRES_MIGRATIONS: sqlx::migrate::Migrator = sqlx::migrate!("migrations/postgres");

/// A failed store operation.
#[derive(Debug, Error)]
pub enum StoreError {
    /// A database URL that is none of `sqlite:…`, `postgres://…`, `postgresql://…` or a plain
    /// path (no `://`).
    #[error(
        "unsupported database URL '{0}': expected sqlite://PATH, a file path, or postgres://…"
    )]
    Url(String),
    /// The database refused or failed a connection or a statement.
    #[error("database error: {0}")]
    Sqlx(#[from] sqlx::Error),
    /// Applying the migrations at connection failed.
    #[error("migrating the database: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    /// The database is not one this binary may work on as it is: missing, without the schema,
    /// or at another schema version.
    #[error("{0}")]
    Schema(String),
    /// A stored status or parameter JSON that does not parse, or parameters that cannot be
    /// written as JSON.
    #[error("stored {what} is unreadable: {message}")]
    Corrupt {
        /// What was being read, e.g. `point status`.
        what: &'static str,
        /// The parse error.
        message: String,
    },
}

/// A store operation's outcome; the error is a [`StoreError`] unless given.
pub type Result<T, E = StoreError> = std::result::Result<T, E>;

/// The database behind a [`Store`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// An embedded SQLite file in WAL mode: one machine.
    Sqlite,
    /// A PostgreSQL server, whose queue several servers can share.
    Postgres,
}

/// Seconds since the Unix epoch: every stored time.
pub fn now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or(Duration::ZERO)
        .as_secs_f64()
}

fn params_of(text: &str) -> Result<BTreeMap<String, Value>> {
    serde_json::from_str(text).map_err(|e| StoreError::Corrupt {
        what: "point parameters",
        message: e.to_string(),
    })
}

/// The sweep store on one database.
#[derive(Debug, Clone)]
pub struct Store {
    pool: AnyPool,
    backend: Backend,
}

impl Store {
    /// Connects to `url` (`sqlite://PATH`, a plain file path, or `postgres://…`), creating an
    /// SQLite file if it is missing, and applies the migrations: the API server's way in.
    pub async fn connect(url: &str) -> Result<Self> {
        let store = Self::pool(url, true).await?;
        match store.backend {
            Backend::Sqlite => SQLITE_MIGRATIONS.run(&store.pool).await?,
            Backend::Postgres => POSTGRES_MIGRATIONS.run(&store.pool).await?,
        }
        Ok(store)
    }

    /// Opens an existing store whose schema is exactly this binary's, writing nothing: a
    /// worker's way in. A missing SQLite file, a database without the schema, and a schema of
    /// another version (migrations missing or unknown) are [`StoreError::Schema`] errors.
    pub async fn open(url: &str) -> Result<Self> {
        let store = Self::pool(url, false).await?;
        store.check_schema().await?;
        Ok(store)
    }

    /// The connection pool for `url`, the SQLite file created only when `create`.
    async fn pool(url: &str, create: bool) -> Result<Self> {
        sqlx::any::install_default_drivers();
        let (backend, url) = if url.starts_with("postgres://") || url.starts_with("postgresql://") {
            (Backend::Postgres, url.to_string())
        } else if let Some(path) = url
            .strip_prefix("sqlite://")
            .or(url.strip_prefix("sqlite:"))
        {
            (Backend::Sqlite, sqlite_url(path, create)?)
        } else if !url.contains("://") {
            (Backend::Sqlite, sqlite_url(url, create)?)
        } else {
            return Err(StoreError::Url(url.to_string()));
        };
        let options = AnyPoolOptions::new().max_connections(match backend {
            Backend::Sqlite => 4,
            Backend::Postgres => 8,
        });
        let pool = match backend {
            Backend::Sqlite => {
                options
                    .after_connect(|conn, _| {
                        Box::pin(async move {
                            // Per connection: wait for the writer instead of failing, and enforce
                            // ON DELETE CASCADE (off by default in SQLite).
                            conn.execute("PRAGMA busy_timeout = 10000").await?;
                            conn.execute("PRAGMA foreign_keys = ON").await?;
                            conn.execute("PRAGMA synchronous = NORMAL").await?;
                            Ok(())
                        })
                    })
                    .connect(&url)
                    .await?
            }
            Backend::Postgres => options.connect(&url).await?,
        };
        if backend == Backend::Sqlite && create {
            // WAL is a property of the file: readers never block the writer.
            sqlx::query("PRAGMA journal_mode = WAL")
                .execute(&pool)
                .await?;
        }
        Ok(Self { pool, backend })
    }

    /// Checks that the applied migrations are exactly this binary's.
    async fn check_schema(&self) -> Result<()> {
        let migrator = match self.backend {
            Backend::Sqlite => &SQLITE_MIGRATIONS,
            Backend::Postgres => &POSTGRES_MIGRATIONS,
        };
        let expected: Vec<i64> = migrator.iter().map(|m| m.version).collect();
        let rows =
            sqlx::query("SELECT version FROM _sqlx_migrations WHERE success ORDER BY version")
                .fetch_all(&self.pool)
                .await
                .map_err(|_| {
                    StoreError::Schema(
                        "the database has no flapsweep schema; `flapsweep serve` creates it".into(),
                    )
                })?;
        let applied = rows
            .iter()
            .map(|r| r.try_get::<i64, _>("version"))
            .collect::<std::result::Result<Vec<i64>, _>>()?;
        if applied != expected {
            let last = |v: &[i64]| v.last().map_or("none".to_string(), i64::to_string);
            return Err(StoreError::Schema(format!(
                "the database's schema is at migration {}, this binary's at {}; run the \
                 `flapsweep serve` of one version on it (it migrates) and workers of the same \
                 version",
                last(&applied),
                last(&expected)
            )));
        }
        Ok(())
    }

    /// Which database this store is on.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Closes the connection pool, waiting for connections in use to be returned.
    pub async fn close(&self) {
        self.pool.close().await;
    }

    /// A round trip to the database (health checks).
    pub async fn ping(&self) -> Result<()> {
        sqlx::query("SELECT 1 AS one").fetch_one(&self.pool).await?;
        Ok(())
    }

    /// The database's clock in Unix seconds, as SQL: leases are written and reaped against one
    /// clock, whatever the skew between the machines sharing the queue.
    fn now_sql(&self) -> &'static str {
        match self.backend {
            Backend::Sqlite => "((julianday('now') - 2440587.5) * 86400.0)",
            Backend::Postgres => "CAST(EXTRACT(EPOCH FROM clock_timestamp()) AS DOUBLE PRECISION)",
        }
    }
}

/// The sqlx URL of an SQLite file: created on first use when `create` (mode=rwc), else required
/// to exist.
fn sqlite_url(path: &str, create: bool) -> Result<String> {
    let path = path.split('?').next().unwrap_or(path);
    if create {
        return Ok(format!("sqlite://{path}?mode=rwc"));
    }
    if !std::path::Path::new(path).is_file() {
        return Err(StoreError::Schema(format!(
            "no SQLite database at {path}; `flapsweep serve` creates it"
        )));
    }
    Ok(format!("sqlite://{path}?mode=rw"))
}
