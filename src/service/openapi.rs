//! The OpenAPI 3.1 document served at /api/openapi.json. Its paths come from the router itself
//! (`http::api_routes` registers every route with the operation of its handler's
//! `#[utoipa::path]`), so a served route cannot be missing from it; this module adds what no route
//! carries: the title, the version, the tags, the bearer scheme and the `Design` schema
//! (docs/api.md has the same endpoints with curl examples).

use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};

use crate::service::http;

#[derive(OpenApi)]
#[openapi(
    info(
        title = "flapsweep",
        description = "Design-space sweeps of flexible flapping-wing vehicles: submit a sweep, \
                       follow its progress, read results and climb-weight feasibility.",
    ),
    // The design's fields: what `base` (inline), `overrides` and `vary` name.
    components(schemas(crate::vehicle::design::Design)),
    modifiers(&BearerToken, &PackageVersion),
    tags(
        (name = "sweeps", description = "Submitting, following and cancelling sweeps"),
        (name = "results", description = "Results, feasibility and single points"),
        (name = "baselines", description = "Sweeps pinned as baselines, and the drift of a sweep against one"),
        (name = "service", description = "Health, metrics and this document"),
    )
)]
pub(crate) struct ApiDoc;

/// Declares the bearer token that writing endpoints need when the server has one.
struct BearerToken;

impl Modify for BearerToken {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
        );
    }
}

/// The document's version is the crate's.
struct PackageVersion;

impl Modify for PackageVersion {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        openapi.info.version = env!("CARGO_PKG_VERSION").into();
    }
}

/// The document of the routes the server answers.
pub fn document() -> utoipa::openapi::OpenApi {
    http::api_routes(None).into_openapi()
}
