//! A lifting surface on a beam or a rigid body: blade-element strips with the 2D section model at
//! air stations on the quarter-chord line, each with its own Peters inflow states, loading the
//! beam's nodes (`strips`) or the body's node (`body_strips`, both station nodes the body, ξ = 0,
//! the spanwise lever in the offset).
//!
//! Station kinematics come from the two nodes of the element the station lies in (weights 1 − ξ
//! and ξ): position, velocity and acceleration of the reference line interpolate linearly, the
//! section frame by the relative rotation R_A exp(ξ log(R_Aᵀ R_B)), angular velocities and
//! accelerations linearly in global components. The air station sits at the quarter chord, at a
//! chordwise offset from the reference line. Its force and moment (per unit span, times the strip
//! width) move to the nodes with the same weights, the force's lever arm about the reference line
//! included, so total force and moment are preserved.
//!
//! The inflow states are Newton unknowns: each station's state equation, in A's modal coordinates
//! B ν̇ + (u/b)(ν + f w₃/₄) = 0 (peters.rs), is linearised with ν̇ = ν̇* + r δν (r the step's rate
//! coefficient, 0 in statics) and eliminated exactly from the iteration; `correct` recovers δν
//! after the solve. B is block diagonal, so the elimination costs O(N) per station.

use nalgebra::{Matrix3, Matrix6, SMatrix, UnitQuaternion, Vector3, Vector6};

use crate::aero::coefficients::CoefficientModel;
use crate::aero::peters::PetersInflow;
use crate::aero::section::{self, SectionData, SectionMotion, WakeForcing};
use crate::solver::functions::TimeFunction;
use crate::solver::lie::{skew, so3_alpha, so3_exp, so3_exp_and_tangent_coefficients, so3_log};
use crate::solver::model::Model;
use crate::solver::system::{AppliedLoads, LoadJacobian, LoadProvider, State, StepParameters};

/// The air: uniform velocity plus a gust velocity scaled by a time function.
#[derive(Debug, Clone, PartialEq)]
pub struct Air {
    /// Air density ρ.
    pub density: f64,
    /// Uniform air velocity, global.
    pub velocity: Vector3<f64>,
    /// Gust velocity, global, added in proportion to `gust_time`.
    pub gust_velocity: Vector3<f64>,
    /// Time history that scales the gust.
    pub gust_time: TimeFunction,
}

impl Air {
    fn velocity_at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let h = 1e-6 * (1.0 + t.abs());
        let g = self.gust_time.value(t);
        let rate = (self.gust_time.value(t + h) - self.gust_time.value(t - h)) / (2.0 * h);
        (
            self.velocity + self.gust_velocity * g,
            self.gust_velocity * rate,
        )
    }
}

/// One blade-element strip.
#[derive(Debug, Clone, PartialEq)]
pub struct Station {
    /// Nodes (A, B) of the element the station lies in; both the body's node on a rigid body.
    pub nodes: [usize; 2],
    /// Position within the element, 0 at node A and 1 at node B.
    pub xi: f64,
    /// Arc length along the beam (for output).
    pub s: f64,
    /// Strip width (span).
    pub width: f64,
    /// Semichord b.
    pub semichord: f64,
    /// Chord direction (leading to trailing edge), section frame.
    pub chord_axis: Vector3<f64>,
    /// Upper normal of the aerofoil, section frame.
    pub normal_axis: Vector3<f64>,
    /// Air station (quarter chord) relative to the reference line, section frame.
    pub offset: Vector3<f64>,
}

/// What defines a surface.
#[derive(Debug, Clone)]
pub struct SurfaceSpec {
    /// Surface name.
    pub name: String,
    /// The strips.
    pub stations: Vec<Station>,
    /// Number N of Peters states per station.
    pub inflow_states: usize,
    /// Floor of the wake convection speed.
    pub wake_speed_floor: f64,
    /// What drives the inflow states.
    pub wake_forcing: WakeForcing,
}

/// A row of derivatives with respect to g = (v_s, ω_s, a_s, α_s, φ_s).
type Row = [f64; 15];

/// Adds `v` to block `block` (3 columns) of `row`.
fn put(row: &mut Row, block: usize, v: Vector3<f64>) {
    for c in 0..3 {
        row[3 * block + c] += v[c];
    }
}

/// Per-station linearisation kept from `evaluate` for `correct`. With J = rB + (u/b)I and
/// ∂R/∂g = v1 ⊗ du/dg + v2 ⊗ dw/dg, g = (v_s, ω_s, a_s, α_s, φ_s), the state correction is
/// δν = −(J⁻¹R + J⁻¹v1 du + J⁻¹v2 dw); the three vectors live in `LiftingSurface::solved`.
/// An evaluation without the Jacobian (a chord iteration, which solves with the matrix of the
/// last full one) keeps the linearisation of the last evaluation with it and only renews J⁻¹R:
/// the chord method on the whole system, structure and inflow states alike.
#[derive(Debug, Clone, Copy, Default)]
struct Linearization {
    du_dg: Row,
    dw_dg: Row,
    rate: f64,
    frame_rate: [Matrix3<f64>; 2],
    /// J's shift u/b (0 until a linearisation exists) and ∂(f_t, f_n, m)/∂λ0.
    shift: f64,
    d_lambda0: [f64; 3],
}

/// Section outputs recorded for probes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StationOutput {
    /// Effective angle of attack, rad.
    pub alpha: f64,
    /// Induced inflow λ0.
    pub lambda0: f64,
    /// Force per unit span at the air station, global.
    pub force: Vector3<f64>,
    /// Moment per unit span about the air station, global.
    pub moment: Vector3<f64>,
    /// The air station's position, global.
    pub position: Vector3<f64>,
    /// The air station's velocity, global.
    pub velocity: Vector3<f64>,
    /// The section's angular velocity, global.
    pub angular_velocity: Vector3<f64>,
    /// Strip width (span).
    pub width: f64,
}

/// A lifting surface as a [`LoadProvider`]: the strips' section loads on their nodes, with
/// each station's Peters inflow states as Newton unknowns eliminated station by station.
pub struct LiftingSurface {
    /// What defines it.
    pub spec: SurfaceSpec,
    air: Air,
    inflow: PetersInflow,
    model: Box<dyn CoefficientModel>,
    /// Modal inflow states ν, their rates and the auxiliary rates, N per station, station after
    /// station.
    nu: Vec<f64>,
    nu_dot: Vec<f64>,
    aux: Vec<f64>,
    start_nu: Vec<f64>,
    start_nu_dot: Vec<f64>,
    lin: Vec<Linearization>,
    /// J⁻¹R, J⁻¹v1, J⁻¹v2 per station (3N each), from the latest evaluation.
    solved: Vec<f64>,
    /// Station outputs of the latest evaluation.
    outputs: Vec<StationOutput>,
    /// The coupled node pairs (row, column), sorted, and each station's four pair indices (AA,
    /// AB, BA, BB).
    pairs: Vec<(usize, usize)>,
    station_blocks: Vec<[usize; 4]>,
    /// Per pair, summed over its stations: w_i w_j ∂(F, M + ρ×F)/∂(v_s, ω_s, a_s, α_s) (global
    /// rows), w_i ∂(…)/∂φ_s · M_j, and (diagonal pairs) the nodal body moment.
    pair_sums: Vec<PairSum>,
}

/// One coupled node pair's derivative sums over its stations (rows: force, moment about the
/// reference line, global): w_i w_j ∂/∂(v_s, ω_s, a_s, α_s), w_i ∂/∂φ_s · M_j, and (diagonal pairs)
/// the nodal body moment. Row-major, the layout the per-station accumulation streams through.
/// `fresh` marks a sum not yet written in this evaluation: the first contribution overwrites it,
/// so no evaluation has to clear them all first.
#[derive(Debug, Clone, Copy)]
struct PairSum {
    g: [[f64; 12]; 6],
    phi: [[f64; 3]; 6],
    body_moment: Vector3<f64>,
    fresh: bool,
}

impl Default for PairSum {
    fn default() -> Self {
        Self {
            g: [[0.0; 12]; 6],
            phi: [[0.0; 3]; 6],
            body_moment: Vector3::zeros(),
            fresh: true,
        }
    }
}

/// `acc` = `v` (when `assign`) or `acc` + `v`, element by element, for rows of any width.
fn accumulate<const N: usize>(acc: &mut [[f64; N]], rows: &[[f64; N]], assign: bool) {
    for (a_row, v_row) in acc.iter_mut().zip(rows) {
        if assign {
            *a_row = *v_row;
        } else {
            for (a, v) in a_row.iter_mut().zip(v_row) {
                *a += v;
            }
        }
    }
}

/// The derivative sums of one element's stations before they go to its four node pairs (AA, AB,
/// BA, BB): the g-part by weight product (w_A², w_A w_B, w_B²; AB and BA share theirs), the
/// φ-part by (row node, column node). Kept small so that it stays in L1 while the element's
/// stations stream through it, and reused from element to element: `empty` makes the next
/// station's contribution overwrite it instead of adding to it.
struct ElementSums {
    slots: [usize; 4],
    empty: bool,
    g: [[[f64; 12]; 6]; 3],
    phi: [[[f64; 3]; 6]; 4],
    body_moment: [Vector3<f64>; 2],
}

impl ElementSums {
    fn new() -> Self {
        Self {
            slots: [usize::MAX; 4],
            empty: true,
            g: [[[0.0; 12]; 6]; 3],
            phi: [[[0.0; 3]; 6]; 4],
            body_moment: [Vector3::zeros(); 2],
        }
    }

    fn add(
        &mut self,
        dline: &[[f64; 15]; 6],
        phi_by_node: &[[[f64; 3]; 6]; 2],
        [wa, wb]: [f64; 2],
        body_moments: &[Vector3<f64>; 2],
    ) {
        let assign = std::mem::take(&mut self.empty);
        for (acc, w) in self.g.iter_mut().zip([wa * wa, wa * wb, wb * wb]) {
            for (acc_row, line) in acc.iter_mut().zip(dline) {
                for (a, v) in acc_row.iter_mut().zip(&line[..12]) {
                    *a = if assign { w * v } else { *a + w * v };
                }
            }
        }
        for (pair, acc) in self.phi.iter_mut().enumerate() {
            let (w, node) = ([wa, wb][pair / 2], pair % 2);
            for (acc_row, line) in acc.iter_mut().zip(&phi_by_node[node]) {
                for (a, v) in acc_row.iter_mut().zip(line) {
                    *a = if assign { w * v } else { *a + w * v };
                }
            }
        }
        if assign {
            self.body_moment = *body_moments;
        } else {
            self.body_moment[0] += body_moments[0];
            self.body_moment[1] += body_moments[1];
        }
    }

    /// Adds the sums to their pairs and empties them for the next element (`slots`).
    fn flush(&mut self, pair_sums: &mut [PairSum], slots: [usize; 4]) {
        if !self.empty {
            for (pair, &slot) in self.slots.iter().enumerate() {
                let sum = &mut pair_sums[slot];
                let assign = std::mem::take(&mut sum.fresh);
                accumulate(&mut sum.g, &self.g[[0, 1, 1, 2][pair]], assign);
                accumulate(&mut sum.phi, &self.phi[pair], assign);
                let moment = match pair {
                    0 => self.body_moment[0],
                    3 => self.body_moment[1],
                    _ => Vector3::zeros(),
                };
                sum.body_moment = if assign {
                    moment
                } else {
                    sum.body_moment + moment
                };
            }
        }
        self.slots = slots;
        self.empty = true;
    }
}

/// Kinematics of a station in global components.
struct Kinematics {
    rot: Matrix3<f64>,
    /// Global rotation increment of the section frame per body rotation increment of node A and B:
    /// R_s = R_A exp(ξψ), ψ = log(R_Aᵀ R_B), gives M_B = R_s ξ T(ξψ) T⁻¹(ψ) and
    /// M_A = R_s [R(ξψ)ᵀ − ξ T(ξψ) T⁻¹(ψ) R(ψ)ᵀ].
    frame_rate: [Matrix3<f64>; 2],
    rho: Vector3<f64>,
    v_p: Vector3<f64>,
    a_p: Vector3<f64>,
    omega: Vector3<f64>,
    alpha: Vector3<f64>,
}

/// What the stations of one element share: its nodes' frames and motion in global components.
struct ElementKinematics {
    nodes: [usize; 2],
    ra: UnitQuaternion<f64>,
    /// ψ = log(R_Aᵀ R_B), and the element's parts of the frame-rate chain, formed when a station
    /// first needs them (residual-only evaluations keep the frame rates of the last
    /// linearisation).
    rel: Vector3<f64>,
    frame_parts: Option<FrameParts>,
    /// Node rotation matrices (body to global).
    rot: [Matrix3<f64>; 2],
    x: [Vector3<f64>; 2],
    v: [Vector3<f64>; 2],
    a: [Vector3<f64>; 2],
    omega: [Vector3<f64>; 2],
    alpha: [Vector3<f64>; 2],
}

/// An element's parts of its stations' frame rates: ψ~ and ψ~² for ψ = log(R_Aᵀ R_B), θ² and
/// T⁻¹(ψ)'s coefficient α(θ²), and R(ψ)ᵀ = R_Bᵀ R_A.
struct FrameParts {
    k: Matrix3<f64>,
    k2: Matrix3<f64>,
    theta2: f64,
    alpha: f64,
    r_rel_t: Matrix3<f64>,
}

impl FrameParts {
    fn new(rel: &Vector3<f64>, ra: &Matrix3<f64>, rb: &Matrix3<f64>) -> Self {
        let k = skew(rel);
        let theta2 = rel.norm_squared();
        Self {
            k,
            k2: k * k,
            theta2,
            alpha: so3_alpha(theta2),
            r_rel_t: rb.transpose() * ra,
        }
    }
}

impl ElementKinematics {
    fn new(nodes: [usize; 2], state: &State) -> Self {
        let [a, b] = nodes;
        let ra = state.rotation[a];
        let rel = so3_log(&(ra.inverse() * state.rotation[b]));
        let rot = [
            ra.to_rotation_matrix().into_inner(),
            state.rotation[b].to_rotation_matrix().into_inner(),
        ];
        let lin = |v: &Vector6<f64>| Vector3::new(v[0], v[1], v[2]);
        let ang = |k: usize, v: &Vector6<f64>| rot[k] * Vector3::new(v[3], v[4], v[5]);
        Self {
            nodes,
            ra,
            rel,
            frame_parts: None,
            x: [state.position[a], state.position[b]],
            v: [lin(&state.velocity[a]), lin(&state.velocity[b])],
            a: [lin(&state.acceleration[a]), lin(&state.acceleration[b])],
            omega: [ang(0, &state.velocity[a]), ang(1, &state.velocity[b])],
            alpha: [
                ang(0, &state.acceleration[a]),
                ang(1, &state.acceleration[b]),
            ],
            rot,
        }
    }

    /// The station's point on the reference line.
    fn position(&self, st: &Station) -> Vector3<f64> {
        (1.0 - st.xi) * self.x[0] + st.xi * self.x[1]
    }

    /// The station's kinematics; its frame rate only `with_frame_rate` (zero otherwise).
    #[inline(always)]
    fn station(&mut self, st: &Station, with_frame_rate: bool) -> Kinematics {
        let (wa, wb) = (1.0 - st.xi, st.xi);
        let (rot, frame_rate) = if with_frame_rate {
            let xi = st.xi;
            let (part, c1, c2) = so3_exp_and_tangent_coefficients(&(self.rel * xi));
            let rs: UnitQuaternion<f64> = self.ra * part;
            let rot = rs.to_rotation_matrix().into_inner();
            let (rel, [ra, rb]) = (self.rel, self.rot);
            let parts = self
                .frame_parts
                .get_or_insert_with(|| FrameParts::new(&rel, &ra, &rb));
            // M_B = R_s ξ T(ξψ) T⁻¹(ψ) and, as R_s R(ξψ)ᵀ = R_A, M_A = R_A − M_B R(ψ)ᵀ. T(ξψ) =
            // I − c1ξψ~ + c2ξ²ψ~² and T⁻¹(ψ) = I + ½ψ~ + αψ~² are polynomials in ψ~, and
            // ψ~³ = −θ²ψ~, so their product is I + p1ψ~ + p2ψ~².
            let (a, t2) = (parts.alpha, parts.theta2);
            let q = 1.0 - a * t2;
            let p1 = 0.5 - c1 * xi * q - 0.5 * c2 * xi * xi * t2;
            let p2 = a - 0.5 * c1 * xi + c2 * xi * xi * q;
            let m_b = rot * ((Matrix3::identity() + p1 * parts.k + p2 * parts.k2) * xi);
            let frame_rate = [ra - m_b * parts.r_rel_t, m_b];
            (rot, frame_rate)
        } else {
            let rs: UnitQuaternion<f64> = self.ra * so3_exp(&(self.rel * st.xi));
            (rs.to_rotation_matrix().into_inner(), [Matrix3::zeros(); 2])
        };
        let rho = rot * st.offset;
        let omega = wa * self.omega[0] + wb * self.omega[1];
        let alpha = wa * self.alpha[0] + wb * self.alpha[1];
        let v_s = wa * self.v[0] + wb * self.v[1];
        let a_s = wa * self.a[0] + wb * self.a[1];
        Kinematics {
            rot,
            frame_rate,
            rho,
            v_p: v_s + omega.cross(&rho),
            a_p: a_s + alpha.cross(&rho) + omega.cross(&omega.cross(&rho)),
            omega,
            alpha,
        }
    }
}

#[cfg(test)]
fn kinematics(st: &Station, state: &State) -> Kinematics {
    ElementKinematics::new(st.nodes, state).station(st, true)
}

impl LiftingSurface {
    /// The surface of `spec` in `air` with the coefficient model `model`; the inflow states are zero
    /// until the provider is initialised. Fails unless 1 ≤ `spec.inflow_states` ≤ `MAX_STATES`.
    pub fn new(
        spec: SurfaceSpec,
        air: Air,
        model: Box<dyn CoefficientModel>,
    ) -> Result<Self, String> {
        let inflow = PetersInflow::new(spec.inflow_states).map_err(|e| e.to_string())?;
        let n = inflow.len();
        let count = spec.stations.len();
        let zeros = vec![0.0; n * count];
        Ok(Self {
            spec,
            air,
            inflow,
            model,
            nu: zeros.clone(),
            nu_dot: zeros.clone(),
            aux: zeros.clone(),
            start_nu: zeros.clone(),
            start_nu_dot: zeros,
            lin: vec![Linearization::default(); count],
            solved: vec![0.0; 3 * n * count],
            outputs: vec![StationOutput::default(); count],
            pairs: Vec::new(),
            station_blocks: Vec::new(),
            pair_sums: Vec::new(),
        }
        .with_blocks())
    }

    fn with_blocks(mut self) -> Self {
        let pairs = self.couplings();
        self.pair_sums = vec![PairSum::default(); pairs.len()];
        let index = |i: usize, j: usize| {
            pairs
                .binary_search(&(i, j))
                .expect("pair listed by couplings")
        };
        self.station_blocks = self
            .spec
            .stations
            .iter()
            .map(|st| {
                let [a, b] = st.nodes;
                [index(a, a), index(a, b), index(b, a), index(b, b)]
            })
            .collect();
        self.pairs = pairs;
        self
    }

    /// The station outputs of the latest evaluation, one per station in `spec.stations`' order.
    /// A surface moved into a [`System`](crate::solver::system::System) is read back through
    /// `System::provider::<LiftingSurface>`.
    pub fn outputs(&self) -> &[StationOutput] {
        &self.outputs
    }

    /// Section motion of a station and the derivatives of its inputs (u0, w_qc, rate, w0_dot,
    /// rate_dot) with respect to g = (v_s, ω_s, a_s, α_s, φ_s), plus the aero axes; `air` is the
    /// air velocity and its rate.
    /// Without `all_derivatives` only those of u0, w_qc and rate are formed (all the inflow
    /// correction needs); the rest stay zero.
    #[cfg(test)]
    fn section_inputs(
        st: &Station,
        kin: &Kinematics,
        air: (Vector3<f64>, Vector3<f64>),
        all_derivatives: bool,
    ) -> (SectionMotion, [Row; 5], [Vector3<f64>; 3]) {
        let (m, axes) = Self::section_motion(st, kin, air);
        let d = Self::input_derivatives(st, kin, air, axes, all_derivatives);
        (m, d, axes)
    }

    /// The derivatives of `section_inputs`, given the aero axes (e_s, e_t, e_n).
    fn input_derivatives(
        st: &Station,
        kin: &Kinematics,
        (air, air_dot): (Vector3<f64>, Vector3<f64>),
        [e_s, e_t, e_n]: [Vector3<f64>; 3],
        all_derivatives: bool,
    ) -> [Row; 5] {
        let vr = air - kin.v_p;
        let b = st.semichord;
        // Derivatives of v_P = v_s + ω×ρ and a_P = a_s + α×ρ + ω×(ω×ρ) with respect to the g
        // blocks (V, W, A, AL, PHI), ρ turning with φ (δρ = δφ×ρ), applied transposed to a vector
        // e as the gradient of e·v_P or e·a_P; (a~b~)ᵀ = b~a~ turns each into cross products:
        // ∂(e·v_P)/∂ω = ρ×e, ∂(e·v_P)/∂φ = −ρ×(ω×e), ∂(e·a_P)/∂ω = (ω×ρ)×e − ρ×(ω×e),
        // ∂(e·a_P)/∂α = ρ×e, ∂(e·a_P)/∂φ = −ρ×(α×e) + ρ×(ω×(ω×e)).
        let (rho, omega, alpha) = (&kin.rho, &kin.omega, &kin.alpha);
        let vp_w = |e: &Vector3<f64>| rho.cross(e);
        let vp_phi = |e: &Vector3<f64>| -rho.cross(&omega.cross(e));
        let mut d = [[0.0; 15]; 5];
        // u0 = Vr·e_t with Vr = air − v_P.
        for (k, e) in [(0usize, e_t), (1, e_n)] {
            put(&mut d[k], 0, -e);
            put(&mut d[k], 1, -vp_w(&e));
            put(&mut d[k], 4, -vp_phi(&e) + e.cross(&vr));
        }
        put(&mut d[2], 1, -e_s);
        put(&mut d[2], 4, -e_s.cross(omega));
        if !all_derivatives {
            return d;
        }
        let ap_w = |e: &Vector3<f64>| omega.cross(rho).cross(e) - rho.cross(&omega.cross(e));
        let ap_al = |e: &Vector3<f64>| rho.cross(e);
        let ap_phi = |e: &Vector3<f64>| {
            -rho.cross(&alpha.cross(e)) + rho.cross(&omega.cross(&omega.cross(e)))
        };
        put(&mut d[4], 3, -e_s);
        put(&mut d[4], 4, -e_s.cross(alpha));
        // w0_dot = −a_P·e_n + Vr·(ω × e_n) + ȧir·e_n − ½b α·e_s.
        let cross_n = omega.cross(&e_n);
        put(&mut d[3], 0, -cross_n);
        put(&mut d[3], 1, -vp_w(&cross_n) - ap_w(&e_n) + e_n.cross(&vr));
        put(&mut d[3], 2, -e_n);
        put(&mut d[3], 3, -ap_al(&e_n) - 0.5 * b * e_s);
        put(
            &mut d[3],
            4,
            // e_n turning: (ȧir − a_P)·(δφ × e_n) and Vr·(ω × (δφ × e_n)) = δφ·((ω·e_n)Vr − (Vr·e_n)ω);
            // e_s turning in −½b α·e_s.
            -ap_phi(&e_n) + e_n.cross(&(air_dot - kin.a_p)) - vp_phi(&cross_n)
                + vr * omega.dot(&e_n)
                - omega * vr.dot(&e_n)
                - 0.5 * b * e_s.cross(alpha),
        );
        d
    }

    /// Section motion of a station and its aero axes (e_s, e_t, e_n), without derivatives.
    #[inline(always)]
    fn section_motion(
        st: &Station,
        kin: &Kinematics,
        (air, air_dot): (Vector3<f64>, Vector3<f64>),
    ) -> (SectionMotion, [Vector3<f64>; 3]) {
        let e_t = kin.rot * st.chord_axis;
        let e_n = kin.rot * st.normal_axis;
        // Span axis of the aerofoil: nose-up rotation is about −e_s = e_n × e_t.
        let e_s = e_t.cross(&e_n);
        let vr = air - kin.v_p;
        let b = st.semichord;
        let m = SectionMotion {
            u0: vr.dot(&e_t),
            w_qc: vr.dot(&e_n),
            rate: -kin.omega.dot(&e_s),
            w0_dot: (air_dot - kin.a_p).dot(&e_n) + vr.dot(&kin.omega.cross(&e_n))
                - 0.5 * b * kin.alpha.dot(&e_s),
            rate_dot: -kin.alpha.dot(&e_s),
        };
        (m, [e_s, e_t, e_n])
    }

    /// Sets station `k`'s states to the steady inflow of a wake forcing velocity `wf`.
    fn set_steady(&mut self, k: usize, wf: f64) {
        let n = self.inflow.len();
        for (v, f) in self.nu[k * n..(k + 1) * n]
            .iter_mut()
            .zip(self.inflow.modal.forcing.iter())
        {
            *v = -f * wf;
        }
    }
}

impl LoadProvider for LiftingSurface {
    fn couplings(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for st in &self.spec.stations {
            for &i in &st.nodes {
                for &j in &st.nodes {
                    out.push((i, j));
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    fn initialize(&mut self, time: f64, state: &State) {
        for k in 0..self.spec.stations.len() {
            let st = &self.spec.stations[k];
            let kin = ElementKinematics::new(st.nodes, state).station(st, false);
            let (m, _) = Self::section_motion(st, &kin, self.air.velocity_at(time));
            let w34 = m.w_qc + st.semichord * m.rate;
            let (wf, _, _) = self
                .spec
                .wake_forcing
                .velocity(self.model.as_ref(), m.u0, w34);
            self.set_steady(k, wf);
        }
        self.nu_dot.fill(0.0);
        self.aux.fill(0.0);
        self.lin.fill(Linearization::default());
    }

    fn internal_states(&self) -> Vec<f64> {
        [self.nu.as_slice(), self.nu_dot.as_slice()].concat()
    }

    /// ν are velocities and scale with `rate`, their rates with `rate²`; the auxiliary rates start
    /// equal to the true ones, as at any start.
    fn restore_internal_states(&mut self, states: &[f64], rate: f64) -> bool {
        let n = self.nu.len();
        if states.len() != 2 * n {
            return false;
        }
        let (nu, nu_dot) = states.split_at(n);
        for (v, s) in self.nu.iter_mut().zip(nu) {
            *v = rate * s;
        }
        for (v, s) in self.nu_dot.iter_mut().zip(nu_dot) {
            *v = rate * rate * s;
        }
        self.aux.clone_from(&self.nu_dot);
        true
    }

    fn begin_step(&mut self, p: &StepParameters) {
        self.start_nu.clone_from(&self.nu);
        self.start_nu_dot.clone_from(&self.nu_dot);
        for ((nu, &rate), &aux) in self.nu.iter_mut().zip(&self.nu_dot).zip(&self.aux) {
            let b_new = (rate - aux * p.alpha_m) / (1.0 - p.alpha_m);
            *nu += (aux * (1.0 - p.gamma) + b_new * p.gamma) * p.dt;
        }
    }

    fn end_step(&mut self, p: &StepParameters) {
        for ((aux, &start), &rate) in self
            .aux
            .iter_mut()
            .zip(&self.start_nu_dot)
            .zip(&self.nu_dot)
        {
            *aux = (start * p.alpha_f + rate * (1.0 - p.alpha_f) - *aux * p.alpha_m)
                / (1.0 - p.alpha_m);
        }
    }

    fn evaluate(&mut self, time: f64, state: &State, rate: f64, out: &mut AppliedLoads) {
        let want = out.want_jacobian;
        if want {
            for sum in self.pair_sums.iter_mut() {
                sum.fresh = true;
            }
        }
        let air = self.air.velocity_at(time);
        let mut element: Option<ElementKinematics> = None;
        let mut sums = ElementSums::new();
        for k in 0..self.spec.stations.len() {
            let nodes = self.spec.stations[k].nodes;
            // Stations run along the beam, so an element's are consecutive.
            if element.as_ref().is_none_or(|e| e.nodes != nodes) {
                element = Some(ElementKinematics::new(nodes, state));
            }
            let Some(elem) = element.as_mut() else {
                continue;
            };
            if let Some(rows) = self.station(k, elem, air, rate, want, &mut out.force) {
                let slots = self.station_blocks[k];
                if sums.slots != slots {
                    sums.flush(&mut self.pair_sums, slots);
                }
                sums.add(
                    &rows.lines,
                    &rows.phi_by_node,
                    rows.weights,
                    &rows.body_moments,
                );
            }
        }
        if want {
            sums.flush(&mut self.pair_sums, [usize::MAX; 4]);
            self.push_pair_jacobians(state, &mut out.jacobian);
        }
    }

    fn correct(&mut self, state: &State, delta: &[f64], gamma_prime: f64, beta_prime: f64) {
        let n = self.inflow.len();
        // Per node of the current element (stations run along the beam, so an element's are
        // consecutive): δx, the changes of ω and α in global components, and δθ in body ones.
        // With ω = RΩ, δΩ = γ′δθ and δR = R δθ~: δω = R(γ′δθ − Ω×δθ), and α alike with β′ and Ω̇.
        let mut element: Option<([usize; 2], [NodeCorrection; 2])> = None;
        for k in 0..self.spec.stations.len() {
            let lin = &self.lin[k];
            if lin.rate == 0.0 {
                continue;
            }
            let st = &self.spec.stations[k];
            let node_corrections = match element {
                Some((nodes, c)) if nodes == st.nodes => c,
                _ => {
                    let c = st.nodes.map(|i| {
                        let d = &delta[6 * i..6 * i + 6];
                        let body = Vector3::new(d[3], d[4], d[5]);
                        let angular = |v: &Vector6<f64>| Vector3::new(v[3], v[4], v[5]);
                        let (w, w_dot) =
                            (angular(&state.velocity[i]), angular(&state.acceleration[i]));
                        let r = &state.rotation[i];
                        [
                            Vector3::new(d[0], d[1], d[2]),
                            r * (gamma_prime * body - w.cross(&body)),
                            r * (beta_prime * body - w_dot.cross(&body)),
                            body,
                        ]
                    });
                    element = Some((st.nodes, c));
                    c
                }
            };
            // δg from the nodal corrections: δv = γ′δx, δa = β′δx, δω and δα as above, and
            // δφ = Σ M_j δθ_j.
            let [[dx_a, dw_a, dal_a, body_a], [dx_b, dw_b, dal_b, body_b]] = node_corrections;
            let (wa, wb) = (1.0 - st.xi, st.xi);
            let dx = wa * dx_a + wb * dx_b;
            let dg = [
                gamma_prime * dx,
                wa * dw_a + wb * dw_b,
                beta_prime * dx,
                wa * dal_a + wb * dal_b,
                lin.frame_rate[0] * body_a + lin.frame_rate[1] * body_b,
            ];
            let along = |row: &Row| {
                dg.iter()
                    .enumerate()
                    .map(|(b, v)| row[3 * b] * v.x + row[3 * b + 1] * v.y + row[3 * b + 2] * v.z)
                    .sum::<f64>()
            };
            let du = along(&lin.du_dg);
            let dw = along(&lin.dw_dg);
            let x = &self.solved[3 * n * k..3 * n * (k + 1)];
            for i in 0..n {
                let dnu = -(x[i] + x[n + i] * du + x[2 * n + i] * dw);
                self.nu[k * n + i] += dnu;
                self.nu_dot[k * n + i] += dnu * lin.rate;
            }
        }
    }
}

/// A node's correction as the inflow recovery reads it: δx, δω and δα in global components, δθ
/// in body ones.
type NodeCorrection = [Vector3<f64>; 4];

/// Strips of equal width along a span, stations at their centres.
pub struct StripLayout<'a> {
    /// Number of strips.
    pub count: usize,
    /// Chord as a function of the arc length fraction s/L.
    pub chord: &'a dyn Fn(f64) -> f64,
    /// Nose-up twist (radians) of the aerofoil relative to the section frame, as a function of s/L.
    pub twist: &'a dyn Fn(f64) -> f64,
    /// Where the span's reference line lies along the chord, as a fraction from the leading edge.
    pub reference_chord_fraction: f64,
    /// +1: the upper normal is section axis 3; −1: its opposite (the chord is always axis 2).
    pub normal_sign: f64,
}

impl LiftingSurface {
    /// One station of an evaluation: its kinematics, section loads and inflow solve, its output
    /// record and its loads on the element's nodes (added to `force`); on a full evaluation
    /// (`want`) also its derivative rows.
    #[inline(always)]
    fn station(
        &mut self,
        k: usize,
        elem: &mut ElementKinematics,
        air: (Vector3<f64>, Vector3<f64>),
        rate: f64,
        want: bool,
        force: &mut [Vector6<f64>],
    ) -> Option<StationRows> {
        // Linearise at every full evaluation, and whenever there is no linearisation of this
        // step to keep (the first evaluation, or a new rate coefficient).
        let frozen = self.lin[k].shift > 0.0 && self.lin[k].rate == rate;
        let linearize = want || !frozen;
        let st = &self.spec.stations[k];
        let kin = elem.station(st, linearize);
        let (m, axes) = Self::section_motion(st, &kin, air);
        let inputs = linearize.then(|| Self::input_derivatives(st, &kin, air, axes, want));
        let loads = self.station_loads(k, &m, inputs.as_ref(), rate, &kin);
        let [e_s, e_t, e_n] = axes;
        let dl0_const = -self.inflow.modal.induced(self.inverse_residual(k));
        let value = loads.value;
        let eff: [f64; 3] = std::array::from_fn(|r| value[r] + loads.d_lambda0[r] * dl0_const);
        let st = &self.spec.stations[k];
        self.outputs[k] = StationOutput {
            alpha: loads.alpha,
            lambda0: loads.lambda0,
            force: e_t * value[0] + e_n * value[1],
            moment: -e_s * value[2],
            position: elem.position(st) + kin.rho,
            velocity: kin.v_p,
            angular_velocity: kin.omega,
            width: st.width,
        };
        let applied = StationForce::of(st, &kin, axes, eff);
        let body_moments = applied.body_moments(&elem.rot);
        applied.add_to_nodes(st, &body_moments, force);
        match (want, loads.linearization, inputs) {
            (true, Some((l, dl0_dinputs)), Some(dinp)) => Some(StationRows::of(
                st,
                &kin,
                axes,
                (&applied, body_moments),
                (&l, &dinp, &dl0_dinputs),
            )),
            _ => None,
        }
    }

    /// J⁻¹R of station `k`'s inflow equations, from its latest solve.
    fn inverse_residual(&self, k: usize) -> &[f64] {
        let n = self.inflow.len();
        &self.solved[3 * n * k..3 * n * k + n]
    }

    /// Station `k`'s section loads for motion `m`, and the solve of its inflow equations
    /// R = B ν̇ + (u/b)(ν + f w_f) with J = rB + (u/b)I: J⁻¹R always; with the input derivatives
    /// `inputs` (a linearising evaluation) also J⁻¹v1 and J⁻¹v2, v1 = (ν + f w_f)/b,
    /// v2 = (u/b) f, so that δν = −J⁻¹(R + v1 du + v2 dw_f), and the linearisation `correct` and
    /// the residual-only evaluations use. In statics (`rate` 0) the states are first set to the
    /// steady inflow of the current motion.
    #[inline(always)]
    fn station_loads(
        &mut self,
        k: usize,
        m: &SectionMotion,
        inputs: Option<&[Row; 5]>,
        rate: f64,
        kin: &Kinematics,
    ) -> StationLoads {
        let n = self.inflow.len();
        let st = &self.spec.stations[k];
        let b = st.semichord;
        let data = SectionData {
            semichord: b,
            air_density: self.air.density,
            wake_forcing: self.spec.wake_forcing,
        };
        let modal = &self.inflow.modal;
        let states = k * n..(k + 1) * n;
        let w34 = m.w_qc + b * m.rate;
        if rate == 0.0 {
            let (wf, _, _) = data.wake_forcing.velocity(self.model.as_ref(), m.u0, w34);
            for (v, f) in self.nu[states.clone()].iter_mut().zip(modal.forcing.iter()) {
                *v = -f * wf;
            }
        }
        let nu = &self.nu[states.clone()];
        let induced = modal.induced(nu);
        let (u_w, du_du0, du_dw34) = section::wake_speed(m.u0, w34, self.spec.wake_speed_floor);
        let mut b_rate = [0.0; crate::aero::peters::MAX_STATES];
        modal.apply(&self.nu_dot[states], &mut b_rate[..n]);
        let solved = &mut self.solved[3 * n * k..3 * n * (k + 1)];
        let (jr, rest) = solved.split_at_mut(n);
        let (jv1, jv2) = rest.split_at_mut(n);
        let given = b_rate[..n].iter().zip(nu).zip(modal.forcing.iter());
        let Some(dinp) = inputs else {
            let l = section::load_values(&data, &self.inflow, self.model.as_ref(), m, induced);
            let lin = &self.lin[k];
            let s = u_w / b;
            for (r, ((&bn, &nu_i), &f)) in jr.iter_mut().zip(given) {
                *r = bn + s * (nu_i + f * l.forcing);
            }
            modal.solve_shifted(rate, lin.shift, jr);
            return StationLoads {
                value: [l.force_t, l.force_n, l.moment],
                alpha: l.alpha,
                lambda0: l.lambda0,
                d_lambda0: lin.d_lambda0,
                linearization: None,
            };
        };
        let l = section::loads(&data, &self.inflow, self.model.as_ref(), m, induced);
        let (s, inv_b) = (u_w / b, b.recip());
        let (wf, dwf_du0, dwf_dw34) = l.forcing;
        let rows = jr.iter_mut().zip(jv1.iter_mut()).zip(jv2.iter_mut());
        for (((r, v1_out), v2_out), ((&bn, &nu_i), &f)) in rows.zip(given) {
            let v1 = (nu_i + f * wf) * inv_b;
            *r = bn + u_w * v1;
            *v1_out = v1;
            *v2_out = s * f;
        }
        // J is regular: s > 0 (the wake speed is floored) and B's eigenvalues have σ > 0.
        modal.solve_shifted_all(rate, s, [jr, jv1, jv2]);
        let dw34_dg: Row = std::array::from_fn(|c| dinp[1][c] + dinp[2][c] * b);
        let du_dg: Row = std::array::from_fn(|c| dinp[0][c] * du_du0 + dw34_dg[c] * du_dw34);
        let dwf_dg: Row = std::array::from_fn(|c| dinp[0][c] * dwf_du0 + dw34_dg[c] * dwf_dw34);
        // δλ0 = outputᵀδν = −outputᵀJ⁻¹R − (outputᵀJ⁻¹v1) du − (outputᵀJ⁻¹v2) dw_f, and du,
        // dw_f combine the rows of u0, w_qc and rate: ∂λ0/∂g = Σ_i λ_i ∂(u0, w_qc, rate)_i/∂g.
        let (p1, p2) = (modal.induced(jv1), modal.induced(jv2));
        let dl0_dw34 = -(p1 * du_dw34 + p2 * dwf_dw34);
        let dl0_dinputs = [-(p1 * du_du0 + p2 * dwf_du0), dl0_dw34, dl0_dw34 * b];
        self.lin[k] = Linearization {
            du_dg,
            dw_dg: dwf_dg,
            rate,
            frame_rate: kin.frame_rate,
            shift: s,
            d_lambda0: l.d_lambda0,
        };
        StationLoads {
            value: [l.force_t, l.force_n, l.moment],
            alpha: l.alpha,
            lambda0: l.lambda0,
            d_lambda0: l.d_lambda0,
            linearization: Some((l, dl0_dinputs)),
        }
    }

    /// The pairs' derivative sums as node-block Jacobians: moment rows to node i's body frame,
    /// ω_s and α_s columns through R_j, and the φ-columns with the turning of R_j and Rᵢᵀ.
    fn push_pair_jacobians(&mut self, state: &State, jacobian: &mut Vec<LoadJacobian>) {
        for (&(i, j), sum) in self.pairs.iter().zip(self.pair_sums.iter_mut()) {
            if std::mem::take(&mut sum.fresh) {
                // Every pair has stations, so this only keeps a stale sum from being used.
                *sum = PairSum {
                    fresh: false,
                    ..PairSum::default()
                };
            }
            let mut g = SMatrix::<f64, 6, 12>::from_fn(|r, c| sum.g[r][c]);
            let mut phi = SMatrix::<f64, 6, 3>::from_fn(|r, c| sum.phi[r][c]);
            let ri_t = state.rotation[i]
                .to_rotation_matrix()
                .into_inner()
                .transpose();
            let rj = state.rotation[j].to_rotation_matrix().into_inner();
            // Moment rows to node i's body frame.
            let gm = ri_t * g.fixed_view::<3, 12>(3, 0);
            g.fixed_view_mut::<3, 12>(3, 0).copy_from(&gm);
            let pm = ri_t * phi.fixed_view::<3, 3>(3, 0);
            phi.fixed_view_mut::<3, 3>(3, 0).copy_from(&pm);
            let block = |k: usize| g.fixed_view::<6, 3>(0, 3 * k).into_owned();
            let angular = |v: &Vector6<f64>| Vector3::new(v[3], v[4], v[5]);
            let (om, om_dot) = (angular(&state.velocity[j]), angular(&state.acceleration[j]));
            // ω_s and α_s are R_j times body components.
            let (w_body, al_body) = (block(1) * rj, block(3) * rj);
            let mut blk = LoadJacobian {
                row: i,
                col: j,
                dq: Matrix6::zeros(),
                dv: Matrix6::zeros(),
                da: Matrix6::zeros(),
            };
            blk.dv.fixed_view_mut::<6, 3>(0, 0).copy_from(&block(0));
            blk.dv.fixed_view_mut::<6, 3>(0, 3).copy_from(&w_body);
            blk.da.fixed_view_mut::<6, 3>(0, 0).copy_from(&block(2));
            blk.da.fixed_view_mut::<6, 3>(0, 3).copy_from(&al_body);
            // φ_s = Σ M_j δθ_j; ω_s and α_s turn with R_j: δ(RΩ) = −R Ω~ δθ.
            blk.dq
                .fixed_view_mut::<6, 3>(0, 3)
                .copy_from(&(phi - w_body * skew(&om) - al_body * skew(&om_dot)));
            if i == j {
                // Rᵢᵀ turning with node i: +(Rᵢᵀ M)~.
                let mut view = blk.dq.fixed_view_mut::<3, 3>(3, 3);
                view += skew(&sum.body_moment);
            }
            jacobian.push(blk);
        }
    }
}

/// One station's section loads in an evaluation: the loads per unit span before the inflow
/// correction (t, n, moment), α and λ0, ∂loads/∂λ0, and on a linearising evaluation the section
/// loads with their derivatives and δλ0's derivatives by (u0, w_qc, rate).
struct StationLoads {
    value: [f64; 3],
    alpha: f64,
    lambda0: f64,
    d_lambda0: [f64; 3],
    linearization: Option<(section::SectionLoads, [f64; 3])>,
}

/// A station's load on the reference line (global): the force, the moment about the reference
/// line, and its shares on the element's two nodes (weights 1 − ξ and ξ; moments in each node's
/// body frame).
struct StationForce {
    force: Vector3<f64>,
    total_moment: Vector3<f64>,
    weights: [f64; 2],
}

impl StationForce {
    /// The strip's load from the corrected section loads `eff` (t, n, moment per unit span).
    #[inline(always)]
    fn of(
        st: &Station,
        kin: &Kinematics,
        [e_s, e_t, e_n]: [Vector3<f64>; 3],
        eff: [f64; 3],
    ) -> Self {
        let force = (e_t * eff[0] + e_n * eff[1]) * st.width;
        let moment = -e_s * eff[2] * st.width;
        Self {
            force,
            total_moment: moment + kin.rho.cross(&force),
            weights: [1.0 - st.xi, st.xi],
        }
    }

    /// The nodes' body moments (weighted).
    #[inline(always)]
    fn body_moments(&self, rotations: &[Matrix3<f64>; 2]) -> [Vector3<f64>; 2] {
        std::array::from_fn(|ia| rotations[ia].transpose() * self.total_moment * self.weights[ia])
    }

    /// Adds the load to the element's nodes, with their `body_moments`.
    #[inline(always)]
    fn add_to_nodes(
        &self,
        st: &Station,
        body_moments: &[Vector3<f64>; 2],
        force: &mut [Vector6<f64>],
    ) {
        for (ia, m) in body_moments.iter().enumerate() {
            let f = self.force * self.weights[ia];
            force[st.nodes[ia]] += Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);
        }
    }
}

/// One station's derivative rows, before they are summed into its node pairs:
/// ∂(F, M + ρ×F)/∂g (global rows, g = (v_s, ω_s, a_s, α_s, φ_s)), the φ-part through each
/// node's frame rate, the node weights and the nodes' body moments.
struct StationRows {
    lines: [[f64; 15]; 6],
    phi_by_node: [[[f64; 3]; 6]; 2],
    weights: [f64; 2],
    body_moments: [Vector3<f64>; 2],
}

impl StationRows {
    /// ∂(F, M + ρ×F)/∂g = T D G: G stacks the inputs' g-derivatives `dinp` and δλ0's (condensed
    /// over ν), D the section outputs' derivatives by them (per unit span), T takes the outputs to
    /// global force and moment about the reference line.
    #[inline(always)]
    fn of(
        st: &Station,
        kin: &Kinematics,
        [e_s, e_t, e_n]: [Vector3<f64>; 3],
        (applied, body_moments): (&StationForce, [Vector3<f64>; 2]),
        (l, dinp, dl0_dinputs): (&section::SectionLoads, &[Row; 5], &[f64; 3]),
    ) -> Self {
        let dout = Self::section_rows(l, dinp, dl0_dinputs);
        let width = st.width;
        let (ft, fn_) = (e_t * width, e_n * width);
        let (mt, mn, ms) = (kin.rho.cross(&ft), kin.rho.cross(&fn_), -e_s * width);
        let mut lines = [[0.0; 15]; 6];
        for (row, line) in lines.iter_mut().enumerate() {
            if row < 3 {
                let (t, n) = (ft[row], fn_[row]);
                for (c, o) in line.iter_mut().enumerate() {
                    *o = t * dout[0][c] + n * dout[1][c];
                }
            } else {
                let (t, n, m) = (mt[row - 3], mn[row - 3], ms[row - 3]);
                for (c, o) in line.iter_mut().enumerate() {
                    *o = t * dout[0][c] + n * dout[1][c] + m * dout[2][c];
                }
            }
        }
        // The output axes turn with φ, and so does the lever arm: δF = δφ×F and
        // δ(M + ρ×F) = δφ×M + (δφ×ρ)×F + ρ×(δφ×F) = δφ×(M + ρ×F) (Jacobi's identity).
        let phi_f = -skew(&applied.force);
        let phi_m = -skew(&applied.total_moment);
        for r in 0..3 {
            for c in 0..3 {
                lines[r][12 + c] += phi_f[(r, c)];
                lines[3 + r][12 + c] += phi_m[(r, c)];
            }
        }
        let mut phi_by_node = [[[0.0; 3]; 6]; 2];
        for (by_node, m) in phi_by_node.iter_mut().zip(&kin.frame_rate) {
            for (out_row, line) in by_node.iter_mut().zip(&lines) {
                let (x, y, z) = (line[12], line[13], line[14]);
                for (c, o) in out_row.iter_mut().enumerate() {
                    *o = x * m[(0, c)] + y * m[(1, c)] + z * m[(2, c)];
                }
            }
        }
        Self {
            lines,
            phi_by_node,
            weights: applied.weights,
            body_moments,
        }
    }

    /// D G: the section loads' (t, n, moment) derivatives by g. δλ0's row is a combination of
    /// the first three input rows, so D folds it into their coefficients; and the rows of u0,
    /// w_qc and rate depend on (v_s, ω_s, φ_s) only, rate_dot's on (α_s, φ_s) only
    /// (`input_derivatives`), so their products skip the other blocks. Plain row-major arrays:
    /// the products stream along the columns.
    #[inline(always)]
    fn section_rows(
        l: &section::SectionLoads,
        dinp: &[Row; 5],
        dl0_dinputs: &[f64; 3],
    ) -> [[f64; 15]; 3] {
        let mut dout = [[0.0; 15]; 3];
        for (r, out_row) in dout.iter_mut().enumerate() {
            let d = &l.d_motion[r];
            let a: [f64; 3] = std::array::from_fn(|i| d[i] + l.d_lambda0[r] * dl0_dinputs[i]);
            let circulatory = |c: usize| a[0] * dinp[0][c] + a[1] * dinp[1][c] + a[2] * dinp[2][c];
            for (c, o) in out_row[..6].iter_mut().enumerate() {
                *o = circulatory(c);
            }
            for (c, o) in out_row[12..].iter_mut().enumerate() {
                *o = circulatory(12 + c);
            }
            for (o, v) in out_row.iter_mut().zip(&dinp[3]) {
                *o += d[3] * v;
            }
            for (o, v) in out_row[9..].iter_mut().zip(&dinp[4][9..]) {
                *o += d[4] * v;
            }
        }
        dout
    }
}

/// The strips of `layout` on a span of length `total`: each station's arc length, width,
/// semichord, chord and normal axes and quarter-chord offset from the reference line (section
/// frame), with `nodes = [0, 0]` and `xi = 0` for the caller to place.
fn strip_geometry(total: f64, layout: &StripLayout) -> Result<Vec<Station>, String> {
    let mut out = Vec::with_capacity(layout.count);
    for i in 0..layout.count {
        let s = total * (i as f64 + 0.5) / layout.count as f64;
        let fraction = s / total;
        let chord = (layout.chord)(fraction);
        if chord.is_nan() || chord <= 0.0 {
            return Err(format!(
                "chord at s/L = {fraction} is {chord}; it must be positive"
            ));
        }
        let tau = (layout.twist)(fraction);
        // Nose-up twist τ turns chord and normal about n₀ × t₀ (t₀ = axis 2, n₀ = ±axis 3), so the
        // trailing edge goes down: t = (0, cos τ, −σ sin τ), n = (0, sin τ, σ cos τ).
        let sigma = layout.normal_sign;
        let chord_axis = Vector3::new(0.0, tau.cos(), -sigma * tau.sin());
        let normal_axis = Vector3::new(0.0, tau.sin(), sigma * tau.cos());
        out.push(Station {
            nodes: [0, 0],
            xi: 0.0,
            s,
            width: total / layout.count as f64,
            semichord: 0.5 * chord,
            chord_axis,
            normal_axis,
            offset: chord_axis * ((0.25 - layout.reference_chord_fraction) * chord),
        });
    }
    Ok(out)
}

/// Builds the stations of a strip layout on the meshed beam named `beam`.
pub fn strips(model: &Model, beam: &str, layout: &StripLayout) -> Result<Vec<Station>, String> {
    let mesh = model
        .beam(beam)
        .ok_or_else(|| format!("no beam named '{beam}'"))?;
    let total = *mesh.arc_length.last().ok_or("empty beam")?;
    let mut out = strip_geometry(total, layout)?;
    for st in &mut out {
        let e = mesh
            .arc_length
            .partition_point(|&a| a <= st.s)
            .clamp(1, mesh.arc_length.len() - 1)
            - 1;
        let (s0, s1) = (mesh.arc_length[e], mesh.arc_length[e + 1]);
        st.nodes = [mesh.nodes[e], mesh.nodes[e + 1]];
        st.xi = (st.s - s0) / (s1 - s0);
    }
    Ok(out)
}

/// Builds the stations of a strip layout on a rigid body: a straight span of length `total` along
/// the body's axis 1, from the body's node, the body frame being the section frame. The spanwise
/// lever goes into each station's offset, and both of its nodes are the body, so the station
/// moves with v + ω × ρ.
pub fn body_strips(body: usize, total: f64, layout: &StripLayout) -> Result<Vec<Station>, String> {
    if total.is_nan() || total <= 0.0 {
        return Err(format!("span length is {total}; it must be positive"));
    }
    let mut out = strip_geometry(total, layout)?;
    for st in &mut out {
        st.nodes = [body, body];
        st.offset += Vector3::new(st.s, 0.0, 0.0);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::coefficients::Dickinson;
    use crate::solver::model::{BeamSpec, ReferenceLine, Section};
    use nalgebra::{DMatrix, DVector};

    /// A Dickinson surface with four inflow states in a fast skewed stream.
    fn test_surface(
        name: &str,
        stations: Vec<Station>,
        wake_forcing: WakeForcing,
    ) -> LiftingSurface {
        let air = Air {
            density: 1.2,
            velocity: Vector3::new(0.3, -1.5, 0.4),
            gust_velocity: Vector3::zeros(),
            gust_time: TimeFunction::Constant,
        };
        let spec = SurfaceSpec {
            name: name.into(),
            stations,
            inflow_states: 4,
            wake_speed_floor: 0.05,
            wake_forcing,
        };
        LiftingSurface::new(spec, air, Box::new(Dickinson)).unwrap()
    }

    fn wing(wake_forcing: WakeForcing) -> (Model, LiftingSurface) {
        let model = test_beam(vec![0.0, 0.2]);
        let stations = strips(&model, "w", &twisted_layout()).unwrap();
        (model, test_surface("w", stations, wake_forcing))
    }

    /// A two-element beam "w" along x, its frames twisted by `twist_rad` along the span.
    fn test_beam(twist_rad: Vec<f64>) -> Model {
        let mut model = Model::default();
        let mut mass = Matrix6::identity() * 0.01;
        mass.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * 1e-6));
        model
            .add_beam(&BeamSpec {
                graded_sections: Vec::new(),
                name: "w".into(),
                line: ReferenceLine::Polyline(vec![Vector3::zeros(), Vector3::new(0.1, 0.0, 0.0)]),
                elements: 2,
                section_axis2: Some(Vector3::new(0.0, -1.0, 0.0)),
                twist_rad,
                section: Section {
                    stiffness: Matrix6::identity() * 100.0,
                    mass,
                    damping_s: Vector6::zeros(),
                    wagner: None,
                },
                stations: vec![],
            })
            .unwrap();
        model
    }

    fn twisted_layout() -> StripLayout<'static> {
        StripLayout {
            count: 3,
            chord: &|s| 0.02 * (1.0 - 0.3 * s),
            twist: &|s| 0.6 + 0.1 * s,
            reference_chord_fraction: 0.0,
            normal_sign: -1.0,
        }
    }

    /// A straight beam and a rigid body with the beam's frame at its root carry the same air
    /// stations: equal global positions (reference point plus offset; exact up to rounding,
    /// 1e-15 m) and equal chord and normal axes, whatever the beam's elements.
    #[test]
    fn body_strips_match_beam_strips_on_a_straight_span() {
        let model = test_beam(Vec::new());
        let mut layout = twisted_layout();
        layout.count = 7;
        let on_beam = strips(&model, "w", &layout).unwrap();
        let root = model.beam("w").unwrap().nodes[0];
        let on_body = body_strips(root, 0.1, &layout).unwrap();
        let state = State::reference(&model);
        for (b, r) in on_beam.iter().zip(&on_body) {
            let ka = kinematics(b, &state);
            let kb = kinematics(r, &state);
            let pa = ElementKinematics::new(b.nodes, &state).position(b) + ka.rho;
            let pb = state.position[root] + kb.rho;
            assert!((pa - pb).norm() < 1e-15, "{pa} vs {pb}");
            assert_eq!(b.chord_axis, r.chord_axis);
            assert_eq!(b.normal_axis, r.normal_axis);
            assert_eq!((b.s, b.width, b.semichord), (r.s, r.width, r.semichord));
        }
        assert!(body_strips(root, 0.0, &layout).is_err());
    }

    fn moving_state(model: &Model) -> State {
        let mut st = State::reference(model);
        for i in 0..st.position.len() {
            let f = i as f64 + 1.0;
            st.rotation[i] *= so3_exp(&Vector3::new(0.05 * f, -0.03 * f, 0.02));
            st.velocity[i] = Vector6::new(0.2 * f, 2.0 + 0.3 * f, -0.4, 3.0, -f, 20.0 + f);
            st.acceleration[i] = Vector6::new(-5.0, 30.0 * f, 2.0, 100.0, -50.0, 200.0 * f);
        }
        st
    }

    /// The condensed loads' derivatives: with μ eliminated through its linearised state equation
    /// (μ̇ = μ̇₀ + r(μ − μ₀), r = 40; solved here densely in the original coordinates, then handed
    /// to the surface in its modal ones), the node loads are a function of the nodal state alone; the
    /// reported Jacobian matches its central differences in positions/rotations, velocities and
    /// accelerations, for a twisted, tapered wing moving fast in a skewed stream, with either wake
    /// forcing. Tolerance 1e-6 of the largest entry (measured ≈ 1e-8: the linearisation is exact).
    #[test]
    fn condensed_jacobian_matches_finite_differences() {
        for forcing in [WakeForcing::Kinematic, WakeForcing::Circulation] {
            condensed_jacobian_case(forcing);
        }
    }

    /// A rigid plate: one body node, its stations at body-fixed offsets (the spanwise lever in
    /// `offset`, both station nodes the body), the way a rigid wing would carry a surface.
    fn rigid_plate(wake_forcing: WakeForcing) -> (Model, LiftingSurface) {
        let mut model = Model::default();
        let body = model.add_body(
            "plate",
            0.01,
            Matrix3::identity() * 1e-6,
            Vector3::zeros(),
            Vector3::zeros(),
            UnitQuaternion::identity(),
        );
        let stations = (0..3)
            .map(|k| {
                let y = 0.02 + 0.03 * k as f64;
                let tau: f64 = 0.5 + 0.1 * k as f64;
                Station {
                    nodes: [body, body],
                    xi: 0.0,
                    s: y,
                    width: 0.03,
                    semichord: 0.01 * (1.0 - 0.1 * k as f64),
                    chord_axis: Vector3::new(0.0, tau.cos(), tau.sin()),
                    normal_axis: Vector3::new(0.0, -tau.sin(), tau.cos()),
                    offset: Vector3::new(y, 0.004, -0.002),
                }
            })
            .collect();
        (model, test_surface("plate", stations, wake_forcing))
    }

    /// An evaluation without the Jacobian (a chord iteration) keeps the linearisation of the last
    /// full one and renews only the loads and J⁻¹R. At the state of that full evaluation it must
    /// reproduce its loads and, after a solve, its inflow-state correction (rounding only, 1e-12
    /// relative); at another state its loads must follow the state.
    #[test]
    fn residual_only_evaluation_reuses_the_full_linearisation() {
        let (model, mut surface) = wing(WakeForcing::Circulation);
        let state = moving_state(&model);
        let nodes = model.nodes.len();
        let rate = 40.0;
        surface.initialize(0.0, &state);
        // Inflow states off their steady values, so that R ≠ 0 and J⁻¹R matters.
        for (i, v) in surface.nu.iter_mut().enumerate() {
            *v += 0.01 * (i as f64 + 0.3).sin();
        }
        let evaluate = |surface: &mut LiftingSurface, state: &State, want_jacobian: bool| {
            let mut out = AppliedLoads {
                force: vec![Vector6::zeros(); nodes],
                jacobian: Vec::new(),
                want_jacobian,
            };
            surface.evaluate(0.0, state, rate, &mut out);
            out.force
        };
        let full = evaluate(&mut surface, &state, true);
        let mut chord = surface_clone_states(&surface, wing(WakeForcing::Circulation).1);
        chord.lin.clone_from(&surface.lin);
        chord.solved.clone_from(&surface.solved);
        let residual = evaluate(&mut chord, &state, false);
        let scale = full.iter().map(|f| f.norm()).fold(0.0, f64::max);
        for (a, b) in full.iter().zip(&residual) {
            assert!((a - b).norm() <= 1e-12 * scale, "{a} vs {b}");
        }
        let delta: Vec<f64> = (0..6 * nodes).map(|i| 1e-4 * (i as f64).cos()).collect();
        surface.correct(&state, &delta, 2.0e3, 1.0e7);
        chord.correct(&state, &delta, 2.0e3, 1.0e7);
        let nu_scale = surface.nu.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in surface.nu.iter().zip(&chord.nu) {
            assert!((a - b).abs() <= 1e-12 * nu_scale, "ν {a} vs {b}");
        }
        let mut moved = state.clone();
        for v in moved.velocity.iter_mut() {
            v[1] += 0.5;
        }
        let residual_moved = evaluate(&mut chord, &moved, false);
        let change = residual_moved
            .iter()
            .zip(&residual)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(
            change > 1e-3 * scale,
            "loads must follow the state ({change:e})"
        );
    }

    /// `correct` recovers the inflow states' change from the nodal corrections by the
    /// linearisation of the state equations that the condensed Jacobian eliminates: after a
    /// correction δ of the nodes (positions, rotations, and velocities and accelerations by γ′δ
    /// and β′δ, as a Newton iteration applies it) from states that satisfy the equations, their
    /// residual at the corrected configuration and states must be second order in δ, a quarter
    /// when δ halves (ratio at most 0.3), and far below the residual the uncorrected states leave
    /// (at most 1 %). γ′ = 30 is small enough against the nodes' |Ω| ≈ 20 rad/s that dropping the
    /// rotation's part of δω (−RΩ×δθ) leaves a first-order error this test sees.
    #[test]
    fn state_correction_cancels_the_linearised_inflow_residual() {
        let (model, base_surface) = wing(WakeForcing::Circulation);
        let base = moving_state(&model);
        let nodes = model.nodes.len();
        let (rate, gamma_prime, beta_prime) = (40.0, 30.0, 5e4);
        let air = base_surface.air.velocity_at(0.0);
        let residual = |s: &LiftingSurface, state: &State| -> f64 {
            let n = s.inflow.len();
            let mut b_rate = vec![0.0; n];
            let mut worst = 0.0f64;
            for (k, st) in s.spec.stations.iter().enumerate() {
                let (m, _) = LiftingSurface::section_motion(st, &kinematics(st, state), air);
                let b = st.semichord;
                let w34 = m.w_qc + b * m.rate;
                let (u, _, _) = section::wake_speed(m.u0, w34, s.spec.wake_speed_floor);
                let (wf, _, _) = s.spec.wake_forcing.velocity(&Dickinson, m.u0, w34);
                s.inflow
                    .modal
                    .apply(&s.nu_dot[k * n..(k + 1) * n], &mut b_rate);
                for (i, br) in b_rate.iter().enumerate() {
                    let nu = s.nu[k * n + i] + s.inflow.modal.forcing[i] * wf;
                    worst = worst.max((br + u * nu / b).abs());
                }
            }
            worst
        };
        // States off their steady values, with the rates that satisfy the equations at the base
        // state, ν̇ = −B⁻¹(u/b)(ν + f w_f): the residual is zero there, and the correction's
        // own first-order error is what remains after it.
        let mut start = surface_clone_states(&base_surface, wing(WakeForcing::Circulation).1);
        start.initialize(0.0, &base);
        let n = start.inflow.len();
        for (i, v) in start.nu.iter_mut().enumerate() {
            *v += 0.01 * (i as f64 + 0.3).sin();
        }
        for (k, st) in start.spec.stations.iter().enumerate() {
            let (m, _) = LiftingSurface::section_motion(st, &kinematics(st, &base), air);
            let b = st.semichord;
            let w34 = m.w_qc + b * m.rate;
            let (u, _, _) = section::wake_speed(m.u0, w34, start.spec.wake_speed_floor);
            let (wf, _, _) = start.spec.wake_forcing.velocity(&Dickinson, m.u0, w34);
            let rates = &mut start.nu_dot[k * n..(k + 1) * n];
            for (i, r) in rates.iter_mut().enumerate() {
                *r = -(u / b) * (start.nu[k * n + i] + start.inflow.modal.forcing[i] * wf);
            }
            start.inflow.modal.solve_shifted(1.0, 0.0, rates);
        }
        assert!(
            residual(&start, &base) < 1e-9,
            "the start must satisfy the equations"
        );
        let corrected_residuals = |scale: f64| {
            let mut s = surface_clone_states(&start, wing(WakeForcing::Circulation).1);
            let mut out = AppliedLoads {
                force: vec![Vector6::zeros(); nodes],
                jacobian: Vec::new(),
                want_jacobian: true,
            };
            s.evaluate(0.0, &base, rate, &mut out);
            let delta: Vec<f64> = (0..6 * nodes)
                .map(|i| scale * (0.7 * i as f64 + 0.2).sin())
                .collect();
            let mut moved = base.clone();
            for i in 0..nodes {
                let d = Vector6::from_column_slice(&delta[6 * i..6 * i + 6]);
                moved.position[i] += Vector3::new(d[0], d[1], d[2]);
                moved.rotation[i] *= so3_exp(&Vector3::new(d[3], d[4], d[5]));
                moved.velocity[i] += gamma_prime * d;
                moved.acceleration[i] += beta_prime * d;
            }
            let uncorrected = residual(&s, &moved);
            s.correct(&base, &delta, gamma_prime, beta_prime);
            (residual(&s, &moved), uncorrected)
        };
        let (coarse, uncorrected) = corrected_residuals(1e-4);
        let (fine, _) = corrected_residuals(5e-5);
        assert!(
            coarse <= 1e-2 * uncorrected,
            "corrected {coarse:e} vs uncorrected {uncorrected:e}"
        );
        assert!(
            fine <= 0.3 * coarse,
            "not second order: {fine:e} at δ/2 against {coarse:e} at δ"
        );
    }

    /// `target` with the inflow states of `source` (a surface of the same spec).
    fn surface_clone_states(source: &LiftingSurface, mut target: LiftingSurface) -> LiftingSurface {
        target.nu.clone_from(&source.nu);
        target.nu_dot.clone_from(&source.nu_dot);
        target
    }

    /// Surfaces on rigid bodies: the same finite-difference check of the condensed Jacobian for
    /// stations whose two nodes are one body node.
    #[test]
    fn condensed_jacobian_on_a_rigid_body_matches_finite_differences() {
        for forcing in [WakeForcing::Kinematic, WakeForcing::Circulation] {
            let (model, surface) = rigid_plate(forcing);
            condensed_jacobian_check(model, surface, forcing);
        }
    }

    fn condensed_jacobian_case(forcing: WakeForcing) {
        let (model, surface) = wing(forcing);
        condensed_jacobian_check(model, surface, forcing);
    }

    fn condensed_jacobian_check(model: Model, mut surface: LiftingSurface, forcing: WakeForcing) {
        let base = moving_state(&model);
        let rate = 40.0;
        let n_nodes = model.nodes.len();
        // States μ₀ and rates μ̇₀ that satisfy the state equation at the base state.
        let n = surface.inflow.len();
        let mut mu0 = Vec::new();
        let mut mu_dot0 = Vec::new();
        for (k, st) in surface.spec.stations.iter().enumerate() {
            let kin = kinematics(st, &base);
            let (m, _, _) =
                LiftingSurface::section_inputs(st, &kin, surface.air.velocity_at(0.0), false);
            let w34 = m.w_qc + st.semichord * m.rate;
            let (u, _, _) = section::wake_speed(m.u0, w34, 0.05);
            let (wf, _, _) = forcing.velocity(&Dickinson, m.u0, w34);
            let mu = DVector::from_fn(n, |i, _| 0.01 * ((i + k) as f64 + 0.3).sin());
            let rhs = -((&mu + &surface.inflow.a_inv_c * wf) * (u / st.semichord));
            mu_dot0.push(surface.inflow.a.clone().lu().solve(&rhs).unwrap());
            mu0.push(mu);
        }
        let loads_at = |surface: &mut LiftingSurface, st: &State| -> (Vec<f64>, AppliedLoads) {
            for (k, station) in surface.spec.stations.clone().iter().enumerate() {
                let kin = kinematics(station, st);
                let (m, _, _) = LiftingSurface::section_inputs(
                    station,
                    &kin,
                    surface.air.velocity_at(0.0),
                    false,
                );
                let w34 = m.w_qc + station.semichord * m.rate;
                let (u, _, _) = section::wake_speed(m.u0, w34, 0.05);
                let (wf, _, _) = forcing.velocity(&Dickinson, m.u0, w34);
                let b = station.semichord;
                let lhs = &surface.inflow.a * rate + DMatrix::identity(n, n) * (u / b);
                let rhs = &surface.inflow.a * &mu0[k] * rate
                    - &surface.inflow.a * &mu_dot0[k]
                    - &surface.inflow.a_inv_c * (u / b * wf);
                let mu = lhs.lu().solve(&rhs).unwrap();
                let mu_dot = &mu_dot0[k] + (&mu - &mu0[k]) * rate;
                // To the surface's modal coordinates, ν = W⁻¹μ.
                let w_lu = surface.inflow.modal.w.clone().lu();
                let (nu, nu_dot) = (w_lu.solve(&mu).unwrap(), w_lu.solve(&mu_dot).unwrap());
                surface.nu[k * n..(k + 1) * n].copy_from_slice(nu.as_slice());
                surface.nu_dot[k * n..(k + 1) * n].copy_from_slice(nu_dot.as_slice());
            }
            let mut out = AppliedLoads {
                force: vec![Vector6::zeros(); n_nodes],
                jacobian: Vec::new(),
                want_jacobian: true,
            };
            surface.evaluate(0.0, st, rate, &mut out);
            (
                out.force.iter().flat_map(|f| f.iter().copied()).collect(),
                out,
            )
        };
        let (_, exact) = loads_at(&mut surface, &base);
        let mut dense = [
            vec![vec![0.0; 6 * n_nodes]; 6 * n_nodes],
            vec![vec![0.0; 6 * n_nodes]; 6 * n_nodes],
            vec![vec![0.0; 6 * n_nodes]; 6 * n_nodes],
        ];
        for jb in &exact.jacobian {
            for r in 0..6 {
                for c in 0..6 {
                    dense[0][6 * jb.row + r][6 * jb.col + c] += jb.dq[(r, c)];
                    dense[1][6 * jb.row + r][6 * jb.col + c] += jb.dv[(r, c)];
                    dense[2][6 * jb.row + r][6 * jb.col + c] += jb.da[(r, c)];
                }
            }
        }
        for (which, name) in ["configuration", "velocity", "acceleration"]
            .iter()
            .enumerate()
        {
            let scale = dense[which]
                .iter()
                .flatten()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            let h = [1e-6, 1e-5, 1e-3][which];
            let mut worst = (0.0f64, 0, 0, 0.0, 0.0);
            for col in 0..6 * n_nodes {
                let (mut sp, mut sm) = (base.clone(), base.clone());
                let (node, comp) = (col / 6, col % 6);
                match which {
                    0 => {
                        let mut d = vec![0.0; 6 * n_nodes];
                        d[col] = h;
                        sp.increment_configuration(&d);
                        d[col] = -h;
                        sm.increment_configuration(&d);
                    }
                    1 => {
                        sp.velocity[node][comp] += h;
                        sm.velocity[node][comp] -= h;
                    }
                    _ => {
                        sp.acceleration[node][comp] += h;
                        sm.acceleration[node][comp] -= h;
                    }
                }
                let (fp, _) = loads_at(&mut surface, &sp);
                let (fm, _) = loads_at(&mut surface, &sm);
                for row in 0..6 * n_nodes {
                    let fd = (fp[row] - fm[row]) / (2.0 * h);
                    let err = (fd - dense[which][row][col]).abs();
                    if err > worst.0 {
                        worst = (err, row, col, fd, dense[which][row][col]);
                    }
                }
            }
            assert!(
                worst.0 < 1e-6 * scale,
                "{forcing:?} {name} derivative: (error, row, col, fd, matrix) = {worst:?}, scale {scale}"
            );
        }
    }
}
