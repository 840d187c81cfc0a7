//! A simulated PX4 on DDS (`crate::px4::simulated_vehicle` behind PX4's uXRCE-DDS topics):
//! publishes `/fmu/out` with PX4's message versions and QoS (best effort, transient local),
//! takes `/fmu/in` (best effort, volatile), in real time. For the node's tests and
//! `demo.sh --px4`; what it flew comes back as a `Px4FlightReport`.

use std::time::{Duration, Instant};

use ros2_client::{Context, NodeName, NodeOptions};
use serde::Serialize;

use super::error::{dds_error, NodeError};
use super::node::participant;
use super::security::Security;
use super::topics::DdsTopic;
use crate::interfaces::topics::TopicDef;
use crate::px4::messages::*;
use crate::px4::simulated_vehicle::{SimulatedConfig, SimulatedPx4};
use crate::px4::topics as px4;

/// The vehicle's loop period; position at this rate, status and land detection every 5th.
const STEP: Duration = Duration::from_millis(20);

/// What the simulated vehicle did.
#[derive(Debug, Clone, Serialize)]
pub struct Px4FlightReport {
    /// Every 100 ms: time (s), NED (m), nav_state, armed.
    pub track: Vec<(f64, [f64; 3], u8, bool)>,
    pub commands: Vec<u32>,
    pub armed_ever: bool,
    pub landed_after_flight: bool,
    /// Where it ended, NED (m).
    pub final_position: [f64; 3],
    pub setpoints_received: u64,
}

/// PX4's writers: best effort, transient local; `unversioned`: named as PX4 before v1.16 named
/// them (`vehicle_status`, no `_v4`).
fn px4_writer(def: TopicDef, unversioned: bool) -> TopicDef {
    let base_name = match unversioned {
        true => def.base_name.split("_v").next().unwrap_or(def.base_name),
        false => def.base_name,
    };
    TopicDef {
        latched: true,
        base_name,
        ..def
    }
}

/// Runs the vehicle `config` describes in `namespace` (PX4's `PX4_UXRCE_DDS_NS`) until it has
/// flown and landed, or `timeout`; `unversioned`: on the topic names of a PX4 before v1.16.
// Long: one loop of PX4's own order, per period: read the orders (modes, setpoints,
// commands), step the vehicle, publish each of its topics with its QoS; the topics' setup
// before it is one line each.
pub fn fly(
    config: SimulatedConfig,
    namespace: &str,
    unversioned: bool,
    timeout: Duration,
    security: &Security,
) -> Result<Px4FlightReport, NodeError> {
    let context = Context::from_domain_participant(participant(security)?).map_err(dds_error)?;
    let node_name =
        NodeName::new("/simulated", "px4").map_err(|e| NodeError::Name(format!("{e:?}")))?;
    let mut node = context
        .new_node(node_name, NodeOptions::new())
        .map_err(dds_error)?;
    let out = px4::out_namespace(namespace);
    let into = px4::in_namespace(namespace);
    macro_rules! writer {
        ($def:expr) => {{
            let def = px4_writer($def, unversioned);
            let topic = def.create(&node, &out)?;
            node.create_publisher(&topic, Some(def.qos()))
                .map_err(dds_error)?
        }};
    }
    macro_rules! reader {
        ($def:expr) => {{
            let topic = $def.create(&node, &into)?;
            node.create_subscription(&topic, None).map_err(dds_error)?
        }};
    }
    let position: ros2_client::Publisher<VehicleLocalPosition> =
        writer!(px4::VEHICLE_LOCAL_POSITION);
    let status: ros2_client::Publisher<VehicleStatus> = writer!(px4::VEHICLE_STATUS);
    let battery: ros2_client::Publisher<BatteryStatus> = writer!(px4::BATTERY_STATUS);
    let land: ros2_client::Publisher<VehicleLandDetected> = writer!(px4::VEHICLE_LAND_DETECTED);
    let acks: ros2_client::Publisher<VehicleCommandAck> = writer!(px4::VEHICLE_COMMAND_ACK);
    let modes: ros2_client::Subscription<OffboardControlMode> = reader!(px4::OFFBOARD_CONTROL_MODE);
    let setpoints: ros2_client::Subscription<TrajectorySetpoint> =
        reader!(px4::TRAJECTORY_SETPOINT);
    let commands: ros2_client::Subscription<VehicleCommand> = reader!(px4::VEHICLE_COMMAND);

    let mut vehicle = SimulatedPx4::new(config);
    let mut report = Px4FlightReport {
        track: Vec::new(),
        commands: Vec::new(),
        armed_ever: false,
        landed_after_flight: false,
        final_position: [0.0; 3],
        setpoints_received: 0,
    };
    let started = Instant::now();
    let mut next = started;
    let mut step = 0u64;
    while started.elapsed() < timeout {
        while let Ok(Some((mode, _))) = modes.take() {
            vehicle.offboard_control_mode(&mode);
        }
        while let Ok(Some((setpoint, _))) = setpoints.take() {
            report.setpoints_received += 1;
            vehicle.trajectory_setpoint(&setpoint);
        }
        while let Ok(Some((command, _))) = commands.take() {
            report.commands.push(command.command);
            if let Some(ack) = vehicle.command(&command) {
                acks.publish(ack).map_err(dds_error)?;
            }
        }
        vehicle.step(STEP.as_secs_f64());
        report.armed_ever |= vehicle.armed;
        position
            .publish(vehicle.local_position())
            .map_err(dds_error)?;
        if step % 5 == 0 {
            status.publish(vehicle.status()).map_err(dds_error)?;
            land.publish(vehicle.land_detected()).map_err(dds_error)?;
            report.track.push((
                vehicle.time_s,
                vehicle.position,
                vehicle.nav_state,
                vehicle.armed,
            ));
        }
        if step % 50 == 0 {
            battery
                .publish(vehicle.battery_status())
                .map_err(dds_error)?;
        }
        step += 1;
        if report.armed_ever && !vehicle.armed && vehicle.landed {
            report.landed_after_flight = true;
            break;
        }
        next += STEP;
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    report.final_position = vehicle.position;
    Ok(report)
}
