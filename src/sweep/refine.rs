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
    let mut out = Plan {
        finished: true,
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

/// A sign change between neighbouring grid points, or a grid point on the crossing.
#[derive(Debug, Clone, Copy)]
enum Bracket {
    Between { a: (f64, f64), b: (f64, f64) },
    Exact(f64),
}

/// The line's brackets from its grid, in order. A point not yet answered splits the line, since
/// the neighbours it separates may not be neighbours of a sign change; its brackets appear once
/// it is done.
fn brackets(line: &Line<'_>) -> Vec<Bracket> {
    let mut out = Vec::new();
    for (i, &(x, answer)) in line.grid.iter().enumerate() {
        let Answer::Value(f) = answer else { continue };
        if f == 0.0 {
            out.push(Bracket::Exact(x));
            continue;
        }
        if let Some(&(y, Answer::Value(g))) = line.grid.get(i + 1) {
            if f * g < 0.0 {
                out.push(Bracket::Between {
                    a: (x, f),
                    b: (y, g),
                });
            }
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
    /// Nothing: closed, or a point failed.
    Stop,
}

/// A bracket after its replay.
struct Step {
    lo: (f64, f64),
    hi: (f64, f64),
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
            direction: if fb > fa || (fa == fb && fa <= 0.0) {
                "rising"
            } else {
                "falling"
            },
        }
    }
}

/// Runs the Illinois method on one bracket against the stored refined points, until it closes
/// or needs a point that is not (yet) answered.
fn replay(spec: &Refine, line: &Line<'_>, bracket: Bracket) -> Step {
    let (mut lo, mut hi) = match bracket {
        Bracket::Exact(x) => {
            return Step {
                lo: (x, 0.0),
                hi: (x, 0.0),
                next: Next::Stop,
                converged: true,
                points: 0,
            }
        }
        Bracket::Between { a, b } => (a, b),
    };
    // The objective values the secant uses: Illinois halves the one kept twice in a row.
    let (mut f_lo, mut f_hi) = (lo.1, hi.1);
    let mut kept: Option<bool> = None; // Some(true): `hi` was kept by the last step.
    let mut points = 0;
    loop {
        if hi.0 - lo.0 < spec.tolerance {
            return Step {
                lo,
                hi,
                next: Next::Stop,
                converged: true,
                points,
            };
        }
        let x = propose(lo.0, f_lo, hi.0, f_hi, spec.tolerance);
        let answer = line
            .refined
            .iter()
            .find(|(_, v)| *v == x)
            .map(|(s, _)| s.answer);
        let fx = match answer {
            None => Some(Next::Add(x)),
            Some(Answer::Pending) => Some(Next::Wait),
            Some(Answer::Missing) => Some(Next::Stop),
            Some(Answer::Value(f)) => {
                points += 1;
                if f == 0.0 {
                    return Step {
                        lo: (x, 0.0),
                        hi: (x, 0.0),
                        next: Next::Stop,
                        converged: true,
                        points,
                    };
                }
                if f * lo.1 > 0.0 {
                    lo = (x, f);
                    f_lo = f;
                    if kept == Some(true) {
                        f_hi /= 2.0;
                    }
                    kept = Some(true);
                } else {
                    hi = (x, f);
                    f_hi = f;
                    if kept == Some(false) {
                        f_lo /= 2.0;
                    }
                    kept = Some(false);
                }
                None
            }
        };
        if let Some(next) = fx {
            return Step {
                lo,
                hi,
                next,
                converged: false,
                points,
            };
        }
    }
}

/// The secant (regula falsi) estimate inside [a, b], kept at least 0.45 tolerances from either
/// end: each added point then shrinks the bracket by that much at least, and a point proposed
/// next to the crossing closes the bracket from the near side in one more step.
fn propose(a: f64, fa: f64, b: f64, fb: f64, tolerance: f64) -> f64 {
    let secant = a - fa * (b - a) / (fb - fa);
    let margin = (0.45 * tolerance).min(0.5 * (b - a));
    let x = if secant.is_finite() {
        secant
    } else {
        0.5 * (a + b)
    };
    x.clamp(a + margin, b - margin)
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
