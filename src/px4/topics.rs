//! PX4's topics as the bridge uses them, with PX4's QoS: `/fmu/out` (PX4 writes best effort,
//! transient local; the bridge reads best effort, volatile, which matches it) and `/fmu/in`
//! (PX4 reads best effort, volatile). A reliable reader would never match PX4's writers.

use crate::interfaces::topics::TopicDef;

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
pub(crate) const VEHICLE_LOCAL_POSITION: TopicDef =
    px4_topic("vehicle_local_position_v1", "VehicleLocalPosition");
pub(crate) const VEHICLE_STATUS: TopicDef = px4_topic("vehicle_status_v4", "VehicleStatus");
pub(crate) const BATTERY_STATUS: TopicDef = px4_topic("battery_status_v1", "BatteryStatus");
pub(crate) const VEHICLE_LAND_DETECTED: TopicDef =
    px4_topic("vehicle_land_detected", "VehicleLandDetected");
pub(crate) const VEHICLE_COMMAND_ACK: TopicDef =
    px4_topic("vehicle_command_ack_v1", "VehicleCommandAck");
/// Into PX4 (`<namespace>/fmu/in/...`).
pub(crate) const OFFBOARD_CONTROL_MODE: TopicDef =
    px4_topic("offboard_control_mode", "OffboardControlMode");
pub(crate) const TRAJECTORY_SETPOINT: TopicDef =
    px4_topic("trajectory_setpoint", "TrajectorySetpoint");
pub(crate) const VEHICLE_COMMAND: TopicDef = px4_topic("vehicle_command", "VehicleCommand");

/// The telemetry topics, in the order the bridge opens them.
pub(crate) const TELEMETRY: [TopicDef; 5] = [
    VEHICLE_LOCAL_POSITION,
    VEHICLE_STATUS,
    BATTERY_STATUS,
    VEHICLE_LAND_DETECTED,
    VEHICLE_COMMAND_ACK,
];

/// The topics the bridge writes.
pub(crate) const ORDERS: [TopicDef; 3] =
    [OFFBOARD_CONTROL_MODE, TRAJECTORY_SETPOINT, VEHICLE_COMMAND];

/// `<px4_namespace>/fmu/out` and `.../fmu/in` of one vehicle.
pub(crate) fn out_namespace(px4_namespace: &str) -> String {
    format!("{}/fmu/out", vehicle_namespace(px4_namespace))
}

pub(crate) fn in_namespace(px4_namespace: &str) -> String {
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
pub(crate) fn vehicle_namespaces(px4_namespace: &str, fleet: &[String]) -> Vec<String> {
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
pub(crate) fn expected_telemetry(px4_namespace: &str) -> String {
    let names: Vec<String> = (TELEMETRY.iter())
        .map(|topic| topic.full_name(&out_namespace(px4_namespace)))
        .collect();
    format!(
        "{} (px4_msgs of PX4 v1.18: versioned names such as vehicle_status_v4; best effort, \
         volatile readers)",
        names.join(", ")
    )
}

/// What is wrong with the PX4 topics seen on DDS (`(DDS topic name, DDS type name)` of every
/// writer discovered, e.g. `("rt/fmu/out/vehicle_status_v4", "px4_msgs::msg::dds_::VehicleStatus_")`)
/// for the vehicle in `px4_namespace`: a telemetry message published under another version
/// (an older or newer PX4: `vehicle_status`, `vehicle_status_v3`), or the expected topic with
/// another type. One line per fault, naming what was found and what the bridge reads.
pub(crate) fn discovered_mismatches(
    px4_namespace: &str,
    discovered: &[(String, String)],
) -> Vec<String> {
    let out = out_namespace(px4_namespace);
    let mut faults = Vec::new();
    for def in TELEMETRY {
        let expected = format!("rt{}", def.full_name(&out));
        let expected_type = format!("{}::msg::dds_::{}_", def.package, def.type_name);
        let stem = def.base_name.split("_v").next().unwrap_or(def.base_name);
        let stem_name = format!("rt{}/{stem}", out);
        for (name, type_name) in discovered {
            if *name == expected && *type_name != expected_type {
                faults.push(format!(
                    "{} is published with type {type_name}; the bridge reads {expected_type}",
                    &name[2..]
                ));
            }
            let Some(suffix) = name.strip_prefix(&stem_name) else {
                continue;
            };
            let other_version = suffix.is_empty()
                || suffix
                    .strip_prefix("_v")
                    .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
            if other_version && *name != expected {
                faults.push(format!(
                    "PX4 publishes {} but the bridge reads {} (PX4 v1.18's message version): \
                     PX4 and the bridge disagree on the message version",
                    &name[2..],
                    &expected[2..]
                ));
            }
        }
    }
    faults.sort();
    faults.dedup();
    faults
}

/// Whether a topic def's name is its message's (a test checks every one).
#[cfg(test)]
fn named_as_px4_names<M: crate::px4::messages::Px4Message>(topic: &TopicDef) -> bool {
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

    #[test]
    fn other_message_versions_and_types_on_px4_s_topics_are_named() {
        let seen = |pairs: &[(&str, &str)]| -> Vec<(String, String)> {
            (pairs.iter())
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect()
        };
        let right = seen(&[
            (
                "rt/uav_1/fmu/out/vehicle_status_v4",
                "px4_msgs::msg::dds_::VehicleStatus_",
            ),
            ("rt/uav_1/fmu/out/vehicle_status_v4_extra", "x"),
            (
                "rt/uav_2/fmu/out/vehicle_status",
                "px4_msgs::msg::dds_::VehicleStatus_",
            ),
        ]);
        assert!(discovered_mismatches("uav_1", &right).is_empty());
        let old = seen(&[
            (
                "rt/fmu/out/vehicle_status",
                "px4_msgs::msg::dds_::VehicleStatus_",
            ),
            (
                "rt/fmu/out/battery_status_v2",
                "px4_msgs::msg::dds_::BatteryStatus_",
            ),
            (
                "rt/fmu/out/vehicle_land_detected",
                "px4_msgs::msg::dds_::Other_",
            ),
        ]);
        let faults = discovered_mismatches("", &old);
        assert_eq!(faults.len(), 3, "{faults:?}");
        assert!(
            faults.iter().any(|f| f.contains(
                "/fmu/out/vehicle_status but the bridge reads \
            /fmu/out/vehicle_status_v4"
            )),
            "{faults:?}"
        );
        assert!(faults.iter().any(|f| f.contains("battery_status_v2")));
        assert!(faults
            .iter()
            .any(|f| f.contains("with type px4_msgs::msg::dds_::Other_")));
    }
}
