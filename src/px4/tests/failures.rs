//! What goes wrong in flight: refusals, silence, a pilot, an EKF reset, stale and bad telemetry.

use super::*;
use crate::instance::InstanceDistribution;
use crate::px4::offboard::{Order, Phase};
use crate::px4::simulated_vehicle::SimulatedConfig;
use crate::px4::{BridgeOutput, Telemetry};
use crate::session::Level;

fn small_plan(params: &Params) -> PlanMessage {
    let instance = InstanceDistribution {
        side_m: 300.0,
        fixed_node_count: Some(10),
    }
    .generate(3, 5);
    plan_of(&instance, params)
}

#[test]
fn a_refused_arm_is_said_and_retried_with_back_off_until_accepted() {
    let params = params();
    let plan = small_plan(&params);
    let sim = SimulatedConfig {
        arm_refusals: 2,
        ..SimulatedConfig::new(ORIGIN, params.model.speed_mps)
    };
    let mut flight = Flight::new(&params, sim, None);
    flight.bridge.plan(&plan);
    flight.run_until(600.0, |f| f.phase() == Phase::Landed);
    let arms = (flight.commands.iter())
        .filter(|&&c| c == VEHICLE_CMD_COMPONENT_ARM_DISARM)
        .count();
    assert_eq!(arms, 3, "two refusals, then accepted");
    let errors = flight.errors();
    assert_eq!(errors.len(), 2, "{errors:?}");
    assert!(errors[0].contains("VEHICLE_CMD_COMPONENT_ARM_DISARM") && errors[0].contains("DENIED"));
    assert!(errors[0].contains("trying again in 1 s") && errors[1].contains("in 2 s"));
    assert_eq!(flight.bridge.command_counts().1, 2);
}

#[test]
fn an_unanswered_command_is_said_and_sent_again_no_faster_than_the_back_off() {
    let params = params();
    let plan = small_plan(&params);
    let sim = SimulatedConfig {
        answers_commands: false,
        ..SimulatedConfig::new(ORIGIN, params.model.speed_mps)
    };
    let mut flight = Flight::new(&params, sim, None);
    flight.bridge.plan(&plan);
    flight.run_until(40.0, |f| f.clock_s() >= 39.0);
    // Sent at 1 s, then again 1 s (the ack timeout) plus 1, 2, 4, 8, 8 s (the back-off)
    // after each: at 3, 6, 11, 20, 29 and 38 s.
    assert_eq!(flight.commands, [VEHICLE_CMD_DO_SET_MODE; 7]);
    let errors = flight.errors();
    assert_eq!(errors.len(), 6, "{errors:?}");
    assert!(
        errors.iter().all(|e| e.contains(
            "VEHICLE_CMD_DO_SET_MODE (offboard) failed: no \
        vehicle_command_ack within 1.0 s"
        )),
        "{errors:?}"
    );
    assert!(errors[3].contains("in 8 s"), "{errors:?}");
    assert_eq!(flight.phase(), Phase::Engaging);
    assert!(!flight.px4.armed);
}

#[test]
fn when_a_pilot_takes_over_the_bridge_stops_commanding() {
    let params = params();
    let mut flight = Flight::following(&params, &small_plan(&params));
    flight.run_until(600.0, |f| {
        f.states.len() >= 10 && f.phase() == Phase::Flying
    });
    flight.px4.pilot_takes_over();
    flight.step();
    flight.step();
    flight.step();
    flight.step();
    flight.step();
    flight.step();
    assert!(
        matches!(flight.phase(), Phase::Released { .. }),
        "{:?}",
        flight.phase()
    );
    let commands = flight.commands.len();
    let mut streamed_after = 0;
    for _ in 0..200 {
        flight.step();
        let outputs = flight.bridge.tick(flight.now);
        streamed_after += outputs
            .iter()
            .filter(|o| matches!(o, BridgeOutput::Order(_)))
            .count();
    }
    assert_eq!(
        streamed_after, 0,
        "no setpoint, no command after the pilot took over"
    );
    assert_eq!(flight.commands.len(), commands);
    assert_eq!(flight.px4.nav_state, 2, "the pilot still has it");
    assert!(flight
        .logs
        .iter()
        .any(|(l, t)| *l == Level::Warn && t.contains("left offboard")));
}

#[test]
fn an_ekf_origin_reset_mid_flight_leaves_the_mission_where_it_was() {
    let params = params();
    let plan = plan_of(&five_heads_over_a_kilometre(), &params);
    let mut flight = Flight::new(
        &params,
        SimulatedConfig::new(ORIGIN, params.model.speed_mps),
        None,
    );
    flight.bridge.plan(&plan);
    flight.run_until(3000.0, |f| {
        f.states
            .last()
            .is_some_and(|s| s.collected_cluster_ids.len() == 2)
    });
    let before = flight.bridge.vehicle().fix.unwrap().planner;
    flight.px4.reset_origin(35.0, -20.0);
    flight.step();
    let after = flight.bridge.vehicle().fix.unwrap().planner;
    let moved_m = (after.x_m - before.x_m).hypot(after.y_m - before.y_m);
    assert!(
        moved_m < 1.0,
        "the planner position jumped {moved_m} m with the reset"
    );
    assert!(flight.logs.iter().any(|(_, t)| t.contains("EKF reset")));
    flight.run_until(3000.0, |f| f.phase() == Phase::Landed);
    let flown = flown_total_aoi(&flight.track, &plan, &params);
    let collected = flight.states.last().unwrap().collected_cluster_ids.len();
    assert_eq!(collected, 5);
    // Landed at the base, in the new origin's frame (35 m north and 20 m west of the old).
    let base_ned = [-35.0, 20.0];
    let off_m = (flight.px4.position[0] - base_ned[0]).hypot(flight.px4.position[1] - base_ned[1]);
    assert!(
        off_m < params.node.px4_acceptance_radius_m,
        "landed {off_m} m from the base"
    );
    assert!(flown > 0.0);
}

#[test]
fn stale_telemetry_holds_the_setpoint_and_raises_an_error() {
    let params = params();
    let mut flight = Flight::following(&params, &small_plan(&params));
    flight.run_until(600.0, |f| f.phase() == Phase::Flying && f.clock_s() > 8.0);
    flight.silent = true;
    let mut setpoints = Vec::new();
    for _ in 0..100 {
        flight.now += STEP;
        flight.px4.step(STEP.as_secs_f64());
        for output in flight.bridge.tick(flight.now) {
            match output {
                BridgeOutput::Order(Order::Setpoint(s)) => setpoints.push(s.position),
                BridgeOutput::Order(Order::Mode(m)) => flight.px4.offboard_control_mode(&m),
                BridgeOutput::Log(level, text) => flight.logs.push((level, text)),
                _ => {}
            }
        }
    }
    let errors = flight.errors();
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].contains("no vehicle_local_position"));
    assert!(
        setpoints.len() >= 15,
        "the stream goes on: {}",
        setpoints.len()
    );
    assert!(setpoints.windows(2).skip(5).all(|w| w[0] == w[1]), "held");
    assert_eq!(
        flight.px4.nav_state, NAVIGATION_STATE_OFFBOARD,
        "PX4 kept offboard"
    );
    flight.silent = false;
    flight.run_until(600.0, |f| f.phase() == Phase::Landed);
}

#[test]
fn bad_telemetry_is_refused_with_the_reason_and_the_last_good_values_kept() {
    let params = params();
    let mut flight = Flight::new(
        &params,
        SimulatedConfig::new(ORIGIN, params.model.speed_mps),
        None,
    );
    flight.step();
    let good = flight.bridge.vehicle().fix.unwrap();
    let now = flight.now;
    flight
        .bridge
        .telemetry(Telemetry::Battery(flight.px4.battery_status()), now);
    let nan = VehicleLocalPosition {
        x: f32::NAN,
        timestamp: good.message.timestamp + 1,
        ..good.message
    };
    let back = VehicleLocalPosition {
        timestamp: good.message.timestamp - 1,
        x: 50.0,
        ..good.message
    };
    let invalid = VehicleLocalPosition {
        xy_valid: false,
        timestamp: good.message.timestamp + 2,
        ..good.message
    };
    let battery = BatteryStatus {
        connected: true,
        remaining: 1.5,
        ..BatteryStatus::default()
    };
    let mut said = Vec::new();
    for message in [
        Telemetry::Position(nan),
        Telemetry::Position(back),
        Telemetry::Position(invalid),
        Telemetry::Battery(battery),
    ] {
        for output in flight.bridge.telemetry(message, now) {
            if let BridgeOutput::Log(Level::Warn, text) = output {
                said.push(text);
            }
        }
    }
    assert_eq!(said.len(), 4, "{said:?}");
    assert!(said[0].contains("not finite"));
    assert!(said[1].contains("goes back"));
    assert!(said[2].contains("xy_valid"));
    assert!(said[3].contains("remaining = 1.5"));
    assert_eq!(flight.bridge.refusals, 4);
    let kept = flight.bridge.vehicle().fix.unwrap();
    assert_eq!(kept.message, good.message, "the last good position is kept");
    assert_eq!(flight.bridge.vehicle().battery_remaining, Some(1.0));
    // PX4's invalid value is "unknown", not an error.
    let unknown = BatteryStatus {
        remaining: -1.0,
        ..battery
    };
    assert!(flight
        .bridge
        .telemetry(Telemetry::Battery(unknown), now)
        .is_empty());
    assert_eq!(flight.bridge.vehicle().battery_remaining, None);
}

#[test]
fn without_a_datum_px4_s_origin_becomes_it() {
    let params = params();
    let mut flight = Flight::new(
        &params,
        SimulatedConfig::new(ORIGIN, params.model.speed_mps),
        None,
    );
    let outputs = flight
        .bridge
        .telemetry(Telemetry::Position(flight.px4.local_position()), flight.now);
    let adopted: Vec<&Datum> = (outputs.iter())
        .filter_map(|o| match o {
            BridgeOutput::AdoptDatum(datum) => Some(datum),
            _ => None,
        })
        .collect();
    assert_eq!(adopted.len(), 1);
    assert_eq!(adopted[0].latitude_deg, ORIGIN.latitude_deg);
    assert_eq!(adopted[0].altitude_m, ORIGIN.altitude_m);
    let again = flight
        .bridge
        .telemetry(Telemetry::Position(flight.px4.local_position()), flight.now);
    assert!(!again
        .iter()
        .any(|o| matches!(o, BridgeOutput::AdoptDatum(_))));
}
