//! The HTTP API (JSON; docs/api.md): sweeps, their progress (also as server-sent events), results
//! (filtered, sorted, paged, or CSV), climb-weight feasibility, single points, health and metrics.
//! Every rejected request gets a 4xx whose JSON body names the field and the problem; store
//! failures are logged and answered with a 500 that does not echo them.

use std::collections::{BTreeMap, BTreeSet};
use std::convert::Infallible;
use std::sync::Arc;
use std::time::Duration;

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{DefaultBodyLimit, Path, RawQuery, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{json, Value};
use tokio::sync::Notify;
use tower_http::trace::TraceLayer;
use tracing::{error, info, info_span};
use utoipa::ToSchema;

use crate::service::metrics::Metrics;
use crate::service::ServerConfig;
use crate::store::{
    Counts, NewPoint, NewSweep, PointRecord, ResultRecord, Store, StoreError, SweepRecord,
    OUTPUT_FIELDS,
};
use crate::sweep::feasibility::{self, PointFeasibility, PointThrust, Threshold};
use crate::sweep::{expand, solver_version, BaseDesign, Doe, SweepRequest};
use crate::vehicle::design::Design;
use crate::vehicle::VehicleError;

#[derive(Clone)]
pub struct AppState {
    pub store: Store,
    pub config: Arc<ServerConfig>,
    /// Notified when points are queued, so idle workers claim at once.
    pub wake: Arc<Notify>,
    pub metrics: Arc<Metrics>,
    pub workers: usize,
    /// Turns true when the server is shutting down (event streams end).
    pub stopping: tokio::sync::watch::Receiver<bool>,
}

/// A rejected request: status, the offending field (a JSON path or query key) and the problem.
#[derive(Debug)]
pub struct ApiError {
    status: StatusCode,
    field: Option<String>,
    message: String,
}

impl ApiError {
    fn new(status: StatusCode, field: Option<&str>, message: impl Into<String>) -> Self {
        Self {
            status,
            field: field.map(str::to_string),
            message: message.into(),
        }
    }

    fn bad(field: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, Some(field), message)
    }

    fn unprocessable(field: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, Some(field), message)
    }

    fn not_found(field: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, Some(field), message)
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        error!(error = %e, "store failure");
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            None,
            "internal error: the store failed (details are in the server log)",
        )
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = ErrorBody {
            error: ErrorDetail {
                status: self.status.as_u16(),
                field: self.field,
                message: self.message,
            },
        };
        (self.status, Json(body)).into_response()
    }
}

/// The body of every error answer.
#[derive(Debug, Serialize, ToSchema)]
pub struct ErrorBody {
    pub error: ErrorDetail,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct ErrorDetail {
    /// The HTTP status again.
    pub status: u16,
    /// The offending field: a JSON path into the body (`vary.frequency_hz.count`), a query
    /// parameter, or `id`, `hash`, `body`, `authorization`, `path`; null for server errors.
    pub field: Option<String>,
    pub message: String,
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
    /// `queued`, `running`, `completed` or `cancelled`.
    pub status: String,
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
    /// `queued`, `running`, `done`, `failed` or `cancelled`.
    pub status: String,
    pub attempts: i64,
    /// The varied parameters' values.
    #[schema(value_type = Object)]
    pub params: BTreeMap<String, Value>,
    /// The outputs once done.
    pub outputs: Option<ResultRecord>,
    pub error: Option<String>,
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

type ApiResult<T> = Result<T, ApiError>;

pub fn router(state: AppState) -> Router {
    let limit = state.config.body_limit_bytes;
    Router::new()
        .route("/healthz", get(healthz))
        .route("/metrics", get(metrics))
        .route("/api/openapi.json", get(openapi))
        .route("/api/sweeps", get(list_sweeps).post(create_sweep))
        .route("/api/sweeps/{id}", get(get_sweep).delete(delete_sweep))
        .route("/api/sweeps/{id}/cancel", post(cancel_sweep))
        .route("/api/sweeps/{id}/events", get(events))
        .route("/api/sweeps/{id}/results", get(results))
        .route("/api/sweeps/{id}/feasibility", get(feasibility_of))
        .route("/api/sweeps/{id}/plot.svg", get(plot))
        .route("/api/points/{hash}", get(point))
        .fallback(|| async {
            ApiError::new(
                StatusCode::NOT_FOUND,
                Some("path"),
                "no such endpoint (see /api/openapi.json)",
            )
        })
        .method_not_allowed_fallback(|| async {
            ApiError::new(
                StatusCode::METHOD_NOT_ALLOWED,
                Some("method"),
                "this endpoint does not take that method (see /api/openapi.json)",
            )
        })
        .layer(DefaultBodyLimit::max(limit))
        .layer(TraceLayer::new_for_http())
        .with_state(state)
}

/// Writing endpoints need `Authorization: Bearer TOKEN` when a token is configured.
fn authorize(state: &AppState, headers: &HeaderMap) -> ApiResult<()> {
    let Some(token) = &state.config.api_token else {
        return Ok(());
    };
    let given = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    // Compare in time independent of where the strings differ.
    let matches = given.is_some_and(|g| {
        g.len() == token.len()
            && g.bytes()
                .zip(token.bytes())
                .fold(0u8, |acc, (a, b)| acc | (a ^ b))
                == 0
    });
    if matches {
        Ok(())
    } else {
        Err(ApiError::new(
            StatusCode::UNAUTHORIZED,
            Some("authorization"),
            "this endpoint needs the header 'Authorization: Bearer <api token>'",
        ))
    }
}

/// Parses a JSON body, naming the path of the first problem (400 for malformed JSON, 422 for a
/// well-formed document of the wrong shape).
fn parse_json<T: DeserializeOwned>(body: Result<Bytes, BytesRejection>) -> ApiResult<T> {
    let bytes = body.map_err(|r| ApiError::new(r.status(), Some("body"), r.body_text()))?;
    if bytes.is_empty() {
        return Err(ApiError::bad(
            "body",
            "the request body is empty; send a JSON object",
        ));
    }
    let first = bytes.iter().find(|b| !b.is_ascii_whitespace()).copied();
    if first != Some(b'{') && serde_json::from_slice::<serde::de::IgnoredAny>(&bytes).is_ok() {
        return Err(ApiError::unprocessable(
            "body",
            "the body must be a JSON object ({\"name\": …, \"vary\": …})",
        ));
    }
    let mut de = serde_json::Deserializer::from_slice(&bytes);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let status = if inner.is_syntax() || inner.is_eof() {
            StatusCode::BAD_REQUEST
        } else {
            StatusCode::UNPROCESSABLE_ENTITY
        };
        let field = if path == "." || path == "?" {
            "body".to_string()
        } else {
            path
        };
        ApiError::new(status, Some(&field), inner.to_string())
    })?;
    de.end()
        .map_err(|e| ApiError::bad("body", format!("trailing characters after the JSON: {e}")))?;
    Ok(value)
}

/// Text stored as is (names, tags): no control characters (PostgreSQL refuses NUL, and none of
/// them belongs in a label) and at most `max` bytes.
fn plain_text(field: &str, text: &str, max: usize) -> ApiResult<()> {
    if text.chars().any(char::is_control) {
        return Err(ApiError::unprocessable(
            field,
            "must not contain control characters",
        ));
    }
    if text.len() > max {
        return Err(ApiError::unprocessable(
            field,
            format!("is {} bytes long; at most {max}", text.len()),
        ));
    }
    Ok(())
}

/// Query pairs, every key checked against `allowed`.
fn query_pairs(raw: Option<String>, allowed: &[&str]) -> ApiResult<Vec<(String, String)>> {
    let raw = raw.unwrap_or_default();
    let pairs: Vec<(String, String)> = form_urlencoded::parse(raw.as_bytes())
        .map(|(k, v)| (k.into_owned(), v.into_owned()))
        .collect();
    for (k, _) in &pairs {
        if !allowed.contains(&k.as_str()) {
            return Err(ApiError::bad(
                k,
                format!("unknown query parameter; allowed: {}", allowed.join(", ")),
            ));
        }
    }
    Ok(pairs)
}

fn query_number(pairs: &[(String, String)], key: &str) -> ApiResult<Option<f64>> {
    match pairs.iter().rev().find(|(k, _)| k == key) {
        None => Ok(None),
        Some((_, v)) => match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(ApiError::bad(key, format!("'{v}' is not a finite number"))),
        },
    }
}

fn query_text<'a>(pairs: &'a [(String, String)], key: &str) -> Option<&'a str> {
    pairs
        .iter()
        .rev()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

fn sweep_id(raw: &str) -> ApiResult<i64> {
    raw.parse::<i64>()
        .map_err(|_| ApiError::bad("id", format!("'{raw}' is not a sweep id (an integer)")))
}

async fn load_sweep(state: &AppState, raw: &str) -> ApiResult<SweepRecord> {
    let id = sweep_id(raw)?;
    state
        .store
        .sweep(id)
        .await?
        .ok_or_else(|| ApiError::not_found("id", format!("no sweep {id}")))
}

/// The sweep's state as users see it: queued, running, completed or cancelled.
fn sweep_status(s: &SweepRecord) -> &'static str {
    let c = &s.counts;
    if s.status == "cancelled" {
        "cancelled"
    } else if c.queued + c.running == 0 {
        "completed"
    } else if c.running > 0 || c.done + c.failed > 0 {
        "running"
    } else {
        "queued"
    }
}

fn sweep_view(s: &SweepRecord, workers: usize) -> SweepView {
    let c: &Counts = &s.counts;
    let total = c.total().max(1) as f64;
    let finished = (c.done + c.failed + c.cancelled) as f64;
    let remaining = (c.queued + c.running) as f64;
    let eta_s = match (s.mean_solve_s, sweep_status(s)) {
        (_, "completed" | "cancelled") => Some(0.0),
        (Some(mean), _) => Some(mean * remaining / workers.max(1) as f64),
        (None, _) => None,
    };
    let request: Value = serde_json::from_str(&s.request_json).unwrap_or(Value::Null);
    SweepView {
        id: s.id,
        name: s.name.clone(),
        status: sweep_status(s).into(),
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

/// The service and its database answer.
#[utoipa::path(get, path = "/healthz", tag = "service",
    responses((status = 200, description = "Healthy", body = Health),
              (status = 503, description = "The database does not answer")))]
pub(crate) async fn healthz(State(state): State<AppState>) -> Response {
    match state.store.ping().await {
        Ok(()) => Json(Health {
            status: "ok".into(),
            database: format!("{:?}", state.store.backend()).to_lowercase(),
            solver_version: solver_version(),
        })
        .into_response(),
        Err(e) => {
            error!(error = %e, "health check");
            (
                StatusCode::SERVICE_UNAVAILABLE,
                Json(json!({"status": "unavailable", "error": "the database does not answer"})),
            )
                .into_response()
        }
    }
}

/// Prometheus metrics: queue depth, points by status, stored results, solves and the solve-time
/// histogram.
#[utoipa::path(get, path = "/metrics", tag = "service",
    responses((status = 200, description = "Prometheus text format 0.0.4", content_type = "text/plain", body = String)))]
pub(crate) async fn metrics(State(state): State<AppState>) -> ApiResult<Response> {
    let totals = state.store.totals().await?;
    Ok((
        [(header::CONTENT_TYPE, "text/plain; version=0.0.4")],
        state.metrics.render(&totals, state.workers),
    )
        .into_response())
}

async fn openapi() -> Json<utoipa::openapi::OpenApi> {
    Json(crate::service::openapi::document())
}

/// The base design a request names or carries.
async fn resolve_base(state: &AppState, base: &BaseDesign) -> ApiResult<Design> {
    match base {
        BaseDesign::Named(name) => {
            if name.is_empty()
                || !name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(ApiError::unprocessable(
                    "base",
                    format!("'{name}' is not a vehicle config name (letters, digits, _ and -)"),
                ));
            }
            let dir = &state.config.vehicles_dir;
            let path = dir.join(format!("{name}.toml"));
            let text = match tokio::fs::read_to_string(&path).await {
                Ok(t) => t,
                Err(_) => {
                    let mut names = Vec::new();
                    if let Ok(mut entries) = tokio::fs::read_dir(dir).await {
                        while let Ok(Some(e)) = entries.next_entry().await {
                            let p = e.path();
                            if p.extension().is_some_and(|x| x == "toml") {
                                if let Some(stem) = p.file_stem().and_then(|s| s.to_str()) {
                                    names.push(stem.to_string());
                                }
                            }
                        }
                    }
                    names.sort();
                    return Err(ApiError::unprocessable(
                        "base",
                        format!(
                            "no vehicle config '{name}' in {} (available: {})",
                            dir.display(),
                            names.join(", ")
                        ),
                    ));
                }
            };
            Design::from_toml(&text).map_err(|e| {
                ApiError::unprocessable("base", format!("vehicle config '{name}': {e}"))
            })
        }
        BaseDesign::Inline(fields) => {
            Design::default()
                .with_overrides(fields)
                .map_err(|e| match e {
                    VehicleError::Field { ref field, .. } => {
                        ApiError::unprocessable(&format!("base.{field}"), e.to_string())
                    }
                    VehicleError::UnknownField(ref name) => ApiError::unprocessable(
                        &format!("base.{name}"),
                        format!("'{name}' is not a design field"),
                    ),
                    other => ApiError::unprocessable("base", other.to_string()),
                })
        }
    }
}

/// Submits a sweep: a base design, the parameters to vary and a design of experiments. Points
/// whose result is already stored start done (a resubmitted sweep resumes).
#[utoipa::path(post, path = "/api/sweeps", tag = "sweeps", request_body = SweepRequest,
    security(("bearer" = [])),
    responses((status = 201, description = "Accepted; `cached` points were already done", body = SweepView),
              (status = 400, description = "Malformed JSON", body = ErrorBody),
              (status = 401, description = "Missing or wrong token", body = ErrorBody),
              (status = 413, description = "Body over the size limit", body = ErrorBody),
              (status = 422, description = "Unknown field or parameter, value out of range, empty range, too many points", body = ErrorBody)))]
pub(crate) async fn create_sweep(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> ApiResult<Response> {
    authorize(&state, &headers)?;
    let request: SweepRequest = parse_json(body)?;
    plain_text("name", &request.name, 200)?;
    for (i, tag) in request.tags.iter().enumerate() {
        if tag.trim().is_empty() || tag.len() > 64 {
            return Err(ApiError::unprocessable(
                &format!("tags[{i}]"),
                "a tag is 1 to 64 characters",
            ));
        }
        plain_text(&format!("tags[{i}]"), tag, 64)?;
    }
    let base = resolve_base(&state, &request.base).await?;
    let seed = request.seed.unwrap_or_else(rand::random);
    let max = state.config.max_points_per_sweep;
    let points = {
        let (request, base) = (request.clone(), base.clone());
        // Validating thousands of designs is CPU work; keep it off the async threads.
        tokio::task::spawn_blocking(move || expand(&request, &base, seed, max))
            .await
            .map_err(|e| {
                error!(error = %e, "expanding a sweep");
                ApiError::new(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    None,
                    "internal error while expanding the sweep (details are in the server log)",
                )
            })?
    }
    .map_err(|e| ApiError::unprocessable(&e.field, e.message))?;
    let doe = match request.doe {
        Doe::FullFactorial => "full_factorial",
        Doe::OneAtATime => "one_at_a_time",
        Doe::LatinHypercube => "latin_hypercube",
    };
    let mut stored_request = request.clone();
    stored_request.seed = Some(seed);
    let new = NewSweep {
        name: request.name.clone(),
        request_json: serde_json::to_string(&stored_request).unwrap_or_default(),
        base_json: serde_json::to_string(&base).unwrap_or_default(),
        doe: doe.into(),
        seed,
        solver_version: solver_version(),
        priority: request.priority,
        tags: request.tags.clone(),
        points: points
            .iter()
            .map(|p| NewPoint {
                hash: p.hash.clone(),
                params: p.params.clone(),
                design_json: serde_json::to_string(&p.design).unwrap_or_default(),
            })
            .collect(),
    };
    let id = state.store.create_sweep(&new).await?;
    state.wake.notify_one();
    let sweep = state
        .store
        .sweep(id)
        .await?
        .ok_or_else(|| ApiError::not_found("id", format!("sweep {id} vanished")))?;
    info_span!("sweep", sweep_id = id).in_scope(|| {
        info!(name = %sweep.name, points = sweep.point_count, cached = sweep.counts.done, "sweep submitted")
    });
    let mut view = sweep_view(&sweep, state.workers);
    view.cached = Some(sweep.counts.done);
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, format!("/api/sweeps/{id}"))],
        Json(view),
    )
        .into_response())
}

/// All sweeps, newest first.
#[utoipa::path(get, path = "/api/sweeps", tag = "sweeps",
    params(("status" = Option<String>, Query, description = "queued, running, completed or cancelled"),
           ("tag" = Option<String>, Query, description = "only sweeps with this tag")),
    responses((status = 200, description = "The sweeps", body = SweepList),
              (status = 400, description = "Bad filter", body = ErrorBody)))]
pub(crate) async fn list_sweeps(
    State(state): State<AppState>,
    RawQuery(raw): RawQuery,
) -> ApiResult<Json<SweepList>> {
    let pairs = query_pairs(raw, &["status", "tag"])?;
    let status = query_text(&pairs, "status");
    if let Some(s) = status {
        if !["queued", "running", "completed", "cancelled"].contains(&s) {
            return Err(ApiError::bad(
                "status",
                format!("'{s}' is not one of queued, running, completed, cancelled"),
            ));
        }
    }
    let tag = query_text(&pairs, "tag");
    if let Some(tag) = tag {
        plain_text("tag", tag, 64).map_err(|e| ApiError {
            status: StatusCode::BAD_REQUEST,
            ..e
        })?;
    }
    let sweeps = state.store.sweeps(tag).await?;
    let sweeps = sweeps
        .iter()
        .filter(|s| status.is_none_or(|st| sweep_status(s) == st))
        .map(|s| sweep_view(s, state.workers))
        .collect();
    Ok(Json(SweepList { sweeps }))
}

/// One sweep: status, counts, progress and ETA.
#[utoipa::path(get, path = "/api/sweeps/{id}", tag = "sweeps",
    params(("id" = i64, Path, description = "Sweep id")),
    responses((status = 200, description = "The sweep", body = SweepView), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn get_sweep(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Json<SweepView>> {
    let sweep = load_sweep(&state, &id).await?;
    Ok(Json(sweep_view(&sweep, state.workers)))
}

/// Cancels a sweep: queued points are cancelled, running ones stop at their next time step.
#[utoipa::path(post, path = "/api/sweeps/{id}/cancel", tag = "sweeps", security(("bearer" = [])),
    params(("id" = i64, Path, description = "Sweep id")),
    responses((status = 200, description = "Cancelled", body = SweepView),
              (status = 401, description = "Missing or wrong token", body = ErrorBody), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn cancel_sweep(
    State(state): State<AppState>,
    headers: HeaderMap,
    Path(id): Path<String>,
) -> ApiResult<Json<SweepView>> {
    authorize(&state, &headers)?;
    let id = sweep_id(&id)?;
    if !state.store.cancel_sweep(id).await? {
        return Err(ApiError::not_found("id", format!("no sweep {id}")));
    }
    info_span!("sweep", sweep_id = id).in_scope(|| info!("sweep cancelled"));
    let sweep = load_sweep(&state, &id.to_string()).await?;
    Ok(Json(sweep_view(&sweep, state.workers)))
}

/// Deletes a sweep and its points; results stay as the cache.
#[utoipa::path(delete, path = "/api/sweeps/{id}", tag = "sweeps", security(("bearer" = [])),
    params(("id" = i64, Path, description = "Sweep id")),
    responses((status = 204, description = "Deleted"),
              (status = 401, description = "Missing or wrong token", body = ErrorBody), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn delete_sweep(
    State(state): State<AppState>,
    headers: HeaderMap,
    Path(id): Path<String>,
) -> ApiResult<StatusCode> {
    authorize(&state, &headers)?;
    let id = sweep_id(&id)?;
    if !state.store.delete_sweep(id).await? {
        return Err(ApiError::not_found("id", format!("no sweep {id}")));
    }
    info_span!("sweep", sweep_id = id).in_scope(|| info!("sweep deleted (results kept as cache)"));
    Ok(StatusCode::NO_CONTENT)
}

/// Progress as server-sent events: a `progress` event whenever the counts change, and a last
/// `end` event with the final state once the sweep is completed, cancelled or deleted.
#[utoipa::path(get, path = "/api/sweeps/{id}/events", tag = "sweeps",
    params(("id" = i64, Path, description = "Sweep id")),
    responses((status = 200, description = "Server-sent events: `progress` with a SweepView whenever the counts change, then `end`", content_type = "text/event-stream", body = String), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn events(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Response> {
    let id = load_sweep(&state, &id).await?.id;
    let workers = state.workers;
    let store = state.store.clone();
    let stopping = state.stopping.clone();
    let stream = futures_util::stream::unfold(
        (None::<Counts>, false, true),
        move |(last, finished, first)| {
            let store = store.clone();
            let mut stopping = stopping.clone();
            async move {
                if finished || *stopping.borrow() {
                    return None;
                }
                let mut first = first;
                loop {
                    if !first {
                        tokio::select! {
                            _ = tokio::time::sleep(Duration::from_millis(500)) => {}
                            // The server is stopping: end the stream so it can.
                            _ = stopping.wait_for(|s| *s) => return None,
                        }
                    }
                    first = false;
                    let sweep = match store.sweep(id).await {
                        Ok(Some(s)) => s,
                        Ok(None) => {
                            let event = Event::default()
                                .event("end")
                                .data(json!({"id": id, "status": "deleted"}).to_string());
                            return Some((Ok::<_, Infallible>(event), (last, true, false)));
                        }
                        Err(e) => {
                            error!(error = %e, "reading progress");
                            continue;
                        }
                    };
                    let terminal = matches!(sweep_status(&sweep), "completed" | "cancelled");
                    if last != Some(sweep.counts) || terminal {
                        let name = if terminal { "end" } else { "progress" };
                        let view =
                            serde_json::to_string(&sweep_view(&sweep, workers)).unwrap_or_default();
                        let event = Event::default().event(name).data(view);
                        return Some((Ok(event), (Some(sweep.counts), terminal, false)));
                    }
                }
            }
        },
    );
    Ok(Sse::new(stream)
        .keep_alive(KeepAlive::default())
        .into_response())
}

/// A filter `name:op:value` on a parameter or an output.
struct Filter {
    name: String,
    op: String,
    value: f64,
}

impl Filter {
    fn parse(text: &str) -> ApiResult<Self> {
        let parts: Vec<&str> = text.split(':').collect();
        let [name, op, value] = parts.as_slice() else {
            return Err(ApiError::bad(
                "filter",
                format!("'{text}' is not NAME:OP:VALUE (e.g. frequency_hz:ge:10)"),
            ));
        };
        if !["eq", "ne", "lt", "le", "gt", "ge"].contains(op) {
            return Err(ApiError::bad(
                "filter",
                format!("'{op}' is not one of eq, ne, lt, le, gt, ge"),
            ));
        }
        let value = value
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| ApiError::bad("filter", format!("'{value}' is not a finite number")))?;
        Ok(Self {
            name: name.to_string(),
            op: op.to_string(),
            value,
        })
    }

    fn keeps(&self, x: Option<f64>) -> bool {
        let Some(x) = x else { return false };
        match self.op.as_str() {
            "eq" => x == self.value,
            "ne" => x != self.value,
            "lt" => x < self.value,
            "le" => x <= self.value,
            "gt" => x > self.value,
            _ => x >= self.value,
        }
    }
}

/// A parameter's or an output's value at a point.
fn field_value(p: &PointRecord, name: &str) -> Option<f64> {
    if let Some(v) = p.params.get(name) {
        return v
            .as_f64()
            .or_else(|| v.as_bool().map(|b| f64::from(u8::from(b))));
    }
    p.result.as_ref().and_then(|r| r.output(name))
}

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The sweep's points with their parameters, status, outputs or error.
#[utoipa::path(get, path = "/api/sweeps/{id}/results", tag = "results",
    params(("id" = i64, Path, description = "Sweep id"),
           ("status" = Option<String>, Query, description = "queued, running, done, failed or cancelled"),
           ("filter" = Option<String>, Query, description = "NAME:OP:VALUE[,…] on a varied parameter or an output; OP is eq, ne, lt, le, gt or ge; repeatable"),
           ("sort" = Option<String>, Query, description = "a varied parameter, an output, or index"),
           ("order" = Option<String>, Query, description = "asc (default) or desc"),
           ("limit" = Option<usize>, Query, description = "rows per page, 1 to 100000 (default 1000)"),
           ("offset" = Option<usize>, Query, description = "rows to skip"),
           ("format" = Option<String>, Query, description = "json (default) or csv")),
    responses((status = 200, description = "A page of rows (JSON or CSV)", body = ResultsPage), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn results(
    State(state): State<AppState>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
) -> ApiResult<Response> {
    let pairs = query_pairs(
        raw,
        &[
            "status", "filter", "sort", "order", "limit", "offset", "format",
        ],
    )?;
    let sweep = load_sweep(&state, &id).await?;
    let mut points = state.store.points(sweep.id).await?;
    let params: BTreeSet<String> = points
        .iter()
        .flat_map(|p| p.params.keys().cloned())
        .collect();
    let known = |name: &str| params.contains(name) || OUTPUT_FIELDS.contains(&name);
    let describe = || {
        format!(
            "a varied parameter ({}) or an output ({})",
            params.iter().cloned().collect::<Vec<_>>().join(", "),
            OUTPUT_FIELDS.join(", ")
        )
    };
    if let Some(status) = query_text(&pairs, "status") {
        if !["queued", "running", "done", "failed", "cancelled"].contains(&status) {
            return Err(ApiError::bad(
                "status",
                format!("'{status}' is not one of queued, running, done, failed, cancelled"),
            ));
        }
        points.retain(|p| p.status == status);
    }
    for (_, text) in pairs.iter().filter(|(k, _)| k == "filter") {
        for one in text.split(',').filter(|s| !s.is_empty()) {
            let f = Filter::parse(one)?;
            if !known(&f.name) {
                return Err(ApiError::bad(
                    "filter",
                    format!("'{}' is not {}", f.name, describe()),
                ));
            }
            points.retain(|p| f.keeps(field_value(p, &f.name)));
        }
    }
    let descending = match query_text(&pairs, "order").unwrap_or("asc") {
        "asc" => false,
        "desc" => true,
        other => {
            return Err(ApiError::bad(
                "order",
                format!("'{other}' is not asc or desc"),
            ))
        }
    };
    if let Some(sort) = query_text(&pairs, "sort") {
        if !known(sort) && sort != "index" {
            return Err(ApiError::bad(
                "sort",
                format!("'{sort}' is not {}", describe()),
            ));
        }
        // Points without the value (not done yet) go last either way.
        points.sort_by(|a, b| {
            let (x, y) = if sort == "index" {
                (Some(a.idx as f64), Some(b.idx as f64))
            } else {
                (field_value(a, sort), field_value(b, sort))
            };
            match (x, y) {
                (Some(x), Some(y)) if descending => y.total_cmp(&x),
                (Some(x), Some(y)) => x.total_cmp(&y),
                (Some(_), None) => std::cmp::Ordering::Less,
                (None, Some(_)) => std::cmp::Ordering::Greater,
                (None, None) => std::cmp::Ordering::Equal,
            }
        });
    } else if descending {
        points.reverse();
    }
    let total = points.len();
    let offset = query_number(&pairs, "offset")?.unwrap_or(0.0);
    let limit = query_number(&pairs, "limit")?.unwrap_or(1000.0);
    if offset < 0.0 || offset.fract() != 0.0 {
        return Err(ApiError::bad("offset", "must be a non-negative integer"));
    }
    if !(1.0..=100_000.0).contains(&limit) || limit.fract() != 0.0 {
        return Err(ApiError::bad(
            "limit",
            "must be an integer from 1 to 100000",
        ));
    }
    let page: Vec<&PointRecord> = points
        .iter()
        .skip(offset as usize)
        .take(limit as usize)
        .collect();
    match query_text(&pairs, "format").unwrap_or("json") {
        "json" => {
            let rows = page
                .iter()
                .map(|p| ResultRow {
                    point_id: p.point_id,
                    index: p.idx,
                    hash: p.hash.clone(),
                    status: p.status.clone(),
                    attempts: p.attempts,
                    params: p.params.clone(),
                    outputs: p.result.clone(),
                    error: p.error.clone(),
                })
                .collect();
            Ok(Json(ResultsPage {
                sweep_id: sweep.id,
                total,
                offset: offset as usize,
                limit: limit as usize,
                rows,
            })
            .into_response())
        }
        "csv" => {
            let mut out = String::from("point_id,index,hash,status");
            for name in &params {
                out.push(',');
                out.push_str(&csv_field(name));
            }
            for name in OUTPUT_FIELDS {
                out.push(',');
                out.push_str(name);
            }
            out.push_str(",error\n");
            for p in page {
                out.push_str(&format!("{},{},{},{}", p.point_id, p.idx, p.hash, p.status));
                for name in &params {
                    out.push(',');
                    match p.params.get(name) {
                        Some(Value::String(s)) => out.push_str(&csv_field(s)),
                        Some(v) => out.push_str(&csv_field(&v.to_string())),
                        None => {}
                    }
                }
                for name in OUTPUT_FIELDS {
                    out.push(',');
                    if let Some(v) = p.result.as_ref().and_then(|r| r.output(name)) {
                        // Shortest round-trip form, with an exponent for tiny values.
                        out.push_str(&Value::from(v).to_string());
                    }
                }
                out.push(',');
                out.push_str(&csv_field(p.error.as_deref().unwrap_or("")));
                out.push('\n');
            }
            Ok((
                [
                    (header::CONTENT_TYPE, "text/csv; charset=utf-8".to_string()),
                    (
                        header::CONTENT_DISPOSITION,
                        format!("attachment; filename=\"sweep-{}.csv\"", sweep.id),
                    ),
                ],
                out,
            )
                .into_response())
        }
        other => Err(ApiError::bad(
            "format",
            format!("'{other}' is not json or csv"),
        )),
    }
}

/// Climb-weight feasibility: per point the thrust margin, a verdict and the climb acceleration;
/// per varied parameter where thrust crosses the weight (plus margin).
#[utoipa::path(get, path = "/api/sweeps/{id}/feasibility", tag = "results",
    params(("id" = i64, Path, description = "Sweep id"),
           ("weight_g" = Option<f64>, Query, description = "vehicle weight; default: each design's mass model (mechanism, control and payload masses plus its wings)"),
           ("margin_pct" = Option<f64>, Query, description = "thrust reserve required to count as climbing, per cent of the weight (default 0)")),
    responses((status = 200, description = "Feasibility", body = FeasibilityReport), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn feasibility_of(
    State(state): State<AppState>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
) -> ApiResult<Json<FeasibilityReport>> {
    let pairs = query_pairs(raw, &["weight_g", "margin_pct"])?;
    let weight_g = query_number(&pairs, "weight_g")?;
    if weight_g.is_some_and(|w| w <= 0.0) {
        return Err(ApiError::bad(
            "weight_g",
            "must be a positive mass in grams",
        ));
    }
    let margin_pct = query_number(&pairs, "margin_pct")?.unwrap_or(0.0);
    if margin_pct < 0.0 {
        return Err(ApiError::bad("margin_pct", "must be zero or positive"));
    }
    let sweep = load_sweep(&state, &id).await?;
    let points = state.store.points(sweep.id).await?;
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
        .filter(|p| p.verdict == feasibility::Verdict::Climb)
        .count();
    Ok(Json(FeasibilityReport {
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
    }))
}

/// An output against a varied parameter as an SVG chart: one line per combination of the other
/// varied parameters, the finished points marked, and with `weight_g` the weight to beat.
#[utoipa::path(get, path = "/api/sweeps/{id}/plot.svg", tag = "results",
    params(("id" = i64, Path, description = "Sweep id"),
           ("x" = Option<String>, Query, description = "a varied numeric parameter (default: the first)"),
           ("y" = Option<String>, Query, description = "an output (default mean_thrust_gf)"),
           ("weight_g" = Option<f64>, Query, description = "draw this weight as a horizontal line")),
    responses((status = 200, description = "The chart", content_type = "image/svg+xml", body = String),
              (status = 409, description = "No finished point yet", body = ErrorBody), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn plot(
    State(state): State<AppState>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
) -> ApiResult<Response> {
    let pairs = query_pairs(raw, &["x", "y", "weight_g"])?;
    let sweep = load_sweep(&state, &id).await?;
    let points = state.store.points(sweep.id).await?;
    let numeric: BTreeSet<String> = points
        .iter()
        .flat_map(|p| p.params.iter())
        .filter(|(_, v)| v.is_number())
        .map(|(k, _)| k.clone())
        .collect();
    let x = match query_text(&pairs, "x") {
        Some(x) if numeric.contains(x) => x.to_string(),
        Some(x) => {
            return Err(ApiError::bad(
                "x",
                format!(
                    "'{x}' is not a numeric varied parameter of this sweep ({})",
                    numeric.iter().cloned().collect::<Vec<_>>().join(", ")
                ),
            ))
        }
        None => numeric.iter().next().cloned().ok_or_else(|| {
            ApiError::bad(
                "x",
                "this sweep varies no numeric parameter to plot against",
            )
        })?,
    };
    let y = query_text(&pairs, "y").unwrap_or("mean_thrust_gf");
    if !OUTPUT_FIELDS.contains(&y) {
        return Err(ApiError::bad(
            "y",
            format!("'{y}' is not an output ({})", OUTPUT_FIELDS.join(", ")),
        ));
    }
    let weight_g = query_number(&pairs, "weight_g")?;
    // Lines: the other varied parameters' values.
    let mut lines: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for p in &points {
        let (Some(xv), Some(yv)) = (
            field_value(p, &x),
            p.result.as_ref().and_then(|r| r.output(y)),
        ) else {
            continue;
        };
        let label: Vec<String> = p
            .params
            .iter()
            .filter(|(k, _)| **k != x)
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        let label = if label.is_empty() {
            y.to_string()
        } else {
            label.join(", ")
        };
        lines.entry(label).or_default().push((xv, yv));
    }
    if lines.is_empty() {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            Some("id"),
            format!("sweep {} has no finished point to plot yet", sweep.id),
        ));
    }
    let mut series: Vec<(String, Vec<(f64, f64)>)> = lines
        .into_iter()
        .map(|(label, mut pts)| {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            (label, pts)
        })
        .collect();
    let markers = vec![(
        "points".to_string(),
        series.iter().flat_map(|(_, p)| p.iter().copied()).collect(),
    )];
    if let Some(w) = weight_g {
        let (lo, hi) = series
            .iter()
            .flat_map(|(_, p)| p.iter().map(|q| q.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        series.push((format!("weight {w} g"), vec![(lo, w), (hi, w)]));
    }
    let svg = crate::plot::render_chart(
        &format!("{}: {y} against {x}", sweep.name),
        &x,
        y,
        &series,
        &markers,
    )
    .map_err(|e| {
        error!(error = %e, "drawing a plot");
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            None,
            "internal error while drawing",
        )
    })?;
    Ok(([(header::CONTENT_TYPE, "image/svg+xml")], svg).into_response())
}

/// One design point in full: its design, newest result and stored histories.
#[utoipa::path(get, path = "/api/points/{hash}", tag = "results",
    params(("hash" = String, Path, description = "Point hash (SHA-256 of the canonical design, 64 hex digits)")),
    responses((status = 200, description = "The point", body = PointView),
              (status = 400, description = "Not a hash", body = ErrorBody),
              (status = 404, description = "No such point", body = ErrorBody)))]
pub(crate) async fn point(
    State(state): State<AppState>,
    Path(hash): Path<String>,
) -> ApiResult<Json<PointView>> {
    if hash.len() != 64 || !hash.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(ApiError::bad(
            "hash",
            format!("'{hash}' is not a point hash (64 hex digits)"),
        ));
    }
    let hash = hash.to_ascii_lowercase();
    let Some((design_json, result)) = state.store.point_by_hash(&hash).await? else {
        return Err(ApiError::not_found("hash", format!("no point {hash}")));
    };
    let design: Value = serde_json::from_str(&design_json).unwrap_or(Value::Null);
    let history: Value = result
        .as_ref()
        .and_then(|r| r.history_json.as_deref())
        .and_then(|h| serde_json::from_str(h).ok())
        .unwrap_or(Value::Null);
    Ok(Json(PointView {
        hash,
        design,
        result,
        history,
    }))
}
