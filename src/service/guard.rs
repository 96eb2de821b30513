//! What keeps a page the user happens to visit elsewhere from acting on the service, as one
//! middleware in front of every route: the `Host` must be one the service answers to (DNS
//! rebinding), a write must come from the service's own origin (cross-site request forgery), a
//! write's body must be declared JSON (a cross-site form cannot send that without the browser
//! asking first), and every answer carries headers that forbid other origins' scripts and frames.

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::service::error::ApiError;

/// Scripts, styles, images and connections from the service itself only; no inline scripts, no
/// frames, no plugins.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'self'; \
    style-src 'self'; img-src 'self' data:; connect-src 'self'; font-src 'self'; \
    form-action 'self'; base-uri 'none'; frame-ancestors 'none'";

/// The host names the service answers to: the loopback names and the configured ones.
#[derive(Debug, Clone)]
pub struct Hosts(Arc<[String]>);

impl Hosts {
    /// `localhost`, `127.0.0.1`, `[::1]` and `extra` (lower-cased).
    pub fn new(extra: &[String]) -> Self {
        let names = ["localhost", "127.0.0.1", "[::1]"]
            .into_iter()
            .map(str::to_string)
            .chain(extra.iter().map(|h| h.to_ascii_lowercase()))
            .collect();
        Self(names)
    }

    fn allows(&self, host: &str) -> bool {
        let name = host_name(host).to_ascii_lowercase();
        self.0.contains(&name)
    }
}

/// `host[:port]` without the port (an IPv6 literal keeps its brackets); anything after an IPv6
/// literal's `]` but a port leaves the whole text, which matches no allowed name.
fn host_name(host: &str) -> &str {
    if host.starts_with('[') {
        return match host.find(']') {
            Some(end) if host[end + 1..].is_empty() || host[end + 1..].starts_with(':') => {
                &host[..=end]
            }
            _ => host,
        };
    }
    host.rsplit_once(':').map_or(host, |(name, _)| name)
}

/// The middleware: refuses a foreign `Host` (403, field `host`), a write from another origin
/// (403, field `origin`), a write whose body is not declared JSON (415, field `content-type`);
/// then adds the security headers to whatever the route answers.
pub async fn browser_safety(State(hosts): State<Hosts>, request: Request, next: Next) -> Response {
    // A request in absolute form (or over HTTP/2) carries the host in the URI's authority.
    let authority = request.uri().authority().map(|a| a.as_str().to_string());
    let mut response = match refusal(&hosts, request.method(), request.headers(), authority) {
        Some(error) => error.into_response(),
        None => next.run(request).await,
    };
    let headers = response.headers_mut();
    headers.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CONTENT_SECURITY_POLICY),
    );
    headers.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    headers.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    headers.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    response
}

/// The first rule the request breaks: host, then (for writes) origin, then body type.
fn refusal(
    hosts: &Hosts,
    method: &Method,
    headers: &HeaderMap,
    authority: Option<String>,
) -> Option<ApiError> {
    let host = headers
        .get(header::HOST)
        .and_then(|v| v.to_str().ok())
        .map(str::to_string)
        .or(authority);
    let host = match host.as_deref().filter(|h| hosts.allows(h)) {
        Some(h) => h,
        None => return Some(foreign_host(host.as_deref().unwrap_or(""))),
    };
    if method == Method::GET || method == Method::HEAD || method == Method::OPTIONS {
        return None;
    }
    foreign_origin(headers, host).or_else(|| undeclared_body(headers))
}

fn foreign_host(host: &str) -> ApiError {
    ApiError::new(
        StatusCode::FORBIDDEN,
        Some("host"),
        format!(
            "host '{host}' is not one this service answers to (add it with --allowed-hosts or \
             FLAPSWEEP_ALLOWED_HOSTS)"
        ),
    )
}

/// A write's `Origin`, when sent, must be this service's own: `http(s)://` and the request's host.
fn foreign_origin(headers: &HeaderMap, host: &str) -> Option<ApiError> {
    let origin = headers.get(header::ORIGIN)?;
    let own = origin
        .to_str()
        .ok()
        .and_then(|o| o.split_once("://"))
        .is_some_and(|(scheme, rest)| {
            (scheme == "http" || scheme == "https") && rest.eq_ignore_ascii_case(host)
        });
    (!own).then(|| {
        ApiError::new(
            StatusCode::FORBIDDEN,
            Some("origin"),
            format!(
                "a write from origin '{}' is refused: only pages of this service may write",
                origin.to_str().unwrap_or("?")
            ),
        )
    })
}

/// A write's body must be declared JSON, which a cross-site form cannot do.
fn undeclared_body(headers: &HeaderMap) -> Option<ApiError> {
    (carries_body(headers) && !declares_json(headers)).then(|| {
        ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            Some("content-type"),
            "a request body must be sent as 'Content-Type: application/json'",
        )
    })
}

fn carries_body(headers: &HeaderMap) -> bool {
    let length = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse::<u64>().ok());
    length.is_some_and(|n| n > 0) || headers.contains_key(header::TRANSFER_ENCODING)
}

fn declares_json(headers: &HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|mime| mime.trim().eq_ignore_ascii_case("application/json"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(pairs: &[(&'static str, &'static str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(*k, HeaderValue::from_static(v));
        }
        h
    }

    fn field(hosts: &Hosts, method: Method, pairs: &[(&'static str, &'static str)]) -> String {
        refusal(hosts, &method, &headers(pairs), None)
            .and_then(|e| e.field)
            .unwrap_or_else(|| "accepted".into())
    }

    #[test]
    fn hosts_are_matched_without_their_port() {
        let hosts = Hosts::new(&["Flaps.Lab.Example".into()]);
        for ok in [
            "localhost:8080",
            "127.0.0.1",
            "[::1]:80",
            "flaps.lab.example:443",
        ] {
            assert!(hosts.allows(ok), "{ok}");
        }
        for refused in [
            "evil.example",
            "127.0.0.1.evil.example:8080",
            "localhost.",
            "",
        ] {
            assert!(!hosts.allows(refused), "{refused}");
        }
    }

    #[test]
    fn writes_need_the_own_origin_and_a_json_body() {
        let hosts = Hosts::new(&[]);
        let host = ("host", "127.0.0.1:8080");
        let json = ("content-type", "application/json; charset=utf-8");
        let body = ("content-length", "12");
        assert_eq!(
            field(&hosts, Method::GET, &[("host", "rebound.example")]),
            "host"
        );
        assert_eq!(field(&hosts, Method::GET, &[]), "host");
        // Absolute form: the URI's authority stands for the Host header.
        let h2 = refusal(
            &hosts,
            &Method::GET,
            &HeaderMap::new(),
            Some("127.0.0.1:8080".into()),
        );
        assert!(h2.is_none());
        assert_eq!(field(&hosts, Method::POST, &[host, json, body]), "accepted");
        assert_eq!(
            field(
                &hosts,
                Method::POST,
                &[host, json, body, ("origin", "http://127.0.0.1:8080")]
            ),
            "accepted"
        );
        for other in ["http://evil.example", "null", "http://127.0.0.1:9999"] {
            let origin = ("origin", other);
            assert_eq!(
                field(&hosts, Method::POST, &[host, json, body, origin]),
                "origin"
            );
            assert_eq!(field(&hosts, Method::DELETE, &[host, origin]), "origin");
        }
        let form = ("content-type", "application/x-www-form-urlencoded");
        assert_eq!(
            field(&hosts, Method::POST, &[host, form, body]),
            "content-type"
        );
        assert_eq!(field(&hosts, Method::POST, &[host, body]), "content-type");
        // Body-less writes (cancel, delete) need no content type.
        assert_eq!(
            field(&hosts, Method::POST, &[host, ("content-length", "0")]),
            "accepted"
        );
        assert_eq!(field(&hosts, Method::DELETE, &[host]), "accepted");
    }
}
