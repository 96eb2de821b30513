//! `flapsweep section-props`: the report and plot of a section input, and bad inputs refused
//! with a message naming the key and a non-zero exit.

use std::f64::consts::PI;
use std::process::Command;

fn flapsweep() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flapsweep"))
}

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("flapsweep-section-{}-{name}", std::process::id()))
}

/// configs/cross-sections/tube.toml (mesh size 2 mm): EA and GJ against the closed forms
/// Eπ(R_o² − R_i²) and Gπ(R_o⁴ − R_i⁴)/2 to 1e-4, the mass per length ρπ(R_o² − R_i²), the
/// centres at the origin, and the plot drawn.
#[test]
fn tube_report_and_plot() {
    let (out, plot) = (temp("tube.json"), temp("tube.svg"));
    let input = format!(
        "{}/configs/cross-sections/tube.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let status = flapsweep()
        .args(["section-props", &input, "--out"])
        .arg(&out)
        .arg("--plot")
        .arg(&plot)
        .status()
        .expect("run flapsweep");
    assert!(status.success());
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("report")).expect("JSON");
    let svg = std::fs::read_to_string(&plot).expect("plot");
    std::fs::remove_file(&out).ok();
    std::fs::remove_file(&plot).ok();
    let k = |i: usize, j: usize| report["stiffness"][i][j].as_f64().expect("number");
    let (e, g, rho) = (70e9, 70e9 / 2.6, 2700.0);
    let (ri, ro): (f64, f64) = (0.012, 0.02);
    let area = PI * (ro * ro - ri * ri);
    assert!((k(0, 0) / (e * area) - 1.0).abs() < 1e-4);
    assert!((k(3, 3) / (g * PI * (ro.powi(4) - ri.powi(4)) / 2.0) - 1.0).abs() < 1e-4);
    assert!((k(0, 3) / k(0, 0)).abs() < 1e-9);
    let m = report["mass_per_length_kg_m"].as_f64().expect("mass");
    assert!((m / (rho * area) - 1.0).abs() < 1e-4);
    assert!((report["mesh"]["area_m2"].as_f64().expect("area") / area - 1.0).abs() < 1e-4);
    assert_eq!(report["order"][3], "torsion");
    for c in ["tension_centre_m", "shear_centre_m", "mass_centre_m"] {
        for x in 0..2 {
            assert!(report[c][x].as_f64().expect("centre").abs() < 1e-9, "{c}");
        }
    }
    assert!(svg.contains("<svg") && svg.contains("<polygon") && svg.contains("shear centre"));
}

/// Runs section-props on `text`; its exit status and standard error.
fn refused(name: &str, text: &str) -> String {
    let path = temp(name);
    std::fs::write(&path, text).expect("write input");
    let out = flapsweep()
        .args(["section-props"])
        .arg(&path)
        .output()
        .expect("run flapsweep");
    std::fs::remove_file(&path).ok();
    assert!(!out.status.success(), "{name} was accepted");
    assert!(out.stdout.is_empty(), "{name} wrote a report");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

const STEEL: &str = r#"
mesh_size_m = 0.001
[materials.steel]
kind = "isotropic"
youngs_modulus_pa = 200e9
poisson_ratio = 0.3
density_kg_m3 = 7850
"#;

fn rectangle(name: &str, centre: [f64; 2]) -> String {
    format!(
        "[[regions]]\nname = \"{name}\"\nshape = \"rectangle\"\nmaterial = \"steel\"\n\
         centre_m = [{}, {}]\nwidth_m = 0.01\nheight_m = 0.01\n",
        centre[0], centre[1]
    )
}

#[test]
fn bad_inputs_are_refused_naming_the_key() {
    let overlap = format!(
        "{STEEL}{}{}",
        rectangle("web", [0.0, 0.0]),
        rectangle("flange", [0.005, 0.0])
    );
    let e = refused("overlap.toml", &overlap);
    assert!(
        e.contains("\"web\"") && e.contains("\"flange\"") && e.contains("overlap"),
        "{e}"
    );

    let flat = format!(
        "{STEEL}[[regions]]\nname = \"sliver\"\nshape = \"polygon\"\nmaterial = \"steel\"\n\
         points_m = [[0.0, 0.0], [0.01, 0.0], [0.02, 0.0]]\n"
    );
    let e = refused("flat.toml", &flat);
    assert!(e.contains("\"sliver\"") && e.contains("area"), "{e}");

    let bow_tie = format!(
        "{STEEL}[[regions]]\nname = \"bow tie\"\nshape = \"polygon\"\nmaterial = \"steel\"\n\
         points_m = [[0.0, 0.0], [0.01, 0.01], [0.01, 0.0], [0.0, 0.01]]\n"
    );
    let e = refused("bow-tie.toml", &bow_tie);
    assert!(
        e.contains("\"bow tie\"") && e.contains("crosses itself"),
        "{e}"
    );

    let no_g23 = format!(
        "mesh_size_m = 0.001\n[materials.carbon]\nkind = \"orthotropic\"\ne1_pa = 140e9\n\
         e2_pa = 10e9\ne3_pa = 10e9\ng12_pa = 5e9\ng13_pa = 5e9\nnu12 = 0.3\nnu13 = 0.3\n\
         nu23 = 0.4\ndensity_kg_m3 = 1550\n{}",
        rectangle("plate", [0.0, 0.0]).replace("steel", "carbon")
    );
    let e = refused("no-g23.toml", &no_g23);
    assert!(e.contains("materials.carbon.g23_pa"), "{e}");

    let unknown_material = format!(
        "{STEEL}{}",
        rectangle("plate", [0.0, 0.0]).replace("\"steel\"", "\"brass\"")
    );
    let e = refused("brass.toml", &unknown_material);
    assert!(e.contains("regions[0]") && e.contains("brass"), "{e}");

    let foreign_key = format!(
        "{STEEL}{}semi_axes_m = [0.01, 0.02]\n",
        rectangle("plate", [0.0, 0.0])
    );
    let e = refused("foreign.toml", &foreign_key);
    assert!(e.contains("semi_axes_m") && e.contains("rectangle"), "{e}");

    let too_fine = format!(
        "{}{}",
        STEEL.replace("0.001", "0.00001"),
        rectangle("plate", [0.0, 0.0])
    );
    let e = refused("too-fine.toml", &too_fine);
    assert!(e.contains("limit") && e.contains("mesh_size_m"), "{e}");

    let typo = format!(
        "{STEEL}{}",
        rectangle("plate", [0.0, 0.0]).replace("width_m", "widht_m")
    );
    let e = refused("typo.toml", &typo);
    assert!(e.contains("widht_m"), "{e}");
}

/// configs/cross-sections/plate.vabs and plate.fsmesh, the same 2 × 1 m aluminium plate in
/// VABS's format (a 9-node quadrilateral, a 6-node and a 3-node triangle) and in flapsweep's
/// own (a 4-node quadrilateral and two 3-node triangles). Closed forms, exact for these
/// quadratic elements and so checked to 1e-12: EA = E·2, the bending stiffnesses about the
/// tension centre E·8/12 and E·2/12, the tension and mass centres at (1, 0.5) m, the mass
/// ρ·2.
#[test]
fn plate_from_a_vabs_file_and_a_mesh_file() {
    for file in ["plate.vabs", "plate.fsmesh"] {
        let input = format!(
            "{}/configs/cross-sections/{file}",
            env!("CARGO_MANIFEST_DIR")
        );
        let out = flapsweep()
            .args(["section-props", &input])
            .output()
            .expect("run flapsweep");
        assert!(
            out.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let e = 70e9;
        let close = |value: &serde_json::Value, expected: f64| {
            let v = value.as_f64().expect("number");
            assert!(
                (v / expected - 1.0).abs() < 1e-12,
                "{file}: {v} against {expected}"
            );
        };
        close(&report["stiffness"][0][0], 2.0 * e);
        close(
            &report["principal_bending_stiffness_n_m2"][0],
            e * 8.0 / 12.0,
        );
        close(
            &report["principal_bending_stiffness_n_m2"][1],
            e * 2.0 / 12.0,
        );
        close(&report["mass_per_length_kg_m"], 2.0 * 2700.0);
        for centre in ["tension_centre_m", "mass_centre_m"] {
            close(&report[centre][0], 1.0);
            close(&report[centre][1], 0.5);
        }
        assert!(report["mesh"]["mesh_size_m"].is_null());
    }
    // The shear and torsion stiffnesses are not exact on these coarse meshes, and the two
    // meshes differ, so they are not compared here.
}

/// Malformed VABS and mesh files exit non-zero with a message naming the line.
#[test]
fn malformed_mesh_files_are_refused_naming_the_line() {
    let vabs = std::fs::read_to_string(format!(
        "{}/configs/cross-sections/plate.vabs",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("plate.vabs");
    let bad_vabs = vabs.replace("13 3 1 ", "13 4 1 ");
    let message = refused("bad.vabs", &bad_vabs);
    assert!(message.contains("line 28"), "{message}");
    let bad_node = "material steel isotropic 200e9 0.3 7850\nnode 1 0 0\nnode 2 1 0\n\
                    element 1 steel 0 0 1 2 3\n";
    let message = refused("bad.fsmesh", bad_node);
    assert!(
        message.contains("line 4") && message.contains("node 3"),
        "{message}"
    );
}
