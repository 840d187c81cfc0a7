//! The `Planner`: the one entry point that plans any instance. One UAV (an instance's `uav`,
//! or neither `uav` nor `uavs`) is a fleet of one, planned whole by the route planner; a fleet
//! (`uavs`) has its clusters split among its UAVs (`fleet`). Either way the result is a
//! `FleetPlan`. And planning again with a cached planner, as the node and `replay` do.

use crate::instance::Instance;
use crate::params::{Params, Strategy};
use crate::progress::Observer;

use super::fleet::{share_instance, Allocation, FleetPlan, FleetPlanning};
use super::registry::caught;
use super::route::{OnImproving, RoutePlanner};
use super::PlanError;

/// A configured strategy, built once and used for any number of instances.
pub struct Planner {
    route: RoutePlanner,
    allocation: Allocation,
}

impl Planner {
    /// The strategy of `params`, splitting fleets by the default allocation (`Search`).
    pub fn new(params: Params) -> Result<Self, PlanError> {
        Ok(Self {
            route: RoutePlanner::new(params)?,
            allocation: Allocation::Search,
        })
    }

    /// From now on, split fleets by `allocation`.
    pub fn set_allocation(&mut self, allocation: Allocation) {
        self.allocation = allocation;
    }

    /// This planner with `solver` in place of its strategy's (a test's misbehaving solver).
    #[cfg(test)]
    pub(crate) fn with_solver(mut self, solver: Box<dyn crate::solvers::Solver>) -> Self {
        self.route.solver = solver;
        self
    }

    pub fn params(&self) -> &Params {
        self.route.params()
    }

    /// Whether this planner plans with `params` as one built from them would (their `model`
    /// and `planner` groups are equal); if so it takes `params` as its own.
    pub fn adopt(&mut self, params: &Params) -> bool {
        self.route.adopt(params)
    }

    pub fn strategy(&self) -> Strategy {
        self.route.strategy()
    }

    /// Plans a flight over every cluster of `instance` for each of its UAVs (from their
    /// states), seeded by `params.seed`.
    pub fn plan(
        &self,
        instance: &Instance,
        progress: &dyn Observer,
    ) -> Result<FleetPlan, PlanError> {
        self.plan_maybe_anytime(instance, progress, None)
    }

    /// `plan`, calling `on_improving` at each checkpoint of a fleet of one's search with the
    /// better plan if there is one: the first tour at once, then the best at each of
    /// `anytime_checkpoints` checkpoints of the iteration budget, if it improved (strategies
    /// that search in iterations: `reconstruct`; the others, and fleets of several, only
    /// return their final plan). Under an energy budget, only tours of every cluster that fit
    /// it are handed out. `Break` from `on_improving` stops the search; the plan returned then
    /// is of no use. The final plan is the one `plan` returns.
    pub fn plan_anytime(
        &self,
        instance: &Instance,
        progress: &dyn Observer,
        on_improving: OnImproving<'_>,
    ) -> Result<FleetPlan, PlanError> {
        self.plan_maybe_anytime(instance, progress, Some(on_improving))
    }

    fn plan_maybe_anytime(
        &self,
        instance: &Instance,
        progress: &dyn Observer,
        on_improving: Option<OnImproving<'_>>,
    ) -> Result<FleetPlan, PlanError> {
        match instance.uavs.as_deref() {
            None => {
                let plan = self.route.plan(instance, progress, 1.0, on_improving)?;
                Ok(FleetPlan::of_one(String::new(), plan))
            }
            // A fleet of one has nothing to split: its UAV flies every cluster.
            Some([uav]) => {
                // Checked as given, so that errors name its `uavs`.
                instance.validate()?;
                instance.validate_extent(self.params().model.map_extent_m)?;
                let all: Vec<usize> = (0..instance.clusters.len()).collect();
                let whole = share_instance(instance, 0, &all);
                let plan = self.route.plan(&whole, progress, 1.0, on_improving)?;
                Ok(FleetPlan::of_one(uav.id.clone(), plan))
            }
            Some(_) => {
                let fleet = FleetPlanning { route: &self.route };
                fleet.plan(instance, self.allocation, progress)
            }
        }
    }

    /// `plan_anytime` (with `on_improving`) or `plan`, but every failure, a panic inside a
    /// solver included, becomes a plan with status `failed` and the reason: what a node must
    /// publish rather than go silent.
    pub fn plan_or_failure(
        &self,
        instance: &Instance,
        progress: &dyn Observer,
        on_improving: Option<OnImproving<'_>>,
    ) -> FleetPlan {
        caught("the planner panicked", || {
            self.plan_maybe_anytime(instance, progress, on_improving)
        })
        .unwrap_or_else(|reason| FleetPlan::failed(self.params(), instance, reason))
    }
}

/// Plans `instance` with `params`, reusing `cached` while its parameters are the same (a
/// learned strategy then loads its model once). A failure at any step, a panic included, is a
/// plan with status `failed`. The node and `replay` both plan this way, so a recorded failure
/// replays as the same failure. With `on_improving`, its improving plans go there
/// (`Planner::plan_anytime`).
pub(crate) fn plan_reusing(
    cached: &mut Option<Planner>,
    params: &Params,
    instance: &Instance,
    progress: &dyn Observer,
    on_improving: Option<OnImproving<'_>>,
) -> FleetPlan {
    let ready = kept_or_built(cached.take(), params, Planner::new);
    match ready {
        Ok(ready) => {
            let plan = ready.plan_or_failure(instance, progress, on_improving);
            *cached = Some(ready);
            plan
        }
        Err(reason) => FleetPlan::failed(params, instance, reason),
    }
}

/// `cached` while it plans `params` as a new one would (`Planner::adopt`), else a new one from
/// `build`; a failure to build, a panic included, is its reason.
pub(crate) fn kept_or_built(
    cached: Option<Planner>,
    params: &Params,
    build: fn(Params) -> Result<Planner, PlanError>,
) -> Result<Planner, String> {
    if let Some(kept) = cached.and_then(|mut p| p.adopt(params).then_some(p)) {
        return Ok(kept);
    }
    caught("building the planner panicked", || build(params.clone()))
}
