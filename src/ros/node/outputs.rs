//! What the node writes for a plan: the `plan`, `plan_path` and `plan_markers` messages, and
//! their recording, whose faults are logged once rather than stopping the node.

use std::path::Path;

use ros2_client::log::LogLevel;
use ros2_client::{rosout, Node};

use super::dds::Publishers;
use super::planner::Job;
use super::{NodeError, NodeSetup};
use crate::interfaces::cdr;
use crate::interfaces::messages::{
    DistroMarkerArray, Header, Path as PathMessage, Plan as PlanMessage, Time,
};
use crate::interfaces::topics::{self, TopicDef};
use crate::interfaces::{schemas, visualization};
use crate::logging::recorder::{offered_qos_yaml, Recorder, RecorderError, TopicSpec};
use crate::model::channel::Channel;
use crate::plan::Plan;

/// Indices of the recorded topics in `open_recorder`'s specs.
pub const REPORTS_TOPIC: usize = 0;
const PLAN_TOPIC: usize = 1;
const PATH_TOPIC: usize = 2;
const MARKERS_TOPIC: usize = 3;
pub const UAV_STATE_TOPIC: usize = 4;

/// The three messages that announce one plan.
pub struct Outputs {
    plan: PlanMessage,
    path: PathMessage,
    markers: DistroMarkerArray,
}

impl Outputs {
    pub fn of(job: &Job, plan: &Plan, plan_seq: u32) -> Self {
        let header = Header {
            stamp: Time::now(),
            frame_id: job.params.frame_id.clone(),
        };
        let hover_radius_m = Channel::new(&job.params).hover_radius_m();
        Self {
            plan: PlanMessage::from_plan(plan, header.clone(), plan_seq, job.uav_state),
            path: visualization::path(plan, &header),
            markers: DistroMarkerArray::new(
                visualization::markers(plan, &job.instance, hover_radius_m, &header),
                job.params.ros_distro,
            ),
        }
    }

    /// Records the plan's inputs and the three messages, then makes them durable.
    pub fn record(&self, recorder: &mut Recorder, job: &Job) -> Result<(), RecorderError> {
        let time_ns = now_ns();
        recorder.record_plan_input(
            self.plan.plan_seq,
            &job.instance,
            &job.params,
            job.uav_state,
        )?;
        recorder.record(PLAN_TOPIC, time_ns, &cdr::encode(&self.plan)?)?;
        recorder.record(PATH_TOPIC, time_ns, &cdr::encode(&self.path)?)?;
        recorder.record(MARKERS_TOPIC, time_ns, &cdr::encode(&self.markers)?)?;
        recorder.checkpoint()
    }

    pub fn publish(self, publishers: &Publishers) -> Result<(), String> {
        publishers
            .path
            .publish(self.path)
            .map_err(|e| format!("plan_path: {e:?}"))?;
        publishers
            .markers
            .publish(self.markers)
            .map_err(|e| format!("plan_markers: {e:?}"))?;
        publishers
            .plan
            .publish(self.plan)
            .map_err(|e| format!("plan: {e:?}"))?;
        Ok(())
    }
}

pub fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// A new recording folder `log_dir/<node>_<unix seconds>_<pid>` for this run.
pub fn open_recorder(setup: &NodeSetup, namespace: &str) -> Result<Recorder, NodeError> {
    let spec = |topic: TopicDef, schema: String| TopicSpec {
        name: topic.full_name(namespace),
        type_name: topic.ros_type(),
        schema,
        offered_qos: offered_qos_yaml(topic.depth, topic.latched),
    };
    let topics = vec![
        spec(topics::CLUSTER_REPORTS, schemas::cluster_report()),
        spec(topics::PLAN, schemas::plan()),
        spec(topics::PLAN_PATH, schemas::path()),
        spec(
            topics::PLAN_MARKERS,
            schemas::marker_array(setup.params.ros_distro),
        ),
        spec(topics::UAV_STATE, schemas::uav_state()),
    ];
    let stem = format!(
        "{}_{}_{}",
        setup.node_name,
        now_ns() / 1_000_000_000,
        std::process::id()
    );
    let max_bytes = setup.params.log_max_file_mib.saturating_mul(1 << 20);
    Ok(Recorder::create(
        Path::new(&setup.params.log_dir),
        &stem,
        topics,
        max_bytes,
    )?)
}

/// The recorder and whether it is failing, so that a fault is logged once when it starts and
/// once when recording works again, not for every message.
pub struct Recording {
    pub recorder: Recorder,
    pub failing: bool,
}

impl Recording {
    pub fn new(recorder: Recorder) -> Self {
        Self {
            recorder,
            failing: false,
        }
    }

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
