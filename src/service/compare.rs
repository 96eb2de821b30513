//! Baselines in the service, without HTTP or SQL: the pin request and its checks, the views of a
//! baseline and of a comparison, and the comparison itself, which is `sweep::regress::compare` on
//! the stored points. A point is known by its varied parameters' values alone, so a sweep
//! resubmitted under another name compares point for point with the baseline it was pinned from.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::ToSchema;

use crate::service::error::{ApiError, ApiResult};
use crate::store::{
    compared_output_names, BaselinePoint, BaselineRecord, PointRecord, PointStatus,
};
use crate::sweep::regress::{
    baseline_and_now, compare, PointOutcome, Row, Series, Tolerance, Tolerances, Verdict,
};

/// The longest baseline name.
const MAX_NAME: usize = 64;

/// `POST /api/baselines`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PinRequest {
    /// The baseline's name: 1 to 64 letters, digits, `_`, `-` or `.`.
    #[schema(min_length = 1, max_length = 64, pattern = "^[A-Za-z0-9_.-]+$")]
    pub name: String,
    /// The finished sweep whose results it copies.
    pub sweep_id: i64,
    /// The tolerances a comparison with it applies (default: 1e-9 absolute plus 1e-6 relative
    /// for every output).
    #[serde(default)]
    pub tolerances: Option<Tolerances>,
}

impl PinRequest {
    /// The checked name and every compared output's tolerance; a 422 names the field.
    pub fn checked(&self) -> ApiResult<BTreeMap<String, Tolerance>> {
        check_name(&self.name)?;
        self.tolerances
            .clone()
            .unwrap_or_default()
            .resolve(&compared_output_names())
            .map_err(|m| {
                let field = format!("tolerances.{}", m.split(':').next().unwrap_or_default());
                ApiError::unprocessable(&field, m)
            })
    }
}

/// A baseline name: it goes into paths and query strings as it is.
pub fn check_name(name: &str) -> ApiResult<()> {
    let fine = !name.is_empty()
        && name.len() <= MAX_NAME
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'));
    if fine {
        Ok(())
    } else {
        Err(ApiError::unprocessable(
            "name",
            format!(
                "'{name}' is not a baseline name: 1 to {MAX_NAME} letters, digits, '_', '-' or '.'"
            ),
        ))
    }
}

/// The outputs and error a pinned point keeps: done points their compared outputs, the others
/// the reason they have none.
pub fn pinned(p: &PointRecord) -> (Option<BTreeMap<String, f64>>, Option<String>) {
    match (&p.result, p.status) {
        (Some(r), PointStatus::Done) => (Some(r.compared_outputs()), None),
        _ => (
            None,
            Some(
                p.error
                    .clone()
                    .unwrap_or_else(|| format!("{} without a result", p.status.as_str())),
            ),
        ),
    }
}

/// A stored baseline (`GET /api/baselines`).
#[derive(Debug, Serialize, ToSchema)]
pub struct BaselineView {
    /// Its name.
    pub name: String,
    /// The sweep it was pinned from (which may since have been deleted).
    pub sweep_id: i64,
    /// That sweep's name.
    pub sweep_name: String,
    /// The solver version that computed it.
    pub solver_version: String,
    /// Its points.
    pub points: i64,
    /// When it was pinned, Unix seconds.
    pub created_at: f64,
    /// Every compared output's tolerance: |now − base| ≤ abs + rel·|base|.
    #[schema(value_type = Object)]
    pub tolerances: BTreeMap<String, Tolerance>,
}

impl BaselineView {
    /// The view of a stored baseline; a 500 when its stored tolerances do not parse (a
    /// comparison without them would compare nothing).
    pub fn of(b: &BaselineRecord) -> ApiResult<Self> {
        let tolerances = serde_json::from_str(&b.tolerances_json).map_err(|e| {
            ApiError::internal(
                "reading a baseline's tolerances",
                &e,
                "internal error: a stored baseline is unreadable (details are in the server log)",
            )
        })?;
        Ok(Self {
            name: b.name.clone(),
            sweep_id: b.sweep_id,
            sweep_name: b.sweep_name.clone(),
            solver_version: b.solver_version.clone(),
            points: b.point_count,
            created_at: b.created_at,
            tolerances,
        })
    }
}

/// The answer of `GET /api/baselines`.
#[derive(Debug, Serialize, ToSchema)]
pub struct BaselineList {
    /// Every baseline, by name.
    pub baselines: Vec<BaselineView>,
}

/// One row of a drift table: a point's output, or the point as a whole (`output` null) when it
/// has outputs on one side only.
#[derive(Debug, Serialize, ToSchema)]
pub struct DriftRow {
    /// The varied parameters' values: the point's identity.
    #[schema(value_type = Object)]
    pub params: BTreeMap<String, Value>,
    /// The output; null for a row about the whole point.
    pub output: Option<String>,
    /// The baseline's value.
    pub base: Option<f64>,
    /// The value now.
    pub now: Option<f64>,
    /// now − base.
    pub difference: Option<f64>,
    /// The tolerance at this value: abs + rel·|base|.
    pub allowed: Option<f64>,
    /// `within`, `drifted`, `failed` (solved on one side only), `missing` (in the baseline
    /// only) or `new` (in the sweep only).
    pub verdict: String,
    /// The error of a `failed` row.
    pub error: Option<String>,
}

impl From<&Row> for DriftRow {
    fn from(r: &Row) -> Self {
        let (verdict, error) = match &r.verdict {
            Verdict::Within => ("within", None),
            Verdict::Drifted => ("drifted", None),
            Verdict::Failed { error } => ("failed", Some(error.clone())),
            Verdict::Missing => ("missing", None),
            Verdict::New => ("new", None),
        };
        Self {
            params: r.params.clone(),
            output: r.output.clone(),
            base: r.base,
            now: r.now,
            difference: r.difference(),
            allowed: r.allowed,
            verdict: verdict.into(),
            error,
        }
    }
}

/// `GET /api/sweeps/{id}/compare`: the drift of a sweep against a baseline.
#[derive(Debug, Serialize, ToSchema)]
pub struct Comparison {
    /// The sweep compared.
    pub sweep_id: i64,
    /// The baseline it is compared with.
    pub baseline: BaselineView,
    /// The sweep's points.
    pub points: usize,
    /// Rows compared: an output of a point solved on both sides, or a point as a whole.
    pub compared: usize,
    /// Rows that drifted.
    pub drifted: usize,
    /// Rows selected (the drifted ones, or all with `all=true`), before paging.
    pub total: usize,
    /// Rows skipped before this page.
    pub offset: usize,
    /// Largest number of rows on a page.
    pub limit: usize,
    /// The page's rows, in the baseline's order, the sweep's new points last.
    pub rows: Vec<DriftRow>,
}

/// Which rows of a comparison to answer.
#[derive(Debug, Clone, Copy)]
pub struct Page {
    /// Every row, or only those that drifted.
    pub all: bool,
    /// Rows skipped.
    pub offset: usize,
    /// Rows answered at most.
    pub limit: usize,
}

/// Compares a sweep's points with a baseline's. Both sides are keyed by the baseline's sweep name
/// and each point's varied values.
pub fn comparison(
    sweep_id: i64,
    baseline: &BaselineRecord,
    pinned: &[BaselinePoint],
    points: &[PointRecord],
    page: Page,
) -> ApiResult<Comparison> {
    let view = BaselineView::of(baseline)?;
    let (base, now) = outcomes(baseline, pinned, points);
    let rows = compare(&base, &now, &view.tolerances);
    let drifted = rows.iter().filter(|r| r.drifted()).count();
    let selected: Vec<&Row> = rows.iter().filter(|r| page.all || r.drifted()).collect();
    Ok(Comparison {
        sweep_id,
        points: points.len(),
        compared: rows.len(),
        drifted,
        total: selected.len(),
        offset: page.offset,
        limit: page.limit,
        rows: selected
            .iter()
            .skip(page.offset)
            .take(page.limit)
            .map(|r| DriftRow::from(*r))
            .collect(),
        baseline: view,
    })
}

/// Both sides as point outcomes, keyed by the baseline's sweep name and each point's varied
/// values.
fn outcomes(
    baseline: &BaselineRecord,
    pinned: &[BaselinePoint],
    points: &[PointRecord],
) -> (Vec<PointOutcome>, Vec<PointOutcome>) {
    let outcome = |params: &BTreeMap<String, Value>, outputs, error| PointOutcome {
        sweep: baseline.sweep_name.clone(),
        params: params.clone(),
        design: None,
        outputs,
        error,
    };
    let base = pinned
        .iter()
        .map(|p| outcome(&p.params, p.outputs.clone(), p.error.clone()))
        .collect();
    let now = points
        .iter()
        .map(|p| {
            let (outputs, error) = self::pinned(p);
            outcome(&p.params, outputs, error)
        })
        .collect();
    (base, now)
}

/// What `compare.svg` draws: `y` (default the thrust) against the numeric varied parameter `x`
/// (default the first), the baseline as lines and the sweep as dots; a 400 names `x` or `y` when
/// it is not one.
pub struct ComparisonPlot {
    /// The horizontal axis: a numeric varied parameter.
    pub x: String,
    /// The vertical axis: a compared output.
    pub y: String,
    /// The baseline's lines.
    pub lines: Series,
    /// The sweep's dots.
    pub dots: Vec<(f64, f64)>,
}

/// The data of a comparison plot.
pub fn comparison_plot(
    baseline: &BaselineRecord,
    pinned: &[BaselinePoint],
    points: &[PointRecord],
    x: Option<&str>,
    y: Option<&str>,
) -> ApiResult<ComparisonPlot> {
    let (base, now) = outcomes(baseline, pinned, points);
    let mut numeric: Vec<&str> = Vec::new();
    for p in base.iter().chain(&now) {
        for (name, value) in &p.params {
            if value.is_number() && !numeric.contains(&name.as_str()) {
                numeric.push(name);
            }
        }
    }
    numeric.sort_unstable();
    let x = match x {
        Some(x) if numeric.contains(&x) => x.to_string(),
        Some(x) => {
            return Err(ApiError::bad(
                "x",
                format!(
                    "'{x}' is not a numeric varied parameter of the baseline or the sweep ({})",
                    numeric.join(", ")
                ),
            ))
        }
        None => numeric
            .first()
            .ok_or_else(|| {
                ApiError::bad(
                    "x",
                    "neither side varies a numeric parameter to plot against",
                )
            })?
            .to_string(),
    };
    let outputs = compared_output_names();
    let y = y.unwrap_or("mean_thrust_gf");
    if !outputs.contains(&y) {
        return Err(ApiError::bad(
            "y",
            format!("'{y}' is not a compared output ({})", outputs.join(", ")),
        ));
    }
    let (lines, dots) = baseline_and_now(&base, &now, &x, y);
    Ok(ComparisonPlot {
        x,
        y: y.to_string(),
        lines,
        dots,
    })
}
