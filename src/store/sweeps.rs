//! Sweeps and their points: the one transaction that inserts a sweep with its points (those
//! already computed start done), reading sweeps with their counts and points with their results,
//! cancelling, deleting (results stay, as the cache), and the totals for /metrics.

use serde_json::Value;
use sqlx::any::AnyRow;
use sqlx::Row;
use std::sync::LazyLock;

use super::records::{PointStatus, SweepState};
use super::{
    now_s, params_of, result, Counts, NewSweep, PointRecord, Result, ResultRecord, Store,
    StoreError, SweepRecord, Totals,
};

/// A sweep's points in order, each with its result when done. Built once from constant text and
/// the result columns; nothing a request sends reaches it.
pub(super) static POINTS: LazyLock<String> = LazyLock::new(|| {
    format!(
        "SELECT p.id, p.idx, p.point_hash, p.params_json, p.status, p.attempts, p.error, \
         p.refined, {} \
         FROM points p LEFT JOIN results r \
         ON r.point_hash = p.point_hash AND r.solver_version = p.solver_version \
         AND p.status = 'done' WHERE p.sweep_id = $1 ORDER BY p.idx",
        *result::SELECT_LIST
    )
});

/// The newest result of a design, with its history.
static NEWEST_RESULT: LazyLock<String> = LazyLock::new(|| {
    format!(
        "SELECT {}, r.history_json FROM results r WHERE r.point_hash = $1 \
         ORDER BY r.created_at DESC LIMIT 1",
        *result::SELECT_LIST
    )
});

impl Store {
    /// Inserts a sweep and its points in one transaction. Points whose result is already stored
    /// for `solver_version` start done. Returns the sweep id.
    pub async fn create_sweep(&self, sweep: &NewSweep) -> Result<i64> {
        let now = now_s();
        let mut tx = self.pool.begin().await?;
        let id: i64 = sqlx::query(
            "INSERT INTO sweeps (name, request_json, base_json, doe, seed, solver_version, \
             priority, status, point_count, created_at, refining) \
             VALUES ($1, $2, $3, $4, $5, $6, $7, 'active', $8, $9, $10) RETURNING id",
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
        .bind(i64::from(sweep.refining))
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
            let at = PointAt {
                sweep_id: id,
                idx: idx as i64,
                priority: sweep.priority,
                solver_version: &sweep.solver_version,
                refined: false,
            };
            insert_point(&mut tx, &at, p, now).await?;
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
            state: SweepState::from_column(&row.try_get::<String, _>("status")?)?,
            point_count: row.try_get("point_count")?,
            created_at: row.try_get("created_at")?,
            tags: Vec::new(),
            counts: Counts::default(),
            refining: row.try_get::<i64, _>("refining")? != 0,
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
            let status = PointStatus::from_column(&row.try_get::<String, _>("status")?)?;
            sweep.counts.add(status, row.try_get("n")?);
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

    /// The sweep `id` with its tags, counts and mean solve time; None if there is none.
    pub async fn sweep(&self, id: i64) -> Result<Option<SweepRecord>> {
        let row = sqlx::query(
            "SELECT id, name, request_json, doe, seed, solver_version, priority, status, \
             point_count, created_at, refining FROM sweeps WHERE id = $1",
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
                     point_count, created_at, refining FROM sweeps \
                     WHERE id IN (SELECT sweep_id FROM sweep_tags WHERE tag = $1) ORDER BY id DESC",
                )
                .bind(tag.to_string())
                .fetch_all(&self.pool)
                .await?,
                None => sqlx::query(
                    "SELECT id, name, request_json, doe, seed, solver_version, priority, status, \
                     point_count, created_at, refining FROM sweeps ORDER BY id DESC",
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
    /// their next heartbeat). Returns false if there is no such sweep, or it was already cancelled
    /// or had no point left to run (it is left as it is).
    pub async fn cancel_sweep(&self, id: i64) -> Result<bool> {
        let mut tx = self.pool.begin().await?;
        // The points first: a worker completing the last one at the same moment either commits
        // before (nothing left to cancel, the sweep keeps its state) or waits for this
        // transaction; the sweep is never labelled cancelled with every point done.
        let stopped = sqlx::query(
            "UPDATE points SET status = 'cancelled', lease_owner = NULL, finished_at = $2 \
             WHERE sweep_id = $1 AND status IN ('queued', 'running')",
        )
        .bind(id)
        .bind(now_s())
        .execute(&mut *tx)
        .await?
        .rows_affected();
        if stopped == 0 {
            return Ok(false);
        }
        sqlx::query("UPDATE sweeps SET status = 'cancelled' WHERE id = $1")
            .bind(id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(true)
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

    /// The points of a sweep in order, with their results.
    pub async fn points(&self, sweep_id: i64) -> Result<Vec<PointRecord>> {
        let rows = sqlx::query(POINTS.as_str())
            .bind(sweep_id)
            .fetch_all(&self.pool)
            .await?;
        rows.iter().map(point_of).collect()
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
        let row = sqlx::query(NEWEST_RESULT.as_str())
            .bind(hash)
            .fetch_optional(&self.pool)
            .await?;
        let result = match row {
            Some(row) => result::read(&row, true)?,
            None => None,
        };
        Ok(Some((design_json, result)))
    }

    /// Points of all sweeps by status, and the number of stored results.
    pub async fn totals(&self) -> Result<Totals> {
        let mut totals = Totals::default();
        for row in sqlx::query("SELECT status, COUNT(*) AS n FROM points GROUP BY status")
            .fetch_all(&self.pool)
            .await?
        {
            let status = PointStatus::from_column(&row.try_get::<String, _>("status")?)?;
            totals.points.add(status, row.try_get("n")?);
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

/// A point in a row selected with [`POINTS`].
pub(super) fn point_of(row: &AnyRow) -> Result<PointRecord> {
    Ok(PointRecord {
        point_id: row.try_get("id")?,
        idx: row.try_get("idx")?,
        hash: row.try_get("point_hash")?,
        params: params_of(&row.try_get::<String, _>("params_json")?)?,
        status: PointStatus::from_column(&row.try_get::<String, _>("status")?)?,
        attempts: row.try_get("attempts")?,
        error: row.try_get("error")?,
        refined: row.try_get::<i64, _>("refined")? != 0,
        result: result::read(row, false)?,
    })
}

/// Where a point goes: its sweep, its place in the sweep and what it inherits from it.
pub(super) struct PointAt<'a> {
    pub sweep_id: i64,
    pub idx: i64,
    pub priority: i64,
    pub solver_version: &'a str,
    pub refined: bool,
}

/// Inserts a point of a sweep with its typed parameters, done at once when its result is stored.
/// A design the sweep already has is left as it is; returns the inserted point's status, None
/// when it was not inserted.
pub(super) async fn insert_point(
    tx: &mut sqlx::Transaction<'_, sqlx::Any>,
    at: &PointAt<'_>,
    p: &super::NewPoint,
    now: f64,
) -> Result<Option<PointStatus>> {
    let cached =
        sqlx::query("SELECT 1 AS hit FROM results WHERE point_hash = $1 AND solver_version = $2")
            .bind(&p.hash)
            .bind(at.solver_version)
            .fetch_optional(&mut **tx)
            .await?
            .is_some();
    let params_json = serde_json::to_string(&p.params).map_err(|e| StoreError::Corrupt {
        what: "point parameters",
        message: e.to_string(),
    })?;
    let status = if cached {
        PointStatus::Done
    } else {
        PointStatus::Queued
    };
    let row = sqlx::query(
        "INSERT INTO points (sweep_id, idx, point_hash, params_json, design_json, status, \
         priority, solver_version, finished_at, refined, warm_start) \
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, CASE WHEN $6 = 'done' THEN $9 END, $10, $11) \
         ON CONFLICT (sweep_id, point_hash) DO NOTHING RETURNING id",
    )
    .bind(at.sweep_id)
    .bind(at.idx)
    .bind(&p.hash)
    .bind(params_json)
    .bind(&p.design_json)
    .bind(status.as_str())
    .bind(at.priority)
    .bind(at.solver_version)
    .bind(now)
    .bind(i64::from(at.refined))
    .bind(i64::from(p.warm_start))
    .fetch_optional(&mut **tx)
    .await?;
    let Some(row) = row else { return Ok(None) };
    let point_id: i64 = row.try_get("id")?;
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
        .execute(&mut **tx)
        .await?;
    }
    Ok(Some(status))
}
