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

use std::collections::BTreeMap;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde_json::Value;
use sqlx::any::{AnyPoolOptions, AnyRow};
use sqlx::{AnyPool, Executor, Row};
use thiserror::Error;

static SQLITE_MIGRATIONS: sqlx::migrate::Migrator = sqlx::migrate!("migrations/sqlite");
static POSTGRES_MIGRATIONS: sqlx::migrate::Migrator = sqlx::migrate!("migrations/postgres");

#[derive(Debug, Error)]
pub enum StoreError {
    #[error(
        "unsupported database URL '{0}': expected sqlite://PATH, a file path, or postgres://…"
    )]
    Url(String),
    #[error("database error: {0}")]
    Sqlx(#[from] sqlx::Error),
    #[error("migrating the database: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    #[error("stored {what} is unreadable: {message}")]
    Corrupt { what: &'static str, message: String },
}

pub type Result<T, E = StoreError> = std::result::Result<T, E>;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    Sqlite,
    Postgres,
}

/// Seconds since the Unix epoch: every stored time.
pub fn now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or(Duration::ZERO)
        .as_secs_f64()
}

/// A sweep to insert with its points.
#[derive(Debug, Clone)]
pub struct NewSweep {
    pub name: String,
    pub request_json: String,
    pub base_json: String,
    pub doe: String,
    pub seed: u64,
    pub solver_version: String,
    pub priority: i64,
    pub tags: Vec<String>,
    pub points: Vec<NewPoint>,
}

#[derive(Debug, Clone)]
pub struct NewPoint {
    pub hash: String,
    pub params: BTreeMap<String, Value>,
    pub design_json: String,
}

/// Points of a sweep by status.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, utoipa::ToSchema)]
pub struct Counts {
    pub queued: i64,
    pub running: i64,
    pub done: i64,
    pub failed: i64,
    pub cancelled: i64,
}

impl Counts {
    pub fn total(&self) -> i64 {
        self.queued + self.running + self.done + self.failed + self.cancelled
    }

    fn add(&mut self, status: &str, n: i64) {
        match status {
            "queued" => self.queued += n,
            "running" => self.running += n,
            "done" => self.done += n,
            "failed" => self.failed += n,
            _ => self.cancelled += n,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct SweepRecord {
    pub id: i64,
    pub name: String,
    pub request_json: String,
    pub doe: String,
    pub seed: u64,
    pub solver_version: String,
    pub priority: i64,
    /// `active` or `cancelled`.
    pub status: String,
    pub point_count: i64,
    pub created_at: f64,
    pub tags: Vec<String>,
    pub counts: Counts,
    /// Mean solve time of the points this sweep computed itself (cache hits excluded).
    pub mean_solve_s: Option<f64>,
}

/// A claimed point, leased to its owner.
#[derive(Debug, Clone, PartialEq)]
pub struct Claimed {
    pub point_id: i64,
    pub sweep_id: i64,
    pub hash: String,
    pub design_json: String,
    pub attempts: i64,
}

/// What a solve produced, as stored.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, utoipa::ToSchema)]
pub struct ResultRecord {
    pub solver_version: String,
    pub mean_thrust_gf: f64,
    pub mean_roll_nmm: f64,
    pub mean_pitch_nmm: f64,
    pub mean_yaw_nmm: f64,
    pub peak_roll_nmm: f64,
    pub peak_pitch_nmm: f64,
    pub peak_yaw_nmm: f64,
    pub power_mw: f64,
    pub tip_displacement_mm: f64,
    pub pitch_amplitude_deg: f64,
    pub mid_stroke_aoa_deg: f64,
    pub wing_mass_g: f64,
    pub vehicle_mass_g: f64,
    pub cycles: i64,
    pub steps: i64,
    pub newton_iterations: i64,
    pub periodic: bool,
    pub solve_s: f64,
    pub warnings: String,
    #[serde(skip)]
    pub history_json: Option<String>,
}

/// The numeric outputs of a result by name: what results can be filtered and sorted on.
pub const OUTPUT_FIELDS: [&str; 15] = [
    "mean_thrust_gf",
    "mean_roll_nmm",
    "mean_pitch_nmm",
    "mean_yaw_nmm",
    "peak_roll_nmm",
    "peak_pitch_nmm",
    "peak_yaw_nmm",
    "power_mw",
    "tip_displacement_mm",
    "pitch_amplitude_deg",
    "mid_stroke_aoa_deg",
    "wing_mass_g",
    "vehicle_mass_g",
    "solve_s",
    "cycles",
];

impl ResultRecord {
    pub fn output(&self, name: &str) -> Option<f64> {
        Some(match name {
            "mean_thrust_gf" => self.mean_thrust_gf,
            "mean_roll_nmm" => self.mean_roll_nmm,
            "mean_pitch_nmm" => self.mean_pitch_nmm,
            "mean_yaw_nmm" => self.mean_yaw_nmm,
            "peak_roll_nmm" => self.peak_roll_nmm,
            "peak_pitch_nmm" => self.peak_pitch_nmm,
            "peak_yaw_nmm" => self.peak_yaw_nmm,
            "power_mw" => self.power_mw,
            "tip_displacement_mm" => self.tip_displacement_mm,
            "pitch_amplitude_deg" => self.pitch_amplitude_deg,
            "mid_stroke_aoa_deg" => self.mid_stroke_aoa_deg,
            "wing_mass_g" => self.wing_mass_g,
            "vehicle_mass_g" => self.vehicle_mass_g,
            "solve_s" => self.solve_s,
            "cycles" => self.cycles as f64,
            _ => return None,
        })
    }
}

/// One point of a sweep with its result when done.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRecord {
    pub point_id: i64,
    pub idx: i64,
    pub hash: String,
    pub params: BTreeMap<String, Value>,
    pub status: String,
    pub attempts: i64,
    pub error: Option<String>,
    pub result: Option<ResultRecord>,
}

/// Totals over the whole store, for /metrics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Totals {
    pub points: Counts,
    pub results: i64,
}

const RESULT_COLUMNS: &str = "r.solver_version AS r_version, r.mean_thrust_gf, r.mean_roll_nmm, \
     r.mean_pitch_nmm, r.mean_yaw_nmm, r.peak_roll_nmm, r.peak_pitch_nmm, r.peak_yaw_nmm, \
     r.power_mw, r.tip_displacement_mm, r.pitch_amplitude_deg, r.mid_stroke_aoa_deg, \
     r.wing_mass_g, r.vehicle_mass_g, r.cycles, r.steps, r.newton_iterations, r.periodic, \
     r.solve_s, r.warnings";

fn result_of(row: &AnyRow, with_history: bool) -> Result<Option<ResultRecord>> {
    let Some(solver_version) = row.try_get::<Option<String>, _>("r_version")? else {
        return Ok(None);
    };
    Ok(Some(ResultRecord {
        solver_version,
        mean_thrust_gf: row.try_get("mean_thrust_gf")?,
        mean_roll_nmm: row.try_get("mean_roll_nmm")?,
        mean_pitch_nmm: row.try_get("mean_pitch_nmm")?,
        mean_yaw_nmm: row.try_get("mean_yaw_nmm")?,
        peak_roll_nmm: row.try_get("peak_roll_nmm")?,
        peak_pitch_nmm: row.try_get("peak_pitch_nmm")?,
        peak_yaw_nmm: row.try_get("peak_yaw_nmm")?,
        power_mw: row.try_get("power_mw")?,
        tip_displacement_mm: row.try_get("tip_displacement_mm")?,
        pitch_amplitude_deg: row.try_get("pitch_amplitude_deg")?,
        mid_stroke_aoa_deg: row.try_get("mid_stroke_aoa_deg")?,
        wing_mass_g: row.try_get("wing_mass_g")?,
        vehicle_mass_g: row.try_get("vehicle_mass_g")?,
        cycles: row.try_get("cycles")?,
        steps: row.try_get("steps")?,
        newton_iterations: row.try_get("newton_iterations")?,
        periodic: row.try_get::<i64, _>("periodic")? != 0,
        solve_s: row.try_get("solve_s")?,
        warnings: row.try_get("warnings")?,
        history_json: if with_history {
            row.try_get("history_json")?
        } else {
            None
        },
    }))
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
    /// SQLite file if it is missing, and applies the migrations.
    pub async fn connect(url: &str) -> Result<Self> {
        sqlx::any::install_default_drivers();
        let (backend, url) = if url.starts_with("postgres://") || url.starts_with("postgresql://") {
            (Backend::Postgres, url.to_string())
        } else if let Some(path) = url
            .strip_prefix("sqlite://")
            .or(url.strip_prefix("sqlite:"))
        {
            (Backend::Sqlite, sqlite_url(path))
        } else if !url.contains("://") {
            (Backend::Sqlite, sqlite_url(url))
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
        if backend == Backend::Sqlite {
            // WAL is a property of the file: readers never block the writer.
            sqlx::query("PRAGMA journal_mode = WAL")
                .execute(&pool)
                .await?;
        }
        match backend {
            Backend::Sqlite => SQLITE_MIGRATIONS.run(&pool).await?,
            Backend::Postgres => POSTGRES_MIGRATIONS.run(&pool).await?,
        }
        Ok(Self { pool, backend })
    }

    pub fn backend(&self) -> Backend {
        self.backend
    }

    pub async fn close(&self) {
        self.pool.close().await;
    }

    /// Inserts a sweep and its points in one transaction. Points whose result is already stored
    /// for `solver_version` start done. Returns the sweep id.
    pub async fn create_sweep(&self, sweep: &NewSweep) -> Result<i64> {
        let now = now_s();
        let mut tx = self.pool.begin().await?;
        let id: i64 = sqlx::query(
            "INSERT INTO sweeps (name, request_json, base_json, doe, seed, solver_version, \
             priority, status, point_count, created_at) \
             VALUES ($1, $2, $3, $4, $5, $6, $7, 'active', $8, $9) RETURNING id",
        )
        .bind(&sweep.name)
        .bind(&sweep.request_json)
        .bind(&sweep.base_json)
        .bind(&sweep.doe)
        // The u64 seed is stored bit for bit in a signed column.
        .bind(sweep.seed as i64)
        .bind(&sweep.solver_version)
        .bind(sweep.priority)
        .bind(sweep.points.len() as i64)
        .bind(now)
        .fetch_one(&mut *tx)
        .await?
        .try_get("id")?;
        for tag in &sweep.tags {
            sqlx::query(
                "INSERT INTO sweep_tags (sweep_id, tag) VALUES ($1, $2) ON CONFLICT DO NOTHING",
            )
            .bind(id)
            .bind(tag)
            .execute(&mut *tx)
            .await?;
        }
        for (idx, p) in sweep.points.iter().enumerate() {
            let cached = sqlx::query(
                "SELECT 1 AS hit FROM results WHERE point_hash = $1 AND solver_version = $2",
            )
            .bind(&p.hash)
            .bind(&sweep.solver_version)
            .fetch_optional(&mut *tx)
            .await?
            .is_some();
            let params_json =
                serde_json::to_string(&p.params).map_err(|e| StoreError::Corrupt {
                    what: "point parameters",
                    message: e.to_string(),
                })?;
            let point_id: i64 = sqlx::query(
                "INSERT INTO points (sweep_id, idx, point_hash, params_json, design_json, status, \
                 priority, solver_version, finished_at) \
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8, CASE WHEN $6 = 'done' THEN $9 END) \
                 RETURNING id",
            )
            .bind(id)
            .bind(idx as i64)
            .bind(&p.hash)
            .bind(params_json)
            .bind(&p.design_json)
            .bind(if cached { "done" } else { "queued" })
            .bind(sweep.priority)
            .bind(&sweep.solver_version)
            .bind(now)
            .fetch_one(&mut *tx)
            .await?
            .try_get("id")?;
            for (name, value) in &p.params {
                let (number, text) = match value {
                    Value::Number(n) => (n.as_f64(), None),
                    Value::Bool(b) => (Some(if *b { 1.0 } else { 0.0 }), None),
                    Value::String(s) => (None, Some(s.clone())),
                    other => (None, Some(other.to_string())),
                };
                sqlx::query(
                    "INSERT INTO point_params (point_id, name, value, text_value) \
                     VALUES ($1, $2, CASE WHEN $5 = 1 THEN $3 END, CASE WHEN $6 = 1 THEN $4 END)",
                )
                .bind(point_id)
                .bind(name)
                .bind(number.unwrap_or(0.0))
                .bind(text.clone().unwrap_or_default())
                .bind(i64::from(number.is_some()))
                .bind(i64::from(text.is_some()))
                .execute(&mut *tx)
                .await?;
            }
        }
        tx.commit().await?;
        Ok(id)
    }

    fn sweep_of(row: &AnyRow) -> Result<SweepRecord> {
        Ok(SweepRecord {
            id: row.try_get("id")?,
            name: row.try_get("name")?,
            request_json: row.try_get("request_json")?,
            doe: row.try_get("doe")?,
            seed: row.try_get::<i64, _>("seed")? as u64,
            solver_version: row.try_get("solver_version")?,
            priority: row.try_get("priority")?,
            status: row.try_get("status")?,
            point_count: row.try_get("point_count")?,
            created_at: row.try_get("created_at")?,
            tags: Vec::new(),
            counts: Counts::default(),
            mean_solve_s: None,
        })
    }

    async fn fill(&self, sweep: &mut SweepRecord) -> Result<()> {
        let rows = sqlx::query(
            "SELECT status, COUNT(*) AS n FROM points WHERE sweep_id = $1 GROUP BY status",
        )
        .bind(sweep.id)
        .fetch_all(&self.pool)
        .await?;
        for row in rows {
            let status: String = row.try_get("status")?;
            sweep.counts.add(&status, row.try_get("n")?);
        }
        sweep.tags = sqlx::query("SELECT tag FROM sweep_tags WHERE sweep_id = $1 ORDER BY tag")
            .bind(sweep.id)
            .fetch_all(&self.pool)
            .await?
            .iter()
            .map(|r| r.try_get("tag"))
            .collect::<Result<_, _>>()?;
        // Points this sweep solved itself started and finished; cache hits have no start.
        sweep.mean_solve_s = sqlx::query(
            "SELECT AVG(p.finished_at - p.started_at) AS mean_s FROM points p \
             WHERE p.sweep_id = $1 AND p.status = 'done' AND p.started_at IS NOT NULL",
        )
        .bind(sweep.id)
        .fetch_one(&self.pool)
        .await?
        .try_get("mean_s")?;
        Ok(())
    }

    pub async fn sweep(&self, id: i64) -> Result<Option<SweepRecord>> {
        let row = sqlx::query(
            "SELECT id, name, request_json, doe, seed, solver_version, priority, status, \
             point_count, created_at FROM sweeps WHERE id = $1",
        )
        .bind(id)
        .fetch_optional(&self.pool)
        .await?;
        let Some(row) = row else { return Ok(None) };
        let mut sweep = Self::sweep_of(&row)?;
        self.fill(&mut sweep).await?;
        Ok(Some(sweep))
    }

    /// All sweeps, newest first, optionally only those with `tag`.
    pub async fn sweeps(&self, tag: Option<&str>) -> Result<Vec<SweepRecord>> {
        let rows =
            match tag {
                Some(tag) => sqlx::query(
                    "SELECT id, name, request_json, doe, seed, solver_version, priority, status, \
                     point_count, created_at FROM sweeps \
                     WHERE id IN (SELECT sweep_id FROM sweep_tags WHERE tag = $1) ORDER BY id DESC",
                )
                .bind(tag.to_string())
                .fetch_all(&self.pool)
                .await?,
                None => sqlx::query(
                    "SELECT id, name, request_json, doe, seed, solver_version, priority, status, \
                     point_count, created_at FROM sweeps ORDER BY id DESC",
                )
                .fetch_all(&self.pool)
                .await?,
            };
        let mut out = Vec::with_capacity(rows.len());
        for row in rows {
            let mut sweep = Self::sweep_of(&row)?;
            self.fill(&mut sweep).await?;
            out.push(sweep);
        }
        Ok(out)
    }

    /// Cancels a sweep: its queued and running points become cancelled (running solves notice at
    /// their next heartbeat). Returns false if there is no such sweep.
    pub async fn cancel_sweep(&self, id: i64) -> Result<bool> {
        let mut tx = self.pool.begin().await?;
        let found = sqlx::query("UPDATE sweeps SET status = 'cancelled' WHERE id = $1")
            .bind(id)
            .execute(&mut *tx)
            .await?
            .rows_affected()
            > 0;
        sqlx::query(
            "UPDATE points SET status = 'cancelled', lease_owner = NULL, finished_at = $2 \
             WHERE sweep_id = $1 AND status IN ('queued', 'running')",
        )
        .bind(id)
        .bind(now_s())
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(found)
    }

    /// Deletes a sweep and its points; results stay, as the cache. False if there is none.
    pub async fn delete_sweep(&self, id: i64) -> Result<bool> {
        let mut tx = self.pool.begin().await?;
        // Explicit child deletes: the cascade needs SQLite's foreign_keys pragma, and this keeps
        // the behaviour independent of it.
        sqlx::query(
            "DELETE FROM point_params WHERE point_id IN (SELECT id FROM points WHERE sweep_id = $1)",
        )
        .bind(id)
        .execute(&mut *tx)
        .await?;
        sqlx::query("DELETE FROM points WHERE sweep_id = $1")
            .bind(id)
            .execute(&mut *tx)
            .await?;
        sqlx::query("DELETE FROM sweep_tags WHERE sweep_id = $1")
            .bind(id)
            .execute(&mut *tx)
            .await?;
        let found = sqlx::query("DELETE FROM sweeps WHERE id = $1")
            .bind(id)
            .execute(&mut *tx)
            .await?
            .rows_affected()
            > 0;
        tx.commit().await?;
        Ok(found)
    }

    /// The database's clock in Unix seconds, as SQL: leases are written and reaped against one
    /// clock, whatever the skew between the machines sharing the queue.
    fn now_sql(&self) -> &'static str {
        match self.backend {
            Backend::Sqlite => "((julianday('now') - 2440587.5) * 86400.0)",
            Backend::Postgres => "CAST(EXTRACT(EPOCH FROM clock_timestamp()) AS DOUBLE PRECISION)",
        }
    }

    /// Leases up to `limit` queued points of `solver_version` to `owner` for `lease_s` seconds,
    /// highest priority first, then oldest. Points submitted under another solver version are
    /// left to servers of that version: a result is always computed by the version it is stored
    /// under.
    pub async fn claim(
        &self,
        owner: &str,
        solver_version: &str,
        limit: usize,
        lease_s: f64,
    ) -> Result<Vec<Claimed>> {
        if limit == 0 {
            return Ok(Vec::new());
        }
        let lock = match self.backend {
            Backend::Sqlite => "",
            Backend::Postgres => "FOR UPDATE SKIP LOCKED",
        };
        // Built from constants only (the clock and the lock clause); values are bound.
        let sql = format!(
            "UPDATE points SET status = 'running', lease_owner = $1, \
             lease_expires_at = {now} + $2, attempts = attempts + 1, started_at = {now} \
             WHERE id IN (SELECT id FROM points WHERE status = 'queued' AND solver_version = $3 \
             ORDER BY priority DESC, id LIMIT $4 {lock}) \
             RETURNING id, sweep_id, point_hash, design_json, attempts",
            now = self.now_sql()
        );
        let rows = sqlx::query(&sql)
            .bind(owner)
            .bind(lease_s)
            .bind(solver_version)
            .bind(limit as i64)
            .fetch_all(&self.pool)
            .await?;
        let mut out: Vec<Claimed> = rows
            .iter()
            .map(|r| {
                Ok(Claimed {
                    point_id: r.try_get("id")?,
                    sweep_id: r.try_get("sweep_id")?,
                    hash: r.try_get("point_hash")?,
                    design_json: r.try_get("design_json")?,
                    attempts: r.try_get("attempts")?,
                })
            })
            .collect::<Result<_>>()?;
        out.sort_by_key(|c| c.point_id);
        Ok(out)
    }

    /// How many queued points wait for a solver version other than `solver_version`.
    pub async fn queued_for_other_versions(&self, solver_version: &str) -> Result<i64> {
        Ok(sqlx::query(
            "SELECT COUNT(*) AS n FROM points WHERE status = 'queued' AND solver_version <> $1",
        )
        .bind(solver_version)
        .fetch_one(&self.pool)
        .await?
        .try_get("n")?)
    }

    /// Extends a lease. False when the claim is no longer held (the point was cancelled,
    /// deleted, or reaped and perhaps claimed again): the solve should stop. A claim is the owner
    /// and the attempt number it was made at, so a stale claim never matches a newer one of the
    /// same process.
    pub async fn heartbeat(&self, claim: &Claimed, owner: &str, lease_s: f64) -> Result<bool> {
        let sql = format!(
            "UPDATE points SET lease_expires_at = {} + $1 \
             WHERE id = $2 AND lease_owner = $3 AND attempts = $4 AND status = 'running'",
            self.now_sql()
        );
        Ok(sqlx::query(&sql)
            .bind(lease_s)
            .bind(claim.point_id)
            .bind(owner)
            .bind(claim.attempts)
            .execute(&self.pool)
            .await?
            .rows_affected()
            > 0)
    }

    /// Whether a result for (hash, version) is stored.
    pub async fn has_result(&self, hash: &str, solver_version: &str) -> Result<bool> {
        Ok(sqlx::query(
            "SELECT 1 AS hit FROM results WHERE point_hash = $1 AND solver_version = $2",
        )
        .bind(hash)
        .bind(solver_version)
        .fetch_optional(&self.pool)
        .await?
        .is_some())
    }

    /// Stores a result (once: a second insert of the same key is ignored) and marks the claimed
    /// point done, with every queued point of the same design and version. False if the claim was
    /// lost meanwhile (the result is kept as cache all the same).
    pub async fn complete(
        &self,
        claim: &Claimed,
        owner: &str,
        result: &ResultRecord,
    ) -> Result<bool> {
        let now = now_s();
        let mut tx = self.pool.begin().await?;
        sqlx::query(
            "INSERT INTO results (point_hash, solver_version, mean_thrust_gf, mean_roll_nmm, \
             mean_pitch_nmm, mean_yaw_nmm, peak_roll_nmm, peak_pitch_nmm, peak_yaw_nmm, power_mw, \
             tip_displacement_mm, pitch_amplitude_deg, mid_stroke_aoa_deg, wing_mass_g, \
             vehicle_mass_g, cycles, steps, newton_iterations, periodic, solve_s, warnings, \
             history_json, created_at) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, \
             $13, $14, $15, $16, $17, $18, $19, $20, $21, CASE WHEN $24 = 1 THEN $22 END, $23) \
             ON CONFLICT (point_hash, solver_version) DO NOTHING",
        )
        .bind(&claim.hash)
        .bind(&result.solver_version)
        .bind(result.mean_thrust_gf)
        .bind(result.mean_roll_nmm)
        .bind(result.mean_pitch_nmm)
        .bind(result.mean_yaw_nmm)
        .bind(result.peak_roll_nmm)
        .bind(result.peak_pitch_nmm)
        .bind(result.peak_yaw_nmm)
        .bind(result.power_mw)
        .bind(result.tip_displacement_mm)
        .bind(result.pitch_amplitude_deg)
        .bind(result.mid_stroke_aoa_deg)
        .bind(result.wing_mass_g)
        .bind(result.vehicle_mass_g)
        .bind(result.cycles)
        .bind(result.steps)
        .bind(result.newton_iterations)
        .bind(i64::from(result.periodic))
        .bind(result.solve_s)
        .bind(&result.warnings)
        .bind(result.history_json.clone().unwrap_or_default())
        .bind(now)
        .bind(i64::from(result.history_json.is_some()))
        .execute(&mut *tx)
        .await?;
        let sql = format!(
            "UPDATE points SET status = 'done', finished_at = {}, lease_owner = NULL, \
             error = NULL \
             WHERE id = $1 AND lease_owner = $2 AND attempts = $3 AND status = 'running'",
            self.now_sql()
        );
        let ours = sqlx::query(&sql)
            .bind(claim.point_id)
            .bind(owner)
            .bind(claim.attempts)
            .execute(&mut *tx)
            .await?
            .rows_affected()
            > 0;
        let sql = format!(
            "UPDATE points SET status = 'done', finished_at = {} \
             WHERE point_hash = $1 AND solver_version = $2 AND status = 'queued'",
            self.now_sql()
        );
        sqlx::query(&sql)
            .bind(&claim.hash)
            .bind(&result.solver_version)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(ours)
    }

    /// Marks a claimed point done from an existing result (found at claim time).
    pub async fn complete_cached(&self, claim: &Claimed, owner: &str) -> Result<bool> {
        let sql = format!(
            "UPDATE points SET status = 'done', finished_at = {}, started_at = NULL, \
             lease_owner = NULL \
             WHERE id = $1 AND lease_owner = $2 AND attempts = $3 AND status = 'running'",
            self.now_sql()
        );
        Ok(sqlx::query(&sql)
            .bind(claim.point_id)
            .bind(owner)
            .bind(claim.attempts)
            .execute(&self.pool)
            .await?
            .rows_affected()
            > 0)
    }

    /// Records a failed attempt: back to the queue when `retry` and attempts remain, otherwise
    /// failed with `error`.
    pub async fn fail(
        &self,
        claim: &Claimed,
        owner: &str,
        error: &str,
        retry: bool,
        max_attempts: i64,
    ) -> Result<bool> {
        let sql = format!(
            "UPDATE points SET \
             status = CASE WHEN $1 = 1 AND attempts < $2 THEN 'queued' ELSE 'failed' END, \
             error = $3, lease_owner = NULL, finished_at = {} \
             WHERE id = $4 AND lease_owner = $5 AND attempts = $6 AND status = 'running'",
            self.now_sql()
        );
        Ok(sqlx::query(&sql)
            .bind(i64::from(retry))
            .bind(max_attempts)
            .bind(error)
            .bind(claim.point_id)
            .bind(owner)
            .bind(claim.attempts)
            .execute(&self.pool)
            .await?
            .rows_affected()
            > 0)
    }

    /// Gives back `owner`'s running points (graceful shutdown): queued again, the attempt not
    /// counted.
    pub async fn release(&self, owner: &str) -> Result<u64> {
        Ok(sqlx::query(
            "UPDATE points SET status = 'queued', lease_owner = NULL, lease_expires_at = NULL, \
             attempts = attempts - 1 WHERE lease_owner = $1 AND status = 'running'",
        )
        .bind(owner)
        .execute(&self.pool)
        .await?
        .rows_affected())
    }

    /// Requeues points whose lease ran out (their worker died), or fails them once they have
    /// used `max_attempts`. Returns how many it touched.
    pub async fn reap(&self, max_attempts: i64) -> Result<u64> {
        let sql = format!(
            "UPDATE points SET \
             status = CASE WHEN attempts < $1 THEN 'queued' ELSE 'failed' END, \
             error = CASE WHEN attempts < $1 THEN error \
                     ELSE 'the worker was lost on every attempt (lease expired)' END, \
             lease_owner = NULL \
             WHERE status = 'running' AND lease_expires_at < {}",
            self.now_sql()
        );
        Ok(sqlx::query(&sql)
            .bind(max_attempts)
            .execute(&self.pool)
            .await?
            .rows_affected())
    }

    /// The points of a sweep in order, with their results.
    pub async fn points(&self, sweep_id: i64) -> Result<Vec<PointRecord>> {
        let sql = format!(
            "SELECT p.id, p.idx, p.point_hash, p.params_json, p.status, p.attempts, p.error, \
             {RESULT_COLUMNS} FROM points p LEFT JOIN results r \
             ON r.point_hash = p.point_hash AND r.solver_version = p.solver_version \
             AND p.status = 'done' WHERE p.sweep_id = $1 ORDER BY p.idx"
        );
        // The text is built from constants only; nothing a request sends reaches it.
        let rows = sqlx::query(&sql)
            .bind(sweep_id)
            .fetch_all(&self.pool)
            .await?;
        rows.iter()
            .map(|row| {
                Ok(PointRecord {
                    point_id: row.try_get("id")?,
                    idx: row.try_get("idx")?,
                    hash: row.try_get("point_hash")?,
                    params: params_of(&row.try_get::<String, _>("params_json")?)?,
                    status: row.try_get("status")?,
                    attempts: row.try_get("attempts")?,
                    error: row.try_get("error")?,
                    result: result_of(row, false)?,
                })
            })
            .collect()
    }

    /// A design by hash with its newest result (history included), if any point has it.
    pub async fn point_by_hash(
        &self,
        hash: &str,
    ) -> Result<Option<(String, Option<ResultRecord>)>> {
        let Some(design) =
            sqlx::query("SELECT design_json FROM points WHERE point_hash = $1 LIMIT 1")
                .bind(hash)
                .fetch_optional(&self.pool)
                .await?
        else {
            return Ok(None);
        };
        let design_json: String = design.try_get("design_json")?;
        let sql = format!(
            "SELECT {RESULT_COLUMNS}, r.history_json FROM results r WHERE r.point_hash = $1 \
             ORDER BY r.created_at DESC LIMIT 1"
        );
        let row = sqlx::query(&sql)
            .bind(hash)
            .fetch_optional(&self.pool)
            .await?;
        let result = match row {
            Some(row) => result_of(&row, true)?,
            None => None,
        };
        Ok(Some((design_json, result)))
    }

    /// A round trip to the database (health checks).
    pub async fn ping(&self) -> Result<()> {
        sqlx::query("SELECT 1 AS one").fetch_one(&self.pool).await?;
        Ok(())
    }

    pub async fn totals(&self) -> Result<Totals> {
        let mut totals = Totals::default();
        for row in sqlx::query("SELECT status, COUNT(*) AS n FROM points GROUP BY status")
            .fetch_all(&self.pool)
            .await?
        {
            let status: String = row.try_get("status")?;
            totals.points.add(&status, row.try_get("n")?);
        }
        totals.results = sqlx::query("SELECT COUNT(*) AS n FROM results")
            .fetch_one(&self.pool)
            .await?
            .try_get("n")?;
        Ok(totals)
    }

    /// How many result rows exist for a hash (tests check that nothing is stored twice).
    pub async fn result_rows(&self, hash: &str) -> Result<i64> {
        Ok(
            sqlx::query("SELECT COUNT(*) AS n FROM results WHERE point_hash = $1")
                .bind(hash)
                .fetch_one(&self.pool)
                .await?
                .try_get("n")?,
        )
    }
}

fn sqlite_url(path: &str) -> String {
    let path = path.split('?').next().unwrap_or(path);
    // mode=rwc creates the file on first use.
    format!("sqlite://{path}?mode=rwc")
}
