//! The serde types of a model deck (docs/deck.md), one per table, each rejecting unknown keys; the
//! kinds of analysis and joint are tagged enums so that a key foreign to a kind is a parse error
//! that names it. Validation and translation live in the other `deck` files.

use serde::de::{DeserializeOwned, Deserializer, Error as _};
use serde::{Deserialize, Serialize};

/// A whole model deck: one model and one analysis (docs/deck.md). Units are any consistent set.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Deck {
    /// `title`: shown in plots and output; default empty.
    #[serde(default)]
    pub title: String,
    /// `gravity`: gravitational acceleration `[x, y, z]`, global frame (length/time²); default 0.
    #[serde(default)]
    pub gravity: [f64; 3],
    /// `[analysis]` (required): what to compute.
    #[serde(deserialize_with = "analysis_by_keys")]
    pub analysis: AnalysisDeck,
    /// `[[beam]]`: the geometrically exact beams; default none.
    #[serde(default, rename = "beam")]
    pub beams: Vec<BeamDeck>,
    /// `[[body]]`: the rigid bodies; default none.
    #[serde(default, rename = "body")]
    pub bodies: Vec<BodyDeck>,
    /// `[[point_mass]]`: concentrated masses added to connection points; default none.
    #[serde(default, rename = "point_mass")]
    pub point_masses: Vec<PointMassDeck>,
    /// `[[joint]]`: joints between the ground, beam stations and bodies; default none.
    #[serde(default, rename = "joint", deserialize_with = "joints_by_keys")]
    pub joints: Vec<JointDeck>,
    /// `[[load]]`: point forces and moments; default none.
    #[serde(default, rename = "load")]
    pub loads: Vec<LoadDeck>,
    /// `[[distributed_load]]`: loads per unit length on whole beams; default none.
    #[serde(default, rename = "distributed_load")]
    pub distributed_loads: Vec<DistributedLoadDeck>,
    /// `[[probe]]`: the points whose motion is recorded; default none.
    #[serde(default, rename = "probe")]
    pub probes: Vec<ProbeDeck>,
    /// The air seen by lifting surfaces.
    pub air: Option<AirDeck>,
    /// `[[aero]]`: lifting surfaces (blade-element strips with Peters inflow) on beams; default
    /// none.
    #[serde(default, rename = "aero")]
    pub surfaces: Vec<AeroDeck>,
    /// `[[aero_probe]]`: air stations whose α, λ0 and section loads are recorded; default none.
    #[serde(default, rename = "aero_probe")]
    pub aero_probes: Vec<AeroProbeDeck>,
}

/// `[air]`: the air seen by lifting surfaces. Without the table: still air at density 1.225.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AirDeck {
    /// `density`: air density ρ (mass/length³), > 0; default 1.225 (kg/m³, sea level in SI).
    #[serde(default = "default_air_density")]
    pub density: f64,
    /// `velocity`: uniform air velocity `[x, y, z]`, global (length/time): a wind-tunnel stream;
    /// default 0 (hover).
    #[serde(default)]
    pub velocity: [f64; 3],
    /// `gust_velocity`: velocity `[x, y, z]` added to `velocity`, scaled by `gust_time`; default 0.
    #[serde(default)]
    pub gust_velocity: [f64; 3],
    /// `gust_time`: time function of the gust (see [`TimeDeck`]); default constant 1.
    pub gust_time: Option<TimeDeck>,
}

pub(crate) fn default_air_density() -> f64 {
    1.225
}

/// A table along the span (s/L, value) or a constant.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum SpanTable {
    /// A number: the same value along the whole span.
    Constant(f64),
    /// `[[s/L, value], …]`: linear between the rows; s/L in `[0, 1]`.
    Table(Vec<[f64; 2]>),
}

/// `[[aero]]`: a lifting surface attached to a beam (docs/aero.md).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AeroDeck {
    /// `name` (required): unique among the surfaces.
    pub name: String,
    /// `beam` (required): name of the beam carrying the surface.
    pub beam: String,
    /// `stations`: number of equal-width strips (stations at their centres), ≥ 1, independent of
    /// the elements; default 125.
    #[serde(default = "default_stations")]
    pub stations: usize,
    /// `chord` (required): chord length, a number or a span table `[[s/L, chord], …]` (linear).
    pub chord: SpanTable,
    /// `twist_deg`: nose-up incidence of the aerofoil relative to the section frame, degrees, a
    /// number or `[[s/L, deg], …]`; default 0.
    pub twist_deg: Option<SpanTable>,
    /// Position of the beam's reference line along the chord, fraction from the leading edge.
    #[serde(default)]
    pub reference_line_chord_fraction: f64,
    /// `coefficients`: the aerofoil coefficient model; default `"thin_airfoil"`.
    #[serde(default)]
    pub coefficients: CoefficientsDeck,
    /// `inflow_states`: Peters inflow states per station, 1 … 10; default 6.
    #[serde(default = "default_inflow_states")]
    pub inflow_states: usize,
    /// `wake_speed_floor`: lower bound of the wake convection speed (length/time), ≥ 0; default
    /// 5 % of |air velocity| (set it for hover).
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

/// `[[aero_probe]]`: an air station whose state and section loads are recorded.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AeroProbeDeck {
    /// `name`: unique among probes and aero probes; names the output entry.
    pub name: String,
    /// `aero`: name of the surface (`[[aero]]`) probed.
    pub aero: String,
    /// Fraction of the span (s/L); the nearest station is recorded.
    pub s: f64,
}

/// `[analysis]`, by its `type`; serde rejects a key that does not apply to that type.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum AnalysisDeck {
    /// `type = "static"`: equilibrium under the loads, reached in load steps.
    Static(StaticDeck),
    /// `type = "dynamic"`: time integration by generalized-α from the reference state at rest.
    Dynamic(DynamicDeck),
    /// `type = "modal"`: natural frequencies and mode shapes.
    Modal(ModalDeck),
}

/// The keys of a static analysis; each absent key takes its default.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StaticDeck {
    /// `load_steps`: N ≥ 1, load factors k/N, k = 1 … N, each solved by Newton; default 1.
    pub load_steps: Option<usize>,
    /// `max_cutbacks`: halvings of a failing load increment before giving up; default 10.
    pub max_cutbacks: Option<usize>,
    /// `time`: time at which load time functions and prescribed motions are evaluated; default 0.
    pub time: Option<f64>,
    /// `max_iterations`: Newton iterations per load step, ≥ 1; default 30.
    pub max_iterations: Option<usize>,
    /// `tolerance`: convergence when the largest Newton correction is below it (translations
    /// relative to the model size, rotations in radians), > 0; default 1e-11.
    pub tolerance: Option<f64>,
}

/// `t_end` and `dt` are options so that a missing one is reported as required by the analysis.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicDeck {
    /// `t_end` (required): end time, > 0 (t = 0 is the reference state at rest).
    pub t_end: Option<f64>,
    /// `dt` (required): fixed time step, > 0 and not above `t_end`.
    pub dt: Option<f64>,
    /// `rho_inf`: generalized-α spectral radius at infinite frequency, in `[0, 1]`; 1 = no
    /// numerical damping; default 0.8.
    pub rho_inf: Option<f64>,
    /// `output_every`: record every n-th step, ≥ 1 (t = 0 is always recorded); default 1.
    pub output_every: Option<usize>,
    /// `max_iterations`: Newton iterations per time step, ≥ 1; default 25.
    pub max_iterations: Option<usize>,
    /// `tolerance`: Newton convergence threshold on the correction (or on the error it leaves,
    /// estimated from the contraction), > 0; default 1e-10.
    pub tolerance: Option<f64>,
}

/// The static keys apply when `about = "static"`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModalDeck {
    /// `modes`: number of modes reported, lowest first, ≥ 1; default 6.
    pub modes: Option<usize>,
    /// `about`: `"reference"` (default: linearise about the unloaded reference) or `"static"`
    /// (first solve the static problem with the loads, then linearise about it).
    pub about: Option<String>,
    /// `load_steps`: as in [`StaticDeck::load_steps`]; only with `about = "static"`.
    pub load_steps: Option<usize>,
    /// `max_cutbacks`: as in [`StaticDeck::max_cutbacks`]; only with `about = "static"`.
    pub max_cutbacks: Option<usize>,
    /// `time`: as in [`StaticDeck::time`], for the static solve of `about = "static"`; default 0;
    /// ignored about the reference.
    pub time: Option<f64>,
    /// `max_iterations`: Newton iterations per load step of the static solve, ≥ 1; default 30;
    /// ignored about the reference.
    pub max_iterations: Option<usize>,
    /// `tolerance`: Newton tolerance of the static solve, > 0; default 1e-11; ignored about the
    /// reference.
    pub tolerance: Option<f64>,
}

/// `arc`: a circular-arc reference line, from `start` about `normal` (right-hand rule) through
/// `sweep_deg`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ArcDeck {
    /// `center`: centre of the circle, global.
    pub center: [f64; 3],
    /// `radius`: optional check; if given it must equal |start − center|.
    pub radius: Option<f64>,
    /// `start`: the arc's first point (the beam root), global.
    pub start: [f64; 3],
    /// `sweep_deg`: angle swept from `start`, degrees.
    pub sweep_deg: f64,
    /// `normal`: axis of the arc, global; the sweep turns about it by the right-hand rule.
    pub normal: [f64; 3],
}

/// `[[beam]]`: a geometrically exact beam, on a polyline (`points`) or an `arc` reference line.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BeamDeck {
    /// `name`: unique among beams and bodies; non-empty, no `:`, not `ground`.
    pub name: String,
    /// `points`: key points `[[x, y, z], …]` of a polyline reference line (either this or `arc`).
    pub points: Option<Vec<[f64; 3]>>,
    /// `arc`: a circular-arc reference line (either this or `points`).
    pub arc: Option<ArcDeck>,
    /// `elements`: number of elements, ≥ 1, uniform in arc length; a node is added wherever a
    /// connection point names a station `s=`.
    pub elements: usize,
    /// `section_axis2`: direction fixing section axis 2 after projection normal to the tangent;
    /// default the arc's inward normal, or global y (global z where y is nearly tangent).
    pub section_axis2: Option<[f64; 3]>,
    /// `twist_deg`: section twist about the tangent, degrees, at each key point (polyline) or at
    /// both ends (arc), linear in arc length; default none (no twist).
    #[serde(default)]
    pub twist_deg: Vec<f64>,
    /// `[beam.section]`: the sectional properties.
    pub section: SectionDeck,
}

/// `damping` of a section: stiffness-proportional damping μ (time), the damping stress being
/// diag(μ)·C·ε̇ (BeamDyn's convention).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum Damping {
    /// One μ ≥ 0 for all six strains.
    Uniform(f64),
    /// Six μ ≥ 0, in the strain order (axial, shear 2, shear 3, twist, bending 2, bending 3).
    PerStrain([f64; 6]),
}

/// `[beam.section]`: stiffness as six engineering constants (all required) or a full 6×6
/// `stiffness`; mass as `mass_per_length`, `inertia`, `mass_centre` or a full 6×6 `mass`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct SectionDeck {
    /// `EA`: axial stiffness (force), > 0.
    pub EA: Option<f64>,
    /// `GA2`: shear stiffness along axis 2, shear factor included (force), > 0.
    pub GA2: Option<f64>,
    /// `GA3`: shear stiffness along axis 3, shear factor included (force), > 0.
    pub GA3: Option<f64>,
    /// `GJ`: torsional stiffness (force·length²), > 0.
    pub GJ: Option<f64>,
    /// `EI2`: bending stiffness about axis 2 (force·length²), > 0.
    pub EI2: Option<f64>,
    /// `EI3`: bending stiffness about axis 3 (force·length²), > 0.
    pub EI3: Option<f64>,
    /// `mass_per_length`: mass per unit length m, ≥ 0; default 0.
    pub mass_per_length: Option<f64>,
    /// Per unit length about the mass centre: polar, about axis 2, about axis 3.
    pub inertia: Option<[f64; 3]>,
    /// Mass-centre offset in the section (axes 2 and 3).
    pub mass_centre: Option<[f64; 2]>,
    /// `stiffness`: the full symmetric positive-definite 6×6 sectional stiffness in the strain
    /// order (axial, shear 2, shear 3, twist, bending 2, bending 3); not with `EA` … `EI3`.
    pub stiffness: Option<[[f64; 6]; 6]>,
    /// `mass`: the full 6×6 sectional mass about the reference line; not with
    /// `mass_per_length`, `inertia` or `mass_centre`.
    pub mass: Option<[[f64; 6]; 6]>,
    /// `damping`: stiffness-proportional damping; default 0.
    pub damping: Option<Damping>,
}

/// An inertia tensor (mass·length²) in the axes given: principal values or a full matrix.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum InertiaDeck {
    /// `[I1, I2, I3]`: the diagonal.
    Principal([f64; 3]),
    /// A full symmetric positive semi-definite 3×3.
    Full([[f64; 3]; 3]),
}

/// `orientation`: a rotation by `angle_deg` about `axis`, taking global axes to body axes.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OrientationDeck {
    /// `axis`: rotation axis, global, non-zero.
    pub axis: [f64; 3],
    /// `angle_deg`: rotation angle, degrees (right-hand rule).
    pub angle_deg: f64,
}

/// `[[body]]`: a rigid body.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BodyDeck {
    /// `name`: unique among beams and bodies; non-empty, no `:`, not `ground`.
    pub name: String,
    /// `mass`: > 0.
    pub mass: f64,
    /// `inertia`: about the mass centre, body axes.
    pub inertia: InertiaDeck,
    /// Mass centre, global.
    pub position: [f64; 3],
    /// The body's reference point (its node), global; default: the mass centre.
    pub reference: Option<[f64; 3]>,
    /// `orientation`: body axes relative to global; default aligned with global.
    pub orientation: Option<OrientationDeck>,
}

/// `[[point_mass]]`: a concentrated mass added to a connection point's node.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PointMassDeck {
    /// `at`: the connection point (a beam station or a body; not the ground).
    pub at: String,
    /// `mass`: > 0.
    pub mass: f64,
    /// Mass-centre offset from the connection point, global axes of the reference configuration.
    #[serde(default)]
    pub offset: [f64; 3],
    /// About its own centre, global axes; default: none (a point mass).
    pub inertia: Option<InertiaDeck>,
}

/// `prescribed`: the relative angle of a revolute joint as a function of time, by `kind`. With
/// `ramp_s` > 0 (time, ≥ 0; default 0) the motion starts smoothly through the ramp
/// s(t/T) = 6x⁵ − 15x⁴ + 10x³.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionDeck {
    /// `kind = "sinusoid"`: offset + amplitude·sin(2πft + phase), multiplied by the ramp.
    Sinusoid {
        /// `amplitude_deg`: amplitude, degrees.
        amplitude_deg: f64,
        /// `frequency_hz`: frequency f, cycles per unit time (Hz in SI), ≥ 0.
        frequency_hz: f64,
        /// `phase_deg`: phase, degrees; default 0.
        #[serde(default)]
        phase_deg: f64,
        /// `offset_deg`: mean angle, degrees; default 0.
        #[serde(default)]
        offset_deg: f64,
        /// `ramp_s`: ramp duration T, ≥ 0; default 0 (no ramp).
        #[serde(default)]
        ramp_s: f64,
    },
    /// `kind = "rate"`: rate·t; with a ramp the angular velocity follows it.
    Rate {
        /// `rate_rad_s`: angular velocity, rad per unit time.
        rate_rad_s: f64,
        /// `ramp_s`: ramp duration T of the angular velocity, ≥ 0; default 0 (no ramp).
        #[serde(default)]
        ramp_s: f64,
    },
    /// `kind = "table"`: piecewise linear in time, multiplied by the ramp.
    Table {
        /// `points_deg`: rows `[t, deg]`, times increasing.
        points_deg: Vec<[f64; 2]>,
        /// `ramp_s`: ramp duration T, ≥ 0; default 0 (no ramp).
        #[serde(default)]
        ramp_s: f64,
    },
}

/// `[[joint]]`, by its `type`; serde rejects a key that does not apply to that type.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum JointDeck {
    /// `type = "clamp"`: b fixed to the ground (`a` must be `"ground"`); 6 equations.
    Clamp(JointPoints),
    /// `type = "rigid"`: b welded to a with its reference offset; 6 equations.
    Rigid(JointPoints),
    /// `type = "spherical"`: coincident points, rotations free; 3 equations.
    Spherical(JointPoints),
    /// `type = "revolute"`: rotation about `axis` only; 5 equations, 6 with `prescribed`.
    Revolute(RevoluteDeck),
}

/// What every joint names: the two connection points and the hinge point.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct JointPoints {
    /// `name`: used in diagnostics; default `joint[i]`.
    pub name: Option<String>,
    /// `a`: the first connection point (may be `"ground"`).
    pub a: String,
    /// `b`: the second connection point; not the ground, not `a`.
    pub b: String,
    /// `at`: hinge point in the reference configuration, global; default b's location.
    pub at: Option<[f64; 3]>,
}

/// The joint points repeated rather than flattened: serde's `flatten` disables
/// `deny_unknown_fields`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RevoluteDeck {
    /// `name`: used in diagnostics; default `joint[i]`.
    pub name: Option<String>,
    /// `a`: the first connection point (may be `"ground"`).
    pub a: String,
    /// `b`: the second connection point; not the ground, not `a`.
    pub b: String,
    /// `at`: hinge point in the reference configuration, global; default b's location.
    pub at: Option<[f64; 3]>,
    /// An option so that a missing axis is reported as required by a revolute joint.
    pub axis: Option<[f64; 3]>,
    /// `prescribed`: the relative angle of b about the axis as a function of time; default free.
    pub prescribed: Option<MotionDeck>,
    /// `stiffness`: torsional spring on the relative angle (moment per radian), ≥ 0; default 0;
    /// not with `prescribed`.
    pub stiffness: Option<f64>,
    /// `damping`: torsional damper on the relative angle (moment·time per radian), ≥ 0; default
    /// 0; not with `prescribed`.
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

/// A time function by `kind`: the factor applied to a load or gust at time t.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TimeDeck {
    /// `kind = "constant"`: 1.
    Constant,
    /// `kind = "ramp"`: t/duration up to 1.
    Ramp {
        /// `duration`: time to reach 1, ≥ 0.
        duration: f64,
    },
    /// `kind = "step"`: 0 before `at`, 1 from `at` on.
    Step {
        /// `at`: time of the step.
        at: f64,
    },
    /// `kind = "sinusoid"`: offset + amplitude·sin(2πft + phase).
    Sinusoid {
        /// `amplitude`: amplitude of the factor.
        amplitude: f64,
        /// `frequency_hz`: frequency f, cycles per unit time (Hz in SI), ≥ 0.
        frequency_hz: f64,
        /// `phase_deg`: phase, degrees; default 0.
        #[serde(default)]
        phase_deg: f64,
        /// `offset`: mean value of the factor; default 0.
        #[serde(default)]
        offset: f64,
    },
    /// `kind = "table"`: piecewise linear, constant beyond the ends.
    Table {
        /// `points`: rows `[t, value]`, times increasing.
        points: Vec<[f64; 2]>,
    },
}

/// `[[load]]`: a point force and/or moment.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LoadDeck {
    /// `at`: the connection point loaded (not the ground).
    pub at: String,
    /// `force`: `[x, y, z]`; default 0; at least one of `force` and `moment`.
    pub force: Option<[f64; 3]>,
    /// `moment`: `[x, y, z]`; default 0; at least one of `force` and `moment`.
    pub moment: Option<[f64; 3]>,
    /// `follower`: false (default): components fixed in space (dead load); true: the load turns
    /// with the node (components given in the reference configuration).
    #[serde(default)]
    pub follower: bool,
    /// `time`: time function scaling the load; default constant 1.
    pub time: Option<TimeDeck>,
}

/// `[[distributed_load]]`: a dead load per unit length over a whole beam, lumped half of each
/// element to each of its nodes.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DistributedLoadDeck {
    /// `beam`: name of the loaded beam.
    pub beam: String,
    /// `force_per_length`: `[x, y, z]`, global (force/length); default 0.
    pub force_per_length: Option<[f64; 3]>,
    /// `moment_per_length`: `[x, y, z]`, global (moment/length); default 0.
    pub moment_per_length: Option<[f64; 3]>,
    /// `time`: time function scaling the load; default constant 1.
    pub time: Option<TimeDeck>,
}

/// `[[probe]]`: a point whose motion is recorded.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeDeck {
    /// `name`: unique; names the output entry.
    pub name: String,
    /// `at`: the connection point recorded (not the ground).
    pub at: String,
}

/// A coefficient model by name, or a table (built by `deck::coefficients`).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum CoefficientsDeck {
    /// `"thin_airfoil"` or `"dickinson"`.
    Named(String),
    /// `{ table = [[alpha_deg, cl, cd, cm], …] }`, interpolated linearly.
    Table {
        /// Rows `[α (degrees), C_L, C_D, C_M (quarter chord)]`.
        table: Vec<[f64; 4]>,
    },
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
