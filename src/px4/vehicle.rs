//! The vehicle as PX4's telemetry shows it: each message checked (bad ones refused with the
//! reason, the last good value kept), the position in the planner's frame, and the mission as
//! flown: which clusters it has collected (hovered within the acceptance radius of the hover
//! point for the planned duration) and what it carries. From these the bridge writes the
//! `uav_state` and `battery_state` the session plans from.

use std::time::{Duration, Instant};

use crate::geo::Datum;
use crate::interfaces::messages::{self, BatteryState, Header, Plan, Time, UavState, Waypoint};
use crate::interfaces::on_board::OnBoard;
use crate::px4::frames::{self, PlannerPosition, Px4Origin};
use crate::px4::messages::{
    BatteryStatus, VehicleLandDetected, VehicleLocalPosition, VehicleStatus, ARMING_STATE_ARMED,
};

/// What the vehicle model needs from the node's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleConfig {
    /// The planner's datum; `None`: PX4's first origin becomes it.
    pub datum: Option<Datum>,
    /// The geodesy of an adopted datum.
    pub geodesy: crate::geo::Geodesy,
    pub frame_id: String,
    /// H: the flight height above the datum (m).
    pub height_m: f64,
    /// Within this distance of a hover point (3-D, m) the UAV hovers there.
    pub acceptance_radius_m: f64,
    /// tau: the time between two packets sampled (s).
    pub node_collection_time_s: f64,
}

/// The planned stops the vehicle follows: the newest plan's, less what it has collected.
#[derive(Debug, Clone, Default)]
struct Route {
    waypoints: Vec<Waypoint>,
    /// The landing point (the plan's start), in the planner's frame.
    landing: Option<(f64, f64)>,
}

/// A hover under way: at which cluster, since when (s on the vehicle's clock).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hover {
    cluster_id: u32,
    since_s: f64,
}

/// A position accepted from `vehicle_local_position`.
#[derive(Debug, Clone, Copy)]
pub struct Fix {
    pub message: VehicleLocalPosition,
    pub origin: Px4Origin,
    pub planner: PlannerPosition,
    /// When it arrived.
    pub at: Instant,
}

/// What happened with one telemetry message.
#[derive(Debug, Default)]
pub struct Heard {
    /// Why it was refused, if it was.
    pub refused: Option<String>,
    /// A state for the session: the vehicle collected a cluster (now, not at the next period).
    pub collected: Option<u32>,
    /// The EKF origin moved (`xy_reset_counter` or `z_reset_counter` changed).
    pub origin_reset: bool,
    /// The datum the bridge adopted from PX4's origin (none was set).
    pub adopted_datum: Option<Datum>,
}

pub struct Vehicle {
    config: VehicleConfig,
    datum: Option<Datum>,
    /// The vehicle's clock starts with the bridge (`on_board`'s times are on it).
    started: Instant,
    pub fix: Option<Fix>,
    pub status: Option<VehicleStatus>,
    pub landed: Option<bool>,
    /// The share of the battery left, 0..=1 (`None`: unknown).
    pub battery_remaining: Option<f32>,
    route: Route,
    hover: Option<Hover>,
    collected: Vec<u32>,
    on_board: OnBoard,
}

impl Vehicle {
    pub fn new(config: VehicleConfig, now: Instant) -> Self {
        Self {
            datum: config.datum,
            config,
            started: now,
            fix: None,
            status: None,
            landed: None,
            battery_remaining: None,
            route: Route::default(),
            hover: None,
            collected: Vec::new(),
            on_board: OnBoard::default(),
        }
    }

    pub fn config(&self) -> &VehicleConfig {
        &self.config
    }

    /// The planner's datum: the node's, or PX4's origin adopted.
    pub fn datum(&self) -> Option<Datum> {
        self.datum
    }

    fn clock_s(&self, now: Instant) -> f64 {
        now.saturating_duration_since(self.started).as_secs_f64()
    }

    /// Follows `plan`'s stops from now on (the clusters already collected stay collected).
    pub fn follow(&mut self, plan: &Plan) {
        self.route = Route {
            waypoints: (plan.waypoints.iter())
                .filter(|w| !self.collected.contains(&w.cluster_id))
                .cloned()
                .collect(),
            landing: Some((plan.start.x, plan.start.y)),
        };
    }

    /// Goes on with a mission a restarted node restored: `collected`, and what was on board
    /// (`state`, as of `now`).
    pub fn resume(&mut self, collected: Vec<u32>, state: &crate::instance::UavState, now: Instant) {
        self.collected = collected;
        self.on_board = OnBoard::from_state(
            state.packets_on_board,
            state.age_on_board_s,
            state.oldest_age_on_board_s,
            self.clock_s(now),
        );
    }

    /// Forgets the mission (`~/clear`): nothing collected, nothing on board, no route.
    pub fn clear(&mut self) {
        self.route = Route::default();
        self.hover = None;
        self.collected.clear();
        self.on_board = OnBoard::default();
    }

    /// The next stop to fly to, in the route's order.
    pub(crate) fn next_waypoint(&self) -> Option<&Waypoint> {
        self.route.waypoints.first()
    }

    /// Where to land when the route is flown.
    pub(crate) fn landing_point(&self) -> Option<(f64, f64)> {
        self.route.landing
    }

    pub fn armed(&self) -> bool {
        self.status
            .is_some_and(|status| status.arming_state == ARMING_STATE_ARMED)
    }

    /// A `vehicle_local_position`, checked: a valid horizontal and vertical position, finite
    /// numbers, an origin, a timestamp that does not go back.
    pub fn position(&mut self, message: VehicleLocalPosition, now: Instant) -> Heard {
        let mut heard = Heard::default();
        let refuse = |reason: String| Heard {
            refused: Some(format!("vehicle_local_position refused: {reason}")),
            ..Heard::default()
        };
        if !(message.xy_valid && message.z_valid) {
            return refuse("xy_valid or z_valid is false (no position estimate)".into());
        }
        if ![message.x, message.y, message.z]
            .iter()
            .all(|v| v.is_finite())
        {
            return refuse(format!(
                "position ({}, {}, {}) is not finite",
                message.x, message.y, message.z
            ));
        }
        if let Some(last) = &self.fix {
            if message.timestamp < last.message.timestamp {
                return refuse(format!(
                    "timestamp {} us goes back from {} us",
                    message.timestamp, last.message.timestamp
                ));
            }
        }
        let Some(origin) = Px4Origin::of(&message) else {
            return refuse("no EKF origin (xy_global or z_global is false)".into());
        };
        let datum = match self.datum {
            Some(datum) => datum,
            None => match origin.datum() {
                Ok(origin_datum) => {
                    let datum = Datum {
                        geodesy: self.config.geodesy,
                        ..origin_datum
                    };
                    self.datum = Some(datum);
                    heard.adopted_datum = Some(datum);
                    datum
                }
                Err(e) => return refuse(format!("EKF origin: {e}")),
            },
        };
        let ned = [message.x, message.y, message.z].map(f64::from);
        let planner = match frames::to_planner(&datum, &origin, ned) {
            Ok(planner) => planner,
            Err(e) => return refuse(e.to_string()),
        };
        heard.origin_reset = self.fix.is_some_and(|last| {
            last.message.xy_reset_counter != message.xy_reset_counter
                || last.message.z_reset_counter != message.z_reset_counter
        });
        self.fix = Some(Fix {
            message,
            origin,
            planner,
            at: now,
        });
        heard.collected = self.hover_at(planner, now);
        heard
    }

    /// Starts, goes on with or ends a hover at `position`; the cluster collected, if the
    /// hover lasted its planned duration.
    fn hover_at(&mut self, position: PlannerPosition, now: Instant) -> Option<u32> {
        let clock_s = self.clock_s(now);
        let radius_m = self.config.acceptance_radius_m;
        let height_m = self.config.height_m;
        let within = (self.route.waypoints.iter()).position(|w| {
            let dx = w.position.x - position.x_m;
            let dy = w.position.y - position.y_m;
            let dz = height_m - position.height_m;
            (dx * dx + dy * dy + dz * dz).sqrt() <= radius_m
        });
        let Some(index) = within else {
            self.hover = None;
            return None;
        };
        let waypoint = &self.route.waypoints[index];
        let hover = match self.hover {
            Some(hover) if hover.cluster_id == waypoint.cluster_id => hover,
            _ => Hover {
                cluster_id: waypoint.cluster_id,
                since_s: clock_s,
            },
        };
        self.hover = Some(hover);
        if clock_s - hover.since_s < seconds(waypoint.hover_duration) {
            return None;
        }
        let waypoint = self.route.waypoints.remove(index);
        self.on_board.collect(
            waypoint.node_count,
            hover.since_s,
            self.config.node_collection_time_s,
        );
        self.collected.push(waypoint.cluster_id);
        self.hover = None;
        Some(waypoint.cluster_id)
    }

    pub fn status(&mut self, message: VehicleStatus) -> Heard {
        self.status = Some(message);
        Heard::default()
    }

    pub fn land_detected(&mut self, message: VehicleLandDetected) -> Heard {
        self.landed = Some(message.landed);
        Heard::default()
    }

    /// A `battery_status`: `remaining` in 0..=1, or -1 (PX4's invalid: unknown); anything
    /// else is refused and the last good value kept.
    pub fn battery(&mut self, message: BatteryStatus) -> Heard {
        if !message.connected || message.remaining == -1.0 {
            self.battery_remaining = None;
            return Heard::default();
        }
        if !(0.0..=1.0).contains(&message.remaining) {
            return Heard {
                refused: Some(format!(
                    "battery_status refused: remaining = {} is neither in 0..=1 nor -1 (invalid)",
                    message.remaining
                )),
                ..Heard::default()
            };
        }
        self.battery_remaining = Some(message.remaining);
        Heard::default()
    }

    /// The `uav_state` the session plans from, as of `now`; `None` before the first fix.
    pub fn uav_state(&self, now: Instant) -> Option<UavState> {
        let fix = self.fix?;
        let point = nalgebra::Point2::new(fix.planner.x_m, fix.planner.y_m);
        let header = Header {
            stamp: px4_stamp(fix.message.timestamp),
            frame_id: self.config.frame_id.clone(),
        };
        Some(
            self.on_board
                .state(header, point, self.clock_s(now), &self.collected),
        )
    }

    /// The `battery_state` the session budgets from; `None` while the share left is unknown.
    pub fn battery_state(&self) -> Option<BatteryState> {
        let remaining = self.battery_remaining?;
        let stamp = self
            .fix
            .map_or(Time::default(), |fix| px4_stamp(fix.message.timestamp));
        Some(BatteryState {
            header: Header {
                stamp,
                frame_id: self.config.frame_id.clone(),
            },
            percentage: remaining,
            present: true,
            ..BatteryState::default()
        })
    }

    /// PX4's clock (us since its boot) at `now`, from the newest fix.
    pub(crate) fn px4_time_us(&self, now: Instant) -> u64 {
        self.fix.map_or(0, |fix| {
            let since = now.saturating_duration_since(fix.at);
            fix.message.timestamp + since.as_micros() as u64
        })
    }

    /// How long since the last fix (`None`: none yet).
    pub(crate) fn fix_age(&self, now: Instant) -> Option<Duration> {
        self.fix.map(|fix| now.saturating_duration_since(fix.at))
    }

    /// PX4's NED of the planner's `position` about the newest fix's origin.
    pub(crate) fn ned_of(&self, position: PlannerPosition) -> Option<[f32; 3]> {
        let fix = self.fix?;
        let ned = frames::to_ned(&self.datum?, &fix.origin, position).ok()?;
        Some(ned.map(|v| v as f32))
    }
}

/// A PX4 timestamp (us since its boot) as a ROS time.
fn px4_stamp(timestamp_us: u64) -> Time {
    Time {
        sec: (timestamp_us / 1_000_000).min(i32::MAX as u64) as i32,
        nanosec: (timestamp_us % 1_000_000) as u32 * 1000,
    }
}

fn seconds(duration: messages::Duration) -> f64 {
    f64::from(duration.sec) + f64::from(duration.nanosec) * 1e-9
}
