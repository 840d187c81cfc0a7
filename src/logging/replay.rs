//! Offline replay of a recording: every plan the node published is planned again from the
//! instance and parameters logged beside it, and compared with the logged message.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use super::recorder::PLAN_INPUT_RECORD;
use crate::instance::Instance;
use crate::params::Params;
use crate::plan::Planner;
use crate::progress::Progress;
use crate::ros::messages::Plan as PlanMessage;

#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a readable MCAP file (truncated or corrupt?): {message}")]
    Corrupt { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Content { path: PathBuf, message: String },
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
}

/// Replays `path`; an `Err` means the file itself could not be used.
pub fn replay(path: &Path) -> Result<ReplayReport, ReplayError> {
    let bytes = std::fs::read(path).map_err(|source| ReplayError::Io {
        path: path.to_owned(),
        source,
    })?;
    let corrupt = |e: mcap::McapError| ReplayError::Corrupt {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let content = |message: String| ReplayError::Content {
        path: path.to_owned(),
        message,
    };
    let mut plan_channels = HashMap::new();
    let mut inputs: BTreeMap<u32, LoggedInput> = BTreeMap::new();
    let mut logged_plans: BTreeMap<u32, PlanMessage> = BTreeMap::new();
    for record in mcap::read::ChunkFlattener::new(&bytes).map_err(corrupt)? {
        match record.map_err(corrupt)? {
            mcap::records::Record::Channel(channel) if channel.topic.ends_with("/plan") => {
                plan_channels.insert(channel.id, channel.topic);
            }
            mcap::records::Record::Message { header, data }
                if plan_channels.contains_key(&header.channel_id) =>
            {
                let body = data
                    .get(4..)
                    .ok_or_else(|| content("a plan message shorter than its CDR header".into()))?;
                let (plan, _) =
                    cdr_encoding::from_bytes::<PlanMessage, byteorder::LittleEndian>(body)
                        .map_err(|e| {
                            content(format!("plan message {}: not a Plan: {e}", header.sequence))
                        })?;
                logged_plans.insert(plan.plan_seq, plan);
            }
            mcap::records::Record::Metadata(metadata) if metadata.name == PLAN_INPUT_RECORD => {
                let field = |key: &str| {
                    metadata
                        .metadata
                        .get(key)
                        .ok_or_else(|| content(format!("{PLAN_INPUT_RECORD} without `{key}`")))
                };
                let plan_seq: u32 = field("plan_seq")?
                    .parse()
                    .map_err(|e| content(format!("plan_seq: {e}")))?;
                let instance = Instance::from_json_str(field("instance")?)
                    .map_err(|e| content(format!("plan {plan_seq}: instance: {e}")))?;
                let params: Params = serde_json::from_str(field("params")?)
                    .map_err(|e| content(format!("plan {plan_seq}: params: {e}")))?;
                inputs.insert(plan_seq, LoggedInput { instance, params });
            }
            _ => {}
        }
    }
    let mut report = ReplayReport::default();
    for (plan_seq, logged) in &logged_plans {
        let Some(input) = inputs.get(plan_seq) else {
            report.differences.push(format!(
                "plan {plan_seq}: no logged inputs to replay it from"
            ));
            continue;
        };
        let replanned = Planner::new(input.params.clone())
            .and_then(|planner| planner.plan(&input.instance, &Progress::hidden()))
            .map_err(|e| content(format!("plan {plan_seq}: {e}")))?;
        let mut expected = PlanMessage::from_plan(&replanned, logged.header.clone(), *plan_seq);
        // Planning time is a measurement, not a result.
        expected.planning_time = logged.planning_time;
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
    if lines.len() == 1 {
        lines.push("  (start point or header)".to_owned());
    }
    lines.join("\n")
}
