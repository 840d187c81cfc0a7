//! `ils`: iterated local search whose kicks and descents stay local, so that a kick costs about
//! as much on a long tour as on a short one (the prefix sums' rebuild after a move, O(M), aside).
//!
//! `ls` descends the whole tour after every kick (O(M^2) windows a pass), so at M = 500 its time
//! limit allows a handful of kicks. Here a kick swaps two adjacent stretches of the tour of at
//! most `MAX_KICK_STRETCH` visits each (a double bridge whose new edges are all in one place),
//! and the descent after it looks only at the clusters whose neighbours changed (don't-look
//! bits): each tries the windows that start at it and join a near head (the descent's candidate
//! lists), priced in O(1) by the descent's prefix sums, which a move rebuilds from its first
//! changed position on. Hover points move inside the search: a cluster with no improving order
//! move takes its best candidate for its two neighbours (O(K)), and the order moves go on around
//! it; the exact DP re-chooses every point of each chain's tour after each epoch.
//!
//! A kick is kept if the tour it descends to is no worse than the current one or within
//! `ACCEPT_WITHIN` of the chain's best, else undone. The `chains` searches run side by side in
//! epochs (a fixed share of the kicks each); after every epoch, a chain behind the best tour of
//! all goes on from it. The kicks are an iteration budget and the chains a parameter, so the
//! plan depends only on the instance, the parameters and the seed, whatever the number of cores.
//! Anytime plans fall on epoch ends, so they change nothing in the search.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::descent::Descent;
use super::{
    nearest_neighbour_tour, NearestHeads, Windows, CANDIDATE_LISTS_MIN_VISITS, RELATIVE_GAIN,
};
use crate::evaluation::{total_aoi_of_points_s, Tour};
use crate::hover_selection::select_layered_dp;
use crate::model::Problem;
use crate::parallel::map_in_parallel;
use crate::params::Strategy;
use crate::solvers::tour_moves::swap_adjacent_stretches;
use crate::solvers::{SolveContext, SolveError, Solver};

pub struct IteratedLocalSearchSolver {
    /// Kicks per plan, shared by the chains (the iteration budget; a fleet's UAV gets its share).
    pub kicks: usize,
    /// Searches side by side.
    pub chains: usize,
}

/// The kicks of a plan are cut into this many epochs; the chains meet after each.
pub(super) const EPOCHS: usize = 8;

/// The longest stretch a kick moves. Long stretches pay: on 4 instances of M = 100, 4000 kicks
/// ended 2.9 / 1.8 / 1.7 % behind the best known tours with at most 30 / 50 / 100 visits and
/// strict acceptance, 1.3 % with 70 and `ACCEPT_WITHIN`.
const MAX_KICK_STRETCH: usize = 70;

/// A kick's tour is kept if it is better than the current one or within this share of the
/// chain's best (threshold accepting), so that a chain walks across plateaus of near-equal
/// optima instead of stopping at the first.
const ACCEPT_WITHIN: f64 = 5e-4;

impl Solver for IteratedLocalSearchSolver {
    fn strategy(&self) -> Strategy {
        Strategy::IteratedLocalSearch
    }

    fn solve(&self, problem: &Problem, context: &mut SolveContext) -> Result<Tour, SolveError> {
        let start = Tour {
            points: nearest_neighbour_tour(problem),
        };
        Ok(self.improve(problem, start, context))
    }
}

impl IteratedLocalSearchSolver {
    /// The search from `start` (a tour of every cluster); never worse than `start`'s order with
    /// optimal hover points.
    pub fn improve(&self, problem: &Problem, start: Tour, context: &mut SolveContext) -> Tour {
        // Anytime: the start with optimal hover points at once, before any descent.
        let mut anytime = context.anytime.take();
        let mut handed_out_s = f64::INFINITY;
        if let Some(anytime) = anytime.as_mut() {
            let order = start.order(problem);
            let first = select_layered_dp(problem, &order);
            handed_out_s = first.total_aoi_s;
            if (anytime.checkpoint)(Some(&first.tour)).is_break() {
                return first.tour;
            }
        }
        let first =
            Descent::new(start.points.len()).run(problem, start.points, Windows::NearHeads, false);
        if first.0.len() < 4 {
            return Tour { points: first.0 };
        }
        let budget = context.share_of(self.kicks);
        let chains = self.chains.max(1);
        let kicks_per_epoch = budget.div_ceil(chains * EPOCHS);
        // Short tours try every window, as the descent does.
        let nearest = (first.0.len() > CANDIDATE_LISTS_MIN_VISITS)
            .then(|| NearestHeads::of_tour(problem, &first.0));
        let mut searches: Vec<Chain> = (0..chains)
            .map(|_| Chain::new(problem, &first.0, nearest.as_ref(), context.rng.gen()))
            .collect();
        // Costs compared from here on are the descent's (weighted, without the AoI offset).
        let (mut best, mut best_cost) = (first.0, searches[0].cost);
        context
            .progress
            .reset("ils", (kicks_per_epoch * chains * EPOCHS) as u64);
        let progress = context.progress;
        for epoch in 1..=EPOCHS {
            searches = map_in_parallel(&searches, |search| {
                let mut search = search.clone();
                search.run(problem, kicks_per_epoch);
                search.reoptimise_points(problem);
                progress.inc(kicks_per_epoch as u64);
                search
            });
            for search in &searches {
                if search.best_cost < best_cost * (1.0 - RELATIVE_GAIN) {
                    (best, best_cost) = (search.best.clone(), search.best_cost);
                }
            }
            for search in &mut searches {
                if search.best_cost > best_cost * (1.0 + RELATIVE_GAIN) {
                    search.restart_from(problem, &best);
                }
            }
            let Some(anytime) = anytime
                .as_mut()
                .filter(|a| ends_a_leg(epoch, a.checkpoints))
            else {
                continue;
            };
            let best_s = total_aoi_of_points_s(problem, &best);
            let better = best_s < handed_out_s;
            handed_out_s = handed_out_s.min(best_s);
            let tour = Tour {
                points: best.clone(),
            };
            if (anytime.checkpoint)(better.then_some(&tour)).is_break() {
                return tour;
            }
        }
        Tour { points: best }
    }
}

/// Whether epoch `epoch` (1-based) ends one of `legs` legs of the budget, the last excepted:
/// the anytime checkpoints fall on epoch ends (so they change nothing in the search), at most
/// `legs - 1` of them.
fn ends_a_leg(epoch: usize, legs: usize) -> bool {
    let legs = legs.max(1);
    epoch < EPOCHS && epoch * legs / EPOCHS > (epoch - 1) * legs / EPOCHS
}

/// One search: its tour (a local optimum of the moves it tries), the descent's sums over it, and
/// the clusters left to look at.
#[derive(Clone)]
struct Chain {
    tour: Vec<usize>,
    /// The weighted cost of `tour` (the descent's, without the AoI offset).
    cost: f64,
    descent: Descent,
    rng: ChaCha8Rng,
    /// The best tour this chain has seen (threshold accepting may walk away from it), and its
    /// cost.
    best: Vec<usize>,
    best_cost: f64,
    /// The tour before the kick being tried, to undo it.
    saved: Vec<usize>,
    /// Clusters whose neighbours changed, to look at (each once: `queued`).
    queue: Vec<usize>,
    queued: Vec<bool>,
}

impl Chain {
    fn new(problem: &Problem, start: &[usize], nearest: Option<&NearestHeads>, seed: u64) -> Self {
        let mut descent = Descent::new(start.len());
        descent.nearest_heads = nearest.cloned();
        let mut chain = Self {
            tour: Vec::new(),
            cost: 0.0,
            best: Vec::new(),
            best_cost: 0.0,
            descent,
            rng: ChaCha8Rng::seed_from_u64(seed),
            saved: Vec::new(),
            queue: Vec::new(),
            queued: vec![false; problem.cluster_count()],
        };
        chain.restart_from(problem, start);
        chain
    }

    fn restart_from(&mut self, problem: &Problem, tour: &[usize]) {
        if self.tour.is_empty() {
            self.descent.prepare(problem, tour);
        } else {
            self.descent.change_tour(problem, &self.tour, tour, 0);
        }
        self.tour = tour.to_vec();
        self.cost = self.descent.cost();
        self.best = self.tour.clone();
        self.best_cost = self.cost;
    }

    /// `kicks` kicks, each kept if its descent ends no worse than the current tour.
    fn run(&mut self, problem: &Problem, kicks: usize) {
        for _ in 0..kicks {
            self.saved.clone_from(&self.tour);
            let (lo, middle, end) =
                swap_adjacent_stretches(&mut self.tour, MAX_KICK_STRETCH, &mut self.rng);
            self.descent.rebuild_from(problem, &self.tour, lo);
            for g in [lo.wrapping_sub(1), lo, middle - 1, middle, end - 1, end] {
                self.look_at(problem, g);
            }
            self.settle(problem);
            let cost = self.descent.cost();
            if cost <= self.cost || cost < self.best_cost * (1.0 + ACCEPT_WITHIN) {
                self.cost = cost;
                if cost < self.best_cost {
                    self.best_cost = cost;
                    self.best.clone_from(&self.tour);
                }
            } else {
                let first_change = self
                    .tour
                    .iter()
                    .zip(&self.saved)
                    .position(|(a, b)| a != b)
                    .unwrap_or(0);
                self.descent
                    .change_tour(problem, &self.tour, &self.saved, first_change);
                std::mem::swap(&mut self.tour, &mut self.saved);
            }
        }
    }

    /// Queues the cluster at position `g` of the tour, if there is one.
    fn look_at(&mut self, problem: &Problem, g: usize) {
        if let Some(&p) = self.tour.get(g) {
            let cluster = problem.cluster_of(p);
            if !std::mem::replace(&mut self.queued[cluster], true) {
                self.queue.push(cluster);
            }
        }
    }

    /// Applies improving moves around the queued clusters until none is left: order moves
    /// that join a near head, and each cluster's best hover point for its neighbours.
    fn settle(&mut self, problem: &Problem) {
        while let Some(cluster) = self.queue.pop() {
            self.queued[cluster] = false;
            let g = self.descent.position[cluster];
            if let Some((lo, hi)) = self.improve_order_at(problem, g) {
                for changed in [lo.wrapping_sub(1), lo, lo + 1, lo + 2, lo + 3] {
                    self.look_at(problem, changed);
                }
                for changed in hi.saturating_sub(3)..=hi + 1 {
                    self.look_at(problem, changed);
                }
            } else if self.improve_point_at(problem, g) {
                for changed in [g.wrapping_sub(1), g, g + 1] {
                    self.look_at(problem, changed);
                }
            }
        }
    }

    /// The first improving order move of a window that starts at `g` (ends as the descent's
    /// candidate lists pick them), applied; the window.
    fn improve_order_at(&mut self, problem: &Problem, lo: usize) -> Option<(usize, usize)> {
        if lo + 1 >= self.tour.len() {
            return None;
        }
        self.descent.window_ends(problem, &self.tour, lo);
        for e in 0..self.descent.ends.len() {
            let hi = self.descent.ends[e];
            if self
                .descent
                .try_window_moves(problem, &mut self.tour, lo, hi)
            {
                return Some((lo, hi));
            }
        }
        None
    }

    /// Moves the visit at `g` to its cluster's best candidate for the visits before and after
    /// it, if that lowers the cost; whether it moved.
    fn improve_point_at(&mut self, problem: &Problem, g: usize) -> bool {
        let cluster = problem.cluster_of(self.tour[g]);
        let k = problem.candidates_per_cluster;
        let previous = g.checked_sub(1).map(|before| self.tour[before]);
        let next = self.tour.get(g + 1).copied();
        let packets_in = self.descent.packets_before(problem, g);
        let packets_out = self.descent.packets_after(g);
        let cost_at = |p: usize| {
            let arrival = match previous {
                Some(previous) => packets_in * problem.flight_time_s(previous, p),
                None => problem.departure_cost_s(p),
            };
            arrival + packets_out * problem.leg_time_s(p, next)
        };
        let current = self.tour[g];
        let current_cost = cost_at(current);
        let (best, best_cost) = (cluster * k..(cluster + 1) * k)
            .map(|p| (p, cost_at(p)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a cluster has candidates");
        if best == current || best_cost >= current_cost - RELATIVE_GAIN * self.cost.abs() {
            return false;
        }
        self.descent.move_point(problem, &mut self.tour, g, best);
        true
    }

    /// Every hover point of the tour re-chosen by the exact DP for its order, if that is better;
    /// the descent then goes on around the clusters whose point moved.
    fn reoptimise_points(&mut self, problem: &Problem) {
        let order: Vec<usize> = self.tour.iter().map(|&p| problem.cluster_of(p)).collect();
        let selected = select_layered_dp(problem, &order).tour.points;
        let Some(first_change) = selected.iter().zip(&self.tour).position(|(a, b)| a != b) else {
            return;
        };
        self.descent
            .change_tour(problem, &self.tour, &selected, first_change);
        if self.descent.cost() >= self.cost {
            self.descent
                .change_tour(problem, &selected, &self.tour, first_change);
            return;
        }
        let previous = std::mem::replace(&mut self.tour, selected);
        let moved: Vec<usize> = (first_change..previous.len())
            .filter(|&g| self.tour[g] != previous[g])
            .collect();
        for g in moved {
            self.look_at(problem, g);
        }
        self.settle(problem);
        self.cost = self.descent.cost();
        if self.cost < self.best_cost {
            self.best_cost = self.cost;
            self.best.clone_from(&self.tour);
        }
    }
}
