//! The cost of one UAV's share of the clusters, as the allocation sees it: one `Problem` per UAV
//! over every cluster of the instance (from that UAV's state to its base), and a route as a
//! visiting order with its hover points. Costs are the spec's total AoI of the route's own
//! clusters: exact for an order (the layered DP chooses the points) or for fixed points (O(n),
//! what moves are screened with). Under an energy budget a route also has an excess: the energy
//! it needs beyond its UAV's budget, which the allocation's repair lowers first
//! (`Pricing::EnergyFirst`), since what a UAV cannot fly it skips, and the spec ranks packets
//! collected before AoI.

use crate::evaluation::{evaluate, Visit};
use crate::hover_selection::{least_energy_tour, select_layered_dp};
use crate::model::Problem;
use crate::solvers::{descend, nearest_neighbour_order_among};

/// One UAV's share: clusters (indices into the instance) in visiting order, a hover point
/// (global candidate of the UAV's problem) per visit, its total AoI (s) and, priced
/// (`Pricing::EnergyFirst`), the least energy the order needs beyond its UAV's budget (J; 0
/// within it, without one, or not priced).
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pub order: Vec<usize>,
    pub points: Vec<usize>,
    pub cost_s: f64,
    pub excess_j: f64,
}

/// What the allocation minimises: the total AoI (s), and with `Pricing::EnergyFirst` before it
/// the energy beyond the budgets (J).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    pub excess_j: f64,
    pub cost_s: f64,
}

impl Score {
    pub fn of(route: &Route) -> Self {
        Self {
            excess_j: route.excess_j,
            cost_s: route.cost_s,
        }
    }

    pub fn plus(self, other: Score) -> Self {
        Self {
            excess_j: self.excess_j + other.excess_j,
            cost_s: self.cost_s + other.cost_s,
        }
    }

    pub fn minus(self, other: Score) -> Self {
        Self {
            excess_j: self.excess_j - other.excess_j,
            cost_s: self.cost_s - other.cost_s,
        }
    }

    /// Lower AoI; with `EnergyFirst`, lower excess first.
    pub(crate) fn cmp(&self, other: &Score, pricing: Pricing) -> std::cmp::Ordering {
        let by_aoi = self.cost_s.total_cmp(&other.cost_s);
        match pricing {
            Pricing::AoiOnly => by_aoi,
            Pricing::EnergyFirst => self.excess_j.total_cmp(&other.excess_j).then(by_aoi),
        }
    }

    /// Whether `self` is worth a move from `before`: a gain of `RELATIVE_GAIN` of the AoI; with
    /// `EnergyFirst`, less excess by more than `EXCESS_TOLERANCE_J`, or the same excess and
    /// that gain.
    pub(crate) fn improves_on(&self, before: &Score, pricing: Pricing) -> bool {
        let gains = self.cost_s < before.cost_s * (1.0 - RELATIVE_GAIN);
        match (pricing, self.excess_j - before.excess_j) {
            (Pricing::AoiOnly, _) => gains,
            (Pricing::EnergyFirst, d) if d < -EXCESS_TOLERANCE_J => true,
            (Pricing::EnergyFirst, d) if d > EXCESS_TOLERANCE_J => false,
            (Pricing::EnergyFirst, _) => gains,
        }
    }
}

/// What a comparison of routes looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Pricing {
    /// The total AoI only (the split's search).
    AoiOnly,
    /// The energy beyond the budgets first, then the total AoI (the split's repair).
    EnergyFirst,
}

/// Excesses closer than this are the same (J): energy sums differ in their last bits.
const EXCESS_TOLERANCE_J: f64 = 1e-6;

/// A UAV's view of the instance.
pub struct UavProblem {
    pub problem: Problem,
}

impl UavProblem {
    /// The route visiting `order` with the best hover points (layered DP); priced, with the
    /// excess of the least energy its clusters need (`least_energy_j`).
    pub fn route(&self, order: Vec<usize>, pricing: Pricing) -> Route {
        let selected = select_layered_dp(&self.problem, &order);
        let cost_s = selected.total_aoi_s + self.problem.aoi_offset_s - self.offset_s(&order);
        let excess_j = match (pricing, self.problem.energy_budget_j) {
            (Pricing::EnergyFirst, Some(budget_j)) => {
                (self.least_energy_j(&order) - budget_j).max(0.0)
            }
            _ => 0.0,
        };
        Route {
            points: selected.tour.points,
            order,
            cost_s,
            excess_j,
        }
    }

    /// The total AoI of visiting the candidates `points` in this order (s), and the energy
    /// that needs beyond the budget: with the points fixed, more than `route` finds, so moves
    /// are screened with it against `screening_score`s, never against a route's own.
    pub(crate) fn fixed_points_score(&self, points: &[usize]) -> Score {
        let visits = points
            .iter()
            .map(|&p| Visit::at_candidate(&self.problem, p));
        let order: Vec<usize> = points.iter().map(|&p| self.problem.cluster_of(p)).collect();
        let metrics = evaluate(&self.problem, visits);
        Score {
            excess_j: (self.problem.energy_budget_j)
                .map_or(0.0, |budget_j| (metrics.energy_j - budget_j).max(0.0)),
            cost_s: metrics.total_aoi_s + self.problem.aoi_offset_s - self.offset_s(&order),
        }
    }

    /// The constant the total AoI of `order`'s clusters subtracts: tau sum N (N - 1) / 2 - A.
    /// `Problem::aoi_offset_s` holds it for every cluster; a route has only its own.
    fn offset_s(&self, order: &[usize]) -> f64 {
        self.problem.sampling_offset_s(order) - self.problem.age_on_board_s
    }

    /// What the budgeted planner needs at least to fly the clusters of `order` whole, as far as
    /// two orders tell: this one (the AoI's) and the nearest-neighbour one (short legs, as an
    /// energy-saving order has), each with its least-energy points. The AoI's order alone
    /// overstates it: a budgeted plan re-orders for energy, and the split would give away
    /// clusters that its UAV could fly.
    fn least_energy_j(&self, order: &[usize]) -> f64 {
        let short = nearest_neighbour_order_among(&self.problem, order);
        let least = |order: &[usize]| least_energy_tour(&self.problem, order).1;
        least(order).min(least(&short))
    }

    /// `route`'s score as moves are screened (`fixed_points_score`): its own AoI, and priced,
    /// the excess of its points as they are.
    pub(crate) fn screening_score(&self, route: &Route, pricing: Pricing) -> Score {
        match (pricing, self.problem.energy_budget_j) {
            (Pricing::EnergyFirst, Some(_)) => Score {
                excess_j: self.fixed_points_score(&route.points).excess_j,
                cost_s: route.cost_s,
            },
            _ => Score::of(route),
        }
    }

    /// `points` with `cluster` inserted where it costs least (`Score::cmp` with `pricing`): at
    /// each position, the candidate of the shortest detour; returns the score and the points.
    pub(crate) fn cheapest_insertion(
        &self,
        points: &[usize],
        cluster: usize,
        pricing: Pricing,
    ) -> (Score, Vec<usize>) {
        let problem = &self.problem;
        let k = problem.candidates_per_cluster;
        let worst = Score {
            excess_j: f64::INFINITY,
            cost_s: f64::INFINITY,
        };
        let mut best = (worst, Vec::new());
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
            let score = self.fixed_points_score(&candidate);
            if score.cmp(&best.0, pricing).is_lt() {
                best = (score, candidate.clone());
            }
        }
        best
    }

    /// `route` re-ordered by one descent of the local search (`solvers::descend`), if that
    /// lowers its score.
    pub(crate) fn improve_order(&self, route: Route, pricing: Pricing) -> Route {
        let points = descend(&self.problem, route.points.clone());
        let order = points.iter().map(|&p| self.problem.cluster_of(p)).collect();
        let improved = self.route(order, pricing);
        match Score::of(&improved)
            .cmp(&Score::of(&route), pricing)
            .is_lt()
        {
            true => improved,
            false => route,
        }
    }
}

/// A move must gain at least this share of the cost it changes, so searches end.
pub(crate) const RELATIVE_GAIN: f64 = 1e-9;
