use super::*;

#[test]
fn generator_is_reproducible_and_in_range() {
    let distribution = InstanceDistribution::default();
    let a = distribution.generate(20, 7);
    assert_eq!(a, distribution.generate(20, 7));
    assert_ne!(a, distribution.generate(20, 8));
    assert_eq!(a.clusters.len(), 20);
    for cluster in &a.clusters {
        assert!((0.0..=3000.0).contains(&cluster.x) && (0.0..=3000.0).contains(&cluster.y));
        assert!(PAPER_NODE_COUNTS.contains(&cluster.node_count));
    }
    a.validate().unwrap();
}

#[test]
fn generator_output_is_pinned() {
    // Guards the "same seed, same file on every machine" promise against dependency drift.
    let instance = InstanceDistribution::default().generate(2, 42);
    assert_eq!(
        serde_json::to_string(&instance.clusters).unwrap(),
        r#"[{"id":0,"x":550.8310609136146,"y":883.077865450744,"node_count":20},{"id":1,"x":362.0761440865162,"y":822.1016703941845,"node_count":20}]"#
    );
}

#[test]
fn round_trips_through_json() {
    let instance = InstanceDistribution::default().generate(5, 1);
    assert_eq!(
        Instance::from_json_str(&instance.to_json_pretty()).unwrap(),
        instance
    );
}

fn error_of(text: &str) -> String {
    Instance::from_json_str(text).unwrap_err().to_string()
}

#[test]
fn bad_inputs_name_the_problem() {
    let start = r#""start": {"x": 0.0, "y": 0.0}"#;
    let cases = [
        ("not json".to_owned(), "expected"),
        (format!("{{{start}}}"), "missing field `clusters`"),
        (
            format!(
                r#"{{{start}, "clusters": [{{"id": 1, "x": "far", "y": 0, "node_count": 5}}]}}"#
            ),
            "clusters[0].x: invalid type: string \"far\"",
        ),
        (
            format!(r#"{{{start}, "clusters": [{{"id": 1, "x": 0, "y": 0, "node_count": -5}}]}}"#),
            "clusters[0].node_count: invalid value: integer `-5`",
        ),
        (
            format!(
                r#"{{{start}, "clusters": [{{"id": 1, "x": 0, "y": 0, "node_count": 5}}, {{"id": 1, "x": 9, "y": 0, "node_count": 5}}]}}"#
            ),
            "clusters[1].id = 1: duplicate cluster id",
        ),
        (
            format!(r#"{{{start}, "clusters": [{{"id": 1, "x": 0, "y": 0, "node_count": 0}}]}}"#),
            "clusters[0].node_count = 0",
        ),
        (
            format!(r#"{{{start}, "clusters": [{{"id": 1, "x": 0, "y": 0, "nodes": 5}}]}}"#),
            "unknown field `nodes`",
        ),
    ];
    for (text, expected) in cases {
        let message = error_of(&text);
        assert!(message.contains(expected), "{text}\n -> {message}");
    }
}

#[test]
fn uav_state_defaults_and_bad_values() {
    let base = r#""start": {"x": 0, "y": 0}, "clusters": []"#;
    let parsed =
        Instance::from_json_str(&format!(r#"{{{base}, "uav": {{"x": 5, "y": 6}}}}"#)).unwrap();
    assert_eq!(
        parsed.uav,
        Some(UavState {
            x: 5.0,
            y: 6.0,
            ..UavState::default()
        })
    );
    let cases = [
        (
            r#"{"x": 0, "y": 0, "packets_on_board": -1}"#,
            "uav.packets_on_board: invalid value",
        ),
        (
            r#"{"x": 0, "y": 0, "packets_on_board": 2, "age_on_board_s": -1}"#,
            "uav.age_on_board_s = -1",
        ),
        (
            r#"{"x": 0, "y": 0, "age_on_board_s": 5}"#,
            "while packets_on_board is 0",
        ),
        (
            r#"{"x": 0, "y": 0, "packets_on_board": 2, "age_on_board_s": 5, "oldest_age_on_board_s": 6}"#,
            "must not exceed age_on_board_s",
        ),
        (r#"{"x": 1e999, "y": 0}"#, "uav.x"),
        (r#"{"y": 0}"#, "missing field `x`"),
        (
            r#"{"x": 0, "y": 0, "packets": 3}"#,
            "unknown field `packets`",
        ),
    ];
    for (uav, expected) in cases {
        let message = error_of(&format!(r#"{{{base}, "uav": {uav}}}"#));
        assert!(message.contains(expected), "{uav}\n -> {message}");
    }
    let far =
        Instance::from_json_str(&format!(r#"{{{base}, "uav": {{"x": 2e6, "y": 0}}}}"#)).unwrap();
    let message = far.validate_extent(1e6).unwrap_err().to_string();
    assert!(message.contains("uav.x = 2000000"), "{message}");
}

#[test]
fn mid_mission_generator_is_reproducible_and_keeps_the_instance() {
    let distribution = InstanceDistribution::default();
    let state = distribution.generate_mid_mission(12, 300, 5);
    assert_eq!(state, distribution.generate_mid_mission(12, 300, 5));
    assert_eq!(state.clusters, distribution.generate(12, 5).clusters);
    let uav = state.uav.unwrap();
    assert!(uav.packets_on_board <= 300);
    state.validate().unwrap();
}

#[test]
fn non_finite_coordinate_is_rejected() {
    // JSON has no NaN literal; overflowing numbers are the way a non-finite value arrives.
    let text = r#"{"start": {"x": 0.0, "y": 0.0}, "clusters": [{"id": 3, "x": 1e999, "y": 0, "node_count": 5}]}"#;
    let message = error_of(text);
    assert!(message.contains("clusters[0].x"), "{message}");
}
