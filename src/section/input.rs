//! The `flapsweep section-props` input: materials, regions and the mesh size in TOML (or JSON),
//! checked with errors that name the key, and turned into the meshing regions and materials; and
//! the report the command writes, in SI units. docs/sections.md documents the format.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::geometry::{path_regions, solid_region, Layer, PathLine, Shape, Side};
use super::material::{Elasticity, Material};
use super::mesh::{Mesh, Region, MAX_ELEMENTS};
use super::{SectionError, SectionProperties, ORDER};

/// The whole input.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SectionInput {
    /// `title`: free text for the report and the plot.
    #[serde(default)]
    pub title: String,
    /// `mesh_size_m`: target element edge length, m (thin path layers use their thickness when
    /// it is smaller).
    pub mesh_size_m: f64,
    /// `[materials.NAME]`: the materials by name.
    pub materials: BTreeMap<String, MaterialInput>,
    /// `[[regions]]`: the regions, in order.
    pub regions: Vec<RegionInput>,
}

/// `[materials.NAME]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialInput {
    /// `kind`: "isotropic" or "orthotropic".
    pub kind: String,
    /// `density_kg_m3`, ≥ 0.
    pub density_kg_m3: Option<f64>,
    /// Isotropic: `youngs_modulus_pa`.
    pub youngs_modulus_pa: Option<f64>,
    /// Isotropic: `poisson_ratio`.
    pub poisson_ratio: Option<f64>,
    /// Orthotropic: `e1_pa` (fibre), `e2_pa`, `e3_pa`.
    pub e1_pa: Option<f64>,
    #[allow(missing_docs)]
    pub e2_pa: Option<f64>,
    #[allow(missing_docs)]
    pub e3_pa: Option<f64>,
    /// Orthotropic: `g12_pa`, `g13_pa`, `g23_pa`.
    pub g12_pa: Option<f64>,
    #[allow(missing_docs)]
    pub g13_pa: Option<f64>,
    #[allow(missing_docs)]
    pub g23_pa: Option<f64>,
    /// Orthotropic: `nu12`, `nu13`, `nu23`.
    pub nu12: Option<f64>,
    #[allow(missing_docs)]
    pub nu13: Option<f64>,
    #[allow(missing_docs)]
    pub nu23: Option<f64>,
}

/// `[[regions]]`: one shape; which keys it takes depends on `shape`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RegionInput {
    /// `name`, for messages and the report.
    pub name: String,
    /// `shape`: "rectangle", "ellipse", "annulus", "polygon" or "path".
    pub shape: String,
    /// Solids: `material`, a name from `[materials]`.
    pub material: Option<String>,
    /// Solids: `orientation_deg`, θ₁ of the material frame (default 0).
    pub orientation_deg: Option<f64>,
    /// Solids: `ply_angle_deg`, θ₃ (default 0).
    pub ply_angle_deg: Option<f64>,
    /// Rectangle, ellipse, annulus, arc path: `centre_m`.
    pub centre_m: Option<[f64; 2]>,
    /// Rectangle: `width_m` (along x₂ before the turn).
    pub width_m: Option<f64>,
    /// Rectangle: `height_m`.
    pub height_m: Option<f64>,
    /// Rectangle, ellipse: `rotation_deg` (default 0).
    pub rotation_deg: Option<f64>,
    /// Ellipse: `semi_axes_m`.
    pub semi_axes_m: Option<[f64; 2]>,
    /// Annulus: `inner_radius_m`.
    pub inner_radius_m: Option<f64>,
    /// Annulus: `outer_radius_m`.
    pub outer_radius_m: Option<f64>,
    /// Polygon, path: `points_m`.
    pub points_m: Option<Vec<[f64; 2]>>,
    /// Polygon: `holes_m`, each a list of points.
    pub holes_m: Option<Vec<Vec<[f64; 2]>>>,
    /// Path along straight segments: `closed` (default false).
    pub closed: Option<bool>,
    /// Path along a circle or an arc: `radius_m` with `centre_m`.
    pub radius_m: Option<f64>,
    /// Arc path: `from_deg` and `to_deg` (counter-clockwise when to > from); without them the
    /// path is the whole circle.
    pub from_deg: Option<f64>,
    #[allow(missing_docs)]
    pub to_deg: Option<f64>,
    /// Path: `side` of the layers, "left" (default), "right" or "centre".
    pub side: Option<String>,
    /// Path: `[[regions.layers]]`, from the path's line outwards.
    pub layers: Option<Vec<LayerInput>>,
}

/// `[[regions.layers]]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LayerInput {
    /// `material`.
    pub material: String,
    /// `thickness_m`.
    pub thickness_m: f64,
    /// `ply_angle_deg` (default 0).
    #[serde(default)]
    pub ply_angle_deg: f64,
}

impl SectionInput {
    /// Parses TOML, or JSON when the text starts with `{`.
    pub fn parse(text: &str) -> Result<Self, SectionError> {
        let parsed = if text.trim_start().starts_with('{') {
            serde_json::from_str(text).map_err(|e| e.to_string())
        } else {
            toml::from_str(text).map_err(|e| e.to_string())
        };
        parsed.map_err(SectionError::Input)
    }

    /// The materials (in name order, as the regions refer to them) and the regions.
    pub fn build(&self) -> Result<(Vec<Material>, Vec<Region>), SectionError> {
        if !(self.mesh_size_m.is_finite() && self.mesh_size_m > 0.0) {
            return Err(SectionError::Input(format!(
                "mesh_size_m = {} must be > 0",
                self.mesh_size_m
            )));
        }
        let names: Vec<&String> = self.materials.keys().collect();
        let materials = self
            .materials
            .iter()
            .map(|(name, m)| m.build(name))
            .collect::<Result<Vec<_>, _>>()?;
        // Refuse unusable constants before meshing.
        for m in &materials {
            m.stiffness()?;
        }
        let index = |key: &str, name: &str| -> Result<usize, SectionError> {
            names
                .iter()
                .position(|n| n.as_str() == name)
                .ok_or_else(|| {
                    SectionError::Input(format!(
                        "{key} = \"{name}\" is not in [materials] (defined: {})",
                        names
                            .iter()
                            .map(|n| n.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                })
        };
        if self.regions.is_empty() {
            return Err(SectionError::Input("[[regions]] is empty".into()));
        }
        let mut regions = Vec::new();
        for (k, r) in self.regions.iter().enumerate() {
            regions.extend(r.build(k, self.mesh_size_m, &index)?);
        }
        Ok((materials, regions))
    }
}

impl MaterialInput {
    fn build(&self, name: &str) -> Result<Material, SectionError> {
        let key = |k: &str| format!("materials.{name}.{k}");
        let bad = |problem: String| SectionError::Input(problem);
        let present = [
            ("youngs_modulus_pa", self.youngs_modulus_pa),
            ("poisson_ratio", self.poisson_ratio),
            ("e1_pa", self.e1_pa),
            ("e2_pa", self.e2_pa),
            ("e3_pa", self.e3_pa),
            ("g12_pa", self.g12_pa),
            ("g13_pa", self.g13_pa),
            ("g23_pa", self.g23_pa),
            ("nu12", self.nu12),
            ("nu13", self.nu13),
            ("nu23", self.nu23),
        ];
        let needs: &[&str] = match self.kind.as_str() {
            "isotropic" => &["youngs_modulus_pa", "poisson_ratio"],
            "orthotropic" => &[
                "e1_pa", "e2_pa", "e3_pa", "g12_pa", "g13_pa", "g23_pa", "nu12", "nu13", "nu23",
            ],
            other => {
                return Err(bad(format!(
                    "{} = \"{other}\": must be \"isotropic\" or \"orthotropic\"",
                    key("kind")
                )))
            }
        };
        for (k, v) in present {
            match (needs.contains(&k), v) {
                (true, None) => {
                    return Err(bad(format!(
                        "{} is missing: an {} material needs {}",
                        key(k),
                        self.kind,
                        needs.join(", ")
                    )))
                }
                (false, Some(_)) => {
                    return Err(bad(format!(
                        "{} does not belong to an {} material",
                        key(k),
                        self.kind
                    )))
                }
                _ => {}
            }
        }
        let density_kg_m3 = self
            .density_kg_m3
            .ok_or_else(|| bad(format!("{} is missing", key("density_kg_m3"))))?;
        let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
        let elasticity = if self.kind == "isotropic" {
            Elasticity::Isotropic {
                youngs_modulus_pa: v(self.youngs_modulus_pa),
                poisson_ratio: v(self.poisson_ratio),
            }
        } else {
            Elasticity::Orthotropic {
                moduli_pa: [v(self.e1_pa), v(self.e2_pa), v(self.e3_pa)],
                shear_moduli_pa: [v(self.g12_pa), v(self.g13_pa), v(self.g23_pa)],
                poisson_ratios: [v(self.nu12), v(self.nu13), v(self.nu23)],
            }
        };
        Ok(Material {
            name: name.to_string(),
            elasticity,
            density_kg_m3,
        })
    }
}

impl RegionInput {
    /// The keys set, by name.
    fn present(&self) -> Vec<(&'static str, bool)> {
        vec![
            ("material", self.material.is_some()),
            ("orientation_deg", self.orientation_deg.is_some()),
            ("ply_angle_deg", self.ply_angle_deg.is_some()),
            ("centre_m", self.centre_m.is_some()),
            ("width_m", self.width_m.is_some()),
            ("height_m", self.height_m.is_some()),
            ("rotation_deg", self.rotation_deg.is_some()),
            ("semi_axes_m", self.semi_axes_m.is_some()),
            ("inner_radius_m", self.inner_radius_m.is_some()),
            ("outer_radius_m", self.outer_radius_m.is_some()),
            ("points_m", self.points_m.is_some()),
            ("holes_m", self.holes_m.is_some()),
            ("closed", self.closed.is_some()),
            ("radius_m", self.radius_m.is_some()),
            ("from_deg", self.from_deg.is_some()),
            ("to_deg", self.to_deg.is_some()),
            ("side", self.side.is_some()),
            ("layers", self.layers.is_some()),
        ]
    }

    fn build(
        &self,
        k: usize,
        mesh_size_m: f64,
        material: &impl Fn(&str, &str) -> Result<usize, SectionError>,
    ) -> Result<Vec<Region>, SectionError> {
        let here = format!("regions[{k}] (\"{}\")", self.name);
        let bad = |problem: &str| SectionError::Input(format!("{here}: {problem}"));
        self.check_keys(&here)?;
        if self.name.trim().is_empty() {
            return Err(bad("`name` is empty"));
        }
        if self.shape == "path" {
            return self.build_path(&here, mesh_size_m, material);
        }
        if self
            .centre_m
            .is_some_and(|c| c.iter().any(|v| !v.is_finite()))
        {
            return Err(bad("centre_m must be finite"));
        }
        let m = material(
            &format!("{here}.material"),
            self.material.as_deref().unwrap_or(""),
        )?;
        let deg = |v: Option<f64>| v.unwrap_or(0.0).to_radians();
        let angles = (deg(self.orientation_deg), deg(self.ply_angle_deg));
        let region = solid_region(&self.name, &self.solid_shape(), m, angles, mesh_size_m)?;
        Ok(vec![region])
    }

    /// Refuses an unknown shape, a key its shape does not take and a key it needs that is
    /// missing.
    fn check_keys(&self, here: &str) -> Result<(), SectionError> {
        let bad = |problem: String| SectionError::Input(format!("{here}: {problem}"));
        let solid = ["material", "orientation_deg", "ply_angle_deg"];
        let (required, optional): (&[&str], &[&str]) = match self.shape.as_str() {
            "rectangle" => (&["centre_m", "width_m", "height_m"], &["rotation_deg"]),
            "ellipse" => (&["centre_m", "semi_axes_m"], &["rotation_deg"]),
            "annulus" => (&["centre_m", "inner_radius_m", "outer_radius_m"], &[]),
            "polygon" => (&["points_m"], &["holes_m"]),
            "path" => (
                &["layers"],
                &[
                    "points_m", "closed", "centre_m", "radius_m", "from_deg", "to_deg", "side",
                ],
            ),
            other => {
                return Err(bad(format!(
                    "shape = \"{other}\": must be rectangle, ellipse, annulus, polygon or path"
                )))
            }
        };
        let is_path = self.shape == "path";
        for (key, set) in self.present() {
            let allowed = required.contains(&key)
                || optional.contains(&key)
                || (!is_path && solid.contains(&key));
            if set && !allowed {
                return Err(bad(format!(
                    "key `{key}` does not belong to a {}",
                    self.shape
                )));
            }
            if !set && (required.contains(&key) || (!is_path && key == "material")) {
                return Err(bad(format!("a {} needs `{key}`", self.shape)));
            }
        }
        Ok(())
    }

    /// The solid shape of a region whose keys were checked (a missing value, which the check
    /// has refused, would be NaN and refused again by the shape's own checks).
    fn solid_shape(&self) -> Shape {
        let nan = f64::NAN;
        let deg = |v: Option<f64>| v.unwrap_or(0.0).to_radians();
        let centre = self.centre_m.unwrap_or([nan, nan]);
        match self.shape.as_str() {
            "rectangle" => Shape::Rectangle {
                centre,
                width: self.width_m.unwrap_or(nan),
                height: self.height_m.unwrap_or(nan),
                rotation_rad: deg(self.rotation_deg),
            },
            "ellipse" => Shape::Ellipse {
                centre,
                semi_axes: self.semi_axes_m.unwrap_or([nan, nan]),
                rotation_rad: deg(self.rotation_deg),
            },
            "annulus" => Shape::Annulus {
                centre,
                inner_radius: self.inner_radius_m.unwrap_or(nan),
                outer_radius: self.outer_radius_m.unwrap_or(nan),
            },
            _ => Shape::Polygon {
                points: self.points_m.clone().unwrap_or_default(),
                holes: self.holes_m.clone().unwrap_or_default(),
            },
        }
    }

    fn build_path(
        &self,
        here: &str,
        mesh_size_m: f64,
        material: &impl Fn(&str, &str) -> Result<usize, SectionError>,
    ) -> Result<Vec<Region>, SectionError> {
        let bad = |problem: &str| SectionError::Input(format!("{here}: {problem}"));
        let line = match (&self.points_m, self.radius_m, self.from_deg, self.to_deg) {
            (Some(points), None, None, None) if self.centre_m.is_none() => PathLine::Points {
                points: points.clone(),
                closed: self.closed.unwrap_or(false),
            },
            (None, Some(radius), None, None) if self.closed.is_none() => PathLine::Circle {
                centre: self
                    .centre_m
                    .ok_or_else(|| bad("a circular path needs `centre_m`"))?,
                radius,
            },
            (None, Some(radius), Some(from), Some(to)) if self.closed.is_none() => PathLine::Arc {
                centre: self
                    .centre_m
                    .ok_or_else(|| bad("an arc path needs `centre_m`"))?,
                radius,
                from_rad: from.to_radians(),
                to_rad: to.to_radians(),
            },
            _ => {
                return Err(bad(
                    "a path takes either `points_m` (and `closed`), or `centre_m` and `radius_m` \
                     (a circle), or those with `from_deg` and `to_deg` (an arc)",
                ))
            }
        };
        let side = match self.side.as_deref().unwrap_or("left") {
            "left" => Side::Left,
            "right" => Side::Right,
            "centre" => Side::Centre,
            other => {
                return Err(bad(&format!(
                    "side = \"{other}\": must be \"left\", \"right\" or \"centre\""
                )))
            }
        };
        let layers = self
            .layers
            .iter()
            .flatten()
            .enumerate()
            .map(|(j, l)| {
                Ok(Layer {
                    material: material(&format!("{here}.layers[{j}].material"), &l.material)?,
                    thickness_m: l.thickness_m,
                    ply_angle_rad: l.ply_angle_deg.to_radians(),
                })
            })
            .collect::<Result<Vec<_>, SectionError>>()?;
        path_regions(&self.name, &line, side, &layers, mesh_size_m)
    }
}

/// The report of `flapsweep section-props`, SI units.
#[derive(Debug, Clone, Serialize)]
pub struct SectionReport {
    /// The input's title.
    pub title: String,
    /// The order of the rows and columns of `stiffness` and `compliance`.
    pub order: [&'static str; 6],
    /// Timoshenko stiffness (N, N·m, N·m²), rows by row.
    pub stiffness: [[f64; 6]; 6],
    /// Its inverse.
    pub compliance: [[f64; 6]; 6],
    /// Mass per length (translations, then rotations; kg/m, kg, kg·m).
    pub mass: [[f64; 6]; 6],
    /// Euler–Bernoulli stiffness in the order extension, torsion, bending_2, bending_3.
    pub euler_bernoulli_stiffness: [[f64; 4]; 4],
    /// Tension centre (x₂, x₃), m.
    pub tension_centre_m: [f64; 2],
    /// Shear centre, m.
    pub shear_centre_m: [f64; 2],
    /// Mass centre, m.
    pub mass_centre_m: [f64; 2],
    /// Turn from x₂ to the principal axis of the larger bending stiffness, degrees.
    pub principal_axis_deg: f64,
    /// Principal bending stiffnesses about the tension centre (larger first), N·m².
    pub principal_bending_stiffness_n_m2: [f64; 2],
    /// Mass per length, kg/m.
    pub mass_per_length_kg_m: f64,
    /// The mesh.
    pub mesh: MeshStatistics,
}

/// What the mesh was.
#[derive(Debug, Clone, Serialize)]
pub struct MeshStatistics {
    /// Element kind.
    pub element: &'static str,
    /// Node count.
    pub nodes: usize,
    /// Element count.
    pub elements: usize,
    /// The element limit.
    pub element_limit: usize,
    /// The requested mesh size, m; none for a mesh read from a file.
    pub mesh_size_m: Option<f64>,
    /// The smallest corner angle, degrees.
    pub min_angle_deg: f64,
    /// Area, m².
    pub area_m2: f64,
    /// Per region: name, elements, area (m²).
    pub regions: Vec<(String, usize, f64)>,
}

fn rows<const N: usize>(m: impl Fn(usize, usize) -> f64) -> [[f64; N]; N] {
    std::array::from_fn(|i| std::array::from_fn(|j| m(i, j)))
}

impl SectionReport {
    /// The report of properties `p` on mesh `mesh`, titled `title`, meshed at `mesh_size_m`
    /// (none for a mesh read from a file).
    pub fn of(title: &str, mesh_size_m: Option<f64>, mesh: &Mesh, p: &SectionProperties) -> Self {
        let areas = element_areas(mesh);
        let regions = mesh
            .region_names
            .iter()
            .enumerate()
            .map(|(r, name)| {
                let (count, area) = mesh
                    .elements
                    .iter()
                    .zip(&areas)
                    .filter(|(e, _)| e.region == r)
                    .fold((0, 0.0), |(c, a), (_, x)| (c + 1, a + x));
                (name.clone(), count, area)
            })
            .collect();
        Self {
            title: title.to_string(),
            order: ORDER,
            stiffness: rows(|i, j| p.stiffness[(i, j)]),
            compliance: rows(|i, j| p.compliance[(i, j)]),
            mass: rows(|i, j| p.mass[(i, j)]),
            euler_bernoulli_stiffness: rows(|i, j| p.euler_bernoulli_stiffness[(i, j)]),
            tension_centre_m: p.tension_centre_m,
            shear_centre_m: p.shear_centre_m,
            mass_centre_m: p.mass_centre_m,
            principal_axis_deg: p.principal_axis_rad.to_degrees(),
            principal_bending_stiffness_n_m2: p.principal_bending_stiffness_n_m2,
            mass_per_length_kg_m: p.mass[(0, 0)],
            mesh: MeshStatistics {
                element: "6-node triangle",
                nodes: mesh.nodes.len(),
                elements: mesh.elements.len(),
                element_limit: MAX_ELEMENTS,
                mesh_size_m,
                min_angle_deg: mesh.min_angle_deg(),
                area_m2: areas.iter().sum(),
                regions,
            },
        }
    }
}

/// Each element's area: its corner triangle's and, for each edge whose midside node is off the
/// chord, the parabolic segment between them (two thirds of chord times offset).
fn element_areas(mesh: &Mesh) -> Vec<f64> {
    let cross = |u: [f64; 2], v: [f64; 2]| u[0] * v[1] - u[1] * v[0];
    mesh.elements
        .iter()
        .map(|e| {
            let p = e.nodes.map(|k| mesh.nodes[k]);
            let sub = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
            let mut area = 0.5 * cross(sub(p[1], p[0]), sub(p[2], p[0]));
            for k in 0..3 {
                let (a, b, m) = (p[k], p[(k + 1) % 3], p[3 + k]);
                let chord_mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
                area -= 2.0 / 3.0 * cross(sub(b, a), sub(m, chord_mid));
            }
            area
        })
        .collect()
}
