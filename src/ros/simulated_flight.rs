//! A stand-in for a UAV that flies the node's plans: it reports the clusters of an instance,
//! flies the plan at the spec's speed in accelerated time, publishes `uav_state` halfway along
//! every leg (a position-only update) and after every hover (a collection, which replans), adds
//! new heads mid-flight, and follows each new plan. Its own bookkeeping of every packet's age
//! gives the mission's total AoI on landing, to compare with the spec's formula. With a
//! battery it also spends energy as the model says (times a factor: wind), publishes
//! `battery_state` with every state, and fails loudly if the battery runs dry.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use nalgebra::Point2;
use ros2_client::{Context, NodeName, NodeOptions};
use serde::Serialize;

use super::error::{dds_error, NodeError};
use super::node::participant;
use super::topics::{self, DdsTopic};
use crate::instance::{Cluster, Instance};
use crate::interfaces::messages::{BatteryState, ClusterReport, Header, Plan, Time, UavState};
use crate::interfaces::on_board::OnBoard;
use crate::model::energy::PowerModel;
use crate::params::Params;
use crate::ros::security::Security;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FlightError {
    #[error(transparent)]
    Dds(#[from] NodeError),
    #[error("no plan from a node in {namespace} {waiting_for} within {timeout:?}")]
    NoPlan {
        namespace: String,
        waiting_for: String,
        timeout: Duration,
    },
    #[error(
        "the battery ran dry {at}: {deficit_j:.1} J short (the plans promised a margin; the \
         UAV spends {spend_factor} x what the model predicts)"
    )]
    RanDry {
        at: String,
        deficit_j: f64,
        spend_factor: f64,
    },
}

/// The battery of a simulated UAV, spending as the node's model predicts times `spend_factor`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulatedBattery {
    /// P_mov(v), P_hov and P_com of the node's model (W).
    pub flight_power_w: f64,
    pub hover_power_w: f64,
    pub comm_power_w: f64,
    /// A full battery (J), the node's `battery_capacity_j`: the UAV takes off with it and
    /// reports `percentage` = what is left / this.
    pub capacity_j: f64,
    /// Joules spent per joule the model predicts: 1 in still air, above 1 against the wind.
    pub spend_factor: f64,
}

impl SimulatedBattery {
    /// The battery `params` configure (`None` without one, `battery_capacity_j` = 0).
    pub fn from_params(params: &Params, spend_factor: f64) -> Option<Self> {
        let power = PowerModel::new(params);
        (params.node.battery_capacity_j > 0.0).then_some(Self {
            flight_power_w: power.flight_power_w(params.model.speed_mps),
            hover_power_w: power.hover_power_w(),
            comm_power_w: power.comm_power_w,
            capacity_j: params.node.battery_capacity_j,
            spend_factor,
        })
    }
}

/// How the simulated UAV flies.
#[derive(Debug, Clone)]
pub struct FlightConfig {
    pub namespace: String,
    pub frame_id: String,
    /// Flight speed v (m/s): the node's `speed_mps`.
    pub speed_mps: f64,
    /// tau (s): the node's `node_collection_time_s`, the time between two packets sampled.
    pub node_collection_time_s: f64,
    /// Simulated seconds per wall-clock second.
    pub time_scale: f64,
    /// Heads that appear once `new_heads_after` clusters are collected.
    pub new_heads: Vec<Cluster>,
    pub new_heads_after: usize,
    /// The longest wait for each plan.
    pub plan_timeout: Duration,
    /// `None`: energy is not simulated.
    pub battery: Option<SimulatedBattery>,
    /// SROS2 for the UAV's participant.
    pub security: Security,
}

/// One hover of the flight.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlownVisit {
    pub cluster_id: u32,
    pub x: f64,
    pub y: f64,
    pub node_count: u32,
    pub hover_s: f64,
    /// Arrival, from take-off (s).
    pub arrival_s: f64,
    /// The plan that sent the UAV here.
    pub plan_seq: u32,
}

/// What the flight did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightReport {
    pub visits: Vec<FlownVisit>,
    /// Sum of every packet's age on landing, from the simulator's own bookkeeping (s).
    pub total_aoi_s: f64,
    /// From take-off to landing (s).
    pub mission_time_s: f64,
    /// What the last plan followed predicted for the whole mission (s).
    pub last_plan_total_aoi_s: f64,
    /// The plans followed, in order (the first from the base, then one per collection).
    pub plans_followed: Vec<u32>,
    /// Plans that answered a position-only state (none unless `replan_period_s` is set).
    pub plans_for_position_updates: usize,
    /// What the battery held on landing (J), with a simulated battery.
    pub energy_left_j: Option<f64>,
    /// The clusters the last plan skipped for its energy budget, never flown.
    pub skipped_cluster_ids: Vec<u32>,
}

/// The simulated UAV's DDS side and what it has seen of the node's plans.
struct Link<'a> {
    config: &'a FlightConfig,
    reports: ros2_client::Publisher<ClusterReport>,
    states: ros2_client::Publisher<UavState>,
    batteries: ros2_client::Publisher<BatteryState>,
    plans: ros2_client::Subscription<Plan>,
    /// Stamps of the position-only states sent, and how many plans answered one.
    position_stamps: Vec<Time>,
    plans_for_position_updates: usize,
    last_stamp: Time,
}

impl<'a> Link<'a> {
    fn open(node: &mut ros2_client::Node, config: &'a FlightConfig) -> Result<Self, NodeError> {
        let namespace = config.namespace.as_str();
        let reports_topic = topics::CLUSTER_REPORTS.create(node, namespace)?;
        let states_topic = topics::UAV_STATE.create(node, namespace)?;
        let batteries_topic = topics::BATTERY_STATE.create(node, namespace)?;
        let plans_topic = topics::PLAN.create(node, namespace)?;
        Ok(Self {
            config,
            reports: node
                .create_publisher(&reports_topic, None)
                .map_err(dds_error)?,
            states: node
                .create_publisher(&states_topic, None)
                .map_err(dds_error)?,
            batteries: node
                .create_publisher(&batteries_topic, None)
                .map_err(dds_error)?,
            plans: node
                .create_subscription(&plans_topic, None)
                .map_err(dds_error)?,
            position_stamps: Vec::new(),
            plans_for_position_updates: 0,
            last_stamp: Time::default(),
        })
    }

    fn report(&self, clusters: &[Cluster]) -> Result<(), NodeError> {
        for cluster in clusters {
            let report = ClusterReport::upsert(cluster, &self.config.frame_id);
            self.reports.publish(report).map_err(dds_error)?;
        }
        Ok(())
    }

    /// A stamp later than every earlier one.
    fn next_stamp(&mut self) -> Time {
        self.last_stamp = stamp_after(self.last_stamp);
        self.last_stamp
    }

    /// The battery's level now, if the UAV has one, and then `state`: the node has the energy
    /// before the state that replans with it.
    fn publish_state(&self, state: &UavState, energy: &Energy) -> Result<(), NodeError> {
        if let Some(battery) = energy.battery_state(state.header.clone()) {
            self.batteries.publish(battery).map_err(dds_error)?;
            std::thread::sleep(Duration::from_millis(20));
        }
        self.states.publish(state.clone()).map_err(dds_error)
    }

    /// Publishes `clusters` and `state` until a final plan (this UAV skips anytime plans
    /// flagged `improving`) answers `state` (`None`: a plan from the base) and visits exactly
    /// `expected`, but for the clusters it skips for its energy budget; what is published
    /// before discovery completes is lost, so it is published again every half second.
    fn plan_for(
        &mut self,
        clusters: &[Cluster],
        state: Option<&UavState>,
        energy: &Energy,
        expected: &BTreeSet<u32>,
    ) -> Result<Option<Plan>, NodeError> {
        let deadline = Instant::now() + self.config.plan_timeout;
        while Instant::now() < deadline {
            self.report(clusters)?;
            if let Some(state) = state {
                self.publish_state(state, energy)?;
            }
            let answered_by = Instant::now() + Duration::from_millis(500);
            while Instant::now() < answered_by {
                while let Ok(Some((plan, _))) = self.plans.take() {
                    let from_state = plan.uav_state_seq != 0;
                    if from_state && self.position_stamps.contains(&plan.uav_state_stamp) {
                        self.plans_for_position_updates += 1;
                    }
                    let answers = match state {
                        None => !from_state,
                        Some(state) => from_state && plan.uav_state_stamp == state.header.stamp,
                    };
                    let ids: BTreeSet<u32> = (plan.waypoints.iter().map(|w| w.cluster_id))
                        .chain(plan.skipped_cluster_ids.iter().copied())
                        .collect();
                    if answers && ids == *expected && !plan.improving {
                        return Ok(Some(plan));
                    }
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        Ok(None)
    }

    fn state(
        &mut self,
        point: Point2<f64>,
        clock_s: f64,
        on_board: &OnBoard,
        collected: &[u32],
    ) -> UavState {
        let header = Header {
            stamp: self.next_stamp(),
            frame_id: self.config.frame_id.clone(),
        };
        on_board.state(header, point, clock_s, collected)
    }
}

/// Flies `instance` (whose `start` is the base) against the node in `config.namespace`.
// Long: the flight's event loop (wait for a plan, fly a leg, hover, report) in the order a
// UAV lives it; each step is a call to `Link` or the on-board bookkeeping.
pub fn fly(instance: &Instance, config: &FlightConfig) -> Result<FlightReport, FlightError> {
    let mut node = simulator_node("uav", &config.security)?;
    let mut link = Link::open(&mut node, config)?;
    let no_plan = |waiting_for: String| FlightError::NoPlan {
        namespace: config.namespace.clone(),
        waiting_for,
        timeout: config.plan_timeout,
    };

    let mut to_visit: BTreeSet<u32> = instance.clusters.iter().map(|c| c.id).collect();
    let mut energy = Energy::new(config.battery);
    let mut plan = link
        .plan_for(&instance.clusters, None, &energy, &to_visit)?
        .ok_or_else(|| no_plan("for the clusters before take-off".to_owned()))?;
    let base = Point2::new(instance.start.x, instance.start.y);
    let mut position = base;
    let mut clock_s = 0.0;
    let mut on_board = OnBoard::default();
    let mut collected: Vec<u32> = Vec::new();
    let mut visits = Vec::new();
    let mut plans_followed = vec![plan.plan_seq];
    while let Some(target) = plan.waypoints.first().cloned() {
        let point = Point2::new(target.position.x, target.position.y);
        let leg_s = (point - position).norm() / config.speed_mps;
        let towards = format!("on the way to cluster {}", target.cluster_id);
        // Halfway: a position-only update, which must not replan.
        pause(leg_s / 2.0, config.time_scale);
        energy.fly(leg_s / 2.0, &towards)?;
        let halfway = position + (point - position) / 2.0;
        let moved = link.state(halfway, clock_s + leg_s / 2.0, &on_board, &collected);
        link.position_stamps.push(moved.header.stamp);
        link.publish_state(&moved, &energy)?;
        pause(leg_s / 2.0, config.time_scale);
        energy.fly(leg_s / 2.0, &towards)?;
        clock_s += leg_s;
        position = point;

        let hover_s = target.hover_duration.as_secs_f64();
        visits.push(FlownVisit {
            cluster_id: target.cluster_id,
            x: point.x,
            y: point.y,
            node_count: target.node_count,
            hover_s,
            arrival_s: clock_s,
            plan_seq: plan.plan_seq,
        });
        on_board.collect(target.node_count, clock_s, config.node_collection_time_s);
        pause(hover_s, config.time_scale);
        let upload_s = hover_s - f64::from(target.node_count) * config.node_collection_time_s;
        energy.hover(hover_s, upload_s, target.cluster_id)?;
        clock_s += hover_s;
        collected.push(target.cluster_id);
        to_visit.remove(&target.cluster_id);

        let new_heads = match collected.len() == config.new_heads_after {
            true => config.new_heads.as_slice(),
            false => &[],
        };
        to_visit.extend(new_heads.iter().map(|c| c.id));
        let state = link.state(position, clock_s, &on_board, &collected);
        plan = link
            .plan_for(new_heads, Some(&state), &energy, &to_visit)?
            .ok_or_else(|| no_plan(format!("after collecting cluster {}", target.cluster_id)))?;
        plans_followed.push(plan.plan_seq);
    }
    let home_s = (base - position).norm() / config.speed_mps;
    pause(home_s, config.time_scale);
    energy.fly(home_s, "on the way home")?;
    clock_s += home_s;
    Ok(FlightReport {
        visits,
        total_aoi_s: on_board.age_sum_s(clock_s),
        mission_time_s: clock_s,
        last_plan_total_aoi_s: plan.total_aoi,
        plans_followed,
        plans_for_position_updates: link.plans_for_position_updates,
        energy_left_j: energy.left_j,
        skipped_cluster_ids: plan.skipped_cluster_ids,
    })
}

/// What the simulated battery holds.
struct Energy {
    battery: Option<SimulatedBattery>,
    /// J; `None` without a battery.
    left_j: Option<f64>,
}

impl Energy {
    fn new(battery: Option<SimulatedBattery>) -> Self {
        Self {
            battery,
            left_j: battery.map(|b| b.capacity_j),
        }
    }

    /// Spends `joules` (as the model counts them) `at` a point of the flight.
    fn spend(
        &mut self,
        joules: impl Fn(&SimulatedBattery) -> f64,
        at: &str,
    ) -> Result<(), FlightError> {
        let (Some(battery), Some(left_j)) = (self.battery, self.left_j.as_mut()) else {
            return Ok(());
        };
        *left_j -= battery.spend_factor * joules(&battery);
        match *left_j < 0.0 {
            true => Err(FlightError::RanDry {
                at: at.to_owned(),
                deficit_j: -*left_j,
                spend_factor: battery.spend_factor,
            }),
            false => Ok(()),
        }
    }

    fn fly(&mut self, seconds: f64, at: &str) -> Result<(), FlightError> {
        self.spend(|b| b.flight_power_w * seconds, at)
    }

    fn hover(&mut self, hover_s: f64, upload_s: f64, cluster_id: u32) -> Result<(), FlightError> {
        let at = format!("hovering at cluster {cluster_id}");
        self.spend(
            |b| b.hover_power_w * hover_s + b.comm_power_w * upload_s,
            &at,
        )
    }

    /// The battery's level as an autopilot reports it: `percentage` only.
    fn battery_state(&self, header: Header) -> Option<BatteryState> {
        let (battery, left_j) = (self.battery?, self.left_j?);
        Some(BatteryState {
            header,
            voltage: f32::NAN,
            temperature: f32::NAN,
            current: f32::NAN,
            charge: f32::NAN,
            capacity: f32::NAN,
            design_capacity: f32::NAN,
            percentage: (left_j / battery.capacity_j) as f32,
            present: true,
            ..BatteryState::default()
        })
    }
}

/// A node `/simulated/<name>` on a participant of its own, secured as `security` says.
pub(super) fn simulator_node(
    name: &str,
    security: &Security,
) -> Result<ros2_client::Node, NodeError> {
    let context = Context::from_domain_participant(participant(security)?).map_err(dds_error)?;
    let node_name =
        NodeName::new("/simulated", name).map_err(|e| NodeError::Name(format!("{e:?}")))?;
    context
        .new_node(node_name, NodeOptions::new())
        .map_err(dds_error)
}

/// Now, or just after `last` if the clock has not passed it: stamps that only increase.
pub(super) fn stamp_after(last: Time) -> Time {
    let now = Time::now();
    if (now.sec, now.nanosec) > (last.sec, last.nanosec) {
        now
    } else if last.nanosec < 999_999_999 {
        Time {
            nanosec: last.nanosec + 1,
            ..last
        }
    } else {
        Time {
            sec: last.sec + 1,
            nanosec: 0,
        }
    }
}

/// Sleeps for `simulated_s` of mission time, at most a second of wall clock.
pub(super) fn pause(simulated_s: f64, time_scale: f64) {
    let wall_s = (simulated_s / time_scale).clamp(0.0, 1.0);
    std::thread::sleep(Duration::from_secs_f64(wall_s));
}
