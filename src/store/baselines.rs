//! Baselines: a finished sweep's points copied under a name, each with its design and its
//! compared outputs or its error, and the tolerances a comparison with it applies. A copy, not a
//! reference: the baseline outlives its sweep, and no later result changes it.

use std::collections::BTreeMap;

use sqlx::any::AnyRow;
use sqlx::Row;

use super::{now_s, params_of, Result, Store, StoreError};

/// A baseline to pin: what it is called, what it copies, and its tolerances.
#[derive(Debug, Clone)]
pub struct NewBaseline {
    /// `baselines.name`: unique.
    pub name: String,
    /// `baselines.sweep_id`: the sweep copied.
    pub sweep_id: i64,
    /// `baselines.sweep_name`: that sweep's name.
    pub sweep_name: String,
    /// `baselines.solver_version`: the version that computed the sweep.
    pub solver_version: String,
    /// `baselines.tolerances_json`: every compared output's tolerance.
    pub tolerances_json: String,
    /// The sweep's points, in order.
    pub points: Vec<PinnedPoint>,
}

/// A point to copy into a baseline.
#[derive(Debug, Clone)]
pub struct PinnedPoint {
    /// `points.id`: the row whose parameters and design are copied.
    pub point_id: i64,
    /// Its compared outputs, when it was solved.
    pub outputs: Option<BTreeMap<String, f64>>,
    /// Why it has none, when it was not.
    pub error: Option<String>,
}

/// What pinning did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pinned {
    /// The baseline is stored.
    Created,
    /// A baseline of that name exists; nothing was written.
    NameTaken,
    /// The sweep's points went (it was deleted) while it was being pinned; nothing was written.
    SweepGone,
}

/// A stored baseline, without its points.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineRecord {
    /// `baselines.name`.
    pub name: String,
    /// `baselines.sweep_id`: the sweep it copies, which may since have been deleted.
    pub sweep_id: i64,
    /// `baselines.sweep_name`.
    pub sweep_name: String,
    /// `baselines.solver_version`.
    pub solver_version: String,
    /// `baselines.tolerances_json`.
    pub tolerances_json: String,
    /// `baselines.point_count`.
    pub point_count: i64,
    /// `baselines.created_at`, Unix seconds.
    pub created_at: f64,
}

/// One point of a baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselinePoint {
    /// `baseline_points.idx`: its place in the sweep.
    pub idx: i64,
    /// The varied parameters' values: the point's identity.
    pub params: BTreeMap<String, serde_json::Value>,
    /// The design solved, as JSON.
    pub design_json: String,
    /// The compared outputs, when the point was solved.
    pub outputs: Option<BTreeMap<String, f64>>,
    /// Why it failed, when it did.
    pub error: Option<String>,
}

const BASELINE_COLUMNS: &str =
    "name, sweep_id, sweep_name, solver_version, tolerances_json, point_count, created_at";

impl Store {
    /// Pins a baseline in one transaction: its row, then a copy of every point.
    pub async fn pin_baseline(&self, baseline: &NewBaseline) -> Result<Pinned> {
        let mut tx = self.pool.begin().await?;
        let row = sqlx::query(&format!(
            "INSERT INTO baselines ({BASELINE_COLUMNS}) VALUES ($1, $2, $3, $4, $5, $6, $7) \
             ON CONFLICT (name) DO NOTHING RETURNING id"
        ))
        .bind(&baseline.name)
        .bind(baseline.sweep_id)
        .bind(&baseline.sweep_name)
        .bind(&baseline.solver_version)
        .bind(&baseline.tolerances_json)
        .bind(baseline.points.len() as i64)
        .bind(now_s())
        .fetch_optional(&mut *tx)
        .await?;
        let Some(row) = row else {
            return Ok(Pinned::NameTaken);
        };
        let id: i64 = row.try_get("id")?;
        for point in &baseline.points {
            let outputs = match &point.outputs {
                Some(o) => Some(serde_json::to_string(o).map_err(|e| StoreError::Corrupt {
                    what: "baseline outputs",
                    message: e.to_string(),
                })?),
                None => None,
            };
            let copied = sqlx::query(
                "INSERT INTO baseline_points \
                 (baseline_id, idx, params_json, design_json, outputs_json, error) \
                 SELECT $1, p.idx, p.params_json, p.design_json, CASE WHEN $2 = 1 THEN $3 END, \
                 CASE WHEN $4 = 1 THEN $5 END FROM points p WHERE p.id = $6 AND p.sweep_id = $7",
            )
            .bind(id)
            .bind(i64::from(outputs.is_some()))
            .bind(outputs.unwrap_or_default())
            .bind(i64::from(point.error.is_some()))
            .bind(point.error.clone().unwrap_or_default())
            .bind(point.point_id)
            .bind(baseline.sweep_id)
            .execute(&mut *tx)
            .await?
            .rows_affected();
            if copied != 1 {
                // Dropping the transaction rolls the baseline back.
                return Ok(Pinned::SweepGone);
            }
        }
        tx.commit().await?;
        Ok(Pinned::Created)
    }

    /// Every baseline, by name.
    pub async fn baselines(&self) -> Result<Vec<BaselineRecord>> {
        let rows = sqlx::query(&format!(
            "SELECT {BASELINE_COLUMNS} FROM baselines ORDER BY name"
        ))
        .fetch_all(&self.pool)
        .await?;
        rows.iter().map(baseline_of).collect()
    }

    /// A baseline by name with its points in order.
    pub async fn baseline(
        &self,
        name: &str,
    ) -> Result<Option<(BaselineRecord, Vec<BaselinePoint>)>> {
        let row = sqlx::query(&format!(
            "SELECT id, {BASELINE_COLUMNS} FROM baselines WHERE name = $1"
        ))
        .bind(name)
        .fetch_optional(&self.pool)
        .await?;
        let Some(row) = row else { return Ok(None) };
        let record = baseline_of(&row)?;
        let id: i64 = row.try_get("id")?;
        let rows = sqlx::query(
            "SELECT idx, params_json, design_json, outputs_json, error FROM baseline_points \
             WHERE baseline_id = $1 ORDER BY idx",
        )
        .bind(id)
        .fetch_all(&self.pool)
        .await?;
        let points =
            rows.iter()
                .map(|row| {
                    let outputs =
                        match row.try_get::<Option<String>, _>("outputs_json")? {
                            Some(text) => Some(serde_json::from_str(&text).map_err(|e| {
                                StoreError::Corrupt {
                                    what: "baseline outputs",
                                    message: e.to_string(),
                                }
                            })?),
                            None => None,
                        };
                    Ok(BaselinePoint {
                        idx: row.try_get("idx")?,
                        params: params_of(&row.try_get::<String, _>("params_json")?)?,
                        design_json: row.try_get("design_json")?,
                        outputs,
                        error: row.try_get("error")?,
                    })
                })
                .collect::<Result<Vec<_>>>()?;
        Ok(Some((record, points)))
    }

    /// Deletes a baseline and its points; false if there is none of that name.
    pub async fn delete_baseline(&self, name: &str) -> Result<bool> {
        let mut tx = self.pool.begin().await?;
        // The points explicitly: SQLite enforces the cascade only with its foreign-key pragma.
        sqlx::query(
            "DELETE FROM baseline_points WHERE baseline_id IN \
             (SELECT id FROM baselines WHERE name = $1)",
        )
        .bind(name)
        .execute(&mut *tx)
        .await?;
        let found = sqlx::query("DELETE FROM baselines WHERE name = $1")
            .bind(name)
            .execute(&mut *tx)
            .await?
            .rows_affected()
            > 0;
        tx.commit().await?;
        Ok(found)
    }
}

fn baseline_of(row: &AnyRow) -> Result<BaselineRecord> {
    Ok(BaselineRecord {
        name: row.try_get("name")?,
        sweep_id: row.try_get("sweep_id")?,
        sweep_name: row.try_get("sweep_name")?,
        solver_version: row.try_get("solver_version")?,
        tolerances_json: row.try_get("tolerances_json")?,
        point_count: row.try_get("point_count")?,
        created_at: row.try_get("created_at")?,
    })
}
