//! Offline replay of a recording: every plan the node published is planned again from the
//! instance and parameters logged beside it, and compared with the logged message.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use super::recorder::{PLAN_INPUT_RECORD, PLAN_INPUT_UAV_STATE};
use crate::instance::Instance;
use crate::interfaces::cdr;
use crate::interfaces::messages::{Plan as PlanMessage, StateRef};
use crate::params::Params;
use crate::plan::{plan_reusing, Plan};
use crate::progress::Progress;

#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a readable MCAP file (truncated or corrupt?): {message}")]
    Corrupt { path: PathBuf, message: String },
}

/// What a replay found: how many plans it checked and every difference.
#[derive(Debug, Default)]
pub struct ReplayReport {
    pub plans_checked: usize,
    pub differences: Vec<String>,
}

struct LoggedInput {
    instance: Instance,
    params: Params,
    uav_state: Option<StateRef>,
}

/// A plan as its replay made it, with what it was planned from.
pub struct ReplayedPlan<'a> {
    pub plan_seq: u32,
    pub instance: &'a Instance,
    pub params: &'a Params,
    pub plan: &'a Plan,
}

/// Replays `path`; an `Err` means the file itself could not be used.
pub fn replay(path: &Path) -> Result<ReplayReport, ReplayError> {
    replay_each(path, |_| {})
}

/// `replay`, handing every replanned plan to `on_replayed` (e.g. to draw it), in plan order.
pub fn replay_each(
    path: &Path,
    mut on_replayed: impl FnMut(ReplayedPlan<'_>),
) -> Result<ReplayReport, ReplayError> {
    let bytes = std::fs::read(path).map_err(|source| ReplayError::Io {
        path: path.to_owned(),
        source,
    })?;
    let corrupt = |e: mcap::McapError| ReplayError::Corrupt {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let mut plan_channels = HashMap::new();
    let mut inputs: BTreeMap<u32, Result<LoggedInput, String>> = BTreeMap::new();
    let mut logged_plans: BTreeMap<u32, PlanMessage> = BTreeMap::new();
    // Records that cannot be used are reported with the differences, and the replay goes on.
    let mut unusable = Vec::new();
    for record in mcap::read::ChunkFlattener::new(&bytes).map_err(corrupt)? {
        match record.map_err(corrupt)? {
            mcap::records::Record::Channel(channel) if channel.topic.ends_with("/plan") => {
                plan_channels.insert(channel.id, channel.topic);
            }
            mcap::records::Record::Message { header, data }
                if plan_channels.contains_key(&header.channel_id) =>
            {
                match cdr::decode::<PlanMessage>(&data) {
                    Ok(plan) => {
                        logged_plans.insert(plan.plan_seq, plan);
                    }
                    Err(e) => {
                        let cause = std::error::Error::source(&e)
                            .map(|source| format!(": {source}"))
                            .unwrap_or_default();
                        unusable.push(format!("plan message {}: {e}{cause}", header.sequence))
                    }
                }
            }
            mcap::records::Record::Metadata(metadata) if metadata.name == PLAN_INPUT_RECORD => {
                let field = |key: &str| {
                    metadata
                        .metadata
                        .get(key)
                        .ok_or_else(|| format!("{PLAN_INPUT_RECORD} without `{key}`"))
                };
                let plan_seq = match field("plan_seq").and_then(|text| {
                    text.parse::<u32>()
                        .map_err(|e| format!("{PLAN_INPUT_RECORD}: plan_seq {text:?}: {e}"))
                }) {
                    Ok(plan_seq) => plan_seq,
                    Err(e) => {
                        unusable.push(e);
                        continue;
                    }
                };
                let input = field("instance")
                    .and_then(|text| {
                        Instance::from_json_str(text).map_err(|e| format!("instance: {e}"))
                    })
                    .and_then(|instance| {
                        let params = field("params")?;
                        let params: Params =
                            serde_json::from_str(params).map_err(|e| format!("params: {e}"))?;
                        let uav_state = metadata
                            .metadata
                            .get(PLAN_INPUT_UAV_STATE)
                            .map(|text| serde_json::from_str(text))
                            .transpose()
                            .map_err(|e| format!("{PLAN_INPUT_UAV_STATE}: {e}"))?;
                        Ok(LoggedInput {
                            instance,
                            params,
                            uav_state,
                        })
                    });
                inputs.insert(plan_seq, input);
            }
            _ => {}
        }
    }
    let mut report = ReplayReport {
        plans_checked: 0,
        differences: unusable,
    };
    let mut planner = None;
    for (plan_seq, logged) in &logged_plans {
        let input = match inputs.get(plan_seq) {
            Some(Ok(input)) => input,
            Some(Err(e)) => {
                report
                    .differences
                    .push(format!("plan {plan_seq}: unusable logged inputs: {e}"));
                continue;
            }
            None => {
                report.differences.push(format!(
                    "plan {plan_seq}: no logged inputs to replay it from"
                ));
                continue;
            }
        };
        // Planned the way the node plans: a failure is a `failed` plan to compare, not a
        // reason to stop.
        let replanned = plan_reusing(
            &mut planner,
            &input.params,
            &input.instance,
            &Progress::hidden(),
        );
        let mut expected = PlanMessage::from_plan(
            &replanned,
            logged.header.clone(),
            *plan_seq,
            input.uav_state,
        );
        // Planning time is a measurement, not a result.
        expected.planning_time = logged.planning_time;
        on_replayed(ReplayedPlan {
            plan_seq: *plan_seq,
            instance: &input.instance,
            params: &input.params,
            plan: &replanned,
        });
        report.plans_checked += 1;
        if expected != *logged {
            report
                .differences
                .push(describe_difference(*plan_seq, logged, &expected));
        }
    }
    if logged_plans.is_empty() && !inputs.is_empty() {
        report
            .differences
            .push("the recording holds plan inputs but no plan messages".to_owned());
    }
    Ok(report)
}

/// A readable account of how a logged plan differs from its replay.
fn describe_difference(plan_seq: u32, logged: &PlanMessage, replayed: &PlanMessage) -> String {
    let mut lines = vec![format!("plan {plan_seq} differs from its replay:")];
    let scalars = [
        (
            "status",
            f64::from(logged.status),
            f64::from(replayed.status),
        ),
        ("total_aoi", logged.total_aoi, replayed.total_aoi),
        ("oldest_aoi", logged.oldest_aoi, replayed.oldest_aoi),
        ("mission_time", logged.mission_time, replayed.mission_time),
        ("energy", logged.energy, replayed.energy),
    ];
    for (name, a, b) in scalars {
        if a != b {
            lines.push(format!("  {name}: logged {a}, replayed {b}"));
        }
    }
    if logged.strategy != replayed.strategy {
        lines.push(format!(
            "  strategy: logged {:?}, replayed {:?}",
            logged.strategy, replayed.strategy
        ));
    }
    if logged.reason != replayed.reason {
        lines.push(format!(
            "  reason: logged {:?}, replayed {:?}",
            logged.reason, replayed.reason
        ));
    }
    let (a, b) = (&logged.waypoints, &replayed.waypoints);
    if a.len() != b.len() {
        lines.push(format!(
            "  waypoints: logged {}, replayed {}",
            a.len(),
            b.len()
        ));
    }
    for (i, (wa, wb)) in a.iter().zip(b).enumerate() {
        if wa != wb {
            lines.push(format!(
                "  waypoint {i}: logged {wa:?}\n              replayed {wb:?}"
            ));
        }
    }
    if (logged.uav_state_seq, logged.uav_state_stamp)
        != (replayed.uav_state_seq, replayed.uav_state_stamp)
    {
        lines.push(format!(
            "  uav_state: logged {} at {:?}, replayed {} at {:?}",
            logged.uav_state_seq,
            logged.uav_state_stamp,
            replayed.uav_state_seq,
            replayed.uav_state_stamp
        ));
    }
    if lines.len() == 1 {
        lines.push("  (start point, departure or header)".to_owned());
    }
    lines.join("\n")
}
