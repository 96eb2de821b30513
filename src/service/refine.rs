//! Threshold refinement in the service: a refining sweep's points read as the planner's samples,
//! the planner's new values made into validated designs, and the step that runs the plan in the
//! store's transaction. Any process that completes points runs it (an API with workers, or a
//! `flapsweep worker`): after each point of a refining sweep, and on the pool's maintenance tick
//! for sweeps whose last point was finished some other way.

use std::collections::BTreeMap;

use serde_json::Value;
use tracing::{info, warn};

use crate::store::{
    NewPoint, PointRecord, PointStatus, RefineInput, Refinement, Store, StoreError,
};
use crate::sweep::refine::{self, Answer, Refine, RefinedThreshold, Sample};
use crate::sweep::{point_at, SweepRequest};
use crate::vehicle::design::Design;

/// The planner's view of a sweep's points: the refined parameter's objective where done.
pub fn samples(spec: &Refine, points: &[PointRecord]) -> Vec<Sample> {
    points
        .iter()
        .map(|p| Sample {
            params: p.params.clone(),
            refined: p.refined,
            answer: match (p.status, &p.result) {
                (PointStatus::Queued | PointStatus::Running, _) => Answer::Pending,
                (PointStatus::Done, Some(r)) => spec
                    .objective(|name| r.output(name))
                    .map_or(Answer::Missing, Answer::Value),
                _ => Answer::Missing,
            },
        })
        .collect()
}

/// The thresholds a refining sweep has found so far; empty for a sweep without refinement.
pub fn thresholds(request: &SweepRequest, points: &[PointRecord]) -> Vec<RefinedThreshold> {
    match &request.refine {
        Some(spec) => refine::plan(spec, &samples(spec, points)).thresholds,
        None => Vec::new(),
    }
}

/// What refinement adds to the sweep now. A stored request or base that no longer reads ends
/// the refinement rather than stalling the sweep.
pub fn decide(input: &RefineInput) -> Refinement {
    let parsed = serde_json::from_str::<SweepRequest>(&input.request_json)
        .map_err(|e| e.to_string())
        .and_then(|r| {
            let base =
                serde_json::from_str::<Design>(&input.base_json).map_err(|e| e.to_string())?;
            Ok((r, base))
        });
    let (request, base) = match parsed {
        Ok(v) => v,
        Err(e) => {
            warn!(error = %e, "a refining sweep's stored request is unreadable: refinement ends");
            return finished();
        }
    };
    let Some(spec) = &request.refine else {
        return finished();
    };
    let plan = refine::plan(spec, &samples(spec, &input.points));
    let mut add = Vec::with_capacity(plan.add.len());
    for params in plan.add {
        match new_point(&request, &base, params) {
            Ok(p) => add.push(p),
            Err(e) => warn!(error = %e, "a refined point is not a valid design: skipped"),
        }
    }
    Refinement {
        finished: plan.finished,
        add,
    }
}

fn finished() -> Refinement {
    Refinement {
        add: Vec::new(),
        finished: true,
    }
}

fn new_point(
    request: &SweepRequest,
    base: &Design,
    params: BTreeMap<String, Value>,
) -> Result<NewPoint, crate::sweep::SweepError> {
    let point = point_at(request, base, params)?;
    Ok(NewPoint {
        hash: point.hash,
        params: point.params,
        design_json: serde_json::to_string(&point.design).unwrap_or_default(),
        warm_start: request.warm_start,
    })
}

/// Runs refinement on the sweep `id`; returns the points it queued, or None when the sweep is
/// not refining (a sweep that stops refining never starts again, so callers may remember it).
pub async fn advance(store: &Store, id: i64) -> Result<Option<usize>, StoreError> {
    // A read first: most sweeps never refine, and the plan's transaction takes a write lock.
    if !store.is_refining(id).await? {
        return Ok(None);
    }
    let queued = store.refine_with(id, decide).await?;
    if let Some(n @ 1..) = queued {
        info!(sweep_id = id, points = n, "refinement queued points");
    }
    Ok(queued)
}

/// Runs refinement on every refining sweep with nothing queued or running.
pub async fn advance_idle(store: &Store) -> Result<usize, StoreError> {
    let mut queued = 0;
    for id in store.sweeps_to_refine().await? {
        queued += advance(store, id).await?.unwrap_or(0);
    }
    Ok(queued)
}
