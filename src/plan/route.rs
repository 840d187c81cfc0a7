//! The `RoutePlanner`: one UAV's route by one strategy's solver behind a `Problem`, on the
//! planning threads, with anytime plans.

use std::ops::ControlFlow;
use std::time::Instant;

use crate::evaluation::{arrival_times_s, evaluate_some, skipped_clusters, Metrics, Tour, Visit};
use crate::instance::Instance;
use crate::model::{Problem, ProblemError};
use crate::parallel::with_threads;
use crate::params::{Params, Strategy};
use crate::progress::Observer;
use crate::solvers::{Anytime, SolveContext, Solver};

use super::registry::*;
use super::*;

const NO_CLUSTERS: &str = "no clusters to visit: the flight goes straight to the base";

/// One UAV's route: a configured strategy's solver behind a `Problem`, built once and used for
/// any number of single-UAV instances (a fleet plans each UAV's share with it).
pub(crate) struct RoutePlanner {
    pub(super) params: Params,
    pub(super) solver: Box<dyn Solver>,
}

impl RoutePlanner {
    pub(crate) fn new(params: Params) -> Result<Self, PlanError> {
        params.validate()?;
        check_model_folders(&params)?;
        Ok(Self {
            solver: build_solver(params.planner.strategy, &params)?,
            params,
        })
    }

    pub(crate) fn params(&self) -> &Params {
        &self.params
    }

    /// Whether this planner plans with `params` as one built from them would (their `model`
    /// and `planner` groups are equal; the `node` group never reaches a plan); if so it takes
    /// `params` as its own.
    pub(crate) fn adopt(&mut self, params: &Params) -> bool {
        let alike = self.params.model == params.model && self.params.planner == params.planner;
        if alike {
            self.params = params.clone();
        }
        alike
    }

    pub(crate) fn strategy(&self) -> Strategy {
        self.solver.strategy()
    }

    /// Plans a flight over every cluster of the single-UAV `instance` (from its UAV state, if
    /// it has one), seeded by `params.seed`, spending `budget_share` (in (0, 1]) of the
    /// iteration budget (`rc_replans`: a fleet plan divides one plan's budget among its UAVs).
    /// With `on_improving`, anytime: it is called at each checkpoint of the search with the
    /// better plan if there is one: the first tour at once, then the best at each of
    /// `anytime_checkpoints` checkpoints of the iteration budget, if it improved (strategies
    /// that search in iterations: `reconstruct`; the others only return their final plan).
    /// Under an energy budget, only tours of every cluster that fit it are handed out. `Break`
    /// from `on_improving` stops the search; the plan returned then is of no use.
    pub(crate) fn plan(
        &self,
        instance: &Instance,
        progress: &dyn Observer,
        budget_share: f64,
        on_improving: Option<OnImproving<'_>>,
    ) -> Result<Plan, PlanError> {
        with_threads(self.params.planner.planning_threads as usize, || {
            self.plan_on_planning_threads(instance, progress, budget_share, on_improving)
        })
    }

    /// `plan` within this thread's cap on planning threads.
    // Long: a plan's status decided in order (the instance valid, the problem feasible, an
    // empty set flown home, the anytime checkpoints, the solver within or without the budget,
    // partial or ok); each step is a few lines or a call.
    fn plan_on_planning_threads(
        &self,
        instance: &Instance,
        progress: &dyn Observer,
        budget_share: f64,
        mut on_improving: Option<OnImproving<'_>>,
    ) -> Result<Plan, PlanError> {
        let started = Instant::now();
        let empty = |status, reason: Option<String>| Plan {
            planning_time: started.elapsed().as_secs_f64(),
            ..Plan::without_flight(
                status,
                self.strategy().name(),
                instance,
                &self.params,
                reason,
            )
        };
        instance.validate()?;
        instance.validate_extent(self.params.model.map_extent_m)?;
        debug_assert!(instance.uavs.is_none(), "a route is one UAV's");
        let problem = match Problem::new(instance, &self.params) {
            Ok(problem) => problem,
            Err(err @ ProblemError::Infeasible { .. }) if !instance.clusters.is_empty() => {
                return Ok(empty(PlanStatus::Infeasible, Some(err.to_string())))
            }
            Err(ProblemError::Infeasible { .. }) => {
                return Ok(empty(PlanStatus::NoClusters, Some(NO_CLUSTERS.to_owned())))
            }
        };
        let budget_j = problem.energy_budget_j;
        let way_home_j = problem.way_home_energy_j();
        if budget_j.is_some_and(|budget_j| way_home_j > budget_j) || instance.clusters.is_empty() {
            // In flight, the plan is the way home: its figures are the packets on board's.
            let (status, reason) = match budget_j {
                Some(budget_j) if way_home_j > budget_j => (
                    PlanStatus::Infeasible,
                    format!(
                        "energy_budget_j = {budget_j} J is short of even the flight home, which \
                         needs {way_home_j:.2} J: no plan fits"
                    ),
                ),
                _ => (PlanStatus::NoClusters, NO_CLUSTERS.to_owned()),
            };
            let landing = self.finished(&problem, empty(status, Some(reason)), &[], started);
            landing.check_finite()?;
            return Ok(landing);
        }
        let anytime_wanted = on_improving.is_some();
        // An improving plan visits every cluster; one that does not fit the budget is no plan.
        let mut hand_out = |tour: Option<&Tour>| {
            let plan = tour.map(|tour| {
                self.finished(
                    &problem,
                    empty(PlanStatus::Ok, None),
                    &visits_of(&problem, tour),
                    started,
                )
            });
            let fits = |plan: &Plan| {
                plan.energy_margin_j.is_none_or(|margin_j| margin_j >= 0.0)
                    && plan.check_finite().is_ok()
            };
            match on_improving.as_mut() {
                Some(on_improving) => on_improving(plan.filter(fits)),
                None => ControlFlow::Continue(()),
            }
        };
        let anytime = anytime_wanted.then_some(Anytime {
            checkpoints: self.params.planner.anytime_checkpoints as usize,
            checkpoint: &mut hand_out,
        });
        let mut context = SolveContext {
            budget_share,
            anytime,
            ..SolveContext::new(&self.params, progress)
        };
        let tour = match budget_j {
            None => self.solver.solve(&problem, &mut context)?,
            Some(_) => self.solver.solve_within_budget(&problem, &mut context)?,
        };
        progress.finish();
        let visits = visits_of(&problem, &tour);
        let status = match visits.len() < problem.cluster_count() {
            true => PlanStatus::Partial,
            false => PlanStatus::Ok,
        };
        let plan = self.finished(&problem, empty(status, None), &visits, started);
        plan.check_finite()?;
        Ok(plan)
    }

    /// `plan` with the waypoints and figures of `visits` and, under a budget, the budget, the
    /// margin and the clusters left out (a partial plan's reason counts them).
    fn finished(&self, problem: &Problem, plan: Plan, visits: &[Visit], started: Instant) -> Plan {
        let metrics = evaluate_some(problem, visits);
        let mut plan = Plan {
            waypoints: waypoints_of(problem, visits),
            ..with_metrics(plan, metrics, started)
        }
        .located();
        if let Some(budget_j) = problem.energy_budget_j {
            let skipped = skipped_clusters(problem, visits);
            plan.skipped_cluster_ids = skipped.iter().map(|&c| problem.clusters[c].id).collect();
            plan.energy_budget_j = Some(budget_j);
            plan.energy_margin_j = Some(budget_j - metrics.energy_j);
            if plan.status == PlanStatus::Partial {
                let skipped_packets: u32 = skipped
                    .iter()
                    .map(|&c| problem.clusters[c].node_count)
                    .sum();
                plan.reason = Some(format!(
                    "energy_budget_j = {budget_j} J: {} of the clusters ({skipped_packets} packets) \
                     skipped, no plan within the budget collects them",
                    plan.skipped_cluster_ids.len()
                ));
            }
        }
        plan
    }
}

/// What `Planner::plan_anytime` calls at each checkpoint of the search: with the improving
/// plan, or `None` where the plan did not improve; `Break` stops the search.
pub type OnImproving<'a> = &'a mut dyn FnMut(Option<Plan>) -> ControlFlow<()>;

/// The visits of `tour`, each at its candidate point as it lies in the map.
fn visits_of(problem: &Problem, tour: &Tour) -> Vec<Visit> {
    tour.points
        .iter()
        .map(|&p| Visit::at_point(problem, problem.cluster_of(p), problem.candidate_in_map(p)))
        .collect()
}

fn waypoints_of(problem: &Problem, visits: &[Visit]) -> Vec<Waypoint> {
    visits
        .iter()
        .zip(arrival_times_s(problem, visits))
        .map(|(visit, arrival_s)| {
            let site = &problem.clusters[visit.cluster];
            Waypoint {
                cluster_id: site.id,
                x: visit.point_in_map.x,
                y: visit.point_in_map.y,
                z: problem.height_m,
                geographic: None,
                hover_duration: visit.hover_s,
                time_from_start: arrival_s,
                node_count: site.node_count,
            }
        })
        .collect()
}

fn with_metrics(plan: Plan, metrics: Metrics, started: Instant) -> Plan {
    Plan {
        total_aoi: metrics.total_aoi_s,
        oldest_aoi: metrics.oldest_aoi_s,
        mission_time: metrics.mission_time_s,
        energy: metrics.energy_j,
        effective_energy: metrics.effective_energy_j,
        planning_time: started.elapsed().as_secs_f64(),
        ..plan
    }
}
