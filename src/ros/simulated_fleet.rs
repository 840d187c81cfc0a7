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
}

/// Flies `instance` (whose `start` is every UAV's base) with the fleet of `config`.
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
    let mut uavs = Vec::new();
    for name in &config.uavs {
        let namespace = format!("/{name}");
        let states_topic = topics::UAV_STATE.create(&node, &namespace)?;
        let plans_topic = topics::PLAN.create(&node, &namespace)?;
        uavs.push(SimulatedUav {
            name: name.clone(),
            states: node
                .create_publisher(&states_topic, None)
                .map_err(dds_error)?,
            plans: node
                .create_subscription(&plans_topic, None)
                .map_err(dds_error)?,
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
        });
    }
    let all: BTreeSet<u32> = instance.clusters.iter().map(|c| c.id).collect();
    let mut clock_s = 0.0;
    let mut reported_at: Option<Instant> = None;
    let mut states_at = Instant::now();
    let mut progress_at = Instant::now();
    let stalled = |waiting_for: &str| FleetFlightError::Stalled {
        waiting_for: waiting_for.to_owned(),
        timeout: config.timeout,
    };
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
            while let Ok(Some((plan, _))) = uav.plans.take() {
                if uav
                    .newest
                    .as_ref()
                    .is_none_or(|n| plan.plan_seq > n.plan_seq)
                {
                    uav.newest = Some(plan);
                    progress_at = Instant::now();
                }
            }
            if let (Some(stamp), Some(plan)) = (uav.waiting_for, &uav.newest) {
                let answer = plan.uav_state_stamp;
                if (answer.sec, answer.nanosec) >= (stamp.sec, stamp.nanosec) {
                    uav.waiting_for = None;
                }
            }
        }
        if states_at.elapsed() >= STATE_PERIOD {
            states_at = Instant::now();
            for uav in uavs.iter_mut().filter(|uav| !uav.silent) {
                uav.publish_state(clock_s, &config.frame_id)?;
            }
        }
        if progress_at.elapsed() > config.timeout {
            return Err(stalled(
                "a plan that answers the last state, or the last clusters",
            ));
        }
        // The clock stands while a plan is on its way: until every UAV has the newest one.
        let newest_seq = uavs
            .iter()
            .filter_map(|uav| uav.newest.as_ref().map(|p| p.plan_seq))
            .max();
        let behind = uavs
            .iter()
            .any(|uav| !uav.silent && uav.newest.as_ref().map(|p| p.plan_seq) != newest_seq);
        let waiting = uavs.iter().any(|uav| uav.waiting_for.is_some());
        if newest_seq.is_none() || behind || waiting || awaiting_first_plans {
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
        let step_s = uavs
            .iter()
            .zip(&targets)
            .filter_map(|(uav, target)| match (&uav.hovering, target) {
                (Some((_, until)), _) => Some(until - clock_s),
                (None, Some((point, _))) => Some((point - uav.position).norm() / config.speed_mps),
                (None, None) => None,
            })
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
            if let Some((waypoint, until)) = uav.hovering.clone() {
                if until <= clock_s + 1e-9 {
                    uav.hovering = None;
                    uav.collected.push(waypoint.cluster_id);
                    let stamp = uav.publish_state(clock_s, &config.frame_id)?;
                    uav.waiting_for = Some(stamp);
                    if config.silent_after == Some((k, uav.collected.len())) {
                        uav.silent = true;
                        uav.waiting_for = None;
                    }
                }
                continue;
            }
            let Some((point, waypoint)) = target else {
                continue;
            };
            uav.landed_at = None;
            let to_go = point - uav.position;
            let reach_m = config.speed_mps * step_s;
            if to_go.norm() > reach_m + 1e-9 {
                uav.position += to_go * (reach_m / to_go.norm());
                continue;
            }
            uav.position = point;
            match waypoint {
                None => uav.landed_at = Some(clock_s),
                Some(waypoint) => {
                    let hover_s = waypoint.hover_duration.as_secs_f64();
                    uav.on_board.collect(
                        waypoint.node_count,
                        clock_s,
                        config.node_collection_time_s,
                    );
                    uav.visits.push(FlownVisit {
                        cluster_id: waypoint.cluster_id,
                        x: point.x,
                        y: point.y,
                        node_count: waypoint.node_count,
                        hover_s,
                        arrival_s: clock_s,
                        plan_seq: uav.newest.as_ref().map_or(0, |p| p.plan_seq),
                    });
                    uav.hovering = Some((waypoint, clock_s + hover_s));
                }
            }
        }
    }
    let flights: Vec<UavFlight> = uavs
        .iter()
        .map(|uav| {
            let end_s = uav.landed_at.unwrap_or(clock_s);
            UavFlight {
                uav: uav.name.clone(),
                visits: uav.visits.clone(),
                total_aoi_s: uav.on_board.age_sum_s(end_s),
                mission_time_s: if uav.visits.is_empty() { 0.0 } else { end_s },
                landed: uav.landed_at.is_some(),
                silent: uav.silent,
            }
        })
        .collect();
    Ok(FleetFlightReport {
        total_aoi_s: flights.iter().map(|f| f.total_aoi_s).sum(),
        last_plan_seq: uavs
            .iter()
            .filter_map(|uav| uav.newest.as_ref().map(|p| p.plan_seq))
            .max()
            .unwrap_or(0),
        uavs: flights,
    })
}
