//! The OpenAPI 3.1 document served at /api/openapi.json (docs/api.md has the same endpoints with
//! curl examples). A test checks that every route of the router appears in it.

/// The document itself, kept as JSON next to this file.
pub const DOCUMENT: &str = include_str!("openapi.json");
