//! The ROS 2 node: cluster reports in, plans out.
//!
//! One thread runs the DDS spinner (discovery, parameter services), one plans, and the node's own
//! loop takes reports and service requests, keeps the cluster set, and publishes plans. Planning
//! requests go through a one-slot mailbox, so a burst of reports queues at most one plan: the
//! newest cluster set wins.

use std::net::{IpAddr, Ipv4Addr};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration as StdDuration, Instant};

use ros2_client::log::LogLevel;
use ros2_client::{
    rosout, Context, Name, Node, NodeName, NodeOptions, ParameterValue, QosProfile, ServiceMapping,
    ServiceTypeName,
};
use rustdds::DomainParticipantBuilder;

use super::args::RosArgs;
pub use super::error::NodeError;
use super::error::{dds_error, yaml_error};
use super::topics::{self, DdsTopic, TopicDef};
use crate::instance::{Instance, PlanarPoint};
use crate::interfaces::cdr;
use crate::interfaces::cluster_set::ClusterSet;
use crate::interfaces::messages::{
    ClusterReport, DiagnosticArray, DiagnosticStatus, DistroMarkerArray, Header, KeyValue,
    Path as PathMessage, Plan as PlanMessage, Time, TriggerRequest, TriggerResponse,
};
use crate::interfaces::{schemas, visualization};
use crate::logging::recorder::{offered_qos_yaml, Recorder, RecorderError, TopicSpec};
use crate::model::channel::Channel;
use crate::params::{Params, NODE_NAME};
use crate::plan::{check_model_folders, plan_reusing, Plan, PlanStatus};
use crate::progress::Progress;

/// The namespace the node runs in unless `-r __ns:=` says otherwise.
pub const DEFAULT_NAMESPACE: &str = "/uav";

/// How often the node's loop looks for reports, requests and finished plans.
const POLL_PERIOD: StdDuration = StdDuration::from_millis(2);

/// How often the node publishes its health on `/diagnostics` (`diagnostic_updater`'s 1 Hz).
const DIAGNOSTICS_PERIOD: StdDuration = StdDuration::from_secs(1);

/// Where the node lives on the ROS graph and how it is configured.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeSetup {
    pub namespace: String,
    pub node_name: String,
    pub params: Params,
}

impl NodeSetup {
    /// Defaults, then every `--params-file` in order, then every `-p name:=value`.
    pub fn from_args(args: &RosArgs) -> Result<Self, NodeError> {
        let namespace = args
            .namespace
            .clone()
            .unwrap_or_else(|| DEFAULT_NAMESPACE.to_owned());
        let node_name = args
            .node_name
            .clone()
            .unwrap_or_else(|| NODE_NAME.to_owned());
        let qualified = format!("{}/{node_name}", namespace.trim_end_matches('/'));
        let mut params = Params::default();
        for file in &args.params_files {
            params = params.overlay_yaml_file(file, &[&qualified, &node_name])?;
        }
        for (key, yaml) in &args.overrides {
            let value: serde_json::Value =
                serde_norway::from_str(yaml).map_err(|e| yaml_error(key, yaml, e))?;
            params = params.with_value(key, value)?;
        }
        Ok(Self {
            namespace,
            node_name,
            params,
        })
    }
}

/// A planning job: the instance and the parameters it is to be planned with.
#[derive(Debug)]
struct Job {
    instance: Instance,
    params: Params,
}

/// The one-slot mailbox between the node's loop and the planner thread.
#[derive(Default)]
struct Mailbox {
    slot: Mutex<(Option<Job>, bool)>,
    wake: Condvar,
}

impl Mailbox {
    /// Replaces any job not yet taken.
    fn post(&self, job: Job) {
        self.slot.lock().expect("mailbox lock").0 = Some(job);
        self.wake.notify_one();
    }

    fn close(&self) {
        self.slot.lock().expect("mailbox lock").1 = true;
        self.wake.notify_one();
    }

    /// The next job, or `None` once closed.
    fn take(&self) -> Option<Job> {
        let mut slot = self.slot.lock().expect("mailbox lock");
        loop {
            if let Some(job) = slot.0.take() {
                return Some(job);
            }
            if slot.1 {
                return None;
            }
            slot = self.wake.wait(slot).expect("mailbox lock");
        }
    }
}

/// A DDS participant on `ROS_DOMAIN_ID`, confined to loopback when `ROS_LOCALHOST_ONLY=1` or
/// `ROS_AUTOMATIC_DISCOVERY_RANGE` is `LOCALHOST` or `OFF`.
pub(crate) fn participant() -> Result<rustdds::DomainParticipant, NodeError> {
    let domain = match std::env::var("ROS_DOMAIN_ID") {
        Ok(text) if !text.trim().is_empty() => text
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or(NodeError::DomainId(text))?,
        _ => 0,
    };
    let localhost_only = std::env::var("ROS_LOCALHOST_ONLY").is_ok_and(|v| v == "1")
        || std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .is_ok_and(|v| matches!(v.as_str(), "LOCALHOST" | "OFF"));
    let mut builder = DomainParticipantBuilder::new(domain);
    if localhost_only {
        builder = builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
    }
    builder.build().map_err(dds_error)
}

fn parameter_value(value: &serde_json::Value) -> ParameterValue {
    match value {
        serde_json::Value::Bool(b) => ParameterValue::Boolean(*b),
        serde_json::Value::Number(n) if n.is_f64() => {
            ParameterValue::Double(n.as_f64().unwrap_or_default())
        }
        serde_json::Value::Number(n) => ParameterValue::Integer(n.as_i64().unwrap_or(i64::MAX)),
        serde_json::Value::String(s) => ParameterValue::String(s.clone()),
        other => ParameterValue::String(other.to_string()),
    }
}

fn json_value(value: &ParameterValue) -> Option<serde_json::Value> {
    Some(match value {
        ParameterValue::Boolean(b) => serde_json::json!(b),
        ParameterValue::Integer(i) => serde_json::json!(i),
        ParameterValue::Double(d) => serde_json::json!(d),
        ParameterValue::String(s) => serde_json::json!(s),
        _ => return None,
    })
}

type TriggerServer = ros2_client::Server<TriggerRequest, TriggerResponse>;

/// A `std_srvs/Trigger` service named `namespace/base` (a `~/base` private service).
fn trigger_server(
    node: &mut Node,
    namespace: &str,
    base: &str,
) -> Result<TriggerServer, NodeError> {
    let name =
        Name::new(namespace, base).map_err(|e| NodeError::Name(format!("~/{base}: {e:?}")))?;
    node.create_server(
        ServiceMapping::Enhanced,
        &name,
        &ServiceTypeName::new("std_srvs", "Trigger"),
        QosProfile::publisher_default(),
        QosProfile::publisher_default(),
    )
    .map_err(dds_error)
}

/// Indices of the recorded topics in `open_recorder`'s specs.
const REPORTS_TOPIC: usize = 0;
const PLAN_TOPIC: usize = 1;
const PATH_TOPIC: usize = 2;
const MARKERS_TOPIC: usize = 3;

struct Publishers {
    plan: ros2_client::Publisher<PlanMessage>,
    path: ros2_client::Publisher<PathMessage>,
    markers: ros2_client::Publisher<DistroMarkerArray>,
    diagnostics: ros2_client::Publisher<DiagnosticArray>,
}

/// The three messages that announce one plan.
struct Outputs {
    plan: PlanMessage,
    path: PathMessage,
    markers: DistroMarkerArray,
}

impl Outputs {
    fn of(job: &Job, plan: &Plan, plan_seq: u32) -> Self {
        let header = Header {
            stamp: Time::now(),
            frame_id: job.params.frame_id.clone(),
        };
        let hover_radius_m = Channel::new(&job.params).hover_radius_m();
        Self {
            plan: PlanMessage::from_plan(plan, header.clone(), plan_seq),
            path: visualization::path(plan, &header),
            markers: DistroMarkerArray::new(
                visualization::markers(plan, &job.instance, hover_radius_m, &header),
                job.params.ros_distro,
            ),
        }
    }

    /// Records the plan's inputs and the three messages, then makes them durable.
    fn record(&self, recorder: &mut Recorder, job: &Job) -> Result<(), RecorderError> {
        let time_ns = now_ns();
        recorder.record_plan_input(self.plan.plan_seq, &job.instance, &job.params)?;
        recorder.record(PLAN_TOPIC, time_ns, &cdr::encode(&self.plan)?)?;
        recorder.record(PATH_TOPIC, time_ns, &cdr::encode(&self.path)?)?;
        recorder.record(MARKERS_TOPIC, time_ns, &cdr::encode(&self.markers)?)?;
        recorder.checkpoint()
    }

    fn publish(self, publishers: &Publishers) -> Result<(), String> {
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

fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// A new recording folder `log_dir/<node>_<unix seconds>_<pid>` for this run.
fn open_recorder(setup: &NodeSetup, namespace: &str) -> Result<Recorder, NodeError> {
    let spec = |topic: TopicDef, schema: String| TopicSpec {
        name: topic.full_name(namespace),
        type_name: topic.ros_type(),
        schema,
        offered_qos: offered_qos_yaml(topic.depth(), topic.latched),
    };
    let topics = vec![
        spec(topics::CLUSTER_REPORTS, schemas::cluster_report()),
        spec(topics::PLAN, schemas::plan()),
        spec(topics::PLAN_PATH, schemas::path()),
        spec(
            topics::PLAN_MARKERS,
            schemas::marker_array(setup.params.ros_distro),
        ),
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

/// Runs the node until `shutdown` is set (by SIGINT or SIGTERM in the binary).
pub fn run(setup: NodeSetup, shutdown: Arc<AtomicBool>) -> Result<(), NodeError> {
    let context = Context::from_domain_participant(participant()?).map_err(dds_error)?;
    let params = Arc::new(Mutex::new(setup.params.clone()));
    let params_changed = Arc::new(AtomicBool::new(false));

    let mut options = NodeOptions::new().enable_rosout(true);
    for (name, value) in setup.params.to_json_map() {
        options = options.declare_parameter(&name, parameter_value(&value));
    }
    let validated = Arc::clone(&params);
    options = options.parameter_validator(Box::new(move |name, value| {
        let value =
            json_value(value).ok_or_else(|| format!("{name}: unsupported parameter type"))?;
        let current = validated.lock().expect("params lock").clone();
        let changed = current.with_value(name, value).map_err(|e| e.to_string())?;
        check_model_folders(&changed).map_err(|e| e.to_string())
    }));
    let applied = Arc::clone(&params);
    let changed = Arc::clone(&params_changed);
    options = options.parameter_set_action(Box::new(move |name, value| {
        let value =
            json_value(value).ok_or_else(|| format!("{name}: unsupported parameter type"))?;
        let mut current = applied.lock().expect("params lock");
        *current = current.with_value(name, value).map_err(|e| e.to_string())?;
        changed.store(true, Ordering::SeqCst);
        Ok(())
    }));

    let node_name = NodeName::new(&setup.namespace, &setup.node_name)
        .map_err(|e| NodeError::Name(format!("{}/{}: {e:?}", setup.namespace, setup.node_name)))?;
    let mut node = context.new_node(node_name, options).map_err(dds_error)?;

    // Topic names are relative: they live in the node's namespace.
    let reports_topic = topics::CLUSTER_REPORTS.create(&node, "")?;
    let reports = node
        .create_subscription::<ClusterReport>(&reports_topic, None)
        .map_err(dds_error)?;
    let plan_topic = topics::PLAN.create(&node, "")?;
    let path_topic = topics::PLAN_PATH.create(&node, "")?;
    let markers_topic = topics::PLAN_MARKERS.create(&node, "")?;
    let diagnostics_topic = topics::DIAGNOSTICS.create(&node, "/")?;
    let publishers = Publishers {
        diagnostics: node
            .create_publisher(&diagnostics_topic, None)
            .map_err(dds_error)?,
        plan: node
            .create_publisher(&plan_topic, None)
            .map_err(dds_error)?,
        path: node
            .create_publisher(&path_topic, None)
            .map_err(dds_error)?,
        markers: node
            .create_publisher(&markers_topic, None)
            .map_err(dds_error)?,
    };

    let private_namespace = format!(
        "{}/{}",
        setup.namespace.trim_end_matches('/'),
        setup.node_name
    );
    let replan_server = trigger_server(&mut node, &private_namespace, "replan")?;
    let clear_server = trigger_server(&mut node, &private_namespace, "clear")?;

    let spinner = node.spinner().map_err(dds_error)?;
    let spinner_thread = std::thread::Builder::new()
        .name("dds-spinner".into())
        .spawn(move || smol::block_on(spinner.spin()))
        .map_err(|e| NodeError::PlannerStopped(format!("cannot start the DDS spinner: {e}")))?;

    let mailbox = Arc::new(Mailbox::default());
    let (plans_tx, plans_rx) = std::sync::mpsc::channel();
    let planner_mailbox = Arc::clone(&mailbox);
    let planner_thread = std::thread::Builder::new()
        .name("planner".into())
        .spawn(move || {
            // Kept while the parameters stay the same, so a learned strategy loads its model
            // once rather than for every plan.
            let mut planner = None;
            while let Some(job) = planner_mailbox.take() {
                // Every failure, a solver's panic included, comes back as a `failed` plan.
                let plan = plan_reusing(
                    &mut planner,
                    &job.params,
                    &job.instance,
                    &Progress::hidden(),
                );
                if plans_tx.send((job, plan)).is_err() {
                    break;
                }
            }
        })
        .map_err(|e| NodeError::PlannerStopped(format!("cannot start it: {e}")))?;

    rosout!(
        node,
        LogLevel::Info,
        "uav_aoi_planner ready in {private_namespace}"
    );
    if let Some(warning) = distro_mismatch(setup.params.ros_distro) {
        rosout!(node, LogLevel::Warn, "{warning}");
    }
    let namespace = setup.namespace.trim_end_matches('/');
    let mut recording = match setup.params.log_enabled {
        true => Some(Recording::new(open_recorder(&setup, namespace)?)),
        false => None,
    };
    let mut clusters = ClusterSet::new(
        &setup.params.frame_id,
        setup.params.max_clusters as usize,
        setup.params.map_extent_m,
    );
    let mut health = Health::new(format!("{namespace}/{}", setup.node_name));
    // Plan once at start-up, so that late joiners learn the (empty) state at once.
    let mut replan_due = Some(Instant::now());
    let mut plan_seq: u32 = 0;
    let mut next_diagnostics = Instant::now();
    let outcome = loop {
        if shutdown.load(Ordering::SeqCst) {
            break Ok(());
        }
        let current = params.lock().expect("params lock").clone();
        let debounce = StdDuration::from_millis(current.replan_debounce_ms);
        let mut changed = params_changed.swap(false, Ordering::SeqCst);
        while let Ok(Some((report, _info))) = reports.take() {
            if let Some(recording) = recording.as_mut() {
                let recorded = cdr::encode(&report)
                    .map_err(RecorderError::from)
                    .and_then(|cdr| recording.recorder.record(REPORTS_TOPIC, now_ns(), &cdr));
                recording.note(&node, "a report", recorded);
            }
            match clusters.apply(&report) {
                Ok(applied) => {
                    health.reports_accepted += 1;
                    changed |= applied;
                }
                Err(e) => {
                    health.reports_dropped += 1;
                    rosout!(node, LogLevel::Warn, "dropped cluster report: {e}");
                }
            }
        }
        let mut replan_now = false;
        while let Ok(Some((id, _))) = replan_server.receive_request() {
            replan_now = true;
            let response = TriggerResponse {
                success: true,
                message: format!("replanning {} clusters", clusters.len()),
            };
            let _ = replan_server.send_response(id, response);
        }
        while let Ok(Some((id, _))) = clear_server.receive_request() {
            let had = clusters.len();
            changed |= clusters.clear();
            let response = TriggerResponse {
                success: true,
                message: format!("cleared {had} clusters"),
            };
            let _ = clear_server.send_response(id, response);
        }
        if changed && replan_due.is_none() {
            replan_due = Some(Instant::now() + debounce);
        }
        if replan_now || replan_due.is_some_and(|due| Instant::now() >= due) {
            replan_due = None;
            let start = PlanarPoint {
                x: current.start_x_m,
                y: current.start_y_m,
            };
            mailbox.post(Job {
                instance: clusters.instance(start),
                params: current.clone(),
            });
        }
        let finished = match finished_plans(&plans_rx) {
            Ok(finished) => finished,
            Err(e) => {
                rosout!(node, LogLevel::Fatal, "{e}");
                break Err(e);
            }
        };
        for (job, plan) in finished {
            plan_seq = plan_seq.wrapping_add(1);
            if plan.status == PlanStatus::Failed {
                let reason = plan.reason.as_deref().unwrap_or_default();
                rosout!(node, LogLevel::Error, "plan {plan_seq} failed: {reason}");
            }
            health.plan_published(&plan);
            let outputs = Outputs::of(&job, &plan, plan_seq);
            if let Some(recording) = recording.as_mut() {
                let recorded = outputs.record(&mut recording.recorder, &job);
                recording.note(&node, "a plan", recorded);
            }
            if let Err(e) = outputs.publish(&publishers) {
                rosout!(node, LogLevel::Error, "cannot publish plan {plan_seq}: {e}");
            }
        }
        if Instant::now() >= next_diagnostics {
            next_diagnostics = Instant::now() + DIAGNOSTICS_PERIOD;
            let status = health.status(clusters.len(), recording.as_ref());
            let array = DiagnosticArray {
                header: Header {
                    stamp: Time::now(),
                    frame_id: String::new(),
                },
                status: vec![status],
            };
            if let Err(e) = publishers.diagnostics.publish(array) {
                rosout!(node, LogLevel::Warn, "cannot publish diagnostics: {e:?}");
            }
        }
        std::thread::sleep(POLL_PERIOD);
    };
    rosout!(node, LogLevel::Info, "uav_aoi_planner shutting down");
    let finished = recording.map(|r| r.recorder.finish());
    mailbox.close();
    let _ = planner_thread.join();
    node.stop_spinner();
    let _ = spinner_thread.join();
    outcome?;
    if let Some(finished) = finished {
        finished?;
    }
    Ok(())
}

/// What a `ros_distro` that this build's discovery layout does not match leaves out. Only the
/// discovery layout is fixed at build time (ros2-client's features); the marker layout follows
/// the parameter.
fn distro_mismatch(wanted: crate::params::RosDistro) -> Option<String> {
    use ros2_client::RosDistro as Built;
    let built = ros2_client::COMPILED_ROS_DISTRO;
    let humble_layout = built <= Built::Humble;
    let wants_humble = wanted == crate::params::RosDistro::Humble;
    (humble_layout != wants_humble).then(|| {
        format!(
            "ros_distro is {wanted:?} but this build announces ros_discovery_info in {built}'s \
             layout: plan_markers follow ros_distro, while `ros2 node list` on {wanted:?} will \
             not list this node (build with --features {} to match)",
            if wants_humble {
                "humble --no-default-features"
            } else {
                "jazzy"
            }
        )
    })
}

/// Every plan the planner thread has finished; an error once that thread is gone (after the
/// plans it sent before it went), so that the node exits and a launcher can restart it.
fn finished_plans(
    plans: &std::sync::mpsc::Receiver<(Job, Plan)>,
) -> Result<Vec<(Job, Plan)>, NodeError> {
    let mut finished = Vec::new();
    loop {
        match plans.try_recv() {
            Ok(done) => finished.push(done),
            Err(std::sync::mpsc::TryRecvError::Empty) => return Ok(finished),
            Err(std::sync::mpsc::TryRecvError::Disconnected) if finished.is_empty() => {
                return Err(NodeError::PlannerStopped(
                    "it ended unexpectedly; exiting so that a launcher can restart the node"
                        .to_owned(),
                ))
            }
            Err(std::sync::mpsc::TryRecvError::Disconnected) => return Ok(finished),
        }
    }
}

/// The recorder and whether it is failing, so that a fault is logged once when it starts and
/// once when recording works again, not for every message.
struct Recording {
    recorder: Recorder,
    failing: bool,
}

impl Recording {
    fn new(recorder: Recorder) -> Self {
        Self {
            recorder,
            failing: false,
        }
    }

    fn note(&mut self, node: &Node, what: &str, result: Result<(), RecorderError>) {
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

/// What `/diagnostics` reports about the node.
struct Health {
    name: String,
    hardware_id: String,
    reports_accepted: u64,
    reports_dropped: u64,
    plans_published: u64,
    plans_failed: u64,
    last_plan: Option<(Instant, PlanStatus, String)>,
}

impl Health {
    fn new(qualified_name: String) -> Self {
        Self {
            name: format!("uav_aoi_planner: {qualified_name}"),
            hardware_id: qualified_name,
            reports_accepted: 0,
            reports_dropped: 0,
            plans_published: 0,
            plans_failed: 0,
            last_plan: None,
        }
    }

    fn plan_published(&mut self, plan: &Plan) {
        self.plans_published += 1;
        if plan.status == PlanStatus::Failed {
            self.plans_failed += 1;
        }
        let reason = plan.reason.clone().unwrap_or_default();
        self.last_plan = Some((Instant::now(), plan.status, reason));
    }

    /// ERROR while the latest plan failed; WARN while the recorder is failing; OK otherwise.
    fn status(&self, clusters: usize, recording: Option<&Recording>) -> DiagnosticStatus {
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
            _ if recording.is_some_and(|r| r.failing) => (
                DiagnosticStatus::WARN,
                "planning; the recorder is failing".to_owned(),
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
            ("recorder", recorder_state),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::Instance;

    #[cfg(feature = "jazzy")]
    #[test]
    fn a_humble_ros_distro_on_a_jazzy_build_is_warned_about() {
        use crate::params::RosDistro;
        assert_eq!(distro_mismatch(RosDistro::Jazzy), None);
        let warning = distro_mismatch(RosDistro::Humble).unwrap();
        assert!(warning.contains("ros2 node list"), "{warning}");
    }

    #[test]
    fn a_vanished_planner_thread_is_an_error_after_its_last_plans() {
        let (sender, receiver) = std::sync::mpsc::channel();
        let instance = Instance {
            start: PlanarPoint { x: 0.0, y: 0.0 },
            clusters: Vec::new(),
        };
        let params = Params::default();
        let plan = Plan::failed("ls", &instance, &params, "test");
        sender.send((Job { instance, params }, plan)).unwrap();
        assert_eq!(finished_plans(&receiver).unwrap().len(), 1);
        assert_eq!(
            finished_plans(&receiver).unwrap().len(),
            0,
            "alive, nothing new"
        );
        drop(sender);
        let err = finished_plans(&receiver).unwrap_err();
        assert!(matches!(err, NodeError::PlannerStopped(_)), "{err}");
    }
}
