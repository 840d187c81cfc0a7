//! What the node writes for a plan: each UAV's `plan`, `plan_path` and `plan_markers` messages
//! (and, for a fleet, the `fleet_plan` summary), and their recording, whose faults are logged
//! once rather than stopping the node.

use std::path::{Path, PathBuf};

use ros2_client::log::LogLevel;
use ros2_client::{rosout, Node};

use super::dds::Dds;
use super::planner::Job;
use super::{NodeError, NodeSetup};
use crate::export::{write_missions, Mission};
use crate::interfaces::cdr;
use crate::interfaces::messages::{
    DistroMarkerArray, FleetPlan as FleetPlanMessage, Header, Path as PathMessage,
    Plan as PlanMessage, Time,
};
use crate::interfaces::topics::{self, TopicDef};
use crate::interfaces::{schemas, visualization};
use crate::logging::recorder::{offered_qos_yaml, Recorder, RecorderError, TopicSpec};
use crate::model::channel::Channel;
use crate::plan::FleetPlan;
use crate::plan::PlanStatus;

/// Where each recorded topic is among the recorder's channels, as `open_recorder` laid them
/// out: what the node records goes by name, not by index arithmetic.
#[derive(Debug, Clone)]
pub struct RecordedTopics {
    pub reports: usize,
    /// One per UAV, in the node's order.
    pub uavs: Vec<UavChannels>,
    /// Fleet mode only.
    pub fleet_plan: Option<usize>,
    pub session_turns: usize,
}

/// The recorded topics of one UAV.
#[derive(Debug, Clone, Copy)]
pub struct UavChannels {
    pub plan: usize,
    pub path: usize,
    pub markers: usize,
    pub state: usize,
    pub battery: usize,
    /// Its PX4's topics, with the bridge on.
    #[cfg(feature = "px4")]
    pub px4: Option<Px4Channels>,
}

/// The recorded topics of one PX4: what it said, and what the bridge sent it.
#[cfg(feature = "px4")]
#[derive(Debug, Clone, Copy)]
pub struct Px4Channels {
    pub position: usize,
    pub status: usize,
    pub battery: usize,
    pub land_detected: usize,
    pub ack: usize,
    pub mode: usize,
    pub setpoint: usize,
    pub command: usize,
}

/// The messages that announce one plan to one UAV.
struct UavOutputs {
    /// Its index in `Dds::uavs` (and in the recorded topics).
    k: usize,
    plan: PlanMessage,
    path: PathMessage,
    markers: DistroMarkerArray,
}

/// Everything that announces one plan.
pub struct Outputs {
    uavs: Vec<UavOutputs>,
    fleet: Option<FleetPlanMessage>,
}

impl Outputs {
    /// The messages of `outcome` for the UAVs named `names` (the node's UAVs, in order);
    /// `improving`: the job's improving plan of that number (`Planned::improving`).
    pub fn of(
        job: &Job,
        outcome: &FleetPlan,
        plan_seq: u32,
        improving: Option<u32>,
        names: &[&str],
    ) -> Self {
        let header = Header {
            stamp: Time::now(),
            frame_id: job.params.node.frame_id.clone(),
        };
        let hover_radius_m = Channel::new(&job.params).hover_radius_m();
        let uavs = job
            .parts(outcome)
            .into_iter()
            .filter_map(|part| {
                let k = names.iter().position(|name| *name == part.uav)?;
                let markers =
                    visualization::markers(&part.plan, &part.instance, hover_radius_m, &header);
                Some(UavOutputs {
                    k,
                    plan: PlanMessage::from_plan(
                        &part.plan,
                        header.clone(),
                        plan_seq,
                        part.state,
                        improving.is_some(),
                    ),
                    path: visualization::path(&part.plan, &header),
                    markers: DistroMarkerArray::new(markers, job.params.node.ros_distro),
                })
            })
            .collect();
        Self {
            uavs,
            fleet: job.fleet_summary(outcome, header, plan_seq),
        }
    }

    /// Each UAV's plan message, by the UAV's number.
    #[cfg(feature = "px4")]
    pub(crate) fn uav_plans(&self) -> impl Iterator<Item = (usize, &PlanMessage)> {
        self.uavs.iter().map(|uav| (uav.k, &uav.plan))
    }

    /// Records the plan's inputs (and which of the job's plans it is) and every message, then
    /// makes them durable.
    pub fn record(
        &self,
        recording: &mut Recording,
        job: &Job,
        plan_seq: u32,
        improving: Option<u32>,
    ) -> Result<(), RecorderError> {
        let time_ns = now_ns();
        let Recording {
            recorder, topics, ..
        } = recording;
        recorder.record_plan_input(plan_seq, job, improving)?;
        for uav in &self.uavs {
            let channels = topics.uavs[uav.k];
            recorder.record(channels.plan, time_ns, &cdr::encode(&uav.plan)?)?;
            recorder.record(channels.path, time_ns, &cdr::encode(&uav.path)?)?;
            recorder.record(channels.markers, time_ns, &cdr::encode(&uav.markers)?)?;
        }
        if let (Some(fleet), Some(topic)) = (&self.fleet, topics.fleet_plan) {
            recorder.record(topic, time_ns, &cdr::encode(fleet)?)?;
        }
        recorder.checkpoint()
    }

    /// Publishes every UAV's messages, the plan last (an executor that reads the plan finds its
    /// path and markers already there), then the fleet summary.
    pub fn publish(self, dds: &Dds) -> Result<(), String> {
        for uav in self.uavs {
            let topics = &dds.uavs[uav.k];
            let named = |topic: &str| match topics.name.is_empty() {
                true => topic.to_owned(),
                false => format!("/{}/{topic}", topics.name),
            };
            topics
                .path
                .publish(uav.path)
                .map_err(|e| format!("{}: {e:?}", named("plan_path")))?;
            topics
                .markers
                .publish(uav.markers)
                .map_err(|e| format!("{}: {e:?}", named("plan_markers")))?;
            topics
                .plan
                .publish(uav.plan)
                .map_err(|e| format!("{}: {e:?}", named("plan")))?;
        }
        if let (Some(fleet), Some(publisher)) = (self.fleet, &dds.fleet_plan) {
            publisher
                .publish(fleet)
                .map_err(|e| format!("fleet_plan: {e:?}"))?;
        }
        Ok(())
    }
}

/// Writes the mission files of `job`'s final plan `outcome` in every one of `export_formats`
/// into `folder` (`mission.plan`, ...; a fleet's: `mission.<uav>.plan`, ...), each replaced
/// atomically; a UAV whose plan failed keeps its last file. Returns the files written.
pub(crate) fn export_missions(
    job: &Job,
    outcome: &FleetPlan,
    folder: &Path,
) -> Result<Vec<PathBuf>, String> {
    let fleet = !job.params.node.fleet.is_empty();
    let missions = job
        .parts(outcome)
        .iter()
        .filter(|part| {
            !matches!(
                part.plan.status,
                PlanStatus::Failed | PlanStatus::Infeasible
            )
        })
        .map(|part| {
            let uav = fleet.then_some(part.uav.as_str());
            let what = uav.map_or("plan".to_owned(), |uav| format!("UAV {uav}"));
            Mission::of_plan(&what, uav, &part.plan, None, job.params.model.speed_mps)
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    if missions.is_empty() {
        return Ok(Vec::new());
    }
    std::fs::create_dir_all(folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let mut written = Vec::new();
    for &format in &job.params.node.export_formats {
        let out = folder.join(format!("mission.{}", format.extension()));
        let paths = write_missions(&out, &missions, format)
            .map_err(|e| format!("{}: {e}", out.display()))?;
        written.extend(paths);
    }
    Ok(written)
}

pub(crate) fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// A new recording folder `log_dir/<node>_<unix seconds>_<pid>` for this run.
pub(crate) fn open_recorder(setup: &NodeSetup, namespace: &str) -> Result<Recording, NodeError> {
    let spec = |topic: TopicDef, schema: String| TopicSpec {
        name: topic.full_name(namespace),
        type_name: topic.ros_type(),
        schema,
        offered_qos: offered_qos_yaml(topic.depth, topic.latched, topic.best_effort),
    };
    let mut specs = Vec::new();
    // Each spec's channel is its index in `specs`.
    let mut add = |spec: TopicSpec| {
        specs.push(spec);
        specs.len() - 1
    };
    let reports = add(spec(topics::CLUSTER_REPORTS, schemas::cluster_report()));
    let uav_namespaces: Vec<String> = match setup.params.node.fleet.is_empty() {
        true => vec![namespace.to_owned()],
        false => setup
            .params
            .node
            .fleet
            .iter()
            .map(|uav| format!("/{uav}"))
            .collect(),
    };
    let mut uavs = Vec::new();
    #[cfg(feature = "px4")]
    let px4_namespaces =
        (setup.params.node.px4_bridge != crate::params::Px4Bridge::Off).then(|| {
            crate::px4::topics::vehicle_namespaces(
                &setup.params.node.px4_namespace,
                &setup.params.node.fleet,
            )
        });
    for (_k, uav_namespace) in uav_namespaces.iter().enumerate() {
        let uav_spec = |topic: TopicDef, schema: String| TopicSpec {
            name: topic.full_name(uav_namespace),
            ..spec(topic, schema)
        };
        let markers = schemas::marker_array(setup.params.node.ros_distro);
        uavs.push(UavChannels {
            plan: add(uav_spec(topics::PLAN, schemas::plan())),
            path: add(uav_spec(topics::PLAN_PATH, schemas::path())),
            markers: add(uav_spec(topics::PLAN_MARKERS, markers)),
            state: add(uav_spec(topics::UAV_STATE, schemas::uav_state())),
            battery: add(uav_spec(topics::BATTERY_STATE, schemas::battery_state())),
            #[cfg(feature = "px4")]
            px4: px4_namespaces
                .as_ref()
                .map(|names| px4_channels(&names[_k], &mut add)),
        });
    }
    let fleet_plan = (!setup.params.node.fleet.is_empty())
        .then(|| add(spec(topics::FLEET_PLAN, schemas::fleet_plan())));
    // Recorded only: what the session decided in each turn, for `replay`.
    let session_turns = add(TopicSpec {
        name: format!("{}/session_turns", setup.qualified_name()),
        type_name: "uav_aoi_planner/msg/SessionTurn".to_owned(),
        schema: schemas::session_turn(),
        offered_qos: offered_qos_yaml(100, false, false),
    });
    let stem = format!(
        "{}_{}_{}",
        setup.node_name,
        now_ns() / 1_000_000_000,
        std::process::id()
    );
    let max_bytes = setup.params.node.log_max_file_mib.saturating_mul(1 << 20);
    let recorder = Recorder::create(
        Path::new(&setup.params.node.log_dir),
        &stem,
        specs,
        max_bytes,
    )?;
    Ok(Recording {
        recorder,
        topics: RecordedTopics {
            reports,
            uavs,
            fleet_plan,
            session_turns,
        },
        failing: false,
    })
}

/// The channels of the PX4 in `namespace`, added with `add`.
#[cfg(feature = "px4")]
fn px4_channels(namespace: &str, add: &mut impl FnMut(TopicSpec) -> usize) -> Px4Channels {
    use crate::px4::{messages::msg_text, topics as px4};
    let mut channel = |topic: TopicDef, folder: String| {
        add(TopicSpec {
            name: topic.full_name(&folder),
            type_name: topic.ros_type(),
            schema: msg_text(topic.type_name).unwrap_or_default().to_owned(),
            offered_qos: offered_qos_yaml(topic.depth, topic.latched, topic.best_effort),
        })
    };
    let (out, into) = (px4::out_namespace(namespace), px4::in_namespace(namespace));
    Px4Channels {
        position: channel(px4::VEHICLE_LOCAL_POSITION, out.clone()),
        status: channel(px4::VEHICLE_STATUS, out.clone()),
        battery: channel(px4::BATTERY_STATUS, out.clone()),
        land_detected: channel(px4::VEHICLE_LAND_DETECTED, out.clone()),
        ack: channel(px4::VEHICLE_COMMAND_ACK, out),
        mode: channel(px4::OFFBOARD_CONTROL_MODE, into.clone()),
        setpoint: channel(px4::TRAJECTORY_SETPOINT, into.clone()),
        command: channel(px4::VEHICLE_COMMAND, into),
    }
}

/// The recorder and whether it is failing, so that a fault is logged once when it starts and
/// once when recording works again, not for every message.
pub struct Recording {
    pub recorder: Recorder,
    pub topics: RecordedTopics,
    pub failing: bool,
}

impl Recording {
    pub fn note(&mut self, node: &Node, what: &str, result: Result<(), RecorderError>) {
        match (result, self.failing) {
            (Err(e), false) => {
                self.failing = true;
                rosout!(
                    *node,
                    LogLevel::Error,
                    "cannot record {what}: {e}; planning goes on, recording retries after the next plan"
                );
            }
            (Ok(()), true) if self.recorder.is_recording() => {
                self.failing = false;
                rosout!(
                    *node,
                    LogLevel::Info,
                    "recording again ({} messages were dropped)",
                    self.recorder.dropped_messages()
                );
            }
            _ => {}
        }
    }
}
