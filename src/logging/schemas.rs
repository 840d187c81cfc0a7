//! `ros2msg` schema texts for the MCAP log: each type's definition followed by the definitions
//! of every type it uses, the way rosbag2 writes them.

/// The separator rosbag2 puts before each dependency's definition.
const SEPARATOR: &str =
    "================================================================================\n";

const HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const TIME: &str = "int32 sec\nuint32 nanosec\n";
const DURATION: &str = "int32 sec\nuint32 nanosec\n";
const POINT: &str = "float64 x\nfloat64 y\nfloat64 z\n";

fn with_dependencies(main: &str, dependencies: &[(&str, &str)]) -> String {
    let mut text = main.to_owned();
    for (name, definition) in dependencies {
        text.push_str(SEPARATOR);
        text.push_str(&format!("MSG: {name}\n"));
        text.push_str(definition);
    }
    text
}

/// `uav_aoi_planner/msg/ClusterReport` with its dependencies.
pub fn cluster_report() -> String {
    with_dependencies(
        include_str!("../../msg/ClusterReport.msg"),
        &[
            ("std_msgs/Header", HEADER),
            ("builtin_interfaces/Time", TIME),
            ("geometry_msgs/Point", POINT),
        ],
    )
}

/// `uav_aoi_planner/msg/Plan` with its dependencies.
pub fn plan() -> String {
    with_dependencies(
        include_str!("../../msg/Plan.msg"),
        &[
            ("std_msgs/Header", HEADER),
            ("builtin_interfaces/Time", TIME),
            ("geometry_msgs/Point", POINT),
            (
                "uav_aoi_planner/Waypoint",
                include_str!("../../msg/Waypoint.msg"),
            ),
            ("builtin_interfaces/Duration", DURATION),
        ],
    )
}
