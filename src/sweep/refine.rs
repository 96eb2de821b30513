//! Threshold refinement: where along one varied parameter an output crosses a target (the thrust
//! margin over a weight crosses zero), closed in on by added points instead of a finer grid.
//!
//! Pure and stateless: the plan is recomputed from the sweep's points each time, grid points in
//! their order and refined points as stored. Each bracket between neighbouring grid points whose
//! objective changes sign is replayed from its start: the Illinois step proposes a value, the
//! stored point at that value (if any) answers it, and the first proposal without a point is the
//! one to add. The same points therefore always give the same plan, so a restart or two workers
//! planning at once add the same designs, and a point is never added twice (designs are unique
//! per sweep by hash).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::SweepError;

/// The output name whose target is a weight: mean thrust minus `weight_g`, in gf.
pub const MARGIN_OUTPUT: &str = "margin_gf";

/// A refinement as submitted (`"refine"` of a sweep request).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Refine {
    /// The varied parameter along which the threshold is sought.
    pub parameter: String,
    /// `margin_gf` (mean thrust minus `weight_g`), or a stored output compared with `target`.
    pub output: String,
    /// The weight to lift, g; required with `margin_gf`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight_g: Option<f64>,
    /// The output's target value; required with any output but `margin_gf`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<f64>,
    /// Width below which a bracket is closed, in the parameter's unit.
    pub tolerance: f64,
    /// The most points refinement adds to the sweep in all.
    pub max_points: usize,
}

impl Refine {
    /// Checks the refinement against its sweep: `varied` are the sweep's numeric varied
    /// parameters, `outputs` the stored outputs, `room` the points the sweep limit leaves.
    pub fn validate(
        &self,
        varied: &[&str],
        outputs: &[&str],
        room: usize,
    ) -> Result<(), SweepError> {
        if !varied.contains(&self.parameter.as_str()) {
            return Err(SweepError::new(
                "refine.parameter",
                format!(
                    "'{}' is not a numeric varied parameter of this sweep (varied: {})",
                    self.parameter,
                    varied.join(", ")
                ),
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(SweepError::new(
                "refine.tolerance",
                format!("must be a positive number, not {}", self.tolerance),
            ));
        }
        if self.max_points == 0 || self.max_points > room {
            return Err(SweepError::new(
                "refine.max_points",
                format!(
                    "must be 1 to {room} (the sweep limit less the grid's points), not {}",
                    self.max_points
                ),
            ));
        }
        let finite = |v: Option<f64>| v.is_some_and(f64::is_finite);
        if self.output == MARGIN_OUTPUT {
            if !self.weight_g.is_some_and(|w| w.is_finite() && w > 0.0) {
                return Err(SweepError::new(
                    "refine.weight_g",
                    "margin_gf needs the weight in grams, a positive number",
                ));
            }
        } else if !outputs.contains(&self.output.as_str()) {
            return Err(SweepError::new(
                "refine.output",
                format!(
                    "'{}' is not an output: margin_gf or one of {}",
                    self.output,
                    outputs.join(", ")
                ),
            ));
        } else if !finite(self.target) {
            return Err(SweepError::new(
                "refine.target",
                format!("{} needs a finite target value", self.output),
            ));
        }
        Ok(())
    }

    /// The objective whose sign change is sought, from a point's outputs (`output(name)`): the
    /// margin over the weight, or the output less its target.
    pub fn objective(&self, output: impl Fn(&str) -> Option<f64>) -> Option<f64> {
        if self.output == MARGIN_OUTPUT {
            Some(output("mean_thrust_gf")? - self.weight_g?)
        } else {
            Some(output(&self.output)? - self.target?)
        }
    }
}

/// What a sweep's point says of the objective.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Answer {
    /// Queued or running.
    Pending,
    /// Failed or cancelled: no answer will come.
    Missing,
    /// Done, with the objective's value.
    Value(f64),
}

/// A point of the sweep as the planner sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Its varied parameters' values.
    pub params: BTreeMap<String, Value>,
    /// True for a point refinement added, false for a grid point.
    pub refined: bool,
    /// The objective at the point.
    pub answer: Answer,
}

/// A threshold found by refinement.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct RefinedThreshold {
    /// The refined parameter.
    pub parameter: String,
    /// The other varied parameters' values on this line of the sweep.
    #[cfg_attr(feature = "service", schema(value_type = Object))]
    pub at: BTreeMap<String, Value>,
    /// The crossing, interpolated linearly inside the bracket.
    pub value: f64,
    /// The parameter values of the closest points on either side (equal when a point sits on
    /// the crossing).
    pub bracket: [f64; 2],
    /// Narrower than the tolerance (or exact); false while refining or when the budget ran out
    /// or a point failed.
    pub converged: bool,
    /// Points refinement added to this bracket.
    pub points: usize,
    /// `rising`: the objective is positive above `value`.
    #[cfg_attr(feature = "service", schema(value_type = String))]
    pub direction: &'static str,
}

/// What refinement does next.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plan {
    /// The points to add now, as varied parameter values.
    pub add: Vec<BTreeMap<String, Value>>,
    /// Nothing more will be added: every bracket is closed, stuck or out of budget, and no point
    /// it waits for is pending.
    pub finished: bool,
    /// The thresholds as they stand.
    pub thresholds: Vec<RefinedThreshold>,
}

/// One line of the sweep: the other parameters' values, its grid points and its refined points.
struct Line<'a> {
    at: BTreeMap<String, Value>,
    grid: Vec<(f64, Answer)>,
    refined: Vec<(&'a Sample, f64)>,
}

/// The plan for a sweep whose points are `samples` (any order).
pub fn plan(spec: &Refine, samples: &[Sample]) -> Plan {
    let mut budget = spec
        .max_points
        .saturating_sub(samples.iter().filter(|s| s.refined).count());
    // Brackets between answered neighbours are refined at once; the grid's pending points may
    // still show more.
    let grid_pending = samples
        .iter()
        .any(|s| !s.refined && s.answer == Answer::Pending);
    let mut out = Plan {
        finished: !grid_pending,
        ..Plan::default()
    };
    for line in lines(spec, samples) {
        for bracket in brackets(&line) {
            let step = replay(spec, &line, bracket);
            match step.next {
                Next::Add(x) if budget > 0 => {
                    budget -= 1;
                    let mut params = line.at.clone();
                    params.insert(spec.parameter.clone(), Value::from(x));
                    out.add.push(params);
                    out.finished = false;
                }
                Next::Wait => out.finished = false,
                Next::Add(_) | Next::Stop => {}
            }
            out.thresholds.push(step.threshold(spec, &line.at));
        }
    }
    out
}

/// The sweep's points grouped by the other parameters' values, with the refined parameter read
/// as a number (points where it is not one are left out).
fn lines<'a>(spec: &Refine, samples: &'a [Sample]) -> Vec<Line<'a>> {
    let mut by_at: BTreeMap<String, Line<'a>> = BTreeMap::new();
    for s in samples {
        let Some(x) = s.params.get(&spec.parameter).and_then(Value::as_f64) else {
            continue;
        };
        let mut at = s.params.clone();
        at.remove(&spec.parameter);
        let key = Value::Object(at.clone().into_iter().collect()).to_string();
        let line = by_at.entry(key).or_insert_with(|| Line {
            at,
            grid: Vec::new(),
            refined: Vec::new(),
        });
        if s.refined {
            line.refined.push((s, x));
        } else {
            line.grid.push((x, s.answer));
        }
    }
    let mut lines: Vec<Line<'a>> = by_at.into_values().collect();
    for line in &mut lines {
        line.grid.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    lines
}

/// A sign change between neighbouring grid points, or a grid point on the crossing (with the
/// crossing's direction, read off its neighbours).
#[derive(Debug, Clone, Copy)]
enum Bracket {
    Between { a: (f64, f64), b: (f64, f64) },
    Exact { x: f64, rising: bool },
}

/// The line's brackets from its grid, in order. A point without an answer (pending or failed)
/// splits the line, since the neighbours it separates may not be neighbours of a sign change.
fn brackets(line: &Line<'_>) -> Vec<Bracket> {
    let value = |i: usize| match line.grid.get(i) {
        Some(&(_, Answer::Value(f))) => Some(f),
        _ => None,
    };
    let mut out = Vec::new();
    for (i, &(x, _)) in line.grid.iter().enumerate() {
        let Some(f) = value(i) else { continue };
        if f == 0.0 {
            let after = value(i + 1).filter(|g| *g != 0.0);
            let before = i.checked_sub(1).and_then(value).filter(|g| *g != 0.0);
            let rising = after.map(|g| g > 0.0).or(before.map(|g| g < 0.0));
            out.push(Bracket::Exact {
                x,
                rising: rising.unwrap_or(true),
            });
        } else if let Some(g) = value(i + 1).filter(|g| f * g < 0.0) {
            out.push(Bracket::Between {
                a: (x, f),
                b: (line.grid[i + 1].0, g),
            });
        }
    }
    out
}

/// What a bracket needs next.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Next {
    /// A point at this parameter value.
    Add(f64),
    /// The answer of a pending point.
    Wait,
    /// Nothing: closed, a point failed, or the bracket is as narrow as floating point allows.
    Stop,
}

/// A bracket after its replay.
struct Step {
    lo: (f64, f64),
    hi: (f64, f64),
    rising: bool,
    next: Next,
    converged: bool,
    points: usize,
}

impl Step {
    fn threshold(&self, spec: &Refine, at: &BTreeMap<String, Value>) -> RefinedThreshold {
        let ((a, fa), (b, fb)) = (self.lo, self.hi);
        let value = if fa == fb {
            a
        } else {
            a - fa * (b - a) / (fb - fa)
        };
        RefinedThreshold {
            parameter: spec.parameter.clone(),
            at: at.clone(),
            value,
            bracket: [a, b],
            converged: self.converged,
            points: self.points,
            direction: if self.rising { "rising" } else { "falling" },
        }
    }
}

/// The Illinois method on one bracket: its ends with their objective values, the values the
/// secant uses (Illinois halves the one of an end kept twice in a row), and which end the last
/// step kept.
struct Illinois {
    lo: (f64, f64),
    hi: (f64, f64),
    secant_lo: f64,
    secant_hi: f64,
    kept_hi: Option<bool>,
    points: usize,
}

impl Illinois {
    fn new(lo: (f64, f64), hi: (f64, f64)) -> Self {
        Self {
            lo,
            hi,
            secant_lo: lo.1,
            secant_hi: hi.1,
            kept_hi: None,
            points: 0,
        }
    }

    /// The secant estimate inside the bracket, kept at least 0.45 tolerances from either end:
    /// each added point then shrinks the bracket by that much at least, and a point proposed
    /// next to the crossing closes the bracket from the near side in one more step.
    fn propose(&self, tolerance: f64) -> f64 {
        let ((a, fa), (b, fb)) = ((self.lo.0, self.secant_lo), (self.hi.0, self.secant_hi));
        let secant = a - fa * (b - a) / (fb - fa);
        let margin = (0.45 * tolerance).min(0.5 * (b - a));
        // max then min rather than clamp: at the parameter's floating-point resolution the two
        // bounds may cross, which the caller then detects (clamp would panic), and a NaN
        // secant (overflowing values) falls to a bound.
        secant.max(a + margin).min(b - margin)
    }

    /// Takes the answer `f` (non-zero) at `x` inside the bracket.
    fn absorb(&mut self, x: f64, f: f64) {
        self.points += 1;
        if f * self.lo.1 > 0.0 {
            self.lo = (x, f);
            self.secant_lo = f;
            if self.kept_hi == Some(true) {
                self.secant_hi /= 2.0;
            }
            self.kept_hi = Some(true);
        } else {
            self.hi = (x, f);
            self.secant_hi = f;
            if self.kept_hi == Some(false) {
                self.secant_lo /= 2.0;
            }
            self.kept_hi = Some(false);
        }
    }

    fn step(&self, next: Next, converged: bool) -> Step {
        Step {
            lo: self.lo,
            hi: self.hi,
            rising: self.hi.1 > self.lo.1,
            next,
            converged,
            points: self.points,
        }
    }
}

/// Runs the Illinois method on one bracket against the stored refined points, until it closes
/// or needs a point that is not (yet) answered.
fn replay(spec: &Refine, line: &Line<'_>, bracket: Bracket) -> Step {
    let exact = |x: f64, rising: bool, points: usize| Step {
        lo: (x, 0.0),
        hi: (x, 0.0),
        rising,
        next: Next::Stop,
        converged: true,
        points,
    };
    let mut method = match bracket {
        Bracket::Exact { x, rising } => return exact(x, rising, 0),
        Bracket::Between { a, b } => Illinois::new(a, b),
    };
    loop {
        if method.hi.0 - method.lo.0 < spec.tolerance {
            return method.step(Next::Stop, true);
        }
        let x = method.propose(spec.tolerance);
        if !(method.lo.0 < x && x < method.hi.0) {
            // Below the parameter's floating-point resolution: no narrower bracket exists.
            return method.step(Next::Stop, false);
        }
        let answer = line
            .refined
            .iter()
            .find(|(_, v)| *v == x)
            .map(|(s, _)| s.answer);
        match answer {
            None => return method.step(Next::Add(x), false),
            Some(Answer::Pending) => return method.step(Next::Wait, false),
            Some(Answer::Missing) => return method.step(Next::Stop, false),
            Some(Answer::Value(0.0)) => {
                let rising = method.hi.1 > method.lo.1;
                return exact(x, rising, method.points + 1);
            }
            Some(Answer::Value(f)) => method.absorb(x, f),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn spec(tolerance: f64, max_points: usize) -> Refine {
        Refine {
            parameter: "x".into(),
            output: "y".into(),
            weight_g: None,
            target: Some(0.0),
            tolerance,
            max_points,
        }
    }

    fn params(x: f64) -> BTreeMap<String, Value> {
        BTreeMap::from([("x".to_string(), json!(x))])
    }

    /// Runs refinement to its end with `f` answering every added point at once; returns the
    /// thresholds and the number of points it added.
    fn run(spec: &Refine, grid: &[f64], f: impl Fn(f64) -> f64) -> (Vec<RefinedThreshold>, usize) {
        let mut samples: Vec<Sample> = grid
            .iter()
            .map(|&x| Sample {
                params: params(x),
                refined: false,
                answer: Answer::Value(f(x)),
            })
            .collect();
        for _ in 0..1000 {
            let plan = plan(spec, &samples);
            if plan.finished {
                let added = samples.iter().filter(|s| s.refined).count();
                return (plan.thresholds, added);
            }
            assert!(
                !plan.add.is_empty(),
                "not finished, yet nothing to add or wait for"
            );
            for p in plan.add {
                let x = p["x"].as_f64().expect("x");
                samples.push(Sample {
                    params: p,
                    refined: true,
                    answer: Answer::Value(f(x)),
                });
            }
        }
        panic!("refinement did not finish");
    }

    #[test]
    fn a_smooth_root_is_bracketed_to_the_tolerance_in_few_points() {
        // x² − 2 on the grid 0, 1, 2, 3: the root √2 lies in [1, 2].
        let (found, added) = run(&spec(0.01, 40), &[0.0, 1.0, 2.0, 3.0], |x| x * x - 2.0);
        assert_eq!(found.len(), 1);
        let t = &found[0];
        let root = 2f64.sqrt();
        assert!(t.converged && t.bracket[1] - t.bracket[0] < 0.01, "{t:?}");
        assert!(t.bracket[0] <= root && root <= t.bracket[1], "{t:?}");
        assert!((t.value - root).abs() < 0.01, "{t:?}");
        // Bisection from width 1 needs 7 points to reach 0.01; the Illinois steps need fewer.
        assert!(added <= 5, "{added} points");
        assert_eq!(t.direction, "rising");
    }

    #[test]
    fn every_root_of_a_line_is_refined() {
        // cos x on [0, 10] has roots at π/2, 3π/2, 5π/2.
        let grid: Vec<f64> = (0..=10).map(f64::from).collect();
        let (found, _) = run(&spec(1e-3, 100), &grid, f64::cos);
        let roots: Vec<f64> = found.iter().map(|t| t.value).collect();
        assert_eq!(roots.len(), 3, "{found:?}");
        for (k, r) in roots.iter().enumerate() {
            let exact = (2 * k + 1) as f64 * std::f64::consts::FRAC_PI_2;
            assert!((r - exact).abs() < 1e-3, "{r} against {exact}");
        }
        assert_eq!(
            found.iter().map(|t| t.direction).collect::<Vec<_>>(),
            ["falling", "rising", "falling"]
        );
    }

    #[test]
    fn a_root_on_a_grid_point_is_exact_and_adds_nothing() {
        let (found, added) = run(&spec(0.01, 40), &[0.0, 1.0, 2.0, 3.0], |x| x - 2.0);
        assert_eq!(added, 0);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!((found[0].value, found[0].bracket), (2.0, [2.0, 2.0]));
    }

    #[test]
    fn falling_crossings_keep_their_direction_when_hit_exactly() {
        // On a grid point: 2 − x at x = 2.
        let (found, _) = run(&spec(0.01, 40), &[0.0, 1.0, 2.0, 3.0], |x| 2.0 - x);
        assert_eq!((found[0].value, found[0].direction), (2.0, "falling"));
        // On a refined point: the first secant of the line 1.25 − x is its root.
        let (found, added) = run(&spec(0.01, 40), &[0.0, 1.0, 2.0, 3.0], |x| 1.25 - x);
        assert_eq!(added, 1);
        let t = &found[0];
        assert_eq!(
            (t.value, t.bracket, t.direction),
            (1.25, [1.25, 1.25], "falling")
        );
    }

    #[test]
    fn a_tolerance_below_floating_point_resolution_ends_at_the_resolution() {
        let (found, added) = run(&spec(1e-300, 1000), &[1.0, 2.0], |x| x * x - 2.0);
        let t = &found[0];
        assert!(!t.converged && added < 100, "{added} points: {t:?}");
        // The closest doubles around √2, or as good as the objective's rounding allows.
        assert!(t.bracket[1] - t.bracket[0] <= 8.0 * f64::EPSILON, "{t:?}");
    }

    #[test]
    fn pending_grid_points_keep_refinement_open() {
        // 0 and 1 answered, the crossing between 1 and 2 not yet seen: not finished.
        let spec = spec(0.01, 40);
        let sample = |x: f64, answer| Sample {
            params: params(x),
            refined: false,
            answer,
        };
        let mut samples = vec![
            sample(0.0, Answer::Value(-2.0)),
            sample(1.0, Answer::Value(-1.0)),
            sample(2.0, Answer::Pending),
            sample(3.0, Answer::Value(7.0)),
        ];
        let waiting = plan(&spec, &samples);
        assert!(waiting.add.is_empty() && !waiting.finished && waiting.thresholds.is_empty());
        samples[2].answer = Answer::Value(2.0);
        assert_eq!(plan(&spec, &samples).add.len(), 1);
    }

    #[test]
    fn no_sign_change_means_no_threshold_and_no_points() {
        let (found, added) = run(&spec(0.01, 40), &[0.0, 1.0, 2.0], |x| x + 1.0);
        assert!(found.is_empty() && added == 0);
    }

    #[test]
    fn the_budget_bounds_the_points_added() {
        let (found, added) = run(&spec(1e-9, 2), &[0.0, 1.0, 2.0, 3.0], |x| x * x - 2.0);
        assert_eq!(added, 2);
        assert!(!found[0].converged);
        // Still a bracket of the root, narrower than the grid's.
        assert!(found[0].bracket[0] < 2f64.sqrt() && 2f64.sqrt() < found[0].bracket[1]);
        assert!(found[0].bracket[1] - found[0].bracket[0] < 1.0);
    }

    #[test]
    fn the_same_points_give_the_same_plan_and_pending_points_are_waited_for() {
        let spec = spec(0.01, 40);
        let mut samples: Vec<Sample> = [1.0, 2.0]
            .iter()
            .map(|&x| Sample {
                params: params(x),
                refined: false,
                answer: Answer::Value(x * x - 2.0),
            })
            .collect();
        let first = plan(&spec, &samples);
        assert_eq!(first, plan(&spec, &samples));
        assert_eq!(first.add.len(), 1);
        samples.push(Sample {
            params: first.add[0].clone(),
            refined: true,
            answer: Answer::Pending,
        });
        let waiting = plan(&spec, &samples);
        assert!(waiting.add.is_empty() && !waiting.finished);
        samples.last_mut().expect("added").answer = Answer::Missing;
        let stuck = plan(&spec, &samples);
        assert!(stuck.add.is_empty() && stuck.finished && !stuck.thresholds[0].converged);
    }

    #[test]
    fn lines_are_refined_apart() {
        // y = x − c on two lines, c = 1.25 and 2.5.
        let spec = spec(0.01, 40);
        let mut samples = Vec::new();
        for c in [1.25, 2.5] {
            for x in [0.0, 1.0, 2.0, 3.0] {
                let mut p = params(x);
                p.insert("c".into(), json!(c));
                samples.push(Sample {
                    params: p,
                    refined: false,
                    answer: Answer::Value(x - c),
                });
            }
        }
        let plan = plan(&spec, &samples);
        // A line crossing is found by the first secant exactly.
        assert_eq!(plan.add.len(), 2);
        let xs: Vec<f64> = plan
            .add
            .iter()
            .map(|p| p["x"].as_f64().expect("x"))
            .collect();
        assert_eq!(xs, [1.25, 2.5]);
    }

    #[test]
    fn requests_are_checked_field_by_field() {
        let ok = Refine {
            output: "margin_gf".into(),
            weight_g: Some(23.2),
            target: None,
            ..spec(0.01, 40)
        };
        let varied = ["x"];
        let outputs = ["mean_thrust_gf"];
        assert!(ok.validate(&varied, &outputs, 100).is_ok());
        let field = |r: Refine| r.validate(&varied, &outputs, 100).unwrap_err().field;
        assert_eq!(
            field(Refine {
                parameter: "z".into(),
                ..ok.clone()
            }),
            "refine.parameter"
        );
        assert_eq!(
            field(Refine {
                tolerance: 0.0,
                ..ok.clone()
            }),
            "refine.tolerance"
        );
        assert_eq!(
            field(Refine {
                tolerance: f64::NAN,
                ..ok.clone()
            }),
            "refine.tolerance"
        );
        assert_eq!(
            field(Refine {
                max_points: 101,
                ..ok.clone()
            }),
            "refine.max_points"
        );
        assert_eq!(
            field(Refine {
                max_points: 0,
                ..ok.clone()
            }),
            "refine.max_points"
        );
        assert_eq!(
            field(Refine {
                weight_g: None,
                ..ok.clone()
            }),
            "refine.weight_g"
        );
        assert_eq!(
            field(Refine {
                output: "lift".into(),
                ..ok.clone()
            }),
            "refine.output"
        );
        let thrust = Refine {
            output: "mean_thrust_gf".into(),
            ..ok.clone()
        };
        assert_eq!(field(thrust.clone()), "refine.target");
        assert!(Refine {
            target: Some(20.0),
            ..thrust
        }
        .validate(&varied, &outputs, 100)
        .is_ok());
    }
}
