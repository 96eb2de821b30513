//! What a solve produced, as stored: the one definition of the result columns. The
//! `result_columns!` table below gives, per column, its name, Rust type and, for the numeric
//! outputs that results can be filtered, sorted, plotted and exported on, their place in that
//! list; from it come the `ResultRecord` struct (and so its JSON), the select list, the insert and
//! its binds, the row read, `OUTPUTS` and `OUTPUT_FIELDS`. The SQL texts are built once from
//! these constant names; nothing a request sends reaches them.

use std::sync::LazyLock;

use sqlx::any::{AnyArguments, AnyRow};
use sqlx::query::Query;
use sqlx::{Any, Row};

use super::Result;

/// A Rust type stored in one result column.
trait Column: Sized {
    fn bind<'q>(
        &'q self,
        query: Query<'q, Any, AnyArguments<'q>>,
    ) -> Query<'q, Any, AnyArguments<'q>>;
    fn read(row: &AnyRow, name: &str) -> Result<Self>;
}

/// Types both backends bind and read as they are.
macro_rules! native_column {
    ($($t:ty),*) => {$(
        impl Column for $t {
            fn bind<'q>(
                &'q self,
                query: Query<'q, Any, AnyArguments<'q>>,
            ) -> Query<'q, Any, AnyArguments<'q>> {
                query.bind(*self)
            }
            fn read(row: &AnyRow, name: &str) -> Result<Self> {
                Ok(row.try_get(name)?)
            }
        }
    )*};
}

native_column!(f64, i64);

/// Booleans are integer columns (0 or 1): both backends read them back the same way.
impl Column for bool {
    fn bind<'q>(
        &'q self,
        query: Query<'q, Any, AnyArguments<'q>>,
    ) -> Query<'q, Any, AnyArguments<'q>> {
        query.bind(i64::from(*self))
    }
    fn read(row: &AnyRow, name: &str) -> Result<Self> {
        Ok(row.try_get::<i64, _>(name)? != 0)
    }
}

/// A float in a nullable column: rows from before the column existed read as None. The bind is
/// always a float (a bound NULL would change the statement's parameter type on PostgreSQL; see
/// the module doc of `store`), NaN for None, which SQLite stores as NULL.
impl Column for Option<f64> {
    fn bind<'q>(
        &'q self,
        query: Query<'q, Any, AnyArguments<'q>>,
    ) -> Query<'q, Any, AnyArguments<'q>> {
        query.bind(self.unwrap_or(f64::NAN))
    }
    fn read(row: &AnyRow, name: &str) -> Result<Self> {
        Ok(row.try_get::<Option<f64>, _>(name)?.filter(|v| !v.is_nan()))
    }
}

impl Column for String {
    fn bind<'q>(
        &'q self,
        query: Query<'q, Any, AnyArguments<'q>>,
    ) -> Query<'q, Any, AnyArguments<'q>> {
        query.bind(self.as_str())
    }
    fn read(row: &AnyRow, name: &str) -> Result<Self> {
        Ok(row.try_get(name)?)
    }
}

/// Text in a nullable column: rows from before the column existed read as None. The bind is
/// always text, empty for None, which reads back as None.
impl Column for Option<String> {
    fn bind<'q>(
        &'q self,
        query: Query<'q, Any, AnyArguments<'q>>,
    ) -> Query<'q, Any, AnyArguments<'q>> {
        query.bind(self.as_deref().unwrap_or(""))
    }
    fn read(row: &AnyRow, name: &str) -> Result<Self> {
        Ok(row
            .try_get::<Option<String>, _>(name)?
            .filter(|v| !v.is_empty()))
    }
}

/// A column type that can be an output: a number.
pub trait OutputValue: Copy {
    /// The value as a float, as filters, sorts, plots and the CSV compare it.
    fn to_f64(self) -> f64;
}

impl OutputValue for f64 {
    fn to_f64(self) -> f64 {
        self
    }
}

impl OutputValue for Option<f64> {
    fn to_f64(self) -> f64 {
        self.unwrap_or(f64::NAN)
    }
}

impl OutputValue for i64 {
    fn to_f64(self) -> f64 {
        // Counts far below 2^53: exact.
        self as f64
    }
}

/// A numeric output of a result, by name.
#[derive(Clone, Copy)]
pub struct Output {
    /// The column and JSON field name, e.g. `mean_thrust_gf`.
    pub name: &'static str,
    /// Reads the output from a result.
    pub value: fn(&ResultRecord) -> f64,
}

impl std::fmt::Debug for Output {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name)
    }
}

macro_rules! result_columns {
    ($( $(#[doc = $doc:literal])* $name:ident: $ty:ty $(=> output $rank:literal)? ),+ $(,)?) => {
        /// What a solve produced, as stored.
        #[derive(Debug, Clone, Default, PartialEq, serde::Serialize, utoipa::ToSchema)]
        pub struct ResultRecord {
            /// The solver version that computed the result.
            pub solver_version: String,
            $( $(#[doc = $doc])* pub $name: $ty, )+
            /// The last cycle's histories as JSON, when stored; answered only by
            /// `GET /api/points/{hash}`, as `history`.
            #[serde(skip)]
            pub history_json: Option<String>,
            /// The periodic state the run ended in (`vehicle::periodic`'s byte form), kept for
            /// the neighbours of a warm-start sweep's point; never read back into a record.
            #[serde(skip)]
            pub end_state: Option<Vec<u8>>,
        }

        /// The value columns in table order (the key and the history are not among them).
        const VALUE_COLUMNS: &[&str] = &[$( stringify!($name) ),+];

        const OUTPUT_COUNT: usize = [$( $( $rank, )? )+].len();

        /// The numeric outputs in their listed order (CSV columns, error messages).
        pub const OUTPUTS: [Output; OUTPUT_COUNT] = {
            let mut table = [Output { name: "", value: |_| f64::NAN }; OUTPUT_COUNT];
            $( $(
                table[$rank] = Output {
                    name: stringify!($name),
                    value: |r: &ResultRecord| OutputValue::to_f64(r.$name),
                };
            )? )+
            // Every place taken once: a repeated or skipped rank leaves a gap.
            let mut i = 0;
            while i < OUTPUT_COUNT {
                assert!(!table[i].name.is_empty(), "output ranks must be 0, 1, … without gaps");
                i += 1;
            }
            table
        };

        fn bind_values<'q>(
            record: &'q ResultRecord,
            query: Query<'q, Any, AnyArguments<'q>>,
        ) -> Query<'q, Any, AnyArguments<'q>> {
            let query = query;
            $( let query = Column::bind(&record.$name, query); )+
            query
        }

        fn read_values(row: &AnyRow, solver_version: String) -> Result<ResultRecord> {
            Ok(ResultRecord {
                solver_version,
                $( $name: Column::read(row, stringify!($name))?, )+
                history_json: None,
                end_state: None,
            })
        }
    };
}

result_columns! {
    /// Mean thrust over the last cycle, gf: the vertical (z) aerodynamic force on both wings.
    mean_thrust_gf: f64 => output 0,
    /// Mean aerodynamic roll moment (about x, forward) over the last cycle, N·mm.
    mean_roll_nmm: f64 => output 1,
    /// Mean aerodynamic pitch moment (about y, right) over the last cycle, N·mm.
    mean_pitch_nmm: f64 => output 2,
    /// Mean aerodynamic yaw moment (about z, up) over the last cycle, N·mm.
    mean_yaw_nmm: f64 => output 3,
    /// Largest magnitude of the roll moment over the last cycle, N·mm.
    peak_roll_nmm: f64 => output 4,
    /// Largest magnitude of the pitch moment over the last cycle, N·mm.
    peak_pitch_nmm: f64 => output 5,
    /// Largest magnitude of the yaw moment over the last cycle, N·mm.
    peak_yaw_nmm: f64 => output 6,
    /// Mean aerodynamic power over the last cycle, mW.
    power_mw: f64 => output 7,
    /// Largest distance of the right rod tip from its rigid-flapping position, mm (0 for a
    /// rigid wing).
    tip_displacement_mm: f64 => output 8,
    /// Half the peak-to-peak passive pitch of the right main wing at 75 % span, deg.
    pitch_amplitude_deg: f64 => output 9,
    /// Mean effective angle of attack (magnitude) of the right wing at 75 % span where the
    /// stroke angle changes sign, deg.
    mid_stroke_aoa_deg: f64 => output 10,
    /// Mean geometric angle of attack of the right wing at 75 % span where the stroke angle
    /// changes sign: between the chord and the velocity the stroke alone gives that point, deg
    /// (null for results of solver versions that did not compute it).
    mid_stroke_geometric_aoa_deg: Option<f64> => output 11,
    /// Largest speed of the right rod tip relative to the hub over the last cycle (its elastic
    /// velocity), m/s (null for results of solver versions that did not compute it).
    tip_bending_velocity_m_s: Option<f64> => output 12,
    /// Mass of both wings (rods and main wings), g.
    wing_mass_g: f64 => output 13,
    /// Mass of the whole vehicle: mechanism, control and payload plus both wings, g.
    vehicle_mass_g: f64 => output 14,
    /// Flapping cycles run.
    cycles: i64 => output 16,
    /// Time steps taken.
    steps: i64,
    /// Full Newton iterations over all steps.
    newton_iterations: i64,
    /// Whether the cycle-mean thrust became periodic within the design's `max_cycles`.
    periodic: bool,
    /// Wall time of the solve, s.
    solve_s: f64 => output 15,
    /// The solver's warnings (e.g. not periodic), joined with `; `; empty when none.
    warnings: String,
    /// The worker process that solved it (its lease owner name: host, process id, start time);
    /// null for results stored before workers were recorded.
    worker: Option<String>,
    /// The hash of the point whose periodic state the run started from (a warm start); null for
    /// a start from rest.
    warm_start_from: Option<String>,
}

/// The numeric outputs of a result by name: what results can be filtered and sorted on.
pub const OUTPUT_FIELDS: [&str; OUTPUT_COUNT] = {
    let mut names = [""; OUTPUT_COUNT];
    let mut i = 0;
    while i < OUTPUT_COUNT {
        names[i] = OUTPUTS[i].name;
        i += 1;
    }
    names
};

/// The outputs a design regression compares: every numeric output but the wall time, which no two
/// runs share.
pub fn compared_output_names() -> Vec<&'static str> {
    OUTPUT_FIELDS
        .iter()
        .copied()
        .filter(|name| *name != "solve_s")
        .collect()
}

impl ResultRecord {
    /// The outputs a regression compares, by name; one that is not finite (an output this
    /// result's solver version did not compute) is left out.
    pub fn compared_outputs(&self) -> std::collections::BTreeMap<String, f64> {
        compared_output_names()
            .into_iter()
            .filter_map(|name| {
                let v = self.output(name)?;
                v.is_finite().then(|| (name.to_string(), v))
            })
            .collect()
    }

    /// A numeric output by name; None for a name that is not one.
    pub fn output(&self, name: &str) -> Option<f64> {
        OUTPUTS
            .iter()
            .find(|o| o.name == name)
            .map(|o| (o.value)(self))
    }
}

/// The result columns of a select over `results r`, the version aliased so that a left join that
/// found no result reads as a null `r_version`.
pub(super) static SELECT_LIST: LazyLock<String> = LazyLock::new(|| {
    let mut list = String::from("r.solver_version AS r_version");
    for name in VALUE_COLUMNS {
        list.push_str(", r.");
        list.push_str(name);
    }
    list
});

/// Inserts a result once: `$1` the point hash, `$2` the version, then the value columns, then
/// the history, the creation time and whether there is a history (nullable columns are written
/// through a CASE on a flag; see the module doc of `store`).
static INSERT: LazyLock<String> = LazyLock::new(|| {
    let n = VALUE_COLUMNS.len();
    let placeholders: Vec<String> = (3..3 + n).map(|i| format!("${i}")).collect();
    format!(
        "INSERT INTO results (point_hash, solver_version, {columns}, history_json, created_at) \
         VALUES ($1, $2, {values}, CASE WHEN ${flag} = 1 THEN ${history} END, ${created}) \
         ON CONFLICT (point_hash, solver_version) DO NOTHING",
        columns = VALUE_COLUMNS.join(", "),
        values = placeholders.join(", "),
        history = n + 3,
        created = n + 4,
        flag = n + 5,
    )
});

/// The insert of `result` for `hash`, created at `now`, its values bound.
pub(super) fn insert<'q>(
    hash: &'q str,
    result: &'q ResultRecord,
    now: f64,
) -> Query<'q, Any, AnyArguments<'q>> {
    let query = sqlx::query(INSERT.as_str())
        .bind(hash)
        .bind(result.solver_version.as_str());
    bind_values(result, query)
        .bind(result.history_json.as_deref().unwrap_or_default())
        .bind(now)
        .bind(i64::from(result.history_json.is_some()))
}

/// The result in a row selected with [`SELECT_LIST`] (and `r.history_json` when `with_history`);
/// None when the row has no result (a left join that found none).
pub(super) fn read(row: &AnyRow, with_history: bool) -> Result<Option<ResultRecord>> {
    let Some(solver_version) = row.try_get::<Option<String>, _>("r_version")? else {
        return Ok(None);
    };
    let mut record = read_values(row, solver_version)?;
    if with_history {
        record.history_json = row.try_get("history_json")?;
    }
    Ok(Some(record))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_keep_their_listed_order() {
        assert_eq!(OUTPUT_FIELDS.len(), 17);
        assert_eq!(OUTPUT_FIELDS[0], "mean_thrust_gf");
        assert_eq!(
            &OUTPUT_FIELDS[10..13],
            [
                "mid_stroke_aoa_deg",
                "mid_stroke_geometric_aoa_deg",
                "tip_bending_velocity_m_s"
            ]
        );
        assert_eq!(
            &OUTPUT_FIELDS[14..],
            ["vehicle_mass_g", "solve_s", "cycles"]
        );
    }

    #[test]
    fn outputs_read_their_fields() {
        let r = ResultRecord {
            mean_thrust_gf: 12.5,
            cycles: 4,
            solve_s: 0.25,
            ..ResultRecord::default()
        };
        assert_eq!(r.output("mean_thrust_gf"), Some(12.5));
        assert_eq!(r.output("cycles"), Some(4.0));
        assert_eq!(r.output("solve_s"), Some(0.25));
        // Stored but not an output.
        assert_eq!(r.output("steps"), None);
        assert_eq!(r.output("warnings"), None);
    }

    #[test]
    fn the_insert_numbers_every_column_once() {
        let n = VALUE_COLUMNS.len();
        assert_eq!(n, 23);
        assert!(
            INSERT.contains("$25, CASE WHEN $28 = 1 THEN $26 END, $27)"),
            "{}",
            *INSERT
        );
        assert!(INSERT.starts_with(
            "INSERT INTO results (point_hash, solver_version, mean_thrust_gf, mean_roll_nmm,"
        ));
        assert!(
            SELECT_LIST.ends_with("r.solve_s, r.warnings, r.worker, r.warm_start_from"),
            "{}",
            *SELECT_LIST
        );
    }
}
