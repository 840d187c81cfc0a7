//! A kinematic PX4 for tests and the demo: a multicopter with speed and acceleration limits
//! that follows position setpoints in offboard mode, answers `vehicle_command` (offboard mode,
//! arm, land) with acks as PX4 does, refuses offboard before the setpoint stream has run,
//! and leaves offboard (holding where it is) when the stream stops for `OFFBOARD_LOSS`. What
//! it can be made to do wrong: refuse arming, never answer, hand over to a pilot, reset its
//! EKF origin, drain its battery.

use crate::px4::frames::Px4Origin;
use crate::px4::messages::{
    BatteryStatus, OffboardControlMode, TrajectorySetpoint, VehicleCommand, VehicleCommandAck,
    VehicleLandDetected, VehicleLocalPosition, VehicleStatus, ARMING_STATE_ARMED,
    NAVIGATION_STATE_AUTO_LAND, NAVIGATION_STATE_OFFBOARD, PX4_CUSTOM_MAIN_MODE_OFFBOARD,
    VEHICLE_CMD_COMPONENT_ARM_DISARM, VEHICLE_CMD_DO_SET_MODE, VEHICLE_CMD_NAV_LAND,
    VEHICLE_CMD_RESULT_ACCEPTED,
};

/// PX4 leaves offboard when `offboard_control_mode` stops for this long (COM_OF_LOSS_T).
const OFFBOARD_LOSS_S: f64 = 0.5;
/// And accepts offboard only after the stream has run this long.
const OFFBOARD_STREAM_S: f64 = 0.9;
const ARMING_STATE_DISARMED: u8 = 1;
#[cfg(test)]
const NAVIGATION_STATE_POSCTL: u8 = 2;
const NAVIGATION_STATE_AUTO_LOITER: u8 = 4;
const VEHICLE_CMD_RESULT_TEMPORARILY_REJECTED: u8 = 1;
const VEHICLE_CMD_RESULT_DENIED: u8 = 2;

/// How the simulated vehicle flies and misbehaves.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedConfig {
    pub origin: Px4Origin,
    /// Horizontal speed limit (m/s): the model's v_UAV.
    pub max_speed_mps: f64,
    pub max_acceleration_mps2: f64,
    pub climb_speed_mps: f64,
    pub land_speed_mps: f64,
    /// Arm requests refused before one is accepted.
    pub arm_refusals: u32,
    /// Whether commands reach the vehicle at all (false: a dead `/fmu/in` link: none is
    /// carried out, none answered).
    pub answers_commands: bool,
    /// The share of the battery spent per second while armed.
    pub battery_drain_per_s: f64,
}

impl SimulatedConfig {
    pub fn new(origin: Px4Origin, max_speed_mps: f64) -> Self {
        Self {
            origin,
            max_speed_mps,
            max_acceleration_mps2: 8.0,
            climb_speed_mps: 5.0,
            land_speed_mps: 3.0,
            arm_refusals: 0,
            answers_commands: true,
            battery_drain_per_s: 0.0,
        }
    }
}

/// The simulated vehicle at one moment.
#[derive(Debug, Clone)]
pub struct SimulatedPx4 {
    pub config: SimulatedConfig,
    pub time_s: f64,
    /// NED about `origin` (m), and the velocity (m/s).
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    pub origin: Px4Origin,
    pub xy_reset_counter: u8,
    pub armed: bool,
    pub nav_state: u8,
    pub landed: bool,
    pub battery_remaining: f64,
    /// When the setpoint stream began, and its newest message (s).
    stream_since_s: Option<f64>,
    last_mode_s: Option<f64>,
    setpoint: Option<[f64; 3]>,
    arm_refusals_left: u32,
    pub commands_heard: Vec<u32>,
}

impl SimulatedPx4 {
    /// On the ground at its origin, disarmed, holding.
    pub fn new(config: SimulatedConfig) -> Self {
        Self {
            origin: config.origin,
            arm_refusals_left: config.arm_refusals,
            config,
            time_s: 0.0,
            position: [0.0; 3],
            velocity: [0.0; 3],
            xy_reset_counter: 0,
            armed: false,
            nav_state: NAVIGATION_STATE_AUTO_LOITER,
            landed: true,
            battery_remaining: 1.0,
            stream_since_s: None,
            last_mode_s: None,
            setpoint: None,
            commands_heard: Vec::new(),
        }
    }

    fn timestamp_us(&self) -> u64 {
        (self.time_s * 1e6) as u64
    }

    pub(crate) fn offboard_control_mode(&mut self, _mode: &OffboardControlMode) {
        let alive = self
            .last_mode_s
            .is_some_and(|at| self.time_s - at <= OFFBOARD_LOSS_S);
        if !alive {
            self.stream_since_s = Some(self.time_s);
        }
        self.last_mode_s = Some(self.time_s);
    }

    pub(crate) fn trajectory_setpoint(&mut self, setpoint: &TrajectorySetpoint) {
        if setpoint.position.iter().all(|v| v.is_finite()) {
            self.setpoint = Some(setpoint.position.map(f64::from));
        }
    }

    /// Carries out `command`; its ack, unless the vehicle is set not to answer.
    pub fn command(&mut self, command: &VehicleCommand) -> Option<VehicleCommandAck> {
        if !self.config.answers_commands {
            return None;
        }
        self.commands_heard.push(command.command);
        let result = match command.command {
            VEHICLE_CMD_DO_SET_MODE if command.param2 == PX4_CUSTOM_MAIN_MODE_OFFBOARD => {
                let streamed = (self.stream_since_s)
                    .is_some_and(|since| self.time_s - since >= OFFBOARD_STREAM_S)
                    && self.stream_alive();
                match streamed {
                    true => {
                        self.nav_state = NAVIGATION_STATE_OFFBOARD;
                        VEHICLE_CMD_RESULT_ACCEPTED
                    }
                    false => VEHICLE_CMD_RESULT_TEMPORARILY_REJECTED,
                }
            }
            VEHICLE_CMD_COMPONENT_ARM_DISARM if command.param1 == 1.0 => {
                match self.arm_refusals_left {
                    0 => {
                        self.armed = true;
                        VEHICLE_CMD_RESULT_ACCEPTED
                    }
                    _ => {
                        self.arm_refusals_left -= 1;
                        VEHICLE_CMD_RESULT_DENIED
                    }
                }
            }
            VEHICLE_CMD_NAV_LAND => {
                self.nav_state = NAVIGATION_STATE_AUTO_LAND;
                VEHICLE_CMD_RESULT_ACCEPTED
            }
            _ => VEHICLE_CMD_RESULT_DENIED,
        };
        Some(VehicleCommandAck {
            timestamp: self.timestamp_us(),
            command: command.command,
            result,
            target_system: command.source_system,
            target_component: command.source_component,
            ..VehicleCommandAck::default()
        })
    }

    fn stream_alive(&self) -> bool {
        self.last_mode_s
            .is_some_and(|at| self.time_s - at <= OFFBOARD_LOSS_S)
    }

    /// A pilot switches to position mode: the vehicle holds where it is.
    #[cfg(test)]
    pub(crate) fn pilot_takes_over(&mut self) {
        self.nav_state = NAVIGATION_STATE_POSCTL;
    }

    /// The EKF moves its origin by `(north_m, east_m)`: the vehicle stays where it is, so its
    /// local position moves the other way, and `xy_reset_counter` counts it.
    #[cfg(test)]
    pub(crate) fn reset_origin(&mut self, north_m: f64, east_m: f64) {
        let moved = self
            .origin
            .datum()
            .and_then(|datum| datum.to_geographic("origin", east_m, north_m, 0.0))
            .expect("a reset within range");
        self.origin.latitude_deg = moved.latitude_deg;
        self.origin.longitude_deg = moved.longitude_deg;
        self.position[0] -= north_m;
        self.position[1] -= east_m;
        if let Some(setpoint) = self.setpoint.as_mut() {
            setpoint[0] -= north_m;
            setpoint[1] -= east_m;
        }
        self.xy_reset_counter = self.xy_reset_counter.wrapping_add(1);
    }

    /// Moves the vehicle on by `dt_s`.
    pub fn step(&mut self, dt_s: f64) {
        self.time_s += dt_s;
        if self.nav_state == NAVIGATION_STATE_OFFBOARD && !self.stream_alive() {
            // PX4's offboard loss failsafe: hold.
            self.nav_state = NAVIGATION_STATE_AUTO_LOITER;
        }
        if self.armed {
            self.battery_remaining =
                (self.battery_remaining - self.config.battery_drain_per_s * dt_s).max(0.0);
        }
        let target = match self.nav_state {
            _ if !self.armed => None,
            NAVIGATION_STATE_OFFBOARD => self.setpoint,
            NAVIGATION_STATE_AUTO_LAND => Some([self.position[0], self.position[1], 0.0]),
            _ => Some(self.position),
        };
        let Some(target) = target else {
            self.velocity = [0.0; 3];
            return;
        };
        self.fly_towards(target, dt_s);
        let on_ground = self.position[2] >= 0.0;
        if on_ground {
            self.position[2] = 0.0;
            self.velocity[2] = self.velocity[2].min(0.0);
        }
        self.landed = on_ground && self.velocity[2].abs() < 0.1;
        if self.landed && self.nav_state == NAVIGATION_STATE_AUTO_LAND {
            self.armed = false;
            self.velocity = [0.0; 3];
            self.nav_state = NAVIGATION_STATE_AUTO_LOITER;
        }
    }

    /// Horizontal: towards `target` at up to the speed limit, braking in time; vertical: at
    /// the climb (or landing) speed.
    fn fly_towards(&mut self, target: [f64; 3], dt_s: f64) {
        let (dn, de) = (target[0] - self.position[0], target[1] - self.position[1]);
        let distance = dn.hypot(de);
        let a = self.config.max_acceleration_mps2;
        let speed = (self.config.max_speed_mps).min((2.0 * a * distance).sqrt());
        let wanted = match distance > 1e-9 {
            true => [dn / distance * speed, de / distance * speed],
            false => [0.0, 0.0],
        };
        let (wn, we) = (wanted[0] - self.velocity[0], wanted[1] - self.velocity[1]);
        let change = wn.hypot(we);
        let allowed = a * dt_s;
        let scale = match change > allowed {
            true => allowed / change,
            false => 1.0,
        };
        self.velocity[0] += wn * scale;
        self.velocity[1] += we * scale;
        // Never past the target in one step.
        let step = (self.velocity[0].hypot(self.velocity[1]) * dt_s).min(distance);
        let v = self.velocity[0].hypot(self.velocity[1]);
        if v > 1e-9 {
            self.position[0] += self.velocity[0] / v * step;
            self.position[1] += self.velocity[1] / v * step;
        }
        let vertical_speed = match self.nav_state {
            NAVIGATION_STATE_AUTO_LAND => self.config.land_speed_mps,
            _ => self.config.climb_speed_mps,
        };
        let dz = target[2] - self.position[2];
        let vz = dz.signum() * vertical_speed.min(dz.abs() / dt_s);
        self.velocity[2] = vz;
        self.position[2] += vz * dt_s;
    }

    pub(crate) fn local_position(&self) -> VehicleLocalPosition {
        VehicleLocalPosition {
            timestamp: self.timestamp_us(),
            timestamp_sample: self.timestamp_us(),
            xy_valid: true,
            z_valid: true,
            v_xy_valid: true,
            v_z_valid: true,
            x: self.position[0] as f32,
            y: self.position[1] as f32,
            z: self.position[2] as f32,
            vx: self.velocity[0] as f32,
            vy: self.velocity[1] as f32,
            vz: self.velocity[2] as f32,
            xy_reset_counter: self.xy_reset_counter,
            heading: self.velocity[1].atan2(self.velocity[0]) as f32,
            xy_global: true,
            z_global: true,
            ref_lat: self.origin.latitude_deg,
            ref_lon: self.origin.longitude_deg,
            ref_alt: self.origin.altitude_m as f32,
            ..VehicleLocalPosition::default()
        }
    }

    pub fn status(&self) -> VehicleStatus {
        VehicleStatus {
            timestamp: self.timestamp_us(),
            arming_state: match self.armed {
                true => ARMING_STATE_ARMED,
                false => ARMING_STATE_DISARMED,
            },
            nav_state: self.nav_state,
            system_id: 1,
            component_id: 1,
            pre_flight_checks_pass: true,
            ..VehicleStatus::default()
        }
    }

    pub(crate) fn battery_status(&self) -> BatteryStatus {
        BatteryStatus {
            timestamp: self.timestamp_us(),
            connected: true,
            remaining: self.battery_remaining as f32,
            ..BatteryStatus::default()
        }
    }

    pub fn land_detected(&self) -> VehicleLandDetected {
        VehicleLandDetected {
            timestamp: self.timestamp_us(),
            landed: self.landed,
            ..VehicleLandDetected::default()
        }
    }
}
