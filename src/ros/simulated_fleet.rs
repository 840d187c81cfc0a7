//! A stand-in for a fleet of UAVs flying a fleet node's plans (`fleet` parameter): it reports the
//! clusters of an instance to the node's `cluster_reports`, and every UAV follows the newest plan
//! on `/<uav>/plan` (turning in flight when a replan changes its next cluster), hovers, publishes
//! `/<uav>/uav_state` after every hover and once a second of wall clock, and lands at the base
//! when its plan is empty. As in `simulated_flight`, the simulated clock stops while the node
//! plans: after a collection the fleet waits until the plan answering that state has reached
//! every UAV. One UAV may be told to fall silent after some collections (it stops where it is
//! and sends nothing more), to see its clusters go to the others.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use nalgebra::Point2;
use serde::Serialize;

use super::error::{dds_error, NodeError};
use super::security::Security;
use super::simulated_flight::{pause, simulator_node, stamp_after, FlownVisit};
use super::topics::{self, DdsTopic};
use crate::instance::Instance;
use crate::interfaces::messages::{ClusterReport, Header, Plan, Time, UavState, Waypoint};
use crate::interfaces::on_board::OnBoard;

/// How often (wall clock) every UAV that is not silent publishes its state.
const STATE_PERIOD: Duration = Duration::from_secs(1);

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FleetFlightError {
    #[error(transparent)]
    Dds(#[from] NodeError),
    #[error("the fleet made no progress for {timeout:?}: {waiting_for}")]
    Stalled {
        waiting_for: String,
        timeout: Duration,
    },
}

/// How the simulated fleet flies.
#[derive(Debug, Clone)]
pub struct FleetFlightConfig {
    /// The fleet node's namespace (where `cluster_reports` is).
    pub namespace: String,
    /// The UAVs, as the node's `fleet` parameter names them.
    pub uavs: Vec<String>,
    pub frame_id: String,
    /// Flight speed (m/s): the node's `speed_mps`.
    pub speed_mps: f64,
    /// tau (s): the node's `node_collection_time_s`.
    pub node_collection_time_s: f64,
    /// Simulated seconds per wall-clock second.
    pub time_scale: f64,
    /// (UAV index, collections): that UAV falls silent after that many collections.
    pub silent_after: Option<(usize, usize)>,
    /// The longest the fleet waits without progress (a plan, a flight step).
    pub timeout: Duration,
    /// SROS2 for the fleet's participant.
    pub security: Security,
}

/// What one UAV did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UavFlight {
    pub uav: String,
    pub visits: Vec<FlownVisit>,
    /// Sum of the ages of its packets when it landed, from its own bookkeeping (s); for a
    /// silent UAV, at the end of the simulation.
    pub total_aoi_s: f64,
    /// From take-off to landing (s).
    pub mission_time_s: f64,
    pub landed: bool,
    pub silent: bool,
}

/// What the fleet did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FleetFlightReport {
    pub uavs: Vec<UavFlight>,
    /// Sum over the UAVs of `total_aoi_s`.
    pub total_aoi_s: f64,
    /// The newest plan_seq every UAV followed.
    pub last_plan_seq: u32,
}

/// One simulated UAV.
struct SimulatedUav {
    name: String,
    states: ros2_client::Publisher<UavState>,
    plans: ros2_client::Subscription<Plan>,
    newest: Option<Plan>,
    position: Point2<f64>,
    /// The waypoint it hovers at and when the hover ends (s).
    hovering: Option<(Waypoint, f64)>,
    on_board: OnBoard,
    collected: Vec<u32>,
    visits: Vec<FlownVisit>,
    /// A state whose plan has not come yet.
    waiting_for: Option<Time>,
    last_stamp: Time,
    landed_at: Option<f64>,
    silent: bool,
}

impl SimulatedUav {
    /// Where it flies next: the first cluster of its plan it has not collected, else the base.
    fn target(&self, base: Point2<f64>) -> Option<(Point2<f64>, Option<Waypoint>)> {
        if self.silent || self.hovering.is_some() {
            return None;
        }
        let next = self.newest.as_ref().and_then(|plan| {
            plan.waypoints
                .iter()
                .find(|w| !self.collected.contains(&w.cluster_id))
        });
        match next {
            Some(w) => Some((Point2::new(w.position.x, w.position.y), Some(w.clone()))),
            None if self.position != base => Some((base, None)),
            None => None,
        }
    }

    fn publish_state(&mut self, clock_s: f64, frame_id: &str) -> Result<Time, NodeError> {
        self.last_stamp = stamp_after(self.last_stamp);
        let header = Header {
            stamp: self.last_stamp,
            frame_id: frame_id.to_owned(),
        };
        let state = self
            .on_board
            .state(header, self.position, clock_s, &self.collected);
        self.states.publish(state).map_err(dds_error)?;
        Ok(self.last_stamp)
    }

    /// The UAV `name` at `base`, with its state publisher and plan subscription in `/<name>`.
    fn new(
        node: &mut ros2_client::Node,
        name: &str,
        base: Point2<f64>,
    ) -> Result<Self, FleetFlightError> {
        let namespace = format!("/{name}");
        let states_topic = topics::UAV_STATE.create(node, &namespace)?;
        let plans_topic = topics::PLAN.create(node, &namespace)?;
        Ok(Self {
            name: name.to_owned(),
            states: (node.create_publisher(&states_topic, None)).map_err(dds_error)?,
            plans: (node.create_subscription(&plans_topic, None)).map_err(dds_error)?,
            newest: None,
            position: base,
            hovering: None,
            on_board: OnBoard::default(),
            collected: Vec::new(),
            visits: Vec::new(),
            waiting_for: None,
            last_stamp: Time::default(),
            landed_at: Some(0.0),
            silent: false,
        })
    }

    /// Takes the plans that arrived; true when one is newer than its newest. A plan that
    /// answers the state it waits for (stamped at or after it) ends the wait.
    fn take_plans(&mut self) -> bool {
        let mut newer = false;
        while let Ok(Some((plan, _))) = self.plans.take() {
            if (self.newest.as_ref()).is_none_or(|n| plan.plan_seq > n.plan_seq) {
                self.newest = Some(plan);
                newer = true;
            }
        }
        if let (Some(stamp), Some(plan)) = (self.waiting_for, &self.newest) {
            let answer = plan.uav_state_stamp;
            if (answer.sec, answer.nanosec) >= (stamp.sec, stamp.nanosec) {
                self.waiting_for = None;
            }
        }
        newer
    }

    /// Seconds until its next event (its hover ends, or it reaches `target`), if it has one.
    fn next_event_s(
        &self,
        target: &Option<(Point2<f64>, Option<Waypoint>)>,
        clock_s: f64,
        speed_mps: f64,
    ) -> Option<f64> {
        match (&self.hovering, target) {
            (Some((_, until)), _) => Some(until - clock_s),
            (None, Some((point, _))) => Some((point - self.position).norm() / speed_mps),
            (None, None) => None,
        }
    }

    /// Moves it `step_s` towards `target` (its hover ending, an arrival starting one, or a
    /// landing) now that the clock reads `clock_s`; `uav` is its index in the fleet (for
    /// `silent_after`).
    fn advance(
        &mut self,
        uav: usize,
        target: Option<(Point2<f64>, Option<Waypoint>)>,
        clock_s: f64,
        step_s: f64,
        config: &FleetFlightConfig,
    ) -> Result<(), NodeError> {
        if let Some((waypoint, until)) = self.hovering.clone() {
            if until <= clock_s + 1e-9 {
                self.hovering = None;
                self.collected.push(waypoint.cluster_id);
                let stamp = self.publish_state(clock_s, &config.frame_id)?;
                self.waiting_for = Some(stamp);
                if config.silent_after == Some((uav, self.collected.len())) {
                    self.silent = true;
                    self.waiting_for = None;
                }
            }
            return Ok(());
        }
        let Some((point, waypoint)) = target else {
            return Ok(());
        };
        self.landed_at = None;
        let to_go = point - self.position;
        let reach_m = config.speed_mps * step_s;
        if to_go.norm() > reach_m + 1e-9 {
            self.position += to_go * (reach_m / to_go.norm());
            return Ok(());
        }
        self.position = point;
        match waypoint {
            None => self.landed_at = Some(clock_s),
            Some(waypoint) => {
                let hover_s = waypoint.hover_duration.as_secs_f64();
                (self.on_board).collect(
                    waypoint.node_count,
                    clock_s,
                    config.node_collection_time_s,
                );
                self.visits.push(FlownVisit {
                    cluster_id: waypoint.cluster_id,
                    x: point.x,
                    y: point.y,
                    node_count: waypoint.node_count,
                    hover_s,
                    arrival_s: clock_s,
                    plan_seq: self.newest.as_ref().map_or(0, |p| p.plan_seq),
                });
                self.hovering = Some((waypoint, clock_s + hover_s));
            }
        }
        Ok(())
    }

    /// What it did, with the simulation ended at `clock_s`.
    fn flight(&self, clock_s: f64) -> UavFlight {
        let end_s = self.landed_at.unwrap_or(clock_s);
        UavFlight {
            uav: self.name.clone(),
            visits: self.visits.clone(),
            total_aoi_s: self.on_board.age_sum_s(end_s),
            mission_time_s: if self.visits.is_empty() { 0.0 } else { end_s },
            landed: self.landed_at.is_some(),
            silent: self.silent,
        }
    }
}

/// Flies `instance` (whose `start` is every UAV's base) with the fleet of `config`.
// Long: the fleet's event loop in the order the fleet lives it (reports until covered, plans,
// states, the standing clock, the next event, each UAV's step); the steps are methods.
pub fn fly_fleet(
    instance: &Instance,
    config: &FleetFlightConfig,
) -> Result<FleetFlightReport, FleetFlightError> {
    let mut node = simulator_node("fleet", &config.security)?;
    let reports_topic = topics::CLUSTER_REPORTS.create(&node, &config.namespace)?;
    let reports: ros2_client::Publisher<ClusterReport> = node
        .create_publisher(&reports_topic, None)
        .map_err(dds_error)?;
    let base = Point2::new(instance.start.x, instance.start.y);
    let mut uavs = (config.uavs.iter())
        .map(|name| SimulatedUav::new(&mut node, name, base))
        .collect::<Result<Vec<_>, _>>()?;
    let all: BTreeSet<u32> = instance.clusters.iter().map(|c| c.id).collect();
    let mut clock_s = 0.0;
    let mut reported_at: Option<Instant> = None;
    let mut states_at = Instant::now();
    let mut progress_at = Instant::now();
    loop {
        // Before the first hover the plans must cover every cluster; reports sent before
        // discovery completes are lost, so they go out again every half second until then.
        let covered: BTreeSet<u32> = uavs
            .iter()
            .filter_map(|uav| uav.newest.as_ref())
            .flat_map(|plan| plan.waypoints.iter().map(|w| w.cluster_id))
            .collect();
        let awaiting_first_plans = uavs.iter().all(|uav| uav.visits.is_empty()) && covered != all;
        if awaiting_first_plans
            && reported_at.is_none_or(|at| at.elapsed() > Duration::from_millis(500))
        {
            for cluster in &instance.clusters {
                reports
                    .publish(ClusterReport::upsert(cluster, &config.frame_id))
                    .map_err(dds_error)?;
            }
            reported_at = Some(Instant::now());
        }
        for uav in &mut uavs {
            if uav.take_plans() {
                progress_at = Instant::now();
            }
        }
        if states_at.elapsed() >= STATE_PERIOD {
            states_at = Instant::now();
            for uav in uavs.iter_mut().filter(|uav| !uav.silent) {
                uav.publish_state(clock_s, &config.frame_id)?;
            }
        }
        if progress_at.elapsed() > config.timeout {
            return Err(FleetFlightError::Stalled {
                waiting_for: "a plan that answers the last state, or the last clusters".into(),
                timeout: config.timeout,
            });
        }
        if plan_on_its_way(&uavs) || awaiting_first_plans {
            std::thread::sleep(Duration::from_millis(2));
            continue;
        }
        let collected: BTreeSet<u32> = uavs
            .iter()
            .flat_map(|u| u.collected.iter().copied())
            .collect();
        let home = uavs.iter().all(|uav| uav.silent || uav.landed_at.is_some());
        if collected.is_superset(&all) && home {
            break;
        }
        // The next event: a hover ends or a UAV arrives.
        let targets: Vec<_> = uavs.iter().map(|uav| uav.target(base)).collect();
        let step_s = (uavs.iter().zip(&targets))
            .filter_map(|(uav, target)| uav.next_event_s(target, clock_s, config.speed_mps))
            .reduce(f64::min);
        let Some(step_s) = step_s.map(|s| s.max(0.0)) else {
            // Everyone is home or silent with clusters left: wait for a replan.
            std::thread::sleep(Duration::from_millis(2));
            continue;
        };
        pause(step_s, config.time_scale);
        clock_s += step_s;
        progress_at = Instant::now();
        for (k, (uav, target)) in uavs.iter_mut().zip(targets).enumerate() {
            uav.advance(k, target, clock_s, step_s, config)?;
        }
    }
    let flights: Vec<UavFlight> = uavs.iter().map(|uav| uav.flight(clock_s)).collect();
    Ok(FleetFlightReport {
        total_aoi_s: flights.iter().map(|f| f.total_aoi_s).sum(),
        last_plan_seq: newest_plan_seq(&uavs).unwrap_or(0),
        uavs: flights,
    })
}

/// The newest plan_seq any UAV has.
fn newest_plan_seq(uavs: &[SimulatedUav]) -> Option<u32> {
    (uavs.iter())
        .filter_map(|uav| uav.newest.as_ref().map(|p| p.plan_seq))
        .max()
}

/// Whether the clock must stand because a plan is on its way: no plan yet, a UAV that is not
/// silent without the newest one, or a state that no plan has answered yet.
fn plan_on_its_way(uavs: &[SimulatedUav]) -> bool {
    let newest_seq = newest_plan_seq(uavs);
    let behind = (uavs.iter())
        .any(|uav| !uav.silent && uav.newest.as_ref().map(|p| p.plan_seq) != newest_seq);
    let waiting = uavs.iter().any(|uav| uav.waiting_for.is_some());
    newest_seq.is_none() || behind || waiting
}
