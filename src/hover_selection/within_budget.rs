//! Hover points for a fixed order under an energy budget (spec, *Energy budgets*).
//!
//! A hover point closer to its head is a shorter hover (less AoI and less energy) but may be a
//! longer flight; the budget binds on the sum. The layered DP runs on edges priced
//! `W_g * time + price * energy`: price 0 is the unconstrained optimum, a large price the
//! least-energy points. A bisection on the price (a Lagrangian relaxation) finds the cheapest
//! AoI whose energy fits. It is exact on the lower convex hull of (energy, AoI) and a heuristic
//! between its corners; the exact strategy solves the budgeted problem exactly instead.
//!
//! The priced DP is a programme of its own rather than a price added to `layered_dp`: that one
//! adds exactly A*'s floating-point terms in A*'s order (and vectorises), which keeps plans
//! without a budget bit-identical; a price term would change those sums.

use super::SelectedTour;
use crate::evaluation::{evaluate, Tour, Visit};
use crate::model::Problem;

/// Bisection steps on the price: each halves the interval, 40 reach far below any difference
/// in AoI that matters.
const PRICE_BISECTIONS: usize = 40;

/// Points chosen within a budget, and the price of a joule (packet-seconds per joule) that
/// chose them: 0 when the unconstrained points fit; nearby orders fit best at about that price.
#[derive(Debug, Clone, PartialEq)]
pub struct BudgetedSelection {
    pub selected: SelectedTour,
    pub price: f64,
}

/// The points for `order` with the least total AoI whose energy is at most `budget_j`, or `None`
/// when even the least-energy points do not fit. `unconstrained` is the selection without a
/// budget, returned as it is when it fits.
pub(crate) fn select_within_budget(
    problem: &Problem,
    order: &[usize],
    budget_j: f64,
    unconstrained: SelectedTour,
) -> Option<BudgetedSelection> {
    if energy_j(problem, &unconstrained.tour) <= budget_j {
        return Some(BudgetedSelection {
            selected: unconstrained,
            price: 0.0,
        });
    }
    let least_energy = priced_layered_dp(problem, order, 0.0, 1.0);
    if energy_j(problem, &least_energy) > budget_j {
        return None;
    }
    let mut best = selected(problem, least_energy);
    // The price at which a joule weighs as much as the plan's average packet-second.
    let mut infeasible_price = 0.0;
    let mut feasible_price =
        unconstrained.total_aoi_s.abs().max(1.0) / energy_j(problem, &unconstrained.tour).max(1.0);
    let consider = |price: f64, best: &mut SelectedTour| -> bool {
        let tour = priced_layered_dp(problem, order, 1.0, price);
        let fits = energy_j(problem, &tour) <= budget_j;
        if fits {
            let candidate = selected(problem, tour);
            if candidate.total_aoi_s < best.total_aoi_s {
                *best = candidate;
            }
        }
        fits
    };
    // Up from a joule per average packet-second until the points fit (2^60: beyond any ratio).
    let mut doublings = 0;
    while !consider(feasible_price, &mut best) {
        infeasible_price = feasible_price;
        feasible_price *= 2.0;
        doublings += 1;
        if doublings == 60 {
            return Some(BudgetedSelection {
                selected: best,
                price: feasible_price,
            });
        }
    }
    for _ in 0..PRICE_BISECTIONS {
        let price = 0.5 * (infeasible_price + feasible_price);
        match consider(price, &mut best) {
            true => feasible_price = price,
            false => infeasible_price = price,
        }
    }
    Some(BudgetedSelection {
        selected: best,
        price: feasible_price,
    })
}

/// The points for `order` that minimise total AoI plus `price` times the energy.
pub(crate) fn select_at_price(problem: &Problem, order: &[usize], price: f64) -> Tour {
    priced_layered_dp(problem, order, 1.0, price)
}

/// The points for `order` with the least energy (J): what a subset of clusters needs at least
/// when flown in this order.
pub(crate) fn least_energy_tour(problem: &Problem, order: &[usize]) -> (Tour, f64) {
    let tour = priced_layered_dp(problem, order, 0.0, 1.0);
    let energy = energy_j(problem, &tour);
    (tour, energy)
}

/// Energy from where the UAV is to landing (J), as the plan reports it.
pub(crate) fn energy_j(problem: &Problem, tour: &Tour) -> f64 {
    evaluate(problem, visits(problem, tour)).energy_j
}

fn visits<'a>(problem: &'a Problem, tour: &'a Tour) -> impl Iterator<Item = Visit> + 'a {
    tour.points.iter().map(|&p| Visit::at_candidate(problem, p))
}

fn selected(problem: &Problem, tour: Tour) -> SelectedTour {
    SelectedTour {
        total_aoi_s: tour.total_aoi_s(problem),
        tour,
    }
}

/// The layered DP with every edge costing `aoi_weight * W * time + price * energy`.
fn priced_layered_dp(problem: &Problem, order: &[usize], aoi_weight: f64, price: f64) -> Tour {
    let k = problem.candidates_per_cluster;
    if order.is_empty() {
        return Tour { points: Vec::new() };
    }
    let packets = problem.cumulative_packets(order.iter().copied());
    let flight = |seconds: f64, carried: f64| {
        seconds * (aoi_weight * carried + price * problem.flight_power_w)
    };
    let hover = |point: usize, carried: f64| {
        aoi_weight * carried * problem.candidate_hover_s[point]
            + price * problem.candidate_energy_j[point]
    };
    let mut cost: Vec<f64> = (order[0] * k..(order[0] + 1) * k)
        .map(|p| flight(problem.departure_time_s(p), problem.packets_on_board))
        .collect();
    let mut parent = vec![0u8; order.len() * k];
    for (layer, pair) in order.windows(2).enumerate() {
        let (from_base, to_base) = (pair[0] * k, pair[1] * k);
        let mut next_cost = vec![f64::INFINITY; k];
        for (p, &arrived) in cost.iter().enumerate() {
            let departing = arrived + hover(from_base + p, packets[layer]);
            for (q, next) in next_cost.iter_mut().enumerate() {
                let leg = flight(
                    problem.flight_time_s(from_base + p, to_base + q),
                    packets[layer],
                );
                if departing + leg < *next {
                    *next = departing + leg;
                    parent[(layer + 1) * k + q] = p as u8;
                }
            }
        }
        cost = next_cost;
    }
    let last = order.len() - 1;
    let finish = |p: usize| {
        let point = order[last] * k + p;
        cost[p] + hover(point, packets[last]) + flight(problem.return_time_s(point), packets[last])
    };
    let mut point = (0..k)
        .min_by(|&a, &b| finish(a).total_cmp(&finish(b)))
        .expect("a layer has at least one candidate");
    let mut points = vec![0; order.len()];
    for layer in (0..order.len()).rev() {
        points[layer] = order[layer] * k + point;
        point = parent[layer * k + point] as usize;
    }
    Tour { points }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::tests::worked_example;
    use crate::hover_selection::select_layered_dp;
    use crate::params::Params;

    fn worked_example_problem() -> Problem {
        Problem::new(&worked_example(), &Params::default()).unwrap()
    }

    #[test]
    fn the_price_zero_dp_is_the_unconstrained_optimum() {
        let problem = worked_example_problem();
        let order = [0, 1, 2];
        let dp = select_layered_dp(&problem, &order);
        let priced = priced_layered_dp(&problem, &order, 1.0, 0.0);
        assert!((priced.total_aoi_s(&problem) - dp.total_aoi_s).abs() < 1e-9);
    }

    #[test]
    fn the_spec_order_within_27700_j() {
        // Spec, *Energy budgets*: 6021.54 s at 28117.82 J without a budget; within 27700 J the
        // same order with other points, 6037.24 s at 27403.80 J; no tour of all three needs
        // less than 27303.59 J (this order, or its reverse).
        let problem = worked_example_problem();
        let order = [0, 1, 2];
        let unconstrained = select_layered_dp(&problem, &order);
        assert!((unconstrained.total_aoi_s - 6021.54).abs() < 0.01);
        assert!((energy_j(&problem, &unconstrained.tour) - 28117.82).abs() < 0.01);
        let fitted = select_within_budget(&problem, &order, 27700.0, unconstrained)
            .unwrap()
            .selected;
        let energy = energy_j(&problem, &fitted.tour);
        assert!(energy <= 27700.0, "{energy}");
        assert_eq!(fitted.total_aoi_s, fitted.tour.total_aoi_s(&problem));
        // The Lagrangian finds the optimum here or within 0.1 % of it.
        assert!(
            fitted.total_aoi_s >= 6037.24 - 0.01,
            "{}",
            fitted.total_aoi_s
        );
        assert!(
            fitted.total_aoi_s <= 6037.24 * 1.001,
            "{}",
            fitted.total_aoi_s
        );
        let (_, least) = least_energy_tour(&problem, &order);
        assert!((least - 27303.59).abs() < 0.01, "{least}");
        assert!(select_within_budget(
            &problem,
            &order,
            least - 1e-6,
            select_layered_dp(&problem, &order)
        )
        .is_none());
    }
}
