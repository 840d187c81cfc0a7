//! `ros2msg` definitions of every message type the node records: each schema is the type's own
//! definition followed by the definitions of every type it uses, the way rosbag2 writes them.
//! The Rust types in `interfaces::messages` are checked against these texts (and `msg/*.msg`) by tests.

use crate::params::RosDistro;

/// The separator rosbag2 puts before each dependency's definition.
const SEPARATOR: &str =
    "================================================================================\n";

pub(crate) const TIME: (&str, &str) = ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n");
pub(crate) const DURATION: (&str, &str) =
    ("builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n");
pub(crate) const HEADER: (&str, &str) = (
    "std_msgs/Header",
    "builtin_interfaces/Time stamp\nstring frame_id\n",
);
pub(crate) const POINT: (&str, &str) = ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n");
pub(crate) const QUATERNION: (&str, &str) = (
    "geometry_msgs/Quaternion",
    "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
);
pub(crate) const POSE: (&str, &str) = (
    "geometry_msgs/Pose",
    "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
);
pub(crate) const POSE_STAMPED: (&str, &str) = (
    "geometry_msgs/PoseStamped",
    "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
);
pub(crate) const PATH: (&str, &str) = (
    "nav_msgs/Path",
    "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
);
pub(crate) const VECTOR3: (&str, &str) =
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n");
pub(crate) const COLOR_RGBA: (&str, &str) = (
    "std_msgs/ColorRGBA",
    "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
);
pub(crate) const COMPRESSED_IMAGE: (&str, &str) = (
    "sensor_msgs/CompressedImage",
    "std_msgs/Header header\nstring format\nuint8[] data\n",
);
pub(crate) const UV_COORDINATE: (&str, &str) =
    ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n");
pub(crate) const MESH_FILE: (&str, &str) = (
    "visualization_msgs/MeshFile",
    "string filename\nuint8[] data\n",
);
/// As of ROS 2 Iron and Jazzy.
pub(crate) const MARKER: (&str, &str) = (
    "visualization_msgs/Marker",
    "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
     geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
     builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n\
     std_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\n\
     UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nMeshFile mesh_file\n\
     bool mesh_use_embedded_materials\n",
);
pub(crate) const MARKER_ARRAY: (&str, &str) =
    ("visualization_msgs/MarkerArray", "Marker[] markers\n");
/// As of ROS 2 Humble: no texture, UV coordinates or mesh file.
pub(crate) const HUMBLE_MARKER: (&str, &str) = (
    "visualization_msgs/Marker",
    "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
     geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
     builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n\
     std_msgs/ColorRGBA[] colors\nstring text\nstring mesh_resource\n\
     bool mesh_use_embedded_materials\n",
);
/// The Humble array: the same definition text, of the Humble marker.
pub(crate) const HUMBLE_MARKER_ARRAY: (&str, &str) = MARKER_ARRAY;
#[cfg(test)]
pub(crate) const KEY_VALUE: (&str, &str) =
    ("diagnostic_msgs/KeyValue", "string key\nstring value\n");
/// `level` is a `byte` in the definition, which CDR carries as one unsigned octet.
#[cfg(test)]
pub(crate) const DIAGNOSTIC_STATUS: (&str, &str) = (
    "diagnostic_msgs/DiagnosticStatus",
    "uint8 level\nstring name\nstring message\nstring hardware_id\nKeyValue[] values\n",
);
#[cfg(test)]
pub(crate) const DIAGNOSTIC_ARRAY: (&str, &str) = (
    "diagnostic_msgs/DiagnosticArray",
    "std_msgs/Header header\nDiagnosticStatus[] status\n",
);
pub const BATTERY_STATE: (&str, &str) = (
    "sensor_msgs/BatteryState",
    "std_msgs/Header header\nfloat32 voltage\nfloat32 temperature\nfloat32 current\n\
     float32 charge\nfloat32 capacity\nfloat32 design_capacity\nfloat32 percentage\n\
     uint8 power_supply_status\nuint8 power_supply_health\nuint8 power_supply_technology\n\
     bool present\nfloat32[] cell_voltage\nfloat32[] cell_temperature\nstring location\n\
     string serial_number\n",
);
pub(crate) const CLUSTER_REPORT: (&str, &str) = (
    "uav_aoi_planner/ClusterReport",
    include_str!("../../msg/ClusterReport.msg"),
);
pub const UAV_STATE: (&str, &str) = (
    "uav_aoi_planner/UavState",
    include_str!("../../msg/UavState.msg"),
);
pub(crate) const WAYPOINT: (&str, &str) = (
    "uav_aoi_planner/Waypoint",
    include_str!("../../msg/Waypoint.msg"),
);
pub const PLAN: (&str, &str) = ("uav_aoi_planner/Plan", include_str!("../../msg/Plan.msg"));
pub(crate) const SESSION_TURN: (&str, &str) = (
    "uav_aoi_planner/SessionTurn",
    include_str!("../../msg/SessionTurn.msg"),
);
pub(crate) const UAV_ASSIGNMENT: (&str, &str) = (
    "uav_aoi_planner/UavAssignment",
    include_str!("../../msg/UavAssignment.msg"),
);
pub const FLEET_PLAN: (&str, &str) = (
    "uav_aoi_planner/FleetPlan",
    include_str!("../../msg/FleetPlan.msg"),
);

fn with_dependencies(main: (&str, &str), dependencies: &[(&str, &str)]) -> String {
    let mut text = main.1.to_owned();
    for (name, definition) in dependencies {
        text.push_str(SEPARATOR);
        text.push_str(&format!("MSG: {name}\n"));
        text.push_str(definition);
    }
    text
}

pub(crate) fn cluster_report() -> String {
    with_dependencies(CLUSTER_REPORT, &[HEADER, TIME, POINT])
}

pub fn uav_state() -> String {
    with_dependencies(UAV_STATE, &[HEADER, TIME, POINT])
}

pub(crate) fn session_turn() -> String {
    with_dependencies(SESSION_TURN, &[])
}

pub fn battery_state() -> String {
    with_dependencies(BATTERY_STATE, &[HEADER, TIME])
}

pub fn plan() -> String {
    with_dependencies(PLAN, &[HEADER, TIME, POINT, WAYPOINT, DURATION])
}

pub fn fleet_plan() -> String {
    with_dependencies(FLEET_PLAN, &[HEADER, TIME, UAV_ASSIGNMENT, DURATION])
}

pub fn path() -> String {
    with_dependencies(PATH, &[HEADER, TIME, POSE_STAMPED, POSE, POINT, QUATERNION])
}

/// The `plan_markers` schema in the layout of `distro`.
pub(crate) fn marker_array(distro: RosDistro) -> String {
    let common = [
        HEADER, TIME, POSE, POINT, QUATERNION, VECTOR3, COLOR_RGBA, DURATION,
    ];
    match distro {
        RosDistro::Jazzy => {
            let mut dependencies = vec![MARKER];
            dependencies.extend(common);
            dependencies.extend([COMPRESSED_IMAGE, UV_COORDINATE, MESH_FILE]);
            with_dependencies(MARKER_ARRAY, &dependencies)
        }
        RosDistro::Humble => {
            let mut dependencies = vec![HUMBLE_MARKER];
            dependencies.extend(common);
            with_dependencies(HUMBLE_MARKER_ARRAY, &dependencies)
        }
    }
}
