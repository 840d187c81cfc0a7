//! The named choices among the parameters: which strategy plans, how hover points are selected,
//! where the networks run, which ROS 2 distribution's layouts the node speaks. Serde names are
//! the parameter values (`strategy: sampling-ls`), so a wrong one is refused with the list.

use serde::{Deserialize, Serialize};

/// A planning strategy. The classical ones are solved by `solvers`, the learned ones by
/// `policy` (in builds with the `learned` feature).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Strategy {
    #[serde(rename = "exact")]
    Exact,
    #[serde(rename = "ls")]
    LocalSearch,
    #[serde(rename = "ils")]
    IteratedLocalSearch,
    #[serde(rename = "ga")]
    Genetic,
    #[serde(rename = "sa")]
    SimulatedAnnealing,
    #[serde(rename = "greedy")]
    Greedy,
    #[serde(rename = "sampling")]
    Sampling,
    #[serde(rename = "beam")]
    Beam,
    #[serde(rename = "sampling-ls")]
    SamplingLocalSearch,
    #[serde(rename = "ptr-greedy")]
    PointerGreedy,
    #[serde(rename = "ptr-sampling")]
    PointerSampling,
    #[serde(rename = "reconstruct")]
    Reconstruct,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown strategy {0:?} (expected one of: {list})", list = Strategy::names().join(", "))]
pub struct UnknownStrategy(pub String);

impl Strategy {
    /// The default: `reconstruct`, the best plans at every size in about `ls`'s time
    /// (`docs/BENCHMARKS.md`, *Every size*); `ls` in builds without the `learned` feature.
    pub(crate) const DEFAULT: Strategy = if cfg!(feature = "learned") {
        Strategy::Reconstruct
    } else {
        Strategy::LocalSearch
    };

    pub const ALL: [Strategy; 12] = [
        Strategy::Exact,
        Strategy::LocalSearch,
        Strategy::IteratedLocalSearch,
        Strategy::Genetic,
        Strategy::SimulatedAnnealing,
        Strategy::Greedy,
        Strategy::Sampling,
        Strategy::Beam,
        Strategy::SamplingLocalSearch,
        Strategy::PointerGreedy,
        Strategy::PointerSampling,
        Strategy::Reconstruct,
    ];

    /// The parameter value that names this strategy (its serde name).
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Exact => "exact",
            Strategy::LocalSearch => "ls",
            Strategy::IteratedLocalSearch => "ils",
            Strategy::Genetic => "ga",
            Strategy::SimulatedAnnealing => "sa",
            Strategy::Greedy => "greedy",
            Strategy::Sampling => "sampling",
            Strategy::Beam => "beam",
            Strategy::SamplingLocalSearch => "sampling-ls",
            Strategy::PointerGreedy => "ptr-greedy",
            Strategy::PointerSampling => "ptr-sampling",
            Strategy::Reconstruct => "reconstruct",
        }
    }

    pub fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|s| s.name()).collect()
    }

    fn from_name(name: &str) -> Result<Self, UnknownStrategy> {
        Self::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| UnknownStrategy(name.to_owned()))
    }

    /// The strategies this build can plan with (the learned ones need the `learned` feature).
    pub fn built() -> Vec<Strategy> {
        Self::ALL
            .into_iter()
            .filter(|s| cfg!(feature = "learned") || !s.is_learned())
            .collect()
    }

    /// Whether a trained network chooses the order (the transformer or the pointer network).
    pub(crate) fn is_learned(self) -> bool {
        !matches!(
            self,
            Strategy::Exact
                | Strategy::LocalSearch
                | Strategy::IteratedLocalSearch
                | Strategy::Genetic
                | Strategy::SimulatedAnnealing
        )
    }
}

impl std::fmt::Display for Strategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Strategy {
    type Err = UnknownStrategy;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s)
    }
}

/// What proposes the new orders of a stretch that `reconstruct` re-plans.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum ReconstructionProposals {
    /// Tours sampled from the transformer, and its greedy tour to start from (the strategy).
    Network,
    /// Uniformly random orders, and the nearest-neighbour tour to start from: the ablation
    /// that measures what the network adds to the same search.
    Random,
}

/// How hover points are chosen for a visiting order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum HoverSelectionKind {
    /// The paper's weighted A* (`astar_weight`).
    Astar,
    /// The exact layered dynamic programme.
    Dp,
}

/// Where the networks run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum PolicyDevice {
    /// burn's `flex` CPU backend.
    Cpu,
    /// wgpu, in builds with the `gpu` feature.
    Gpu,
}

/// ROS 2 distributions whose wire layouts differ for the node's outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum RosDistro {
    /// Humble (LTS, 2022): `visualization_msgs/Marker` without texture and mesh-file fields.
    Humble,
    /// Jazzy (LTS, 2024), also Iron and Kilted: the current layout.
    Jazzy,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_match_serde() {
        for strategy in Strategy::ALL {
            assert_eq!(Strategy::from_name(strategy.name()), Ok(strategy));
            assert_eq!(
                serde_json::to_value(strategy).unwrap(),
                serde_json::json!(strategy.name())
            );
        }
        let err = Strategy::from_name("magic").unwrap_err().to_string();
        assert!(
            err.contains("magic") && err.contains("sampling-ls"),
            "{err}"
        );
    }
}

/// A mission file format (`export --format`, the node's `export_formats`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum MissionFormat {
    /// QGroundControl's `.plan`.
    QgcPlan,
    /// `QGC WPL 110` text: Mission Planner, MAVProxy, pymavlink.
    MavlinkWpl,
    Geojson,
    Kml,
}

impl MissionFormat {
    pub const ALL: [MissionFormat; 4] = [
        MissionFormat::QgcPlan,
        MissionFormat::MavlinkWpl,
        MissionFormat::Geojson,
        MissionFormat::Kml,
    ];

    pub fn name(self) -> &'static str {
        match self {
            MissionFormat::QgcPlan => "qgc-plan",
            MissionFormat::MavlinkWpl => "mavlink-wpl",
            MissionFormat::Geojson => "geojson",
            MissionFormat::Kml => "kml",
        }
    }
}

impl std::fmt::Display for MissionFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What the node's PX4 bridge does (parameter `px4_bridge`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Px4Bridge {
    /// No bridge: states come on `uav_state` and `battery_state`.
    #[default]
    Off,
    /// PX4's telemetry gives the UAV's state; something else flies the plan.
    Monitor,
    /// And the node flies it in offboard mode.
    Offboard,
}
