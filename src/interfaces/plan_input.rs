//! What the node plans from and what it announces, for one UAV or a fleet: a `PlanInput` (the
//! instance, the parameters, the state each UAV is planned from, the fleet UAVs left out),
//! planned by the `KeptPlanner` into a `FleetPlan` (one UAV's too), and each UAV's part of it
//! (`UavPart`: the plan, the clusters it flies over, its state), which the node publishes and
//! `replay` compares. Both use these, so a replay checks exactly what the node sent.

use serde::{Deserialize, Serialize};

use super::messages::{FleetPlan as FleetPlanMessage, Header, StateRef};
use crate::instance::{FleetUav, Instance};
use crate::params::Params;
use crate::plan::fleet::{FleetPlan, UavPlan};
use crate::plan::{plan_reusing, OnImproving, Plan, Planner};
use crate::progress::Progress;

/// One plan's inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanInput {
    /// The clusters still to visit; in fleet mode its `uavs` are the UAVs planned.
    pub instance: Instance,
    pub params: Params,
    /// The `uav_state` each planned UAV is planned from: one entry for a single UAV, one per
    /// `instance.uavs` for a fleet (`None`: no state yet, from its base).
    pub uav_states: Vec<Option<StateRef>>,
    /// Fleet mode: the UAVs left out because their state stopped arriving.
    pub lost: Vec<LostUav>,
}

/// A fleet UAV left out of a plan, as last seen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LostUav {
    pub uav: FleetUav,
    pub state: Option<StateRef>,
}

/// One UAV's part of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct UavPart {
    /// Its fleet name; empty for the single UAV of a node without a fleet.
    pub uav: String,
    pub plan: Plan,
    /// The clusters it was given (for its markers), from its state.
    pub instance: Instance,
    pub state: Option<StateRef>,
}

/// The planner, kept while the parameters stay the same (a learned strategy then loads its
/// model once).
#[derive(Default)]
pub struct KeptPlanner {
    kept: Option<Planner>,
}

impl KeptPlanner {
    /// Plans `input`; every failure, a solver's panic included, is a `failed` plan.
    pub fn plan(&mut self, input: &PlanInput) -> FleetPlan {
        self.plan_anytime(input, None)
    }

    /// `plan`, and with `on_improving`, anytime (`input.params.anytime_checkpoints` > 0): a
    /// single UAV's improving plans go to it while the search goes on (`Planner::plan_anytime`;
    /// `Break` stops the search). A fleet's plan is only ever final.
    pub fn plan_anytime(
        &mut self,
        input: &PlanInput,
        on_improving: Option<OnImproving<'_>>,
    ) -> FleetPlan {
        plan_reusing(
            &mut self.kept,
            &input.params,
            &input.instance,
            &Progress::hidden(),
            on_improving.filter(|_| input.params.planner.anytime_checkpoints > 0),
        )
    }
}

/// Why a lost UAV's plan has no waypoints.
fn lost_reason(timeout_s: f64) -> String {
    format!(
        "no uav_state for {timeout_s} s (fleet_state_timeout_s): its clusters went to the other \
         UAVs until its state arrives again"
    )
}

impl PlanInput {
    /// Every UAV's part of `fleet`, this input's plan: the planned ones in order, then the lost
    /// ones, each with a plan without waypoints that says why. A single UAV's part is the
    /// whole instance.
    pub(crate) fn parts(&self, fleet: &FleetPlan) -> Vec<UavPart> {
        if self.instance.uavs.is_none() {
            let single = |uav: &UavPlan| UavPart {
                uav: uav.uav.clone(),
                plan: uav.plan.clone(),
                instance: self.instance.clone(),
                state: self.uav_states.first().copied().flatten(),
            };
            return fleet.plans.iter().map(single).collect();
        }
        let planned = fleet.plans.iter().enumerate().map(|(k, uav)| {
            let visited = |id: u32| uav.plan.waypoints.iter().any(|w| w.cluster_id == id);
            let share: Vec<usize> = (0..self.instance.clusters.len())
                .filter(|&c| visited(self.instance.clusters[c].id))
                .collect();
            UavPart {
                uav: uav.uav.clone(),
                plan: uav.plan.clone(),
                instance: crate::plan::fleet::share_instance(&self.instance, k, &share),
                state: self.uav_states.get(k).copied().flatten(),
            }
        });
        let reason = lost_reason(self.params.node.fleet_state_timeout_s);
        let lost = self.lost.iter().map(|lost| {
            let instance = Instance {
                datum: self.instance.datum,
                start: lost.uav.base_or(self.instance.start),
                clusters: Vec::new(),
                uav: lost.uav.state(self.instance.start),
                uavs: None,
            };
            UavPart {
                uav: lost.uav.id.clone(),
                plan: Plan::withdrawn(&fleet.strategy, &instance, &self.params, &reason),
                instance,
                state: lost.state,
            }
        });
        planned.chain(lost).collect()
    }

    /// The `FleetPlan` message of `fleet`, this input's plan, when the input is a fleet's.
    pub(crate) fn fleet_summary(
        &self,
        fleet: &FleetPlan,
        header: Header,
        plan_seq: u32,
    ) -> Option<FleetPlanMessage> {
        self.instance.uavs.as_ref()?;
        let lost: Vec<String> = self.lost.iter().map(|l| l.uav.id.clone()).collect();
        Some(FleetPlanMessage::from_fleet_plan(
            fleet,
            header,
            plan_seq,
            &self.uav_states,
            &lost,
        ))
    }
}
