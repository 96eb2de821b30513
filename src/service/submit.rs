//! What a sweep submission goes through before the store: the JSON body (400 for malformed JSON,
//! 422 for a document of the wrong shape, naming the path of the first problem), its labels, the
//! base design it names or carries, and the expansion into validated points off the async
//! threads.

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::http::StatusCode;
use serde::de::DeserializeOwned;

use crate::service::error::{ApiError, ApiResult};
use crate::service::query::plain_text;
use crate::service::vehicles::{self, Catalogue};
use crate::store::{NewPoint, NewSweep, OUTPUT_FIELDS};
use crate::sweep::{
    expand, solver_version, BaseDesign, Doe, Point, SweepRequest, MAX_SEED, MAX_TAGS,
};
use crate::vehicle::design::Design;
use crate::vehicle::VehicleError;

/// Parses a JSON body, naming the path of the first problem (400 for malformed JSON, 422 for a
/// well-formed document of the wrong shape).
pub fn parse_json<T: DeserializeOwned>(body: Result<Bytes, BytesRejection>) -> ApiResult<T> {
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

/// What the expansion does not check: the name and tags, stored as they are (plain text of
/// bounded length, a bounded number of tags), and a seed that every JSON client reads exactly.
pub fn check_labels(request: &SweepRequest) -> ApiResult<()> {
    plain_text(&request.name, 200).map_err(|m| ApiError::unprocessable("name", m))?;
    if request.seed.is_some_and(|s| s > MAX_SEED) {
        return Err(ApiError::unprocessable(
            "seed",
            format!(
                "a seed is at most 2^53 − 1 = {MAX_SEED}, so every JSON client reads it exactly"
            ),
        ));
    }
    if request.tags.len() > MAX_TAGS {
        return Err(ApiError::unprocessable(
            "tags",
            format!(
                "{} tags; a sweep has at most {MAX_TAGS}",
                request.tags.len()
            ),
        ));
    }
    for (i, tag) in request.tags.iter().enumerate() {
        let field = format!("tags[{i}]");
        if tag.trim().is_empty() || tag.chars().count() > 64 {
            return Err(ApiError::unprocessable(
                &field,
                "a tag is 1 to 64 characters",
            ));
        }
        plain_text(tag, 64).map_err(|m| ApiError::unprocessable(&field, m))?;
    }
    Ok(())
}

/// The base design a request names (among `vehicles`) or carries.
pub fn resolve_base(vehicles: &Catalogue, base: &BaseDesign) -> ApiResult<Design> {
    match base {
        BaseDesign::Named(name) => named_base(vehicles, name),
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

/// A design the server offers by name (`GET /api/vehicles`).
fn named_base(vehicles: &Catalogue, name: &str) -> ApiResult<Design> {
    if !vehicles::is_name(name) {
        return Err(ApiError::unprocessable(
            "base",
            format!("'{name}' is not a vehicle config name (letters, digits, _ and -)"),
        ));
    }
    match vehicles.get(name) {
        Some(v) => Ok(v.design.clone()),
        None => Err(ApiError::unprocessable(
            "base",
            format!(
                "no vehicle '{name}' (available: {}; GET /api/vehicles lists them)",
                vehicles.names().join(", ")
            ),
        )),
    }
}

/// The request's points, every design validated. Validating thousands of designs is CPU work,
/// so it runs on the blocking pool.
pub async fn expand_points(
    request: &SweepRequest,
    base: &Design,
    seed: u64,
    max: usize,
) -> ApiResult<Vec<Point>> {
    let (request, base) = (request.clone(), base.clone());
    tokio::task::spawn_blocking(move || expand(&request, &base, seed, max))
        .await
        .map_err(|e| {
            ApiError::internal(
                "expanding a sweep",
                &e,
                "internal error while expanding the sweep (details are in the server log)",
            )
        })?
        .map_err(|e| ApiError::unprocessable(&e.field, e.message))
}

/// Bounds the cost of each point: a design whose work exceeds `max_work` (multiples of the seed
/// point's) is a 422 naming the field that drives it, where the request sets it.
pub fn check_work(request: &SweepRequest, points: &[Point], max_work: f64) -> ApiResult<()> {
    let Some(point) = points
        .iter()
        .find(|p| p.design.work_relative_to_seed() > max_work)
    else {
        return Ok(());
    };
    let design = &point.design;
    let field = design.work_field();
    let path = if request.vary.contains_key(field) {
        format!("vary.{field}")
    } else if request.overrides.contains_key(field) {
        format!("overrides.{field}")
    } else {
        format!("base.{field}")
    };
    Err(ApiError::unprocessable(
        &path,
        format!(
            "a point would cost up to {:.1} times the seed design point ({} steps per cycle × {} \
             cycles, {} elements, {} stations); the server's ceiling is {max_work} times \
             (max_work_per_point)",
            design.work_relative_to_seed(),
            design.steps_per_cycle,
            design.max_cycles,
            design.elements,
            design.aero_stations,
        ),
    ))
}

/// The sweep as the store inserts it; the request is kept with its seed, so its points can be
/// regenerated.
pub fn new_sweep(request: &SweepRequest, base: &Design, seed: u64, points: &[Point]) -> NewSweep {
    let doe = match request.doe {
        Doe::FullFactorial => "full_factorial",
        Doe::OneAtATime => "one_at_a_time",
        Doe::LatinHypercube => "latin_hypercube",
    };
    let mut stored_request = request.clone();
    stored_request.seed = Some(seed);
    NewSweep {
        name: request.name.clone(),
        request_json: serde_json::to_string(&stored_request).unwrap_or_default(),
        base_json: serde_json::to_string(base).unwrap_or_default(),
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
                warm_start: request.warm_start,
            })
            .collect(),
        refining: request.refine.is_some(),
    }
}

/// Checks the request's refinement against its grid: a 422 naming the `refine` field at fault.
pub fn check_refine(
    request: &SweepRequest,
    base: &Design,
    points: &[Point],
    max_points: usize,
) -> ApiResult<()> {
    crate::sweep::check_refine(request, base, points, max_points, &OUTPUT_FIELDS)
        .map_err(|e| ApiError::unprocessable(&e.field, e.message))
}
