//! The PX4 bridge: flies the node's plans with PX4 over its uXRCE-DDS topics, with no DDS,
//! no threads and no clock inside (the node carries its outputs out, as the session's).
//!
//! `messages` are PX4 v1.18's types; `frames` maps PX4's NED about its EKF origin to the
//! planner's frame and back; `vehicle` turns telemetry into the `uav_state` and
//! `battery_state` the session plans from (clusters collected by hovering, energy left);
//! `offboard` streams setpoints and sends commands. `simulated_vehicle` is a kinematic PX4
//! for tests and the demo. Modes (parameter `px4_bridge`): `monitor` only listens (another
//! executor flies, e.g. PX4's own mission from the exported `.plan`); `offboard` also flies.

pub mod frames;
pub mod messages;
pub mod offboard;
pub mod simulated_vehicle;
pub mod topics;
pub mod vehicle;

#[cfg(test)]
mod tests;

use std::time::{Duration, Instant};

use self::messages::{
    BatteryStatus, VehicleCommandAck, VehicleLandDetected, VehicleLocalPosition, VehicleStatus,
};
use self::offboard::{Offboard, Order, Phase};
use self::vehicle::{Heard, Vehicle, VehicleConfig};
use crate::geo::Datum;
use crate::interfaces::messages::{BatteryState, Plan, UavState};
use crate::params::{Params, Px4Bridge};
use crate::session::Level;

/// How often a position-only `uav_state` and a `battery_state` go to the session.
pub(crate) const STATE_PERIOD: Duration = Duration::from_secs(1);

/// One message from PX4's `/fmu/out` topics.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Telemetry {
    Position(VehicleLocalPosition),
    Status(VehicleStatus),
    Battery(BatteryStatus),
    LandDetected(VehicleLandDetected),
    Ack(VehicleCommandAck),
}

/// What the bridge asks the node to do, in order.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum BridgeOutput {
    /// Hand the session this state of the bridge's UAV (`Input::State`).
    State(UavState),
    /// Hand the session this battery state (`Input::Battery`).
    Battery(BatteryState),
    /// Send PX4 this (offboard mode only).
    Order(Order),
    Log(Level, String),
    /// No datum was set: PX4's origin is the datum from now on (set the parameters).
    AdoptDatum(Datum),
}

/// The bridge to one vehicle.
pub struct Bridge {
    mode: Px4Bridge,
    vehicle: Vehicle,
    offboard: Option<Offboard>,
    next_state_at: Instant,
    next_setpoint_at: Instant,
    /// The last refusal said (a stream of the same fault is said once).
    last_refusal: Option<String>,
    pub refusals: u64,
    pub telemetry_heard: u64,
}

impl Bridge {
    /// The bridge `params` configure (`None` with `px4_bridge: off`).
    pub fn from_params(params: &Params, now: Instant) -> Option<Self> {
        let datum = params.datum().ok().flatten();
        let config = VehicleConfig {
            datum,
            geodesy: params.node.geodesy,
            frame_id: params.node.frame_id.clone(),
            height_m: params.model.height_m,
            acceptance_radius_m: params.node.px4_acceptance_radius_m,
            node_collection_time_s: params.model.node_collection_time_s,
        };
        match params.node.px4_bridge {
            Px4Bridge::Off => None,
            mode => Some(Self::new(mode, config, now)),
        }
    }

    pub fn new(mode: Px4Bridge, config: VehicleConfig, now: Instant) -> Self {
        Self {
            mode,
            vehicle: Vehicle::new(config, now),
            offboard: (mode == Px4Bridge::Offboard).then(Offboard::default),
            next_state_at: now,
            next_setpoint_at: now,
            last_refusal: None,
            refusals: 0,
            telemetry_heard: 0,
        }
    }

    pub fn mode(&self) -> Px4Bridge {
        self.mode
    }

    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// Where the flight is (offboard mode), for `/diagnostics`.
    pub fn phase(&self) -> Option<&Phase> {
        self.offboard.as_ref().map(|offboard| &offboard.phase)
    }

    /// Commands sent and failed (refused or unanswered), for `/diagnostics`.
    pub(crate) fn command_counts(&self) -> (u64, u64) {
        self.offboard
            .as_ref()
            .map_or((0, 0), |o| (o.commands_sent, o.commands_failed))
    }

    /// Follows the newest plan for this vehicle.
    pub fn plan(&mut self, plan: &Plan) {
        self.vehicle.follow(plan);
    }

    /// Goes on with the mission a restarted node restored (its newest accepted state).
    pub fn resume(&mut self, mission: &crate::interfaces::mission::MissionSnapshot, now: Instant) {
        if let Some(latest) = &mission.latest {
            let collected = latest.collected.iter().copied().collect();
            self.vehicle.resume(collected, &latest.state, now);
        }
    }

    /// `~/clear`: a new mission (a flight that was released or landed may start again).
    pub fn clear(&mut self) {
        self.vehicle.clear();
        if let Some(offboard) = self.offboard.as_mut() {
            if matches!(offboard.phase, Phase::Landed | Phase::Released { .. }) {
                *offboard = Offboard::default();
            }
        }
    }

    /// Takes one telemetry message at `now`.
    pub(crate) fn telemetry(&mut self, message: Telemetry, now: Instant) -> Vec<BridgeOutput> {
        self.telemetry_heard += 1;
        let mut outputs = Vec::new();
        let heard = match message {
            Telemetry::Position(position) => self.vehicle.position(position, now),
            Telemetry::Status(status) => self.vehicle.status(status),
            Telemetry::Battery(battery) => self.vehicle.battery(battery),
            Telemetry::LandDetected(landed) => self.vehicle.land_detected(landed),
            Telemetry::Ack(ack) => {
                let logs = match self.offboard.as_mut() {
                    Some(offboard) => offboard.ack(&ack, now),
                    None => Vec::new(),
                };
                outputs.extend(
                    logs.into_iter()
                        .map(|(level, text)| BridgeOutput::Log(level, text)),
                );
                Heard::default()
            }
        };
        self.heard(heard, now, &mut outputs);
        outputs
    }

    fn heard(&mut self, heard: Heard, now: Instant, outputs: &mut Vec<BridgeOutput>) {
        if let Some(datum) = heard.adopted_datum {
            outputs.push(BridgeOutput::Log(
                Level::Info,
                format!(
                    "no datum set: PX4's EKF origin {:.7}, {:.7}, {:.1} m is the datum",
                    datum.latitude_deg, datum.longitude_deg, datum.altitude_m
                ),
            ));
            outputs.push(BridgeOutput::AdoptDatum(datum));
        }
        if heard.origin_reset {
            outputs.push(BridgeOutput::Log(
                Level::Info,
                "PX4's EKF reset its local position: the mission is placed through the new \
                 origin"
                    .into(),
            ));
        }
        match heard.refused {
            Some(reason) => {
                self.refusals += 1;
                if self.last_refusal.as_ref() != Some(&reason) {
                    outputs.push(BridgeOutput::Log(
                        Level::Warn,
                        format!("{reason}; the last good telemetry is kept"),
                    ));
                    self.last_refusal = Some(reason);
                }
            }
            None => self.last_refusal = None,
        }
        if let Some(cluster_id) = heard.collected {
            outputs.push(BridgeOutput::Log(
                Level::Info,
                format!("cluster {cluster_id} collected"),
            ));
            outputs.extend(self.vehicle.uav_state(now).map(BridgeOutput::State));
            self.next_state_at = now + STATE_PERIOD;
        }
    }

    /// When the bridge must tick next.
    pub fn next_tick(&self) -> Instant {
        match self.offboard {
            Some(_) => self.next_setpoint_at.min(self.next_state_at),
            None => self.next_state_at,
        }
    }

    /// Streams setpoints (offboard mode) and hands the session the state and battery when
    /// their period is due.
    pub fn tick(&mut self, now: Instant) -> Vec<BridgeOutput> {
        let mut outputs = Vec::new();
        if let Some(offboard) = self.offboard.as_mut() {
            if now >= self.next_setpoint_at {
                self.next_setpoint_at = now + offboard::SETPOINT_PERIOD;
                let (orders, logs) = offboard.tick(&self.vehicle, now);
                outputs.extend(
                    logs.into_iter()
                        .map(|(level, text)| BridgeOutput::Log(level, text)),
                );
                outputs.extend(orders.into_iter().map(BridgeOutput::Order));
            }
        }
        if now >= self.next_state_at {
            self.next_state_at = now + STATE_PERIOD;
            outputs.extend(self.vehicle.uav_state(now).map(BridgeOutput::State));
            outputs.extend(self.vehicle.battery_state().map(BridgeOutput::Battery));
        }
        outputs
    }
}
