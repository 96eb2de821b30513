//! What the API answers, as typed views: sweeps with their progress, pages of results,
//! feasibility reports, single points and health; and the sweep status users see, which follows
//! from the stored state and the points' counts.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::ToSchema;

use crate::store::{
    Counts, PointRecord, PointStatus, ResultRecord, SweepRecord, SweepState, WorkerRecord,
};
use crate::sweep::feasibility::{self, PointFeasibility, PointThrust, Threshold, Verdict};
use crate::sweep::refine::RefinedThreshold;

/// A sweep's state as users see it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum SweepStatus {
    /// No point has started.
    Queued,
    /// Some point is running, done or failed, and some are still queued or running.
    Running,
    /// Every point is done or failed.
    Completed,
    /// Cancelled by a user: no point runs any more.
    Cancelled,
}

impl SweepStatus {
    /// The status of a stored sweep: cancelled if a user cancelled it, else from its counts; a
    /// sweep whose refinement may still add points is not completed yet.
    pub fn of(s: &SweepRecord) -> Self {
        let c = &s.counts;
        if s.state == SweepState::Cancelled {
            Self::Cancelled
        } else if c.queued + c.running == 0 && !s.refining {
            Self::Completed
        } else if c.running > 0 || c.done + c.failed > 0 {
            Self::Running
        } else {
            Self::Queued
        }
    }

    /// The wire name: `queued`, `running`, `completed` or `cancelled`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Queued => "queued",
            Self::Running => "running",
            Self::Completed => "completed",
            Self::Cancelled => "cancelled",
        }
    }

    /// Nothing will change any more.
    pub fn is_final(self) -> bool {
        matches!(self, Self::Completed | Self::Cancelled)
    }
}

/// Paths of the sweep's endpoints.
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepLinks {
    /// The sweep: `/api/sweeps/{id}`.
    #[serde(rename = "self")]
    pub this: String,
    /// Its progress as server-sent events: `/api/sweeps/{id}/events`.
    pub events: String,
    /// Its points: `/api/sweeps/{id}/results`.
    pub results: String,
    /// Its climb-weight feasibility: `/api/sweeps/{id}/feasibility`.
    pub feasibility: String,
}

/// A sweep with its progress.
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepView {
    /// The sweep id.
    pub id: i64,
    /// The name given at submission.
    pub name: String,
    /// Queued, running, completed or cancelled.
    pub status: SweepStatus,
    /// `full_factorial`, `one_at_a_time` or `latin_hypercube`.
    pub doe: String,
    /// The Latin-hypercube seed (stored for every sweep, so the points can be regenerated), at
    /// most 2^53 − 1.
    #[schema(minimum = 0, maximum = 9_007_199_254_740_991_u64)]
    pub seed: u64,
    /// The solver version the sweep's points are computed with.
    pub solver_version: String,
    /// Higher runs first.
    pub priority: i64,
    /// Tags for filtering, sorted.
    pub tags: Vec<String>,
    /// Unix seconds.
    pub created_at: f64,
    /// Number of points (identical designs counted once).
    pub points: i64,
    /// Points by status.
    pub counts: Counts,
    /// Finished (done, failed or cancelled) points over all points.
    pub progress: f64,
    /// Seconds to completion: mean solve time × remaining points / the solvers of the sweep's
    /// version at work in every live worker pool; null before the first solve of the sweep, and
    /// while no live pool computes its version.
    pub eta_s: Option<f64>,
    /// The varied parameters as submitted.
    #[schema(value_type = Object)]
    pub vary: Value,
    /// The request as submitted, with the seed the service picked when it had none.
    #[schema(value_type = Object)]
    pub request: Value,
    /// Paths of the sweep's endpoints.
    pub links: SweepLinks,
    /// On submission only: points already done from the cache.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cached: Option<i64>,
}

/// The solvers at work for each solver version: the concurrency of every live worker pool,
/// across machines, from the worker registry.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Solvers(BTreeMap<String, usize>);

impl Solvers {
    /// Sums the live pools' concurrency by version, counting at least `own` solvers of
    /// `own_version` (this server's pool, before its first registration lands).
    pub fn new(live: &[WorkerRecord], own_version: &str, own: usize) -> Self {
        let mut by_version = BTreeMap::<String, usize>::new();
        for w in live {
            *by_version.entry(w.solver_version.clone()).or_default() +=
                usize::try_from(w.concurrency).unwrap_or(0);
        }
        let mine = by_version.entry(own_version.to_string()).or_default();
        *mine = (*mine).max(own);
        Self(by_version)
    }

    /// How many points of `solver_version` are solved at once.
    pub fn of(&self, solver_version: &str) -> usize {
        self.0.get(solver_version).copied().unwrap_or(0)
    }
}

impl SweepView {
    /// The view of a stored sweep, its ETA for `solvers` solving its points at once.
    pub fn of(s: &SweepRecord, solvers: usize) -> Self {
        let c: &Counts = &s.counts;
        let total = c.total().max(1) as f64;
        let finished = (c.done + c.failed + c.cancelled) as f64;
        let remaining = (c.queued + c.running) as f64;
        let status = SweepStatus::of(s);
        let eta_s = match s.mean_solve_s {
            _ if status.is_final() => Some(0.0),
            Some(_) if solvers == 0 => None,
            Some(mean) => Some(mean * remaining / solvers as f64),
            None => None,
        };
        let request: Value = serde_json::from_str(&s.request_json).unwrap_or(Value::Null);
        Self {
            id: s.id,
            name: s.name.clone(),
            status,
            doe: s.doe.clone(),
            seed: s.seed,
            solver_version: s.solver_version.clone(),
            priority: s.priority,
            tags: s.tags.clone(),
            created_at: s.created_at,
            points: s.point_count,
            counts: *c,
            progress: finished / total,
            eta_s,
            vary: request.get("vary").cloned().unwrap_or(Value::Null),
            request,
            links: SweepLinks {
                this: format!("/api/sweeps/{}", s.id),
                events: format!("/api/sweeps/{}/events", s.id),
                results: format!("/api/sweeps/{}/results", s.id),
                feasibility: format!("/api/sweeps/{}/feasibility", s.id),
            },
            cached: None,
        }
    }
}

/// The answer of `GET /api/sweeps`.
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepList {
    /// The sweeps, newest first.
    pub sweeps: Vec<SweepView>,
}

/// One point of a sweep.
#[derive(Debug, Serialize, ToSchema)]
pub struct ResultRow {
    /// The point's id.
    pub point_id: i64,
    /// Position in the sweep's expansion.
    pub index: i64,
    /// SHA-256 of the canonical design, 64 hex digits (`GET /api/points/{hash}`).
    pub hash: String,
    /// Queued, running, done, failed or cancelled.
    pub status: PointStatus,
    /// Times a worker claimed the point (claims given back at shutdown not counted).
    pub attempts: i64,
    /// The varied parameters' values.
    #[schema(value_type = Object)]
    pub params: BTreeMap<String, Value>,
    /// The outputs once done.
    pub outputs: Option<ResultRecord>,
    /// Why the point failed, or why its last attempt did while it is retried.
    pub error: Option<String>,
}

impl From<&PointRecord> for ResultRow {
    fn from(p: &PointRecord) -> Self {
        Self {
            point_id: p.point_id,
            index: p.idx,
            hash: p.hash.clone(),
            status: p.status,
            attempts: p.attempts,
            params: p.params.clone(),
            outputs: p.result.clone(),
            error: p.error.clone(),
        }
    }
}

/// A page of a sweep's points (`GET /api/sweeps/{id}/results`).
#[derive(Debug, Serialize, ToSchema)]
pub struct ResultsPage {
    /// The sweep id.
    pub sweep_id: i64,
    /// Rows after filtering, before paging.
    pub total: usize,
    /// Rows skipped before this page.
    pub offset: usize,
    /// Largest number of rows on a page.
    pub limit: usize,
    /// The page's rows, filtered and sorted.
    pub rows: Vec<ResultRow>,
}

/// Climb-weight feasibility of a sweep's done points (`GET /api/sweeps/{id}/feasibility`).
#[derive(Debug, Serialize, ToSchema)]
pub struct FeasibilityReport {
    /// The sweep id.
    pub sweep_id: i64,
    /// The weight asked for; null when each design's own mass model was used.
    pub weight_g: Option<f64>,
    /// Where the weights come from: `request`, or `vehicle mass model of each design`.
    pub weight_source: String,
    /// Thrust reserve over the weight required to climb, per cent.
    pub margin_pct: f64,
    /// Points with a result (the ones assessed).
    pub points_done: usize,
    /// All points of the sweep.
    pub points_total: i64,
    /// Points whose verdict is `climb`.
    pub climbing_points: usize,
    /// Each done point's margin, verdict and climb acceleration.
    pub points: Vec<PointFeasibility>,
    /// Where thrust crosses the weight plus margin along each varied parameter.
    pub thresholds: Vec<Threshold>,
    /// The sweep's refinement (`refine` of its request): each threshold it closed in on, with
    /// its bracket. Empty for a sweep without refinement; independent of `weight_g`.
    pub refined: Vec<RefinedThreshold>,
}

impl FeasibilityReport {
    /// The report over the sweep's done points, against `weight_g` or, without it, each
    /// design's own mass.
    pub fn of(
        sweep: &SweepRecord,
        points: &[PointRecord],
        weight_g: Option<f64>,
        margin_pct: f64,
    ) -> Self {
        let thrusts: Vec<PointThrust> = points
            .iter()
            .filter_map(|p| {
                let r = p.result.as_ref()?;
                Some(PointThrust {
                    point_id: p.point_id,
                    params: p.params.clone(),
                    thrust_gf: r.mean_thrust_gf,
                    weight_g: weight_g.unwrap_or(r.vehicle_mass_g),
                })
            })
            .collect();
        let per_point = feasibility::per_point(&thrusts, margin_pct);
        let climbing = per_point
            .iter()
            .filter(|p| p.verdict == Verdict::Climb)
            .count();
        Self {
            sweep_id: sweep.id,
            weight_g,
            weight_source: if weight_g.is_some() {
                "request"
            } else {
                "vehicle mass model of each design"
            }
            .into(),
            margin_pct,
            points_done: thrusts.len(),
            points_total: sweep.point_count,
            climbing_points: climbing,
            thresholds: feasibility::thresholds(&thrusts, margin_pct),
            points: per_point,
            refined: serde_json::from_str::<crate::sweep::SweepRequest>(&sweep.request_json)
                .map(|request| crate::service::refine::thresholds(&request, points))
                .unwrap_or_default(),
        }
    }
}

/// One design point in full.
#[derive(Debug, Serialize, ToSchema)]
pub struct PointView {
    /// SHA-256 of the canonical design, 64 lowercase hex digits.
    pub hash: String,
    /// Every design field with its value.
    #[schema(value_type = Object)]
    pub design: Value,
    /// The newest stored result of the design, of any solver version; null before one.
    pub result: Option<ResultRecord>,
    /// The last cycle's histories, when stored: `t_s`, `stroke_deg`, `thrust_gf`, `roll_nmm`,
    /// `pitch_nmm`, `yaw_nmm`, `tip_displacement_mm`, `pitch_75_deg` and
    /// `tip_angular_velocity_rad_s`, each at most 400 samples.
    #[schema(value_type = Object)]
    pub history: Value,
}

/// The answer of `GET /healthz` when the database answers.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// `ok`.
    pub status: String,
    /// The backend: `sqlite` or `postgres`.
    pub database: String,
    /// The solver version this server computes results with.
    pub solver_version: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pool(owner: &str, version: &str, concurrency: i64) -> WorkerRecord {
        WorkerRecord {
            owner: owner.into(),
            solver_version: version.into(),
            concurrency,
            heartbeat_age_s: 0.5,
        }
    }

    fn running_sweep(mean_solve_s: Option<f64>) -> SweepRecord {
        SweepRecord {
            id: 1,
            name: "eta".into(),
            request_json: "{}".into(),
            doe: "full_factorial".into(),
            seed: 0,
            solver_version: "v1".into(),
            priority: 0,
            state: SweepState::Active,
            point_count: 10,
            created_at: 0.0,
            tags: Vec::new(),
            counts: Counts {
                queued: 4,
                running: 2,
                done: 4,
                failed: 0,
                cancelled: 0,
            },
            refining: false,
            mean_solve_s,
        }
    }

    #[test]
    fn solvers_add_up_the_live_pools_of_each_version() {
        let live = [pool("a", "v1", 2), pool("b", "v1", 1), pool("c", "v2", 8)];
        // This server solves nothing itself (`serve --workers 0`).
        let solvers = Solvers::new(&live, "v1", 0);
        assert_eq!(
            (solvers.of("v1"), solvers.of("v2"), solvers.of("v3")),
            (3, 8, 0)
        );
        // Its own pool of 4 counts before its registration is visible.
        assert_eq!(Solvers::new(&[], "v1", 4).of("v1"), 4);
        assert_eq!(Solvers::new(&live, "v1", 2).of("v1"), 3);
    }

    #[test]
    fn the_eta_divides_the_remaining_work_among_the_live_solvers() {
        // 6 points left at 2 s each on 3 solvers: 4 s.
        assert_eq!(SweepView::of(&running_sweep(Some(2.0)), 3).eta_s, Some(4.0));
        // Nobody computes this version: no estimate rather than a made-up one.
        assert_eq!(SweepView::of(&running_sweep(Some(2.0)), 0).eta_s, None);
        assert_eq!(SweepView::of(&running_sweep(None), 3).eta_s, None);
    }
}
