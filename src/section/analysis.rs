//! The finite-element warping analysis of a section (Giavotto et al. 1983, the formulation of
//! ANBA and BECAS): the Timoshenko stiffness and compliance, the mass matrix, the centres and the
//! principal bending axes. docs/sections.md derives it; the outline:
//!
//! A point of the section moves by a rigid motion of the section, Z(x₂, x₃) r(x₁), and a warping
//! N(x₂, x₃) w(x₁) interpolated from the nodes. Its strains are ε = SZ ψ + B w + SN w′, with ψ
//! the beam's strains (extension, two shears, twist, two curvatures), B the in-plane derivatives
//! of N and S the choice of the x₁-derivatives. Integrating εᵀQε over the section gives the
//! energy per length in the matrices A, R, E, C, L, M. For a beam loaded only at its ends (the
//! Saint-Venant solution), the stress resultants θ vary linearly, θ′ = Tᵀθ, and the warping and
//! the strains with them, which leaves two linear systems with one matrix,
//!
//! ```text
//! | E   R | |w₁|   |  0 |      | E   R | |w₀|   | −(C − Cᵀ)w₁ + Lψ₁ |
//! | Rᵀ  A | |ψ₁| = | Tᵀθ|,     | Rᵀ  A | |ψ₀| = |   θ − Lᵀw₁        |
//! ```
//!
//! with six warping unknowns pinned to remove the rigid motions the warping could otherwise take
//! from the section (`System`). The compliance F is the energy of the solution per unit θ:
//! ½θᵀFθ = ½∫εᵀQε.
//!
//! The numbers are solved in coordinates divided by the section's extent and moduli divided by
//! the largest, so the matrix is of order one whatever the units; the results are scaled back.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::{Conj, Mat, MatMut, MatRef, Par, Side};
use nalgebra::{Matrix2, Matrix4, Matrix6, SMatrix, Vector6};

use super::material::{material_axes, rotate_stiffness, Material};
use super::mesh::{bounding_box, Mesh, MAX_ELEMENTS};
use super::SectionError;

/// The six beam strains and resultants in VABS's order.
pub const ORDER: [&str; 6] = [
    "extension",
    "shear_2",
    "shear_3",
    "torsion",
    "bending_2",
    "bending_3",
];

/// Powers of length in each generalised strain's conjugate: 0 for the forces, 1 for the moments.
const LENGTH_POWER: [i32; 6] = [0, 0, 0, 1, 1, 1];

/// The properties of a section about the origin of its coordinates, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionProperties {
    /// Timoshenko stiffness (6×6, [`ORDER`]): resultants per strain.
    pub stiffness: Matrix6<f64>,
    /// Its inverse, the compliance.
    pub compliance: Matrix6<f64>,
    /// Mass per length (6×6): translations, then rotations, [[m I, −m η~], [m η~, ϱ]].
    pub mass: Matrix6<f64>,
    /// Euler–Bernoulli stiffness (4×4: extension, torsion, bending 2, bending 3): the inverse of
    /// the compliance's rows and columns of these four, the response with no shear force.
    pub euler_bernoulli_stiffness: Matrix4<f64>,
    /// Where an axial force bends nothing, (x₂, x₃), m.
    pub tension_centre_m: [f64; 2],
    /// Where a shear force twists nothing, m.
    pub shear_centre_m: [f64; 2],
    /// The centre of mass, m.
    pub mass_centre_m: [f64; 2],
    /// The turn from x₂ to the principal bending axis of the larger stiffness, about the tension
    /// centre, rad.
    pub principal_axis_rad: f64,
    /// The bending stiffnesses about the principal axes (larger first), N·m².
    pub principal_bending_stiffness_n_m2: [f64; 2],
    /// The Saint-Venant warping function of torsion at each node: the axial displacement per unit
    /// twist rate, m².
    pub torsion_warping_m2: Vec<f64>,
}

/// Gauss points of the 5th-degree rule on a triangle (Radon; Dunavant 1985, rule 7): barycentric
/// coordinates and weights summing to one.
fn gauss_points() -> [([f64; 3], f64); 7] {
    let r = 15f64.sqrt();
    let (a1, b1) = ((9.0 - 2.0 * r) / 21.0, (6.0 + r) / 21.0);
    let (a2, b2) = ((9.0 + 2.0 * r) / 21.0, (6.0 - r) / 21.0);
    let (w1, w2) = ((155.0 + r) / 1200.0, (155.0 - r) / 1200.0);
    [
        ([1.0 / 3.0; 3], 0.225),
        ([a1, b1, b1], w1),
        ([b1, a1, b1], w1),
        ([b1, b1, a1], w1),
        ([a2, b2, b2], w2),
        ([b2, a2, b2], w2),
        ([b2, b2, a2], w2),
    ]
}

/// One Gauss point of an element, in the scaled coordinates: its weight times the area it
/// stands for, the shape functions and their x₂ and x₃ derivatives, and where it is.
#[derive(Debug, Clone, Copy)]
struct Point {
    weight: f64,
    n: [f64; 6],
    dn2: [f64; 6],
    dn3: [f64; 6],
    x: [f64; 2],
}

/// The shape functions of the 6-node triangle at barycentric `l` and their derivatives by the
/// reference coordinates (ξ, η) = (l₁, l₂), l₀ = 1 − ξ − η.
fn shape(l: [f64; 3]) -> ([f64; 6], [[f64; 6]; 2]) {
    let [l0, l1, l2] = l;
    let n = [
        l0 * (2.0 * l0 - 1.0),
        l1 * (2.0 * l1 - 1.0),
        l2 * (2.0 * l2 - 1.0),
        4.0 * l0 * l1,
        4.0 * l1 * l2,
        4.0 * l2 * l0,
    ];
    let d_xi = [
        1.0 - 4.0 * l0,
        4.0 * l1 - 1.0,
        0.0,
        4.0 * (l0 - l1),
        4.0 * l2,
        -4.0 * l2,
    ];
    let d_eta = [
        1.0 - 4.0 * l0,
        0.0,
        4.0 * l2 - 1.0,
        -4.0 * l1,
        4.0 * l1,
        4.0 * (l0 - l2),
    ];
    (n, [d_xi, d_eta])
}

/// The Gauss points of every element, coordinates divided by `length`; an element whose mapping
/// folds (a non-positive Jacobian at a point) is refused by number, region and place.
fn element_points(mesh: &Mesh, length: f64) -> Result<Vec<[Point; 7]>, SectionError> {
    let rule = gauss_points();
    let mut out = Vec::with_capacity(mesh.elements.len());
    for (index, e) in mesh.elements.iter().enumerate() {
        let xy = e
            .nodes
            .map(|i| [mesh.nodes[i][0] / length, mesh.nodes[i][1] / length]);
        let mut points = [Point {
            weight: 0.0,
            n: [0.0; 6],
            dn2: [0.0; 6],
            dn3: [0.0; 6],
            x: [0.0; 2],
        }; 7];
        for (p, &(l, w)) in points.iter_mut().zip(&rule) {
            let (n, [d_xi, d_eta]) = shape(l);
            let mut j = Matrix2::<f64>::zeros();
            let mut x = [0.0; 2];
            for a in 0..6 {
                for c in 0..2 {
                    j[(c, 0)] += xy[a][c] * d_xi[a];
                    j[(c, 1)] += xy[a][c] * d_eta[a];
                    x[c] += xy[a][c] * n[a];
                }
            }
            let det = j.determinant();
            if det.is_nan() || det <= 1e-14 * j.norm_squared() {
                let c = xy[0];
                return Err(SectionError::InvertedElement {
                    element: index,
                    region: mesh.region_names[e.region].clone(),
                    at_m: [c[0] * length, c[1] * length],
                });
            }
            // ∂N/∂x = J⁻ᵀ ∂N/∂(ξ, η).
            let inv = j.try_inverse().unwrap_or_else(Matrix2::zeros);
            let mut dn2 = [0.0; 6];
            let mut dn3 = [0.0; 6];
            for a in 0..6 {
                dn2[a] = inv[(0, 0)] * d_xi[a] + inv[(1, 0)] * d_eta[a];
                dn3[a] = inv[(0, 1)] * d_xi[a] + inv[(1, 1)] * d_eta[a];
            }
            // The reference triangle has area ½.
            *p = Point {
                weight: 0.5 * w * det,
                n,
                dn2,
                dn3,
                x,
            };
        }
        out.push(points);
    }
    Ok(out)
}

type Element18 = SMatrix<f64, 18, 1>;

/// The strain rows (Voigt 11, 22, 33, 23, 13, 12) that the derivatives of the warping
/// components (s₁, s₂, s₃) enter. By x₂ and x₃ (B): ε₂₂ = ∂₂s₂, ε₃₃ = ∂₃s₃,
/// γ₂₃ = ∂₃s₂ + ∂₂s₃, γ₁₃ = ∂₃s₁, γ₁₂ = ∂₂s₁. Each entry of B is a shape function's derivative
/// in one of these rows, so the products below are written with these rows instead of a mostly
/// zero 6×18 matrix.
const D2_ROW: [usize; 3] = [5, 1, 3];
const D3_ROW: [usize; 3] = [4, 3, 2];

/// B w: the strains of an element's nodal warping w through its in-plane derivatives.
fn b_strains(p: &Point, w: &Element18) -> Vector6<f64> {
    let mut e = Vector6::zeros();
    for a in 0..6 {
        for c in 0..3 {
            e[D2_ROW[c]] += p.dn2[a] * w[3 * a + c];
            e[D3_ROW[c]] += p.dn3[a] * w[3 * a + c];
        }
    }
    e
}

/// Bᵀ X for a 6-row X.
fn b_transpose_times<const C: usize>(p: &Point, x: &SMatrix<f64, 6, C>) -> SMatrix<f64, 18, C> {
    let mut out = SMatrix::<f64, 18, C>::zeros();
    for a in 0..6 {
        for c in 0..3 {
            for j in 0..C {
                out[(3 * a + c, j)] = p.dn2[a] * x[(D2_ROW[c], j)] + p.dn3[a] * x[(D3_ROW[c], j)];
            }
        }
    }
    out
}

/// The element's parts of E = ∫BᵀQB, R = ∫BᵀQ SZ and A = ∫SZᵀQ SZ. Q is constant over an
/// element and SZ linear in x, so both reduce to moments of the shape functions' derivatives:
/// the 3×3 block of E between nodes a and b is the sum over the derivative pairs (c, d) of
/// ∫∂_cN_a ∂_dN_b dA times a 3×3 block of Q, and R's rows of node a are ∫∂_cN_a (1, x₂, x₃) dA
/// times rows of Q SZ's three parts: about 3,600 products per element against 9,000 for forming
/// BᵀQB and BᵀQ SZ at each of the seven points.
fn element_matrices(
    pts: &[Point; 7],
    q: &Matrix6<f64>,
) -> (SMatrix<f64, 18, 18>, SMatrix<f64, 18, 6>, Matrix6<f64>) {
    // Q SZ(x) = Q S₀ + x₂ Q S₂ + x₃ Q S₃.
    let q_s0 = q * sz_matrix([0.0, 0.0]);
    let q_s = [
        q_s0,
        q * sz_matrix([1.0, 0.0]) - q_s0,
        q * sz_matrix([0.0, 1.0]) - q_s0,
    ];
    // g: ∫∂₂N_a∂₂N_b, ∫∂₂N_a∂₃N_b, ∫∂₃N_a∂₃N_b; h: ∫∂_cN_a (1, x₂, x₃).
    let (mut g22, mut g23, mut g33) = (Matrix6::zeros(), Matrix6::zeros(), Matrix6::zeros());
    let (mut h2, mut h3) = (SMatrix::<f64, 6, 3>::zeros(), SMatrix::<f64, 6, 3>::zeros());
    let mut a = Matrix6::zeros();
    for p in pts {
        let (d2, d3) = (Vector6::from(p.dn2), Vector6::from(p.dn3));
        let (w2, w3) = (d2 * p.weight, d3 * p.weight);
        let xs = nalgebra::RowVector3::new(1.0, p.x[0], p.x[1]);
        g22 += w2 * d2.transpose();
        g23 += w2 * d3.transpose();
        g33 += w3 * d3.transpose();
        h2 += w2 * xs;
        h3 += w3 * xs;
        // SZ has rows only in ε₁₁, γ₁₃ and γ₁₂.
        let sz = sz_matrix(p.x);
        let q_sz = (q_s[0] + q_s[1] * p.x[0] + q_s[2] * p.x[1]) * p.weight;
        let rows = |m: &Matrix6<f64>| SMatrix::<f64, 3, 6>::from_fn(|i, j| m[([0, 4, 5][i], j)]);
        a += rows(&sz).transpose() * rows(&q_sz);
    }
    let block = |rows: [usize; 3], cols: [usize; 3]| {
        nalgebra::Matrix3::from_fn(|i, j| q[(rows[i], cols[j])])
    };
    let (q22, q23, q33) = (
        block(D2_ROW, D2_ROW),
        block(D2_ROW, D3_ROW),
        block(D3_ROW, D3_ROW),
    );
    let q32 = q23.transpose();
    let mut e = SMatrix::<f64, 18, 18>::zeros();
    let mut r = SMatrix::<f64, 18, 6>::zeros();
    for i in 0..6 {
        for j in 0..6 {
            let part =
                q22 * g22[(i, j)] + q23 * g23[(i, j)] + q32 * g23[(j, i)] + q33 * g33[(i, j)];
            e.fixed_view_mut::<3, 3>(3 * i, 3 * j).copy_from(&part);
        }
        for c in 0..3 {
            for j in 0..6 {
                r[(3 * i + c, j)] = (0..3)
                    .map(|k| {
                        h2[(i, k)] * q_s[k][(D2_ROW[c], j)] + h3[(i, k)] * q_s[k][(D3_ROW[c], j)]
                    })
                    .sum();
            }
        }
    }
    (e, r, a)
}

/// The strain row each warping component's x₁-derivative enters: ε₁₁ = s₁′, γ₁₂ = s₂′,
/// γ₁₃ = s₃′ (SN, one entry N_a per column).
const SN_ROW: [usize; 3] = [0, 5, 4];

/// SN w: the strains of the x₁-derivative w of an element's warping.
fn sn_strains(p: &Point, w: &Element18) -> Vector6<f64> {
    let mut rate = [0.0; 3];
    for a in 0..6 {
        for (c, r) in rate.iter_mut().enumerate() {
            *r += p.n[a] * w[3 * a + c];
        }
    }
    let mut e = Vector6::zeros();
    for (c, r) in rate.into_iter().enumerate() {
        e[SN_ROW[c]] = r;
    }
    e
}

/// SNᵀ σ: the nodal forces of the stresses σ through the x₁-derivative.
fn sn_transpose(p: &Point, stress: &Vector6<f64>) -> Element18 {
    let mut out = Element18::zeros();
    for a in 0..6 {
        for c in 0..3 {
            out[3 * a + c] = p.n[a] * stress[SN_ROW[c]];
        }
    }
    out
}

/// SZ: the strains of the beam strains ψ at (x₂, x₃): ε₁₁ = ψ₁ + x₃ψ₅ − x₂ψ₆,
/// γ₁₂ = ψ₂ − x₃ψ₄, γ₁₃ = ψ₃ + x₂ψ₄.
fn sz_matrix(x: [f64; 2]) -> Matrix6<f64> {
    let mut s = Matrix6::zeros();
    s[(0, 0)] = 1.0;
    s[(0, 4)] = x[1];
    s[(0, 5)] = -x[0];
    s[(5, 1)] = 1.0;
    s[(5, 3)] = -x[1];
    s[(4, 2)] = 1.0;
    s[(4, 3)] = x[0];
    s
}

/// Z: the displacement (s₁, s₂, s₃) of a rigid motion (t, φ) at (x₂, x₃): t + φ × (0, x₂, x₃).
fn z_matrix(x: [f64; 2]) -> SMatrix<f64, 3, 6> {
    let mut z = SMatrix::<f64, 3, 6>::zeros();
    z[(0, 0)] = 1.0;
    z[(1, 1)] = 1.0;
    z[(2, 2)] = 1.0;
    z[(0, 4)] = x[1];
    z[(0, 5)] = -x[0];
    z[(1, 3)] = -x[1];
    z[(2, 3)] = x[0];
    z
}

/// The properties of the section meshed by `mesh` with `materials` (indexed by the elements),
/// solved with the parallelism `par`.
pub fn analyse(
    mesh: &Mesh,
    materials: &[Material],
    par: Par,
) -> Result<SectionProperties, SectionError> {
    check_mesh(mesh)?;
    let stiffness = element_stiffness(mesh, materials)?;
    let length = extent(mesh);
    let modulus = stiffness
        .iter()
        .map(|q| q.abs().max())
        .fold(0.0f64, f64::max);
    let q_scaled: Vec<Matrix6<f64>> = stiffness.iter().map(|q| q / modulus).collect();
    let points = element_points(mesh, length)?;
    let system = assemble(mesh, &points, &q_scaled, par)?;
    let solution = solve(mesh, &points, &q_scaled, &system)?;
    let f_scaled = compliance(mesh, &points, &q_scaled, &system.reduced, &solution);
    let compliance = Matrix6::from_fn(|i, j| {
        f_scaled[(i, j)] / (modulus * length.powi(2 + LENGTH_POWER[i] + LENGTH_POWER[j]))
    });
    let compliance = 0.5 * (compliance + compliance.transpose());
    let stiffness = compliance
        .try_inverse()
        .filter(|k| k.iter().all(|v| v.is_finite()))
        .ok_or_else(|| SectionError::Numerical("the compliance is singular".into()))?;
    let torsion_warping_m2 = torsion_warping(mesh, &points, &system.reduced, &solution, length);
    let mass = mass_matrix(mesh, &points, materials, length);
    let m = mass[(0, 0)];
    let mass_centre_m = if m > 0.0 {
        [mass[(2, 3)] / m, -mass[(1, 3)] / m]
    } else {
        [0.0, 0.0]
    };
    let (euler_bernoulli_stiffness, tension_centre_m, principal) = classical(&compliance)?;
    Ok(SectionProperties {
        stiffness: 0.5 * (stiffness + stiffness.transpose()),
        compliance,
        mass,
        euler_bernoulli_stiffness,
        tension_centre_m,
        shear_centre_m: shear_centre_m(&compliance),
        mass_centre_m,
        principal_axis_rad: principal.0,
        principal_bending_stiffness_n_m2: principal.1,
        torsion_warping_m2,
    })
}

/// Where a shear force twists nothing, (x₂, x₃) in m, from a compliance in [`ORDER`] about the
/// origin: the point whose twist rate the shear forces leave alone.
pub fn shear_centre_m(compliance: &Matrix6<f64>) -> [f64; 2] {
    [
        -compliance[(3, 2)] / compliance[(3, 3)],
        compliance[(3, 1)] / compliance[(3, 3)],
    ]
}

/// Each element's material stiffness in the beam's axes. Regions share a material frame, so each
/// distinct (material, θ₁, θ₃) is turned once.
fn element_stiffness(
    mesh: &Mesh,
    materials: &[Material],
) -> Result<Vec<Matrix6<f64>>, SectionError> {
    let own: Vec<Matrix6<f64>> = materials
        .iter()
        .map(Material::stiffness)
        .collect::<Result<_, _>>()?;
    let mut turned: std::collections::HashMap<(usize, u64, u64), Matrix6<f64>> =
        std::collections::HashMap::new();
    let mut stiffness = Vec::with_capacity(mesh.elements.len());
    for e in &mesh.elements {
        let c = own.get(e.material).ok_or_else(|| {
            SectionError::Input(format!("element material {} is not defined", e.material))
        })?;
        let key = (
            e.material,
            e.orientation_rad.to_bits(),
            e.ply_angle_rad.to_bits(),
        );
        let q = turned.entry(key).or_insert_with(|| {
            rotate_stiffness(c, &material_axes(e.orientation_rad, e.ply_angle_rad))
        });
        stiffness.push(*q);
    }
    Ok(stiffness)
}

/// The axial warping of the torsion solution per unit twist rate, with its rigid part (a uniform
/// shift and a tilt, which the pins chose) removed: ∫ω dA = ∫ω x₂ dA = ∫ω x₃ dA = 0.
fn torsion_warping(
    mesh: &Mesh,
    points: &[[Point; 7]],
    reduced: &[Option<usize>],
    s: &Solution,
    length: f64,
) -> Vec<f64> {
    let twist_rate = s.strains0[3][3] / length;
    let nodal: Vec<f64> = (0..mesh.nodes.len())
        .map(|a| reduced[3 * a].map_or(0.0, |i| s.warping0[(i, 3)]) * length / twist_rate)
        .collect();
    // Least squares fit of c₀ + c₂x₂ + c₃x₃ over the section, then removed.
    let mut normal = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    for (e, pts) in mesh.elements.iter().zip(points) {
        for p in pts {
            let omega: f64 = (0..6).map(|a| p.n[a] * nodal[e.nodes[a]]).sum();
            let basis = nalgebra::Vector3::new(1.0, p.x[0] * length, p.x[1] * length);
            normal += basis * basis.transpose() * p.weight;
            rhs += basis * omega * p.weight;
        }
    }
    let c = normal
        .try_inverse()
        .map_or(nalgebra::Vector3::zeros(), |inv| inv * rhs);
    mesh.nodes
        .iter()
        .zip(&nodal)
        .map(|(x, w)| w - c[0] - c[1] * x[0] - c[2] * x[1])
        .collect()
}

fn extent(mesh: &Mesh) -> f64 {
    let b = bounding_box(&mesh.nodes);
    (b[2] - b[0]).max(b[3] - b[1])
}

/// Refuses a mesh the analysis cannot take: more elements than [`MAX_ELEMENTS`], an element
/// naming a node that does not exist, a node no element uses (its warping would be free), or
/// elements that fall into pieces sharing no node (each piece would move rigidly on its own,
/// which no beam section does).
fn check_mesh(mesh: &Mesh) -> Result<(), SectionError> {
    if mesh.elements.is_empty() {
        return Err(SectionError::Input("the mesh has no elements".into()));
    }
    if mesh.elements.len() > MAX_ELEMENTS {
        return Err(SectionError::TooManyElements {
            estimate: mesh.elements.len(),
            limit: MAX_ELEMENTS,
        });
    }
    let mut used = vec![false; mesh.nodes.len()];
    for (index, e) in mesh.elements.iter().enumerate() {
        for &k in &e.nodes {
            let slot = used.get_mut(k).ok_or_else(|| {
                SectionError::Input(format!(
                    "element {index} names node {k}, but the mesh has {} nodes",
                    mesh.nodes.len()
                ))
            })?;
            *slot = true;
        }
    }
    if let Some(k) = used.iter().position(|u| !u) {
        return Err(SectionError::Input(format!(
            "node {k} belongs to no element"
        )));
    }
    let mut parent: Vec<usize> = (0..mesh.nodes.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for e in &mesh.elements {
        let r0 = root(&mut parent, e.nodes[0]);
        for &k in &e.nodes[1..] {
            let r = root(&mut parent, k);
            parent[r] = r0;
        }
    }
    let first = root(&mut parent, mesh.elements[0].nodes[0]);
    for e in &mesh.elements {
        if root(&mut parent, e.nodes[0]) != first {
            let a = &mesh.region_names[mesh.elements[0].region];
            let b = &mesh.region_names[e.region];
            return Err(SectionError::Input(format!(
                "the section falls into pieces that do not touch (regions \"{a}\" and \"{b}\"); \
                 regions must share boundaries to form one section"
            )));
        }
    }
    Ok(())
}

/// The warping stiffness E with six warping unknowns pinned, factorised, and the parts of the
/// system that couple it to the beam strains: R and A, and the Schur complement
/// A − RᵀE⁻¹R, by which both systems are solved block by block.
///
/// The pins fix the gauge: a rigid motion can move between the warping and the section's motion
/// without changing the strains, so the unconstrained matrix is singular in six directions. Pinning
/// the axial warping at three nodes not on one line and the in-plane warping at two nodes removes
/// exactly those six; the strains, the energy and so the compliance do not depend on the choice.
/// (The multipliers of D = ∫NᵀZ would do the same, but their six dense rows make the
/// fill-reducing order of the LU useless; the pins keep E sparse and positive definite.)
///
/// Warping vectors are kept on the free unknowns only, six columns at a time (free × 6): the
/// pinned ones are zero, and R's rows there never meet a non-zero.
struct System {
    cholesky: SymbolicCholesky<Index>,
    factor: Vec<f64>,
    /// Index of each warping unknown among the free ones, in the fill-reducing order; `None`
    /// where pinned.
    reduced: Vec<Option<usize>>,
    /// R on the free unknowns (free × 6).
    r: Mat<f64>,
    /// E⁻¹R (free × 6).
    e_inv_r: Mat<f64>,
    schur_inverse: Matrix6<f64>,
    par: Par,
}

/// The free index of each of an element's 18 warping unknowns, `None` where pinned.
fn element_unknowns(reduced: &[Option<usize>], nodes: &[usize; 6]) -> [Option<usize>; 18] {
    std::array::from_fn(|k| reduced[3 * nodes[k / 3] + k % 3])
}

/// Column `j` of the free-unknown vectors `w` at an element's unknowns, zero where pinned.
fn gather(unknowns: &[Option<usize>; 18], w: MatRef<'_, f64>, j: usize) -> Element18 {
    Element18::from_fn(|k, _| unknowns[k].map_or(0.0, |i| w[(i, j)]))
}

/// Adds an element's 18 values into column `j` of `w`, skipping the pinned unknowns.
fn scatter(unknowns: &[Option<usize>; 18], values: &Element18, mut w: MatMut<'_, f64>, j: usize) {
    for (k, v) in values.iter().enumerate() {
        if let Some(i) = unknowns[k] {
            w[(i, j)] += v;
        }
    }
}

/// The six pinned warping unknowns: axial at three nodes spanning the section, in-plane at the
/// first of them (both directions) and at the farthest from it (one direction).
fn pins(mesh: &Mesh) -> [usize; 6] {
    let nodes = &mesh.nodes;
    let p = mesh.elements[0].nodes[0];
    let distance2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let q = (0..nodes.len())
        .max_by(|&i, &j| distance2(nodes[i], nodes[p]).total_cmp(&distance2(nodes[j], nodes[p])))
        .unwrap_or(p);
    let off_line = |i: usize| {
        let (a, b, c) = (nodes[p], nodes[q], nodes[i]);
        ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs()
    };
    let r = (0..nodes.len())
        .max_by(|&i, &j| off_line(i).total_cmp(&off_line(j)))
        .unwrap_or(p);
    // In-plane rotation about p moves q perpendicular to p→q: pin q's component along the larger
    // of those.
    let (dx, dy) = (nodes[q][0] - nodes[p][0], nodes[q][1] - nodes[p][1]);
    let q_in_plane = if dx.abs() >= dy.abs() {
        3 * q + 2
    } else {
        3 * q + 1
    };
    [3 * p, 3 * q, 3 * r, 3 * p + 1, 3 * p + 2, q_in_plane]
}

/// Per node, the nodes it shares an element with (itself included), in increasing order.
fn node_graph(mesh: &Mesh) -> Vec<Vec<usize>> {
    let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); mesh.nodes.len()];
    for e in &mesh.elements {
        for &a in &e.nodes {
            neighbours[a].extend_from_slice(&e.nodes);
        }
    }
    for list in neighbours.iter_mut() {
        list.sort_unstable();
        list.dedup();
    }
    neighbours
}

/// The sparse matrices' index type. `MAX_ELEMENTS` bounds a mesh's unknowns and E's entries
/// far below its range, and half the width of `usize` is half the index memory to fill.
type Index = u32;

/// Which triangle of the matrix a pattern holds.
#[derive(Clone, Copy, PartialEq)]
enum Triangle {
    Lower,
    Upper,
}

/// The pattern of one triangle of E on the free warping unknowns: column by column, the rows of
/// the nodes sharing an element with the column's node. `graph` lists each node's neighbours in
/// the order of their unknowns, so the rows come out increasing.
fn pattern(
    graph: &[Vec<usize>],
    order: &[usize],
    reduced: &[Option<usize>],
    free: usize,
    triangle: Triangle,
) -> (Vec<Index>, Vec<Index>) {
    let mut col_ptr = Vec::with_capacity(free + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0);
    for &a in order {
        for c in 0..3 {
            let Some(col) = reduced[3 * a + c] else {
                continue;
            };
            for &b in &graph[a] {
                for d in 0..3 {
                    if let Some(row) = reduced[3 * b + d] {
                        if (row >= col) == (triangle == Triangle::Lower) || row == col {
                            row_idx.push(row as Index);
                        }
                    }
                }
            }
            col_ptr.push(row_idx.len() as Index);
        }
    }
    (col_ptr, row_idx)
}

/// A fill-reducing order of the nodes: minimum degree on the node graph, a third the size of
/// the unknowns' and with the same structure. Numbering each node's unknowns together in this
/// order makes them dense blocks of the factor, and the matrix is assembled already ordered,
/// so the factorisation does not permute it.
fn node_order(graph: &[Vec<usize>]) -> Result<Vec<usize>, SectionError> {
    let n = graph.len();
    let mut col_ptr = Vec::with_capacity(n + 1);
    col_ptr.push(0);
    let mut row_idx = Vec::new();
    for list in graph {
        row_idx.extend_from_slice(list);
        col_ptr.push(row_idx.len());
    }
    let nnz = row_idx.len();
    let pattern = faer::sparse::SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    let (mut perm, mut perm_inv) = (vec![0usize; n], vec![0usize; n]);
    let mut buffer = MemBuffer::new(faer::sparse::linalg::amd::order_scratch::<usize>(n, nnz));
    faer::sparse::linalg::amd::order(
        &mut perm,
        &mut perm_inv,
        pattern.as_ref(),
        Default::default(),
        MemStack::new(&mut buffer),
    )
    .map_err(|_| SectionError::Numerical("the mesh could not be ordered".into()))?;
    Ok(perm)
}

/// Adds an element's E into the lower triangle's values. A node's free unknowns are numbered
/// consecutively, so the rows of one node in a column are consecutive slots: one search per
/// column and node.
fn scatter_lower(
    values: &mut [f64],
    (col_ptr, row_idx): (&[Index], &[Index]),
    reduced: &[Option<usize>],
    nodes: &[usize; 6],
    e_el: &SMatrix<f64, 18, 18>,
) {
    for (a, &node_a) in nodes.iter().enumerate() {
        for c in 0..3 {
            let Some(j) = reduced[3 * node_a + c] else {
                continue;
            };
            let start = col_ptr[j] as usize;
            let rows = &row_idx[start..col_ptr[j + 1] as usize];
            for (b, &node_b) in nodes.iter().enumerate() {
                let mut slot = None;
                for d in 0..3 {
                    let Some(i) = reduced[3 * node_b + d] else {
                        continue;
                    };
                    if i < j {
                        continue;
                    }
                    let k = slot.unwrap_or_else(|| rows.partition_point(|&r| (r as usize) < i));
                    values[start + k] += e_el[(3 * b + d, 3 * a + c)];
                    slot = Some(k + 1);
                }
            }
        }
    }
}

fn assemble(
    mesh: &Mesh,
    points: &[[Point; 7]],
    q: &[Matrix6<f64>],
    par: Par,
) -> Result<System, SectionError> {
    let n = mesh.nodes.len();
    let numerical = |what: &str| SectionError::Numerical(format!("the warping system {what}"));
    let pinned = pins(mesh);
    let mut graph = node_graph(mesh);
    let order = node_order(&graph)?;
    let mut reduced = vec![None; 3 * n];
    let mut rank = vec![0usize; n];
    let mut free = 0;
    for (position, &node) in order.iter().enumerate() {
        rank[node] = position;
        for (k, slot) in reduced.iter_mut().enumerate().skip(3 * node).take(3) {
            if !pinned.contains(&k) {
                *slot = Some(free);
                free += 1;
            }
        }
    }
    for list in graph.iter_mut() {
        list.sort_unstable_by_key(|&b| rank[b]);
    }
    let (col_ptr, row_idx) = pattern(&graph, &order, &reduced, free, Triangle::Lower);
    let mut values = vec![0.0; row_idx.len()];
    let mut r = Mat::<f64>::zeros(free, 6);
    let mut a = Matrix6::<f64>::zeros();
    for ((e, pts), qe) in mesh.elements.iter().zip(points).zip(q) {
        let (e_el, r_el, a_el) = element_matrices(pts, qe);
        a += a_el;
        let unknowns = element_unknowns(&reduced, &e.nodes);
        for j in 0..6 {
            scatter(&unknowns, &r_el.column(j).into(), r.as_mut(), j);
        }
        scatter_lower(&mut values, (&col_ptr, &row_idx), &reduced, &e.nodes, &e_el);
    }
    let lower = faer::sparse::SymbolicSparseColMat::new_checked(free, free, col_ptr, None, row_idx);
    let matrix = faer::sparse::SparseColMatRef::new(lower.as_ref(), &values);
    // Unpermuted, faer's symbolic analysis reads the upper triangle whatever side it is told;
    // the numeric factorisation then takes the lower one.
    let (col_ptr, row_idx) = pattern(&graph, &order, &reduced, free, Triangle::Upper);
    let upper = faer::sparse::SymbolicSparseColMat::new_checked(free, free, col_ptr, None, row_idx);
    let cholesky = factorize_symbolic_cholesky(
        upper.as_ref(),
        Side::Upper,
        SymmetricOrdering::Identity,
        // The 2D meshes' factors have dense blocks enough for the supernodal kernels to win
        // below faer's own threshold for choosing them: 41 ms against 47 ms with faer's choice
        // on `cargo bench --bench section -- section_analyse`.
        CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        },
    )
    .map_err(|_| numerical("could not be ordered"))?;
    let mut factor = vec![0.0; cholesky.len_val()];
    let mut buffer =
        MemBuffer::new(cholesky.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
    cholesky
        .factorize_numeric_llt(
            &mut factor,
            matrix,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut buffer),
            Default::default(),
        )
        .map_err(|_| numerical("is not positive definite (a material without stiffness?)"))?;
    let mut system = System {
        cholesky,
        factor,
        reduced,
        r,
        e_inv_r: Mat::zeros(0, 0),
        schur_inverse: Matrix6::zeros(),
        par,
    };
    system.e_inv_r = system.solve_warping(system.r.clone());
    let r_e_inv_r = system.r.transpose() * &system.e_inv_r;
    let schur = a - Matrix6::from_fn(|i, j| r_e_inv_r[(i, j)]);
    system.schur_inverse = schur
        .try_inverse()
        .ok_or_else(|| numerical("has a singular beam-strain block"))?;
    Ok(system)
}

impl System {
    /// E⁻¹ applied to each column of `rhs` (free unknowns).
    fn solve_warping(&self, mut rhs: Mat<f64>) -> Mat<f64> {
        let llt = LltRef::new(&self.cholesky, &self.factor);
        let mut buffer = MemBuffer::new(
            self.cholesky
                .solve_in_place_scratch::<f64>(rhs.ncols(), self.par),
        );
        llt.solve_in_place_with_conj(Conj::No, rhs.as_mut(), self.par, MemStack::new(&mut buffer));
        rhs
    }

    /// The solution (w, ψ) of [[E, R], [Rᵀ, A]] (w, ψ) = (b_w, b_ψ) for six right-hand sides,
    /// by blocks: ψ = S⁻¹(b_ψ − RᵀE⁻¹b_w), w = E⁻¹b_w − E⁻¹R ψ. No `b_w` stands for zero, which
    /// needs no solve.
    fn solve(
        &self,
        b_w: Option<Mat<f64>>,
        b_psi: &[Vector6<f64>; 6],
    ) -> (Mat<f64>, [Vector6<f64>; 6]) {
        let z = match b_w {
            Some(b) => self.solve_warping(b),
            None => Mat::zeros(self.r.nrows(), 6),
        };
        let r_z = self.r.transpose() * &z;
        let psi: [Vector6<f64>; 6] = std::array::from_fn(|j| {
            self.schur_inverse * (b_psi[j] - Vector6::from_fn(|i, _| r_z[(i, j)]))
        });
        let psi_mat = Mat::<f64>::from_fn(6, 6, |i, j| psi[j][i]);
        (z - &self.e_inv_r * &psi_mat, psi)
    }
}

/// Both systems' solutions per unit resultant: the warping on the free unknowns (free × 6) and
/// the beam strains of the constant part (0) and of the x₁-derivative (1), one per resultant.
struct Solution {
    warping0: Mat<f64>,
    strains0: [Vector6<f64>; 6],
    warping1: Mat<f64>,
    /// The columns of `warping1` that are not zero.
    rate_columns: Vec<usize>,
}

fn solve(
    mesh: &Mesh,
    points: &[[Point; 7]],
    q: &[Matrix6<f64>],
    system: &System,
) -> Result<Solution, SectionError> {
    // θ′ = Tᵀθ: a shear force V₂ makes M₃ fall along the beam, V₃ makes M₂ rise.
    let mut theta_rate = [Vector6::zeros(); 6];
    theta_rate[1][5] = -1.0;
    theta_rate[2][4] = 1.0;
    let (warping1, strains1) = system.solve(None, &theta_rate);
    let reduced = &system.reduced;
    let mut b_w = Mat::<f64>::zeros(warping1.nrows(), 6);
    let mut b_psi: [Vector6<f64>; 6] =
        std::array::from_fn(|j| Vector6::from_fn(|i, _| if i == j { 1.0 } else { 0.0 }));
    // w₁ = −E⁻¹Rψ₁ is zero where ψ₁ is: only the shear forces' columns are not.
    let rate_columns: Vec<usize> = (0..6)
        .filter(|&j| strains1[j].iter().any(|v| *v != 0.0))
        .collect();
    for ((e, pts), qe) in mesh.elements.iter().zip(points).zip(q) {
        let unknowns = element_unknowns(reduced, &e.nodes);
        for &j in &rate_columns {
            let w1 = gather(&unknowns, warping1.as_ref(), j);
            let mut f_w = Element18::zeros();
            let mut f_psi = Vector6::<f64>::zeros();
            for p in pts {
                let sz = sz_matrix(p.x);
                let stress_a = qe * sn_strains(p, &w1) * p.weight;
                let stress_b = qe * (b_strains(p, &w1) + sz * strains1[j]) * p.weight;
                f_w += sn_transpose(p, &stress_b) - b_transpose_times(p, &stress_a);
                f_psi -= sz.transpose() * stress_a;
            }
            scatter(&unknowns, &f_w, b_w.as_mut(), j);
            b_psi[j] += f_psi;
        }
    }
    let (warping0, strains0) = system.solve(Some(b_w), &b_psi);
    let finite = |w: &Mat<f64>| (0..6).all(|j| w.col(j).iter().all(|v| v.is_finite()));
    if !(finite(&warping0) && finite(&warping1)) {
        return Err(SectionError::Numerical(
            "the warping system gave non-finite warping".into(),
        ));
    }
    Ok(Solution {
        warping0,
        strains0,
        warping1,
        rate_columns,
    })
}

/// F = the energy of the solutions: F_ij = ∫ε_iᵀ Q ε_j, ε = SZψ₀ + Bw₀ + SNw₁ (scaled units).
fn compliance(
    mesh: &Mesh,
    points: &[[Point; 7]],
    q: &[Matrix6<f64>],
    reduced: &[Option<usize>],
    s: &Solution,
) -> Matrix6<f64> {
    let mut f = Matrix6::zeros();
    for ((e, pts), qe) in mesh.elements.iter().zip(points).zip(q) {
        let unknowns = element_unknowns(reduced, &e.nodes);
        let w0: [Element18; 6] = std::array::from_fn(|j| gather(&unknowns, s.warping0.as_ref(), j));
        let w1: Vec<(usize, Element18)> = s
            .rate_columns
            .iter()
            .map(|&j| (j, gather(&unknowns, s.warping1.as_ref(), j)))
            .collect();
        for p in pts {
            let sz = sz_matrix(p.x);
            let mut strains = sz * Matrix6::from_columns(&s.strains0);
            for (mut column, w) in strains.column_iter_mut().zip(&w0) {
                column += b_strains(p, w);
            }
            for (j, w) in &w1 {
                let mut column = strains.column_mut(*j);
                column += sn_strains(p, w);
            }
            f += strains.transpose() * qe * strains * p.weight;
        }
    }
    0.5 * (f + f.transpose())
}

/// ∫ρ ZᵀZ over the section, in SI units.
fn mass_matrix(
    mesh: &Mesh,
    points: &[[Point; 7]],
    materials: &[Material],
    length: f64,
) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    for (e, pts) in mesh.elements.iter().zip(points) {
        let rho = materials.get(e.material).map_or(0.0, |m| m.density_kg_m3);
        for p in pts {
            let z = z_matrix([p.x[0] * length, p.x[1] * length]);
            m += z.transpose() * z * (rho * p.weight * length * length);
        }
    }
    0.5 * (m + m.transpose())
}

/// The Euler–Bernoulli stiffness, the tension centre and the principal bending axes from the
/// compliance.
#[allow(clippy::type_complexity)]
fn classical(f: &Matrix6<f64>) -> Result<(Matrix4<f64>, [f64; 2], (f64, [f64; 2])), SectionError> {
    let keep = [0, 3, 4, 5];
    let sub = Matrix4::from_fn(|i, j| f[(keep[i], keep[j])]);
    let k = sub
        .try_inverse()
        .ok_or_else(|| SectionError::Numerical("the classical compliance is singular".into()))?;
    // An axial force N at (x₂, x₃) adds the moments M₂ = N x₃, M₃ = −N x₂; at the tension centre
    // the curvatures it makes vanish.
    let lhs = Matrix2::new(-f[(4, 5)], f[(4, 4)], -f[(5, 5)], f[(5, 4)]);
    let rhs = nalgebra::Vector2::new(-f[(4, 0)], -f[(5, 0)]);
    let centre = lhs
        .try_inverse()
        .map(|inv| inv * rhs)
        .ok_or_else(|| SectionError::Numerical("the bending compliance is singular".into()))?;
    let tension_centre = [centre[0], centre[1]];
    // About the tension centre the extension strain is e′ = e + x₃κ₂ − x₂κ₃ of the old one.
    let mut shift = Matrix4::identity();
    shift[(0, 2)] = -tension_centre[1];
    shift[(0, 3)] = tension_centre[0];
    let about = shift.transpose() * k * shift;
    let (b22, b23, b33) = (about[(2, 2)], about[(2, 3)], about[(3, 3)]);
    let angle = 0.5 * (2.0 * b23).atan2(b22 - b33);
    let (s, c) = angle.sin_cos();
    let larger = c * c * b22 + 2.0 * c * s * b23 + s * s * b33;
    let smaller = s * s * b22 - 2.0 * c * s * b23 + c * c * b33;
    Ok((
        0.5 * (k + k.transpose()),
        tension_centre,
        (angle, [larger, smaller]),
    ))
}
