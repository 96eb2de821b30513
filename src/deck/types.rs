//! The serde types of a model deck (docs/deck.md), one per table, each rejecting unknown keys; the
//! kinds of analysis and joint are tagged enums so that a key foreign to a kind is a parse error
//! that names it. Validation and translation live in the other `deck` files.

use serde::de::{DeserializeOwned, Deserializer, Error as _};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Deck {
    #[serde(default)]
    pub title: String,
    #[serde(default)]
    pub gravity: [f64; 3],
    #[serde(deserialize_with = "analysis_by_keys")]
    pub analysis: AnalysisDeck,
    #[serde(default, rename = "beam")]
    pub beams: Vec<BeamDeck>,
    #[serde(default, rename = "body")]
    pub bodies: Vec<BodyDeck>,
    #[serde(default, rename = "point_mass")]
    pub point_masses: Vec<PointMassDeck>,
    #[serde(default, rename = "joint", deserialize_with = "joints_by_keys")]
    pub joints: Vec<JointDeck>,
    #[serde(default, rename = "load")]
    pub loads: Vec<LoadDeck>,
    #[serde(default, rename = "distributed_load")]
    pub distributed_loads: Vec<DistributedLoadDeck>,
    #[serde(default, rename = "probe")]
    pub probes: Vec<ProbeDeck>,
    /// The air seen by lifting surfaces.
    pub air: Option<AirDeck>,
    #[serde(default, rename = "aero")]
    pub surfaces: Vec<AeroDeck>,
    #[serde(default, rename = "aero_probe")]
    pub aero_probes: Vec<AeroProbeDeck>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AirDeck {
    #[serde(default = "default_air_density")]
    pub density: f64,
    #[serde(default)]
    pub velocity: [f64; 3],
    #[serde(default)]
    pub gust_velocity: [f64; 3],
    pub gust_time: Option<TimeDeck>,
}

pub(crate) fn default_air_density() -> f64 {
    1.225
}

/// A table along the span (s/L, value) or a constant.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum SpanTable {
    Constant(f64),
    Table(Vec<[f64; 2]>),
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AeroDeck {
    pub name: String,
    pub beam: String,
    #[serde(default = "default_stations")]
    pub stations: usize,
    pub chord: SpanTable,
    pub twist_deg: Option<SpanTable>,
    /// Position of the beam's reference line along the chord, fraction from the leading edge.
    #[serde(default)]
    pub reference_line_chord_fraction: f64,
    #[serde(default)]
    pub coefficients: CoefficientsDeck,
    #[serde(default = "default_inflow_states")]
    pub inflow_states: usize,
    pub wake_speed_floor: Option<f64>,
    /// What drives the inflow states: `kinematic` (Peters' w₃/₄) or `circulation`.
    #[serde(default)]
    pub wake_forcing: crate::aero::section::WakeForcing,
    /// +1: the aerofoil's upper normal is section axis 3; −1: the opposite (chord = axis 2).
    #[serde(default = "default_normal_sign")]
    pub normal_sign: i32,
}

fn default_normal_sign() -> i32 {
    1
}

fn default_stations() -> usize {
    125
}

fn default_inflow_states() -> usize {
    6
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AeroProbeDeck {
    pub name: String,
    pub aero: String,
    /// Fraction of the span (s/L); the nearest station is recorded.
    pub s: f64,
}

/// `[analysis]`, by its `type`; serde rejects a key that does not apply to that type.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum AnalysisDeck {
    Static(StaticDeck),
    Dynamic(DynamicDeck),
    Modal(ModalDeck),
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StaticDeck {
    pub load_steps: Option<usize>,
    pub max_cutbacks: Option<usize>,
    pub time: Option<f64>,
    pub max_iterations: Option<usize>,
    pub tolerance: Option<f64>,
}

/// `t_end` and `dt` are options so that a missing one is reported as required by the analysis.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicDeck {
    pub t_end: Option<f64>,
    pub dt: Option<f64>,
    pub rho_inf: Option<f64>,
    pub output_every: Option<usize>,
    pub max_iterations: Option<usize>,
    pub tolerance: Option<f64>,
}

/// The static keys apply when `about = "static"`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModalDeck {
    pub modes: Option<usize>,
    pub about: Option<String>,
    pub load_steps: Option<usize>,
    pub max_cutbacks: Option<usize>,
    pub time: Option<f64>,
    pub max_iterations: Option<usize>,
    pub tolerance: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ArcDeck {
    pub center: [f64; 3],
    pub radius: Option<f64>,
    pub start: [f64; 3],
    pub sweep_deg: f64,
    pub normal: [f64; 3],
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BeamDeck {
    pub name: String,
    pub points: Option<Vec<[f64; 3]>>,
    pub arc: Option<ArcDeck>,
    pub elements: usize,
    pub section_axis2: Option<[f64; 3]>,
    #[serde(default)]
    pub twist_deg: Vec<f64>,
    pub section: SectionDeck,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum Damping {
    Uniform(f64),
    PerStrain([f64; 6]),
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct SectionDeck {
    pub EA: Option<f64>,
    pub GA2: Option<f64>,
    pub GA3: Option<f64>,
    pub GJ: Option<f64>,
    pub EI2: Option<f64>,
    pub EI3: Option<f64>,
    pub mass_per_length: Option<f64>,
    /// Per unit length about the mass centre: polar, about axis 2, about axis 3.
    pub inertia: Option<[f64; 3]>,
    /// Mass-centre offset in the section (axes 2 and 3).
    pub mass_centre: Option<[f64; 2]>,
    pub stiffness: Option<[[f64; 6]; 6]>,
    pub mass: Option<[[f64; 6]; 6]>,
    pub damping: Option<Damping>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum InertiaDeck {
    Principal([f64; 3]),
    Full([[f64; 3]; 3]),
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OrientationDeck {
    pub axis: [f64; 3],
    pub angle_deg: f64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BodyDeck {
    pub name: String,
    pub mass: f64,
    pub inertia: InertiaDeck,
    /// Mass centre, global.
    pub position: [f64; 3],
    /// The body's reference point (its node), global; default: the mass centre.
    pub reference: Option<[f64; 3]>,
    pub orientation: Option<OrientationDeck>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PointMassDeck {
    pub at: String,
    pub mass: f64,
    /// Mass-centre offset from the connection point, global axes of the reference configuration.
    #[serde(default)]
    pub offset: [f64; 3],
    /// About its own centre, global axes; default: none (a point mass).
    pub inertia: Option<InertiaDeck>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionDeck {
    Sinusoid {
        amplitude_deg: f64,
        frequency_hz: f64,
        #[serde(default)]
        phase_deg: f64,
        #[serde(default)]
        offset_deg: f64,
        #[serde(default)]
        ramp_s: f64,
    },
    Rate {
        rate_rad_s: f64,
        #[serde(default)]
        ramp_s: f64,
    },
    Table {
        points_deg: Vec<[f64; 2]>,
        #[serde(default)]
        ramp_s: f64,
    },
}

/// `[[joint]]`, by its `type`; serde rejects a key that does not apply to that type.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum JointDeck {
    Clamp(JointPoints),
    Rigid(JointPoints),
    Spherical(JointPoints),
    Revolute(RevoluteDeck),
}

/// What every joint names: the two connection points and the hinge point.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct JointPoints {
    pub name: Option<String>,
    pub a: String,
    pub b: String,
    pub at: Option<[f64; 3]>,
}

/// The joint points repeated rather than flattened: serde's `flatten` disables
/// `deny_unknown_fields`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RevoluteDeck {
    pub name: Option<String>,
    pub a: String,
    pub b: String,
    pub at: Option<[f64; 3]>,
    /// An option so that a missing axis is reported as required by a revolute joint.
    pub axis: Option<[f64; 3]>,
    pub prescribed: Option<MotionDeck>,
    pub stiffness: Option<f64>,
    pub damping: Option<f64>,
}

impl JointDeck {
    /// The connection points and hinge point, whatever the type.
    pub fn points(&self) -> JointPoints {
        match self {
            JointDeck::Clamp(p) | JointDeck::Rigid(p) | JointDeck::Spherical(p) => p.clone(),
            JointDeck::Revolute(r) => JointPoints {
                name: r.name.clone(),
                a: r.a.clone(),
                b: r.b.clone(),
                at: r.at,
            },
        }
    }
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TimeDeck {
    Constant,
    Ramp {
        duration: f64,
    },
    Step {
        at: f64,
    },
    Sinusoid {
        amplitude: f64,
        frequency_hz: f64,
        #[serde(default)]
        phase_deg: f64,
        #[serde(default)]
        offset: f64,
    },
    Table {
        points: Vec<[f64; 2]>,
    },
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LoadDeck {
    pub at: String,
    pub force: Option<[f64; 3]>,
    pub moment: Option<[f64; 3]>,
    #[serde(default)]
    pub follower: bool,
    pub time: Option<TimeDeck>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DistributedLoadDeck {
    pub beam: String,
    pub force_per_length: Option<[f64; 3]>,
    pub moment_per_length: Option<[f64; 3]>,
    pub time: Option<TimeDeck>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeDeck {
    pub name: String,
    pub at: String,
}

/// A coefficient model by name, or a table (built by `deck::coefficients`).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum CoefficientsDeck {
    Named(String),
    Table { table: Vec<[f64; 4]> },
}

impl Default for CoefficientsDeck {
    fn default() -> Self {
        CoefficientsDeck::Named("thin_airfoil".into())
    }
}

// Tagged enums buffer their table before reading it, so a value of the wrong type would be
// reported against the whole table, not its key. Each tagged table is therefore first read into
// a flat struct of every key any kind accepts (which types each value where the parser can still
// point at it), then handed to the tagged enum, whose variants reject the keys foreign to the kind.
// The hand-over goes through a `toml::Value`, which keeps non-finite numbers for the checks.

/// Every key of `[analysis]`, of any type.
#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct AnalysisKeys {
    #[serde(rename = "type")]
    kind: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    load_steps: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_cutbacks: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    time: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    t_end: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    dt: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rho_inf: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    output_every: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    modes: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    about: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_iterations: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tolerance: Option<f64>,
}

/// Every key of a `[[joint]]`, of any type.
#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct JointKeys {
    #[serde(skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    #[serde(rename = "type")]
    kind: String,
    a: String,
    b: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    at: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    axis: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    prescribed: Option<MotionDeck>,
    #[serde(skip_serializing_if = "Option::is_none")]
    stiffness: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    damping: Option<f64>,
}

/// The tagged form of `keys`; the error names the table (`table`) and the key.
fn by_kind<K: Serialize, T: DeserializeOwned>(table: &str, keys: &K) -> Result<T, String> {
    toml::Value::try_from(keys)
        .map_err(|e| e.to_string())?
        .try_into()
        .map_err(|e: toml::de::Error| format!("{table}: {}", e.message()))
}

fn analysis_by_keys<'de, D: Deserializer<'de>>(d: D) -> Result<AnalysisDeck, D::Error> {
    by_kind("analysis", &AnalysisKeys::deserialize(d)?).map_err(D::Error::custom)
}

fn joints_by_keys<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<JointDeck>, D::Error> {
    Vec::<JointKeys>::deserialize(d)?
        .iter()
        .enumerate()
        .map(|(i, k)| by_kind(&format!("joint[{i}]"), k).map_err(D::Error::custom))
        .collect()
}
