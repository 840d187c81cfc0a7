//! Fitting any strategy's tour into an energy budget (spec, *Energy budgets*).
//!
//! The strategies plan without a budget; this layer makes their tour fit, so every strategy
//! honours one the same way (`exact` solves the budgeted problem exactly instead, and so does
//! every strategy when the budget binds on at most `budget_exact_max_clusters` clusters, as
//! `reconstruct` plans small instances exactly anyway). In order:
//! 1. the strategy's tour over every cluster, with its hover points re-chosen within the budget
//!    (`hover_selection::select_within_budget`) when it needs more than the budget;
//! 2. if no choice of points fits, which clusters to keep: for M <= `EXACT_SUBSETS_MAX_CLUSTERS`
//!    the subsets with the most packets that any tour can fly (a least-energy programme over
//!    subsets, so the packets are the optimum's), else the strategy's order with the clusters
//!    dropped that save the most energy per packet until its least-energy points fit;
//! 3. the kept clusters planned again by the strategy (a shorter set often has a better
//!    order), fitted by 1, then the skipped clusters added back, most packets first, wherever
//!    they still fit;
//! 4. the best of these and of cutting the strategy's tour where the battery runs out
//!    (`visits_before_the_cut`, the baseline of `evaluate`'s energy experiment): most packets, then least
//!    total AoI;
//! 5. that tour's order improved by moves that keep it within the budget
//!    (`descend_within_budget`): a visit moved, a stretch reversed, each with its points chosen
//!    at the price of a joule that fitted the tour.

use super::exact::{labels_within_budget, packets_of_every_set};
use super::{SolveContext, SolveError, Solver};
use crate::evaluation::{evaluate, evaluate_some, Tour, Visit};
use crate::hover_selection::{
    energy_j, least_energy_tour, select_at_price, select_layered_dp, select_within_budget,
    SelectedTour,
};
use crate::model::Problem;

/// Up to this many clusters, step 2 finds the most packets exactly: 2^M M K states, each
/// extended to M K others (M = 12: 370 million steps, about half a second).
pub(crate) const EXACT_SUBSETS_MAX_CLUSTERS: usize = 12;

/// The share of the iteration budget (`rc_replans`) the kept clusters are planned again with.
const KEPT_REPLAN_SHARE: f64 = 0.25;

/// At most this many subsets of the most packets are planned (they tie on packets; the one of
/// least total AoI wins), the least-energy first.
const TIED_SUBSETS_PLANNED: usize = 8;

/// A tour within `problem.energy_budget_j` from `solver`'s own (see the module's steps).
pub(crate) fn fit<S: Solver + ?Sized>(
    solver: &S,
    problem: &Problem,
    context: &mut SolveContext,
) -> Result<Tour, SolveError> {
    let budget_j = problem
        .energy_budget_j
        .expect("fit is called with a budget");
    let full = solver.solve(problem, context)?;
    // Anytime tours are of every cluster, and the caller keeps those that fit; the solves
    // below plan parts of the problem, whose tours are no plan of it.
    context.anytime = None;
    let order = full.order(problem);
    if energy_j(problem, &full) <= budget_j {
        return Ok(full);
    }
    if problem.cluster_count() <= context.budget_exact_max_clusters {
        return Ok(labels_within_budget(problem, budget_j, context));
    }
    if let Some(fitted) = fit_points(problem, &order, full.clone(), budget_j) {
        return Ok(descend_within_budget(problem, fitted, budget_j));
    }
    let full_visits: Vec<Visit> = (full.points.iter())
        .map(|&p| Visit::at_candidate(problem, p))
        .collect();
    let cut = Tour {
        points: full.points[..visits_before_the_cut(problem, &full_visits, budget_j)].to_vec(),
    };
    let mut best = Scored::new(problem, cut);
    let kept_sets = match problem.cluster_count() <= EXACT_SUBSETS_MAX_CLUSTERS {
        true => most_packets_subsets(problem, budget_j),
        false => vec![dropped_until_it_fits(problem, &order, budget_j)],
    };
    for kept in kept_sets {
        let Some(planned) = plan_kept(solver, problem, &kept, budget_j, context)? else {
            continue;
        };
        let planned_order = planned.order(problem);
        let completed = add_back_skipped(problem, planned_order, planned, budget_j);
        best = best.better(Scored::new(problem, completed));
    }
    Ok(descend_within_budget(problem, best.tour, budget_j))
}

/// Moves tried per size: every pair of positions up to `FULL_NEIGHBOURHOOD_MAX_CLUSTERS`
/// visits, else pairs at most `MOVE_WINDOW` apart.
const FULL_NEIGHBOURHOOD_MAX_CLUSTERS: usize = 20;
const MOVE_WINDOW: usize = 8;
/// At most this many orders are tried (each one layered DP of M K^2 steps)...
const MAX_MOVES_TRIED: usize = 6000;
/// ...and at most this many DP steps in all (about 20 ms here): 320 orders at M = 100, so
/// that the descent costs a small part of a plan's time.
const MAX_DESCENT_STEPS: usize = 20_000_000;

/// `tour` (within `budget_j`) with its order improved while it stays within: a visit moved to
/// another position or a stretch reversed, each order's points chosen by the layered DP at the
/// price of a joule that fits `tour`'s order (`hover_selection::select_within_budget`), first
/// improvement; then its points fitted afresh. Only ever lowers the total AoI.
fn descend_within_budget(problem: &Problem, tour: Tour, budget_j: f64) -> Tour {
    let mut order = tour.order(problem);
    let refit = |order: &[usize]| {
        let unconstrained = select_layered_dp(problem, order);
        select_within_budget(problem, order, budget_j, unconstrained)
    };
    let Some(fitted) = refit(&order) else {
        return tour;
    };
    let price = fitted.price;
    let mut best_aoi_s = tour.total_aoi_s(problem);
    let mut best = tour;
    if fitted.selected.total_aoi_s < best_aoi_s {
        (best, best_aoi_s) = (fitted.selected.tour, fitted.selected.total_aoi_s);
    }
    let m = order.len();
    let window = match m <= FULL_NEIGHBOURHOOD_MAX_CLUSTERS {
        true => m,
        false => MOVE_WINDOW,
    };
    let steps_per_move = m * problem.candidates_per_cluster.pow(2);
    let max_tried = MAX_MOVES_TRIED.min(MAX_DESCENT_STEPS / steps_per_move.max(1));
    let mut tried = 0;
    'improving: while tried < max_tried {
        let relocations = (0..m).flat_map(|i| {
            (i.saturating_sub(window)..m.min(i + window + 1))
                .filter(move |&j| j != i)
                .map(move |j| (i, j, false))
        });
        let reversals =
            (0..m).flat_map(|i| (i + 2..m.min(i + window + 1)).map(move |j| (i, j, true)));
        for (i, j, reverse) in relocations.chain(reversals) {
            tried += 1;
            if tried > max_tried {
                break 'improving;
            }
            let mut candidate = order.clone();
            match reverse {
                true => candidate[i..=j].reverse(),
                false => {
                    let cluster = candidate.remove(i);
                    candidate.insert(j, cluster);
                }
            }
            let moved = select_at_price(problem, &candidate, price);
            if energy_j(problem, &moved) > budget_j {
                continue;
            }
            let aoi_s = moved.total_aoi_s(problem);
            if aoi_s < best_aoi_s - 1e-9 * best_aoi_s.abs() {
                (order, best, best_aoi_s) = (candidate, moved, aoi_s);
                continue 'improving;
            }
        }
        break;
    }
    match refit(&order) {
        Some(fitted) if fitted.selected.total_aoi_s < best_aoi_s => fitted.selected.tour,
        _ => best,
    }
}

/// How many of `visits`, flown in order, the battery allows before it would not bring the UAV
/// home from the next: every visit is kept while the energy spent, that visit and the flight
/// home from it fit `budget_j`; then it flies home.
pub fn visits_before_the_cut(problem: &Problem, visits: &[Visit], budget_j: f64) -> usize {
    (1..=visits.len())
        .take_while(|&n| evaluate(problem, visits[..n].iter().copied()).energy_j <= budget_j)
        .last()
        .unwrap_or(0)
}

/// The points of `order` within the budget, `tour` (its unconstrained points) if they fit.
fn fit_points(problem: &Problem, order: &[usize], tour: Tour, budget_j: f64) -> Option<Tour> {
    let unconstrained = SelectedTour {
        total_aoi_s: tour.total_aoi_s(problem),
        tour,
    };
    select_within_budget(problem, order, budget_j, unconstrained).map(|fitted| fitted.selected.tour)
}

/// A tour with what the spec ranks it by: packets collected, then total AoI.
struct Scored {
    tour: Tour,
    packets: f64,
    total_aoi_s: f64,
}

impl Scored {
    fn new(problem: &Problem, tour: Tour) -> Self {
        let visits: Vec<Visit> = tour
            .points
            .iter()
            .map(|&p| Visit::at_candidate(problem, p))
            .collect();
        Self {
            packets: packets_of(problem, &tour.order(problem)),
            total_aoi_s: evaluate_some(problem, &visits).total_aoi_s,
            tour,
        }
    }

    /// The better of the two; `self` on a tie.
    fn better(self, other: Self) -> Self {
        let wins = other.packets > self.packets
            || (other.packets == self.packets && other.total_aoi_s < self.total_aoi_s);
        match wins {
            true => other,
            false => self,
        }
    }
}

fn packets_of(problem: &Problem, clusters: &[usize]) -> f64 {
    clusters
        .iter()
        .map(|&c| f64::from(problem.clusters[c].node_count))
        .sum()
}

/// `kept` (a visiting order whose least-energy points fit) planned again by the strategy as a
/// mission of its own; the strategy's order if its points can be fitted, else `kept`'s (`None`
/// if those do not fit after all, which rounding alone could cause).
fn plan_kept<S: Solver + ?Sized>(
    solver: &S,
    problem: &Problem,
    kept: &[usize],
    budget_j: f64,
    context: &mut SolveContext,
) -> Result<Option<Tour>, SolveError> {
    if kept.is_empty() {
        return Ok(Some(Tour { points: Vec::new() }));
    }
    let k = problem.candidates_per_cluster;
    let alone = problem.subproblem(
        kept,
        problem.departure_in_map,
        problem.start_in_map,
        problem.packets_on_board,
    );
    // A quarter of the iteration budget: the whole set was planned at full budget already, and a
    // budgeted plan should cost not much more than an unconstrained one.
    let full_share = context.budget_share;
    context.budget_share = full_share * KEPT_REPLAN_SHARE;
    let planned = solver.solve(&alone, context);
    context.budget_share = full_share;
    let planned = planned?;
    let points: Vec<usize> = planned
        .points
        .iter()
        .map(|&p| kept[p / k] * k + p % k)
        .collect();
    let tour = Tour { points };
    let order = tour.order(problem);
    if let Some(fitted) = fit_points(problem, &order, tour, budget_j) {
        return Ok(Some(fitted));
    }
    let (least, _) = least_energy_tour(problem, kept);
    Ok(fit_points(problem, kept, least, budget_j))
}

/// `order` with the visit dropped, again and again, that saves the most energy per packet
/// (with the least-energy points of what is left), until its least-energy points fit.
fn dropped_until_it_fits(problem: &Problem, order: &[usize], budget_j: f64) -> Vec<usize> {
    let mut kept = order.to_vec();
    loop {
        let (tour, energy) = least_energy_tour(problem, &kept);
        if energy <= budget_j || kept.is_empty() {
            return kept;
        }
        let position = |i: Option<usize>| match i {
            Some(i) => problem.candidate_in_map(tour.points[i]),
            None => problem.departure_in_map,
        };
        let saving_per_packet = |i: usize| {
            let before = position(i.checked_sub(1));
            let here = position(Some(i));
            let after = match i + 1 < kept.len() {
                true => position(Some(i + 1)),
                false => problem.start_in_map,
            };
            let detour_m = (here - before).norm() + (after - here).norm() - (after - before).norm();
            let saved_j = problem.flight_power_w * detour_m / problem.speed_mps
                + problem.candidate_energy_j[tour.points[i]];
            saved_j / f64::from(problem.clusters[kept[i]].node_count)
        };
        let drop = (0..kept.len())
            .max_by(|&a, &b| {
                saving_per_packet(a)
                    .total_cmp(&saving_per_packet(b))
                    .then(b.cmp(&a))
            })
            .expect("kept is not empty");
        kept.remove(drop);
    }
}

/// `tour` (visiting `order`) with each skipped cluster, most packets first, inserted where it
/// adds the least flight while the points can still be fitted to the budget.
fn add_back_skipped(
    problem: &Problem,
    mut order: Vec<usize>,
    mut tour: Tour,
    budget_j: f64,
) -> Tour {
    let mut skipped: Vec<usize> = (0..problem.cluster_count())
        .filter(|c| !order.contains(c))
        .collect();
    skipped.sort_by_key(|&c| (std::cmp::Reverse(problem.clusters[c].node_count), c));
    for cluster in skipped {
        let head = problem.clusters[cluster].head_in_map;
        let stop = |i: usize| match i {
            0 => problem.departure_in_map,
            i => problem.clusters[order[i - 1]].head_in_map,
        };
        let next = |i: usize| match order.get(i) {
            Some(&c) => problem.clusters[c].head_in_map,
            None => problem.start_in_map,
        };
        let detour_m = |i: usize| {
            (head - stop(i)).norm() + (next(i) - head).norm() - (next(i) - stop(i)).norm()
        };
        let at = (0..=order.len())
            .min_by(|&a, &b| detour_m(a).total_cmp(&detour_m(b)))
            .expect("at least one position");
        let mut candidate = order.clone();
        candidate.insert(at, cluster);
        let (least, least_j) = least_energy_tour(problem, &candidate);
        if least_j > budget_j {
            continue;
        }
        let unconstrained = select_layered_dp(problem, &candidate).tour;
        tour = fit_points(problem, &candidate, unconstrained, budget_j).unwrap_or(least);
        order = candidate;
    }
    tour
}

/// The least energy to landing (J) of every subset of the clusters of `problem` (indexed by
/// bit mask), flown in its best order with its best points, and the programme's parents: a
/// Held-Karp programme over (visited set, last hover point). Infinite where even that exceeds
/// `budget_j`. For M <= `EXACT_SUBSETS_MAX_CLUSTERS`; the fleet uses it to split clusters
/// among budgets.
pub(crate) fn least_energy_of_subsets(problem: &Problem, budget_j: f64) -> Vec<f64> {
    least_energy_programme(problem, budget_j).0
}

/// `least_energy_of_subsets`, with the point each set's best way ends at and the parents of
/// every (set, point) state.
fn least_energy_programme(problem: &Problem, budget_j: f64) -> (Vec<f64>, Vec<usize>, Vec<u16>) {
    let m = problem.cluster_count();
    let k = problem.candidates_per_cluster;
    let points = m * k;
    let flight_j = |seconds: f64| problem.flight_power_w * seconds;
    // The programme adds energies in another order than `evaluate`: a hair below the budget,
    // what it finds fits by `evaluate` too.
    let budget_j = budget_j - 1e-9 * budget_j.max(1.0);
    let mut energy = vec![f64::INFINITY; (1 << m) * points];
    let mut parent = vec![u16::MAX; (1 << m) * points];
    for p in 0..points {
        let set = 1 << problem.cluster_of(p);
        energy[set * points + p] =
            flight_j(problem.departure_time_s(p)) + problem.candidate_energy_j[p];
    }
    let mut least = vec![f64::INFINITY; 1 << m];
    let mut ends_at = vec![usize::MAX; 1 << m];
    least[0] = problem.way_home_energy_j();
    for set in 1..(1usize << m) {
        for p in (0..points).filter(|&p| set & (1 << problem.cluster_of(p)) != 0) {
            let spent = energy[set * points + p];
            let landed = spent + flight_j(problem.return_time_s(p));
            if landed > budget_j {
                continue;
            }
            if landed < least[set] {
                (least[set], ends_at[set]) = (landed, p);
            }
            for q in (0..points).filter(|&q| set & (1 << problem.cluster_of(q)) == 0) {
                let target = (set | 1 << problem.cluster_of(q)) * points + q;
                let reached =
                    spent + flight_j(problem.flight_time_s(p, q)) + problem.candidate_energy_j[q];
                if reached < energy[target] {
                    energy[target] = reached;
                    parent[target] = p as u16;
                }
            }
        }
    }
    if least[0] > budget_j {
        least[0] = f64::INFINITY;
    }
    (least, ends_at, parent)
}

/// The subsets (as least-energy visiting orders) with the most packets that any tour flies
/// within `budget_j`, at most `TIED_SUBSETS_PLANNED`, the least-energy first.
fn most_packets_subsets(problem: &Problem, budget_j: f64) -> Vec<Vec<usize>> {
    let m = problem.cluster_count();
    let points = m * problem.candidates_per_cluster;
    let (least, ends_at, parent) = least_energy_programme(problem, budget_j);
    let packets = packets_of_every_set(problem);
    let packets_of_set = |set: usize| packets[set];
    let mut fitting: Vec<usize> = (1..(1usize << m))
        .filter(|&set| least[set].is_finite())
        .collect();
    let Some(most) = fitting
        .iter()
        .map(|&set| packets_of_set(set))
        .max_by(f64::total_cmp)
    else {
        return vec![Vec::new()];
    };
    fitting.retain(|&set| packets_of_set(set) == most);
    fitting.sort_by(|&a, &b| least[a].total_cmp(&least[b]).then(a.cmp(&b)));
    fitting
        .into_iter()
        .take(TIED_SUBSETS_PLANNED)
        .map(|mut set| {
            let mut point = ends_at[set];
            let mut order = Vec::new();
            loop {
                order.push(problem.cluster_of(point));
                let previous = parent[set * points + point];
                set &= !(1 << problem.cluster_of(point));
                if set == 0 {
                    break;
                }
                point = previous as usize;
            }
            order.reverse();
            order
        })
        .collect()
}
