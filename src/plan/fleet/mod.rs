//! A fleet of UAVs (spec, *A fleet of UAVs*): every cluster goes to exactly one UAV, each UAV
//! flies from its own state to its own base, and the fleet minimises the sum of the UAVs' total
//! AoI. `allocation` splits the clusters (the sweep baseline, and the search that is the
//! default), `exact` is the optimum for small fleets, `routes` the cost of one UAV's share;
//! then each share is planned by the configured strategy's route planner (`plan::route`), so a
//! fleet plan is K ordinary plans. `docs/FLEET.md` explains the choices.

pub mod allocation;
pub mod exact;
pub mod routes;

use std::time::Instant;

use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use self::exact::MAX_EXACT_FLEET_CLUSTERS;
use self::routes::UavProblem;
use super::route::RoutePlanner;
use super::{Plan, PlanError, PlanStatus};
use crate::instance::Instance;
use crate::model::{Problem, ProblemError};
use crate::parallel::{map_in_parallel, with_threads};
use crate::params::{Params, PlannerParams, Strategy};
use crate::progress::{Observer, Progress};
use crate::solvers::budget::{least_energy_of_subsets, EXACT_SUBSETS_MAX_CLUSTERS};
use crate::solvers::members_of_set;

/// How the clusters are split among the UAVs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Allocation {
    /// Sweeps, then inter-route local search (the default).
    Search,
    /// Equal-count angular sectors around the base, sector k to UAV k: the naive baseline.
    Sweep,
    /// The optimum over every split (M <= `MAX_EXACT_FLEET_CLUSTERS`), each share planned by
    /// the exact single-UAV DP when comparing splits.
    Exact,
}

impl Allocation {
    /// Its name, as `--allocation` and `bench-fleet`'s rows spell it.
    pub fn name(self) -> &'static str {
        match self {
            Allocation::Search => "search",
            Allocation::Sweep => "sweep",
            Allocation::Exact => "exact",
        }
    }
}

/// One UAV's plan within a fleet plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UavPlan {
    pub uav: String,
    #[serde(flatten)]
    pub plan: Plan,
}

/// The plans of every UAV and the fleet's figures: total AoI and energy summed, oldest-packet
/// AoI and mission time the largest of any UAV.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FleetPlan {
    pub status: PlanStatus,
    pub strategy: String,
    pub plans: Vec<UavPlan>,
    pub total_aoi: f64,
    pub oldest_aoi: f64,
    pub mission_time: f64,
    pub energy: f64,
    /// Wall-clock time of the whole fleet plan, split and every UAV's plan (s).
    pub planning_time: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The clusters no UAV collects: their budgets left them out.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub skipped_cluster_ids: Vec<u32>,
}

/// A fleet's plan: the clusters split among its UAVs, each share planned by one strategy's
/// route planner.
pub(crate) struct FleetPlanning<'a> {
    pub(crate) route: &'a RoutePlanner,
}

impl FleetPlanning<'_> {
    fn params(&self) -> &Params {
        self.route.params()
    }

    /// Splits the clusters of `instance` (which lists `uavs`) by `allocation` and plans every
    /// UAV's share.
    pub(crate) fn plan(
        &self,
        instance: &Instance,
        allocation: Allocation,
        progress: &dyn Observer,
    ) -> Result<FleetPlan, PlanError> {
        with_threads(self.params().planner.planning_threads as usize, || {
            self.plan_on_planning_threads(instance, allocation, progress)
        })
    }

    /// `plan` within this thread's cap on planning threads.
    fn plan_on_planning_threads(
        &self,
        instance: &Instance,
        allocation: Allocation,
        progress: &dyn Observer,
    ) -> Result<FleetPlan, PlanError> {
        let started = Instant::now();
        let params = self.params();
        instance.validate()?;
        instance.validate_extent(params.model.map_extent_m)?;
        let candidates = self.candidate_splits(instance, allocation)?;
        // The spec's order: the most packets collected by the fleet, then the least total AoI
        // (without budgets every split collects every packet).
        let rank = |plans: &[UavPlan]| {
            let packets: f64 = plans.iter().map(|p| p.plan.packets_collected()).sum();
            (packets, plans.iter().map(|p| p.plan.total_aoi).sum::<f64>())
        };
        type Best = Option<(Vec<Vec<usize>>, Vec<UavPlan>)>;
        let consider = |best: &mut Best, shares: Vec<Vec<usize>>| -> Result<(), PlanError> {
            let plans = self.plan_shares(instance, &shares)?;
            let better = best.as_ref().is_none_or(|(_, b)| {
                let ((packets, aoi), (best_packets, best_aoi)) = (rank(&plans), rank(b));
                packets > best_packets || (packets == best_packets && aoi < best_aoi)
            });
            if better {
                *best = Some((shares, plans));
            }
            Ok(())
        };
        let mut best: Best = None;
        for shares in candidates {
            consider(&mut best, shares)?;
        }
        // A split that ignores budgets may leave a UAV more than it can fly while another
        // has energy left: up to `EXACT_SUBSETS_MAX_CLUSTERS`, the split of the most packets
        // the budgets can fly is planned too.
        let collected = best.as_ref().map_or(0.0, |(_, plans)| rank(plans).0);
        let all: f64 = instance
            .clusters
            .iter()
            .map(|c| f64::from(c.node_count))
            .sum();
        if collected < all && allocation != Allocation::Exact {
            if let Some(shares) = self.shares_within_budgets(instance) {
                consider(&mut best, shares)?;
            }
        }
        let (shares, plans) = best.expect("at least one split");
        let plans = self.move_skipped_clusters(instance, shares, plans)?;
        progress.finish();
        let mut fleet = fleet_plan(
            self.route.strategy(),
            plans,
            started.elapsed().as_secs_f64(),
        );
        list_skipped(&mut fleet, instance);
        Ok(fleet)
    }

    /// The splits to plan with the strategy (the cheapest fleet plan wins): `allocation`'s.
    fn candidate_splits(
        &self,
        instance: &Instance,
        allocation: Allocation,
    ) -> Result<Vec<Vec<Vec<usize>>>, PlanError> {
        let uavs = instance.uavs.as_deref().unwrap_or_default();
        let center = Point2::new(instance.start.x, instance.start.y);
        let heads: Vec<Point2<f64>> = instance
            .clusters
            .iter()
            .map(|c| Point2::new(c.x, c.y))
            .collect();
        let baseline: Vec<usize> = (0..uavs.len()).collect();
        let sweep = || allocation::sweep_shares(&heads, center, 0, &baseline);
        Ok(match self.uav_problems(instance) {
            // Without clusters, or when no point meets the SNR threshold, every UAV gets
            // nothing and its plan says why.
            Err(ProblemError::Infeasible { .. }) => vec![vec![Vec::new(); uavs.len()]],
            Ok(_) if instance.clusters.is_empty() => vec![vec![Vec::new(); uavs.len()]],
            Ok(problems) => match allocation {
                // The search's split is costed with its own route orders; the strategy may
                // order the sweep's shares better still, so both are planned.
                Allocation::Search => {
                    let searched: Vec<Vec<usize>> = allocation::search(&problems, center)
                        .into_iter()
                        .map(|route| route.order)
                        .collect();
                    let swept = sweep();
                    let same = searched.iter().zip(&swept).all(|(a, b)| {
                        let mut a = a.clone();
                        let mut b = b.clone();
                        a.sort_unstable();
                        b.sort_unstable();
                        a == b
                    });
                    match same {
                        true => vec![searched],
                        false => vec![searched, swept],
                    }
                }
                Allocation::Sweep => vec![sweep()],
                Allocation::Exact => vec![self.exact_shares(instance)?],
            },
        })
    }

    /// Every UAV's plan of its share, the shares planned side by side on the planning threads,
    /// each with its share of one plan's iteration budget.
    fn plan_shares(
        &self,
        instance: &Instance,
        shares: &[Vec<usize>],
    ) -> Result<Vec<UavPlan>, PlanError> {
        let uavs = instance.uavs.as_deref().unwrap_or_default();
        let numbered: Vec<(usize, &Vec<usize>)> = shares.iter().enumerate().collect();
        let planned: Vec<Result<Plan, PlanError>> =
            map_in_parallel(&numbered, |&(k, share)| self.plan_share(instance, k, share));
        uavs.iter()
            .zip(planned)
            .map(|(uav, plan)| {
                Ok(UavPlan {
                    uav: uav.id.clone(),
                    plan: plan?,
                })
            })
            .collect()
    }

    /// UAV `k`'s plan of `share`. The split is one plan: each UAV spends its share of one
    /// plan's iteration budget.
    fn plan_share(
        &self,
        instance: &Instance,
        k: usize,
        share: &[usize],
    ) -> Result<Plan, PlanError> {
        let budget_share = share.len() as f64 / instance.clusters.len().max(1) as f64;
        let share = share_instance(instance, k, share);
        (self.route).plan(&share, &Progress::hidden(), budget_share, None)
    }

    /// Each cluster an energy budget made its UAV skip, most packets first, given to the first
    /// other UAV (most energy left first) whose plan of its share and that cluster collects
    /// more packets than before; the UAV that skipped it is planned again without it.
    fn move_skipped_clusters(
        &self,
        instance: &Instance,
        mut shares: Vec<Vec<usize>>,
        mut plans: Vec<UavPlan>,
    ) -> Result<Vec<UavPlan>, PlanError> {
        let index_of_id = |id: &u32| instance.clusters.iter().position(|c| c.id == *id);
        let mut skipped: Vec<(usize, usize)> = plans
            .iter()
            .enumerate()
            .flat_map(|(owner, p)| {
                let ids = &p.plan.skipped_cluster_ids;
                ids.iter().filter_map(index_of_id).map(move |c| (owner, c))
            })
            .collect();
        skipped.sort_by_key(|&(_, c)| (std::cmp::Reverse(instance.clusters[c].node_count), c));
        for (owner, cluster) in skipped {
            let mut takers: Vec<usize> = (0..plans.len()).filter(|&k| k != owner).collect();
            let margin = |k: usize| plans[k].plan.energy_margin_j.unwrap_or(f64::INFINITY);
            takers.sort_by(|&a, &b| margin(b).total_cmp(&margin(a)).then(a.cmp(&b)));
            for taker in takers {
                let mut share = shares[taker].clone();
                share.push(cluster);
                let plan = self.plan_share(instance, taker, &share)?;
                if plan.packets_collected() <= plans[taker].plan.packets_collected() {
                    continue;
                }
                shares[taker] = share;
                plans[taker].plan = plan;
                shares[owner].retain(|&c| c != cluster);
                plans[owner].plan = self.plan_share(instance, owner, &shares[owner])?;
                break;
            }
        }
        Ok(plans)
    }

    /// The split of the most packets that every UAV can fly whole within its budget, the least
    /// energy in all on a tie (`solvers::budget::least_energy_of_subsets` per UAV); `None`
    /// above `EXACT_SUBSETS_MAX_CLUSTERS` clusters or when a UAV's problem cannot be built.
    fn shares_within_budgets(&self, instance: &Instance) -> Option<Vec<Vec<usize>>> {
        let m = instance.clusters.len();
        if m > EXACT_SUBSETS_MAX_CLUSTERS {
            return None;
        }
        let least_j: Vec<Vec<f64>> = (self.uav_problems(instance).ok()?.iter())
            .map(|uav| {
                let budget_j = uav.problem.energy_budget_j.unwrap_or(f64::MAX);
                least_energy_of_subsets(&uav.problem, budget_j)
            })
            .collect();
        let packets_of = |set| packets_of_set(instance, set);
        let (parts, _) =
            exact::best_partition(least_j.len(), m, packets_of, |k, set| least_j[k][set]);
        Some(
            parts
                .into_iter()
                .map(|set| members_of_set(set, m))
                .collect(),
        )
    }

    /// One problem per UAV over every cluster, from its state to its base.
    fn uav_problems(&self, instance: &Instance) -> Result<Vec<UavProblem>, ProblemError> {
        let uavs = instance.uavs.as_deref().unwrap_or_default();
        (0..uavs.len())
            .map(|k| {
                let all: Vec<usize> = (0..instance.clusters.len()).collect();
                let problem = Problem::new(&share_instance(instance, k, &all), self.params())?;
                Ok(UavProblem { problem })
            })
            .collect()
    }

    /// The optimal split: every UAV's exact optimum for every subset, then the best partition.
    fn exact_shares(&self, instance: &Instance) -> Result<Vec<Vec<usize>>, PlanError> {
        let m = instance.clusters.len();
        if m > MAX_EXACT_FLEET_CLUSTERS {
            return Err(PlanError::TooLargeForExactFleet {
                clusters: m,
                max: MAX_EXACT_FLEET_CLUSTERS,
            });
        }
        let exact = RoutePlanner::new(Params {
            planner: PlannerParams {
                strategy: Strategy::Exact,
                exact_max_clusters: m as u32,
                ..(self.params().clone()).planner
            },
            ..self.params().clone()
        })?;
        let uavs = instance.uavs.as_deref().unwrap_or_default();
        let members = |set| members_of_set(set, m);
        let mut failure = None;
        let packets_of = |set| packets_of_set(instance, set);
        // A UAV's cost of a subset it cannot fly whole within its budget is infinite: the
        // partition then covers the subset of the most packets the fleet can collect.
        let (parts, _) = exact::best_partition(uavs.len(), m, packets_of, |k, set| {
            let share = share_instance(instance, k, &members(set));
            match exact.plan(&share, &Progress::hidden(), 1.0, None) {
                Ok(plan) if plan.skipped_cluster_ids.is_empty() => plan.total_aoi,
                Ok(_) => f64::INFINITY,
                Err(e) => {
                    failure.get_or_insert(e);
                    f64::INFINITY
                }
            }
        });
        if let Some(e) = failure {
            return Err(e);
        }
        Ok(parts.into_iter().map(members).collect())
    }
}

impl FleetPlan {
    /// The plan of a fleet of one: the UAV `uav` (empty for an instance's `uav`) and its plan,
    /// whose figures, status and reason are the fleet's.
    pub(crate) fn of_one(uav: String, plan: Plan) -> Self {
        Self {
            status: plan.status,
            strategy: plan.strategy.clone(),
            total_aoi: plan.total_aoi,
            oldest_aoi: plan.oldest_aoi,
            mission_time: plan.mission_time,
            energy: plan.energy,
            planning_time: plan.planning_time,
            reason: plan.reason.clone(),
            skipped_cluster_ids: plan.skipped_cluster_ids.clone(),
            plans: vec![UavPlan { uav, plan }],
        }
    }

    /// The plan of the only UAV of a fleet of one; `None` for a fleet of several.
    pub fn into_single(self) -> Option<Plan> {
        let [only]: [UavPlan; 1] = self.plans.try_into().ok()?;
        Some(only.plan)
    }

    /// A plan with status `failed` for every UAV of `instance` (one for an instance without
    /// `uavs`); `reason` says why.
    pub fn failed(params: &Params, instance: &Instance, reason: impl std::fmt::Display) -> Self {
        let reason = reason.to_string();
        let strategy = params.planner.strategy.name();
        let Some(uavs) = instance.uavs.as_deref() else {
            let plan = Plan::failed(strategy, instance, params, &reason);
            return Self::of_one(String::new(), plan);
        };
        let plans = uavs
            .iter()
            .enumerate()
            .map(|(k, uav)| UavPlan {
                uav: uav.id.clone(),
                plan: Plan::failed(strategy, &share_instance(instance, k, &[]), params, &reason),
            })
            .collect();
        Self {
            reason: Some(reason),
            ..fleet_plan(params.planner.strategy, plans, 0.0)
        }
    }
}

/// Budgets may leave clusters to nobody (the exact split gives a UAV only what it can fly
/// whole): the fleet lists every cluster no UAV collects, and is partial if it would otherwise
/// be complete.
fn list_skipped(fleet: &mut FleetPlan, instance: &Instance) {
    if fleet.status == PlanStatus::Failed {
        return;
    }
    let collected: std::collections::HashSet<u32> = (fleet.plans.iter())
        .flat_map(|p| p.plan.waypoints.iter().map(|w| w.cluster_id))
        .collect();
    fleet.skipped_cluster_ids = (instance.clusters.iter())
        .map(|c| c.id)
        .filter(|id| !collected.contains(id))
        .collect();
    let otherwise_complete = matches!(fleet.status, PlanStatus::Ok | PlanStatus::NoClusters);
    if !fleet.skipped_cluster_ids.is_empty() && otherwise_complete {
        fleet.status = PlanStatus::Partial;
        fleet.reason = Some(format!(
            "the energy budgets leave {} of the clusters to no UAV",
            fleet.skipped_cluster_ids.len()
        ));
    }
}

/// The packets of the clusters of `instance` in the bit mask `set`.
fn packets_of_set(instance: &Instance, set: usize) -> f64 {
    (members_of_set(set, instance.clusters.len()).iter())
        .map(|&c| f64::from(instance.clusters[c].node_count))
        .sum()
}

/// The single-UAV instance of UAV `k` with the clusters `share` (indices into the instance):
/// its base as `start`, its state as `uav`.
pub fn share_instance(instance: &Instance, k: usize, share: &[usize]) -> Instance {
    let uav = &instance.uavs.as_deref().unwrap_or_default()[k];
    Instance {
        datum: instance.datum,
        start: uav.base_or(instance.start),
        clusters: share.iter().map(|&c| instance.clusters[c]).collect(),
        uav: uav.state(instance.start),
        uavs: None,
    }
}

/// The fleet's plan from its UAVs' plans.
fn fleet_plan(strategy: Strategy, plans: Vec<UavPlan>, planning_time: f64) -> FleetPlan {
    let worst = [
        PlanStatus::Failed,
        PlanStatus::Infeasible,
        PlanStatus::Partial,
        PlanStatus::Ok,
        PlanStatus::NoClusters,
    ];
    let status = worst
        .into_iter()
        .find(|status| plans.iter().any(|p| p.plan.status == *status))
        .unwrap_or(PlanStatus::NoClusters);
    let reason = plans
        .iter()
        .filter(|p| p.plan.status == status && status != PlanStatus::Ok)
        .find_map(|p| p.plan.reason.as_ref().map(|r| format!("{}: {r}", p.uav)));
    let sum = |f: fn(&Plan) -> f64| plans.iter().map(|p| f(&p.plan)).sum::<f64>();
    let max = |f: fn(&Plan) -> f64| plans.iter().map(|p| f(&p.plan)).fold(0.0, f64::max);
    FleetPlan {
        status,
        strategy: strategy.name().to_owned(),
        total_aoi: sum(|p| p.total_aoi),
        oldest_aoi: max(|p| p.oldest_aoi),
        mission_time: max(|p| p.mission_time),
        energy: sum(|p| p.energy),
        planning_time,
        reason,
        skipped_cluster_ids: Vec::new(),
        plans,
    }
}

#[cfg(test)]
mod tests;
