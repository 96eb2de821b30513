//! The queue: the `points` table leased point by point. A claim is (owner, attempt) with an
//! expiry on the database's clock; heartbeats renew it, completion stores the result once and
//! marks every queued point of the same design and version done, failures retry or not, and
//! the reaper requeues points whose lease ran out. Each is one statement or a short transaction,
//! never held across a solve.

use sqlx::any::{Any, AnyArguments};
use sqlx::query::Query;
use sqlx::Row;

use super::{now_s, result, Backend, Claimed, Result, ResultRecord, Store};

impl Store {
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
             RETURNING id, sweep_id, point_hash, design_json, attempts, warm_start",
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
                    warm_start: r.try_get::<i64, _>("warm_start")? != 0,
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
        Ok(held(sqlx::query(&sql).bind(lease_s), claim, owner)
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
        result::insert(&claim.hash, result, now)
            .execute(&mut *tx)
            .await?;
        if let Some(state) = &result.end_state {
            sqlx::query(
                "INSERT INTO end_states (point_hash, solver_version, state) VALUES ($1, $2, $3) \
                 ON CONFLICT (point_hash, solver_version) DO NOTHING",
            )
            .bind(&claim.hash)
            .bind(&result.solver_version)
            .bind(state.as_slice())
            .execute(&mut *tx)
            .await?;
        }
        let sql = format!(
            "UPDATE points SET status = 'done', finished_at = {}, lease_owner = NULL, \
             error = NULL \
             WHERE id = $1 AND lease_owner = $2 AND attempts = $3 AND status = 'running'",
            self.now_sql()
        );
        let ours = held(sqlx::query(&sql), claim, owner)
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
        Ok(held(sqlx::query(&sql), claim, owner)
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
        let query = sqlx::query(&sql)
            .bind(i64::from(retry))
            .bind(max_attempts)
            .bind(error);
        Ok(held(query, claim, owner)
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
}

/// Binds the guard of a statement on a point this worker holds: `id`, `lease_owner` and
/// `attempts`, in that order, as the last three parameters (the claim is (owner, attempt)).
fn held<'q>(
    query: Query<'q, Any, AnyArguments<'q>>,
    claim: &Claimed,
    owner: &'q str,
) -> Query<'q, Any, AnyArguments<'q>> {
    query.bind(claim.point_id).bind(owner).bind(claim.attempts)
}
