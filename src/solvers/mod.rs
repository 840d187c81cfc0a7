//! The classical planning strategies (`exact`, `ls`, `ils`, `ga`, `sa`): each turns a `Problem` into a
//! `Tour` through the `Solver` trait, which the learned strategies of `policy` implement too.
//! `build_classical` builds one from the parameters; `plan::build_solver` picks the layer that
//! builds a given strategy, so the CLI, the benchmarks and the ROS node plan the same way.

pub mod budget;
mod exact;
mod genetic;
mod local_search;
mod simulated_annealing;
pub mod tour_moves;

pub(crate) use exact::members_of_set;
pub use exact::ExactSolver;
pub use exact::MAX_CLUSTERS_WITHIN_BUDGET;
pub use genetic::GeneticSolver;
#[cfg(feature = "learned")]
pub(crate) use local_search::descend_near;
pub(crate) use local_search::{descend, nearest_neighbour_order_among};
pub use local_search::{nearest_neighbour_order, IteratedLocalSearchSolver, LocalSearchSolver};
pub use simulated_annealing::SimulatedAnnealingSolver;

use std::ops::ControlFlow;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::evaluation::Tour;
use crate::hover_selection::HoverSelection;
use crate::model::Problem;
use crate::params::{Params, Strategy};
use crate::progress::Observer;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolveError {
    #[error(
        "strategy `exact` refuses M = {clusters}: it would need {} states \
         (~{} MiB) and ~{} transitions; the limit is \
         exact_max_clusters = {limit}. Use `ls` for large instances",
        approximately(*states), approximately(*memory_mib), approximately(*transitions)
    )]
    TooLargeForExact {
        clusters: usize,
        limit: u32,
        /// In floating point: 2^M M K overflows every integer type from M = 64 on.
        states: f64,
        memory_mib: f64,
        transitions: f64,
    },
    #[error(
        "strategy `exact` with an energy budget refuses M = {clusters}: its labels grow too fast \
         beyond M = {limit}. Use another strategy, which fits its plan to the budget"
    )]
    TooLargeForExactWithinBudget { clusters: usize, limit: usize },
}

/// `count` in words a reader can take in: exact below a million, else three digits and an
/// exponent (`1.84e22`).
fn approximately(count: f64) -> String {
    match count < 1e6 {
        true => format!("{count:.0}"),
        false => format!("{count:.2e}"),
    }
}

/// What every solve call gets besides the problem.
pub struct SolveContext<'a> {
    pub rng: ChaCha8Rng,
    pub hover_selection: HoverSelection,
    pub progress: &'a dyn Observer,
    /// The share of the plan's iteration budget (`rc_replans`) this solve may spend, in
    /// (0, 1]: 1 for a plan, a UAV's share of the clusters when a fleet plan is divided.
    pub budget_share: f64,
    /// Under an energy budget that binds, instances of at most this many clusters are planned
    /// by the exact budgeted programme (`budget_exact_max_clusters`).
    pub budget_exact_max_clusters: usize,
    /// Anytime planning, if the caller asked for it. A solver that searches in iterations
    /// takes it (`Option::take`, so that the solves it nests do not see it); the others ignore
    /// it, and their plan is only the final one.
    pub anytime: Option<Anytime<'a>>,
}

/// Anytime planning: a solver hands out its best tour so far as it improves, at checkpoints of
/// its iteration budget (never of the clock, so that a replay meets the same ones), for a
/// caller that publishes each improvement while the search goes on.
pub struct Anytime<'a> {
    /// The budget is cut into this many legs; the checkpoints are the first tour, before the
    /// search, and the end of every leg but the last.
    pub checkpoints: usize,
    /// Called at every checkpoint with the best tour (of every cluster) if it is better than
    /// the last one handed out, else `None`; `Break` stops the search, whose tour is then of no
    /// use (the caller's inputs changed).
    pub checkpoint: &'a mut dyn FnMut(Option<&Tour>) -> ControlFlow<()>,
}

impl<'a> SolveContext<'a> {
    pub fn new(params: &Params, progress: &'a dyn Observer) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(params.planner.seed),
            hover_selection: HoverSelection::from_params(params),
            progress,
            budget_share: 1.0,
            budget_exact_max_clusters: (params.planner.budget_exact_max_clusters as usize)
                .min(MAX_CLUSTERS_WITHIN_BUDGET),
            anytime: None,
        }
    }

    /// `budget` iterations scaled by `budget_share`, rounded up (so at least one of a budget
    /// that has any).
    pub(crate) fn share_of(&self, budget: usize) -> usize {
        ((budget as f64 * self.budget_share).ceil() as usize).min(budget)
    }
}

pub trait Solver: Send + Sync {
    fn strategy(&self) -> Strategy;
    /// A tour that visits every cluster of `problem` exactly once; `problem` has at least one.
    fn solve(&self, problem: &Problem, context: &mut SolveContext) -> Result<Tour, SolveError>;

    /// A tour within `problem.energy_budget_j` (which is set, and at least the way home):
    /// the spec's objective, the most packets, then the least total AoI; it may leave clusters
    /// out. By default the strategy's own tour, fitted to the budget by `budget::fit`.
    fn solve_within_budget(
        &self,
        problem: &Problem,
        context: &mut SolveContext,
    ) -> Result<Tour, SolveError> {
        budget::fit(self, problem, context)
    }
}

/// The local search that `ls` runs, and that `sampling-ls` polishes its best sample with.
pub(crate) fn local_search(params: &Params) -> LocalSearchSolver {
    LocalSearchSolver {
        // Validated to lie in (0, limits::MAX_TIME_LIMIT_S]; the fallback only keeps a
        // hand-built `Params` from panicking here.
        time_limit: std::time::Duration::try_from_secs_f64(params.planner.ls_time_limit_s)
            .unwrap_or(std::time::Duration::from_secs_f64(
                crate::limits::MAX_TIME_LIMIT_S,
            )),
        max_stall: params.planner.ls_max_stall,
    }
}

/// The solver of a classical strategy with its knobs from `params`; `None` for the learned
/// strategies, which `policy` builds.
pub(crate) fn build_classical(strategy: Strategy, params: &Params) -> Option<Box<dyn Solver>> {
    match strategy {
        Strategy::Exact => Some(Box::new(ExactSolver {
            max_clusters: params.planner.exact_max_clusters,
        })),
        Strategy::LocalSearch => Some(Box::new(local_search(params))),
        Strategy::IteratedLocalSearch => Some(Box::new(IteratedLocalSearchSolver {
            kicks: params.planner.ils_kicks as usize,
            chains: params.planner.ils_chains as usize,
        })),
        Strategy::Genetic => Some(Box::new(GeneticSolver {
            population: params.planner.ga_population,
            generations: params.planner.ga_iterations,
            crossover_rate: params.planner.ga_crossover_rate,
            mutation_rate: params.planner.ga_mutation_rate,
        })),
        Strategy::SimulatedAnnealing => Some(Box::new(SimulatedAnnealingSolver {
            initial_temperature: params.planner.sa_initial_temperature,
            cooling: params.planner.sa_cooling,
            iterations: params.planner.sa_iterations,
        })),
        _ => None,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::instance::InstanceDistribution;
    use crate::params::PlannerParams;
    use crate::progress::Progress;

    #[test]
    fn a_share_of_the_budget_rounds_up_and_keeps_an_empty_budget_empty() {
        let progress = Progress::hidden();
        let share = |budget_share| SolveContext {
            budget_share,
            ..SolveContext::new(&Params::default(), &progress)
        };
        assert_eq!(share(1.0).share_of(300), 300);
        assert_eq!(share(0.25).share_of(300), 75);
        assert_eq!(share(0.3).share_of(10), 3);
        assert_eq!(share(1e-6).share_of(300), 1);
        assert_eq!(share(0.5).share_of(0), 0);
    }

    /// Every cluster exactly once, each point a candidate of its own cluster.
    pub(crate) fn assert_valid_tour(problem: &Problem, tour: &Tour) {
        let mut order = tour.order(problem);
        order.sort_unstable();
        assert_eq!(order, (0..problem.cluster_count()).collect::<Vec<_>>());
        assert!(tour.points.iter().all(|&p| p < problem.candidate_count()));
    }

    pub(crate) fn solve_with(
        strategy: Strategy,
        params: &Params,
        problem: &Problem,
    ) -> Result<Tour, SolveError> {
        let progress = Progress::hidden();
        let mut context = SolveContext::new(params, &progress);
        build_classical(strategy, params)
            .expect("a classical strategy")
            .solve(problem, &mut context)
    }

    #[test]
    fn every_classical_strategy_is_valid_and_seeded() {
        let params = Params {
            planner: PlannerParams {
                ga_iterations: 200,
                ..PlannerParams::default()
            },
            ..Params::default()
        };
        let instance = InstanceDistribution::default().generate(8, 11);
        let problem = Problem::new(&instance, &params).unwrap();
        for strategy in Strategy::ALL.into_iter().filter(|s| !s.is_learned()) {
            let first = solve_with(strategy, &params, &problem).unwrap();
            assert_valid_tour(&problem, &first);
            if strategy != Strategy::LocalSearch {
                // ls is deterministic too unless its time limit cuts it short; see its tests.
                assert_eq!(first, solve_with(strategy, &params, &problem).unwrap());
            }
        }
    }

    #[test]
    fn every_classical_strategy_plans_a_mission_in_progress() {
        let params = Params {
            planner: PlannerParams {
                ga_iterations: 200,
                ..PlannerParams::default()
            },
            ..Params::default()
        };
        let instance = InstanceDistribution::default().generate_mid_mission(8, 400, 12);
        let problem = Problem::new(&instance, &params).unwrap();
        assert!(problem.packets_on_board > 0.0);
        let optimum = solve_with(Strategy::Exact, &params, &problem)
            .unwrap()
            .total_aoi_s(&problem);
        for strategy in Strategy::ALL.into_iter().filter(|s| !s.is_learned()) {
            let tour = solve_with(strategy, &params, &problem).unwrap();
            assert_valid_tour(&problem, &tour);
            let aoi = tour.total_aoi_s(&problem);
            assert!(
                aoi >= optimum * (1.0 - 1e-12),
                "{strategy}: {aoi} < {optimum}"
            );
            if matches!(
                strategy,
                Strategy::LocalSearch | Strategy::IteratedLocalSearch
            ) {
                assert!(aoi <= optimum * 1.01, "{strategy} {aoi} vs exact {optimum}");
            }
        }
    }
}
