//! PX4's local frame against the planner's. PX4 flies in north-east-down metres about its EKF
//! origin (`ref_lat`, `ref_lon`, `ref_alt`, projected with `px4-aeqd`); the planner plans in
//! east-north metres about its datum with its own geodesy, at `height_m` above the datum. A
//! position goes through latitude/longitude between the two, so the EKF origin may move (a
//! reset) without moving the mission.

use crate::geo::{Datum, GeoError, Geodesy};
use crate::px4::messages::VehicleLocalPosition;

/// The EKF origin of one `vehicle_local_position`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Px4Origin {
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    pub altitude_m: f64,
}

impl Px4Origin {
    /// The origin `position` states, when it states one (`xy_global`, `z_global`).
    pub fn of(position: &VehicleLocalPosition) -> Option<Self> {
        (position.xy_global && position.z_global).then_some(Self {
            latitude_deg: position.ref_lat,
            longitude_deg: position.ref_lon,
            altitude_m: f64::from(position.ref_alt),
        })
    }

    /// As a datum whose planar frame is PX4's (east, north about the origin).
    pub fn datum(&self) -> Result<Datum, GeoError> {
        Datum::new(
            self.latitude_deg,
            self.longitude_deg,
            self.altitude_m,
            Geodesy::Px4Aeqd,
        )
    }
}

/// A position in the planner's frame: east and north of the datum, and the height above it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerPosition {
    pub x_m: f64,
    pub y_m: f64,
    pub height_m: f64,
}

/// The planner's position of PX4's NED `(north, east, down)` about `origin`.
pub(crate) fn to_planner(
    planner: &Datum,
    origin: &Px4Origin,
    ned_m: [f64; 3],
) -> Result<PlannerPosition, GeoError> {
    let [north, east, down] = ned_m;
    let geographic = origin
        .datum()?
        .to_geographic("PX4 position", east, north, -down)?;
    let (x_m, y_m) = planner.to_local(
        "PX4 position",
        geographic.latitude_deg,
        geographic.longitude_deg,
    )?;
    Ok(PlannerPosition {
        x_m,
        y_m,
        height_m: geographic.altitude_m - planner.altitude_m,
    })
}

/// PX4's NED `(north, east, down)` about `origin` of the planner's `position`.
pub(crate) fn to_ned(
    planner: &Datum,
    origin: &Px4Origin,
    position: PlannerPosition,
) -> Result<[f64; 3], GeoError> {
    let geographic =
        planner.to_geographic("setpoint", position.x_m, position.y_m, position.height_m)?;
    let (east, north) = origin.datum()?.to_local(
        "setpoint",
        geographic.latitude_deg,
        geographic.longitude_deg,
    )?;
    Ok([north, east, origin.altitude_m - geographic.altitude_m])
}

#[cfg(test)]
mod tests {
    use super::*;

    const ORIGIN: Px4Origin = Px4Origin {
        latitude_deg: 47.397742,
        longitude_deg: 8.545594,
        altitude_m: 488.0,
    };

    #[test]
    fn with_px4_s_origin_as_the_datum_the_frames_differ_only_in_axes() {
        let planner = ORIGIN.datum().unwrap();
        let p = to_planner(&planner, &ORIGIN, [120.0, -40.0, -100.0]).unwrap();
        assert!(
            (p.x_m + 40.0).abs() < 1e-6 && (p.y_m - 120.0).abs() < 1e-6,
            "{p:?}"
        );
        assert!((p.height_m - 100.0).abs() < 1e-6);
        let ned = to_ned(&planner, &ORIGIN, p).unwrap();
        assert!((ned[0] - 120.0).abs() < 1e-6 && (ned[1] + 40.0).abs() < 1e-6);
        assert!((ned[2] + 100.0).abs() < 1e-6);
    }

    #[test]
    fn a_moved_ekf_origin_leaves_the_planner_position_where_it_was() {
        let planner = Datum::new(47.3977, 8.5456, 480.0, Geodesy::Wgs84Enu).unwrap();
        let before = to_planner(&planner, &ORIGIN, [300.0, 200.0, -95.0]).unwrap();
        // The origin moves 50 m north and 2 m up; PX4 states the same place about it.
        let moved = Px4Origin {
            latitude_deg: ORIGIN.latitude_deg + 50.0 / 111_195.0,
            altitude_m: ORIGIN.altitude_m + 2.0,
            ..ORIGIN
        };
        let ned = to_ned(&planner, &moved, before).unwrap();
        assert!((ned[0] - 250.0).abs() < 0.05, "{ned:?}");
        let after = to_planner(&planner, &moved, ned).unwrap();
        assert!((after.x_m - before.x_m).abs() < 1e-6);
        assert!((after.y_m - before.y_m).abs() < 1e-6);
        assert!((after.height_m - before.height_m).abs() < 1e-6);
        // The datum lies 8 m below PX4's origin: 95 m above the origin is 103 m above it.
        assert!((before.height_m - 103.0).abs() < 1e-6, "{before:?}");
    }
}
