//! Section meshes read from files and written to them: the mesh part of a VABS input file
//! (nodes, elements, layups, materials; VABS 3 and 4's "new" format, `format_flag = 1`) and
//! flapsweep's own line-based mesh format (docs/sections.md, "Meshes from files"). Pure: text
//! in, mesh and materials out, or text out.
//!
//! Both accept 3-, 4-, 6-, 8- and 9-node elements and turn them into the 6-node triangles of the
//! analysis: a missing midside node is put at the middle of its straight edge (shared by the
//! elements on that edge), and a quadrilateral is split along its shorter diagonal, whose midside
//! node is the quadrilateral's centre (its own in a 9-node element, the serendipity centre
//! −¼Σcorners + ½Σmidsides in an 8-node one). Every refusal names the line.

use std::collections::HashMap;
use std::fmt::Write as _;

use super::material::{Elasticity, Material};
use super::mesh::{Element, Mesh, MAX_ELEMENTS};
use super::SectionError;

/// The non-blank lines of `text` with their numbers (from 1), comments cut: VABS's `!` and
/// flapsweep's `#`.
fn records(text: &str) -> impl Iterator<Item = (usize, Vec<&str>)> {
    text.lines().enumerate().filter_map(|(k, line)| {
        let line = line.split(['!', '#']).next().unwrap_or("");
        let fields: Vec<&str> = line.split_whitespace().collect();
        (!fields.is_empty()).then_some((k + 1, fields))
    })
}

fn at(line: usize, problem: impl Into<String>) -> SectionError {
    SectionError::File {
        line,
        problem: problem.into(),
    }
}

/// Reads records one by one, naming the line of each problem and the end of the file.
struct Reader<'a, I: Iterator<Item = (usize, Vec<&'a str>)>> {
    records: I,
    last_line: usize,
}

impl<'a, I: Iterator<Item = (usize, Vec<&'a str>)>> Reader<'a, I> {
    /// The next record, with at least `fields` fields, saying `what` it should be.
    fn next(&mut self, fields: usize, what: &str) -> Result<(usize, Vec<&'a str>), SectionError> {
        let (line, record) = self.records.next().ok_or_else(|| {
            at(
                self.last_line + 1,
                format!("the file ends where {what} should be"),
            )
        })?;
        self.last_line = line;
        if record.len() < fields {
            return Err(at(
                line,
                format!("{what} needs {fields} numbers, found {}", record.len()),
            ));
        }
        Ok((line, record))
    }
}

fn number(line: usize, field: &str, what: &str) -> Result<f64, SectionError> {
    field
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| at(line, format!("{what} \"{field}\" is not a finite number")))
}

fn integer(line: usize, field: &str, what: &str) -> Result<i64, SectionError> {
    field
        .parse::<i64>()
        .map_err(|_| at(line, format!("{what} \"{field}\" is not an integer")))
}

fn count(line: usize, field: &str, what: &str, limit: usize) -> Result<usize, SectionError> {
    let n = integer(line, field, what)?;
    usize::try_from(n)
        .ok()
        .filter(|n| *n <= limit)
        .ok_or_else(|| at(line, format!("{what} {n} is not between 0 and {limit}")))
}

/// An element as the file gives it: its line, node ids (corners counterclockwise, then the
/// midside nodes in edge order, then a centre), material index, θ₁ and θ₃ in radians, region.
struct FileElement {
    line: usize,
    nodes: Vec<i64>,
    material: usize,
    orientation_rad: f64,
    ply_angle_rad: f64,
    region: usize,
}

/// Turns file nodes and elements into the analysis's mesh of 6-node triangles.
fn assemble(
    nodes: &[(usize, i64, [f64; 2])],
    elements: &[FileElement],
    region_names: Vec<String>,
) -> Result<Mesh, SectionError> {
    let mut index = HashMap::with_capacity(nodes.len());
    for (k, &(line, id, _)) in nodes.iter().enumerate() {
        if index.insert(id, k).is_some() {
            return Err(at(line, format!("node {id} is defined twice")));
        }
    }
    let mut mesh = Mesh {
        nodes: nodes.iter().map(|n| n.2).collect(),
        elements: Vec::with_capacity(elements.len()),
        region_names,
    };
    let mut used = vec![false; nodes.len()];
    let mut midsides: HashMap<(usize, usize), usize> = HashMap::new();
    for e in elements {
        let ids: Vec<usize> = e
            .nodes
            .iter()
            .map(|id| {
                index
                    .get(id)
                    .copied()
                    .ok_or_else(|| at(e.line, format!("node {id} is not defined")))
            })
            .collect::<Result<_, _>>()?;
        for &k in &ids {
            used[k] = true;
        }
        for tri in triangles(&mut mesh.nodes, &mut midsides, &ids, e.line)? {
            let corner = |k: usize| mesh.nodes[tri[k]];
            let (a, b, c) = (corner(0), corner(1), corner(2));
            let area2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            if area2.is_nan() || area2 <= 0.0 {
                return Err(at(
                    e.line,
                    "the element is inverted or flat: its corners must run counterclockwise",
                ));
            }
            mesh.elements.push(Element {
                nodes: tri,
                region: e.region,
                material: e.material,
                orientation_rad: e.orientation_rad,
                ply_angle_rad: e.ply_angle_rad,
            });
        }
        if mesh.elements.len() > MAX_ELEMENTS {
            return Err(SectionError::TooManyElements {
                estimate: mesh.elements.len(),
                limit: MAX_ELEMENTS,
            });
        }
    }
    if let Some(k) = used.iter().position(|u| !u) {
        return Err(at(
            nodes[k].0,
            format!("node {} belongs to no element", nodes[k].1),
        ));
    }
    Ok(mesh)
}

/// The 6-node triangles of one element given by `ids` (3, 4, 6, 8 or 9 nodes), adding the
/// midside and centre nodes it lacks to `nodes`.
fn triangles(
    nodes: &mut Vec<[f64; 2]>,
    midsides: &mut HashMap<(usize, usize), usize>,
    ids: &[usize],
    line: usize,
) -> Result<Vec<[usize; 6]>, SectionError> {
    let mut midside = |nodes: &mut Vec<[f64; 2]>, a: usize, b: usize, given: Option<usize>| {
        let key = (a.min(b), a.max(b));
        if let Some(k) = given {
            midsides.entry(key).or_insert(k);
            return k;
        }
        *midsides.entry(key).or_insert_with(|| {
            let (p, q) = (nodes[a], nodes[b]);
            nodes.push([0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]);
            nodes.len() - 1
        })
    };
    let corners = match ids.len() {
        3 | 6 => 3,
        4 | 8 | 9 => 4,
        n => {
            return Err(at(
                line,
                format!("an element has 3, 4, 6, 8 or 9 nodes, not {n}"),
            ))
        }
    };
    let c = &ids[..corners];
    let edge = |k: usize| (ids.len() > corners).then(|| ids[corners + k]);
    let mids: Vec<usize> = (0..corners)
        .map(|k| midside(nodes, c[k], c[(k + 1) % corners], edge(k)))
        .collect();
    if corners == 3 {
        return Ok(vec![[c[0], c[1], c[2], mids[0], mids[1], mids[2]]]);
    }
    let centre = if ids.len() == 9 {
        ids[8]
    } else {
        let sum =
            |list: &[usize], axis: usize| -> f64 { list.iter().map(|&k| nodes[k][axis]).sum() };
        // With straight edges the serendipity centre is the bilinear one.
        let x = [0, 1].map(|axis| {
            if ids.len() == 8 {
                -0.25 * sum(c, axis) + 0.5 * sum(&mids, axis)
            } else {
                0.25 * sum(c, axis)
            }
        });
        nodes.push(x);
        nodes.len() - 1
    };
    let length2 = |a: usize, b: usize| {
        let (p, q) = (nodes[a], nodes[b]);
        (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)
    };
    // Split along the shorter diagonal, from corner s to s + 2.
    let s = if length2(c[0], c[2]) <= length2(c[1], c[3]) {
        0
    } else {
        1
    };
    let k = |i: usize| (s + i) % 4;
    Ok(vec![
        [c[k(0)], c[k(1)], c[k(2)], mids[k(0)], mids[k(1)], centre],
        [c[k(0)], c[k(2)], c[k(3)], centre, mids[k(2)], mids[k(3)]],
    ])
}

/// A section read from a file: its mesh and the materials its elements index.
#[derive(Debug, Clone, PartialEq)]
pub struct FileSection {
    /// The mesh of 6-node triangles.
    pub mesh: Mesh,
    /// The materials.
    pub materials: Vec<Material>,
}

/// Reads the mesh part of a VABS input file in the new format (`format_flag = 1`): the header
/// flags, nodes, elements, their layer and θ₁, the layers (material and θ₃) and the materials.
/// Curved or oblique sections, thermal analysis, the old format, θ₁ computed by VABS (540) and
/// general anisotropic materials are refused by line. The numbers are taken as they are: a file
/// in consistent units gives the properties in the same units.
pub fn read_vabs(text: &str) -> Result<FileSection, SectionError> {
    let mut r = Reader {
        records: records(text),
        last_line: 0,
    };
    let (line, f) = r.next(2, "format_flag and nlayer")?;
    if integer(line, f[0], "format_flag")? != 1 {
        return Err(at(
            line,
            "only the new format (format_flag = 1) is read; the old one has no layer table",
        ));
    }
    let layers = count(line, f[1], "nlayer", MAX_ELEMENTS)?;
    let (line, f) = r.next(
        3,
        "Timoshenko_flag, recover or damping flag and thermal_flag",
    )?;
    if integer(line, f[2], "thermal_flag")? != 0 {
        return Err(at(
            line,
            "a thermal analysis (thermal_flag ≠ 0) is not read",
        ));
    }
    let (line, f) = r.next(4, "curve_flag, oblique_flag, trapeze_flag and Vlasov_flag")?;
    for (k, name) in ["curve_flag", "oblique_flag"].iter().enumerate() {
        if integer(line, f[k], name)? != 0 {
            return Err(at(
                line,
                format!("{name} ≠ 0: only straight sections normal to the beam are analysed"),
            ));
        }
    }
    let (line, f) = r.next(3, "nnode, nelem and nmate")?;
    let node_count = count(line, f[0], "nnode", 9 * MAX_ELEMENTS)?;
    let element_count = count(line, f[1], "nelem", MAX_ELEMENTS)?;
    let material_count = count(line, f[2], "nmate", MAX_ELEMENTS)?;
    let mut nodes = Vec::with_capacity(node_count);
    for _ in 0..node_count {
        let (line, f) = r.next(3, "a node: its number, x₂ and x₃")?;
        let id = integer(line, f[0], "node number")?;
        nodes.push((
            line,
            id,
            [number(line, f[1], "x₂")?, number(line, f[2], "x₃")?],
        ));
    }
    let mut connectivity = HashMap::with_capacity(element_count);
    let mut order = Vec::with_capacity(element_count);
    for _ in 0..element_count {
        let (line, f) = r.next(10, "an element: its number and nine node numbers")?;
        let id = integer(line, f[0], "element number")?;
        let used = vabs_element_nodes(line, &f[1..10])?;
        if connectivity.insert(id, (line, used)).is_some() {
            return Err(at(line, format!("element {id} is defined twice")));
        }
        order.push(id);
    }
    let mut layup = HashMap::with_capacity(element_count);
    for _ in 0..element_count {
        let (line, f) = r.next(
            3,
            "an element's layer and θ₁: element, layer, θ₁ in degrees",
        )?;
        let id = integer(line, f[0], "element number")?;
        let layer = integer(line, f[1], "layer number")?;
        let theta1 = number(line, f[2], "θ₁")?;
        if theta1 >= 360.0 {
            return Err(at(
                line,
                format!("θ₁ = {theta1}: θ₁ computed by VABS from the element (540) is not read"),
            ));
        }
        if !connectivity.contains_key(&id) {
            return Err(at(line, format!("element {id} is not defined")));
        }
        if layup
            .insert(id, (line, layer, theta1.to_radians()))
            .is_some()
        {
            return Err(at(line, format!("element {id} has two layers")));
        }
    }
    let mut layer_table = HashMap::with_capacity(layers);
    for _ in 0..layers {
        let (line, f) = r.next(3, "a layer: its number, material and θ₃ in degrees")?;
        let id = integer(line, f[0], "layer number")?;
        let material = integer(line, f[1], "material number")?;
        let theta3 = number(line, f[2], "θ₃")?.to_radians();
        if layer_table.insert(id, (line, material, theta3)).is_some() {
            return Err(at(line, format!("layer {id} is defined twice")));
        }
    }
    let (material_ids, materials) = vabs_materials(&mut r, material_count)?;
    let mut layer_ids: Vec<i64> = layer_table.keys().copied().collect();
    layer_ids.sort_unstable();
    let region_of: HashMap<i64, usize> = layer_ids
        .iter()
        .enumerate()
        .map(|(k, id)| (*id, k))
        .collect();
    let mut elements = Vec::with_capacity(element_count);
    for id in order {
        let (line, ids) = &connectivity[&id];
        let &(layup_line, layer, theta1) = layup
            .get(&id)
            .ok_or_else(|| at(*line, format!("element {id} has no layer and θ₁ line")))?;
        let &(layer_line, material, theta3) = layer_table
            .get(&layer)
            .ok_or_else(|| at(layup_line, format!("layer {layer} is not defined")))?;
        let material = material_ids
            .get(&material)
            .copied()
            .ok_or_else(|| at(layer_line, format!("material {material} is not defined")))?;
        elements.push(FileElement {
            line: *line,
            nodes: ids.clone(),
            material,
            orientation_rad: theta1,
            ply_angle_rad: theta3,
            region: region_of[&layer],
        });
    }
    let names = layer_ids.iter().map(|id| format!("layer {id}")).collect();
    Ok(FileSection {
        mesh: assemble(&nodes, &elements, names)?,
        materials,
    })
}

/// The nodes a VABS element line uses, from its nine node columns: corners, the midside nodes
/// and a quadrilateral's centre, in that order. Triangles leave the fourth column 0, and unused
/// midside and centre columns are 0; an element with some midside nodes but not all is refused.
fn vabs_element_nodes(line: usize, columns: &[&str]) -> Result<Vec<i64>, SectionError> {
    let ids: Vec<i64> = columns
        .iter()
        .map(|v| integer(line, v, "node number"))
        .collect::<Result<_, _>>()?;
    let all =
        |range: std::ops::Range<usize>, set: bool| ids[range].iter().all(|&k| (k != 0) == set);
    let triangle = ids[3] == 0;
    let (corners, midsides) = if triangle { (3, 4..7) } else { (4, 4..8) };
    let centre = ids[8] != 0;
    let consistent = if triangle {
        all(7..9, false) && (all(midsides.clone(), true) || all(midsides.clone(), false))
    } else {
        all(midsides.clone(), true) || (all(midsides.clone(), false) && !centre)
    };
    if !consistent {
        return Err(at(
            line,
            "an element takes all its midside nodes or none: a triangle 3 or 6 nodes, \
             a quadrilateral 4, 8 or 9",
        ));
    }
    let mut used: Vec<i64> = ids[..corners].to_vec();
    used.extend(ids[midsides].iter().copied().filter(|&k| k != 0));
    if centre && !triangle {
        used.push(ids[8]);
    }
    Ok(used)
}

/// VABS's material blocks: `mat_id orth`, the constants (one line isotropic, three orthotropic)
/// and the density.
fn vabs_materials<'a, I: Iterator<Item = (usize, Vec<&'a str>)>>(
    r: &mut Reader<'a, I>,
    material_count: usize,
) -> Result<(HashMap<i64, usize>, Vec<Material>), SectionError> {
    let mut ids = HashMap::with_capacity(material_count);
    let mut materials = Vec::with_capacity(material_count);
    for _ in 0..material_count {
        let (line, f) = r.next(2, "a material: its number and orth (0 or 1)")?;
        let id = integer(line, f[0], "material number")?;
        let name = format!("material {id}");
        let elasticity = match integer(line, f[1], "orth")? {
            0 => {
                let (l, f) = r.next(2, "E and ν")?;
                Elasticity::Isotropic {
                    youngs_modulus_pa: number(l, f[0], "E")?,
                    poisson_ratio: number(l, f[1], "ν")?,
                }
            }
            1 => {
                let mut rows = [[0.0; 3]; 3];
                for (row, what) in rows
                    .iter_mut()
                    .zip(["E₁ E₂ E₃", "G₁₂ G₁₃ G₂₃", "ν₁₂ ν₁₃ ν₂₃"])
                {
                    let (l, f) = r.next(3, what)?;
                    for (v, field) in row.iter_mut().zip(&f) {
                        *v = number(l, field, what)?;
                    }
                }
                Elasticity::Orthotropic {
                    moduli_pa: rows[0],
                    shear_moduli_pa: rows[1],
                    poisson_ratios: rows[2],
                }
            }
            other => {
                return Err(at(
                    line,
                    format!(
                        "orth = {other}: only isotropic (0) and orthotropic (1) materials are read"
                    ),
                ))
            }
        };
        let (l, f) = r.next(1, "the density")?;
        let density_kg_m3 = number(l, f[0], "density")?;
        if ids.insert(id, materials.len()).is_some() {
            return Err(at(line, format!("material {id} is defined twice")));
        }
        let material = Material {
            name,
            elasticity,
            density_kg_m3,
        };
        // Checked here so that the message can name the line.
        material.stiffness().map_err(|e| at(line, e.to_string()))?;
        materials.push(material);
    }
    Ok((ids, materials))
}

/// A `material NAME KIND constants… ρ` record of the mesh format, checked stable.
fn mesh_material(line: usize, f: &[&str]) -> Result<Material, SectionError> {
    let numbers: Vec<f64> = f[3..]
        .iter()
        .map(|v| number(line, v, "a material constant"))
        .collect::<Result<_, _>>()?;
    let (elasticity, density) = match (f[2], numbers.as_slice()) {
        ("isotropic", [e, nu, rho]) => (
            Elasticity::Isotropic {
                youngs_modulus_pa: *e,
                poisson_ratio: *nu,
            },
            *rho,
        ),
        ("orthotropic", [e1, e2, e3, g12, g13, g23, n12, n13, n23, rho]) => (
            Elasticity::Orthotropic {
                moduli_pa: [*e1, *e2, *e3],
                shear_moduli_pa: [*g12, *g13, *g23],
                poisson_ratios: [*n12, *n13, *n23],
            },
            *rho,
        ),
        ("isotropic", _) => return Err(at(line, "an isotropic material needs E, ν and ρ")),
        ("orthotropic", _) => {
            return Err(at(
                line,
                "an orthotropic material needs E₁ E₂ E₃ G₁₂ G₁₃ G₂₃ ν₁₂ ν₁₃ ν₂₃ and ρ",
            ))
        }
        (kind, _) => {
            return Err(at(
                line,
                format!("material kind \"{kind}\" is not isotropic or orthotropic"),
            ))
        }
    };
    let material = Material {
        name: f[1].to_string(),
        elasticity,
        density_kg_m3: density,
    };
    material.stiffness().map_err(|e| at(line, e.to_string()))?;
    Ok(material)
}

/// Reads flapsweep's own mesh format: one record per line, in any order,
///
/// ```text
/// material NAME isotropic E ν ρ
/// material NAME orthotropic E₁ E₂ E₃ G₁₂ G₁₃ G₂₃ ν₁₂ ν₁₃ ν₂₃ ρ
/// node ID x₂ x₃
/// element ID MATERIAL θ₁_deg θ₃_deg NODE…      (3, 4, 6, 8 or 9 node ids)
/// ```
///
/// SI units (m, Pa, kg/m³); `#` starts a comment.
pub fn read_mesh(text: &str) -> Result<FileSection, SectionError> {
    let mut material_ids: HashMap<&str, usize> = HashMap::new();
    let mut materials = Vec::new();
    let mut nodes = Vec::new();
    let mut raw_elements = Vec::new();
    for (line, f) in records(text) {
        let need = |n: usize, what: &str| {
            if f.len() < n {
                Err(at(
                    line,
                    format!("{what} needs {n} fields, found {}", f.len()),
                ))
            } else {
                Ok(())
            }
        };
        match f[0] {
            "material" => {
                need(3, "a material")?;
                let material = mesh_material(line, &f)?;
                if material_ids.insert(f[1], materials.len()).is_some() {
                    return Err(at(line, format!("material \"{}\" is defined twice", f[1])));
                }
                materials.push(material);
            }
            "node" => {
                need(4, "a node")?;
                if f.len() > 4 {
                    return Err(at(line, "a node has an id, x₂ and x₃ only"));
                }
                if nodes.len() >= 9 * MAX_ELEMENTS {
                    return Err(at(
                        line,
                        format!(
                            "more than {} nodes, nine per element of the limit",
                            9 * MAX_ELEMENTS
                        ),
                    ));
                }
                let id = integer(line, f[1], "node id")?;
                nodes.push((
                    line,
                    id,
                    [number(line, f[2], "x₂")?, number(line, f[3], "x₃")?],
                ));
            }
            "element" => {
                need(8, "an element (id, material, θ₁, θ₃ and at least 3 nodes)")?;
                if raw_elements.len() >= MAX_ELEMENTS {
                    return Err(SectionError::TooManyElements {
                        estimate: raw_elements.len() + 1,
                        limit: MAX_ELEMENTS,
                    });
                }
                let ids: Vec<i64> = f[5..]
                    .iter()
                    .map(|v| integer(line, v, "node id"))
                    .collect::<Result<_, _>>()?;
                let angles = (
                    number(line, f[3], "θ₁")?.to_radians(),
                    number(line, f[4], "θ₃")?.to_radians(),
                );
                raw_elements.push((line, f[2], angles, ids));
            }
            other => {
                return Err(at(
                    line,
                    format!("\"{other}\" is not a record: material, node or element"),
                ))
            }
        }
    }
    let mut elements = Vec::with_capacity(raw_elements.len());
    for (line, material, (theta1, theta3), ids) in raw_elements {
        let material = *material_ids
            .get(material)
            .ok_or_else(|| at(line, format!("material \"{material}\" is not defined")))?;
        elements.push(FileElement {
            line,
            nodes: ids,
            material,
            orientation_rad: theta1,
            ply_angle_rad: theta3,
            region: material,
        });
    }
    if elements.is_empty() {
        return Err(SectionError::Input("the file has no elements".into()));
    }
    let names = materials.iter().map(|m| m.name.clone()).collect();
    Ok(FileSection {
        mesh: assemble(&nodes, &elements, names)?,
        materials,
    })
}

/// The mesh and materials as a VABS input file (new format, Timoshenko model): one layer per
/// distinct (material, θ₃), node and element numbers from 1. VABS can then analyse the very mesh
/// flapsweep did.
pub fn write_vabs(mesh: &Mesh, materials: &[Material]) -> String {
    let mut layers: Vec<(usize, u64)> = Vec::new();
    let layer_of: Vec<usize> = mesh
        .elements
        .iter()
        .map(|e| {
            let key = (e.material, e.ply_angle_rad.to_bits());
            layers.iter().position(|l| *l == key).unwrap_or_else(|| {
                layers.push(key);
                layers.len() - 1
            })
        })
        .collect();
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = writeln!(out, "1 {}\n1 0 0\n0 0 0 0", layers.len());
    let _ = writeln!(
        out,
        "{} {} {}\n",
        mesh.nodes.len(),
        mesh.elements.len(),
        materials.len()
    );
    for (k, x) in mesh.nodes.iter().enumerate() {
        let _ = writeln!(out, "{} {:.17e} {:.17e}", k + 1, x[0], x[1]);
    }
    out.push('\n');
    for (k, e) in mesh.elements.iter().enumerate() {
        let n = e.nodes.map(|i| i + 1);
        let _ = writeln!(
            out,
            "{} {} {} {} 0 {} {} {} 0 0",
            k + 1,
            n[0],
            n[1],
            n[2],
            n[3],
            n[4],
            n[5]
        );
    }
    out.push('\n');
    for (k, e) in mesh.elements.iter().enumerate() {
        let _ = writeln!(
            out,
            "{} {} {:.17e}",
            k + 1,
            layer_of[k] + 1,
            e.orientation_rad.to_degrees()
        );
    }
    out.push('\n');
    for (k, (material, angle_bits)) in layers.iter().enumerate() {
        let theta3 = f64::from_bits(*angle_bits).to_degrees();
        let _ = writeln!(out, "{} {} {:.17e}", k + 1, material + 1, theta3);
    }
    out.push('\n');
    for (k, m) in materials.iter().enumerate() {
        match m.elasticity {
            Elasticity::Isotropic {
                youngs_modulus_pa,
                poisson_ratio,
            } => {
                let _ = writeln!(out, "{} 0\n{youngs_modulus_pa:e} {poisson_ratio:e}", k + 1);
            }
            Elasticity::Orthotropic {
                moduli_pa: [e1, e2, e3],
                shear_moduli_pa: [g12, g13, g23],
                poisson_ratios: [n12, n13, n23],
            } => {
                let _ = writeln!(
                    out,
                    "{} 1\n{e1:e} {e2:e} {e3:e}\n{g12:e} {g13:e} {g23:e}\n{n12:e} {n13:e} {n23:e}",
                    k + 1
                );
            }
        }
        let _ = writeln!(out, "{:e}\n", m.density_kg_m3);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLATE_VABS: &str = include_str!("../../configs/cross-sections/plate.vabs");
    const PLATE_MESH: &str = include_str!("../../configs/cross-sections/plate.fsmesh");

    /// The line and the words of the error `read` gives for `text`.
    fn refusal(read: fn(&str) -> Result<FileSection, SectionError>, text: &str) -> (usize, String) {
        match read(text) {
            Err(SectionError::File { line, problem }) => (line, problem),
            other => panic!("not refused by line: {other:?}"),
        }
    }

    #[test]
    fn the_plates_read_into_the_same_mesh_size() {
        let vabs = read_vabs(PLATE_VABS).unwrap();
        let own = read_mesh(PLATE_MESH).unwrap();
        // The quadrilateral splits in two; the triangles stay one each.
        assert_eq!(vabs.mesh.elements.len(), 4);
        assert_eq!(own.mesh.elements.len(), 4);
        // 13 file nodes and the midsides of the 3-node triangle's two free edges.
        assert_eq!(vabs.mesh.nodes.len(), 15);
        assert_eq!(own.mesh.nodes.len(), 15);
    }

    /// Each malformed VABS file is refused at the line that is wrong, with words saying what.
    #[test]
    fn malformed_vabs_files_are_refused_by_line() {
        let cases: [(&str, &str, usize, &str); 12] = [
            ("1 1                 !", "0 1 !", 5, "new format"),
            ("0 0 0 0  ", "1 0 0 0  ", 7, "curve_flag"),
            ("1 0 0   ", "1 0 1   ", 6, "thermal"),
            ("13  1.5  0.5", "13  1.5  x", 22, "x₃"),
            ("3  10 11 3 0", "3  10 11 14 0", 26, "node 14"),
            (
                "2  2 10 3 0  12 13 6 0 0",
                "2  2 3 10 0  6 13 12 0 0",
                25,
                "counterclockwise",
            ),
            ("12  1.5  0.0", "11  1.5  0.0", 21, "twice"),
            ("3  1  0.0\n", "3  2  0.0\n", 30, "layer 2"),
            ("2  1  0.0", "2  1  540", 29, "540"),
            ("12 13 6 0 0", "12 0 6 0 0", 25, "all its midside nodes"),
            ("70e9 0.33", "70e9 0.7", 34, "material 1"),
            ("2700\n", "", 36, "ends"),
        ];
        for (from, to, line, words) in cases {
            assert!(PLATE_VABS.contains(from), "{from}");
            let (at_line, problem) = refusal(read_vabs, &PLATE_VABS.replacen(from, to, 1));
            assert_eq!(at_line, line, "{from} → {to}: {problem}");
            assert!(problem.contains(words), "{from} → {to}: {problem}");
        }
        // A node no element uses.
        let extra = PLATE_VABS
            .replace("13 3 1 ", "14 3 1 ")
            .replace("13  1.5  0.5", "13  1.5  0.5\n14  9.0  9.0");
        let (line, problem) = refusal(read_vabs, &extra);
        assert_eq!(line, 23, "{problem}");
        assert!(problem.contains("no element"), "{problem}");
    }

    #[test]
    fn malformed_mesh_files_are_refused_by_line() {
        let cases: [(&str, &str, usize, &str); 6] = [
            ("node 2 1.0 0.0", "nod 2 1.0 0.0", 4, "not a record"),
            (
                "isotropic 70e9 0.33 2700",
                "isotropic 70e9 0.33",
                2,
                "needs E, ν and ρ",
            ),
            (
                "isotropic 70e9 0.33 2700",
                "isotropic 70e9 0.7 2700",
                2,
                "aluminium",
            ),
            ("element 2 aluminium", "element 2 steel", 11, "\"steel\""),
            (
                "element 3 aluminium 0 0 2 11 3",
                "element 3 aluminium 0 0 2 3 11",
                12,
                "counterclockwise",
            ),
            (
                "element 1 aluminium 0 0 1 2 3 4",
                "element 1 aluminium 0 0 1 2 3 4 10",
                10,
                "3, 4, 6, 8 or 9",
            ),
        ];
        for (from, to, line, words) in cases {
            assert!(PLATE_MESH.contains(from), "{from}");
            let (at_line, problem) = refusal(read_mesh, &PLATE_MESH.replacen(from, to, 1));
            assert_eq!(at_line, line, "{from} → {to}: {problem}");
            assert!(problem.contains(words), "{from} → {to}: {problem}");
        }
    }
}
