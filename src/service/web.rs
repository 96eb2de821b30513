//! The web page (docs/web.md): the files of `web/`, embedded in the binary at build time, served
//! at `/assets/NAME`, and the page's own routes (`/`, `/new`, `/sweeps/{id}`, `/points/{hash}`),
//! which all answer `index.html` so that a deep link can be bookmarked and shared. Nothing is
//! fetched from another host, and running the service needs no build step.

use axum::extract::Path;
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;

use sha2::{Digest, Sha256};

use crate::service::error::ApiError;

/// `(name, bytes)` of each file of `web/` the page loads.
macro_rules! assets {
    ($($name:literal),* $(,)?) => {
        &[$(($name, include_bytes!(concat!("../../web/", $name)) as &[u8])),*]
    };
}

/// The page's files. A unit test checks that this is every file of `web/` but its README.
const ASSETS: &[(&str, &[u8])] = assets![
    "index.html",
    "style.css",
    "analysis.js",
    "api.js",
    "app.js",
    "compare.js",
    "dom.js",
    "form.js",
    "list.js",
    "point.js",
    "results.js",
    "sweep.js",
];

/// The routes of the page, for any router state.
pub fn routes<S: Clone + Send + Sync + 'static>() -> Router<S> {
    Router::new()
        .route("/", get(index))
        .route("/new", get(index))
        .route("/sweeps/{id}", get(index))
        .route("/points/{hash}", get(index))
        .route("/assets/{name}", get(asset))
}

async fn index(headers: HeaderMap) -> Response {
    file("index.html", &headers).unwrap_or_else(|e| e.into_response())
}

async fn asset(Path(name): Path<String>, headers: HeaderMap) -> Response {
    file(&name, &headers).unwrap_or_else(|e| e.into_response())
}

/// The file, or 304 when the browser's copy (`If-None-Match`) is this one.
fn file(name: &str, request: &HeaderMap) -> Result<Response, ApiError> {
    let (_, bytes) = ASSETS
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| ApiError::new(StatusCode::NOT_FOUND, Some("path"), "no such file"))?;
    let digest = Sha256::digest(bytes);
    let etag = format!(
        "\"{}\"",
        digest[..8]
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<String>()
    );
    let fresh = request
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|tags| tags.split(',').any(|t| t.trim() == etag));
    let mime = match name.rsplit_once('.').map(|(_, ext)| ext) {
        Some("html") => "text/html; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("js") => "text/javascript; charset=utf-8",
        Some("svg") => "image/svg+xml",
        _ => "application/octet-stream",
    };
    let headers = [
        (header::CONTENT_TYPE, HeaderValue::from_static(mime)),
        // The files change with the binary only: the browser revalidates, and an unchanged
        // file costs a 304 without a body.
        (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
        (
            header::ETAG,
            HeaderValue::from_str(&etag).unwrap_or(HeaderValue::from_static("\"\"")),
        ),
    ];
    if fresh {
        return Ok((StatusCode::NOT_MODIFIED, headers).into_response());
    }
    Ok((headers, *bytes).into_response())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_of_web_is_embedded() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/web");
        let mut on_disk: Vec<String> = std::fs::read_dir(dir)
            .expect("web/")
            .filter_map(|e| e.ok())
            .filter(|e| e.path().is_file())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n != "README.md")
            .collect();
        on_disk.sort();
        let mut embedded: Vec<String> = ASSETS.iter().map(|(n, _)| n.to_string()).collect();
        embedded.sort();
        assert_eq!(on_disk, embedded);
    }
}
