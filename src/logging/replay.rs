//! Offline replay of a recording: every plan the node published is planned again from the
//! instance and parameters logged beside it, and compared with the logged message. An anytime
//! job's plans (improving ones, then the final one) are planned again once, as one sequence.
//! Where the recording holds the session's turns, every decision is made again too
//! (`decisions`).

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

#[cfg(feature = "px4")]
use super::bridge_replay;
use super::decisions::{self, Heard, LoggedInputs, Recorded as RecordedEvent};
use super::recorder::{
    PLAN_INPUT_IMPROVING, PLAN_INPUT_LOST_UAVS, PLAN_INPUT_RECORD, PLAN_INPUT_SAME_AS,
    PLAN_INPUT_UAV_STATE, PLAN_INPUT_UAV_STATES,
};
use crate::instance::Instance;
use crate::interfaces::cdr;
use crate::interfaces::messages::{
    BatteryState, ClusterReport, FleetPlan as FleetPlanMessage, Plan as PlanMessage, SessionTurn,
    UavState,
};
use crate::interfaces::plan_input::{KeptPlanner, PlanInput};
use crate::params::Params;
use crate::plan::{FleetPlan, Plan};

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a readable MCAP file (truncated or corrupt?): {message}")]
    Corrupt { path: PathBuf, message: String },
}

/// What a replay found: how many plans and session turns it checked, and every difference.
#[derive(Debug, Default)]
pub struct ReplayReport {
    pub plans_checked: usize,
    pub turns_checked: usize,
    /// Setpoints, mode messages and commands the PX4 bridges sent again.
    pub px4_orders_checked: usize,
    pub differences: Vec<String>,
}

/// A plan as its replay made it, with what it was planned from.
pub struct ReplayedPlan<'a> {
    pub plan_seq: u32,
    pub input: &'a PlanInput,
    pub outcome: &'a FleetPlan,
}

/// Replays `path`; an `Err` means the file itself could not be used.
pub fn replay(path: &Path) -> Result<ReplayReport, ReplayError> {
    replay_each(path, |_| {})
}

/// What a recording holds: the plan messages by topic and plan_seq, the fleet summaries, the
/// inputs, and what could not be used.
#[derive(Default)]
struct Recorded {
    plans: BTreeMap<u32, BTreeMap<String, PlanMessage>>,
    fleet_plans: BTreeMap<u32, FleetPlanMessage>,
    /// Each plan's input, and which improving plan of its job it is (`None`: the final one).
    inputs: LoggedInputs,
    /// The session's turns and the input messages they took, in recording order.
    events: Vec<RecordedEvent>,
    /// The PX4 bridges' telemetry, orders, turns and plans, in recording order.
    #[cfg(feature = "px4")]
    px4: Vec<bridge_replay::Recorded>,
    unusable: Vec<String>,
}

/// What a recorded channel holds.
enum ChannelKind {
    Plan(String),
    FleetPlan,
    Reports,
    States(String),
    Batteries(String),
    Turns,
    /// A PX4 topic: what PX4 said (`/fmu/out`) or what the bridge sent it (`/fmu/in`), by
    /// its message's name.
    #[cfg(feature = "px4")]
    Px4(String, &'static str),
}

impl ChannelKind {
    /// By its topic's last name (`None`: a channel replay does not read).
    fn of(topic: &str) -> Option<Self> {
        let owned = topic.to_owned();
        Some(match topic.rsplit('/').next()? {
            "fleet_plan" => ChannelKind::FleetPlan,
            "plan" => ChannelKind::Plan(owned),
            "cluster_reports" => ChannelKind::Reports,
            "uav_state" => ChannelKind::States(owned),
            "battery_state" => ChannelKind::Batteries(owned),
            "session_turns" => ChannelKind::Turns,
            #[cfg(feature = "px4")]
            last if topic.contains("/fmu/") => {
                let known = crate::px4::topics::TELEMETRY
                    .iter()
                    .chain(&crate::px4::topics::ORDERS);
                let def = known.into_iter().find(|def| def.base_name == last)?;
                ChannelKind::Px4(owned, def.type_name)
            }
            _ => return None,
        })
    }
}

/// A message decoded, or why not (with the decoder's cause).
fn decoded<M: serde::de::DeserializeOwned>(
    data: &[u8],
    what: &str,
    sequence: u32,
) -> Result<M, String> {
    cdr::decode::<M>(data).map_err(|e| {
        let cause = std::error::Error::source(&e)
            .map(|source| format!(": {source}"))
            .unwrap_or_default();
        format!("{what} message {sequence}: {e}{cause}")
    })
}

/// Field `key` of a metadata record, parsed from its JSON (`None`: absent).
fn parsed<T: serde::de::DeserializeOwned>(
    metadata: &BTreeMap<String, String>,
    key: &str,
) -> Result<Option<T>, String> {
    metadata
        .get(key)
        .map(|text| serde_json::from_str(text))
        .transpose()
        .map_err(|e| format!("{key}: {e}"))
}

/// One plan's logged inputs, from the fields of its metadata record or the earlier record it
/// names (`earlier`: the inputs read so far), and which improving plan of its job it is.
fn logged_input(
    metadata: &BTreeMap<String, String>,
    earlier: &LoggedInputs,
) -> Result<(PlanInput, Option<u32>), String> {
    let improving = parsed(metadata, PLAN_INPUT_IMPROVING)?;
    if let Some(same_as) = parsed::<u32>(metadata, PLAN_INPUT_SAME_AS)? {
        return match earlier.get(&same_as) {
            Some(Ok((input, _))) => Ok((input.clone(), improving)),
            Some(Err(e)) => Err(format!("the inputs of plan {same_as}: {e}")),
            None => Err(format!(
                "{PLAN_INPUT_SAME_AS} {same_as}: no earlier plan input of that plan_seq"
            )),
        };
    }
    let field = |key: &str| {
        metadata
            .get(key)
            .ok_or_else(|| format!("{PLAN_INPUT_RECORD} without `{key}`"))
    };
    let instance =
        Instance::from_json_str(field("instance")?).map_err(|e| format!("instance: {e}"))?;
    let params: Params =
        serde_json::from_str(field("params")?).map_err(|e| format!("params: {e}"))?;
    let (uav_states, lost) = match instance.uavs {
        Some(_) => {
            let states = parsed(metadata, PLAN_INPUT_UAV_STATES)?.ok_or_else(|| {
                format!("{PLAN_INPUT_RECORD} of a fleet without `{PLAN_INPUT_UAV_STATES}`")
            })?;
            let lost = parsed(metadata, PLAN_INPUT_LOST_UAVS)?.unwrap_or_default();
            (states, lost)
        }
        None => (vec![parsed(metadata, PLAN_INPUT_UAV_STATE)?], Vec::new()),
    };
    let input = PlanInput {
        instance,
        params,
        uav_states,
        lost,
    };
    Ok((input, improving))
}

/// The plans of one job as its replay makes them: the improving ones in order, then the final.
struct Replanned {
    input: PlanInput,
    improving: Vec<FleetPlan>,
    last: FleetPlan,
}

impl Replanned {
    /// Plans `input` the way the node's planner thread does, every improving plan kept.
    fn new(planner: &mut KeptPlanner, input: &PlanInput) -> Self {
        let mut improving = Vec::new();
        let mut keep = |plan: Option<Plan>| {
            improving.extend(plan.map(|plan| FleetPlan::of_one(String::new(), plan)));
            std::ops::ControlFlow::Continue(())
        };
        let last = planner.plan_anytime(input, Some(&mut keep));
        Self {
            input: input.clone(),
            improving,
            last,
        }
    }

    /// Its improving plan `i`, or its final plan (`None`).
    fn plan(&self, improving: Option<u32>) -> Option<&FleetPlan> {
        match improving {
            Some(i) => self.improving.get(i as usize),
            None => Some(&self.last),
        }
    }
}

// Long: one match over the recording's record kinds and channel kinds, one arm each; a
// channel kind added is an arm added here.
fn read_recording(
    bytes: &[u8],
    corrupt: impl Fn(mcap::McapError) -> ReplayError,
) -> Result<Recorded, ReplayError> {
    let mut channels = HashMap::new();
    let mut recorded = Recorded::default();
    // Records that cannot be used are reported with the differences, and the replay goes on.
    for record in mcap::read::ChunkFlattener::new(bytes).map_err(&corrupt)? {
        match record.map_err(&corrupt)? {
            mcap::records::Record::Channel(channel) => {
                if let Some(kind) = ChannelKind::of(&channel.topic) {
                    channels.insert(channel.id, kind);
                }
            }
            mcap::records::Record::Message { header, data } => {
                let Some(kind) = channels.get(&header.channel_id) else {
                    continue;
                };
                let sequence = header.sequence;
                let event = match kind {
                    ChannelKind::Plan(topic) => decoded::<PlanMessage>(&data, "plan", sequence)
                        .map(|plan| {
                            #[cfg(feature = "px4")]
                            recorded.px4.push(bridge_replay::Recorded::Plan {
                                topic: topic.clone(),
                                plan: plan.clone(),
                            });
                            let by_topic = recorded.plans.entry(plan.plan_seq).or_default();
                            by_topic.insert(topic.clone(), plan);
                            None
                        }),
                    ChannelKind::FleetPlan => {
                        decoded::<FleetPlanMessage>(&data, "fleet plan", sequence).map(|plan| {
                            recorded.fleet_plans.insert(plan.plan_seq, plan);
                            None
                        })
                    }
                    ChannelKind::Reports => decoded::<ClusterReport>(&data, "report", sequence)
                        .map(|report| Some(RecordedEvent::Heard(Heard::Report(report)))),
                    ChannelKind::States(topic) => decoded::<UavState>(&data, "UAV state", sequence)
                        .map(|state| {
                            let topic = topic.clone();
                            Some(RecordedEvent::Heard(Heard::State { topic, state }))
                        }),
                    ChannelKind::Batteries(topic) => {
                        decoded::<BatteryState>(&data, "battery state", sequence).map(|battery| {
                            let topic = topic.clone();
                            Some(RecordedEvent::Heard(Heard::Battery { topic, battery }))
                        })
                    }
                    ChannelKind::Turns => decoded::<SessionTurn>(&data, "session turn", sequence)
                        .map(|turn| {
                            #[cfg(feature = "px4")]
                            recorded
                                .px4
                                .push(bridge_replay::Recorded::Turn(turn.clone()));
                            Some(RecordedEvent::Turn(turn))
                        }),
                    #[cfg(feature = "px4")]
                    ChannelKind::Px4(topic, name) => bridge_replay::decoded(topic, name, &data)
                        .map(|event| {
                            recorded.px4.push(event);
                            None
                        })
                        .map_err(|e| format!("{topic} message {sequence}: {e}")),
                };
                match event {
                    Ok(event) => recorded.events.extend(event),
                    Err(e) => recorded.unusable.push(e),
                }
            }
            mcap::records::Record::Metadata(metadata) if metadata.name == PLAN_INPUT_RECORD => {
                let plan_seq = match metadata.metadata.get("plan_seq") {
                    None => Err(format!("{PLAN_INPUT_RECORD} without `plan_seq`")),
                    Some(text) => text
                        .parse::<u32>()
                        .map_err(|e| format!("{PLAN_INPUT_RECORD}: plan_seq {text:?}: {e}")),
                };
                match plan_seq {
                    Ok(plan_seq) => {
                        let input = logged_input(&metadata.metadata, &recorded.inputs);
                        recorded.inputs.insert(plan_seq, input);
                    }
                    Err(e) => recorded.unusable.push(e),
                }
            }
            _ => {}
        }
    }
    Ok(recorded)
}

/// `replay`, handing every replanned plan to `on_replayed` (e.g. to draw it), in plan order.
// Long: the replay in its order (read, check decisions, check the PX4 bridges, then every
// plan against its replanned job); the comparisons are functions.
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
    let mut recorded = read_recording(&bytes, corrupt)?;
    let decisions = decisions::check(std::mem::take(&mut recorded.events), &recorded.inputs);
    let mut report = ReplayReport {
        plans_checked: 0,
        turns_checked: decisions.turns_checked,
        px4_orders_checked: 0,
        differences: std::mem::take(&mut recorded.unusable),
    };
    report.differences.extend(decisions.differences);
    #[cfg(feature = "px4")]
    {
        let bridges = bridge_replay::check(std::mem::take(&mut recorded.px4));
        report.px4_orders_checked = bridges.orders_checked;
        report.differences.extend(bridges.differences);
    }
    let mut planner = KeptPlanner::default();
    // The job last planned again: the plans that follow it in the recording are mostly its own.
    let mut job: Option<Replanned> = None;
    for (plan_seq, logged) in &recorded.plans {
        let (input, improving) = match recorded.inputs.get(plan_seq) {
            Some(Ok((input, improving))) => (input, *improving),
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
        let replanned = match job.take() {
            Some(same) if same.input == *input => same,
            _ => Replanned::new(&mut planner, input),
        };
        let replanned = job.insert(replanned);
        let Some(outcome) = replanned.plan(improving) else {
            report.differences.push(format!(
                "plan {plan_seq}: improving plan {} of its job, which its replay did not make \
                 (it made {})",
                improving.unwrap_or_default(),
                replanned.improving.len()
            ));
            continue;
        };
        report.plans_checked += compare_messages(
            *plan_seq,
            input,
            outcome,
            improving,
            (logged, recorded.fleet_plans.get(plan_seq)),
            &mut report.differences,
        );
        on_replayed(ReplayedPlan {
            plan_seq: *plan_seq,
            input,
            outcome,
        });
    }
    if recorded.plans.is_empty() && !recorded.inputs.is_empty() {
        report
            .differences
            .push("the recording holds plan inputs but no plan messages".to_owned());
    }
    Ok(report)
}

/// Compares the messages that the replay of plan `plan_seq` gives with those the recording
/// holds (`logged`: each UAV's plan by topic, and a fleet's summary); returns how many plan
/// messages it compared.
fn compare_messages(
    plan_seq: u32,
    input: &PlanInput,
    outcome: &FleetPlan,
    improving: Option<u32>,
    (logged_plans, logged_fleet): (&BTreeMap<String, PlanMessage>, Option<&FleetPlanMessage>),
    differences: &mut Vec<String>,
) -> usize {
    let mut compared = 0;
    for part in input.parts(outcome) {
        let topic_of_uav = format!("/{}/plan", part.uav);
        // A single UAV's plans are on the recording's one plan topic.
        let found = match part.uav.is_empty() {
            true => logged_plans.iter().next(),
            false => logged_plans.get_key_value(&topic_of_uav),
        };
        let Some((topic, logged)) = found else {
            differences.push(format!(
                "plan {plan_seq}: no message on {topic_of_uav} in the recording"
            ));
            continue;
        };
        let mut expected = PlanMessage::from_plan(
            &part.plan,
            logged.header.clone(),
            plan_seq,
            part.state,
            improving.is_some(),
        );
        // Planning time is a measurement, not a result.
        expected.planning_time = logged.planning_time;
        compared += 1;
        if !same_bits(&expected, logged) {
            differences.push(describe_difference(plan_seq, topic, logged, &expected));
        }
    }
    if let Some(logged) = logged_fleet {
        let mut expected = input.fleet_summary(outcome, logged.header.clone(), plan_seq);
        if let Some(expected) = expected.as_mut() {
            expected.planning_time = logged.planning_time;
        }
        if !expected
            .as_ref()
            .is_some_and(|expected| same_bits(expected, logged))
        {
            differences.push(format!(
                "plan {plan_seq}: the fleet plan's assignment differs from its replay"
            ));
        }
    }
    compared
}

/// Whether two messages are the same to the bit, as their CDR says: a replay reproduces a plan
/// exactly, and a NaN field (an unlimited energy budget) equals itself.
fn same_bits<M: serde::Serialize>(a: &M, b: &M) -> bool {
    matches!((cdr::encode(a), cdr::encode(b)), (Ok(a), Ok(b)) if a == b)
}

/// A readable account of how a logged plan differs from its replay.
// Long: one line per message field that a plan can differ in, in the message's order.
fn describe_difference(
    plan_seq: u32,
    topic: &str,
    logged: &PlanMessage,
    replayed: &PlanMessage,
) -> String {
    let mut lines = vec![format!(
        "plan {plan_seq} on {topic} differs from its replay:"
    )];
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
        (
            "energy_budget_j",
            logged.energy_budget_j,
            replayed.energy_budget_j,
        ),
        (
            "energy_margin_j",
            logged.energy_margin_j,
            replayed.energy_margin_j,
        ),
    ];
    for (name, a, b) in scalars {
        if a.to_bits() != b.to_bits() {
            lines.push(format!("  {name}: logged {a}, replayed {b}"));
        }
    }
    if logged.skipped_cluster_ids != replayed.skipped_cluster_ids {
        lines.push(format!(
            "  skipped_cluster_ids: logged {:?}, replayed {:?}",
            logged.skipped_cluster_ids, replayed.skipped_cluster_ids
        ));
    }
    if logged.improving != replayed.improving {
        lines.push(format!(
            "  improving: logged {}, replayed {}",
            logged.improving, replayed.improving
        ));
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
