//! One UAV as the session knows it: its mission, when it last spoke, whether it is lost.

use std::time::{Duration, Instant};

use crate::interfaces::mission::Mission;
use crate::params::Params;

pub(super) struct UavMission {
    /// Its fleet name (`/<name>/uav_state`); empty for the node's own UAV.
    pub name: String,
    pub mission: Mission,
    /// When its last state was accepted.
    pub last_state: Option<Instant>,
    /// Fleet mode: left out of plans, its state having stopped arriving.
    pub lost: bool,
    /// The energy it had left (J) when the last plan was posted, if it had reported any.
    pub planned_with_energy_j: Option<f64>,
}

impl UavMission {
    /// Before its first state.
    pub fn new(name: String, params: &Params) -> Self {
        Self {
            name,
            mission: Mission::new(&params.node.frame_id, params.model.map_extent_m),
            last_state: None,
            lost: false,
            planned_with_energy_j: None,
        }
    }

    /// `" of <name>"` in a log line; nothing for the node's own UAV.
    pub fn whose(&self) -> String {
        match self.name.as_str() {
            "" => String::new(),
            name => format!(" of {name}"),
        }
    }

    /// When it counts as lost with `timeout` (`None`: it cannot be).
    pub(crate) fn lost_at(&self, timeout: Option<Duration>) -> Option<Instant> {
        Some(self.last_state? + timeout?)
    }

    /// Whether its newest energy calls for a replan: budgets are on (`battery_capacity_j`),
    /// and the energy is its first, or moved by `battery_replan_fraction` of the capacity since
    /// the last plan (a UAV that spends faster than planned, in wind, drops clusters early).
    pub(crate) fn energy_replan_due(&self, params: &Params) -> bool {
        let capacity_j = params.node.battery_capacity_j;
        match (
            self.planned_with_energy_j,
            self.mission.energy_remaining_j(),
        ) {
            _ if capacity_j <= 0.0 => false,
            (_, None) => false,
            (None, Some(_)) => true,
            (Some(planned_j), Some(now_j)) => {
                (planned_j - now_j).abs() >= params.node.battery_replan_fraction * capacity_j
            }
        }
    }
}
