//! The node with `px4_bridge: offboard` flying simulated PX4s over DDS (`simulate-px4`: PX4
//! v1.18's topics, message versions and QoS), each case in a loopback-only network namespace.

mod support;

use std::path::PathBuf;
use std::process::{Child, Command};
use std::time::Duration;

use support::node::{NodeProcess, BIN};
use support::peer::Peer;
use support::recording;
use uav_aoi_planner::interfaces::messages::DiagnosticStatus;
const RADIUS_M: f64 = 2.0;
const HEIGHT_M: f64 = 10.0;

/// Two heads near the base: (x, y, hover time = n x tau).
const HEADS: [(f64, f64, f64); 2] = [(40.0, 30.0, 1.0), (-30.0, 50.0, 0.5)];
const INSTANCE: &str = r#"{"start": {"x": 0, "y": 0}, "clusters": [
    {"id": 0, "x": 40, "y": 30, "node_count": 10},
    {"id": 1, "x": -30, "y": 50, "node_count": 5}]}"#;

struct Case {
    folder: tempfile::TempDir,
}

impl Case {
    fn new() -> Self {
        let case = Self {
            folder: tempfile::tempdir().unwrap(),
        };
        std::fs::write(case.path("instance.json"), INSTANCE).unwrap();
        case
    }

    fn path(&self, name: &str) -> PathBuf {
        self.folder.path().join(name)
    }

    /// The node, flying PX4s in offboard mode, with `extra` parameters.
    fn node(&self, extra: &[&str]) -> NodeProcess {
        let height = format!("height_m:={HEIGHT_M}");
        let params = ["px4_bridge:=offboard", &height, "strategy:=exact"];
        let params: Vec<&str> = params.iter().chain(extra).copied().collect();
        NodeProcess::start("/uav", &self.path("logs"), &params)
    }

    /// A simulated PX4 with `extra` arguments, writing its report to `<name>.json`.
    fn px4(&self, name: &str, extra: &[&str]) -> Child {
        Command::new(BIN)
            .args(["simulate-px4", "--timeout-s", "90", "--out"])
            .arg(self.path(&format!("{name}.json")))
            .args(extra)
            .spawn()
            .unwrap()
    }

    /// Reports the heads to the node (`timeout_s`: how long to wait for its plan).
    fn report_heads(&self, timeout_s: &str) -> std::process::Output {
        Command::new(BIN)
            .args(["simulate-heads", "--timeout-s", timeout_s, "--instance"])
            .arg(self.path("instance.json"))
            .output()
            .unwrap()
    }

    fn flight(&self, name: &str) -> Flight {
        let text = std::fs::read_to_string(self.path(&format!("{name}.json"))).unwrap();
        let report: serde_json::Value = serde_json::from_str(&text).unwrap();
        let commands = (report["commands"].as_array().unwrap().iter())
            .map(|c| c.as_u64().unwrap() as u32)
            .collect();
        let track = (report["track"].as_array().unwrap().iter())
            .map(|sample| {
                let ned = [0, 1, 2].map(|i| sample[1][i].as_f64().unwrap());
                let nav_state = sample[2].as_u64().unwrap() as u8;
                (
                    sample[0].as_f64().unwrap(),
                    ned,
                    nav_state,
                    sample[3].as_bool().unwrap(),
                )
            })
            .collect();
        let end = &report["final_position"];
        Flight {
            commands,
            track,
            end: [end[0].as_f64().unwrap(), end[1].as_f64().unwrap()],
        }
    }

    /// The recording's MCAP file, replayed: `(plans, session turns, PX4 orders)` checked.
    fn replay(&self) -> [u64; 3] {
        let mcap = recording::only_file(&self.path("logs"));
        let replay = Command::new(BIN).arg("replay").arg(&mcap).output().unwrap();
        let said = String::from_utf8_lossy(&replay.stdout);
        assert!(
            replay.status.success() && said.contains(", 0 differ"),
            "{replay:?}"
        );
        let counts: Vec<u64> = (said.split(": ").nth(1).unwrap().split(' '))
            .filter_map(|word| word.parse().ok())
            .collect();
        [counts[0], counts[1], counts[2]]
    }
}

/// What a simulated PX4 flew.
struct Flight {
    commands: Vec<u32>,
    /// Every 100 ms: time (s), NED (m), nav_state, armed.
    track: Vec<(f64, [f64; 3], u8, bool)>,
    end: [f64; 2],
}

impl Flight {
    /// How long it stayed within `RADIUS_M` of the hover point at planner `(x, y)` (east,
    /// north), H up.
    fn hovered_s(&self, x: f64, y: f64) -> f64 {
        (self.track.windows(2))
            .filter(|pair| {
                let [north, east, down] = pair[1].1;
                (east - x).hypot(north - y).hypot(-down - HEIGHT_M) <= RADIUS_M
            })
            .map(|pair| pair[1].0 - pair[0].0)
            .sum()
    }

    fn landed_at_base(&self) -> bool {
        self.end[0].hypot(self.end[1]) <= RADIUS_M
    }
}

const MODE: u32 = 176;
const ARM: u32 = 400;
const LAND: u32 = 21;

#[test]
fn the_node_flies_a_simulated_px4_through_the_whole_mission_after_a_refused_arm_and_replays_it() {
    if !support::in_loopback_namespace() {
        return;
    }
    let case = Case::new();
    let node = case.node(&["state_enabled:=false"]);
    let px4 = case.px4("px4", &["--arm-refusals", "1"]);
    std::thread::sleep(Duration::from_secs(1));
    let heads = case.report_heads("30");
    assert!(heads.status.success(), "{heads:?}");
    let flown = px4.wait_with_output().unwrap();
    node.terminate();
    assert!(
        flown.status.success(),
        "the simulated PX4 flew and landed: {flown:?}"
    );

    let flight = case.flight("px4");
    // Offboard; arm refused, and asked again after the back-off; land.
    assert_eq!(flight.commands, [MODE, ARM, ARM, LAND]);
    for (x, y, hover_s) in HEADS {
        let within_s = flight.hovered_s(x, y);
        assert!(
            within_s >= hover_s,
            "({x}, {y}): {within_s} s within {RADIUS_M} m"
        );
    }
    assert!(flight.landed_at_base(), "landed at {:?}", flight.end);

    // The recording replays: every plan, every decision, every setpoint and command.
    let [plans, turns, orders] = case.replay();
    assert!(plans >= 3, "a plan at start, one per collection: {plans}");
    assert!(turns > 0);
    assert!(orders > 100, "every setpoint sent again: {orders}");
}

#[test]
fn a_node_restarted_mid_flight_resumes_the_mission_from_its_state_and_the_vehicle_s_position() {
    if !support::in_loopback_namespace() {
        return;
    }
    let case = Case::new();
    let first = case.node(&[]);
    let px4 = case.px4("px4", &[]);
    std::thread::sleep(Duration::from_secs(1));
    assert!(case.report_heads("30").status.success());
    // In the air, on its way; then the node dies.
    std::thread::sleep(Duration::from_secs(7));
    first.kill();
    // PX4 holds (its offboard loss failsafe) until the node is back.
    std::thread::sleep(Duration::from_secs(3));
    let second = case.node(&[]);
    let flown = px4.wait_with_output().unwrap();
    second.terminate();
    assert!(flown.status.success(), "{flown:?}");

    let flight = case.flight("px4");
    let held = (flight.track.iter())
        .any(|&(_, ned, nav_state, armed)| nav_state == 4 && armed && -ned[2] > HEIGHT_M / 2.0);
    assert!(held, "PX4 held in the air while the node was down");
    // Offboard and arm, then offboard again from the restarted node (armed already), land.
    assert_eq!(flight.commands, [MODE, ARM, MODE, LAND]);
    for (x, y, hover_s) in HEADS {
        let within_s = flight.hovered_s(x, y);
        assert!(within_s >= hover_s, "({x}, {y}): {within_s} s");
    }
    assert!(flight.landed_at_base(), "landed at {:?}", flight.end);
}

#[test]
fn two_vehicles_of_a_fleet_each_fly_their_own_share() {
    if !support::in_loopback_namespace() {
        return;
    }
    let case = Case::new();
    let node = case.node(&["fleet:=[uav_1, uav_2]", "state_enabled:=false"]);
    let one = case.px4("uav_1", &["--namespace", "uav_1"]);
    let two = case.px4("uav_2", &["--namespace", "uav_2"]);
    std::thread::sleep(Duration::from_secs(1));
    // A fleet node answers on each UAV's own plan topic: the heads are reported, not waited on.
    let _no_plan_on_the_node_s_own_topic = case.report_heads("4");
    let (one, two) = (
        one.wait_with_output().unwrap(),
        two.wait_with_output().unwrap(),
    );
    node.terminate();
    assert!(
        one.status.success() && two.status.success(),
        "{one:?} {two:?}"
    );
    let flights = [case.flight("uav_1"), case.flight("uav_2")];
    for flight in &flights {
        // Its own commands only: no cross-talk between the namespaces.
        assert_eq!(flight.commands, [MODE, ARM, LAND]);
        assert!(flight.landed_at_base());
    }
    for (x, y, hover_s) in HEADS {
        let by: Vec<f64> = flights.iter().map(|f| f.hovered_s(x, y)).collect();
        let flew = by.iter().filter(|&&s| s >= hover_s).count();
        assert_eq!(flew, 1, "({x}, {y}) hovered by exactly one vehicle: {by:?}");
    }
}

#[test]
fn a_px4_on_older_message_versions_is_named_on_diagnostics() {
    if !support::in_loopback_namespace() {
        return;
    }
    let case = Case::new();
    let node = case.node(&["state_enabled:=false"]);
    let mut px4 = case.px4("px4", &["--unversioned"]);
    let mut peer = Peer::new("diagnostics", "/uav");
    let diagnostics = peer.subscribe_diagnostics();
    let status = support::diagnostics_where(&diagnostics, |status, _| {
        status.name.contains("px4") && status.level == DiagnosticStatus::ERROR
    });
    px4.kill().unwrap();
    px4.wait().unwrap();
    node.terminate();
    assert!(
        status.message.contains(
            "PX4 publishes /fmu/out/vehicle_status but the bridge reads /fmu/out/vehicle_status_v4"
        ),
        "{status:?}"
    );
    assert!(
        status.message.contains(
            "/fmu/out/vehicle_local_position but the bridge reads \
             /fmu/out/vehicle_local_position_v1"
        ),
        "{status:?}"
    );
    // Only vehicle_land_detected (unversioned in both) is heard: no position, no flight.
    let value = |key: &str| {
        (status.values.iter())
            .find(|kv| kv.key == key)
            .unwrap()
            .value
            .clone()
    };
    assert_eq!(value("phase"), "idle");
}
