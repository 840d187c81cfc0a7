//! The node's view of the network: the current cluster heads, kept up to date by reports.

use std::collections::BTreeMap;

use super::messages::{ClusterReport, Point};
use crate::geo::{Datum, GeoError};
use crate::instance::{Cluster, Instance, PlanarPoint};
use crate::limits::MAX_NODE_COUNT;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    #[error("cluster {id}: position ({x}, {y}) is not finite")]
    NonFinitePosition { id: u32, x: f64, y: f64 },
    #[error(
        "cluster {id}: position ({x}, {y}) lies outside the map (|x|, |y| <= map_extent_m = \
         {extent_m} m)"
    )]
    OutsideMap {
        id: u32,
        x: f64,
        y: f64,
        extent_m: f64,
    },
    #[error("cluster {id}: node_count {count} must lie in 1..={MAX_NODE_COUNT}")]
    NodeCount { id: u32, count: u32 },
    #[error("cluster {id}: header.frame_id {got:?} is not the planning frame {expected:?}")]
    Frame {
        id: u32,
        got: String,
        expected: String,
    },
    #[error("cluster {id}: {source}")]
    Geographic { id: u32, source: GeographicError },
    #[error("cluster {id}: action {action} is neither UPSERT (0) nor REMOVE (1)")]
    Action { id: u32, action: u8 },
    #[error("cluster {id}: the set already holds max_clusters = {limit} clusters")]
    Full { id: u32, limit: usize },
}

/// The `header.frame_id` of a report or state whose position is geographic: `position.x` the
/// latitude, `position.y` the longitude (degrees, WGS-84), placed in the map through the
/// node's datum. Senders of map positions are unchanged.
pub(crate) const GEOGRAPHIC_FRAME_ID: &str = "wgs84";

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeographicError {
    #[error(
        "header.frame_id {GEOGRAPHIC_FRAME_ID:?} gives latitude/longitude, but the node has no \
         datum (parameters datum_latitude_deg, datum_longitude_deg, datum_altitude_m)"
    )]
    NoDatum,
    #[error(transparent)]
    Position(#[from] GeoError),
}

/// Whether `frame_id` is acceptable beside the planning frame `expected`: it, empty, or
/// geographic.
pub(crate) fn accepted_frame(frame_id: &str, expected: &str) -> bool {
    frame_id.is_empty() || frame_id == expected || frame_id == GEOGRAPHIC_FRAME_ID
}

/// The map position of `position` given in `frame_id` (already accepted): as it is, or, for
/// the geographic frame, latitude/longitude placed through `datum`.
pub(crate) fn map_position(
    frame_id: &str,
    position: &Point,
    datum: Option<&Datum>,
) -> Result<(f64, f64), GeographicError> {
    if frame_id != GEOGRAPHIC_FRAME_ID {
        return Ok((position.x, position.y));
    }
    let datum = datum.ok_or(GeographicError::NoDatum)?;
    Ok(datum.to_local("position", position.x, position.y)?)
}

/// Clusters by id; planning sees them in id order, so a set gives the same instance however
/// its reports arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterSet {
    clusters: BTreeMap<u32, Cluster>,
    frame_id: String,
    max_clusters: usize,
    map_extent_m: f64,
}

impl ClusterSet {
    /// An empty set of at most `max_clusters` whose reports must be in `frame_id` (an empty
    /// frame_id is taken as it) at |x|, |y| <= `map_extent_m`.
    pub fn new(frame_id: &str, max_clusters: usize, map_extent_m: f64) -> Self {
        Self {
            clusters: BTreeMap::new(),
            frame_id: frame_id.to_owned(),
            max_clusters,
            map_extent_m,
        }
    }

    /// Validates and applies a report in the map frame; whether the set changed. A bad report
    /// changes nothing.
    pub fn apply(&mut self, report: &ClusterReport) -> Result<bool, ReportError> {
        self.apply_located(report, None)
    }

    /// `apply`, placing a geographic report (`GEOGRAPHIC_FRAME_ID`) through `datum`.
    pub fn apply_located(
        &mut self,
        report: &ClusterReport,
        datum: Option<&Datum>,
    ) -> Result<bool, ReportError> {
        let id = report.cluster_id;
        let frame = &report.header.frame_id;
        if !accepted_frame(frame, &self.frame_id) {
            return Err(ReportError::Frame {
                id,
                got: frame.clone(),
                expected: self.frame_id.clone(),
            });
        }
        match report.action {
            ClusterReport::ACTION_REMOVE => Ok(self.clusters.remove(&id).is_some()),
            ClusterReport::ACTION_UPSERT => {
                let (x, y) = map_position(frame, &report.position, datum)
                    .map_err(|source| ReportError::Geographic { id, source })?;
                self.upsert(Cluster {
                    id,
                    x,
                    y,
                    node_count: report.node_count,
                })
            }
            action => Err(ReportError::Action { id, action }),
        }
    }

    /// Validates and adds or replaces `cluster`; whether the set changed.
    fn upsert(&mut self, cluster: Cluster) -> Result<bool, ReportError> {
        let Cluster {
            id,
            x,
            y,
            node_count: count,
        } = cluster;
        if !x.is_finite() || !y.is_finite() {
            return Err(ReportError::NonFinitePosition { id, x, y });
        }
        if x.abs() > self.map_extent_m || y.abs() > self.map_extent_m {
            return Err(ReportError::OutsideMap {
                id,
                x,
                y,
                extent_m: self.map_extent_m,
            });
        }
        if count == 0 || count > MAX_NODE_COUNT {
            return Err(ReportError::NodeCount { id, count });
        }
        if self.clusters.len() >= self.max_clusters && !self.clusters.contains_key(&id) {
            return Err(ReportError::Full {
                id,
                limit: self.max_clusters,
            });
        }
        Ok(self.clusters.insert(id, cluster) != Some(cluster))
    }

    /// Takes back clusters of the node's durable state, each validated as a report would be;
    /// the ones that fail (a smaller map or `max_clusters` since) are returned with why.
    pub fn restore(&mut self, clusters: &[Cluster]) -> Vec<ReportError> {
        clusters
            .iter()
            .filter_map(|&cluster| self.upsert(cluster).err())
            .collect()
    }

    /// The clusters in id order.
    pub fn clusters(&self) -> impl Iterator<Item = &Cluster> {
        self.clusters.values()
    }

    /// Forgets every cluster; whether there were any.
    pub fn clear(&mut self) -> bool {
        let had_any = !self.clusters.is_empty();
        self.clusters.clear();
        had_any
    }

    pub fn len(&self) -> usize {
        self.clusters.len()
    }

    pub fn is_empty(&self) -> bool {
        self.clusters.is_empty()
    }

    /// The planning instance for the current set, starting at `start`.
    pub fn instance(&self, start: PlanarPoint) -> Instance {
        Instance {
            datum: None,
            start,
            clusters: self.clusters.values().copied().collect(),
            uav: None,
            uavs: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::messages::{Header, Point};

    fn report(id: u32, x: f64, node_count: u32, action: u8) -> ClusterReport {
        ClusterReport {
            header: Header {
                frame_id: "map".into(),
                ..Header::default()
            },
            cluster_id: id,
            position: Point { x, y: 5.0, z: 0.0 },
            node_count,
            action,
        }
    }

    const UPSERT: u8 = ClusterReport::ACTION_UPSERT;
    const REMOVE: u8 = ClusterReport::ACTION_REMOVE;

    #[test]
    fn upsert_replace_and_remove() {
        let mut set = ClusterSet::new("map", 10, 1e6);
        assert_eq!(set.apply(&report(4, 10.0, 5, UPSERT)), Ok(true));
        assert_eq!(set.apply(&report(2, 20.0, 5, UPSERT)), Ok(true));
        assert_eq!(
            set.apply(&report(4, 10.0, 5, UPSERT)),
            Ok(false),
            "same data"
        );
        assert_eq!(set.apply(&report(4, 11.0, 5, UPSERT)), Ok(true), "moved");
        let ids: Vec<u32> = set
            .instance(PlanarPoint { x: 0.0, y: 0.0 })
            .clusters
            .iter()
            .map(|c| c.id)
            .collect();
        assert_eq!(ids, vec![2, 4]);
        assert_eq!(set.apply(&report(4, 0.0, 0, REMOVE)), Ok(true));
        assert_eq!(
            set.apply(&report(4, 0.0, 0, REMOVE)),
            Ok(false),
            "already gone"
        );
        assert_eq!(set.len(), 1);
        assert!(set.clear());
        assert!(set.is_empty());
    }

    #[test]
    fn bad_reports_change_nothing() {
        let mut set = ClusterSet::new("map", 10, 1e6);
        set.apply(&report(1, 10.0, 5, UPSERT)).unwrap();
        let before = set.clone();
        let mut wrong_frame = report(1, 99.0, 5, UPSERT);
        wrong_frame.header.frame_id = "odom".into();
        let bad = [
            report(1, f64::NAN, 5, UPSERT),
            report(1, f64::INFINITY, 5, UPSERT),
            report(1, 1e200, 5, UPSERT),
            report(1, -1.000_001e6, 5, UPSERT),
            report(1, 10.0, 0, UPSERT),
            report(1, 10.0, MAX_NODE_COUNT + 1, UPSERT),
            report(1, 10.0, 5, 7),
            wrong_frame,
        ];
        for r in bad {
            let err = set.apply(&r).unwrap_err();
            assert!(err.to_string().starts_with("cluster 1:"), "{err}");
            assert_eq!(set, before);
        }
    }

    #[test]
    fn a_full_set_takes_updates_but_no_new_clusters() {
        let mut set = ClusterSet::new("map", 2, 1e6);
        set.apply(&report(1, 10.0, 5, UPSERT)).unwrap();
        set.apply(&report(2, 10.0, 5, UPSERT)).unwrap();
        assert!(matches!(
            set.apply(&report(3, 10.0, 5, UPSERT)),
            Err(ReportError::Full { .. })
        ));
        assert_eq!(set.apply(&report(2, 20.0, 5, UPSERT)), Ok(true));
        assert_eq!(set.len(), 2);
    }

    #[test]
    fn empty_frame_means_the_planning_frame() {
        let mut set = ClusterSet::new("map", 10, 1e6);
        let mut r = report(1, 10.0, 5, UPSERT);
        r.header.frame_id.clear();
        assert_eq!(set.apply(&r), Ok(true));
    }

    #[test]
    fn geographic_reports_are_placed_through_the_datum_or_refused() {
        let datum = Datum::new(47.397742, 8.545594, 488.0, crate::geo::Geodesy::Wgs84Enu).unwrap();
        let mut set = ClusterSet::new("map", 10, 1e6);
        let geographic = |latitude_deg, longitude_deg| ClusterReport {
            header: Header {
                frame_id: GEOGRAPHIC_FRAME_ID.into(),
                ..Header::default()
            },
            position: Point {
                x: latitude_deg,
                y: longitude_deg,
                z: 0.0,
            },
            ..report(3, 0.0, 5, UPSERT)
        };
        assert_eq!(
            set.apply_located(&geographic(47.41, 8.56), Some(&datum)),
            Ok(true)
        );
        let cluster = *set.clusters().next().unwrap();
        assert!((cluster.x - 1087.336).abs() < 5e-4 && (cluster.y - 1363.034).abs() < 5e-4);
        let before = set.clone();
        for (bad, names) in [
            (set.apply(&geographic(47.41, 8.56)), "cluster 3: header.frame_id \"wgs84\" gives latitude/longitude, but the node has no datum"),
            (set.apply_located(&geographic(91.0, 8.56), Some(&datum)), "cluster 3: position: latitude_deg = 91"),
            (set.apply_located(&geographic(49.0, 8.56), Some(&datum)), "cluster 3: position lies"),
        ] {
            let message = bad.unwrap_err().to_string();
            assert!(message.starts_with(names), "{message}");
            assert_eq!(set, before);
        }
        // Removing needs no position.
        let mut remove = geographic(f64::NAN, f64::NAN);
        remove.action = REMOVE;
        assert_eq!(set.apply(&remove), Ok(true));
    }
}
