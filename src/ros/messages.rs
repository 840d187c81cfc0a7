//! The ROS 2 message types of the node, field for field as in `msg/*.msg` and the standard
//! packages they use. Serde serialises them in declaration order, which is CDR's field order;
//! `tests` checks that order and every field type against the `.msg` files, so they cannot drift.

use serde::{Deserialize, Serialize};

use crate::plan::{Plan as PlanJson, PlanStatus};

/// `builtin_interfaces/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// The wall-clock time now.
    pub fn now() -> Self {
        let since_epoch = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Self {
            sec: i32::try_from(since_epoch.as_secs()).unwrap_or(i32::MAX),
            nanosec: since_epoch.subsec_nanos(),
        }
    }
}

/// `builtin_interfaces/Duration`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nanosec: u32,
}

impl Duration {
    /// The nearest representable duration to `seconds` (clamped to 0..i32::MAX s).
    pub fn from_secs_f64(seconds: f64) -> Self {
        let total_ns = (seconds.max(0.0) * 1e9).round().min(i32::MAX as f64 * 1e9);
        let sec = (total_ns / 1e9).floor();
        Self {
            sec: sec as i32,
            nanosec: (total_ns - sec * 1e9) as u32,
        }
    }

    pub fn as_secs_f64(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// `geometry_msgs/Point`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `uav_aoi_planner/msg/ClusterReport`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ClusterReport {
    pub header: Header,
    pub cluster_id: u32,
    pub position: Point,
    pub node_count: u32,
    pub action: u8,
}

impl ClusterReport {
    pub const ACTION_UPSERT: u8 = 0;
    pub const ACTION_REMOVE: u8 = 1;
}

/// `uav_aoi_planner/msg/Waypoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Waypoint {
    pub cluster_id: u32,
    pub position: Point,
    pub hover_duration: Duration,
    pub time_from_start: Duration,
    pub node_count: u32,
}

/// `uav_aoi_planner/msg/Plan`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub header: Header,
    pub plan_seq: u32,
    pub status: u8,
    pub strategy: String,
    pub start: Point,
    pub waypoints: Vec<Waypoint>,
    pub total_aoi: f64,
    pub oldest_aoi: f64,
    pub mission_time: f64,
    pub energy: f64,
    pub planning_time: Duration,
}

impl Plan {
    pub const STATUS_OK: u8 = 0;
    pub const STATUS_NO_CLUSTERS: u8 = 1;
    pub const STATUS_INFEASIBLE: u8 = 2;

    /// The message for a plan of the planning core.
    pub fn from_plan(plan: &PlanJson, header: Header, plan_seq: u32) -> Self {
        Self {
            header,
            plan_seq,
            status: match plan.status {
                PlanStatus::Ok => Self::STATUS_OK,
                PlanStatus::NoClusters => Self::STATUS_NO_CLUSTERS,
                PlanStatus::Infeasible => Self::STATUS_INFEASIBLE,
            },
            strategy: plan.strategy.clone(),
            start: Point {
                x: plan.start.x,
                y: plan.start.y,
                z: plan.start.z,
            },
            waypoints: plan
                .waypoints
                .iter()
                .map(|w| Waypoint {
                    cluster_id: w.cluster_id,
                    position: Point {
                        x: w.x,
                        y: w.y,
                        z: w.z,
                    },
                    hover_duration: Duration::from_secs_f64(w.hover_duration),
                    time_from_start: Duration::from_secs_f64(w.time_from_start),
                    node_count: w.node_count,
                })
                .collect(),
            total_aoi: plan.total_aoi,
            oldest_aoi: plan.oldest_aoi,
            mission_time: plan.mission_time,
            energy: plan.energy,
            planning_time: Duration::from_secs_f64(plan.planning_time),
        }
    }
}

/// `std_srvs/Trigger` request: empty, so CDR carries ROS's one-byte placeholder.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TriggerRequest {
    pub structure_needs_at_least_one_member: u8,
}

/// `std_srvs/Trigger` response.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TriggerResponse {
    pub success: bool,
    pub message: String,
}

impl ros2_client::Message for ClusterReport {}
impl ros2_client::Message for Plan {}
impl ros2_client::Message for TriggerRequest {}
impl ros2_client::Message for TriggerResponse {}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;
    use std::path::Path;

    use serde_reflection::{ContainerFormat, Format, Named, Samples, Tracer, TracerConfig};

    use super::*;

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

    /// The `.msg` spelling of a traced serde format.
    fn msg_type(format: &Format) -> String {
        match format {
            Format::U8 => "uint8".into(),
            Format::U32 => "uint32".into(),
            Format::I32 => "int32".into(),
            Format::F64 => "float64".into(),
            Format::Str => "string".into(),
            Format::Seq(inner) => format!("{}[]", msg_type(inner)),
            Format::TypeName(name) => match name.as_str() {
                "Header" => "std_msgs/Header".into(),
                "Point" => "geometry_msgs/Point".into(),
                "Time" => "builtin_interfaces/Time".into(),
                "Duration" => "builtin_interfaces/Duration".into(),
                own => own.to_owned(),
            },
            other => panic!("no .msg type for {other:?}"),
        }
    }

    fn traced() -> BTreeMap<String, ContainerFormat> {
        let mut tracer = Tracer::new(TracerConfig::default());
        let samples = Samples::new();
        tracer.trace_type::<ClusterReport>(&samples).unwrap();
        tracer.trace_type::<Plan>(&samples).unwrap();
        tracer.registry().unwrap()
    }

    fn fields_of(
        registry: &BTreeMap<String, ContainerFormat>,
        name: &str,
    ) -> Vec<(String, String)> {
        match &registry[name] {
            ContainerFormat::Struct(fields) => fields
                .iter()
                .map(|Named { name, value }| (name.clone(), msg_type(value)))
                .collect(),
            other => panic!("{name} is not a struct: {other:?}"),
        }
    }

    #[test]
    fn rust_types_match_the_msg_files() {
        let registry = traced();
        let msg_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("msg");
        let constants_in_rust: BTreeMap<&str, u8> = [
            ("ACTION_UPSERT", ClusterReport::ACTION_UPSERT),
            ("ACTION_REMOVE", ClusterReport::ACTION_REMOVE),
            ("STATUS_OK", Plan::STATUS_OK),
            ("STATUS_NO_CLUSTERS", Plan::STATUS_NO_CLUSTERS),
            ("STATUS_INFEASIBLE", Plan::STATUS_INFEASIBLE),
        ]
        .into_iter()
        .collect();
        for name in ["ClusterReport", "Waypoint", "Plan"] {
            let text = std::fs::read_to_string(msg_dir.join(format!("{name}.msg"))).unwrap();
            let MsgFile { fields, constants } = parse_msg(&text);
            assert_eq!(fields_of(&registry, name), fields, "{name}.msg");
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
    fn standard_types_have_their_ros_fields() {
        let registry = traced();
        let expect = |name: &str, fields: &[(&str, &str)]| {
            let wanted: Vec<(String, String)> = fields
                .iter()
                .map(|(n, t)| ((*n).to_owned(), (*t).to_owned()))
                .collect();
            assert_eq!(fields_of(&registry, name), wanted, "{name}");
        };
        expect(
            "Header",
            &[("stamp", "builtin_interfaces/Time"), ("frame_id", "string")],
        );
        expect("Time", &[("sec", "int32"), ("nanosec", "uint32")]);
        expect("Duration", &[("sec", "int32"), ("nanosec", "uint32")]);
        expect(
            "Point",
            &[("x", "float64"), ("y", "float64"), ("z", "float64")],
        );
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
}
