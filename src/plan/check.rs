//! The checks that a plan is what it claims: finite figures, and valid for its instance.

use nalgebra::Point2;

use crate::evaluation::{arrival_times_s, evaluate_some, Visit};
use crate::instance::Instance;
use crate::model::Problem;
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
    pub fn check_against(&self, instance: &Instance, params: &Params) -> Result<(), String> {
        let problem = Problem::new(instance, params).map_err(|e| e.to_string())?;
        let departure = instance.uav.map(|uav| (uav.x, uav.y, params.height_m));
        if self.departure.map(|d| (d.x, d.y, d.z)) != departure {
            return Err(format!(
                "departure {:?}: the instance's UAV state gives {departure:?}",
                self.departure
            ));
        }
        let index_of_id: std::collections::HashMap<u32, usize> = problem
            .clusters
            .iter()
            .enumerate()
            .map(|(i, c)| (c.id, i))
            .collect();
        if self.waypoints.len() + self.skipped_cluster_ids.len() != problem.cluster_count() {
            return Err(format!(
                "{} waypoints and {} skipped for {} clusters",
                self.waypoints.len(),
                self.skipped_cluster_ids.len(),
                problem.cluster_count()
            ));
        }
        let mut seen = vec![false; problem.cluster_count()];
        for id in &self.skipped_cluster_ids {
            let &cluster = index_of_id
                .get(id)
                .ok_or_else(|| format!("skipped: unknown cluster id {id}"))?;
            if std::mem::replace(&mut seen[cluster], true) {
                return Err(format!("skipped: cluster {id} listed twice"));
            }
        }
        let mut visits = Vec::with_capacity(self.waypoints.len());
        for (g, waypoint) in self.waypoints.iter().enumerate() {
            let &cluster = index_of_id.get(&waypoint.cluster_id).ok_or_else(|| {
                format!("waypoint {g}: unknown cluster id {}", waypoint.cluster_id)
            })?;
            if std::mem::replace(&mut seen[cluster], true) {
                return Err(format!(
                    "waypoint {g}: cluster {} visited twice",
                    waypoint.cluster_id
                ));
            }
            let point_in_map = Point2::new(waypoint.x, waypoint.y);
            if !problem.is_in_disk(cluster, point_in_map) {
                return Err(format!(
                    "waypoint {g}: outside the hover disk of its cluster"
                ));
            }
            if waypoint.z != params.height_m
                || waypoint.node_count != problem.clusters[cluster].node_count
            {
                return Err(format!("waypoint {g}: wrong height or node count"));
            }
            visits.push(Visit::at_point(&problem, cluster, point_in_map));
        }
        let arrivals = arrival_times_s(&problem, &visits);
        for (g, (waypoint, (visit, arrival_s))) in self
            .waypoints
            .iter()
            .zip(visits.iter().zip(arrivals))
            .enumerate()
        {
            if waypoint.hover_duration != visit.hover_s || waypoint.time_from_start != arrival_s {
                return Err(format!(
                    "waypoint {g}: hover duration or arrival time differ"
                ));
            }
        }
        let metrics = evaluate_some(&problem, &visits);
        if self.energy_budget_j != problem.energy_budget_j {
            return Err(format!(
                "energy_budget_j {:?}: the instance gives {:?}",
                self.energy_budget_j, problem.energy_budget_j
            ));
        }
        if let Some(budget_j) = problem.energy_budget_j {
            if metrics.energy_j > budget_j {
                return Err(format!(
                    "energy {} J exceeds the budget of {budget_j} J",
                    metrics.energy_j
                ));
            }
            if self.energy_margin_j != Some(budget_j - metrics.energy_j) {
                return Err(format!(
                    "energy_margin_j {:?}: the waypoints leave {} J",
                    self.energy_margin_j,
                    budget_j - metrics.energy_j
                ));
            }
        }
        let expected_status = match (problem.cluster_count(), self.skipped_cluster_ids.len()) {
            (0, _) => PlanStatus::NoClusters,
            (_, 0) => PlanStatus::Ok,
            _ => PlanStatus::Partial,
        };
        if self.status != expected_status {
            return Err(format!(
                "status {:?} with {} clusters skipped",
                self.status,
                self.skipped_cluster_ids.len()
            ));
        }
        let claimed = [
            ("total_aoi", self.total_aoi, metrics.total_aoi_s),
            ("oldest_aoi", self.oldest_aoi, metrics.oldest_aoi_s),
            ("mission_time", self.mission_time, metrics.mission_time_s),
            ("energy", self.energy, metrics.energy_j),
            (
                "effective_energy",
                self.effective_energy,
                metrics.effective_energy_j,
            ),
        ];
        for (name, claimed, evaluated) in claimed {
            if claimed != evaluated {
                return Err(format!(
                    "{name}: plan claims {claimed}, the waypoints give {evaluated}"
                ));
            }
        }
        Ok(())
    }
}
