//! What the plot endpoints draw, computed from a sweep's (already selected) points without HTTP
//! or SVG: an output against a varied parameter with a line per value of a second, the thrust
//! margin over two varied parameters with its zero line (the feasibility boundary), the three
//! control moments against a control input, and a point's stored histories. `plot` draws them.

use std::collections::{BTreeMap, BTreeSet};

use serde_json::Value;

use crate::plot::{Cell, Segment};
use crate::service::results::{field_value, ResultsError};
use crate::store::{PointRecord, OUTPUT_FIELDS};

/// Labelled (x, y) lines of a chart.
pub type Series = Vec<(String, Vec<(f64, f64)>)>;

/// A chart of one output against one varied parameter, ready to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// The varied parameter on the horizontal axis.
    pub x: String,
    /// The output on the vertical axis.
    pub y: String,
    /// One line per value of the series parameter (or per combination of the other varied
    /// parameters), sorted by x, then the weight.
    pub series: Series,
    /// Every finished point, as markers: the grid's as `points`, those threshold refinement
    /// added as `refined points`.
    pub markers: Series,
}

/// The chart of output `y` (default `mean_thrust_gf`) against the varied numeric parameter `x`
/// (default the first): one line per value of the varied parameter `series` when given, else
/// per combination of the other varied parameters; `weight_g` as a horizontal line.
pub fn chart(
    sweep_id: i64,
    points: &[PointRecord],
    x: Option<&str>,
    y: Option<&str>,
    series: Option<&str>,
    weight_g: Option<f64>,
) -> Result<Chart, ResultsError> {
    let x = plot_parameter(points, x, "x")?;
    let y = output(y.unwrap_or("mean_thrust_gf"))?;
    if let Some(s) = series {
        varied(points, s, "series")?;
        if s == x {
            return Err(ResultsError::SeriesIsX(x));
        }
    }
    let grouped = lines(points, &x, |p| p.result.as_ref()?.output(y), series);
    // A line per series value zig-zags when a third parameter varies along it.
    let zigzag = series.is_some()
        && grouped
            .values()
            .any(|pts| pts.windows(2).any(|w| w[0].0 == w[1].0));
    if zigzag {
        return Err(ResultsError::Ambiguous {
            x,
            y: series.unwrap_or_default().to_string(),
        });
    }
    let mut lines: Series = grouped
        .into_iter()
        .map(|(label, pts)| {
            (
                if label == NO_OTHERS {
                    y.to_string()
                } else {
                    label
                },
                pts,
            )
        })
        .collect();
    if lines.is_empty() {
        return Err(ResultsError::NothingFinished(sweep_id));
    }
    let marked = |refined: bool| -> Vec<(f64, f64)> {
        points
            .iter()
            .filter(|p| p.refined == refined)
            .filter_map(|p| Some((field_value(p, &x)?, p.result.as_ref()?.output(y)?)))
            .collect()
    };
    let mut markers = vec![("points".to_string(), marked(false))];
    let refined = marked(true);
    if !refined.is_empty() {
        markers.push(("refined points".to_string(), refined));
    }
    if let Some(w) = weight_g {
        lines.push(weight_line(&lines, w));
    }
    Ok(Chart {
        x,
        y: y.to_string(),
        series: lines,
        markers,
    })
}

/// The three mean control moments against the varied parameter `x` (default the first control
/// input the sweep varies, else its first numeric parameter), a line per moment and per
/// combination of the other varied parameters.
pub fn moments(
    sweep_id: i64,
    points: &[PointRecord],
    x: Option<&str>,
) -> Result<Chart, ResultsError> {
    let numeric = numeric_parameters(points);
    let control = CONTROL_INPUTS
        .iter()
        .find(|c| numeric.contains(**c))
        .map(|c| c.to_string());
    let x = plot_parameter(points, x.or(control.as_deref()), "x")?;
    let mut series = Series::new();
    for (moment, field) in [
        ("roll", "mean_roll_nmm"),
        ("pitch", "mean_pitch_nmm"),
        ("yaw", "mean_yaw_nmm"),
    ] {
        for (label, pts) in lines(points, &x, |p| p.result.as_ref()?.output(field), None) {
            let label = if label == NO_OTHERS {
                moment.to_string()
            } else {
                format!("{moment}: {label}")
            };
            series.push((label, pts));
        }
    }
    if series.is_empty() {
        return Err(ResultsError::NothingFinished(sweep_id));
    }
    let markers = vec![(
        "points".to_string(),
        series.iter().flat_map(|(_, p)| p.iter().copied()).collect(),
    )];
    Ok(Chart {
        x,
        y: "mean moment (N·mm)".into(),
        series,
        markers,
    })
}

/// The design fields that steer the vehicle, in the order the moments chart prefers them.
const CONTROL_INPUTS: [&str; 4] = [
    "control_roll_deg",
    "control_pitch_deg",
    "control_yaw_deg",
    "control_rod_radius_mm",
];

/// The thrust margin over two varied parameters on their grid, for drawing as a map.
#[derive(Debug, Clone, PartialEq)]
pub struct MarginMap {
    /// The parameter across.
    pub x: String,
    /// The parameter up.
    pub y: String,
    /// The weight the margin is taken against, g.
    pub weight_g: f64,
    /// One rectangle per finished point, reaching half way to its neighbours:
    /// `((x0, y0), (x1, y1), margin_gf)`.
    pub cells: Vec<Cell>,
    /// The zero-margin line, as segments interpolated linearly inside the grid's squares.
    pub boundary: Vec<Segment>,
    /// The finished points.
    pub points: Vec<(f64, f64)>,
}

/// The map of mean thrust − `weight_g` over the varied numeric parameters `x` and `y` (default
/// the first two). Two points at the same (x, y) differ in a third parameter: the request must
/// filter it to one value.
pub fn margin_map(
    sweep_id: i64,
    points: &[PointRecord],
    x: Option<&str>,
    y: Option<&str>,
    weight_g: f64,
) -> Result<MarginMap, ResultsError> {
    let numeric = numeric_parameters(points);
    let x = plot_parameter(points, x, "x")?;
    let default_y = numeric.iter().find(|p| **p != x).cloned();
    let y = match y {
        Some(y) => plot_parameter(points, Some(y), "y")?,
        None => default_y.ok_or(ResultsError::NeedsTwoParameters)?,
    };
    if x == y {
        return Err(ResultsError::NeedsTwoParameters);
    }
    let mut grid: BTreeMap<(Key, Key), f64> = BTreeMap::new();
    for p in points {
        let (Some(xv), Some(yv), Some(r)) = (field_value(p, &x), field_value(p, &y), &p.result)
        else {
            continue;
        };
        if grid
            .insert((Key(xv), Key(yv)), r.mean_thrust_gf - weight_g)
            .is_some()
        {
            return Err(ResultsError::Ambiguous { x, y });
        }
    }
    if grid.is_empty() {
        return Err(ResultsError::NothingFinished(sweep_id));
    }
    let xs: Vec<f64> = sorted_unique(grid.keys().map(|k| k.0 .0));
    let ys: Vec<f64> = sorted_unique(grid.keys().map(|k| k.1 .0));
    let cells = grid
        .iter()
        .map(|(&(Key(xv), Key(yv)), &m)| {
            let (x0, x1) = half_way(&xs, xv);
            let (y0, y1) = half_way(&ys, yv);
            ((x0, y0), (x1, y1), m)
        })
        .collect();
    // Each point is the lower-left corner of at most one grid square: a walk over the points,
    // not over every pair of values (a Latin hypercube has as many values as points).
    let corner = |i: usize, j: usize| {
        let key = (Key(*xs.get(i)?), Key(*ys.get(j)?));
        grid.get(&key).copied()
    };
    let mut boundary = Vec::new();
    for (&(Key(xv), Key(yv)), &a) in &grid {
        let (Some(i), Some(j)) = (position(&xs, xv), position(&ys, yv)) else {
            continue;
        };
        if let (Some(b), Some(c), Some(d)) =
            (corner(i + 1, j), corner(i + 1, j + 1), corner(i, j + 1))
        {
            let square = [(xs[i], ys[j]), (xs[i + 1], ys[j + 1])];
            boundary.extend(zero_line(square, [a, b, c, d]));
        }
    }
    Ok(MarginMap {
        points: grid.keys().map(|k| (k.0 .0, k.1 .0)).collect(),
        x,
        y,
        weight_g,
        cells,
        boundary,
    })
}

/// A point's stored history channel against time in the last cycle (ms): `thrust_gf`,
/// `moments` (roll, pitch and yaw together), `tip_displacement_mm`, `pitch_75_deg` or
/// `tip_angular_velocity_rad_s`. Returns the axis label and the lines.
pub fn history(history: &Value, channel: &str) -> Result<(String, Series), ResultsError> {
    let (label, names): (&str, &[(&str, &str)]) = match channel {
        "thrust_gf" => ("thrust (gf)", &[("thrust", "thrust_gf")]),
        "moments" => (
            "moment (N·mm)",
            &[
                ("roll", "roll_nmm"),
                ("pitch", "pitch_nmm"),
                ("yaw", "yaw_nmm"),
            ],
        ),
        "tip_displacement_mm" => (
            "rod tip displacement (mm)",
            &[("tip displacement", "tip_displacement_mm")],
        ),
        "pitch_75_deg" => ("pitch at 75 % span (deg)", &[("pitch", "pitch_75_deg")]),
        "tip_angular_velocity_rad_s" => (
            "rod tip angular velocity (rad/s)",
            &[("angular velocity", "tip_angular_velocity_rad_s")],
        ),
        other => return Err(ResultsError::NotAChannel(other.to_string())),
    };
    let numbers = |name: &str| -> Option<Vec<f64>> {
        history
            .get(name)?
            .as_array()?
            .iter()
            .map(Value::as_f64)
            .collect()
    };
    let missing = |name: &str| ResultsError::NoHistory(name.to_string());
    let t = numbers("t_s")
        .filter(|t| !t.is_empty())
        .ok_or_else(|| missing("t_s"))?;
    let t0 = t[0];
    let mut series = Series::new();
    for (line, name) in names {
        let values = numbers(name).ok_or_else(|| missing(name))?;
        let pts = t
            .iter()
            .zip(values)
            .map(|(&t, v)| (1e3 * (t - t0), v))
            .collect();
        series.push((line.to_string(), pts));
    }
    Ok((label.to_string(), series))
}

/// A float as a map key: the values of one varied parameter, compared exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Key(f64);

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

fn sorted_unique(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let set: BTreeSet<Key> = values.map(Key).collect();
    set.into_iter().map(|k| k.0).collect()
}

/// Where `v` is in the sorted, distinct `axis`.
fn position(axis: &[f64], v: f64) -> Option<usize> {
    axis.binary_search_by(|g| g.total_cmp(&v)).ok()
}

/// The span around `v` in the sorted `grid`, half way to each neighbour (a lone value gets ±½).
fn half_way(grid: &[f64], v: f64) -> (f64, f64) {
    let i = position(grid, v).unwrap_or(0);
    let below = if i > 0 { grid[i - 1] } else { f64::NAN };
    let above = grid.get(i + 1).copied().unwrap_or(f64::NAN);
    let half = match (below.is_nan(), above.is_nan()) {
        (true, true) => 0.5,
        (true, false) => 0.5 * (above - v),
        (false, true) => 0.5 * (v - below),
        (false, false) => 0.0,
    };
    let lo = if below.is_nan() {
        v - half
    } else {
        0.5 * (below + v)
    };
    let hi = if above.is_nan() {
        v + half
    } else {
        0.5 * (v + above)
    };
    (lo, hi)
}

/// The zero line through a grid square with corner values `[a, b, c, d]` at (x0, y0), (x1, y0),
/// (x1, y1), (x0, y1): marching squares, linear along each edge; a saddle is resolved by the
/// mean of the corners.
fn zero_line([(x0, y0), (x1, y1)]: [(f64, f64); 2], v: [f64; 4]) -> Vec<Segment> {
    let corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
    let mut crossings = Vec::with_capacity(4);
    for k in 0..4 {
        let (a, b) = (v[k], v[(k + 1) % 4]);
        if (a > 0.0) != (b > 0.0) {
            let t = a / (a - b);
            let (p, q) = (corners[k], corners[(k + 1) % 4]);
            crossings.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
        }
    }
    match crossings.as_slice() {
        [p, q] => vec![(*p, *q)],
        [p, q, r, s] => {
            // Crossings lie on edges 0..3 in order. The corners of the centre's sign connect
            // through it; each of the other two is cut off by the crossings on its two edges.
            let centre = v.iter().sum::<f64>() / 4.0;
            if (centre > 0.0) == (v[0] > 0.0) {
                vec![(*p, *q), (*r, *s)]
            } else {
                vec![(*s, *p), (*q, *r)]
            }
        }
        _ => Vec::new(),
    }
}

fn output(name: &str) -> Result<&str, ResultsError> {
    OUTPUT_FIELDS
        .iter()
        .find(|f| **f == name)
        .copied()
        .ok_or_else(|| ResultsError::NotAnOutput(name.to_string()))
}

fn numeric_parameters(points: &[PointRecord]) -> BTreeSet<String> {
    points
        .iter()
        .flat_map(|p| p.params.iter())
        .filter(|(_, v)| v.is_number())
        .map(|(k, _)| k.clone())
        .collect()
}

/// `name` if the sweep varies it (with any values), else the error for query `key`.
fn varied(points: &[PointRecord], name: &str, key: &'static str) -> Result<(), ResultsError> {
    let all: BTreeSet<&String> = points.iter().flat_map(|p| p.params.keys()).collect();
    if all.iter().any(|k| *k == name) {
        return Ok(());
    }
    Err(ResultsError::NotVaried {
        key,
        name: name.to_string(),
        varied: all.into_iter().cloned().collect::<Vec<_>>().join(", "),
    })
}

/// The parameter to plot along (query `key`): `x` if the sweep varies it with numbers, else the
/// first such.
fn plot_parameter(
    points: &[PointRecord],
    x: Option<&str>,
    key: &'static str,
) -> Result<String, ResultsError> {
    let numeric = numeric_parameters(points);
    match x {
        Some(x) if numeric.contains(x) => Ok(x.to_string()),
        Some(x) => Err(ResultsError::NotNumeric {
            key,
            name: x.to_string(),
            numeric: numeric.iter().cloned().collect::<Vec<_>>().join(", "),
        }),
        None => numeric
            .into_iter()
            .next()
            .ok_or(ResultsError::NothingToPlotAgainst),
    }
}

/// The label of a line when no other parameter varies.
const NO_OTHERS: &str = "";

/// The finished points' (x, value), sorted by x, by the label of their `series` parameter's
/// value, or of all their other parameters' values when `series` is None.
fn lines(
    points: &[PointRecord],
    x: &str,
    value: impl Fn(&PointRecord) -> Option<f64>,
    series: Option<&str>,
) -> BTreeMap<String, Vec<(f64, f64)>> {
    let mut lines: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for p in points {
        let (Some(xv), Some(yv)) = (field_value(p, x), value(p)) else {
            continue;
        };
        let label: Vec<String> = p
            .params
            .iter()
            .filter(|(k, _)| match series {
                Some(s) => *k == s,
                None => *k != x,
            })
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        lines.entry(label.join(", ")).or_default().push((xv, yv));
    }
    for pts in lines.values_mut() {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    lines
}

/// The weight across the plotted x range.
fn weight_line(series: &Series, w: f64) -> (String, Vec<(f64, f64)>) {
    let (lo, hi) = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|q| q.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    (format!("weight {w} g"), vec![(lo, w), (hi, w)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::results::tests::points;
    use crate::store::{PointStatus, ResultRecord};

    #[test]
    fn charts_draw_one_line_per_other_parameter_value() {
        let drawn = chart(7, &points(), None, None, None, Some(12.0)).expect("chart");
        assert_eq!(
            (drawn.x.as_str(), drawn.y.as_str()),
            ("frequency_hz", "mean_thrust_gf")
        );
        assert_eq!(
            drawn.series,
            vec![
                ("rigid_wing = false".to_string(), vec![(9.0, 8.1)]),
                (
                    "rigid_wing = true".to_string(),
                    vec![(10.0, 10.0), (12.0, 14.4)]
                ),
                ("weight 12 g".to_string(), vec![(9.0, 12.0), (12.0, 12.0)]),
            ]
        );
        assert_eq!(
            drawn.markers,
            vec![(
                "points".to_string(),
                vec![(9.0, 8.1), (10.0, 10.0), (12.0, 14.4)]
            )]
        );
        // A point refinement added is a marker series of its own.
        let mut with_refined = points();
        with_refined[3].refined = true;
        let drawn = chart(7, &with_refined, None, None, None, None).expect("chart");
        assert_eq!(
            drawn.markers,
            vec![
                ("points".to_string(), vec![(9.0, 8.1), (10.0, 10.0)]),
                ("refined points".to_string(), vec![(12.0, 14.4)]),
            ]
        );
        let e = chart_err(chart_of(Some("rigid_wing"), None));
        assert_eq!(
            (
                e.key(),
                e.to_string().contains("not a numeric varied parameter")
            ),
            ("x", true)
        );
        assert_eq!(chart_err(chart_of(None, Some("lift"))).key(), "y");
        let none: Vec<PointRecord> = points()
            .into_iter()
            .filter(|p| p.status != PointStatus::Done)
            .collect();
        assert_eq!(
            chart(7, &none, None, None, None, None),
            Err(ResultsError::NothingFinished(7))
        );
    }

    fn chart_of(x: Option<&str>, y: Option<&str>) -> Result<Chart, ResultsError> {
        chart(7, &points(), x, y, None, None)
    }

    fn chart_err(r: Result<Chart, ResultsError>) -> ResultsError {
        r.expect_err("rejected")
    }

    #[test]
    fn a_series_parameter_gives_a_line_per_value() {
        let drawn = chart(
            7,
            &points(),
            Some("frequency_hz"),
            None,
            Some("rigid_wing"),
            None,
        )
        .expect("chart");
        let labels: Vec<&str> = drawn.series.iter().map(|(l, _)| l.as_str()).collect();
        assert_eq!(labels, ["rigid_wing = false", "rigid_wing = true"]);
        let e = chart(7, &points(), None, None, Some("colour"), None).expect_err("not varied");
        assert_eq!(e.key(), "series");
        let e = chart(7, &points(), None, None, Some("frequency_hz"), None).expect_err("x");
        assert_eq!(e.key(), "series");
        // A third parameter along the series' lines: refused, filter it.
        let mut three = points();
        for (p, a) in three.iter_mut().zip([4.0, 4.4, 4.0, 4.4]) {
            p.params.insert("aspect_ratio".into(), Value::from(a));
            p.params.insert("frequency_hz".into(), Value::from(10.0));
        }
        let e = chart(
            7,
            &three,
            Some("frequency_hz"),
            None,
            Some("rigid_wing"),
            None,
        )
        .expect_err("zig-zag");
        assert_eq!(e.key(), "filter");
    }

    #[test]
    fn moments_have_a_line_per_moment() {
        let mut pts = points();
        for p in &mut pts {
            if let Some(r) = p.result.as_mut() {
                r.mean_roll_nmm = 1.0;
                r.mean_pitch_nmm = 2.0;
                r.mean_yaw_nmm = 3.0;
            }
        }
        let drawn = moments(7, &pts, None).expect("chart");
        assert_eq!(drawn.x, "frequency_hz");
        let labels: Vec<&str> = drawn.series.iter().map(|(l, _)| l.as_str()).collect();
        assert_eq!(
            labels,
            [
                "roll: rigid_wing = false",
                "roll: rigid_wing = true",
                "pitch: rigid_wing = false",
                "pitch: rigid_wing = true",
                "yaw: rigid_wing = false",
                "yaw: rigid_wing = true"
            ]
        );
        assert_eq!(drawn.series[5].1, vec![(10.0, 3.0), (12.0, 3.0)]);
    }

    /// A 3 × 2 grid of frequency and aspect ratio with thrust = f + 10·(A − 4), weight 12 g: the
    /// margin is zero where f = 12 − 10·(A − 4), a straight line that linear interpolation along
    /// the edges reproduces exactly.
    #[test]
    fn the_margin_map_draws_the_zero_line_where_thrust_meets_the_weight() {
        let mut pts = Vec::new();
        for (i, (f, a)) in [
            (10.0, 4.0),
            (12.0, 4.0),
            (14.0, 4.0),
            (10.0, 4.1),
            (12.0, 4.1),
            (14.0, 4.1),
        ]
        .into_iter()
        .enumerate()
        {
            pts.push(PointRecord {
                point_id: i as i64,
                idx: i as i64,
                hash: format!("h{i}"),
                params: BTreeMap::from([
                    ("aspect_ratio".to_string(), Value::from(a)),
                    ("frequency_hz".to_string(), Value::from(f)),
                ]),
                status: PointStatus::Done,
                attempts: 1,
                error: None,
                refined: false,
                result: Some(ResultRecord {
                    mean_thrust_gf: f + 10.0 * (a - 4.0),
                    ..ResultRecord::default()
                }),
            });
        }
        let map = margin_map(7, &pts, Some("frequency_hz"), None, 12.5).expect("map");
        assert_eq!(
            (map.x.as_str(), map.y.as_str()),
            ("frequency_hz", "aspect_ratio")
        );
        assert_eq!(map.cells.len(), 6);
        // The corner cell (10 Hz, A = 4) reaches half way to 12 Hz and to A = 4.05.
        let corner = map.cells[0];
        assert_eq!(corner.0, (9.0, 3.95));
        assert!((corner.1 .0 - 11.0).abs() < 1e-12 && (corner.1 .1 - 4.05).abs() < 1e-12);
        assert_eq!(corner.2, 10.0 - 12.5);
        // Zero margin: f = 12.5 − 10·(A − 4), from (12.5, 4) to (11.5, 4.1). It crosses the
        // grid line f = 12 at A = 4.05, so it is one segment in each of the two squares, meeting
        // there.
        let segments = &map.boundary;
        assert_eq!(segments.len(), 2, "{segments:?}");
        let on_line = |(x, y): (f64, f64)| (x - (12.5 - 10.0 * (y - 4.0))).abs() < 1e-9;
        for &(a, b) in segments {
            assert!(on_line(a) && on_line(b), "{segments:?}");
        }
        let ends: Vec<(f64, f64)> = segments.iter().flat_map(|&(a, b)| [a, b]).collect();
        for end in [(12.5, 4.0), (12.0, 4.05), (11.5, 4.1)] {
            let found = ends
                .iter()
                .any(|e| (e.0 - end.0).abs() < 1e-9 && (e.1 - end.1).abs() < 1e-9);
            assert!(found, "{end:?} not in {segments:?}");
        }
        // Two points at one (x, y) need a filter; one parameter is not a map.
        let mut twice = pts.clone();
        twice[1]
            .params
            .insert("aspect_ratio".into(), Value::from(4.0));
        twice[3]
            .params
            .insert("frequency_hz".into(), Value::from(10.0));
        twice[3]
            .params
            .insert("aspect_ratio".into(), Value::from(4.0));
        let e = margin_map(7, &twice, None, None, 12.0).expect_err("ambiguous");
        assert_eq!(e.key(), "filter");
        let e = margin_map(7, &points(), None, None, 12.0).expect_err("one numeric parameter");
        assert_eq!(e.key(), "y");
    }

    #[test]
    fn saddles_join_the_crossings_by_the_centre_value() {
        let square = [(0.0, 0.0), (1.0, 1.0)];
        // Opposite corners positive, centre positive: the negative corners are cut off.
        let lines = zero_line(square, [1.0, -0.5, 1.0, -0.5]);
        assert_eq!(lines.len(), 2);
        for ((xa, ya), (xb, yb)) in lines {
            // Each segment isolates one negative corner: both ends are near it.
            let near_b = (xa - 1.0).abs() + ya.abs() < 1.0 && (xb - 1.0).abs() + yb.abs() < 1.0;
            let near_d = xa.abs() + (ya - 1.0).abs() < 1.0 && xb.abs() + (yb - 1.0).abs() < 1.0;
            assert!(near_b || near_d, "({xa}, {ya}) – ({xb}, {yb})");
        }
        assert!(zero_line(square, [1.0, 2.0, 3.0, 4.0]).is_empty());
    }

    #[test]
    fn histories_are_drawn_against_time_in_the_cycle() {
        let h = serde_json::json!({
            "t_s": [0.5, 0.501, 0.502],
            "thrust_gf": [1.0, 2.0, 3.0],
            "roll_nmm": [0.0, 1.0, 0.0], "pitch_nmm": [0.0, 0.0, 0.0], "yaw_nmm": [1.0, 1.0, 1.0],
        });
        let (label, series) = history(&h, "thrust_gf").expect("thrust");
        assert_eq!(label, "thrust (gf)");
        let t: Vec<f64> = series[0].1.iter().map(|p| p.0).collect();
        assert!((t[2] - 2.0).abs() < 1e-9, "{t:?}");
        assert_eq!(history(&h, "moments").expect("moments").1.len(), 3);
        assert_eq!(
            history(&h, "pitch_75_deg"),
            Err(ResultsError::NoHistory("pitch_75_deg".into()))
        );
        assert_eq!(
            history(&Value::Null, "thrust_gf"),
            Err(ResultsError::NoHistory("t_s".into()))
        );
        assert_eq!(
            history(&h, "lift").expect_err("no channel").key(),
            "channel"
        );
    }
}
