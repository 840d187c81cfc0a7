//! Evaluation of a trajectory: total and oldest-packet AoI (eqs. 14-17), mission time and energy.

use nalgebra::Point2;

use crate::model::Problem;

/// A trajectory over the candidate points: `points[g]` is the global candidate index of the g-th
/// visit; the cluster of each visit follows from the index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Tour {
    pub points: Vec<usize>,
}

impl Tour {
    /// The visiting order as cluster indices.
    pub fn order(&self, problem: &Problem) -> Vec<usize> {
        self.points.iter().map(|&p| problem.cluster_of(p)).collect()
    }

    /// The total AoI (s), the objective every solver minimises.
    pub fn total_aoi_s(&self, problem: &Problem) -> f64 {
        total_aoi_of_points_s(problem, &self.points)
    }
}

/// The total AoI (s) of visiting the global candidates `points` in this order.
pub fn total_aoi_of_points_s(problem: &Problem, points: &[usize]) -> f64 {
    evaluate(
        problem,
        points.iter().map(|&p| Visit::at_candidate(problem, p)),
    )
    .total_aoi_s
}

/// One stop of a trajectory at an arbitrary point (not necessarily a candidate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Visit {
    pub cluster: usize,
    pub point_in_map: Point2<f64>,
    pub hover_s: f64,
}

impl Visit {
    pub fn at_candidate(problem: &Problem, candidate: usize) -> Self {
        Self {
            cluster: problem.cluster_of(candidate),
            point_in_map: problem.candidate_in_map(candidate),
            hover_s: problem.candidate_hover_s[candidate],
        }
    }

    /// A stop at any point: the hover time follows from its distance to the head.
    pub fn at_point(problem: &Problem, cluster: usize, point_in_map: Point2<f64>) -> Self {
        let site = &problem.clusters[cluster];
        let horizontal_m = (point_in_map - site.head_in_map).norm();
        Self {
            cluster,
            point_in_map,
            hover_s: problem.hover_time_s_at_distance(site.node_count, horizontal_m),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    /// Sum over every packet of the mission (on board now or collected later) of its age on
    /// landing at the base (s).
    pub total_aoi_s: f64,
    /// The oldest packet's age on landing: max(A_max + T_rem, first hover to landing) (s).
    pub oldest_aoi_s: f64,
    /// From now (take-off, or the UAV's state) to landing, T_rem (s).
    pub mission_time_s: f64,
    /// Propulsion and communication energy from now to landing (J).
    pub energy_j: f64,
    /// Energy from the first hover point to landing (J).
    pub effective_energy_j: f64,
}

/// Evaluates the trajectory u -> visits... -> c0 with the spec's formulas (*Missions in
/// progress*; before take-off u = c0 and nothing is on board, the paper's case).
pub fn evaluate(problem: &Problem, visits: impl IntoIterator<Item = Visit>) -> Metrics {
    let flight_power_w = problem.power.flight_power_w(problem.speed_mps);
    let hover_power_w = problem.power.hover_power_w();
    let flight_s = |a: Point2<f64>, b: Point2<f64>| (a - b).norm() / problem.speed_mps;

    let mut weighted_s = 0.0;
    let mut packets = problem.packets_on_board;
    let mut since_first_hover_s = 0.0;
    let mut first_flight_s = 0.0;
    let mut effective_energy_j = 0.0;
    let mut previous: Option<Point2<f64>> = None;
    for visit in visits {
        let site = &problem.clusters[visit.cluster];
        let leg_s = flight_s(
            previous.unwrap_or(problem.departure_in_map),
            visit.point_in_map,
        );
        // The leg into this visit carries what was on board before it (B on the first leg).
        weighted_s += packets * leg_s;
        match previous {
            None => first_flight_s = leg_s,
            Some(_) => {
                since_first_hover_s += leg_s;
                effective_energy_j += flight_power_w * leg_s;
            }
        }
        packets += f64::from(site.node_count);
        weighted_s += packets * visit.hover_s;
        since_first_hover_s += visit.hover_s;
        let upload_s = visit.hover_s - f64::from(site.node_count) * problem.node_collection_time_s;
        effective_energy_j += hover_power_w * visit.hover_s + problem.power.comm_power_w * upload_s;
        previous = Some(visit.point_in_map);
    }
    let landing_s = flight_s(
        previous.unwrap_or(problem.departure_in_map),
        problem.start_in_map,
    );
    weighted_s += packets * landing_s;
    let mission_time_s = match previous {
        Some(_) => {
            since_first_hover_s += landing_s;
            effective_energy_j += flight_power_w * landing_s;
            first_flight_s + since_first_hover_s
        }
        // Nothing left to visit: straight to the base.
        None => {
            first_flight_s = landing_s;
            landing_s
        }
    };
    // Packets already on board are older than any collected from now on, if there are any.
    let oldest_on_board_s = if problem.packets_on_board > 0.0 {
        problem.oldest_age_on_board_s + mission_time_s
    } else {
        0.0
    };
    Metrics {
        total_aoi_s: weighted_s - problem.aoi_offset_s,
        oldest_aoi_s: since_first_hover_s.max(oldest_on_board_s),
        mission_time_s,
        energy_j: effective_energy_j + flight_power_w * first_flight_s,
        effective_energy_j,
    }
}

/// `evaluate` for a trajectory that may leave clusters of `problem` out (an energy budget
/// skipped them): their packets are not part of the mission, so neither is their sampling
/// offset. Over every cluster it is `evaluate`, to the bit.
pub fn evaluate_some(problem: &Problem, visits: &[Visit]) -> Metrics {
    let mut metrics = evaluate(problem, visits.iter().copied());
    if visits.len() < problem.cluster_count() {
        metrics.total_aoi_s += problem.sampling_offset_s(&skipped_clusters(problem, visits));
    }
    metrics
}

/// The clusters of `problem` that `visits` leave out, in index order.
pub(crate) fn skipped_clusters(problem: &Problem, visits: &[Visit]) -> Vec<usize> {
    let mut visited = vec![false; problem.cluster_count()];
    for visit in visits {
        visited[visit.cluster] = true;
    }
    (0..problem.cluster_count())
        .filter(|&c| !visited[c])
        .collect()
}

/// When the UAV reaches each visit, counted from now (take-off, or the UAV's state) (s).
pub(crate) fn arrival_times_s(problem: &Problem, visits: &[Visit]) -> Vec<f64> {
    let mut clock_s = 0.0;
    let mut position = problem.departure_in_map;
    visits
        .iter()
        .map(|visit| {
            clock_s += (visit.point_in_map - position).norm() / problem.speed_mps;
            let arrival_s = clock_s;
            clock_s += visit.hover_s;
            position = visit.point_in_map;
            arrival_s
        })
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::instance::{Cluster, Instance, PlanarPoint, UavState};
    use crate::params::Params;

    /// The spec's worked example: three clusters around the base at the origin.
    pub(crate) fn worked_example() -> Instance {
        let cluster = |id, x, y, node_count| Cluster {
            id,
            x,
            y,
            node_count,
        };
        Instance {
            datum: None,
            start: PlanarPoint { x: 0.0, y: 0.0 },
            clusters: vec![
                cluster(0, 1000.0, 0.0, 10),
                cluster(1, 1000.0, 1000.0, 20),
                cluster(2, 0.0, 1000.0, 30),
            ],
            uav: None,
            uavs: None,
        }
    }

    #[test]
    fn single_visit_by_hand() {
        let instance = Instance {
            datum: None,
            start: PlanarPoint { x: 0.0, y: 0.0 },
            clusters: vec![Cluster {
                id: 4,
                x: 300.0,
                y: 400.0,
                node_count: 10,
            }],
            uav: None,
            uavs: None,
        };
        let problem = Problem::new(&instance, &Params::default()).unwrap();
        let head = Point2::new(300.0, 400.0);
        let visit = Visit::at_point(&problem, 0, head);
        // T_hov = 10 * 0.1 + 10 * 5e6 / 16.7738e6; return flight 500 m at 15 m/s.
        let hover_s = 1.0 + 50.0 / 16.7738;
        assert!((visit.hover_s - hover_s).abs() < 1e-4);
        let metrics = evaluate(&problem, [visit]);
        let return_s = 500.0 / 15.0;
        let total = 10.0 * (visit.hover_s + return_s) - 0.1 * 45.0;
        assert!((metrics.total_aoi_s - total).abs() < 1e-9);
        assert!((metrics.oldest_aoi_s - (visit.hover_s + return_s)).abs() < 1e-9);
        assert!((metrics.mission_time_s - (visit.hover_s + 2.0 * return_s)).abs() < 1e-9);
        let p_fly = problem.power.flight_power_w(15.0);
        let effective = p_fly * return_s + 219.82 * visit.hover_s + 0.1 * (visit.hover_s - 1.0);
        assert!((metrics.effective_energy_j - effective).abs() < 1e-6);
        assert!((metrics.energy_j - effective - p_fly * return_s).abs() < 1e-6);
    }

    /// The spec's mission in progress: the worked example's clusters, the UAV at (1500, 500)
    /// with 15 packets whose ages sum to 3000 s (the oldest 400 s).
    pub(crate) fn worked_example_in_flight() -> Instance {
        Instance {
            datum: None,
            uav: Some(UavState {
                x: 1500.0,
                y: 500.0,
                packets_on_board: 15,
                age_on_board_s: 3000.0,
                oldest_age_on_board_s: 400.0,
                energy_budget_j: None,
            }),
            ..worked_example()
        }
    }

    #[test]
    fn empty_trajectory_is_all_zero_before_take_off() {
        let mut instance = worked_example();
        instance.clusters.clear();
        let problem = Problem::new(&instance, &Params::default()).unwrap();
        assert_eq!(evaluate(&problem, []), Metrics::default());
    }

    #[test]
    fn in_flight_without_clusters_the_uav_flies_home() {
        let mut instance = worked_example_in_flight();
        instance.clusters.clear();
        let problem = Problem::new(&instance, &Params::default()).unwrap();
        let metrics = evaluate(&problem, []);
        let home_s = (1500.0f64.powi(2) + 500.0f64.powi(2)).sqrt() / 15.0;
        assert!((metrics.total_aoi_s - (3000.0 + 15.0 * home_s)).abs() < 1e-9);
        assert!((metrics.mission_time_s - home_s).abs() < 1e-12);
        assert!((metrics.oldest_aoi_s - (400.0 + home_s)).abs() < 1e-9);
        let flight_power_w = problem.power.flight_power_w(15.0);
        assert!((metrics.energy_j - flight_power_w * home_s).abs() < 1e-9);
        assert_eq!(metrics.effective_energy_j, 0.0);
    }

    #[test]
    fn in_flight_by_hand() {
        // One cluster at the head, UAV at (300, 0) carrying B = 4 packets aged 50 s in all.
        let instance = Instance {
            datum: None,
            start: PlanarPoint { x: 0.0, y: 0.0 },
            clusters: vec![Cluster {
                id: 1,
                x: 300.0,
                y: 400.0,
                node_count: 10,
            }],
            uav: Some(UavState {
                x: 300.0,
                y: 0.0,
                packets_on_board: 4,
                age_on_board_s: 50.0,
                oldest_age_on_board_s: 20.0,
                energy_budget_j: None,
            }),
            uavs: None,
        };
        let problem = Problem::new(&instance, &Params::default()).unwrap();
        let visit = Visit::at_point(&problem, 0, Point2::new(300.0, 400.0));
        let (out_s, home_s) = (400.0 / 15.0, 500.0 / 15.0);
        let metrics = evaluate(&problem, [visit]);
        let total = 50.0 + 4.0 * out_s + 14.0 * (visit.hover_s + home_s) - 0.1 * 45.0;
        assert!((metrics.total_aoi_s - total).abs() < 1e-9);
        let remaining_s = out_s + visit.hover_s + home_s;
        assert!((metrics.mission_time_s - remaining_s).abs() < 1e-9);
        assert!((metrics.oldest_aoi_s - (20.0 + remaining_s)).abs() < 1e-9);
        assert_eq!(arrival_times_s(&problem, &[visit]), vec![out_s]);
    }

    #[test]
    fn arrival_times_follow_the_schedule() {
        let problem = Problem::new(&worked_example(), &Params::default()).unwrap();
        let visits: Vec<Visit> = (0..3)
            .map(|m| Visit::at_point(&problem, m, problem.clusters[m].head_in_map))
            .collect();
        let arrivals = arrival_times_s(&problem, &visits);
        assert!((arrivals[0] - 1000.0 / 15.0).abs() < 1e-9);
        assert!((arrivals[1] - (2000.0 / 15.0 + visits[0].hover_s)).abs() < 1e-9);
        let metrics = evaluate(&problem, visits.iter().copied());
        let end = arrivals[2] + visits[2].hover_s + 1000.0 / 15.0;
        assert!((metrics.mission_time_s - end).abs() < 1e-9);
    }
}
