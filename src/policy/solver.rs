//! The learned strategies: a network proposes visiting orders, weighted A* (or the configured
//! hover selection) chooses the hover points of each, and the tour with the lowest total AoI wins
//! (spec: not the most probable one). The transformer (TWA*) gives `greedy`, `sampling`, `beam`
//! and `sampling-ls`; the pointer network (Ptr-A*) gives `ptr-greedy` and `ptr-sampling`.
//!
//! - `greedy`: the most probable cluster at every step; one tour.
//! - `sampling`: `sampling_width` tours sampled from the policy, seeded by `seed`.
//! - `beam`: beam search keeping `beam_width` partial tours; all final beams are scored.
//! - `sampling-ls`: `sampling`, then the `ls` local search (with its time limit) started from
//!   the best sampled tour: the best plan when a second or so is affordable.
//!
//! The shipped transformers split the sizes between them (`DECODING_TRANSFORMERS_BY_SIZE` for
//! `greedy` and `beam`, `SAMPLING_TRANSFORMERS_BY_SIZE` for `sampling` and `sampling-ls`:
//! `models/twa` for small instances, models trained further on larger ones above); a model given
//! by `model_path` plans every size.

use std::collections::HashSet;
use std::path::Path;
use std::sync::Arc;

use super::cpu::CpuPolicy;
use super::decoding::{beam_search, decode_orders, sample_tours, Choice};
use super::model::{
    DECODING_TRANSFORMERS_BY_SIZE, RECONSTRUCTION_MODEL, SAMPLING_TRANSFORMERS_BY_SIZE,
};
use super::network::{EmbeddedModel, Inference};
use super::reconstruct::ReconstructionSolver;
use super::TrainedPolicy;
use super::{device, NetworkConfig, PointerConfig, PolicyError, Trained};
use crate::evaluation::Tour;
use crate::hover_selection::{HoverSelection, SelectedTour};
use crate::model::Problem;
use crate::parallel::map_in_parallel;
use crate::params::{Params, PolicyDevice, Strategy};
use crate::solvers::{
    local_search, IteratedLocalSearchSolver, LocalSearchSolver, SolveContext, SolveError, Solver,
};

/// Sampled tours decoded together (the chunks run on all cores; see `sample_tours`).
const SAMPLING_CHUNK: usize = 320;

/// Proposed orders given hover points by one core at a time.
const SCORING_CHUNK: usize = 32;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Decoding {
    Greedy,
    Sampling { width: usize },
    Beam { width: usize },
}

pub struct LearnedSolver<I: Inference> {
    pub strategy: Strategy,
    pub models: ModelsBySize<I>,
    pub decoding: Decoding,
    /// Set for `sampling-ls`: the search that polishes the best sampled tour.
    pub polish: Option<LocalSearchSolver>,
}

impl<I: Inference> Solver for LearnedSolver<I> {
    fn strategy(&self) -> Strategy {
        self.strategy
    }

    fn solve(&self, problem: &Problem, context: &mut SolveContext) -> Result<Tour, SolveError> {
        let orders = self.propose_orders(problem, context);
        let best = best_tour(problem, orders, context.hover_selection);
        Ok(match &self.polish {
            Some(search) => search.improve(problem, best.tour, context),
            None => best.tour,
        })
    }
}

/// The networks of a learned strategy, each for instances of up to a number of clusters.
pub struct ModelsBySize<I> {
    /// By increasing size, each model with the most clusters it plans; the last plans every
    /// larger instance too.
    by_max_clusters: Vec<(usize, Arc<I>)>,
}

impl<I> ModelsBySize<I> {
    /// One model for every size.
    pub fn one(model: I) -> Self {
        Self {
            by_max_clusters: vec![(usize::MAX, Arc::new(model))],
        }
    }

    /// The model that plans instances of `clusters` clusters.
    fn for_clusters(&self, clusters: usize) -> &I {
        let models = &self.by_max_clusters;
        let position = models.iter().position(|&(max, _)| clusters <= max);
        &models[position.unwrap_or(models.len() - 1)].1
    }

    /// The same split with each model turned into another form.
    fn map<J>(&self, form: impl Fn(&I) -> J) -> ModelsBySize<J> {
        ModelsBySize {
            by_max_clusters: (self.by_max_clusters.iter())
                .map(|(max, model)| (*max, Arc::new(form(model))))
                .collect(),
        }
    }
}

impl<I: Inference> LearnedSolver<I> {
    /// The visiting orders the policy proposes for `problem`.
    fn propose_orders(&self, problem: &Problem, context: &mut SolveContext) -> Vec<Vec<usize>> {
        let model = self.models.for_clusters(problem.cluster_count());
        let encoded = model
            .encode(&[problem])
            .expect("build_learned checked that the model reads this grid of candidates");
        let network = model.decoder();
        match self.decoding {
            Decoding::Greedy => decode_orders(network, &encoded, Choice::Greedy),
            Decoding::Sampling { width } => {
                sample_tours(network, &encoded, width, SAMPLING_CHUNK, &mut context.rng)
            }
            Decoding::Beam { width } => beam_search(network, &encoded, width),
        }
    }
}

/// The lowest-AoI tour among `orders` (duplicates scored once), hover points chosen on all cores.
fn best_tour(
    problem: &Problem,
    orders: Vec<Vec<usize>>,
    hover_selection: HoverSelection,
) -> SelectedTour {
    let mut seen = HashSet::new();
    let distinct: Vec<Vec<usize>> = orders
        .into_iter()
        .filter(|o| seen.insert(o.clone()))
        .collect();
    let best_of = |orders: &&[Vec<usize>]| {
        orders
            .iter()
            .map(|order| hover_selection.select(problem, order))
            .min_by(|a, b| a.total_aoi_s.total_cmp(&b.total_aoi_s))
    };
    let chunks: Vec<&[Vec<usize>]> = distinct.chunks(SCORING_CHUNK).collect();
    map_in_parallel(&chunks, best_of)
        .into_iter()
        .flatten()
        .min_by(|a, b| a.total_aoi_s.total_cmp(&b.total_aoi_s))
        .expect("the policy proposes at least one order")
}

/// The solver of a learned strategy with its knobs from `params`; it loads its model here
/// (`model_path` / `pointer_model_path`, or the shipped one) onto `policy_device`. `None` for a
/// classical strategy.
pub(crate) fn build_learned(
    strategy: Strategy,
    params: &Params,
) -> Option<Result<Box<dyn Solver>, PolicyError>> {
    let transformer = |decoding, polish| {
        let shipped = match decoding {
            Decoding::Sampling { .. } => &SAMPLING_TRANSFORMERS_BY_SIZE,
            Decoding::Greedy | Decoding::Beam { .. } => &DECODING_TRANSFORMERS_BY_SIZE,
        };
        let models = transformers_by_size(params, shipped)?;
        Ok(match params.planner.policy_device {
            PolicyDevice::Cpu => {
                let models = models.map(CpuPolicy::from_trained);
                learned_solver(strategy, models, decoding, polish)
            }
            PolicyDevice::Gpu => learned_solver(strategy, models, decoding, polish),
        })
    };
    let pointer = |decoding| {
        let model = load_model::<PointerConfig>(params, &params.planner.pointer_model_path)?;
        Ok(learned_solver(
            strategy,
            ModelsBySize::one(model),
            decoding,
            None,
        ))
    };
    let sampling = Decoding::Sampling {
        width: params.planner.sampling_width as usize,
    };
    Some(match strategy {
        Strategy::Greedy => transformer(Decoding::Greedy, None),
        Strategy::Sampling => transformer(sampling, None),
        Strategy::Beam => transformer(
            Decoding::Beam {
                width: params.planner.beam_width as usize,
            },
            None,
        ),
        Strategy::SamplingLocalSearch => transformer(sampling, Some(local_search(params))),
        Strategy::PointerGreedy => pointer(Decoding::Greedy),
        Strategy::PointerSampling => pointer(sampling),
        Strategy::Reconstruct => {
            load_model_or(params, &params.planner.model_path, &RECONSTRUCTION_MODEL).map(|model| {
                match params.planner.policy_device {
                    PolicyDevice::Cpu => {
                        reconstruction_solver(CpuPolicy::from_trained(&model), params)
                    }
                    PolicyDevice::Gpu => reconstruction_solver(model, params),
                }
            })
        }
        Strategy::Exact
        | Strategy::LocalSearch
        | Strategy::IteratedLocalSearch
        | Strategy::Genetic
        | Strategy::SimulatedAnnealing => return None,
    })
}

fn learned_solver<I: Inference + 'static>(
    strategy: Strategy,
    models: ModelsBySize<I>,
    decoding: Decoding,
    polish: Option<LocalSearchSolver>,
) -> Box<dyn Solver> {
    Box::new(LearnedSolver {
        strategy,
        models,
        decoding,
        polish,
    })
}

/// The transformers of `greedy`, `sampling`, `beam` and `sampling-ls`: the model in
/// `model_path` for every size, or the `shipped` ones, each with the most clusters it plans.
fn transformers_by_size(
    params: &Params,
    shipped: &[(usize, EmbeddedModel)],
) -> Result<ModelsBySize<TrainedPolicy>, PolicyError> {
    if !params.planner.model_path.is_empty() {
        return Ok(ModelsBySize::one(load_model(
            params,
            &params.planner.model_path,
        )?));
    }
    let by_max_clusters = shipped
        .iter()
        .map(|(max, model)| Ok((*max, Arc::new(load_model_or(params, "", model)?))))
        .collect::<Result<_, PolicyError>>()?;
    Ok(ModelsBySize { by_max_clusters })
}

fn reconstruction_solver<I: Inference + 'static>(model: I, params: &Params) -> Box<dyn Solver> {
    Box::new(ReconstructionSolver {
        model: Arc::new(model),
        replans: params.planner.rc_replans as usize,
        max_stall: params.planner.rc_max_stall as usize,
        segment_clusters: params.planner.rc_segment_clusters as usize,
        samples: params.planner.rc_samples as usize,
        kicks: params.planner.rc_kicks as usize,
        proposals: params.planner.rc_proposals,
        exact: crate::solvers::ExactSolver {
            max_clusters: params.planner.rc_exact_max_clusters,
        },
        finish: IteratedLocalSearchSolver {
            kicks: params.planner.rc_finish_kicks as usize,
            chains: params.planner.ils_chains as usize,
        },
        beyond_rounds: IteratedLocalSearchSolver {
            kicks: params.planner.ils_kicks as usize,
            chains: params.planner.ils_chains as usize,
        },
    })
}

/// The model in the folder `path` (`C`'s shipped one when empty), checked against the
/// candidate grid it will be given.
fn load_model<C: NetworkConfig>(params: &Params, path: &str) -> Result<Trained<C>, PolicyError> {
    load_model_or(params, path, &C::EMBEDDED)
}

/// The model in the folder `path` (`shipped` when empty), checked against the candidate grid
/// it will be given.
fn load_model_or<C: NetworkConfig>(
    params: &Params,
    path: &str,
    shipped: &EmbeddedModel,
) -> Result<Trained<C>, PolicyError> {
    let device = device(params.planner.policy_device)?;
    let model = if path.is_empty() {
        Trained::<C>::from_embedded(shipped, &device)?
    } else {
        Trained::<C>::load(Path::new(path), &device)?
    };
    let candidates = (params.model.grid_cells_per_side * params.model.grid_cells_per_side) as usize;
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
mod tests {
    use super::*;
    use crate::instance::InstanceDistribution;
    use crate::params::PlannerParams;
    use crate::progress::Progress;

    #[test]
    fn every_learned_strategy_is_valid_and_seeded() {
        let params = Params::default();
        let instance = InstanceDistribution::default().generate(8, 11);
        let problem = Problem::new(&instance, &params).unwrap();
        let progress = Progress::hidden();
        for strategy in Strategy::ALL.into_iter().filter(|s| s.is_learned()) {
            let solver = build_learned(strategy, &params).unwrap().unwrap();
            let solve = || solver.solve(&problem, &mut SolveContext::new(&params, &progress));
            let first = solve().unwrap();
            let mut order = first.order(&problem);
            order.sort_unstable();
            assert_eq!(order, (0..problem.cluster_count()).collect::<Vec<_>>());
            assert_eq!(first, solve().unwrap(), "{strategy}");
        }
        assert!(build_learned(Strategy::Exact, &params).is_none());
    }

    /// The shipped transformers split the sizes as their tables say, for a strategy of each:
    /// each plans the largest instances of its share and not the smallest of the next; a model
    /// in `model_path` plans every size.
    #[test]
    fn each_size_goes_to_its_model() {
        let progress = Progress::hidden();
        let tables = [
            (Strategy::Greedy, &DECODING_TRANSFORMERS_BY_SIZE),
            (Strategy::Sampling, &SAMPLING_TRANSFORMERS_BY_SIZE),
        ];
        for (strategy, table) in tables {
            let plan = |model_path: &str, clusters: usize| {
                let params = Params {
                    planner: PlannerParams {
                        model_path: model_path.to_owned(),
                        sampling_width: 16,
                        ..PlannerParams::default()
                    },
                    ..Params::default()
                };
                let instance = InstanceDistribution::default().generate(clusters, 5);
                let problem = Problem::new(&instance, &params).unwrap();
                let solver = build_learned(strategy, &params).unwrap().unwrap();
                solver
                    .solve(&problem, &mut SolveContext::new(&params, &progress))
                    .unwrap()
            };
            let folder =
                |model: &EmbeddedModel| format!("{}/{}", env!("CARGO_MANIFEST_DIR"), model.folder);
            for pair in table.windows(2) {
                let [(at_max, smaller), (_, larger)] = pair else {
                    unreachable!("windows of two")
                };
                let (smaller, larger, above) = (folder(smaller), folder(larger), at_max + 1);
                let (shipped_at_max, shipped_above) = (plan("", *at_max), plan("", above));
                assert_eq!(shipped_at_max, plan(&smaller, *at_max), "{strategy}");
                assert_ne!(shipped_at_max, plan(&larger, *at_max), "{strategy}");
                assert_eq!(shipped_above, plan(&larger, above), "{strategy}");
                assert_ne!(shipped_above, plan(&smaller, above), "{strategy}");
            }
        }
    }
}
