//! Geographic coordinates (`docs/MODEL.md`, *Geographic coordinates*): a datum anchors the
//! planar frame (x east, y north, metres) at a WGS-84 latitude/longitude, and a projection says
//! what the frame is: the WGS-84 tangent plane (`wgs84-enu`) or PX4's local frame (`px4-aeqd`).
//! Both directions are exact inverses of each other, within 100 km of the datum.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Positions farther than this from the datum are refused: the projections are meant for a
/// site, not a continent.
const MAX_DISTANCE_FROM_DATUM_M: f64 = 100_000.0;

/// The datum's altitude above mean sea level must lie in this range (m): from below the Dead
/// Sea to above every airfield.
const DATUM_ALTITUDE_RANGE_M: (f64, f64) = (-1_000.0, 9_000.0);

/// The sphere of PX4's `map_projection` (`CONSTANTS_RADIUS_OF_EARTH`, m).
const PX4_EARTH_RADIUS_M: f64 = 6_371_000.0;

/// What the planar frame is, given its datum.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Geodesy {
    /// East and north on the plane tangent to the WGS-84 ellipsoid at the datum.
    #[default]
    Wgs84Enu,
    /// PX4's local frame: the azimuthal equidistant projection of a sphere of radius
    /// `PX4_EARTH_RADIUS_M` centred on the datum, as PX4's `MapProjection` computes it.
    Px4Aeqd,
}

impl Geodesy {
    const NAMES: [&'static str; 2] = ["wgs84-enu", "px4-aeqd"];

    pub fn name(self) -> &'static str {
        match self {
            Geodesy::Wgs84Enu => Self::NAMES[0],
            Geodesy::Px4Aeqd => Self::NAMES[1],
        }
    }
}

impl fmt::Display for Geodesy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Geodesy {
    type Err = GeoError;

    fn from_str(text: &str) -> Result<Self, GeoError> {
        match text {
            "wgs84-enu" => Ok(Geodesy::Wgs84Enu),
            "px4-aeqd" => Ok(Geodesy::Px4Aeqd),
            other => Err(GeoError::UnknownGeodesy(other.to_owned())),
        }
    }
}

/// A WGS-84 position; the altitude is above mean sea level (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GeoPoint {
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    pub altitude_m: f64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeoError {
    #[error("{what}: latitude_deg = {value}: must be a finite number in -90..=90")]
    Latitude { what: String, value: f64 },
    #[error("{what}: longitude_deg = {value}: must be a finite number in -180..=180")]
    Longitude { what: String, value: f64 },
    #[error(
        "{what}: altitude_m = {value}: must be a finite number in {}..={} m (above mean sea \
         level)", DATUM_ALTITUDE_RANGE_M.0, DATUM_ALTITUDE_RANGE_M.1
    )]
    Altitude { what: String, value: f64 },
    #[error("{what}: x = {x}, y = {y}: must be finite")]
    NotFinite { what: String, x: f64, y: f64 },
    #[error(
        "{what} lies {distance_m:.0} m from the datum: beyond the projection's valid range \
         ({MAX_DISTANCE_FROM_DATUM_M} m)"
    )]
    OutOfRange { what: String, distance_m: f64 },
    #[error("unknown geodesy `{0}`: expected wgs84-enu or px4-aeqd")]
    UnknownGeodesy(String),
    #[error("datum `{0}`: expected LAT,LON,ALT (degrees, degrees, metres above mean sea level)")]
    DatumText(String),
}

/// The anchor of the planar frame: the latitude and longitude (degrees, WGS-84) and the
/// altitude above mean sea level (m) of its origin on the ground, and its projection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Datum {
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    pub altitude_m: f64,
    #[serde(default)]
    pub geodesy: Geodesy,
}

impl Datum {
    /// A checked datum.
    pub fn new(
        latitude_deg: f64,
        longitude_deg: f64,
        altitude_m: f64,
        geodesy: Geodesy,
    ) -> Result<Self, GeoError> {
        let datum = Self {
            latitude_deg,
            longitude_deg,
            altitude_m,
            geodesy,
        };
        datum.validate()?;
        Ok(datum)
    }

    /// `LAT,LON,ALT`, as the CLI takes it.
    pub fn parse(text: &str, geodesy: Geodesy) -> Result<Self, GeoError> {
        let numbers: Vec<f64> = text
            .split(',')
            .map(|part| part.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| GeoError::DatumText(text.to_owned()))?;
        match numbers[..] {
            [latitude_deg, longitude_deg, altitude_m] => {
                Self::new(latitude_deg, longitude_deg, altitude_m, geodesy)
            }
            _ => Err(GeoError::DatumText(text.to_owned())),
        }
    }

    pub fn validate(&self) -> Result<(), GeoError> {
        check_latitude_longitude("datum", self.latitude_deg, self.longitude_deg)?;
        let (low, high) = DATUM_ALTITUDE_RANGE_M;
        if !(low..=high).contains(&self.altitude_m) {
            return Err(GeoError::Altitude {
                what: "datum".to_owned(),
                value: self.altitude_m,
            });
        }
        Ok(())
    }

    /// The planar position (x east, y north, m) of the geographic position `(latitude_deg,
    /// longitude_deg)`; `what` names it in errors.
    pub fn to_local(
        &self,
        what: &str,
        latitude_deg: f64,
        longitude_deg: f64,
    ) -> Result<(f64, f64), GeoError> {
        check_latitude_longitude(what, latitude_deg, longitude_deg)?;
        let (x, y) = match self.geodesy {
            Geodesy::Wgs84Enu => self.enu_of(latitude_deg.to_radians(), longitude_deg.to_radians()),
            Geodesy::Px4Aeqd => self.px4_project(latitude_deg, longitude_deg),
        };
        let distance_m = x.hypot(y);
        if distance_m.is_nan() || distance_m > MAX_DISTANCE_FROM_DATUM_M {
            return Err(GeoError::OutOfRange {
                what: what.to_owned(),
                distance_m,
            });
        }
        Ok((x, y))
    }

    /// The geographic position of the planar point `(x, y)` at `height_m` above the datum
    /// (its altitude: the datum's plus `height_m`); `what` names it in errors.
    pub fn to_geographic(
        self,
        what: &str,
        x: f64,
        y: f64,
        height_m: f64,
    ) -> Result<GeoPoint, GeoError> {
        if !x.is_finite() || !y.is_finite() {
            return Err(GeoError::NotFinite {
                what: what.to_owned(),
                x,
                y,
            });
        }
        let distance_m = x.hypot(y);
        if distance_m > MAX_DISTANCE_FROM_DATUM_M {
            return Err(GeoError::OutOfRange {
                what: what.to_owned(),
                distance_m,
            });
        }
        let (latitude_deg, longitude_deg) = match self.geodesy {
            Geodesy::Wgs84Enu => self.enu_inverse(x, y),
            Geodesy::Px4Aeqd => self.px4_reproject(x, y),
        };
        Ok(GeoPoint {
            latitude_deg,
            longitude_deg: wrap_longitude_deg(longitude_deg),
            altitude_m: self.altitude_m + height_m,
        })
    }

    /// East and north of (lat, lon) (radians) at the datum's height, in the tangent frame.
    fn enu_of(&self, latitude_rad: f64, longitude_rad: f64) -> (f64, f64) {
        let (east, north, _up) = map_3d::geodetic2enu(
            latitude_rad,
            longitude_rad,
            self.altitude_m,
            self.latitude_deg.to_radians(),
            self.longitude_deg.to_radians(),
            self.altitude_m,
            map_3d::Ellipsoid::WGS84,
        );
        (east, north)
    }

    /// The (lat, lon) in degrees at the datum's height whose east/north are `(x, y)`. The
    /// tangent plane's point `(x, y, 0)` lies above that height, so `map_3d`'s inverse only
    /// starts the search; Newton's method on the forward map finishes it (to 1e-9 m).
    fn enu_inverse(&self, x: f64, y: f64) -> (f64, f64) {
        let (mut latitude_rad, mut longitude_rad, _) = map_3d::enu2geodetic(
            x,
            y,
            0.0,
            self.latitude_deg.to_radians(),
            self.longitude_deg.to_radians(),
            self.altitude_m,
            map_3d::Ellipsoid::WGS84,
        );
        // About 6 mm on the ground: small against the 100 km range, large against rounding.
        const STEP_RAD: f64 = 1e-9;
        for _ in 0..8 {
            let (east, north) = self.enu_of(latitude_rad, longitude_rad);
            let (residual_east, residual_north) = (x - east, y - north);
            if residual_east.hypot(residual_north) < 1e-9 {
                break;
            }
            let (east_dlat, north_dlat) = self.enu_of(latitude_rad + STEP_RAD, longitude_rad);
            let (east_dlon, north_dlon) = self.enu_of(latitude_rad, longitude_rad + STEP_RAD);
            let (a, c) = (
                (east_dlat - east) / STEP_RAD,
                (north_dlat - north) / STEP_RAD,
            );
            let (b, d) = (
                (east_dlon - east) / STEP_RAD,
                (north_dlon - north) / STEP_RAD,
            );
            let determinant = a * d - b * c;
            latitude_rad += (d * residual_east - b * residual_north) / determinant;
            longitude_rad += (a * residual_north - c * residual_east) / determinant;
        }
        (latitude_rad.to_degrees(), longitude_rad.to_degrees())
    }

    /// PX4's `MapProjection::project` (in double precision): (x east, y north) of (lat, lon)
    /// in degrees. PX4's own x is north and y east.
    fn px4_project(&self, latitude_deg: f64, longitude_deg: f64) -> (f64, f64) {
        let (reference_sin, reference_cos) = self.latitude_deg.to_radians().sin_cos();
        let (sin_lat, cos_lat) = latitude_deg.to_radians().sin_cos();
        let delta_lon = longitude_deg.to_radians() - self.longitude_deg.to_radians();
        let cos_d_lon = delta_lon.cos();
        let arg = (reference_sin * sin_lat + reference_cos * cos_lat * cos_d_lon).clamp(-1.0, 1.0);
        let c = arg.acos();
        let k = if c.abs() > 0.0 { c / c.sin() } else { 1.0 };
        let north = k * (reference_cos * sin_lat - reference_sin * cos_lat * cos_d_lon);
        let east = k * cos_lat * delta_lon.sin();
        (east * PX4_EARTH_RADIUS_M, north * PX4_EARTH_RADIUS_M)
    }

    /// PX4's `MapProjection::reproject`: (lat, lon) in degrees of (x east, y north).
    fn px4_reproject(&self, x: f64, y: f64) -> (f64, f64) {
        let (north_rad, east_rad) = (y / PX4_EARTH_RADIUS_M, x / PX4_EARTH_RADIUS_M);
        let c = north_rad.hypot(east_rad);
        if c.abs() == 0.0 {
            return (self.latitude_deg, self.longitude_deg);
        }
        let (reference_sin, reference_cos) = self.latitude_deg.to_radians().sin_cos();
        let (sin_c, cos_c) = c.sin_cos();
        let arg = (cos_c * reference_sin + north_rad * sin_c * reference_cos / c).clamp(-1.0, 1.0);
        let latitude_rad = arg.asin();
        let longitude_rad = self.longitude_deg.to_radians()
            + (east_rad * sin_c)
                .atan2(c * reference_cos * cos_c - north_rad * reference_sin * sin_c);
        (latitude_rad.to_degrees(), longitude_rad.to_degrees())
    }
}

fn check_latitude_longitude(
    what: &str,
    latitude_deg: f64,
    longitude_deg: f64,
) -> Result<(), GeoError> {
    if !(-90.0..=90.0).contains(&latitude_deg) {
        return Err(GeoError::Latitude {
            what: what.to_owned(),
            value: latitude_deg,
        });
    }
    if !(-180.0..=180.0).contains(&longitude_deg) {
        return Err(GeoError::Longitude {
            what: what.to_owned(),
            value: longitude_deg,
        });
    }
    Ok(())
}

/// The same meridian, in -180..=180.
fn wrap_longitude_deg(longitude_deg: f64) -> f64 {
    if (-180.0..=180.0).contains(&longitude_deg) {
        longitude_deg
    } else {
        (longitude_deg + 180.0).rem_euclid(360.0) - 180.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spec's example datum: PX4's default simulated home.
    fn zurich(geodesy: Geodesy) -> Datum {
        Datum::new(47.397742, 8.545594, 488.0, geodesy).unwrap()
    }

    fn metres_between(datum: &Datum, a: GeoPoint, b: GeoPoint) -> f64 {
        let (ax, ay) = datum
            .to_local("a", a.latitude_deg, a.longitude_deg)
            .unwrap();
        let (bx, by) = datum
            .to_local("b", b.latitude_deg, b.longitude_deg)
            .unwrap();
        (ax - bx).hypot(ay - by)
    }

    #[test]
    fn the_spec_worked_example_in_both_projections_and_directions() {
        let enu = zurich(Geodesy::Wgs84Enu);
        let px4 = zurich(Geodesy::Px4Aeqd);
        let on_enu = enu.to_geographic("p", 1500.0, 3000.0, 0.0).unwrap();
        let on_px4 = px4.to_geographic("p", 1500.0, 3000.0, 0.0).unwrap();
        for (got, want) in [
            (on_enu.latitude_deg, 47.424721759),
            (on_enu.longitude_deg, 8.565472882),
            (on_px4.latitude_deg, 47.424719920),
            (on_px4.longitude_deg, 8.565532893),
        ] {
            assert!((got - want).abs() < 1e-9, "{got} != {want}");
        }
        let apart = metres_between(&enu, on_enu, on_px4);
        assert!((apart - 4.5).abs() < 0.05, "{apart} m");
        let far_enu = enu.to_geographic("p", 3000.0, 3000.0, 0.0).unwrap();
        let far_px4 = px4.to_geographic("p", 3000.0, 3000.0, 0.0).unwrap();
        let apart = metres_between(&enu, far_enu, far_px4);
        assert!((apart - 9.1).abs() < 0.05, "{apart} m");

        for (datum, want) in [(enu, (1087.336, 1363.034)), (px4, (1084.064, 1363.128))] {
            let (x, y) = datum.to_local("p", 47.41, 8.56).unwrap();
            assert!(
                (x - want.0).abs() < 5e-4 && (y - want.1).abs() < 5e-4,
                "{x}, {y}"
            );
        }
    }

    #[test]
    fn local_to_geographic_and_back_is_below_a_millimetre_up_to_50_km() {
        for geodesy in [Geodesy::Wgs84Enu, Geodesy::Px4Aeqd] {
            for datum in [
                zurich(geodesy),
                Datum::new(-33.9, 151.2, 10.0, geodesy).unwrap(),
                Datum::new(78.2, 15.6, 0.0, geodesy).unwrap(),
                Datum::new(0.1, 179.9, 0.0, geodesy).unwrap(),
            ] {
                for radius_m in [0.0, 1.0, 1_000.0, 10_000.0, 50_000.0] {
                    for step in 0..16 {
                        let angle = f64::from(step) * std::f64::consts::PI / 8.0;
                        let (x, y) = (radius_m * angle.cos(), radius_m * angle.sin());
                        let point = datum.to_geographic("p", x, y, 50.0).unwrap();
                        assert_eq!(point.altitude_m, datum.altitude_m + 50.0);
                        let (back_x, back_y) = datum
                            .to_local("p", point.latitude_deg, point.longitude_deg)
                            .unwrap();
                        let error_m = (back_x - x).hypot(back_y - y);
                        assert!(
                            error_m < 1e-3,
                            "{geodesy} {datum:?} ({x}, {y}): {error_m} m"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn bad_positions_and_datums_are_refused_by_name() {
        let datum = zurich(Geodesy::Wgs84Enu);
        let refused = [
            datum.to_local("clusters[2]", 91.0, 8.5).unwrap_err(),
            datum.to_local("clusters[2]", f64::NAN, 8.5).unwrap_err(),
            datum.to_local("start", 47.4, 181.0).unwrap_err(),
            datum.to_local("clusters[7]", 48.5, 8.5).unwrap_err(),
            datum
                .to_geographic("waypoint 3", 1e6, 0.0, 0.0)
                .unwrap_err(),
            datum
                .to_geographic("waypoint 3", f64::NAN, 0.0, 0.0)
                .unwrap_err(),
            Datum::new(47.0, 8.0, f64::NAN, Geodesy::Px4Aeqd).unwrap_err(),
            Datum::parse("47.0,8.0", Geodesy::Wgs84Enu).unwrap_err(),
            "utm".parse::<Geodesy>().unwrap_err(),
        ];
        let texts: Vec<String> = refused.iter().map(ToString::to_string).collect();
        for (text, names) in texts.iter().zip([
            "clusters[2]: latitude_deg = 91",
            "clusters[2]: latitude_deg = NaN",
            "start: longitude_deg = 181",
            "clusters[7] lies",
            "waypoint 3 lies 1000000 m",
            "waypoint 3: x = NaN",
            "datum: altitude_m = NaN",
            "datum `47.0,8.0`",
            "unknown geodesy `utm`",
        ]) {
            assert!(text.contains(names), "{text:?} does not name {names:?}");
        }
        assert_eq!(
            Datum::parse(" 47.5, 8.25 ,400", Geodesy::Px4Aeqd).unwrap(),
            Datum::new(47.5, 8.25, 400.0, Geodesy::Px4Aeqd).unwrap()
        );
    }

    #[test]
    fn longitudes_stay_in_range_across_the_antimeridian() {
        let datum = Datum::new(0.0, 179.99, 0.0, Geodesy::Wgs84Enu).unwrap();
        let east = datum.to_geographic("p", 5_000.0, 0.0, 0.0).unwrap();
        assert!((-180.0..=180.0).contains(&east.longitude_deg));
        assert!(east.longitude_deg < 0.0, "{}", east.longitude_deg);
    }
}
