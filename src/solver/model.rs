//! The multibody model: nodes (the carriers of all unknowns), beam elements, rigid bodies, joints and
//! loads, plus the builders that mesh a beam's reference line into nodes and elements.
//!
//! Every node has six unknowns: its position (global components) and its orientation (a rotation
//! from its body/section frame to the global frame, updated on the right). Beam nodes carry the
//! lumped sectional inertia of their half-elements; a rigid body is one node with the body's inertia.

use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};

use crate::solver::error::ModelError;
use crate::solver::functions::{Motion, TimeFunction};
use crate::solver::lie::{se3_relative_log, skew};

/// Inertia carried by a node: mass, first moment of mass (body frame) and the inertia tensor about
/// the node (body frame).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NodeInertia {
    /// Mass.
    pub mass: f64,
    /// First moment of mass about the node, s = m η with η the mass centre's offset (body frame).
    pub first_moment: Vector3<f64>,
    /// Inertia tensor about the node (not the mass centre), body frame.
    pub inertia: Matrix3<f64>,
}

impl NodeInertia {
    /// Inertia of a body of mass `mass` whose centre lies at `offset` (body frame) from the node, with
    /// inertia `inertia_cg` about its centre (body frame).
    pub fn from_centre(mass: f64, offset: Vector3<f64>, inertia_cg: Matrix3<f64>) -> Self {
        let s = skew(&offset);
        Self {
            mass,
            first_moment: mass * offset,
            inertia: inertia_cg - mass * s * s,
        }
    }

    /// Adds an inertia given about the same node and in the same frame.
    pub fn add(&mut self, other: &NodeInertia) {
        self.mass += other.mass;
        self.first_moment += other.first_moment;
        self.inertia += other.inertia;
    }

    /// All three parts times `factor` (a per-length inertia over a length).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            mass: self.mass * factor,
            first_moment: self.first_moment * factor,
            inertia: self.inertia * factor,
        }
    }

    /// The same mass seen from another point and frame: this inertia's frame turned by `rotation`
    /// into the new one, its point at `position` from the new point (new frame). Mass elements at
    /// p + q give `−Σm[p + q]×²`, i.e. `R J Rᵀ − [p]×[S]× − [S]×[p]× − m[p]×²` with S = R s.
    pub fn moved(&self, rotation: &Matrix3<f64>, position: Vector3<f64>) -> Self {
        let first = rotation * self.first_moment;
        let p = skew(&position);
        let s = skew(&first);
        Self {
            mass: self.mass,
            first_moment: self.mass * position + first,
            inertia: rotation * self.inertia * rotation.transpose()
                - p * s
                - s * p
                - self.mass * p * p,
        }
    }
}

/// A node: the carrier of six unknowns (position and rotation) and of lumped inertia.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Name used in diagnostics, e.g. `wing node 3 (s=0.1)` or `body hub`.
    pub label: String,
    /// Reference position, global.
    pub position: Vector3<f64>,
    /// Reference rotation, body (section) frame to global.
    pub orientation: UnitQuaternion<f64>,
    /// Inertia lumped at the node, body frame.
    pub inertia: NodeInertia,
}

/// Sectional properties of a beam: 6×6 stiffness and mass in the strain ordering
/// (axial, shear 2, shear 3, twist, bending about 2, bending about 3), and stiffness-proportional
/// damping coefficients μ (seconds) for the six strain rates.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Sectional stiffness C (6×6): the stress resultants (axial force, two shear forces, twist
    /// moment, two bending moments; section frame) per strain (ε₁, γ₂, γ₃, κ₁, κ₂, κ₃).
    pub stiffness: Matrix6<f64>,
    /// Sectional mass per unit length about the reference line (6×6, section frame),
    /// [[m I, −m η~], [m η~, ϱ]].
    pub mass: Matrix6<f64>,
    /// Stiffness-proportional damping μ per strain rate, s: the damping stress is diag(μ) C ε̇.
    pub damping_s: Vector6<f64>,
    /// The trapeze (Wagner) effect of wide thin sections, if modelled.
    pub wagner: Option<WagnerTerms>,
}

/// The trapeze effect: under a twist κ₁ about the reference line a fibre at distance r from it
/// runs on a helix and stretches by ½r²κ₁², so the axial strain is ε₁ + zκ₂ − yκ₃ + ½r²κ₁². With
/// the section integrals below, the strain energy per length gains
/// U_w = ½κ₁²(B ε₁ + B_z κ₂ − B_y κ₃) + ⅛Dκ₁⁴. It makes a wide strip stiffen in twist (a thin strip
/// twisted with free ends: M = GJκ + Etb⁵κ³/360) and is what keeps a membrane wing hinged at its
/// leading edge from twisting freely; a linear 6×6 section misses it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WagnerTerms {
    /// ∫E r² dA.
    pub b: f64,
    /// B_z = ∫E r² z dA, z along section axis 3.
    pub b_z: f64,
    /// B_y = ∫E r² y dA, y along section axis 2.
    pub b_y: f64,
    /// ∫E r⁴ dA.
    pub d: f64,
}

impl WagnerTerms {
    fn axial(&self, eps: &Vector6<f64>) -> f64 {
        self.b * eps[0] + self.b_z * eps[4] - self.b_y * eps[5]
    }

    /// U_w at strains `eps` (relative to the reference).
    pub fn energy(&self, eps: &Vector6<f64>) -> f64 {
        let k = eps[3];
        0.5 * k * k * self.axial(eps) + 0.125 * self.d * k.powi(4)
    }

    /// ∂U_w/∂ε and ∂²U_w/∂ε².
    pub fn stress_and_tangent(&self, eps: &Vector6<f64>) -> (Vector6<f64>, Matrix6<f64>) {
        let k = eps[3];
        let half = 0.5 * k * k;
        let stress = Vector6::new(
            half * self.b,
            0.0,
            0.0,
            k * self.axial(eps) + 0.5 * self.d * k.powi(3),
            half * self.b_z,
            -half * self.b_y,
        );
        let mut t = Matrix6::zeros();
        t[(3, 3)] = self.axial(eps) + 1.5 * self.d * k * k;
        for (i, v) in [(0, self.b), (4, self.b_z), (5, -self.b_y)] {
            t[(3, i)] = k * v;
            t[(i, 3)] = k * v;
        }
        (stress, t)
    }
}

impl Section {
    /// Mass per length, first moment per length (section frame) and inertia per length about the
    /// reference line, extracted from the 6×6 mass matrix [[m I, −m η~], [m η~, ϱ]].
    pub fn inertia_per_length(&self, what: &str) -> Result<NodeInertia, ModelError> {
        let m = &self.mass;
        let mass = m[(0, 0)];
        let tol = 1e-9 * m.abs().max().max(f64::MIN_POSITIVE);
        let asym = (m - m.transpose()).abs().max();
        if asym > tol {
            return Err(ModelError::invalid(
                what,
                "the 6×6 mass matrix must be symmetric",
            ));
        }
        let trans = m.fixed_view::<3, 3>(0, 0);
        if (trans - Matrix3::identity() * mass).abs().max() > tol {
            return Err(ModelError::invalid(
                what,
                "the translational 3×3 block of the mass matrix must be m·I",
            ));
        }
        if mass < 0.0 {
            return Err(ModelError::invalid(
                what,
                "mass per length must be non-negative",
            ));
        }
        let coupling = m.fixed_view::<3, 3>(3, 0).into_owned();
        if (coupling + coupling.transpose()).abs().max() > tol {
            return Err(ModelError::invalid(
                what,
                "the rotation–translation block of the mass matrix must be skew (m η~)",
            ));
        }
        let first_moment = Vector3::new(coupling[(2, 1)], coupling[(0, 2)], coupling[(1, 0)]);
        Ok(NodeInertia {
            mass,
            first_moment,
            inertia: m.fixed_view::<3, 3>(3, 3).into_owned(),
        })
    }
}

/// A two-node beam element, as meshed by [`Model::add_beam`].
#[derive(Debug, Clone, PartialEq)]
pub struct BeamElement {
    /// Node indices (A, B).
    pub nodes: [usize; 2],
    /// Reference arc length of the element.
    pub length: f64,
    /// Sectional stiffness C (6×6, as in [`Section`]).
    pub stiffness: Matrix6<f64>,
    /// Stiffness-proportional damping μ per strain rate, s.
    pub damping_s: Vector6<f64>,
    /// Reference strains (unit axial stretch, initial twist and curvature): log(H_A⁰⁻¹H_B⁰)/L.
    pub reference_strain: Vector6<f64>,
    /// Trapeze terms of the section, if modelled.
    pub wagner: Option<WagnerTerms>,
}

/// A named beam: its nodes in order along the reference line, with their arc lengths.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamMesh {
    /// Beam name.
    pub name: String,
    /// Node indices from the start of the reference line to its end.
    pub nodes: Vec<usize>,
    /// Arc length of each node from the start of the line.
    pub arc_length: Vec<f64>,
    /// Element indices, in order along the line.
    pub elements: Vec<usize>,
}

impl BeamMesh {
    /// Node at arc length `s` (must be a mesh station, within 1e-9 of the length).
    pub fn node_at(&self, s: f64) -> Option<usize> {
        let total = *self.arc_length.last()?;
        let tol = 1e-9 * total.max(1.0);
        self.arc_length
            .iter()
            .position(|&a| (a - s).abs() <= tol)
            .map(|i| self.nodes[i])
    }
}

/// One end of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Endpoint {
    /// The fixed ground: origin and identity rotation.
    Ground,
    /// A node, by index.
    Node(usize),
}

/// What a joint constrains (docs/structure.md, "Joints").
#[derive(Debug, Clone, PartialEq)]
pub enum JointKind {
    /// b fixed to the ground (or to a): all six relative motions locked.
    Clamp,
    /// b rigidly attached to a with the reference offset.
    Rigid,
    /// Relative rotation about the axis only, optionally driven or elastically restrained.
    Revolute {
        /// Torsional spring stiffness about the axis: moment per radian of the relative angle φ
        /// (0 for none).
        stiffness: f64,
        /// Torsional damping about the axis: moment per rad/s of φ̇ (0 for none).
        damping: f64,
        /// Prescribed relative angle φ(t); adds a sixth equation (the paper's eq 4).
        prescribed: Option<Motion>,
        /// Smooth elastic stops at ±angle (a membrane going taut).
        stop: Option<HingeStop>,
    },
    /// Coincident points, rotations free.
    Spherical,
}

/// Elastic stops of a revolute: beyond ±`angle_rad` the hinge moment grows by `stiffness` per
/// radian, blended over `smoothing_rad` so that the moment and its derivative stay continuous:
/// M_stop(φ) = k [s(φ − φ_s) − s(−φ − φ_s)], s(x) = ½(x + √(x² + ε²)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HingeStop {
    /// Relative angle φ_s at which the stops engage, rad.
    pub angle_rad: f64,
    /// Stop stiffness k_s beyond ±φ_s: moment per radian.
    pub stiffness: f64,
    /// Blend width ε, rad.
    pub smoothing_rad: f64,
}

impl HingeStop {
    /// Stop moment and its derivative at relative angle φ.
    pub fn moment(&self, phi: f64) -> (f64, f64) {
        let eps2 = self.smoothing_rad * self.smoothing_rad;
        let soft = |x: f64| {
            let r = (x * x + eps2).sqrt();
            (0.5 * (x + r), 0.5 * (1.0 + x / r))
        };
        let (up, dup) = soft(phi - self.angle_rad);
        let (down, ddown) = soft(-phi - self.angle_rad);
        (self.stiffness * (up - down), self.stiffness * (dup + ddown))
    }
}

/// A right-handed joint frame whose third axis is the unit vector `axis` (a revolute's axis).
pub fn frame_with_axis(axis: &Vector3<f64>) -> Matrix3<f64> {
    let trial = if axis.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = (trial - axis * axis.dot(&trial)).normalize();
    let e2 = axis.cross(&e1);
    Matrix3::from_columns(&[e1, e2, *axis])
}

/// A joint between two endpoints (nodes or the ground).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// What it constrains.
    pub kind: JointKind,
    /// First endpoint; a revolute's angle φ is b's rotation relative to a.
    pub a: Endpoint,
    /// Second endpoint.
    pub b: Endpoint,
    /// Hinge point in the reference configuration (global).
    pub point: Vector3<f64>,
    /// Joint frame in the reference configuration (columns e1, e2, e3; e3 is a revolute's axis).
    pub frame: Matrix3<f64>,
}

/// A concentrated force and moment on a node, scaled by a time function (and by the load factor
/// in statics).
#[derive(Debug, Clone, PartialEq)]
pub struct PointLoad {
    /// Loaded node index.
    pub node: usize,
    /// Force, global components (for a follower load, those in the reference configuration).
    pub force: Vector3<f64>,
    /// Moment, global components (for a follower load, those in the reference configuration).
    pub moment: Vector3<f64>,
    /// If true, the load's components are fixed in the node's frame (given in the reference
    /// configuration) and turn with it; otherwise they are fixed in space.
    pub follower: bool,
    /// Time history that scales the load.
    pub time: TimeFunction,
}

/// A uniform dead load per unit length on some elements of a beam, lumped half to each node.
#[derive(Debug, Clone, PartialEq)]
pub struct DistributedLoad {
    /// Loaded element indices.
    pub elements: Vec<usize>,
    /// Force per unit length, global.
    pub force_per_length: Vector3<f64>,
    /// Moment per unit length, global.
    pub moment_per_length: Vector3<f64>,
    /// Time history that scales the load.
    pub time: TimeFunction,
}

/// A multibody model: nodes, beam elements, rigid bodies, joints and loads.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Model {
    /// All nodes; a node is identified by its index here.
    pub nodes: Vec<Node>,
    /// All beam elements.
    pub elements: Vec<BeamElement>,
    /// The meshed beams.
    pub beams: Vec<BeamMesh>,
    /// Rigid bodies by name and node.
    pub bodies: Vec<(String, usize)>,
    /// All joints.
    pub joints: Vec<Joint>,
    /// Concentrated loads.
    pub point_loads: Vec<PointLoad>,
    /// Distributed loads.
    pub distributed_loads: Vec<DistributedLoad>,
    /// Gravitational acceleration, global (scaled by the load factor in statics).
    pub gravity: Vector3<f64>,
}

/// The reference line of a beam.
#[derive(Debug, Clone, PartialEq)]
pub enum ReferenceLine {
    /// Straight segments through key points.
    Polyline(Vec<Vector3<f64>>),
    /// A circular arc from `start` about `normal` through `sweep_rad` (right-hand rule).
    Arc {
        /// Centre of the circle, global.
        center: Vector3<f64>,
        /// Start of the line, global.
        start: Vector3<f64>,
        /// Swept angle, rad; its sign sets the sense about `normal`.
        sweep_rad: f64,
        /// Axis of the arc, perpendicular to `start` − `center` (any length).
        normal: Vector3<f64>,
    },
}

/// What is needed to mesh one beam.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamSpec {
    /// Beam name (for [`Model::beam`] and the node labels).
    pub name: String,
    /// The reference line.
    pub line: ReferenceLine,
    /// Number of uniform elements before the split at `stations` (at least 1).
    pub elements: usize,
    /// Direction that fixes section axis 2 after projection normal to the tangent; `None` picks the
    /// arc's inward normal, or global y (global z if y is nearly tangent).
    pub section_axis2: Option<Vector3<f64>>,
    /// Section twist (radians) at the key points (polyline) or at the two ends (arc).
    pub twist_rad: Vec<f64>,
    /// Section of the whole beam, or beyond the last graded interval.
    pub section: Section,
    /// Spanwise-graded sections: (end of the interval as a fraction of the length, section), in
    /// ascending order; an element takes the section of the interval holding its midpoint, and
    /// `section` beyond the last. Empty: `section` everywhere.
    pub graded_sections: Vec<(f64, Section)>,
    /// Arc lengths at which a node must exist (connection points).
    pub stations: Vec<f64>,
}

struct LinePoint {
    position: Vector3<f64>,
    tangent: Vector3<f64>,
    twist: f64,
    /// Arc's inward principal normal, if any.
    inward: Option<Vector3<f64>>,
}

impl ReferenceLine {
    fn length(&self) -> f64 {
        match self {
            ReferenceLine::Polyline(p) => p.windows(2).map(|w| (w[1] - w[0]).norm()).sum(),
            ReferenceLine::Arc {
                center,
                start,
                sweep_rad,
                ..
            } => (start - center).norm() * sweep_rad.abs(),
        }
    }

    fn key_lengths(&self) -> Vec<f64> {
        match self {
            ReferenceLine::Polyline(p) => {
                let mut acc = vec![0.0];
                for w in p.windows(2) {
                    let last = acc[acc.len() - 1];
                    acc.push(last + (w[1] - w[0]).norm());
                }
                acc
            }
            ReferenceLine::Arc { .. } => vec![0.0, self.length()],
        }
    }

    fn at(&self, s: f64, twist: &[f64]) -> LinePoint {
        let keys = self.key_lengths();
        let twist_at = |s: f64| -> f64 {
            if twist.is_empty() {
                return 0.0;
            }
            let i = keys.partition_point(|&k| k <= s).clamp(1, keys.len() - 1) - 1;
            let f = ((s - keys[i]) / (keys[i + 1] - keys[i])).clamp(0.0, 1.0);
            twist[i] + f * (twist[i + 1] - twist[i])
        };
        match self {
            ReferenceLine::Polyline(p) => {
                let i = keys.partition_point(|&k| k <= s).clamp(1, keys.len() - 1) - 1;
                let seg = p[i + 1] - p[i];
                let f = ((s - keys[i]) / (keys[i + 1] - keys[i])).clamp(0.0, 1.0);
                let mut tangent = seg.normalize();
                // At an interior key point, bisect the two segment directions.
                let tol = 1e-12 * keys[keys.len() - 1];
                if (s - keys[i]).abs() <= tol && i > 0 {
                    tangent = ((p[i] - p[i - 1]).normalize() + tangent).normalize();
                } else if (s - keys[i + 1]).abs() <= tol && i + 2 < p.len() {
                    tangent = ((p[i + 2] - p[i + 1]).normalize() + tangent).normalize();
                }
                LinePoint {
                    position: p[i] + f * seg,
                    tangent,
                    twist: twist_at(s),
                    inward: None,
                }
            }
            ReferenceLine::Arc {
                center,
                start,
                sweep_rad,
                normal,
            } => {
                let r0 = start - center;
                let radius = r0.norm();
                let n = normal.normalize();
                let er = r0 / radius;
                let et = n.cross(&er);
                let phi = s / radius * sweep_rad.signum();
                let radial = phi.cos() * er + phi.sin() * et;
                let tangent = (-phi.sin() * er + phi.cos() * et) * sweep_rad.signum();
                LinePoint {
                    position: center + radius * radial,
                    tangent,
                    twist: twist_at(s),
                    inward: Some(-radial),
                }
            }
        }
    }
}

impl Model {
    /// Adds a node without inertia at `position` (global) with the reference rotation
    /// `orientation`; returns its index.
    pub fn add_node(
        &mut self,
        label: String,
        position: Vector3<f64>,
        orientation: UnitQuaternion<f64>,
    ) -> usize {
        self.nodes.push(Node {
            label,
            position,
            orientation,
            inertia: NodeInertia::default(),
        });
        self.nodes.len() - 1
    }

    /// Adds a rigid body as a node at `reference` (its mass centre lies at `centre`; both global);
    /// `inertia_cg` is about the mass centre in body axes.
    pub fn add_body(
        &mut self,
        name: &str,
        mass: f64,
        inertia_cg: Matrix3<f64>,
        centre: Vector3<f64>,
        reference: Vector3<f64>,
        orientation: UnitQuaternion<f64>,
    ) -> usize {
        let id = self.add_node(format!("body {name}"), reference, orientation);
        let offset = orientation.inverse_transform_vector(&(centre - reference));
        self.nodes[id].inertia = NodeInertia::from_centre(mass, offset, inertia_cg);
        self.bodies.push((name.to_string(), id));
        id
    }

    /// Adds a concentrated mass to a node: mass centre at `offset` from the node and inertia
    /// `inertia_cg` about it, both in global axes of the reference configuration.
    pub fn add_point_mass(
        &mut self,
        node: usize,
        mass: f64,
        offset: Vector3<f64>,
        inertia_cg: Matrix3<f64>,
    ) {
        let r0 = self.nodes[node]
            .orientation
            .to_rotation_matrix()
            .into_inner();
        let lump = NodeInertia::from_centre(
            mass,
            r0.transpose() * offset,
            r0.transpose() * inertia_cg * r0,
        );
        self.nodes[node].inertia.add(&lump);
    }

    /// Meshes a beam: uniform elements in arc length, split further at required stations.
    pub fn add_beam(&mut self, spec: &BeamSpec) -> Result<usize, ModelError> {
        let what = format!("beam '{}'", spec.name);
        if spec.elements == 0 {
            return Err(ModelError::invalid(
                format!("{what}.elements"),
                "must be at least 1",
            ));
        }
        let keys = key_points(&what, &spec.line)?;
        if !spec.twist_rad.is_empty() && spec.twist_rad.len() != keys {
            return Err(ModelError::invalid(
                format!("{what}.twist_deg"),
                format!(
                    "needs one value per key point ({keys}), got {}",
                    spec.twist_rad.len()
                ),
            ));
        }
        let uniform = spec
            .section
            .inertia_per_length(&format!("{what}.section"))?;
        let graded = spec
            .graded_sections
            .iter()
            .enumerate()
            .map(|(i, (end, section))| {
                section
                    .inertia_per_length(&format!("{what}.graded_sections[{i}]"))
                    .map(|inertia| (*end, section, inertia))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let stations = mesh_stations(&what, spec)?;
        let base = self.nodes.len();
        let mut node_ids = Vec::with_capacity(stations.len());
        for (i, &s) in stations.iter().enumerate() {
            let (position, orientation) = node_pose(&what, spec, s)?;
            node_ids.push(self.add_node(
                format!("{} node {i} (s={s})", spec.name),
                position,
                orientation,
            ));
        }
        let total = spec.line.length();
        let mut element_ids = Vec::new();
        for w in 0..node_ids.len() - 1 {
            let (a, b) = (node_ids[w], node_ids[w + 1]);
            let length = stations[w + 1] - stations[w];
            let middle = 0.5 * (stations[w] + stations[w + 1]) / total;
            let (section, per_length) = graded
                .iter()
                .find(|(end, _, _)| middle <= *end)
                .map_or((&spec.section, uniform), |(_, s, i)| (*s, *i));
            let d0 = se3_relative_log(
                &self.nodes[a].position,
                &self.nodes[a].orientation,
                &self.nodes[b].position,
                &self.nodes[b].orientation,
            );
            let lump = per_length.scaled(0.5 * length);
            self.nodes[a].inertia.add(&lump);
            self.nodes[b].inertia.add(&lump);
            self.elements.push(BeamElement {
                nodes: [a, b],
                length,
                stiffness: section.stiffness,
                damping_s: section.damping_s,
                wagner: section.wagner,
                reference_strain: d0 / length,
            });
            element_ids.push(self.elements.len() - 1);
        }
        debug_assert_eq!(node_ids[0], base);
        self.beams.push(BeamMesh {
            name: spec.name.clone(),
            nodes: node_ids,
            arc_length: stations,
            elements: element_ids,
        });
        Ok(self.beams.len() - 1)
    }

    /// The meshed beam named `name`.
    pub fn beam(&self, name: &str) -> Option<&BeamMesh> {
        self.beams.iter().find(|b| b.name == name)
    }

    /// Node index of the rigid body named `name`.
    pub fn body(&self, name: &str) -> Option<usize> {
        self.bodies
            .iter()
            .find(|(n, _)| n == name)
            .map(|&(_, id)| id)
    }

    /// Number of scalar constraint equations.
    pub fn constraint_count(&self) -> usize {
        self.joints.iter().map(|j| j.kind.equations()).sum()
    }
}

impl JointKind {
    /// Number of scalar equations: 6 for a clamp or a rigid joint, 5 for a revolute (6 if
    /// prescribed), 3 for a spherical joint.
    pub fn equations(&self) -> usize {
        match self {
            JointKind::Clamp | JointKind::Rigid => 6,
            JointKind::Revolute { prescribed, .. } => 5 + usize::from(prescribed.is_some()),
            JointKind::Spherical => 3,
        }
    }
}

/// The number of key points of a reference line (an arc counts two), after checking that it is
/// well formed.
fn key_points(what: &str, line: &ReferenceLine) -> Result<usize, ModelError> {
    match line {
        ReferenceLine::Polyline(p) => {
            if p.len() < 2 {
                return Err(ModelError::invalid(
                    format!("{what}.points"),
                    "a reference line needs at least two key points",
                ));
            }
            for (i, w) in p.windows(2).enumerate() {
                if (w[1] - w[0]).norm() <= 0.0 {
                    return Err(ModelError::invalid(
                        format!("{what}.points"),
                        format!("key points {i} and {} coincide", i + 1),
                    ));
                }
            }
            Ok(p.len())
        }
        ReferenceLine::Arc {
            center,
            start,
            sweep_rad,
            normal,
        } => {
            let r0 = start - center;
            if r0.norm() <= 0.0 || normal.norm() <= 0.0 {
                return Err(ModelError::invalid(
                    format!("{what}.arc"),
                    "start must differ from center and normal must be non-zero",
                ));
            }
            if r0.normalize().dot(&normal.normalize()).abs() > 1e-9 {
                return Err(ModelError::invalid(
                    format!("{what}.arc"),
                    "normal must be perpendicular to start − center",
                ));
            }
            if *sweep_rad == 0.0 || !sweep_rad.is_finite() {
                return Err(ModelError::invalid(
                    format!("{what}.arc.sweep_deg"),
                    "must be non-zero",
                ));
            }
            Ok(2)
        }
    }
}

/// A beam's node stations in arc length: its uniform elements' ends and its required stations,
/// sorted, coincident ones merged.
fn mesh_stations(what: &str, spec: &BeamSpec) -> Result<Vec<f64>, ModelError> {
    let total = spec.line.length();
    let mut stations: Vec<f64> = (0..=spec.elements)
        .map(|i| total * i as f64 / spec.elements as f64)
        .collect();
    for &s in &spec.stations {
        if !(0.0..=total * (1.0 + 1e-12)).contains(&s) {
            return Err(ModelError::invalid(
                what,
                format!("station s={s} lies outside the beam (length {total})"),
            ));
        }
        stations.push(s.min(total));
    }
    stations.sort_by(f64::total_cmp);
    let tol = 1e-9 * total.max(1.0);
    stations.dedup_by(|b, a| (*b - *a).abs() <= tol);
    Ok(stations)
}

/// The position and orientation of a beam node at arc length `s`: axis 1 along the reference
/// line, axis 2 the section axis (given, the arc's inward normal, or global y or z) made normal to
/// it, then the twist about axis 1.
fn node_pose(
    what: &str,
    spec: &BeamSpec,
    s: f64,
) -> Result<(Vector3<f64>, UnitQuaternion<f64>), ModelError> {
    let p = spec.line.at(s, &spec.twist_rad);
    let axis2 = match (spec.section_axis2, p.inward) {
        (Some(a), _) => a,
        (None, Some(inward)) => inward,
        (None, None) => {
            if p.tangent.y.abs() < 0.99 {
                Vector3::y()
            } else {
                Vector3::z()
            }
        }
    };
    let e1 = p.tangent;
    let proj = axis2 - e1 * e1.dot(&axis2);
    if proj.norm() < 1e-6 * axis2.norm().max(1e-300) {
        return Err(ModelError::invalid(
            format!("{what}.section_axis2"),
            format!("is parallel to the reference line at s={s}; choose a direction across it"),
        ));
    }
    let e2 = proj.normalize();
    let e3 = e1.cross(&e2);
    let frame = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[e1, e2, e3]));
    let twist = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), p.twist);
    let orientation = UnitQuaternion::from_rotation_matrix(&frame) * twist;
    Ok((p.position, orientation))
}

#[cfg(test)]
mod tests {
    use super::{skew, HingeStop, Matrix3, NodeInertia, UnitQuaternion, Vector3};

    /// `moved` against point masses: m at q in the old frame is m at p + Rq in the new one, whose
    /// inertia is −m[p + Rq]×² by definition; a body about its own centre moved by the offset is
    /// `from_centre` (parallel axes). Exact up to rounding, 1e-15 relative.
    #[test]
    fn moved_inertia_is_the_point_masses_inertia() {
        let r = *UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.7, 0.2))
            .to_rotation_matrix()
            .matrix();
        let p = Vector3::new(0.05, -0.02, 0.11);
        let masses = [
            (0.3, Vector3::new(0.01, 0.02, -0.03)),
            (0.7, Vector3::new(-0.04, 0.0, 0.015)),
        ];
        let mut body = NodeInertia::default();
        let mut expected = NodeInertia::default();
        for &(m, q) in &masses {
            body.add(&NodeInertia::from_centre(m, q, Matrix3::zeros()));
            let x = p + r * q;
            expected.add(&NodeInertia {
                mass: m,
                first_moment: m * x,
                inertia: -m * skew(&x) * skew(&x),
            });
        }
        let got = body.moved(&r, p);
        assert!((got.mass - expected.mass).abs() < 1e-15);
        assert!(
            (got.first_moment - expected.first_moment).norm()
                < 1e-15 * expected.first_moment.norm()
        );
        assert!((got.inertia - expected.inertia).norm() < 1e-15 * expected.inertia.norm());
        let cg = Matrix3::new(2.0, 0.1, 0.0, 0.1, 3.0, -0.2, 0.0, -0.2, 1.5) * 1e-4;
        let centred = NodeInertia {
            mass: 0.4,
            first_moment: Vector3::zeros(),
            inertia: cg,
        };
        let shifted = centred.moved(&Matrix3::identity(), p);
        let reference = NodeInertia::from_centre(0.4, p, cg);
        assert!((shifted.inertia - reference.inertia).norm() < 1e-15 * reference.inertia.norm());
        assert!((shifted.first_moment - reference.first_moment).norm() < 1e-15);
        let half = centred.scaled(0.5);
        assert_eq!((half.mass, half.inertia), (0.2, cg * 0.5));
    }

    /// The stop moment is odd, vanishes inside the stops to O(ε²/φ_s), grows as k(|φ| − φ_s) well
    /// beyond them (exact limits of s(x) → 0 and s(x) → x), and its reported derivative matches
    /// central differences (1e-7 relative).
    #[test]
    fn hinge_stop_limits_and_derivative() {
        let stop = HingeStop {
            angle_rad: 0.35,
            stiffness: 2.0,
            smoothing_rad: 0.01,
        };
        for phi in [-1.2, -0.4, -0.35, -0.1, 0.0, 0.2, 0.35, 0.36, 0.9] {
            let (m, dm) = stop.moment(phi);
            let (mm, _) = stop.moment(-phi);
            assert!((m + mm).abs() < 1e-15, "odd at {phi}");
            let h = 1e-6;
            let fd = (stop.moment(phi + h).0 - stop.moment(phi - h).0) / (2.0 * h);
            assert!(
                (fd - dm).abs() < 1e-7 * (1.0 + dm.abs()),
                "{phi}: {fd} vs {dm}"
            );
        }
        assert!(stop.moment(0.2).0.abs() < 2.0 * 0.01f64.powi(2) / 0.15);
        let beyond = stop.moment(1.0).0;
        assert!((beyond - 2.0 * 0.65).abs() < 1e-3, "{beyond}");
    }
}
