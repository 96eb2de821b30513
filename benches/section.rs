//! The cross-sectional analysis (`flapsweep::section`): meshing and analysing a section of
//! about 2,000 six-node triangles, the size the performance target names (docs/performance.md),
//! and one of the wing's sections as `vehicle::fe_section` meshes it.
#![allow(missing_docs)]
// criterion_main! defines a public `main` that cannot carry a doc comment.

use criterion::{criterion_group, criterion_main, Criterion};
use faer::Par;
use flapsweep::section::analyse;
use flapsweep::section::geometry::{solid_region, Shape};
use flapsweep::section::material::{Elasticity, Material};
use flapsweep::section::mesh::{mesh, Region};
use flapsweep::vehicle::builder::fe_wing_section;
use flapsweep::vehicle::design::Design;
use flapsweep::vehicle::fe_section::wing_mesh;

/// A 20 × 10 mm rectangle at 0.6 mm elements: about 2,000 triangles (the count is printed).
fn rectangle() -> (Vec<Region>, Vec<Material>) {
    let shape = Shape::Rectangle {
        centre: [0.0, 0.0],
        width: 0.02,
        height: 0.01,
        rotation_rad: 0.0,
    };
    let region = solid_region("plate", &shape, 0, (0.0, 0.0), 0.0006).expect("region");
    let material = Material {
        name: "carbon".into(),
        elasticity: Elasticity::Orthotropic {
            moduli_pa: [141.963e9, 9.79056e9, 9.79056e9],
            shear_moduli_pa: [5.13002e9, 5.13002e9, 4.80144e9],
            poisson_ratios: [0.42, 0.42, 0.5],
        },
        density_kg_m3: 1550.0,
    };
    (vec![region], vec![material])
}

fn section(c: &mut Criterion) {
    let (regions, materials) = rectangle();
    let m = mesh(&regions).expect("mesh");
    eprintln!(
        "section bench mesh: {} elements, {} nodes",
        m.elements.len(),
        m.nodes.len()
    );
    c.bench_function("section_mesh/2000", |b| {
        b.iter(|| mesh(&regions).expect("mesh"))
    });
    c.bench_function("section_analyse/2000", |b| {
        b.iter(|| analyse(&m, &materials, Par::Seq).expect("analysis"))
    });
    // The seed's wing section near the root (three veins), meshed and analysed: the cost one
    // wing station adds with the finite-element sections.
    let root = fe_wing_section(&Design::default(), 0.1, 1.0);
    let (wing, _) = wing_mesh(&root).expect("wing mesh");
    eprintln!("wing section bench mesh: {} elements", wing.elements.len());
    c.bench_function("wing_section/seed_root", |b| {
        b.iter(|| {
            let (mesh, materials) = wing_mesh(&root).expect("wing mesh");
            analyse(&mesh, &materials, Par::Seq).expect("analysis")
        })
    });
}

criterion_group!(benches, section);
criterion_main!(benches);
