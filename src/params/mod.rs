//! Every tunable value of the planner, read from a ROS 2 parameter file.
//!
//! The file has the form `uav_aoi_planner: {ros__parameters: {...}}` (the `/**:` wildcard key is
//! accepted too), so the CLI and the ROS 2 node read the same file. Every key is optional: a
//! missing key keeps its built-in default (`Params::default()`, the paper's Table I). Unknown keys,
//! wrong types and physically impossible values are errors that name the key.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::geo::{Datum, Geodesy};
use crate::limits;

mod choices;
mod groups;
mod validate;

pub use choices::{
    HoverSelectionKind, MissionFormat, PolicyDevice, Px4Bridge, ReconstructionProposals, RosDistro,
    Strategy, UnknownStrategy,
};
pub use groups::{ModelParams, NodeParams, PlannerParams};

/// The node name under which the parameter file holds its `ros__parameters`.
pub(crate) const NODE_NAME: &str = "uav_aoi_planner";

/// Every parameter, in three groups by who reads them: the physical model (`model`), how
/// plans are made (`planner`), and what only the node (or the CLI, building instances) reads
/// (`node`). Field names carry their unit; the defaults are the paper's Table I. In files and
/// on ROS 2 the groups are one flat set of names (`uav_aoi_planner.ros__parameters.speed_mps`).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Params {
    #[serde(flatten)]
    pub model: ModelParams,
    #[serde(flatten)]
    pub planner: PlannerParams,
    #[serde(flatten)]
    pub node: NodeParams,
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ParamsError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not valid YAML")]
    Yaml {
        path: PathBuf,
        source: serde_norway::Error,
    },
    #[error(
        "{path}: expected a top-level key `{NODE_NAME}:` or `/**:` holding `ros__parameters:`"
    )]
    MissingSection { path: PathBuf },
    /// A value of the wrong type or shape. The typed `cause` (which names the field's path) is
    /// kept; its text is part of this message rather than a `source`, because every consumer
    /// (CLI, `ros2 param set` replies, rosout) prints one line that must name the field.
    #[error("{path}: {section}{cause}")]
    Field {
        path: PathBuf,
        /// `"ros__parameters: "` for a file, empty for one parameter.
        section: &'static str,
        cause: Box<serde_path_to_error::Error<serde_json::Error>>,
    },
    #[error("{path}: ros__parameters.{key}: {cause}")]
    NotJson {
        path: PathBuf,
        key: String,
        cause: serde_json::Error,
    },
    #[error("{path}: {section}unknown parameter `{key}`")]
    UnknownKey {
        path: PathBuf,
        /// `"ros__parameters: "` for a file, empty for one parameter.
        section: &'static str,
        key: String,
    },
    #[error("parameter `{key}` = {value}: must lie in [{min}, {max}]")]
    OutOfRange {
        key: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    #[error("parameters datum_*: {0}")]
    Datum(String),
    #[error("parameter `{key}` = {value}: {reason}")]
    Invalid {
        key: &'static str,
        value: String,
        reason: &'static str,
    },
}

impl Params {
    /// Reads a ROS 2 parameter file; keys it does not set keep their defaults.
    pub fn from_yaml_file(path: &Path) -> Result<Self, ParamsError> {
        let text = std::fs::read_to_string(path).map_err(|source| ParamsError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_yaml_str(&text, path)
    }

    /// Parses the text of a ROS 2 parameter file; `origin` names it in errors.
    pub fn from_yaml_str(text: &str, origin: &Path) -> Result<Self, ParamsError> {
        Self::default().overlay_yaml_str(text, origin, &[NODE_NAME])
    }

    /// These parameters with the keys that the file sets for any of `node_names` (the first
    /// present wins) or for `/**` replaced; keys it does not set keep their value here.
    pub(crate) fn overlay_yaml_file(
        &self,
        path: &Path,
        node_names: &[&str],
    ) -> Result<Self, ParamsError> {
        let text = std::fs::read_to_string(path).map_err(|source| ParamsError::Io {
            path: path.to_owned(),
            source,
        })?;
        self.overlay_yaml_str(&text, path, node_names)
    }

    fn overlay_yaml_str(
        &self,
        text: &str,
        origin: &Path,
        node_names: &[&str],
    ) -> Result<Self, ParamsError> {
        let yaml_error = |source| ParamsError::Yaml {
            path: origin.to_owned(),
            source,
        };
        let document: serde_norway::Value = serde_norway::from_str(text).map_err(yaml_error)?;
        let section = node_names
            .iter()
            .chain(&["/**"])
            .find_map(|node| document.get(node)?.get("ros__parameters"))
            .ok_or_else(|| ParamsError::MissingSection {
                path: origin.to_owned(),
            })?;
        let mut merged = self.to_json_map();
        if let Some(keys) = section.as_mapping() {
            for (key, value) in keys {
                let key = key.as_str().unwrap_or_default().to_owned();
                let value = serde_json::to_value(value).map_err(|cause| ParamsError::NotJson {
                    path: origin.to_owned(),
                    key: key.clone(),
                    cause,
                })?;
                merged.insert(key, value);
            }
        }
        let params = Params::from_flat(merged, origin, "ros__parameters: ")?;
        params.validate()?;
        Ok(params)
    }

    /// These parameters with `key` set to `value` (JSON, as from `-p key:=value` or
    /// `ros2 param set`), validated; the error names the key.
    pub fn with_value(&self, key: &str, value: serde_json::Value) -> Result<Self, ParamsError> {
        let mut merged = self.to_json_map();
        merged.insert(key.to_owned(), value);
        let params = Params::from_flat(merged, Path::new("<parameter>"), "")?;
        params.validate()?;
        Ok(params)
    }

    /// The parameters of a flat map of every name to its value (as `to_json_map` gives them),
    /// each group read from its own names, so that a wrong value is named by its key; a name
    /// of no group is an unknown key. `origin` and `section` lead the errors.
    fn from_flat(
        flat: serde_json::Map<String, serde_json::Value>,
        origin: &Path,
        section: &'static str,
    ) -> Result<Params, ParamsError> {
        let names = [
            names_of(&ModelParams::default()),
            names_of(&PlannerParams::default()),
            names_of(&NodeParams::default()),
        ];
        let mut groups: [serde_json::Map<String, serde_json::Value>; 3] = Default::default();
        for (key, value) in flat {
            let Some(group) = names.iter().position(|names| names.contains(&key)) else {
                return Err(ParamsError::UnknownKey {
                    path: origin.to_owned(),
                    section,
                    key,
                });
            };
            groups[group].insert(key, value);
        }
        let field = |cause| ParamsError::Field {
            path: origin.to_owned(),
            section,
            cause: Box::new(cause),
        };
        let [model, planner, node] = groups.map(serde_json::Value::Object);
        Ok(Params {
            model: serde_path_to_error::deserialize(model).map_err(field)?,
            planner: serde_path_to_error::deserialize(planner).map_err(field)?,
            node: serde_path_to_error::deserialize(node).map_err(field)?,
        })
    }

    /// The datum of `datum_latitude_deg`, `datum_longitude_deg`, `datum_altitude_m` and
    /// `geodesy`; `None` when none is set.
    pub fn datum(&self) -> Result<Option<Datum>, ParamsError> {
        match (
            self.node.datum_latitude_deg,
            self.node.datum_longitude_deg,
            self.node.datum_altitude_m,
        ) {
            (None, None, None) => Ok(None),
            (Some(latitude_deg), Some(longitude_deg), Some(altitude_m)) => {
                Datum::new(latitude_deg, longitude_deg, altitude_m, self.node.geodesy)
                    .map(Some)
                    .map_err(|e| ParamsError::Datum(e.to_string()))
            }
            partial => Err(ParamsError::Invalid {
                key: "datum_latitude_deg",
                value: format!(
                    "{partial:?} (datum_latitude_deg, datum_longitude_deg, datum_altitude_m)"
                ),
                reason: "give all three datum_* parameters, or none (NaN)",
            }),
        }
    }

    /// Every parameter by name, as JSON values (for declaring them on a node and logging).
    pub fn to_json_map(&self) -> serde_json::Map<String, serde_json::Value> {
        names_and_values(self)
    }

    /// Where fleet UAV `k` lands (`None`: at the start).
    pub(crate) fn fleet_base(&self, k: usize) -> Option<(f64, f64)> {
        let xy = self.node.fleet_bases_m.get(2 * k..2 * k + 2)?;
        Some((xy[0], xy[1]))
    }
}

/// The fields of `group` (a struct) by name, with their values.
fn names_and_values(group: &impl Serialize) -> serde_json::Map<String, serde_json::Value> {
    match serde_json::to_value(group).expect("parameters always serialise") {
        serde_json::Value::Object(map) => map,
        _ => unreachable!("a struct serialises to an object"),
    }
}

fn names_of(group: &impl Serialize) -> std::collections::HashSet<String> {
    names_and_values(group)
        .into_iter()
        .map(|(name, _)| name)
        .collect()
}

/// A flat map of every name, as in files and recordings, read group by group
/// (`Params::from_flat`).
impl<'de> Deserialize<'de> for Params {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let flat = serde_json::Map::deserialize(deserializer)?;
        Params::from_flat(flat, Path::new("<parameters>"), "").map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests;
