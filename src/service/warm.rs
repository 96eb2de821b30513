//! Warm starts in the service: which solved point of the sweep a claimed point starts from, and
//! its end state read back.
//!
//! The nearest point is the one at the least distance over the varied parameters, each numeric one
//! measured as a fraction of its span over the point and the candidates (so that a frequency in Hz
//! and an aspect ratio weigh alike), and any other that differs counting as a whole span; ties go
//! to the nearer in the queue's order. A state of another structure is not refused here but by the
//! solver, which then runs from rest and says so.

use std::collections::BTreeMap;

use serde_json::Value;
use tracing::warn;

use crate::store::{Claimed, Store, StoreError, WarmCandidate};
use crate::sweep::solver_version;
use crate::vehicle::periodic::{MalformedState, PeriodicState};

/// Why a warm start's source could not be had.
#[derive(Debug, thiserror::Error)]
enum SourceError {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error(transparent)]
    State(#[from] MalformedState),
}

/// Where a point starts.
#[derive(Debug, Clone, Default)]
pub struct Start {
    /// The point belongs to a warm-start sweep: keep its end state for its neighbours.
    pub warm_start: bool,
    /// The solved point it starts from (its hash) and that point's end state; None for a start
    /// from rest.
    pub from: Option<(String, PeriodicState)>,
}

/// The candidate nearest to `own` (module documentation), None without candidates.
pub fn nearest<'a>(
    own: &BTreeMap<String, Value>,
    own_id: i64,
    candidates: &'a [WarmCandidate],
) -> Option<&'a WarmCandidate> {
    let span = |name: &str| {
        let values = candidates
            .iter()
            .filter_map(|c| c.params.get(name)?.as_f64())
            .chain(own.get(name).and_then(Value::as_f64));
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
        hi - lo
    };
    let spans: BTreeMap<&str, f64> = own.keys().map(|k| (k.as_str(), span(k))).collect();
    let distance = |c: &WarmCandidate| -> f64 {
        own.iter()
            .map(|(name, value)| {
                match (value.as_f64(), c.params.get(name).and_then(Value::as_f64)) {
                    (Some(a), Some(b)) => {
                        let s = spans[name.as_str()];
                        if s > 0.0 {
                            ((a - b) / s).powi(2)
                        } else {
                            0.0
                        }
                    }
                    _ if c.params.get(name) == Some(value) => 0.0,
                    _ => 1.0,
                }
            })
            .sum()
    };
    candidates.iter().min_by(|a, b| {
        distance(a).total_cmp(&distance(b)).then(
            (a.point_id - own_id)
                .abs()
                .cmp(&(b.point_id - own_id).abs()),
        )
    })
}

/// Where the claimed `point` starts: from the nearest solved point's end state in a warm-start
/// sweep, from rest otherwise or when there is none (or it cannot be read, which is logged).
pub async fn start_of(store: &Store, point: &Claimed) -> Start {
    if !point.warm_start {
        return Start::default();
    }
    let from = match source(store, point).await {
        Ok(from) => from,
        Err(e) => {
            warn!(error = %e, point = point.point_id, "finding a warm start; the point runs from rest");
            None
        }
    };
    Start {
        warm_start: true,
        from,
    }
}

async fn source(
    store: &Store,
    point: &Claimed,
) -> Result<Option<(String, PeriodicState)>, SourceError> {
    let version = solver_version();
    let (own, candidates) = store
        .warm_start_candidates(point.point_id, &version)
        .await?;
    let Some(best) = nearest(&own, point.point_id, &candidates) else {
        return Ok(None);
    };
    let Some(bytes) = store.end_state(&best.hash, &version).await? else {
        return Ok(None);
    };
    Ok(Some((
        best.hash.clone(),
        PeriodicState::from_bytes(&bytes)?,
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn candidate(point_id: i64, params: Value) -> WarmCandidate {
        WarmCandidate {
            point_id,
            hash: format!("h{point_id}"),
            params: serde_json::from_value(params).expect("params"),
        }
    }

    /// Hand-worked: at (14 Hz, AR 4.5) among (13 Hz, 4.5), (14 Hz, 5.0) and (14.5 Hz, 4.5), the
    /// spans are 1.5 Hz and 0.5, so the distances² are (1/1.5)² = 0.44, (0.5/0.5)² = 1 and
    /// (0.5/1.5)² = 0.11: the third is nearest, though the second is nearer in raw units.
    #[test]
    fn the_nearest_is_measured_in_fractions_of_each_span() {
        let own: BTreeMap<String, Value> =
            serde_json::from_value(json!({"frequency_hz": 14.0, "aspect_ratio": 4.5}))
                .expect("own");
        let candidates = [
            candidate(1, json!({"frequency_hz": 13.0, "aspect_ratio": 4.5})),
            candidate(2, json!({"frequency_hz": 14.0, "aspect_ratio": 5.0})),
            candidate(3, json!({"frequency_hz": 14.5, "aspect_ratio": 4.5})),
        ];
        assert_eq!(nearest(&own, 9, &candidates).map(|c| c.point_id), Some(3));
        assert!(nearest(&own, 9, &[]).is_none());
    }

    /// A differing non-numeric parameter counts as a whole span; a tie goes to the nearer id.
    #[test]
    fn other_parameters_count_whole_spans_and_ties_go_to_the_nearer_id() {
        let own: BTreeMap<String, Value> =
            serde_json::from_value(json!({"frequency_hz": 14.0, "vein_layout": "none"}))
                .expect("own");
        let candidates = [
            candidate(
                1,
                json!({"frequency_hz": 14.0, "vein_layout": "three_region"}),
            ),
            candidate(2, json!({"frequency_hz": 13.0, "vein_layout": "none"})),
            candidate(7, json!({"frequency_hz": 15.0, "vein_layout": "none"})),
        ];
        // 2 and 7 are both half the 2 Hz span away (0.25); 1 is a whole span (1.0). 7 is nearer
        // to id 6 than 2 is.
        assert_eq!(nearest(&own, 6, &candidates).map(|c| c.point_id), Some(7));
        assert_eq!(nearest(&own, 3, &candidates).map(|c| c.point_id), Some(2));
    }
}
