//! The node's health on `/diagnostics`, the ROS convention that fleet monitors read.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use super::durable::Durable;
use super::outputs::Recording;
use crate::interfaces::messages::{DiagnosticArray, DiagnosticStatus, Header, KeyValue, Time};
use crate::plan::PlanStatus;
use crate::session::Session;

/// How often the node publishes its health (`diagnostic_updater`'s 1 Hz).
pub(crate) const DIAGNOSTICS_PERIOD: Duration = Duration::from_secs(1);

/// What `/diagnostics` reports about the node.
pub struct Health {
    name: String,
    hardware_id: String,
    plans_published: u64,
    plans_failed: u64,
    last_plan: Option<(Instant, PlanStatus, String)>,
    /// What start-up restored of the world state, and from when.
    restored: String,
    /// Samples that failed to decode, per topic: how many, and the type they were read as.
    undecodable: BTreeMap<String, (u64, String)>,
}

impl Health {
    pub fn new(qualified_name: String, restored: String) -> Self {
        Self {
            name: format!("uav_aoi_planner: {qualified_name}"),
            hardware_id: qualified_name,
            plans_published: 0,
            plans_failed: 0,
            last_plan: None,
            restored,
            undecodable: BTreeMap::new(),
        }
    }

    /// Counts a sample of `topic` that failed to decode as `type_name`; whether it is the
    /// topic's first (the node logs that one).
    pub(crate) fn undecodable(&mut self, topic: &str, type_name: &str) -> bool {
        let (count, _) = (self.undecodable)
            .entry(topic.to_owned())
            .or_insert_with(|| (0, type_name.to_owned()));
        *count += 1;
        *count == 1
    }

    /// `<topic>: <count> (expected <type>)` for every topic with an undecodable sample.
    fn undecodable_line(&self) -> String {
        let topics: Vec<String> = (self.undecodable.iter())
            .map(|(topic, (count, type_name))| format!("{topic}: {count} (expected {type_name})"))
            .collect();
        match topics.is_empty() {
            true => "none".to_owned(),
            false => topics.join("; "),
        }
    }

    pub(crate) fn plan_published(&mut self, status: PlanStatus, reason: Option<&str>) {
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
    // Long because it is the status's list of values, one line per key `docs/NODE.md` names.
    pub fn status(
        &self,
        session: &Session,
        recording: Option<&Recording>,
        durable: &Durable,
    ) -> DiagnosticStatus {
        let counts = session.counts();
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
            _ if !self.undecodable.is_empty() => (
                DiagnosticStatus::WARN,
                format!(
                    "planning; samples that could not be decoded were skipped: {}",
                    self.undecodable_line()
                ),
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
            (
                "lifecycle_state",
                session.lifecycle_state().named().label.to_owned(),
            ),
            ("clusters", session.cluster_count().to_string()),
            ("reports_accepted", counts.reports_accepted.to_string()),
            ("reports_dropped", counts.reports_dropped.to_string()),
            ("uav_states_accepted", counts.states_accepted.to_string()),
            ("uav_states_dropped", counts.states_dropped.to_string()),
            (
                "battery_states_accepted",
                counts.batteries_accepted.to_string(),
            ),
            (
                "battery_states_dropped",
                counts.batteries_dropped.to_string(),
            ),
            (
                "ignored_while_not_active",
                counts.ignored_inactive.to_string(),
            ),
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
            ("undecodable_samples", self.undecodable_line()),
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
        session: &Session,
        recording: Option<&Recording>,
        durable: &Durable,
    ) -> DiagnosticArray {
        DiagnosticArray {
            header: Header {
                stamp: Time::now(),
                frame_id: String::new(),
            },
            status: vec![self.status(session, recording, durable)],
        }
    }
}
