//! `flapsweep regress --server URL`: a suite's sweeps submitted to a running service, their
//! progress followed by server-sent events, and their results read back as point outcomes. The
//! points are expanded here as well, so every one the server answers is checked against the
//! design this machine would solve (by hash): a server with other vehicle configs, or another
//! expansion, is an error, never a silent comparison of other designs.

use std::collections::BTreeMap;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use eventsource_stream::Eventsource;
use futures_util::StreamExt;
use serde::Deserialize;
use serde_json::{Map, Value};

use flapsweep::store::compared_output_names;
use flapsweep::sweep::regress::{PointKey, PointOutcome, Suite};
use flapsweep::sweep::{point_hash, MAX_TAGS};

/// Where the suite is sent.
pub struct Server<'a> {
    /// The service's base URL, e.g. `http://127.0.0.1:8080`.
    pub url: &'a str,
    /// The bearer token its writing endpoints need, if it has one.
    pub token: Option<&'a str>,
}

/// What the server answered for the suite: its solver version and every point's outcome, in the
/// order of `points`.
pub struct Answered {
    /// The solver version of the server's workers.
    pub solver_version: String,
    /// The outcomes.
    pub points: Vec<PointOutcome>,
}

#[derive(Deserialize)]
struct Health {
    solver_version: String,
}

#[derive(Deserialize)]
struct Created {
    id: i64,
}

#[derive(Deserialize)]
struct Progress {
    counts: Counts,
}

#[derive(Deserialize)]
struct Counts {
    done: usize,
    failed: usize,
    cancelled: usize,
}

#[derive(Deserialize)]
struct ResultsPage {
    total: usize,
    rows: Vec<ResultRow>,
}

#[derive(Deserialize)]
struct ResultRow {
    hash: String,
    status: String,
    params: BTreeMap<String, Value>,
    outputs: Option<Map<String, Value>>,
    error: Option<String>,
}

/// The most rows one results request may ask for (the API's limit).
const PAGE: usize = 100_000;

/// Submits every sweep of `suite` with the `--set` overrides, follows them to the end and reads
/// their results; `points` is the suite as this machine expands it.
pub fn solve_on_server(
    server: &Server,
    suite: &Suite,
    overrides: &Map<String, Value>,
    points: &[PointOutcome],
) -> Result<Answered> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the HTTP client")?;
    runtime.block_on(solve(server, suite, overrides, points))
}

async fn solve(
    server: &Server<'_>,
    suite: &Suite,
    overrides: &Map<String, Value>,
    points: &[PointOutcome],
) -> Result<Answered> {
    let client = reqwest::Client::builder()
        .connect_timeout(Duration::from_secs(10))
        .build()
        .context("building the HTTP client")?;
    let url = server.url.trim_end_matches('/');
    let health: Health = get_json(&client, &format!("{url}/healthz")).await?;
    let mut ids = Vec::new();
    for sweep in &suite.sweeps {
        let request = request_of(&suite.name, sweep, overrides)?;
        ids.push((
            sweep.name.as_str(),
            submit(&client, server, &request).await?,
        ));
    }
    let total = points.len();
    let mut finished_before = 0;
    let mut answered = BTreeMap::new();
    for (sweep, id) in &ids {
        let of_sweep = points.iter().filter(|p| p.sweep == *sweep).count();
        follow(&client, url, *id, |finished| {
            progress(finished_before + finished.min(of_sweep), total)
        })
        .await?;
        finished_before += of_sweep;
        for row in results(&client, url, *id).await? {
            answered.insert(PointKey::new(sweep, &row.params), row);
        }
    }
    eprintln!();
    let points = points
        .iter()
        .map(|p| outcome_of(p, &answered))
        .collect::<Result<Vec<_>>>()?;
    if answered.len() != points.len() {
        bail!(
            "the server answered {} points where this machine expands the suite to {}: its \
             expansion differs (are its vehicle configs the same?)",
            answered.len(),
            points.len()
        );
    }
    Ok(Answered {
        solver_version: health.solver_version,
        points,
    })
}

/// The request of one sweep: the suite's, labelled, with the `--set` overrides among its fixed
/// fields. A `--set` of a field the sweep varies cannot go to a server (it would change the
/// points' identity there) and is refused.
fn request_of(
    suite: &str,
    sweep: &flapsweep::sweep::SweepRequest,
    overrides: &Map<String, Value>,
) -> Result<Value> {
    let mut request = sweep.clone();
    for (name, value) in overrides {
        if request.vary.contains_key(name) {
            bail!(
                "--set {name}: sweep '{}' varies {name}; with --server a --set may only name \
                 fields the sweeps do not vary",
                sweep.name
            );
        }
        request.overrides.insert(name.clone(), value.clone());
    }
    request.name = format!("regress {suite}: {}", sweep.name);
    if request.tags.len() < MAX_TAGS && !request.tags.iter().any(|t| t == "regression") {
        request.tags.push("regression".into());
    }
    serde_json::to_value(&request).context("serialising a sweep request")
}

async fn submit(client: &reqwest::Client, server: &Server<'_>, request: &Value) -> Result<i64> {
    let url = format!("{}/api/sweeps", server.url.trim_end_matches('/'));
    let mut post = client.post(&url).json(request);
    if let Some(token) = server.token {
        post = post.bearer_auth(token);
    }
    let response = post
        .send()
        .await
        .with_context(|| format!("cannot reach the server at {url}"))?;
    let created: Created = answer(response, &url).await?;
    Ok(created.id)
}

/// Follows a sweep's events until its `end`, reporting the finished points of each `progress`.
async fn follow(
    client: &reqwest::Client,
    url: &str,
    id: i64,
    mut report: impl FnMut(usize),
) -> Result<()> {
    let events_url = format!("{url}/api/sweeps/{id}/events");
    let response = client
        .get(&events_url)
        .send()
        .await
        .with_context(|| format!("cannot reach the server at {events_url}"))?;
    if !response.status().is_success() {
        return answer::<Value>(response, &events_url).await.map(drop);
    }
    let mut events = response.bytes_stream().eventsource();
    while let Some(event) = events.next().await {
        let event = event.with_context(|| format!("reading the events of {events_url}"))?;
        let data: Value = serde_json::from_str(&event.data)
            .with_context(|| format!("an event of {events_url} is not JSON"))?;
        if data.get("status").and_then(Value::as_str) == Some("deleted") {
            bail!("sweep {id} was deleted on the server before it finished");
        }
        let view: Progress = serde_json::from_value(data)
            .with_context(|| format!("an event of {events_url} is not a sweep"))?;
        let c = &view.counts;
        report(c.done + c.failed + c.cancelled);
        if event.event == "end" {
            return Ok(());
        }
    }
    bail!("{events_url} ended before the sweep did (did the server stop?)")
}

async fn results(client: &reqwest::Client, url: &str, id: i64) -> Result<Vec<ResultRow>> {
    let mut rows = Vec::new();
    loop {
        let page_url = format!(
            "{url}/api/sweeps/{id}/results?limit={PAGE}&offset={}",
            rows.len()
        );
        let page: ResultsPage = get_json(client, &page_url).await?;
        let empty = page.rows.is_empty();
        rows.extend(page.rows);
        if empty || rows.len() >= page.total {
            return Ok(rows);
        }
    }
}

/// A point as the server left it, checked to be the design this machine would solve.
fn outcome_of(
    point: &PointOutcome,
    answered: &BTreeMap<PointKey, ResultRow>,
) -> Result<PointOutcome> {
    let key = point.key();
    let Some(row) = answered.get(&key) else {
        bail!(
            "the server has no point of sweep '{}' at {}: its expansion differs",
            point.sweep,
            key.params
        );
    };
    let local = point.design.as_ref().map(point_hash);
    if local.as_deref() != Some(row.hash.as_str()) {
        bail!(
            "the server solved another design for sweep '{}' at {} (are its vehicle configs the \
             same as this machine's?)",
            point.sweep,
            key.params
        );
    }
    let mut outcome = point.clone();
    match (&row.outputs, row.status.as_str()) {
        (Some(outputs), "done") => {
            outcome.outputs = Some(
                compared_output_names()
                    .into_iter()
                    .filter_map(|name| {
                        let v = outputs.get(name)?.as_f64()?;
                        v.is_finite().then(|| (name.to_string(), v))
                    })
                    .collect(),
            );
        }
        (_, status) => {
            outcome.error = Some(row.error.clone().unwrap_or_else(|| status.to_string()));
        }
    }
    Ok(outcome)
}

async fn get_json<T: serde::de::DeserializeOwned>(
    client: &reqwest::Client,
    url: &str,
) -> Result<T> {
    let response = client
        .get(url)
        .send()
        .await
        .with_context(|| format!("cannot reach the server at {url}"))?;
    answer(response, url).await
}

/// A successful answer's JSON, or the server's error message with the status.
async fn answer<T: serde::de::DeserializeOwned>(
    response: reqwest::Response,
    url: &str,
) -> Result<T> {
    let status = response.status();
    let text = response
        .text()
        .await
        .with_context(|| format!("reading the answer of {url}"))?;
    if !status.is_success() {
        let message = serde_json::from_str::<Value>(&text)
            .ok()
            .and_then(|v| {
                let e = v.get("error")?;
                Some(format!(
                    "{}: {}",
                    e.get("field")?.as_str().unwrap_or("-"),
                    e.get("message")?.as_str()?
                ))
            })
            .unwrap_or(text);
        bail!("{url} answered {status}: {message}");
    }
    serde_json::from_str(&text)
        .with_context(|| format!("the answer of {url} is not what was asked"))
}

/// The progress bar on standard error.
pub fn progress(done: usize, total: usize) {
    let filled = 30 * done / total.max(1);
    eprint!(
        "\rregress [{}{}] {done}/{total} points",
        "#".repeat(filled),
        ".".repeat(30 - filled)
    );
}
