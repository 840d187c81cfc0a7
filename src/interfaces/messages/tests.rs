use std::collections::BTreeMap;

use serde_reflection::{ContainerFormat, Format, Named, Samples, Tracer, TracerConfig};

use super::*;
use crate::interfaces::schemas;
use crate::params::PlannerParams;

/// A `.msg` file: fields as (name, type) in order, constants as (name, type, value).
struct MsgFile {
    fields: Vec<(String, String)>,
    constants: Vec<(String, String, String)>,
}

fn parse_msg(text: &str) -> MsgFile {
    let mut fields = Vec::new();
    let mut constants = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap().trim();
        if line.is_empty() {
            continue;
        }
        let (field_type, rest) = line.split_once(' ').unwrap();
        match rest.split_once('=') {
            Some((name, value)) => constants.push((
                name.trim().to_owned(),
                field_type.to_owned(),
                value.trim().to_owned(),
            )),
            None => fields.push((rest.trim().to_owned(), field_type.to_owned())),
        }
    }
    MsgFile { fields, constants }
}

/// The `.msg` spelling of a traced serde format, with package-qualified type names.
fn msg_type(format: &Format) -> String {
    match format {
        Format::Bool => "bool".into(),
        Format::U8 => "uint8".into(),
        Format::U32 => "uint32".into(),
        Format::U64 => "uint64".into(),
        Format::I32 => "int32".into(),
        Format::F32 => "float32".into(),
        Format::F64 => "float64".into(),
        Format::Str => "string".into(),
        Format::Seq(inner) => format!("{}[]", msg_type(inner)),
        Format::TypeName(name) => definition_of(name).0.to_owned(),
        other => panic!("no .msg type for {other:?}"),
    }
}

/// Each Rust message type and the ROS definition it must match.
const DEFINITIONS: [(&str, (&str, &str)); 28] = [
    ("Time", schemas::TIME),
    ("Duration", schemas::DURATION),
    ("Header", schemas::HEADER),
    ("Point", schemas::POINT),
    ("Quaternion", schemas::QUATERNION),
    ("Pose", schemas::POSE),
    ("PoseStamped", schemas::POSE_STAMPED),
    ("Path", schemas::PATH),
    ("Vector3", schemas::VECTOR3),
    ("ColorRgba", schemas::COLOR_RGBA),
    ("CompressedImage", schemas::COMPRESSED_IMAGE),
    ("UvCoordinate", schemas::UV_COORDINATE),
    ("MeshFile", schemas::MESH_FILE),
    ("Marker", schemas::MARKER),
    ("MarkerArray", schemas::MARKER_ARRAY),
    ("HumbleMarker", schemas::HUMBLE_MARKER),
    ("HumbleMarkerArray", schemas::HUMBLE_MARKER_ARRAY),
    ("ClusterReport", schemas::CLUSTER_REPORT),
    ("UavState", schemas::UAV_STATE),
    ("Waypoint", schemas::WAYPOINT),
    ("Plan", schemas::PLAN),
    ("UavAssignment", schemas::UAV_ASSIGNMENT),
    ("FleetPlan", schemas::FLEET_PLAN),
    ("KeyValue", schemas::KEY_VALUE),
    ("DiagnosticStatus", schemas::DIAGNOSTIC_STATUS),
    ("DiagnosticArray", schemas::DIAGNOSTIC_ARRAY),
    ("BatteryState", schemas::BATTERY_STATE),
    ("SessionTurn", schemas::SESSION_TURN),
];

/// The ROS type and definition of a Rust message type.
fn definition_of(rust_name: &str) -> (&'static str, &'static str) {
    DEFINITIONS
        .iter()
        .find(|(rust, _)| *rust == rust_name)
        .map(|(_, definition)| *definition)
        .unwrap_or_else(|| panic!("no ROS type for {rust_name}"))
}

#[test]
fn a_uav_state_of_the_first_layout_decodes_with_its_energy_unknown() {
    let first = UavStateFirstLayout {
        header: Header {
            stamp: Time {
                sec: 12,
                nanosec: 5,
            },
            frame_id: "map".into(),
        },
        position: Point {
            x: 1.5,
            y: -2.0,
            z: 0.0,
        },
        collected_cluster_ids: vec![3, 9],
        packets_on_board: 40,
        age_on_board_s: 100.0,
        oldest_age_on_board_s: 7.5,
    };
    let decoded: UavState =
        crate::interfaces::cdr::decode(&crate::interfaces::cdr::encode(&first).unwrap()).unwrap();
    assert_eq!(decoded.header, first.header);
    assert_eq!(decoded.position, first.position);
    assert_eq!(decoded.collected_cluster_ids, [3, 9]);
    assert_eq!(
        (decoded.packets_on_board, decoded.age_on_board_s),
        (40, 100.0)
    );
    assert_eq!(decoded.oldest_age_on_board_s, 7.5);
    assert!(decoded.energy_remaining_j.is_nan(), "unknown");

    let now = UavState {
        energy_remaining_j: 5.0e4,
        ..decoded.clone()
    };
    let bytes = crate::interfaces::cdr::encode(&now).unwrap();
    let again: UavState = crate::interfaces::cdr::decode(&bytes).unwrap();
    assert_eq!(again, now, "today's layout round-trips");
    // Cut inside a field of the first layout: still an error, not a guess.
    let cut = &bytes[..bytes.len() - 12];
    assert!(crate::interfaces::cdr::decode::<UavState>(cut).is_err());
}

fn traced() -> BTreeMap<String, ContainerFormat> {
    let mut tracer = Tracer::new(TracerConfig::default());
    let samples = Samples::new();
    tracer.trace_type::<ClusterReport>(&samples).unwrap();
    tracer.trace_type::<UavState>(&samples).unwrap();
    tracer.trace_type::<Plan>(&samples).unwrap();
    tracer.trace_type::<FleetPlan>(&samples).unwrap();
    tracer.trace_type::<Path>(&samples).unwrap();
    tracer.trace_type::<MarkerArray>(&samples).unwrap();
    tracer.trace_type::<HumbleMarkerArray>(&samples).unwrap();
    tracer.trace_type::<DiagnosticArray>(&samples).unwrap();
    tracer.trace_type::<BatteryState>(&samples).unwrap();
    tracer.trace_type::<SessionTurn>(&samples).unwrap();
    tracer.registry().unwrap()
}

fn fields_of(registry: &BTreeMap<String, ContainerFormat>, name: &str) -> Vec<(String, String)> {
    match &registry[name] {
        ContainerFormat::Struct(fields) => fields
            .iter()
            .map(|Named { name, value }| (name.clone(), msg_type(value)))
            .collect(),
        other => panic!("{name} is not a struct: {other:?}"),
    }
}

/// The fields of a definition in package `package`, with relative type names qualified.
fn qualified_fields(definition: &str, package: &str) -> Vec<(String, String)> {
    const PRIMITIVES: [&str; 8] = [
        "bool", "uint8", "uint32", "uint64", "int32", "float32", "float64", "string",
    ];
    parse_msg(definition)
        .fields
        .into_iter()
        .map(|(name, field_type)| {
            let base = field_type.trim_end_matches("[]");
            let qualified = if PRIMITIVES.contains(&base) || base.contains('/') {
                field_type
            } else {
                format!("{package}/{field_type}")
            };
            (name, qualified)
        })
        .collect()
}

#[test]
fn rust_types_match_their_definitions() {
    let registry = traced();
    for rust_name in registry.keys() {
        let (ros, definition) = definition_of(rust_name);
        let package = ros.split('/').next().unwrap();
        assert_eq!(
            fields_of(&registry, rust_name),
            qualified_fields(definition, package),
            "{ros}"
        );
    }
}

#[test]
fn own_types_match_the_msg_files() {
    let registry = traced();
    let msg_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("msg");
    let constants_in_rust: BTreeMap<&str, u8> = [
        ("ACTION_UPSERT", ClusterReport::ACTION_UPSERT),
        ("ACTION_REMOVE", ClusterReport::ACTION_REMOVE),
        ("STATUS_OK", Plan::STATUS_OK),
        ("STATUS_NO_CLUSTERS", Plan::STATUS_NO_CLUSTERS),
        ("STATUS_INFEASIBLE", Plan::STATUS_INFEASIBLE),
        ("STATUS_FAILED", Plan::STATUS_FAILED),
        ("STATUS_PARTIAL", Plan::STATUS_PARTIAL),
    ]
    .into_iter()
    .collect();
    let own = [
        "ClusterReport",
        "UavState",
        "Waypoint",
        "Plan",
        "UavAssignment",
        "FleetPlan",
        "SessionTurn",
    ];
    for name in own {
        let text = std::fs::read_to_string(msg_dir.join(format!("{name}.msg"))).unwrap();
        assert_eq!(
            fields_of(&registry, name),
            qualified_fields(&text, "uav_aoi_planner"),
            "{name}.msg"
        );
        let MsgFile { constants, .. } = parse_msg(&text);
        for (constant, constant_type, value) in constants {
            assert_eq!(constant_type, "uint8");
            assert_eq!(
                constants_in_rust[constant.as_str()].to_string(),
                value,
                "{constant}"
            );
        }
    }
}

#[test]
fn durations_round_to_the_nanosecond() {
    let d = Duration::from_secs_f64(12.345_678_901_2);
    assert_eq!((d.sec, d.nanosec), (12, 345_678_901));
    assert_eq!(
        Duration::from_secs_f64(0.999_999_999_9),
        Duration { sec: 1, nanosec: 0 }
    );
    assert_eq!(Duration::from_secs_f64(-3.0), Duration::default());
    assert!((Duration::from_secs_f64(7.25).as_secs_f64() - 7.25).abs() < 1e-12);
}

/// A plan message passes the planner's own check, before take-off and in flight, under a
/// budget too; a message whose hover is a microsecond off, whose departure is not the UAV's,
/// or whose status code is unknown does not.
#[test]
fn a_plan_message_is_checked_as_its_plan() {
    use crate::instance::{InstanceDistribution, UavState};
    use crate::plan::Planner;
    use crate::progress::Progress;
    let params = crate::Params {
        planner: PlannerParams {
            strategy: crate::Strategy::LocalSearch,
            ..(crate::Params::default()).planner
        },
        ..crate::Params::default()
    };
    let planner = Planner::new(params.clone()).unwrap();
    let distribution = InstanceDistribution::default();
    // A budget that leaves clusters out: a partial plan, with skipped clusters and a margin.
    let mut budgeted = distribution.generate_mid_mission(12, 200, 4);
    let free = planner
        .plan(&budgeted, &Progress::hidden())
        .unwrap()
        .into_single()
        .unwrap();
    let uav = budgeted.uav.unwrap_or(UavState::empty_at(budgeted.start));
    budgeted.uav = Some(UavState {
        energy_budget_j: Some(0.6 * free.energy),
        ..uav
    });
    let state = StateRef {
        seq: 7,
        stamp: Time::default(),
    };
    let cases = [
        (distribution.generate(9, 3), None),
        (distribution.generate_mid_mission(9, 200, 3), Some(state)),
        (budgeted, Some(state)),
    ];
    for (instance, state) in cases {
        let plan = planner
            .plan(&instance, &Progress::hidden())
            .unwrap()
            .into_single()
            .unwrap();
        let budgeted = instance.uav.is_some_and(|u| u.energy_budget_j.is_some());
        assert!(!plan.waypoints.is_empty(), "{plan:?}");
        assert_eq!(budgeted, !plan.skipped_cluster_ids.is_empty(), "{plan:?}");
        let message = Plan::from_plan(&plan, Header::default(), 1, state, false);
        message.check_against(&instance, &params).unwrap();

        let mut late = message.clone();
        let hover_s = late.waypoints[0].hover_duration.as_secs_f64();
        late.waypoints[0].hover_duration = Duration::from_secs_f64(hover_s + 1e-6);
        let err = late.check_against(&instance, &params).unwrap_err();
        assert!(err.to_string().contains("waypoint 0"), "{err}");

        let mut elsewhere = message.clone();
        elsewhere.uav_state_seq = if state.is_some() { 0 } else { 1 };
        assert!(elsewhere.check_against(&instance, &params).is_err());

        let unknown = Plan {
            status: 9,
            ..message
        };
        let err = unknown.check_against(&instance, &params).unwrap_err();
        assert_eq!(err, crate::plan::Discrepancy::UnknownStatus { code: 9 });
    }
}
