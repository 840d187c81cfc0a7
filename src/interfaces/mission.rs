//! The node's view of the UAV in flight: the newest accepted `uav_state`, what it means for the
//! next plan (the clusters still to visit, the state to plan from) and whether it calls for a
//! replan (`docs/NODE.md`, *Missions in progress*); and the energy its battery still holds,
//! from the state or from `sensor_msgs/BatteryState`, which gives the plan its budget
//! (`docs/NODE.md`, *Energy budgets*).

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use super::cluster_set::{accepted_frame, map_position, ClusterSet, GeographicError};
use super::messages::{BatteryState, StateRef, Time, UavState as UavStateMessage};
use crate::geo::Datum;
use crate::instance::{
    check_energy_j, check_in_map, FleetUav, Instance, InstanceError, PlanarPoint, UavState,
};
use crate::limits::MAX_ENERGY_BUDGET_J;
use crate::params::Params;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StateError {
    #[error("uav_state: header.frame_id {got:?} is not the planning frame {expected:?}")]
    Frame { got: String, expected: String },
    #[error(
        "uav_state: stamp {}.{:09} s is older than the state already accepted ({}.{:09} s)",
        stamp.sec, stamp.nanosec, latest.sec, latest.nanosec
    )]
    Older { stamp: Time, latest: Time },
    #[error("uav_state: {0}")]
    Invalid(#[from] InstanceError),
    #[error("uav_state: {0}")]
    Geographic(#[from] GeographicError),
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BatteryError {
    #[error("battery_state: present is false (no battery): ignored")]
    NotPresent,
    #[error("battery_state: {field} = {value}: {reason}")]
    Invalid {
        field: &'static str,
        value: f32,
        reason: &'static str,
    },
    #[error(
        "battery_state: percentage {percentage} needs battery_capacity_j (0: unlimited), and \
         charge x voltage is not measured (NaN): no energy follows"
    )]
    NoCapacity { percentage: f32 },
    #[error(
        "battery_state: neither percentage nor charge and voltage are measured (NaN): no \
         energy follows"
    )]
    Unmeasured,
}

/// The battery every UAV carries, as the parameters configure it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Battery {
    /// Usable energy when full (J); 0: no limit.
    pub capacity_j: f64,
    /// The share of the capacity kept back on landing.
    pub reserve_fraction: f64,
}

impl Battery {
    pub fn from_params(params: &Params) -> Self {
        Self {
            capacity_j: params.node.battery_capacity_j,
            reserve_fraction: params.node.battery_reserve_fraction,
        }
    }

    /// A plan's budget with `remaining_j` in the battery (`None`: unknown, a full battery):
    /// what remains less the reserve, never below zero; `None` without a limit.
    pub fn budget_j(&self, remaining_j: Option<f64>) -> Option<f64> {
        (self.capacity_j > 0.0).then(|| {
            let remaining_j = remaining_j.unwrap_or(self.capacity_j);
            (remaining_j - self.reserve_fraction * self.capacity_j).max(0.0)
        })
    }

    /// The energy a `BatteryState` says is left (J): `percentage` x the capacity, else
    /// `charge` (Ah) x `voltage` (V); NaN is "not measured", as the message defines it.
    pub(crate) fn remaining_j(&self, message: &BatteryState) -> Result<f64, BatteryError> {
        if !message.present {
            return Err(BatteryError::NotPresent);
        }
        let invalid = |field, value, reason| BatteryError::Invalid {
            field,
            value,
            reason,
        };
        let percentage = message.percentage;
        if !percentage.is_nan() {
            if !(0.0..=1.0).contains(&percentage) {
                return Err(invalid(
                    "percentage",
                    percentage,
                    "must lie in 0..=1 (the message's range) or be NaN (not measured)",
                ));
            }
            if self.capacity_j > 0.0 {
                return Ok(f64::from(percentage) * self.capacity_j);
            }
        }
        let (charge, voltage) = (message.charge, message.voltage);
        if charge.is_nan() || voltage.is_nan() {
            return Err(match percentage.is_nan() {
                true => BatteryError::Unmeasured,
                false => BatteryError::NoCapacity { percentage },
            });
        }
        for (field, value) in [("charge", charge), ("voltage", voltage)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(invalid(
                    field,
                    value,
                    "must be finite and not negative, or NaN",
                ));
            }
        }
        let joules = f64::from(charge) * 3600.0 * f64::from(voltage);
        match joules <= MAX_ENERGY_BUDGET_J {
            true => Ok(joules),
            false => Err(invalid("charge", charge, "charge x voltage exceeds 1e12 J")),
        }
    }
}

/// Why a reported energy is refused.
const ENERGY_REMAINING_RANGE: &str =
    "must lie in 0..=1e12 J (limits::MAX_ENERGY_BUDGET_J), or be NaN (unknown)";

/// What an accepted state changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum StateChange {
    /// The first state, or the set of collected clusters changed: the plan must change.
    Collected,
    /// Only the position or what is on board moved on: the current plan still holds.
    Moved,
}

/// The newest accepted state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Accepted {
    pub reference: StateRef,
    pub state: UavState,
    pub collected: BTreeSet<u32>,
}

/// What a `Mission` has accepted, for the node's durable state (`session::world_state`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSnapshot {
    pub latest: Option<Accepted>,
    pub accepted: u32,
    /// The newest energy the UAV reported (J).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_remaining_j: Option<f64>,
}

/// The UAV's mission as the node knows it: nothing before the first `uav_state` (plans take
/// off at the base with nothing on board, as the paper's), then the newest accepted state.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    latest: Option<Accepted>,
    accepted: u32,
    /// The newest energy the UAV reported, in a state or a `BatteryState` (J).
    energy_remaining_j: Option<f64>,
    frame_id: String,
    map_extent_m: f64,
}

impl Mission {
    /// States must be in `frame_id` (an empty frame_id is taken as it) at |x|, |y| <=
    /// `map_extent_m`.
    pub fn new(frame_id: &str, map_extent_m: f64) -> Self {
        Self {
            latest: None,
            accepted: 0,
            energy_remaining_j: None,
            frame_id: frame_id.to_owned(),
            map_extent_m,
        }
    }

    /// Validates and keeps `message`, unless it is older than the state already kept. A state
    /// may name clusters the node does not know: they are simply not planned.
    pub fn apply(&mut self, message: &UavStateMessage) -> Result<StateChange, StateError> {
        self.apply_located(message, None)
    }

    /// `apply`, placing a geographic state (`cluster_set::GEOGRAPHIC_FRAME_ID`) through `datum`.
    pub fn apply_located(
        &mut self,
        message: &UavStateMessage,
        datum: Option<&Datum>,
    ) -> Result<StateChange, StateError> {
        let frame = &message.header.frame_id;
        if !accepted_frame(frame, &self.frame_id) {
            return Err(StateError::Frame {
                got: frame.clone(),
                expected: self.frame_id.clone(),
            });
        }
        let stamp = message.header.stamp;
        if let Some(latest) = &self.latest {
            let latest = latest.reference.stamp;
            if (stamp.sec, stamp.nanosec) < (latest.sec, latest.nanosec) {
                return Err(StateError::Older { stamp, latest });
            }
        }
        let (x, y) = map_position(frame, &message.position, datum)?;
        let state = UavState {
            x,
            y,
            packets_on_board: message.packets_on_board,
            age_on_board_s: message.age_on_board_s,
            oldest_age_on_board_s: message.oldest_age_on_board_s,
            energy_budget_j: None,
        };
        self.check(&state)?;
        let energy_j = message.energy_remaining_j;
        if !energy_j.is_nan() {
            check_energy_j(
                "uav_state.energy_remaining_j",
                energy_j,
                ENERGY_REMAINING_RANGE,
            )?;
        }
        let collected: BTreeSet<u32> = message.collected_cluster_ids.iter().copied().collect();
        let change = match &self.latest {
            Some(latest) if latest.collected == collected => StateChange::Moved,
            _ => StateChange::Collected,
        };
        self.accepted = self.accepted.wrapping_add(1).max(1);
        if !energy_j.is_nan() {
            self.energy_remaining_j = Some(energy_j);
        }
        self.latest = Some(Accepted {
            reference: StateRef {
                seq: self.accepted,
                stamp,
            },
            state,
            collected,
        });
        Ok(change)
    }

    /// Keeps the energy `message` says is left (the newest report wins, from a state or a
    /// `BatteryState`), and returns it (J).
    pub(crate) fn apply_battery(
        &mut self,
        message: &BatteryState,
        battery: &Battery,
    ) -> Result<f64, BatteryError> {
        let remaining_j = battery.remaining_j(message)?;
        self.energy_remaining_j = Some(remaining_j);
        Ok(remaining_j)
    }

    /// The newest energy the UAV reported (J), from a state or a `BatteryState`.
    pub fn energy_remaining_j(&self) -> Option<f64> {
        self.energy_remaining_j
    }

    /// The budget of the next plan with `battery` (`None`: no limit).
    pub fn budget_j(&self, battery: &Battery) -> Option<f64> {
        battery.budget_j(self.energy_remaining_j)
    }

    /// The instance to plan next: the known clusters not yet collected, from the newest state
    /// (before any state: every cluster, from the base) within the budget `battery` leaves,
    /// and which state that is.
    pub fn instance(
        &self,
        clusters: &ClusterSet,
        start: PlanarPoint,
        battery: &Battery,
    ) -> (Instance, Option<StateRef>) {
        let mut instance = clusters.instance(start);
        let budget_j = self.budget_j(battery);
        let reference = self.latest.as_ref().map(|latest| latest.reference);
        if let Some(latest) = &self.latest {
            instance
                .clusters
                .retain(|cluster| !latest.collected.contains(&cluster.id));
            instance.uav = Some(latest.state);
        }
        if budget_j.is_some() {
            let state = instance.uav.unwrap_or(UavState::empty_at(start));
            instance.uav = Some(UavState {
                energy_budget_j: budget_j,
                ..state
            });
        }
        (instance, reference)
    }

    /// This UAV as a member of a fleet named `id`: at its newest state (before any state: at
    /// the base with nothing on board) within the budget `battery` leaves, and which state that
    /// is.
    pub(crate) fn fleet_uav(&self, id: &str, battery: &Battery) -> (FleetUav, Option<StateRef>) {
        let mut uav = FleetUav {
            id: id.to_owned(),
            x: None,
            y: None,
            base: None,
            packets_on_board: 0,
            age_on_board_s: 0.0,
            oldest_age_on_board_s: 0.0,
            energy_budget_j: self.budget_j(battery),
        };
        let Some(latest) = &self.latest else {
            return (uav, None);
        };
        let state = latest.state;
        uav.x = Some(state.x);
        uav.y = Some(state.y);
        uav.packets_on_board = state.packets_on_board;
        uav.age_on_board_s = state.age_on_board_s;
        uav.oldest_age_on_board_s = state.oldest_age_on_board_s;
        (uav, Some(latest.reference))
    }

    /// The clusters the newest state says are collected.
    pub fn collected(&self) -> impl Iterator<Item = u32> + '_ {
        self.latest
            .iter()
            .flat_map(|latest| latest.collected.iter().copied())
    }

    /// How many states were accepted.
    pub fn accepted(&self) -> u32 {
        self.accepted
    }

    /// A state's figures and position, checked as every accepted state's are.
    fn check(&self, state: &UavState) -> Result<(), StateError> {
        state.validate("uav_state")?;
        check_in_map("uav", state.x, state.y, self.map_extent_m)?;
        Ok(())
    }

    pub(crate) fn snapshot(&self) -> MissionSnapshot {
        MissionSnapshot {
            latest: self.latest.clone(),
            accepted: self.accepted,
            energy_remaining_j: self.energy_remaining_j,
        }
    }

    /// Takes `snapshot` back, validated as a fresh state would be (frame aside: a snapshot
    /// keeps no frame); a state that fails leaves the mission as it was.
    pub fn restore(&mut self, snapshot: MissionSnapshot) -> Result<(), StateError> {
        if let Some(latest) = &snapshot.latest {
            self.check(&latest.state)?;
        }
        if let Some(energy_j) = snapshot.energy_remaining_j {
            check_energy_j("energy_remaining_j", energy_j, ENERGY_REMAINING_RANGE)?;
        }
        self.latest = snapshot.latest;
        self.accepted = snapshot.accepted;
        self.energy_remaining_j = snapshot.energy_remaining_j;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
