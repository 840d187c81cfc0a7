//! Splitting the clusters among the UAVs. `sweep` is the naive baseline: clusters sorted by
//! angle around the base, cut into equal-count sectors, sector k to UAV k. `search` starts from
//! several sweeps (rotated, every assignment of sectors to UAVs for small fleets) and improves
//! the best with inter-route moves: relocate one cluster to another UAV, or swap two nearby
//! clusters of two UAVs. A move is screened with the routes' hover points fixed and applied only
//! if, after re-ordering both routes and re-choosing their hover points (layered DP), the two
//! routes' exact total AoI went down. Under energy budgets, at any size, the best split is then
//! repaired (`repair`): a split that some UAV cannot fly loses packets, so clusters of the
//! routes that need more than their budgets go to the UAVs with energy to spare, the least AoI
//! per joule saved first, then the same moves as the search, each judged first by the energy
//! beyond the budgets and then by the AoI (`routes::Pricing::EnergyFirst`). Everything is
//! deterministic.

use nalgebra::Point2;

use super::routes::{Pricing, Route, Score, UavProblem};
use crate::parallel::map_in_parallel;
use crate::solvers::nearest_neighbour_order_among;

/// Clusters of each UAV, unordered, from the equal-count sweep around `center` whose sectors
/// start `rotation` clusters past the first one east of it, sector k to UAV `sector_owner[k]`.
pub(crate) fn sweep_shares(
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
fn route_of(uav: &UavProblem, share: &[usize]) -> Route {
    let order = nearest_neighbour_order_among(&uav.problem, share);
    uav.improve_order(uav.route(order, Pricing::AoiOnly), Pricing::AoiOnly)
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
/// ends above the baseline sweep's own routes; under budgets, that split is repaired
/// (`Pricing::EnergyFirst`).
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
    let mut starts: Vec<(Score, Vec<Vec<usize>>)> = Vec::new();
    for rotation in 0..sector_width {
        for owners in &owner_choices {
            if rotation == 0 && *owners == baseline {
                continue;
            }
            let shares = sweep_shares(&heads, center, rotation, owners);
            let score = total_score(uavs.iter().zip(&shares).map(|(uav, share)| {
                let order = nearest_neighbour_order_among(&uav.problem, share);
                uav.route(order, Pricing::AoiOnly)
            }));
            starts.push((score, shares));
        }
    }
    starts.sort_by(|a, b| a.0.cmp(&b.0, Pricing::AoiOnly));
    starts.dedup_by(|a, b| a.1 == b.1);
    let baseline_shares = sweep_shares(&heads, center, 0, &baseline);
    let chosen: Vec<Vec<Vec<usize>>> = std::iter::once(baseline_shares)
        .chain(starts.into_iter().map(|(_, shares)| shares))
        .take(SEARCH_STARTS)
        .collect();
    // The starts are independent: improved side by side, the first cheapest one wins.
    let best = map_in_parallel(&chosen, |shares| {
        let mut routes: Vec<Route> = uavs
            .iter()
            .zip(shares)
            .map(|(uav, share)| route_of(uav, share))
            .collect();
        improve(uavs, &heads, &mut routes, Pricing::AoiOnly);
        routes
    })
    .into_iter()
    .min_by(|a, b| {
        let score = |routes: &[Route]| total_score(routes.iter().cloned());
        score(a).cmp(&score(b), Pricing::AoiOnly)
    })
    .expect("at least one start");
    if uavs.iter().all(|uav| uav.problem.energy_budget_j.is_none()) {
        return best;
    }
    // The repair judges routes by their least-energy excess: price the winner's.
    let mut best: Vec<Route> = (uavs.iter().zip(best))
        .map(|(uav, route)| uav.route(route.order, Pricing::EnergyFirst))
        .collect();
    if total_score(best.iter().cloned()).excess_j > 0.0 {
        repair(uavs, &heads, &mut best);
    }
    best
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

fn total_score(routes: impl Iterator<Item = Route>) -> Score {
    let zero = Score {
        excess_j: 0.0,
        cost_s: 0.0,
    };
    routes.fold(zero, |sum, route| sum.plus(Score::of(&route)))
}

/// Lowers the energy the routes need beyond their budgets: while a relocation of a cluster of
/// a route with an excess lowers the total excess, the one that costs the least AoI per joule
/// saved (screened with fixed points, then confirmed with both routes re-ordered; a refused
/// one is not screened again), as a knapsack's greedy takes the cheapest weight first; then
/// `improve`'s moves that keep the excess.
fn repair(uavs: &[UavProblem], heads: &[Point2<f64>], routes: &mut [Route]) {
    let pricing = Pricing::EnergyFirst;
    let mut refused: std::collections::HashSet<(usize, usize)> = Default::default();
    // (AoI added per joule saved, cluster, from, to, the rest of from, the points of to)
    type Move = (f64, usize, usize, usize, Vec<usize>, Vec<usize>);
    loop {
        let mut best: Option<Move> = None;
        for from in (0..routes.len()).filter(|&r| routes[r].excess_j > 0.0) {
            let before_from = uavs[from].screening_score(&routes[from], pricing);
            for (at, &cluster) in routes[from].order.iter().enumerate() {
                let rest = without(&routes[from].points, at);
                let rest_score = uavs[from].fixed_points_score(&rest);
                for to in (0..routes.len()).filter(|&to| to != from) {
                    if refused.contains(&(cluster, to)) {
                        continue;
                    }
                    let before = before_from.plus(uavs[to].screening_score(&routes[to], pricing));
                    let (score, points) =
                        uavs[to].cheapest_insertion(&routes[to].points, cluster, pricing);
                    let after = rest_score.plus(score);
                    let saved_j = before.excess_j - after.excess_j;
                    let per_joule = (after.cost_s - before.cost_s) / saved_j;
                    if saved_j > 0.0 && best.as_ref().is_none_or(|b| per_joule < b.0) {
                        best = Some((per_joule, cluster, from, to, rest.clone(), points));
                    }
                }
            }
        }
        let Some((_, cluster, from, to, rest, points)) = best else {
            break;
        };
        if !confirm(uavs, routes, (from, &rest), (to, &points), pricing) {
            refused.insert((cluster, to));
        }
    }
    improve(uavs, heads, routes, pricing);
}

/// Relocations and swaps between routes until none helps (as `pricing` judges).
fn improve(uavs: &[UavProblem], heads: &[Point2<f64>], routes: &mut [Route], pricing: Pricing) {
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
            improved |= relocate(uavs, routes, cluster, pricing);
        }
        for (cluster, near) in neighbours.iter().enumerate() {
            for &other in near {
                improved |= swap(uavs, routes, cluster, other, pricing);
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

/// Moves `cluster` to the UAV where it saves most (`Score`), if any.
fn relocate(uavs: &[UavProblem], routes: &mut [Route], cluster: usize, pricing: Pricing) -> bool {
    let (from, at) = owner_of(routes, cluster);
    let rest = without(&routes[from].points, at);
    let rest_score = uavs[from].fixed_points_score(&rest);
    let screening = |k: usize| uavs[k].screening_score(&routes[k], pricing);
    // The UAV whose route the move changes least (or improves most), with both routes'
    // scores before and after.
    let best = (0..routes.len())
        .filter(|&to| to != from)
        .map(|to| {
            let (score, points) = uavs[to].cheapest_insertion(&routes[to].points, cluster, pricing);
            let before = screening(from).plus(screening(to));
            let after = rest_score.plus(score);
            (after.minus(before), after, before, to, points)
        })
        .min_by(|a, b| a.0.cmp(&b.0, pricing));
    let Some((_, after, before, to, points)) = best else {
        return false;
    };
    if !after.improves_on(&before, pricing) {
        return false;
    }
    confirm(uavs, routes, (from, &rest), (to, &points), pricing)
}

/// Exchanges `cluster` and `other` if they are on different routes and that pays.
fn swap(
    uavs: &[UavProblem],
    routes: &mut [Route],
    cluster: usize,
    other: usize,
    pricing: Pricing,
) -> bool {
    let ((a, at_a), (b, at_b)) = (owner_of(routes, cluster), owner_of(routes, other));
    if a == b {
        return false;
    }
    let (score_a, points_a) =
        uavs[a].cheapest_insertion(&without(&routes[a].points, at_a), other, pricing);
    let (score_b, points_b) =
        uavs[b].cheapest_insertion(&without(&routes[b].points, at_b), cluster, pricing);
    let before = (uavs[a].screening_score(&routes[a], pricing))
        .plus(uavs[b].screening_score(&routes[b], pricing));
    if !score_a.plus(score_b).improves_on(&before, pricing) {
        return false;
    }
    confirm(uavs, routes, (a, &points_a), (b, &points_b), pricing)
}

/// Re-orders the two changed routes, re-chooses their hover points, and keeps them if their
/// exact score went down.
fn confirm(
    uavs: &[UavProblem],
    routes: &mut [Route],
    (a, points_a): (usize, &[usize]),
    (b, points_b): (usize, &[usize]),
    pricing: Pricing,
) -> bool {
    let order_of = |uav: &UavProblem, points: &[usize]| -> Vec<usize> {
        points.iter().map(|&p| uav.problem.cluster_of(p)).collect()
    };
    let new_a = uavs[a].improve_order(
        uavs[a].route(order_of(&uavs[a], points_a), pricing),
        pricing,
    );
    let new_b = uavs[b].improve_order(
        uavs[b].route(order_of(&uavs[b], points_b), pricing),
        pricing,
    );
    let before = Score::of(&routes[a]).plus(Score::of(&routes[b]));
    if !Score::of(&new_a)
        .plus(Score::of(&new_b))
        .improves_on(&before, pricing)
    {
        return false;
    }
    routes[a] = new_a;
    routes[b] = new_b;
    true
}
