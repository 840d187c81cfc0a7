//! A plan as users receive it (JSON from the CLI, a message from the node): its types here;
//! `planner`: the `Planner`, the one entry point that makes plans from instances of one UAV or
//! a fleet (and plans again with a cached one); `route`: one UAV's route by the strategy's
//! solver; `fleet`: the split of a fleet's clusters among its UAVs; `registry`: the solver of
//! each strategy, and how a failure or a panic becomes a reason; `check`: the check that a plan
//! is valid for its instance.

use serde::{Deserialize, Serialize};

use crate::geo::{Datum, GeoPoint};
use crate::instance::{Instance, InstanceError};
use crate::params::{Params, ParamsError, Strategy};
use crate::solvers::SolveError;

mod check;
pub use check::Discrepancy;
pub(crate) use check::Precision;
pub mod fleet;
mod planner;
mod registry;
mod route;
#[cfg(test)]
mod tests;

pub use fleet::{Allocation, FleetPlan, UavPlan};
#[cfg(test)]
use planner::kept_or_built;
pub(crate) use planner::plan_reusing;
pub use planner::Planner;
pub use registry::build_solver;
pub use route::OnImproving;

#[cfg(feature = "ros")]
pub(crate) use registry::{check_model_folders, panic_message};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
// Exhaustive on purpose: callers handle every case (the message's statuses), and a new one should
// make their matches fail to compile.
pub enum PlanStatus {
    Ok,
    /// Within the energy budget, but with clusters skipped (`skipped_cluster_ids`).
    Partial,
    NoClusters,
    /// No plan can exist: a channel no hover point can use, or an energy budget below even the
    /// flight home (the plan is then that flight, and `reason` says by how much it is short).
    Infeasible,
    /// The planner failed (an error, a non-finite result or a panic); `reason` says how.
    Failed,
}

/// A position in the map frame (m); z is the flight height. With a datum, also where it lies
/// on the Earth (`latitude_deg`, `longitude_deg`, `altitude_m` above mean sea level).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Position {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub geographic: Option<GeoPoint>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Waypoint {
    pub cluster_id: u32,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// Where the hover point lies on the Earth, with a datum.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub geographic: Option<GeoPoint>,
    /// Time spent hovering here to collect the cluster's data (s).
    pub hover_duration: f64,
    /// Arrival here, counted from take-off at the start, or from the UAV's state in flight (s).
    pub time_from_start: f64,
    pub node_count: u32,
}

/// Waypoints in visiting order; times in seconds, energy in joules.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub status: PlanStatus,
    pub strategy: String,
    /// Where the map frame lies on the Earth, when the instance says so.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub datum: Option<Datum>,
    /// The base, where the flight lands (and, before take-off, starts).
    pub start: Position,
    /// Where a mission in progress continues from: the UAV's position in the instance's `uav`
    /// state (absent before take-off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub departure: Option<Position>,
    pub waypoints: Vec<Waypoint>,
    pub total_aoi: f64,
    pub oldest_aoi: f64,
    pub mission_time: f64,
    pub energy: f64,
    pub effective_energy: f64,
    /// Wall-clock time the planner took (s).
    pub planning_time: f64,
    /// The energy the UAV could spend, E_b (J); absent: unlimited.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_budget_j: Option<f64>,
    /// E_b minus `energy` (J): what is left on landing; negative only for an infeasible plan.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_margin_j: Option<f64>,
    /// The clusters the energy budget left out, in the instance's order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub skipped_cluster_ids: Vec<u32>,
    /// Why there is no plan, when the status is not `ok`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    #[error(transparent)]
    Params(#[from] ParamsError),
    #[error(transparent)]
    Solve(#[from] SolveError),
    #[cfg(feature = "learned")]
    #[error(transparent)]
    Policy(#[from] crate::policy::PolicyError),
    #[error("strategy `{strategy}` needs a build with the `{feature}` feature")]
    NotBuilt {
        strategy: Strategy,
        feature: &'static str,
    },
    #[error(transparent)]
    Instance(#[from] InstanceError),
    #[error("the planner produced a non-finite {what}: refusing the plan")]
    NonFinite { what: &'static str },
    #[error(
        "the exact fleet optimum takes at most {max} clusters (it plans 2^M subsets per UAV); \
         this instance has {clusters}"
    )]
    TooLargeForExactFleet { clusters: usize, max: usize },
}

impl Plan {
    /// The packets its waypoints collect (the spec's first objective under a budget).
    pub fn packets_collected(&self) -> f64 {
        self.waypoints.iter().map(|w| f64::from(w.node_count)).sum()
    }

    /// A plan with status `failed`: no waypoints, zero figures, `reason` says why.
    pub fn failed(
        strategy: &str,
        instance: &Instance,
        params: &Params,
        reason: impl std::fmt::Display,
    ) -> Self {
        Self::without_flight(
            PlanStatus::Failed,
            strategy,
            instance,
            params,
            Some(reason.to_string()),
        )
    }

    /// A plan with status `no_clusters` for a UAV that is given nothing to do (a fleet UAV left
    /// out of a plan): no waypoints, zero figures, `reason` says why.
    pub fn withdrawn(
        strategy: &str,
        instance: &Instance,
        params: &Params,
        reason: impl std::fmt::Display,
    ) -> Self {
        Self::without_flight(
            PlanStatus::NoClusters,
            strategy,
            instance,
            params,
            Some(reason.to_string()),
        )
    }

    /// A plan for `instance` with no waypoints and zero figures.
    fn without_flight(
        status: PlanStatus,
        strategy: &str,
        instance: &Instance,
        params: &Params,
        reason: Option<String>,
    ) -> Self {
        let at_height = |x, y| Position {
            x,
            y,
            z: params.model.height_m,
            geographic: None,
        };
        Plan {
            status,
            strategy: strategy.to_owned(),
            datum: instance.datum,
            start: at_height(instance.start.x, instance.start.y),
            departure: instance.uav.map(|uav| at_height(uav.x, uav.y)),
            waypoints: Vec::new(),
            total_aoi: 0.0,
            oldest_aoi: 0.0,
            mission_time: 0.0,
            energy: 0.0,
            effective_energy: 0.0,
            planning_time: 0.0,
            energy_budget_j: None,
            energy_margin_j: None,
            skipped_cluster_ids: Vec::new(),
            reason,
        }
        .located()
    }

    /// This plan with the geographic position of its start, departure and waypoints, when it
    /// has a datum. A point the projection refuses (beyond its range) is left without one;
    /// the instance's positions were checked, so only a hover point at the range's edge can be.
    pub(crate) fn located(mut self) -> Self {
        let Some(datum) = self.datum else {
            return self;
        };
        let locate = |x, y, z| datum.to_geographic("plan position", x, y, z).ok();
        for position in std::iter::once(&mut self.start).chain(self.departure.as_mut()) {
            position.geographic = locate(position.x, position.y, position.z);
        }
        for waypoint in &mut self.waypoints {
            waypoint.geographic = locate(waypoint.x, waypoint.y, waypoint.z);
        }
        self
    }
}
