//! The bridge flying the simulated PX4 in one process, with a made-up clock: every case of a
//! flight without DDS.

use std::time::{Duration, Instant};

use super::frames::Px4Origin;
use super::messages::*;
use super::offboard::{Order, Phase};
use super::simulated_vehicle::{SimulatedConfig, SimulatedPx4};
use super::vehicle::VehicleConfig;
use super::{Bridge, BridgeOutput, Telemetry};
use crate::geo::{Datum, Geodesy};
use crate::instance::{Instance, InstanceDistribution};
use crate::interfaces::messages::{ClusterReport, Header, Plan as PlanMessage, UavState};
use crate::interfaces::on_board::OnBoard;
use crate::params::{Params, Px4Bridge, Strategy};
use crate::plan::Planner;
use crate::progress::Progress;
use crate::session::Level;

const ORIGIN: Px4Origin = Px4Origin {
    latitude_deg: 47.397742,
    longitude_deg: 8.545594,
    altitude_m: 488.0,
};
const STEP: Duration = Duration::from_millis(20);

fn params() -> Params {
    Params {
        strategy: Strategy::Exact,
        height_m: 30.0,
        ..Params::default()
    }
}

fn plan_of(instance: &Instance, params: &Params) -> PlanMessage {
    let plan = Planner::new(params.clone())
        .unwrap()
        .plan(instance, &Progress::hidden())
        .unwrap();
    PlanMessage::from_plan(&plan, Header::default(), 1, None, false)
}

fn config(params: &Params, datum: Option<Datum>) -> VehicleConfig {
    VehicleConfig {
        datum,
        geodesy: Geodesy::Px4Aeqd,
        frame_id: params.frame_id.clone(),
        height_m: params.height_m,
        acceptance_radius_m: params.px4_acceptance_radius_m,
        node_collection_time_s: params.node_collection_time_s,
    }
}

/// The simulated PX4, the bridge, and what passed between them.
struct Flight {
    px4: SimulatedPx4,
    bridge: Bridge,
    start: Instant,
    now: Instant,
    acks: Vec<VehicleCommandAck>,
    states: Vec<UavState>,
    batteries: Vec<crate::interfaces::messages::BatteryState>,
    logs: Vec<(Level, String)>,
    commands: Vec<u32>,
    /// The simulator's own track: (time s, planner x, y, height).
    track: Vec<(f64, [f64; 3])>,
    /// Telemetry of the position is withheld while this is set (a dead link).
    silent: bool,
}

impl Flight {
    fn new(params: &Params, sim: SimulatedConfig, datum: Option<Datum>) -> Self {
        let start = Instant::now();
        Self {
            px4: SimulatedPx4::new(sim),
            bridge: Bridge::new(Px4Bridge::Offboard, config(params, datum), start),
            start,
            now: start,
            acks: Vec::new(),
            states: Vec::new(),
            batteries: Vec::new(),
            logs: Vec::new(),
            commands: Vec::new(),
            track: Vec::new(),
            silent: false,
        }
    }

    fn clock_s(&self) -> f64 {
        (self.now - self.start).as_secs_f64()
    }

    /// One step of 20 ms: the vehicle moves, PX4 publishes, the bridge answers.
    fn step(&mut self) {
        self.now += STEP;
        self.px4.step(STEP.as_secs_f64());
        let mut telemetry = Vec::new();
        telemetry.extend(self.acks.drain(..).map(Telemetry::Ack));
        if !self.silent {
            telemetry.push(Telemetry::Position(self.px4.local_position()));
        }
        let step = ((self.now - self.start).as_millis() / 20) as u64;
        if step % 5 == 0 {
            telemetry.push(Telemetry::Status(self.px4.status()));
            telemetry.push(Telemetry::LandDetected(self.px4.land_detected()));
        }
        if step % 50 == 0 {
            telemetry.push(Telemetry::Battery(self.px4.battery_status()));
        }
        let mut outputs = Vec::new();
        for message in telemetry {
            outputs.extend(self.bridge.telemetry(message, self.now));
        }
        outputs.extend(self.bridge.tick(self.now));
        for output in outputs {
            match output {
                BridgeOutput::Order(Order::Mode(mode)) => self.px4.offboard_control_mode(&mode),
                BridgeOutput::Order(Order::Setpoint(s)) => self.px4.trajectory_setpoint(&s),
                BridgeOutput::Order(Order::Command(command)) => {
                    self.commands.push(command.command);
                    self.acks.extend(self.px4.command(&command));
                }
                BridgeOutput::State(state) => self.states.push(state),
                BridgeOutput::Log(level, text) => self.logs.push((level, text)),
                BridgeOutput::Battery(battery) => self.batteries.push(battery),
                BridgeOutput::AdoptDatum(_) => {}
            }
        }
        if let Some(fix) = self.bridge.vehicle().fix {
            let p = fix.planner;
            self.track
                .push((self.clock_s(), [p.x_m, p.y_m, p.height_m]));
        }
    }

    fn run_until(&mut self, limit_s: f64, done: impl Fn(&Self) -> bool) {
        while !done(self) {
            assert!(
                self.clock_s() < limit_s,
                "not done within {limit_s} s: {:?}",
                self.logs
            );
            self.step();
        }
    }

    fn phase(&self) -> Phase {
        self.bridge.phase().unwrap().clone()
    }

    fn errors(&self) -> Vec<&String> {
        (self.logs.iter())
            .filter(|(level, _)| *level == Level::Error)
            .map(|(_, text)| text)
            .collect()
    }
}

/// The total AoI of the flown track (the spec's sum, each hover from the first moment the
/// track came within `radius_m` of its point), landing the first time it is back above
/// the landing point after the last hover.
fn flown_total_aoi(track: &[(f64, [f64; 3])], plan: &PlanMessage, params: &Params) -> f64 {
    let radius_m = params.px4_acceptance_radius_m;
    let near = |p: [f64; 3], x: f64, y: f64| {
        let (dx, dy, dz) = (p[0] - x, p[1] - y, p[2] - params.height_m);
        (dx * dx + dy * dy + dz * dz).sqrt() <= radius_m
    };
    let mut on_board = OnBoard::default();
    let mut from = 0;
    for waypoint in &plan.waypoints {
        let (x, y) = (waypoint.position.x, waypoint.position.y);
        let arrival = (from..track.len())
            .find(|&i| near(track[i].1, x, y))
            .unwrap_or_else(|| panic!("cluster {} never reached", waypoint.cluster_id));
        on_board.collect(
            waypoint.node_count,
            track[arrival].0,
            params.node_collection_time_s,
        );
        from = arrival;
    }
    let landing = (from..track.len())
        .find(|&i| near(track[i].1, plan.start.x, plan.start.y))
        .expect("back at the landing point");
    on_board.age_sum_s(track[landing].0)
}

/// Flies `plan` from the ground to the landing; the flight and the AoI of its track.
fn fly_whole_plan(params: &Params, plan: &PlanMessage, sim: SimulatedConfig) -> (Flight, f64) {
    let mut flight = Flight::new(params, sim, Some(ORIGIN.datum().unwrap()));
    flight.bridge.plan(plan);
    flight.run_until(3000.0, |f| f.phase() == Phase::Landed);
    let flown = flown_total_aoi(&flight.track, plan, params);
    (flight, flown)
}

#[test]
fn the_bridge_flies_a_whole_plan_and_its_aoi_is_the_plan_s_less_what_braking_costs() {
    let params = params();
    let instance = InstanceDistribution {
        side_m: 1000.0,
        fixed_node_count: None,
    }
    .generate(5, 3);
    let plan = plan_of(&instance, &params);
    let sim = SimulatedConfig::new(ORIGIN, params.speed_mps);
    let acceleration = sim.max_acceleration_mps2;
    let (flight, flown) = fly_whole_plan(&params, &plan, sim.clone());

    assert!(flight.errors().is_empty(), "{:?}", flight.errors());
    let last = flight.states.last().unwrap();
    let mut collected = last.collected_cluster_ids.clone();
    collected.sort_unstable();
    assert_eq!(
        collected,
        (0..5).collect::<Vec<u32>>(),
        "every cluster collected"
    );
    // Offboard asked for after the stream ran, then armed, then landed.
    assert_eq!(
        flight.commands,
        [
            VEHICLE_CMD_DO_SET_MODE,
            VEHICLE_CMD_COMPONENT_ARM_DISARM,
            VEHICLE_CMD_NAV_LAND
        ]
    );
    assert!(!flight.px4.armed && flight.px4.landed);
    let landed_m = flight.px4.position[0].hypot(flight.px4.position[1]);
    assert!(
        landed_m < params.px4_acceptance_radius_m,
        "landed {landed_m} m from the base"
    );
    // Every hover at its point for at least its duration.
    for waypoint in &plan.waypoints {
        let hover_s = f64::from(waypoint.hover_duration.sec)
            + f64::from(waypoint.hover_duration.nanosec) * 1e-9;
        let within: f64 = (flight.track.windows(2))
            .filter(|pair| {
                let p = pair[1].1;
                let (dx, dy) = (p[0] - waypoint.position.x, p[1] - waypoint.position.y);
                dx.hypot(dy).hypot(p[2] - params.height_m) <= params.px4_acceptance_radius_m
            })
            .map(|pair| pair[1].0 - pair[0].0)
            .sum();
        assert!(
            within >= hover_s,
            "cluster {}: {within} s < {hover_s} s",
            waypoint.cluster_id
        );
    }
    // The model flies at v from the first instant; a vehicle that accelerates at a loses up
    // to v / a on every leg (starting and stopping), so each packet ages by that for every
    // leg after its hover.
    let braking_s = params.speed_mps / acceleration;
    let legs = plan.waypoints.len() + 1;
    let braking_aoi: f64 = (plan.waypoints.iter().enumerate())
        .map(|(i, w)| f64::from(w.node_count) * (legs - 1 - i) as f64 * braking_s)
        .sum();
    let gap = (flown - plan.total_aoi) / plan.total_aoi;
    eprintln!(
        "a = {acceleration} m/s^2: flown total AoI {flown:.1} s, planned {:.1} s ({:+.2} %), \
         planned with braking {:.1} s",
        plan.total_aoi,
        100.0 * gap,
        plan.total_aoi + braking_aoi
    );
    assert!(
        flown >= 0.99 * plan.total_aoi,
        "flown {flown} s, planned {}",
        plan.total_aoi
    );
    assert!(
        flown <= 1.01 * (plan.total_aoi + braking_aoi),
        "flown {flown} s"
    );

    // A vehicle that reaches v at once (a = 500 m/s^2) flies the model's AoI within 1 %.
    let agile = SimulatedConfig {
        max_acceleration_mps2: 500.0,
        ..sim
    };
    let (_, flown) = fly_whole_plan(&params, &plan, agile);
    let gap = (flown - plan.total_aoi) / plan.total_aoi;
    eprintln!(
        "a = 500 m/s^2: flown total AoI {flown:.1} s ({:+.2} %)",
        100.0 * gap
    );
    assert!(
        gap.abs() <= 0.01,
        "flown {flown} s against planned {} s",
        plan.total_aoi
    );
}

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
        ..SimulatedConfig::new(ORIGIN, params.speed_mps)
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
        ..SimulatedConfig::new(ORIGIN, params.speed_mps)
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
    let plan = small_plan(&params);
    let mut flight = Flight::new(
        &params,
        SimulatedConfig::new(ORIGIN, params.speed_mps),
        None,
    );
    flight.bridge.plan(&plan);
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
    let instance = InstanceDistribution {
        side_m: 1000.0,
        fixed_node_count: None,
    }
    .generate(5, 3);
    let plan = plan_of(&instance, &params);
    let mut flight = Flight::new(
        &params,
        SimulatedConfig::new(ORIGIN, params.speed_mps),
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
        off_m < params.px4_acceptance_radius_m,
        "landed {off_m} m from the base"
    );
    assert!(flown > 0.0);
}

#[test]
fn stale_telemetry_holds_the_setpoint_and_raises_an_error() {
    let params = params();
    let plan = small_plan(&params);
    let mut flight = Flight::new(
        &params,
        SimulatedConfig::new(ORIGIN, params.speed_mps),
        None,
    );
    flight.bridge.plan(&plan);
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
        SimulatedConfig::new(ORIGIN, params.speed_mps),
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
        SimulatedConfig::new(ORIGIN, params.speed_mps),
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

/// The node's whole loop without DDS: the session decides, the planner plans, the bridge
/// flies the simulated PX4 and turns its telemetry into the session's inputs. What the
/// battery did, the plans published, and the flight.
struct ClosedLoop {
    flight: Flight,
    plans: Vec<PlanMessage>,
}

fn closed_loop(params: &Params, instance: &Instance, sim: SimulatedConfig) -> ClosedLoop {
    use crate::interfaces::plan_input::Planners;
    use crate::session::{Effect, Input, Planned, Session};
    use std::sync::Arc;

    let mut flight = Flight::new(params, sim, Some(ORIGIN.datum().unwrap()));
    let mut session = Session::new(params, flight.now);
    let mut planners = Planners::default();
    let mut inputs: Vec<Input<()>> = (instance.clusters.iter())
        .map(|c| Input::Report(ClusterReport::upsert(c, &params.frame_id)))
        .collect();
    let mut plans = Vec::new();
    while flight.phase() != Phase::Landed {
        assert!(flight.clock_s() < 600.0, "not landed: {:?}", flight.logs);
        let before = (flight.states.len(), flight.batteries.len());
        flight.step();
        let states = flight.states[before.0..].iter().cloned();
        inputs.extend(states.map(|state| Input::State { uav: 0, state }));
        let batteries = flight.batteries[before.1..].iter().cloned();
        inputs.extend(batteries.map(|battery| Input::Battery { uav: 0, battery }));
        let mut finished = Vec::new();
        for effect in session.turn(std::mem::take(&mut inputs), params, flight.now) {
            match effect {
                Effect::Plan(job) => {
                    let outcome = planners.plan(&job);
                    finished.push(Input::Planned(Planned {
                        job: Arc::from(job),
                        outcome,
                        improving: None,
                    }));
                }
                Effect::Publish { planned, plan_seq } => {
                    let part = planned.job.parts(&planned.outcome).remove(0);
                    let message = PlanMessage::from_plan(
                        &part.plan,
                        Header::default(),
                        plan_seq,
                        part.state,
                        false,
                    );
                    flight.bridge.plan(&message);
                    plans.push(message);
                }
                _ => {}
            }
        }
        inputs.extend(finished);
    }
    ClosedLoop { flight, plans }
}

#[test]
fn a_battery_draining_faster_than_modelled_replans_skips_clusters_and_lands_with_energy_left() {
    let flight_power_w = crate::model::energy::PowerModel::new(&params()).flight_power_w(15.0);
    let instance = InstanceDistribution {
        side_m: 600.0,
        fixed_node_count: Some(10),
    }
    .generate(6, 4);
    let planned = plan_of(&instance, &params());
    // A battery the planned mission would use a third of, spent 3.5 x faster than modelled
    // (the simulated vehicle draws the model's flight power, times 3.5, whenever armed).
    let capacity_j = 3.0 * planned.energy;
    let params = Params {
        battery_capacity_j: capacity_j,
        ..params()
    };
    let sim = SimulatedConfig {
        battery_drain_per_s: 3.5 * flight_power_w / capacity_j,
        ..SimulatedConfig::new(ORIGIN, params.speed_mps)
    };
    let run = closed_loop(&params, &instance, sim);
    let flight = &run.flight;
    let collected = flight.states.last().unwrap().collected_cluster_ids.len();
    let skipped: Vec<&PlanMessage> = (run.plans.iter())
        .filter(|p| !p.skipped_cluster_ids.is_empty())
        .collect();
    eprintln!(
        "{} plans, {} skipping clusters; collected {collected} of 6; landed with {:.1} % left",
        run.plans.len(),
        skipped.len(),
        100.0 * flight.px4.battery_remaining
    );
    assert!(
        !skipped.is_empty(),
        "the node replanned within the shrinking budget"
    );
    assert!(collected < 6, "clusters were skipped");
    assert!(collected >= 1);
    assert!(flight.px4.landed && !flight.px4.armed);
    let off_m = flight.px4.position[0].hypot(flight.px4.position[1]);
    assert!(
        off_m < params.px4_acceptance_radius_m,
        "landed {off_m} m from the base"
    );
    assert!(
        flight.px4.battery_remaining > 0.0,
        "landed with energy left"
    );
}
