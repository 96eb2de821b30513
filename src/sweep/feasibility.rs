//! Climb-weight feasibility of a sweep's results: per point the thrust margin over the weight, a
//! verdict and the initial climb acceleration; per varied parameter the values where thrust
//! crosses the required thrust, interpolated linearly between neighbouring points along lines of
//! the sweep on which every other varied parameter is fixed.

use std::collections::BTreeMap;

use serde::Serialize;
use serde_json::Value;

/// Standard gravity (m/s²): thrust in gram-force over mass in grams is acceleration in g.
pub const STANDARD_GRAVITY_M_S2: f64 = 9.806_65;

/// A finished point: its varied parameters, thrust and the weight it must carry.
#[derive(Debug, Clone, PartialEq)]
pub struct PointThrust {
    /// Id of the point.
    pub point_id: i64,
    /// The varied parameters' values at the point.
    pub params: BTreeMap<String, Value>,
    /// Mean thrust, gf.
    pub thrust_gf: f64,
    /// Mass the thrust must lift, g (its weight in gf).
    pub weight_g: f64,
}

/// Whether a point's thrust lifts its weight, and with the required margin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Thrust exceeds the weight plus the required margin.
    Climb,
    /// Thrust carries the weight but not the margin.
    Hover,
    /// Thrust is below the weight.
    Insufficient,
}

/// Feasibility of one point.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct PointFeasibility {
    /// Id of the point.
    pub point_id: i64,
    /// The varied parameters' values at the point.
    #[cfg_attr(feature = "service", schema(value_type = Object))]
    pub params: BTreeMap<String, Value>,
    /// Mean thrust, gf.
    pub thrust_gf: f64,
    /// Weight to lift, gf.
    pub weight_g: f64,
    /// Thrust minus weight.
    pub margin_gf: f64,
    /// 100·(thrust − weight)/weight, per cent.
    pub margin_pct: f64,
    /// Verdict against the weight and the required margin.
    pub verdict: Verdict,
    /// Initial vertical acceleration from rest, g·(T − W)/W (negative: it sinks). Drag is zero at
    /// rest, so this is exact at the start of a climb.
    pub climb_acceleration_m_s2: f64,
}

/// Where thrust crosses the required thrust along one parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Threshold {
    /// The varied parameter.
    pub parameter: String,
    /// The other varied parameters' values on this line of the sweep.
    #[cfg_attr(feature = "service", schema(value_type = Object))]
    pub at: BTreeMap<String, Value>,
    /// The parameter value at which thrust equals the required thrust (linear interpolation).
    pub value: f64,
    /// `rising`: thrust exceeds the requirement above `value` (e.g. the minimum frequency to climb).
    #[cfg_attr(feature = "service", schema(value_type = String))]
    pub direction: &'static str,
}

/// Thrust required of a point: its weight plus `margin_pct` per cent.
fn required(p: &PointThrust, margin_pct: f64) -> f64 {
    p.weight_g * (1.0 + margin_pct / 100.0)
}

/// Margin, verdict and climb acceleration of each point; `margin_pct` is the required margin
/// over the weight, per cent.
pub fn per_point(points: &[PointThrust], margin_pct: f64) -> Vec<PointFeasibility> {
    points
        .iter()
        .map(|p| {
            let margin_gf = p.thrust_gf - p.weight_g;
            let verdict = if p.thrust_gf > required(p, margin_pct) {
                Verdict::Climb
            } else if p.thrust_gf >= p.weight_g {
                Verdict::Hover
            } else {
                Verdict::Insufficient
            };
            PointFeasibility {
                point_id: p.point_id,
                params: p.params.clone(),
                thrust_gf: p.thrust_gf,
                weight_g: p.weight_g,
                margin_gf,
                margin_pct: 100.0 * margin_gf / p.weight_g,
                verdict,
                climb_acceleration_m_s2: STANDARD_GRAVITY_M_S2 * margin_gf / p.weight_g,
            }
        })
        .collect()
}

/// One line of the sweep: the other parameters' values, and (parameter value, thrust − required)
/// along it.
type Line = (BTreeMap<String, Value>, Vec<(f64, f64)>);

/// Crossings of thrust − required along every numeric varied parameter.
pub fn thresholds(points: &[PointThrust], margin_pct: f64) -> Vec<Threshold> {
    let names: std::collections::BTreeSet<&String> =
        points.iter().flat_map(|p| p.params.keys()).collect();
    let mut out = Vec::new();
    for name in names {
        // Lines: points sharing every other parameter's value.
        let mut lines: BTreeMap<String, Line> = BTreeMap::new();
        for p in points {
            let Some(x) = p.params.get(name).and_then(Value::as_f64) else {
                continue;
            };
            let others: BTreeMap<String, Value> = p
                .params
                .iter()
                .filter(|(k, _)| *k != name)
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect();
            let key = Value::Object(others.clone().into_iter().collect()).to_string();
            let line = lines.entry(key).or_insert_with(|| (others, Vec::new()));
            line.1.push((x, p.thrust_gf - required(p, margin_pct)));
        }
        for (_, (at, mut line)) in lines {
            line.sort_by(|a, b| a.0.total_cmp(&b.0));
            for w in line.windows(2) {
                let ((x0, e0), (x1, e1)) = (w[0], w[1]);
                if x1 == x0 || (e0 < 0.0) == (e1 < 0.0) {
                    continue;
                }
                out.push(Threshold {
                    parameter: name.clone(),
                    at: at.clone(),
                    value: x0 + (x1 - x0) * e0 / (e0 - e1),
                    direction: if e1 > e0 { "rising" } else { "falling" },
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(id: i64, f: f64, ar: f64, thrust: f64) -> PointThrust {
        PointThrust {
            point_id: id,
            params: BTreeMap::from([
                ("frequency_hz".into(), Value::from(f)),
                ("aspect_ratio".into(), Value::from(ar)),
            ]),
            thrust_gf: thrust,
            weight_g: 20.0,
        }
    }

    /// Hand-computed: T = 25 gf on 20 g is a 25 % margin and a = 9.80665·5/20 = 2.4517 m/s².
    #[test]
    fn margins_and_verdicts() {
        let f = per_point(
            &[
                point(1, 13.0, 4.0, 25.0),
                point(2, 12.0, 4.0, 20.5),
                point(3, 11.0, 4.0, 15.0),
            ],
            5.0,
        );
        assert_eq!(f[0].margin_gf, 5.0);
        assert!((f[0].margin_pct - 25.0).abs() < 1e-12);
        assert!((f[0].climb_acceleration_m_s2 - 2.451_662_5).abs() < 1e-9);
        assert_eq!(f[0].verdict, Verdict::Climb);
        // 20.5 gf carries 20 g but not the 5 % margin (21 gf).
        assert_eq!(f[1].verdict, Verdict::Hover);
        assert_eq!(f[2].verdict, Verdict::Insufficient);
        assert!(f[2].climb_acceleration_m_s2 < 0.0);
    }

    /// Hand-computed crossings on a 3 × 2 grid, weight 20 g, no margin:
    /// AR 4: 15 → 25 gf between 11 and 13 Hz crosses at 11 + 2·5/10 = 12 Hz;
    /// AR 5: 18, 22 between 11 and 12 Hz crosses at 11.5 Hz; along AR at 13 Hz thrust falls from
    /// 25 (AR 4) to 19 (AR 5): crossing at 4 + 5/6.
    #[test]
    fn thresholds_interpolate_between_neighbours() {
        let points = [
            point(1, 11.0, 4.0, 15.0),
            point(2, 13.0, 4.0, 25.0),
            point(3, 11.0, 5.0, 18.0),
            point(4, 12.0, 5.0, 22.0),
            point(5, 13.0, 5.0, 19.0),
        ];
        let t = thresholds(&points, 0.0);
        let find = |param: &str, other: f64| {
            t.iter()
                .filter(|c| c.parameter == param)
                .filter(|c| c.at.values().next().and_then(Value::as_f64) == Some(other))
                .map(|c| (c.value, c.direction))
                .collect::<Vec<_>>()
        };
        assert_eq!(find("frequency_hz", 4.0), vec![(12.0, "rising")]);
        let ar5 = find("frequency_hz", 5.0);
        assert_eq!(ar5.len(), 2);
        assert!((ar5[0].0 - 11.5).abs() < 1e-12 && ar5[0].1 == "rising");
        // 22 → 19 between 12 and 13 Hz: 12 + 2/3.
        assert!((ar5[1].0 - (12.0 + 2.0 / 3.0)).abs() < 1e-12 && ar5[1].1 == "falling");
        let ar = find("aspect_ratio", 13.0);
        assert_eq!(ar.len(), 1);
        assert!((ar[0].0 - (4.0 + 5.0 / 6.0)).abs() < 1e-12 && ar[0].1 == "falling");
        // A margin raises the requirement: 10 % → 22 gf, AR 4 crosses at 11 + 2·7/10 = 12.4 Hz.
        let t = thresholds(&points[..2], 10.0);
        assert!((t[0].value - 12.4).abs() < 1e-12, "{t:?}");
    }

    /// One-at-a-time sweeps: every point names both parameters, the base point lies on both
    /// lines. Weight 19 g: along frequency (AR 4) 15 → 20 gf between 11 and 12 Hz crosses at
    /// 11 + 4/5 = 11.8 Hz; along AR (12 Hz) 20 → 18 gf between 4 and 5 crosses at 4.5, falling.
    #[test]
    fn one_at_a_time_lines_share_the_base_point() {
        let mut points = vec![
            point(1, 12.0, 4.0, 20.0),
            point(2, 11.0, 4.0, 15.0),
            point(3, 13.0, 4.0, 25.0),
            point(4, 12.0, 5.0, 18.0),
        ];
        for p in &mut points {
            p.weight_g = 19.0;
        }
        let t = thresholds(&points, 0.0);
        assert_eq!(t.len(), 2, "{t:?}");
        let f = t.iter().find(|c| c.parameter == "frequency_hz").unwrap();
        assert!((f.value - 11.8).abs() < 1e-12 && f.direction == "rising");
        let ar = t.iter().find(|c| c.parameter == "aspect_ratio").unwrap();
        assert!((ar.value - 4.5).abs() < 1e-12 && ar.direction == "falling");
    }
}
