//! The paper's simulated annealing baseline (section IV-A): a random walk over tours (order and
//! hover point together) that accepts a worse neighbour with probability exp(-delta / T), with
//! geometric cooling.

use rand::Rng;

use super::tour_moves::{random_neighbour, random_tour};
use super::{SolveContext, SolveError, Solver, Strategy};
use crate::evaluation::{total_aoi_of_points_s, Tour};
use crate::model::Problem;

pub struct SimulatedAnnealingSolver {
    /// Initial temperature, in seconds of total AoI.
    pub initial_temperature: f64,
    /// Factor applied to the temperature after every iteration.
    pub cooling: f64,
    pub iterations: u32,
}

impl Solver for SimulatedAnnealingSolver {
    fn strategy(&self) -> Strategy {
        Strategy::SimulatedAnnealing
    }

    fn solve(&self, problem: &Problem, context: &mut SolveContext) -> Result<Tour, SolveError> {
        let rng = &mut context.rng;
        let mut current = random_tour(problem, rng);
        let mut current_cost = total_aoi_of_points_s(problem, &current);
        let mut best = current.clone();
        let mut best_cost = current_cost;
        let mut candidate = current.clone();
        let mut temperature = self.initial_temperature;
        for _ in 0..self.iterations {
            candidate.clone_from(&current);
            random_neighbour(problem, &mut candidate, rng);
            let cost = total_aoi_of_points_s(problem, &candidate);
            let delta = cost - current_cost;
            if delta <= 0.0 || rng.gen::<f64>() < (-delta / temperature).exp() {
                std::mem::swap(&mut current, &mut candidate);
                current_cost = cost;
                if cost < best_cost {
                    best.clone_from(&current);
                    best_cost = cost;
                }
            }
            temperature *= self.cooling;
        }
        Ok(Tour { points: best })
    }
}
