//! The node's view of the network: the current cluster heads, kept up to date by reports.

use std::collections::BTreeMap;

use super::messages::ClusterReport;
use crate::instance::{Cluster, Instance, PlanarPoint};
use crate::limits::MAX_NODE_COUNT;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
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
    #[error("cluster {id}: action {action} is neither UPSERT (0) nor REMOVE (1)")]
    Action { id: u32, action: u8 },
    #[error("cluster {id}: the set already holds max_clusters = {limit} clusters")]
    Full { id: u32, limit: usize },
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

    /// Validates and applies a report; whether the set changed. A bad report changes nothing.
    pub fn apply(&mut self, report: &ClusterReport) -> Result<bool, ReportError> {
        let id = report.cluster_id;
        let frame = &report.header.frame_id;
        if !frame.is_empty() && *frame != self.frame_id {
            return Err(ReportError::Frame {
                id,
                got: frame.clone(),
                expected: self.frame_id.clone(),
            });
        }
        match report.action {
            ClusterReport::ACTION_REMOVE => Ok(self.clusters.remove(&id).is_some()),
            ClusterReport::ACTION_UPSERT => self.upsert(Cluster {
                id,
                x: report.position.x,
                y: report.position.y,
                node_count: report.node_count,
            }),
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
}
