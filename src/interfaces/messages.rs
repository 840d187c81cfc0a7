//! The ROS 2 message types of the node, field for field as in `msg/*.msg` and the standard
//! packages they use. Serde serialises them in declaration order, which is CDR's field order;
//! `tests` checks that order and every field type against the `.msg` files, so they cannot drift.

use serde::{Deserialize, Serialize};

use crate::geo::{Datum, GeoPoint};
use crate::params::RosDistro;
use crate::plan::fleet::FleetPlan as FleetPlanJson;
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

    /// The report that announces `cluster` (an upsert in `frame_id`, unstamped).
    pub(crate) fn upsert(cluster: &crate::instance::Cluster, frame_id: &str) -> Self {
        Self {
            header: Header {
                frame_id: frame_id.to_owned(),
                ..Header::default()
            },
            cluster_id: cluster.id,
            position: Point {
                x: cluster.x,
                y: cluster.y,
                z: 0.0,
            },
            node_count: cluster.node_count,
            action: Self::ACTION_UPSERT,
        }
    }
}

/// `uav_aoi_planner/msg/UavState`. Decodes its first layout too (before `energy_remaining_j`
/// was appended: the energy is then unknown), so that senders built then keep working.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct UavState {
    pub header: Header,
    pub position: Point,
    pub collected_cluster_ids: Vec<u32>,
    pub packets_on_board: u32,
    pub age_on_board_s: f64,
    pub oldest_age_on_board_s: f64,
    /// NaN: unknown.
    pub energy_remaining_j: f64,
}

impl<'de> Deserialize<'de> for UavState {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        const FIELDS: &[&str] = &[
            "header",
            "position",
            "collected_cluster_ids",
            "packets_on_board",
            "age_on_board_s",
            "oldest_age_on_board_s",
            "energy_remaining_j",
        ];
        struct Fields;
        impl<'de> serde::de::Visitor<'de> for Fields {
            type Value = UavState;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a uav_aoi_planner/msg/UavState")
            }

            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<UavState, A::Error> {
                fn field<'de, T: Deserialize<'de>, A: serde::de::SeqAccess<'de>>(
                    seq: &mut A,
                    index: usize,
                ) -> Result<T, A::Error> {
                    let missing = || serde::de::Error::invalid_length(index, &Fields);
                    seq.next_element()?.ok_or_else(missing)
                }
                Ok(UavState {
                    header: field(&mut seq, 0)?,
                    position: field(&mut seq, 1)?,
                    collected_cluster_ids: field(&mut seq, 2)?,
                    packets_on_board: field(&mut seq, 3)?,
                    age_on_board_s: field(&mut seq, 4)?,
                    oldest_age_on_board_s: field(&mut seq, 5)?,
                    // The first layout ends here: its sample has no bytes left for it (CDR
                    // reports that as an error, a self-describing format as the end).
                    energy_remaining_j: seq.next_element().ok().flatten().unwrap_or(f64::NAN),
                })
            }
        }
        deserializer.deserialize_struct("UavState", FIELDS, Fields)
    }
}

/// `UavState` as its first layout had it, before `energy_remaining_j` was appended: what
/// peers built then still send (and what tests send as such a peer).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct UavStateFirstLayout {
    pub header: Header,
    pub position: Point,
    pub collected_cluster_ids: Vec<u32>,
    pub packets_on_board: u32,
    pub age_on_board_s: f64,
    pub oldest_age_on_board_s: f64,
}

/// `uav_aoi_planner/msg/SessionTurn`: one turn of the node's session, in recordings only
/// (`session::Input::letter`, `session::Effect::letter`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SessionTurn {
    pub time_ns: u64,
    pub inputs: String,
    pub effects: String,
    pub params: String,
    pub session_params: String,
    pub restored: String,
}

/// `sensor_msgs/msg/BatteryState`, as autopilots publish it; NaN marks what is not measured.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BatteryState {
    pub header: Header,
    pub voltage: f32,
    pub temperature: f32,
    pub current: f32,
    /// Ah.
    pub charge: f32,
    pub capacity: f32,
    pub design_capacity: f32,
    /// Charge on the 0 to 1 range.
    pub percentage: f32,
    pub power_supply_status: u8,
    pub power_supply_health: u8,
    pub power_supply_technology: u8,
    pub present: bool,
    pub cell_voltage: Vec<f32>,
    pub cell_temperature: Vec<f32>,
    pub location: String,
    pub serial_number: String,
}

/// Which accepted `uav_state` a plan was planned from (recorded with the plan's inputs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StateRef {
    /// 1 for the first state the node accepted, and so on.
    pub seq: u32,
    pub stamp: Time,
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
    pub reason: String,
    pub departure: Point,
    pub uav_state_seq: u32,
    pub uav_state_stamp: Time,
    pub energy_budget_j: f64,
    pub energy_margin_j: f64,
    pub skipped_cluster_ids: Vec<u32>,
    pub improving: bool,
    /// The datum (NaN without one) and, through it, the start, the departure and each waypoint
    /// on the Earth (degrees; NaN / empty without a datum).
    pub datum_latitude_deg: f64,
    pub datum_longitude_deg: f64,
    pub datum_altitude_m: f64,
    pub start_latitude_deg: f64,
    pub start_longitude_deg: f64,
    pub departure_latitude_deg: f64,
    pub departure_longitude_deg: f64,
    pub waypoint_latitudes_deg: Vec<f64>,
    pub waypoint_longitudes_deg: Vec<f64>,
    /// Last, where a message's new fields go. The message then ends in a string of odd length
    /// (`""` or a projection's name and its NUL), so the last fragment of a large plan is
    /// never 4-byte aligned: `tests/python/security.py`'s 200-cluster plans to Fast DDS and
    /// Cyclone DDS check that rustdds pads it (`vendor/PATCHES.md` 9).
    pub geodesy: String,
}

/// A datum's fields in `Plan` and `FleetPlan`: latitude, longitude, altitude (NaN without one)
/// and the projection's name (empty without one).
fn datum_fields(datum: Option<&Datum>) -> (f64, f64, f64, String) {
    match datum {
        Some(d) => (
            d.latitude_deg,
            d.longitude_deg,
            d.altitude_m,
            d.geodesy.name().to_owned(),
        ),
        None => (f64::NAN, f64::NAN, f64::NAN, String::new()),
    }
}

impl Plan {
    pub const STATUS_OK: u8 = 0;
    pub const STATUS_NO_CLUSTERS: u8 = 1;
    pub const STATUS_INFEASIBLE: u8 = 2;
    pub const STATUS_FAILED: u8 = 3;
    pub const STATUS_PARTIAL: u8 = 4;

    /// The message's code for `status` (`FleetPlan` uses the same codes).
    pub(crate) fn status_code(status: PlanStatus) -> u8 {
        match status {
            PlanStatus::Ok => Self::STATUS_OK,
            PlanStatus::NoClusters => Self::STATUS_NO_CLUSTERS,
            PlanStatus::Infeasible => Self::STATUS_INFEASIBLE,
            PlanStatus::Failed => Self::STATUS_FAILED,
            PlanStatus::Partial => Self::STATUS_PARTIAL,
        }
    }

    /// The message for a plan of the planning core, planned from the `uav_state` `state` (if
    /// any); `improving`: an anytime plan that a better one may follow.
    pub(crate) fn from_plan(
        plan: &PlanJson,
        header: Header,
        plan_seq: u32,
        state: Option<StateRef>,
        improving: bool,
    ) -> Self {
        let point = |p: &crate::plan::Position| Point {
            x: p.x,
            y: p.y,
            z: p.z,
        };
        let state = state.unwrap_or_default();
        let (datum_latitude_deg, datum_longitude_deg, datum_altitude_m, geodesy) =
            datum_fields(plan.datum.as_ref());
        let latitude = |p: Option<GeoPoint>| p.map_or(f64::NAN, |p| p.latitude_deg);
        let longitude = |p: Option<GeoPoint>| p.map_or(f64::NAN, |p| p.longitude_deg);
        let departure = plan.departure.as_ref().unwrap_or(&plan.start).geographic;
        let located = plan.waypoints.iter().map(|w| w.geographic);
        Self {
            header,
            plan_seq,
            status: Self::status_code(plan.status),
            strategy: plan.strategy.clone(),
            start: point(&plan.start),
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
            reason: plan.reason.clone().unwrap_or_default(),
            departure: point(plan.departure.as_ref().unwrap_or(&plan.start)),
            uav_state_seq: state.seq,
            uav_state_stamp: state.stamp,
            energy_budget_j: plan.energy_budget_j.unwrap_or(f64::NAN),
            energy_margin_j: plan.energy_margin_j.unwrap_or(f64::NAN),
            skipped_cluster_ids: plan.skipped_cluster_ids.clone(),
            improving,
            datum_latitude_deg,
            datum_longitude_deg,
            datum_altitude_m,
            start_latitude_deg: latitude(plan.start.geographic),
            start_longitude_deg: longitude(plan.start.geographic),
            departure_latitude_deg: latitude(departure),
            departure_longitude_deg: longitude(departure),
            waypoint_latitudes_deg: match plan.datum {
                Some(_) => located.clone().map(latitude).collect(),
                None => Vec::new(),
            },
            waypoint_longitudes_deg: match plan.datum {
                Some(_) => located.map(longitude).collect(),
                None => Vec::new(),
            },
            geodesy,
        }
    }
}

/// `uav_aoi_planner/msg/UavAssignment`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct UavAssignment {
    pub uav: String,
    pub cluster_ids: Vec<u32>,
    pub total_aoi: f64,
    pub mission_time: f64,
    pub uav_state_seq: u32,
    pub energy_budget_j: f64,
    pub energy_margin_j: f64,
}

/// `uav_aoi_planner/msg/FleetPlan`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FleetPlan {
    pub header: Header,
    pub plan_seq: u32,
    pub status: u8,
    pub strategy: String,
    pub assignments: Vec<UavAssignment>,
    pub lost_uavs: Vec<String>,
    pub total_aoi: f64,
    pub oldest_aoi: f64,
    pub mission_time: f64,
    pub energy: f64,
    pub planning_time: Duration,
    pub reason: String,
    pub skipped_cluster_ids: Vec<u32>,
    /// The fleet's datum, as in `Plan`.
    pub datum_latitude_deg: f64,
    pub datum_longitude_deg: f64,
    pub datum_altitude_m: f64,
    pub geodesy: String,
}

impl FleetPlan {
    /// The summary of `fleet`, whose UAV `k` was planned from `states[k]`; `lost` were left out.
    pub(crate) fn from_fleet_plan(
        fleet: &FleetPlanJson,
        header: Header,
        plan_seq: u32,
        states: &[Option<StateRef>],
        lost: &[String],
    ) -> Self {
        let assignments = fleet
            .plans
            .iter()
            .zip(states.iter().chain(std::iter::repeat(&None)))
            .map(|(uav, state)| UavAssignment {
                uav: uav.uav.clone(),
                cluster_ids: uav.plan.waypoints.iter().map(|w| w.cluster_id).collect(),
                total_aoi: uav.plan.total_aoi,
                mission_time: uav.plan.mission_time,
                uav_state_seq: state.map_or(0, |s| s.seq),
                energy_budget_j: uav.plan.energy_budget_j.unwrap_or(f64::NAN),
                energy_margin_j: uav.plan.energy_margin_j.unwrap_or(f64::NAN),
            })
            .collect();
        let datum = fleet.plans.iter().find_map(|uav| uav.plan.datum);
        let (datum_latitude_deg, datum_longitude_deg, datum_altitude_m, geodesy) =
            datum_fields(datum.as_ref());
        Self {
            header,
            plan_seq,
            status: Plan::status_code(fleet.status),
            strategy: fleet.strategy.clone(),
            assignments,
            lost_uavs: lost.to_vec(),
            total_aoi: fleet.total_aoi,
            oldest_aoi: fleet.oldest_aoi,
            mission_time: fleet.mission_time,
            energy: fleet.energy,
            planning_time: Duration::from_secs_f64(fleet.planning_time),
            reason: fleet.reason.clone().unwrap_or_default(),
            skipped_cluster_ids: fleet.skipped_cluster_ids.clone(),
            datum_latitude_deg,
            datum_longitude_deg,
            datum_altitude_m,
            geodesy,
        }
    }
}

pub use self::display::*;

/// `diagnostic_msgs/KeyValue`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct KeyValue {
    pub key: String,
    pub value: String,
}

/// `diagnostic_msgs/DiagnosticStatus`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    pub level: u8,
    pub name: String,
    pub message: String,
    pub hardware_id: String,
    pub values: Vec<KeyValue>,
}

impl DiagnosticStatus {
    pub const OK: u8 = 0;
    pub const WARN: u8 = 1;
    pub const ERROR: u8 = 2;
}

/// `diagnostic_msgs/DiagnosticArray`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticArray {
    pub header: Header,
    pub status: Vec<DiagnosticStatus>,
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

mod check;
mod display;
pub mod lifecycle;
#[cfg(test)]
mod tests;
