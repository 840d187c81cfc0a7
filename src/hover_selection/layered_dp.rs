//! The exact layered dynamic programme: O(M K^2) for M layers of K candidates.

use super::{leg_cost, no_visits, SelectedTour};
use crate::evaluation::Tour;
use crate::model::Problem;

pub fn select_layered_dp(problem: &Problem, order: &[usize]) -> SelectedTour {
    let k = problem.candidates_per_cluster;
    let (Some(&first_cluster), Some(&last_cluster)) = (order.first(), order.last()) else {
        return no_visits(problem);
    };
    let packets = problem.cumulative_packets(order.iter().copied());
    // cost[p]: the cheapest way to arrive at candidate p of the current layer.
    let mut cost: Vec<f64> = (first_cluster * k..(first_cluster + 1) * k)
        .map(|p| problem.departure_cost_s(p))
        .collect();
    let mut next_cost = vec![0.0; k];
    let mut arrival = vec![0.0; k];
    let mut parent = vec![0u8; order.len() * k];
    for (layer, pair) in order.windows(2).enumerate() {
        let (from_base, to_base) = (pair[0] * k, pair[1] * k);
        next_cost.fill(f64::INFINITY);
        let layer_parent = &mut parent[(layer + 1) * k..(layer + 2) * k];
        let to_x_m = &problem.candidate_x_m[to_base..to_base + k];
        let to_y_m = &problem.candidate_y_m[to_base..to_base + k];
        for (p, &arrived) in cost.iter().enumerate() {
            // `arrived + leg_cost(..)` for every q, spelled out over the candidates' coordinates
            // so that it vectorises: the same operations in the same order, so the same sums
            // as A*'s.
            let from = from_base + p;
            let (from_x_m, from_y_m) = (problem.candidate_x_m[from], problem.candidate_y_m[from]);
            let hover_s = problem.candidate_hover_s[from];
            for q in 0..k {
                let (dx, dy) = (from_x_m - to_x_m[q], from_y_m - to_y_m[q]);
                let flight_s = (dx * dx + dy * dy).sqrt() / problem.speed_mps;
                arrival[q] = arrived + packets[layer] * (hover_s + flight_s);
            }
            for q in 0..k {
                if arrival[q] < next_cost[q] {
                    next_cost[q] = arrival[q];
                    layer_parent[q] = p as u8;
                }
            }
        }
        std::mem::swap(&mut cost, &mut next_cost);
    }
    let last_packets = packets[order.len() - 1];
    let (mut point, best) = cost
        .iter()
        .enumerate()
        .map(|(p, &arrived)| {
            (
                p,
                arrived + leg_cost(problem, last_packets, last_cluster * k + p, None),
            )
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("a layer has at least one candidate");
    let mut points = vec![0; order.len()];
    for layer in (0..order.len()).rev() {
        points[layer] = order[layer] * k + point;
        point = parent[layer * k + point] as usize;
    }
    SelectedTour {
        tour: Tour { points },
        total_aoi_s: best - problem.aoi_offset_s,
    }
}
