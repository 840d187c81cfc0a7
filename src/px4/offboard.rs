//! Offboard execution: flies the vehicle through the route by streaming position setpoints,
//! and asks PX4 for offboard mode, arming and landing with `vehicle_command`, checking every
//! answer. The order of a flight: stream setpoints where the vehicle is for `WARM_UP` (PX4
//! refuses offboard before), ask for offboard, arm, climb to H, fly each stop and hold it
//! until the vehicle model counts the cluster collected, fly to the landing point, land.
//! Whenever PX4 leaves offboard (a pilot or a failsafe took over) the bridge stops
//! commanding, for good: it never fights the pilot.

use std::time::{Duration, Instant};

use crate::px4::frames::PlannerPosition;
use crate::px4::messages::{
    command_name, command_result_name, OffboardControlMode, TrajectorySetpoint, VehicleCommand,
    VehicleCommandAck, MODE_FLAG_CUSTOM_MODE_ENABLED, NAVIGATION_STATE_OFFBOARD,
    PX4_CUSTOM_MAIN_MODE_OFFBOARD, VEHICLE_CMD_COMPONENT_ARM_DISARM, VEHICLE_CMD_DO_SET_MODE,
    VEHICLE_CMD_NAV_LAND, VEHICLE_CMD_RESULT_ACCEPTED, VEHICLE_CMD_RESULT_IN_PROGRESS,
};
use crate::px4::vehicle::Vehicle;
use crate::session::Level;

/// The setpoint stream's period (10 Hz; PX4 wants at least 2 Hz).
pub(crate) const SETPOINT_PERIOD: Duration = Duration::from_millis(100);
/// How long the stream runs before the bridge asks for offboard.
const WARM_UP: Duration = Duration::from_secs(1);
/// No position for this long: the setpoint is held and an ERROR raised.
const STALE_AFTER: Duration = Duration::from_millis(500);
/// A command unanswered this long is taken as lost.
const ACK_TIMEOUT: Duration = Duration::from_secs(1);
/// The first wait before a refused or unanswered command is sent again; it doubles up to
/// `LONGEST_RETRY`.
const FIRST_RETRY: Duration = Duration::from_secs(1);
const LONGEST_RETRY: Duration = Duration::from_secs(8);

/// Where the flight is.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Phase {
    /// Nothing to fly yet (no stop, or no position).
    Idle,
    /// Streaming setpoints where the vehicle is, since then.
    WarmingUp { since: Instant },
    /// Asking for offboard mode and arming.
    Engaging,
    /// Flying the route (the climb to H first).
    Flying,
    /// Landing asked for at the landing point.
    Landing,
    /// Landed: the route is flown.
    Landed,
    /// PX4 left offboard: the bridge commands no more.
    Released { reason: String },
}

impl Phase {
    pub fn name(&self) -> &'static str {
        match self {
            Phase::Idle => "idle",
            Phase::WarmingUp { .. } => "warming up",
            Phase::Engaging => "engaging",
            Phase::Flying => "flying",
            Phase::Landing => "landing",
            Phase::Landed => "landed",
            Phase::Released { .. } => "released",
        }
    }
}

/// What the bridge sends PX4.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Order {
    Mode(OffboardControlMode),
    Setpoint(TrajectorySetpoint),
    Command(VehicleCommand),
}

/// A command waiting for its answer, or for its next try.
#[derive(Debug, Clone)]
struct Pending {
    command: VehicleCommand,
    sent_at: Instant,
    /// Refused or unanswered: sent again then.
    retry_at: Option<Instant>,
    /// The wait before the next try after this one fails.
    next_delay: Duration,
}

#[derive(Debug)]
pub struct Offboard {
    pub phase: Phase,
    pending: Option<Pending>,
    /// The newest setpoint (held while the telemetry is stale) and its yaw (rad).
    setpoint: Option<(PlannerPosition, f32)>,
    /// Climbing to H above this point before the route.
    climb_at: Option<(f64, f64)>,
    stale: bool,
    /// Commands sent, answers refused or missing (for `/diagnostics`).
    pub commands_sent: u64,
    pub commands_failed: u64,
}

type Logs = Vec<(Level, String)>;

impl Default for Offboard {
    fn default() -> Self {
        Self {
            phase: Phase::Idle,
            pending: None,
            setpoint: None,
            climb_at: None,
            stale: false,
            commands_sent: 0,
            commands_failed: 0,
        }
    }
}

impl Offboard {
    /// One period of the stream at `now`: what to send PX4, and what to say.
    pub fn tick(&mut self, vehicle: &Vehicle, now: Instant) -> (Vec<Order>, Logs) {
        let mut orders = Vec::new();
        let mut logs = Vec::new();
        if matches!(self.phase, Phase::Released { .. } | Phase::Landed) {
            return (orders, logs);
        }
        if self.left_offboard(vehicle, &mut logs) {
            return (orders, logs);
        }
        let Some(age) = vehicle.fix_age(now) else {
            return (orders, logs);
        };
        if age > STALE_AFTER {
            if !self.stale {
                self.stale = true;
                logs.push((
                    Level::Error,
                    format!(
                        "no vehicle_local_position for {:.1} s: holding the setpoint",
                        age.as_secs_f64()
                    ),
                ));
            }
            if self.streaming() {
                self.stream(vehicle, now, &mut orders);
            }
            return (orders, logs);
        }
        if std::mem::take(&mut self.stale) {
            logs.push((Level::Info, "vehicle_local_position back".into()));
        }
        self.retry(vehicle, now, &mut orders, &mut logs);
        self.advance(vehicle, now, &mut orders, &mut logs);
        if self.streaming() {
            self.stream(vehicle, now, &mut orders);
        }
        (orders, logs)
    }

    /// PX4's answer to a command.
    pub(crate) fn ack(&mut self, ack: &VehicleCommandAck, now: Instant) -> Logs {
        let Some(pending) = self.pending.as_mut() else {
            return Vec::new();
        };
        if ack.command != pending.command.command || pending.retry_at.is_some() {
            return Vec::new();
        }
        match ack.result {
            VEHICLE_CMD_RESULT_ACCEPTED => {
                self.pending = None;
                Vec::new()
            }
            VEHICLE_CMD_RESULT_IN_PROGRESS => Vec::new(),
            refused => {
                let why = format!("PX4 refused it: {}", command_result_name(refused));
                vec![self.failed(now, &why)]
            }
        }
    }

    fn streaming(&self) -> bool {
        matches!(
            self.phase,
            Phase::WarmingUp { .. } | Phase::Engaging | Phase::Flying
        ) || (self.phase == Phase::Landing && self.pending.is_some())
    }

    /// Whether PX4 left offboard after the bridge had it (then the bridge lets go).
    fn left_offboard(&mut self, vehicle: &Vehicle, logs: &mut Logs) -> bool {
        let Some(status) = vehicle.status else {
            return false;
        };
        let had_offboard = self.phase == Phase::Flying;
        if !had_offboard || status.nav_state == NAVIGATION_STATE_OFFBOARD && vehicle.armed() {
            return false;
        }
        let reason = format!(
            "PX4 left offboard (nav_state {}, armed {}, failsafe {}): a pilot or a failsafe \
             has the vehicle; the bridge stops commanding",
            status.nav_state,
            vehicle.armed(),
            status.failsafe
        );
        logs.push((Level::Warn, reason.clone()));
        self.phase = Phase::Released { reason };
        self.pending = None;
        true
    }

    /// Moves the flight on.
    fn advance(
        &mut self,
        vehicle: &Vehicle,
        now: Instant,
        orders: &mut Vec<Order>,
        logs: &mut Logs,
    ) {
        let Some(fix) = vehicle.fix else {
            return;
        };
        let here = fix.planner;
        match self.phase {
            Phase::Idle => {
                if vehicle.next_waypoint().is_some() {
                    self.setpoint = Some((here, fix.message.heading));
                    self.phase = Phase::WarmingUp { since: now };
                }
            }
            Phase::WarmingUp { since } => {
                self.setpoint = Some((here, fix.message.heading));
                if now.saturating_duration_since(since) >= WARM_UP {
                    self.phase = Phase::Engaging;
                    self.ask_for_offboard(vehicle, now, orders);
                }
            }
            Phase::Engaging => self.engage(vehicle, now, orders, logs),
            Phase::Flying => self.fly(vehicle, here, now, orders, logs),
            Phase::Landing => {
                if vehicle.landed == Some(true) && !vehicle.armed() {
                    logs.push((Level::Info, "landed: the plan is flown".into()));
                    self.phase = Phase::Landed;
                }
            }
            Phase::Landed | Phase::Released { .. } => {}
        }
    }

    /// Engaging: asks for offboard, then arms (each once its command is done or lost); flying
    /// once PX4 is both.
    fn engage(
        &mut self,
        vehicle: &Vehicle,
        now: Instant,
        orders: &mut Vec<Order>,
        logs: &mut Logs,
    ) {
        let offboard = vehicle
            .status
            .is_some_and(|s| s.nav_state == NAVIGATION_STATE_OFFBOARD);
        // PX4's state shows a command done before (or without) its ack.
        let done = |command| match command {
            VEHICLE_CMD_DO_SET_MODE => offboard,
            VEHICLE_CMD_COMPONENT_ARM_DISARM => vehicle.armed(),
            _ => false,
        };
        if self
            .pending
            .as_ref()
            .is_some_and(|p| done(p.command.command))
        {
            self.pending = None;
        }
        if offboard && vehicle.armed() {
            logs.push((Level::Info, "offboard and armed: flying the plan".into()));
            self.phase = Phase::Flying;
            // Straight up first: the take-off (or nothing, for a vehicle at H).
            self.climb_at = vehicle.fix.map(|fix| (fix.planner.x_m, fix.planner.y_m));
        } else if self.pending.is_none() && !vehicle.armed() && offboard {
            self.send(
                vehicle,
                VEHICLE_CMD_COMPONENT_ARM_DISARM,
                [1.0, 0.0],
                now,
                orders,
            );
        } else if self.pending.is_none() && !offboard {
            self.ask_for_offboard(vehicle, now, orders);
        }
    }

    /// Flying: straight up first, then each waypoint of the plan, then the landing point, where
    /// it lands.
    fn fly(
        &mut self,
        vehicle: &Vehicle,
        here: PlannerPosition,
        now: Instant,
        orders: &mut Vec<Order>,
        logs: &mut Logs,
    ) {
        let config = vehicle.config();
        let climbed = here.height_m >= config.height_m - config.acceptance_radius_m;
        if climbed {
            self.climb_at = None;
        }
        let target = match (
            self.climb_at,
            vehicle.next_waypoint(),
            vehicle.landing_point(),
        ) {
            (Some((x_m, y_m)), _, _) => PlannerPosition {
                x_m,
                y_m,
                height_m: config.height_m,
            },
            (None, Some(waypoint), _) => PlannerPosition {
                x_m: waypoint.position.x,
                y_m: waypoint.position.y,
                height_m: config.height_m,
            },
            (None, None, Some((x_m, y_m))) => PlannerPosition {
                x_m,
                y_m,
                height_m: config.height_m,
            },
            (None, None, None) => here,
        };
        let yaw = yaw_towards(here, target).unwrap_or(self.setpoint.map_or(0.0, |(_, yaw)| yaw));
        self.setpoint = Some((target, yaw));
        let home = vehicle.next_waypoint().is_none()
            && distance_m(here, target) <= config.acceptance_radius_m
            && vehicle.landing_point().is_some();
        if home {
            logs.push((Level::Info, "at the landing point: landing".into()));
            self.phase = Phase::Landing;
            self.send(vehicle, VEHICLE_CMD_NAV_LAND, [0.0, 0.0], now, orders);
        }
    }

    /// Sends the pending command again when its retry is due.
    fn retry(&mut self, vehicle: &Vehicle, now: Instant, orders: &mut Vec<Order>, logs: &mut Logs) {
        let Some(pending) = self.pending.as_mut() else {
            return;
        };
        match pending.retry_at {
            Some(at) if now >= at => {
                pending.retry_at = None;
                pending.sent_at = now;
                pending.command.timestamp = vehicle.px4_time_us(now);
                orders.push(Order::Command(pending.command));
                self.commands_sent += 1;
            }
            Some(_) => {}
            None if now.saturating_duration_since(pending.sent_at) > ACK_TIMEOUT => {
                let why = format!(
                    "no vehicle_command_ack within {:.1} s",
                    ACK_TIMEOUT.as_secs_f64()
                );
                logs.push(self.failed(now, &why));
            }
            None => {}
        }
    }

    /// The pending command failed for `why`: counted, said, retried after a back-off.
    fn failed(&mut self, now: Instant, why: &str) -> (Level, String) {
        self.commands_failed += 1;
        let pending = self.pending.as_mut().expect("a pending command failed");
        let delay = pending.next_delay;
        pending.retry_at = Some(now + delay);
        pending.next_delay = (delay * 2).min(LONGEST_RETRY);
        (
            Level::Error,
            format!(
                "{} failed: {why}; trying again in {:.0} s",
                command_name(pending.command.command),
                delay.as_secs_f64()
            ),
        )
    }

    /// `DO_SET_MODE` to PX4's offboard mode.
    fn ask_for_offboard(&mut self, vehicle: &Vehicle, now: Instant, orders: &mut Vec<Order>) {
        let mode = [MODE_FLAG_CUSTOM_MODE_ENABLED, PX4_CUSTOM_MAIN_MODE_OFFBOARD];
        self.send(vehicle, VEHICLE_CMD_DO_SET_MODE, mode, now, orders);
    }

    fn send(
        &mut self,
        vehicle: &Vehicle,
        command: u32,
        params: [f32; 2],
        now: Instant,
        orders: &mut Vec<Order>,
    ) {
        let status = vehicle.status.unwrap_or_default();
        let command = VehicleCommand {
            timestamp: vehicle.px4_time_us(now),
            param1: params[0],
            param2: params[1],
            command,
            target_system: status.system_id.max(1),
            target_component: status.component_id.max(1),
            source_system: 1,
            source_component: 1,
            from_external: true,
            ..VehicleCommand::default()
        };
        orders.push(Order::Command(command));
        self.commands_sent += 1;
        self.pending = Some(Pending {
            command,
            sent_at: now,
            retry_at: None,
            next_delay: FIRST_RETRY,
        });
    }

    /// `offboard_control_mode` (position) and the setpoint, NED about the newest origin.
    fn stream(&self, vehicle: &Vehicle, now: Instant, orders: &mut Vec<Order>) {
        let Some((target, yaw)) = self.setpoint else {
            return;
        };
        let Some(position) = vehicle.ned_of(target) else {
            return;
        };
        let timestamp = vehicle.px4_time_us(now);
        orders.push(Order::Mode(OffboardControlMode {
            timestamp,
            position: true,
            ..OffboardControlMode::default()
        }));
        orders.push(Order::Setpoint(TrajectorySetpoint {
            timestamp,
            position,
            velocity: [f32::NAN; 3],
            acceleration: [f32::NAN; 3],
            jerk: [f32::NAN; 3],
            yaw,
            yawspeed: f32::NAN,
        }));
    }
}

fn distance_m(a: PlannerPosition, b: PlannerPosition) -> f64 {
    let (dx, dy, dz) = (a.x_m - b.x_m, a.y_m - b.y_m, a.height_m - b.height_m);
    (dx * dx + dy * dy + dz * dz).sqrt()
}

/// PX4's yaw (rad, clockwise from north) from `from` towards `to`; `None` when they are
/// within a metre horizontally (no direction to face).
fn yaw_towards(from: PlannerPosition, to: PlannerPosition) -> Option<f32> {
    let (east, north) = (to.x_m - from.x_m, to.y_m - from.y_m);
    (east.hypot(north) > 1.0).then(|| east.atan2(north) as f32)
}
