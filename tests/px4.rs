//! The node with `px4_bridge: offboard` flying the simulated PX4 over DDS (`simulate-px4`:
//! PX4 v1.18's topics, message versions and QoS), in a loopback-only network namespace.

mod support;

use std::process::{Command, Stdio};
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_uav-aoi-planner");

#[test]
fn the_node_flies_a_simulated_px4_through_the_whole_mission_and_replays_it() {
    if !support::in_loopback_namespace(
        "the_node_flies_a_simulated_px4_through_the_whole_mission_and_replays_it",
    ) {
        return;
    }
    let folder = tempfile::tempdir().unwrap();
    let instance = folder.path().join("instance.json");
    std::fs::write(
        &instance,
        r#"{"start": {"x": 0, "y": 0}, "clusters": [
            {"id": 0, "x": 40, "y": 30, "node_count": 10},
            {"id": 1, "x": -30, "y": 50, "node_count": 5}]}"#,
    )
    .unwrap();
    let logs = folder.path().join("logs");
    let mut node = Command::new(BIN)
        .args([
            "node",
            "--ros-args",
            "-p",
            "px4_bridge:=offboard",
            "-p",
            "height_m:=10.0",
        ])
        .args(["-p", "strategy:=exact", "-p", "state_enabled:=false", "-p"])
        .arg(format!("log_dir:={}", logs.display()))
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let report_path = folder.path().join("px4.json");
    let px4 = Command::new(BIN)
        .args(["simulate-px4", "--timeout-s", "90", "--out"])
        .arg(&report_path)
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(1));
    let heads = Command::new(BIN)
        .args(["simulate-heads", "--timeout-s", "30", "--instance"])
        .arg(&instance)
        .output()
        .unwrap();
    assert!(heads.status.success(), "{heads:?}");
    let flown = px4.wait_with_output().unwrap();
    // SIGTERM: the node finishes its recording.
    let term = Command::new("kill")
        .args(["-TERM", &node.id().to_string()])
        .status();
    assert!(term.unwrap().success());
    assert!(node.wait().unwrap().success(), "the node stopped cleanly");
    assert!(
        flown.status.success(),
        "the simulated PX4 flew and landed: {flown:?}"
    );

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report_path).unwrap()).unwrap();
    // Offboard, arm, land: nothing refused, nothing sent twice.
    assert_eq!(report["commands"], serde_json::json!([176, 400, 21]));
    let track: Vec<(f64, [f64; 3])> = (report["track"].as_array().unwrap().iter())
        .map(|sample| {
            let ned = &sample[1];
            let ned = [0, 1, 2].map(|i| ned[i].as_f64().unwrap());
            (sample[0].as_f64().unwrap(), ned)
        })
        .collect();
    // Each head hovered at (east, north) = its x, y, 10 m up, for at least its hover time
    // (n x tau = 1.0 s and 0.5 s).
    for (x, y, hover_s) in [(40.0, 30.0, 1.0), (-30.0, 50.0, 0.5)] {
        let within_s = (track.windows(2))
            .filter(|pair| {
                let [north, east, down] = pair[1].1;
                let off: f64 = (east - x).hypot(north - y).hypot(-down - 10.0);
                off <= 2.0
            })
            .map(|pair| pair[1].0 - pair[0].0)
            .sum::<f64>();
        assert!(within_s >= hover_s, "({x}, {y}): {within_s} s within 2 m");
    }
    let end = report["final_position"].as_array().unwrap();
    let off_base = end[0].as_f64().unwrap().hypot(end[1].as_f64().unwrap());
    assert!(off_base <= 2.0, "landed {off_base} m from the base");

    // The recording replays: every plan and every decision, from the states the bridge made.
    let recording = std::fs::read_dir(&logs)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let mcap = std::fs::read_dir(&recording)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .find(|path| path.extension().is_some_and(|e| e == "mcap"))
        .unwrap();
    let replay = Command::new(BIN).arg("replay").arg(&mcap).output().unwrap();
    let said = String::from_utf8_lossy(&replay.stdout);
    assert!(
        replay.status.success() && said.contains(", 0 differ"),
        "{replay:?}"
    );
    let plans: u32 = said
        .split(": ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(plans >= 3, "a plan at start, one per collection: {said}");
}
