//! The node's topics: name (relative to the node's namespace), ROS type and QoS, shared by the
//! node, its recorder and every peer of it in this repository. Data only: `ros::topics` turns a
//! `TopicDef` into a DDS topic.

/// Reports the node's reader buffers between two turns of its loop.
const REPORTS_DEPTH: usize = 100;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicDef {
    pub base_name: &'static str,
    pub package: &'static str,
    pub type_name: &'static str,
    /// Transient local (a late joiner gets the current plan), rather than volatile.
    pub latched: bool,
    /// History depth: keep last this many.
    pub depth: usize,
    /// Best effort (a reader then matches reliable and best-effort writers alike), rather than
    /// reliable.
    pub best_effort: bool,
}

/// In: reliable, volatile, keep last `REPORTS_DEPTH` (accepts `ros2 topic pub`'s defaults).
pub const CLUSTER_REPORTS: TopicDef = TopicDef {
    base_name: "cluster_reports",
    package: "uav_aoi_planner",
    type_name: "ClusterReport",
    latched: false,
    depth: REPORTS_DEPTH,
    best_effort: false,
};
/// In: reliable, volatile, keep last 1: only the newest state matters (and `ros2 topic pub`'s
/// defaults match).
pub const UAV_STATE: TopicDef = TopicDef {
    base_name: "uav_state",
    package: "uav_aoi_planner",
    type_name: "UavState",
    latched: false,
    depth: 1,
    best_effort: false,
};
/// In, per UAV: an autopilot's battery (PX4 and ArduPilot bridges publish it best effort, so
/// the reader is best effort, which matches either); keep last 1, the newest level wins.
pub const BATTERY_STATE: TopicDef = TopicDef {
    base_name: "battery_state",
    package: "sensor_msgs",
    type_name: "BatteryState",
    latched: false,
    depth: 1,
    best_effort: true,
};
pub const PLAN: TopicDef = TopicDef {
    base_name: "plan",
    package: "uav_aoi_planner",
    type_name: "Plan",
    latched: true,
    depth: 1,
    best_effort: false,
};
pub(crate) const PLAN_PATH: TopicDef = TopicDef {
    base_name: "plan_path",
    package: "nav_msgs",
    type_name: "Path",
    latched: true,
    depth: 1,
    best_effort: false,
};
pub const PLAN_MARKERS: TopicDef = TopicDef {
    base_name: "plan_markers",
    package: "visualization_msgs",
    type_name: "MarkerArray",
    latched: true,
    depth: 1,
    best_effort: false,
};

/// Out, in fleet mode: the assignment of every fleet plan, in the node's namespace.
pub const FLEET_PLAN: TopicDef = TopicDef {
    base_name: "fleet_plan",
    package: "uav_aoi_planner",
    type_name: "FleetPlan",
    latched: true,
    depth: 1,
    best_effort: false,
};

/// Out: the node's health, on the absolute topic `/diagnostics` that fleet monitors read
/// (reliable, volatile, like `diagnostic_updater`).
pub const DIAGNOSTICS: TopicDef = TopicDef {
    base_name: "diagnostics",
    package: "diagnostic_msgs",
    type_name: "DiagnosticArray",
    latched: false,
    depth: REPORTS_DEPTH,
    best_effort: false,
};

/// A managed node's `~/transition_event` (in the node's private namespace).
pub const TRANSITION_EVENT: TopicDef = TopicDef {
    base_name: "transition_event",
    package: "lifecycle_msgs",
    type_name: "TransitionEvent",
    latched: false,
    depth: 10,
    best_effort: false,
};

impl TopicDef {
    /// The ROS type as rosbag2 writes it (`uav_aoi_planner/msg/Plan`).
    pub(crate) fn ros_type(&self) -> String {
        format!("{}/msg/{}", self.package, self.type_name)
    }

    /// The fully qualified topic name in `namespace` (`/uav/plan`).
    pub(crate) fn full_name(&self, namespace: &str) -> String {
        format!("{}/{}", namespace.trim_end_matches('/'), self.base_name)
    }
}
