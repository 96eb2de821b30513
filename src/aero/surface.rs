//! A lifting surface on a beam: blade-element strips with the 2D section model at air stations on
//! the quarter-chord line, each with its own Peters inflow states, loading the beam's nodes.
//!
//! Station kinematics come from the two nodes of the element the station lies in (weights 1 − ξ
//! and ξ): position, velocity and acceleration of the reference line interpolate linearly, the
//! section frame by the relative rotation R_A exp(ξ log(R_Aᵀ R_B)), angular velocities and
//! accelerations linearly in global components. The air station sits at the quarter chord, at a
//! chordwise offset from the reference line. Its force and moment (per unit span, times the strip
//! width) move to the nodes with the same weights, the force's lever arm about the reference line
//! included, so total force and moment are preserved.
//!
//! The inflow states are Newton unknowns: each station's state equation
//! A μ̇ + (u/b)(μ + A⁻¹c w₃/₄) = 0 is linearised with μ̇ = μ̇* + r δμ (r the step's rate coefficient,
//! 0 in statics) and eliminated exactly from the iteration; `correct` recovers δμ after the solve.

use nalgebra::{DVector, Matrix3, Matrix6, SMatrix, UnitQuaternion, Vector3, Vector6};

use crate::aero::coefficients::CoefficientModel;
use crate::aero::peters::PetersInflow;
use crate::aero::section::{self, SectionData, SectionMotion};
use crate::solver::functions::TimeFunction;
use crate::solver::lie::{skew, so3_exp, so3_log, so3_tangent, so3_tangent_inv};
use crate::solver::model::Model;
use crate::solver::system::{AppliedLoads, LoadJacobian, LoadProvider, State, StepParameters};

/// The air: uniform velocity plus a gust velocity scaled by a time function.
#[derive(Debug, Clone, PartialEq)]
pub struct Air {
    pub density: f64,
    pub velocity: Vector3<f64>,
    pub gust_velocity: Vector3<f64>,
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
    pub nodes: [usize; 2],
    /// Position within the element, 0 at node A and 1 at node B.
    pub xi: f64,
    /// Arc length along the beam (for output).
    pub s: f64,
    /// Strip width (span).
    pub width: f64,
    pub semichord: f64,
    /// Chord direction (leading to trailing edge) and upper normal in the section frame.
    pub chord_axis: Vector3<f64>,
    pub normal_axis: Vector3<f64>,
    /// Air station (quarter chord) relative to the reference line, section frame.
    pub offset: Vector3<f64>,
}

/// What defines a surface.
#[derive(Debug, Clone)]
pub struct SurfaceSpec {
    pub name: String,
    pub stations: Vec<Station>,
    pub inflow_states: usize,
    /// Floor of the wake convection speed.
    pub wake_speed_floor: f64,
}

/// Per-station linearisation kept from `evaluate` for `correct`.
#[derive(Debug, Clone)]
struct Linearization {
    /// J⁻¹R, J⁻¹v1, J⁻¹v2 (columns) with J = rA + (u/b)I and ∂R/∂g = v1 ⊗ du/dg + v2 ⊗ dw/dg,
    /// g = (v_s, ω_s, a_s, α_s, φ_s); then δμ = −(J⁻¹R + J⁻¹v1 du + J⁻¹v2 dw).
    solved: nalgebra::DMatrix<f64>,
    du_dg: SMatrix<f64, 1, 15>,
    dw_dg: SMatrix<f64, 1, 15>,
    rate: f64,
    frame_rate: [Matrix3<f64>; 2],
}

/// Section outputs recorded for probes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StationOutput {
    pub alpha: f64,
    pub lambda0: f64,
    /// Force per unit span at the air station and moment per unit span about it, global.
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
}

pub struct LiftingSurface {
    pub spec: SurfaceSpec,
    air: Air,
    inflow: PetersInflow,
    model: Box<dyn CoefficientModel>,
    /// Transformed inflow states μ, their rates and the auxiliary rates, per station (N each).
    mu: Vec<DVector<f64>>,
    mu_dot: Vec<DVector<f64>>,
    aux: Vec<DVector<f64>>,
    start_mu: Vec<DVector<f64>>,
    start_mu_dot: Vec<DVector<f64>>,
    lin: Vec<Option<Linearization>>,
    /// Station outputs of the latest evaluation, shared with whoever records probes.
    outputs: std::sync::Arc<std::sync::Mutex<Vec<StationOutput>>>,
    /// Derivative blocks summed over stations, one per coupled node pair, and each station's four
    /// pair indices (AA, AB, BA, BB).
    blocks: Vec<LoadJacobian>,
    station_blocks: Vec<[usize; 4]>,
    /// Per pair, summed over its stations: w_i w_j ∂(F, M + ρ×F)/∂(v_s, ω_s, a_s, α_s) (global
    /// rows), w_i ∂(…)/∂φ_s · M_j, and (diagonal pairs) the nodal body moment.
    pair_sums: Vec<(SMatrix<f64, 6, 12>, SMatrix<f64, 6, 3>, Vector3<f64>)>,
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

fn kinematics(st: &Station, state: &State) -> Kinematics {
    let [a, b] = st.nodes;
    let (wa, wb) = (1.0 - st.xi, st.xi);
    let ra = state.rotation[a];
    let rel = so3_log(&(ra.inverse() * state.rotation[b]));
    let part = so3_exp(&(rel * st.xi));
    let rs: UnitQuaternion<f64> = ra * part;
    let rot = rs.to_rotation_matrix().into_inner();
    let chain = st.xi * so3_tangent(&(rel * st.xi)) * so3_tangent_inv(&rel);
    let r_part = part.to_rotation_matrix().into_inner();
    let r_rel = so3_exp(&rel).to_rotation_matrix().into_inner();
    let frame_rate = [
        rot * (r_part.transpose() - chain * r_rel.transpose()),
        rot * chain,
    ];
    let rho = rot * st.offset;
    let lin = |v: &Vector6<f64>| Vector3::new(v[0], v[1], v[2]);
    let ang = |i: usize, v: &Vector6<f64>| state.rotation[i] * Vector3::new(v[3], v[4], v[5]);
    let (va, vb) = (&state.velocity[a], &state.velocity[b]);
    let (aa, ab) = (&state.acceleration[a], &state.acceleration[b]);
    let omega = wa * ang(a, va) + wb * ang(b, vb);
    let alpha = wa * ang(a, aa) + wb * ang(b, ab);
    let v_s = wa * lin(va) + wb * lin(vb);
    let a_s = wa * lin(aa) + wb * lin(ab);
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

impl LiftingSurface {
    pub fn new(
        spec: SurfaceSpec,
        air: Air,
        model: Box<dyn CoefficientModel>,
    ) -> Result<Self, String> {
        let inflow = PetersInflow::new(spec.inflow_states).map_err(|e| e.to_string())?;
        let n = inflow.len();
        let count = spec.stations.len();
        let zeros = vec![DVector::zeros(n); count];
        Ok(Self {
            spec,
            air,
            inflow,
            model,
            mu: zeros.clone(),
            mu_dot: zeros.clone(),
            aux: zeros.clone(),
            start_mu: zeros.clone(),
            start_mu_dot: zeros,
            lin: vec![None; count],
            outputs: std::sync::Arc::new(std::sync::Mutex::new(vec![
                StationOutput::default();
                count
            ])),
            blocks: Vec::new(),
            station_blocks: Vec::new(),
            pair_sums: Vec::new(),
        }
        .with_blocks())
    }

    fn with_blocks(mut self) -> Self {
        let pairs = self.couplings();
        self.blocks = pairs
            .iter()
            .map(|&(row, col)| LoadJacobian {
                row,
                col,
                dq: Matrix6::zeros(),
                dv: Matrix6::zeros(),
                da: Matrix6::zeros(),
            })
            .collect();
        self.pair_sums = vec![(SMatrix::zeros(), SMatrix::zeros(), Vector3::zeros()); pairs.len()];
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
        self
    }

    /// A handle on the station outputs of the latest evaluation.
    pub fn shared_outputs(&self) -> std::sync::Arc<std::sync::Mutex<Vec<StationOutput>>> {
        self.outputs.clone()
    }

    /// Section motion of station `k` and the derivatives of its inputs (u0, w_qc, rate, w0_dot,
    /// rate_dot) with respect to g = (v_s, ω_s, a_s, α_s, φ_s), plus the aero axes.
    fn section_inputs(
        &self,
        st: &Station,
        kin: &Kinematics,
        time: f64,
    ) -> (SectionMotion, [SMatrix<f64, 1, 15>; 5], [Vector3<f64>; 3]) {
        let (air, air_dot) = self.air.velocity_at(time);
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
        // Derivatives of v_P and a_P with respect to g blocks (V, W, A, AL, PHI).
        let rho_t = skew(&kin.rho);
        let om_t = skew(&kin.omega);
        let dvp_dw = -rho_t;
        let dvp_dphi = -om_t * rho_t;
        let dap_dw = -skew(&kin.omega.cross(&kin.rho)) - om_t * rho_t;
        let dap_dal = -rho_t;
        let dap_dphi = -skew(&kin.alpha) * rho_t - om_t * om_t * rho_t;
        let put = |row: &mut SMatrix<f64, 1, 15>, block: usize, v: Vector3<f64>| {
            for c in 0..3 {
                row[(0, 3 * block + c)] += v[c];
            }
        };
        let tr = |m: &Matrix3<f64>, v: &Vector3<f64>| m.transpose() * v;
        let mut d = [SMatrix::<f64, 1, 15>::zeros(); 5];
        // u0 = Vr·e_t with Vr = air − v_P.
        for (k, e) in [(0usize, e_t), (1, e_n)] {
            put(&mut d[k], 0, -e);
            put(&mut d[k], 1, -tr(&dvp_dw, &e));
            put(&mut d[k], 4, -tr(&dvp_dphi, &e) + e.cross(&vr));
        }
        put(&mut d[2], 1, -e_s);
        put(&mut d[2], 4, -e_s.cross(&kin.omega));
        put(&mut d[4], 3, -e_s);
        put(&mut d[4], 4, -e_s.cross(&kin.alpha));
        // w0_dot = −a_P·e_n + Vr·(ω × e_n) + ȧir·e_n − ½b α·e_s.
        let cross_n = kin.omega.cross(&e_n);
        put(&mut d[3], 0, -cross_n);
        put(
            &mut d[3],
            1,
            -tr(&dvp_dw, &cross_n) - tr(&dap_dw, &e_n) + e_n.cross(&vr),
        );
        put(&mut d[3], 2, -e_n);
        put(&mut d[3], 3, -tr(&dap_dal, &e_n) - 0.5 * b * e_s);
        put(
            &mut d[3],
            4,
            // e_n turning: (ȧir − a_P)·(δφ × e_n) and Vr·(ω × (δφ × e_n)) = δφ·((ω·e_n)Vr − (Vr·e_n)ω);
            // e_s turning in −½b α·e_s.
            -tr(&dap_dphi, &e_n) + e_n.cross(&(air_dot - kin.a_p)) - tr(&dvp_dphi, &cross_n)
                + vr * kin.omega.dot(&e_n)
                - kin.omega * vr.dot(&e_n)
                - 0.5 * b * e_s.cross(&kin.alpha),
        );
        (m, d, [e_s, e_t, e_n])
    }

    fn steady_states(&self, w34: f64) -> DVector<f64> {
        -&self.inflow.a_inv_c * w34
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
            let kin = kinematics(st, state);
            let (m, _, _) = self.section_inputs(st, &kin, time);
            let w34 = m.w_qc + st.semichord * m.rate;
            self.mu[k] = self.steady_states(w34);
            self.mu_dot[k].fill(0.0);
            self.aux[k].fill(0.0);
        }
    }

    fn begin_step(&mut self, p: &StepParameters) {
        for k in 0..self.mu.len() {
            self.start_mu[k].clone_from(&self.mu[k]);
            self.start_mu_dot[k].clone_from(&self.mu_dot[k]);
            let b_new = (&self.mu_dot[k] - &self.aux[k] * p.alpha_m) / (1.0 - p.alpha_m);
            self.mu[k] =
                &self.start_mu[k] + (&self.aux[k] * (1.0 - p.gamma) + &b_new * p.gamma) * p.dt;
        }
    }

    fn end_step(&mut self, p: &StepParameters) {
        for k in 0..self.mu.len() {
            self.aux[k] = (&self.start_mu_dot[k] * p.alpha_f + &self.mu_dot[k] * (1.0 - p.alpha_f)
                - &self.aux[k] * p.alpha_m)
                / (1.0 - p.alpha_m);
        }
    }

    fn evaluate(&mut self, time: f64, state: &State, rate: f64, out: &mut AppliedLoads) {
        let density = self.air.density;
        let want = out.want_jacobian;
        let shared = self.outputs.clone();
        let mut outputs = match shared.lock() {
            Ok(guard) => guard,
            Err(poisoned) => poisoned.into_inner(),
        };
        if want {
            for sum in self.pair_sums.iter_mut() {
                *sum = (SMatrix::zeros(), SMatrix::zeros(), Vector3::zeros());
            }
        }
        let n = self.inflow.len();
        let half_b = &self.inflow.b * 0.5;
        for k in 0..self.spec.stations.len() {
            let st = &self.spec.stations[k];
            let kin = kinematics(st, state);
            let (m, dinp, [e_s, e_t, e_n]) = self.section_inputs(st, &kin, time);
            let b = st.semichord;
            let w34 = m.w_qc + b * m.rate;
            if rate == 0.0 {
                // Statics: steady inflow for the current motion.
                self.mu[k] = -&self.inflow.a_inv_c * w34;
            }
            let data = SectionData {
                semichord: b,
                air_density: density,
            };
            let l = section::loads(
                &data,
                &self.inflow,
                self.model.as_ref(),
                &m,
                self.mu[k].as_slice(),
            );
            // Inflow equation R = A μ̇ + (u/b)(μ + A⁻¹c w₃/₄) and its elimination with J = rA + (u/b)I:
            // δμ = −J⁻¹(R + (v1 du + v2 dw)), v1 = (μ + A⁻¹c w₃/₄)/b, v2 = (u/b) A⁻¹c.
            let (u_w, du_du0, du_dw34) = section::wake_speed(m.u0, w34, self.spec.wake_speed_floor);
            let v1 = (&self.mu[k] + &self.inflow.a_inv_c * w34) / b;
            let v2 = &self.inflow.a_inv_c * (u_w / b);
            let residual = &self.inflow.a * &self.mu_dot[k] + &v1 * u_w;
            let mut jac = &self.inflow.a * rate;
            for i in 0..n {
                jac[(i, i)] += u_w / b;
            }
            let dw34_dg = dinp[1] + dinp[2] * b;
            let du_dg = dinp[0] * du_du0 + dw34_dg * du_dw34;
            let mut rhs = nalgebra::DMatrix::<f64>::zeros(n, 3);
            rhs.set_column(0, &residual);
            rhs.set_column(1, &v1);
            rhs.set_column(2, &v2);
            // J is regular (u/b > 0 or r > 0 with A regular); fall back to no condensation if not.
            let solved = jac
                .lu()
                .solve(&rhs)
                .unwrap_or_else(|| nalgebra::DMatrix::zeros(n, 3));
            // δλ0 = ½bᵀδμ = −½bᵀJ⁻¹R − (½bᵀJ⁻¹v1) du − (½bᵀJ⁻¹v2) dw.
            let project = |c: usize| half_b.dot(&solved.column(c));
            let dl0_const = -project(0);
            let dl0_dg = -(du_dg * project(1) + dw34_dg * project(2));
            let value = [l.force_t, l.force_n, l.moment];
            let eff: [f64; 3] =
                std::array::from_fn(|row| value[row] + l.d_lambda0[row] * dl0_const);
            let width = st.width;
            let force = (e_t * eff[0] + e_n * eff[1]) * width;
            let moment = -e_s * eff[2] * width;
            outputs[k] = StationOutput {
                alpha: l.alpha,
                lambda0: l.lambda0,
                force: e_t * value[0] + e_n * value[1],
                moment: -e_s * value[2],
            };
            let total_moment = moment + kin.rho.cross(&force);
            let weights = [1.0 - st.xi, st.xi];
            let rotations = [
                state.rotation[st.nodes[0]]
                    .to_rotation_matrix()
                    .into_inner(),
                state.rotation[st.nodes[1]]
                    .to_rotation_matrix()
                    .into_inner(),
            ];
            let mut body_moments = [Vector3::zeros(); 2];
            for ia in 0..2 {
                let wi = weights[ia];
                body_moments[ia] = rotations[ia].transpose() * total_moment * wi;
                let f = force * wi;
                out.force[st.nodes[ia]] += Vector6::new(
                    f.x,
                    f.y,
                    f.z,
                    body_moments[ia].x,
                    body_moments[ia].y,
                    body_moments[ia].z,
                );
            }
            if want {
                // Scalar outputs' g-derivatives (per unit span), condensed over μ.
                let dout: [SMatrix<f64, 1, 15>; 3] = std::array::from_fn(|row| {
                    let mut acc = dl0_dg * l.d_lambda0[row];
                    for (inp, d) in dinp.iter().enumerate() {
                        acc += d * l.d_motion[row][inp];
                    }
                    acc
                });
                // ∂(F, M + ρ×F)/∂g: outputs along their axes, the axes turning with φ, the lever arm.
                let rho_t = skew(&kin.rho);
                let mut dline = SMatrix::<f64, 6, 15>::zeros();
                for c in 0..15 {
                    let f = (e_t * dout[0][(0, c)] + e_n * dout[1][(0, c)]) * width;
                    let mm = -e_s * dout[2][(0, c)] * width + rho_t * f;
                    dline.fixed_view_mut::<3, 1>(0, c).copy_from(&f);
                    dline.fixed_view_mut::<3, 1>(3, c).copy_from(&mm);
                }
                let phi_f = -skew(&force);
                let phi_m = -skew(&moment) + rho_t * phi_f + skew(&force) * rho_t;
                let mut view = dline.fixed_view_mut::<3, 3>(0, 12);
                view += phi_f;
                let mut view = dline.fixed_view_mut::<3, 3>(3, 12);
                view += phi_m;
                let slots = self.station_blocks[k];
                let g_part = dline.fixed_view::<6, 12>(0, 0).into_owned();
                let phi_part = dline.fixed_view::<6, 3>(0, 12).into_owned();
                for ia in 0..2 {
                    for ja in 0..2 {
                        let sum = &mut self.pair_sums[slots[2 * ia + ja]];
                        sum.0 += g_part * (weights[ia] * weights[ja]);
                        sum.1 += phi_part * kin.frame_rate[ja] * weights[ia];
                        if ia == ja {
                            sum.2 += body_moments[ia];
                        }
                    }
                }
            }
            self.lin[k] = Some(Linearization {
                solved,
                du_dg,
                dw_dg: dw34_dg,
                rate,
                frame_rate: kin.frame_rate,
            });
        }
        if want {
            for (blk, (g, phi, body_moment)) in self.blocks.iter_mut().zip(&self.pair_sums) {
                let (i, j) = (blk.row, blk.col);
                let ri_t = state.rotation[i]
                    .to_rotation_matrix()
                    .into_inner()
                    .transpose();
                let rj = state.rotation[j].to_rotation_matrix().into_inner();
                // Moment rows to node i's body frame.
                let mut g = *g;
                let mut phi = *phi;
                let gm = ri_t * g.fixed_view::<3, 12>(3, 0);
                g.fixed_view_mut::<3, 12>(3, 0).copy_from(&gm);
                let pm = ri_t * phi.fixed_view::<3, 3>(3, 0);
                phi.fixed_view_mut::<3, 3>(3, 0).copy_from(&pm);
                let block = |k: usize| g.fixed_view::<6, 3>(0, 3 * k).into_owned();
                let om = Vector3::new(
                    state.velocity[j][3],
                    state.velocity[j][4],
                    state.velocity[j][5],
                );
                let om_dot = Vector3::new(
                    state.acceleration[j][3],
                    state.acceleration[j][4],
                    state.acceleration[j][5],
                );
                blk.dv.fixed_view_mut::<6, 3>(0, 0).copy_from(&block(0));
                blk.dv
                    .fixed_view_mut::<6, 3>(0, 3)
                    .copy_from(&(block(1) * rj));
                blk.da.fixed_view_mut::<6, 3>(0, 0).copy_from(&block(2));
                blk.da
                    .fixed_view_mut::<6, 3>(0, 3)
                    .copy_from(&(block(3) * rj));
                blk.dq.fill(0.0);
                // φ_s = Σ M_j δθ_j; ω_s and α_s turn with R_j: δ(RΩ) = −R Ω~ δθ.
                blk.dq
                    .fixed_view_mut::<6, 3>(0, 3)
                    .copy_from(&(phi - block(1) * rj * skew(&om) - block(3) * rj * skew(&om_dot)));
                if i == j {
                    // Rᵢᵀ turning with node i: +(Rᵢᵀ M)~.
                    let mut view = blk.dq.fixed_view_mut::<3, 3>(3, 3);
                    view += skew(body_moment);
                }
            }
            out.jacobian.extend(self.blocks.iter().cloned());
        }
    }

    fn correct(&mut self, state: &State, delta: &[f64], gamma_prime: f64, beta_prime: f64) {
        for k in 0..self.spec.stations.len() {
            let Some(lin) = &self.lin[k] else { continue };
            if lin.rate == 0.0 {
                continue;
            }
            let st = &self.spec.stations[k];
            // δg from the nodal corrections: δv = γ′δ, δa = β′δ, δφ = R δθ.
            let mut dg = SMatrix::<f64, 15, 1>::zeros();
            for (ia, &i) in st.nodes.iter().enumerate() {
                let w = if ia == 0 { 1.0 - st.xi } else { st.xi };
                let d = &delta[6 * i..6 * i + 6];
                let dx = Vector3::new(d[0], d[1], d[2]);
                let body = Vector3::new(d[3], d[4], d[5]);
                let dth = state.rotation[i] * body;
                let dphi = lin.frame_rate[ia] * body;
                for c in 0..3 {
                    dg[c] += w * gamma_prime * dx[c];
                    dg[3 + c] += w * gamma_prime * dth[c];
                    dg[6 + c] += w * beta_prime * dx[c];
                    dg[9 + c] += w * beta_prime * dth[c];
                    dg[12 + c] += dphi[c];
                }
            }
            let du = (lin.du_dg * dg)[0];
            let dw = (lin.dw_dg * dg)[0];
            let x = &lin.solved;
            let dmu = -(x.column(0) + x.column(1) * du + x.column(2) * dw);
            self.mu[k] += &dmu;
            self.mu_dot[k] += &dmu * lin.rate;
        }
    }
}

/// Strips of equal width along a beam, stations at their centres.
pub struct StripLayout<'a> {
    pub beam: &'a str,
    pub count: usize,
    /// Chord as a function of the arc length fraction s/L.
    pub chord: &'a dyn Fn(f64) -> f64,
    /// Nose-up twist (radians) of the aerofoil relative to the section frame, as a function of s/L.
    pub twist: &'a dyn Fn(f64) -> f64,
    /// Where the beam's reference line lies along the chord, as a fraction from the leading edge.
    pub reference_chord_fraction: f64,
    /// +1: the upper normal is section axis 3; −1: its opposite (the chord is always axis 2).
    pub normal_sign: f64,
}

/// Builds the stations of a strip layout on a meshed beam.
pub fn strips(model: &Model, layout: &StripLayout) -> Result<Vec<Station>, String> {
    let mesh = model
        .beam(layout.beam)
        .ok_or_else(|| format!("no beam named '{}'", layout.beam))?;
    let total = *mesh.arc_length.last().ok_or("empty beam")?;
    let mut out = Vec::with_capacity(layout.count);
    for i in 0..layout.count {
        let s = total * (i as f64 + 0.5) / layout.count as f64;
        let e = mesh
            .arc_length
            .partition_point(|&a| a <= s)
            .clamp(1, mesh.arc_length.len() - 1)
            - 1;
        let (s0, s1) = (mesh.arc_length[e], mesh.arc_length[e + 1]);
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
            nodes: [mesh.nodes[e], mesh.nodes[e + 1]],
            xi: (s - s0) / (s1 - s0),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::coefficients::Dickinson;
    use crate::solver::model::{BeamSpec, ReferenceLine, Section};
    use nalgebra::DMatrix;

    fn wing() -> (Model, LiftingSurface) {
        let mut model = Model::default();
        let mut mass = Matrix6::identity() * 0.01;
        mass.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * 1e-6));
        model
            .add_beam(&BeamSpec {
                name: "w".into(),
                line: ReferenceLine::Polyline(vec![Vector3::zeros(), Vector3::new(0.1, 0.0, 0.0)]),
                elements: 2,
                section_axis2: Some(Vector3::new(0.0, -1.0, 0.0)),
                twist_rad: vec![0.0, 0.2],
                section: Section {
                    stiffness: Matrix6::identity() * 100.0,
                    mass,
                    damping_s: Vector6::zeros(),
                },
                stations: vec![],
            })
            .unwrap();
        let stations = strips(
            &model,
            &StripLayout {
                beam: "w",
                count: 3,
                chord: &|s| 0.02 * (1.0 - 0.3 * s),
                twist: &|s| 0.6 + 0.1 * s,
                reference_chord_fraction: 0.0,
                normal_sign: -1.0,
            },
        )
        .unwrap();
        let air = Air {
            density: 1.2,
            velocity: Vector3::new(0.3, -1.5, 0.4),
            gust_velocity: Vector3::zeros(),
            gust_time: TimeFunction::Constant,
        };
        let spec = SurfaceSpec {
            name: "w".into(),
            stations,
            inflow_states: 4,
            wake_speed_floor: 0.05,
        };
        let surface = LiftingSurface::new(spec, air, Box::new(Dickinson)).unwrap();
        (model, surface)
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
    /// (μ̇ = μ̇₀ + r(μ − μ₀), r = 40), the node loads are a function of the nodal state alone; the
    /// reported Jacobian matches its central differences in positions/rotations, velocities and
    /// accelerations, for a twisted, tapered wing moving fast in a skewed stream. Tolerance 1e-6 of
    /// the largest entry (measured ≈ 1e-8: the linearisation is exact).
    #[test]
    fn condensed_jacobian_matches_finite_differences() {
        let (model, mut surface) = wing();
        let base = moving_state(&model);
        let rate = 40.0;
        let n_nodes = model.nodes.len();
        // States μ₀ and rates μ̇₀ that satisfy the state equation at the base state.
        let n = surface.inflow.len();
        let mut mu0 = Vec::new();
        let mut mu_dot0 = Vec::new();
        for (k, st) in surface.spec.stations.iter().enumerate() {
            let kin = kinematics(st, &base);
            let (m, _, _) = surface.section_inputs(st, &kin, 0.0);
            let w34 = m.w_qc + st.semichord * m.rate;
            let (u, _, _) = section::wake_speed(m.u0, w34, 0.05);
            let mu = DVector::from_fn(n, |i, _| 0.01 * ((i + k) as f64 + 0.3).sin());
            let rhs = -((&mu + &surface.inflow.a_inv_c * w34) * (u / st.semichord));
            mu_dot0.push(surface.inflow.a.clone().lu().solve(&rhs).unwrap());
            mu0.push(mu);
        }
        let loads_at = |surface: &mut LiftingSurface, st: &State| -> (Vec<f64>, AppliedLoads) {
            for (k, station) in surface.spec.stations.clone().iter().enumerate() {
                let kin = kinematics(station, st);
                let (m, _, _) = surface.section_inputs(station, &kin, 0.0);
                let w34 = m.w_qc + station.semichord * m.rate;
                let (u, _, _) = section::wake_speed(m.u0, w34, 0.05);
                let b = station.semichord;
                let lhs = &surface.inflow.a * rate + DMatrix::identity(n, n) * (u / b);
                let rhs = &surface.inflow.a * &mu0[k] * rate
                    - &surface.inflow.a * &mu_dot0[k]
                    - &surface.inflow.a_inv_c * (u / b * w34);
                let mu = lhs.lu().solve(&rhs).unwrap();
                surface.mu_dot[k] = &mu_dot0[k] + (&mu - &mu0[k]) * rate;
                surface.mu[k] = mu;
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
                "{name} derivative: (error, row, col, fd, matrix) = {worst:?}, scale {scale}"
            );
        }
    }
}
