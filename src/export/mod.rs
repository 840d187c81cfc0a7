//! Plans as mission files for ground stations, autopilots and GIS tools: QGroundControl's
//! `.plan` (`qgc_plan`), the `QGC WPL 110` text of Mission Planner, MAVProxy and pymavlink
//! (`wpl`), GeoJSON (`geojson`) and KML (`kml`). A plan becomes a `Mission` (its flight on the
//! Earth, through a datum), which each format renders; a fleet plan gives one file per UAV.

mod geojson;
mod kml;
mod qgc_plan;
mod wpl;

use std::path::{Path, PathBuf};

use crate::geo::{Datum, GeoError, GeoPoint};
pub use crate::params::MissionFormat;
use crate::plan::fleet::FleetPlan;
use crate::plan::{Plan, PlanStatus};

/// Files in each format, as the tools that read them expect.
impl MissionFormat {
    /// The file extension the tools that read the format expect.
    pub fn extension(self) -> &'static str {
        match self {
            MissionFormat::QgcPlan => "plan",
            MissionFormat::MavlinkWpl => "waypoints",
            MissionFormat::Geojson => "geojson",
            MissionFormat::Kml => "kml",
        }
    }

    pub fn render(self, mission: &Mission) -> String {
        match self {
            MissionFormat::QgcPlan => qgc_plan::render(mission),
            MissionFormat::MavlinkWpl => wpl::render(mission),
            MissionFormat::Geojson => geojson::render(mission),
            MissionFormat::Kml => kml::render(mission),
        }
    }
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExportError {
    #[error("not a plan: {0}")]
    Json(String),
    #[error("{what}: the plan has no datum: give one (--datum LAT,LON,ALT, or the node's datum_* parameters)")]
    NoDatum { what: String },
    #[error("{what}: the plan's datum {in_plan:?} differs from the one given ({given:?})")]
    OtherDatum {
        what: String,
        in_plan: Datum,
        given: Datum,
    },
    #[error("{what}: status `{status:?}` has no flight to export ({reason})")]
    NoFlight {
        what: String,
        status: PlanStatus,
        reason: String,
    },
    #[error(
        "{what}: the plan reaches its first hover point after {plan_s:.3} s, {expected_s:.3} s \
         at speed_mps = {speed_mps} m/s: it was planned with another speed (give its \
         parameter file)"
    )]
    OtherSpeed {
        what: String,
        plan_s: f64,
        expected_s: f64,
        speed_mps: f64,
    },
    #[error("UAV id {0:?} cannot be part of a file name: only letters, digits, `_` and `-` can")]
    UavId(String),
    #[error(transparent)]
    Geographic(#[from] GeoError),
}

/// One hover point of a mission.
#[derive(Debug, Clone, PartialEq)]
pub struct HoverPoint {
    pub cluster_id: u32,
    /// At the flight height: its altitude is above mean sea level.
    pub position: GeoPoint,
    pub hover_s: f64,
    pub arrival_s: f64,
    pub node_count: u32,
}

/// A plan's flight on the Earth: from the UAV's position (the base before take-off) over its
/// hover points back to the base.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// The fleet UAV that flies it; `None` for a single UAV's plan.
    pub uav: Option<String>,
    pub strategy: String,
    /// The base on the ground (the datum's altitude): home, where the UAV lands.
    pub home: GeoPoint,
    /// The flight height H above home (m).
    pub height_m: f64,
    pub speed_mps: f64,
    /// Where a mission in progress continues from; `None` before take-off (the mission then
    /// begins with a take-off at home).
    pub departure: Option<GeoPoint>,
    pub hover_points: Vec<HoverPoint>,
    pub total_aoi_s: f64,
    pub mission_time_s: f64,
}

impl Mission {
    /// The mission of `plan` (named `what` in errors) at `speed_mps`, through the plan's datum
    /// or, when it has none, `datum`.
    pub(crate) fn of_plan(
        what: &str,
        uav: Option<&str>,
        plan: &Plan,
        datum: Option<Datum>,
        speed_mps: f64,
    ) -> Result<Self, ExportError> {
        let datum = match (plan.datum, datum) {
            (Some(in_plan), Some(given)) if in_plan != given => {
                return Err(ExportError::OtherDatum {
                    what: what.to_owned(),
                    in_plan,
                    given,
                })
            }
            (in_plan, given) => in_plan.or(given).ok_or_else(|| ExportError::NoDatum {
                what: what.to_owned(),
            })?,
        };
        datum.validate()?;
        if matches!(plan.status, PlanStatus::Failed | PlanStatus::Infeasible) {
            return Err(ExportError::NoFlight {
                what: what.to_owned(),
                status: plan.status,
                reason: plan.reason.clone().unwrap_or_default(),
            });
        }
        let origin = plan.departure.unwrap_or(plan.start);
        if let Some(first) = plan.waypoints.first() {
            let expected_s = (first.x - origin.x).hypot(first.y - origin.y) / speed_mps;
            if (first.time_from_start - expected_s).abs() > 1e-6 * expected_s.max(1.0) {
                return Err(ExportError::OtherSpeed {
                    what: what.to_owned(),
                    plan_s: first.time_from_start,
                    expected_s,
                    speed_mps,
                });
            }
        }
        let height_m = plan.start.z;
        let hover_points = plan
            .waypoints
            .iter()
            .enumerate()
            .map(|(i, w)| {
                Ok(HoverPoint {
                    cluster_id: w.cluster_id,
                    position: datum.to_geographic(
                        &format!("{what}: waypoints[{i}]"),
                        w.x,
                        w.y,
                        w.z,
                    )?,
                    hover_s: w.hover_duration,
                    arrival_s: w.time_from_start,
                    node_count: w.node_count,
                })
            })
            .collect::<Result<_, ExportError>>()?;
        let departure = plan
            .departure
            .map(|d| datum.to_geographic(&format!("{what}: departure"), d.x, d.y, d.z))
            .transpose()?;
        Ok(Mission {
            uav: uav.map(str::to_owned),
            strategy: plan.strategy.clone(),
            home: datum.to_geographic(
                &format!("{what}: start"),
                plan.start.x,
                plan.start.y,
                0.0,
            )?,
            height_m,
            speed_mps,
            departure,
            hover_points,
            total_aoi_s: plan.total_aoi,
            mission_time_s: plan.mission_time,
        })
    }

    /// Its title: the UAV, the strategy and the figures.
    pub fn title(&self) -> String {
        let uav = self
            .uav
            .as_deref()
            .map_or(String::new(), |uav| format!("{uav}: "));
        format!(
            "{uav}{} hover points ({}), total AoI {:.0} s, mission {:.0} s",
            self.hover_points.len(),
            self.strategy,
            self.total_aoi_s,
            self.mission_time_s
        )
    }
}

/// A plan file's content: one UAV's plan, or a fleet's (it lists `plans`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum PlanFile {
    Fleet(FleetPlan),
    Single(Plan),
}

impl PlanFile {
    /// Reads a plan as `plan` writes it; errors name the field.
    pub fn from_json_str(text: &str) -> Result<Self, ExportError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| ExportError::Json(e.to_string()))?;
        let read = |cause: serde_path_to_error::Error<serde_json::Error>| {
            ExportError::Json(cause.to_string())
        };
        match value.get("plans").is_some() {
            true => serde_path_to_error::deserialize(&value)
                .map(PlanFile::Fleet)
                .map_err(read),
            false => serde_path_to_error::deserialize(&value)
                .map(PlanFile::Single)
                .map_err(read),
        }
    }

    /// Its missions: one, or one per fleet UAV (with its id).
    pub fn missions(
        &self,
        datum: Option<Datum>,
        speed_mps: f64,
    ) -> Result<Vec<Mission>, ExportError> {
        match self {
            PlanFile::Single(plan) => Ok(vec![Mission::of_plan(
                "plan", None, plan, datum, speed_mps,
            )?]),
            PlanFile::Fleet(fleet) => fleet
                .plans
                .iter()
                .map(|p| {
                    let what = format!("UAV {}", p.uav);
                    Mission::of_plan(&what, Some(&p.uav), &p.plan, datum, speed_mps)
                })
                .collect(),
        }
    }
}

/// The file of each mission: `out` for a single UAV's, `out` with the UAV's id before the
/// extension (`site.plan` -> `site.uav1.plan`) for a fleet's.
fn mission_paths(out: &Path, missions: &[Mission]) -> Result<Vec<PathBuf>, ExportError> {
    missions
        .iter()
        .map(|mission| match &mission.uav {
            None => Ok(out.to_owned()),
            Some(uav) => {
                let safe = !uav.is_empty()
                    && uav
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
                if !safe {
                    return Err(ExportError::UavId(uav.clone()));
                }
                let stem = out.file_stem().unwrap_or_default().to_string_lossy();
                let name = match out.extension() {
                    Some(extension) => format!("{stem}.{uav}.{}", extension.to_string_lossy()),
                    None => format!("{stem}.{uav}"),
                };
                Ok(out.with_file_name(name))
            }
        })
        .collect()
}

/// Renders every mission in `format` and writes each file atomically, once all rendered: an
/// error leaves no file half written, and none written when it comes before the first.
pub fn write_missions(
    out: &Path,
    missions: &[Mission],
    format: MissionFormat,
) -> std::io::Result<Vec<PathBuf>> {
    let paths = mission_paths(out, missions).map_err(std::io::Error::other)?;
    let texts: Vec<String> = missions.iter().map(|m| format.render(m)).collect();
    for (path, text) in paths.iter().zip(&texts) {
        crate::atomic_file::write(path, text.as_bytes())?;
    }
    Ok(paths)
}

/// MAVLink's `MAV_CMD` and `MAV_FRAME` values the mission files use.
mod mavlink {
    pub(crate) const NAV_WAYPOINT: u16 = 16;
    pub(crate) const NAV_RETURN_TO_LAUNCH: u16 = 20;
    pub(crate) const NAV_TAKEOFF: u16 = 22;
    pub(crate) const DO_CHANGE_SPEED: u16 = 178;
    pub(crate) const FRAME_GLOBAL: u8 = 0;
    pub(crate) const FRAME_MISSION: u8 = 2;
    pub(crate) const FRAME_GLOBAL_RELATIVE_ALT: u8 = 3;
    /// `DO_CHANGE_SPEED`'s speed type: ground speed, the model's v_UAV in still air.
    pub(crate) const SPEED_TYPE_GROUND: f64 = 1.0;
}

/// One MAVLink mission item: what `.plan` and WPL files list after home.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MissionItem {
    pub command: u16,
    pub frame: u8,
    /// param1..param7; param4 (yaw) NaN: unchanged.
    pub params: [f64; 7],
}

impl Mission {
    /// Its MAVLink items: take-off to H (before take-off only), the speed set to v_UAV, one
    /// waypoint per hover point holding for its hover time, return to launch. Altitudes are
    /// relative to home.
    pub(crate) fn items(&self) -> Vec<MissionItem> {
        let takeoff = self.departure.is_none().then_some(MissionItem {
            command: mavlink::NAV_TAKEOFF,
            frame: mavlink::FRAME_GLOBAL_RELATIVE_ALT,
            params: [
                0.0,
                0.0,
                0.0,
                f64::NAN,
                self.home.latitude_deg,
                self.home.longitude_deg,
                self.height_m,
            ],
        });
        let speed = MissionItem {
            command: mavlink::DO_CHANGE_SPEED,
            frame: mavlink::FRAME_MISSION,
            params: [
                mavlink::SPEED_TYPE_GROUND,
                self.speed_mps,
                -1.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
        };
        let waypoints = self.hover_points.iter().map(|point| MissionItem {
            command: mavlink::NAV_WAYPOINT,
            frame: mavlink::FRAME_GLOBAL_RELATIVE_ALT,
            params: [
                point.hover_s,
                0.0,
                0.0,
                f64::NAN,
                point.position.latitude_deg,
                point.position.longitude_deg,
                self.height_m,
            ],
        });
        let home = MissionItem {
            command: mavlink::NAV_RETURN_TO_LAUNCH,
            frame: mavlink::FRAME_MISSION,
            params: [0.0; 7],
        };
        takeoff
            .into_iter()
            .chain([speed])
            .chain(waypoints)
            .chain([home])
            .collect()
    }
}

#[cfg(test)]
mod tests;
