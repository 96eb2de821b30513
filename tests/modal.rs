//! Modal verification against closed-form beam frequencies.

mod common;

use std::f64::consts::TAU;

use common::{deck, run};
use flapsweep::deck::Deck;

/// Euler–Bernoulli clamped–free roots βₙL of cos βL cosh βL = −1 (e.g. Blevins, Formulas for
/// Natural Frequency and Mode Shape, Table 8-1).
const CANTILEVER_ROOTS: [f64; 4] = [
    1.875104068711961,
    4.694091132974175,
    7.854757438237613,
    10.995540734875467,
];

/// First four bending frequencies of a slender cantilever (L/r = 1000, so shear and rotary inertia
/// shift them by < 2e-5) within 0.1 % of Euler–Bernoulli, with 100 elements. EI2 = EI3, so each
/// frequency appears twice (bending in the two principal planes).
#[test]
fn cantilever_bending_frequencies() {
    let out = run(&deck("cantilever-modes.toml"));
    let f = &out.modes.as_ref().expect("modal output").frequencies_hz;
    for (n, beta) in CANTILEVER_ROOTS.iter().enumerate() {
        let exact = beta * beta / TAU; // L = EI = ρA = 1
        for plane in 0..2 {
            let got = f[2 * n + plane];
            assert!(
                (got - exact).abs() < 1e-3 * exact,
                "mode {} plane {plane}: {got} vs {exact}",
                n + 1
            );
        }
    }
    // Mode shapes at the tip: bending modes move the tip across the beam, not along it.
    let tip = &out.modes.as_ref().expect("modal output").shapes["tip"];
    for m in tip.iter().take(8) {
        assert!(m.translation[0].abs() < 1e-6 * (m.translation[1].abs() + m.translation[2].abs()));
    }
}

/// Mesh convergence: the error of the fourth frequency falls by about four per mesh doubling
/// (second-order element), measured against the Timoshenko-corrected limit taken from the finest
/// mesh's Richardson extrapolation.
#[test]
fn cantilever_frequencies_converge_at_second_order() {
    let mut values = Vec::new();
    for n in [24, 48, 96] {
        let mut d = deck("cantilever-modes.toml");
        d.beams[0].elements = n;
        values.push(run(&d).modes.expect("modal output").frequencies_hz[6]);
    }
    let ratio = (values[1] - values[0]) / (values[2] - values[1]);
    assert!(
        (3.6..4.6).contains(&ratio),
        "convergence ratio {ratio} from {values:?}"
    );
}

/// Modes about a loaded static state: a cantilever under a dead axial tip tension P = 10 EI/L².
/// Reference: the Euler–Bernoulli beam-column w'''' − a²w'' = β⁴w (a² = P/EI) with w(0) = w'(0) = 0,
/// w''(L) = 0 and EI w'''(L) − P w'(L) = 0, whose determinant is bracketed and bisected here.
/// Tolerance 0.2 % with 100 elements; the tension must raise the first frequency by > 50 %.
#[test]
fn tension_stiffens_cantilever_modes() {
    let mut d = deck("cantilever-modes.toml");
    let extra = Deck::parse(
        "[analysis]\ntype = \"modal\"\nmodes = 4\nabout = \"static\"\nload_steps = 2\n\n[[load]]\nat = \"beam:tip\"\nforce = [10.0, 0.0, 0.0]\n",
    )
    .expect("deck fragment");
    d.analysis = extra.analysis;
    d.loads = extra.loads;
    let f = run(&d).modes.expect("modal output").frequencies_hz;
    let tension = 10.0;
    let roots = scan_roots(|b| beam_column_determinant(b, tension), 0.5, 12.0);
    assert!(roots.len() >= 2, "{roots:?}");
    for (n, beta) in roots.iter().take(2).enumerate() {
        let exact = beta * beta / TAU;
        let got = f[2 * n];
        assert!(
            (got - exact).abs() < 2e-3 * exact,
            "mode {}: {got} vs {exact}",
            n + 1
        );
    }
    assert!(f[0] > 1.5 * CANTILEVER_ROOTS[0].powi(2) / TAU);
}

/// Determinant of the clamped–free beam-column boundary conditions for ω = β² (L = EI = ρA = 1).
fn beam_column_determinant(beta: f64, a2: f64) -> f64 {
    let b4 = beta.powi(4);
    let disc = (a2 * a2 + 4.0 * b4).sqrt();
    let s1 = (0.5 * (a2 + disc)).sqrt();
    let s2 = (0.5 * (disc - a2)).sqrt();
    // w = A cosh s1x + B sinh s1x + C cos s2x + D sin s2x; w(0) = 0 → C = −A; w'(0) = 0 → D = −B s1/s2.
    let (ch, sh, c, s) = (s1.cosh(), s1.sinh(), s2.cos(), s2.sin());
    // Columns: coefficient of A and of B in w''(1) and in w'''(1) − a² w'(1).
    let w2 = [s1 * s1 * ch + s2 * s2 * c, s1 * s1 * sh + s1 * s2 * s];
    let w1 = [s1 * sh + s2 * s, s1 * ch - s1 * c];
    let w3 = [
        s1.powi(3) * sh - s2.powi(3) * s,
        s1.powi(3) * ch + s1 * s2 * s2 * c,
    ];
    let v = [w3[0] - a2 * w1[0], w3[1] - a2 * w1[1]];
    w2[0] * v[1] - w2[1] * v[0]
}

/// Roots of f on [lo, hi], bracketed on a fine grid and bisected.
fn scan_roots(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> Vec<f64> {
    let n = 2000;
    let h = (hi - lo) / n as f64;
    (0..n)
        .filter_map(|i| {
            let (a, b) = (lo + i as f64 * h, lo + (i + 1) as f64 * h);
            (f(a) * f(b) < 0.0).then(|| bisect(&f, a, b))
        })
        .collect()
}

fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let flo = f(lo);
    assert!(flo * f(hi) < 0.0, "root not bracketed in [{lo}, {hi}]");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) * flo > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Sanity of the reference: without tension the determinant vanishes at the classic roots.
#[test]
fn beam_column_reference_reduces_to_cantilever() {
    let roots = scan_roots(|b| beam_column_determinant(b, 0.0), 0.5, 12.0);
    assert_eq!(roots.len(), 4, "{roots:?}");
    for (r, exact) in roots.iter().zip(CANTILEVER_ROOTS) {
        assert!((r - exact).abs() < 1e-9, "{r} vs {exact}");
    }
}
