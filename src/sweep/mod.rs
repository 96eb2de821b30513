//! Sweeps, independent of how they are run or stored: the request (a base design, the parameters to
//! vary and a design of experiments), its expansion into validated design points, the canonical
//! hash that identifies a point's result, feasibility against a vehicle weight, and design
//! regressions (`regress`: suites, baselines and the drift between them). Pure: no I/O, no clock;
//! the service and the command line resolve the base design, pick seeds and run the points.

pub mod feasibility;
mod levels;
pub mod refine;
pub mod regress;
#[cfg(feature = "service")]
mod schema;

pub use levels::Levels;

use std::collections::{BTreeMap, BTreeSet};

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use sha2::{Digest, Sha256};
use thiserror::Error;

use crate::vehicle::design::Design;
use crate::vehicle::VehicleError;

/// The version results are cached under, with the point hash. Bump `SOLVER_REVISION` whenever a
/// change alters what a design computes, so stale results are not reused.
pub const SOLVER_REVISION: &str = "2026-12-17.interpolated-mid-stroke";

/// The largest seed: every JSON client (JavaScript's numbers are doubles) reads it exactly.
pub const MAX_SEED: u64 = (1 << 53) - 1;

/// The most tags a sweep carries.
pub const MAX_TAGS: usize = 32;

/// `CARGO_PKG_VERSION+SOLVER_REVISION`.
pub fn solver_version() -> String {
    format!("{}+{}", env!("CARGO_PKG_VERSION"), SOLVER_REVISION)
}

/// A problem with a sweep request, naming the field (a JSON path such as `vary.frequency_hz.count`).
#[derive(Debug, Clone, Error, PartialEq)]
#[error("{field}: {message}")]
pub struct SweepError {
    /// JSON path of the offending field, e.g. `vary.frequency_hz.count`.
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl SweepError {
    /// An error at `field` with `message`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }

    fn from_design(field: &str, e: VehicleError) -> Self {
        match e {
            VehicleError::Field { field: ref f, .. } => {
                Self::new(format!("{field}.{f}"), e.to_string())
            }
            VehicleError::UnknownField(name) => Self::new(
                format!("{field}.{name}"),
                format!("'{name}' is not a design field"),
            ),
            other => Self::new(field, other.to_string()),
        }
    }
}

/// The base design: a vehicle config by name (configs/vehicles/NAME.toml) or an inline design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(untagged)]
pub enum BaseDesign {
    /// A file name in configs/vehicles without `.toml`, e.g. `"seed"`.
    Named(String),
    /// Design fields over the seed's values.
    #[cfg_attr(feature = "service", schema(value_type = Object))]
    Inline(Box<Map<String, Value>>),
}

impl Default for BaseDesign {
    fn default() -> Self {
        BaseDesign::Named("seed".into())
    }
}

/// How the levels are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Doe {
    /// Every combination of every parameter's levels.
    #[default]
    FullFactorial,
    /// The base design, then each parameter through its levels with the others at the base.
    OneAtATime,
    /// `samples` points, one per stratum of every parameter's [start, stop] range (seeded).
    LatinHypercube,
}

/// A sweep as submitted (`POST /api/sweeps`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct SweepRequest {
    /// Sweep name; must not be blank.
    #[cfg_attr(feature = "service", schema(min_length = 1, max_length = 200))]
    pub name: String,
    /// The base design (default: the seed).
    #[serde(default)]
    #[cfg_attr(feature = "service", schema(schema_with = schema::base))]
    pub base: BaseDesign,
    /// Design fields set on the base before varying.
    #[serde(default)]
    #[cfg_attr(feature = "service", schema(value_type = Object))]
    pub overrides: Map<String, Value>,
    /// The parameters to vary, by design field name, with their levels.
    #[serde(default)]
    pub vary: BTreeMap<String, Levels>,
    /// How the levels are combined (default: full factorial).
    #[serde(default)]
    pub doe: Doe,
    /// Number of Latin-hypercube samples.
    #[cfg_attr(feature = "service", schema(minimum = 1))]
    pub samples: Option<usize>,
    /// Latin-hypercube seed, at most 2^53 − 1 so that every JSON client reads it exactly; the
    /// service picks and stores one when absent.
    #[cfg_attr(
        feature = "service",
        schema(minimum = 0, maximum = 9_007_199_254_740_991_u64)
    )]
    pub seed: Option<u64>,
    /// Free labels: at most [`MAX_TAGS`], each 1 to 64 characters of plain text.
    #[serde(default)]
    #[cfg_attr(feature = "service", schema(schema_with = schema::tags))]
    pub tags: Vec<String>,
    /// Higher runs first.
    #[serde(default)]
    pub priority: i64,
    /// Threshold refinement along one varied parameter (full factorial only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refine: Option<refine::Refine>,
    /// Start each point from the periodic state of the nearest solved point of the sweep instead
    /// of from rest (a warm start); its results are cached apart from cold ones.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub warm_start: bool,
}

/// One design point of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The varied parameters' values at this point.
    pub params: BTreeMap<String, Value>,
    /// The validated design.
    pub design: Design,
    /// [`point_hash`] of the design.
    pub hash: String,
}

/// The levels of `field` as JSON values, checked for emptiness and finiteness, and counted before
/// they are made so a huge range is refused instead of allocated.
fn levels_of(field: &str, levels: &Levels, max_points: usize) -> Result<Vec<Value>, SweepError> {
    let path = format!("vary.{field}");
    let finite = |name: &str, v: f64| {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(SweepError::new(format!("{path}.{name}"), "must be finite"))
        }
    };
    let values: Vec<Value> = match levels {
        Levels::List(list) => {
            if list.len() > max_points {
                return Err(too_many(max_points, &format!("{path} alone")));
            }
            list.clone()
        }
        Levels::Count { start, stop, count } => {
            let (a, b) = (finite("start", *start)?, finite("stop", *stop)?);
            if *count > max_points {
                return Err(too_many(max_points, &format!("{path} alone")));
            }
            match count {
                0 => {
                    return Err(SweepError::new(
                        format!("{path}.count"),
                        "must be at least 1",
                    ))
                }
                1 => vec![integral_as_integer(a.into())],
                n => (0..*n)
                    .map(|i| {
                        let t = i as f64 / (n - 1) as f64;
                        // Exact end points: a + (b − a)·1 can miss b by an ulp.
                        let v = if i == n - 1 { b } else { a + (b - a) * t };
                        integral_as_integer(v.into())
                    })
                    .collect(),
            }
        }
        Levels::Step { start, stop, step } => {
            let (a, b, h) = (
                finite("start", *start)?,
                finite("stop", *stop)?,
                finite("step", *step)?,
            );
            if h == 0.0 || (b - a) * h < 0.0 {
                return Err(SweepError::new(
                    format!("{path}.step"),
                    format!("{h} does not lead from {a} to {b}"),
                ));
            }
            let steps = ((b - a) / h + 1e-9).floor();
            if steps >= max_points as f64 {
                return Err(too_many(max_points, &format!("{path} alone")));
            }
            let n = steps as usize + 1;
            (0..n)
                .map(|i| integral_as_integer((a + h * i as f64).into()))
                .collect()
        }
    };
    if values.is_empty() {
        return Err(SweepError::new(path, "the list of values is empty"));
    }
    Ok(values)
}

/// A level computed from a range that is a whole number becomes a JSON integer, so ranges work for
/// integer fields (`elements`, `aero_stations`) too; float fields read it back unchanged. Listed
/// values stay as written.
fn integral_as_integer(v: Value) -> Value {
    match v.as_f64() {
        Some(x) if v.is_f64() && x.fract() == 0.0 && x.abs() < 9.0e15 => Value::from(x as i64),
        _ => v,
    }
}

/// The canonical text of a design: JSON with keys sorted at every level, the name left out (it
/// does not change what is computed), numbers in serde_json's shortest round-trip form.
pub fn canonical_design(design: &Design) -> String {
    fn write(v: &Value, out: &mut String) {
        match v {
            Value::Object(map) => {
                out.push('{');
                let keys: BTreeSet<&String> = map.keys().collect();
                for (i, k) in keys.into_iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    out.push_str(&Value::String(k.clone()).to_string());
                    out.push(':');
                    write(&map[k], out);
                }
                out.push('}');
            }
            Value::Array(items) => {
                out.push('[');
                for (i, item) in items.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    write(item, out);
                }
                out.push(']');
            }
            other => out.push_str(&other.to_string()),
        }
    }
    let mut value = serde_json::to_value(design).unwrap_or(Value::Null);
    if let Some(map) = value.as_object_mut() {
        map.remove("name");
    }
    let mut out = String::new();
    write(&value, &mut out);
    out
}

/// SHA-256 (hex) of the canonical design: with the solver version, the key of a cached result.
pub fn point_hash(design: &Design) -> String {
    hex_digest(&canonical_design(design))
}

/// The hash of a point of `request`: [`point_hash`] for a cold start; for a warm-start sweep the
/// hash of the design marked as warm-started, so that a warm result is never taken for a cold one
/// (and a cold sweep's results stay reproducible bit for bit).
pub fn request_point_hash(request: &SweepRequest, design: &Design) -> String {
    if request.warm_start {
        hex_digest(&format!("{}|warm_start", canonical_design(design)))
    } else {
        point_hash(design)
    }
}

fn hex_digest(text: &str) -> String {
    let digest = Sha256::digest(text.as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Expands a request on its resolved base design into at most `max_points` validated points.
/// Points with identical designs are kept once. `seed` is the Latin-hypercube seed to use.
pub fn expand(
    request: &SweepRequest,
    base: &Design,
    seed: u64,
    max_points: usize,
) -> Result<Vec<Point>, SweepError> {
    if request.name.trim().is_empty() {
        return Err(SweepError::new("name", "must not be empty"));
    }
    let base = base
        .with_overrides(&request.overrides)
        .map_err(|e| SweepError::from_design("overrides", e))?;
    let base_value = serde_json::to_value(&base).unwrap_or(Value::Null);
    for name in request.vary.keys() {
        if base_value.get(name).is_none() {
            return Err(SweepError::new(
                format!("vary.{name}"),
                format!("'{name}' is not a design field"),
            ));
        }
    }
    let combos: Vec<BTreeMap<String, Value>> = match request.doe {
        Doe::FullFactorial => {
            let mut levels = Vec::new();
            let mut count: usize = 1;
            for (name, l) in &request.vary {
                let values = levels_of(name, l, max_points)?;
                count = count.saturating_mul(values.len());
                if count > max_points {
                    return Err(too_many(max_points, "the full factorial"));
                }
                levels.push((name.clone(), values));
            }
            let mut combos = vec![BTreeMap::new()];
            for (name, values) in &levels {
                combos = combos
                    .into_iter()
                    .flat_map(|c| {
                        values.iter().map(move |v| {
                            let mut c = c.clone();
                            c.insert(name.clone(), v.clone());
                            c
                        })
                    })
                    .collect();
            }
            combos
        }
        Doe::OneAtATime => {
            // Every point names every varied parameter (the base's value where it is not the
            // one varied), so results and feasibility lines see the base point on each axis.
            let at_base: BTreeMap<String, Value> = request
                .vary
                .keys()
                .map(|name| (name.clone(), base_value[name].clone()))
                .collect();
            let mut combos = vec![at_base.clone()];
            for (name, l) in &request.vary {
                for v in levels_of(name, l, max_points)? {
                    let mut c = at_base.clone();
                    c.insert(name.clone(), v);
                    combos.push(c);
                    if combos.len() > max_points {
                        return Err(too_many(max_points, "one-at-a-time"));
                    }
                }
            }
            combos
        }
        Doe::LatinHypercube => latin_hypercube(request, seed, max_points)?,
    };
    let mut seen = BTreeSet::new();
    let mut points = Vec::with_capacity(combos.len());
    for params in combos {
        let overrides: Map<String, Value> = params.clone().into_iter().collect();
        let design = base.with_overrides(&overrides).map_err(|e| {
            let at = Value::Object(overrides.clone());
            let e = SweepError::from_design("vary", e);
            SweepError::new(
                listed_at(request, &params, e.field),
                format!("{} (at {at})", e.message),
            )
        })?;
        let hash = request_point_hash(request, &design);
        if seen.insert(hash.clone()) {
            points.push(Point {
                params,
                design,
                hash,
            });
        }
    }
    Ok(points)
}

/// The point of `request` at `params`, built from the resolved `base` as expansion builds its
/// points: a point that refinement adds.
pub fn point_at(
    request: &SweepRequest,
    base: &Design,
    params: BTreeMap<String, Value>,
) -> Result<Point, SweepError> {
    let overrides: Map<String, Value> = params.clone().into_iter().collect();
    let design = base
        .with_overrides(&request.overrides)
        .and_then(|b| b.with_overrides(&overrides))
        .map_err(|e| SweepError::from_design("refine", e))?;
    let hash = request_point_hash(request, &design);
    Ok(Point {
        params,
        design,
        hash,
    })
}

/// Checks a request's refinement against its expanded grid `points`: a full factorial, a
/// parameter varied over numbers that takes values between its levels, a known output
/// (`outputs`), and a budget within `max_points` with the grid.
pub fn check_refine(
    request: &SweepRequest,
    base: &Design,
    points: &[Point],
    max_points: usize,
    outputs: &[&str],
) -> Result<(), SweepError> {
    let Some(spec) = &request.refine else {
        return Ok(());
    };
    if request.doe != Doe::FullFactorial {
        return Err(SweepError::new(
            "refine",
            "refinement needs a full-factorial sweep (doe is not full_factorial)",
        ));
    }
    let numeric: Vec<&str> = request
        .vary
        .keys()
        .filter(|name| {
            points
                .iter()
                .all(|p| p.params.get(*name).is_some_and(Value::is_number))
        })
        .map(String::as_str)
        .collect();
    spec.validate(&numeric, outputs, max_points.saturating_sub(points.len()))?;
    // A value between two levels must make a design: not so for whole-number fields.
    let mut levels: Vec<f64> = points
        .iter()
        .filter_map(|p| p.params.get(&spec.parameter).and_then(Value::as_f64))
        .collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    if let (Some(point), [a, b, ..]) = (points.first(), levels.as_slice()) {
        let mut params = point.params.clone();
        params.insert(spec.parameter.clone(), Value::from(0.5 * (a + b)));
        point_at(request, base, params).map_err(|e| {
            SweepError::new(
                "refine.parameter",
                format!(
                    "'{}' cannot take values between its levels: {}",
                    spec.parameter, e.message
                ),
            )
        })?;
    }
    Ok(())
}

/// `vary.NAME[i]` when the field at fault is a listed parameter (its value is the list's i-th),
/// so that a client can point at the value; else `field` as it is.
fn listed_at(request: &SweepRequest, params: &BTreeMap<String, Value>, field: String) -> String {
    let Some(name) = field.strip_prefix("vary.") else {
        return field;
    };
    let index = match (request.vary.get(name), params.get(name)) {
        (Some(Levels::List(list)), Some(v)) => list.iter().position(|x| x == v),
        _ => None,
    };
    match index {
        Some(i) => format!("{field}[{i}]"),
        None => field,
    }
}

fn too_many(max_points: usize, what: &str) -> SweepError {
    SweepError::new(
        "vary",
        format!("{what} has more than the limit of {max_points} points"),
    )
}

/// Latin hypercube on the parameters' [start, stop] ranges: each range cut into `samples` equal
/// strata, one sample per stratum, strata matched across parameters by seeded permutations.
/// ChaCha8 keeps a stored seed reproducing the same points on every platform and version.
fn latin_hypercube(
    request: &SweepRequest,
    seed: u64,
    max_points: usize,
) -> Result<Vec<BTreeMap<String, Value>>, SweepError> {
    let samples = request
        .samples
        .ok_or_else(|| SweepError::new("samples", "latin_hypercube needs the number of samples"))?;
    if samples == 0 {
        return Err(SweepError::new("samples", "must be at least 1"));
    }
    if samples > max_points {
        return Err(too_many(max_points, "the Latin hypercube"));
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut columns = Vec::new();
    for (name, l) in &request.vary {
        let (lo, hi) = match l {
            Levels::Count { start, stop, .. } | Levels::Step { start, stop, .. } => (*start, *stop),
            Levels::List(_) => {
                return Err(SweepError::new(
                    format!("vary.{name}"),
                    "latin_hypercube needs a {start, stop, count} or {start, stop, step} range",
                ))
            }
        };
        if !lo.is_finite() || !hi.is_finite() {
            return Err(SweepError::new(format!("vary.{name}"), "must be finite"));
        }
        let mut strata: Vec<usize> = (0..samples).collect();
        strata.shuffle(&mut rng);
        let column: Vec<f64> = strata
            .into_iter()
            .map(|k| {
                let u: f64 = rng.random();
                lo + (hi - lo) * (k as f64 + u) / samples as f64
            })
            .collect();
        columns.push((name.clone(), column));
    }
    Ok((0..samples)
        .map(|i| {
            columns
                .iter()
                .map(|(name, c)| (name.clone(), Value::from(c[i])))
                .collect()
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(json: Value) -> SweepRequest {
        serde_json::from_value(json).expect("request")
    }

    /// Full factorial: ∏ levels points, in order, `count` ranges hitting both end points exactly.
    #[test]
    fn full_factorial_has_the_product_of_levels() {
        let r = request(serde_json::json!({
            "name": "t",
            "vary": {
                "frequency_hz": {"start": 9, "stop": 13.5, "count": 12},
                "control_roll_deg": [0, 3, 6],
            }
        }));
        let points = expand(&r, &Design::default(), 0, 1000).unwrap();
        assert_eq!(points.len(), 36);
        let f: BTreeSet<String> = points
            .iter()
            .map(|p| p.params["frequency_hz"].to_string())
            .collect();
        assert_eq!(f.len(), 12);
        assert!(f.contains("9") && f.contains("13.5"), "{f:?}");
        assert_eq!(points[1].design.frequency_hz, 9.0 + 4.5 / 11.0);
    }

    /// `{start, stop, step}` includes the stop when the step divides the range (0.5 Hz steps over
    /// 12.5–15.5 Hz: 7 points, the climb sweep of the paper).
    #[test]
    fn step_ranges_include_the_stop() {
        let values = levels_of(
            "f",
            &Levels::Step {
                start: 12.5,
                stop: 15.5,
                step: 0.5,
            },
            1000,
        )
        .unwrap();
        assert_eq!(values.len(), 7);
        assert_eq!(values[6], Value::from(15.5));
        // Whole numbers become integers, so integer fields can be ranged too.
        let elements = levels_of(
            "elements",
            &Levels::Step {
                start: 4.0,
                stop: 12.0,
                step: 4.0,
            },
            1000,
        )
        .unwrap();
        assert_eq!(
            elements,
            vec![Value::from(4), Value::from(8), Value::from(12)]
        );
        for bad in [
            Levels::Step {
                start: 1.0,
                stop: 2.0,
                step: 0.0,
            },
            Levels::Step {
                start: 2.0,
                stop: 1.0,
                step: 0.5,
            },
            Levels::Count {
                start: 1.0,
                stop: 2.0,
                count: 0,
            },
            Levels::List(vec![]),
        ] {
            assert!(levels_of("f", &bad, 1000).is_err(), "{bad:?}");
        }
    }

    /// One-at-a-time: the base plus each level of each parameter alone; a level equal to the base
    /// value is the base point again and is kept once.
    #[test]
    fn one_at_a_time_varies_one_parameter() {
        let r = request(serde_json::json!({
            "name": "t", "doe": "one_at_a_time",
            "vary": {"frequency_hz": [10.6, 12.0], "aspect_ratio": [3.5, 5.0]}
        }));
        let points = expand(&r, &Design::default(), 0, 100).unwrap();
        assert_eq!(points.len(), 4);
        let base = Design::default();
        for p in &points {
            assert_eq!(p.params.len(), 2);
            // At most one parameter differs from the base.
            let off = (p.design.frequency_hz != base.frequency_hz) as usize
                + (p.design.aspect_ratio != base.aspect_ratio) as usize;
            assert!(off <= 1, "{:?}", p.params);
        }
    }

    /// Latin hypercube: exactly one sample per stratum of every parameter, and the same seed gives
    /// the same points.
    #[test]
    fn latin_hypercube_fills_every_stratum_once() {
        let r = request(serde_json::json!({
            "name": "t", "doe": "latin_hypercube", "samples": 10, "seed": 7,
            "vary": {"frequency_hz": {"start": 9, "stop": 14, "count": 2},
                     "aspect_ratio": {"start": 3, "stop": 5, "step": 1}}
        }));
        let points = expand(&r, &Design::default(), 7, 100).unwrap();
        assert_eq!(points.len(), 10);
        for (name, lo, hi) in [("frequency_hz", 9.0, 14.0), ("aspect_ratio", 3.0, 5.0)] {
            let mut strata: Vec<usize> = points
                .iter()
                .map(|p| {
                    let v = p.params[name].as_f64().unwrap();
                    ((v - lo) / (hi - lo) * 10.0).floor() as usize
                })
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..10).collect::<Vec<_>>(), "{name}");
        }
        let again = expand(&r, &Design::default(), 7, 100).unwrap();
        assert_eq!(points, again);
        let other = expand(&r, &Design::default(), 8, 100).unwrap();
        assert_ne!(points, other);
    }

    /// The hash ignores the name and key order and changes with any design value.
    #[test]
    fn point_hash_is_canonical() {
        let a = Design::default();
        let mut b = a.clone();
        b.name = "other".into();
        assert_eq!(point_hash(&a), point_hash(&b));
        let text = serde_json::to_string(&a).unwrap();
        let round: Design = serde_json::from_str(&text).unwrap();
        assert_eq!(point_hash(&a), point_hash(&round));
        b.frequency_hz = f64::from_bits(a.frequency_hz.to_bits() + 1);
        assert_ne!(point_hash(&a), point_hash(&b));
        assert_eq!(point_hash(&a).len(), 64);
    }

    /// Errors name the field: unknown parameters, out-of-range values, limits.
    #[test]
    fn errors_name_the_field() {
        let cases = [
            (
                serde_json::json!({"name": "t", "vary": {"wing_colour": [1]}}),
                "vary.wing_colour",
            ),
            (
                serde_json::json!({"name": "t", "vary": {"frequency_hz": [10.0, -1.0]}}),
                "vary.frequency_hz[1]",
            ),
            (
                serde_json::json!({"name": "t", "vary": {"frequency_hz": [10.0, "x"]}}),
                "vary.frequency_hz[1]",
            ),
            (
                serde_json::json!({"name": "t", "vary": {"frequency_hz": {"start": -2, "stop": 1, "count": 2}}}),
                "vary.frequency_hz",
            ),
            (
                serde_json::json!({"name": "t", "overrides": {"elements": "many"}}),
                "overrides.elements",
            ),
            (
                serde_json::json!({"name": "t", "overrides": {"aspect_ratio": 0}}),
                "overrides.aspect_ratio",
            ),
            (
                serde_json::json!({"name": "t", "vary": {"frequency_hz": {"start": 1, "stop": 20, "count": 50},
                                             "aspect_ratio": {"start": 3, "stop": 5, "count": 50}}}),
                "vary",
            ),
            (serde_json::json!({"name": " "}), "name"),
            (
                serde_json::json!({"name": "t", "vary": {"frequency_hz": {"start": 9, "stop": 10, "count": 10_000_000_000u64}}}),
                "vary",
            ),
            (
                serde_json::json!({"name": "t", "vary": {"frequency_hz": {"start": 0, "stop": 1, "step": 1e-12}}}),
                "vary",
            ),
            (
                serde_json::json!({"name": "t", "doe": "latin_hypercube", "vary": {"frequency_hz": [9]}}),
                "samples",
            ),
        ];
        for (json, field) in cases {
            let r = request(json.clone());
            let e = expand(&r, &Design::default(), 0, 1000).expect_err(&json.to_string());
            assert_eq!(e.field, field, "{json}: {e}");
        }
    }
}
