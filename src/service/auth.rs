//! The bearer-token check of the writing endpoints, as one middleware that the router puts on
//! those routes: with a token configured, a request without `Authorization: Bearer TOKEN` is
//! answered 401 before its handler runs (and before its body is read).

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{header, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::service::error::ApiError;

/// The configured token; None lets every request through.
pub type Token = Option<Arc<str>>;

/// The middleware: passes the request on when no token is configured or the request presents it
/// as `Authorization: Bearer TOKEN`, else answers 401 with field `authorization`.
pub async fn require_token(State(token): State<Token>, request: Request, next: Next) -> Response {
    match &token {
        Some(token) if !presents(&request, token) => ApiError::new(
            StatusCode::UNAUTHORIZED,
            Some("authorization"),
            "this endpoint needs the header 'Authorization: Bearer <api token>'",
        )
        .into_response(),
        _ => next.run(request).await,
    }
}

fn presents(request: &Request, token: &str) -> bool {
    let given = request
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    // Compare in time independent of where the strings differ.
    given.is_some_and(|g| {
        g.len() == token.len()
            && g.bytes()
                .zip(token.bytes())
                .fold(0u8, |acc, (a, b)| acc | (a ^ b))
                == 0
    })
}
