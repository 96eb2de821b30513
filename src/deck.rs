//! Model decks: the documented TOML/JSON input format (docs/deck.md) that describes a model and an
//! analysis. This module owns parsing and validation (every error names the key, the problem and
//! what was expected) and the translation into a solver [`Model`] plus analysis settings.

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::solver::analysis::{DynamicSettings, NewtonSettings, StaticSettings};
use crate::solver::error::ModelError;
use crate::solver::functions::{Motion, MotionKind, Table, TimeFunction};
use crate::solver::model::{
    BeamSpec, DistributedLoad, Endpoint, Joint, JointKind, Model, PointLoad, ReferenceLine, Section,
};

/// The parser's message (with line and column) is part of the Display text, so the variants carry
/// no separate `source` that error reporters would print a second time.
#[derive(Debug, Error)]
pub enum DeckError {
    #[error("cannot parse the deck as TOML: {0}")]
    Toml(toml::de::Error),
    #[error("cannot parse the deck as JSON: {0}")]
    Json(serde_json::Error),
    #[error("invalid deck: {0}")]
    Invalid(ModelError),
}

impl From<toml::de::Error> for DeckError {
    fn from(e: toml::de::Error) -> Self {
        DeckError::Toml(e)
    }
}

impl From<serde_json::Error> for DeckError {
    fn from(e: serde_json::Error) -> Self {
        DeckError::Json(e)
    }
}

impl From<ModelError> for DeckError {
    fn from(e: ModelError) -> Self {
        DeckError::Invalid(e)
    }
}

pub(crate) fn invalid(what: impl Into<String>, problem: impl Into<String>) -> DeckError {
    DeckError::Invalid(ModelError::invalid(what, problem))
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Deck {
    #[serde(default)]
    pub title: String,
    #[serde(default)]
    pub gravity: [f64; 3],
    pub analysis: AnalysisDeck,
    #[serde(default, rename = "beam")]
    pub beams: Vec<BeamDeck>,
    #[serde(default, rename = "body")]
    pub bodies: Vec<BodyDeck>,
    #[serde(default, rename = "point_mass")]
    pub point_masses: Vec<PointMassDeck>,
    #[serde(default, rename = "joint")]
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

fn default_air_density() -> f64 {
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
    pub coefficients: crate::section_deck::CoefficientsDeck,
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

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisDeck {
    #[serde(rename = "type")]
    pub kind: String,
    pub load_steps: Option<usize>,
    pub max_cutbacks: Option<usize>,
    pub time: Option<f64>,
    pub t_end: Option<f64>,
    pub dt: Option<f64>,
    pub rho_inf: Option<f64>,
    pub output_every: Option<usize>,
    pub modes: Option<usize>,
    pub about: Option<String>,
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

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct JointDeck {
    pub name: Option<String>,
    #[serde(rename = "type")]
    pub kind: String,
    pub a: String,
    pub b: String,
    pub at: Option<[f64; 3]>,
    pub axis: Option<[f64; 3]>,
    pub prescribed: Option<MotionDeck>,
    pub stiffness: Option<f64>,
    pub damping: Option<f64>,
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

/// The analysis a deck asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Analysis {
    Static(StaticSettings),
    Dynamic {
        settings: DynamicSettings,
        output_every: usize,
    },
    Modal {
        modes: usize,
        /// Some: linearise about the static state reached with these settings.
        about_static: Option<StaticSettings>,
    },
}

/// A validated lifting surface, ready to become a load provider.
#[derive(Debug, Clone)]
pub struct SurfaceDeck {
    pub spec: crate::aero::surface::SurfaceSpec,
    pub coefficients: crate::section_deck::CoefficientsDeck,
}

/// A validated deck: the model, its analysis, its probes (name → node), its lifting surfaces and
/// their probes (name → surface index, station index).
#[derive(Debug, Clone)]
pub struct ModelDeck {
    pub title: String,
    pub model: Model,
    pub analysis: Analysis,
    pub probes: BTreeMap<String, usize>,
    pub air: crate::aero::surface::Air,
    pub surfaces: Vec<SurfaceDeck>,
    pub aero_probes: BTreeMap<String, (usize, usize)>,
}

fn span_function(what: &str, t: &SpanTable) -> Result<Table, DeckError> {
    match t {
        SpanTable::Constant(v) => {
            Table::new(&[[0.0, *v], [1.0, *v]], what).map_err(DeckError::from)
        }
        SpanTable::Table(points) => {
            if points.iter().any(|p| !(0.0..=1.0).contains(&p[0])) {
                return Err(invalid(what, "span positions are fractions s/L in [0, 1]"));
            }
            Table::new(points, what).map_err(DeckError::from)
        }
    }
}

impl Deck {
    /// Parses TOML, or JSON when the text starts with '{'.
    pub fn parse(text: &str) -> Result<Self, DeckError> {
        if text.trim_start().starts_with('{') {
            Ok(serde_json::from_str(text)?)
        } else {
            Ok(toml::from_str(text)?)
        }
    }
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

pub(crate) fn finite(what: &str, v: f64) -> Result<f64, DeckError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(what, format!("must be a finite number, got {v}")))
    }
}

fn finite3(what: &str, a: &[f64; 3]) -> Result<Vector3<f64>, DeckError> {
    if a.iter().all(|v| v.is_finite()) {
        Ok(v3(*a))
    } else {
        Err(invalid(what, "all components must be finite numbers"))
    }
}

pub(crate) fn positive(what: &str, v: f64) -> Result<f64, DeckError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(what, format!("must be a positive number, got {v}")))
    }
}

pub(crate) fn non_negative(what: &str, v: f64) -> Result<f64, DeckError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(
            what,
            format!("must be a non-negative number, got {v}"),
        ))
    }
}

/// A connection point named in a deck.
#[derive(Debug, Clone, PartialEq)]
enum PointRef {
    Ground,
    Beam { beam: String, s: Station },
    Body(String),
}

#[derive(Debug, Clone, PartialEq)]
enum Station {
    Root,
    Tip,
    Arc(f64),
}

fn parse_point(what: &str, text: &str) -> Result<PointRef, DeckError> {
    if text == "ground" {
        return Ok(PointRef::Ground);
    }
    match text.split_once(':') {
        None => Ok(PointRef::Body(text.to_string())),
        Some((beam, where_)) => {
            let s = match where_ {
                "root" => Station::Root,
                "tip" => Station::Tip,
                other => match other.strip_prefix("s=").map(str::parse::<f64>) {
                    Some(Ok(s)) if s.is_finite() => Station::Arc(s),
                    _ => {
                        return Err(invalid(
                            what,
                            format!("'{text}': expected \"ground\", a body name, \"BEAM:root\", \"BEAM:tip\" or \"BEAM:s=<arc length>\""),
                        ))
                    }
                },
            };
            Ok(PointRef::Beam {
                beam: beam.to_string(),
                s,
            })
        }
    }
}

fn time_function(what: &str, t: &Option<TimeDeck>) -> Result<TimeFunction, DeckError> {
    Ok(match t {
        None | Some(TimeDeck::Constant) => TimeFunction::Constant,
        Some(TimeDeck::Ramp { duration }) => TimeFunction::Ramp {
            duration_s: non_negative(&format!("{what}.duration"), *duration)?,
        },
        Some(TimeDeck::Step { at }) => TimeFunction::Step { at_s: *at },
        Some(TimeDeck::Sinusoid {
            amplitude,
            frequency_hz,
            phase_deg,
            offset,
        }) => TimeFunction::Sinusoid {
            amplitude: *amplitude,
            frequency_hz: non_negative(&format!("{what}.frequency_hz"), *frequency_hz)?,
            phase_rad: phase_deg.to_radians(),
            offset: *offset,
        },
        Some(TimeDeck::Table { points }) => {
            TimeFunction::Table(Table::new(points, &format!("{what}.points"))?)
        }
    })
}

fn motion(what: &str, m: &MotionDeck) -> Result<Motion, DeckError> {
    Ok(match m {
        MotionDeck::Sinusoid {
            amplitude_deg,
            frequency_hz,
            phase_deg,
            offset_deg,
            ramp_s,
        } => Motion {
            kind: MotionKind::Sinusoid {
                amplitude_rad: amplitude_deg.to_radians(),
                frequency_hz: non_negative(&format!("{what}.frequency_hz"), *frequency_hz)?,
                phase_rad: phase_deg.to_radians(),
                offset_rad: offset_deg.to_radians(),
            },
            ramp_s: non_negative(&format!("{what}.ramp_s"), *ramp_s)?,
        },
        MotionDeck::Rate { rate_rad_s, ramp_s } => Motion {
            kind: MotionKind::Rate {
                rate_rad_s: *rate_rad_s,
            },
            ramp_s: non_negative(&format!("{what}.ramp_s"), *ramp_s)?,
        },
        MotionDeck::Table { points_deg, ramp_s } => {
            let rad: Vec<[f64; 2]> = points_deg
                .iter()
                .map(|p| [p[0], p[1].to_radians()])
                .collect();
            Motion {
                kind: MotionKind::Table(Table::new(&rad, &format!("{what}.points_deg"))?),
                ramp_s: non_negative(&format!("{what}.ramp_s"), *ramp_s)?,
            }
        }
    })
}

fn section(what: &str, s: &SectionDeck) -> Result<Section, DeckError> {
    let engineering = [s.EA, s.GA2, s.GA3, s.GJ, s.EI2, s.EI3];
    let stiffness = match (&s.stiffness, engineering.iter().any(Option::is_some)) {
        (Some(_), true) => {
            return Err(invalid(
                what,
                "give either EA..EI3 or a full `stiffness` matrix, not both",
            ))
        }
        (Some(k), false) => {
            let m = Matrix6::from_fn(|r, c| k[r][c]);
            if (m - m.transpose()).abs().max() > 1e-9 * m.abs().max() {
                return Err(invalid(format!("{what}.stiffness"), "must be symmetric"));
            }
            if m.iter().any(|v| !v.is_finite()) {
                return Err(invalid(
                    format!("{what}.stiffness"),
                    "entries must be finite",
                ));
            }
            if m.cholesky().is_none() {
                return Err(invalid(
                    format!("{what}.stiffness"),
                    "must be positive definite",
                ));
            }
            m
        }
        (None, _) => {
            let names = ["EA", "GA2", "GA3", "GJ", "EI2", "EI3"];
            let mut d = Vector6::zeros();
            for (i, (name, v)) in names.iter().zip(engineering).enumerate() {
                let v = v.ok_or_else(|| {
                    invalid(
                        format!("{what}.{name}"),
                        "is missing: give all of EA, GA2, GA3, GJ, EI2, EI3, or a 6×6 `stiffness`",
                    )
                })?;
                d[i] = positive(&format!("{what}.{name}"), v)?;
            }
            Matrix6::from_diagonal(&d)
        }
    };
    let engineering_mass =
        s.mass_per_length.is_some() || s.inertia.is_some() || s.mass_centre.is_some();
    let mass =
        match (&s.mass, engineering_mass) {
            (Some(_), true) => return Err(invalid(
                what,
                "give either mass_per_length/inertia/mass_centre or a full `mass` matrix, not both",
            )),
            (Some(m), false) => Matrix6::from_fn(|r, c| m[r][c]),
            (None, _) => {
                let mpl = non_negative(
                    &format!("{what}.mass_per_length"),
                    s.mass_per_length.unwrap_or(0.0),
                )?;
                let inertia = s.inertia.unwrap_or([0.0; 3]);
                for (i, v) in inertia.iter().enumerate() {
                    non_negative(&format!("{what}.inertia[{i}]"), *v)?;
                }
                let c = s.mass_centre.unwrap_or([0.0; 2]);
                let eta = Vector3::new(0.0, c[0], c[1]);
                let n = crate::solver::model::NodeInertia::from_centre(
                    mpl,
                    eta,
                    Matrix3::from_diagonal(&Vector3::new(inertia[0], inertia[1], inertia[2])),
                );
                let st = crate::solver::lie::skew(&n.first_moment);
                let mut m = Matrix6::zeros();
                m.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&(Matrix3::identity() * mpl));
                m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-st));
                m.fixed_view_mut::<3, 3>(3, 0).copy_from(&st);
                m.fixed_view_mut::<3, 3>(3, 3).copy_from(&n.inertia);
                m
            }
        };
    let damping_s = match &s.damping {
        None => Vector6::zeros(),
        Some(Damping::Uniform(m)) => {
            Vector6::from_element(non_negative(&format!("{what}.damping"), *m)?)
        }
        Some(Damping::PerStrain(m)) => {
            for (i, v) in m.iter().enumerate() {
                non_negative(&format!("{what}.damping[{i}]"), *v)?;
            }
            Vector6::from_column_slice(m)
        }
    };
    Ok(Section {
        stiffness,
        mass,
        damping_s,
        wagner: None,
    })
}

fn newton(a: &AnalysisDeck, defaults: NewtonSettings) -> Result<NewtonSettings, DeckError> {
    Ok(NewtonSettings {
        max_iterations: match a.max_iterations {
            Some(0) => return Err(invalid("analysis.max_iterations", "must be at least 1")),
            Some(n) => n,
            None => defaults.max_iterations,
        },
        tolerance: match a.tolerance {
            Some(t) => positive("analysis.tolerance", t)?,
            None => defaults.tolerance,
        },
    })
}

fn static_settings(a: &AnalysisDeck) -> Result<StaticSettings, DeckError> {
    let d = StaticSettings::default();
    Ok(StaticSettings {
        load_steps: match a.load_steps {
            Some(0) => return Err(invalid("analysis.load_steps", "must be at least 1")),
            Some(n) => n,
            None => d.load_steps,
        },
        max_cutbacks: a.max_cutbacks.unwrap_or(d.max_cutbacks),
        time: a.time.unwrap_or(0.0),
        newton: newton(a, d.newton)?,
    })
}

/// Rejects keys given for an analysis type they do not apply to.
fn reject(kind: &str, keys: &[(&str, bool)]) -> Result<(), DeckError> {
    for (key, present) in keys {
        if *present {
            return Err(invalid(
                format!("analysis.{key}"),
                format!("does not apply to a {kind} analysis"),
            ));
        }
    }
    Ok(())
}

fn analysis(a: &AnalysisDeck) -> Result<Analysis, DeckError> {
    match a.kind.as_str() {
        "static" => {
            reject(
                "static",
                &[
                    ("t_end", a.t_end.is_some()),
                    ("dt", a.dt.is_some()),
                    ("rho_inf", a.rho_inf.is_some()),
                    ("output_every", a.output_every.is_some()),
                    ("modes", a.modes.is_some()),
                    ("about", a.about.is_some()),
                ],
            )?;
            Ok(Analysis::Static(static_settings(a)?))
        }
        "dynamic" => {
            reject(
                "dynamic",
                &[
                    ("load_steps", a.load_steps.is_some()),
                    ("max_cutbacks", a.max_cutbacks.is_some()),
                    ("time", a.time.is_some()),
                    ("modes", a.modes.is_some()),
                    ("about", a.about.is_some()),
                ],
            )?;
            let d = DynamicSettings::default();
            let t_end = positive(
                "analysis.t_end",
                a.t_end.ok_or_else(|| {
                    invalid("analysis.t_end", "is required for a dynamic analysis")
                })?,
            )?;
            let dt = positive(
                "analysis.dt",
                a.dt.ok_or_else(|| invalid("analysis.dt", "is required for a dynamic analysis"))?,
            )?;
            if dt > t_end {
                return Err(invalid(
                    "analysis.dt",
                    format!("({dt}) exceeds t_end ({t_end})"),
                ));
            }
            let rho_inf = a.rho_inf.unwrap_or(d.rho_inf);
            if !(0.0..=1.0).contains(&rho_inf) {
                return Err(invalid(
                    "analysis.rho_inf",
                    format!("must lie in [0, 1], got {rho_inf}"),
                ));
            }
            let output_every = match a.output_every {
                Some(0) => return Err(invalid("analysis.output_every", "must be at least 1")),
                Some(n) => n,
                None => 1,
            };
            Ok(Analysis::Dynamic {
                settings: DynamicSettings {
                    t_end,
                    dt,
                    rho_inf,
                    newton: newton(a, d.newton)?,
                },
                output_every,
            })
        }
        "modal" => {
            reject(
                "modal",
                &[
                    ("t_end", a.t_end.is_some()),
                    ("dt", a.dt.is_some()),
                    ("rho_inf", a.rho_inf.is_some()),
                    ("output_every", a.output_every.is_some()),
                ],
            )?;
            let modes = match a.modes {
                Some(0) => return Err(invalid("analysis.modes", "must be at least 1")),
                Some(n) => n,
                None => 6,
            };
            let about_static = match a.about.as_deref() {
                None | Some("reference") => {
                    reject(
                        "modal analysis about the reference",
                        &[
                            ("load_steps", a.load_steps.is_some()),
                            ("max_cutbacks", a.max_cutbacks.is_some()),
                        ],
                    )?;
                    None
                }
                Some("static") => Some(static_settings(a)?),
                Some(other) => {
                    return Err(invalid(
                        "analysis.about",
                        format!("'{other}': expected \"reference\" or \"static\""),
                    ))
                }
            };
            Ok(Analysis::Modal {
                modes,
                about_static,
            })
        }
        other => Err(invalid(
            "analysis.type",
            format!("'{other}': expected \"static\", \"dynamic\" or \"modal\""),
        )),
    }
}

fn unit(what: &str, v: &[f64; 3]) -> Result<Vector3<f64>, DeckError> {
    let v = finite3(what, v)?;
    if v.norm() == 0.0 {
        return Err(invalid(what, "must be a non-zero vector"));
    }
    Ok(v.normalize())
}

/// A symmetric inertia tensor, positive definite, or positive semi-definite when `allow_zero`.
fn inertia_tensor(
    what: &str,
    i: &InertiaDeck,
    allow_zero: bool,
) -> Result<Matrix3<f64>, DeckError> {
    let m = match i {
        InertiaDeck::Principal(p) => Matrix3::from_diagonal(&v3(*p)),
        InertiaDeck::Full(m) => Matrix3::from_fn(|r, c| m[r][c]),
    };
    let symmetric = (m - m.transpose()).abs().max() <= 1e-12 * m.abs().max();
    let eig = m.symmetric_eigenvalues();
    let ok = m.iter().all(|v| v.is_finite())
        && symmetric
        && eig.iter().all(|&e| {
            if allow_zero {
                e >= -1e-12 * m.abs().max()
            } else {
                e > 0.0
            }
        });
    if ok {
        Ok(m)
    } else {
        Err(invalid(
            what,
            if allow_zero {
                "must be symmetric positive semi-definite"
            } else {
                "must be symmetric positive definite"
            },
        ))
    }
}

impl Deck {
    /// Validates the deck and builds the model.
    pub fn build(&self) -> Result<ModelDeck, DeckError> {
        let analysis = analysis(&self.analysis)?;
        let mut model = Model {
            gravity: finite3("gravity", &self.gravity)?,
            ..Model::default()
        };
        // Names must be unique across beams and bodies, which share the connection-point namespace.
        let mut names = BTreeMap::new();
        for (i, b) in self.beams.iter().enumerate() {
            if b.name.is_empty() || b.name.contains(':') || b.name == "ground" {
                return Err(invalid(
                    format!("beam[{i}].name"),
                    format!(
                        "'{}' is not a usable name (non-empty, no ':', not \"ground\")",
                        b.name
                    ),
                ));
            }
            if names.insert(b.name.clone(), format!("beam[{i}]")).is_some() {
                return Err(invalid(
                    format!("beam[{i}].name"),
                    format!("'{}' is used twice", b.name),
                ));
            }
        }
        for (i, b) in self.bodies.iter().enumerate() {
            if b.name.is_empty() || b.name.contains(':') || b.name == "ground" {
                return Err(invalid(
                    format!("body[{i}].name"),
                    format!("'{}' is not a usable name", b.name),
                ));
            }
            if let Some(prev) = names.insert(b.name.clone(), format!("body[{i}]")) {
                return Err(invalid(
                    format!("body[{i}].name"),
                    format!("'{}' is already used by {prev}", b.name),
                ));
            }
        }
        // Every referenced point, parsed once, to know the stations each beam must have.
        let mut refs: Vec<(String, PointRef)> = Vec::new();
        for (i, j) in self.joints.iter().enumerate() {
            refs.push((
                format!("joint[{i}].a"),
                parse_point(&format!("joint[{i}].a"), &j.a)?,
            ));
            refs.push((
                format!("joint[{i}].b"),
                parse_point(&format!("joint[{i}].b"), &j.b)?,
            ));
        }
        for (i, l) in self.loads.iter().enumerate() {
            refs.push((
                format!("load[{i}].at"),
                parse_point(&format!("load[{i}].at"), &l.at)?,
            ));
        }
        for (i, p) in self.probes.iter().enumerate() {
            refs.push((
                format!("probe[{i}].at"),
                parse_point(&format!("probe[{i}].at"), &p.at)?,
            ));
        }
        for (i, p) in self.point_masses.iter().enumerate() {
            refs.push((
                format!("point_mass[{i}].at"),
                parse_point(&format!("point_mass[{i}].at"), &p.at)?,
            ));
        }
        for (what, r) in &refs {
            match r {
                PointRef::Beam { beam, .. } if !self.beams.iter().any(|b| &b.name == beam) => {
                    return Err(invalid(what, format!("no beam named '{beam}'")))
                }
                PointRef::Body(body) if !self.bodies.iter().any(|b| &b.name == body) => {
                    return Err(invalid(
                        what,
                        format!("'{body}' is neither \"ground\", a body, nor BEAM:<station>"),
                    ))
                }
                _ => {}
            }
        }
        for (i, b) in self.beams.iter().enumerate() {
            let what = format!("beam[{i}] '{}'", b.name);
            let line = match (&b.points, &b.arc) {
                (Some(_), Some(_)) => {
                    return Err(invalid(&what, "give either `points` or `arc`, not both"))
                }
                (None, None) => {
                    return Err(invalid(&what, "needs a reference line: `points` or `arc`"))
                }
                (Some(p), None) => {
                    let pts = p
                        .iter()
                        .enumerate()
                        .map(|(k, x)| finite3(&format!("{what}.points[{k}]"), x))
                        .collect::<Result<Vec<_>, _>>()?;
                    ReferenceLine::Polyline(pts)
                }
                (None, Some(a)) => {
                    let center = finite3(&format!("{what}.arc.center"), &a.center)?;
                    let start = finite3(&format!("{what}.arc.start"), &a.start)?;
                    if let Some(r) = a.radius {
                        let actual = (start - center).norm();
                        if (r - actual).abs() > 1e-9 * r.abs().max(actual) {
                            return Err(invalid(
                                format!("{what}.arc.radius"),
                                format!("{r} differs from |start − center| = {actual}"),
                            ));
                        }
                    }
                    ReferenceLine::Arc {
                        center,
                        start,
                        sweep_rad: a.sweep_deg.to_radians(),
                        normal: finite3(&format!("{what}.arc.normal"), &a.normal)?,
                    }
                }
            };
            let length = match &line {
                ReferenceLine::Polyline(p) => {
                    p.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>()
                }
                ReferenceLine::Arc {
                    center,
                    start,
                    sweep_rad,
                    ..
                } => (start - center).norm() * sweep_rad.abs(),
            };
            let mut stations = Vec::new();
            for (rw, r) in &refs {
                if let PointRef::Beam {
                    beam,
                    s: Station::Arc(s),
                } = r
                {
                    if beam == &b.name {
                        if *s < 0.0 || *s > length * (1.0 + 1e-12) {
                            return Err(invalid(
                                rw,
                                format!("s={s} lies outside beam '{beam}' (length {length})"),
                            ));
                        }
                        stations.push(*s);
                    }
                }
            }
            let spec = BeamSpec {
                graded_sections: Vec::new(),
                name: b.name.clone(),
                line,
                elements: b.elements,
                section_axis2: match &b.section_axis2 {
                    Some(a) => Some(unit(&format!("{what}.section_axis2"), a)?),
                    None => None,
                },
                twist_rad: b.twist_deg.iter().map(|d| d.to_radians()).collect(),
                section: section(&format!("{what}.section"), &b.section)?,
                stations,
            };
            model.add_beam(&spec)?;
        }
        for (i, b) in self.bodies.iter().enumerate() {
            let what = format!("body[{i}] '{}'", b.name);
            let mass = positive(&format!("{what}.mass"), b.mass)?;
            let inertia = match &b.inertia {
                InertiaDeck::Principal(p) => Matrix3::from_diagonal(&v3(*p)),
                InertiaDeck::Full(m) => Matrix3::from_fn(|r, c| m[r][c]),
            };
            if (inertia - inertia.transpose()).abs().max() > 1e-12 * inertia.abs().max()
                || inertia.cholesky().is_none()
            {
                return Err(invalid(
                    format!("{what}.inertia"),
                    "must be symmetric positive definite",
                ));
            }
            let orientation = match &b.orientation {
                None => UnitQuaternion::identity(),
                Some(o) => UnitQuaternion::from_axis_angle(
                    &nalgebra::Unit::new_normalize(unit(
                        &format!("{what}.orientation.axis"),
                        &o.axis,
                    )?),
                    o.angle_deg.to_radians(),
                ),
            };
            let centre = finite3(&format!("{what}.position"), &b.position)?;
            let reference = match &b.reference {
                Some(r) => finite3(&format!("{what}.reference"), r)?,
                None => centre,
            };
            model.add_body(&b.name, mass, inertia, centre, reference, orientation);
        }
        let resolve = |model: &Model, what: &str, r: &PointRef| -> Result<Endpoint, DeckError> {
            Ok(match r {
                PointRef::Ground => Endpoint::Ground,
                PointRef::Body(name) => Endpoint::Node(
                    model
                        .body(name)
                        .ok_or_else(|| invalid(what, format!("no body '{name}'")))?,
                ),
                PointRef::Beam { beam, s } => {
                    let mesh = model
                        .beam(beam)
                        .ok_or_else(|| invalid(what, format!("no beam '{beam}'")))?;
                    let node = match s {
                        Station::Root => mesh.nodes.first().copied(),
                        Station::Tip => mesh.nodes.last().copied(),
                        Station::Arc(s) => mesh.node_at(*s),
                    };
                    Endpoint::Node(
                        node.ok_or_else(|| invalid(what, "station not found in the mesh"))?,
                    )
                }
            })
        };
        // Resolves the connection point parsed under `key` (e.g. "joint[0].a") to an endpoint.
        let endpoint = |model: &Model, key: String| -> Result<Endpoint, DeckError> {
            let (what, r) = refs
                .iter()
                .find(|(w, _)| *w == key)
                .ok_or_else(|| invalid(&key, "connection point missing from the parsed list"))?;
            resolve(model, what, r)
        };
        for (i, j) in self.joints.iter().enumerate() {
            let what = format!("joint[{i}]");
            let a = endpoint(&model, format!("{what}.a"))?;
            let b = endpoint(&model, format!("{what}.b"))?;
            if a == b {
                return Err(invalid(&what, "a and b are the same point"));
            }
            if b == Endpoint::Ground {
                return Err(invalid(
                    format!("{what}.b"),
                    "must not be the ground (put the ground in `a`)",
                ));
            }
            let point = match (&j.at, b) {
                (Some(p), _) => finite3(&format!("{what}.at"), p)?,
                (None, Endpoint::Node(n)) => model.nodes[n].position,
                (None, Endpoint::Ground) => Vector3::zeros(),
            };
            let only_revolute = |key: &str, present: bool| -> Result<(), DeckError> {
                if present {
                    Err(invalid(
                        format!("{what}.{key}"),
                        format!("applies only to revolute joints, not '{}'", j.kind),
                    ))
                } else {
                    Ok(())
                }
            };
            let (kind, frame) = match j.kind.as_str() {
                "clamp" | "rigid" | "spherical" => {
                    only_revolute("axis", j.axis.is_some())?;
                    only_revolute("prescribed", j.prescribed.is_some())?;
                    only_revolute("stiffness", j.stiffness.is_some())?;
                    only_revolute("damping", j.damping.is_some())?;
                    let kind = match j.kind.as_str() {
                        "clamp" => {
                            if a != Endpoint::Ground {
                                return Err(invalid(format!("{what}.a"), "a clamp attaches to \"ground\"; use type = \"rigid\" between two parts"));
                            }
                            JointKind::Clamp
                        }
                        "rigid" => JointKind::Rigid,
                        _ => JointKind::Spherical,
                    };
                    (kind, Matrix3::identity())
                }
                "revolute" => {
                    let axis = unit(
                        &format!("{what}.axis"),
                        &j.axis.ok_or_else(|| {
                            invalid(format!("{what}.axis"), "is required for a revolute joint")
                        })?,
                    )?;
                    let prescribed = match &j.prescribed {
                        Some(m) => Some(motion(&format!("{what}.prescribed"), m)?),
                        None => None,
                    };
                    let stiffness =
                        non_negative(&format!("{what}.stiffness"), j.stiffness.unwrap_or(0.0))?;
                    let damping =
                        non_negative(&format!("{what}.damping"), j.damping.unwrap_or(0.0))?;
                    if prescribed.is_some() && (stiffness > 0.0 || damping > 0.0) {
                        return Err(invalid(
                            &what,
                            "a prescribed revolute cannot also have a spring or damper",
                        ));
                    }
                    (
                        JointKind::Revolute {
                            stiffness,
                            damping,
                            prescribed,
                            stop: None,
                        },
                        crate::solver::model::frame_with_axis(&axis),
                    )
                }
                other => {
                    return Err(invalid(
                        format!("{what}.type"),
                        format!(
                        "'{other}': expected \"clamp\", \"rigid\", \"revolute\" or \"spherical\""
                    ),
                    ))
                }
            };
            model.joints.push(Joint {
                name: j.name.clone().unwrap_or_else(|| format!("joint[{i}]")),
                kind,
                a,
                b,
                point,
                frame,
            });
        }
        for (i, l) in self.loads.iter().enumerate() {
            let what = format!("load[{i}]");
            let node = match endpoint(&model, format!("{what}.at"))? {
                Endpoint::Node(n) => n,
                Endpoint::Ground => {
                    return Err(invalid(
                        format!("{what}.at"),
                        "a load cannot act on the ground",
                    ))
                }
            };
            if l.force.is_none() && l.moment.is_none() {
                return Err(invalid(&what, "needs `force` or `moment`"));
            }
            model.point_loads.push(PointLoad {
                node,
                force: finite3(&format!("{what}.force"), &l.force.unwrap_or([0.0; 3]))?,
                moment: finite3(&format!("{what}.moment"), &l.moment.unwrap_or([0.0; 3]))?,
                follower: l.follower,
                time: time_function(&format!("{what}.time"), &l.time)?,
            });
        }
        let mut probes = BTreeMap::new();
        for (i, p) in self.probes.iter().enumerate() {
            let what = format!("probe[{i}]");
            let node = match endpoint(&model, format!("{what}.at"))? {
                Endpoint::Node(n) => n,
                Endpoint::Ground => {
                    return Err(invalid(
                        format!("{what}.at"),
                        "the ground does not move; probe a part",
                    ))
                }
            };
            if probes.insert(p.name.clone(), node).is_some() {
                return Err(invalid(
                    format!("{what}.name"),
                    format!("'{}' is used twice", p.name),
                ));
            }
        }
        for (i, pm) in self.point_masses.iter().enumerate() {
            let what = format!("point_mass[{i}]");
            let node = match endpoint(&model, format!("{what}.at"))? {
                Endpoint::Node(n) => n,
                Endpoint::Ground => {
                    return Err(invalid(
                        format!("{what}.at"),
                        "a mass on the ground has no effect; attach it to a part",
                    ))
                }
            };
            let mass = positive(&format!("{what}.mass"), pm.mass)?;
            let inertia = match &pm.inertia {
                Some(i) => inertia_tensor(&format!("{what}.inertia"), i, true)?,
                None => Matrix3::zeros(),
            };
            model.add_point_mass(
                node,
                mass,
                finite3(&format!("{what}.offset"), &pm.offset)?,
                inertia,
            );
        }
        for (i, d) in self.distributed_loads.iter().enumerate() {
            let what = format!("distributed_load[{i}]");
            let mesh = model.beam(&d.beam).ok_or_else(|| {
                invalid(
                    format!("{what}.beam"),
                    format!("no beam named '{}'", d.beam),
                )
            })?;
            if d.force_per_length.is_none() && d.moment_per_length.is_none() {
                return Err(invalid(
                    &what,
                    "needs `force_per_length` or `moment_per_length`",
                ));
            }
            let load = DistributedLoad {
                elements: mesh.elements.clone(),
                force_per_length: finite3(
                    &format!("{what}.force_per_length"),
                    &d.force_per_length.unwrap_or([0.0; 3]),
                )?,
                moment_per_length: finite3(
                    &format!("{what}.moment_per_length"),
                    &d.moment_per_length.unwrap_or([0.0; 3]),
                )?,
                time: time_function(&format!("{what}.time"), &d.time)?,
            };
            model.distributed_loads.push(load);
        }
        if model.nodes.is_empty() {
            return Err(invalid(
                "deck",
                "defines no beam and no body: nothing to analyse",
            ));
        }
        let air = match &self.air {
            None => crate::aero::surface::Air {
                density: default_air_density(),
                velocity: Vector3::zeros(),
                gust_velocity: Vector3::zeros(),
                gust_time: TimeFunction::Constant,
            },
            Some(a) => crate::aero::surface::Air {
                density: positive("air.density", a.density)?,
                velocity: finite3("air.velocity", &a.velocity)?,
                gust_velocity: finite3("air.gust_velocity", &a.gust_velocity)?,
                gust_time: time_function("air.gust_time", &a.gust_time)?,
            },
        };
        let mut surfaces = Vec::new();
        for (i, a) in self.surfaces.iter().enumerate() {
            let what = format!("aero[{i}] '{}'", a.name);
            if self.surfaces[..i].iter().any(|o| o.name == a.name) {
                return Err(invalid(
                    format!("aero[{i}].name"),
                    format!("'{}' is used twice", a.name),
                ));
            }
            if model.beam(&a.beam).is_none() {
                return Err(invalid(
                    format!("{what}.beam"),
                    format!("no beam named '{}'", a.beam),
                ));
            }
            if a.stations == 0 {
                return Err(invalid(format!("{what}.stations"), "must be at least 1"));
            }
            if !(1..=crate::aero::peters::MAX_STATES).contains(&a.inflow_states) {
                return Err(invalid(
                    format!("{what}.inflow_states"),
                    format!(
                        "must be 1 to {}, got {}",
                        crate::aero::peters::MAX_STATES,
                        a.inflow_states
                    ),
                ));
            }
            let chord = span_function(&format!("{what}.chord"), &a.chord)?;
            let twist = match &a.twist_deg {
                Some(t) => span_function(&format!("{what}.twist_deg"), t)?,
                None => Table::new(&[[0.0, 0.0]], "twist")?,
            };
            let fraction = a.reference_line_chord_fraction;
            if !(0.0..=1.0).contains(&fraction) {
                return Err(invalid(
                    format!("{what}.reference_line_chord_fraction"),
                    format!("must lie in [0, 1], got {fraction}"),
                ));
            }
            // Validate the coefficient model now; it is rebuilt for each run.
            a.coefficients.build(&format!("{what}.coefficients"))?;
            let stations = crate::aero::surface::strips(
                &model,
                &a.beam,
                &crate::aero::surface::StripLayout {
                    count: a.stations,
                    chord: &|s| chord.value(s),
                    twist: &|s| twist.value(s).to_radians(),
                    reference_chord_fraction: fraction,
                    normal_sign: match a.normal_sign {
                        1 => 1.0,
                        -1 => -1.0,
                        other => {
                            return Err(invalid(
                                format!("{what}.normal_sign"),
                                format!("must be 1 or -1, got {other}"),
                            ))
                        }
                    },
                },
            )
            .map_err(|e| invalid(&what, e))?;
            let floor = match a.wake_speed_floor {
                Some(v) => non_negative(&format!("{what}.wake_speed_floor"), v)?,
                None => 0.05 * air.velocity.norm(),
            };
            surfaces.push(SurfaceDeck {
                spec: crate::aero::surface::SurfaceSpec {
                    name: a.name.clone(),
                    stations,
                    inflow_states: a.inflow_states,
                    wake_speed_floor: floor,
                    wake_forcing: a.wake_forcing,
                },
                coefficients: a.coefficients.clone(),
            });
        }
        let mut aero_probes = BTreeMap::new();
        for (i, p) in self.aero_probes.iter().enumerate() {
            let what = format!("aero_probe[{i}]");
            let k = surfaces
                .iter()
                .position(|s| s.spec.name == p.aero)
                .ok_or_else(|| {
                    invalid(
                        format!("{what}.aero"),
                        format!("no aero surface named '{}'", p.aero),
                    )
                })?;
            if !(0.0..=1.0).contains(&p.s) {
                return Err(invalid(
                    format!("{what}.s"),
                    format!("is a span fraction in [0, 1], got {}", p.s),
                ));
            }
            let stations = &surfaces[k].spec.stations;
            let length = stations.iter().map(|s| s.width).sum::<f64>();
            let nearest = (0..stations.len())
                .min_by(|&x, &y| {
                    (stations[x].s / length - p.s)
                        .abs()
                        .total_cmp(&(stations[y].s / length - p.s).abs())
                })
                .unwrap_or(0);
            if aero_probes.insert(p.name.clone(), (k, nearest)).is_some()
                || probes.contains_key(&p.name)
            {
                return Err(invalid(
                    format!("{what}.name"),
                    format!("'{}' is used twice", p.name),
                ));
            }
        }
        Ok(ModelDeck {
            title: self.title.clone(),
            model,
            analysis,
            probes,
            air,
            surfaces,
            aero_probes,
        })
    }
}
