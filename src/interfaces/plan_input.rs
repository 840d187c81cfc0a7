//! What the node plans from and what it announces, for one UAV or a fleet: a `PlanInput` (the
//! instance, the parameters, the state each UAV is planned from, the fleet UAVs left out),
//! planned by the `KeptPlanner` into an `Outcome`, and each UAV's part of it (`UavPart`: the plan, the
//! clusters it flies over, its state), which the node publishes and `replay` compares. Both
//! use these, so a replay checks exactly what the node sent.

use serde::{Deserialize, Serialize};

use super::messages::{FleetPlan as FleetPlanMessage, Header, StateRef};
use crate::instance::{FleetUav, Instance};
use crate::params::Params;
use crate::plan::fleet::FleetPlan;
use crate::plan::{plan_reusing, OnImproving, Plan, PlanStatus, Planner};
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

/// A planned input: one UAV's plan, or a fleet's.
#[derive(Debug, Clone, PartialEq)]
// Exhaustive on purpose: callers handle every case (single or fleet), and a new one should
// make their matches fail to compile.
pub enum Outcome {
    Single(Plan),
    Fleet(FleetPlan),
}

impl Outcome {
    /// The plan's status (a fleet's: the worst of its UAVs').
    pub fn status(&self) -> PlanStatus {
        match self {
            Outcome::Single(plan) => plan.status,
            Outcome::Fleet(fleet) => fleet.status,
        }
    }

    /// Why, when the status is not `ok`.
    pub fn reason(&self) -> Option<&str> {
        match self {
            Outcome::Single(plan) => plan.reason.as_deref(),
            Outcome::Fleet(fleet) => fleet.reason.as_deref(),
        }
    }
}

/// One UAV's part of an outcome.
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
    pub fn plan(&mut self, input: &PlanInput) -> Outcome {
        self.plan_anytime(input, None)
    }

    /// `plan`, and with `on_improving`, anytime (`input.params.anytime_checkpoints` > 0): a
    /// single UAV's improving plans go to it while the search goes on (`Planner::plan_anytime`;
    /// `Break` stops the search). A fleet's plan is only ever final.
    pub fn plan_anytime(
        &mut self,
        input: &PlanInput,
        on_improving: Option<OnImproving<'_>>,
    ) -> Outcome {
        let planned = plan_reusing(
            &mut self.kept,
            &input.params,
            &input.instance,
            &Progress::hidden(),
            on_improving.filter(|_| input.params.anytime_checkpoints > 0),
        );
        match input.instance.uavs {
            Some(_) => Outcome::Fleet(planned),
            None => Outcome::Single(
                (planned.into_single()).expect("an instance without `uavs` is a fleet of one"),
            ),
        }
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
    /// Every UAV's part of `outcome`: the planned ones in order, then the lost ones, each with
    /// a plan without waypoints that says why.
    pub(crate) fn parts(&self, outcome: &Outcome) -> Vec<UavPart> {
        let fleet = match outcome {
            Outcome::Single(plan) => {
                return vec![UavPart {
                    uav: String::new(),
                    plan: plan.clone(),
                    instance: self.instance.clone(),
                    state: self.uav_states.first().copied().flatten(),
                }]
            }
            Outcome::Fleet(fleet) => fleet,
        };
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
        let reason = lost_reason(self.params.fleet_state_timeout_s);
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

    /// The `FleetPlan` summary of a fleet outcome.
    pub(crate) fn fleet_summary(
        &self,
        outcome: &Outcome,
        header: Header,
        plan_seq: u32,
    ) -> Option<FleetPlanMessage> {
        let Outcome::Fleet(fleet) = outcome else {
            return None;
        };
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
