//! The paper's weighted A* over the layered graph (Algorithm 1), with a consistent heuristic.
//!
//! From candidate `p` of layer `g`, the remaining cost is at least
//! `W_g (T_hov(p) + dist(p, disk_{g+1}) / v)` plus, for every later layer `j`, `W_j` times the
//! cheapest "hover here, then reach the next disk" of any of its candidates. Candidates lie within
//! `candidate_reach_m` of their head, so `|p - head_{g+1}| - reach` bounds the flight from below;
//! the last layer's bound is the exact return flight. The first flight, from the UAV's position,
//! is part of every path's start cost. The bound is consistent, so with weight 1
//! the first time the goal leaves the frontier its cost is optimal.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{leg_cost, no_visits, SelectedTour};
use crate::evaluation::Tour;
use crate::model::Problem;

// Long: one A* search; its bound, heuristic, open list and path read-back share the layer
// arrays, which split functions would pass around together.
pub fn select_weighted_astar(problem: &Problem, order: &[usize], weight: f64) -> SelectedTour {
    let k = problem.candidates_per_cluster;
    let layers = order.len();
    if layers == 0 {
        return no_visits(problem);
    }
    let packets = problem.cumulative_packets(order.iter().copied());
    let next_leg_bound_s = |layer: usize, point: usize| -> f64 {
        let hover_s = problem.candidate_hover_s[point];
        match order.get(layer + 1) {
            Some(&next) => {
                let head = problem.clusters[next].head_in_map;
                let distance_m = (problem.candidate_in_map(point) - head).norm();
                hover_s + (distance_m - problem.candidate_reach_m).max(0.0) / problem.speed_mps
            }
            None => problem.leg_time_s(point, None),
        }
    };
    // later_bound[g]: lower bound of everything from layer g on.
    let mut later_bound = vec![0.0; layers + 1];
    for layer in (0..layers).rev() {
        let base = order[layer] * k;
        let cheapest = (base..base + k)
            .map(|point| next_leg_bound_s(layer, point))
            .fold(f64::INFINITY, f64::min);
        later_bound[layer] = later_bound[layer + 1] + packets[layer] * cheapest;
    }
    let heuristic = |layer: usize, point: usize| {
        packets[layer] * next_leg_bound_s(layer, point) + later_bound[layer + 1]
    };

    // Node `layer * k + c` is candidate c of the layer; node `layers * k` is the return to start.
    let goal = layers * k;
    let mut best = vec![f64::INFINITY; goal + 1];
    let mut parent = vec![usize::MAX; goal + 1];
    let mut closed = vec![false; goal + 1];
    let mut frontier = BinaryHeap::with_capacity(4 * k);
    // The first flight carries the packets on board (none before take-off).
    for (c, reached) in best[..k].iter_mut().enumerate() {
        let point = order[0] * k + c;
        *reached = problem.departure_cost_s(point);
        frontier.push(Reverse((
            Priority(*reached + weight * heuristic(0, point)),
            c,
        )));
    }
    while let Some(Reverse((_, node))) = frontier.pop() {
        if closed[node] {
            continue;
        }
        closed[node] = true;
        if node == goal {
            break;
        }
        let (layer, c) = (node / k, node % k);
        let from = order[layer] * k + c;
        if layer + 1 == layers {
            let reached = best[node] + leg_cost(problem, packets[layer], from, None);
            if reached < best[goal] {
                best[goal] = reached;
                parent[goal] = node;
                frontier.push(Reverse((Priority(reached), goal)));
            }
            continue;
        }
        let to_base = order[layer + 1] * k;
        for q in 0..k {
            let successor = (layer + 1) * k + q;
            if closed[successor] {
                continue;
            }
            let reached = best[node] + leg_cost(problem, packets[layer], from, Some(to_base + q));
            if reached < best[successor] {
                best[successor] = reached;
                parent[successor] = node;
                let f = reached + weight * heuristic(layer + 1, to_base + q);
                frontier.push(Reverse((Priority(f), successor)));
            }
        }
    }
    let mut points = vec![0; layers];
    let mut node = parent[goal];
    for layer in (0..layers).rev() {
        points[layer] = order[layer] * k + node % k;
        node = parent[node];
    }
    SelectedTour {
        tour: Tour { points },
        total_aoi_s: best[goal] - problem.aoi_offset_s,
    }
}

/// A frontier priority: costs are finite, so `total_cmp` is a total order that agrees with `<`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Priority(f64);

impl Eq for Priority {}

impl PartialOrd for Priority {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Priority {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}
