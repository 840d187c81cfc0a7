//! The node's health on `/diagnostics`, the ROS convention that fleet monitors read.

use std::time::{Duration, Instant};

use super::durable::Durable;
use super::outputs::Recording;
use crate::interfaces::messages::{DiagnosticArray, DiagnosticStatus, Header, KeyValue, Time};
use crate::plan::PlanStatus;

/// How often the node publishes its health (`diagnostic_updater`'s 1 Hz).
pub const DIAGNOSTICS_PERIOD: Duration = Duration::from_secs(1);

/// What `/diagnostics` reports about the node.
pub struct Health {
    name: String,
    hardware_id: String,
    pub reports_accepted: u64,
    pub reports_dropped: u64,
    pub states_accepted: u64,
    pub states_dropped: u64,
    pub batteries_accepted: u64,
    pub batteries_dropped: u64,
    plans_published: u64,
    plans_failed: u64,
    last_plan: Option<(Instant, PlanStatus, String)>,
    /// What start-up restored of the world state, and from when.
    restored: String,
}

impl Health {
    pub fn new(qualified_name: String, restored: String) -> Self {
        Self {
            name: format!("uav_aoi_planner: {qualified_name}"),
            hardware_id: qualified_name,
            reports_accepted: 0,
            reports_dropped: 0,
            states_accepted: 0,
            states_dropped: 0,
            batteries_accepted: 0,
            batteries_dropped: 0,
            plans_published: 0,
            plans_failed: 0,
            last_plan: None,
            restored,
        }
    }

    pub fn plan_published(&mut self, status: PlanStatus, reason: Option<&str>) {
        self.plans_published += 1;
        if status == PlanStatus::Failed {
            self.plans_failed += 1;
        }
        let reason = reason.unwrap_or_default().to_owned();
        self.last_plan = Some((Instant::now(), status, reason));
    }

    /// ERROR while the latest plan failed or is infeasible (no plan exists: under a budget, the
    /// battery cannot even bring the UAV home); WARN while it is partial (the budget skipped
    /// clusters) or the recorder or the world state's writes are failing; OK otherwise.
    pub fn status(
        &self,
        clusters: usize,
        recording: Option<&Recording>,
        durable: &Durable,
    ) -> DiagnosticStatus {
        let recorder_state = match recording {
            None => "disabled".to_owned(),
            Some(r) if r.failing || !r.recorder.is_recording() => format!(
                "failing ({} messages dropped)",
                r.recorder.dropped_messages()
            ),
            Some(_) => "recording".to_owned(),
        };
        let (level, message) = match &self.last_plan {
            Some((_, PlanStatus::Failed, reason)) => (
                DiagnosticStatus::ERROR,
                format!("the last plan failed: {reason}"),
            ),
            Some((_, PlanStatus::Infeasible, reason)) => (
                DiagnosticStatus::ERROR,
                format!("the last plan is infeasible: {reason}"),
            ),
            Some((_, PlanStatus::Partial, reason)) => (
                DiagnosticStatus::WARN,
                format!("the last plan is partial: {reason}"),
            ),
            _ if recording.is_some_and(|r| r.failing) => (
                DiagnosticStatus::WARN,
                "planning; the recorder is failing".to_owned(),
            ),
            _ if durable.failing => (
                DiagnosticStatus::WARN,
                "planning; the world state cannot be written: a restart would lose it".to_owned(),
            ),
            _ => (DiagnosticStatus::OK, "planning".to_owned()),
        };
        let last_plan_age_s = self
            .last_plan
            .as_ref()
            .map_or("none".to_owned(), |(at, _, _)| {
                format!("{:.3}", at.elapsed().as_secs_f64())
            });
        let values = [
            ("planner", "alive".to_owned()),
            ("last_plan_age_s", last_plan_age_s),
            ("plans_published", self.plans_published.to_string()),
            ("plans_failed", self.plans_failed.to_string()),
            ("clusters", clusters.to_string()),
            ("reports_accepted", self.reports_accepted.to_string()),
            ("reports_dropped", self.reports_dropped.to_string()),
            ("uav_states_accepted", self.states_accepted.to_string()),
            ("uav_states_dropped", self.states_dropped.to_string()),
            (
                "battery_states_accepted",
                self.batteries_accepted.to_string(),
            ),
            ("battery_states_dropped", self.batteries_dropped.to_string()),
            ("recorder", recorder_state),
            ("world_state_file", durable.path.display().to_string()),
            (
                "world_state",
                match (durable.enabled, durable.failing) {
                    (false, _) => "disabled".to_owned(),
                    (true, true) => "failing".to_owned(),
                    (true, false) => format!("{} writes", durable.writes),
                },
            ),
            ("world_state_restored", self.restored.clone()),
        ];
        DiagnosticStatus {
            level,
            name: self.name.clone(),
            message,
            hardware_id: self.hardware_id.clone(),
            values: values
                .into_iter()
                .map(|(key, value)| KeyValue {
                    key: key.to_owned(),
                    value,
                })
                .collect(),
        }
    }
}

impl Health {
    /// The message for `/diagnostics` now.
    pub fn diagnostics(
        &self,
        clusters: usize,
        recording: Option<&Recording>,
        durable: &Durable,
    ) -> DiagnosticArray {
        DiagnosticArray {
            header: Header {
                stamp: Time::now(),
                frame_id: String::new(),
            },
            status: vec![self.status(clusters, recording, durable)],
        }
    }
}
