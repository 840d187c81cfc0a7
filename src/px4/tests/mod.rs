//! The bridge flying the simulated PX4 in one process, with a made-up clock: every case of a
//! flight without DDS. Here the harness; `whole_plan`, `failures` and `closed_loop` (the session,
//! the planner and the bridge together) the cases.

use std::time::{Duration, Instant};

use super::frames::Px4Origin;
use super::messages::*;
use super::offboard::{Order, Phase};
use super::simulated_vehicle::{SimulatedConfig, SimulatedPx4};
use super::vehicle::VehicleConfig;
use super::{Bridge, BridgeOutput, Telemetry};
use crate::geo::{Datum, Geodesy};
use crate::instance::Instance;
use crate::interfaces::messages::{Header, Plan as PlanMessage, UavState};
use crate::interfaces::on_board::OnBoard;
use crate::params::{ModelParams, Params, PlannerParams, Px4Bridge, Strategy};
use crate::plan::Planner;
use crate::progress::Progress;
use crate::session::Level;

mod closed_loop;
mod failures;
mod whole_plan;

pub(super) const ORIGIN: Px4Origin = Px4Origin {
    latitude_deg: 47.397742,
    longitude_deg: 8.545594,
    altitude_m: 488.0,
};
pub(super) const STEP: Duration = Duration::from_millis(20);

pub(super) fn params() -> Params {
    Params {
        model: ModelParams {
            height_m: 30.0,
            ..ModelParams::default()
        },
        planner: PlannerParams {
            strategy: Strategy::Exact,
            ..PlannerParams::default()
        },
        ..Params::default()
    }
}

pub(super) fn plan_of(instance: &Instance, params: &Params) -> PlanMessage {
    let plan = Planner::new(params.clone())
        .unwrap()
        .plan(instance, &Progress::hidden())
        .unwrap()
        .into_single()
        .unwrap();
    PlanMessage::from_plan(&plan, Header::default(), 1, None, false)
}

/// The plan-sized instance of most cases: 5 heads on a 1 km square.
pub(super) fn five_heads_over_a_kilometre() -> Instance {
    crate::instance::InstanceDistribution {
        side_m: 1000.0,
        fixed_node_count: None,
    }
    .generate(5, 3)
}

pub(super) fn config(params: &Params, datum: Option<Datum>) -> VehicleConfig {
    VehicleConfig {
        datum,
        geodesy: Geodesy::Px4Aeqd,
        frame_id: params.node.frame_id.clone(),
        height_m: params.model.height_m,
        acceptance_radius_m: params.node.px4_acceptance_radius_m,
        node_collection_time_s: params.model.node_collection_time_s,
    }
}

/// The simulated PX4, the bridge, and what passed between them.
pub(super) struct Flight {
    pub(super) px4: SimulatedPx4,
    pub(super) bridge: Bridge,
    pub(super) start: Instant,
    pub(super) now: Instant,
    pub(super) acks: Vec<VehicleCommandAck>,
    pub(super) states: Vec<UavState>,
    pub(super) batteries: Vec<crate::interfaces::messages::BatteryState>,
    pub(super) logs: Vec<(Level, String)>,
    pub(super) commands: Vec<u32>,
    /// The simulator's own track: (time s, planner x, y, height).
    pub(super) track: Vec<(f64, [f64; 3])>,
    /// Telemetry of the position is withheld while this is set (a dead link).
    pub(super) silent: bool,
}

impl Flight {
    pub(super) fn new(params: &Params, sim: SimulatedConfig, datum: Option<Datum>) -> Self {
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

    /// On the ground at the origin, the bridge following `plan`, with no datum set.
    pub(super) fn following(params: &Params, plan: &PlanMessage) -> Self {
        let sim = SimulatedConfig::new(ORIGIN, params.model.speed_mps);
        let mut flight = Self::new(params, sim, None);
        flight.bridge.plan(plan);
        flight
    }

    pub(super) fn clock_s(&self) -> f64 {
        (self.now - self.start).as_secs_f64()
    }

    /// One step of 20 ms: the vehicle moves, PX4 publishes, the bridge answers.
    pub(super) fn step(&mut self) {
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

    pub(super) fn run_until(&mut self, limit_s: f64, done: impl Fn(&Self) -> bool) {
        while !done(self) {
            assert!(
                self.clock_s() < limit_s,
                "not done within {limit_s} s: {:?}",
                self.logs
            );
            self.step();
        }
    }

    pub(super) fn phase(&self) -> Phase {
        self.bridge.phase().unwrap().clone()
    }

    pub(super) fn errors(&self) -> Vec<&String> {
        (self.logs.iter())
            .filter(|(level, _)| *level == Level::Error)
            .map(|(_, text)| text)
            .collect()
    }
}

/// The total AoI of the flown track (the spec's sum, each hover from the first moment the
/// track came within `radius_m` of its point), landing the first time it is back above
/// the landing point after the last hover.
pub(super) fn flown_total_aoi(
    track: &[(f64, [f64; 3])],
    plan: &PlanMessage,
    params: &Params,
) -> f64 {
    let radius_m = params.node.px4_acceptance_radius_m;
    let near = |p: [f64; 3], x: f64, y: f64| {
        let (dx, dy, dz) = (p[0] - x, p[1] - y, p[2] - params.model.height_m);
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
            params.model.node_collection_time_s,
        );
        from = arrival;
    }
    let landing = (from..track.len())
        .find(|&i| near(track[i].1, plan.start.x, plan.start.y))
        .expect("back at the landing point");
    on_board.age_sum_s(track[landing].0)
}
