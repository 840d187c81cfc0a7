//! PX4's topics as the bridge uses them, with PX4's QoS: `/fmu/out` (PX4 writes best effort,
//! transient local; the bridge reads best effort, volatile, which matches it) and `/fmu/in`
//! (PX4 reads best effort, volatile). A reliable reader would never match PX4's writers.

use crate::interfaces::topics::TopicDef;
use crate::px4::messages::Px4Message;

const fn px4_topic(base_name: &'static str, type_name: &'static str) -> TopicDef {
    TopicDef {
        base_name,
        package: "px4_msgs",
        type_name,
        latched: false,
        depth: 5,
        best_effort: true,
    }
}

/// Out of PX4 (`<namespace>/fmu/out/...`).
pub const VEHICLE_LOCAL_POSITION: TopicDef =
    px4_topic("vehicle_local_position_v1", "VehicleLocalPosition");
pub const VEHICLE_STATUS: TopicDef = px4_topic("vehicle_status_v4", "VehicleStatus");
pub const BATTERY_STATUS: TopicDef = px4_topic("battery_status_v1", "BatteryStatus");
pub const VEHICLE_LAND_DETECTED: TopicDef =
    px4_topic("vehicle_land_detected", "VehicleLandDetected");
pub const VEHICLE_COMMAND_ACK: TopicDef = px4_topic("vehicle_command_ack_v1", "VehicleCommandAck");
/// Into PX4 (`<namespace>/fmu/in/...`).
pub const OFFBOARD_CONTROL_MODE: TopicDef =
    px4_topic("offboard_control_mode", "OffboardControlMode");
pub const TRAJECTORY_SETPOINT: TopicDef = px4_topic("trajectory_setpoint", "TrajectorySetpoint");
pub const VEHICLE_COMMAND: TopicDef = px4_topic("vehicle_command", "VehicleCommand");

/// The telemetry topics, in the order the bridge opens them.
pub const TELEMETRY: [TopicDef; 5] = [
    VEHICLE_LOCAL_POSITION,
    VEHICLE_STATUS,
    BATTERY_STATUS,
    VEHICLE_LAND_DETECTED,
    VEHICLE_COMMAND_ACK,
];

/// The topics the bridge writes.
pub const ORDERS: [TopicDef; 3] = [OFFBOARD_CONTROL_MODE, TRAJECTORY_SETPOINT, VEHICLE_COMMAND];

/// `<px4_namespace>/fmu/out` and `.../fmu/in` of one vehicle.
pub fn out_namespace(px4_namespace: &str) -> String {
    format!("{}/fmu/out", vehicle_namespace(px4_namespace))
}

pub fn in_namespace(px4_namespace: &str) -> String {
    format!("{}/fmu/in", vehicle_namespace(px4_namespace))
}

fn vehicle_namespace(px4_namespace: &str) -> String {
    match px4_namespace.trim_matches('/') {
        "" => String::new(),
        name => format!("/{name}"),
    }
}

/// The PX4 namespace of each of the node's UAVs: `px4_namespace` for the node's own, else
/// `<px4_namespace>/<name>` for each fleet UAV (PX4's `PX4_UXRCE_DDS_NS` per vehicle).
pub fn vehicle_namespaces(px4_namespace: &str, fleet: &[String]) -> Vec<String> {
    let base = px4_namespace.trim_matches('/');
    match fleet.is_empty() {
        true => vec![base.to_owned()],
        false => (fleet.iter())
            .map(|name| match base {
                "" => name.clone(),
                base => format!("{base}/{name}"),
            })
            .collect(),
    }
}

/// What a WARN says when no telemetry came: the topics and QoS the bridge listens to.
pub fn expected_telemetry(px4_namespace: &str) -> String {
    let names: Vec<String> = (TELEMETRY.iter())
        .map(|topic| topic.full_name(&out_namespace(px4_namespace)))
        .collect();
    format!(
        "{} (px4_msgs of PX4 v1.18: versioned names such as vehicle_status_v4; best effort, \
         volatile readers)",
        names.join(", ")
    )
}

/// Whether a topic def's name is its message's (a test checks every one).
pub fn named_as_px4_names<M: Px4Message>(topic: &TopicDef) -> bool {
    topic.base_name == M::topic_name() && topic.type_name == M::NAME
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::px4::messages::*;

    #[test]
    fn every_topic_is_named_as_px4_v1_18_names_it() {
        assert!(named_as_px4_names::<VehicleLocalPosition>(
            &VEHICLE_LOCAL_POSITION
        ));
        assert!(named_as_px4_names::<VehicleStatus>(&VEHICLE_STATUS));
        assert!(named_as_px4_names::<BatteryStatus>(&BATTERY_STATUS));
        assert!(named_as_px4_names::<VehicleLandDetected>(
            &VEHICLE_LAND_DETECTED
        ));
        assert!(named_as_px4_names::<VehicleCommandAck>(
            &VEHICLE_COMMAND_ACK
        ));
        assert!(named_as_px4_names::<OffboardControlMode>(
            &OFFBOARD_CONTROL_MODE
        ));
        assert!(named_as_px4_names::<TrajectorySetpoint>(
            &TRAJECTORY_SETPOINT
        ));
        assert!(named_as_px4_names::<VehicleCommand>(&VEHICLE_COMMAND));
        assert_eq!(
            VEHICLE_STATUS.full_name(&out_namespace("uav_1")),
            "/uav_1/fmu/out/vehicle_status_v4"
        );
        assert_eq!(
            TRAJECTORY_SETPOINT.full_name(&in_namespace("")),
            "/fmu/in/trajectory_setpoint"
        );
        assert_eq!(
            vehicle_namespaces("", &["uav_1".into(), "uav_2".into()]),
            ["uav_1", "uav_2"]
        );
        assert_eq!(vehicle_namespaces("/px4/", &[]), ["px4"]);
    }
}
