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
    Queued,
    Running,
    Done,
    Failed,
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
    Active,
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

#[derive(Debug, Clone, PartialEq)]
pub struct SweepRecord {
    pub id: i64,
    pub name: String,
    pub request_json: String,
    pub doe: String,
    pub seed: u64,
    pub solver_version: String,
    pub priority: i64,
    pub state: SweepState,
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

/// One point of a sweep with its result when done.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRecord {
    pub point_id: i64,
    pub idx: i64,
    pub hash: String,
    pub params: BTreeMap<String, Value>,
    pub status: PointStatus,
    pub attempts: i64,
    pub error: Option<String>,
    pub result: Option<super::ResultRecord>,
}

/// Totals over the whole store, for /metrics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Totals {
    pub points: Counts,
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
