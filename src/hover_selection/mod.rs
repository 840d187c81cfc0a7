//! Choosing one hover point per cluster once the visiting order is fixed (paper section III-C).
//!
//! The clusters in visiting order form the layers of a graph; the edge from candidate `p` of
//! layer `g` to candidate `q` of layer `g + 1` costs `W_g (T_hov(p) + |p - q| / v)`, and the last
//! layer connects back to the start. The first flight, from where the UAV is, carries the
//! packets on board `B` and costs `B * T_fly(u, p_1)` (nothing before take-off).
//! `astar` is the paper's weighted A*; `dp` is the exact layered dynamic programme;
//! `within_budget` prices energy into the DP when a budget binds.

mod astar;
mod layered_dp;
mod within_budget;

pub use astar::select_weighted_astar;
pub use layered_dp::select_layered_dp;
pub use within_budget::BudgetedSelection;
pub(crate) use within_budget::{
    energy_j, least_energy_tour, select_at_price, select_within_budget,
};

use crate::evaluation::{evaluate, Tour};
use crate::model::Problem;
use crate::params::{HoverSelectionKind, Params};

#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum HoverSelection {
    /// Weighted A* with f = g + weight * h; weight 1 is optimal.
    WeightedAStar { weight: f64 },
    /// The exact layered dynamic programme.
    LayeredDp,
}

/// A tour with its hover points chosen, and its total AoI (s).
#[derive(Debug, Clone, PartialEq)]
pub struct SelectedTour {
    pub tour: Tour,
    pub total_aoi_s: f64,
}

impl HoverSelection {
    /// The selection the parameters configure (`hover_selection`, `astar_weight`).
    pub fn from_params(params: &Params) -> Self {
        match params.planner.hover_selection {
            HoverSelectionKind::Astar => HoverSelection::WeightedAStar {
                weight: params.planner.astar_weight,
            },
            HoverSelectionKind::Dp => HoverSelection::LayeredDp,
        }
    }

    /// Chooses the hover points for the visiting order `order` (cluster indices).
    pub(crate) fn select(&self, problem: &Problem, order: &[usize]) -> SelectedTour {
        match *self {
            HoverSelection::WeightedAStar { weight } => {
                select_weighted_astar(problem, order, weight)
            }
            HoverSelection::LayeredDp => select_layered_dp(problem, order),
        }
    }
}

/// Cost of the edge leaving candidate `from` of a layer that carries `packets`, towards `to`
/// (`None`: back to the start). Both searches use this one expression, so they add identical
/// floating-point numbers along the same path.
#[inline]
fn leg_cost(problem: &Problem, packets: f64, from: usize, to: Option<usize>) -> f64 {
    packets * problem.leg_time_s(from, to)
}

/// An empty visiting order: the UAV flies straight to the base.
fn no_visits(problem: &Problem) -> SelectedTour {
    SelectedTour {
        tour: Tour { points: Vec::new() },
        total_aoi_s: evaluate(problem, []).total_aoi_s,
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;
    use rand::seq::SliceRandom;
    use rand::SeedableRng;

    use super::*;
    use crate::instance::InstanceDistribution;

    /// Odd seeds give a mission in progress (the UAV anywhere, up to 300 packets on board).
    fn random_problem_and_order(clusters: usize, seed: u64) -> (Problem, Vec<usize>) {
        let distribution = InstanceDistribution::default();
        let instance = match seed % 2 {
            0 => distribution.generate(clusters, seed),
            _ => distribution.generate_mid_mission(clusters, 300, seed),
        };
        let problem = Problem::new(&instance, &Params::default()).unwrap();
        let mut order: Vec<usize> = (0..clusters).collect();
        order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed));
        (problem, order)
    }

    fn assert_consistent(problem: &Problem, order: &[usize], selected: &SelectedTour) {
        assert_eq!(selected.tour.order(problem), order);
        let evaluated = selected.tour.total_aoi_s(problem);
        assert!(
            (evaluated - selected.total_aoi_s).abs() <= 1e-9 * evaluated.abs().max(1.0),
            "claimed {} evaluated {evaluated}",
            selected.total_aoi_s
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn astar_with_weight_one_equals_the_dp(clusters in 1usize..30, seed in any::<u64>()) {
            let (problem, order) = random_problem_and_order(clusters, seed);
            let dp = select_layered_dp(&problem, &order);
            let astar = select_weighted_astar(&problem, &order, 1.0);
            assert_consistent(&problem, &order, &dp);
            assert_consistent(&problem, &order, &astar);
            prop_assert!((astar.total_aoi_s - dp.total_aoi_s).abs() <= 1e-9 * dp.total_aoi_s);
        }

        #[test]
        fn weighted_astar_is_never_better_than_the_dp(
            clusters in 1usize..30,
            seed in any::<u64>(),
            weight in 1.0f64..5.0,
        ) {
            let (problem, order) = random_problem_and_order(clusters, seed);
            let dp = select_layered_dp(&problem, &order);
            let astar = select_weighted_astar(&problem, &order, weight);
            assert_consistent(&problem, &order, &astar);
            prop_assert!(astar.total_aoi_s >= dp.total_aoi_s * (1.0 - 1e-12));
            // The classic bound of weighted A* with a consistent heuristic.
            prop_assert!(
                astar.total_aoi_s + problem.aoi_offset_s
                    <= weight * (dp.total_aoi_s + problem.aoi_offset_s) * (1.0 + 1e-12)
            );
        }
    }

    #[test]
    fn dp_beats_every_single_choice_by_brute_force() {
        // Two clusters, 25 x 25 point pairs: the DP must find the cheapest pair.
        let (problem, order) = random_problem_and_order(2, 3);
        let dp = select_layered_dp(&problem, &order);
        let k = problem.candidates_per_cluster;
        let mut best = f64::INFINITY;
        for p in 0..k {
            for q in 0..k {
                let tour = Tour {
                    points: vec![order[0] * k + p, order[1] * k + q],
                };
                best = best.min(tour.total_aoi_s(&problem));
            }
        }
        assert!((dp.total_aoi_s - best).abs() < 1e-9 * best);
    }

    #[test]
    fn empty_order_selects_nothing() {
        let (problem, _) = random_problem_and_order(0, 2);
        for selection in [
            HoverSelection::LayeredDp,
            HoverSelection::WeightedAStar { weight: 1.5 },
        ] {
            let selected = selection.select(&problem, &[]);
            assert!(selected.tour.points.is_empty());
            assert_eq!(selected.total_aoi_s, 0.0);
        }
    }
}
