//! The node's side of the PX4 bridge (`crate::px4`): PX4's telemetry off DDS into each UAV's
//! bridge, the bridge's orders onto PX4's `/fmu/in` topics, its states to the session (as if
//! they came on `uav_state` and `battery_state`), its problems onto `/diagnostics`.

use std::time::{Duration, Instant};

use std::sync::atomic::Ordering;

use ros2_client::log::LogLevel;
use ros2_client::rosout;

use super::dds::UavTopics;
use super::events::{drain_telemetry, Heard};
use super::outputs::now_ns;
use super::Request;
use crate::interfaces::cdr;
use crate::interfaces::messages::{DiagnosticStatus, KeyValue};
use crate::logging::recorder::RecorderError;
use crate::params::Params;
use crate::px4::offboard::Order;
use crate::px4::{topics, Bridge};
use crate::session::Level;
use crate::session::{Effect, Input};

/// With no telemetry for this long after start, a WARN names what the bridge listens to.
const SILENT_WARNING_AFTER: Duration = Duration::from_secs(5);
/// A problem stays on `/diagnostics` this long after it was last said.
const PROBLEM_SHOWN_FOR: Duration = Duration::from_secs(10);

/// One UAV's bridge and what `/diagnostics` says of it.
pub struct Px4Vehicle {
    pub bridge: Bridge,
    pub namespace: String,
    problem: Option<(Level, String, Instant)>,
    warned_silent: bool,
    /// What is wrong with the PX4 topics discovered (other versions, other types): an ERROR
    /// on `/diagnostics` while it lasts.
    mismatches: Vec<String>,
}

/// Every UAV's bridge (none with `px4_bridge: off`).
pub struct Px4Link {
    pub vehicles: Vec<Option<Px4Vehicle>>,
    started: Instant,
}

impl Px4Link {
    pub fn new(params: &Params, uavs: &[UavTopics], now: Instant) -> Self {
        let vehicles = (uavs.iter())
            .map(|uav| {
                let topics = uav.px4.as_ref()?;
                Some(Px4Vehicle {
                    bridge: Bridge::from_params(params, now)?,
                    namespace: topics.namespace.clone(),
                    problem: None,
                    warned_silent: false,
                    mismatches: Vec::new(),
                })
            })
            .collect();
        Self {
            vehicles,
            started: now,
        }
    }

    /// When a bridge must tick next.
    pub fn next_tick(&self, now: Instant) -> Option<Instant> {
        let silent_check = self.started + SILENT_WARNING_AFTER;
        (self.vehicles.iter().flatten())
            .map(
                |vehicle| match vehicle.warned_silent || vehicle.bridge.telemetry_heard > 0 {
                    true => vehicle.bridge.next_tick(),
                    false => vehicle.bridge.next_tick().min(silent_check),
                },
            )
            .map(|at| at.max(now))
            .min()
    }

    /// Logs that PX4 has said nothing, once per vehicle, `SILENT_WARNING_AFTER` after start.
    fn silent_warnings(&mut self, now: Instant) -> Vec<String> {
        let due = now >= self.started + SILENT_WARNING_AFTER;
        let mut warnings = Vec::new();
        for vehicle in self.vehicles.iter_mut().flatten() {
            if due && !vehicle.warned_silent && vehicle.bridge.telemetry_heard == 0 {
                vehicle.warned_silent = true;
                let text = format!(
                    "no PX4 telemetry within {} s on {}; is the MicroXRCEAgent running, \
                     PX4_UXRCE_DDS_NS = {:?} and the ROS_DOMAIN_ID PX4's?",
                    SILENT_WARNING_AFTER.as_secs(),
                    topics::expected_telemetry(&vehicle.namespace),
                    vehicle.namespace
                );
                vehicle.problem = Some((Level::Warn, text.clone(), now));
                warnings.push(text);
            }
        }
        warnings
    }

    /// Checks the writers `participant` discovered against what each bridge reads; the
    /// faults found that were not there at the last check, to log as ERROR.
    pub(crate) fn check_discovered(
        &mut self,
        participant: &rustdds::DomainParticipant,
    ) -> Vec<String> {
        if self.vehicles.iter().all(Option::is_none) {
            return Vec::new();
        }
        let discovered: Vec<(String, String)> = (participant.discovered_writers().into_iter())
            .map(|writer| {
                let topic = writer.publication_topic_data;
                (topic.topic_name.clone(), topic.type_name.clone())
            })
            .collect();
        let mut new = Vec::new();
        for vehicle in self.vehicles.iter_mut().flatten() {
            let faults = topics::discovered_mismatches(&vehicle.namespace, &discovered);
            new.extend(
                faults
                    .iter()
                    .filter(|f| !vehicle.mismatches.contains(f))
                    .cloned(),
            );
            vehicle.mismatches = faults;
        }
        new
    }

    /// Notes a log line of vehicle `k` as its problem on `/diagnostics` (WARN and ERROR).
    pub fn note(&mut self, k: usize, level: Level, text: &str, now: Instant) {
        if let Some(Some(vehicle)) = self.vehicles.get_mut(k) {
            if level != Level::Info {
                vehicle.problem = Some((level, text.to_owned(), now));
            }
        }
    }

    /// One status per vehicle, named `<node>/px4 <namespace>`.
    pub fn diagnostics(&self, node_name: &str, now: Instant) -> Vec<DiagnosticStatus> {
        (self.vehicles.iter().flatten())
            .map(|vehicle| {
                let bridge = &vehicle.bridge;
                let shown = (vehicle.problem.as_ref())
                    .filter(|(_, _, at)| now.saturating_duration_since(*at) < PROBLEM_SHOWN_FOR);
                let (level, message) = match shown {
                    _ if !vehicle.mismatches.is_empty() => {
                        (DiagnosticStatus::ERROR, vehicle.mismatches.join("; "))
                    }
                    Some((Level::Error, text, _)) => (DiagnosticStatus::ERROR, text.clone()),
                    Some((_, text, _)) => (DiagnosticStatus::WARN, text.clone()),
                    None => (DiagnosticStatus::OK, "PX4 bridge running".to_owned()),
                };
                let (sent, failed) = bridge.command_counts();
                let phase = bridge.phase().map_or("monitor", |phase| phase.name());
                let values = [
                    ("mode", format!("{:?}", bridge.mode()).to_lowercase()),
                    ("phase", phase.to_owned()),
                    ("telemetry_messages", bridge.telemetry_heard.to_string()),
                    ("telemetry_refused", bridge.refusals.to_string()),
                    ("commands_sent", sent.to_string()),
                    ("commands_failed", failed.to_string()),
                ];
                DiagnosticStatus {
                    level,
                    name: format!(
                        "{node_name}/px4 {}",
                        topics::out_namespace(&vehicle.namespace)
                    ),
                    message,
                    hardware_id: vehicle.namespace.clone(),
                    values: (values.into_iter())
                        .map(|(key, value)| KeyValue {
                            key: key.to_owned(),
                            value,
                        })
                        .collect(),
                }
            })
            .collect()
    }
}

/// Publishes `order` on UAV `uav`'s PX4 topics.
pub fn send(uav: &UavTopics, order: &Order) -> Result<(), String> {
    let Some(px4) = uav.px4.as_ref() else {
        return Ok(());
    };
    let sent = match order {
        Order::Mode(mode) => px4.mode.publish(*mode).map_err(|e| format!("{e:?}")),
        Order::Setpoint(setpoint) => px4
            .setpoint
            .publish(*setpoint)
            .map_err(|e| format!("{e:?}")),
        Order::Command(command) => px4.command.publish(*command).map_err(|e| format!("{e:?}")),
    };
    sent
}

/// A PX4 message to record: heard from PX4, or sent to it.
enum Px4Recorded<'a> {
    Telemetry(&'a crate::px4::Telemetry),
    Order(&'a crate::px4::offboard::Order),
}

impl super::Serving {
    /// Hands PX4's telemetry (`first`, then all that waits) to each UAV's bridge and ticks
    /// them; carries out their orders and logs; the states they derive, as the session's
    /// inputs (recorded as the UAV's `uav_state` and `battery_state`).
    pub(super) fn bridge_turn(
        &mut self,
        mut telemetry: Vec<Heard>,
        now: Instant,
    ) -> Vec<Input<Request>> {
        use crate::px4::BridgeOutput;
        telemetry.extend(drain_telemetry(&self.dds.uavs));
        let mut outputs = Vec::new();
        for (k, heard) in telemetry {
            match heard {
                Ok(message) => {
                    self.record_px4(k, &Px4Recorded::Telemetry(&message));
                    if let Some(Some(vehicle)) = self.px4.vehicles.get_mut(k) {
                        let heard = vehicle.bridge.telemetry(message, now);
                        outputs.extend(heard.into_iter().map(|output| (k, output)));
                    }
                }
                Err(skipped) => self.skipped(skipped),
            }
        }
        for (k, vehicle) in self.px4.vehicles.iter_mut().enumerate() {
            if let Some(vehicle) = vehicle {
                if now >= vehicle.bridge.next_tick() {
                    outputs.extend(vehicle.bridge.tick(now).into_iter().map(|o| (k, o)));
                }
            }
        }
        for warning in self.px4.silent_warnings(now) {
            rosout!(self.dds.node, LogLevel::Warn, "{warning}");
        }
        let mut inputs = Vec::new();
        for (k, output) in outputs {
            match output {
                BridgeOutput::State(state) => {
                    self.record_input(|t| t.uavs[k].state, "a UAV state", &state);
                    inputs.push(Input::State { uav: k, state });
                }
                BridgeOutput::Battery(battery) => {
                    self.record_input(|t| t.uavs[k].battery, "a battery state", &battery);
                    inputs.push(Input::Battery { uav: k, battery });
                }
                BridgeOutput::Order(order) => {
                    self.record_px4(k, &Px4Recorded::Order(&order));
                    if let Err(e) = send(&self.dds.uavs[k], &order) {
                        rosout!(
                            self.dds.node,
                            LogLevel::Error,
                            "cannot send PX4 {order:?}: {e}"
                        );
                    }
                }
                BridgeOutput::Log(level, text) => {
                    self.px4.note(k, level, &text, now);
                    self.carry_out(Effect::Log(level, text), now);
                }
                BridgeOutput::AdoptDatum(datum) => self.adopt_datum(datum),
            }
        }
        inputs
    }

    /// Records a PX4 message of UAV `k` on its channel.
    fn record_px4(&mut self, k: usize, message: &Px4Recorded<'_>) {
        use crate::px4::offboard::Order;
        use crate::px4::Telemetry;
        let Some(recording) = self.recording.as_mut() else {
            return;
        };
        let Some(Some(channels)) = recording.topics.uavs.get(k).map(|uav| uav.px4) else {
            return;
        };
        let (channel, cdr) = match message {
            Px4Recorded::Telemetry(Telemetry::Position(m)) => (channels.position, cdr::encode(m)),
            Px4Recorded::Telemetry(Telemetry::Status(m)) => (channels.status, cdr::encode(m)),
            Px4Recorded::Telemetry(Telemetry::Battery(m)) => (channels.battery, cdr::encode(m)),
            Px4Recorded::Telemetry(Telemetry::LandDetected(m)) => {
                (channels.land_detected, cdr::encode(m))
            }
            Px4Recorded::Telemetry(Telemetry::Ack(m)) => (channels.ack, cdr::encode(m)),
            Px4Recorded::Order(Order::Mode(m)) => (channels.mode, cdr::encode(m)),
            Px4Recorded::Order(Order::Setpoint(m)) => (channels.setpoint, cdr::encode(m)),
            Px4Recorded::Order(Order::Command(m)) => (channels.command, cdr::encode(m)),
        };
        let recorded = cdr
            .map_err(RecorderError::from)
            .and_then(|cdr| recording.recorder.record(channel, now_ns(), &cdr));
        recording.note(&self.dds.node, "a PX4 message", recorded);
    }

    /// Sets the datum parameters to PX4's origin (none was set): the shared parameters first,
    /// all three at once, then the node's parameter store (each set is then valid alone).
    fn adopt_datum(&mut self, datum: crate::geo::Datum) {
        let values = [
            ("datum_latitude_deg", datum.latitude_deg),
            ("datum_longitude_deg", datum.longitude_deg),
            ("datum_altitude_m", datum.altitude_m),
        ];
        {
            let mut current = self.dds.params.current.lock().expect("params lock");
            current.node.datum_latitude_deg = Some(datum.latitude_deg);
            current.node.datum_longitude_deg = Some(datum.longitude_deg);
            current.node.datum_altitude_m = Some(datum.altitude_m);
            let mut set = self.dds.params.set_at_run_time.lock().expect("params lock");
            for (name, value) in values {
                set.insert(name.to_owned(), serde_json::json!(value));
            }
        }
        self.dds.params.changed.store(true, Ordering::SeqCst);
        for (name, value) in values {
            let value = ros2_client::ParameterValue::Double(value);
            if let Err(e) = self.dds.node.set_parameter(name, value) {
                rosout!(self.dds.node, LogLevel::Warn, "cannot set {name}: {e}");
            }
        }
    }
}
