//! The cost of one UAV's share of the clusters, as the allocation sees it: one `Problem` per UAV
//! over every cluster of the instance (from that UAV's state to its base), and a route as a
//! visiting order with its hover points. Costs are the spec's total AoI of the route's own
//! clusters: exact for an order (the layered DP chooses the points) or for fixed points (O(n),
//! what moves are screened with).

use crate::evaluation::{evaluate, Visit};
use crate::hover_selection::select_layered_dp;
use crate::model::Problem;
use crate::solvers::descend;

/// One UAV's share: clusters (indices into the instance) in visiting order, a hover point
/// (global candidate of the UAV's problem) per visit, and its total AoI (s).
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pub order: Vec<usize>,
    pub points: Vec<usize>,
    pub cost_s: f64,
}

/// A UAV's view of the instance.
pub struct UavProblem {
    pub problem: Problem,
}

impl UavProblem {
    /// The route visiting `order` with the best hover points (layered DP).
    pub fn route(&self, order: Vec<usize>) -> Route {
        let selected = select_layered_dp(&self.problem, &order);
        let cost_s = selected.total_aoi_s + self.problem.aoi_offset_s - self.offset_s(&order);
        Route {
            points: selected.tour.points,
            order,
            cost_s,
        }
    }

    /// The total AoI of visiting the candidates `points` in this order (s).
    pub fn fixed_points_cost_s(&self, points: &[usize]) -> f64 {
        let visits = points
            .iter()
            .map(|&p| Visit::at_candidate(&self.problem, p));
        let order: Vec<usize> = points.iter().map(|&p| self.problem.cluster_of(p)).collect();
        evaluate(&self.problem, visits).total_aoi_s + self.problem.aoi_offset_s
            - self.offset_s(&order)
    }

    /// The constant the total AoI of `order`'s clusters subtracts: tau sum N (N - 1) / 2 - A.
    /// `Problem::aoi_offset_s` holds it for every cluster; a route has only its own.
    fn offset_s(&self, order: &[usize]) -> f64 {
        self.problem.sampling_offset_s(order) - self.problem.age_on_board_s
    }

    /// `points` with `cluster` inserted where it costs least: at each position, the candidate
    /// of the shortest detour; returns the cost and the points.
    pub fn cheapest_insertion(&self, points: &[usize], cluster: usize) -> (f64, Vec<usize>) {
        let problem = &self.problem;
        let k = problem.candidates_per_cluster;
        let mut best = (f64::INFINITY, Vec::new());
        let mut candidate = Vec::with_capacity(points.len() + 1);
        for position in 0..=points.len() {
            let before = match position {
                0 => problem.departure_in_map,
                _ => problem.candidate_in_map(points[position - 1]),
            };
            let after = points
                .get(position)
                .map_or(problem.start_in_map, |&p| problem.candidate_in_map(p));
            let detour = |q: usize| {
                let at = problem.candidate_in_map(q);
                (at - before).norm() + (after - at).norm()
            };
            let point = (cluster * k..(cluster + 1) * k)
                .min_by(|&a, &b| detour(a).total_cmp(&detour(b)))
                .expect("a cluster has candidates");
            candidate.clear();
            candidate.extend_from_slice(&points[..position]);
            candidate.push(point);
            candidate.extend_from_slice(&points[position..]);
            let cost = self.fixed_points_cost_s(&candidate);
            if cost < best.0 {
                best = (cost, candidate.clone());
            }
        }
        best
    }

    /// `route` re-ordered by one descent of the local search (`solvers::descend`), if that
    /// lowers its cost.
    pub fn improve_order(&self, route: Route) -> Route {
        let points = descend(&self.problem, route.points.clone());
        let order = points.iter().map(|&p| self.problem.cluster_of(p)).collect();
        let improved = self.route(order);
        match improved.cost_s < route.cost_s {
            true => improved,
            false => route,
        }
    }
}

/// A move must gain at least this share of the cost it changes, so searches end.
pub const RELATIVE_GAIN: f64 = 1e-9;
