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
    /// again on them. Returns the points added that wait for a worker, or None when the sweep is
    /// not refining (it never will be again).
    pub async fn refine_with<F>(&self, id: i64, mut plan: F) -> Result<Option<usize>>
    where
        F: FnMut(&RefineInput) -> Refinement,
    {
        let mut tx = self.pool.begin().await?;
        let Some(sweep) = hold(&mut tx, id).await? else {
            return Ok(None);
        };
        let mut input = RefineInput {
            request_json: sweep.request_json.clone(),
            base_json: sweep.base_json.clone(),
            points: Vec::new(),
        };
        let now = now_s();
        let mut queued = 0;
        loop {
            let rows = sqlx::query(POINTS.as_str())
                .bind(id)
                .fetch_all(&mut *tx)
                .await?;
            input.points = rows.iter().map(point_of).collect::<Result<_>>()?;
            let decision = plan(&input);
            let (added, newly_queued) =
                insert_refined(&mut tx, &sweep, &input.points, &decision.add, now).await?;
            queued += newly_queued;
            // The plan is a function of the points: one that neither adds a point nor waits
            // for one (its designs were all refused or already there) would say the same next
            // time, so the sweep is done with refinement rather than left running for ever.
            let waiting = queued > 0
                || input
                    .points
                    .iter()
                    .any(|p| matches!(p.status, PointStatus::Queued | PointStatus::Running));
            let finished = decision.finished || (added == 0 && !waiting);
            sqlx::query(
                "UPDATE sweeps SET point_count = point_count + $1, \
                 refining = CASE WHEN $2 = 1 THEN 0 ELSE 1 END WHERE id = $3",
            )
            .bind(added as i64)
            .bind(i64::from(finished))
            .bind(id)
            .execute(&mut *tx)
            .await?;
            // Points that wait for a worker, or nothing new: the next plan runs when they are
            // done. Points done from the cache: plan again now.
            if finished || added == 0 || queued > 0 {
                break;
            }
        }
        tx.commit().await?;
        Ok(Some(queued))
    }
}

/// What the points refinement adds inherit from their sweep.
struct HeldSweep {
    id: i64,
    request_json: String,
    base_json: String,
    priority: i64,
    solver_version: String,
}

/// Takes the refining sweep `id` for this transaction, or None if it is not refining. A write
/// first: PostgreSQL locks the row until commit and SQLite takes its write lock, so the reads
/// that follow see every other planner's points.
async fn hold(tx: &mut sqlx::Transaction<'_, sqlx::Any>, id: i64) -> Result<Option<HeldSweep>> {
    let held = sqlx::query(
        "UPDATE sweeps SET refining = refining \
         WHERE id = $1 AND refining = 1 AND status = 'active'",
    )
    .bind(id)
    .execute(&mut **tx)
    .await?
    .rows_affected()
        > 0;
    if !held {
        return Ok(None);
    }
    let row = sqlx::query(
        "SELECT request_json, base_json, priority, solver_version FROM sweeps WHERE id = $1",
    )
    .bind(id)
    .fetch_one(&mut **tx)
    .await?;
    Ok(Some(HeldSweep {
        id,
        request_json: row.try_get("request_json")?,
        base_json: row.try_get("base_json")?,
        priority: row.try_get("priority")?,
        solver_version: row.try_get("solver_version")?,
    }))
}

/// Inserts refined points after the sweep's last; returns how many were inserted and how many
/// of those wait for a worker (the others were done from the cache).
async fn insert_refined(
    tx: &mut sqlx::Transaction<'_, sqlx::Any>,
    sweep: &HeldSweep,
    existing: &[PointRecord],
    add: &[NewPoint],
    now: f64,
) -> Result<(usize, usize)> {
    let mut idx = existing.iter().map(|p| p.idx + 1).max().unwrap_or(0);
    let (mut added, mut queued) = (0, 0);
    for point in add {
        let at = PointAt {
            sweep_id: sweep.id,
            idx,
            priority: sweep.priority,
            solver_version: &sweep.solver_version,
            refined: true,
        };
        match insert_point(tx, &at, point, now).await? {
            Some(PointStatus::Queued) => queued += 1,
            Some(_) => {}
            None => continue,
        }
        idx += 1;
        added += 1;
    }
    Ok((added, queued))
}
