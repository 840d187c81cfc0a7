//! A node process killed at seeded moments of a simulated flight (SIGKILL, or SIGTERM) and
//! started again with the same arguments goes on where it stopped: its durable world state
//! (`docs/NODE.md`, *Restarts*) brings back the clusters, the UAV's state and `plan_seq`. In a
//! loopback-only network namespace.

mod support;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use support::node::NodeProcess;
use support::peer::Peer;
use support::recording;
use uav_aoi_planner::instance::{Instance, InstanceDistribution};
use uav_aoi_planner::interfaces::messages::{
    ClusterReport, DiagnosticArray, Header, Plan, Point, Time, UavState,
};
use uav_aoi_planner::logging::recover;
use uav_aoi_planner::ros::security::Security;
use uav_aoi_planner::ros::simulated_fleet::{self, FleetFlightConfig};
use uav_aoi_planner::ros::simulated_flight::{self, FlightConfig, FlownVisit};
use uav_aoi_planner::ros::topics::{self, DdsTopic};
use uav_aoi_planner::session::world_state::WorldState;

/// How a node is stopped before it is started again.
#[derive(Debug, Clone, Copy)]
enum Stop {
    Kill,
    Terminate,
}

/// The node binary in `namespace`, recording to `log_dir` (where its state lives too),
/// planning with `ls` after a short debounce, with `extra` parameters.
fn start_node(log_dir: &Path, namespace: &str, extra: &[&str]) -> NodeProcess {
    let params = ["strategy:=ls", "replan_debounce_ms:=20"];
    let params: Vec<&str> = params.iter().chain(extra).copied().collect();
    NodeProcess::start(namespace, log_dir, &params)
}

fn stop(node: NodeProcess, how: Stop) {
    match how {
        Stop::Kill => node.kill(),
        Stop::Terminate => node.terminate(),
    }
}

/// Runs `flight` against a node started with `extra` parameters, stopping it `how` after
/// seeded gaps of 0.4-1.6 s and starting it again, until the flight is over or `restarts`
/// have been made; the pids of the node's runs in order.
fn fly_across_restarts<R: Send + 'static>(
    flight: impl FnOnce() -> R + Send + 'static,
    log_dir: &Path,
    namespace: &str,
    extra: &[&str],
    how: Stop,
    restarts: usize,
    seed: u64,
) -> (R, Vec<u32>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut node = start_node(log_dir, namespace, extra);
    let mut pids = vec![node.id()];
    let done = Arc::new(AtomicBool::new(false));
    let flying = {
        let done = Arc::clone(&done);
        std::thread::spawn(move || {
            let result = flight();
            done.store(true, Ordering::SeqCst);
            result
        })
    };
    while pids.len() <= restarts && !done.load(Ordering::SeqCst) {
        let gap = Duration::from_secs_f64(rng.gen_range(0.4..1.6));
        let until = Instant::now() + gap;
        while Instant::now() < until && !done.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(5));
        }
        if done.load(Ordering::SeqCst) {
            break;
        }
        stop(node, how);
        node = start_node(log_dir, namespace, extra);
        pids.push(node.id());
    }
    let result = flying.join().unwrap();
    stop(node, Stop::Terminate);
    (result, pids)
}

/// The plans of each run, in run order: each run's recording (recovered first, for a run
/// killed with SIGKILL) replays to the same plans.
fn plans_of_runs(log_dir: &Path, pids: &[u32], topic: &str) -> Vec<Vec<Plan>> {
    let folders = recording::folders(log_dir);
    let rescued = tempfile::tempdir().unwrap();
    pids.iter()
        .map(|pid| {
            let suffix = format!("_{pid}");
            let folder = folders
                .iter()
                .find(|f| f.to_string_lossy().ends_with(&suffix))
                .unwrap_or_else(|| panic!("no recording of run {pid} in {folders:?}"));
            let finished = rescued.path().join(format!("{pid}.mcap"));
            recover::recover(&recording::mcap_in(folder), &finished).unwrap();
            // The restarted runs' sessions begin with what they restored: their decisions too
            // are made again.
            let report = recording::replayed_alike(&finished);
            let plans: Vec<Plan> = recording::messages_on(&finished, topic);
            // A fleet's replay checks every UAV's plan of each plan_seq.
            assert!(report.plans_checked >= plans.len(), "run {pid}");
            plans
        })
        .collect()
}

/// Every run numbers its plans above every earlier run's.
fn assert_plan_seq_rises(runs: &[Vec<Plan>]) {
    let mut last = 0;
    for (run, plans) in runs.iter().enumerate() {
        for plan in plans {
            assert!(
                plan.plan_seq > last,
                "run {run}: plan_seq {} after {last}",
                plan.plan_seq
            );
            last = plan.plan_seq;
        }
    }
}

/// The clusters collected when the UAV was at (`x`, `y`): at a hover point, up to and with it;
/// halfway along a leg, before it; `None` when it never was there.
fn collected_at(visits: &[FlownVisit], base: (f64, f64), x: f64, y: f64) -> Option<BTreeSet<u32>> {
    let near = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6;
    let mut from = base;
    for (k, visit) in visits.iter().enumerate() {
        let halfway = ((from.0 + visit.x) / 2.0, (from.1 + visit.y) / 2.0);
        if near(halfway, (x, y)) {
            return Some(visits[..k].iter().map(|v| v.cluster_id).collect());
        }
        if near((visit.x, visit.y), (x, y)) {
            return Some(visits[..=k].iter().map(|v| v.cluster_id).collect());
        }
        from = (visit.x, visit.y);
    }
    None
}

/// The simulated UAV in `/uav` at the default speed and tau, with no heads added mid-flight.
fn flight(time_scale: f64, plan_timeout: Duration) -> FlightConfig {
    FlightConfig {
        namespace: "/uav".into(),
        frame_id: "map".into(),
        speed_mps: 15.0,
        node_collection_time_s: 0.1,
        time_scale,
        new_heads: Vec::new(),
        new_heads_after: 0,
        plan_timeout,
        battery: None,
        security: Security::Off,
    }
}

fn assert_each_cluster_once(visits: &[FlownVisit], instance: &Instance) {
    let mut flown: Vec<u32> = visits.iter().map(|v| v.cluster_id).collect();
    flown.sort_unstable();
    let all: Vec<u32> = instance.clusters.iter().map(|c| c.id).collect();
    assert_eq!(flown, all);
}

/// One UAV, 12 clusters: restarted 10 times by SIGKILL (seeded moments), then 4 times by
/// SIGTERM.
#[test]
fn a_restarted_node_finishes_the_flight() {
    if !support::in_loopback_namespace() {
        return;
    }
    for (how, restarts, seed) in [(Stop::Kill, 10, 7), (Stop::Terminate, 4, 8)] {
        let log_dir = tempfile::tempdir().unwrap();
        let instance = InstanceDistribution::default().generate(12, 29);
        let config = flight(60.0, Duration::from_secs(40));
        let flown = instance.clone();
        let (flight, pids) = fly_across_restarts(
            move || simulated_flight::fly(&flown, &config).unwrap(),
            log_dir.path(),
            "/uav",
            &[],
            how,
            restarts,
            seed,
        );
        assert_eq!(
            pids.len(),
            restarts + 1,
            "{how:?}: the flight ended too soon"
        );
        assert_each_cluster_once(&flight.visits, &instance);
        // The plans the UAV followed were numbered upwards across every restart.
        assert!(flight.plans_followed.windows(2).all(|w| w[0] < w[1]));

        let runs = plans_of_runs(log_dir.path(), &pids, "/uav/plan");
        assert_plan_seq_rises(&runs);
        let all: BTreeSet<u32> = instance.clusters.iter().map(|c| c.id).collect();
        let base = (instance.start.x, instance.start.y);
        for (run, plans) in runs.iter().enumerate().skip(1) {
            // The first plan after a restart: from the restored state, every cluster that
            // state has not collected. Before take-off (no UAV state) the node may have been
            // killed before every report arrived: then what it had accepted, no more.
            let Some(first) = plans.first() else { continue };
            let planned: BTreeSet<u32> = first.waypoints.iter().map(|w| w.cluster_id).collect();
            if first.uav_state_seq == 0 {
                assert!(planned.is_subset(&all), "run {run}: {first:?}");
                continue;
            }
            let collected =
                collected_at(&flight.visits, base, first.departure.x, first.departure.y)
                    .unwrap_or_else(|| panic!("run {run}: {first:?} departs off the flight"));
            assert_eq!(
                planned,
                &all - &collected,
                "{how:?}, run {run}: the first plan after the restart"
            );
        }
    }
}

/// A fleet of 3 over 10 clusters, each UAV with its own base, its node restarted 10 times by
/// SIGKILL.
#[test]
fn a_restarted_fleet_node_finishes_every_uavs_flight() {
    if !support::in_loopback_namespace() {
        return;
    }
    let log_dir = tempfile::tempdir().unwrap();
    let fleet = ["uav1", "uav2", "uav3"].map(String::from).to_vec();
    let instance = InstanceDistribution::default().generate(10, 41);
    let config = FleetFlightConfig {
        namespace: "/fleet".into(),
        uavs: fleet,
        frame_id: "map".into(),
        speed_mps: 15.0,
        node_collection_time_s: 0.1,
        time_scale: 20.0,
        silent_after: None,
        timeout: Duration::from_secs(40),
        security: Security::Off,
    };
    let flown = instance.clone();
    let (flight, pids) = fly_across_restarts(
        move || simulated_fleet::fly_fleet(&flown, &config).unwrap(),
        log_dir.path(),
        "/fleet",
        &[
            "fleet:=[uav1, uav2, uav3]",
            "fleet_bases_m:=[0.0, 0.0, 200.0, 0.0, 0.0, -150.0]",
            "fleet_state_timeout_s:=30.0",
        ],
        Stop::Kill,
        10,
        9,
    );
    assert_eq!(pids.len(), 11, "the flight ended too soon");
    let visits: Vec<FlownVisit> = flight.uavs.iter().flat_map(|u| u.visits.clone()).collect();
    assert_each_cluster_once(&visits, &instance);
    assert!(flight.uavs.iter().all(|uav| uav.landed), "{flight:?}");
    let bases = [
        ("uav1", (0.0, 0.0)),
        ("uav2", (200.0, 0.0)),
        ("uav3", (0.0, -150.0)),
    ];
    for (uav, base) in bases {
        let runs = plans_of_runs(log_dir.path(), &pids, &format!("/{uav}/plan"));
        assert_plan_seq_rises(&runs);
        // Each UAV's plans land at its own base (`start` is where a plan ends).
        for plan in runs.iter().flatten() {
            assert_eq!((plan.start.x, plan.start.y), base, "{uav}: {plan:?}");
        }
    }
}

/// The state file the node in `/uav` keeps under `log_dir`.
fn state_file(log_dir: &Path) -> PathBuf {
    log_dir.join("uav.uav_aoi_planner.state")
}

/// Starts the node, lets `peer` report three clusters until a plan covers them, stops it.
fn plan_three_and_stop(log_dir: &Path, extra: &[&str]) -> WorldState {
    let node = start_node(log_dir, "/uav", extra);
    let instance = InstanceDistribution::default().generate(3, 5);
    let config = flight(1e6, Duration::from_secs(30));
    simulated_flight::fly(&instance, &config).unwrap();
    stop(node, Stop::Terminate);
    WorldState::read(&state_file(log_dir)).unwrap().unwrap()
}

/// What a node started on `log_dir` with `extra` parameters says on `/diagnostics` of what it
/// restored (`world_state_restored`).
fn restore_line(log_dir: &Path, extra: &[&str]) -> String {
    let node = start_node(log_dir, "/uav", extra);
    let (_peer, diagnostics) = diagnostics_peer("restore_peer");
    let restored = diagnostic_values(&diagnostics, &["world_state_restored"]).remove(0);
    stop(node, Stop::Terminate);
    restored
}

#[test]
fn bad_and_old_states_are_not_restored() {
    if !support::in_loopback_namespace() {
        return;
    }
    let log_dir = tempfile::tempdir().unwrap();
    let dir = log_dir.path();
    let written = plan_three_and_stop(dir, &[]);
    assert_eq!(written.clusters.len(), 3);
    assert!(written.plan_seq >= 1);
    let restored = restore_line(dir, &[]);
    assert!(
        restored.contains("restored the world state") && restored.contains("3 clusters"),
        "{restored}"
    );

    // Too old: not restored.
    let old = restore_line(dir, &["state_max_age_s:=0.0"]);
    assert!(
        old.contains("not restored") && old.contains("state_max_age_s"),
        "{old}"
    );

    // Truncated, then garbage: named, moved aside, the node starts empty and plans.
    let bytes = std::fs::read(state_file(dir)).unwrap();
    for (what, damaged) in [
        ("truncated", &bytes[..bytes.len() / 2]),
        ("garbage", b"\x01\x02 junk"),
    ] {
        std::fs::write(state_file(dir), damaged).unwrap();
        let line = restore_line(dir, &[]);
        assert!(line.contains("not restored"), "{what}: {line}");
        assert!(
            line.contains(&state_file(dir).display().to_string()),
            "{what}: {line}"
        );
        let aside: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.to_string_lossy().contains(".state.corrupt-"))
            .collect();
        assert!(!aside.is_empty(), "{what}: nothing moved aside");
        for file in aside {
            assert_eq!(std::fs::read(&file).unwrap(), damaged, "{what}");
            std::fs::remove_file(file).unwrap();
        }
        let replanned = plan_three_and_stop(dir, &[]);
        assert_eq!(
            replanned.clusters.len(),
            3,
            "{what}: plans from fresh reports"
        );
    }
}

/// Reports `count` reports over `clusters` clusters, the last round with node counts
/// `5 + id`.
fn burst(peer: &Peer, count: u32, clusters: u32) {
    for i in 0..count {
        let id = i % clusters;
        let node_count = match i >= count - clusters {
            true => 5 + id,
            false => 1 + i % 29,
        };
        let (x, y) = (30.0 * f64::from(id % 40), 30.0 * f64::from(id / 40));
        peer.send(id, x, y, node_count, ClusterReport::ACTION_UPSERT);
    }
}

/// The first plan that covers `clusters` clusters with the burst's final node counts,
/// waiting up to 120 s. A burst overflows the reports' history (depth 1000) when the node
/// falls behind, so the final round is sent again every half second.
fn covering_plan(peer: &Peer, clusters: u32) -> Plan {
    let deadline = Instant::now() + Duration::from_secs(120);
    let mut resend = Instant::now() + Duration::from_millis(500);
    while Instant::now() < deadline {
        if Instant::now() >= resend {
            burst(peer, clusters, clusters);
            resend = Instant::now() + Duration::from_millis(500);
        }
        while let Ok(Some((plan, _))) = peer.plans.take() {
            let covers = plan.waypoints.len() == clusters as usize
                && plan
                    .waypoints
                    .iter()
                    .all(|w| w.node_count == 5 + w.cluster_id);
            if covers {
                return plan;
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    panic!("no covering plan of {clusters} clusters within 120 s");
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// The benchmark of `docs/BENCHMARKS.md`, *Restarts*: a burst of 10 000 reports over 200
/// clusters with the world state kept and not (time to the covering plan, rounds alternating),
/// then restarts by SIGKILL (time from the new process to its first covering plan, less that
/// plan's planning time). `cargo test --release --test restart -- --ignored --nocapture`.
#[test]
#[ignore = "a benchmark"]
fn bench_report_burst_and_restart() {
    if !support::in_loopback_namespace() {
        return;
    }
    const ROUNDS: usize = 5;
    const REPORTS: u32 = 10_000;
    const CLUSTERS: u32 = 200;
    let peer = Peer::new("bench_peer", "/uav");
    let extra = ["ls_time_limit_s:=0.2", "ls_max_stall:=20"];
    let mut burst_s = [Vec::new(), Vec::new()];
    for round in 0..2 * ROUNDS {
        let enabled = round % 2 == 0;
        let log_dir = tempfile::tempdir().unwrap();
        let flag = format!("state_enabled:={enabled}");
        let node = start_node(log_dir.path(), "/uav", &[&flag, extra[0], extra[1]]);
        // Discovery first: a small covering plan.
        let warm = Instant::now() + Duration::from_secs(20);
        loop {
            burst(&peer, 1, 1);
            let plan = peer.plans.take().ok().flatten();
            if plan.is_some_and(|(p, _)| p.waypoints.len() == 1) {
                break;
            }
            assert!(Instant::now() < warm, "the node was not discovered");
            std::thread::sleep(Duration::from_millis(50));
        }
        std::thread::sleep(Duration::from_millis(300));
        while let Ok(Some(_)) = peer.plans.take() {}
        let sent = Instant::now();
        burst(&peer, REPORTS, CLUSTERS);
        covering_plan(&peer, CLUSTERS);
        burst_s[usize::from(!enabled)].push(sent.elapsed().as_secs_f64());
        stop(node, Stop::Terminate);
    }
    let [on, off] = burst_s.map(median);
    println!(
        "burst of {REPORTS} reports over {CLUSTERS} clusters, median of {ROUNDS}: state kept \
         {on:.3} s, not kept {off:.3} s: {:.2}x",
        on / off
    );

    let log_dir = tempfile::tempdir().unwrap();
    let mut node = start_node(log_dir.path(), "/uav", &extra);
    burst(&peer, REPORTS, CLUSTERS);
    covering_plan(&peer, CLUSTERS);
    let mut beyond_planning_s = Vec::new();
    for _ in 0..ROUNDS {
        stop(node, Stop::Kill);
        while let Ok(Some(_)) = peer.plans.take() {}
        let started = Instant::now();
        node = start_node(log_dir.path(), "/uav", &extra);
        let plan = covering_plan(&peer, CLUSTERS);
        let total_s = started.elapsed().as_secs_f64();
        beyond_planning_s.push(total_s - plan.planning_time.as_secs_f64());
    }
    stop(node, Stop::Terminate);
    println!(
        "restart by SIGKILL to the first covering plan, less its planning time, median of \
         {ROUNDS}: {:.3} s (max {:.3} s)",
        median(beyond_planning_s.clone()),
        beyond_planning_s.iter().copied().fold(0.0, f64::max)
    );
}

/// A peer node `/test/<name>` that reads `/diagnostics`.
fn diagnostics_peer(name: &str) -> (Peer, ros2_client::Subscription<DiagnosticArray>) {
    let mut peer = Peer::new(name, "/uav");
    let diagnostics = peer.subscribe_diagnostics();
    (peer, diagnostics)
}

/// The newest value of each of `keys` on the node's `/diagnostics`, once every key has one.
fn diagnostic_values(
    diagnostics: &ros2_client::Subscription<DiagnosticArray>,
    keys: &[&str],
) -> Vec<String> {
    let status = support::diagnostics_where(diagnostics, |_, values| {
        keys.iter().all(|key| values.contains_key(*key))
    });
    (keys.iter())
        .map(|key| {
            let kv = status.values.iter().find(|kv| kv.key == *key);
            kv.expect("the status has every key").value.clone()
        })
        .collect()
}

/// Streams `count` UAV states that only move (no cluster collected) at 100 Hz to a node
/// started with `extra`, then stops it cleanly; the states it accepted, the world state writes
/// it made meanwhile, and the state file it left.
fn stream_states_and_stop(log_dir: &Path, count: u32, extra: &[&str]) -> (u64, u64, WorldState) {
    let node = start_node(log_dir, "/uav", extra);
    let (mut peer, diagnostics) = diagnostics_peer("state_stream");
    let states_topic = topics::UAV_STATE.create(&peer.node, "/uav").unwrap();
    let states = (peer.node)
        .create_publisher::<UavState>(&states_topic, None)
        .unwrap();
    // The node is up once it says something on /diagnostics; then it hears the stream.
    diagnostic_values(&diagnostics, &["world_state"]);
    std::thread::sleep(Duration::from_millis(500));
    for i in 0..count {
        let state = UavState {
            header: Header {
                stamp: Time::now(),
                frame_id: "map".to_owned(),
            },
            position: Point {
                x: f64::from(i),
                y: 0.0,
                z: 0.0,
            },
            collected_cluster_ids: Vec::new(),
            packets_on_board: 0,
            age_on_board_s: 0.0,
            oldest_age_on_board_s: 0.0,
            energy_remaining_j: f64::NAN,
        };
        states.publish(state).unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    // Diagnostics come once a second: the first full set after the stream has its counts.
    std::iter::from_fn(|| diagnostics.take().ok().flatten()).for_each(drop);
    std::thread::sleep(Duration::from_millis(1100));
    let values = diagnostic_values(&diagnostics, &["uav_states_accepted", "world_state"]);
    stop(node, Stop::Terminate);
    let accepted = values[0].parse().unwrap();
    let writes = values[1].trim_end_matches(" writes").parse().unwrap();
    (
        accepted,
        writes,
        WorldState::read(&state_file(log_dir)).unwrap().unwrap(),
    )
}

#[test]
fn a_state_stream_is_written_once_a_period_and_its_newest_state_at_a_clean_stop() {
    if !support::in_loopback_namespace() {
        return;
    }
    let count = 200;
    let log_dir = tempfile::tempdir().unwrap();
    let (accepted, writes, written) = stream_states_and_stop(log_dir.path(), count, &[]);
    assert!(
        accepted >= u64::from(count) / 2,
        "accepted {accepted} of {count}"
    );
    // About 3 s: the plans before and after the first state, then one write a second.
    assert!(writes <= 8, "{writes} writes for {accepted} states");
    let newest = written.uavs[0].mission.latest.as_ref().unwrap();
    assert_eq!(
        newest.state.x,
        f64::from(count - 1),
        "a clean stop writes the newest state"
    );

    let every = tempfile::tempdir().unwrap();
    let (accepted, writes, _) =
        stream_states_and_stop(every.path(), count, &["state_position_period_s:=0.0"]);
    assert!(
        writes >= accepted / 2,
        "period 0: every turn writes ({writes} writes for {accepted} states)"
    );
}
