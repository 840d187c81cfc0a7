use super::*;
use crate::instance::InstanceDistribution;
use crate::params::Params;
use crate::policy::cpu::CpuPolicy;
use crate::policy::TrainedPolicy;
use crate::progress::Progress;

fn solver(proposals: ReconstructionProposals, replans: usize) -> ReconstructionSolver<CpuPolicy> {
    let device = crate::policy::device(crate::params::PolicyDevice::Cpu).unwrap();
    let model = TrainedPolicy::from_embedded(&crate::policy::model::RECONSTRUCTION_MODEL, &device);
    ReconstructionSolver {
        model: Arc::new(CpuPolicy::from_trained(&model.unwrap())),
        replans,
        max_stall: 3,
        segment_clusters: 6,
        samples: 4,
        kicks: 2,
        proposals,
        // The network's search, at every size.
        exact: ExactSolver { max_clusters: 0 },
        finish: IteratedLocalSearchSolver {
            kicks: 100,
            chains: 2,
        },
        beyond_rounds: IteratedLocalSearchSolver {
            kicks: 100,
            chains: 2,
        },
    }
}

fn problem(clusters: usize, seed: u64, packets_on_board: u32) -> Problem {
    let distribution = InstanceDistribution::default();
    let instance = match packets_on_board {
        0 => distribution.generate(clusters, seed),
        packets => distribution.generate_mid_mission(clusters, packets, seed),
    };
    Problem::new(&instance, &Params::default()).unwrap()
}

#[test]
fn a_stretch_costs_what_it_changes_in_the_whole_tour() {
    let problem = problem(30, 7, 120);
    let points = select_layered_dp(&problem, &nearest_neighbour_order(&problem))
        .tour
        .points;
    let (first, end) = (9, 19);
    let k = problem.candidates_per_cluster;
    let clusters: Vec<usize> = points[first..end].iter().map(|&p| p / k).collect();
    let before: Vec<usize> = points[..first].iter().map(|&p| p / k).collect();
    let packets = *problem.cumulative_packets(before).last().unwrap();
    let sub = problem.subproblem(
        &clusters,
        problem.candidate_in_map(points[first - 1]),
        problem.candidate_in_map(points[end]),
        packets,
    );
    // The stretch reversed, every visit keeping its hover point, in both problems.
    let sub_points: Vec<usize> = (0..clusters.len())
        .map(|i| i * k + points[first + i] % k)
        .collect();
    let mut reversed_sub = sub_points.clone();
    reversed_sub.reverse();
    let mut reversed = points.clone();
    reversed[first..end].reverse();
    let whole_change =
        total_aoi_of_points_s(&problem, &reversed) - total_aoi_of_points_s(&problem, &points);
    let sub_change =
        total_aoi_of_points_s(&sub, &reversed_sub) - total_aoi_of_points_s(&sub, &sub_points);
    assert!(whole_change.abs() > 1.0, "the test must move something");
    assert!(
        (whole_change - sub_change).abs() <= 1e-6 * whole_change.abs(),
        "{whole_change} vs {sub_change}"
    );
}

#[test]
fn plans_are_valid_seeded_and_no_worse_than_the_first_tours() {
    let params = Params::default();
    let hidden = Progress::hidden();
    // 60 clusters: kicks descend with candidate lists (more than 40 visits).
    for (clusters, packets) in [(1, 0), (2, 0), (7, 0), (25, 0), (25, 200), (60, 0)] {
        let problem = problem(clusters, 3, packets);
        for proposals in [
            ReconstructionProposals::Network,
            ReconstructionProposals::Random,
        ] {
            // Enough rounds for the search to get stuck and kick.
            let solver = solver(proposals, 20 * clusters.div_ceil(25));
            let solve = || {
                let mut context = SolveContext::new(&params, &hidden);
                solver.solve(&problem, &mut context).unwrap()
            };
            let tour = solve();
            let mut order = tour.order(&problem);
            order.sort_unstable();
            assert_eq!(order, (0..clusters).collect::<Vec<_>>());
            assert_eq!(tour, solve(), "M = {clusters}, {proposals:?}");
            let mut rng = SolveContext::new(&params, &hidden).rng;
            let first_best = solver
                .first_tours(&problem, &mut rng)
                .into_iter()
                .map(|first| total_aoi_of_points_s(&problem, &descend(&problem, first)))
                .fold(f64::INFINITY, f64::min);
            assert!(tour.total_aoi_s(&problem) <= first_best + 1e-9);
        }
    }
}

#[test]
fn instances_up_to_the_exact_limit_get_the_optimum() {
    let params = Params::default();
    let hidden = Progress::hidden();
    let plan = |solver: &ReconstructionSolver<CpuPolicy>, problem: &Problem| {
        solver
            .solve(problem, &mut SolveContext::new(&params, &hidden))
            .unwrap()
    };
    let exact = ExactSolver { max_clusters: 10 };
    let search = solver(ReconstructionProposals::Random, 1);
    let hybrid = ReconstructionSolver {
        exact: ExactSolver { max_clusters: 10 },
        ..solver(ReconstructionProposals::Random, 1)
    };
    // An instance that one round of random proposals does not solve to optimality.
    let (problem, optimum) = (0..40)
        .map(|seed| problem(10, seed, 0))
        .map(|problem| {
            let optimum = exact
                .solve(&problem, &mut SolveContext::new(&params, &hidden))
                .unwrap();
            (problem, optimum)
        })
        .find(|(problem, optimum)| plan(&search, problem) != *optimum)
        .expect("the short search misses the optimum of some instance");
    assert_eq!(plan(&hybrid, &problem), optimum);
}

#[test]
fn the_network_finds_the_optimum_of_small_instances() {
    let params = Params::default();
    let hidden = Progress::hidden();
    let exact = crate::solvers::ExactSolver { max_clusters: 13 };
    for seed in 0..3 {
        let problem = problem(9, 100 + seed, 0);
        let mut context = SolveContext::new(&params, &hidden);
        let optimum = exact
            .solve(&problem, &mut context)
            .unwrap()
            .total_aoi_s(&problem);
        let found = solver(ReconstructionProposals::Network, 60)
            .solve(&problem, &mut context)
            .unwrap()
            .total_aoi_s(&problem);
        assert!(
            found <= optimum * 1.001,
            "seed {seed}: {found} vs {optimum}"
        );
    }
}

#[test]
fn above_the_rounds_limit_the_plan_is_the_local_search_s() {
    let problem = problem(ROUNDS_MAX_CLUSTERS + 5, 3, 0);
    let solver = solver(ReconstructionProposals::Network, 300);
    let progress = Progress::hidden();
    let mut context = SolveContext::new(&Params::default(), &progress);
    let planned = solver.solve(&problem, &mut context).unwrap();
    let mut context = SolveContext::new(&Params::default(), &progress);
    let searched = solver.beyond_rounds.solve(&problem, &mut context).unwrap();
    assert_eq!(planned, searched);
}
