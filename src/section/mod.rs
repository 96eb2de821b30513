//! Cross-sectional analysis: the 6×6 Timoshenko stiffness and mass of a beam section meshed from
//! its shapes and materials, by a finite-element warping analysis of the class of VABS, BECAS
//! and ANBA. Pure: shapes and materials in, properties out.
//!
//! [`input`] reads the `section-props` input and shapes its report, [`mesh_file`] reads meshes
//! from VABS input files and flapsweep's own mesh format (and writes VABS files), [`geometry`] turns shapes
//! and thin-walled paths into regions, [`mesh`] triangulates them into
//! one conforming mesh of 6-node triangles, [`material`] turns each element's material into the
//! beam's axes, and [`analysis`] solves the warping and integrates the properties. docs/sections.md
//! has the theory, the input format and the verification.

pub mod analysis;
pub mod geometry;
pub mod input;
pub mod material;
pub mod mesh;
pub mod mesh_file;

pub use analysis::{analyse, shear_centre_m, SectionProperties, ORDER};

/// What is wrong with a section, naming the part it concerns.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SectionError {
    /// The input as a whole.
    #[error("{0}")]
    Input(String),
    /// A material's constants.
    #[error("material \"{material}\": {problem}")]
    Material {
        /// Its name.
        material: String,
        /// What is wrong.
        problem: String,
    },
    /// A region's geometry.
    #[error("region \"{region}\": {problem}")]
    Region {
        /// Its name.
        region: String,
        /// What is wrong.
        problem: String,
    },
    /// Two regions share area.
    #[error("regions \"{first}\" and \"{second}\" overlap (near x₂ = {:.6e} m, x₃ = {:.6e} m)", at_m[0], at_m[1])]
    Overlap {
        /// One region.
        first: String,
        /// The other.
        second: String,
        /// A point inside both.
        at_m: [f64; 2],
    },
    /// The mesh would be too large.
    #[error("the mesh would have about {estimate} elements, more than the limit of {limit}; use a larger mesh_size_m")]
    TooManyElements {
        /// Estimated or reached count.
        estimate: usize,
        /// The limit.
        limit: usize,
    },
    /// An element folds over itself.
    #[error("element {element} of region \"{region}\" is inverted (near x₂ = {:.6e} m, x₃ = {:.6e} m)", at_m[0], at_m[1])]
    InvertedElement {
        /// Its index.
        element: usize,
        /// Its region.
        region: String,
        /// Its first corner.
        at_m: [f64; 2],
    },
    /// A line of a mesh file.
    #[error("line {line}: {problem}")]
    File {
        /// Its number, from 1.
        line: usize,
        /// What is wrong.
        problem: String,
    },
    /// The numbers failed.
    #[error("{0}")]
    Numerical(String),
}

#[cfg(test)]
mod tests;
