//! Query strings as typed structs: [`Query<T>`] rejects a key that `T` does not declare and
//! parses each value into its field, answering the API's JSON error naming the key. A key given
//! twice keeps its last value, except for lists (`filter`), which keep every one. The structs of
//! the endpoints that take a query are here, with the value checks they share.

use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use serde::de::{self, DeserializeOwned, Deserializer, IntoDeserializer, Visitor};
use serde::Deserialize;
use thiserror::Error;

use crate::deck::checks;
use crate::service::error::ApiError;
use crate::service::results::{Filter, Order, Selection};
use crate::service::views::SweepStatus;
use crate::service::wire;
use crate::store::PointStatus;

/// A query string parsed into `T` (a struct with `deny_unknown_fields`).
#[derive(Debug, Clone)]
pub struct Query<T>(pub T);

impl<S: Send + Sync, T: DeserializeOwned> FromRequestParts<S> for Query<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, ApiError> {
        parse(parts.uri.query().unwrap_or_default()).map(Query)
    }
}

/// A query value's problem, as the message the API answers.
#[derive(Debug, Error)]
#[error("{0}")]
pub struct ValueError(String);

impl de::Error for ValueError {
    fn custom<M: std::fmt::Display>(msg: M) -> Self {
        Self(msg.to_string())
    }
}

/// Parses `raw` into `T`: unknown keys first (all of them, before any value), then the values in
/// the order `T` declares its fields.
pub fn parse<T: DeserializeOwned>(raw: &str) -> Result<T, ApiError> {
    let keys = wire::names::<T>();
    let pairs: Vec<(String, String)> = form_urlencoded::parse(raw.as_bytes())
        .map(|(k, v)| (k.into_owned(), v.into_owned()))
        .collect();
    if let Some((k, _)) = pairs.iter().find(|(k, _)| !keys.contains(&k.as_str())) {
        return Err(ApiError::bad(
            k,
            format!("unknown query parameter; allowed: {}", keys.join(", ")),
        ));
    }
    let grouped: Vec<(&str, Values)> = keys
        .iter()
        .filter_map(|&key| {
            let values: Vec<&str> = pairs
                .iter()
                .filter(|(k, _)| k == key)
                .map(|(_, v)| v.as_str())
                .collect();
            (!values.is_empty()).then_some((key, Values(values)))
        })
        .collect();
    let map = de::value::MapDeserializer::<_, ValueError>::new(grouped.into_iter());
    serde_path_to_error::deserialize(map).map_err(|e| {
        let key = e.path().to_string();
        ApiError::bad(if key == "." { "query" } else { &key }, e.into_inner().0)
    })
}

/// Every value given for one key: a scalar field reads the last, a list field all of them.
struct Values<'a>(Vec<&'a str>);

impl<'de> IntoDeserializer<'de, ValueError> for Values<'de> {
    type Deserializer = Self;

    fn into_deserializer(self) -> Self {
        self
    }
}

impl<'de> Deserializer<'de> for Values<'de> {
    type Error = ValueError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, ValueError> {
        visitor.visit_borrowed_str(self.0.last().copied().unwrap_or_default())
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, ValueError> {
        visitor.visit_some(self)
    }

    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, ValueError> {
        visitor.visit_seq(de::value::SeqDeserializer::<_, ValueError>::new(
            self.0.into_iter(),
        ))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        unit unit_struct newtype_struct tuple tuple_struct map struct enum identifier ignored_any
    }
}

// Value checks: the rules are `deck::checks`', shared with decks and designs; the messages are
// the API's own (tests/service/requests.rs reads them).

/// A finite number, blanks around it allowed.
fn finite_number(text: &str) -> Result<f64, ValueError> {
    text.trim()
        .parse::<f64>()
        .ok()
        .and_then(|x| checks::finite(x).ok())
        .ok_or_else(|| ValueError(format!("'{text}' is not a finite number")))
}

fn finite<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    let text = String::deserialize(d)?;
    finite_number(&text).map(Some).map_err(de::Error::custom)
}

fn positive_mass<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    finite(d)?
        .map(checks::positive)
        .transpose()
        .map_err(|_| de::Error::custom("must be a positive mass in grams"))
}

fn non_negative<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    checks::non_negative(finite(d)?.unwrap_or(0.0))
        .map_err(|_| de::Error::custom("must be zero or positive"))
}

/// A whole number in [lo, hi], written as a number.
fn whole(x: f64, lo: f64, hi: f64) -> Option<usize> {
    checks::range(x, lo, hi)
        .ok()
        .filter(|x| x.fract() == 0.0)
        .map(|x| x as usize)
}

fn offset<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    whole(finite(d)?.unwrap_or(0.0), 0.0, f64::INFINITY)
        .ok_or_else(|| de::Error::custom("must be a non-negative integer"))
}

fn limit<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    whole(finite(d)?.unwrap_or(DEFAULT_LIMIT as f64), 1.0, 100_000.0)
        .ok_or_else(|| de::Error::custom("must be an integer from 1 to 100000"))
}

const DEFAULT_LIMIT: usize = 1000;

fn default_limit() -> usize {
    DEFAULT_LIMIT
}

/// An enum by its wire name, or `'x' is not one of …`.
fn variant<'de, D: Deserializer<'de>, T: DeserializeOwned>(d: D) -> Result<Option<T>, D::Error> {
    let text = String::deserialize(d)?;
    wire::variant(&text).map(Some).map_err(de::Error::custom)
}

fn filters<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Filter>, D::Error> {
    let mut out = Vec::new();
    for text in Vec::<String>::deserialize(d)? {
        out.extend(Filter::parse_list(&text).map_err(de::Error::custom)?);
    }
    Ok(out)
}

/// Text stored as is (names, tags): no control characters (PostgreSQL refuses NUL, and none of
/// them belongs in a label) and at most `max` characters (as the OpenAPI document counts them).
pub fn plain_text(text: &str, max: usize) -> Result<(), String> {
    if text.chars().any(char::is_control) {
        return Err("must not contain control characters".into());
    }
    let length = text.chars().count();
    if length > max {
        return Err(format!("is {length} characters long; at most {max}"));
    }
    Ok(())
}

fn tag<'de, D: Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    let text = String::deserialize(d)?;
    plain_text(&text, 64).map_err(de::Error::custom)?;
    Ok(Some(text))
}

/// `GET /api/sweeps`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepsQuery {
    /// `status`: only sweeps with this status.
    #[serde(default, deserialize_with = "variant")]
    pub status: Option<SweepStatus>,
    /// `tag`: only sweeps carrying this tag (plain text, at most 64 characters).
    #[serde(default, deserialize_with = "tag")]
    pub tag: Option<String>,
}

/// How results are answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// `json`: a [`ResultsPage`](crate::service::views::ResultsPage).
    #[default]
    Json,
    /// `csv`: the page as `text/csv`, one column per varied parameter and output.
    Csv,
}

/// `GET /api/sweeps/{id}/results`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResultsQuery {
    /// `status`: only points with this status.
    #[serde(default, deserialize_with = "variant")]
    pub status: Option<PointStatus>,
    /// `filter`: every `NAME:OP:VALUE` of every `filter` value, all of which must hold.
    #[serde(default, rename = "filter", deserialize_with = "filters")]
    pub filters: Vec<Filter>,
    /// `sort`: a varied parameter, an output or `index`; None keeps the sweep's order.
    #[serde(default)]
    pub sort: Option<String>,
    /// `order`: `asc` (the default) or `desc`.
    #[serde(default, deserialize_with = "variant")]
    pub order: Option<Order>,
    /// `limit`: rows per page, 1 to 100 000 (default 1000).
    #[serde(default = "default_limit", deserialize_with = "limit")]
    pub limit: usize,
    /// `offset`: rows skipped before the page (default 0).
    #[serde(default, deserialize_with = "offset")]
    pub offset: usize,
    /// `format`: `json` (the default) or `csv`.
    #[serde(default, deserialize_with = "variant")]
    pub format: Option<Format>,
}

impl ResultsQuery {
    /// The status, filters and sort that [`results::select`](crate::service::results::select)
    /// applies (paging and format are the handler's).
    pub fn selection(&self) -> Selection {
        Selection {
            status: self.status,
            filters: self.filters.clone(),
            sort: self.sort.clone(),
            order: self.order.unwrap_or_default(),
        }
    }
}

fn boolean<'de, D: Deserializer<'de>>(d: D) -> Result<bool, D::Error> {
    match String::deserialize(d)?.trim() {
        "true" => Ok(true),
        "false" => Ok(false),
        other => Err(de::Error::custom(format!("'{other}' is not true or false"))),
    }
}

/// `GET /api/sweeps/{id}/compare`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareQuery {
    /// `baseline`: the name of the baseline to compare with (required; the handler says so).
    #[serde(default)]
    pub baseline: Option<String>,
    /// `all`: every row, not only the drifted ones (default false).
    #[serde(default, deserialize_with = "boolean")]
    pub all: bool,
    /// `limit`: rows per page, 1 to 100 000 (default 1000).
    #[serde(default = "default_limit", deserialize_with = "limit")]
    pub limit: usize,
    /// `offset`: rows skipped before the page (default 0).
    #[serde(default, deserialize_with = "offset")]
    pub offset: usize,
}

/// `GET /api/sweeps/{id}/compare.svg`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComparePlotQuery {
    /// `baseline`: the name of the baseline to compare with (required; the handler says so).
    #[serde(default)]
    pub baseline: Option<String>,
    /// `x`: a numeric varied parameter (default: the first by name).
    #[serde(default)]
    pub x: Option<String>,
    /// `y`: a compared output (default `mean_thrust_gf`).
    #[serde(default)]
    pub y: Option<String>,
}

/// `GET /api/sweeps/{id}/feasibility`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeasibilityQuery {
    /// `weight_g`: the vehicle weight, g, positive; None uses each design's own mass.
    #[serde(default, deserialize_with = "positive_mass")]
    pub weight_g: Option<f64>,
    /// `margin_pct`: thrust reserve over the weight needed to climb, per cent (default 0).
    #[serde(default, deserialize_with = "non_negative")]
    pub margin_pct: f64,
}

/// `GET /api/sweeps/{id}/plot.svg`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotQuery {
    /// `x`: the varied numeric parameter on the horizontal axis (default: the first).
    #[serde(default)]
    pub x: Option<String>,
    /// `y`: the output on the vertical axis (default `mean_thrust_gf`).
    #[serde(default)]
    pub y: Option<String>,
    /// `series`: a varied parameter with a line per value (default: a line per combination of
    /// the other varied parameters).
    #[serde(default)]
    pub series: Option<String>,
    /// `weight_g`: a weight, g, drawn as a horizontal line; positive, as for feasibility.
    #[serde(default, deserialize_with = "positive_mass")]
    pub weight_g: Option<f64>,
    /// `status`: only points with this status, as for results.
    #[serde(default, deserialize_with = "variant")]
    pub status: Option<PointStatus>,
    /// `filter`: as for results; the plot shows the points the table shows.
    #[serde(default, rename = "filter", deserialize_with = "filters")]
    pub filters: Vec<Filter>,
}

/// `GET /api/sweeps/{id}/margin.svg`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarginQuery {
    /// `x`: the varied numeric parameter across (default: the first).
    #[serde(default)]
    pub x: Option<String>,
    /// `y`: the varied numeric parameter up (default: the first other than x).
    #[serde(default)]
    pub y: Option<String>,
    /// `weight_g`: the weight the margin is taken against, g, positive (default 23.2, the
    /// paper's vehicle).
    #[serde(default, deserialize_with = "positive_mass")]
    pub weight_g: Option<f64>,
    /// `status`: as for results.
    #[serde(default, deserialize_with = "variant")]
    pub status: Option<PointStatus>,
    /// `filter`: as for results.
    #[serde(default, rename = "filter", deserialize_with = "filters")]
    pub filters: Vec<Filter>,
}

/// `GET /api/sweeps/{id}/moments.svg`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MomentsQuery {
    /// `x`: the varied numeric parameter on the horizontal axis (default: the first control
    /// input varied, else the first).
    #[serde(default)]
    pub x: Option<String>,
    /// `status`: as for results.
    #[serde(default, deserialize_with = "variant")]
    pub status: Option<PointStatus>,
    /// `filter`: as for results.
    #[serde(default, rename = "filter", deserialize_with = "filters")]
    pub filters: Vec<Filter>,
}

/// `GET /api/points/{hash}/history.svg`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HistoryQuery {
    /// `channel`: `thrust_gf` (the default), `moments`, `tip_displacement_mm`, `pitch_75_deg`
    /// or `tip_angular_velocity_rad_s`.
    #[serde(default)]
    pub channel: Option<String>,
}

/// The points a plot shows: those the results table shows with the same status and filters.
pub fn plot_selection(status: Option<PointStatus>, filters: &[Filter]) -> Selection {
    Selection {
        status,
        filters: filters.to_vec(),
        sort: None,
        order: Order::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::results::FilterOp;

    fn rejected<T: DeserializeOwned + std::fmt::Debug>(raw: &str) -> (String, String) {
        let e = parse::<T>(raw).expect_err("rejected");
        assert_eq!(e.status, axum::http::StatusCode::BAD_REQUEST);
        (e.field.unwrap_or_default(), e.message)
    }

    #[test]
    fn results_queries_parse_into_their_fields() {
        let q: ResultsQuery = parse(
            "status=done&filter=frequency_hz:ge:10,power_mw:lt:3&filter=rigid_wing:eq:1\
             &sort=mean_thrust_gf&order=desc&limit=1e2&offset=%204&format=csv&limit=50",
        )
        .expect("query");
        assert_eq!(q.status, Some(PointStatus::Done));
        assert_eq!(q.filters.len(), 3);
        assert_eq!(q.filters[1].op, FilterOp::Lt);
        assert_eq!(q.sort.as_deref(), Some("mean_thrust_gf"));
        assert_eq!(q.order, Some(Order::Desc));
        // The last of a repeated key counts; numbers may be written with an exponent or blanks.
        assert_eq!((q.limit, q.offset), (50, 4));
        assert_eq!(q.format, Some(Format::Csv));
        let q: ResultsQuery = parse("").expect("query");
        assert_eq!((q.limit, q.offset, q.filters.len()), (1000, 0, 0));
    }

    #[test]
    fn rejections_name_the_key() {
        assert_eq!(
            rejected::<ResultsQuery>("format=xml&colour=red"),
            (
                "colour".into(),
                "unknown query parameter; allowed: status, filter, sort, order, limit, offset, format"
                    .into()
            )
        );
        assert_eq!(
            rejected::<ResultsQuery>("status=lost"),
            (
                "status".into(),
                "'lost' is not one of queued, running, done, failed, cancelled".into()
            )
        );
        assert_eq!(
            rejected::<ResultsQuery>("order=up"),
            ("order".into(), "'up' is not asc or desc".into())
        );
        assert_eq!(
            rejected::<ResultsQuery>("limit=0"),
            ("limit".into(), "must be an integer from 1 to 100000".into())
        );
        assert_eq!(
            rejected::<ResultsQuery>("offset=1.5"),
            ("offset".into(), "must be a non-negative integer".into())
        );
        assert_eq!(rejected::<ResultsQuery>("filter=a>1").0, "filter");
        assert_eq!(
            rejected::<FeasibilityQuery>("weight_g=NaN"),
            ("weight_g".into(), "'NaN' is not a finite number".into())
        );
        assert_eq!(
            rejected::<FeasibilityQuery>("weight_g=0").1,
            "must be a positive mass in grams"
        );
        assert_eq!(
            rejected::<FeasibilityQuery>("margin_pct=-1").1,
            "must be zero or positive"
        );
        assert_eq!(
            rejected::<SweepsQuery>("status=done"),
            (
                "status".into(),
                "'done' is not one of queued, running, completed, cancelled".into()
            )
        );
        assert_eq!(
            rejected::<SweepsQuery>("tag=a%00b"),
            ("tag".into(), "must not contain control characters".into())
        );
        // Plots take the weight by feasibility's rule, and the results' filters.
        assert_eq!(
            rejected::<PlotQuery>("weight_g=-1e308").1,
            "must be a positive mass in grams"
        );
        assert_eq!(
            rejected::<MarginQuery>("weight_g=0").1,
            "must be a positive mass in grams"
        );
        let q: PlotQuery =
            parse("weight_g=2&x=frequency_hz&filter=aspect_ratio:gt:4&status=done").expect("query");
        assert_eq!(
            (q.weight_g, q.x.as_deref(), q.y, q.filters.len(), q.status),
            (
                Some(2.0),
                Some("frequency_hz"),
                None,
                1,
                Some(PointStatus::Done)
            )
        );
    }
}
