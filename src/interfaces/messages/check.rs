//! A plan message checked as the planner checks its own plans: a peer that receives a plan (a
//! test, a ground station reading a recording) needs no copy of the model to trust it.

use super::Plan;
use crate::instance::Instance;
use crate::params::Params;
use crate::plan::{Discrepancy, Plan as PlanJson, PlanStatus, Position, Precision, Waypoint};

impl Plan {
    /// `plan::Plan::check_against` for the message: every cluster of `instance` visited once
    /// but those skipped, each hover point in its disk at the flight height, every figure the
    /// model's (durations to the message's nanosecond), the departure the instance's UAV state
    /// (a plan from a `uav_state` has a nonzero `uav_state_seq`) and the budget the instance's.
    pub fn check_against(&self, instance: &Instance, params: &Params) -> Result<(), Discrepancy> {
        self.as_planned()?
            .check_to(Precision::Message, instance, params)
    }

    /// The plan of the planning core that this message was made from, but its effective
    /// energy and geography, which the check does not read.
    fn as_planned(&self) -> Result<PlanJson, Discrepancy> {
        let status = [
            PlanStatus::Ok,
            PlanStatus::NoClusters,
            PlanStatus::Infeasible,
            PlanStatus::Failed,
            PlanStatus::Partial,
        ]
        .into_iter()
        .find(|&status| Self::status_code(status) == self.status)
        .ok_or(Discrepancy::UnknownStatus { code: self.status })?;
        let position = |p: &super::Point| Position {
            x: p.x,
            y: p.y,
            z: p.z,
            geographic: None,
        };
        let known = |value: f64| (!value.is_nan()).then_some(value);
        Ok(PlanJson {
            status,
            strategy: self.strategy.clone(),
            datum: None,
            start: position(&self.start),
            departure: (self.uav_state_seq != 0).then(|| position(&self.departure)),
            waypoints: (self.waypoints.iter())
                .map(|w| Waypoint {
                    cluster_id: w.cluster_id,
                    x: w.position.x,
                    y: w.position.y,
                    z: w.position.z,
                    geographic: None,
                    hover_duration: w.hover_duration.as_secs_f64(),
                    time_from_start: w.time_from_start.as_secs_f64(),
                    node_count: w.node_count,
                })
                .collect(),
            total_aoi: self.total_aoi,
            oldest_aoi: self.oldest_aoi,
            mission_time: self.mission_time,
            energy: self.energy,
            effective_energy: f64::NAN,
            planning_time: self.planning_time.as_secs_f64(),
            energy_budget_j: known(self.energy_budget_j),
            energy_margin_j: known(self.energy_margin_j),
            skipped_cluster_ids: self.skipped_cluster_ids.clone(),
            reason: (!self.reason.is_empty()).then(|| self.reason.clone()),
        })
    }
}
