//! The named base designs a sweep may start from (`"base": "seed"`): the seed vehicle, embedded in
//! the binary so the service offers it wherever it is started, and the configs of an optional
//! directory (`vehicles_dir`, `--vehicles`), read once at start. A directory's file named like an
//! embedded design replaces it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;
use utoipa::ToSchema;

use crate::service::ServiceError;
use crate::vehicle::design::Design;

/// The seed vehicle's config, as in configs/vehicles/seed.toml.
const EMBEDDED: &[(&str, &str)] = &[("seed", include_str!("../../configs/vehicles/seed.toml"))];

/// One offered design and where it comes from.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Vehicle {
    /// The name a request gives as `base`.
    pub name: String,
    /// `embedded`, or the config file's path.
    pub source: String,
    /// Every design field with its value.
    #[schema(value_type = Object)]
    pub design: Design,
}

/// The designs on offer, by name.
#[derive(Debug, Clone, Default)]
pub struct Catalogue {
    vehicles: BTreeMap<String, Vehicle>,
}

impl Catalogue {
    /// The embedded designs, then every `NAME.toml` of `dir`. A config that does not parse or
    /// validate stops the start with its path and problem: a design silently missing would fail
    /// every request that names it.
    pub fn load(dir: Option<&Path>) -> Result<Self, ServiceError> {
        let mut vehicles = BTreeMap::new();
        for (name, text) in EMBEDDED {
            let design = Design::from_toml(text).map_err(|e| ServiceError::Setting {
                field: "vehicles".into(),
                message: format!("the embedded design '{name}': {e}"),
            })?;
            vehicles.insert(
                name.to_string(),
                Vehicle {
                    name: name.to_string(),
                    source: "embedded".into(),
                    design,
                },
            );
        }
        if let Some(dir) = dir {
            for (name, path) in configs_in(dir)? {
                let read = |message: String| ServiceError::Config {
                    path: path.display().to_string(),
                    message,
                };
                let text = std::fs::read_to_string(&path).map_err(|e| read(e.to_string()))?;
                let design = Design::from_toml(&text).map_err(|e| read(e.to_string()))?;
                let source = path.display().to_string();
                vehicles.insert(
                    name.clone(),
                    Vehicle {
                        name,
                        source,
                        design,
                    },
                );
            }
        }
        Ok(Self { vehicles })
    }

    /// The design offered as `name`.
    pub fn get(&self, name: &str) -> Option<&Vehicle> {
        self.vehicles.get(name)
    }

    /// Every offered design, by name.
    pub fn all(&self) -> impl Iterator<Item = &Vehicle> {
        self.vehicles.values()
    }

    /// The offered names, sorted.
    pub fn names(&self) -> Vec<&str> {
        self.vehicles.keys().map(String::as_str).collect()
    }
}

/// The `NAME.toml` files of `dir` whose names a request can give (letters, digits, `_`, `-`).
fn configs_in(dir: &Path) -> Result<Vec<(String, PathBuf)>, ServiceError> {
    let entries = std::fs::read_dir(dir).map_err(|e| ServiceError::Config {
        path: dir.display().to_string(),
        message: format!("reading the vehicles directory: {e}"),
    })?;
    let mut out = Vec::new();
    for entry in entries.flatten() {
        let path = entry.path();
        if path.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else {
            continue;
        };
        if is_name(stem) {
            out.push((stem.to_string(), path));
        }
    }
    out.sort();
    Ok(out)
}

/// Letters, digits, `_` and `-`: a name cannot leave the directory.
pub fn is_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_seed_is_the_default_design() {
        let catalogue = Catalogue::load(None).expect("embedded designs");
        assert_eq!(catalogue.names(), ["seed"]);
        let seed = catalogue.get("seed").expect("seed");
        assert_eq!(seed.source, "embedded");
        assert_eq!(seed.design, Design::default());
    }

    #[test]
    fn a_directory_adds_and_replaces_designs() {
        let dir = tempfile::tempdir().expect("temporary directory");
        std::fs::write(dir.path().join("seed.toml"), "frequency_hz = 12.0\n").expect("write");
        std::fs::write(dir.path().join("fast.toml"), "frequency_hz = 14.0\n").expect("write");
        std::fs::write(dir.path().join("not a name.toml"), "x = 1\n").expect("write");
        std::fs::write(dir.path().join("notes.txt"), "").expect("write");
        let catalogue = Catalogue::load(Some(dir.path())).expect("loads");
        assert_eq!(catalogue.names(), ["fast", "seed"]);
        assert_eq!(
            catalogue.get("seed").expect("seed").design.frequency_hz,
            12.0
        );
        std::fs::write(dir.path().join("bad.toml"), "frequency_hz = -1.0\n").expect("write");
        let err = Catalogue::load(Some(dir.path())).expect_err("a bad config stops the start");
        assert!(err.to_string().contains("bad.toml"), "{err}");
        assert!(err.to_string().contains("frequency_hz"), "{err}");
    }
}
