//! Planning instances: the start point (base), the cluster heads and, for a mission in progress,
//! the UAV's state, as read from and written to JSON; the paper's random instance generator
//! (section IV-A) and a generator of mid-mission states. With a datum, the file may give the
//! start and the clusters as latitude/longitude (`file`).

mod file;

pub use file::InstanceFile;

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::geo::{Datum, GeoError};
use crate::limits::{MAX_AGE_ON_BOARD_S, MAX_ENERGY_BUDGET_J, MAX_NODE_COUNT};

/// A planar position in the map frame (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarPoint {
    pub x: f64,
    pub y: f64,
}

/// One cluster: its head's ground position (map frame, m) and its number of ordinary nodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cluster {
    pub id: u32,
    pub x: f64,
    pub y: f64,
    pub node_count: u32,
}

/// A UAV in flight (spec, *Missions in progress*): its position (map frame, m) and the packets
/// it carries, whose current ages sum to `age_on_board_s` (the oldest: `oldest_age_on_board_s`),
/// and what it may still spend until it lands (spec, *Energy budgets*; `None`: unlimited).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavState {
    pub x: f64,
    pub y: f64,
    #[serde(default)]
    pub packets_on_board: u32,
    #[serde(default)]
    pub age_on_board_s: f64,
    #[serde(default)]
    pub oldest_age_on_board_s: f64,
    /// E_b, the energy it may spend until it lands, its reserve already taken off (J).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_budget_j: Option<f64>,
}

impl UavState {
    /// A UAV at `point` with nothing on board: the paper's take-off when `point` is the base.
    pub fn empty_at(point: PlanarPoint) -> Self {
        Self {
            x: point.x,
            y: point.y,
            ..Self::default()
        }
    }
}

/// One UAV of a fleet (spec, *A fleet of UAVs*): its name, where it is (default: its base),
/// what it carries (default: nothing) and where it lands (default: the instance's `start`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetUav {
    pub id: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<PlanarPoint>,
    #[serde(default)]
    pub packets_on_board: u32,
    #[serde(default)]
    pub age_on_board_s: f64,
    #[serde(default)]
    pub oldest_age_on_board_s: f64,
    /// E_b of this UAV (J); `None`: unlimited.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_budget_j: Option<f64>,
}

impl FleetUav {
    /// Where it lands: its own base, or the instance's `start`.
    pub(crate) fn base_or(&self, start: PlanarPoint) -> PlanarPoint {
        self.base.unwrap_or(start)
    }

    /// Its state (at its base with nothing on board unless told otherwise); `None` when that
    /// is take-off from the base, the paper's case.
    pub fn state(&self, start: PlanarPoint) -> Option<UavState> {
        let base = self.base_or(start);
        let state = UavState {
            x: self.x.unwrap_or(base.x),
            y: self.y.unwrap_or(base.y),
            packets_on_board: self.packets_on_board,
            age_on_board_s: self.age_on_board_s,
            oldest_age_on_board_s: self.oldest_age_on_board_s,
            energy_budget_j: self.energy_budget_j,
        };
        (state != UavState::empty_at(base)).then_some(state)
    }
}

/// What to plan: the clusters still to visit, the base `start` (where the UAV lands) and, for a
/// mission in progress, the UAV's state (`None`: it takes off from `start` with nothing on board),
/// or, for a fleet, its UAVs; with a `datum`, where the planar frame lies on the Earth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "InstanceFile")]
pub struct Instance {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub datum: Option<Datum>,
    pub start: PlanarPoint,
    pub clusters: Vec<Cluster>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uav: Option<UavState>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uavs: Option<Vec<FleetUav>>,
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InstanceError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Not JSON, or JSON of the wrong shape. The typed `cause` (which names the field's path,
    /// line and column) is kept; its text is part of this message rather than a `source`,
    /// because every consumer prints one line that must name the field.
    #[error("{path}: {cause}")]
    Json {
        path: PathBuf,
        cause: Box<serde_path_to_error::Error<serde_json::Error>>,
    },
    /// A check JSON's types cannot make, failed in the file `path`.
    #[error("{path}: {cause}")]
    InFile {
        path: PathBuf,
        cause: Box<InstanceError>,
    },
    #[error("{field} = {value} m: outside the map (|x|, |y| <= map_extent_m = {extent_m} m)")]
    OutsideMap {
        field: String,
        value: f64,
        extent_m: f64,
    },
    #[error("{field} = {value}: {reason}")]
    Invalid {
        field: String,
        value: String,
        reason: &'static str,
    },
    /// A geographic position or datum out of range; the error names it.
    #[error(transparent)]
    Geographic(#[from] GeoError),
}

impl InstanceError {
    /// Prefixes an `Invalid` error with the file it came from.
    fn in_file(self, path: &Path) -> Self {
        match self {
            InstanceError::Invalid { .. } | InstanceError::Geographic(_) => InstanceError::InFile {
                path: path.to_owned(),
                cause: Box::new(self),
            },
            other => other,
        }
    }
}

impl Instance {
    pub fn from_json_file(path: &Path) -> Result<Self, InstanceError> {
        Self::from_json_file_with_datum(path, None)
    }

    /// As `from_json_file`, with `datum` given beside the file (the CLI's `--datum`): it
    /// places geographic positions when the file has no datum, and must equal the file's.
    pub fn from_json_file_with_datum(
        path: &Path,
        datum: Option<Datum>,
    ) -> Result<Self, InstanceError> {
        let text = std::fs::read_to_string(path).map_err(|source| InstanceError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path, datum)
    }

    pub fn from_json_str(text: &str) -> Result<Self, InstanceError> {
        Self::parse(text, Path::new("<instance>"), None)
    }

    /// Parses, resolves geographic positions and validates; messages name `origin`, the field
    /// path, line and column.
    fn parse(text: &str, origin: &Path, datum: Option<Datum>) -> Result<Self, InstanceError> {
        let deserializer = &mut serde_json::Deserializer::from_str(text);
        let file: InstanceFile =
            serde_path_to_error::deserialize(deserializer).map_err(|cause| {
                InstanceError::Json {
                    path: origin.to_owned(),
                    cause: Box::new(cause),
                }
            })?;
        let instance = file.resolve(datum).map_err(|e| e.in_file(origin))?;
        instance.validate().map_err(|e| e.in_file(origin))?;
        Ok(instance)
    }

    /// Checks what JSON's types cannot: unique ids, finite coordinates, sane counts.
    pub fn validate(&self) -> Result<(), InstanceError> {
        let invalid = |field: String, value: String, reason| InstanceError::Invalid {
            field,
            value,
            reason,
        };
        for (name, value) in [("start.x", self.start.x), ("start.y", self.start.y)] {
            if !value.is_finite() {
                return Err(invalid(
                    name.to_owned(),
                    value.to_string(),
                    "must be finite",
                ));
            }
        }
        let mut seen = HashSet::with_capacity(self.clusters.len());
        for (i, cluster) in self.clusters.iter().enumerate() {
            for (name, value) in [("x", cluster.x), ("y", cluster.y)] {
                if !value.is_finite() {
                    return Err(invalid(
                        format!("clusters[{i}].{name}"),
                        value.to_string(),
                        "must be finite",
                    ));
                }
            }
            if cluster.node_count == 0 || cluster.node_count > MAX_NODE_COUNT {
                return Err(invalid(
                    format!("clusters[{i}].node_count"),
                    cluster.node_count.to_string(),
                    "must lie in 1..=1000000 (limits::MAX_NODE_COUNT)",
                ));
            }
            if !seen.insert(cluster.id) {
                return Err(invalid(
                    format!("clusters[{i}].id"),
                    cluster.id.to_string(),
                    "duplicate cluster id",
                ));
            }
        }
        if let Some(uav) = &self.uav {
            uav.validate("uav")?;
        }
        if let Some(uavs) = &self.uavs {
            self.validate_fleet(uavs)?;
        }
        if let Some(datum) = &self.datum {
            self.validate_near(datum)?;
        }
        Ok(())
    }

    /// Checks the datum, and that every position lies within the projection's valid range.
    fn validate_near(&self, datum: &Datum) -> Result<(), InstanceError> {
        datum.validate()?;
        for (name, x, y) in self.named_positions() {
            datum.to_geographic(&name, x, y, 0.0)?;
        }
        Ok(())
    }

    fn validate_fleet(&self, uavs: &[FleetUav]) -> Result<(), InstanceError> {
        let invalid = |field: String, value: String, reason| InstanceError::Invalid {
            field,
            value,
            reason,
        };
        if self.uav.is_some() {
            return Err(invalid(
                "uav".to_owned(),
                "(a state)".to_owned(),
                "give either `uav` (one UAV) or `uavs` (a fleet), not both",
            ));
        }
        if uavs.is_empty() {
            return Err(invalid(
                "uavs".to_owned(),
                "[]".to_owned(),
                "a fleet needs at least one UAV",
            ));
        }
        let mut ids = HashSet::with_capacity(uavs.len());
        for (i, uav) in uavs.iter().enumerate() {
            if uav.id.is_empty() || !ids.insert(uav.id.as_str()) {
                return Err(invalid(
                    format!("uavs[{i}].id"),
                    format!("{:?}", uav.id),
                    "UAV ids must be unique and not empty",
                ));
            }
            if uav.x.is_some() != uav.y.is_some() {
                return Err(invalid(
                    format!("uavs[{i}]"),
                    format!("x {:?}, y {:?}", uav.x, uav.y),
                    "give both x and y, or neither (the UAV is at its base)",
                ));
            }
            if let Some(base) = uav.base {
                for (axis, value) in [("x", base.x), ("y", base.y)] {
                    if !value.is_finite() {
                        return Err(invalid(
                            format!("uavs[{i}].base.{axis}"),
                            value.to_string(),
                            "must be finite",
                        ));
                    }
                }
            }
            let state = uav
                .state(self.start)
                .unwrap_or_else(|| UavState::empty_at(uav.base_or(self.start)));
            state.validate(&format!("uavs[{i}]"))?;
        }
        Ok(())
    }

    /// The UAV's state: the given one, or take-off from the base with nothing on board.
    pub fn uav_state(&self) -> UavState {
        self.uav.unwrap_or_else(|| UavState::empty_at(self.start))
    }

    /// Checks that every position lies in the map, |x|, |y| <= `extent_m` (`map_extent_m`).
    pub fn validate_extent(&self, extent_m: f64) -> Result<(), InstanceError> {
        for (name, x, y) in self.named_positions() {
            check_in_map(&name, x, y, extent_m)?;
        }
        Ok(())
    }

    /// Every position of the instance (start, UAVs, their bases, clusters), named as in the file.
    fn named_positions(&self) -> impl Iterator<Item = (String, f64, f64)> + '_ {
        let fleet = self.uavs.iter().flatten().enumerate().flat_map(|(i, uav)| {
            let base = uav.base_or(self.start);
            let position = uav
                .state(self.start)
                .map_or((base.x, base.y), |s| (s.x, s.y));
            [
                (format!("uavs[{i}].base"), base.x, base.y),
                (format!("uavs[{i}]"), position.0, position.1),
            ]
        });
        std::iter::once(("start".to_owned(), self.start.x, self.start.y))
            .chain(self.uav.map(|uav| ("uav".to_owned(), uav.x, uav.y)))
            .chain(fleet)
            .chain(
                self.clusters
                    .iter()
                    .enumerate()
                    .map(|(i, c)| (format!("clusters[{i}]"), c.x, c.y)),
            )
    }

    pub fn to_json_pretty(&self) -> String {
        serde_json::to_string_pretty(self).expect("an instance always serialises")
    }
}

/// Checks that the energy `field` = `value` (a budget, or what a battery holds) lies in
/// 0..=`MAX_ENERGY_BUDGET_J` J; `reason` says so, and how to give none.
pub(crate) fn check_energy_j(
    field: &str,
    value: f64,
    reason: &'static str,
) -> Result<(), InstanceError> {
    match (0.0..=MAX_ENERGY_BUDGET_J).contains(&value) {
        true => Ok(()),
        false => Err(InstanceError::Invalid {
            field: field.to_owned(),
            value: value.to_string(),
            reason,
        }),
    }
}

/// Checks that the position `name` = (x, y) lies in the map, |x|, |y| <= `extent_m`.
pub(crate) fn check_in_map(name: &str, x: f64, y: f64, extent_m: f64) -> Result<(), InstanceError> {
    for (axis, value) in [("x", x), ("y", y)] {
        if value.abs() > extent_m {
            return Err(InstanceError::OutsideMap {
                field: format!("{name}.{axis}"),
                value,
                extent_m,
            });
        }
    }
    Ok(())
}

impl UavState {
    /// Finite position; ages finite, non-negative and at most `MAX_AGE_ON_BOARD_S`; no age
    /// without packets; the oldest age at most the sum. `field` names the state in errors.
    pub fn validate(&self, field: &str) -> Result<(), InstanceError> {
        let invalid = |name: &str, value: f64, reason| InstanceError::Invalid {
            field: format!("{field}.{name}"),
            value: value.to_string(),
            reason,
        };
        for (name, value) in [("x", self.x), ("y", self.y)] {
            if !value.is_finite() {
                return Err(invalid(name, value, "must be finite"));
            }
        }
        for (name, value) in [
            ("age_on_board_s", self.age_on_board_s),
            ("oldest_age_on_board_s", self.oldest_age_on_board_s),
        ] {
            if !(0.0..=MAX_AGE_ON_BOARD_S).contains(&value) {
                return Err(invalid(
                    name,
                    value,
                    "must lie in 0..=1e9 s (limits::MAX_AGE_ON_BOARD_S)",
                ));
            }
            if self.packets_on_board == 0 && value > 0.0 {
                return Err(invalid(
                    name,
                    value,
                    "must be 0 while packets_on_board is 0 (no packet, no age)",
                ));
            }
        }
        if self.oldest_age_on_board_s > self.age_on_board_s {
            return Err(invalid(
                "oldest_age_on_board_s",
                self.oldest_age_on_board_s,
                "must not exceed age_on_board_s (the sum of the ages on board)",
            ));
        }
        if let Some(budget_j) = self.energy_budget_j {
            check_energy_j(
                &format!("{field}.energy_budget_j"),
                budget_j,
                "must lie in 0..=1e12 J (limits::MAX_ENERGY_BUDGET_J); leave it out for no limit",
            )?;
        }
        Ok(())
    }
}

/// The paper's distribution: heads uniform on [0, 3000]^2 m, node counts uniform on
/// {5, 10, ..., 30}, base at the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstanceDistribution {
    pub side_m: f64,
    /// `None`: each count uniform from {5, 10, 15, 20, 25, 30}; `Some(n)`: every cluster has n.
    pub fixed_node_count: Option<u32>,
}

const PAPER_NODE_COUNTS: [u32; 6] = [5, 10, 15, 20, 25, 30];

impl Default for InstanceDistribution {
    fn default() -> Self {
        Self {
            side_m: 3000.0,
            fixed_node_count: None,
        }
    }
}

impl InstanceDistribution {
    /// Draws an instance with `clusters` clusters. ChaCha8 and rand's uniform sampling are
    /// platform-independent, so the same seed gives the same instance everywhere; the stream
    /// depends on the size too, so instances of different sizes from one seed are unrelated.
    pub fn generate(&self, clusters: usize, seed: u64) -> Instance {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(clusters as u64);
        self.generate_with(clusters, &mut rng)
    }

    pub(crate) fn generate_with(&self, clusters: usize, rng: &mut impl Rng) -> Instance {
        let clusters = (0..clusters)
            .map(|id| Cluster {
                id: id as u32,
                x: rng.gen_range(0.0..=self.side_m),
                y: rng.gen_range(0.0..=self.side_m),
                node_count: self.fixed_node_count.unwrap_or_else(|| {
                    PAPER_NODE_COUNTS[rng.gen_range(0..PAPER_NODE_COUNTS.len())]
                }),
            })
            .collect();
        Instance {
            datum: None,
            start: PlanarPoint { x: 0.0, y: 0.0 },
            clusters,
            uav: None,
            uavs: None,
        }
    }

    /// A mission in progress drawn for `clusters` clusters still to visit: the UAV anywhere in
    /// the square, with 0..=`max_packets_on_board` packets aged as if collected by a flight of
    /// up to an hour (each age uniform on [0, 3600] s). Seeded like `generate`, on a stream of
    /// its own, so the same seed gives the same state on every machine.
    pub fn generate_mid_mission(
        &self,
        clusters: usize,
        max_packets_on_board: u32,
        seed: u64,
    ) -> Instance {
        let mut instance = self.generate(clusters, seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(MID_MISSION_STREAM + clusters as u64);
        instance.uav = Some(self.draw_uav_state(max_packets_on_board, &mut rng));
        instance
    }

    /// A UAV anywhere in the square with 0..=`max_packets_on_board` packets, each aged uniform
    /// on [0, 3600] s.
    pub(crate) fn draw_uav_state(&self, max_packets_on_board: u32, rng: &mut impl Rng) -> UavState {
        let packets_on_board = rng.gen_range(0..=max_packets_on_board);
        let ages: Vec<f64> = (0..packets_on_board)
            .map(|_| rng.gen_range(0.0..=3600.0))
            .collect();
        UavState {
            x: rng.gen_range(0.0..=self.side_m),
            y: rng.gen_range(0.0..=self.side_m),
            packets_on_board,
            age_on_board_s: ages.iter().sum(),
            oldest_age_on_board_s: ages.iter().copied().fold(0.0, f64::max),
            energy_budget_j: None,
        }
    }
}

/// Mid-mission states draw from streams above every cluster count's, so adding a state to a
/// seed's instance leaves the instance itself as `generate` makes it.
const MID_MISSION_STREAM: u64 = 1 << 32;

#[cfg(test)]
mod tests;
