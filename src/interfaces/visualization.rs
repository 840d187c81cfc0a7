//! What RViz and Foxglove draw for a plan: the route as a `nav_msgs/Path`, and markers for the
//! hover disks, the hover points and the route.

use super::messages::{
    ColorRgba, Header, Marker, MarkerArray, Path, Point, Pose, PoseStamped, Vector3,
};
use crate::instance::Instance;
use crate::plan::Plan;

/// Height of the translucent disk drawn for each hover region (m).
const DISK_THICKNESS_M: f64 = 2.0;
/// Diameter of the sphere drawn at each hover point (m).
const HOVER_POINT_SIZE_M: f64 = 40.0;
/// Width of the route line (m).
const ROUTE_WIDTH_M: f64 = 10.0;

/// The flight as poses: start (or, in flight, the departure), every hover point in order, then
/// the landing at start.
pub fn path(plan: &Plan, header: &Header) -> Path {
    let poses = route(plan)
        .map(|position| PoseStamped {
            header: header.clone(),
            pose: Pose {
                position,
                ..Pose::default()
            },
        })
        .collect();
    Path {
        header: header.clone(),
        poses,
    }
}

fn route(plan: &Plan) -> impl Iterator<Item = Point> + '_ {
    let point = |p: &crate::plan::Position| Point {
        x: p.x,
        y: p.y,
        z: p.z,
    };
    let start = point(&plan.start);
    let stops = plan.waypoints.iter().map(|w| Point {
        x: w.x,
        y: w.y,
        z: w.z,
    });
    // Before take-off an empty plan has no route; in flight it is the way home.
    let flies = !plan.waypoints.is_empty() || plan.departure.is_some();
    std::iter::once(plan.departure.as_ref().map_or(start, point))
        .chain(stops)
        .chain(flies.then_some(start))
}

/// Markers for a plan over `instance` with hover radius `hover_radius_m`: a DELETEALL that
/// clears the previous plan's, one disk per cluster, the hover points, the route.
pub fn markers(
    plan: &Plan,
    instance: &Instance,
    hover_radius_m: Option<f64>,
    header: &Header,
) -> MarkerArray {
    let marker = |id: i32, r#type: i32| Marker {
        header: header.clone(),
        ns: "uav_aoi_plan".into(),
        id,
        r#type,
        action: Marker::ADD,
        pose: Pose::default(),
        ..Marker::default()
    };
    let mut markers = vec![Marker {
        action: Marker::DELETEALL,
        ..marker(0, 0)
    }];
    if let Some(radius_m) = hover_radius_m {
        for (i, cluster) in instance.clusters.iter().enumerate() {
            markers.push(Marker {
                pose: Pose {
                    position: Point {
                        x: cluster.x,
                        y: cluster.y,
                        z: 0.0,
                    },
                    ..Pose::default()
                },
                scale: Vector3 {
                    x: 2.0 * radius_m,
                    y: 2.0 * radius_m,
                    z: DISK_THICKNESS_M,
                },
                color: ColorRgba {
                    r: 0.2,
                    g: 0.6,
                    b: 1.0,
                    a: 0.25,
                },
                ..marker(1 + i as i32, Marker::CYLINDER)
            });
        }
    }
    let next_id = markers.len() as i32;
    markers.push(Marker {
        scale: Vector3 {
            x: HOVER_POINT_SIZE_M,
            y: HOVER_POINT_SIZE_M,
            z: HOVER_POINT_SIZE_M,
        },
        color: ColorRgba {
            r: 1.0,
            g: 0.5,
            b: 0.0,
            a: 1.0,
        },
        points: route(plan).skip(1).take(plan.waypoints.len()).collect(),
        ..marker(next_id, Marker::SPHERE_LIST)
    });
    markers.push(Marker {
        scale: Vector3 {
            x: ROUTE_WIDTH_M,
            ..Vector3::default()
        },
        color: ColorRgba {
            r: 0.1,
            g: 0.9,
            b: 0.3,
            a: 1.0,
        },
        points: route(plan).collect(),
        ..marker(next_id + 1, Marker::LINE_STRIP)
    });
    MarkerArray { markers }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::tests::{worked_example, worked_example_in_flight};
    use crate::plan::Planner;
    use crate::progress::Progress;
    use crate::Params;

    #[test]
    fn path_and_markers_follow_the_plan() {
        let instance = worked_example();
        let plan = Planner::new(Params::default())
            .unwrap()
            .plan(&instance, &Progress::hidden())
            .unwrap()
            .into_single()
            .unwrap();
        let header = Header::default();
        let path = path(&plan, &header);
        assert_eq!(path.poses.len(), plan.waypoints.len() + 2);
        assert_eq!(path.poses[1].pose.position.x, plan.waypoints[0].x);
        assert_eq!(path.poses.first(), path.poses.last());
        let markers = markers(&plan, &instance, Some(440.0), &header);
        // DELETEALL, three disks, hover points, route.
        assert_eq!(markers.markers.len(), 1 + 3 + 2);
        assert_eq!(markers.markers[0].action, Marker::DELETEALL);
        assert_eq!(markers.markers[4].points.len(), 3);
        assert_eq!(markers.markers[5].points.len(), 5);
        let ids: std::collections::HashSet<i32> = markers.markers.iter().map(|m| m.id).collect();
        assert_eq!(ids.len(), markers.markers.len(), "ids are unique");
    }

    #[test]
    fn in_flight_the_path_starts_at_the_uav_and_lands_at_the_base() {
        let planner = Planner::new(Params::default()).unwrap();
        let mut instance = worked_example_in_flight();
        let plan = planner
            .plan(&instance, &Progress::hidden())
            .unwrap()
            .into_single()
            .unwrap();
        let poses = path(&plan, &Header::default()).poses;
        assert_eq!(poses.len(), plan.waypoints.len() + 2);
        assert_eq!(
            (poses[0].pose.position.x, poses[0].pose.position.y),
            (1500.0, 500.0)
        );
        let last = poses.last().unwrap().pose.position;
        assert_eq!((last.x, last.y), (0.0, 0.0));
        // Nothing left to collect: the way home.
        instance.clusters.clear();
        let home = planner
            .plan(&instance, &Progress::hidden())
            .unwrap()
            .into_single()
            .unwrap();
        assert_eq!(path(&home, &Header::default()).poses.len(), 2);
    }
}
