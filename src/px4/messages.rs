//! The PX4 v1.18 messages the bridge uses, field for field as `msg/px4/*.msg` (PX4's
//! `px4_msgs` package, branch `release/1.18`, BSD-3-Clause) defines them; a test checks every
//! field's name, type and order against those files. On DDS each is
//! `px4_msgs::msg::dds_::<Name>_`, on the topic `[/<namespace>]/fmu/{in,out}/<topic_name>`.

use serde::{Deserialize, Serialize};

/// A PX4 message: its name, its `MESSAGE_VERSION`, and its fields as the `.msg` declares them.
pub trait Px4Message {
    /// The `.msg` file's name, e.g. `VehicleStatus`.
    const NAME: &'static str;
    /// Its `MESSAGE_VERSION` (0 where it declares none).
    const VERSION: u32;
    /// `(name, .msg type)` of every field, in order.
    fn fields() -> Vec<(&'static str, String)>;

    /// The topic's last name: the message's name in snake case, with `_v<N>` for a version
    /// N > 0 (`vehicle_status_v4`), as PX4's uXRCE-DDS client names it.
    fn topic_name() -> String {
        let mut name = String::new();
        for (i, c) in Self::NAME.chars().enumerate() {
            if c.is_ascii_uppercase() && i > 0 {
                name.push('_');
            }
            name.push(c.to_ascii_lowercase());
        }
        match Self::VERSION {
            0 => name,
            version => format!("{name}_v{version}"),
        }
    }
}

/// A field type's name in a `.msg` file.
pub trait MsgFieldType {
    fn msg_type() -> String;
}

macro_rules! msg_field_types {
    ($($rust:ty => $msg:literal),* $(,)?) => {
        $(impl MsgFieldType for $rust {
            fn msg_type() -> String {
                $msg.to_owned()
            }
        })*
    };
}
msg_field_types!(bool => "bool", u8 => "uint8", u16 => "uint16", u32 => "uint32", u64 => "uint64",
    i32 => "int32", f32 => "float32", f64 => "float64");

impl<T: MsgFieldType, const N: usize> MsgFieldType for [T; N] {
    fn msg_type() -> String {
        format!("{}[{N}]", T::msg_type())
    }
}

/// Declares a PX4 message: the struct (CDR-ready: serde in field order) and its `Px4Message`.
macro_rules! px4_message {
    ($(#[$doc:meta])* $name:ident, version $version:literal {
        $($(#[$field_doc:meta])* $field:ident: $ty:ty),* $(,)?
    }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
        pub struct $name {
            $($(#[$field_doc])* pub $field: $ty,)*
        }

        impl Px4Message for $name {
            const NAME: &'static str = stringify!($name);
            const VERSION: u32 = $version;
            fn fields() -> Vec<(&'static str, String)> {
                vec![$((stringify!($field), <$ty as MsgFieldType>::msg_type())),*]
            }
        }
    };
}

px4_message! {
    /// Out: the EKF's position in PX4's local frame (NED about `ref_lat`, `ref_lon`, `ref_alt`).
    VehicleLocalPosition, version 1 {
        /// Since PX4's boot (us).
        timestamp: u64, timestamp_sample: u64,
        xy_valid: bool, z_valid: bool, v_xy_valid: bool, v_z_valid: bool,
        /// North, east, down (m).
        x: f32, y: f32, z: f32,
        delta_xy: [f32; 2],
        /// Counts the EKF's resets of x/y (the origin may move with one).
        xy_reset_counter: u8,
        delta_z: f32, z_reset_counter: u8,
        vx: f32, vy: f32, vz: f32, z_deriv: f32,
        delta_vxy: [f32; 2], vxy_reset_counter: u8, delta_vz: f32, vz_reset_counter: u8,
        ax: f32, ay: f32, az: f32,
        heading: f32, heading_var: f32, unaided_heading: f32, delta_heading: f32,
        heading_reset_counter: u8, heading_good_for_control: bool, tilt_var: f32,
        /// Whether `ref_lat` / `ref_lon` (and `ref_alt`) are valid.
        xy_global: bool, z_global: bool,
        ref_timestamp: u64,
        /// The local frame's origin (degrees, WGS-84; m above mean sea level).
        ref_lat: f64, ref_lon: f64, ref_alt: f32,
        dist_bottom_valid: bool, dist_bottom: f32, dist_bottom_var: f32, delta_dist_bottom: f32,
        dist_bottom_reset_counter: u8, dist_bottom_sensor_bitfield: u8,
        eph: f32, epv: f32, evh: f32, evv: f32,
        dead_reckoning: bool,
        vxy_max: f32, vz_max: f32, hagl_min: f32, hagl_max_z: f32, hagl_max_xy: f32,
    }
}

px4_message! {
    /// Out: arming and navigation state.
    VehicleStatus, version 4 {
        timestamp: u64, armed_time: u64, takeoff_time: u64,
        /// `ARMING_STATE_DISARMED` 1, `ARMING_STATE_ARMED` 2.
        arming_state: u8,
        latest_arming_reason: u8, latest_disarming_reason: u8,
        nav_state_timestamp: u64, nav_state_user_intention: u8,
        /// `NAVIGATION_STATE_*`: 14 offboard, 18 auto land, ...
        nav_state: u8,
        executor_in_charge: u8, nav_state_display: u8, accepts_offboard_setpoints: bool,
        valid_nav_states_mask: u32, can_set_nav_states_mask: u32,
        hil_state: u8, vehicle_type: u8,
        failsafe: bool, failsafe_and_user_took_over: bool, failsafe_defer_state: u8,
        gcs_connection_lost: bool, gcs_connection_lost_counter: u8,
        high_latency_data_link_lost: bool,
        is_vtol: bool, is_vtol_tailsitter: bool, in_transition_mode: bool, in_transition_to_fw: bool,
        system_type: u8,
        /// The MAVLink system and component the vehicle's commands go to.
        system_id: u8, component_id: u8,
        safety_button_available: bool, safety_off: bool, power_input_valid: bool,
        usb_connected: bool, open_drone_id_system_present: bool,
        open_drone_id_system_healthy: bool, parachute_system_present: bool,
        parachute_system_healthy: bool, traffic_avoidance_system_present: bool,
        rc_calibration_in_progress: bool, calibration_enabled: bool, pre_flight_checks_pass: bool,
    }
}

px4_message! {
    /// Out: one battery.
    BatteryStatus, version 1 {
        timestamp: u64, connected: bool,
        voltage_v: f32, current_a: f32, current_average_a: f32, discharged_mah: f32,
        /// The share of the capacity left, 0..=1; -1: invalid.
        remaining: f32,
        scale: f32, time_remaining_s: f32, temperature: f32,
        cell_count: u8, source: u8, priority: u8,
        capacity: u16, cycle_count: u16, average_time_to_empty: u16, manufacture_date: u16,
        state_of_health: u16, max_error: u16, id: u8, interface_error: u16,
        voltage_cell_v: [f32; 14], max_cell_voltage_delta: f32,
        is_powering_off: bool, is_required: bool, warning: u8, faults: u16,
        full_charge_capacity_wh: f32, remaining_capacity_wh: f32, over_discharge_count: u16,
        nominal_voltage: f32, internal_resistance_estimate: f32, ocv_estimate: f32,
        ocv_estimate_filtered: f32, volt_based_soc_estimate: f32, voltage_prediction: f32,
        prediction_error: f32, estimation_covariance_norm: f32,
    }
}

px4_message! {
    /// Out: whether the vehicle is on the ground.
    VehicleLandDetected, version 0 {
        timestamp: u64, freefall: bool, ground_contact: bool, maybe_landed: bool,
        landed: bool, in_ground_effect: bool, in_descend: bool, has_low_throttle: bool,
        vertical_movement: bool, horizontal_movement: bool, rotational_movement: bool,
        close_to_ground_or_skipped_check: bool, at_rest: bool,
    }
}

px4_message! {
    /// In: a command (MAVLink's COMMAND_LONG), answered by a `VehicleCommandAck`.
    VehicleCommand, version 0 {
        timestamp: u64,
        param1: f32, param2: f32, param3: f32, param4: f32,
        param5: f64, param6: f64, param7: f32,
        command: u32,
        target_system: u8, target_component: u8, source_system: u8, source_component: u16,
        confirmation: u8, from_external: bool,
    }
}

px4_message! {
    /// Out: PX4's answer to a `VehicleCommand`.
    VehicleCommandAck, version 1 {
        timestamp: u64, command: u32,
        /// `VEHICLE_CMD_RESULT_*`: 0 accepted, 1 temporarily rejected, 2 denied, ...
        result: u8,
        result_param1: u8, result_param2: i32, target_system: u8, target_component: u16,
        from_external: bool,
    }
}

px4_message! {
    /// In: where to fly (NED, m; NaN: not controlled).
    TrajectorySetpoint, version 0 {
        timestamp: u64,
        position: [f32; 3], velocity: [f32; 3], acceleration: [f32; 3], jerk: [f32; 3],
        yaw: f32, yawspeed: f32,
    }
}

px4_message! {
    /// In: which setpoints offboard control follows; its stream keeps offboard mode alive.
    OffboardControlMode, version 0 {
        timestamp: u64,
        position: bool, velocity: bool, acceleration: bool, attitude: bool, body_rate: bool,
        thrust_and_torque: bool, direct_actuator: bool,
    }
}

/// The `.msg` text of the message named `name` (`Px4Message::NAME`), as an MCAP `ros2msg`
/// schema; `None` for a message the bridge does not use.
pub(crate) fn msg_text(name: &str) -> Option<&'static str> {
    Some(match name {
        "VehicleLocalPosition" => include_str!("../../msg/px4/VehicleLocalPosition.msg"),
        "VehicleStatus" => include_str!("../../msg/px4/VehicleStatus.msg"),
        "BatteryStatus" => include_str!("../../msg/px4/BatteryStatus.msg"),
        "VehicleLandDetected" => include_str!("../../msg/px4/VehicleLandDetected.msg"),
        "VehicleCommand" => include_str!("../../msg/px4/VehicleCommand.msg"),
        "VehicleCommandAck" => include_str!("../../msg/px4/VehicleCommandAck.msg"),
        "TrajectorySetpoint" => include_str!("../../msg/px4/TrajectorySetpoint.msg"),
        "OffboardControlMode" => include_str!("../../msg/px4/OffboardControlMode.msg"),
        _ => return None,
    })
}

/// `VehicleStatus::arming_state` when armed.
pub(crate) const ARMING_STATE_ARMED: u8 = 2;
/// `VehicleStatus::nav_state` in offboard mode.
pub(crate) const NAVIGATION_STATE_OFFBOARD: u8 = 14;
/// `VehicleStatus::nav_state` while landing on PX4's own.
pub(crate) const NAVIGATION_STATE_AUTO_LAND: u8 = 18;

/// `VehicleCommand::command`s the bridge sends.
pub(crate) const VEHICLE_CMD_NAV_LAND: u32 = 21;
pub(crate) const VEHICLE_CMD_DO_SET_MODE: u32 = 176;
pub(crate) const VEHICLE_CMD_COMPONENT_ARM_DISARM: u32 = 400;
/// `DO_SET_MODE`'s param1 (MAVLink's custom mode enabled) and param2 (PX4's main mode).
pub(crate) const MODE_FLAG_CUSTOM_MODE_ENABLED: f32 = 1.0;
pub(crate) const PX4_CUSTOM_MAIN_MODE_OFFBOARD: f32 = 6.0;

/// `VehicleCommandAck::result`.
pub(crate) const VEHICLE_CMD_RESULT_ACCEPTED: u8 = 0;
pub(crate) const VEHICLE_CMD_RESULT_IN_PROGRESS: u8 = 5;

/// `VehicleCommandAck::result` in words, for diagnostics.
pub(crate) fn command_result_name(result: u8) -> &'static str {
    match result {
        0 => "ACCEPTED",
        1 => "TEMPORARILY_REJECTED",
        2 => "DENIED",
        3 => "UNSUPPORTED",
        4 => "FAILED",
        5 => "IN_PROGRESS",
        6 => "CANCELLED",
        7 => "COMMAND_LONG_ONLY",
        8 => "COMMAND_INT_ONLY",
        9 => "UNSUPPORTED_MAV_FRAME",
        _ => "an unknown result",
    }
}

/// A command's name, for diagnostics.
pub(crate) fn command_name(command: u32) -> String {
    match command {
        VEHICLE_CMD_NAV_LAND => "VEHICLE_CMD_NAV_LAND".to_owned(),
        VEHICLE_CMD_DO_SET_MODE => "VEHICLE_CMD_DO_SET_MODE (offboard)".to_owned(),
        VEHICLE_CMD_COMPONENT_ARM_DISARM => "VEHICLE_CMD_COMPONENT_ARM_DISARM".to_owned(),
        other => format!("command {other}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// `(name, type)` of every field a `.msg` file declares (constants and comments aside),
    /// and its `MESSAGE_VERSION`.
    fn msg_file(name: &str) -> (Vec<(String, String)>, u32) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("msg/px4/{name}.msg"));
        let text = std::fs::read_to_string(&path).unwrap();
        let mut fields = Vec::new();
        let mut version = 0;
        for line in text.lines() {
            let line = line.split('#').next().unwrap().trim();
            if line.is_empty() {
                continue;
            }
            if let Some((declaration, value)) = line.split_once('=') {
                if declaration.split_whitespace().nth(1) == Some("MESSAGE_VERSION") {
                    version = value.trim().parse().unwrap();
                }
                continue;
            }
            let mut words = line.split_whitespace();
            let (ty, field) = (words.next().unwrap(), words.next().unwrap());
            fields.push((field.to_owned(), ty.to_owned()));
        }
        (fields, version)
    }

    fn matches_its_msg_file<M: Px4Message + Default + Serialize + serde::de::DeserializeOwned>(
    ) -> String {
        let (fields, version) = msg_file(M::NAME);
        let ours: Vec<(String, String)> = (M::fields().into_iter())
            .map(|(name, ty)| (name.to_owned(), ty))
            .collect();
        assert_eq!(
            ours,
            fields,
            "{}: fields against msg/px4/{}.msg",
            M::NAME,
            M::NAME
        );
        assert_eq!(M::VERSION, version, "{}: MESSAGE_VERSION", M::NAME);
        let cdr = crate::interfaces::cdr::encode(&M::default()).unwrap();
        crate::interfaces::cdr::decode::<M>(&cdr).unwrap();
        M::topic_name()
    }

    #[test]
    fn every_message_matches_px4_s_definition_and_is_named_as_px4_names_its_topic() {
        let topics = [
            matches_its_msg_file::<VehicleLocalPosition>(),
            matches_its_msg_file::<VehicleStatus>(),
            matches_its_msg_file::<BatteryStatus>(),
            matches_its_msg_file::<VehicleLandDetected>(),
            matches_its_msg_file::<VehicleCommand>(),
            matches_its_msg_file::<VehicleCommandAck>(),
            matches_its_msg_file::<TrajectorySetpoint>(),
            matches_its_msg_file::<OffboardControlMode>(),
        ];
        assert_eq!(
            topics,
            [
                "vehicle_local_position_v1",
                "vehicle_status_v4",
                "battery_status_v1",
                "vehicle_land_detected",
                "vehicle_command",
                "vehicle_command_ack_v1",
                "trajectory_setpoint",
                "offboard_control_mode",
            ]
        );
    }

    #[test]
    fn a_setpoint_is_encoded_in_px4_s_layout() {
        let setpoint = TrajectorySetpoint {
            timestamp: 7,
            position: [1.0, 2.0, -3.0],
            yaw: 0.5,
            ..Default::default()
        };
        let cdr = crate::interfaces::cdr::encode(&setpoint).unwrap();
        // 4 bytes of encapsulation header, the u64, 12 floats, yaw and yawspeed.
        assert_eq!(cdr.len(), 4 + 8 + 12 * 4 + 2 * 4);
        assert_eq!(&cdr[12..16], &1.0f32.to_le_bytes());
        assert_eq!(
            crate::interfaces::cdr::decode::<TrajectorySetpoint>(&cdr).unwrap(),
            setpoint
        );
    }
}
