//! The node's view of the UAV in flight: the newest accepted `uav_state`, what it means for the
//! next plan (the clusters still to visit, the state to plan from) and whether it calls for a
//! replan (`docs/NODE.md`, *Missions in progress*).

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use super::cluster_set::ClusterSet;
use super::messages::{StateRef, Time, UavState as UavStateMessage};
use crate::instance::{check_in_map, FleetUav, Instance, InstanceError, PlanarPoint, UavState};

#[derive(Debug, thiserror::Error)]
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
}

/// What an accepted state changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

/// What a `Mission` has accepted, for the node's durable state (`logging::world_state`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSnapshot {
    pub latest: Option<Accepted>,
    pub accepted: u32,
}

/// The UAV's mission as the node knows it: nothing before the first `uav_state` (plans take
/// off at the base with nothing on board, as the paper's), then the newest accepted state.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    latest: Option<Accepted>,
    accepted: u32,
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
            frame_id: frame_id.to_owned(),
            map_extent_m,
        }
    }

    /// Validates and keeps `message`, unless it is older than the state already kept. A state
    /// may name clusters the node does not know: they are simply not planned.
    pub fn apply(&mut self, message: &UavStateMessage) -> Result<StateChange, StateError> {
        let frame = &message.header.frame_id;
        if !frame.is_empty() && *frame != self.frame_id {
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
        let state = UavState {
            x: message.position.x,
            y: message.position.y,
            packets_on_board: message.packets_on_board,
            age_on_board_s: message.age_on_board_s,
            oldest_age_on_board_s: message.oldest_age_on_board_s,
            energy_budget_j: None,
        };
        self.check(&state)?;
        let collected: BTreeSet<u32> = message.collected_cluster_ids.iter().copied().collect();
        let change = match &self.latest {
            Some(latest) if latest.collected == collected => StateChange::Moved,
            _ => StateChange::Collected,
        };
        self.accepted = self.accepted.wrapping_add(1).max(1);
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

    /// The instance to plan next: the known clusters not yet collected, from the newest state
    /// (before any state: every cluster, from the base), and which state that is.
    pub fn instance(
        &self,
        clusters: &ClusterSet,
        start: PlanarPoint,
    ) -> (Instance, Option<StateRef>) {
        let mut instance = clusters.instance(start);
        match &self.latest {
            None => (instance, None),
            Some(latest) => {
                instance
                    .clusters
                    .retain(|cluster| !latest.collected.contains(&cluster.id));
                instance.uav = Some(latest.state);
                (instance, Some(latest.reference))
            }
        }
    }

    /// This UAV as a member of a fleet named `id`: at its newest state (before any state: at
    /// the base with nothing on board), and which state that is.
    pub fn fleet_uav(&self, id: &str) -> (FleetUav, Option<StateRef>) {
        let mut uav = FleetUav {
            id: id.to_owned(),
            x: None,
            y: None,
            base: None,
            packets_on_board: 0,
            age_on_board_s: 0.0,
            oldest_age_on_board_s: 0.0,
            energy_budget_j: None,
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
        }
    }

    /// Takes `snapshot` back, validated as a fresh state would be (frame aside: a snapshot
    /// keeps no frame); a state that fails leaves the mission as it was.
    pub fn restore(&mut self, snapshot: MissionSnapshot) -> Result<(), StateError> {
        if let Some(latest) = &snapshot.latest {
            self.check(&latest.state)?;
        }
        self.latest = snapshot.latest;
        self.accepted = snapshot.accepted;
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
        }
    }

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
        let (before, reference) = mission.instance(&known, origin);
        assert_eq!(
            (before.clusters.len(), before.uav, reference),
            (3, None, None)
        );

        assert_eq!(
            mission.apply(&state(5, 50.0, &[2, 99])).unwrap(),
            StateChange::Collected
        );
        let (during, reference) = mission.instance(&known, origin);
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
        assert_eq!(mission.instance(&known, origin).1.unwrap().seq, 3);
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
}
