//! Replaying the PX4 bridge: the recorded telemetry of every vehicle, at the recorded session
//! turns' times, and the recorded plans, go through new bridges; every setpoint, mode message
//! and command each sends must be the bytes the node's sent, in the same turn and order.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use crate::interfaces::cdr;
use crate::interfaces::messages::{Plan as PlanMessage, SessionTurn};
use crate::params::{Params, Px4Bridge};
use crate::px4::offboard::Order;
use crate::px4::{topics, Bridge, BridgeOutput, Telemetry};

/// What the recording holds for this check, in recording order.
pub(super) enum Recorded {
    /// From the PX4 whose namespace begins `topic`.
    Telemetry {
        topic: String,
        telemetry: Telemetry,
    },
    /// Sent to it: the message's CDR bytes.
    Order {
        topic: String,
        cdr: Vec<u8>,
    },
    Turn(SessionTurn),
    /// A plan the node published on `topic` (and handed to that UAV's bridge).
    Plan {
        topic: String,
        plan: PlanMessage,
    },
}

/// How many orders were sent again, and every way they differ from the node's.
#[derive(Debug, Default)]
pub struct BridgeDecisions {
    pub orders_checked: usize,
    pub differences: Vec<String>,
}

/// One vehicle's bridge made again.
struct Replayed {
    bridge: Bridge,
    px4_namespace: String,
    /// Its plan topic's UAV name (empty: the node's own).
    uav_name: String,
    telemetry: Vec<Telemetry>,
    /// What the node sent it since the last turn.
    sent: VecDeque<Vec<u8>>,
}

/// Replays `events`; a recording without the session's first turn, or of a node without the
/// bridge, has nothing to check.
// Long: one replay loop over the recorded events, feeding each to the bridge it belongs to
// and comparing what it sends with what was recorded, one arm per event kind.
pub(super) fn check(events: Vec<Recorded>) -> BridgeDecisions {
    let mut decisions = BridgeDecisions::default();
    let mut events = events.into_iter().skip_while(
        |event| !matches!(event, Recorded::Turn(turn) if !turn.session_params.is_empty()),
    );
    let Some(Recorded::Turn(first)) = events.next() else {
        return decisions;
    };
    let Ok(params) = serde_json::from_str::<Params>(&first.session_params) else {
        return decisions;
    };
    if params.node.px4_bridge == Px4Bridge::Off {
        return decisions;
    }
    let started = Instant::now();
    let names = match params.node.fleet.is_empty() {
        true => vec![String::new()],
        false => params.node.fleet.clone(),
    };
    let namespaces = topics::vehicle_namespaces(&params.node.px4_namespace, &params.node.fleet);
    let mut vehicles: Vec<Replayed> = (names.into_iter().zip(namespaces))
        .filter_map(|(uav_name, px4_namespace)| {
            Some(Replayed {
                bridge: Bridge::from_params(&params, started)?,
                px4_namespace,
                uav_name,
                telemetry: Vec::new(),
                sent: VecDeque::new(),
            })
        })
        .collect();
    let of_px4 = |vehicles: &[Replayed], topic: &str| {
        (vehicles.iter())
            .position(|v| topic.starts_with(&topics::out_namespace(&v.px4_namespace)))
            .or_else(|| {
                (vehicles.iter())
                    .position(|v| topic.starts_with(&topics::in_namespace(&v.px4_namespace)))
            })
    };
    let mut turns = 0;
    for event in std::iter::once(Recorded::Turn(first)).chain(events) {
        match event {
            Recorded::Telemetry { topic, telemetry } => {
                if let Some(k) = of_px4(&vehicles, &topic) {
                    vehicles[k].telemetry.push(telemetry);
                }
            }
            Recorded::Order { topic, cdr } => {
                if let Some(k) = of_px4(&vehicles, &topic) {
                    vehicles[k].sent.push_back(cdr);
                }
            }
            Recorded::Plan { topic, plan } => {
                let uav = (vehicles.iter()).position(|v| {
                    v.uav_name.is_empty() || topic.starts_with(&format!("/{}/", v.uav_name))
                });
                if let Some(k) = uav {
                    vehicles[k].bridge.plan(&plan);
                }
            }
            Recorded::Turn(turn) => {
                turns += 1;
                let now = started + Duration::from_nanos(turn.time_ns);
                for vehicle in &mut vehicles {
                    if let Err(difference) = vehicle.turn(now, &mut decisions.orders_checked) {
                        decisions.differences.push(format!(
                            "PX4 {:?}, session turn {turns} at {:.6} s: {difference}",
                            vehicle.px4_namespace,
                            turn.time_ns as f64 * 1e-9
                        ));
                        return decisions;
                    }
                    if turn.inputs.contains('c') {
                        vehicle.bridge.clear();
                    }
                }
            }
        }
    }
    decisions
}

impl Replayed {
    /// The bridge's part of a node turn at `now`: the telemetry heard since the last, then a
    /// tick if one is due; its orders must be those recorded.
    fn turn(&mut self, now: Instant, checked: &mut usize) -> Result<(), String> {
        let mut outputs = Vec::new();
        for telemetry in std::mem::take(&mut self.telemetry) {
            outputs.extend(self.bridge.telemetry(telemetry, now));
        }
        if now >= self.bridge.next_tick() {
            outputs.extend(self.bridge.tick(now));
        }
        for output in outputs {
            let BridgeOutput::Order(order) = output else {
                continue;
            };
            let bytes = match &order {
                Order::Mode(m) => cdr::encode(m),
                Order::Setpoint(m) => cdr::encode(m),
                Order::Command(m) => cdr::encode(m),
            }
            .map_err(|e| e.to_string())?;
            match self.sent.pop_front() {
                Some(sent) if sent == bytes => *checked += 1,
                Some(_) => return Err(format!("sent {order:?}, not what the node sent")),
                None => return Err(format!("sent {order:?}, which the node did not")),
            }
        }
        match self.sent.len() {
            0 => Ok(()),
            n => Err(format!(
                "the node sent {n} more PX4 messages than the replay"
            )),
        }
    }
}

/// A recorded PX4 message of the type named `name` on `topic`, as this check reads it.
pub(super) fn decoded(topic: &str, name: &str, data: &[u8]) -> Result<Recorded, String> {
    let topic = topic.to_owned();
    let telemetry = |telemetry| Recorded::Telemetry {
        topic: topic.clone(),
        telemetry,
    };
    let decode_error = |e: cdr::CdrError| e.to_string();
    Ok(match name {
        "VehicleLocalPosition" => telemetry(Telemetry::Position(
            cdr::decode(data).map_err(decode_error)?,
        )),
        "VehicleStatus" => telemetry(Telemetry::Status(cdr::decode(data).map_err(decode_error)?)),
        "BatteryStatus" => telemetry(Telemetry::Battery(cdr::decode(data).map_err(decode_error)?)),
        "VehicleLandDetected" => telemetry(Telemetry::LandDetected(
            cdr::decode(data).map_err(decode_error)?,
        )),
        "VehicleCommandAck" => telemetry(Telemetry::Ack(cdr::decode(data).map_err(decode_error)?)),
        _ => Recorded::Order {
            topic: topic.clone(),
            cdr: data.to_vec(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::Geodesy;
    use crate::interfaces::messages::{Header, Point, Waypoint};
    use crate::params::{ModelParams, NodeParams};
    use crate::px4::frames::Px4Origin;
    use crate::px4::simulated_vehicle::{SimulatedConfig, SimulatedPx4};

    /// The node's part of a flight as it records it: telemetry, orders, a turn each 20 ms.
    // Long: a test fixture written out step by step (parameters, a simulated vehicle, a plan,
    // 20 ms turns): the recording it builds is what the replay tests read.
    fn recorded_flight() -> Vec<Recorded> {
        let params = Params {
            model: ModelParams {
                height_m: 10.0,
                ..ModelParams::default()
            },
            node: NodeParams {
                px4_bridge: Px4Bridge::Offboard,
                geodesy: Geodesy::Px4Aeqd,
                ..NodeParams::default()
            },
            ..Params::default()
        };
        let origin = Px4Origin {
            latitude_deg: 47.4,
            longitude_deg: 8.5,
            altitude_m: 500.0,
        };
        let started = Instant::now();
        let mut bridge = Bridge::from_params(&params, started).unwrap();
        let mut px4 = SimulatedPx4::new(SimulatedConfig::new(origin, params.model.speed_mps));
        let plan = PlanMessage {
            waypoints: vec![Waypoint {
                cluster_id: 1,
                position: Point {
                    x: 30.0,
                    y: 20.0,
                    z: 10.0,
                },
                node_count: 5,
                ..Waypoint::default()
            }],
            header: Header::default(),
            ..PlanMessage::default()
        };
        let mut events = Vec::new();
        let mut acks = Vec::new();
        for step in 0u64..400 {
            let time_ns = step * 20_000_000;
            let now = started + Duration::from_nanos(time_ns);
            px4.step(0.02);
            let mut heard: Vec<Telemetry> = acks.drain(..).map(Telemetry::Ack).collect();
            heard.push(Telemetry::Position(px4.local_position()));
            heard.push(Telemetry::Status(px4.status()));
            let mut outputs = Vec::new();
            for telemetry in heard {
                events.push(Recorded::Telemetry {
                    topic: "/fmu/out/x".into(),
                    telemetry: telemetry.clone(),
                });
                outputs.extend(bridge.telemetry(telemetry, now));
            }
            if now >= bridge.next_tick() {
                outputs.extend(bridge.tick(now));
            }
            for output in outputs {
                let BridgeOutput::Order(order) = output else {
                    continue;
                };
                let cdr = match &order {
                    Order::Mode(m) => {
                        px4.offboard_control_mode(m);
                        cdr::encode(m)
                    }
                    Order::Setpoint(m) => {
                        px4.trajectory_setpoint(m);
                        cdr::encode(m)
                    }
                    Order::Command(m) => {
                        acks.extend(px4.command(m));
                        cdr::encode(m)
                    }
                };
                let topic = "/fmu/in/x".into();
                events.push(Recorded::Order {
                    topic,
                    cdr: cdr.unwrap(),
                });
            }
            events.push(Recorded::Turn(SessionTurn {
                time_ns,
                session_params: match step {
                    0 => serde_json::to_string(&params).unwrap(),
                    _ => String::new(),
                },
                ..SessionTurn::default()
            }));
            if step == 0 {
                bridge.plan(&plan);
                events.push(Recorded::Plan {
                    topic: "/uav/plan".into(),
                    plan: plan.clone(),
                });
            }
        }
        assert!(px4.armed, "the recorded flight took off");
        events
    }

    #[test]
    fn a_recorded_flight_sends_the_same_orders_again_and_a_changed_one_is_a_difference() {
        let decisions = check(recorded_flight());
        assert!(
            decisions.differences.is_empty(),
            "{:?}",
            decisions.differences
        );
        assert!(
            decisions.orders_checked > 50,
            "{}",
            decisions.orders_checked
        );

        let mut events = recorded_flight();
        let last_order = (events.iter())
            .rposition(|e| matches!(e, Recorded::Order { .. }))
            .unwrap();
        if let Recorded::Order { cdr, .. } = &mut events[last_order] {
            cdr[12] ^= 1;
        }
        let decisions = check(events);
        assert_eq!(
            decisions.differences.len(),
            1,
            "{:?}",
            decisions.differences
        );
        assert!(decisions.differences[0].contains("not what the node sent"));
    }
}
