//! The worker registry: each worker pool's row (owner, solver version, concurrency), renewed on
//! the database's clock while it runs and deleted when it stops, so the API's /metrics can list
//! the live pools across machines; and the rate at which results are stored.

use sqlx::Row;

use super::{Result, Store};

/// A pool is live while it renewed its row within this many seconds (it renews every second).
pub const LIVE_WITHIN_S: f64 = 10.0;

/// A live worker pool.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkerRecord {
    /// Its lease owner name (host, process id, start time).
    pub owner: String,
    /// The solver version it computes.
    pub solver_version: String,
    /// Points it solves at once.
    pub concurrency: i64,
    /// Seconds since it last renewed its row.
    pub heartbeat_age_s: f64,
}

impl Store {
    /// Registers a pool, or renews its row.
    pub async fn register_worker(
        &self,
        owner: &str,
        solver_version: &str,
        concurrency: usize,
    ) -> Result<()> {
        let sql = format!(
            "INSERT INTO workers (owner, solver_version, concurrency, started_at, last_seen) \
             VALUES ($1, $2, $3, {now}, {now}) \
             ON CONFLICT (owner) DO UPDATE SET last_seen = {now}",
            now = self.now_sql()
        );
        sqlx::query(&sql)
            .bind(owner)
            .bind(solver_version)
            .bind(concurrency as i64)
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// Removes a stopping pool's row.
    pub async fn deregister_worker(&self, owner: &str) -> Result<()> {
        sqlx::query("DELETE FROM workers WHERE owner = $1")
            .bind(owner)
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// The pools that renewed their rows within [`LIVE_WITHIN_S`], by owner.
    pub async fn live_workers(&self) -> Result<Vec<WorkerRecord>> {
        let sql = format!(
            "SELECT owner, solver_version, concurrency, {now} - last_seen AS age_s FROM workers \
             WHERE last_seen > {now} - $1 ORDER BY owner",
            now = self.now_sql()
        );
        let rows = sqlx::query(&sql)
            .bind(LIVE_WITHIN_S)
            .fetch_all(&self.pool)
            .await?;
        rows.iter()
            .map(|r| {
                Ok(WorkerRecord {
                    owner: r.try_get("owner")?,
                    solver_version: r.try_get("solver_version")?,
                    concurrency: r.try_get("concurrency")?,
                    heartbeat_age_s: r.try_get::<f64, _>("age_s")?.max(0.0),
                })
            })
            .collect()
    }

    /// Results stored within the last `seconds` (by the storing machines' clocks).
    pub async fn results_within(&self, seconds: f64) -> Result<i64> {
        Ok(
            sqlx::query("SELECT COUNT(*) AS n FROM results WHERE created_at > $1")
                .bind(super::now_s() - seconds)
                .fetch_one(&self.pool)
                .await?
                .try_get("n")?,
        )
    }
}
