//! The sources of warm starts: the solved points of a sweep whose end states are kept, and those
//! states.

use std::collections::BTreeMap;

use serde_json::Value;
use sqlx::Row;

use super::{Result, Store, StoreError};

/// How many of a sweep's solved points, the nearest by id first, a warm start chooses among. A
/// grid is stored in order, so a point's neighbours in the grid are near it in id; bounding the
/// choice bounds the cost of a claim in a large sweep.
pub const WARM_START_CANDIDATES: i64 = 256;

/// A solved point of the sweep whose end state is stored.
#[derive(Debug, Clone, PartialEq)]
pub struct WarmCandidate {
    /// `points.id`.
    pub point_id: i64,
    /// `points.point_hash`, which keys its end state.
    pub hash: String,
    /// Its varied parameters.
    pub params: BTreeMap<String, Value>,
}

fn params_of(json: &str) -> Result<BTreeMap<String, Value>> {
    serde_json::from_str(json).map_err(|e| StoreError::Corrupt {
        what: "point parameters",
        message: e.to_string(),
    })
}

impl Store {
    /// The parameters of point `point_id` and up to [`WARM_START_CANDIDATES`] other done points of
    /// its sweep with an end state stored under `solver_version`, the nearest by id first.
    pub async fn warm_start_candidates(
        &self,
        point_id: i64,
        solver_version: &str,
    ) -> Result<(BTreeMap<String, Value>, Vec<WarmCandidate>)> {
        let row = sqlx::query("SELECT sweep_id, params_json FROM points WHERE id = $1")
            .bind(point_id)
            .fetch_one(&self.pool)
            .await?;
        let sweep_id: i64 = row.try_get("sweep_id")?;
        let own = params_of(&row.try_get::<String, _>("params_json")?)?;
        let rows = sqlx::query(
            "SELECT p.id, p.point_hash, p.params_json FROM points p \
             JOIN end_states e ON e.point_hash = p.point_hash AND e.solver_version = $3 \
             WHERE p.sweep_id = $1 AND p.status = 'done' AND p.id <> $2 \
             ORDER BY ABS(p.id - $2), p.id LIMIT $4",
        )
        .bind(sweep_id)
        .bind(point_id)
        .bind(solver_version)
        .bind(WARM_START_CANDIDATES)
        .fetch_all(&self.pool)
        .await?;
        let candidates = rows
            .iter()
            .map(|r| {
                Ok(WarmCandidate {
                    point_id: r.try_get("id")?,
                    hash: r.try_get("point_hash")?,
                    params: params_of(&r.try_get::<String, _>("params_json")?)?,
                })
            })
            .collect::<Result<_>>()?;
        Ok((own, candidates))
    }

    /// The end state stored for (hash, version), in `vehicle::periodic`'s byte form.
    pub async fn end_state(&self, hash: &str, solver_version: &str) -> Result<Option<Vec<u8>>> {
        let row = sqlx::query(
            "SELECT state FROM end_states WHERE point_hash = $1 AND solver_version = $2",
        )
        .bind(hash)
        .bind(solver_version)
        .fetch_optional(&self.pool)
        .await?;
        Ok(match row {
            Some(r) => Some(r.try_get::<Vec<u8>, _>("state")?),
            None => None,
        })
    }
}
