//! Planning strategies: each turns a `Problem` into a `Tour`.
//!
//! A strategy is named by `Strategy`, built once by `build_solver` (a learned strategy loads its
//! model there) and then asked for tours through the `Solver` trait, so the CLI, the benchmarks
//! and the ROS node plan the same way.

mod exact;
mod genetic;
mod learned;
mod local_search;
mod simulated_annealing;
mod tour_moves;

pub use exact::ExactSolver;
pub use genetic::GeneticSolver;
pub use learned::{Decoding, LearnedSolver};
pub use local_search::{nearest_neighbour_order, LocalSearchSolver};
pub use simulated_annealing::SimulatedAnnealingSolver;

use std::path::Path;
use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::evaluation::Tour;
use crate::hover_selection::HoverSelection;
use crate::model::Problem;
use crate::params::Params;
use crate::policy::{
    device_from_name, NetworkConfig, PointerConfig, PolicyConfig, PolicyError, Trained,
};
use crate::progress::Progress;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Strategy {
    Exact,
    LocalSearch,
    Genetic,
    SimulatedAnnealing,
    Greedy,
    Sampling,
    Beam,
    SamplingLocalSearch,
    PointerGreedy,
    PointerSampling,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown strategy {0:?} ({expected})", expected = Strategy::EXPECTED)]
pub struct UnknownStrategy(pub String);

impl Strategy {
    pub const ALL: [Strategy; 10] = [
        Strategy::Exact,
        Strategy::LocalSearch,
        Strategy::Genetic,
        Strategy::SimulatedAnnealing,
        Strategy::Greedy,
        Strategy::Sampling,
        Strategy::Beam,
        Strategy::SamplingLocalSearch,
        Strategy::PointerGreedy,
        Strategy::PointerSampling,
    ];
    pub const EXPECTED: &'static str = "expected one of: exact, ls, ga, sa, greedy, sampling, \
         beam, sampling-ls, ptr-greedy, ptr-sampling";

    pub fn name(self) -> &'static str {
        match self {
            Strategy::Exact => "exact",
            Strategy::LocalSearch => "ls",
            Strategy::Genetic => "ga",
            Strategy::SimulatedAnnealing => "sa",
            Strategy::Greedy => "greedy",
            Strategy::Sampling => "sampling",
            Strategy::Beam => "beam",
            Strategy::SamplingLocalSearch => "sampling-ls",
            Strategy::PointerGreedy => "ptr-greedy",
            Strategy::PointerSampling => "ptr-sampling",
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

/// Builds the solver for `strategy` with its knobs from `params`; a learned strategy loads its
/// model here (`model_path` / `pointer_model_path`, or the shipped one) onto `policy_device`.
pub fn build_solver(strategy: Strategy, params: &Params) -> Result<Box<dyn Solver>, PolicyError> {
    let local_search = || LocalSearchSolver {
        // Validated to lie in (0, limits::MAX_TIME_LIMIT_S]; the fallback only keeps a
        // hand-built `Params` from panicking here.
        time_limit: std::time::Duration::try_from_secs_f64(params.ls_time_limit_s).unwrap_or(
            std::time::Duration::from_secs_f64(crate::limits::MAX_TIME_LIMIT_S),
        ),
        max_stall: params.ls_max_stall,
    };
    let transformer = |decoding, polish| {
        learned_solver::<PolicyConfig>(strategy, params, &params.model_path, decoding, polish)
    };
    let pointer = |decoding| {
        learned_solver::<PointerConfig>(
            strategy,
            params,
            &params.pointer_model_path,
            decoding,
            None,
        )
    };
    let sampling = Decoding::Sampling {
        width: params.sampling_width as usize,
    };
    match strategy {
        Strategy::Exact => Ok(Box::new(ExactSolver {
            max_clusters: params.exact_max_clusters,
        })),
        Strategy::LocalSearch => Ok(Box::new(local_search())),
        Strategy::Genetic => Ok(Box::new(GeneticSolver {
            population: params.ga_population,
            generations: params.ga_iterations,
            crossover_rate: params.ga_crossover_rate,
            mutation_rate: params.ga_mutation_rate,
        })),
        Strategy::SimulatedAnnealing => Ok(Box::new(SimulatedAnnealingSolver {
            initial_temperature: params.sa_initial_temperature,
            cooling: params.sa_cooling,
            iterations: params.sa_iterations,
        })),
        Strategy::Greedy => transformer(Decoding::Greedy, None),
        Strategy::Sampling => transformer(sampling, None),
        Strategy::Beam => transformer(
            Decoding::Beam {
                width: params.beam_width as usize,
            },
            None,
        ),
        Strategy::SamplingLocalSearch => transformer(sampling, Some(local_search())),
        Strategy::PointerGreedy => pointer(Decoding::Greedy),
        Strategy::PointerSampling => pointer(sampling),
    }
}

/// A learned strategy whose network `C` comes from the folder `path` (the shipped one when
/// empty).
fn learned_solver<C: NetworkConfig>(
    strategy: Strategy,
    params: &Params,
    path: &str,
    decoding: Decoding,
    polish: Option<LocalSearchSolver>,
) -> Result<Box<dyn Solver>, PolicyError> {
    Ok(Box::new(LearnedSolver {
        strategy,
        model: Arc::new(load_model::<C>(params, path)?),
        decoding,
        polish,
    }))
}

/// The model in the folder `path` (the shipped one when empty), checked against the candidate
/// grid it will be given.
fn load_model<C: NetworkConfig>(params: &Params, path: &str) -> Result<Trained<C>, PolicyError> {
    let device = device_from_name(&params.policy_device)?;
    let model = if path.is_empty() {
        Trained::<C>::embedded(&device)?
    } else {
        Trained::<C>::load(Path::new(path), &device)?
    };
    let candidates = (params.grid_cells_per_side * params.grid_cells_per_side) as usize;
    let model_reads = model.config.feature_scales().candidates_per_cluster;
    if model_reads != candidates {
        return Err(PolicyError::CandidateCountMismatch {
            model: model_reads,
            problem: candidates,
        });
    }
    Ok(model)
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
        build_solver(strategy, params)
            .unwrap()
            .solve(problem, &mut context)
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
