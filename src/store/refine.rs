//! The store's side of threshold refinement: which sweeps may need points added, and one
//! transaction that holds a sweep while a caller's plan reads its points and decides what to add.
//! The plan itself is the caller's (pure); the store only serialises planners of one sweep, so
//! that each sees the points the others added, and stores the outcome atomically with the reads.

use sqlx::Row;

use super::records::PointStatus;
use super::sweeps::{insert_point, point_of, PointAt, POINTS};
use super::{now_s, NewPoint, PointRecord, Result, Store};

/// A refining sweep as a plan sees it.
#[derive(Debug, Clone)]
pub struct RefineInput {
    /// `sweeps.request_json`: the request as submitted, with its `refine`.
    pub request_json: String,
    /// `sweeps.base_json`: the resolved base design.
    pub base_json: String,
    /// Its points in order, each with its result when done.
    pub points: Vec<PointRecord>,
}

/// What a plan decided.
#[derive(Debug, Clone, Default)]
pub struct Refinement {
    /// Points to add (a design the sweep already has is skipped).
    pub add: Vec<NewPoint>,
    /// Nothing more will be added: the sweep completes once its points are done.
    pub finished: bool,
}

impl Store {
    /// Whether the sweep `id` is refining (active, and refinement may still add points).
    pub async fn is_refining(&self, id: i64) -> Result<bool> {
        Ok(sqlx::query(
            "SELECT 1 AS hit FROM sweeps WHERE id = $1 AND refining = 1 AND status = 'active'",
        )
        .bind(id)
        .fetch_optional(&self.pool)
        .await?
        .is_some())
    }

    /// Refining sweeps with no point queued or running: their plan may add points (their last
    /// point was finished by another sweep's result, by the cache at submission, or by a process
    /// that died before planning).
    pub async fn sweeps_to_refine(&self) -> Result<Vec<i64>> {
        sqlx::query(
            "SELECT s.id FROM sweeps s WHERE s.refining = 1 AND s.status = 'active' \
             AND NOT EXISTS (SELECT 1 FROM points p WHERE p.sweep_id = s.id \
             AND p.status IN ('queued', 'running')) ORDER BY s.id",
        )
        .fetch_all(&self.pool)
        .await?
        .iter()
        .map(|r| Ok(r.try_get("id")?))
        .collect()
    }

    /// Runs `plan` on the refining sweep `id` and stores its decision, in one transaction that
    /// holds the sweep's row. Points added whose results are stored start done, and the plan runs
    /// again on them. Returns the points added that wait for a worker; 0 when the sweep is not
    /// refining.
    pub async fn refine_with<F>(&self, id: i64, mut plan: F) -> Result<usize>
    where
        F: FnMut(&RefineInput) -> Refinement,
    {
        let mut tx = self.pool.begin().await?;
        // A write first: PostgreSQL locks the row until commit, SQLite takes its write lock, so
        // the reads below see every other planner's points.
        let held = sqlx::query(
            "UPDATE sweeps SET refining = refining \
             WHERE id = $1 AND refining = 1 AND status = 'active'",
        )
        .bind(id)
        .execute(&mut *tx)
        .await?
        .rows_affected()
            > 0;
        if !held {
            return Ok(0);
        }
        let sweep = sqlx::query(
            "SELECT request_json, base_json, priority, solver_version FROM sweeps WHERE id = $1",
        )
        .bind(id)
        .fetch_one(&mut *tx)
        .await?;
        let solver_version: String = sweep.try_get("solver_version")?;
        let mut input = RefineInput {
            request_json: sweep.try_get("request_json")?,
            base_json: sweep.try_get("base_json")?,
            points: Vec::new(),
        };
        let priority: i64 = sweep.try_get("priority")?;
        let now = now_s();
        let mut queued = 0;
        loop {
            let rows = sqlx::query(POINTS.as_str())
                .bind(id)
                .fetch_all(&mut *tx)
                .await?;
            input.points = rows.iter().map(point_of).collect::<Result<_>>()?;
            let decision = plan(&input);
            let mut next_idx = input.points.iter().map(|p| p.idx + 1).max().unwrap_or(0);
            let mut added = 0;
            for point in &decision.add {
                let at = PointAt {
                    sweep_id: id,
                    idx: next_idx,
                    priority,
                    solver_version: &solver_version,
                    refined: true,
                };
                match insert_point(&mut tx, &at, point, now).await? {
                    Some(PointStatus::Queued) => queued += 1,
                    Some(_) => {}
                    None => continue,
                }
                next_idx += 1;
                added += 1;
            }
            sqlx::query(
                "UPDATE sweeps SET point_count = point_count + $1, \
                 refining = CASE WHEN $2 = 1 THEN 0 ELSE 1 END WHERE id = $3",
            )
            .bind(added as i64)
            .bind(i64::from(decision.finished))
            .bind(id)
            .execute(&mut *tx)
            .await?;
            // Points that wait for a worker, or nothing new: the next plan runs when they are
            // done. Points done from the cache: plan again now.
            if decision.finished || added == 0 || queued > 0 {
                break;
            }
        }
        tx.commit().await?;
        Ok(queued)
    }
}
