//! The checks that a plan is what it claims: finite figures, and valid for its instance.

use nalgebra::Point2;

use crate::evaluation::{arrival_times_s, evaluate_some, Visit};
use crate::instance::Instance;
use crate::model::{Problem, ProblemError};
use crate::params::Params;

use super::*;

impl Plan {
    /// Every number of the plan is finite: a solver fed extreme values must not publish
    /// `null`s (JSON) or saturated durations (messages) as if they were a plan.
    pub(super) fn check_finite(&self) -> Result<(), PlanError> {
        let figures = [
            ("total_aoi", self.total_aoi),
            ("oldest_aoi", self.oldest_aoi),
            ("mission_time", self.mission_time),
            ("energy", self.energy),
            ("effective_energy", self.effective_energy),
            ("energy_margin_j", self.energy_margin_j.unwrap_or(0.0)),
        ];
        let waypoints = self.waypoints.iter().flat_map(|w| {
            [
                ("waypoint position", w.x),
                ("waypoint position", w.y),
                ("hover_duration", w.hover_duration),
                ("time_from_start", w.time_from_start),
            ]
        });
        match figures
            .into_iter()
            .chain(waypoints)
            .find(|(_, v)| !v.is_finite())
        {
            Some((what, _)) => Err(PlanError::NonFinite { what }),
            None => Ok(()),
        }
    }

    /// Checks that this `ok`, `partial` or `no_clusters` plan visits every cluster of `instance` once but those
    /// it lists as skipped, at a point inside its hover disk at the flight height; that every
    /// figure it claims is what the model gives for the waypoints it lists; and, under an
    /// energy budget, that its energy fits the instance's budget. Returns the first
    /// discrepancy.
    pub fn check_against(&self, instance: &Instance, params: &Params) -> Result<(), Discrepancy> {
        self.check_to(Precision::Exact, instance, params)
    }

    /// `check_against` with the numbers compared to `precision`.
    pub(crate) fn check_to(
        &self,
        precision: Precision,
        instance: &Instance,
        params: &Params,
    ) -> Result<(), Discrepancy> {
        let problem = Problem::new(instance, params)?;
        let departure = instance
            .uav
            .map(|uav| (uav.x, uav.y, params.model.height_m));
        if self.departure.map(|d| (d.x, d.y, d.z)) != departure {
            return Err(Discrepancy::Departure {
                plan: self.departure.map(|d| (d.x, d.y, d.z)),
                instance: departure,
            });
        }
        let visits = self.checked_visits(&problem, params, precision)?;
        let metrics = evaluate_some(&problem, &visits);
        self.check_energy(&problem, metrics.energy_j)?;
        let expected_status = match (problem.cluster_count(), self.skipped_cluster_ids.len()) {
            (0, _) => PlanStatus::NoClusters,
            (_, 0) => PlanStatus::Ok,
            _ => PlanStatus::Partial,
        };
        if self.status != expected_status {
            return Err(Discrepancy::Status {
                status: self.status,
                skipped: self.skipped_cluster_ids.len(),
            });
        }
        let effective_energy = match precision {
            Precision::Exact => Some((
                "effective_energy",
                self.effective_energy,
                metrics.effective_energy_j,
            )),
            Precision::Message => None,
        };
        let claimed = [
            ("total_aoi", self.total_aoi, metrics.total_aoi_s),
            ("oldest_aoi", self.oldest_aoi, metrics.oldest_aoi_s),
            ("mission_time", self.mission_time, metrics.mission_time_s),
            ("energy", self.energy, metrics.energy_j),
        ];
        match (claimed.into_iter().chain(effective_energy))
            .find(|(_, claimed, evaluated)| claimed != evaluated)
        {
            Some((figure, claimed, evaluated)) => Err(Discrepancy::Figure {
                figure,
                claimed,
                evaluated,
            }),
            None => Ok(()),
        }
    }

    /// The visits the waypoints make, once each cluster is known to be visited or skipped once,
    /// every point to lie in its disk at the flight height with its cluster's node count, and
    /// every hover duration and arrival time to be the model's.
    fn checked_visits(
        &self,
        problem: &Problem,
        params: &Params,
        precision: Precision,
    ) -> Result<Vec<Visit>, Discrepancy> {
        let index_of_id: std::collections::HashMap<u32, usize> = (problem.clusters.iter())
            .enumerate()
            .map(|(i, c)| (c.id, i))
            .collect();
        if self.waypoints.len() + self.skipped_cluster_ids.len() != problem.cluster_count() {
            return Err(Discrepancy::ClusterCount {
                waypoints: self.waypoints.len(),
                skipped: self.skipped_cluster_ids.len(),
                clusters: problem.cluster_count(),
            });
        }
        let mut seen = vec![false; problem.cluster_count()];
        let mut take = |id: u32, at: Option<usize>| {
            let &cluster = (index_of_id.get(&id)).ok_or(Discrepancy::UnknownCluster { id, at })?;
            match std::mem::replace(&mut seen[cluster], true) {
                true => Err(Discrepancy::Twice { id, at }),
                false => Ok(cluster),
            }
        };
        for &id in &self.skipped_cluster_ids {
            take(id, None)?;
        }
        let mut visits = Vec::with_capacity(self.waypoints.len());
        for (g, waypoint) in self.waypoints.iter().enumerate() {
            let cluster = take(waypoint.cluster_id, Some(g))?;
            let point_in_map = Point2::new(waypoint.x, waypoint.y);
            if !problem.is_in_disk(cluster, point_in_map) {
                return Err(Discrepancy::OutsideDisk { waypoint: g });
            }
            if waypoint.z != params.model.height_m
                || waypoint.node_count != problem.clusters[cluster].node_count
            {
                return Err(Discrepancy::HeightOrNodeCount { waypoint: g });
            }
            visits.push(Visit::at_point(problem, cluster, point_in_map));
        }
        let arrivals = arrival_times_s(problem, &visits);
        let timed = self.waypoints.iter().zip(visits.iter().zip(arrivals));
        for (g, (waypoint, (visit, arrival_s))) in timed.enumerate() {
            if !precision.same_duration(waypoint.hover_duration, visit.hover_s)
                || !precision.same_duration(waypoint.time_from_start, arrival_s)
            {
                return Err(Discrepancy::Timing { waypoint: g });
            }
        }
        Ok(visits)
    }

    /// The plan's budget is the instance's, and its waypoints' `energy_j` fits it with the
    /// margin the plan claims.
    fn check_energy(&self, problem: &Problem, energy_j: f64) -> Result<(), Discrepancy> {
        if self.energy_budget_j != problem.energy_budget_j {
            return Err(Discrepancy::Budget {
                plan: self.energy_budget_j,
                instance: problem.energy_budget_j,
            });
        }
        let Some(budget_j) = problem.energy_budget_j else {
            return Ok(());
        };
        if energy_j > budget_j {
            return Err(Discrepancy::OverBudget { energy_j, budget_j });
        }
        if self.energy_margin_j != Some(budget_j - energy_j) {
            return Err(Discrepancy::Margin {
                plan: self.energy_margin_j,
                left_j: budget_j - energy_j,
            });
        }
        Ok(())
    }
}

/// How exactly a plan's numbers must be the model's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Precision {
    /// Bit for bit: a plan as the planner made it (or its JSON, which round-trips every f64).
    Exact,
    /// A plan read back from its ROS message: durations to the nanosecond (the message's
    /// resolution), the figures bit for bit, and no effective energy (the message has none).
    Message,
}

impl Precision {
    fn same_duration(self, claimed_s: f64, model_s: f64) -> bool {
        match self {
            Self::Exact => claimed_s == model_s,
            // Rounded to the nearest nanosecond, then read back as seconds.
            Self::Message => (claimed_s - model_s).abs() <= 1e-9,
        }
    }
}

/// How a plan differs from what its instance and the model give (`Plan::check_against`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Discrepancy {
    #[error("the instance: {0}")]
    Instance(#[from] ProblemError),
    #[error("departure {plan:?}: the instance's UAV state gives {instance:?}")]
    Departure {
        plan: Option<(f64, f64, f64)>,
        instance: Option<(f64, f64, f64)>,
    },
    #[error("{waypoints} waypoints and {skipped} skipped for {clusters} clusters")]
    ClusterCount {
        waypoints: usize,
        skipped: usize,
        clusters: usize,
    },
    #[error("{}: unknown cluster id {id}", where_(*at))]
    UnknownCluster { id: u32, at: Option<usize> },
    #[error("{}: cluster {id} listed twice", where_(*at))]
    Twice { id: u32, at: Option<usize> },
    #[error("waypoint {waypoint}: outside the hover disk of its cluster")]
    OutsideDisk { waypoint: usize },
    #[error("waypoint {waypoint}: wrong height or node count")]
    HeightOrNodeCount { waypoint: usize },
    #[error("waypoint {waypoint}: hover duration or arrival time differ")]
    Timing { waypoint: usize },
    #[error("energy_budget_j {plan:?}: the instance gives {instance:?}")]
    Budget {
        plan: Option<f64>,
        instance: Option<f64>,
    },
    #[error("energy {energy_j} J exceeds the budget of {budget_j} J")]
    OverBudget { energy_j: f64, budget_j: f64 },
    #[error("energy_margin_j {plan:?}: the waypoints leave {left_j} J")]
    Margin { plan: Option<f64>, left_j: f64 },
    #[error("status code {code}: no plan status has it")]
    UnknownStatus { code: u8 },
    #[error("status {status:?} with {skipped} clusters skipped")]
    Status { status: PlanStatus, skipped: usize },
    #[error("{figure}: plan claims {claimed}, the waypoints give {evaluated}")]
    Figure {
        figure: &'static str,
        claimed: f64,
        evaluated: f64,
    },
}

/// Where a cluster id was named: a waypoint, or the skipped list.
fn where_(at: Option<usize>) -> String {
    match at {
        Some(g) => format!("waypoint {g}"),
        None => "skipped".to_owned(),
    }
}
