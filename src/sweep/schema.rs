//! The OpenAPI schemas of the request's parts whose rules a derive cannot state: the three forms
//! of a parameter's levels, the base design (a name or an object), and the tags with their
//! bounds. Each is a literal JSON schema, read into utoipa's types.

use serde_json::{json, Value};
use utoipa::openapi::{RefOr, Schema};

use super::{Levels, MAX_TAGS};

/// A literal schema of utoipa's own types: it deserializes by construction.
fn literal(schema: Value) -> Schema {
    serde_json::from_value(schema).unwrap_or_default()
}

/// `tags`: at most [`MAX_TAGS`] strings of 1 to 64 characters.
pub fn tags() -> Schema {
    literal(json!({
        "type": "array",
        "description": "Free labels, for filtering.",
        "maxItems": MAX_TAGS,
        "items": {"type": "string", "minLength": 1, "maxLength": 64}
    }))
}

/// `base`: a design the server offers by name, or design fields over the seed's values.
pub fn base() -> Schema {
    literal(json!({
        "description": "The base design: a name the server offers (GET /api/vehicles), or an object of design fields over the seed's values (default: \"seed\").",
        "oneOf": [
            {"type": "string", "pattern": "^[A-Za-z0-9_-]+$", "maxLength": 200},
            {"type": "object"}
        ]
    }))
}

impl utoipa::PartialSchema for Levels {
    /// The three forms, as the deserializer accepts them.
    fn schema() -> RefOr<Schema> {
        let number = json!({"type": "number"});
        let schema = json!({
            "description": "The values one parameter takes: a list, or a range by count or by step.",
            "oneOf": [
                {
                    "type": "array",
                    "description": "The values themselves: numbers, names (vein_layout) or booleans (rigid_wing).",
                    "minItems": 1,
                    "items": {"oneOf": [{"type": "number"}, {"type": "string"}, {"type": "boolean"}]}
                },
                {
                    "type": "object",
                    "description": "count values evenly from start to stop, both included.",
                    "required": ["start", "stop", "count"],
                    "additionalProperties": false,
                    "properties": {"start": number, "stop": number,
                                   "count": {"type": "integer", "minimum": 1}}
                },
                {
                    "type": "object",
                    "description": "start, start + step, … up to stop; step non-zero, with the sign of stop − start.",
                    "required": ["start", "stop", "step"],
                    "additionalProperties": false,
                    "properties": {"start": number, "stop": number, "step": number}
                }
            ]
        });
        RefOr::T(literal(schema))
    }
}

impl utoipa::ToSchema for Levels {}

#[cfg(test)]
mod tests {
    use super::*;
    use utoipa::PartialSchema;

    /// A literal that utoipa's types could not read would become an empty schema that accepts
    /// anything: each must come back with its rules.
    #[test]
    fn the_literal_schemas_keep_their_rules() {
        let text = |v: Result<String, serde_json::Error>| v.unwrap_or_default();
        assert!(text(serde_json::to_string(&tags())).contains("\"maxItems\":32"));
        assert!(text(serde_json::to_string(&base())).contains("^[A-Za-z0-9_-]+$"));
        let levels = text(serde_json::to_string(&Levels::schema()));
        assert!(
            levels.contains("\"additionalProperties\":false"),
            "{levels}"
        );
    }
}
