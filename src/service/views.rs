//! What the API answers, as typed views: sweeps with their progress, pages of results,
//! feasibility reports, single points and health; and the sweep status users see, which follows
//! from the stored state and the points' counts.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::ToSchema;

use crate::store::{Counts, PointRecord, PointStatus, ResultRecord, SweepRecord, SweepState};
use crate::sweep::feasibility::{self, PointFeasibility, PointThrust, Threshold, Verdict};

/// A sweep's state as users see it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum SweepStatus {
    /// No point has started.
    Queued,
    Running,
    /// Every point is done or failed.
    Completed,
    Cancelled,
}

impl SweepStatus {
    pub fn of(s: &SweepRecord) -> Self {
        let c = &s.counts;
        if s.state == SweepState::Cancelled {
            Self::Cancelled
        } else if c.queued + c.running == 0 {
            Self::Completed
        } else if c.running > 0 || c.done + c.failed > 0 {
            Self::Running
        } else {
            Self::Queued
        }
    }

    /// Nothing will change any more.
    pub fn is_final(self) -> bool {
        matches!(self, Self::Completed | Self::Cancelled)
    }
}

#[derive(Debug, Serialize, ToSchema)]
pub struct SweepLinks {
    #[serde(rename = "self")]
    pub this: String,
    pub events: String,
    pub results: String,
    pub feasibility: String,
}

/// A sweep with its progress.
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepView {
    pub id: i64,
    pub name: String,
    pub status: SweepStatus,
    /// `full_factorial`, `one_at_a_time` or `latin_hypercube`.
    pub doe: String,
    /// The Latin-hypercube seed (stored for every sweep, so the points can be regenerated).
    pub seed: u64,
    pub solver_version: String,
    pub priority: i64,
    pub tags: Vec<String>,
    /// Unix seconds.
    pub created_at: f64,
    pub points: i64,
    pub counts: Counts,
    /// Finished (done, failed or cancelled) points over all points.
    pub progress: f64,
    /// Seconds to completion: mean solve time × remaining points / workers; null before the
    /// first solve of the sweep.
    pub eta_s: Option<f64>,
    /// The varied parameters as submitted.
    #[schema(value_type = Object)]
    pub vary: Value,
    pub links: SweepLinks,
    /// On submission only: points already done from the cache.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cached: Option<i64>,
}

impl SweepView {
    pub fn of(s: &SweepRecord, workers: usize) -> Self {
        let c: &Counts = &s.counts;
        let total = c.total().max(1) as f64;
        let finished = (c.done + c.failed + c.cancelled) as f64;
        let remaining = (c.queued + c.running) as f64;
        let status = SweepStatus::of(s);
        let eta_s = match s.mean_solve_s {
            _ if status.is_final() => Some(0.0),
            Some(mean) => Some(mean * remaining / workers.max(1) as f64),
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

#[derive(Debug, Serialize, ToSchema)]
pub struct SweepList {
    pub sweeps: Vec<SweepView>,
}

/// One point of a sweep.
#[derive(Debug, Serialize, ToSchema)]
pub struct ResultRow {
    pub point_id: i64,
    /// Position in the sweep's expansion.
    pub index: i64,
    pub hash: String,
    pub status: PointStatus,
    pub attempts: i64,
    /// The varied parameters' values.
    #[schema(value_type = Object)]
    pub params: BTreeMap<String, Value>,
    /// The outputs once done.
    pub outputs: Option<ResultRecord>,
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

#[derive(Debug, Serialize, ToSchema)]
pub struct ResultsPage {
    pub sweep_id: i64,
    /// Rows after filtering, before paging.
    pub total: usize,
    pub offset: usize,
    pub limit: usize,
    pub rows: Vec<ResultRow>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct FeasibilityReport {
    pub sweep_id: i64,
    /// The weight asked for; null when each design's own mass model was used.
    pub weight_g: Option<f64>,
    pub weight_source: String,
    pub margin_pct: f64,
    pub points_done: usize,
    pub points_total: i64,
    pub climbing_points: usize,
    pub points: Vec<PointFeasibility>,
    pub thresholds: Vec<Threshold>,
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
        }
    }
}

/// One design point in full.
#[derive(Debug, Serialize, ToSchema)]
pub struct PointView {
    pub hash: String,
    #[schema(value_type = Object)]
    pub design: Value,
    pub result: Option<ResultRecord>,
    /// The last cycle's histories (`t_s`, `stroke_deg`, `thrust_gf`, `roll_nmm`, `pitch_nmm`,
    /// `yaw_nmm`), when stored.
    #[schema(value_type = Object)]
    pub history: Value,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    pub status: String,
    pub database: String,
    pub solver_version: String,
}
