//! Joints as holonomic constraints enforced by Lagrange multipliers (index 3): each joint is a set
//! of scalar equations built from two primitives, point coincidence and frame-vector orthogonality,
//! as in the paper's eqs (1)–(4). For each equation this module gives its value Φ, its Jacobian B
//! (with respect to global position and right body rotation increments of the two nodes), and the
//! derivative of Bᵀλ, which the consistent Newton tangent needs.
//!
//! Revolute springs and dampers are not constraints; they are evaluated here too because they share
//! the joint's frames.

use nalgebra::{Matrix6, UnitQuaternion, Vector3, Vector6};

use crate::solver::functions::Motion;
use crate::solver::lie::skew;
use crate::solver::model::{Endpoint, HingeStop, Joint, JointKind, Model};

/// Position and rotation of an endpoint (the ground is at the origin with identity rotation).
#[derive(Clone, Copy)]
pub struct Pose<'a> {
    /// Position, global (the origin for the ground).
    pub x: &'a Vector3<f64>,
    /// Rotation, body frame to global (the identity for the ground).
    pub r: &'a UnitQuaternion<f64>,
}

#[derive(Debug, Clone)]
enum Primitive {
    /// x_b + R_b r_b − x_a − R_a r_a = 0 (three equations). For the ground, r_a is the global point.
    Point { ra: Vector3<f64>, rb: Vector3<f64> },
    /// (R_a p)·(R_b q) = 0.
    Dot { p: Vector3<f64>, q: Vector3<f64> },
    /// (R_a p)·(R_b (sin φ(t) e1 + cos φ(t) e2)) = 0: fixes the relative angle about the axis.
    Angle {
        p: Vector3<f64>,
        e1: Vector3<f64>,
        e2: Vector3<f64>,
        motion: Motion,
    },
}

#[derive(Debug, Clone)]
struct Group {
    a: Endpoint,
    b: Endpoint,
    first_equation: usize,
    primitive: Primitive,
}

/// A torsional spring–damper about a revolute axis.
#[derive(Debug, Clone)]
pub struct HingeSpring {
    /// First endpoint (the joint's a).
    pub a: Endpoint,
    /// Second endpoint (the joint's b); the angle φ is b's rotation relative to a about the axis.
    pub b: Endpoint,
    /// Joint frame vectors in a's body frame (e1, e2, e3 = axis) and b's e1.
    pa: [Vector3<f64>; 3],
    qb1: Vector3<f64>,
    /// Torsional stiffness k: moment per radian of φ.
    pub stiffness: f64,
    /// Torsional damping c: moment per rad/s of φ̇.
    pub damping: f64,
    /// Elastic stops, if any.
    pub stop: Option<HingeStop>,
}

/// Values, Jacobian rows and tangent blocks of one group of 1 or 3 equations.
pub struct Linearization {
    /// Number of equations in the group: 3 (point coincidence) or 1 (orthogonality).
    pub rows: usize,
    /// Φ of each equation; only the first `rows` entries are used.
    pub value: [f64; 3],
    /// ∂Φ_r/∂(x, θ) for endpoints a and b, per row r.
    pub jac: [[Vector6<f64>; 3]; 2],
    /// ∂(Bᵀλ)/∂(x, θ): blocks [aa, ab, ba, bb].
    pub k: [Matrix6<f64>; 4],
}

/// All constraint equations of a model.
#[derive(Debug, Clone, Default)]
pub struct Constraints {
    groups: Vec<Group>,
    /// Spring–dampers of the revolutes that have a stiffness, a damping or stops.
    pub springs: Vec<HingeSpring>,
    /// Number of scalar constraint equations (and of multipliers).
    pub count: usize,
}

fn frame_in(body_rot: Option<&UnitQuaternion<f64>>, v: Vector3<f64>) -> Vector3<f64> {
    match body_rot {
        Some(r) => r.inverse_transform_vector(&v),
        None => v,
    }
}

impl Constraints {
    /// The equations of all the model's joints, numbered in joint order (each joint's point
    /// equations first).
    pub fn new(model: &Model) -> Self {
        let mut out = Constraints::default();
        for joint in &model.joints {
            out.add_joint(model, joint);
        }
        out
    }

    fn add_joint(&mut self, model: &Model, j: &Joint) {
        let pose0 = |e: Endpoint| match e {
            Endpoint::Ground => None,
            Endpoint::Node(i) => Some((model.nodes[i].position, model.nodes[i].orientation)),
        };
        let (pa, pb) = (pose0(j.a), pose0(j.b));
        let offset = |p: &Option<(Vector3<f64>, UnitQuaternion<f64>)>| match p {
            Some((x, r)) => r.inverse_transform_vector(&(j.point - x)),
            None => j.point,
        };
        let ra = offset(&pa);
        let rb = offset(&pb);
        let fa: [Vector3<f64>; 3] = std::array::from_fn(|c| {
            frame_in(pa.as_ref().map(|p| &p.1), j.frame.column(c).into_owned())
        });
        let fb: [Vector3<f64>; 3] = std::array::from_fn(|c| {
            frame_in(pb.as_ref().map(|p| &p.1), j.frame.column(c).into_owned())
        });
        let push = |primitive: Primitive, n: usize, this: &mut Self| {
            this.groups.push(Group {
                a: j.a,
                b: j.b,
                first_equation: this.count,
                primitive,
            });
            this.count += n;
        };
        push(Primitive::Point { ra, rb }, 3, self);
        match &j.kind {
            JointKind::Clamp | JointKind::Rigid => {
                push(Primitive::Dot { p: fa[1], q: fb[2] }, 1, self);
                push(Primitive::Dot { p: fa[2], q: fb[0] }, 1, self);
                push(Primitive::Dot { p: fa[0], q: fb[1] }, 1, self);
            }
            JointKind::Revolute {
                stiffness,
                damping,
                prescribed,
                stop,
            } => {
                push(Primitive::Dot { p: fa[2], q: fb[0] }, 1, self);
                push(Primitive::Dot { p: fa[2], q: fb[1] }, 1, self);
                if let Some(motion) = prescribed {
                    push(
                        Primitive::Angle {
                            p: fa[0],
                            e1: fb[0],
                            e2: fb[1],
                            motion: motion.clone(),
                        },
                        1,
                        self,
                    );
                }
                if *stiffness != 0.0 || *damping != 0.0 || stop.is_some() {
                    self.springs.push(HingeSpring {
                        a: j.a,
                        b: j.b,
                        pa: fa,
                        qb1: fb[0],
                        stiffness: *stiffness,
                        damping: *damping,
                        stop: *stop,
                    });
                }
            }
            JointKind::Spherical => {}
        }
    }

    /// The nodes each equation depends on (for the sparsity pattern).
    pub fn equation_nodes(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new(); self.count];
        for g in &self.groups {
            let n = match g.primitive {
                Primitive::Point { .. } => 3,
                _ => 1,
            };
            for e in [g.a, g.b] {
                if let Endpoint::Node(i) = e {
                    for eq in out.iter_mut().skip(g.first_equation).take(n) {
                        eq.push(i);
                    }
                }
            }
        }
        out
    }

    /// Node pairs coupled by constraint tangents or springs.
    pub fn node_pairs(&self) -> Vec<(usize, usize)> {
        let ends = self
            .groups
            .iter()
            .map(|g| (g.a, g.b))
            .chain(self.springs.iter().map(|s| (s.a, s.b)));
        ends.filter_map(|(a, b)| match (a, b) {
            (Endpoint::Node(i), Endpoint::Node(j)) => Some((i, j)),
            _ => None,
        })
        .collect()
    }

    /// Visits every group with its linearisation at time t, given the multipliers λ (actual, not
    /// scaled). `pose` returns an endpoint's pose. Without `with_stiffness` the blocks
    /// ∂(Bᵀλ)/∂(x, θ) stay zero: a residual needs only the values and the rows of B.
    pub fn for_each<'a, F, P>(
        &self,
        t: f64,
        lambda: &[f64],
        with_stiffness: bool,
        pose: P,
        mut visit: F,
    ) where
        P: Fn(Endpoint) -> Pose<'a>,
        F: FnMut(Endpoint, Endpoint, usize, &Linearization),
    {
        for g in &self.groups {
            let (a, b) = (pose(g.a), pose(g.b));
            let lin = match &g.primitive {
                Primitive::Point { ra, rb } => {
                    let l = Vector3::new(
                        lambda[g.first_equation],
                        lambda[g.first_equation + 1],
                        lambda[g.first_equation + 2],
                    );
                    point(&a, &b, ra, rb, &l, with_stiffness)
                }
                Primitive::Dot { p, q } => {
                    dot(&a, &b, p, q, lambda[g.first_equation], with_stiffness)
                }
                Primitive::Angle { p, e1, e2, motion } => {
                    let phi = motion.angle(t);
                    let (sin, cos) = phi.sin_cos();
                    let q = sin * e1 + cos * e2;
                    dot(&a, &b, p, &q, lambda[g.first_equation], with_stiffness)
                }
            };
            visit(g.a, g.b, g.first_equation, &lin);
        }
    }

    /// The constraint equations' values only.
    pub fn values<'a, P>(&self, t: f64, pose: P) -> Vec<f64>
    where
        P: Fn(Endpoint) -> Pose<'a>,
    {
        let zeros = vec![0.0; self.count];
        let mut out = vec![0.0; self.count];
        self.for_each(t, &zeros, false, pose, |_, _, k, lin| {
            out[k..k + lin.rows].copy_from_slice(&lin.value[..lin.rows]);
        });
        out
    }
}

fn point(
    a: &Pose,
    b: &Pose,
    ra: &Vector3<f64>,
    rb: &Vector3<f64>,
    lambda: &Vector3<f64>,
    with_stiffness: bool,
) -> Linearization {
    let wa = a.r * ra;
    let wb = b.r * rb;
    let value = b.x + wb - a.x - wa;
    // Rows of ∂Φ/∂θ: −R_a r̃_a on a's side is +R_a r̃_a for Φ = … − R_a r_a; x columns are ∓I.
    let ta = a.r.to_rotation_matrix().into_inner() * skew(ra);
    let tb = -b.r.to_rotation_matrix().into_inner() * skew(rb);
    let mut jac = [[Vector6::zeros(); 3]; 2];
    for r in 0..3 {
        jac[0][r][r] = -1.0;
        jac[1][r][r] = 1.0;
        for c in 0..3 {
            jac[0][r][3 + c] = ta[(r, c)];
            jac[1][r][3 + c] = tb[(r, c)];
        }
    }
    let mut k = [Matrix6::zeros(); 4];
    if with_stiffness {
        k[0].fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(-skew(ra) * skew(&a.r.inverse_transform_vector(lambda))));
        k[3].fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(skew(rb) * skew(&b.r.inverse_transform_vector(lambda))));
    }
    Linearization {
        rows: 3,
        value: value.into(),
        jac,
        k,
    }
}

fn dot(
    a: &Pose,
    b: &Pose,
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    lambda: f64,
    with_stiffness: bool,
) -> Linearization {
    let va = a.r * p;
    let vb = b.r * q;
    let a_b = a.r.inverse_transform_vector(&vb); // R_aᵀ b
    let b_a = b.r.inverse_transform_vector(&va); // R_bᵀ a
    let mut jac = [[Vector6::zeros(); 3]; 2];
    jac[0][0].fixed_rows_mut::<3>(3).copy_from(&p.cross(&a_b));
    jac[1][0].fixed_rows_mut::<3>(3).copy_from(&q.cross(&b_a));
    let mut k = [Matrix6::zeros(); 4];
    if with_stiffness {
        let rab = (a.r.inverse() * b.r).to_rotation_matrix().into_inner();
        let (sp, sq) = (skew(p), skew(q));
        k[0].fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(lambda * sp * skew(&a_b)));
        k[1].fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(-lambda * sp * rab * sq));
        k[2].fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(-lambda * sq * rab.transpose() * sp));
        k[3].fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(lambda * sq * skew(&b_a)));
    }
    Linearization {
        rows: 1,
        value: [va.dot(&vb), 0.0, 0.0],
        jac,
        k,
    }
}

/// Internal forces of a hinge spring–damper and their derivatives.
pub struct SpringLinearization {
    /// Generalized internal forces on a and b (global force, body moment).
    pub force: [Vector6<f64>; 2],
    /// ∂force/∂(x, θ), blocks [aa, ab, ba, bb] (first-order part only, see `linearize`).
    pub k: [Matrix6<f64>; 4],
    /// ∂force/∂(ẋ, Ω), blocks [aa, ab, ba, bb].
    pub g: [Matrix6<f64>; 4],
    /// Relative angle φ, rad.
    pub angle: f64,
}

impl HingeSpring {
    /// Relative rotation angle of b about the axis (principal value), and the axis in a's and b's
    /// body frames.
    pub fn angle(&self, a: &Pose, b: &Pose) -> (f64, Vector3<f64>, Vector3<f64>) {
        let e1a = a.r * self.pa[0];
        let e2a = a.r * self.pa[1];
        let e1b = b.r * self.qb1;
        let axis = a.r * self.pa[2];
        let phi = e2a.dot(&e1b).atan2(e1a.dot(&e1b));
        (phi, self.pa[2], b.r.inverse_transform_vector(&axis))
    }

    /// The tangent keeps the first-order part (dM/dφ) ∂φᵀ∂φ; the curvature term M ∂²φ is dropped,
    /// which is exact at φ = 0 and costs only Newton iterations elsewhere.
    pub fn linearize(
        &self,
        a: &Pose,
        b: &Pose,
        va: &Vector6<f64>,
        vb: &Vector6<f64>,
    ) -> SpringLinearization {
        let (phi, na, nb) = self.angle(a, b);
        let wa = Vector3::new(va[3], va[4], va[5]);
        let wb = Vector3::new(vb[3], vb[4], vb[5]);
        let rate = nb.dot(&wb) - na.dot(&wa);
        let (stop_moment, stop_stiffness) = self.stop.map_or((0.0, 0.0), |s| s.moment(phi));
        let moment = self.stiffness * phi + stop_moment + self.damping * rate;
        let tangent_stiffness = self.stiffness + stop_stiffness;
        let grads = [-na, nb];
        let mut force = [Vector6::zeros(); 2];
        let mut k = [Matrix6::zeros(); 4];
        let mut g = [Matrix6::zeros(); 4];
        for (i, gi) in grads.iter().enumerate() {
            force[i].fixed_rows_mut::<3>(3).copy_from(&(moment * gi));
            for (j, gj) in grads.iter().enumerate() {
                let outer = gi * gj.transpose();
                k[2 * i + j]
                    .fixed_view_mut::<3, 3>(3, 3)
                    .copy_from(&(tangent_stiffness * outer));
                g[2 * i + j]
                    .fixed_view_mut::<3, 3>(3, 3)
                    .copy_from(&(self.damping * outer));
            }
        }
        SpringLinearization {
            force,
            k,
            g,
            angle: phi,
        }
    }
}
