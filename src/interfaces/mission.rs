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
            capacity_j: params.battery_capacity_j,
            reserve_fraction: params.battery_reserve_fraction,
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
    pub fn remaining_j(&self, message: &BatteryState) -> Result<f64, BatteryError> {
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
    pub fn apply_battery(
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
    pub fn fleet_uav(&self, id: &str, battery: &Battery) -> (FleetUav, Option<StateRef>) {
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

    pub fn snapshot(&self) -> MissionSnapshot {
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
mod tests {
    use super::*;
    use crate::interfaces::messages::{ClusterReport, Header, Point};

    fn state(sec: i32, x: f64, collected: &[u32]) -> UavStateMessage {
        UavStateMessage {
            header: Header {
                stamp: Time { sec, nanosec: 0 },
                frame_id: "map".to_owned(),
            },
            position: Point { x, y: 0.0, z: 0.0 },
            collected_cluster_ids: collected.to_vec(),
            packets_on_board: 10,
            age_on_board_s: 100.0,
            oldest_age_on_board_s: 20.0,
            energy_remaining_j: f64::NAN,
        }
    }

    const UNLIMITED: Battery = Battery {
        capacity_j: 0.0,
        reserve_fraction: 0.2,
    };

    fn clusters(ids: &[u32]) -> ClusterSet {
        let mut set = ClusterSet::new("map", 100, 1e6);
        for &id in ids {
            let report = ClusterReport {
                cluster_id: id,
                position: Point {
                    x: f64::from(id) * 100.0,
                    y: 0.0,
                    z: 0.0,
                },
                node_count: 5,
                ..ClusterReport::default()
            };
            set.apply(&report).unwrap();
        }
        set
    }

    #[test]
    fn collected_clusters_leave_the_plan_and_only_their_change_replans() {
        let origin = PlanarPoint { x: 0.0, y: 0.0 };
        let known = clusters(&[1, 2, 3]);
        let mut mission = Mission::new("map", 1e6);
        let (before, reference) = mission.instance(&known, origin, &UNLIMITED);
        assert_eq!(
            (before.clusters.len(), before.uav, reference),
            (3, None, None)
        );

        assert_eq!(
            mission.apply(&state(5, 50.0, &[2, 99])).unwrap(),
            StateChange::Collected
        );
        let (during, reference) = mission.instance(&known, origin, &UNLIMITED);
        let ids: Vec<u32> = during.clusters.iter().map(|c| c.id).collect();
        assert_eq!(ids, vec![1, 3]);
        assert_eq!(during.uav.unwrap().x, 50.0);
        assert_eq!(reference.unwrap().seq, 1);

        // Same collected set, in another order, further along: no replan needed.
        assert_eq!(
            mission.apply(&state(5, 60.0, &[99, 2])).unwrap(),
            StateChange::Moved
        );
        assert_eq!(
            mission.apply(&state(6, 70.0, &[2, 99, 3])).unwrap(),
            StateChange::Collected
        );
        assert_eq!(mission.accepted(), 3);
        assert_eq!(
            mission.instance(&known, origin, &UNLIMITED).1.unwrap().seq,
            3
        );
    }

    #[test]
    fn bad_and_older_states_change_nothing() {
        let mut mission = Mission::new("map", 1e6);
        mission.apply(&state(10, 50.0, &[1])).unwrap();
        let kept = mission.clone();
        let older = mission.apply(&state(9, 60.0, &[])).unwrap_err();
        assert!(older.to_string().contains("older"), "{older}");
        let mut far = state(11, 2e6, &[]);
        let outside = mission.apply(&far).unwrap_err();
        assert!(outside.to_string().contains("uav.x = 2000000"), "{outside}");
        far.position.x = f64::NAN;
        assert!(mission
            .apply(&far)
            .unwrap_err()
            .to_string()
            .contains("finite"));
        let mut negative = state(11, 0.0, &[]);
        negative.age_on_board_s = -1.0;
        let message = mission.apply(&negative).unwrap_err().to_string();
        assert!(
            message.contains("uav_state.age_on_board_s = -1"),
            "{message}"
        );
        let mut framed = state(11, 0.0, &[]);
        framed.header.frame_id = "odom".to_owned();
        assert!(matches!(
            mission.apply(&framed),
            Err(StateError::Frame { .. })
        ));
        assert_eq!(mission, kept);
    }

    #[test]
    fn a_geographic_state_is_placed_through_the_datum() {
        let datum = Datum::new(47.397742, 8.545594, 488.0, crate::geo::Geodesy::Px4Aeqd).unwrap();
        let mut mission = Mission::new("map", 1e6);
        let mut located = state(10, 47.41, &[1]);
        located.header.frame_id = super::super::cluster_set::GEOGRAPHIC_FRAME_ID.to_owned();
        located.position.y = 8.56;
        let refused = mission.apply(&located).unwrap_err().to_string();
        assert!(
            refused.starts_with("uav_state: header.frame_id \"wgs84\""),
            "{refused}"
        );
        assert_eq!(mission.accepted(), 0);
        mission.apply_located(&located, Some(&datum)).unwrap();
        let (instance, _) =
            mission.instance(&clusters(&[]), PlanarPoint { x: 0.0, y: 0.0 }, &UNLIMITED);
        let uav = instance.uav.unwrap();
        assert!(
            (uav.x - 1084.064).abs() < 5e-4 && (uav.y - 1363.128).abs() < 5e-4,
            "{uav:?}"
        );
    }

    fn battery_message(percentage: f32, charge: f32, voltage: f32) -> BatteryState {
        BatteryState {
            percentage,
            charge,
            voltage,
            present: true,
            ..BatteryState::default()
        }
    }

    #[test]
    fn battery_states_give_energy_as_the_message_defines_it() {
        let battery = Battery {
            capacity_j: 3.6e5,
            reserve_fraction: 0.2,
        };
        let nan = f32::NAN;
        let energy = |m: BatteryState| battery.remaining_j(&m);
        assert_eq!(energy(battery_message(0.5, nan, nan)), Ok(1.8e5));
        // percentage first; charge (Ah) x voltage (V) when it is not measured.
        assert_eq!(energy(battery_message(0.5, 2.0, 25.0)), Ok(1.8e5));
        assert_eq!(energy(battery_message(nan, 2.0, 25.0)), Ok(1.8e5));
        assert_eq!(
            energy(battery_message(nan, nan, 25.0)),
            Err(BatteryError::Unmeasured)
        );
        let percent = energy(battery_message(50.0, nan, nan))
            .unwrap_err()
            .to_string();
        assert!(
            percent.contains("percentage = 50: must lie in 0..=1"),
            "{percent}"
        );
        let negative = energy(battery_message(nan, -1.0, 25.0))
            .unwrap_err()
            .to_string();
        assert!(negative.contains("charge = -1"), "{negative}");
        let absent = BatteryState {
            present: false,
            ..battery_message(0.5, nan, nan)
        };
        assert_eq!(energy(absent), Err(BatteryError::NotPresent));
        // Without a capacity a percentage says nothing in joules.
        let unlimited = Battery {
            capacity_j: 0.0,
            ..battery
        };
        assert!(matches!(
            unlimited.remaining_j(&battery_message(0.5, nan, nan)),
            Err(BatteryError::NoCapacity { .. })
        ));
        assert_eq!(
            unlimited.remaining_j(&battery_message(0.5, 2.0, 25.0)),
            Ok(1.8e5)
        );
    }

    #[test]
    fn the_budget_is_the_newest_energy_less_the_reserve() {
        let battery = Battery {
            capacity_j: 1000.0,
            reserve_fraction: 0.2,
        };
        let known = clusters(&[1, 2]);
        let origin = PlanarPoint { x: 0.0, y: 0.0 };
        let mut mission = Mission::new("map", 1e6);
        // Before any report: a full battery, from the base.
        let (instance, _) = mission.instance(&known, origin, &battery);
        assert_eq!(instance.uav.unwrap().energy_budget_j, Some(800.0));
        let (unlimited, _) = mission.instance(
            &known,
            origin,
            &Battery {
                capacity_j: 0.0,
                ..battery
            },
        );
        assert_eq!(unlimited.uav, None);
        // A state's energy, then a battery report: the newest wins.
        let mut reported = state(1, 50.0, &[1]);
        reported.energy_remaining_j = 700.0;
        mission.apply(&reported).unwrap();
        assert_eq!(mission.budget_j(&battery), Some(500.0));
        let nan = f32::NAN;
        mission
            .apply_battery(&battery_message(0.3, nan, nan), &battery)
            .unwrap();
        assert!((mission.budget_j(&battery).unwrap() - 100.0).abs() < 1e-3);
        // NaN in a state keeps what is known; below the reserve the budget is zero.
        mission.apply(&state(2, 60.0, &[1])).unwrap();
        assert!((mission.budget_j(&battery).unwrap() - 100.0).abs() < 1e-3);
        mission
            .apply_battery(&battery_message(0.1, nan, nan), &battery)
            .unwrap();
        assert_eq!(mission.budget_j(&battery), Some(0.0));
        let (instance, _) = mission.instance(&known, origin, &battery);
        let uav = instance.uav.unwrap();
        assert_eq!((uav.x, uav.energy_budget_j), (60.0, Some(0.0)));
        // A bad energy is refused by name and changes nothing.
        let kept = mission.clone();
        let mut bad = state(3, 70.0, &[1]);
        bad.energy_remaining_j = -5.0;
        let message = mission.apply(&bad).unwrap_err().to_string();
        assert!(
            message.contains("uav_state.energy_remaining_j = -5"),
            "{message}"
        );
        assert_eq!(mission, kept);
        // The energy survives a snapshot.
        let mut restored = Mission::new("map", 1e6);
        restored.restore(mission.snapshot()).unwrap();
        assert_eq!(restored.budget_j(&battery), mission.budget_j(&battery));
    }
}
