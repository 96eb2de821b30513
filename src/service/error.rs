//! `ApiError`, the answer to every rejected request: a status and a JSON body naming the
//! offending field (a JSON path into the body, a query key, or `id`, `hash`, `body`,
//! `authorization`, `path`, `method`) and the problem. Store failures are logged and answered
//! with a bare 500 that does not echo them.

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;
use tracing::error;
use utoipa::ToSchema;

use crate::service::results::ResultsError;
use crate::store::StoreError;

/// A rejected request: status, the offending field and the problem.
#[derive(Debug)]
pub struct ApiError {
    pub(crate) status: StatusCode,
    pub(crate) field: Option<String>,
    pub(crate) message: String,
}

/// What a handler returns: its answer, or the error it is answered with.
pub type ApiResult<T> = Result<T, ApiError>;

impl ApiError {
    /// An error with any status, for `field` (None when no field is at fault).
    pub fn new(status: StatusCode, field: Option<&str>, message: impl Into<String>) -> Self {
        Self {
            status,
            field: field.map(str::to_string),
            message: message.into(),
        }
    }

    /// A 400 for `field`: a malformed request (unparsable JSON or query, a bad id or hash).
    pub fn bad(field: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, Some(field), message)
    }

    /// A 422 for `field`: a well-formed request whose content is invalid.
    pub fn unprocessable(field: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, Some(field), message)
    }

    /// A 404 for `field`: the sweep or point it names does not exist.
    pub fn not_found(field: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, Some(field), message)
    }

    /// A 500 for a failure that is ours, logged with `what` was being done.
    pub fn internal(what: &str, error: &dyn std::fmt::Display, message: &str) -> Self {
        error!(error = %error, "{what}");
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, None, message)
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        Self::internal(
            "store failure",
            &e,
            "internal error: the store failed (details are in the server log)",
        )
    }
}

impl From<ResultsError> for ApiError {
    fn from(e: ResultsError) -> Self {
        let status = match e {
            // The request is fine; the sweep has nothing to draw yet.
            ResultsError::NothingFinished(_) | ResultsError::NoHistory(_) => StatusCode::CONFLICT,
            _ => StatusCode::BAD_REQUEST,
        };
        Self::new(status, Some(e.key()), e.to_string())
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
    /// What was rejected and why.
    pub error: ErrorDetail,
}

/// The status, the offending field and the problem.
#[derive(Debug, Serialize, ToSchema)]
pub struct ErrorDetail {
    /// The HTTP status again.
    pub status: u16,
    /// The offending field: a JSON path into the body (`vary.frequency_hz.count`), a query
    /// parameter, or `id`, `hash`, `body`, `authorization`, `path`, `method`; null for server
    /// errors.
    pub field: Option<String>,
    /// The problem, in words.
    pub message: String,
}
