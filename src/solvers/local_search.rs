//! `ls`: iterated local search over the visiting order, with the exact layered DP for the hover
//! points. The yardstick for instances too large for `exact`.
//!
//! A descent alternates two steps until neither improves: with the hover points fixed, it applies
//! improving order moves (relocating a stretch of 1-3 visits, forwards or reversed; swapping two
//! visits; 2-opt reversal); then the DP re-chooses every hover point for the new order. The total
//! AoI is `sum_g W_g c_g` with `W_g` the packets on board and `c_g` the hover-and-fly time of leg
//! g. A move rearranges the visits inside a window `[lo, hi]` as a few stretches of the old tour;
//! legs outside the window keep `W_g` and `c_g`, and legs inside a forward stretch keep `c_g` and
//! all gain the same packets, so prefix sums of `W_g c_g` and `c_g` price a move in O(1) (a
//! reversed stretch costs its length).
//!
//! `descend_near` is the same descent with candidate lists (only windows that join near heads),
//! for callers that want many cheap descents rather than thorough ones.
//!
//! Up to M = 16, a descent that ends within 1 % of the best is polished once: every relocation
//! and 2-opt is tried with all hover points re-chosen by the DP.
//!
//! Between descents a double-bridge kick perturbs the current tour; up to M = 16 the search also
//! restarts from a random tour after 50 fruitless kicks (multi-start). It stops after
//! `max_stall` kicks in a row without a new best, or at the time limit.

use std::collections::HashSet;
use std::time::{Duration, Instant};

use super::tour_moves::{double_bridge, random_tour};
use super::{SolveContext, SolveError, Solver, Strategy};
use crate::evaluation::Tour;
use crate::hover_selection::select_layered_dp;
use crate::model::Problem;

pub struct LocalSearchSolver {
    pub time_limit: Duration,
    pub max_stall: u32,
}

/// Kicks without a new best after which a small instance restarts from a random tour.
const RESTART_AFTER_STALL: u32 = 50;

/// A move must gain at least this share of the cost, so rounding cannot cycle.
const RELATIVE_GAIN: f64 = 1e-10;

/// The longest stretch that one relocation moves (or-opt).
const MAX_STRETCH: usize = 3;

/// With `Windows::NearHeads`, on tours of more visits than this, a pass prices only the windows
/// that create an edge to one of a visit's `NEAREST_HEADS` (candidate lists, as in 2-opt with
/// neighbour lists): a full pass is O(M^2) windows, and on long tours the improving ones mostly
/// join near heads.
const CANDIDATE_LISTS_MIN_VISITS: usize = 40;

/// Nearest heads per visit in the candidate lists.
const NEAREST_HEADS: usize = 10;

/// Descents that end within this share of the best cost are polished with re-optimised moves.
const POLISH_WITHIN: f64 = 0.01;

/// Up to this size, a fixed-point local optimum is also tried against every relocation and
/// 2-opt move with all hover points re-chosen by the DP (M^2 DPs of O(M K^2) each: a few ms).
const REOPTIMISED_MOVES_MAX_CLUSTERS: usize = 16;

impl Solver for LocalSearchSolver {
    fn strategy(&self) -> Strategy {
        Strategy::LocalSearch
    }

    fn solve(&self, problem: &Problem, context: &mut SolveContext) -> Result<Tour, SolveError> {
        let start = Tour {
            points: nearest_neighbour_tour(problem),
        };
        Ok(self.improve(problem, start, context))
    }
}

impl LocalSearchSolver {
    /// The search started from `start` instead of the nearest-neighbour tour; the result is
    /// never worse than `start`'s order with optimal hover points.
    pub fn improve(&self, problem: &Problem, start: Tour, context: &mut SolveContext) -> Tour {
        let deadline = Instant::now() + self.time_limit;
        let mut search = Descent::new(problem.cluster_count());
        let mut best = search.run(problem, start.points, Windows::All, true);
        let mut current = best.clone();
        let mut stall = 0;
        let mut polished = HashSet::new();
        // On small instances descents are cheap and restarts add diversity; on large ones the
        // time limit binds first, and kicks from the current optimum use it better (measured).
        let small = problem.cluster_count() <= REOPTIMISED_MOVES_MAX_CLUSTERS;
        context.progress.reset("ls", u64::from(self.max_stall));
        while stall < self.max_stall && Instant::now() < deadline {
            let restart = small && stall > 0 && stall % RESTART_AFTER_STALL == 0;
            let start = if restart {
                random_tour(problem, &mut context.rng)
            } else {
                let mut kicked = current.0.clone();
                double_bridge(&mut kicked, &mut context.rng);
                kicked
            };
            let mut found = search.run(problem, start, Windows::All, false);
            // Kicks often fall back into an optimum polished before; polish each one once.
            if found.1 < best.1 * (1.0 + POLISH_WITHIN) && polished.insert(found.0.clone()) {
                found = search.run(problem, found.0, Windows::All, true);
            }
            if restart || found.1 < current.1 {
                current = found;
            }
            if current.1 < best.1 * (1.0 - RELATIVE_GAIN) {
                best = current.clone();
                stall = 0;
            } else {
                stall += 1;
            }
            context.progress.set_position(u64::from(stall));
        }
        Tour { points: best.0 }
    }
}

/// One descent from `points`, a tour over any subset of the problem's clusters: a local optimum
/// of the order moves, hover points re-chosen by the DP (the fleet search orders routes so).
pub(crate) fn descend(problem: &Problem, points: Vec<usize>) -> Vec<usize> {
    Descent::new(points.len())
        .run(problem, points, Windows::All, false)
        .0
}

/// `descend` with candidate lists on tours of more than `CANDIDATE_LISTS_MIN_VISITS` visits:
/// each pass tries only the windows that join near heads, O(M) instead of O(M^2), so the optimum
/// is a little weaker and found faster (from a kicked local optimum, 1.6x / 3x / 6x at M = 45 /
/// 100 / 200 here): what `reconstruct`'s kicks use.
pub(crate) fn descend_near(problem: &Problem, points: Vec<usize>) -> Vec<usize> {
    Descent::new(points.len())
        .run(problem, points, Windows::NearHeads, false)
        .0
}

/// The clusters nearest head first from where the UAV is.
pub fn nearest_neighbour_order(problem: &Problem) -> Vec<usize> {
    let all: Vec<usize> = (0..problem.cluster_count()).collect();
    nearest_neighbour_order_among(problem, &all)
}

/// The clusters of `share` nearest head first from where the UAV is (the fleet orders one
/// UAV's share so).
pub(crate) fn nearest_neighbour_order_among(problem: &Problem, share: &[usize]) -> Vec<usize> {
    let mut left = share.to_vec();
    let mut position = problem.departure_in_map;
    let mut order = Vec::with_capacity(left.len());
    while !left.is_empty() {
        let nearest = (0..left.len())
            .min_by(|&a, &b| {
                let distance = |i: usize| (problem.clusters[left[i]].head_in_map - position).norm();
                distance(a).total_cmp(&distance(b))
            })
            .expect("clusters are left");
        let cluster = left.swap_remove(nearest);
        position = problem.clusters[cluster].head_in_map;
        order.push(cluster);
    }
    order
}

/// Visits the heads nearest-first from where the UAV is, each at the candidate closest to its
/// head.
fn nearest_neighbour_tour(problem: &Problem) -> Vec<usize> {
    let k = problem.candidates_per_cluster;
    nearest_neighbour_order(problem)
        .into_iter()
        .map(|cluster| {
            let head = problem.clusters[cluster].head_in_map;
            (cluster * k..(cluster + 1) * k)
                .min_by(|&a, &b| {
                    let offset = |p: usize| (problem.candidate_in_map(p) - head).norm();
                    offset(a).total_cmp(&offset(b))
                })
                .expect("a cluster has candidates")
        })
        .collect()
}

/// The first relocation or 2-opt move of `order` that lowers `total_aoi_s` once the DP has
/// re-chosen every hover point, as a tour; `None` if there is none. These moves catch what the
/// fixed-point moves miss: an order that only pays off with other hover points.
fn improve_with_reoptimised_points(
    problem: &Problem,
    order: &[usize],
    total_aoi_s: f64,
) -> Option<Vec<usize>> {
    let n = order.len();
    let threshold = total_aoi_s - RELATIVE_GAIN * total_aoi_s.abs();
    let mut candidate = order.to_vec();
    for from in 0..n {
        for to in 0..n {
            if from == to {
                continue;
            }
            candidate.copy_from_slice(order);
            let cluster = candidate.remove(from);
            candidate.insert(to, cluster);
            let relocated = select_layered_dp(problem, &candidate);
            if relocated.total_aoi_s < threshold {
                return Some(relocated.tour.points);
            }
            if from < to {
                candidate.copy_from_slice(order);
                candidate[from..=to].reverse();
                let reversed = select_layered_dp(problem, &candidate);
                if reversed.total_aoi_s < threshold {
                    return Some(reversed.tour.points);
                }
            }
        }
    }
    None
}

/// A stretch `first..=last` of the current tour, placed into a new window as it is or reversed.
#[derive(Debug, Clone, Copy)]
struct Stretch {
    first: usize,
    last: usize,
    reversed: bool,
}

impl Stretch {
    fn forward(first: usize, last: usize) -> Self {
        Self {
            first,
            last,
            reversed: false,
        }
    }

    fn new(first: usize, last: usize, reversed: bool) -> Self {
        Self {
            first,
            last,
            reversed,
        }
    }
}

/// The hover-and-fly times between the hover points of one tour, computed once per pass of
/// order moves (the points stay fixed while the moves permute them): a move is priced by a few
/// of these, and computing each on demand (a square root) took a third of a descent's time.
/// The values are `Problem::leg_time_s`'s own, so the descent's arithmetic is unchanged. A
/// search that also moves hover points replaces one point's row and column (`replace_point`).
#[derive(Default, Clone)]
struct LegTimes {
    /// slot[p]: the index of global candidate p among the tour's points (only those are set).
    slot: Vec<u32>,
    /// The point in each slot.
    points: Vec<usize>,
    /// legs[i * points + j]: hover at point i, fly to point j.
    legs: Vec<f64>,
    /// Hover at point i, fly back to the base.
    returns: Vec<f64>,
    /// The first flight's weighted cost to point i.
    departure_costs: Vec<f64>,
}

impl LegTimes {
    fn fill(&mut self, problem: &Problem, tour: &[usize]) {
        self.slot
            .resize(problem.cluster_count() * problem.candidates_per_cluster, 0);
        self.points.clear();
        self.points.extend_from_slice(tour);
        for (i, &p) in tour.iter().enumerate() {
            self.slot[p] = i as u32;
        }
        self.legs.clear();
        for &from in tour {
            self.legs
                .extend(tour.iter().map(|&to| problem.leg_time_s(from, Some(to))));
        }
        self.returns.clear();
        self.returns
            .extend(tour.iter().map(|&from| problem.leg_time_s(from, None)));
        self.departure_costs.clear();
        self.departure_costs
            .extend(tour.iter().map(|&to| problem.departure_cost_s(to)));
    }

    /// The tour's point `old` replaced by `new` (another candidate of its cluster): O(points).
    fn replace_point(&mut self, problem: &Problem, old: usize, new: usize) {
        let s = self.slot[old] as usize;
        let n = self.points.len();
        self.slot[new] = s as u32;
        self.points[s] = new;
        for (j, &q) in self.points.iter().enumerate() {
            self.legs[s * n + j] = problem.leg_time_s(new, Some(q));
            self.legs[j * n + s] = problem.leg_time_s(q, Some(new));
        }
        self.returns[s] = problem.leg_time_s(new, None);
        self.departure_costs[s] = problem.departure_cost_s(new);
    }

    /// `Problem::leg_time_s` between two of the tour's points.
    fn leg_time_s(&self, from: usize, to: Option<usize>) -> f64 {
        let from = self.slot[from] as usize;
        match to {
            Some(to) => self.legs[from * self.points.len() + self.slot[to] as usize],
            None => self.returns[from],
        }
    }

    /// `Problem::departure_cost_s` of one of the tour's points.
    fn departure_cost_s(&self, to: usize) -> f64 {
        self.departure_costs[self.slot[to] as usize]
    }
}

/// Which windows a descent's passes try.
#[derive(Debug, Clone, Copy)]
enum Windows {
    /// Every window `lo < hi`: O(M^2) per pass.
    All,
    /// On long tours, only those that join near heads (`Descent::window_ends`).
    NearHeads,
}

/// The heads nearest to each visited cluster's head and to where the UAV departs, among the
/// clusters of one tour (ties by index, so deterministic).
#[derive(Default, Clone)]
struct NearestHeads {
    /// nearest[c * NEAREST_HEADS..][..NEAREST_HEADS]: those of cluster c (only the tour's set).
    nearest: Vec<usize>,
    of_departure: Vec<usize>,
}

impl NearestHeads {
    /// The `NEAREST_HEADS` heads nearest to each of `tour`'s clusters (a tour of more clusters
    /// than that).
    fn of_tour(problem: &Problem, tour: &[usize]) -> Self {
        let clusters: Vec<usize> = tour.iter().map(|&p| problem.cluster_of(p)).collect();
        let nearest_to = |at: nalgebra::Point2<f64>, exclude: Option<usize>| {
            let mut others: Vec<(f64, usize)> = clusters
                .iter()
                .filter(|&&c| Some(c) != exclude)
                .map(|&c| ((problem.clusters[c].head_in_map - at).norm(), c))
                .collect();
            others.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            others.truncate(NEAREST_HEADS);
            others.into_iter().map(|(_, c)| c)
        };
        let mut nearest = vec![0; problem.cluster_count() * NEAREST_HEADS];
        for &c in &clusters {
            let row = &mut nearest[c * NEAREST_HEADS..(c + 1) * NEAREST_HEADS];
            for (slot, near) in row
                .iter_mut()
                .zip(nearest_to(problem.clusters[c].head_in_map, Some(c)))
            {
                *slot = near;
            }
        }
        Self {
            nearest,
            of_departure: nearest_to(problem.departure_in_map, None).collect(),
        }
    }

    fn of_cluster(&self, cluster: usize) -> &[usize] {
        &self.nearest[cluster * NEAREST_HEADS..(cluster + 1) * NEAREST_HEADS]
    }
}

mod descent;
mod iterated;
#[cfg(test)]
mod tests;

use self::descent::Descent;
pub use self::iterated::IteratedLocalSearchSolver;
