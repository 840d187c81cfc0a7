//! One descent of the local search: the tour's prefix sums (packets on board, weighted and
//! unweighted leg costs, forward and reversed) so that a move that rearranges a window of the
//! tour in stretches is priced in O(stretches), and the passes that apply the first improving
//! move until none improves.

use super::*;

/// Scratch state of one descent, reused across descents.
#[derive(Clone)]
pub(super) struct Descent {
    legs: LegTimes,
    /// Set for tours of more than `CANDIDATE_LISTS_MIN_VISITS` visits.
    pub(super) nearest_heads: Option<NearestHeads>,
    /// position[c]: where cluster c is in the current tour (only the tour's set).
    pub(super) position: Vec<usize>,
    /// The window ends a pass tries for one window start.
    pub(super) ends: Vec<usize>,
    /// packets[g]: W_g, the packets on board when leaving visit g.
    packets: Vec<f64>,
    /// weighted[g]: the first flight's cost plus the sum of W_i c_i over the legs i < g (c_i:
    /// hover at visit i, fly on).
    weighted: Vec<f64>,
    /// unweighted[g]: sum of c_i over the legs i < g.
    unweighted: Vec<f64>,
    /// backward[g]: sum over 0 < i <= g of b_i, the leg from visit i back to visit i - 1
    /// (hover at i, fly to i - 1), what a reversed stretch flies.
    backward: Vec<f64>,
    /// weighted_backward[g]: sum over 0 < i <= g of W_(i-1) b_i.
    weighted_backward: Vec<f64>,
    window: Vec<usize>,
}

impl Descent {
    pub(super) fn new(clusters: usize) -> Self {
        Self {
            legs: LegTimes::default(),
            nearest_heads: None,
            position: Vec::new(),
            ends: Vec::new(),
            packets: Vec::with_capacity(clusters),
            weighted: Vec::with_capacity(clusters + 1),
            unweighted: Vec::with_capacity(clusters + 1),
            backward: Vec::with_capacity(clusters),
            weighted_backward: Vec::with_capacity(clusters),
            window: Vec::with_capacity(clusters),
        }
    }

    /// Descends from `tour` to a local optimum of the `windows` it tries; returns it with its
    /// total AoI. With `reoptimised_moves` (and M small enough), the optimum also resists the
    /// moves of `improve_with_reoptimised_points`.
    pub(super) fn run(
        &mut self,
        problem: &Problem,
        tour: Vec<usize>,
        windows: Windows,
        reoptimised_moves: bool,
    ) -> (Vec<usize>, f64) {
        self.nearest_heads = match windows {
            Windows::NearHeads if tour.len() > CANDIDATE_LISTS_MIN_VISITS => {
                Some(NearestHeads::of_tour(problem, &tour))
            }
            _ => None,
        };
        self.descend_from(problem, tour, reoptimised_moves)
    }

    /// `run`'s descent, with the windows `nearest_heads` allows.
    pub(super) fn descend_from(
        &mut self,
        problem: &Problem,
        mut tour: Vec<usize>,
        reoptimised_moves: bool,
    ) -> (Vec<usize>, f64) {
        loop {
            let order: Vec<usize> = tour.iter().map(|&p| problem.cluster_of(p)).collect();
            let selected = select_layered_dp(problem, &order);
            tour = selected.tour.points;
            if self.improve_order(problem, &mut tour) {
                continue;
            }
            if !reoptimised_moves || order.len() > REOPTIMISED_MOVES_MAX_CLUSTERS {
                return (tour, selected.total_aoi_s);
            }
            match improve_with_reoptimised_points(problem, &order, selected.total_aoi_s) {
                Some(better) => tour = better,
                None => return (tour, selected.total_aoi_s),
            }
        }
    }

    /// Applies improving order moves with the hover points fixed; whether any applied.
    pub(super) fn improve_order(&mut self, problem: &Problem, tour: &mut [usize]) -> bool {
        let n = tour.len();
        let mut improved_any = false;
        self.prepare(problem, tour);
        let mut improved = true;
        while improved {
            improved = false;
            for lo in 0..n {
                self.window_ends(problem, tour, lo);
                for e in 0..self.ends.len() {
                    if self.try_window_moves(problem, tour, lo, self.ends[e]) {
                        improved = true;
                        improved_any = true;
                    }
                }
            }
        }
        improved_any
    }

    /// The ends `hi > lo` of the windows a pass tries from `lo`, ascending: all of them, or on
    /// long tours those whose moves join a near head: `tour[hi]` or a neighbour of it next to
    /// `tour[lo]`'s cluster, `tour[hi]` next to the visit before `lo` (or the departure), the
    /// short windows and the one reaching the tour's end (a move to the landing).
    pub(super) fn window_ends(&mut self, problem: &Problem, tour: &[usize], lo: usize) {
        let n = tour.len();
        self.ends.clear();
        let Some(nearest) = &self.nearest_heads else {
            self.ends.extend(lo + 1..n);
            return;
        };
        self.ends.extend(lo + 1..n.min(lo + MAX_STRETCH + 2));
        self.ends.push(n - 1);
        for &near in nearest.of_cluster(problem.cluster_of(tour[lo])) {
            let at = self.position[near];
            self.ends.extend([at.saturating_sub(1), at, at + 1]);
        }
        let before = match lo {
            0 => nearest.of_departure.as_slice(),
            _ => nearest.of_cluster(problem.cluster_of(tour[lo - 1])),
        };
        self.ends
            .extend(before.iter().map(|&near| self.position[near]));
        self.ends.retain(|&hi| hi > lo && hi < n);
        self.ends.sort_unstable();
        self.ends.dedup();
    }

    /// Tries the moves that rearrange positions `lo..=hi` and applies the first that improves.
    pub(super) fn try_window_moves(
        &mut self,
        problem: &Problem,
        tour: &mut [usize],
        lo: usize,
        hi: usize,
    ) -> bool {
        let span = hi - lo + 1;
        for len in 1..=MAX_STRETCH.min(span - 1) {
            for reversed in [false, true] {
                // The stretch at the window's front moves to its back, and vice versa.
                let to_back = [
                    Stretch::forward(lo + len, hi),
                    Stretch::new(lo, lo + len - 1, reversed),
                ];
                let to_front = [
                    Stretch::new(hi + 1 - len, hi, reversed),
                    Stretch::forward(lo, hi - len),
                ];
                if self.apply_if_better(problem, tour, lo, hi, &to_back)
                    || self.apply_if_better(problem, tour, lo, hi, &to_front)
                {
                    return true;
                }
            }
        }
        let swap_ends = [
            Stretch::forward(hi, hi),
            Stretch::forward(lo + 1, hi - 1),
            Stretch::forward(lo, lo),
        ];
        let adjacent = [swap_ends[0], swap_ends[2]];
        let swap: &[Stretch] = if span > 2 { &swap_ends } else { &adjacent };
        if self.apply_if_better(problem, tour, lo, hi, swap) {
            return true;
        }
        // 2-opt: the whole window reversed.
        self.apply_if_better(problem, tour, lo, hi, &[Stretch::new(lo, hi, true)])
    }

    pub(super) fn apply_if_better(
        &mut self,
        problem: &Problem,
        tour: &mut [usize],
        lo: usize,
        hi: usize,
        stretches: &[Stretch],
    ) -> bool {
        let current = self.weighted[tour.len()];
        let candidate = self.cost_with_window(problem, tour, lo, hi, stretches);
        if candidate >= current * (1.0 - RELATIVE_GAIN) {
            return false;
        }
        self.window.clear();
        for s in stretches {
            if s.reversed {
                self.window.extend(tour[s.first..=s.last].iter().rev());
            } else {
                self.window.extend_from_slice(&tour[s.first..=s.last]);
            }
        }
        tour[lo..=hi].copy_from_slice(&self.window);
        self.rebuild_from(problem, tour, lo);
        true
    }

    /// Tables for a pass of order moves over `tour` (whose points the moves only permute).
    pub(super) fn prepare(&mut self, problem: &Problem, tour: &[usize]) {
        self.legs.fill(problem, tour);
        self.rebuild(problem, tour);
    }

    /// The prefix sums and positions of `tour`, a permutation of the points `prepare` saw.
    pub(super) fn rebuild(&mut self, problem: &Problem, tour: &[usize]) {
        self.rebuild_from(problem, tour, 0);
    }

    /// `rebuild` after a change to positions `lo..` only: the sums over the legs before
    /// `lo - 1` stay, the rest is summed again in the same order (so to the same bits).
    pub(super) fn rebuild_from(&mut self, problem: &Problem, tour: &[usize], lo: usize) {
        let n = tour.len();
        self.position.resize(problem.cluster_count(), 0);
        for (g, &p) in tour.iter().enumerate().skip(lo) {
            self.position[problem.cluster_of(p)] = g;
        }
        self.packets.truncate(lo);
        let mut packets = self
            .packets
            .last()
            .copied()
            .unwrap_or(problem.packets_on_board);
        for &p in &tour[lo..] {
            packets += f64::from(problem.clusters[problem.cluster_of(p)].node_count);
            self.packets.push(packets);
        }
        // The leg into visit lo (from lo - 1, or the departure) is the first that changed.
        let first_leg = lo.saturating_sub(1);
        self.weighted.truncate(first_leg + 1);
        self.unweighted.truncate(first_leg + 1);
        if lo == 0 {
            self.weighted.clear();
            self.weighted
                .push(tour.first().map_or(0.0, |&p| self.legs.departure_cost_s(p)));
            self.unweighted.clear();
            self.unweighted.push(0.0);
        }
        for g in first_leg..n {
            let leg = self.legs.leg_time_s(tour[g], tour.get(g + 1).copied());
            self.weighted.push(self.weighted[g] + self.packets[g] * leg);
            self.unweighted.push(self.unweighted[g] + leg);
        }
        let first_backward = lo.max(1);
        self.backward.truncate(first_backward);
        self.weighted_backward.truncate(first_backward);
        if self.backward.is_empty() {
            self.backward.push(0.0);
            self.weighted_backward.push(0.0);
        }
        for g in first_backward..n {
            let leg = self.legs.leg_time_s(tour[g], Some(tour[g - 1]));
            self.backward.push(self.backward[g - 1] + leg);
            self.weighted_backward
                .push(self.weighted_backward[g - 1] + self.packets[g - 1] * leg);
        }
    }

    /// The sums of `current` (which they were built for) made those of `next`, a tour of the
    /// same clusters that differs from position `first_change` on (hover points included).
    pub(super) fn change_tour(
        &mut self,
        problem: &Problem,
        current: &[usize],
        next: &[usize],
        first_change: usize,
    ) {
        for &p in &next[first_change..] {
            let old = current[self.position[problem.cluster_of(p)]];
            if old != p {
                self.legs.replace_point(problem, old, p);
            }
        }
        self.rebuild_from(problem, next, first_change);
    }

    /// Visit `g`'s hover point replaced by `point` (of the same cluster), the sums rebuilt.
    pub(super) fn move_point(
        &mut self,
        problem: &Problem,
        tour: &mut [usize],
        g: usize,
        point: usize,
    ) {
        self.legs.replace_point(problem, tour[g], point);
        tour[g] = point;
        self.rebuild_from(problem, tour, g);
    }

    /// The packets on board on the way into visit `g`.
    pub(super) fn packets_before(&self, problem: &Problem, g: usize) -> f64 {
        match g {
            0 => problem.packets_on_board,
            _ => self.packets[g - 1],
        }
    }

    /// The packets on board on the way out of visit `g`.
    pub(super) fn packets_after(&self, g: usize) -> f64 {
        self.packets[g]
    }

    /// The weighted cost of the tour the sums were built for (without the AoI offset).
    pub(super) fn cost(&self) -> f64 {
        *self.weighted.last().expect("the sums of a tour")
    }

    /// The weighted cost (without the AoI offset) of `tour` with positions `lo..=hi` replaced by
    /// `stretches` of it, in O(number of stretches): the legs inside a forward stretch keep their
    /// times and all gain the same number of packets; inside a reversed one, the leg from visit
    /// g back to g - 1 carries the packets brought in plus those of visits g..=last, so its cost
    /// is a difference of the `backward` and `weighted_backward` prefix sums too.
    pub(super) fn cost_with_window(
        &self,
        problem: &Problem,
        tour: &[usize],
        lo: usize,
        hi: usize,
        stretches: &[Stretch],
    ) -> f64 {
        let packets_before = |g: usize| self.packets_before(problem, g);
        let (mut total, mut packets, mut previous) = match lo {
            0 => (0.0, problem.packets_on_board, None),
            _ => (
                self.weighted[lo - 1],
                self.packets[lo - 1],
                Some(tour[lo - 1]),
            ),
        };
        for s in stretches {
            let entry = tour[if s.reversed { s.last } else { s.first }];
            total += match previous {
                Some(previous) => packets * self.legs.leg_time_s(previous, Some(entry)),
                None => self.legs.departure_cost_s(entry),
            };
            if s.reversed {
                let (first, last) = (s.first, s.last);
                total += (packets + self.packets[last])
                    * (self.backward[last] - self.backward[first])
                    - (self.weighted_backward[last] - self.weighted_backward[first]);
                packets += self.packets[last] - packets_before(first);
                previous = Some(tour[first]);
            } else {
                let shift = packets - packets_before(s.first);
                total += self.weighted[s.last] - self.weighted[s.first]
                    + shift * (self.unweighted[s.last] - self.unweighted[s.first]);
                packets = self.packets[s.last] + shift;
                previous = Some(tour[s.last]);
            }
        }
        let last = previous.expect("a window holds at least one visit");
        total += packets * self.legs.leg_time_s(last, tour.get(hi + 1).copied());
        total + (self.weighted[tour.len()] - self.weighted[hi + 1])
    }
}
