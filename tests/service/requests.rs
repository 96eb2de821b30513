//! Malformed requests: each gets the right 4xx and a JSON error naming the field, and none of them
//! reaches the queue.

use serde_json::{json, Value};

use crate::common::{cheap, databases, frequency_sweep, start};

enum Body {
    Json(Value),
    Raw(&'static str),
    Bytes(usize),
    /// A body with this content type (or none).
    Typed(Option<&'static str>, &'static str),
    /// A JSON body, or none, with these extra headers.
    Headers(Option<Value>, &'static [(&'static str, &'static str)]),
}

struct Case {
    what: &'static str,
    method: &'static str,
    path: String,
    body: Option<Body>,
    status: u16,
    /// The error's field.
    field: &'static str,
    /// A piece of its message.
    message: &'static str,
}

fn sweep_with(change: impl FnOnce(&mut Value)) -> Body {
    let mut v = frequency_sweep("bad", &[10.0]);
    change(&mut v);
    Body::Json(v)
}

fn cases(valid_id: i64) -> Vec<Case> {
    let post = |what, body, status, field, message| Case {
        what,
        method: "POST",
        path: "/api/sweeps".into(),
        body: Some(body),
        status,
        field,
        message,
    };
    let get = |what, path: String, status, field, message| Case {
        what,
        method: "GET",
        path,
        body: None,
        status,
        field,
        message,
    };
    vec![
        post(
            "truncated JSON",
            Body::Raw("{\"name\": \"x\","),
            400,
            "body",
            "EOF",
        ),
        post(
            "not JSON",
            Body::Raw("<sweep/>"),
            400,
            "body",
            "expected value",
        ),
        post("empty body", Body::Raw(""), 400, "body", "empty"),
        post(
            "trailing garbage",
            Body::Raw("{\"name\": \"x\"} x"),
            400,
            "body",
            "trailing",
        ),
        post(
            "an array",
            Body::Json(json!([1, 2])),
            422,
            "body",
            "must be a JSON object",
        ),
        post(
            "no name",
            Body::Json(json!({"vary": {}})),
            422,
            "body",
            "missing field `name`",
        ),
        post(
            "unknown top-level field",
            Body::Json(json!({"name": "x", "colour": 1})),
            422,
            "colour",
            "unknown field `colour`",
        ),
        post(
            "unknown parameter",
            sweep_with(|v| v["vary"] = json!({"wing_colour": [1]})),
            422,
            "vary.wing_colour",
            "not a design field",
        ),
        post(
            "an unknown section model",
            sweep_with(|v| v["vary"] = json!({"section_model": ["thin", "vabs"]})),
            422,
            "vary.section_model[1]",
            "unknown variant `vabs`, expected `thin` or `fe`",
        ),
        post(
            "out-of-range value",
            sweep_with(|v| v["vary"] = json!({"frequency_hz": [12.0, -5.0]})),
            422,
            "vary.frequency_hz[1]",
            "frequency_hz = -5",
        ),
        post(
            "a name in a numeric list",
            sweep_with(|v| v["vary"] = json!({"frequency_hz": [12.0, "fast"]})),
            422,
            "vary.frequency_hz[1]",
            "frequency_hz = \"fast\": must be a value of the field's type",
        ),
        post(
            "non-finite value",
            Body::Raw("{\"name\": \"x\", \"vary\": {\"frequency_hz\": [1e999]}}"),
            400,
            "vary.frequency_hz[0]",
            "number out of range",
        ),
        post(
            "zero count",
            sweep_with(|v| {
                v["vary"] = json!({"frequency_hz": {"start": 9, "stop": 10, "count": 0}})
            }),
            422,
            "vary.frequency_hz.count",
            "at least 1",
        ),
        post(
            "empty list",
            sweep_with(|v| v["vary"] = json!({"frequency_hz": []})),
            422,
            "vary.frequency_hz",
            "empty",
        ),
        post(
            "step the wrong way",
            sweep_with(|v| {
                v["vary"] = json!({"frequency_hz": {"start": 12, "stop": 9, "step": 0.5}})
            }),
            422,
            "vary.frequency_hz.step",
            "does not lead",
        ),
        post(
            "malformed range",
            sweep_with(|v| v["vary"] = json!({"frequency_hz": {"start": "nine"}})),
            422,
            "vary.frequency_hz.start",
            "invalid type: string \"nine\", expected f64",
        ),
        post(
            "too many points",
            sweep_with(
                |v| v["vary"] = json!({"frequency_hz": {"start": 9, "stop": 14, "count": 40}, "aspect_ratio": {"start": 3, "stop": 5, "count": 40}}),
            ),
            422,
            "vary",
            "limit of 1000",
        ),
        post(
            "unknown base",
            sweep_with(|v| v["base"] = json!("nonexistent")),
            422,
            "base",
            "available: seed",
        ),
        post(
            "base outside the configs",
            sweep_with(|v| v["base"] = json!("../../etc/passwd")),
            422,
            "base",
            "not a vehicle config name",
        ),
        post(
            "bad inline base",
            sweep_with(|v| v["base"] = json!({"aspect_ratio": -1.0})),
            422,
            "base.aspect_ratio",
            "aspect_ratio = -1",
        ),
        post(
            "bad override",
            sweep_with(|v| v["overrides"]["steps_per_cycle"] = json!(10)),
            422,
            "overrides.steps_per_cycle",
            "steps_per_cycle = 10",
        ),
        post(
            "unknown design of experiments",
            sweep_with(|v| v["doe"] = json!("random")),
            422,
            "doe",
            "unknown variant `random`",
        ),
        post(
            "hypercube without samples",
            sweep_with(|v| {
                v["doe"] = json!("latin_hypercube");
                v["vary"] = json!({"frequency_hz": {"start": 9, "stop": 12, "count": 2}});
            }),
            422,
            "samples",
            "number of samples",
        ),
        post(
            "blank name",
            sweep_with(|v| v["name"] = json!("  ")),
            422,
            "name",
            "must not be empty",
        ),
        post(
            "empty tag",
            sweep_with(|v| v["tags"] = json!(["ok", ""])),
            422,
            "tags[1]",
            "1 to 64",
        ),
        post(
            "body over the limit",
            Body::Bytes(70_000),
            413,
            "body",
            "length limit",
        ),
        get(
            "sweep id not a number",
            "/api/sweeps/abc".into(),
            400,
            "id",
            "not a sweep id",
        ),
        get(
            "unknown sweep",
            "/api/sweeps/999999".into(),
            404,
            "id",
            "no sweep 999999",
        ),
        get(
            "unknown sweep's results",
            "/api/sweeps/999999/results".into(),
            404,
            "id",
            "no sweep",
        ),
        get(
            "bad status filter",
            "/api/sweeps?status=weird".into(),
            400,
            "status",
            "not one of",
        ),
        get(
            "unknown query parameter",
            format!("/api/sweeps/{valid_id}/results?colour=red"),
            400,
            "colour",
            "unknown query parameter",
        ),
        get(
            "sort by nothing known",
            format!("/api/sweeps/{valid_id}/results?sort=wingspan"),
            400,
            "sort",
            "not a varied parameter",
        ),
        get(
            "malformed filter",
            format!("/api/sweeps/{valid_id}/results?filter=frequency_hz>10"),
            400,
            "filter",
            "NAME:OP:VALUE",
        ),
        get(
            "bad page size",
            format!("/api/sweeps/{valid_id}/results?limit=0"),
            400,
            "limit",
            "1 to 100000",
        ),
        get(
            "unknown format",
            format!("/api/sweeps/{valid_id}/results?format=xml"),
            400,
            "format",
            "json or csv",
        ),
        get(
            "negative weight",
            format!("/api/sweeps/{valid_id}/feasibility?weight_g=-3"),
            400,
            "weight_g",
            "positive",
        ),
        get(
            "weight not a number",
            format!("/api/sweeps/{valid_id}/feasibility?weight_g=NaN"),
            400,
            "weight_g",
            "finite number",
        ),
        get(
            "malformed hash",
            "/api/points/xyz".into(),
            400,
            "hash",
            "64 hex digits",
        ),
        get(
            "unknown hash",
            format!("/api/points/{}", "0".repeat(64)),
            404,
            "hash",
            "no point",
        ),
        get(
            "unknown endpoint",
            "/api/sweep".into(),
            404,
            "path",
            "no such endpoint",
        ),
        post(
            "a NUL in the name",
            sweep_with(|v| v["name"] = json!("hover\u{0}")),
            422,
            "name",
            "control characters",
        ),
        post(
            "huge range",
            sweep_with(|v| {
                v["vary"] =
                    json!({"frequency_hz": {"start": 9, "stop": 10, "count": 10_000_000_000u64}})
            }),
            422,
            "vary",
            "limit of 1000",
        ),
        get(
            "plot of an unknown output",
            format!("/api/sweeps/{valid_id}/plot.svg?y=lift"),
            400,
            "y",
            "not an output",
        ),
        get(
            "plot against an unvaried parameter",
            format!("/api/sweeps/{valid_id}/plot.svg?x=aspect_ratio"),
            400,
            "x",
            "not a numeric varied parameter",
        ),
        post(
            "a body declared as text",
            Body::Typed(Some("text/plain"), "{\"name\": \"x\"}"),
            415,
            "content-type",
            "application/json",
        ),
        post(
            "a form post",
            Body::Typed(Some("application/x-www-form-urlencoded"), "name=x"),
            415,
            "content-type",
            "application/json",
        ),
        post(
            "a body without a content type",
            Body::Typed(None, "{\"name\": \"x\"}"),
            415,
            "content-type",
            "application/json",
        ),
        post(
            "a submission from another origin",
            Body::Headers(
                Some(json!({"name": "x", "vary": {"frequency_hz": [10.0]}})),
                &[("origin", "http://evil.example")],
            ),
            403,
            "origin",
            "only pages of this service",
        ),
        Case {
            what: "a cancel from another origin",
            method: "POST",
            path: format!("/api/sweeps/{valid_id}/cancel"),
            body: Some(Body::Headers(None, &[("origin", "null")])),
            status: 403,
            field: "origin",
            message: "refused",
        },
        Case {
            what: "a delete from another origin",
            method: "DELETE",
            path: format!("/api/sweeps/{valid_id}"),
            body: Some(Body::Headers(None, &[("origin", "http://localhost:3000")])),
            status: 403,
            field: "origin",
            message: "refused",
        },
        Case {
            what: "a rebound host name",
            method: "GET",
            path: "/api/sweeps".into(),
            body: Some(Body::Headers(None, &[("host", "rebound.example:8080")])),
            status: 403,
            field: "host",
            message: "--allowed-hosts",
        },
        post(
            "a range with both count and step",
            sweep_with(|v| {
                v["vary"] =
                    json!({"frequency_hz": {"start": 9, "stop": 10, "count": 3, "step": 0.5}})
            }),
            422,
            "vary.frequency_hz",
            "not both; the accepted forms are a list [v1, v2, …], a range",
        ),
        post(
            "a misspelt range key",
            sweep_with(|v| {
                v["vary"] = json!({"frequency_hz": {"start": 9, "stop": 10, "cout": 3}})
            }),
            422,
            "vary.frequency_hz",
            "unknown key 'cout'; the accepted forms are",
        ),
        post(
            "a negative count",
            sweep_with(|v| {
                v["vary"] = json!({"frequency_hz": {"start": 9, "stop": 10, "count": -3}})
            }),
            422,
            "vary.frequency_hz.count",
            "-3 is negative; a count is a whole number of values, at least 1 (the accepted forms \
             are a list [v1, v2, …], a range",
        ),
        post(
            "too many tags",
            sweep_with(|v| v["tags"] = json!((0..33).map(|i| format!("t{i}")).collect::<Vec<_>>())),
            422,
            "tags",
            "at most 32",
        ),
        post(
            "a seed JavaScript cannot read exactly",
            sweep_with(|v| v["seed"] = json!(9_007_199_254_740_992u64)),
            422,
            "seed",
            "at most 2^53 − 1",
        ),
        post(
            "a point that would run for hours",
            sweep_with(|v| {
                v["overrides"] =
                    json!({"steps_per_cycle": 100_000, "min_cycles": 1000, "max_cycles": 1000})
            }),
            422,
            "overrides.steps_per_cycle",
            "the server's ceiling is 20 times",
        ),
        post(
            "a varied mesh beyond the work ceiling",
            // 200 elements, 2000 steps a cycle, 10 cycles: 44 times the seed point, mostly the
            // mesh.
            sweep_with(|v| {
                v["overrides"]["max_cycles"] = json!(10);
                v["vary"] = json!({"elements": [12, 200], "steps_per_cycle": [2000]});
            }),
            422,
            "vary.elements",
            "ceiling",
        ),
        get(
            "a plot weight below zero",
            format!("/api/sweeps/{valid_id}/plot.svg?weight_g=-1e308"),
            400,
            "weight_g",
            "positive mass",
        ),
        get(
            "a margin map of a one-parameter sweep",
            format!("/api/sweeps/{valid_id}/margin.svg"),
            400,
            "y",
            "two different numeric varied parameters",
        ),
        get(
            "a plot series that is not varied",
            format!("/api/sweeps/{valid_id}/plot.svg?series=rigid_wing"),
            400,
            "series",
            "not a varied parameter",
        ),
        Case {
            what: "wrong method",
            method: "DELETE",
            path: "/api/sweeps".into(),
            body: None,
            status: 405,
            field: "method",
            message: "does not take that method",
        },
    ]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_requests_get_clear_errors() {
    for db in databases("requests").await {
        let server = start(&db.url, |c| {
            c.max_points_per_sweep = 1000;
            c.body_limit_bytes = 65_536;
        })
        .await;
        let valid = server
            .submit(
                &json!({"name": "valid", "overrides": cheap(), "vary": {"frequency_hz": [10.0]}}),
            )
            .await;
        let cases = cases(valid);
        assert!(cases.len() >= 15);
        for case in cases {
            let mut request = match case.method {
                "POST" => server.client.post(server.url(&case.path)),
                "DELETE" => server.client.delete(server.url(&case.path)),
                _ => server.client.get(server.url(&case.path)),
            };
            request = match case.body {
                Some(Body::Json(v)) => request.json(&v),
                Some(Body::Raw(s)) => request.header("content-type", "application/json").body(s),
                Some(Body::Bytes(n)) => request
                    .header("content-type", "application/json")
                    .body(format!("{{\"name\": \"{}\"}}", "x".repeat(n))),
                Some(Body::Typed(content_type, text)) => match content_type {
                    Some(t) => request.header("content-type", t).body(text),
                    None => request.body(text),
                },
                Some(Body::Headers(json, headers)) => {
                    let mut r = match json {
                        Some(v) => request.json(&v),
                        None => request,
                    };
                    for (k, v) in headers {
                        r = r.header(*k, *v);
                    }
                    r
                }
                None => request,
            };
            let r = request.send().await.expect("request");
            let status = r.status().as_u16();
            let body: Value = r.json().await.unwrap_or(Value::Null);
            let what = format!("{} ({}): {body}", case.what, db.name);
            assert_eq!(status, case.status, "{what}");
            assert_eq!(body["error"]["field"], case.field, "{what}");
            let message = body["error"]["message"].as_str().unwrap_or("");
            assert!(
                message.contains(case.message),
                "{what}: wants '{}'",
                case.message
            );
            assert_eq!(body["error"]["status"], case.status, "{what}");
        }
        // Nothing invalid reached the store: only the valid sweep exists, as it was.
        let (_, list) = server.get("/api/sweeps").await;
        assert_eq!(list["sweeps"].as_array().map(Vec::len), Some(1), "{list}");
        assert_ne!(list["sweeps"][0]["status"], "cancelled", "{list}");
        server.stop().await;
    }
}
