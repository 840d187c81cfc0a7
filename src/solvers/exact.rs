//! The exact optimum: a Held-Karp style dynamic programme over (visited set, last cluster, hover
//! point). The weight of the leg leaving the last cluster is the number of packets on board, B
//! plus those collected so far, which depends only on the visited set, so the programme is exact.

use super::{SolveContext, SolveError, Solver, Strategy};
use crate::evaluation::Tour;
use crate::model::Problem;

pub struct ExactSolver {
    pub max_clusters: u32,
}

/// Bytes per state: the cost (f64) and the parent (u16).
const BYTES_PER_STATE: f64 = 10.0;

impl Solver for ExactSolver {
    fn strategy(&self) -> Strategy {
        Strategy::Exact
    }

    fn solve(&self, problem: &Problem, context: &mut SolveContext) -> Result<Tour, SolveError> {
        let m = problem.cluster_count();
        let k = problem.candidates_per_cluster;
        if m > self.max_clusters as usize {
            let points = (m * k) as f64;
            let states = 2f64.powi(m as i32) * points;
            return Err(SolveError::TooLargeForExact {
                clusters: m,
                limit: self.max_clusters,
                states,
                memory_mib: states * BYTES_PER_STATE / f64::from(1 << 20),
                transitions: states / 2.0 * points,
            });
        }
        Ok(held_karp(problem, context))
    }

    fn solve_within_budget(
        &self,
        problem: &Problem,
        context: &mut SolveContext,
    ) -> Result<Tour, SolveError> {
        let m = problem.cluster_count();
        let limit = (self.max_clusters as usize).min(MAX_CLUSTERS_WITHIN_BUDGET);
        if m > limit {
            return Err(SolveError::TooLargeForExactWithinBudget { clusters: m, limit });
        }
        let budget_j = problem
            .energy_budget_j
            .expect("solve_within_budget is called with a budget");
        Ok(labels_within_budget(problem, budget_j, context))
    }
}

/// The largest M the budgeted programme takes: its states carry fronts of labels, each
/// extended to every unvisited candidate (M = 10 plans in 0.2 s here, M = 12 in 5 s).
pub const MAX_CLUSTERS_WITHIN_BUDGET: usize = 12;

/// One way of having visited a set, ending at a hover point: the weighted leg times so far
/// (the hover there included) and the energy spent, and where it came from.
#[derive(Debug, Clone, Copy)]
struct Label {
    weighted_s: f64,
    energy_j: f64,
    parent_point: u16,
    parent_label: u32,
}

/// Inserts `label` into a front sorted by energy (ascending) and weighted time (strictly
/// descending), unless a label of the front is as cheap in both; drops those it beats.
fn insert_into_front(front: &mut Vec<Label>, label: Label) {
    let at = front.partition_point(|l| l.energy_j <= label.energy_j);
    if at > 0 && front[at - 1].weighted_s <= label.weighted_s {
        return;
    }
    let beaten = front[at..]
        .iter()
        .take_while(|l| l.weighted_s >= label.weighted_s)
        .count();
    front.splice(at..at + beaten, [label]);
}

/// The exact optimum of the spec's budgeted objective: the most packets any plan within
/// `budget_j` collects, then the least total AoI. Labels (weighted time, energy) on (visited
/// set, last hover point), kept Pareto-optimal: the next leg's weight depends only on the set,
/// so a label beaten in both can never finish better. A label that cannot even fly home from
/// its point within the budget is dropped (any way home is at least as long). Every set is a
/// candidate answer, so skipped clusters fall out of the same programme.
// Long: one labelling programme; its label fronts, the budget test and the read-back share
// the per-set arrays, which split functions would pass around six at a time.
pub(super) fn labels_within_budget(
    problem: &Problem,
    budget_j: f64,
    context: &SolveContext,
) -> Tour {
    let m = problem.cluster_count();
    let k = problem.candidates_per_cluster;
    let points = m * k;
    // The programme adds energies in another order than `evaluate`: keep a hair below the
    // budget so that what it accepts, `evaluate` accepts too.
    let budget_j = budget_j - 1e-9 * budget_j.max(1.0);
    let flight_j = |seconds: f64| problem.flight_power_w * seconds;
    let home_j = |p: usize| flight_j(problem.return_time_s(p));
    let packets_of_set = packets_of_every_set(problem);
    let carried = |set: usize| problem.packets_on_board + packets_of_set[set];
    let mut fronts: Vec<Vec<Label>> = vec![Vec::new(); (1 << m) * points];
    for p in 0..points {
        let set = 1 << problem.cluster_of(p);
        let label = Label {
            weighted_s: problem.departure_cost_s(p) + carried(set) * problem.candidate_hover_s[p],
            energy_j: flight_j(problem.departure_time_s(p)) + problem.candidate_energy_j[p],
            parent_point: u16::MAX,
            parent_label: u32::MAX,
        };
        if label.energy_j + home_j(p) <= budget_j {
            insert_into_front(&mut fronts[set * points + p], label);
        }
    }
    context.progress.reset("exact within budget", 1 << m);
    for set in 1..(1usize << m) {
        if set % 64 == 0 {
            context.progress.set_position(set as u64);
        }
        for p in (0..points).filter(|&p| set & (1 << problem.cluster_of(p)) != 0) {
            let front = std::mem::take(&mut fronts[set * points + p]);
            for (index, label) in front.iter().enumerate() {
                for q in (0..points).filter(|&q| set & (1 << problem.cluster_of(q)) == 0) {
                    let target = set | 1 << problem.cluster_of(q);
                    let flight_s = problem.flight_time_s(p, q);
                    let extended = Label {
                        weighted_s: label.weighted_s
                            + carried(set) * flight_s
                            + carried(target) * problem.candidate_hover_s[q],
                        energy_j: label.energy_j
                            + flight_j(flight_s)
                            + problem.candidate_energy_j[q],
                        parent_point: p as u16,
                        parent_label: index as u32,
                    };
                    if extended.energy_j + home_j(q) <= budget_j {
                        insert_into_front(&mut fronts[target * points + q], extended);
                    }
                }
            }
            fronts[set * points + p] = front;
        }
    }
    // (packets collected, total AoI) of every finished label; no visit at all is the way home.
    let total_aoi_s = |set: usize, p: usize, label: &Label| {
        label.weighted_s + carried(set) * problem.return_time_s(p)
            - problem.sampling_offset_s(&members_of_set(set, m))
    };
    let mut best: Option<(f64, f64, usize, usize, usize)> = None;
    for set in 1..(1usize << m) {
        for p in (0..points).filter(|&p| set & (1 << problem.cluster_of(p)) != 0) {
            for (index, label) in fronts[set * points + p].iter().enumerate() {
                let candidate = (packets_of_set[set], total_aoi_s(set, p, label));
                let better = best.is_none_or(|(packets, aoi, ..)| {
                    candidate.0 > packets || (candidate.0 == packets && candidate.1 < aoi)
                });
                if better {
                    best = Some((candidate.0, candidate.1, set, p, index));
                }
            }
        }
    }
    let Some((_, _, mut set, mut point, mut index)) = best else {
        return Tour { points: Vec::new() };
    };
    let mut tour = Vec::new();
    loop {
        tour.push(point);
        let label = fronts[set * points + point][index];
        set &= !(1 << problem.cluster_of(point));
        if set == 0 {
            break;
        }
        (point, index) = (label.parent_point as usize, label.parent_label as usize);
    }
    tour.reverse();
    Tour { points: tour }
}

/// The clusters of the bit mask `set` over `m` clusters, in index order.
pub(crate) fn members_of_set(set: usize, m: usize) -> Vec<usize> {
    (0..m).filter(|&c| set & (1 << c) != 0).collect()
}

/// The packets of every subset of `problem`'s clusters, indexed by bit mask (those on board
/// left out).
pub(crate) fn packets_of_every_set(problem: &Problem) -> Vec<f64> {
    let m = problem.cluster_count();
    (0..1usize << m)
        .map(|set| {
            (0..m)
                .filter(|&c| set & (1 << c) != 0)
                .map(|c| f64::from(problem.clusters[c].node_count))
                .sum::<f64>()
        })
        .collect()
}

fn held_karp(problem: &Problem, context: &SolveContext) -> Tour {
    let m = problem.cluster_count();
    let k = problem.candidates_per_cluster;
    let points = m * k;
    let flight_s: Vec<f64> = (0..points * points)
        .map(|i| problem.flight_time_s(i / points, i % points))
        .collect();
    let packets_of_set: Vec<f64> = packets_of_every_set(problem)
        .into_iter()
        .map(|packets| problem.packets_on_board + packets)
        .collect();
    // cost[set * points + p]: cheapest arrival at global candidate p (whose cluster is in `set`
    // and visited last) having visited exactly `set`.
    let mut cost = vec![f64::INFINITY; (1 << m) * points];
    let mut parent = vec![u16::MAX; (1 << m) * points];
    for p in 0..points {
        let first = 1 << problem.cluster_of(p);
        cost[first * points + p] = problem.departure_cost_s(p);
    }
    context.progress.reset("exact", 1 << m);
    for set in 1..(1usize << m) {
        if set % 4096 == 0 {
            context.progress.set_position(set as u64);
        }
        let packets = packets_of_set[set];
        for last in (0..m).filter(|&c| set & (1 << c) != 0) {
            for p in last * k..(last + 1) * k {
                let arrived = cost[set * points + p];
                if arrived == f64::INFINITY {
                    continue;
                }
                let departing = arrived + packets * problem.candidate_hover_s[p];
                for next in (0..m).filter(|&c| set & (1 << c) == 0) {
                    let row = &flight_s[p * points + next * k..p * points + (next + 1) * k];
                    let target = (set | 1 << next) * points + next * k;
                    let target_cost = &mut cost[target..target + k];
                    let target_parent = &mut parent[target..target + k];
                    for q in 0..k {
                        let c = departing + packets * row[q];
                        if c < target_cost[q] {
                            target_cost[q] = c;
                            target_parent[q] = p as u16;
                        }
                    }
                }
            }
        }
    }
    let full = (1usize << m) - 1;
    let packets = packets_of_set[full];
    let mut point = (0..points)
        .min_by(|&a, &b| {
            let finish = |p: usize| cost[full * points + p] + packets * problem.leg_time_s(p, None);
            finish(a).total_cmp(&finish(b))
        })
        .expect("at least one cluster");
    let mut set = full;
    let mut tour = Vec::with_capacity(m);
    loop {
        tour.push(point);
        let previous = parent[set * points + point];
        set &= !(1 << problem.cluster_of(point));
        if set == 0 {
            break;
        }
        point = previous as usize;
    }
    tour.reverse();
    Tour { points: tour }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::tests::{worked_example, worked_example_in_flight};
    use crate::hover_selection::select_layered_dp;
    use crate::instance::{Instance, InstanceDistribution};
    use crate::params::Params;
    use crate::solvers::tests::{assert_valid_tour, solve_with};

    fn permutations(items: Vec<usize>) -> Vec<Vec<usize>> {
        if items.len() <= 1 {
            return vec![items];
        }
        let mut all = Vec::new();
        for i in 0..items.len() {
            let mut rest = items.clone();
            let head = rest.remove(i);
            for mut tail in permutations(rest) {
                tail.insert(0, head);
                all.push(tail);
            }
        }
        all
    }

    /// The exact DP finds the cheapest of all orders (each with optimal hover points).
    fn assert_matches_brute_force(instances: impl IntoIterator<Item = Instance>) {
        let params = Params::default();
        for instance in instances {
            let clusters = instance.clusters.len();
            let problem = Problem::new(&instance, &params).unwrap();
            let exact = solve_with(Strategy::Exact, &params, &problem).unwrap();
            assert_valid_tour(&problem, &exact);
            let brute = permutations((0..clusters).collect())
                .into_iter()
                .map(|order| select_layered_dp(&problem, &order).total_aoi_s)
                .fold(f64::INFINITY, f64::min);
            let found = exact.total_aoi_s(&problem);
            assert!(
                (found - brute).abs() <= 1e-9 * brute,
                "M={clusters}: exact {found} brute force {brute}"
            );
        }
    }

    #[test]
    fn the_refusal_counts_without_overflow_at_every_size() {
        let params = Params::default();
        let distribution = InstanceDistribution::default();
        let mut last_states = 0.0;
        for m in [14, 63, 64, 65, 200] {
            let problem = Problem::new(&distribution.generate(m, 1), &params).unwrap();
            let err = solve_with(Strategy::Exact, &params, &problem).unwrap_err();
            let SolveError::TooLargeForExact { states, .. } = err else {
                panic!("M = {m}: {err}");
            };
            let k = problem.candidates_per_cluster as f64;
            assert_eq!(states, 2f64.powi(m as i32) * m as f64 * k, "M = {m}");
            assert!(
                states > last_states,
                "M = {m}: {states} after {last_states}"
            );
            last_states = states;
            let message = err.to_string();
            assert!(
                message.contains(&format!("{states:.2e} states")),
                "{message}"
            );
        }
    }

    #[test]
    fn matches_brute_force_over_all_orders() {
        let distribution = InstanceDistribution::default();
        let cases = [(1, 1), (2, 2), (3, 3), (4, 4), (5, 5), (6, 6), (6, 7)];
        assert_matches_brute_force(cases.map(|(m, seed)| distribution.generate(m, seed)));
    }

    #[test]
    fn worked_example_optimum() {
        let params = Params::default();
        let problem = Problem::new(&worked_example(), &params).unwrap();
        let tour = solve_with(Strategy::Exact, &params, &problem).unwrap();
        assert_eq!(tour.order(&problem), vec![0, 1, 2]);
        // The spec rounds to 6021.53 s and 7181.93 s; this closed-form geometry and the
        // independent numeric integration of tests/reference/worked_example.py both give
        // 6021.5404 s and 7181.968 s.
        let aoi = tour.total_aoi_s(&problem);
        assert!((aoi - 6021.53).abs() < 0.05, "total AoI {aoi}");
        assert!((aoi - 6021.5404).abs() < 1e-3, "total AoI {aoi}");
        let reverse = select_layered_dp(&problem, &[2, 1, 0]).total_aoi_s;
        assert!((reverse - 7181.93).abs() < 0.05, "reverse {reverse}");
        assert!((reverse - 7181.968).abs() < 1e-3, "reverse {reverse}");
    }

    #[test]
    fn worked_example_in_flight_optimum() {
        let params = Params::default();
        let problem = Problem::new(&worked_example_in_flight(), &params).unwrap();
        let tour = solve_with(Strategy::Exact, &params, &problem).unwrap();
        assert_eq!(tour.order(&problem), vec![0, 1, 2]);
        // The spec rounds to 11994.20 s and 12616.84 s; tests/reference/worked_example.py
        // gives 11994.2246 s and 12616.8696 s, the rounding of the paper's case above.
        let aoi = tour.total_aoi_s(&problem);
        assert!((aoi - 11994.20).abs() < 0.05, "total AoI {aoi}");
        assert!((aoi - 11994.2246).abs() < 1e-3, "total AoI {aoi}");
        let other = select_layered_dp(&problem, &[1, 0, 2]).total_aoi_s;
        assert!((other - 12616.84).abs() < 0.05, "other order {other}");
        assert!((other - 12616.8696).abs() < 1e-3, "other order {other}");
    }

    #[test]
    fn matches_brute_force_in_flight() {
        let distribution = InstanceDistribution::default();
        let cases = [(1, 11), (3, 12), (5, 13), (6, 14)];
        assert_matches_brute_force(
            cases.map(|(m, seed)| distribution.generate_mid_mission(m, 300, seed)),
        );
    }

    #[test]
    fn refuses_too_large_instances() {
        let params = Params::default();
        let instance = InstanceDistribution::default().generate(14, 1);
        let problem = Problem::new(&instance, &params).unwrap();
        let err = solve_with(Strategy::Exact, &params, &problem).unwrap_err();
        let message = err.to_string();
        assert!(message.contains("M = 14") && message.contains("exact_max_clusters = 13"));
    }
}
