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

use std::collections::HashSet;
use std::sync::Arc;

use super::{LocalSearchSolver, SolveContext, SolveError, Solver, Strategy};
use crate::evaluation::Tour;
use crate::hover_selection::{HoverSelection, SelectedTour};
use crate::model::Problem;
use crate::policy::decoding::{beam_search, rollout, sample_tours, Choice};
use crate::policy::features::FeatureBatch;
use crate::policy::{NetworkConfig, TourNetwork, Trained};

/// Sampled tours decoded together (the chunks run on all cores; see `sample_tours`).
const SAMPLING_CHUNK: usize = 320;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decoding {
    Greedy,
    Sampling { width: usize },
    Beam { width: usize },
}

pub struct LearnedSolver<C: NetworkConfig> {
    pub strategy: Strategy,
    pub model: Arc<Trained<C>>,
    pub decoding: Decoding,
    /// Set for `sampling-ls`: the search that polishes the best sampled tour.
    pub polish: Option<LocalSearchSolver>,
}

impl<C: NetworkConfig> Solver for LearnedSolver<C> {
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

impl<C: NetworkConfig> LearnedSolver<C> {
    /// The visiting orders the policy proposes for `problem`.
    pub fn propose_orders(&self, problem: &Problem, context: &mut SolveContext) -> Vec<Vec<usize>> {
        let model = &*self.model;
        let features = FeatureBatch::new(&model.config.feature_scales(), &[problem], &model.device)
            .expect("build_solver checked that the model reads this grid of candidates");
        let encoded = model.network.encode(features);
        match self.decoding {
            Decoding::Greedy => rollout(&model.network, &encoded, Choice::Greedy, false).orders,
            Decoding::Sampling { width } => sample_tours(
                &model.network,
                &encoded,
                width,
                SAMPLING_CHUNK,
                &mut context.rng,
            ),
            Decoding::Beam { width } => beam_search(&model.network, &encoded, width),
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
    let threads = std::thread::available_parallelism()
        .map_or(1, usize::from)
        .min(distinct.len().div_ceil(32).max(1));
    let chunk = distinct.len().div_ceil(threads);
    let best_of = |orders: &[Vec<usize>]| {
        orders
            .iter()
            .map(|order| hover_selection.select(problem, order))
            .min_by(|a, b| a.total_aoi_s.total_cmp(&b.total_aoi_s))
    };
    std::thread::scope(|scope| {
        let workers: Vec<_> = distinct
            .chunks(chunk)
            .map(|orders| scope.spawn(move || best_of(orders)))
            .collect();
        workers
            .into_iter()
            .filter_map(|worker| worker.join().expect("hover selection does not panic"))
            .min_by(|a, b| a.total_aoi_s.total_cmp(&b.total_aoi_s))
            .expect("the policy proposes at least one order")
    })
}
