//! Design regressions without I/O: a suite (sweeps in the `POST /api/sweeps` schema and
//! tolerances per output), a baseline (every point's design and outputs as they were), and the
//! drift between a baseline and a run now.
//!
//! A point is known by its sweep's name and its varied parameters' values, never by its hash:
//! the hash covers the solver version and every design field, so it changes with exactly what a
//! regression is meant to detect. An output drifts when |now − base| > abs + rel·|base|; a point
//! that fails now but had outputs, or that is on one side only, drifts too.

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};
use serde_json::Value;
use thiserror::Error;

use crate::sweep::SweepRequest;
use crate::vehicle::design::Design;

/// Why a suite or a baseline cannot be used.
#[derive(Debug, Error, PartialEq)]
pub enum RegressError {
    /// The suite's TOML does not parse or breaks a rule; the message names the key.
    #[error("suite: {0}")]
    Suite(String),
    /// The baseline's JSON does not parse or breaks a rule; the message names the key.
    #[error("baseline: {0}")]
    Baseline(String),
}

/// An output's tolerance: |now − base| ≤ abs + rel·|base|.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// The absolute part, in the output's unit.
    pub abs: f64,
    /// The relative part.
    pub rel: f64,
}

impl Tolerance {
    /// The allowed difference from `base`.
    pub fn allowed(&self, base: f64) -> f64 {
        self.abs + self.rel * base.abs()
    }
}

/// Tolerances as a suite or a pinned baseline states them: a default, and any outputs of their
/// own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    /// The tolerance of every output not named in `outputs`.
    pub default: Tolerance,
    /// Tolerances of particular outputs, by name.
    #[serde(default)]
    pub outputs: BTreeMap<String, Tolerance>,
}

impl Default for Tolerances {
    /// The repository's suites' default: far below a physical effect, far above round-off.
    fn default() -> Self {
        Self {
            default: Tolerance {
                abs: 1e-9,
                rel: 1e-6,
            },
            outputs: BTreeMap::new(),
        }
    }
}

impl Tolerances {
    /// The tolerance of each of `outputs`, after checking that every named output is one of them
    /// and every tolerance is finite and non-negative; an error names the key (`default`,
    /// `outputs.NAME`).
    pub fn resolve(&self, outputs: &[&str]) -> Result<BTreeMap<String, Tolerance>, String> {
        let check = |key: String, t: &Tolerance| {
            if t.abs.is_finite() && t.rel.is_finite() && t.abs >= 0.0 && t.rel >= 0.0 {
                Ok(())
            } else {
                Err(format!("{key}: abs and rel must be finite and at least 0"))
            }
        };
        check("default".into(), &self.default)?;
        for (name, t) in &self.outputs {
            if !outputs.contains(&name.as_str()) {
                return Err(format!(
                    "outputs.{name}: not an output (one of {})",
                    outputs.join(", ")
                ));
            }
            check(format!("outputs.{name}"), t)?;
        }
        Ok(outputs
            .iter()
            .map(|&o| {
                let t = self.outputs.get(o).copied().unwrap_or(self.default);
                (o.to_string(), t)
            })
            .collect())
    }
}

/// The suite file as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteFile {
    name: String,
    tolerances: Tolerances,
    sweeps: Vec<SweepRequest>,
}

/// A regression suite: its name, its sweeps, and the tolerance of every compared output.
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    /// The suite's name; its baseline carries it.
    pub name: String,
    /// The sweeps, each named uniquely within the suite.
    pub sweeps: Vec<SweepRequest>,
    /// The tolerance of each compared output, by name.
    pub tolerances: BTreeMap<String, Tolerance>,
}

impl Suite {
    /// Parses a suite from TOML and checks it against the outputs a run can compare: every
    /// tolerance names one of them and is finite and non-negative, sweeps have distinct names,
    /// and a Latin hypercube carries its seed (the points would differ from run to run without).
    pub fn from_toml(text: &str, outputs: &[&str]) -> Result<Self, RegressError> {
        let file: SuiteFile =
            toml::from_str(text).map_err(|e| RegressError::Suite(e.to_string()))?;
        if file.name.trim().is_empty() {
            return Err(RegressError::Suite("name: must not be empty".into()));
        }
        if file.sweeps.is_empty() {
            return Err(RegressError::Suite("sweeps: at least one is needed".into()));
        }
        let mut names = BTreeSet::new();
        for (i, s) in file.sweeps.iter().enumerate() {
            if !names.insert(s.name.as_str()) {
                return Err(RegressError::Suite(format!(
                    "sweeps[{i}].name: '{}' is used twice",
                    s.name
                )));
            }
            if s.doe == crate::sweep::Doe::LatinHypercube && s.seed.is_none() {
                return Err(RegressError::Suite(format!(
                    "sweeps[{i}].seed: a Latin hypercube in a suite needs its seed"
                )));
            }
        }
        let tolerances = file
            .tolerances
            .resolve(outputs)
            .map_err(|m| RegressError::Suite(format!("tolerances.{m}")))?;
        Ok(Self {
            name: file.name,
            sweeps: file.sweeps,
            tolerances,
        })
    }
}

/// What identifies a point across runs: its sweep's name and its varied parameters' values.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct PointKey {
    /// The sweep's name in the suite.
    pub sweep: String,
    /// The varied parameters' values as canonical JSON (keys sorted).
    pub params: String,
}

impl PointKey {
    /// The key of a point of `sweep` with `params`. Numbers are keyed by their value, so `12`
    /// and `12.0` (as a JavaScript client writes back what it read) are the same point.
    pub fn new(sweep: &str, params: &BTreeMap<String, Value>) -> Self {
        let params: serde_json::Map<String, Value> = params
            .iter()
            .map(|(k, v)| (k.clone(), by_value(v)))
            .collect();
        Self {
            sweep: sweep.to_string(),
            params: Value::Object(params).to_string(),
        }
    }
}

/// `value` with every number as a float, at any depth (a vein layout is an object of lists).
fn by_value(value: &Value) -> Value {
    match value {
        Value::Number(n) => n.as_f64().map_or(Value::Null, Value::from),
        Value::Array(items) => Value::Array(items.iter().map(by_value).collect()),
        Value::Object(fields) => Value::Object(
            fields
                .iter()
                .map(|(k, v)| (k.clone(), by_value(v)))
                .collect(),
        ),
        other => other.clone(),
    }
}

/// One point as a run left it: what it was, and its outputs or its error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointOutcome {
    /// The sweep's name in the suite.
    pub sweep: String,
    /// The varied parameters' values.
    pub params: BTreeMap<String, Value>,
    /// The design solved; a baseline file always holds it, a service's comparison needs only
    /// the point's identity and outputs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<Design>,
    /// Every compared output, by name, when the point was solved.
    pub outputs: Option<BTreeMap<String, f64>>,
    /// Why it failed, when it did.
    pub error: Option<String>,
}

impl PointOutcome {
    /// The point's identity.
    pub fn key(&self) -> PointKey {
        PointKey::new(&self.sweep, &self.params)
    }
}

/// A suite's stored results: where and when they were made, and every point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// The suite's name.
    pub suite: String,
    /// The solver version that made it.
    pub solver_version: String,
    /// The git commit it was made at, or "unknown".
    pub commit: String,
    /// When it was made, UTC, RFC 3339.
    pub created: String,
    /// Every point, in the suite's order.
    pub points: Vec<PointOutcome>,
}

impl Baseline {
    /// Parses a baseline and checks that it is `suite`'s and holds each point once.
    pub fn from_json(text: &str, suite: &str) -> Result<Self, RegressError> {
        let baseline: Baseline =
            serde_json::from_str(text).map_err(|e| RegressError::Baseline(e.to_string()))?;
        if baseline.suite != suite {
            return Err(RegressError::Baseline(format!(
                "suite: it is the baseline of '{}', not of '{suite}'",
                baseline.suite
            )));
        }
        let mut seen = BTreeSet::new();
        for (i, p) in baseline.points.iter().enumerate() {
            if p.design.is_none() {
                return Err(RegressError::Baseline(format!(
                    "points[{i}].design: missing; a baseline holds every point's design"
                )));
            }
            if !seen.insert(p.key()) {
                return Err(RegressError::Baseline(format!(
                    "points[{i}]: sweep '{}' at {} appears twice",
                    p.sweep,
                    p.key().params
                )));
            }
        }
        Ok(baseline)
    }
}

/// How a compared item stands.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Verdict {
    /// Within its tolerance.
    Within,
    /// Beyond its tolerance.
    Drifted,
    /// Solved in the baseline, failed now (or the other way round).
    Failed {
        /// The error, now or then.
        error: String,
    },
    /// In the baseline, not in this run.
    Missing,
    /// In this run, not in the baseline.
    New,
}

/// One row of the comparison: a point's output, or a point as a whole when it has no outputs
/// on one side (`output` is then None).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The sweep's name in the suite.
    pub sweep: String,
    /// The varied parameters' values.
    pub params: BTreeMap<String, Value>,
    /// The output compared; None for a row about the whole point.
    pub output: Option<String>,
    /// The baseline's value.
    pub base: Option<f64>,
    /// The value now.
    pub now: Option<f64>,
    /// The allowed difference, abs + rel·|base|.
    pub allowed: Option<f64>,
    /// How it stands.
    pub verdict: Verdict,
}

impl Row {
    /// Whether this row is drift.
    pub fn drifted(&self) -> bool {
        self.verdict != Verdict::Within
    }

    /// now − base, when both exist.
    pub fn difference(&self) -> Option<f64> {
        Some(self.now? - self.base?)
    }
}

/// Every row of a comparison of `now` with `baseline`, in the baseline's order, the points only
/// this run has last. Outputs a tolerance names are compared, each on both sides.
pub fn compare(
    baseline: &[PointOutcome],
    now: &[PointOutcome],
    tolerances: &BTreeMap<String, Tolerance>,
) -> Vec<Row> {
    let current: BTreeMap<PointKey, &PointOutcome> = now.iter().map(|p| (p.key(), p)).collect();
    let mut rows = Vec::new();
    let mut matched = BTreeSet::new();
    let whole = |p: &PointOutcome, verdict: Verdict| Row {
        sweep: p.sweep.clone(),
        params: p.params.clone(),
        output: None,
        base: None,
        now: None,
        allowed: None,
        verdict,
    };
    for b in baseline {
        let key = b.key();
        let Some(n) = current.get(&key) else {
            rows.push(whole(b, Verdict::Missing));
            continue;
        };
        matched.insert(key);
        match (&b.outputs, &n.outputs) {
            (Some(base), Some(now)) => rows.extend(output_rows(b, base, now, tolerances)),
            (Some(_), None) => rows.push(whole(
                b,
                Verdict::Failed {
                    error: n.error.clone().unwrap_or_else(|| "no outputs".into()),
                },
            )),
            (None, Some(_)) => rows.push(whole(
                b,
                Verdict::Failed {
                    error: format!(
                        "failed in the baseline: {}",
                        b.error.as_deref().unwrap_or("no outputs")
                    ),
                },
            )),
            (None, None) => {}
        }
    }
    for n in now {
        if !matched.contains(&n.key()) {
            rows.push(whole(n, Verdict::New));
        }
    }
    rows
}

/// The rows of one point solved on both sides, an output per row.
fn output_rows(
    point: &PointOutcome,
    base: &BTreeMap<String, f64>,
    now: &BTreeMap<String, f64>,
    tolerances: &BTreeMap<String, Tolerance>,
) -> Vec<Row> {
    tolerances
        .iter()
        .map(|(name, tolerance)| {
            let (b, n) = (base.get(name).copied(), now.get(name).copied());
            let allowed = b.map(|b| tolerance.allowed(b));
            let within = match (b, n, allowed) {
                (Some(b), Some(n), Some(a)) => (n - b).abs() <= a,
                // Both without a value (an output a solve does not give): nothing to compare.
                (None, None, _) => true,
                _ => false,
            };
            Row {
                sweep: point.sweep.clone(),
                params: point.params.clone(),
                output: Some(name.clone()),
                base: b,
                now: n,
                allowed,
                verdict: if within {
                    Verdict::Within
                } else {
                    Verdict::Drifted
                },
            }
        })
        .collect()
}

/// A point's varied values as `name=value, …`.
pub fn describe(params: &BTreeMap<String, Value>) -> String {
    params
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Lines of (x, y) points, each with its legend label.
pub type Series = Vec<(String, Vec<(f64, f64)>)>;

/// A plot of `output` against the varied `parameter`: the baseline as lines, one per combination
/// of the other varied values (so a two-parameter sweep does not zigzag), sorted along x, and the
/// run now as dots over them. Points without a numeric value of either are left out.
pub fn baseline_and_now(
    base: &[PointOutcome],
    now: &[PointOutcome],
    parameter: &str,
    output: &str,
) -> (Series, Vec<(f64, f64)>) {
    let point = |p: &PointOutcome| -> Option<(f64, f64)> {
        let x = p.params.get(parameter)?.as_f64()?;
        Some((x, *p.outputs.as_ref()?.get(output)?))
    };
    let mut groups: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for p in base {
        if let Some(xy) = point(p) {
            let mut others = p.params.clone();
            others.remove(parameter);
            let label = if others.is_empty() {
                "baseline".to_string()
            } else {
                format!("baseline, {}", describe(&others))
            };
            groups.entry(label).or_default().push(xy);
        }
    }
    let lines = groups
        .into_iter()
        .map(|(label, mut xy)| {
            xy.sort_by(|a, b| a.0.total_cmp(&b.0));
            (label, xy)
        })
        .collect();
    (lines, now.iter().filter_map(point).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const OUTPUTS: [&str; 2] = ["mean_thrust_gf", "power_mw"];

    fn suite_text(extra: &str) -> String {
        format!(
            r#"name = "quick"
[tolerances]
default = {{ abs = 0.0, rel = 1e-6 }}
{extra}
[[sweeps]]
name = "hover"
vary = {{ frequency_hz = [10, 12] }}
"#
        )
    }

    fn point(f: f64, thrust: Option<f64>) -> PointOutcome {
        PointOutcome {
            sweep: "hover".into(),
            params: [("frequency_hz".to_string(), Value::from(f))].into(),
            design: Some(Design::default()),
            outputs: thrust.map(|t| {
                [
                    ("mean_thrust_gf".to_string(), t),
                    ("power_mw".to_string(), 1000.0),
                ]
                .into()
            }),
            error: thrust.is_none().then(|| "diverged".to_string()),
        }
    }

    /// The tolerance bound abs + rel·|base| worked by hand: 0.01 + 0.001·|−20| = 0.03; a suite's
    /// outputs take the default unless they name their own.
    #[test]
    fn tolerances_take_the_default_unless_named() {
        let t = Tolerance {
            abs: 0.01,
            rel: 1e-3,
        };
        assert!((t.allowed(-20.0) - 0.03).abs() < 1e-15);
        let suite = Suite::from_toml(
            &suite_text("[tolerances.outputs]\npower_mw = { abs = 5.0, rel = 0.0 }"),
            &OUTPUTS,
        )
        .expect("suite");
        assert_eq!(suite.tolerances["power_mw"].abs, 5.0);
        assert_eq!(suite.tolerances["mean_thrust_gf"].rel, 1e-6);
    }

    /// Bad suites are refused naming the key: an unknown output, a negative tolerance, a sweep
    /// name used twice, a Latin hypercube without its seed, an unknown key.
    #[test]
    fn bad_suites_name_the_key() {
        let cases = [
            (
                suite_text("[tolerances.outputs]\nthrust = { abs = 1.0, rel = 0.0 }"),
                "suite: tolerances.outputs.thrust: not an output",
            ),
            (
                suite_text("[tolerances.outputs]\npower_mw = { abs = -1.0, rel = 0.0 }"),
                "suite: tolerances.outputs.power_mw: abs and rel",
            ),
            (
                suite_text("") + "[[sweeps]]\nname = \"hover\"\n",
                "suite: sweeps[1].name: 'hover' is used twice",
            ),
            (
                suite_text("")
                    + "[[sweeps]]\nname = \"lhs\"\ndoe = \"latin_hypercube\"\nsamples = 4\n",
                "suite: sweeps[1].seed",
            ),
            (suite_text("colour = 1"), "suite: TOML parse error"),
        ];
        for (text, expected) in cases {
            let e = Suite::from_toml(&text, &OUTPUTS).expect_err(expected);
            assert!(e.to_string().starts_with(expected), "{e}");
        }
    }

    /// Within, drifted, failed, missing and new, each from hand-made outcomes: 12.5 against 12.5
    /// is within; 12.5 against 12.6 is beyond 1e-6 relative; a point failing now, one in the
    /// baseline alone and one in this run alone are drift of the whole point.
    #[test]
    fn comparison_finds_every_kind_of_drift() {
        let suite = Suite::from_toml(&suite_text(""), &OUTPUTS).expect("suite");
        let same = compare(
            &[point(10.0, Some(12.5))],
            &[point(10.0, Some(12.5))],
            &suite.tolerances,
        );
        assert!(same.iter().all(|r| !r.drifted()), "{same:?}");
        assert_eq!(same.len(), 2);
        let rows = compare(
            &[
                point(10.0, Some(12.5)),
                point(12.0, Some(18.0)),
                point(14.0, Some(24.0)),
            ],
            &[
                point(10.0, Some(12.6)),
                point(12.0, None),
                point(13.0, Some(20.0)),
            ],
            &suite.tolerances,
        );
        let drifted: Vec<(String, Option<String>, &Verdict)> = rows
            .iter()
            .filter(|r| r.drifted())
            .map(|r| {
                (
                    r.params["frequency_hz"].to_string(),
                    r.output.clone(),
                    &r.verdict,
                )
            })
            .collect();
        assert_eq!(
            drifted,
            vec![
                (
                    "10.0".into(),
                    Some("mean_thrust_gf".into()),
                    &Verdict::Drifted
                ),
                (
                    "12.0".into(),
                    None,
                    &Verdict::Failed {
                        error: "diverged".into()
                    }
                ),
                ("14.0".into(), None, &Verdict::Missing),
                ("13.0".into(), None, &Verdict::New),
            ]
        );
        let thrust = &rows[0];
        assert!((thrust.difference().unwrap() - 0.1).abs() < 1e-12);
    }

    /// The plot's data by hand: two baseline points of one line come back sorted along x, and a
    /// point that failed now has no dot.
    #[test]
    fn plots_draw_the_baseline_as_sorted_lines_and_now_as_dots() {
        let (lines, dots) = baseline_and_now(
            &[point(12.0, Some(18.0)), point(10.0, Some(12.5))],
            &[point(10.0, Some(12.6)), point(12.0, None)],
            "frequency_hz",
            "mean_thrust_gf",
        );
        assert_eq!(
            lines,
            vec![("baseline".to_string(), vec![(10.0, 12.5), (12.0, 18.0)])]
        );
        assert_eq!(dots, vec![(10.0, 12.6)]);
    }

    /// A point is the same whether its values were written 12 or 12.0, at any depth; 12 and 12.5
    /// are not.
    #[test]
    fn numbers_are_keyed_by_their_value() {
        let key = |text: &str| {
            let params: BTreeMap<String, Value> = serde_json::from_str(text).expect("json");
            PointKey::new("s", &params)
        };
        assert_eq!(
            key(r#"{"f": 12, "v": {"veins": [{"a": 1}]}}"#),
            key(r#"{"f": 12.0, "v": {"veins": [{"a": 1.0}]}}"#)
        );
        assert_ne!(key(r#"{"f": 12}"#), key(r#"{"f": 12.5}"#));
    }

    /// A baseline of another suite, and one that holds a point twice, are refused.
    #[test]
    fn baselines_must_be_the_suites_and_hold_each_point_once() {
        let baseline = Baseline {
            suite: "quick".into(),
            solver_version: "v".into(),
            commit: "c".into(),
            created: "2026-12-17T00:00:00Z".into(),
            points: vec![point(10.0, Some(12.5))],
        };
        let text = serde_json::to_string(&baseline).expect("json");
        assert_eq!(Baseline::from_json(&text, "quick"), Ok(baseline.clone()));
        let e = Baseline::from_json(&text, "nightly").expect_err("other suite");
        assert!(e.to_string().contains("'quick', not of 'nightly'"), "{e}");
        let mut twice = baseline;
        twice.points.push(twice.points[0].clone());
        let text = serde_json::to_string(&twice).expect("json");
        assert!(Baseline::from_json(&text, "quick")
            .expect_err("twice")
            .to_string()
            .contains("appears twice"));
    }
}
