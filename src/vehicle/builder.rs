//! Design → multibody model: the paper's vehicle on its load cell (docs/physics.md §1).
//!
//! Axes: x forward, y to the right, z up; the vehicle reference point (its mass centre) is the
//! origin and is fixed (the load-cell test). Per wing (the left one mirrors the right):
//!
//! - a hub on a vertical revolute at (0, ±s, h), driven through φ(t) = ±A sin 2πft (both wings
//!   sweep forward together), faded in over the first half cycle;
//! - the leading-edge rod, a beam along ±y from the root (r₀ from the flapping axis) to the tip,
//!   rigidly fixed to the hub;
//! - the main wing (membrane and veins), a second beam on the same line with nodes at the same
//!   places, its sections from `thin_section` element by element, or with `section_model = "fe"`
//!   their stiffness from the finite-element analysis of the meshed section (`fe_section`, the
//!   left wing's the mirror image of the right's); each of its nodes but the root
//!   is joined to the rod node at the same place by a revolute about the rod axis (the passive
//!   pitch; damped by `pitch_damping_nmms_per_rad`);
//! - the connecting-rod body at the root, on a revolute about the rod axis driven through the
//!   control twist β(t), and the main wing's root on a revolute to it with the root attachment:
//!   a soft spring while the root membrane is slack and stops at ±`wing_incidence_deg`
//!   from the stroke-plane normal, where it goes taut;
//! - a lifting surface on the main wing, air stations at 25 % chord.
//!
//! The rigid wing (`rigid_wing`) has rigid bodies in place of the beams, as the paper's: the rod
//! is part of the hub, the main wing one body on the root attachment, its mass properties
//! integrated from the same sections (`span_inertia`), its air stations at the same places, body
//! fixed (`body_strips`). 36 degrees of freedom instead of 336.
//!
//! The wing's chord hangs along −z at rest (section axis 2 from the leading to the trailing edge),
//! so the geometric angle of attack is 90° minus the pitch about the leading edge.
//!
//! Control (docs/physics.md Gaps 11–12): a rod turned by δ moves the root trailing edge by r_op sin δ,
//! a root twist β = atan(r_op sin δ / c_root). Pitch turns the two rods as mirror images (a
//! constant β, the left wing's the mirror of the right's); yaw turns them oppositely (constant β,
//! anti-mirrored); roll modulates an anti-mirrored twist with the stroke, β(t) = β_roll cos 2πft
//! (the trailing edge tightens in both half strokes on one side and loosens on the other), which
//! changes the two wings' thrust in opposite senses.

use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};

use crate::aero::coefficients::Dickinson;
use crate::aero::surface::{
    body_strips, strips, Air, LiftingSurface, Station, StripLayout, SurfaceSpec,
};
use crate::section::analyse;
use crate::solver::functions::{Motion, MotionKind, TimeFunction};
use crate::solver::model::{
    frame_with_axis, BeamSpec, Endpoint, HingeStop, Joint, JointKind, Model, NodeInertia,
    ReferenceLine, Section, WagnerTerms,
};
use crate::vehicle::design::{Design, SectionModel, TrapezeEffect};
use crate::vehicle::fe_section::{wing_mesh, Membrane, VeinCut, WingSection};
use crate::vehicle::thin_section::{Material, SectionProperties, Sleeve, Strip};
use crate::vehicle::VehicleError;

/// The stroke and the control twist fade in smoothly over this many cycles. Half a cycle starts the
/// run without a shock and leaves the least transient: at 10.6 and 14 Hz the second cycle's mean
/// thrust is within 0.05 % of the periodic one, against 1 % after a fade over a whole cycle, so
/// the flexible wing is periodic after three cycles instead of four (docs/validation.md,
/// "Start-up"); the rigid wing settles more slowly, 0.1 % short after three.
const FADE_IN_CYCLES: f64 = 0.5;

/// Midpoint samples along the span for the rigid wing's mass properties. The integrands jump where
/// a vein leaves the planform and have the elliptic tip's square root, so the midpoint rule's
/// error falls like 1/n here: about 1e-4 relative.
const INERTIA_SAMPLES: usize = 1000;

/// Handles into the built model for one wing.
#[derive(Debug, Clone)]
pub struct WingHandles {
    /// Node index of the hub body, at the flapping hinge.
    pub hub: usize,
    /// The rod's beam nodes, root to tip; empty for the rigid wing, whose rod is part of the hub.
    pub rod_nodes: Vec<usize>,
    /// The main wing's beam nodes, root to tip; for the rigid wing its one body.
    pub wing_nodes: Vec<usize>,
    /// +1 right wing, −1 left.
    pub side: f64,
}

/// The model, its lifting surfaces (one per wing) and what the simulation reads back.
pub struct VehicleModel {
    /// The multibody model.
    pub model: Model,
    /// The lifting surfaces, right wing then left (moved into the system by `system_of`).
    pub surfaces: Vec<LiftingSurface>,
    /// Handles of the right and the left wing.
    pub wings: [WingHandles; 2],
    /// Mass of one wing (rod and main wing), kg, integrated from the sections (not from the mesh).
    pub wing_mass_kg: f64,
}

fn material(modulus_gpa: f64, shear_gpa: f64, density: f64) -> Material {
    Material {
        modulus_pa: modulus_gpa * 1e9,
        shear_modulus_pa: shear_gpa * 1e9,
        density_kg_m3: density,
    }
}

/// The leading-edge rod's section (solid circle), axis 2 along the chord, its stiffness scaled
/// by `bending_stiffness_scale`.
pub fn rod_section(d: &Design) -> Section {
    let mut props = rod_properties(d);
    scale_bending(&mut props, d.bending_stiffness_scale);
    props.to_section(d.structural_damping_s)
}

fn rod_properties(d: &Design) -> SectionProperties {
    let r = 0.5e-3 * d.rod_diameter_mm;
    let area = std::f64::consts::PI * r * r;
    let second = std::f64::consts::FRAC_PI_4 * r.powi(4);
    let (e, g, rho) = (
        d.rod_modulus_gpa * 1e9,
        d.rod_shear_modulus_gpa * 1e9,
        d.rod_density_kg_m3,
    );
    SectionProperties {
        ea: e * area,
        ga_chord: 0.9 * g * area,
        ga_normal: 0.9 * g * area,
        gj: g * 2.0 * second,
        ei_flap: e * second,
        ei_lag: e * second,
        mass_per_length: rho * area,
        inertia_yy: rho * second,
        inertia_zz: rho * second,
        ..SectionProperties::default()
    }
}

/// Every stiffness but the twist (axial, shear, bending and their couplings) times `scale`.
fn scale_bending(p: &mut SectionProperties, scale: f64) {
    for k in [
        &mut p.ea,
        &mut p.es_y,
        &mut p.es_z,
        &mut p.ga_chord,
        &mut p.ga_normal,
        &mut p.ei_flap,
        &mut p.ei_lag,
        &mut p.ei_coupling,
    ] {
        *k *= scale;
    }
}

/// The veins crossing the section at span fraction x, as strips glued on the membrane's side
/// `normal_side`.
fn vein_strips(d: &Design, x: f64, normal_side: f64) -> Vec<Strip> {
    let chord = d.chord_m(x);
    let t_m = 1e-6 * d.membrane_thickness_um;
    let span = d.span_m();
    let c_root = d.root_chord_m();
    d.vein_properties()
        .into_iter()
        .filter_map(|v| {
            let angle = v.angle_deg.to_radians();
            let y = v.root_chord_fraction * c_root + x * span * angle.tan();
            if y <= 0.0 || y >= chord {
                return None;
            }
            let t_v = 1e-3 * v.thickness_mm;
            // A vein crossing the section obliquely is cut over w/cos θ and, stiff along its
            // fibre only, carries E cos⁴θ in the spanwise direction.
            let cos = angle.cos();
            Some(Strip {
                y_m: y,
                z_m: normal_side * 0.5 * (t_m + t_v),
                width_m: 1e-3 * v.width_mm / cos,
                thickness_m: t_v,
                material: Material {
                    modulus_pa: v.modulus_gpa * 1e9 * cos.powi(4),
                    ..material(v.modulus_gpa, v.shear_modulus_gpa, v.density_kg_m3)
                },
            })
        })
        .collect()
}

/// The main wing's section properties at span fraction x (0 root, 1 tip): membrane from the rod
/// to the trailing edge, the sleeve around the rod, and the veins that cross this section, glued
/// on the membrane's side `normal_side` (+1: section axis 3, −1: its opposite). The trapeze
/// effect comes from the parts `trapeze_effect` names; the stiffness scales apply.
pub fn wing_section_properties(d: &Design, x: f64, normal_side: f64) -> SectionProperties {
    let chord = d.chord_m(x);
    let rod_r = 0.5e-3 * d.rod_diameter_mm;
    let t_m = 1e-6 * d.membrane_thickness_um;
    let membrane = material(
        d.membrane_modulus_gpa,
        d.membrane_modulus_gpa / (2.0 * (1.0 + d.membrane_poisson)),
        d.membrane_density_kg_m3,
    );
    let mut parts = Vec::new();
    let start = rod_r.min(chord);
    if chord > start {
        parts.push(Strip {
            y_m: 0.5 * (start + chord),
            z_m: 0.0,
            width_m: chord - start,
            thickness_m: t_m,
            material: membrane,
        });
    }
    let veins = vein_strips(d, x, normal_side);
    parts.extend_from_slice(&veins);
    let sleeve = Sleeve {
        radius_m: rod_r + 0.5 * t_m,
        thickness_m: t_m,
        material: membrane,
    };
    let mut props = SectionProperties::of(&parts, Some(&sleeve));
    // Of the trapeze terms only the quartic one is kept: the fibres' stretching ½y²κ₁² about the
    // rod, which resists twist whatever the load. The couplings to axial strain and bending would
    // make the twist stiffness fall, and turn negative, wherever in-plane bending compresses the
    // trailing edge; a membrane wrinkles instead of carrying that compression, so they are dropped.
    let quartic = match d.trapeze_effect {
        TrapezeEffect::MembraneAndVeins => props.wagner.d,
        TrapezeEffect::Veins => SectionProperties::of(&veins, None).wagner.d,
        TrapezeEffect::None => 0.0,
    };
    props.wagner = WagnerTerms {
        d: quartic * d.twist_stiffness_scale,
        ..WagnerTerms::default()
    };
    props.gj *= d.twist_stiffness_scale;
    scale_bending(&mut props, d.bending_stiffness_scale);
    props
}

/// The main wing's section at span fraction x as the parts the finite-element analysis meshes
/// (`fe_section`): the membrane and sleeve, and the veins of `vein_strips` where they cross it.
pub fn fe_wing_section(d: &Design, x: f64, normal_side: f64) -> WingSection {
    WingSection {
        chord_m: d.chord_m(x),
        rod_radius_m: 0.5e-3 * d.rod_diameter_mm,
        membrane: Membrane {
            thickness_m: 1e-6 * d.membrane_thickness_um,
            modulus_pa: d.membrane_modulus_gpa * 1e9,
            poisson_ratio: d.membrane_poisson,
            density_kg_m3: d.membrane_density_kg_m3,
        },
        veins: vein_strips(d, x, normal_side)
            .iter()
            .map(|v| VeinCut {
                y_m: v.y_m,
                side: v.z_m.signum(),
                width_m: v.width_m,
                thickness_m: v.thickness_m,
                modulus_pa: v.material.modulus_pa,
                shear_modulus_pa: v.material.shear_modulus_pa,
                density_kg_m3: v.material.density_kg_m3,
            })
            .collect(),
    }
}

/// Mass properties, about a node, of a straight span of sections by the midpoint rule: the span
/// runs from `start` along `frame`'s first column for `length` (node frame; `frame` maps the
/// section frame to the node's), and `per_length(x)` is the section's inertia per length about its
/// reference point at span fraction x (`SectionProperties::inertia_per_length`).
pub fn span_inertia(
    frame: &Matrix3<f64>,
    start: Vector3<f64>,
    length: f64,
    samples: usize,
    per_length: &dyn Fn(f64) -> NodeInertia,
) -> NodeInertia {
    let mut out = NodeInertia::default();
    let ds = length / samples as f64;
    for i in 0..samples {
        let x = (i as f64 + 0.5) / samples as f64;
        let at = start + frame.column(0) * (x * length);
        out.add(&per_length(x).scaled(ds).moved(frame, at));
    }
    out
}

fn revolute(
    name: String,
    a: Endpoint,
    b: Endpoint,
    point: Vector3<f64>,
    axis: Vector3<f64>,
    kind: JointKind,
) -> Joint {
    Joint {
        name,
        kind,
        a,
        b,
        point,
        frame: frame_with_axis(&axis),
    }
}

/// The control twist of each wing (right, left) as a motion, radians.
fn control_motions(d: &Design, ramp_s: f64) -> [Motion; 2] {
    let twist = |deg: f64| {
        let c_root = d.root_chord_m();
        (1e-3 * d.control_rod_radius_mm * deg.to_radians().sin() / c_root).atan()
    };
    let (pitch, yaw, roll) = (
        twist(d.control_pitch_deg),
        twist(d.control_yaw_deg),
        twist(d.control_roll_deg),
    );
    // Each control revolute turns about its own wing's span axis, ±y. The mirror image of a turn
    // β about +y (right wing) is the same turn about +y, i.e. −β about the left wing's −y: so a
    // symmetric input (pitch) takes opposite signs on the two wings and an antisymmetric one
    // (yaw, roll) the same sign.
    [1.0, -1.0].map(|side| Motion {
        kind: MotionKind::Sinusoid {
            amplitude_rad: roll,
            frequency_hz: d.frequency_hz,
            // cos 2πft = sin(2πft + π/2).
            phase_rad: std::f64::consts::FRAC_PI_2,
            offset_rad: side * pitch + yaw,
        },
        ramp_s,
    })
}

/// Builds the model of a validated design: per wing a hub on its prescribed flapping revolute, the connecting
/// rod carrying the control twist, and the rod and main wing (beams on pitch hinges, or one rigid
/// body) on an elastic-stop root attachment, with one lifting surface per wing. The motions fade in
/// over `FADE_IN_CYCLES`, for a start from rest.
pub fn build(d: &Design) -> Result<VehicleModel, VehicleError> {
    build_with_ramp(d, FADE_IN_CYCLES * d.period_s())
}

/// The model of [`build`] with the motions at full amplitude from t = 0, for a start from another
/// run's periodic state.
pub fn build_in_motion(d: &Design) -> Result<VehicleModel, VehicleError> {
    build_with_ramp(d, 0.0)
}

fn build_with_ramp(d: &Design, ramp_s: f64) -> Result<VehicleModel, VehicleError> {
    let mut model = Model::default();
    let controls = control_motions(d, ramp_s);
    let mut wing_mass = 0.0;
    let mut handles = Vec::new();
    let mut surfaces = Vec::new();
    // Analysed once for both wings: the left wing's sections are the right's mirror images.
    let fe_stiffness = match (d.section_model, d.rigid_wing) {
        (SectionModel::Fe, false) => Some(fe_wing_stiffness(d)?),
        _ => None,
    };
    for (side_index, side) in [1.0f64, -1.0].into_iter().enumerate() {
        let frame = WingFrame::new(d, side);
        let hub = add_hub(&mut model, d, &frame, ramp_s);
        let conrod = add_connecting_rod(&mut model, &frame, hub, &controls[side_index]);
        let (rod_inertia, wing_inertia) = wing_inertias(d, &frame);
        wing_mass = rod_inertia.mass + wing_inertia.mass;
        let layout = StripLayout {
            count: d.aero_stations,
            chord: &|x: f64| d.chord_m(x),
            twist: &|_: f64| 0.0,
            reference_chord_fraction: 0.0,
            normal_sign: side,
        };
        let (rod_nodes, wing_nodes, stations) = if d.rigid_wing {
            model.nodes[hub].inertia.add(&rod_inertia);
            add_rigid_wing(&mut model, d, &frame, conrod, wing_inertia, &layout)?
        } else {
            add_flexible_wing(
                &mut model,
                d,
                &frame,
                (hub, conrod),
                &layout,
                fe_stiffness.as_deref(),
            )?
        };
        surfaces.push(lifting_surface(d, &frame, stations)?);
        handles.push(WingHandles {
            hub,
            rod_nodes,
            wing_nodes,
            side,
        });
    }
    let [right, left]: [WingHandles; 2] = handles
        .try_into()
        .map_err(|_| VehicleError::Model("two wings expected".into()))?;
    Ok(VehicleModel {
        model,
        surfaces,
        wings: [right, left],
        wing_mass_kg: wing_mass,
    })
}

/// Where one wing sits: its side (+1 right, −1 left), span axis, flapping hinge, root and tip,
/// and the beams' section frame (span, chord down, normal).
struct WingFrame {
    tag: &'static str,
    side: f64,
    span_axis: Vector3<f64>,
    hinge: Vector3<f64>,
    root: Vector3<f64>,
    tip: Vector3<f64>,
    chord_down: Vector3<f64>,
    section_frame: Matrix3<f64>,
    /// Root to tip, m.
    span: f64,
}

impl WingFrame {
    fn new(d: &Design, side: f64) -> Self {
        let (s, h) = (1e-3 * d.hinge_half_spacing_mm, 1e-3 * d.wing_height_mm);
        let (r0, r_tip) = (1e-3 * d.root_offset_mm, 1e-3 * d.wing_length());
        let span_axis = Vector3::new(0.0, side, 0.0);
        let hinge = Vector3::new(0.0, side * s, h);
        let chord_down = Vector3::new(0.0, 0.0, -1.0);
        Self {
            tag: if side > 0.0 { "right" } else { "left" },
            side,
            span_axis,
            hinge,
            root: hinge + span_axis * r0,
            tip: hinge + span_axis * r_tip,
            chord_down,
            span: r_tip - r0,
            section_frame: Matrix3::from_columns(&[
                span_axis,
                chord_down,
                span_axis.cross(&chord_down),
            ]),
        }
    }
}

/// The hub on its prescribed flapping revolute about z, faded in over `ramp_s`.
fn add_hub(model: &mut Model, d: &Design, f: &WingFrame, ramp_s: f64) -> usize {
    let stroke = Motion {
        kind: MotionKind::Sinusoid {
            amplitude_rad: f.side * d.stroke_amplitude_deg.to_radians(),
            frequency_hz: d.frequency_hz,
            phase_rad: 0.0,
            offset_rad: 0.0,
        },
        ramp_s,
    };
    let names = [format!("{} hub", f.tag), format!("{} flapping", f.tag)];
    add_driven_body(
        model,
        names,
        (1e-4, 1e-10),
        (f.hinge, Vector3::z()),
        Endpoint::Ground,
        stroke,
    )
}

/// The connecting rod at the root, turned about the span axis by the control motion.
fn add_connecting_rod(model: &mut Model, f: &WingFrame, hub: usize, control: &Motion) -> usize {
    let names = [
        format!("{} connecting rod", f.tag),
        format!("{} control", f.tag),
    ];
    let parent = Endpoint::Node(hub);
    add_driven_body(
        model,
        names,
        (1e-5, 1e-11),
        (f.root, f.span_axis),
        parent,
        control.clone(),
    )
}

/// A light body (mass, kg, and isotropic inertia, kg·m²) at `point`, on a revolute about `axis`
/// from `parent` driven by `motion`: the carriers of the prescribed stroke and control twist.
/// `names` are the body's and the joint's.
fn add_driven_body(
    model: &mut Model,
    [body_name, joint_name]: [String; 2],
    (mass_kg, inertia_kg_m2): (f64, f64),
    (point, axis): (Vector3<f64>, Vector3<f64>),
    parent: Endpoint,
    motion: Motion,
) -> usize {
    let body = model.add_body(
        &body_name,
        mass_kg,
        Matrix3::identity() * inertia_kg_m2,
        point,
        point,
        UnitQuaternion::identity(),
    );
    model.joints.push(revolute(
        joint_name,
        parent,
        Endpoint::Node(body),
        point,
        axis,
        JointKind::Revolute {
            stiffness: 0.0,
            damping: 0.0,
            prescribed: Some(motion),
            stop: None,
        },
    ));
    body
}

/// The rod's inertia about the hinge (in the section frame) and the main wing's about its root,
/// integrated from the sections.
fn wing_inertias(d: &Design, f: &WingFrame) -> (NodeInertia, NodeInertia) {
    let span = f.span;
    let rod = span_inertia(
        &f.section_frame,
        f.root - f.hinge,
        span,
        INERTIA_SAMPLES,
        &|_| rod_properties(d).inertia_per_length(),
    );
    let wing = span_inertia(
        &Matrix3::identity(),
        Vector3::zeros(),
        span,
        INERTIA_SAMPLES,
        &|x| wing_section_properties(d, x, f.side).inertia_per_length(),
    );
    (rod, wing)
}

/// The root attachment of the main wing's root node to the connecting rod: a revolute about the
/// span axis with a slack spring, `damping`, and the elastic stops at the wing incidence.
fn root_attachment(
    d: &Design,
    f: &WingFrame,
    conrod: usize,
    wing_root: usize,
    damping: f64,
) -> Joint {
    revolute(
        format!("{} root attachment", f.tag),
        Endpoint::Node(conrod),
        Endpoint::Node(wing_root),
        f.root,
        f.span_axis,
        JointKind::Revolute {
            stiffness: 1e-3 * d.root_slack_stiffness_nmm_per_rad,
            damping,
            prescribed: None,
            stop: Some(HingeStop {
                angle_rad: d.wing_incidence_deg.to_radians(),
                stiffness: 1e-3 * d.root_stop_stiffness_nmm_per_rad,
                smoothing_rad: 0.02,
            }),
        },
    )
}

/// Rod nodes, main-wing nodes and air stations of one wing.
type WingParts = (Vec<usize>, Vec<usize>, Vec<Station>);

/// The paper's rigid wing: rigid elements in place of the beams. The rod is part of the hub (the
/// caller adds its inertia there); the main wing one body at the root, in the beams' section
/// frame, so that it pitches about the rod axis on the root attachment alone. That hinge takes the
/// damping of all n + 1 hinges of the flexible wing, so at zero or constant control twist the two
/// differ in flexibility only (under roll control the flexible wing's rod hinges damp relative to
/// the hub instead; docs/validation.md).
fn add_rigid_wing(
    model: &mut Model,
    d: &Design,
    f: &WingFrame,
    conrod: usize,
    wing_inertia: NodeInertia,
    layout: &StripLayout,
) -> Result<WingParts, VehicleError> {
    let tag = f.tag;
    let body = model.add_node(
        format!("body {tag} wing"),
        f.root,
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(f.section_frame)),
    );
    model.nodes[body].inertia = wing_inertia;
    model.bodies.push((format!("{tag} wing"), body));
    let hinge_damping = 1e-3 * d.pitch_damping_nmms_per_rad;
    let damping = (d.elements + 1) as f64 * hinge_damping;
    model
        .joints
        .push(root_attachment(d, f, conrod, body, damping));
    let stations = body_strips(body, f.span, layout).map_err(VehicleError::Model)?;
    Ok((Vec::new(), vec![body], stations))
}

/// The flexible wing: the rod beam fixed in the hub and the main-wing beam (graded sections) on
/// the root attachment and one damped pitch hinge per further node pair, about the span axis.
fn add_flexible_wing(
    model: &mut Model,
    d: &Design,
    f: &WingFrame,
    (hub, conrod): (usize, usize),
    layout: &StripLayout,
    fe_stiffness: Option<&[Matrix6<f64>]>,
) -> Result<WingParts, VehicleError> {
    let err = |e: crate::solver::error::ModelError| VehicleError::Model(e.to_string());
    let (tag, n) = (f.tag, d.elements);
    let line = ReferenceLine::Polyline(vec![f.root, f.tip]);
    let rod_beam = model
        .add_beam(&BeamSpec {
            graded_sections: Vec::new(),
            name: format!("{tag} rod"),
            line: line.clone(),
            elements: n,
            section_axis2: Some(f.chord_down),
            twist_rad: Vec::new(),
            section: rod_section(d),
            stations: Vec::new(),
        })
        .map_err(err)?;
    let sections = graded_wing_sections(d, f.side, fe_stiffness);
    let wing_beam = model
        .add_beam(&BeamSpec {
            graded_sections: sections.clone(),
            name: format!("{tag} wing"),
            line,
            elements: n,
            section_axis2: Some(f.chord_down),
            twist_rad: Vec::new(),
            section: sections[n - 1].1.clone(),
            stations: Vec::new(),
        })
        .map_err(err)?;
    let rod_nodes = model.beams[rod_beam].nodes.clone();
    let wing_nodes = model.beams[wing_beam].nodes.clone();
    model.joints.push(Joint {
        name: format!("{tag} rod root"),
        kind: JointKind::Rigid,
        a: Endpoint::Node(hub),
        b: Endpoint::Node(rod_nodes[0]),
        point: f.root,
        frame: Matrix3::identity(),
    });
    let hinge_damping = 1e-3 * d.pitch_damping_nmms_per_rad;
    model
        .joints
        .push(root_attachment(d, f, conrod, wing_nodes[0], hinge_damping));
    for (k, (&a, &b)) in rod_nodes.iter().zip(&wing_nodes).enumerate().skip(1) {
        model.joints.push(revolute(
            format!("{tag} pitch hinge {k}"),
            Endpoint::Node(a),
            Endpoint::Node(b),
            model.nodes[a].position,
            f.span_axis,
            JointKind::Revolute {
                stiffness: 0.0,
                damping: hinge_damping,
                prescribed: None,
                stop: None,
            },
        ));
    }
    let stations = strips(model, &format!("{tag} wing"), layout).map_err(VehicleError::Model)?;
    Ok((rod_nodes, wing_nodes, stations))
}

/// The main wing's sections, one per element (at its midpoint), each up to its end as a fraction
/// of the span. Section axis 3 is −x on the right wing and +x on the left (frames stay
/// right-handed), so the left wing's veins and upper normal take the opposite sign to mirror the
/// right wing's. With `fe_stiffness` (the right wing's, per element, scaled) the stiffness is the
/// finite-element one, mirrored for the left wing (the mirror and the scales commute); the mass
/// and the trapeze term stay the thin sums'.
fn graded_wing_sections(
    d: &Design,
    side: f64,
    fe_stiffness: Option<&[Matrix6<f64>]>,
) -> Vec<(f64, Section)> {
    let n = d.elements;
    debug_assert!(
        fe_stiffness.is_none_or(|k| k.len() == n),
        "one fe stiffness per element"
    );
    (0..n)
        .map(|e| {
            let x = element_midpoint(n, e);
            let mut section =
                wing_section_properties(d, x, side).to_section(d.structural_damping_s);
            if let Some(stiffness) = fe_stiffness {
                let k = stiffness[e];
                section.stiffness = if side > 0.0 { k } else { mirrored(&k) };
            }
            ((e as f64 + 1.0) / n as f64, section)
        })
        .collect()
}

/// Span fraction of element `e`'s midpoint, of `n`.
fn element_midpoint(n: usize, e: usize) -> f64 {
    (e as f64 + 0.5) / n as f64
}

/// The finite-element stiffness (6×6 about the rod axis, with the design's scales) of the right
/// wing's main-wing section at each element's midpoint. A section equal to one already analysed
/// (no veins and an untapered chord, say) reuses its result.
fn fe_wing_stiffness(d: &Design) -> Result<Vec<Matrix6<f64>>, VehicleError> {
    let mut analysed: Vec<(WingSection, Matrix6<f64>)> = Vec::new();
    (0..d.elements)
        .map(|e| {
            let x = element_midpoint(d.elements, e);
            let section = fe_wing_section(d, x, 1.0);
            if let Some((_, k)) = analysed.iter().find(|(s, _)| *s == section) {
                return Ok(*k);
            }
            let error = |error| VehicleError::Section {
                span_fraction: x,
                error,
            };
            let (mesh, materials) = wing_mesh(&section).map_err(error)?;
            let props = analyse(&mesh, &materials, faer::Par::Seq).map_err(error)?;
            let k = scaled(&props.stiffness, props.shear_centre_m, d);
            analysed.push((section, k));
            Ok(k)
        })
        .collect()
}

/// The stiffness of the section mirrored in its axis 3 (the left wing's from the right's): S K S
/// with S = diag(1, 1, −1, −1, −1, 1), the signs the shear along axis 3, the twist and the
/// bending about axis 2 take under x₃ → −x₃.
fn mirrored(k: &Matrix6<f64>) -> Matrix6<f64> {
    let s = Vector6::new(1.0, 1.0, -1.0, -1.0, -1.0, 1.0);
    Matrix6::from_fn(|i, j| s[i] * s[j] * k[(i, j)])
}

/// The design's stiffness scales on a full 6×6 about the rod, applied about the section's shear
/// centre as D K D with D = diag(√b, √b, √b, √t, √b, √b), for the bending scale b and the twist
/// scale t. About the shear centre the twist is uncoupled from the shear, so these are the thin
/// sums' scales (`scale_bending` and the GJ scale). Applied there, they change how stiff the
/// section is but not where its shear centre lies, which is geometry; about the rod, D K D would
/// move it by √(t/b). K stays positive definite.
fn scaled(k: &Matrix6<f64>, shear_centre_m: [f64; 2], d: &Design) -> Matrix6<f64> {
    let [a2, a3] = shear_centre_m;
    let about_centre = {
        let back = shear_and_twist_shift([-a2, -a3]);
        back.transpose() * k * back
    };
    let (b, t) = (
        d.bending_stiffness_scale.sqrt(),
        d.twist_stiffness_scale.sqrt(),
    );
    let root = Vector6::new(b, b, b, t, b, b);
    let scaled = Matrix6::from_fn(|i, j| root[i] * root[j] * about_centre[(i, j)]);
    let shift = shear_and_twist_shift(shear_centre_m);
    shift.transpose() * scaled * shift
}

/// T with (strains at the point `a` of the section) = T (strains at the origin), for the shear:
/// γ₂ − a₃κ₁ and γ₃ + a₂κ₁, so that the stiffness at the origin is Tᵀ K T. The extension's
/// a₃κ₂ − a₂κ₃ is left out because the scales act alike on extension and bending, so it cancels
/// in `scaled`.
fn shear_and_twist_shift([a2, a3]: [f64; 2]) -> Matrix6<f64> {
    let mut t = Matrix6::identity();
    t[(1, 3)] = -a3;
    t[(2, 3)] = a2;
    t
}

/// The wing's lifting surface on its air stations, in still air, with Dickinson's coefficients.
fn lifting_surface(
    d: &Design,
    f: &WingFrame,
    stations: Vec<Station>,
) -> Result<LiftingSurface, VehicleError> {
    let r_tip = 1e-3 * d.wing_length();
    let tip_speed =
        2.0 * std::f64::consts::PI * d.frequency_hz * d.stroke_amplitude_deg.to_radians() * r_tip;
    let air = Air {
        density: d.air_density_kg_m3,
        velocity: Vector3::zeros(),
        gust_velocity: Vector3::zeros(),
        gust_time: TimeFunction::Constant,
    };
    let spec = SurfaceSpec {
        name: format!("{} wing", f.tag),
        stations,
        inflow_states: d.inflow_states,
        // docs/physics.md Gaps 15: u_eff ≥ 0.05 U_tip.
        wake_speed_floor: 0.05 * tip_speed,
        wake_forcing: d.wake_forcing,
    };
    LiftingSurface::new(spec, air, Box::new(Dickinson)).map_err(VehicleError::Model)
}
