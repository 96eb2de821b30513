//! The HTTP API (JSON; docs/api.md): the routes and their handlers. Each handler parses its
//! request (path, typed query, body), calls the store and the pure modules (`results`,
//! `submit`, `sweep::feasibility`) and answers a view or an [`ApiError`]. Every route is
//! registered with its OpenAPI operation (`api_routes`), so the document at /api/openapi.json
//! lists exactly the routes served; the writing routes sit behind the token layer (`auth`).

use std::convert::Infallible;
use std::sync::Arc;
use std::time::Duration;

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{DefaultBodyLimit, Path, State};
use axum::http::{header, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::{middleware, Extension, Json, Router};
use serde_json::{json, Value};
use tokio::sync::Notify;
use tower_http::trace::TraceLayer;
use tracing::{error, info, info_span, warn};
use utoipa::OpenApi;
use utoipa_axum::router::{OpenApiRouter, UtoipaMethodRouter};
use utoipa_axum::routes;

use crate::service::auth::{self, Token};
use crate::service::charts;
use crate::service::compare::{self, BaselineList, BaselineView, Comparison, PinRequest};
use crate::service::error::{ApiError, ApiResult, ErrorBody};
use crate::service::metrics::Metrics;
use crate::service::query::{
    plot_selection, ComparePlotQuery, CompareQuery, FeasibilityQuery, Format, HistoryQuery,
    MarginQuery, MomentsQuery, PlotQuery, Query, ResultsQuery, SweepsQuery,
};
use crate::service::results::{self, Filter};
use crate::service::submit;
use crate::service::vehicles::{Catalogue, Vehicle};
use crate::service::views::{
    FeasibilityReport, Health, PointView, ResultRow, ResultsPage, Solvers, SweepList, SweepStatus,
    SweepView,
};
use crate::service::{guard, web};
use crate::service::{openapi, ServerConfig};
use crate::store::{
    BaselinePoint, BaselineRecord, Counts, NewBaseline, Pinned, PinnedPoint, PointRecord,
    PointStatus, Store, SweepRecord,
};
use crate::sweep::{solver_version, SweepRequest};

/// What every handler shares.
#[derive(Clone)]
pub struct AppState {
    /// The sweep store.
    pub store: Store,
    /// The server's settings (body limit, token, point limit, vehicles directory).
    pub config: Arc<ServerConfig>,
    /// Notified when points are queued, so idle workers claim at once.
    pub wake: Arc<Notify>,
    /// The solve counters and histogram that `/metrics` renders.
    pub metrics: Arc<Metrics>,
    /// Points this server solves at once (ETAs and `flapsweep_workers`).
    pub workers: usize,
    /// Turns true when the server is shutting down (event streams end).
    pub stopping: tokio::sync::watch::Receiver<bool>,
    /// The named base designs on offer.
    pub vehicles: Arc<Catalogue>,
}

/// The whole HTTP service: every route with its token layer, the JSON 404 and 405 fallbacks, the
/// body limit, request tracing and the OpenAPI document.
pub fn router(state: AppState) -> Router {
    let limit = state.config.body_limit_bytes;
    let token: Token = state.config.api_token.as_deref().map(Arc::from);
    let hosts = guard::Hosts::new(&state.config.allowed_hosts_with_bind());
    let (routes, document) = api_routes(token).split_for_parts();
    routes
        .merge(web::routes())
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
        .layer(Extension(Arc::new(document)))
        .layer(DefaultBodyLimit::max(limit))
        .layer(middleware::from_fn_with_state(hosts, guard::browser_safety))
        .layer(TraceLayer::new_for_http())
        .with_state(state)
}

/// Every route with its OpenAPI operation, the writing ones behind `token`.
pub(crate) fn api_routes(token: Token) -> OpenApiRouter<AppState> {
    let guard = middleware::from_fn_with_state(token, auth::require_token);
    let write = |(schemas, paths, route): UtoipaMethodRouter<AppState>| {
        (schemas, paths, route.route_layer(guard.clone()))
    };
    OpenApiRouter::with_openapi(openapi::ApiDoc::openapi())
        .routes(routes!(healthz))
        .routes(routes!(metrics))
        .routes(routes!(openapi_document))
        .routes(routes!(vehicles))
        .routes(routes!(list_sweeps))
        .routes(write(routes!(create_sweep)))
        .routes(routes!(get_sweep))
        .routes(write(routes!(delete_sweep)))
        .routes(write(routes!(cancel_sweep)))
        .routes(routes!(events))
        .routes(routes!(results))
        .routes(routes!(feasibility_of))
        .routes(routes!(plot))
        .routes(routes!(margin_plot))
        .routes(routes!(moments_plot))
        .routes(routes!(point))
        .routes(routes!(history_plot))
        .routes(routes!(list_baselines))
        .routes(write(routes!(pin_baseline)))
        .routes(write(routes!(delete_baseline)))
        .routes(routes!(compare_with_baseline))
        .routes(routes!(compare_plot))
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
    let fleet = crate::service::metrics::Fleet {
        live: state.store.live_workers().await?,
        results_last_minute: state.store.results_within(60.0).await?,
    };
    Ok((
        [(header::CONTENT_TYPE, "text/plain; version=0.0.4")],
        state.metrics.render(&totals, state.workers, &fleet),
    )
        .into_response())
}

/// This document: every route the server answers, with its parameters, bodies and errors.
#[utoipa::path(get, path = "/api/openapi.json", tag = "service",
    responses((status = 200, description = "The OpenAPI 3.1 document", content_type = "application/json", body = Object)))]
pub(crate) async fn openapi_document(
    Extension(document): Extension<Arc<utoipa::openapi::OpenApi>>,
) -> Response {
    Json(document.as_ref()).into_response()
}

/// The named base designs a sweep may start from, with every field's value.
#[utoipa::path(get, path = "/api/vehicles", tag = "sweeps",
    responses((status = 200, description = "The designs on offer", body = VehicleList)))]
pub(crate) async fn vehicles(State(state): State<AppState>) -> Json<VehicleList> {
    Json(VehicleList {
        vehicles: state.vehicles.all().cloned().collect(),
    })
}

/// The answer of `GET /api/vehicles`.
#[derive(Debug, serde::Serialize, utoipa::ToSchema)]
pub struct VehicleList {
    /// The designs, by name.
    pub vehicles: Vec<Vehicle>,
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
    body: Result<Bytes, BytesRejection>,
) -> ApiResult<Response> {
    let request: SweepRequest = submit::parse_json(body)?;
    submit::check_labels(&request)?;
    let base = submit::resolve_base(&state.vehicles, &request.base)?;
    // 53 random bits: within MAX_SEED.
    let seed = request.seed.unwrap_or_else(|| rand::random::<u64>() >> 11);
    let max = state.config.max_points_per_sweep;
    let points = submit::expand_points(&request, &base, seed, max).await?;
    submit::check_work(&request, &points, state.config.max_work_per_point)?;
    submit::check_refine(&request, &base, &points, max)?;
    let id = state
        .store
        .create_sweep(&submit::new_sweep(&request, &base, seed, &points))
        .await?;
    if request.refine.is_some() {
        // A grid answered from the cache is refined at once; should that fail, the sweep is
        // stored all the same and the pools' maintenance tick plans it.
        if let Err(e) = crate::service::refine::advance(&state.store, id).await {
            warn!(error = %e, sweep_id = id, "refining a new sweep");
        }
    }
    state.wake.notify_one();
    let sweep = state
        .store
        .sweep(id)
        .await?
        .ok_or_else(|| ApiError::not_found("id", format!("sweep {id} vanished")))?;
    info_span!("sweep", sweep_id = id).in_scope(|| {
        info!(name = %sweep.name, points = sweep.point_count, cached = sweep.counts.done, "sweep submitted")
    });
    let mut view = sweep_view(&state, &sweep).await;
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
           ("tag" = Option<String>, Query, max_length = 64, description = "only sweeps with this tag")),
    responses((status = 200, description = "The sweeps", body = SweepList),
              (status = 400, description = "Bad filter", body = ErrorBody)))]
pub(crate) async fn list_sweeps(
    State(state): State<AppState>,
    Query(query): Query<SweepsQuery>,
) -> ApiResult<Json<SweepList>> {
    let sweeps = state.store.sweeps(query.tag.as_deref()).await?;
    let solvers = solvers(&state).await;
    let sweeps = sweeps
        .iter()
        .filter(|s| query.status.is_none_or(|st| SweepStatus::of(s) == st))
        .map(|s| SweepView::of(s, solvers.of(&s.solver_version)))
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
    Ok(Json(sweep_view(&state, &sweep).await))
}

/// The solvers at work on each version, across every live pool. An unreadable registry counts
/// only this server's own pool: the ETA is a hint, not worth failing a request for.
async fn solvers(state: &AppState) -> Solvers {
    let live = match state.store.live_workers().await {
        Ok(live) => live,
        Err(e) => {
            warn!(error = %e, "reading the worker registry");
            Vec::new()
        }
    };
    Solvers::new(&live, &solver_version(), state.workers)
}

/// A sweep's view with its ETA for the solvers now at work on its version.
async fn sweep_view(state: &AppState, sweep: &SweepRecord) -> SweepView {
    SweepView::of(sweep, solvers(state).await.of(&sweep.solver_version))
}

/// Cancels a sweep: queued points are cancelled, running ones stop at their next time step.
#[utoipa::path(post, path = "/api/sweeps/{id}/cancel", tag = "sweeps", security(("bearer" = [])),
    params(("id" = i64, Path, description = "Sweep id")),
    responses((status = 200, description = "Cancelled", body = SweepView),
              (status = 409, description = "Already completed or cancelled: left as it is", body = ErrorBody),
              (status = 401, description = "Missing or wrong token", body = ErrorBody), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn cancel_sweep(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Json<SweepView>> {
    let sweep = load_sweep(&state, &id).await?;
    let id = sweep.id;
    let status = SweepStatus::of(&sweep);
    if status.is_final() {
        return Err(left_as_it_is(id, status));
    }
    if !state.store.cancel_sweep(id).await? {
        // It finished (or was deleted) since it was read.
        let now = load_sweep(&state, &id.to_string()).await?;
        return Err(left_as_it_is(id, SweepStatus::of(&now)));
    }
    info_span!("sweep", sweep_id = id).in_scope(|| info!("sweep cancelled"));
    let sweep = load_sweep(&state, &id.to_string()).await?;
    Ok(Json(sweep_view(&state, &sweep).await))
}

/// The 409 for cancelling a sweep that has nothing left to run.
fn left_as_it_is(id: i64, status: SweepStatus) -> ApiError {
    ApiError::new(
        StatusCode::CONFLICT,
        Some("status"),
        format!(
            "sweep {id} is already {}; it stays as it is",
            status.as_str()
        ),
    )
}

/// Deletes a sweep and its points; results stay as the cache.
#[utoipa::path(delete, path = "/api/sweeps/{id}", tag = "sweeps", security(("bearer" = [])),
    params(("id" = i64, Path, description = "Sweep id")),
    responses((status = 204, description = "Deleted"),
              (status = 401, description = "Missing or wrong token", body = ErrorBody), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn delete_sweep(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<StatusCode> {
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
    let progress = Progress {
        id,
        state: state.clone(),
    };
    let stream = futures_util::stream::unfold(
        (None::<Counts>, false, true),
        move |(last, finished, first)| {
            let progress = progress.clone();
            async move {
                if finished || *progress.state.stopping.borrow() {
                    return None;
                }
                progress.next(last, first).await
            }
        },
    );
    Ok(Sse::new(stream)
        .keep_alive(KeepAlive::default())
        .into_response())
}

/// What an event stream polls: one sweep's progress until it ends or the server stops.
#[derive(Clone)]
struct Progress {
    id: i64,
    state: AppState,
}

/// An event and the stream's next state: the counts last sent, whether it has ended, whether
/// the next poll is the first.
type Step = (Result<Event, Infallible>, (Option<Counts>, bool, bool));

impl Progress {
    /// The next event once the counts differ from `last` (at once on the `first` poll), or None
    /// when the server stops.
    async fn next(mut self, last: Option<Counts>, first: bool) -> Option<Step> {
        let mut first = first;
        loop {
            if !first {
                tokio::select! {
                    _ = tokio::time::sleep(Duration::from_millis(500)) => {}
                    // The server is stopping: end the stream so it can.
                    _ = self.state.stopping.wait_for(|s| *s) => return None,
                }
            }
            first = false;
            let sweep = match self.state.store.sweep(self.id).await {
                Ok(Some(s)) => s,
                Ok(None) => {
                    let event = Event::default()
                        .event("end")
                        .data(json!({"id": self.id, "status": "deleted"}).to_string());
                    return Some((Ok(event), (last, true, false)));
                }
                Err(e) => {
                    error!(error = %e, "reading progress");
                    continue;
                }
            };
            let terminal = SweepStatus::of(&sweep).is_final();
            if last != Some(sweep.counts) || terminal {
                let name = if terminal { "end" } else { "progress" };
                let view = serde_json::to_string(&sweep_view(&self.state, &sweep).await)
                    .unwrap_or_default();
                let event = Event::default().event(name).data(view);
                return Some((Ok(event), (Some(sweep.counts), terminal, false)));
            }
        }
    }
}

/// The sweep's points with their parameters, status, outputs or error.
#[utoipa::path(get, path = "/api/sweeps/{id}/results", tag = "results",
    params(("id" = i64, Path, description = "Sweep id"),
           ("status" = Option<String>, Query, description = "queued, running, done, failed or cancelled"),
           ("filter" = Option<String>, Query, description = "NAME:OP:VALUE[,…] on a varied parameter or an output; OP is eq, ne, lt, le, gt or ge; repeatable"),
           ("sort" = Option<String>, Query, description = "a varied parameter, an output, or index"),
           ("order" = Option<String>, Query, description = "asc (default) or desc"),
           ("limit" = Option<usize>, Query, minimum = 1, maximum = 100000, description = "rows per page, 1 to 100000 (default 1000)"),
           ("offset" = Option<usize>, Query, minimum = 0, description = "rows to skip"),
           ("format" = Option<String>, Query, description = "json (default) or csv")),
    responses((status = 200, description = "A page of rows (JSON or CSV)", body = ResultsPage), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn results(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(query): Query<ResultsQuery>,
) -> ApiResult<Response> {
    let sweep = load_sweep(&state, &id).await?;
    let points = state.store.points(sweep.id).await?;
    // The CSV has a column for every varied parameter, whichever rows are selected.
    let params = results::varied_parameters(&points);
    let selected = results::select(points, &query.selection())?;
    let page = results::page(&selected, query.offset, query.limit);
    Ok(match query.format.unwrap_or_default() {
        Format::Json => Json(ResultsPage {
            sweep_id: sweep.id,
            total: selected.len(),
            offset: query.offset,
            limit: query.limit,
            rows: page.iter().map(ResultRow::from).collect(),
        })
        .into_response(),
        Format::Csv => (
            [
                (header::CONTENT_TYPE, "text/csv; charset=utf-8".to_string()),
                (
                    header::CONTENT_DISPOSITION,
                    format!("attachment; filename=\"sweep-{}.csv\"", sweep.id),
                ),
            ],
            results::csv(page, &params),
        )
            .into_response(),
    })
}

/// Climb-weight feasibility: per point the thrust margin, a verdict and the climb acceleration;
/// per varied parameter where thrust crosses the weight (plus margin).
#[utoipa::path(get, path = "/api/sweeps/{id}/feasibility", tag = "results",
    params(("id" = i64, Path, description = "Sweep id"),
           ("weight_g" = Option<f64>, Query, exclusive_minimum = 0, description = "vehicle weight, g; default: each design's mass model (mechanism, control and payload masses plus its wings)"),
           ("margin_pct" = Option<f64>, Query, minimum = 0, description = "thrust reserve required to count as climbing, per cent of the weight (default 0)")),
    responses((status = 200, description = "Feasibility", body = FeasibilityReport), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn feasibility_of(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(query): Query<FeasibilityQuery>,
) -> ApiResult<Json<FeasibilityReport>> {
    let sweep = load_sweep(&state, &id).await?;
    let points = state.store.points(sweep.id).await?;
    Ok(Json(FeasibilityReport::of(
        &sweep,
        &points,
        query.weight_g,
        query.margin_pct,
    )))
}

/// An output against a varied parameter as an SVG chart: a line per value of the `series`
/// parameter (or per combination of the other varied parameters), the finished points marked
/// (one circle each), and with `weight_g` the weight to beat. The status and filters select the
/// points as for results.
#[utoipa::path(get, path = "/api/sweeps/{id}/plot.svg", tag = "results",
    params(("id" = i64, Path, description = "Sweep id"),
           ("x" = Option<String>, Query, description = "a varied numeric parameter (default: the first)"),
           ("y" = Option<String>, Query, description = "an output (default mean_thrust_gf)"),
           ("series" = Option<String>, Query, description = "a varied parameter: a line per value"),
           ("weight_g" = Option<f64>, Query, exclusive_minimum = 0, description = "draw this weight (g, positive) as a horizontal line"),
           ("status" = Option<String>, Query, description = "as for results"),
           ("filter" = Option<String>, Query, description = "as for results; repeatable")),
    responses((status = 200, description = "The chart", content_type = "image/svg+xml", body = String),
              (status = 409, description = "No finished point yet", body = ErrorBody), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn plot(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(query): Query<PlotQuery>,
) -> ApiResult<Response> {
    let (sweep, points) = plotted_points(&state, &id, query.status, &query.filters).await?;
    off_the_async_threads(move || {
        let chart = charts::chart(
            sweep.id,
            &points,
            query.x.as_deref(),
            query.y.as_deref(),
            query.series.as_deref(),
            query.weight_g,
        )?;
        chart_svg(
            &format!("{}: {} against {}", sweep.name, chart.y, chart.x),
            &chart,
        )
    })
    .await
}

/// The thrust margin (mean thrust − weight, gf) over two varied parameters as an SVG map, with
/// the feasibility boundary (zero margin) drawn on it.
#[utoipa::path(get, path = "/api/sweeps/{id}/margin.svg", tag = "results",
    params(("id" = i64, Path, description = "Sweep id"),
           ("x" = Option<String>, Query, description = "a varied numeric parameter (default: the first)"),
           ("y" = Option<String>, Query, description = "another varied numeric parameter (default: the next)"),
           ("weight_g" = Option<f64>, Query, exclusive_minimum = 0, description = "the weight, g, positive (default 23.2)"),
           ("status" = Option<String>, Query, description = "as for results"),
           ("filter" = Option<String>, Query, description = "as for results; repeatable")),
    responses((status = 200, description = "The map", content_type = "image/svg+xml", body = String),
              (status = 409, description = "No finished point yet", body = ErrorBody), (status = 400, description = "Fewer than two numeric varied parameters, or a malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn margin_plot(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(query): Query<MarginQuery>,
) -> ApiResult<Response> {
    let (sweep, points) = plotted_points(&state, &id, query.status, &query.filters).await?;
    let weight_g = query.weight_g.unwrap_or(DEFAULT_WEIGHT_G);
    off_the_async_threads(move || {
        let map = charts::margin_map(
            sweep.id,
            &points,
            query.x.as_deref(),
            query.y.as_deref(),
            weight_g,
        )?;
        let title = format!(
            "{}: thrust margin (gf) for {} g, boundary at zero",
            sweep.name, map.weight_g
        );
        svg(crate::plot::render_map(
            &title,
            &map.x,
            &map.y,
            &map.cells,
            &map.boundary,
            &map.points,
        ))
    })
    .await
}

/// The three mean control moments (roll, pitch, yaw) against a varied parameter, as an SVG
/// chart.
#[utoipa::path(get, path = "/api/sweeps/{id}/moments.svg", tag = "results",
    params(("id" = i64, Path, description = "Sweep id"),
           ("x" = Option<String>, Query, description = "a varied numeric parameter (default: the first control input varied)"),
           ("status" = Option<String>, Query, description = "as for results"),
           ("filter" = Option<String>, Query, description = "as for results; repeatable")),
    responses((status = 200, description = "The chart", content_type = "image/svg+xml", body = String),
              (status = 409, description = "No finished point yet", body = ErrorBody), (status = 400, description = "Malformed request", body = ErrorBody), (status = 404, description = "No such sweep", body = ErrorBody)))]
pub(crate) async fn moments_plot(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(query): Query<MomentsQuery>,
) -> ApiResult<Response> {
    let (sweep, points) = plotted_points(&state, &id, query.status, &query.filters).await?;
    off_the_async_threads(move || {
        let chart = charts::moments(sweep.id, &points, query.x.as_deref())?;
        chart_svg(
            &format!("{}: control moments against {}", sweep.name, chart.x),
            &chart,
        )
    })
    .await
}

/// The vehicle weight of the paper's hover test, g: the margin map's default.
const DEFAULT_WEIGHT_G: f64 = 23.2;

/// A sweep and its points selected by `status` and `filters`, as the results table selects them.
async fn plotted_points(
    state: &AppState,
    id: &str,
    status: Option<PointStatus>,
    filters: &[Filter],
) -> ApiResult<(SweepRecord, Vec<PointRecord>)> {
    let sweep = load_sweep(state, id).await?;
    let points = state.store.points(sweep.id).await?;
    let selected = results::select(points, &plot_selection(status, filters))?;
    Ok((sweep, selected))
}

/// Computes a plot or a comparison on the blocking pool: thousands of points take tenths of a
/// second, which must not hold up the two async threads.
async fn off_the_async_threads(
    draw: impl FnOnce() -> ApiResult<Response> + Send + 'static,
) -> ApiResult<Response> {
    tokio::task::spawn_blocking(draw)
        .await
        .map_err(|e| ApiError::internal("drawing a plot", &e, "internal error while drawing"))?
}

/// A chart as an SVG answer.
fn chart_svg(title: &str, chart: &charts::Chart) -> ApiResult<Response> {
    svg(crate::plot::render_chart(
        title,
        &chart.x,
        &chart.y,
        &chart.series,
        &chart.markers,
    ))
}

/// An SVG answer, or the 500 for a drawing failure.
fn svg(drawn: Result<String, String>) -> ApiResult<Response> {
    let svg = drawn
        .map_err(|e| ApiError::internal("drawing a plot", &e, "internal error while drawing"))?;
    Ok(([(header::CONTENT_TYPE, "image/svg+xml")], svg).into_response())
}

/// One stored history of a point over its last cycle, as an SVG chart.
#[utoipa::path(get, path = "/api/points/{hash}/history.svg", tag = "results",
    params(("hash" = String, Path, pattern = "^[0-9a-fA-F]{64}$", description = "Point hash"),
           ("channel" = Option<String>, Query, description = "thrust_gf (default), moments, tip_displacement_mm, pitch_75_deg or tip_angular_velocity_rad_s")),
    responses((status = 200, description = "The chart", content_type = "image/svg+xml", body = String),
              (status = 409, description = "No stored history", body = ErrorBody),
              (status = 400, description = "Not a hash or not a channel", body = ErrorBody),
              (status = 404, description = "No such point", body = ErrorBody)))]
pub(crate) async fn history_plot(
    State(state): State<AppState>,
    Path(hash): Path<String>,
    Query(query): Query<HistoryQuery>,
) -> ApiResult<Response> {
    let view = load_point(&state, &hash).await?;
    let channel = query.channel.as_deref().unwrap_or("thrust_gf");
    let (y_desc, series) = charts::history(&view.history, channel)?;
    let name = view
        .design
        .get("name")
        .and_then(Value::as_str)
        .unwrap_or("point");
    let title = format!("{name} {}: {y_desc} over the last cycle", &view.hash[..8]);
    svg(crate::plot::render_chart(
        &title,
        "time in the last cycle (ms)",
        &y_desc,
        &series,
        &[],
    ))
}

/// One design point in full: its design, newest result and stored histories.
#[utoipa::path(get, path = "/api/points/{hash}", tag = "results",
    params(("hash" = String, Path, pattern = "^[0-9a-fA-F]{64}$", description = "Point hash (SHA-256 of the canonical design, 64 hex digits)")),
    responses((status = 200, description = "The point", body = PointView),
              (status = 400, description = "Not a hash", body = ErrorBody),
              (status = 404, description = "No such point", body = ErrorBody)))]
pub(crate) async fn point(
    State(state): State<AppState>,
    Path(hash): Path<String>,
) -> ApiResult<Json<PointView>> {
    load_point(&state, &hash).await.map(Json)
}

async fn load_point(state: &AppState, hash: &str) -> ApiResult<PointView> {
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
    Ok(PointView {
        hash,
        design,
        result,
        history,
    })
}

/// Every baseline, by name.
#[utoipa::path(get, path = "/api/baselines", tag = "baselines",
    responses((status = 200, description = "The baselines", body = BaselineList)))]
pub(crate) async fn list_baselines(State(state): State<AppState>) -> ApiResult<Json<BaselineList>> {
    let baselines = state
        .store
        .baselines()
        .await?
        .iter()
        .map(BaselineView::of)
        .collect::<ApiResult<_>>()?;
    Ok(Json(BaselineList { baselines }))
}

/// Pins a completed sweep's results as a named baseline: a copy of every point's design and
/// outputs (or error), which later sweeps are compared with point by point.
#[utoipa::path(post, path = "/api/baselines", tag = "baselines", request_body = PinRequest,
    security(("bearer" = [])),
    responses((status = 201, description = "Pinned", body = BaselineView),
              (status = 400, description = "Malformed JSON", body = ErrorBody),
              (status = 401, description = "Missing or wrong token", body = ErrorBody),
              (status = 404, description = "No such sweep", body = ErrorBody),
              (status = 409, description = "The name is taken, or the sweep has not completed", body = ErrorBody),
              (status = 422, description = "Bad name, unknown field or output, negative tolerance", body = ErrorBody)))]
pub(crate) async fn pin_baseline(
    State(state): State<AppState>,
    body: Result<Bytes, BytesRejection>,
) -> ApiResult<Response> {
    let request: PinRequest = submit::parse_json(body)?;
    let tolerances = request.checked()?;
    let sweep =
        state.store.sweep(request.sweep_id).await?.ok_or_else(|| {
            ApiError::not_found("sweep_id", format!("no sweep {}", request.sweep_id))
        })?;
    let status = SweepStatus::of(&sweep);
    if status != SweepStatus::Completed {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            Some("sweep_id"),
            format!(
                "sweep {} is {}; only a completed sweep can be pinned",
                sweep.id,
                status.as_str()
            ),
        ));
    }
    let points = state.store.points(sweep.id).await?;
    let new = NewBaseline {
        name: request.name.clone(),
        sweep_id: sweep.id,
        sweep_name: sweep.name.clone(),
        solver_version: sweep.solver_version.clone(),
        tolerances_json: serde_json::to_string(&tolerances)
            .map_err(|e| ApiError::internal("serialising tolerances", &e, "internal error"))?,
        points: points
            .iter()
            .map(|p| {
                let (outputs, error) = compare::pinned(p);
                PinnedPoint {
                    point_id: p.point_id,
                    outputs,
                    error,
                }
            })
            .collect(),
    };
    match state.store.pin_baseline(&new).await? {
        Pinned::Created => {}
        Pinned::NameTaken => {
            return Err(ApiError::new(
                StatusCode::CONFLICT,
                Some("name"),
                format!(
                    "a baseline '{}' exists; delete it first or choose another name",
                    request.name
                ),
            ))
        }
        Pinned::SweepGone => {
            return Err(ApiError::not_found(
                "sweep_id",
                format!("sweep {} was deleted while it was pinned", sweep.id),
            ))
        }
    }
    info!(baseline = %request.name, sweep_id = sweep.id, points = points.len(), "baseline pinned");
    let (record, _) = state
        .store
        .baseline(&request.name)
        .await?
        .ok_or_else(|| ApiError::not_found("name", "the baseline vanished"))?;
    Ok((StatusCode::CREATED, Json(BaselineView::of(&record)?)).into_response())
}

/// Deletes a baseline; the sweep it was pinned from is left as it is.
#[utoipa::path(delete, path = "/api/baselines/{name}", tag = "baselines", security(("bearer" = [])),
    params(("name" = String, Path, description = "Baseline name")),
    responses((status = 204, description = "Deleted"),
              (status = 401, description = "Missing or wrong token", body = ErrorBody),
              (status = 404, description = "No such baseline", body = ErrorBody),
              (status = 422, description = "Not a baseline name", body = ErrorBody)))]
pub(crate) async fn delete_baseline(
    State(state): State<AppState>,
    Path(name): Path<String>,
) -> ApiResult<StatusCode> {
    compare::check_name(&name)?;
    if !state.store.delete_baseline(&name).await? {
        return Err(ApiError::not_found("name", format!("no baseline '{name}'")));
    }
    info!(baseline = %name, "baseline deleted");
    Ok(StatusCode::NO_CONTENT)
}

/// The drift table of a finished sweep against a baseline: per point and output, the baseline's
/// value, the value now, the difference and the tolerance; points solved on one side only, or
/// present on one side only, are rows of their own. Points are matched by their varied values.
#[utoipa::path(get, path = "/api/sweeps/{id}/compare", tag = "baselines",
    params(("id" = i64, Path, description = "Sweep id"),
           ("baseline" = String, Query, description = "the baseline's name (GET /api/baselines)"),
           ("all" = Option<bool>, Query, description = "every row, not only the drifted ones (default false)"),
           ("limit" = Option<usize>, Query, minimum = 1, maximum = 100000, description = "rows per page, 1 to 100000 (default 1000)"),
           ("offset" = Option<usize>, Query, minimum = 0, description = "rows to skip")),
    responses((status = 200, description = "The drift table", body = Comparison),
              (status = 400, description = "Malformed request, or no baseline named", body = ErrorBody),
              (status = 404, description = "No such sweep or baseline", body = ErrorBody),
              (status = 409, description = "The sweep is still queued or running", body = ErrorBody)))]
pub(crate) async fn compare_with_baseline(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(query): Query<CompareQuery>,
) -> ApiResult<Response> {
    let (sweep, baseline, pinned, points) =
        comparison_inputs(&state, &id, query.baseline.as_deref()).await?;
    let page = compare::Page {
        all: query.all,
        offset: query.offset,
        limit: query.limit,
    };
    // Tens of thousands of rows for the largest sweeps: off the async threads, as a plot.
    off_the_async_threads(move || {
        compare::comparison(sweep.id, &baseline, &pinned, &points, page)
            .map(|c| Json(c).into_response())
    })
    .await
}

/// What a comparison reads: the finished sweep, the baseline named and both sides' points.
async fn comparison_inputs(
    state: &AppState,
    id: &str,
    name: Option<&str>,
) -> ApiResult<(
    SweepRecord,
    BaselineRecord,
    Vec<BaselinePoint>,
    Vec<PointRecord>,
)> {
    let sweep = load_sweep(state, id).await?;
    let name = name.ok_or_else(|| {
        ApiError::bad(
            "baseline",
            "required: the name of a baseline to compare with (GET /api/baselines lists them)",
        )
    })?;
    compare::check_name(name).map_err(|e| ApiError::bad("baseline", e.message))?;
    let status = SweepStatus::of(&sweep);
    if !status.is_final() {
        let c = sweep.counts;
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            Some("id"),
            format!(
                "sweep {} is {} ({} of {} points to go); compare it once it has finished",
                sweep.id,
                status.as_str(),
                c.queued + c.running,
                c.total()
            ),
        ));
    }
    let (baseline, pinned) = state
        .store
        .baseline(name)
        .await?
        .ok_or_else(|| ApiError::not_found("baseline", format!("no baseline '{name}'")))?;
    let points = state.store.points(sweep.id).await?;
    Ok((sweep, baseline, pinned, points))
}

/// A sweep against a baseline as an SVG chart: an output against a varied parameter, the
/// baseline as lines (one per combination of the other varied values) and the sweep as dots.
#[utoipa::path(get, path = "/api/sweeps/{id}/compare.svg", tag = "baselines",
    params(("id" = i64, Path, description = "Sweep id"),
           ("baseline" = String, Query, description = "the baseline's name"),
           ("x" = Option<String>, Query, description = "a numeric varied parameter (default: the first by name)"),
           ("y" = Option<String>, Query, description = "a compared output (default mean_thrust_gf)")),
    responses((status = 200, description = "The chart", content_type = "image/svg+xml", body = String),
              (status = 400, description = "Malformed request, no baseline named, or x or y not one", body = ErrorBody),
              (status = 404, description = "No such sweep or baseline", body = ErrorBody),
              (status = 409, description = "The sweep is still queued or running", body = ErrorBody)))]
pub(crate) async fn compare_plot(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(query): Query<ComparePlotQuery>,
) -> ApiResult<Response> {
    let (sweep, baseline, pinned, points) =
        comparison_inputs(&state, &id, query.baseline.as_deref()).await?;
    off_the_async_threads(move || {
        let plot = compare::comparison_plot(
            &baseline,
            &pinned,
            &points,
            query.x.as_deref(),
            query.y.as_deref(),
        )?;
        svg(crate::plot::render_chart(
            &format!(
                "{} against baseline {}: {}",
                sweep.name, baseline.name, plot.y
            ),
            &plot.x,
            &plot.y,
            &plot.lines,
            &[("this sweep".to_string(), plot.dots)],
        ))
    })
    .await
}
