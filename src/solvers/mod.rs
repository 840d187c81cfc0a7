//! Planning strategies: each turns a `Problem` into a `Tour`.
//!
//! A strategy is named by `Strategy`, built once by `build_solver` (a learned strategy loads its
//! model there) and then asked for tours through the `Solver` trait, so the CLI, the benchmarks
//! and the ROS node plan the same way.

mod exact;
mod genetic;
mod local_search;
mod simulated_annealing;
mod tour_moves;

pub use exact::ExactSolver;
pub use genetic::GeneticSolver;
pub use local_search::LocalSearchSolver;
pub use simulated_annealing::SimulatedAnnealingSolver;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::evaluation::Tour;
use crate::hover_selection::HoverSelection;
use crate::model::Problem;
use crate::params::Params;
use crate::progress::Progress;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Strategy {
    Exact,
    LocalSearch,
    Genetic,
    SimulatedAnnealing,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown strategy {0:?} (expected one of: exact, ls, ga, sa)")]
pub struct UnknownStrategy(pub String);

impl Strategy {
    pub const ALL: [Strategy; 4] = [
        Strategy::Exact,
        Strategy::LocalSearch,
        Strategy::Genetic,
        Strategy::SimulatedAnnealing,
    ];
    pub const EXPECTED: &'static str = "expected one of: exact, ls, ga, sa";

    pub fn name(self) -> &'static str {
        match self {
            Strategy::Exact => "exact",
            Strategy::LocalSearch => "ls",
            Strategy::Genetic => "ga",
            Strategy::SimulatedAnnealing => "sa",
        }
    }

    pub fn from_name(name: &str) -> Result<Self, UnknownStrategy> {
        Self::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| UnknownStrategy(name.to_owned()))
    }
}

impl std::fmt::Display for Strategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Strategy {
    type Err = UnknownStrategy;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s)
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    #[error(
        "strategy `exact` refuses M = {clusters}: it would need {states} states \
         (~{memory_mib} MiB) and ~{transitions} transitions; the limit is \
         exact_max_clusters = {limit}. Use `ls` for large instances"
    )]
    TooLargeForExact {
        clusters: usize,
        limit: u32,
        states: u64,
        memory_mib: u64,
        transitions: u64,
    },
}

/// What every solve call gets besides the problem.
pub struct SolveContext<'a> {
    pub rng: ChaCha8Rng,
    pub hover_selection: HoverSelection,
    pub progress: &'a Progress,
}

impl<'a> SolveContext<'a> {
    pub fn new(params: &Params, progress: &'a Progress) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(params.seed),
            hover_selection: HoverSelection::from_params(params),
            progress,
        }
    }
}

pub trait Solver: Send + Sync {
    fn strategy(&self) -> Strategy;
    /// A tour that visits every cluster of `problem` exactly once; `problem` has at least one.
    fn solve(&self, problem: &Problem, context: &mut SolveContext) -> Result<Tour, SolveError>;
}

/// Builds the solver for `strategy` with its knobs from `params`.
pub fn build_solver(strategy: Strategy, params: &Params) -> Box<dyn Solver> {
    match strategy {
        Strategy::Exact => Box::new(ExactSolver {
            max_clusters: params.exact_max_clusters,
        }),
        Strategy::LocalSearch => Box::new(LocalSearchSolver {
            time_limit: std::time::Duration::from_secs_f64(params.ls_time_limit_s),
            max_stall: params.ls_max_stall,
        }),
        Strategy::Genetic => Box::new(GeneticSolver {
            population: params.ga_population,
            generations: params.ga_iterations,
            crossover_rate: params.ga_crossover_rate,
            mutation_rate: params.ga_mutation_rate,
        }),
        Strategy::SimulatedAnnealing => Box::new(SimulatedAnnealingSolver {
            initial_temperature: params.sa_initial_temperature,
            cooling: params.sa_cooling,
            iterations: params.sa_iterations,
        }),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::instance::InstanceDistribution;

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
        build_solver(strategy, params).solve(problem, &mut context)
    }

    #[test]
    fn strategy_names_round_trip() {
        for strategy in Strategy::ALL {
            assert_eq!(Strategy::from_name(strategy.name()), Ok(strategy));
        }
        let err = Strategy::from_name("magic").unwrap_err();
        assert!(err.to_string().contains("\"magic\""));
    }

    #[test]
    fn every_strategy_is_valid_and_seeded() {
        let params = Params {
            ga_iterations: 200,
            ..Params::default()
        };
        let instance = InstanceDistribution::default().generate(8, 11);
        let problem = Problem::new(&instance, &params).unwrap();
        for strategy in Strategy::ALL {
            let first = solve_with(strategy, &params, &problem).unwrap();
            assert_valid_tour(&problem, &first);
            if strategy != Strategy::LocalSearch {
                // ls is deterministic too unless its time limit cuts it short; see its tests.
                assert_eq!(first, solve_with(strategy, &params, &problem).unwrap());
            }
        }
    }
}
