//! The store's records: what goes in (a new sweep and its points) and what comes out (sweeps with
//! their counts, claims, points with their results, totals), and the statuses as enums with the
//! text their columns hold. No SQL here.

use std::collections::BTreeMap;

use serde_json::Value;

use super::{Result, StoreError};

/// A point's place in the queue: the `points.status` column, and the status the API reports.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum PointStatus {
    /// Waiting for a worker.
    Queued,
    /// Claimed by a worker and being solved.
    Running,
    /// Its result is stored.
    Done,
    /// Failed for good: a solver error, or its worker lost or panicking on every attempt;
    /// `error` says why.
    Failed,
    /// Its sweep was cancelled before it finished.
    Cancelled,
}

impl PointStatus {
    /// The column text (the same as the wire name).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Queued => "queued",
            Self::Running => "running",
            Self::Done => "done",
            Self::Failed => "failed",
            Self::Cancelled => "cancelled",
        }
    }

    pub(super) fn from_column(text: &str) -> Result<Self> {
        Ok(match text {
            "queued" => Self::Queued,
            "running" => Self::Running,
            "done" => Self::Done,
            "failed" => Self::Failed,
            "cancelled" => Self::Cancelled,
            other => {
                return Err(StoreError::Corrupt {
                    what: "point status",
                    message: format!("'{other}' is not a point status"),
                })
            }
        })
    }
}

/// Compares with the column text, so callers can write `status == "done"`.
impl PartialEq<&str> for PointStatus {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

/// A sweep as stored (`sweeps.status`): active, or cancelled by a user. Whether it is queued,
/// running or completed follows from its points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepState {
    /// `active`: its points are computed.
    Active,
    /// `cancelled`: a user cancelled it.
    Cancelled,
}

impl SweepState {
    pub(super) fn from_column(text: &str) -> Result<Self> {
        match text {
            "active" => Ok(Self::Active),
            "cancelled" => Ok(Self::Cancelled),
            other => Err(StoreError::Corrupt {
                what: "sweep status",
                message: format!("'{other}' is not a sweep status"),
            }),
        }
    }
}

/// A sweep to insert with its points.
#[derive(Debug, Clone)]
pub struct NewSweep {
    /// `sweeps.name`: the name given at submission.
    pub name: String,
    /// `sweeps.request_json`: the request as submitted, with the seed used.
    pub request_json: String,
    /// `sweeps.base_json`: the resolved base design.
    pub base_json: String,
    /// `sweeps.doe`: `full_factorial`, `one_at_a_time` or `latin_hypercube`.
    pub doe: String,
    /// `sweeps.seed`: the Latin-hypercube seed (stored as its bits in a signed column).
    pub seed: u64,
    /// `sweeps.solver_version` and `points.solver_version`: the version that computes the points.
    pub solver_version: String,
    /// `sweeps.priority` and `points.priority`: higher is claimed first.
    pub priority: i64,
    /// Rows of `sweep_tags`.
    pub tags: Vec<String>,
    /// Rows of `points`, in expansion order (their `idx`).
    pub points: Vec<NewPoint>,
    /// `sweeps.refining`: refinement may add points once the grid is done.
    pub refining: bool,
}

/// A point to insert with its sweep.
#[derive(Debug, Clone)]
pub struct NewPoint {
    /// `points.point_hash`: SHA-256 of the canonical design, 64 hex digits.
    pub hash: String,
    /// `points.params_json` and the rows of `point_params`: the varied parameters' values.
    pub params: BTreeMap<String, Value>,
    /// `points.design_json`: the full design.
    pub design_json: String,
    /// `points.warm_start`: start from the nearest solved point's periodic state.
    pub warm_start: bool,
}

/// Points of a sweep by status.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, utoipa::ToSchema)]
pub struct Counts {
    /// Waiting for a worker.
    pub queued: i64,
    /// Being solved.
    pub running: i64,
    /// With a stored result.
    pub done: i64,
    /// Failed for good.
    pub failed: i64,
    /// Cancelled with their sweep.
    pub cancelled: i64,
}

impl Counts {
    /// Points of every status.
    pub fn total(&self) -> i64 {
        self.queued + self.running + self.done + self.failed + self.cancelled
    }

    pub(super) fn add(&mut self, status: PointStatus, n: i64) {
        let count = match status {
            PointStatus::Queued => &mut self.queued,
            PointStatus::Running => &mut self.running,
            PointStatus::Done => &mut self.done,
            PointStatus::Failed => &mut self.failed,
            PointStatus::Cancelled => &mut self.cancelled,
        };
        *count += n;
    }
}

/// A stored sweep with its tags and its points' counts.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRecord {
    /// `sweeps.id`.
    pub id: i64,
    /// `sweeps.name`.
    pub name: String,
    /// `sweeps.request_json`: the request as submitted, with its seed.
    pub request_json: String,
    /// `sweeps.doe`.
    pub doe: String,
    /// `sweeps.seed`.
    pub seed: u64,
    /// `sweeps.solver_version`.
    pub solver_version: String,
    /// `sweeps.priority`.
    pub priority: i64,
    /// `sweeps.status`.
    pub state: SweepState,
    /// `sweeps.point_count`.
    pub point_count: i64,
    /// `sweeps.created_at`, Unix seconds.
    pub created_at: f64,
    /// The sweep's `sweep_tags`, sorted.
    pub tags: Vec<String>,
    /// Its points by status.
    pub counts: Counts,
    /// `sweeps.refining`: refinement may still add points.
    pub refining: bool,
    /// Mean solve time of the points this sweep computed itself (cache hits excluded).
    pub mean_solve_s: Option<f64>,
}

/// A claimed point, leased to its owner.
#[derive(Debug, Clone, PartialEq)]
pub struct Claimed {
    /// `points.id`.
    pub point_id: i64,
    /// `points.sweep_id`.
    pub sweep_id: i64,
    /// `points.point_hash`.
    pub hash: String,
    /// `points.design_json`: the design to solve.
    pub design_json: String,
    /// `points.attempts` after this claim: with the owner, what identifies the claim.
    pub attempts: i64,
    /// `points.warm_start`: start from the nearest solved point's periodic state.
    pub warm_start: bool,
}

/// One point of a sweep with its result when done.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRecord {
    /// `points.id`.
    pub point_id: i64,
    /// `points.idx`: position in the sweep's expansion.
    pub idx: i64,
    /// `points.point_hash`.
    pub hash: String,
    /// `points.params_json`: the varied parameters' values.
    pub params: BTreeMap<String, Value>,
    /// `points.status`.
    pub status: PointStatus,
    /// `points.attempts`.
    pub attempts: i64,
    /// `points.error`: why the point failed (a requeued point keeps its last error).
    pub error: Option<String>,
    /// `points.refined`: added by threshold refinement rather than submitted with the grid.
    pub refined: bool,
    /// The result of the point's hash and solver version, when the point is done (without its
    /// history).
    pub result: Option<super::ResultRecord>,
}

/// Totals over the whole store, for /metrics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Totals {
    /// Points of all sweeps by status.
    pub points: Counts,
    /// Rows of `results`.
    pub results: i64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_statuses_read_back_their_column_text_and_wire_names() {
        use PointStatus::*;
        for s in [Queued, Running, Done, Failed, Cancelled] {
            assert_eq!(PointStatus::from_column(s.as_str()).ok(), Some(s));
            assert_eq!(serde_json::to_value(s).ok(), Some(Value::from(s.as_str())));
        }
        assert!(PointStatus::from_column("lost").is_err());
    }

    #[test]
    fn counts_add_by_status() {
        let mut c = Counts::default();
        c.add(PointStatus::Done, 3);
        c.add(PointStatus::Cancelled, 1);
        c.add(PointStatus::Done, 2);
        assert_eq!((c.done, c.cancelled, c.total()), (5, 1, 6));
    }
}
