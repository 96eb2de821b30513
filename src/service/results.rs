//! What the results endpoints compute from a sweep's points, without HTTP or SQL: the selection
//! (status, filters `name:op:value` on parameters and outputs, sorting with points lacking the
//! value last, paging), the CSV export and the series of a plot. The handlers parse the query,
//! read the points from the store, call these and answer; every rejection is a
//! [`ResultsError`] naming the query key it concerns.

use std::cmp::Ordering;
use std::collections::BTreeSet;

use serde::Deserialize;
use serde_json::Value;
use thiserror::Error;

use crate::service::wire;
use crate::store::{PointRecord, PointStatus, OUTPUT_FIELDS};

/// A rejected selection or plot, with the query key it concerns.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ResultsError {
    /// A filter that is not three `:`-separated parts.
    #[error("'{0}' is not NAME:OP:VALUE (e.g. frequency_hz:ge:10)")]
    FilterSyntax(String),
    /// A filter whose OP is not one of `eq ne lt le gt ge`.
    #[error("'{op}' is not {choices}")]
    FilterOp {
        /// The OP as given.
        op: String,
        /// The accepted operators, as the message lists them.
        choices: String,
    },
    /// A filter whose VALUE is not a finite number (or, with `eq` and `ne`, a name or a boolean).
    #[error("'{0}' is not a finite number (names and true/false take eq or ne)")]
    FilterValue(String),
    /// A filter or sort names neither a varied parameter of the sweep nor an output.
    #[error("'{name}' is not {known}")]
    UnknownName {
        /// `filter` or `sort`.
        key: &'static str,
        /// The name as given.
        name: String,
        /// The sweep's varied parameters and the outputs, as the message lists them.
        known: String,
    },
    /// A plot's `x` or `y` that is not a parameter the sweep varies with numbers.
    #[error("'{name}' is not a numeric varied parameter of this sweep ({numeric})")]
    NotNumeric {
        /// `x` or `y`.
        key: &'static str,
        /// The parameter as given.
        name: String,
        /// The sweep's numeric varied parameters, comma-separated.
        numeric: String,
    },
    /// A plot without `x` of a sweep that varies no parameter with numbers.
    #[error("this sweep varies no numeric parameter to plot against")]
    NothingToPlotAgainst,
    /// A plot's `y` that is not an output.
    #[error("'{0}' is not an output ({outputs})", outputs = OUTPUT_FIELDS.join(", "))]
    NotAnOutput(String),
    /// A plot's `series` that the sweep does not vary.
    #[error("'{name}' is not a varied parameter of this sweep ({varied})")]
    NotVaried {
        /// `series`.
        key: &'static str,
        /// The name as given.
        name: String,
        /// The sweep's varied parameters, comma-separated.
        varied: String,
    },
    /// A chart whose `series` is its `x`.
    #[error("the series parameter '{0}' is the x axis; choose another varied parameter")]
    SeriesIsX(String),
    /// A margin map of a sweep that varies fewer than two numeric parameters, or with `x` = `y`.
    #[error("a margin map needs two different numeric varied parameters as x and y")]
    NeedsTwoParameters,
    /// A margin map where two finished points share (x, y), or a chart where two share (x,
    /// series value): another parameter varies.
    #[error(
        "several points share each ({x}, {y}): another parameter varies; filter it to one value"
    )]
    Ambiguous {
        /// The parameter across.
        x: String,
        /// The parameter up.
        y: String,
    },
    /// A history channel that is not stored.
    #[error("'{0}' is not a history channel (thrust_gf, moments, tip_displacement_mm, pitch_75_deg, tip_angular_velocity_rad_s)")]
    NotAChannel(String),
    /// A point without the stored history channel (by name); answered 409.
    #[error("this point has no stored '{0}' history (not solved yet, stored by an older server, or the server keeps none)")]
    NoHistory(String),
    /// A plot of a sweep (by id) with no finished point yet; answered 409.
    #[error("sweep {0} has no finished point to plot yet")]
    NothingFinished(i64),
}

impl ResultsError {
    /// The query key the error is about (`id` when the sweep itself has nothing to show).
    pub fn key(&self) -> &'static str {
        match self {
            Self::FilterSyntax(_) | Self::FilterOp { .. } | Self::FilterValue(_) => "filter",
            Self::UnknownName { key, .. } => key,
            Self::NotNumeric { key, .. } | Self::NotVaried { key, .. } => key,
            Self::SeriesIsX(_) => "series",
            Self::NothingToPlotAgainst => "x",
            Self::NotAnOutput(_) | Self::NeedsTwoParameters => "y",
            Self::Ambiguous { .. } => "filter",
            Self::NotAChannel(_) => "channel",
            Self::NothingFinished(_) => "id",
            Self::NoHistory(_) => "channel",
        }
    }
}

/// A filter's comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FilterOp {
    /// `eq`: equal to the value.
    Eq,
    /// `ne`: not equal to the value.
    Ne,
    /// `lt`: below the value.
    Lt,
    /// `le`: at or below the value.
    Le,
    /// `gt`: above the value.
    Gt,
    /// `ge`: at or above the value.
    Ge,
}

impl FilterOp {
    fn holds(self, x: f64, value: f64) -> bool {
        match self {
            Self::Eq => x == value,
            Self::Ne => x != value,
            Self::Lt => x < value,
            Self::Le => x <= value,
            Self::Gt => x > value,
            Self::Ge => x >= value,
        }
    }
}

/// What a filter compares with.
#[derive(Debug, Clone, PartialEq)]
pub enum FilterValue {
    /// A finite number (`true` and `false` are 1 and 0, as booleans compare).
    Number(f64),
    /// A name, for a parameter varied by names (`vein_layout:eq:none`); `eq` and `ne` only.
    Text(String),
}

/// A filter `name:op:value` on a parameter or an output.
#[derive(Debug, Clone, PartialEq)]
pub struct Filter {
    /// A varied parameter or an output.
    pub name: String,
    /// The comparison of the point's value with `value`.
    pub op: FilterOp,
    /// What the point's value is compared with.
    pub value: FilterValue,
}

impl Filter {
    /// One `NAME:OP:VALUE`; whether NAME exists is checked against the sweep in [`select`].
    pub fn parse(text: &str) -> Result<Self, ResultsError> {
        let parts: Vec<&str> = text.split(':').collect();
        let [name, op, value] = parts.as_slice() else {
            return Err(ResultsError::FilterSyntax(text.to_string()));
        };
        let op = wire::parse::<FilterOp>(op).ok_or_else(|| ResultsError::FilterOp {
            op: op.to_string(),
            choices: wire::choices(wire::names::<FilterOp>()),
        })?;
        let number = match *value {
            "true" => Some(1.0),
            "false" => Some(0.0),
            v => v.parse::<f64>().ok().filter(|v| v.is_finite()),
        };
        let named = !value.is_empty()
            && value.parse::<f64>().is_err()
            && value
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        let value = match number {
            Some(x) => FilterValue::Number(x),
            None if named && matches!(op, FilterOp::Eq | FilterOp::Ne) => {
                FilterValue::Text(value.to_string())
            }
            None => return Err(ResultsError::FilterValue(value.to_string())),
        };
        Ok(Self {
            name: name.to_string(),
            op,
            value,
        })
    }

    /// A comma-separated list of filters (empty items skipped).
    pub fn parse_list(text: &str) -> Result<Vec<Self>, ResultsError> {
        text.split(',')
            .filter(|s| !s.is_empty())
            .map(Self::parse)
            .collect()
    }

    /// Points without the value (not done yet, or a value of the other kind) never pass.
    fn keeps(&self, p: &PointRecord) -> bool {
        match &self.value {
            FilterValue::Number(v) => {
                field_value(p, &self.name).is_some_and(|x| self.op.holds(x, *v))
            }
            FilterValue::Text(t) => {
                let text = p.params.get(&self.name).and_then(Value::as_str);
                text.is_some_and(|x| (x == t) == (self.op == FilterOp::Eq))
            }
        }
    }
}

/// Sort direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Order {
    /// `asc`: smallest first.
    #[default]
    Asc,
    /// `desc`: largest first.
    Desc,
}

/// Which points, in which order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Selection {
    /// Only points with this status; None keeps all.
    pub status: Option<PointStatus>,
    /// All must hold.
    pub filters: Vec<Filter>,
    /// A varied parameter, an output or `index`; None keeps the sweep's order.
    pub sort: Option<String>,
    /// Direction of the sort (of the sweep's order without one).
    pub order: Order,
}

/// The names results can be filtered and sorted on: the sweep's varied parameters and the
/// outputs.
struct Names {
    params: BTreeSet<String>,
}

impl Names {
    fn of(points: &[PointRecord]) -> Self {
        Self {
            params: varied_parameters(points),
        }
    }

    fn check(&self, key: &'static str, name: &str) -> Result<(), ResultsError> {
        if self.params.contains(name) || OUTPUT_FIELDS.contains(&name) {
            return Ok(());
        }
        Err(ResultsError::UnknownName {
            key,
            name: name.to_string(),
            known: format!(
                "a varied parameter ({}) or an output ({})",
                self.params.iter().cloned().collect::<Vec<_>>().join(", "),
                OUTPUT_FIELDS.join(", ")
            ),
        })
    }
}

/// Every parameter name any point of the sweep varies, sorted.
pub fn varied_parameters(points: &[PointRecord]) -> BTreeSet<String> {
    points
        .iter()
        .flat_map(|p| p.params.keys().cloned())
        .collect()
}

/// A parameter's or an output's value at a point: numbers as they are, booleans as 0 or 1, text
/// and missing values none.
pub fn field_value(p: &PointRecord, name: &str) -> Option<f64> {
    if let Some(v) = p.params.get(name) {
        return v
            .as_f64()
            .or_else(|| v.as_bool().map(|b| f64::from(u8::from(b))));
    }
    p.result.as_ref().and_then(|r| r.output(name))
}

/// The points `selection` keeps, in its order. Names are checked against this sweep first, so a
/// rejected selection filters nothing.
pub fn select(
    mut points: Vec<PointRecord>,
    selection: &Selection,
) -> Result<Vec<PointRecord>, ResultsError> {
    let names = Names::of(&points);
    for f in &selection.filters {
        names.check("filter", &f.name)?;
    }
    if let Some(sort) = selection.sort.as_deref().filter(|s| *s != "index") {
        names.check("sort", sort)?;
    }
    if let Some(status) = selection.status {
        points.retain(|p| p.status == status);
    }
    for f in &selection.filters {
        points.retain(|p| f.keeps(p));
    }
    let descending = selection.order == Order::Desc;
    match selection.sort.as_deref() {
        Some(sort) => {
            points.sort_by(|a, b| compare(sort_value(a, sort), sort_value(b, sort), descending))
        }
        None if descending => points.reverse(),
        None => {}
    }
    Ok(points)
}

fn sort_value(p: &PointRecord, sort: &str) -> Option<f64> {
    if sort == "index" {
        Some(p.idx as f64)
    } else {
        field_value(p, sort)
    }
}

/// Values in `descending` or ascending order, points without one last either way.
fn compare(x: Option<f64>, y: Option<f64>, descending: bool) -> Ordering {
    match (x, y) {
        (Some(x), Some(y)) if descending => y.total_cmp(&x),
        (Some(x), Some(y)) => x.total_cmp(&y),
        (Some(_), None) => Ordering::Less,
        (None, Some(_)) => Ordering::Greater,
        (None, None) => Ordering::Equal,
    }
}

/// Rows `offset..offset + limit` of `points` (fewer at the end, none past it).
pub fn page(points: &[PointRecord], offset: usize, limit: usize) -> &[PointRecord] {
    let start = offset.min(points.len());
    let end = start.saturating_add(limit).min(points.len());
    &points[start..end]
}

/// The CSV export: a header `point_id,index,hash,status`, one column per varied parameter of
/// the sweep (`params`), one per output, then `worker` (who solved it), `warm_start_from` (the
/// hash of the point a warm start began from) and `error`; a row per point, empty where a value
/// is missing.
pub fn csv(points: &[PointRecord], params: &BTreeSet<String>) -> String {
    let mut out = String::from("point_id,index,hash,status");
    for name in params {
        out.push(',');
        out.push_str(&csv_field(name));
    }
    for name in OUTPUT_FIELDS {
        out.push(',');
        out.push_str(name);
    }
    out.push_str(",worker,warm_start_from,error\n");
    for p in points {
        csv_row(&mut out, p, params);
    }
    out
}

fn csv_row(out: &mut String, p: &PointRecord, params: &BTreeSet<String>) {
    out.push_str(&format!(
        "{},{},{},{}",
        p.point_id,
        p.idx,
        p.hash,
        p.status.as_str()
    ));
    for name in params {
        out.push(',');
        match p.params.get(name) {
            Some(Value::String(s)) => out.push_str(&csv_field(s)),
            Some(v) => out.push_str(&csv_field(&v.to_string())),
            None => {}
        }
    }
    for name in OUTPUT_FIELDS {
        out.push(',');
        // A value the result does not have (an output of a later solver version) stays empty.
        if let Some(v) = p
            .result
            .as_ref()
            .and_then(|r| r.output(name))
            .filter(|v| v.is_finite())
        {
            // Shortest round-trip form, with an exponent for tiny values.
            out.push_str(&Value::from(v).to_string());
        }
    }
    out.push(',');
    let worker = p.result.as_ref().and_then(|r| r.worker.as_deref());
    out.push_str(&csv_field(worker.unwrap_or("")));
    out.push(',');
    let source = p.result.as_ref().and_then(|r| r.warm_start_from.as_deref());
    out.push_str(&csv_field(source.unwrap_or("")));
    out.push(',');
    out.push_str(&csv_field(p.error.as_deref().unwrap_or("")));
    out.push('\n');
}

/// Quoted when it holds a comma, a quote or a line break, quotes doubled.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::store::ResultRecord;

    /// Four points over frequency_hz 9, 10, 11, 12 and rigid_wing; thrust f²/10 when done.
    pub(crate) fn points() -> Vec<PointRecord> {
        let point = |idx: i64, f: f64, rigid: bool, status: PointStatus| PointRecord {
            point_id: 100 + idx,
            idx,
            hash: format!("h{idx}"),
            params: BTreeMap::from([
                ("frequency_hz".to_string(), Value::from(f)),
                ("rigid_wing".to_string(), Value::from(rigid)),
            ]),
            status,
            attempts: 1,
            error: (status == PointStatus::Failed).then(|| "diverged, \"badly\"".to_string()),
            refined: false,
            result: (status == PointStatus::Done).then(|| ResultRecord {
                mean_thrust_gf: f * f / 10.0,
                cycles: 3,
                ..ResultRecord::default()
            }),
        };
        vec![
            point(0, 9.0, false, PointStatus::Done),
            point(1, 10.0, true, PointStatus::Done),
            point(2, 11.0, false, PointStatus::Failed),
            point(3, 12.0, true, PointStatus::Done),
        ]
    }

    fn indices(points: &[PointRecord]) -> Vec<i64> {
        points.iter().map(|p| p.idx).collect()
    }

    fn selection(filters: &str, sort: Option<&str>, order: Order) -> Selection {
        Selection {
            status: None,
            filters: Filter::parse_list(filters).expect("filters"),
            sort: sort.map(str::to_string),
            order,
        }
    }

    #[test]
    fn filters_parse_name_op_and_value() {
        assert_eq!(
            Filter::parse("frequency_hz:ge:10"),
            Ok(Filter {
                name: "frequency_hz".into(),
                op: FilterOp::Ge,
                value: FilterValue::Number(10.0)
            })
        );
        assert_eq!(
            Filter::parse("vein_layout:ne:three_region").map(|f| f.value),
            Ok(FilterValue::Text("three_region".into()))
        );
        assert_eq!(
            Filter::parse("rigid_wing:eq:true").map(|f| f.value),
            Ok(FilterValue::Number(1.0))
        );
        assert_eq!(
            Filter::parse("vein_layout:gt:none")
                .unwrap_err()
                .to_string(),
            "'none' is not a finite number (names and true/false take eq or ne)"
        );
        assert_eq!(Filter::parse_list(",,").map(|f| f.len()), Ok(0));
        let e = Filter::parse("frequency_hz>10").unwrap_err();
        assert_eq!(e.key(), "filter");
        assert!(e.to_string().contains("NAME:OP:VALUE"), "{e}");
        assert_eq!(
            Filter::parse("a:xx:1").unwrap_err().to_string(),
            "'xx' is not one of eq, ne, lt, le, gt, ge"
        );
        assert_eq!(
            Filter::parse("a:eq:nan").unwrap_err().to_string(),
            "'nan' is not a finite number (names and true/false take eq or ne)"
        );
    }

    #[test]
    fn filters_keep_points_with_the_value_only() {
        let all = points();
        // 10 ≤ f < 12: indices 1 and 2.
        let s = select(
            all.clone(),
            &selection("frequency_hz:ge:10,frequency_hz:lt:12", None, Order::Asc),
        );
        assert_eq!(indices(&s.expect("select")), [1, 2]);
        // Booleans compare as 0 and 1.
        let s = select(all.clone(), &selection("rigid_wing:eq:1", None, Order::Asc));
        assert_eq!(indices(&s.expect("select")), [1, 3]);
        // Thrust f²/10 > 9 keeps 10 Hz (10) and 12 Hz (14.4); the failed 11 Hz has no value.
        let s = select(
            all.clone(),
            &selection("mean_thrust_gf:gt:9", None, Order::Asc),
        );
        assert_eq!(indices(&s.expect("select")), [1, 3]);
        let s = select(
            all.clone(),
            &selection("mean_thrust_gf:ne:0", None, Order::Asc),
        );
        assert_eq!(indices(&s.expect("select")), [0, 1, 3]);
        let s = select(
            all.clone(),
            &selection("rigid_wing:eq:true", None, Order::Asc),
        );
        assert_eq!(indices(&s.expect("select")), [1, 3]);
        // Names compare by equality; a name never equals a number.
        let mut named = all;
        for (p, layout) in named
            .iter_mut()
            .zip(["none", "three_region", "none", "radial"])
        {
            p.params.insert("vein_layout".into(), Value::from(layout));
        }
        let s = select(
            named.clone(),
            &selection("vein_layout:eq:none", None, Order::Asc),
        );
        assert_eq!(indices(&s.expect("select")), [0, 2]);
        let s = select(
            named.clone(),
            &selection("vein_layout:ne:none", None, Order::Asc),
        );
        assert_eq!(indices(&s.expect("select")), [1, 3]);
        let s = select(named, &selection("frequency_hz:eq:none", None, Order::Asc));
        assert_eq!(indices(&s.expect("select")), Vec::<i64>::new());
    }

    #[test]
    fn status_selects_and_sorting_puts_missing_values_last() {
        let failed = Selection {
            status: Some(PointStatus::Failed),
            ..Selection::default()
        };
        assert_eq!(indices(&select(points(), &failed).expect("select")), [2]);
        let s = select(
            points(),
            &selection("", Some("mean_thrust_gf"), Order::Desc),
        );
        assert_eq!(indices(&s.expect("select")), [3, 1, 0, 2]);
        let s = select(points(), &selection("", Some("mean_thrust_gf"), Order::Asc));
        assert_eq!(indices(&s.expect("select")), [0, 1, 3, 2]);
        let s = select(points(), &selection("", None, Order::Desc));
        assert_eq!(indices(&s.expect("select")), [3, 2, 1, 0]);
        let s = select(points(), &selection("", Some("index"), Order::Desc));
        assert_eq!(indices(&s.expect("select")), [3, 2, 1, 0]);
    }

    #[test]
    fn unknown_names_are_rejected_with_what_is_known() {
        let e = select(points(), &selection("", Some("wingspan"), Order::Asc)).unwrap_err();
        assert_eq!(e.key(), "sort");
        assert!(
            e.to_string()
                .starts_with("'wingspan' is not a varied parameter (frequency_hz, rigid_wing) or an output (mean_thrust_gf, "),
            "{e}"
        );
        let e = select(points(), &selection("index:eq:1", None, Order::Asc)).unwrap_err();
        assert_eq!(e.key(), "filter");
    }

    #[test]
    fn pages_stop_at_the_end() {
        let all = points();
        assert_eq!(indices(page(&all, 1, 2)), [1, 2]);
        assert_eq!(indices(page(&all, 3, 1000)), [3]);
        assert!(page(&all, 10, 5).is_empty());
        assert_eq!(indices(page(&all, 0, usize::MAX)), [0, 1, 2, 3]);
    }

    #[test]
    fn csv_has_a_column_per_parameter_and_output() {
        let all = points();
        let text = csv(&all[1..3], &varied_parameters(&all));
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3, "{text}");
        let header = format!(
            "point_id,index,hash,status,frequency_hz,rigid_wing,{},worker,warm_start_from,error",
            OUTPUT_FIELDS.join(",")
        );
        assert_eq!(lines[0], header);
        // 10 Hz: thrust 10.0, zeros elsewhere, no geometric angle or bending velocity (the
        // record's None), solve_s 0.0, cycles 3.0, no worker recorded, a cold start, no error.
        let outputs = "10.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,,,0.0,0.0,0.0,3.0";
        assert_eq!(lines[1], format!("101,1,h1,done,10.0,true,{outputs},,,"));
        // The failed point: no outputs, its error quoted with quotes doubled.
        assert_eq!(
            lines[2],
            format!(
                "102,2,h2,failed,11.0,false{},\"diverged, \"\"badly\"\"\"",
                ",".repeat(19)
            )
        );
    }
}
