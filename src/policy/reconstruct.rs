//! `reconstruct`: TWA* at any size by re-construction (LEHD's random re-construction, Luo et al.
//! 2023, on this objective). The network builds a tour greedily; the local search's descent
//! (`solvers::descend`) brings it to a local optimum; then every round cuts the tour at a
//! random offset into stretches of `segment_clusters` visits separated by one kept visit, has
//! the network re-plan every stretch as a mission of its own (`Problem::subproblem`: departing
//! from the visit before, landing at the visit after, the packets collected before on board),
//! keeps each re-planned stretch that lowers the total AoI, and (on small tours) descends again;
//! a search that stops improving kicks its best tour, as `ls` does. The network only
//! ever plans stretches of its training size, so it plans tours of any length; stretches are
//! independent (the kept visits between them stay where they are), so one round re-plans all
//! of them in one batch. The best tour of the searches is finished by `ils` (the local search
//! whose kicks stay local); above `ROUNDS_MAX_CLUSTERS` clusters the plan is `ils`'s alone.
//!
//! The rounds are an iteration budget, not a time limit, so a plan depends only on the
//! instance, the parameters and the seed (`replay` reproduces it on any machine).

use std::collections::HashSet;
use std::sync::Arc;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::decoding::{decode_orders, draw_uniforms, Choice};
use super::network::{Decoder, EncodedRows, Inference};
use crate::evaluation::{total_aoi_of_points_s, Tour};
use crate::hover_selection::{select_layered_dp, SelectedTour};
use crate::model::Problem;
use crate::parallel::map_in_parallel;
use crate::params::{ReconstructionProposals, Strategy};
use crate::progress::Observer;
use crate::solvers::tour_moves::double_bridge;
use crate::solvers::{
    descend, descend_near, nearest_neighbour_order, ExactSolver, IteratedLocalSearchSolver,
    SolveContext, SolveError, Solver,
};

pub struct ReconstructionSolver<I: Inference> {
    /// The transformer (a state-conditioned one: stretches start in flight).
    pub model: Arc<I>,
    /// Stretch re-plans per plan (its iteration budget, shared by the searches side by side; a
    /// round re-plans every stretch once).
    pub replans: usize,
    /// A search ends after this many rounds in a row without a better tour.
    pub max_stall: usize,
    /// Visits per re-planned stretch (the network's training size).
    pub segment_clusters: usize,
    /// Orders proposed per stretch and round.
    pub samples: usize,
    /// Kicks of the best tour each time the search is stuck (each descended on its own).
    pub kicks: usize,
    pub proposals: ReconstructionProposals,
    /// Plans instances up to its `max_clusters` (optimal, and faster than the search there).
    pub exact: ExactSolver,
    /// Finishes the best tour of the rounds (`rc_finish_kicks` kicks).
    pub finish: IteratedLocalSearchSolver,
    /// Plans instances of more than `ROUNDS_MAX_CLUSTERS`: `ils` (`ils_kicks` kicks).
    pub beyond_rounds: IteratedLocalSearchSolver,
}

/// Up to this size the rounds pay for their time; beyond it `ils` alone plans better in less
/// time (M = 500: 3.3 % behind the best known in 1.9 s against 4.1 % in 2.9 s with the rounds;
/// M = 1000: 1.6 % in 2.3 s against 2.8 % in 8.7 s), and the network's greedy tour is no better
/// a start than the nearest-neighbour tour (on all 5 instances of those sizes the latter was the
/// better one; `docs/BENCHMARKS.md`, *Local kicks*).
pub(crate) const ROUNDS_MAX_CLUSTERS: usize = 200;

/// A re-planned stretch must gain at least this share of the tour's cost, so rounding cannot
/// cycle.
const RELATIVE_GAIN: f64 = 1e-10;

/// A search kicks its best tour after this many rounds in a row without a better tour.
const KICK_AFTER_ROUNDS: usize = 2;

/// A tour of at most this many stretches is small (`is_small`).
const SMALL_TOUR_STRETCHES: usize = 4;

/// Stretches that draw from one generator (decoded one by one, side by side: the same tours).
const STRETCHES_PER_BATCH: usize = 4;

/// A stretch of the tour being re-planned: visits `first..first + problem.cluster_count()`.
struct Stretch {
    first: usize,
    /// Its clusters (indices of the whole problem), in the tour's current order.
    clusters: Vec<usize>,
    problem: Problem,
    /// The cost of the stretch as it is, with optimal hover points (s).
    current_s: f64,
}

impl<I: Inference> Solver for ReconstructionSolver<I> {
    fn strategy(&self) -> Strategy {
        Strategy::Reconstruct
    }

    fn solve(&self, problem: &Problem, context: &mut SolveContext) -> Result<Tour, SolveError> {
        if problem.cluster_count() <= self.exact.max_clusters as usize {
            return self.exact.solve(problem, context);
        }
        if problem.cluster_count() > ROUNDS_MAX_CLUSTERS {
            return self.beyond_rounds.solve(problem, context);
        }
        let first_tours = self.first_tours(problem, &mut context.rng);
        let seeds: Vec<(Vec<usize>, u64)> = first_tours
            .into_iter()
            .map(|points| (points, context.rng.gen()))
            .collect();
        // The budget is the plan's (a fleet plan's UAV gets its share of it): searches side by
        // side share it.
        let budget = context.share_of(self.replans);
        let replans = budget.div_ceil(seeds.len());
        context.progress.reset("reconstruct", budget as u64);
        let progress = context.progress;
        let mut anytime = context.anytime.take();
        // Anytime: the first tour at once, before any descent.
        let mut handed_out_s = f64::INFINITY;
        if let Some(anytime) = anytime.as_mut() {
            let (first, first_s) = best_of(
                seeds
                    .iter()
                    .map(|(points, _)| (points.clone(), total_aoi_of_points_s(problem, points))),
            );
            handed_out_s = first_s;
            let first = Tour { points: first };
            if (anytime.checkpoint)(Some(&first)).is_break() {
                return Ok(first);
            }
        }
        let mut searches = map_in_parallel(&seeds, |(points, seed)| {
            Search::new(problem, descend(problem, points.clone()), *seed)
        });
        // The searches run in legs that end at checkpoints of the budget; a search resumes
        // where its leg ended, so the legs change nothing but when the best is looked at.
        let legs = anytime.as_ref().map_or(1, |a| a.checkpoints.max(1));
        for leg in 1..=legs {
            let until = (replans * leg).div_ceil(legs);
            searches = map_in_parallel(&searches, |search| {
                let mut search = search.clone();
                search.run(self, problem, until, progress);
                search
            });
            let Some(anytime) = anytime.as_mut().filter(|_| leg < legs) else {
                continue;
            };
            let (best, best_s) = best_of(searches.iter().map(|s| (s.best.clone(), s.best_s)));
            let best = Tour { points: best };
            let better = best_s < handed_out_s;
            handed_out_s = handed_out_s.min(best_s);
            if (anytime.checkpoint)(better.then_some(&best)).is_break() {
                return Ok(best);
            }
        }
        let (best, _) = best_of(searches.iter().map(|s| (s.best.clone(), s.best_s)));
        Ok(self.finish.improve(problem, Tour { points: best }, context))
    }
}

/// The tour of least total AoI (the first of equals: a fixed order), with its total AoI.
fn best_of(tours: impl Iterator<Item = (Vec<usize>, f64)>) -> (Vec<usize>, f64) {
    tours
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("there is a first tour")
}

/// One re-construction search, which can stop at any re-plan count and go on from there.
#[derive(Clone)]
struct Search {
    /// The current tour (global candidates).
    points: Vec<usize>,
    best: Vec<usize>,
    best_s: f64,
    rng: ChaCha8Rng,
    /// Stretches re-planned so far.
    replanned: usize,
    /// Rounds in a row without a better current tour.
    stuck: usize,
    /// Rounds in a row without a new best.
    fruitless: usize,
}

impl Search {
    /// A search from `points` (a local optimum), drawing from a generator seeded by `seed`.
    fn new(problem: &Problem, points: Vec<usize>, seed: u64) -> Self {
        Self {
            best_s: total_aoi_of_points_s(problem, &points),
            best: points.clone(),
            points,
            rng: ChaCha8Rng::seed_from_u64(seed),
            replanned: 0,
            stuck: 0,
            fruitless: 0,
        }
    }

    /// Re-construction rounds until `replans` stretches were re-planned in all or
    /// `solver.max_stall` rounds in a row found no new best; after `KICK_AFTER_ROUNDS` rounds
    /// without a better tour, `solver.kicks` double-bridge kicks of the best one.
    fn run<I: Inference>(
        &mut self,
        solver: &ReconstructionSolver<I>,
        problem: &Problem,
        replans: usize,
        progress: &dyn Observer,
    ) {
        let small = solver.is_small(problem);
        while self.replanned < replans && self.fruitless < solver.max_stall {
            let (count, improved) =
                solver.reconstruct_round(problem, &mut self.points, &mut self.rng);
            if improved {
                if small {
                    self.points = descend(problem, std::mem::take(&mut self.points));
                }
                self.stuck = 0;
            } else {
                self.stuck += 1;
            }
            let total_s = total_aoi_of_points_s(problem, &self.points);
            if total_s < self.best_s {
                (self.best_s, self.best) = (total_s, self.points.clone());
                self.fruitless = 0;
            } else {
                self.fruitless += 1;
            }
            if self.stuck >= KICK_AFTER_ROUNDS {
                self.kick(solver.kicks, problem);
            }
            // A tour too short to cut still counts its one stretch, so the loop ends.
            self.replanned += count.max(1);
            progress.inc(count as u64);
        }
    }

    /// Stuck: kicks the best tour into other basins, as the local search does, `kicks` times
    /// side by side (each kick with a generator of its own, seeded in order), each descended
    /// with candidate lists; the best of them goes on.
    fn kick(&mut self, kicks: usize, problem: &Problem) {
        let seeds: Vec<u64> = (0..kicks.max(1)).map(|_| self.rng.gen()).collect();
        let kicked = map_in_parallel(&seeds, |seed| {
            let mut kicked = self.best.clone();
            double_bridge(&mut kicked, &mut ChaCha8Rng::seed_from_u64(*seed));
            let found = descend_near(problem, kicked);
            let found_s = total_aoi_of_points_s(problem, &found);
            (found, found_s)
        });
        let (found, found_s) = best_of(kicked.into_iter());
        if found_s < self.best_s {
            (self.best_s, self.best) = (found_s, found.clone());
            self.fruitless = 0;
        }
        self.points = found;
        self.stuck = 0;
    }
}

impl<I: Inference> ReconstructionSolver<I> {
    /// Where the searches start (with optimal hover points): the network's greedy tour and the
    /// nearest-neighbour tour (for the ablation: that and a random tour). A small tour, whose
    /// round is a single batch of stretches, is searched from both, each on a core of its own;
    /// a larger one, whose rounds keep all cores busy, from the better of the two.
    fn first_tours(&self, problem: &Problem, rng: &mut ChaCha8Rng) -> Vec<Vec<usize>> {
        let nearest = nearest_neighbour_order(problem);
        let other = match self.proposals {
            ReconstructionProposals::Network => self.greedy_order(problem),
            ReconstructionProposals::Random => {
                let mut order = nearest.clone();
                order.shuffle(rng);
                order
            }
        };
        let mut tours: Vec<SelectedTour> = [other, nearest]
            .iter()
            .map(|order| select_layered_dp(problem, order))
            .collect();
        if !self.is_small(problem) {
            tours.sort_by(|a, b| a.total_aoi_s.total_cmp(&b.total_aoi_s));
            tours.truncate(1);
        }
        tours.into_iter().map(|t| t.tour.points).collect()
    }

    /// Whether one round of `problem` is a single batch of stretches: then a descent costs
    /// less than a round and follows every improving one, and a second search has a core of
    /// its own. On larger tours a descent (O(M^2) moves) costs several rounds (O(M)), so it
    /// follows only kicks and ends the search.
    fn is_small(&self, problem: &Problem) -> bool {
        problem.cluster_count() <= SMALL_TOUR_STRETCHES * (self.segment_clusters + 1)
    }

    fn greedy_order(&self, problem: &Problem) -> Vec<usize> {
        let encoded = self.encode(&[problem]);
        let mut orders = decode_orders(self.model.decoder(), &encoded, Choice::Greedy);
        orders.swap_remove(0)
    }

    fn encode(&self, problems: &[&Problem]) -> <I::Decoder as Decoder>::Encoded {
        self.model
            .encode(problems)
            .expect("build_learned checked that the model reads this grid of candidates")
    }

    /// One round over `points` (a tour of global candidates): how many stretches it re-planned,
    /// and whether any improved.
    fn reconstruct_round(
        &self,
        problem: &Problem,
        points: &mut [usize],
        rng: &mut ChaCha8Rng,
    ) -> (usize, bool) {
        let stretches = stretches(problem, points, self.segment_clusters, rng);
        // Stretches of equal length (all but the first and last are) form batches of
        // `STRETCHES_PER_BATCH`, each with a generator of its own seeded in order, so the plan
        // does not depend on the number of cores.
        let mut lengths: Vec<usize> = stretches
            .iter()
            .map(|s| s.problem.cluster_count())
            .collect();
        lengths.sort_unstable();
        lengths.dedup();
        let batches: Vec<(Vec<&Stretch>, u64)> = lengths
            .iter()
            .flat_map(|&length| {
                let same: Vec<&Stretch> = stretches
                    .iter()
                    .filter(|s| s.problem.cluster_count() == length)
                    .collect();
                same.chunks(STRETCHES_PER_BATCH)
                    .map(<[_]>::to_vec)
                    .collect::<Vec<_>>()
            })
            .map(|batch| (batch, rng.gen()))
            .collect();
        // Each batch's random numbers come from its generator in batch order; then every
        // stretch is decoded and scored on its own, all of them side by side (the tours the
        // batch decoded together would give: `Choice::Drawn`), so the cores share the work
        // evenly however few batches a round has.
        let draws: Vec<BatchDraws> = batches
            .iter()
            .map(|(batch, seed)| self.draw(batch, &mut ChaCha8Rng::seed_from_u64(*seed)))
            .collect();
        let jobs: Vec<(&Stretch, &BatchDraws, usize)> = batches
            .iter()
            .zip(&draws)
            .flat_map(|((batch, _), draws)| {
                batch
                    .iter()
                    .enumerate()
                    .map(move |(index, stretch)| (*stretch, draws, index))
            })
            .collect();
        let replanned = map_in_parallel(&jobs, |&(stretch, draws, index)| {
            let orders = self.propose(stretch, draws, index);
            let mut seen = HashSet::new();
            let best = orders
                .iter()
                .filter(|order| seen.insert(*order))
                .map(|order| select_layered_dp(&stretch.problem, order))
                .min_by(|a, b| a.total_aoi_s.total_cmp(&b.total_aoi_s))
                .expect("every stretch gets proposals");
            let gain = stretch.current_s - best.total_aoi_s;
            (gain > RELATIVE_GAIN * stretch.current_s.abs()).then_some(best.tour.points)
        });
        let k = problem.candidates_per_cluster;
        let mut improved = false;
        for ((stretch, _, _), better) in jobs.iter().zip(replanned) {
            let Some(better) = better else { continue };
            for (offset, &point) in better.iter().enumerate() {
                let cluster = stretch.clusters[point / k];
                points[stretch.first + offset] = cluster * k + point % k;
            }
            improved = true;
        }
        (stretches.len(), improved)
    }

    /// What a batch of stretches (of one length) draws from its generator.
    fn draw(&self, batch: &[&Stretch], rng: &mut ChaCha8Rng) -> BatchDraws {
        let clusters = batch[0].problem.cluster_count();
        match self.proposals {
            ReconstructionProposals::Network => {
                let rows = batch.len() * self.samples;
                BatchDraws::Uniforms {
                    uniforms: draw_uniforms(rng, clusters, rows),
                    rows,
                }
            }
            ReconstructionProposals::Random => BatchDraws::Orders(
                batch
                    .iter()
                    .map(|_| {
                        (0..self.samples)
                            .map(|_| {
                                let mut order: Vec<usize> = (0..clusters).collect();
                                order.shuffle(rng);
                                order
                            })
                            .collect()
                    })
                    .collect(),
            ),
        }
    }

    /// `samples` orders (indices of the stretch's own clusters) for stretch `index` of its
    /// batch.
    fn propose(&self, stretch: &Stretch, draws: &BatchDraws, index: usize) -> Vec<Vec<usize>> {
        match draws {
            BatchDraws::Uniforms { uniforms, rows } => {
                let encoded = self
                    .encode(&[&stretch.problem])
                    .with_rows_per_instance(self.samples);
                let drawn = Choice::Drawn {
                    uniforms,
                    stride: *rows,
                    first_row: index * self.samples,
                };
                decode_orders(self.model.decoder(), &encoded, drawn)
            }
            BatchDraws::Orders(orders) => orders[index].clone(),
        }
    }
}

/// A batch's random numbers: the network's sampling uniforms for its `rows` decoder rows, or the
/// ablation's random orders (per stretch).
enum BatchDraws {
    Uniforms { uniforms: Vec<f64>, rows: usize },
    Orders(Vec<Vec<Vec<usize>>>),
}

/// The tour cut at a random offset into stretches of at most `length` visits, one kept visit
/// between each two; stretches of fewer than two visits are left alone.
fn stretches(
    problem: &Problem,
    points: &[usize],
    length: usize,
    rng: &mut impl Rng,
) -> Vec<Stretch> {
    let visits = points.len();
    let k = problem.candidates_per_cluster;
    let order: Vec<usize> = points.iter().map(|&p| p / k).collect();
    // Kept visits are those at `anchor + j (length + 1)`; with a short tour, none.
    let period = length + 1;
    let anchor = if visits <= length {
        visits
    } else {
        rng.gen_range(0..period)
    };
    let mut cuts: Vec<usize> = (anchor..visits).step_by(period).collect();
    cuts.push(visits);
    let mut first = 0;
    let mut out = Vec::new();
    for cut in cuts {
        if cut - first >= 2 {
            let clusters = order[first..cut].to_vec();
            let sub = problem.stretch_of_tour(&order, first..cut, |visit| {
                problem.candidate_in_map(points[visit])
            });
            let identity: Vec<usize> = (0..clusters.len()).collect();
            let current_s = select_layered_dp(&sub, &identity).total_aoi_s;
            out.push(Stretch {
                first,
                clusters,
                problem: sub,
                current_s,
            });
        }
        first = cut + 1;
    }
    out
}

#[cfg(test)]
mod tests;
