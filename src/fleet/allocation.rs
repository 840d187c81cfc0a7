//! Splitting the clusters among the UAVs. `sweep` is the naive baseline: clusters sorted by
//! angle around the base, cut into equal-count sectors, sector k to UAV k. `search` starts from
//! several sweeps (rotated, every assignment of sectors to UAVs for small fleets) and improves
//! the best with inter-route moves: relocate one cluster to another UAV, or swap two nearby
//! clusters of two UAVs. A move is screened with the routes' hover points fixed and applied only
//! if, after re-ordering both routes and re-choosing their hover points (layered DP), the two
//! routes' exact total AoI went down. Everything is deterministic.

use nalgebra::Point2;

use super::routes::{Route, UavProblem, RELATIVE_GAIN};
use crate::parallel::map_in_parallel;
use crate::solvers::nearest_neighbour_order_among;

/// Clusters of each UAV, unordered, from the equal-count sweep around `center` whose sectors
/// start `rotation` clusters past the first one east of it, sector k to UAV `sector_owner[k]`.
pub fn sweep_shares(
    heads: &[Point2<f64>],
    center: Point2<f64>,
    rotation: usize,
    sector_owner: &[usize],
) -> Vec<Vec<usize>> {
    let k = sector_owner.len();
    let mut by_angle: Vec<usize> = (0..heads.len()).collect();
    let angle = |c: usize| {
        let d = heads[c] - center;
        d.y.atan2(d.x).rem_euclid(std::f64::consts::TAU)
    };
    by_angle.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)).then(a.cmp(&b)));
    if !by_angle.is_empty() {
        let shift = rotation % by_angle.len();
        by_angle.rotate_left(shift);
    }
    let mut shares = vec![Vec::new(); k];
    let (size, extra) = (heads.len() / k, heads.len() % k);
    let mut next = by_angle.into_iter();
    for (sector, &owner) in sector_owner.iter().enumerate() {
        let count = size + usize::from(sector < extra);
        shares[owner].extend(next.by_ref().take(count));
    }
    shares
}

/// The route of `share` for a UAV: nearest-neighbour order from where it is, improved.
pub fn route_of(uav: &UavProblem, share: &[usize]) -> Route {
    let order = nearest_neighbour_order_among(&uav.problem, share);
    uav.improve_order(uav.route(order))
}

/// Every way to give K sectors to K UAVs, for fleets small enough to try them all; otherwise
/// sector k to UAV k.
fn sector_owners(k: usize) -> Vec<Vec<usize>> {
    if k > MAX_PERMUTED_FLEET {
        return vec![(0..k).collect()];
    }
    let mut all: Vec<Vec<usize>> = vec![Vec::new()];
    for _ in 0..k {
        let mut longer = Vec::with_capacity(all.len() * k);
        for partial in &all {
            for uav in (0..k).filter(|u| !partial.contains(u)) {
                let mut next = partial.clone();
                next.push(uav);
                longer.push(next);
            }
        }
        all = longer;
    }
    all
}

/// Fleets up to this size try every assignment of sweep sectors to UAVs (4! = 24).
const MAX_PERMUTED_FLEET: usize = 4;
/// Sweeps the local search starts from.
const SEARCH_STARTS: usize = 4;
/// Each cluster's swap partners: its nearest heads.
const SWAP_NEIGHBOURS: usize = 8;

/// The routes of the searched split: every distinct sweep (each rotation within a sector's
/// width; for UAVs that differ, every assignment of sectors to UAVs in small fleets) is costed
/// with nearest-neighbour orders; the baseline sweep and the `SEARCH_STARTS - 1` cheapest
/// others get improved orders and the local search; the best result wins, so the search never
/// ends above the baseline sweep's own routes.
pub fn search(uavs: &[UavProblem], center: Point2<f64>) -> Vec<Route> {
    let heads: Vec<Point2<f64>> = uavs[0]
        .problem
        .clusters
        .iter()
        .map(|c| c.head_in_map)
        .collect();
    let k = uavs.len();
    let sector_width = heads.len().div_ceil(k).max(1);
    let identical = uavs.iter().all(|u| same_uav(&u.problem, &uavs[0].problem));
    let owner_choices = match identical {
        true => vec![(0..k).collect()],
        false => sector_owners(k),
    };
    let baseline: Vec<usize> = (0..k).collect();
    let mut starts: Vec<(f64, Vec<Vec<usize>>)> = Vec::new();
    for rotation in 0..sector_width {
        for owners in &owner_choices {
            if rotation == 0 && *owners == baseline {
                continue;
            }
            let shares = sweep_shares(&heads, center, rotation, owners);
            let cost: f64 = uavs
                .iter()
                .zip(&shares)
                .map(|(uav, share)| {
                    uav.route(nearest_neighbour_order_among(&uav.problem, share))
                        .cost_s
                })
                .sum();
            starts.push((cost, shares));
        }
    }
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    starts.dedup_by(|a, b| a.1 == b.1);
    let baseline_shares = sweep_shares(&heads, center, 0, &baseline);
    let chosen: Vec<Vec<Vec<usize>>> = std::iter::once(baseline_shares)
        .chain(starts.into_iter().map(|(_, shares)| shares))
        .take(SEARCH_STARTS)
        .collect();
    // The starts are independent: improved side by side, the first cheapest one wins.
    map_in_parallel(&chosen, |shares| {
        let mut routes: Vec<Route> = uavs
            .iter()
            .zip(shares)
            .map(|(uav, share)| route_of(uav, share))
            .collect();
        improve(uavs, &heads, &mut routes);
        routes
    })
    .into_iter()
    .min_by(|a, b| total_cost(a).total_cmp(&total_cost(b)))
    .expect("at least one start")
}

/// Two UAVs the allocation cannot tell apart: same position, packets, ages and base.
fn same_uav(a: &crate::model::Problem, b: &crate::model::Problem) -> bool {
    (
        a.departure_in_map,
        a.start_in_map,
        a.packets_on_board,
        a.age_on_board_s,
    ) == (
        b.departure_in_map,
        b.start_in_map,
        b.packets_on_board,
        b.age_on_board_s,
    )
}

fn total_cost(routes: &[Route]) -> f64 {
    routes.iter().map(|r| r.cost_s).sum()
}

/// Relocations and swaps between routes until none helps.
fn improve(uavs: &[UavProblem], heads: &[Point2<f64>], routes: &mut [Route]) {
    let m = heads.len();
    let neighbours: Vec<Vec<usize>> = (0..m)
        .map(|c| {
            let mut others: Vec<usize> = (0..m).filter(|&d| d != c).collect();
            others.sort_by(|&a, &b| {
                let distance = |d: usize| (heads[d] - heads[c]).norm();
                distance(a).total_cmp(&distance(b)).then(a.cmp(&b))
            });
            others.truncate(SWAP_NEIGHBOURS);
            others
        })
        .collect();
    loop {
        let mut improved = false;
        for cluster in 0..m {
            improved |= relocate(uavs, routes, cluster);
        }
        for (cluster, near) in neighbours.iter().enumerate() {
            for &other in near {
                improved |= swap(uavs, routes, cluster, other);
            }
        }
        if !improved {
            return;
        }
    }
}

fn owner_of(routes: &[Route], cluster: usize) -> (usize, usize) {
    routes
        .iter()
        .enumerate()
        .find_map(|(r, route)| {
            route
                .order
                .iter()
                .position(|&c| c == cluster)
                .map(|at| (r, at))
        })
        .expect("every cluster is on a route")
}

fn without(points: &[usize], at: usize) -> Vec<usize> {
    let mut rest = points.to_vec();
    rest.remove(at);
    rest
}

/// Moves `cluster` to the UAV where it saves most, if any.
fn relocate(uavs: &[UavProblem], routes: &mut [Route], cluster: usize) -> bool {
    let (from, at) = owner_of(routes, cluster);
    let rest = without(&routes[from].points, at);
    let rest_cost = uavs[from].fixed_points_cost_s(&rest);
    let best = (0..routes.len())
        .filter(|&to| to != from)
        .map(|to| {
            let (cost, points) = uavs[to].cheapest_insertion(&routes[to].points, cluster);
            let delta = rest_cost + cost - routes[from].cost_s - routes[to].cost_s;
            (delta, to, points)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let Some((delta, to, points)) = best else {
        return false;
    };
    let before = routes[from].cost_s + routes[to].cost_s;
    if delta >= -RELATIVE_GAIN * before {
        return false;
    }
    confirm(uavs, routes, (from, &rest), (to, &points))
}

/// Exchanges `cluster` and `other` if they are on different routes and that pays.
fn swap(uavs: &[UavProblem], routes: &mut [Route], cluster: usize, other: usize) -> bool {
    let ((a, at_a), (b, at_b)) = (owner_of(routes, cluster), owner_of(routes, other));
    if a == b {
        return false;
    }
    let (cost_a, points_a) = uavs[a].cheapest_insertion(&without(&routes[a].points, at_a), other);
    let (cost_b, points_b) = uavs[b].cheapest_insertion(&without(&routes[b].points, at_b), cluster);
    let before = routes[a].cost_s + routes[b].cost_s;
    if cost_a + cost_b >= before * (1.0 - RELATIVE_GAIN) {
        return false;
    }
    confirm(uavs, routes, (a, &points_a), (b, &points_b))
}

/// Re-orders the two changed routes, re-chooses their hover points, and keeps them if their
/// exact cost went down.
fn confirm(
    uavs: &[UavProblem],
    routes: &mut [Route],
    (a, points_a): (usize, &[usize]),
    (b, points_b): (usize, &[usize]),
) -> bool {
    let order_of = |uav: &UavProblem, points: &[usize]| -> Vec<usize> {
        points.iter().map(|&p| uav.problem.cluster_of(p)).collect()
    };
    let new_a = uavs[a].improve_order(uavs[a].route(order_of(&uavs[a], points_a)));
    let new_b = uavs[b].improve_order(uavs[b].route(order_of(&uavs[b], points_b)));
    let before = routes[a].cost_s + routes[b].cost_s;
    if new_a.cost_s + new_b.cost_s >= before * (1.0 - RELATIVE_GAIN) {
        return false;
    }
    routes[a] = new_a;
    routes[b] = new_b;
    true
}
