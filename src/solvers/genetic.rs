//! The paper's genetic algorithm baseline (section IV-A): a population of tours (order and hover
//! point together), binary tournaments, order crossover, random mutations and one elite.

use rand::Rng;

use super::tour_moves::{order_crossover, random_neighbour, random_tour};
use super::{SolveContext, SolveError, Solver, Strategy};
use crate::evaluation::{total_aoi_of_points_s, Tour};
use crate::model::Problem;

pub struct GeneticSolver {
    /// 0: one individual per candidate hover point of the instance, as in the paper.
    pub population: u32,
    pub generations: u32,
    pub crossover_rate: f64,
    pub mutation_rate: f64,
}

impl Solver for GeneticSolver {
    fn strategy(&self) -> Strategy {
        Strategy::Genetic
    }

    fn solve(&self, problem: &Problem, context: &mut SolveContext) -> Result<Tour, SolveError> {
        let size = match self.population {
            0 => problem.candidate_count(),
            n => n as usize,
        }
        .max(2);
        let rng = &mut context.rng;
        let mut population: Vec<Vec<usize>> =
            (0..size).map(|_| random_tour(problem, rng)).collect();
        let mut fitness: Vec<f64> = population
            .iter()
            .map(|tour| total_aoi_of_points_s(problem, tour))
            .collect();
        let mut next: Vec<Vec<usize>> = population.clone();
        let (mut child, mut taken) = (Vec::new(), Vec::new());
        context.progress.reset("ga", u64::from(self.generations));
        for generation in 0..self.generations {
            if generation % 64 == 0 {
                context.progress.set_position(u64::from(generation));
            }
            let elite = argmin(&fitness);
            next[0].clone_from(&population[elite]);
            for slot in next.iter_mut().skip(1) {
                let first = tournament(&fitness, rng);
                if rng.gen_bool(self.crossover_rate) {
                    let second = tournament(&fitness, rng);
                    order_crossover(
                        problem,
                        &population[first],
                        &population[second],
                        &mut child,
                        &mut taken,
                        rng,
                    );
                    slot.clone_from(&child);
                } else {
                    slot.clone_from(&population[first]);
                }
                if rng.gen_bool(self.mutation_rate) {
                    random_neighbour(problem, slot, rng);
                }
            }
            std::mem::swap(&mut population, &mut next);
            for (f, tour) in fitness.iter_mut().zip(&population) {
                *f = total_aoi_of_points_s(problem, tour);
            }
        }
        let best = argmin(&fitness);
        Ok(Tour {
            points: population.swap_remove(best),
        })
    }
}

fn argmin(values: &[f64]) -> usize {
    (0..values.len())
        .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        .expect("the population is not empty")
}

/// The fitter of two random individuals.
fn tournament(fitness: &[f64], rng: &mut impl Rng) -> usize {
    let (a, b) = (
        rng.gen_range(0..fitness.len()),
        rng.gen_range(0..fitness.len()),
    );
    if fitness[a] <= fitness[b] {
        a
    } else {
        b
    }
}
