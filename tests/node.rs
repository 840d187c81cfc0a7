//! The ROS 2 node in-process, against a ros2-client peer, on loopback inside a network namespace.

mod support;

use std::time::{Duration, Instant};

use nalgebra::Point2;
use ros2_client::rcl_interfaces::{GetParametersRequest, GetParametersResponse};
use ros2_client::ParameterValue;
use support::node::{InProcessNode, NodeProcess};
use support::peer::{call, newest_plan_where, set_parameter, Peer};
use support::recording::{messages_on, only_file, replayed_alike};
use uav_aoi_planner::evaluation::{evaluate, Visit};
use uav_aoi_planner::instance::{Cluster, Instance, PlanarPoint};
use uav_aoi_planner::interfaces::messages::lifecycle::{
    ChangeStateRequest, ChangeStateResponse, EmptyRequest, GetAvailableTransitionsResponse,
    GetStateResponse, Transition as LifecycleTransition, TransitionEvent,
};
use uav_aoi_planner::interfaces::messages::{
    ClusterReport, DiagnosticStatus, FleetPlan, Header, HumbleMarkerArray, Plan, Point,
    TriggerRequest, TriggerResponse, UavStateFirstLayout,
};
use uav_aoi_planner::logging::{recover, replay};
use uav_aoi_planner::model::Problem;
use uav_aoi_planner::params::{NodeParams, PlannerParams, RosDistro};
use uav_aoi_planner::ros::node::NodeError;
use uav_aoi_planner::ros::security::Security;
use uav_aoi_planner::ros::simulated_fleet::{self, FleetFlightConfig};
use uav_aoi_planner::ros::simulated_flight::{self, FlightConfig, FlightReport, SimulatedBattery};
use uav_aoi_planner::ros::topics::{self, DdsTopic};
use uav_aoi_planner::{Params, Strategy};

/// The parameters of the node processes that plan with `ls`.
const PROCESS_PARAMS_LS: &[&str] = &["strategy:=ls", "replan_debounce_ms:=20"];

fn node_params() -> Params {
    Params {
        planner: PlannerParams {
            strategy: Strategy::Exact,
            ..PlannerParams::default()
        },
        node: NodeParams {
            replan_debounce_ms: 50,
            log_enabled: false,
            state_enabled: false,
            ..NodeParams::default()
        },
        ..Params::default()
    }
}

/// A copy of `source` in which every logged plan input has its first cluster moved 300 m, so
/// that replaying it must give other plans (a record that names an earlier one's inputs gets
/// the moved ones).
fn tampered_copy(source: &std::path::Path, target: &std::path::Path) {
    recover::copy_recording(source, target, |metadata| {
        if metadata.name == "uav_aoi_planner/plan_input" {
            let Some(logged) = metadata.metadata.get("instance") else {
                return;
            };
            let mut instance: Instance = serde_json::from_str(logged).unwrap();
            if let Some(first) = instance.clusters.first_mut() {
                first.x += 300.0;
            }
            let edited = serde_json::to_string(&instance).unwrap();
            metadata.metadata.insert("instance".into(), edited);
        }
    })
    .unwrap();
}

/// The plan passes the planner's own check against the instance of `heads` (each cluster
/// once, every point in its disk, every figure the model's).
fn assert_valid(plan: &Plan, heads: &[(u32, f64, f64, u32)]) {
    let clusters = (heads.iter())
        .map(|&(id, x, y, node_count)| Cluster {
            id,
            x,
            y,
            node_count,
        })
        .collect();
    let instance = Instance {
        datum: None,
        start: PlanarPoint { x: 0.0, y: 0.0 },
        clusters,
        uav: None,
        uavs: None,
    };
    plan.check_against(&instance, &node_params())
        .unwrap_or_else(|e| panic!("{e}: {plan:?}"));
}

#[test]
fn reports_in_plans_out() {
    if !support::in_loopback_namespace() {
        return;
    }
    let log_dir = tempfile::tempdir().unwrap();
    let node = InProcessNode::start(
        "/uav",
        Params {
            node: NodeParams {
                log_enabled: true,
                log_dir: log_dir.path().to_string_lossy().into_owned(),
                ..(node_params()).node
            },
            ..node_params()
        },
    );

    let mut peer = Peer::new("peer", "/uav");
    peer.spin();

    let heads = [
        (3, 1000.0, 0.0, 10),
        (8, 1000.0, 1000.0, 20),
        (5, 0.0, 1000.0, 30),
        (9, 2500.0, 400.0, 5),
    ];
    let first = peer.first_plan_for(&heads, &[]);
    assert_eq!(first.status, Plan::STATUS_OK);
    assert_eq!(first.strategy, "exact");
    assert_valid(&first, &heads);

    // A bad report is dropped, the node keeps serving.
    peer.send(7, f64::NAN, 0.0, 5, ClusterReport::ACTION_UPSERT);
    peer.send(9, 0.0, 0.0, 0, ClusterReport::ACTION_REMOVE);
    let after_remove = peer.plan_where(|p| p.waypoints.len() == 3);
    assert!(after_remove.plan_seq > first.plan_seq);
    assert_valid(&after_remove, &heads[..3]);

    // A late joiner gets the latest plan.
    let late = peer.subscribe_plans();
    let latched = newest_plan_where(&late, |_| true);
    assert_eq!(latched.plan_seq, after_remove.plan_seq);

    for &(id, ..) in &heads[..3] {
        peer.send(id, 0.0, 0.0, 0, ClusterReport::ACTION_REMOVE);
    }
    let empty = peer.plan_where(|p| p.status == Plan::STATUS_NO_CLUSTERS);
    assert!(empty.waypoints.is_empty());

    node.stop().unwrap();

    // The recording replays exactly; a tampered one does not; a truncated one is refused.
    let recording = only_file(log_dir.path());
    let report = replayed_alike(&recording);
    assert!(report.plans_checked >= 3, "{report:?}");
    if cfg!(feature = "plots") {
        // `replay --svg DIR` passes the same replay and draws one map per replayed plan.
        let maps = log_dir.path().join("maps");
        let output = std::process::Command::new(support::node::BIN)
            .arg("replay")
            .arg(&recording)
            .arg("--svg")
            .arg(&maps)
            .output()
            .unwrap();
        assert!(output.status.success(), "{output:?}");
        let drawn: Vec<_> = std::fs::read_dir(&maps).unwrap().collect();
        assert_eq!(drawn.len(), report.plans_checked);
        let first = std::fs::read_to_string(maps.join("plan_00001.svg")).unwrap();
        assert!(
            first.contains("<svg") && first.contains("plan 1: "),
            "{first:.300}"
        );
    }
    let tampered = log_dir.path().join("tampered.mcap");
    tampered_copy(&recording, &tampered);
    let report = replay::replay(&tampered).unwrap();
    assert!(!report.differences.is_empty());
    // An unusable plan input is reported and the replay goes on with the others.
    let broken = log_dir.path().join("broken.mcap");
    let mut first_input = true;
    recover::copy_recording(&recording, &broken, |metadata| {
        if metadata.name == "uav_aoi_planner/plan_input" && std::mem::take(&mut first_input) {
            metadata
                .metadata
                .insert("instance".into(), "{not json".into());
        }
    })
    .unwrap();
    let all = replay::replay(&recording).unwrap().plans_checked;
    let report = replay::replay(&broken).unwrap();
    assert_eq!(report.plans_checked, all - 1, "{report:?}");
    assert_eq!(report.differences.len(), 1, "{:?}", report.differences);
    assert!(report.differences[0].contains("unusable logged inputs"));
    let bytes = std::fs::read(&recording).unwrap();
    let truncated = log_dir.path().join("truncated.mcap");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let err = replay::replay(&truncated).unwrap_err();
    assert!(err.to_string().contains("truncated or corrupt"), "{err}");
}

/// With `reconstruct` (which searches in iterations), the node publishes a job's first plan
/// before the search, each better one at a checkpoint, then the final one; a job posted while
/// a search runs stops it; every plan of the sequence replays exactly.
#[test]
fn anytime_plans_come_first_improve_and_replay() {
    if !support::in_loopback_namespace() {
        return;
    }
    let log_dir = tempfile::tempdir().unwrap();
    let params = Params {
        planner: PlannerParams {
            strategy: Strategy::Reconstruct,
            ..(node_params()).planner
        },
        node: NodeParams {
            log_enabled: true,
            log_dir: log_dir.path().to_string_lossy().into_owned(),
            ..(node_params()).node
        },
        ..node_params()
    };
    let checkpoints = params.planner.anytime_checkpoints as usize;
    let node = InProcessNode::start("/uav", params);
    let mut peer = Peer::new("peer", "/uav");
    peer.spin();

    let instance = uav_aoi_planner::instance::InstanceDistribution::default().generate(100, 21);
    let heads: Vec<(u32, f64, f64, u32)> = (instance.clusters.iter())
        .map(|c| (c.id, c.x, c.y, c.node_count))
        .collect();
    peer.first_plan_for(&heads, &[]);
    let covering = |count: usize| move |p: &Plan| p.waypoints.len() == count;
    let last = peer.plan_where(|p| covering(100)(p) && !p.improving);
    // A new cluster as soon as its job's first plan is out: its search is stopped by the next.
    peer.send(1000, 500.0, 500.0, 7, ClusterReport::ACTION_UPSERT);
    peer.plan_where(covering(101));
    peer.send(1001, -500.0, 500.0, 7, ClusterReport::ACTION_UPSERT);
    peer.plan_where(|p| covering(102)(p) && !p.improving);
    node.stop().unwrap();

    let recording = only_file(log_dir.path());
    let plans = messages_on::<Plan>(&recording, "/uav/plan");
    let seqs: Vec<u32> = plans.iter().map(|p| p.plan_seq).collect();
    assert!(seqs.windows(2).all(|w| w[1] == w[0] + 1), "{seqs:?}");
    // The 100 clusters' job: its first plan (before the search) is improving and came before
    // the search's first checkpoint; each plan after it is better; the final plan ends it.
    let job: Vec<&Plan> = plans.iter().filter(|p| covering(100)(p)).collect();
    assert!(
        job.len() >= 3 && job.len() <= checkpoints + 2,
        "{}",
        job.len()
    );
    assert!(job[..job.len() - 1].iter().all(|p| p.improving));
    assert_eq!(job[job.len() - 1].total_aoi, last.total_aoi);
    assert!(!job[job.len() - 1].improving);
    let time_s = |p: &Plan| p.planning_time.as_secs_f64();
    assert!(
        time_s(job[0]) < time_s(job[1]),
        "{} {}",
        time_s(job[0]),
        time_s(job[1])
    );
    for pair in job.windows(2) {
        assert!(pair[1].total_aoi <= pair[0].total_aoi);
        assert!(pair[1].total_aoi < pair[0].total_aoi || !pair[1].improving);
    }
    // Every plan of the recording replays, the improving ones as their job's sequence.
    let report = replayed_alike(&recording);
    assert_eq!(report.plans_checked, plans.len(), "{report:?}");
    // The job's inputs are logged once, with its first plan; its later plans name that one.
    let inputs = plan_input_records(&recording);
    let first = job[0].plan_seq.to_string();
    assert!(
        inputs[&first].contains_key("instance"),
        "{:?}",
        inputs[&first]
    );
    for plan in &job[1..] {
        let record = &inputs[&plan.plan_seq.to_string()];
        assert_eq!(record.get("inputs_of"), Some(&first), "{record:?}");
        assert!(!record.contains_key("instance"), "{record:?}");
    }
    // With those inputs unusable, so is every plan of the job, and the replay goes on.
    let broken = log_dir.path().join("broken.mcap");
    recover::copy_recording(&recording, &broken, |metadata| {
        if metadata.metadata.get("plan_seq") == Some(&first) {
            metadata
                .metadata
                .insert("params".into(), "{not json".into());
        }
    })
    .unwrap();
    let report = replay::replay(&broken).unwrap();
    assert_eq!(report.plans_checked, plans.len() - job.len(), "{report:?}");
    assert_eq!(
        report.differences.len(),
        job.len(),
        "{:?}",
        report.differences
    );
    assert!(report.differences[1].contains(&format!("the inputs of plan {first}")));
    let stopped = plans
        .iter()
        .filter(|p| covering(101)(p))
        .all(|p| p.improving);
    eprintln!(
        "{} plans; the 100-cluster job: {} (first after {:.3} s, final after {:.3} s); the \
         101-cluster job stopped by the next: {stopped}",
        plans.len(),
        job.len(),
        time_s(job[0]),
        time_s(job[job.len() - 1]),
    );
}

/// The fields of every plan input record of a recording, by plan_seq.
fn plan_input_records(
    recording: &std::path::Path,
) -> std::collections::BTreeMap<String, std::collections::BTreeMap<String, String>> {
    let bytes = std::fs::read(recording).unwrap();
    mcap::read::ChunkFlattener::new(&bytes)
        .unwrap()
        .filter_map(|record| match record.unwrap() {
            mcap::records::Record::Metadata(metadata)
                if metadata.name == "uav_aoi_planner/plan_input" =>
            {
                Some((metadata.metadata["plan_seq"].clone(), metadata.metadata))
            }
            _ => None,
        })
        .collect()
}

/// Flies `heads` (and two heads added after the third collection) with the simulated UAV
/// against an in-process node with `params`; returns the flight, every plan the node recorded
/// and the instance of all heads.
fn fly_against_node(
    params: Params,
    time_scale: f64,
    log_dir: &std::path::Path,
) -> (FlightReport, Vec<Plan>, Instance) {
    let node = InProcessNode::start(
        "/uav",
        Params {
            node: NodeParams {
                log_enabled: true,
                log_dir: log_dir.to_string_lossy().into_owned(),
                ..params.node.clone()
            },
            ..params.clone()
        },
    );
    let distribution = uav_aoi_planner::instance::InstanceDistribution::default();
    let instance = distribution.generate(6, 31);
    let new_heads: Vec<Cluster> = distribution
        .generate(2, 32)
        .clusters
        .into_iter()
        .map(|c| Cluster {
            id: c.id + 100,
            ..c
        })
        .collect();
    let config = FlightConfig {
        namespace: "/uav".into(),
        frame_id: "map".into(),
        speed_mps: params.model.speed_mps,
        node_collection_time_s: params.model.node_collection_time_s,
        time_scale,
        new_heads: new_heads.clone(),
        new_heads_after: 3,
        plan_timeout: Duration::from_secs(30),
        battery: None,
        security: Security::Off,
    };
    let flight = simulated_flight::fly(&instance, &config).unwrap();
    node.stop().unwrap();
    let recording = only_file(log_dir);
    let report = replayed_alike(&recording);
    let plans = messages_on::<Plan>(&recording, "/uav/plan");
    assert_eq!(report.plans_checked, plans.len());
    let mut everything = instance;
    everything.clusters.extend(new_heads);
    (flight, plans, everything)
}

#[test]
fn a_simulated_flight_replans_from_uav_state() {
    if !support::in_loopback_namespace() {
        return;
    }
    let params = Params {
        planner: PlannerParams {
            strategy: Strategy::LocalSearch,
            ..(node_params()).planner
        },
        ..node_params()
    };
    let log_dir = tempfile::tempdir().unwrap();
    let (flight, plans, everything) = fly_against_node(params.clone(), 1e5, log_dir.path());

    // Every cluster, the two added mid-flight included, collected exactly once.
    let mut flown: Vec<u32> = flight.visits.iter().map(|v| v.cluster_id).collect();
    flown.sort_unstable();
    let mut all: Vec<u32> = everything.clusters.iter().map(|c| c.id).collect();
    all.sort_unstable();
    assert_eq!(flown, all);
    // The simulator's packet ages on landing are the spec's total AoI of the flown route, and
    // what the last plan (from the last state) predicted.
    let problem = Problem::new(&everything, &params).unwrap();
    let index_of = |id: u32| everything.clusters.iter().position(|c| c.id == id).unwrap();
    let visits = flight
        .visits
        .iter()
        .map(|v| Visit::at_point(&problem, index_of(v.cluster_id), Point2::new(v.x, v.y)));
    let spec = evaluate(&problem, visits);
    assert!((flight.total_aoi_s - spec.total_aoi_s).abs() <= 1e-9 * spec.total_aoi_s);
    assert!((flight.mission_time_s - spec.mission_time_s).abs() <= 1e-6);
    assert!((flight.last_plan_total_aoi_s - spec.total_aoi_s).abs() <= 1e-9 * spec.total_aoi_s);
    // One plan followed per collection; plans from a state start where that state was: at a
    // hover point, never at a halfway point (a position-only update does not replan).
    assert_eq!(flight.plans_followed.len(), flight.visits.len() + 1);
    let hover_points: Vec<(f64, f64)> = flight.visits.iter().map(|v| (v.x, v.y)).collect();
    let from_states: Vec<&Plan> = plans.iter().filter(|p| p.uav_state_seq != 0).collect();
    assert!(from_states.len() >= flight.visits.len());
    for plan in &from_states {
        let departure = (plan.departure.x, plan.departure.y);
        let at = hover_points.iter().position(|&p| p == departure);
        let at = at.unwrap_or_else(|| panic!("plan {} departs off a hover point", plan.plan_seq));
        // What was collected up to there is not planned again.
        let collected = &flight.visits[..=at];
        assert!(plan
            .waypoints
            .iter()
            .all(|w| collected.iter().all(|v| v.cluster_id != w.cluster_id)));
    }
    assert_eq!(flight.plans_for_position_updates, 0);

    // With replan_period_s, a state that only moved on replans too (flown slowly enough that
    // the debounce does not merge it with the next collection).
    let periodic = Params {
        node: NodeParams {
            replan_period_s: 1e-3,
            replan_debounce_ms: 5,
            ..params.node
        },
        ..params
    };
    let log_dir = tempfile::tempdir().unwrap();
    let (flight, plans, _) = fly_against_node(periodic, 2000.0, log_dir.path());
    let hover_points: Vec<(f64, f64)> = flight.visits.iter().map(|v| (v.x, v.y)).collect();
    let from_halfway = plans
        .iter()
        .filter(|p| p.uav_state_seq != 0)
        .any(|p| !hover_points.contains(&(p.departure.x, p.departure.y)));
    assert!(from_halfway, "no plan from a position-only state");
}

/// A UAV that spends 1.5 times what the model predicts (a headwind) reports its battery
/// falling faster than planned: the node replans from each `battery_state`, skips clusters
/// before the battery runs dry, and the simulated flight lands with energy left; without the
/// replans the first plan would need more than the battery holds.
#[test]
fn a_battery_running_low_mid_flight_skips_clusters_and_lands() {
    if !support::in_loopback_namespace() {
        return;
    }
    let instance = uav_aoi_planner::instance::InstanceDistribution::default().generate(8, 1);
    let unconstrained = Params {
        planner: PlannerParams {
            strategy: Strategy::LocalSearch,
            ls_time_limit_s: 0.2,
            ..(node_params()).planner
        },
        ..node_params()
    };
    let free = uav_aoi_planner::plan::Planner::new(unconstrained.clone())
        .unwrap()
        .plan(&instance, &uav_aoi_planner::progress::Progress::hidden())
        .unwrap();
    // A budget of 1.1 x the plan's energy after the 20 % reserve: it fits in still air.
    let params = Params {
        node: NodeParams {
            battery_capacity_j: 1.1 * free.energy / (1.0 - 0.2),
            ..unconstrained.node
        },
        ..unconstrained
    };
    let spend_factor = 1.5;
    assert!(spend_factor * free.energy > params.node.battery_capacity_j);
    let log_dir = tempfile::tempdir().unwrap();
    let node = InProcessNode::start(
        "/uav",
        Params {
            node: NodeParams {
                log_enabled: true,
                log_dir: log_dir.path().to_string_lossy().into_owned(),
                ..params.node.clone()
            },
            ..params.clone()
        },
    );
    let config = FlightConfig {
        namespace: "/uav".into(),
        frame_id: "map".into(),
        speed_mps: params.model.speed_mps,
        node_collection_time_s: params.model.node_collection_time_s,
        time_scale: 1e4,
        new_heads: Vec::new(),
        new_heads_after: 0,
        plan_timeout: Duration::from_secs(30),
        battery: SimulatedBattery::from_params(&params, spend_factor),
        security: Security::Off,
    };
    let flight = simulated_flight::fly(&instance, &config);
    node.stop().unwrap();
    let flight = flight.expect("the UAV lands with energy left");
    assert!(flight.energy_left_j.unwrap() >= 0.0);
    assert!(!flight.skipped_cluster_ids.is_empty(), "{flight:?}");
    assert_eq!(flight.visits.len() + flight.skipped_cluster_ids.len(), 8);

    let recording = only_file(log_dir.path());
    let plans = messages_on::<Plan>(&recording, "/uav/plan");
    assert!(plans.iter().any(|p| p.status == Plan::STATUS_PARTIAL));
    for plan in &plans {
        // Every plan fits the budget it was given, or says it cannot: late in a windy flight
        // the battery may hold less than the reserve and the way home, which the UAV then flies
        // on its reserve.
        assert!(plan.energy_budget_j.is_finite(), "plan {}", plan.plan_seq);
        if plan.status == Plan::STATUS_INFEASIBLE {
            assert!(plan.waypoints.is_empty() && plan.energy_margin_j < 0.0);
            assert!(plan.reason.contains("flight home"), "{}", plan.reason);
            continue;
        }
        assert!(
            plan.energy <= plan.energy_budget_j && plan.energy_margin_j >= 0.0,
            "plan {}: {} J for a budget of {} J",
            plan.plan_seq,
            plan.energy,
            plan.energy_budget_j
        );
    }
    // The budgets follow the battery down.
    assert!(plans.last().unwrap().energy_budget_j < plans[0].energy_budget_j);
    let report = replayed_alike(&recording);
    assert_eq!(report.plans_checked, plans.len());
}

/// The reports that used to stop all planning (a finite position far outside the map reached
/// the solvers), and other bad values; each must be dropped and counted.
const POISON: [(u32, f64, f64, u32, u8); 7] = [
    (70, 1e200, 0.0, 5, ClusterReport::ACTION_UPSERT),
    (71, 0.0, -1e200, 5, ClusterReport::ACTION_UPSERT),
    (72, 2.0e6, 0.0, 5, ClusterReport::ACTION_UPSERT),
    (73, f64::INFINITY, 0.0, 5, ClusterReport::ACTION_UPSERT),
    (74, 10.0, 10.0, u32::MAX, ClusterReport::ACTION_UPSERT),
    (75, 10.0, 10.0, 0, ClusterReport::ACTION_UPSERT),
    (76, 10.0, 10.0, 5, 9),
];

#[test]
fn poison_reports_and_failed_plans_never_stop_planning() {
    if !support::in_loopback_namespace() {
        return;
    }
    let log_dir = tempfile::tempdir().unwrap();
    let node = InProcessNode::start(
        "/uav",
        Params {
            planner: PlannerParams {
                exact_max_clusters: 3,
                ..(node_params()).planner
            },
            node: NodeParams {
                log_enabled: true,
                log_dir: log_dir.path().to_string_lossy().into_owned(),
                ros_distro: RosDistro::Humble,
                ..(node_params()).node
            },
            ..node_params()
        },
    );
    let mut peer = Peer::new("peer", "/uav");
    let diagnostics = peer.subscribe_diagnostics();
    let markers_topic = topics::PLAN_MARKERS.create(&peer.node, "/uav").unwrap();
    let markers = peer
        .node
        .create_subscription::<HumbleMarkerArray>(&markers_topic, None)
        .unwrap();
    peer.spin();

    let heads = [
        (3, 1000.0, 0.0, 10),
        (8, 1000.0, 1000.0, 20),
        (5, 0.0, 1000.0, 30),
    ];
    let first = peer.first_plan_for(&heads, &POISON);
    assert_eq!(first.status, Plan::STATUS_OK);
    assert_valid(&first, &heads);
    support::diagnostics_where(&diagnostics, |status, values| {
        status.level == DiagnosticStatus::OK
            && values["planner"] == "alive"
            && values["reports_dropped"].parse::<usize>().unwrap() >= POISON.len()
    });

    // Markers in Humble's layout decode as such: clear, a disk per cluster, points, route.
    let deadline = Instant::now() + Duration::from_secs(20);
    let decoded = loop {
        if let Ok(Some((array, _))) = markers.take() {
            if array.markers.len() == 1 + heads.len() + 2 {
                break array;
            }
        }
        assert!(Instant::now() < deadline, "no Humble markers for the plan");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(decoded.markers.iter().all(|m| m.ns == "uav_aoi_plan"));

    // A plan that fails (here: more clusters than exact_max_clusters) is published as such,
    // logged, shown by diagnostics; the next change plans again.
    peer.send(9, 2500.0, 400.0, 5, ClusterReport::ACTION_UPSERT);
    let failed = peer.plan_where(|p| p.status == Plan::STATUS_FAILED);
    assert!(
        failed.reason.contains("exact_max_clusters"),
        "{}",
        failed.reason
    );
    assert!(failed.waypoints.is_empty());
    support::diagnostics_where(&diagnostics, |status, values| {
        status.level == DiagnosticStatus::ERROR && values["plans_failed"] == "1"
    });
    peer.send(9, 0.0, 0.0, 0, ClusterReport::ACTION_REMOVE);
    let recovered = peer.plan_where(|p| p.plan_seq > failed.plan_seq);
    assert_eq!(recovered.status, Plan::STATUS_OK);
    assert_valid(&recovered, &heads);

    node.stop().unwrap();
    // The failed plan replays as the same failure.
    let report = replay::replay(&only_file(log_dir.path())).unwrap();
    assert!(report.plans_checked >= 3, "{report:?}");
    assert!(report.differences.is_empty(), "{:?}", report.differences);
}

#[test]
fn a_full_disk_stops_the_recording_not_the_planning() {
    if !support::in_loopback_namespace_with_tmpfs(160) {
        return;
    }
    let disk = support::tmpfs_folder();
    let node = InProcessNode::start(
        "/uav",
        Params {
            node: NodeParams {
                log_enabled: true,
                log_dir: disk.to_string_lossy().into_owned(),
                replan_debounce_ms: 5,
                ..(node_params()).node
            },
            ..node_params()
        },
    );
    let mut peer = Peer::new("peer", "/uav");
    let diagnostics = peer.subscribe_diagnostics();
    peer.spin();

    // Every report moves a head, so every report leads to a plan, and to its recording,
    // until the 160 KiB disk is full.
    let mut heads = vec![
        (3, 1000.0, 0.0, 10),
        (8, 1000.0, 1000.0, 20),
        (5, 0.0, 1000.0, 30),
    ];
    let mut failing_seen = false;
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut step = 0;
    while !failing_seen {
        assert!(Instant::now() < deadline, "the disk never filled");
        step += 1;
        heads[0].1 = 1000.0 + f64::from(step % 500);
        for &(id, x, y, n) in &heads {
            peer.send(id, x, y, n, ClusterReport::ACTION_UPSERT);
        }
        std::thread::sleep(Duration::from_millis(15));
        while let Ok(Some((array, _))) = diagnostics.take() {
            failing_seen |= array.status.iter().any(|s| {
                s.level == DiagnosticStatus::WARN
                    && s.values
                        .iter()
                        .any(|kv| kv.key == "recorder" && kv.value.starts_with("failing"))
            });
        }
    }
    // Planning goes on: a new position still gets its plan.
    heads[0].1 = 1777.0;
    for &(id, x, y, n) in &heads {
        peer.send(id, x, y, n, ClusterReport::ACTION_UPSERT);
    }
    let after = peer.plan_where(|p| {
        p.waypoints
            .iter()
            .any(|w| w.cluster_id == 3 && (w.position.x - 1777.0).abs() < 441.0)
            && p.waypoints.len() == 3
    });
    assert_eq!(after.status, Plan::STATUS_OK);
    assert_valid(&after, &heads);

    // Finishing may fail too on a full disk; that is reported, not hidden.
    if let Err(e) = node.stop() {
        assert!(matches!(e, NodeError::Recorder(_)), "{e}");
    }
    // What was recorded up to the fault is readable and replays.
    let folder = std::fs::read_dir(&disk)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.is_dir())
        .unwrap();
    let first_file = std::fs::read_dir(&folder)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().ends_with("_0.mcap"))
        .unwrap();
    let rescued_dir = tempfile::tempdir().unwrap();
    let rescued = rescued_dir.path().join("rescued.mcap");
    let kept = recover::recover(&first_file, &rescued).unwrap();
    assert!(kept.messages > 0, "{kept:?}");
    let report = replay::replay(&rescued).unwrap();
    assert!(report.plans_checked > 0, "{report:?}");
    assert!(report.differences.is_empty(), "{:?}", report.differences);
}

fn resident_kib(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).unwrap();
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

#[test]
fn node_process_services_parameters_burst_and_kill() {
    if !support::in_loopback_namespace() {
        return;
    }
    let log_dir = tempfile::tempdir().unwrap();
    let node = NodeProcess::start("/uav", log_dir.path(), PROCESS_PARAMS_LS);
    let mut peer = Peer::new("peer", "/uav");
    let clear = peer.service_client("clear", "std_srvs", "Trigger");
    let replan = peer.service_client("replan", "std_srvs", "Trigger");
    let set_parameters = peer.service_client("set_parameters", "rcl_interfaces", "SetParameters");
    let get_parameters = peer.service_client::<GetParametersRequest, GetParametersResponse>(
        "get_parameters",
        "rcl_interfaces",
        "GetParameters",
    );
    peer.spin();

    // The services answer; an empty set plans to NO_CLUSTERS.
    let replanned: TriggerResponse = call(&replan, TriggerRequest::default());
    assert!(replanned.success);
    let empty = peer.plan_where(|p| p.status == Plan::STATUS_NO_CLUSTERS);

    // Parameters: a bad value is refused with a reason, a good one is taken and used (the
    // shipped transformer, whose plans the replay below must reproduce exactly).
    let (accepted, reason) =
        set_parameter(&set_parameters, "speed_mps", ParameterValue::Double(-1.0));
    assert!(!accepted && reason.contains("speed_mps"), "{reason}");
    let (accepted, reason) = set_parameter(
        &set_parameters,
        "model_path",
        ParameterValue::String("/no/such/model".into()),
    );
    assert!(!accepted && reason.contains("model_path"), "{reason}");
    let (accepted, reason) = set_parameter(
        &set_parameters,
        "ls_time_limit_s",
        ParameterValue::Double(1.0e20),
    );
    assert!(!accepted && reason.contains("ls_time_limit_s"), "{reason}");
    let (accepted, reason) = set_parameter(
        &set_parameters,
        "strategy",
        ParameterValue::String("sampling".into()),
    );
    assert!(accepted, "{reason}");
    let got = call(
        &get_parameters,
        GetParametersRequest {
            names: vec!["strategy".into()],
        },
    );
    assert_eq!(
        ParameterValue::from(got.values[0].clone()),
        ParameterValue::String("sampling".into())
    );
    let empty = peer.plan_where(|p| p.strategy == "sampling" && p.plan_seq > empty.plan_seq);

    // A burst of 10 000 reports over 10 clusters: the newest report of each cluster wins, the
    // node plans a handful of times, not 10 000, and its memory stays flat.
    let before_kib = resident_kib(node.id());
    let final_count = |id: u32| 5 + id;
    for i in 0..10_000u32 {
        let id = i % 10;
        let count = if i >= 9_990 {
            final_count(id)
        } else {
            1 + i % 29
        };
        let x = 300.0 * f64::from(id) + f64::from(i % 7);
        peer.send(id, x, 1500.0, count, ClusterReport::ACTION_UPSERT);
    }
    let settled = peer.plan_where(|p| {
        p.waypoints.len() == 10
            && p.waypoints
                .iter()
                .all(|w| w.node_count == final_count(w.cluster_id))
    });
    assert!(
        settled.plan_seq - empty.plan_seq < 200,
        "{} plans",
        settled.plan_seq - empty.plan_seq
    );
    let growth_kib = resident_kib(node.id()).saturating_sub(before_kib);
    assert!(
        growth_kib < 64 * 1024,
        "resident memory grew by {growth_kib} KiB"
    );

    // An SNR threshold no hover point can meet gives STATUS_INFEASIBLE; back to 20 dB after.
    let (accepted, reason) = set_parameter(
        &set_parameters,
        "snr_threshold_db",
        ParameterValue::Double(70.0),
    );
    assert!(accepted, "{reason}");
    peer.plan_where(|p| p.status == Plan::STATUS_INFEASIBLE);
    let (accepted, reason) = set_parameter(
        &set_parameters,
        "snr_threshold_db",
        ParameterValue::Double(20.0),
    );
    assert!(accepted, "{reason}");

    // ~/clear empties the set.
    let cleared: TriggerResponse = call(&clear, TriggerRequest::default());
    assert!(
        cleared.success && cleared.message.contains("10"),
        "{cleared:?}"
    );
    let empty_again =
        peer.plan_where(|p| p.status == Plan::STATUS_NO_CLUSTERS && p.plan_seq > settled.plan_seq);
    assert!(empty_again.waypoints.is_empty());

    // kill -9: the recording up to the last plan survives, via `recover`.
    node.kill();
    let recording = only_file(log_dir.path());
    let rescued = log_dir.path().join("rescued.mcap");
    let recovered = recover::recover(&recording, &rescued).unwrap();
    assert!(
        recovered.messages > 0 && recovered.metadata_records >= 3,
        "{recovered:?}"
    );
    let report = replay::replay(&rescued).unwrap();
    assert!(
        report.plans_checked >= 3 && report.differences.is_empty(),
        "{report:?}"
    );

    // Started again with the same arguments: the parameters set at run time come back (over
    // the command line's `strategy:=ls`), plan_seq goes on, and the cleared mission stays
    // cleared.
    let _restarted = NodeProcess::start("/uav", log_dir.path(), PROCESS_PARAMS_LS);
    let got = call(
        &get_parameters,
        GetParametersRequest {
            names: vec!["strategy".into(), "snr_threshold_db".into()],
        },
    );
    let got: Vec<ParameterValue> = got.values.into_iter().map(ParameterValue::from).collect();
    assert_eq!(
        got,
        [
            ParameterValue::String("sampling".into()),
            ParameterValue::Double(20.0)
        ]
    );
    let first = peer.plan_where(|p| p.plan_seq > empty_again.plan_seq);
    assert_eq!(first.status, Plan::STATUS_NO_CLUSTERS);
    assert_eq!(first.plan_seq, empty_again.plan_seq + 1);
    assert_eq!(first.strategy, "sampling");
}

#[test]
fn node_process_stops_cleanly_on_sigterm() {
    if !support::in_loopback_namespace() {
        return;
    }
    let log_dir = tempfile::tempdir().unwrap();
    let node = NodeProcess::start(
        "/uav",
        log_dir.path(),
        &["strategy:=exact", "replan_debounce_ms:=20"],
    );
    let peer = Peer::new("peer", "/uav");
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        peer.send(1, 800.0, 200.0, 10, ClusterReport::ACTION_UPSERT);
        std::thread::sleep(Duration::from_millis(200));
        if let Ok(Some((plan, _))) = peer.plans.take() {
            if plan.waypoints.len() == 1 {
                break;
            }
        }
        assert!(Instant::now() < deadline, "no plan");
    }
    node.terminate();
    let recording = only_file(log_dir.path());
    let bytes = std::fs::read(&recording).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a finished file has a summary");
    assert!(summary.stats.is_some_and(|s| s.message_count >= 2));
    let report = replayed_alike(&recording);
    assert!(report.plans_checked >= 1, "{report:?}");
}

#[test]
fn a_fleet_node_splits_the_clusters_and_reassigns_a_silent_uav() {
    if !support::in_loopback_namespace() {
        return;
    }
    let fleet: Vec<String> = ["uav1", "uav2", "uav3"].map(String::from).to_vec();
    let log_dir = tempfile::tempdir().unwrap();
    let params = Params {
        planner: PlannerParams {
            strategy: Strategy::LocalSearch,
            ..(node_params()).planner
        },
        node: NodeParams {
            fleet: fleet.clone(),
            fleet_state_timeout_s: 1.5,
            log_enabled: true,
            log_dir: log_dir.path().to_string_lossy().into_owned(),
            ..(node_params()).node
        },
        ..node_params()
    };
    let node = InProcessNode::start("/fleet", params.clone());
    let instance = uav_aoi_planner::instance::InstanceDistribution::default().generate(10, 41);
    let config = FleetFlightConfig {
        namespace: "/fleet".into(),
        uavs: fleet.clone(),
        frame_id: "map".into(),
        speed_mps: params.model.speed_mps,
        node_collection_time_s: params.model.node_collection_time_s,
        time_scale: 1000.0,
        // uav2 falls silent after its first collection.
        silent_after: Some((1, 1)),
        timeout: Duration::from_secs(30),
        security: Security::Off,
    };
    let flight = simulated_fleet::fly_fleet(&instance, &config).unwrap();

    // `fleet` is fixed at start-up: a set request is refused by name, the node goes on.
    let mut peer = Peer::new("fleet_peer", "/fleet");
    let set_parameters = peer.service_client("set_parameters", "rcl_interfaces", "SetParameters");
    peer.spin();
    let (ok, reason) = set_parameter(
        &set_parameters,
        "fleet",
        ParameterValue::StringArray(vec!["uav1".into()]),
    );
    assert!(!ok && reason.contains("fleet is fixed"), "{reason}");
    node.stop().unwrap();

    // Every cluster collected exactly once: the silent UAV's one, the rest by the others.
    let mut flown: Vec<u32> = flight
        .uavs
        .iter()
        .flat_map(|uav| uav.visits.iter().map(|v| v.cluster_id))
        .collect();
    flown.sort_unstable();
    let all: Vec<u32> = instance.clusters.iter().map(|c| c.id).collect();
    assert_eq!(flown, all, "{flight:?}");
    assert_eq!(flight.uavs[1].visits.len(), 1);
    assert!(flight.uavs[1].silent);
    // The others landed; each flew at least the spec's AoI of its route (more when a replan
    // turned it in flight).
    for uav in [&flight.uavs[0], &flight.uavs[2]] {
        assert!(uav.landed, "{uav:?}");
        let share = Instance {
            clusters: instance
                .clusters
                .iter()
                .filter(|c| uav.visits.iter().any(|v| v.cluster_id == c.id))
                .copied()
                .collect(),
            ..instance.clone()
        };
        if share.clusters.is_empty() {
            continue;
        }
        let problem = Problem::new(&share, &params).unwrap();
        let index_of = |id: u32| share.clusters.iter().position(|c| c.id == id).unwrap();
        let visits = uav
            .visits
            .iter()
            .map(|v| Visit::at_point(&problem, index_of(v.cluster_id), Point2::new(v.x, v.y)));
        let spec = evaluate(&problem, visits);
        assert!(
            uav.total_aoi_s >= spec.total_aoi_s * (1.0 - 1e-9),
            "{uav:?}: {spec:?}"
        );
    }

    // Every fleet plan assigns each cluster at most once; after the timeout uav2 is left out
    // and gets a plan without waypoints that says why.
    let recording = only_file(log_dir.path());
    let summaries: Vec<FleetPlan> = messages_on(&recording, "/fleet/fleet_plan");
    assert!(summaries.iter().any(|s| s.assignments.len() == 3));
    for summary in &summaries {
        let mut ids: Vec<u32> = summary
            .assignments
            .iter()
            .flat_map(|a| a.cluster_ids.clone())
            .collect();
        let count = ids.len();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), count, "{summary:?}");
    }
    let last = summaries.last().unwrap();
    assert_eq!(last.lost_uavs, vec!["uav2".to_owned()]);
    assert!(last.assignments.iter().all(|a| a.uav != "uav2"));
    let uav2_plans: Vec<Plan> = messages_on(&recording, "/uav2/plan");
    let withdrawn = uav2_plans.last().unwrap();
    assert_eq!(withdrawn.plan_seq, last.plan_seq);
    assert_eq!(withdrawn.status, Plan::STATUS_NO_CLUSTERS);
    assert!(withdrawn.waypoints.is_empty());
    assert!(
        withdrawn.reason.contains("fleet_state_timeout_s"),
        "{withdrawn:?}"
    );

    // The recording replays exactly: every UAV's plan and every assignment.
    let report = replayed_alike(&recording);
    assert_eq!(report.plans_checked, 3 * summaries.len());
}

/// With a datum, reports in latitude/longitude (frame_id `wgs84`) are placed in the map, plans
/// carry every waypoint's latitude/longitude, mission files are written beside the recording
/// for every final plan, and the datum may change only after `~/clear`.
#[test]
fn a_node_with_a_datum_takes_and_gives_latitude_longitude_and_writes_mission_files() {
    if !support::in_loopback_namespace() {
        return;
    }
    use uav_aoi_planner::geo::{Datum, Geodesy};
    use uav_aoi_planner::params::MissionFormat;
    let datum = Datum::new(47.397742, 8.545594, 488.0, Geodesy::Px4Aeqd).unwrap();
    let log_dir = tempfile::tempdir().unwrap();
    let node = InProcessNode::start(
        "/uav",
        Params {
            node: NodeParams {
                log_enabled: true,
                log_dir: log_dir.path().to_string_lossy().into_owned(),
                datum_latitude_deg: Some(datum.latitude_deg),
                datum_longitude_deg: Some(datum.longitude_deg),
                datum_altitude_m: Some(datum.altitude_m),
                geodesy: datum.geodesy,
                export_formats: vec![MissionFormat::QgcPlan, MissionFormat::MavlinkWpl],
                ..(node_params()).node
            },
            ..node_params()
        },
    );
    let mut peer = Peer::new("peer", "/uav");
    let set_parameters = peer.service_client("set_parameters", "rcl_interfaces", "SetParameters");
    let clear = peer.service_client("clear", "std_srvs", "Trigger");
    peer.spin();

    // Two heads by latitude/longitude, one in the map frame.
    let geographic = [(1, 47.41, 8.56), (2, 47.39, 8.53)];
    let deadline = Instant::now() + Duration::from_secs(20);
    let plan = loop {
        for &(id, latitude_deg, longitude_deg) in &geographic {
            let report = ClusterReport {
                header: Header {
                    frame_id: "wgs84".into(),
                    ..Header::default()
                },
                cluster_id: id,
                position: Point {
                    x: latitude_deg,
                    y: longitude_deg,
                    z: 0.0,
                },
                node_count: 10,
                action: ClusterReport::ACTION_UPSERT,
            };
            peer.reports.publish(report).unwrap();
        }
        peer.send(3, 800.0, -600.0, 5, ClusterReport::ACTION_UPSERT);
        std::thread::sleep(Duration::from_millis(300));
        let mut newest = None;
        while let Ok(Some((plan, _))) = peer.plans.take() {
            newest = Some(plan);
        }
        if let Some(plan) = newest.filter(|p| p.waypoints.len() == 3) {
            break plan;
        }
        assert!(Instant::now() < deadline, "no plan for the reports");
    };
    let heads: Vec<(u32, f64, f64, u32)> = geographic
        .iter()
        .map(|&(id, latitude_deg, longitude_deg)| {
            let (x, y) = datum.to_local("head", latitude_deg, longitude_deg).unwrap();
            (id, x, y, 10)
        })
        .chain([(3, 800.0, -600.0, 5)])
        .collect();
    assert_valid(&plan, &heads);
    assert_eq!(
        (
            plan.datum_latitude_deg,
            plan.datum_longitude_deg,
            plan.datum_altitude_m
        ),
        (datum.latitude_deg, datum.longitude_deg, datum.altitude_m)
    );
    assert_eq!(plan.geodesy, "px4-aeqd");
    assert_eq!(plan.waypoint_latitudes_deg.len(), 3);
    for ((waypoint, latitude_deg), longitude_deg) in plan
        .waypoints
        .iter()
        .zip(&plan.waypoint_latitudes_deg)
        .zip(&plan.waypoint_longitudes_deg)
    {
        let (x, y) = datum.to_local("w", *latitude_deg, *longitude_deg).unwrap();
        assert!((x - waypoint.position.x).hypot(y - waypoint.position.y) < 1e-6);
    }
    assert_eq!(
        (plan.start_latitude_deg, plan.start_longitude_deg),
        (datum.latitude_deg, datum.longitude_deg)
    );

    // A new datum would move what the node holds: refused until ~/clear.
    let (accepted, reason) = set_parameter(
        &set_parameters,
        "datum_altitude_m",
        ParameterValue::Double(400.0),
    );
    assert!(
        !accepted && reason.contains("call ~/clear first"),
        "{reason}"
    );
    let cleared: TriggerResponse = call(&clear, TriggerRequest::default());
    assert!(cleared.success, "{cleared:?}");
    peer.plan_where(|p| p.status == Plan::STATUS_NO_CLUSTERS);
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let (accepted, reason) = set_parameter(
            &set_parameters,
            "datum_altitude_m",
            ParameterValue::Double(400.0),
        );
        if accepted {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "still refused after ~/clear: {reason}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    // The new datum replans: the plan and its mission files follow it.
    peer.plan_where(|p| p.datum_altitude_m == 400.0);
    node.stop().unwrap();

    // The mission files of the final plan lie beside the recording, in both formats; the
    // last plan (after ~/clear) has no clusters: take-off, speed and return only.
    let recording = only_file(log_dir.path());
    let missions = recording.parent().unwrap().join("missions");
    let wpl = std::fs::read_to_string(missions.join("mission.waypoints")).unwrap();
    assert!(wpl.starts_with("QGC WPL 110\n"), "{wpl}");
    assert_eq!(wpl.lines().count(), 1 + 4, "{wpl}");
    let qgc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(missions.join("mission.plan")).unwrap())
            .unwrap();
    assert_eq!(qgc["mission"]["plannedHomePosition"][2], 400.0);
    // The recording replays: the datum travels with the logged instance.
    let report = replayed_alike(&recording);
    assert!(report.plans_checked >= 2, "{report:?}");
}

/// Not a `UavState` at all: a header and nothing after it.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct HeaderOnly {
    header: Header,
}
impl ros2_client::Message for HeaderOnly {}

#[test]
fn undecodable_samples_are_counted_and_a_uav_state_of_the_first_layout_is_taken() {
    if !support::in_loopback_namespace() {
        return;
    }
    let node = InProcessNode::start("/uav", node_params());
    let mut peer = Peer::new("peer", "/uav");
    let diagnostics = peer.subscribe_diagnostics();
    let states_topic = topics::UAV_STATE.create(&peer.node, "/uav").unwrap();
    let junk = peer
        .node
        .create_publisher::<HeaderOnly>(&states_topic, None)
        .unwrap();
    let first_layout = peer
        .node
        .create_publisher::<UavStateFirstLayout>(&states_topic, None)
        .unwrap();
    peer.spin();
    support::diagnostics_where(&diagnostics, |_, values| {
        values["undecodable_samples"] == "none"
    });
    let header = |sec| Header {
        stamp: uav_aoi_planner::interfaces::messages::Time { sec, nanosec: 0 },
        frame_id: "map".into(),
    };
    std::thread::sleep(Duration::from_millis(500));
    for sec in 1..=3 {
        junk.publish(HeaderOnly {
            header: header(sec),
        })
        .unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    first_layout
        .publish(UavStateFirstLayout {
            header: header(10),
            position: Point {
                x: 300.0,
                y: -200.0,
                z: 0.0,
            },
            collected_cluster_ids: Vec::new(),
            packets_on_board: 0,
            age_on_board_s: 0.0,
            oldest_age_on_board_s: 0.0,
        })
        .unwrap();
    let status = support::diagnostics_where(&diagnostics, |_, values| {
        values["uav_states_accepted"] == "1"
            && values["undecodable_samples"]
                == "/uav/uav_state: 3 (expected uav_aoi_planner/msg/UavState)"
    });
    assert_eq!(status.level, DiagnosticStatus::WARN);
    assert!(
        status.message.contains("/uav/uav_state"),
        "{}",
        status.message
    );
    // The state of the first layout is planned from: the plan departs where it was.
    let plan = peer.plan_where(|p| p.uav_state_stamp.sec == 10);
    assert_eq!((plan.departure.x, plan.departure.y), (300.0, -200.0));

    node.stop().unwrap();
}

/// A `lifecycle_msgs/srv/ChangeState` request for the transition `id` / `label`.
fn change_state(
    client: &ros2_client::Client<ChangeStateRequest, ChangeStateResponse>,
    id: u8,
    label: &str,
) -> bool {
    let transition = LifecycleTransition {
        id,
        label: label.into(),
    };
    call(client, ChangeStateRequest { transition }).success
}

/// A managed node started with `autostart:=false` waits unconfigured; the lifecycle services
/// (in the Fast DDS mapping) report and change its state, each change on `~/transition_event`;
/// reports sent before activation are not taken; once active it plans what it is sent; after
/// shutdown it stays on the graph, finalized.
#[test]
fn a_managed_node_plans_only_once_configured_and_activated() {
    if !support::in_loopback_namespace() {
        return;
    }
    let node = InProcessNode::start(
        "/uav",
        Params {
            node: NodeParams {
                autostart: false,
                ..(node_params()).node
            },
            ..node_params()
        },
    );
    let mut peer = Peer::new("peer", "/uav");
    let private = "/uav/uav_aoi_planner";
    let events_topic = topics::TRANSITION_EVENT
        .create(&peer.node, private)
        .unwrap();
    let events: ros2_client::Subscription<TransitionEvent> =
        peer.node.create_subscription(&events_topic, None).unwrap();
    let lifecycle = "lifecycle_msgs";
    let change = peer.service_client("change_state", lifecycle, "ChangeState");
    let get_state: ros2_client::Client<EmptyRequest, GetStateResponse> =
        peer.service_client("get_state", lifecycle, "GetState");
    let available: ros2_client::Client<EmptyRequest, GetAvailableTransitionsResponse> = peer
        .service_client(
            "get_available_transitions",
            lifecycle,
            "GetAvailableTransitions",
        );
    let state = || call(&get_state, EmptyRequest::default()).current_state;
    let unconfigured = state();
    assert_eq!(
        (unconfigured.id, unconfigured.label.as_str()),
        (1, "unconfigured")
    );
    assert!(
        !change_state(&change, 3, ""),
        "activate before configure is refused"
    );
    assert!(
        change_state(&change, 0, "configure"),
        "configure by its label"
    );
    assert_eq!(state().id, 2, "inactive");
    let ids: Vec<u8> = (call(&available, EmptyRequest::default()).available_transitions)
        .iter()
        .map(|t| t.transition.id)
        .collect();
    assert_eq!(ids, [2, 3, 6], "cleanup, activate, shutdown");

    let heads = [(1, 500.0, 0.0, 10), (2, 0.0, 500.0, 20)];
    for &(id, x, y, n) in &heads {
        peer.send(id, x, y, n, ClusterReport::ACTION_UPSERT);
    }
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        peer.plans.take().unwrap().is_none(),
        "an inactive node publishes no plan"
    );
    assert!(change_state(&change, 3, "activate"));
    let first = peer.plan_where(|_| true);
    assert!(
        first.waypoints.is_empty(),
        "the reports sent while inactive were not taken: {first:?}"
    );
    let plan = peer.first_plan_for(&heads, &[]);
    assert_valid(&plan, &heads);

    let mut seen = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(5);
    while seen.len() < 4 && Instant::now() < deadline {
        while let Ok(Some((event, _))) = events.take() {
            seen.push((
                event.transition.id,
                event.start_state.id,
                event.goal_state.id,
            ));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(
        seen,
        [(1, 1, 10), (10, 10, 2), (3, 2, 13), (30, 13, 3)],
        "configure and activate, each through its transition state"
    );
    assert!(change_state(&change, 7, ""), "shutdown from active");
    assert_eq!(state().label, "finalized");
    node.stop().unwrap();
}

/// Not a `std_srvs/Trigger` request at all: no bytes.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct NoBytes {}
impl ros2_client::Message for NoBytes {}

/// A request that cannot be decoded is counted on `/diagnostics` as a sample of its service,
/// said on `/rosout` and skipped; the service goes on answering the requests after it.
#[test]
fn an_undecodable_service_request_is_counted_said_and_skipped() {
    if !support::in_loopback_namespace() {
        return;
    }
    let node = InProcessNode::start("/uav", node_params());
    let mut peer = Peer::new("peer", "/uav");
    let rosout = peer.subscribe_rosout();
    let diagnostics = peer.subscribe_diagnostics();
    let clear =
        peer.service_client::<TriggerRequest, TriggerResponse>("clear", "std_srvs", "Trigger");
    let junk = peer.service_client::<NoBytes, TriggerResponse>("clear", "std_srvs", "Trigger");
    peer.spin();
    assert!(call(&clear, TriggerRequest::default()).success);
    // The junk client's writer may be discovered later than the valid one's.
    for _ in 0..10 {
        junk.send_request(NoBytes {}).unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    let status = support::diagnostics_where(&diagnostics, |_, values| {
        values["undecodable_samples"].starts_with("~/clear: ")
    });
    assert_eq!(status.level, DiagnosticStatus::WARN, "{status:?}");
    let said = "a sample on ~/clear could not be decoded as std_srvs/srv/Trigger";
    let logged: Vec<_> = std::iter::from_fn(|| rosout.take().ok().flatten()).collect();
    assert!(
        logged.iter().any(|(log, _)| log.msg.contains(said)),
        "{:?}",
        logged.iter().map(|(log, _)| &log.msg).collect::<Vec<_>>()
    );
    let cleared = call(&clear, TriggerRequest::default());
    assert!(cleared.success, "{cleared:?}");
    node.stop().unwrap();
}
