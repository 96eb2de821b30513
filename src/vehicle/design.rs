//! The design of a flapping-wing vehicle: every parameter a sweep can vary, with units in the
//! field names, the seed vehicle's values as defaults (docs/physics.md §1, §2 and its Gaps table), and
//! validation that names the field, its value and the allowed range.
//!
//! `Design::with_overrides` sets any field by its name from a JSON value (what `--set` and the
//! service's sweep overrides use), so a new field is sweepable as soon as it exists.

use serde::{Deserialize, Serialize};

use crate::aero::section::WakeForcing;
use crate::deck::checks::{self, Violation};
use crate::vehicle::VehicleError;

/// A vein: where it leaves the root (fraction of the root chord behind the leading edge), its
/// angle from the span axis towards the trailing edge, and optionally its own rectangle and
/// material; each unset one takes the design's global `vein_*` field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Vein {
    /// Where the vein leaves the root, as a fraction of the root chord behind the leading edge.
    pub root_chord_fraction: f64,
    /// Angle from the span axis towards the trailing edge.
    pub angle_deg: f64,
    /// Width in the wing plane; `vein_width_mm` when unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width_mm: Option<f64>,
    /// Thickness across the wing plane; `vein_thickness_mm` when unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness_mm: Option<f64>,
    /// Young's modulus along the fibre; `vein_modulus_gpa` when unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modulus_gpa: Option<f64>,
    /// Shear modulus; `vein_shear_modulus_gpa` when unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear_modulus_gpa: Option<f64>,
    /// Density; `vein_density_kg_m3` when unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_kg_m3: Option<f64>,
}

impl Vein {
    /// A vein with the design's global rectangle and material.
    pub fn at(root_chord_fraction: f64, angle_deg: f64) -> Self {
        Self {
            root_chord_fraction,
            angle_deg,
            width_mm: None,
            thickness_mm: None,
            modulus_gpa: None,
            shear_modulus_gpa: None,
            density_kg_m3: None,
        }
    }
}

/// One vein's rectangle and material, its own fields or the design's global ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VeinProperties {
    /// Where the vein leaves the root, as a fraction of the root chord.
    pub root_chord_fraction: f64,
    /// Angle from the span axis towards the trailing edge, deg.
    pub angle_deg: f64,
    /// Width in the wing plane, mm.
    pub width_mm: f64,
    /// Thickness across the wing plane, mm.
    pub thickness_mm: f64,
    /// Young's modulus along the fibre, GPa.
    pub modulus_gpa: f64,
    /// Shear modulus, GPa.
    pub shear_modulus_gpa: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
}

/// What an `aspect_ratio` change keeps (R²/S = AR for one wing).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum PlanformHold {
    /// The wing length `wing_length_mm` is kept; the area follows, S = R²/AR.
    #[default]
    Length,
    /// The wing area `wing_area_mm2` is kept; the length follows, R = √(AR·S).
    Area,
}

/// Which parts of the main wing's sections carry the trapeze effect, the stretching of fibres
/// off the rod axis when the wing twists about it (docs/validation.md, "The model-form study").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum TrapezeEffect {
    /// Membrane and veins, with rigid chord lines: the thin-section upper bound.
    MembraneAndVeins,
    /// The veins only: the film, free to wrinkle chordwise, lets its fibres move in towards the
    /// rod instead of stretching.
    #[default]
    Veins,
    /// None: the sections resist twist by St-Venant torsion alone (the lower bound).
    None,
}

/// How the main wing's section stiffness is found (docs/validation.md, "The two section models").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum SectionModel {
    /// Thin-wall sums over the membrane strip, the veins and the sleeve (`thin_section`).
    #[default]
    Thin,
    /// The finite-element cross-sectional analysis of each beam element's midpoint section,
    /// meshed by `fe_section` and analysed by `crate::section`: the full 6×6 stiffness with its
    /// couplings.
    Fe,
}

/// The vein layout: a named preset or the veins themselves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(untagged)]
pub enum VeinLayout {
    /// A named layout, one of [`VEIN_PRESETS`].
    Preset(String),
    /// The veins themselves.
    Veins {
        /// Each vein, from the root.
        veins: Vec<Vein>,
    },
}

/// Names accepted as `vein_layout` presets.
pub const VEIN_PRESETS: [&str; 2] = ["three_region", "none"];

/// Every parameter of a vehicle design, with its unit in its name; unset fields take the seed's
/// values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Design {
    /// A label; not part of a point's identity.
    pub name: String,
    // Kinematics.
    /// Flapping frequency (the stroke is sinusoidal, both wings in phase).
    pub frequency_hz: f64,
    /// Half the peak-to-peak stroke angle.
    pub stroke_amplitude_deg: f64,
    // Planform.
    /// Flapping axis to wing tip; with `planform_hold = "area"` it follows from the area instead.
    pub wing_length_mm: f64,
    /// What an aspect-ratio change keeps: the wing length (default) or the wing area.
    pub planform_hold: PlanformHold,
    /// One wing's area, used with `planform_hold = "area"` (and then required); null otherwise.
    pub wing_area_mm2: Option<f64>,
    /// Flapping axis to the wing root.
    pub root_offset_mm: f64,
    /// R²/S with R the wing length and S one wing's area.
    pub aspect_ratio: f64,
    /// Span fraction (root to tip) where the elliptic tip taper begins.
    pub tip_taper_start: f64,
    // Structure.
    /// The carbon-sheet veins of the main wing.
    pub vein_layout: VeinLayout,
    /// Which section parts carry the trapeze effect (docs/validation.md says why the veins).
    pub trapeze_effect: TrapezeEffect,
    /// How the main wing's section stiffness is found: thin-wall sums or the finite-element
    /// section analysis (the mass is the same in both). The rigid wing has no stiffness, so it
    /// ignores this.
    pub section_model: SectionModel,
    /// A vein's rectangle: width in the wing plane and thickness across it.
    pub vein_width_mm: f64,
    /// A vein's thickness across the wing plane.
    pub vein_thickness_mm: f64,
    /// Young's modulus of the vein material.
    pub vein_modulus_gpa: f64,
    /// Shear modulus of the vein material.
    pub vein_shear_modulus_gpa: f64,
    /// Density of the vein material.
    pub vein_density_kg_m3: f64,
    /// Thickness of the membrane film.
    pub membrane_thickness_um: f64,
    /// Young's modulus of the membrane film.
    pub membrane_modulus_gpa: f64,
    /// Poisson's ratio of the membrane film (its shear modulus is E/(2(1 + ν))).
    pub membrane_poisson: f64,
    /// Density of the membrane film.
    pub membrane_density_kg_m3: f64,
    /// Diameter of the solid leading-edge rod.
    pub rod_diameter_mm: f64,
    /// Young's modulus of the rod.
    pub rod_modulus_gpa: f64,
    /// Shear modulus of the rod.
    pub rod_shear_modulus_gpa: f64,
    /// Density of the rod.
    pub rod_density_kg_m3: f64,
    /// Root pitch (from the stroke-plane normal) at which the root membrane goes taut.
    pub wing_incidence_deg: f64,
    /// Root attachment: torsional stiffness while slack, and added stiffness once taut.
    pub root_slack_stiffness_nmm_per_rad: f64,
    /// Stiffness the root attachment adds beyond the incidence stops.
    pub root_stop_stiffness_nmm_per_rad: f64,
    /// Damping of the passive-pitch hinges along the leading edge, per hinge: the flexible wing has
    /// elements + 1 of them (so the total grows with the mesh), the rigid wing one with that
    /// total.
    pub pitch_damping_nmms_per_rad: f64,
    /// Stiffness-proportional damping of the beams.
    pub structural_damping_s: f64,
    /// Multiplies every stiffness of the rod and the main wing but the main wing's twist (axial,
    /// shear and bending): 1 for the wing as built, large for a wing stiff in bending. With
    /// `section_model = "fe"` both scales act about the section's shear centre, which they leave
    /// where it is.
    pub bending_stiffness_scale: f64,
    /// Multiplies the main wing's twist stiffness (St-Venant and trapeze): 1 for the wing as
    /// built, large for a wing that pitches as one piece on its root attachment.
    pub twist_stiffness_scale: f64,
    // Control.
    /// Operating radius of the connecting rods: a rod turned by δ moves the root trailing edge by
    /// r sin δ.
    pub control_rod_radius_mm: f64,
    /// Roll input: the rods' anti-mirrored twist modulated with the stroke, β(t) = β_roll cos 2πft
    /// (amplitude of the rod angle).
    pub control_roll_deg: f64,
    /// Pitch input: the rods turned as mirror images (a constant twist).
    pub control_pitch_deg: f64,
    /// Yaw input: the rods turned oppositely (a constant, anti-mirrored twist).
    pub control_yaw_deg: f64,
    // Vehicle.
    /// Rigid wings (rigid bodies in place of the beams) instead of flexible ones.
    pub rigid_wing: bool,
    /// Mass of the flapping mechanism (motor and gears).
    pub mechanism_mass_g: f64,
    /// Mass of the control mechanism.
    pub control_mass_g: f64,
    /// Mass of the payload.
    pub payload_mass_g: f64,
    /// Height of the flapping axes above the vehicle reference point (its mass centre).
    pub wing_height_mm: f64,
    /// Half the distance between the two flapping axes.
    pub hinge_half_spacing_mm: f64,
    /// Density of the still air.
    pub air_density_kg_m3: f64,
    // Numerics.
    /// Beam elements per rod and per main wing.
    pub elements: usize,
    /// Blade-element strips per wing, at 25 % chord.
    pub aero_stations: usize,
    /// Peters inflow states per strip.
    pub inflow_states: usize,
    /// What drives the Peters wake states: the coefficient model's bound circulation (default;
    /// docs/validation.md says why) or Peters' linear 3/4-chord velocity.
    pub wake_forcing: WakeForcing,
    /// Time steps per flapping cycle.
    pub steps_per_cycle: usize,
    /// Cycles flown before periodicity is judged.
    pub min_cycles: usize,
    /// Cycles after which the run stops, periodic or not.
    pub max_cycles: usize,
    /// Relative change of the cycle-mean thrust below which the run is periodic.
    pub periodic_tolerance: f64,
}

impl Default for Design {
    /// The paper's vehicle (configs/vehicles/seed.toml documents each value's source).
    fn default() -> Self {
        Self {
            name: "seed".into(),
            frequency_hz: 10.6,
            stroke_amplitude_deg: 77.79,
            wing_length_mm: 120.0,
            planform_hold: PlanformHold::Length,
            wing_area_mm2: None,
            root_offset_mm: 9.0,
            aspect_ratio: 4.12,
            tip_taper_start: 0.8,
            vein_layout: VeinLayout::Preset("three_region".into()),
            trapeze_effect: TrapezeEffect::Veins,
            section_model: SectionModel::Thin,
            vein_width_mm: 1.0,
            vein_thickness_mm: 0.2,
            vein_modulus_gpa: 70.0,
            vein_shear_modulus_gpa: 5.0,
            vein_density_kg_m3: 1550.0,
            membrane_thickness_um: 30.0,
            membrane_modulus_gpa: 4.0,
            membrane_poisson: 0.38,
            membrane_density_kg_m3: 1400.0,
            rod_diameter_mm: 1.0,
            rod_modulus_gpa: 200.0,
            rod_shear_modulus_gpa: 5.0,
            rod_density_kg_m3: 1550.0,
            wing_incidence_deg: 20.0,
            root_slack_stiffness_nmm_per_rad: 0.5,
            root_stop_stiffness_nmm_per_rad: 50.0,
            pitch_damping_nmms_per_rad: 1e-4,
            structural_damping_s: 1e-4,
            bending_stiffness_scale: 1.0,
            twist_stiffness_scale: 1.0,
            control_rod_radius_mm: 3.0,
            control_roll_deg: 0.0,
            control_pitch_deg: 0.0,
            control_yaw_deg: 0.0,
            rigid_wing: false,
            mechanism_mass_g: 10.2,
            control_mass_g: 9.1,
            payload_mass_g: 3.1,
            wing_height_mm: 25.0,
            hinge_half_spacing_mm: 5.0,
            air_density_kg_m3: 1.225,
            elements: 12,
            aero_stations: 125,
            inflow_states: 6,
            wake_forcing: WakeForcing::Circulation,
            steps_per_cycle: 400,
            min_cycles: 3,
            max_cycles: 10,
            periodic_tolerance: 0.005,
        }
    }
}

/// The range checks of vein `i`'s own fields, named by their place in the layout.
fn validate_vein(i: usize, v: &Vein) -> Result<(), VehicleError> {
    let name = |field: &str| format!("vein_layout.veins[{i}].{field}");
    range(
        &name("root_chord_fraction"),
        v.root_chord_fraction,
        0.0,
        1.0,
    )?;
    range(&name("angle_deg"), v.angle_deg, -60.0, 60.0)?;
    for (field, value, hi) in [
        ("width_mm", v.width_mm, 20.0),
        ("thickness_mm", v.thickness_mm, 5.0),
        ("modulus_gpa", v.modulus_gpa, 1000.0),
        ("shear_modulus_gpa", v.shear_modulus_gpa, 500.0),
        ("density_kg_m3", v.density_kg_m3, 20000.0),
    ] {
        if let Some(value) = value {
            positive(&name(field), value, hi)?;
        }
    }
    Ok(())
}

/// A failed check as the error for `field`.
fn field<T>(field: &str, checked: Result<T, Violation>) -> Result<(), VehicleError> {
    checked.map(drop).map_err(|v| VehicleError::Field {
        field: field.into(),
        value: v.value,
        allowed: v.allowed,
    })
}

/// `value` finite in [lo, hi] (inclusive; use infinities for open ends).
fn range(name: &str, value: f64, lo: f64, hi: f64) -> Result<(), VehicleError> {
    field(name, checks::range(value, lo, hi))
}

/// `value` finite in (0, hi].
fn positive(name: &str, value: f64, hi: f64) -> Result<(), VehicleError> {
    field(name, checks::positive_at_most(value, hi))
}

fn count(name: &str, value: usize, lo: usize, hi: usize) -> Result<(), VehicleError> {
    field(name, checks::count(value, lo, hi))
}

impl Design {
    /// Parses a vehicle config (TOML) and validates it.
    pub fn from_toml(text: &str) -> Result<Self, VehicleError> {
        let design: Design =
            toml::from_str(text).map_err(|e| VehicleError::Parse(e.to_string()))?;
        design.validate()?;
        Ok(design)
    }

    /// The design with fields replaced by name (`{"frequency_hz": 14}`), validated.
    pub fn with_overrides(
        &self,
        overrides: &serde_json::Map<String, serde_json::Value>,
    ) -> Result<Self, VehicleError> {
        let mut value =
            serde_json::to_value(self).map_err(|e| VehicleError::Parse(e.to_string()))?;
        let Some(fields) = value.as_object_mut() else {
            return Err(VehicleError::Parse(
                "a design serialises to an object".into(),
            ));
        };
        for (name, v) in overrides {
            let Some(slot) = fields.get_mut(name) else {
                return Err(VehicleError::UnknownField(name.clone()));
            };
            *slot = v.clone();
        }
        let design: Design =
            serde_json::from_value(value).map_err(|e| self.mistyped(overrides, e))?;
        design.validate()?;
        Ok(design)
    }

    /// The override whose value is not of its field's type, found by applying each alone.
    fn mistyped(
        &self,
        overrides: &serde_json::Map<String, serde_json::Value>,
        error: serde_json::Error,
    ) -> VehicleError {
        let base = serde_json::to_value(self).unwrap_or_default();
        for (name, v) in overrides {
            let mut one = base.clone();
            one[name.as_str()] = v.clone();
            if let Err(e) = serde_json::from_value::<Design>(one) {
                return VehicleError::Field {
                    field: name.clone(),
                    value: v.to_string(),
                    allowed: format!("a value of the field's type ({e})"),
                };
            }
        }
        VehicleError::Parse(format!(
            "overrides {}: {error}",
            serde_json::Value::Object(overrides.clone())
        ))
    }

    /// Parses `name=value` (value as JSON, else as a string) into an override.
    pub fn parse_assignment(text: &str) -> Result<(String, serde_json::Value), VehicleError> {
        let (name, raw) = text.split_once('=').ok_or_else(|| {
            VehicleError::Parse(format!(
                "'{text}': expected name=value, e.g. frequency_hz=14"
            ))
        })?;
        let value = serde_json::from_str(raw.trim())
            .unwrap_or_else(|_| serde_json::Value::String(raw.trim().to_string()));
        Ok((name.trim().to_string(), value))
    }

    /// Every range check, naming the field, its value and what is allowed.
    pub fn validate(&self) -> Result<(), VehicleError> {
        positive("frequency_hz", self.frequency_hz, 200.0)?;
        positive("stroke_amplitude_deg", self.stroke_amplitude_deg, 90.0)?;
        positive("wing_length_mm", self.wing_length_mm, 1000.0)?;
        range("aspect_ratio", self.aspect_ratio, 1.0, 20.0)?;
        self.validate_planform()?;
        range(
            "root_offset_mm",
            self.root_offset_mm,
            0.0,
            0.5 * self.wing_length(),
        )?;
        range("tip_taper_start", self.tip_taper_start, 0.0, 1.0)?;
        match &self.vein_layout {
            VeinLayout::Preset(name) if VEIN_PRESETS.contains(&name.as_str()) => {}
            VeinLayout::Preset(name) => {
                return Err(VehicleError::Field {
                    field: "vein_layout".into(),
                    value: format!("\"{name}\""),
                    allowed: format!("one of {VEIN_PRESETS:?} or {{ veins = [...] }}"),
                })
            }
            VeinLayout::Veins { veins } => {
                for (i, v) in veins.iter().enumerate() {
                    validate_vein(i, v)?;
                }
            }
        }
        positive("vein_width_mm", self.vein_width_mm, 20.0)?;
        positive("vein_thickness_mm", self.vein_thickness_mm, 5.0)?;
        positive("vein_modulus_gpa", self.vein_modulus_gpa, 1000.0)?;
        positive("vein_shear_modulus_gpa", self.vein_shear_modulus_gpa, 500.0)?;
        positive("vein_density_kg_m3", self.vein_density_kg_m3, 20000.0)?;
        positive("membrane_thickness_um", self.membrane_thickness_um, 1000.0)?;
        positive("membrane_modulus_gpa", self.membrane_modulus_gpa, 1000.0)?;
        range("membrane_poisson", self.membrane_poisson, 0.0, 0.5)?;
        positive(
            "membrane_density_kg_m3",
            self.membrane_density_kg_m3,
            20000.0,
        )?;
        positive("rod_diameter_mm", self.rod_diameter_mm, 20.0)?;
        positive("rod_modulus_gpa", self.rod_modulus_gpa, 1000.0)?;
        positive("rod_shear_modulus_gpa", self.rod_shear_modulus_gpa, 500.0)?;
        positive("rod_density_kg_m3", self.rod_density_kg_m3, 20000.0)?;
        range("wing_incidence_deg", self.wing_incidence_deg, 0.0, 85.0)?;
        range(
            "root_slack_stiffness_nmm_per_rad",
            self.root_slack_stiffness_nmm_per_rad,
            0.0,
            1e6,
        )?;
        range(
            "root_stop_stiffness_nmm_per_rad",
            self.root_stop_stiffness_nmm_per_rad,
            0.0,
            1e6,
        )?;
        range(
            "pitch_damping_nmms_per_rad",
            self.pitch_damping_nmms_per_rad,
            0.0,
            1e3,
        )?;
        range("structural_damping_s", self.structural_damping_s, 0.0, 1.0)?;
        range(
            "bending_stiffness_scale",
            self.bending_stiffness_scale,
            1e-3,
            1e6,
        )?;
        range(
            "twist_stiffness_scale",
            self.twist_stiffness_scale,
            1e-3,
            1e6,
        )?;
        positive("control_rod_radius_mm", self.control_rod_radius_mm, 50.0)?;
        for (field, v) in [
            ("control_roll_deg", self.control_roll_deg),
            ("control_pitch_deg", self.control_pitch_deg),
            ("control_yaw_deg", self.control_yaw_deg),
        ] {
            range(field, v, -45.0, 45.0)?;
        }
        range("mechanism_mass_g", self.mechanism_mass_g, 0.0, 1e4)?;
        range("control_mass_g", self.control_mass_g, 0.0, 1e4)?;
        range("payload_mass_g", self.payload_mass_g, 0.0, 1e4)?;
        range("wing_height_mm", self.wing_height_mm, -1000.0, 1000.0)?;
        range(
            "hinge_half_spacing_mm",
            self.hinge_half_spacing_mm,
            0.0,
            1000.0,
        )?;
        positive("air_density_kg_m3", self.air_density_kg_m3, 100.0)?;
        count("elements", self.elements, 2, 200)?;
        count("aero_stations", self.aero_stations, 1, 1000)?;
        count(
            "inflow_states",
            self.inflow_states,
            1,
            crate::aero::peters::MAX_STATES,
        )?;
        // Below about 200 steps per cycle the passive pitch at stroke reversal (the wing turning
        // over in a few per cent of the period) is not resolved and the run diverges (docs/physics.md
        // Gaps 18 asks for at least 200).
        count("steps_per_cycle", self.steps_per_cycle, 200, 100_000)?;
        count("min_cycles", self.min_cycles, 2, 1000)?;
        count("max_cycles", self.max_cycles, self.min_cycles, 1000)?;
        positive("periodic_tolerance", self.periodic_tolerance, 1.0)?;
        Ok(())
    }

    /// The planform's length/area pair: the area is required with `planform_hold = "area"` and
    /// refused without it, and the length it gives is checked like `wing_length_mm`.
    fn validate_planform(&self) -> Result<(), VehicleError> {
        match (self.planform_hold, self.wing_area_mm2) {
            (PlanformHold::Length, None) => Ok(()),
            (PlanformHold::Length, Some(area)) => Err(VehicleError::Field {
                field: "wing_area_mm2".into(),
                value: area.to_string(),
                allowed: "unset unless planform_hold = \"area\" (with \"length\" the area \
                          follows from wing_length_mm and aspect_ratio)"
                    .into(),
            }),
            (PlanformHold::Area, None) => Err(VehicleError::Field {
                field: "wing_area_mm2".into(),
                value: "unset".into(),
                allowed: "one wing's area in mm² (planform_hold = \"area\" keeps it)".into(),
            }),
            (PlanformHold::Area, Some(area)) => {
                positive("wing_area_mm2", area, 1e6)?;
                let length = self.wing_length();
                if length > 1000.0 {
                    return Err(VehicleError::Field {
                        field: "wing_area_mm2".into(),
                        value: area.to_string(),
                        allowed: format!(
                            "an area whose wing length √(aspect_ratio · area) is at most \
                             1000 mm (it is {length:.0} mm)"
                        ),
                    });
                }
                Ok(())
            }
        }
    }

    /// Flapping axis to wing tip, mm: `wing_length_mm`, or with `planform_hold = "area"` the
    /// length that gives the held area the aspect ratio, R = √(AR·S).
    pub fn wing_length(&self) -> f64 {
        match (self.planform_hold, self.wing_area_mm2) {
            (PlanformHold::Area, Some(area)) => (self.aspect_ratio * area).sqrt(),
            _ => self.wing_length_mm,
        }
    }

    /// One wing's area, mm²: R²/AR.
    pub fn wing_area(&self) -> f64 {
        let r = self.wing_length();
        r * r / self.aspect_ratio
    }

    /// Each vein of the layout with its rectangle and material, the design's global `vein_*`
    /// fields where the vein sets none.
    pub fn vein_properties(&self) -> Vec<VeinProperties> {
        self.veins()
            .into_iter()
            .map(|v| VeinProperties {
                root_chord_fraction: v.root_chord_fraction,
                angle_deg: v.angle_deg,
                width_mm: v.width_mm.unwrap_or(self.vein_width_mm),
                thickness_mm: v.thickness_mm.unwrap_or(self.vein_thickness_mm),
                modulus_gpa: v.modulus_gpa.unwrap_or(self.vein_modulus_gpa),
                shear_modulus_gpa: v.shear_modulus_gpa.unwrap_or(self.vein_shear_modulus_gpa),
                density_kg_m3: v.density_kg_m3.unwrap_or(self.vein_density_kg_m3),
            })
            .collect()
    }

    /// The veins of the layout.
    pub fn veins(&self) -> Vec<Vein> {
        match &self.vein_layout {
            VeinLayout::Veins { veins } => veins.clone(),
            VeinLayout::Preset(name) if name == "none" => Vec::new(),
            // Three radial veins leaving the root at ¼, ½ and ¾ chord and meeting the trailing edge
            // near ⅓, ⅔ and 0.9 of the span (for the seed planform), so that the root third
            // crosses three veins, the middle third two and the outer third one (docs/physics.md Gaps 7).
            VeinLayout::Preset(_) => vec![
                Vein::at(0.25, 30.0),
                Vein::at(0.5, 11.0),
                Vein::at(0.75, 2.0),
            ],
        }
    }

    /// Flapping period, s.
    pub fn period_s(&self) -> f64 {
        1.0 / self.frequency_hz
    }

    /// Time step, s: the period over `steps_per_cycle`.
    pub fn time_step_s(&self) -> f64 {
        self.period_s() / self.steps_per_cycle as f64
    }

    /// Span of one wing (root to tip), m.
    pub fn span_m(&self) -> f64 {
        (self.wing_length() - self.root_offset_mm) * 1e-3
    }

    /// Root chord, m: the wing area S = R²/AR spread over the span with the planform's shape,
    /// S = c_root · span · (x_t + (1 − x_t) π/4) for a constant chord to x_t and an elliptic tip.
    pub fn root_chord_m(&self) -> f64 {
        let area = self.wing_area() * 1e-6;
        let shape =
            self.tip_taper_start + (1.0 - self.tip_taper_start) * std::f64::consts::FRAC_PI_4;
        area / (self.span_m() * shape)
    }

    /// Chord at span fraction x (0 root, 1 tip), m: constant, then an elliptic tip.
    pub fn chord_m(&self, x: f64) -> f64 {
        let c0 = self.root_chord_m();
        let start = self.tip_taper_start;
        if x <= start || start >= 1.0 {
            return c0;
        }
        let u = ((x - start) / (1.0 - start)).min(1.0);
        // Keep the tip strip's chord positive: blade elements sit at strip centres (u < 1).
        c0 * (1.0 - u * u).max(0.0).sqrt()
    }

    /// An upper bound of the solver's work for this design, in multiples of the seed design
    /// point's: its most time steps (steps per cycle × `max_cycles`) times the cost of a step.
    /// A step's cost is the structure's, proportional to the elements, plus the surfaces',
    /// proportional to the stations; the two shares are the seed's measured ones
    /// (docs/performance.md: 1.42 M instructions of a 2.70 M step are the structure's). With
    /// `section_model = "fe"` each element's section adds its meshing and analysis, once.
    pub fn work_relative_to_seed(&self) -> f64 {
        const STRUCTURE_SHARE: f64 = 1.422 / 2.698;
        // One main-wing section meshed and analysed, in seed steps: twelve took 0.571 G
        // instructions where a seed step takes 11.85 M (docs/performance.md).
        const FE_SECTION_IN_SEED_STEPS: f64 = 0.571e9 / 12.0 / 11.85e6;
        let seed = Design::default();
        let steps = |d: &Design| (d.steps_per_cycle * d.max_cycles) as f64;
        let step_cost = STRUCTURE_SHARE * self.elements as f64 / seed.elements as f64
            + (1.0 - STRUCTURE_SHARE) * self.aero_stations as f64 / seed.aero_stations as f64;
        let sections = match (self.section_model, self.rigid_wing) {
            (SectionModel::Fe, false) => self.elements as f64 * FE_SECTION_IN_SEED_STEPS,
            _ => 0.0,
        };
        (steps(self) * step_cost + sections) / steps(&seed)
    }

    /// The numerical field that drives [`Self::work_relative_to_seed`] most: the one furthest
    /// above the seed's value, relatively.
    pub fn work_field(&self) -> &'static str {
        let seed = Design::default();
        [
            (
                "steps_per_cycle",
                self.steps_per_cycle,
                seed.steps_per_cycle,
            ),
            ("max_cycles", self.max_cycles, seed.max_cycles),
            ("elements", self.elements, seed.elements),
            ("aero_stations", self.aero_stations, seed.aero_stations),
        ]
        .into_iter()
        .map(|(field, v, v0)| (field, v as f64 / v0 as f64))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or("steps_per_cycle", |(field, _)| field)
    }

    /// Mass of the vehicle without its wings, g.
    pub fn body_mass_g(&self) -> f64 {
        self.mechanism_mass_g + self.control_mass_g + self.payload_mass_g
    }
}
