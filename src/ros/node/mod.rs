//! The ROS 2 node: cluster reports in, plans out.
//!
//! `dds` sets the node up (participant, parameters, topics, services); `planner` is the planner
//! thread behind a one-slot mailbox, so a burst of reports queues at most one plan and the
//! newest cluster set wins; `outputs` publishes and records each plan; `health` reports on
//! `/diagnostics`; `durable` keeps the world state on disk, so a restarted node goes on where it
//! stopped. This file holds the loop, which sleeps until something happens: a report, a
//! UAV state, a battery state, a service request, a finished plan, the debounce deadline, a fleet UAV's state
//! timeout or the diagnostics tick (and checks the shutdown flag at least every
//! `SHUTDOWN_CHECK`).
//!
//! With the `fleet` parameter the node plans for several UAVs (`docs/FLEET.md`, *The node*):
//! reports in its own namespace, each UAV's state from `/<uav>/uav_state`, each UAV's share to
//! `/<uav>/plan`, the assignment to `fleet_plan`.

mod dds;
mod durable;
mod environment;
mod events;
mod health;
mod inputs;
mod lifecycle;
mod outputs;
mod planner;
#[cfg(feature = "px4")]
mod px4;
mod services;
mod undecodable;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ros2_client::log::LogLevel;
use ros2_client::rosout;
use ros2_client::service::RmwRequestId;

use self::dds::{distro_mismatch, Dds};
use self::durable::{Durable, Restored};
use self::events::{next_event, Event};
use self::health::{Health, DIAGNOSTICS_PERIOD};
use self::outputs::{now_ns, open_recorder, Outputs, Recording};
use self::planner::{finished_plans, Mailbox};
use super::args::RosArgs;
use super::error::yaml_error;
pub use super::error::NodeError;
use super::security::Security;
use crate::interfaces::cdr;
use crate::interfaces::messages::SessionTurn;
use crate::logging::recorder::RecorderError;
use crate::params::{Params, NODE_NAME};
use crate::session::world_state::WorldState;
use crate::session::{Effect, Input, Level, Planned, Session};
pub(crate) use dds::participant;

/// The namespace the node runs in unless `-r __ns:=` says otherwise.
const DEFAULT_NAMESPACE: &str = "/uav";

/// The longest the loop sleeps without looking at the shutdown flag (set by a signal handler).
const SHUTDOWN_CHECK: Duration = Duration::from_secs(1);

/// Where the node lives on the ROS graph and how it is configured.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeSetup {
    pub namespace: String,
    pub node_name: String,
    pub params: Params,
    /// SROS2, from `ROS_SECURITY_*` and `--enclave`.
    pub security: Security,
}

impl NodeSetup {
    /// Defaults, then every `--params-file` in order, then every `-p name:=value`; security
    /// from the process's `ROS_SECURITY_*` and `--enclave`.
    pub fn from_args(args: &RosArgs) -> Result<Self, NodeError> {
        let namespace = args
            .namespace
            .clone()
            .unwrap_or_else(|| DEFAULT_NAMESPACE.to_owned());
        let node_name = args
            .node_name
            .clone()
            .unwrap_or_else(|| NODE_NAME.to_owned());
        let mut setup = Self {
            namespace,
            node_name,
            params: Params::default(),
            security: Security::from_process(args.enclave.as_deref())?,
        };
        let qualified = setup.qualified_name();
        for file in &args.params_files {
            setup.params = setup
                .params
                .overlay_yaml_file(file, &[&qualified, &setup.node_name])?;
        }
        for (key, yaml) in &args.overrides {
            let value: serde_json::Value =
                serde_norway::from_str(yaml).map_err(|e| yaml_error(key, yaml, e))?;
            setup.params = setup.params.with_value(key, value)?;
        }
        Ok(setup)
    }

    /// `<namespace>/<node>`: the node's name on the graph, the namespace of its private
    /// services, and whose world state a state file is.
    pub(crate) fn qualified_name(&self) -> String {
        format!(
            "{}/{}",
            self.namespace.trim_end_matches('/'),
            self.node_name
        )
    }
}

/// A service request to answer, and on which service.
#[derive(Debug)]
enum Request {
    Replan(RmwRequestId),
    Clear(RmwRequestId),
    ChangeState(RmwRequestId),
}

/// The node between events: the session and what carries out its effects.
struct Serving {
    dds: Dds,
    session: Session,
    /// When the session started: turns are recorded with their time since.
    started: Instant,
    /// What the first recorded turn says besides itself: the parameters the session started
    /// with and the world state it restored, as JSON (taken by that turn).
    first_turn: Option<(String, String)>,
    recording: Option<Recording>,
    health: Health,
    mailbox: Arc<Mailbox>,
    next_diagnostics: Instant,
    durable: Durable,
    #[cfg(feature = "px4")]
    px4: px4::Px4Link,
}

impl Serving {
    /// Stops after the loop ended with `outcome`: the newest state written, the recording
    /// finished, the planner and DDS spinner threads joined (how one ended badly said on
    /// stderr); the loop's error first, then the recording's.
    fn shut_down(
        mut self,
        mailbox: &Mailbox,
        planner_thread: std::thread::JoinHandle<()>,
        spinner_thread: std::thread::JoinHandle<ros2_client::CreateResult<()>>,
        outcome: Result<(), NodeError>,
    ) -> Result<(), NodeError> {
        rosout!(
            self.dds.node,
            LogLevel::Info,
            "uav_aoi_planner shutting down"
        );
        // The newest position waits for its period; a clean stop writes it now.
        if self.session.persist_pending() {
            self.write_world_state(Instant::now());
        }
        let finished = self.recording.take().map(|r| r.recorder.finish());
        mailbox.close();
        let planner_ended = planner_thread.join().err().map(panicked);
        self.dds.node.stop_spinner();
        let spinner_ended = match spinner_thread.join() {
            Ok(Ok(())) => None,
            Ok(Err(e)) => Some(format!("ended with an error: {e:?}")),
            Err(payload) => Some(panicked(payload)),
        };
        // The node is gone from the graph by now: stderr is what is left to say it on.
        for (thread, ended) in [("planner", planner_ended), ("DDS spinner", spinner_ended)] {
            if let Some(how) = ended {
                eprintln!("uav_aoi_planner: the {thread} thread {how}");
            }
        }
        outcome?;
        if let Some(finished) = finished {
            finished?;
        }
        Ok(())
    }

    /// Hands the session the world state restored at start-up (saying what it could not take),
    /// and the PX4 bridges the missions they go on from (the vehicle keeps its position).
    fn resume(&mut self, state: WorldState, now: Instant) {
        for warning in self.session.restore(state, now) {
            rosout!(self.dds.node, LogLevel::Warn, "{warning}");
        }
        #[cfg(feature = "px4")]
        for (vehicle, uav) in (self.px4.vehicles.iter_mut()).zip(self.session.world_state(now).uavs)
        {
            if let Some(vehicle) = vehicle {
                vehicle.bridge.resume(&uav.mission, now);
            }
        }
    }

    /// Publishes `/diagnostics` (and says what the PX4 discovery found wrong) once a period.
    fn publish_health_if_due(&mut self, now: Instant) {
        if now < self.next_diagnostics {
            return;
        }
        self.next_diagnostics = now + DIAGNOSTICS_PERIOD;
        #[cfg(feature = "px4")]
        for fault in self.px4.check_discovered(&self.dds.participant) {
            rosout!(self.dds.node, LogLevel::Error, "{fault}");
        }
        #[allow(unused_mut)]
        let mut array =
            self.health
                .diagnostics(&self.session, self.recording.as_ref(), &self.durable);
        #[cfg(feature = "px4")]
        array
            .status
            .extend(self.px4.diagnostics(&self.dds.private_namespace, now));
        if let Err(e) = self.dds.diagnostics.publish(array) {
            rosout!(
                self.dds.node,
                LogLevel::Warn,
                "cannot publish diagnostics: {e:?}"
            );
        }
    }

    /// Hands `first` and everything else already waiting to the session as one turn, carries
    /// out what it decides, then publishes the health if it is due.
    fn handle(
        &mut self,
        first: Event,
        plans: &smol::channel::Receiver<Planned>,
        now: Instant,
    ) -> Result<(), NodeError> {
        #[cfg(feature = "px4")]
        let mut telemetry = Vec::new();
        #[cfg(feature = "px4")]
        let first = match first {
            Event::Px4(heard) => {
                telemetry.push(heard);
                Event::Tick
            }
            other => other,
        };
        #[cfg(feature = "px4")]
        let bridged = self.bridge_turn(telemetry, now);
        let (params, params_changed) = self.dds.params.take();
        let mut inputs = Vec::new();
        if params_changed {
            inputs.push(Input::ParamsSet);
        }
        #[cfg(feature = "px4")]
        inputs.extend(bridged);
        inputs.extend(self.input(first)?);
        inputs.extend(finished_plans(plans)?.into_iter().map(Input::Planned));
        self.waiting_inputs(&mut inputs)?;
        #[cfg(feature = "px4")]
        if inputs.iter().any(|input| matches!(input, Input::Clear(_))) {
            for vehicle in self.px4.vehicles.iter_mut().flatten() {
                vehicle.bridge.clear();
            }
        }
        let letters: String = inputs.iter().map(Input::letter).collect();
        let effects = self.session.turn(inputs, &params, now);
        self.record_turn(now, letters, &effects, &params, params_changed);
        for effect in effects {
            self.carry_out(effect, now);
        }
        self.dds
            .params
            .mission_held
            .store(self.session.holds_mission(), Ordering::SeqCst);
        self.publish_health_if_due(now);
        Ok(())
    }

    /// Records the turn at `now`: its inputs' and effects' letters, and its `params` when they
    /// were `set` (and in the first turn), so that `replay` can make it again.
    fn record_turn(
        &mut self,
        now: Instant,
        inputs: String,
        effects: &[Effect<Request>],
        params: &Params,
        set: bool,
    ) {
        let Some(recording) = self.recording.as_mut() else {
            return;
        };
        let first = self.first_turn.take();
        let params = match set || first.is_some() {
            true => serde_json::to_string(params).unwrap_or_default(),
            false => String::new(),
        };
        let (session_params, restored) = first.unwrap_or_default();
        let turn = SessionTurn {
            time_ns: now.saturating_duration_since(self.started).as_nanos() as u64,
            inputs,
            effects: effects.iter().filter_map(Effect::letter).collect(),
            params,
            session_params,
            restored,
        };
        let recorded = cdr::encode(&turn)
            .map_err(RecorderError::from)
            .and_then(|cdr| {
                let topic = recording.topics.session_turns;
                recording.recorder.record(topic, now_ns(), &cdr)
            });
        recording.note(&self.dds.node, "a session turn", recorded);
    }

    fn carry_out(&mut self, effect: Effect<Request>, now: Instant) {
        match effect {
            Effect::Log(level, text) => {
                let level = match level {
                    Level::Info => LogLevel::Info,
                    Level::Warn => LogLevel::Warn,
                    Level::Error => LogLevel::Error,
                };
                rosout!(self.dds.node, level, "{text}");
            }
            Effect::Respond(request, response) => {
                let (service, sent) = match request {
                    Request::Replan(id) => ("replan", self.dds.replan.send_response(id, response)),
                    Request::Clear(id) => ("clear", self.dds.clear.send_response(id, response)),
                    Request::ChangeState(id) => {
                        let answered = self.dds.lifecycle.answer_change(id, response.success);
                        if let Err(e) = answered {
                            rosout!(
                                self.dds.node,
                                LogLevel::Warn,
                                "cannot answer a ~/change_state request: {e}"
                            );
                        }
                        return;
                    }
                };
                if let Err(e) = sent {
                    rosout!(
                        self.dds.node,
                        LogLevel::Warn,
                        "cannot answer a ~/{service} request: {e:?}"
                    );
                }
            }
            Effect::Plan(job) => self.mailbox.post(*job),
            Effect::Persist => self.write_world_state(now),
            Effect::Publish { planned, plan_seq } => self.publish(*planned, plan_seq),
            Effect::Lifecycle(event) => {
                if let Err(e) = self.dds.lifecycle.publish(&event, now_ns()) {
                    rosout!(
                        self.dds.node,
                        LogLevel::Warn,
                        "cannot publish a transition event: {e}"
                    );
                }
            }
        }
    }

    /// Publishes, records and (for a final plan, with `export_formats`) exports plan
    /// `plan_seq`.
    fn publish(&mut self, planned: Planned, plan_seq: u32) {
        let Planned {
            job,
            outcome,
            improving,
        } = planned;
        self.health
            .plan_published(outcome.status, outcome.reason.as_deref());
        let names: Vec<&str> = self.dds.uavs.iter().map(|uav| uav.name.as_str()).collect();
        let outputs = Outputs::of(&job, &outcome, plan_seq, improving, &names);
        if let Some(recording) = self.recording.as_mut() {
            let recorded = outputs.record(recording, &job, plan_seq, improving);
            recording.note(&self.dds.node, "a plan", recorded);
        }
        #[cfg(feature = "px4")]
        for (k, plan) in outputs.uav_plans() {
            if let Some(Some(vehicle)) = self.px4.vehicles.get_mut(k) {
                vehicle.bridge.plan(plan);
            }
        }
        if let Err(e) = outputs.publish(&self.dds) {
            rosout!(
                self.dds.node,
                LogLevel::Error,
                "cannot publish plan {plan_seq}: {e}"
            );
        }
        if improving.is_none() && !job.params.node.export_formats.is_empty() {
            // Beside the recording: the mission files of the plan that recording holds.
            let folder = match &self.recording {
                Some(recording) => recording.recorder.folder().join("missions"),
                None => std::path::Path::new(&job.params.node.log_dir).join("missions"),
            };
            if let Err(e) = outputs::export_missions(&job, &outcome, &folder) {
                rosout!(
                    self.dds.node,
                    LogLevel::Warn,
                    "cannot write the mission files of plan {plan_seq}: {e}"
                );
            }
        }
    }

    /// Writes the session's world state with who the node is, the wall-clock time and the
    /// parameters set at run time; a failed write is tried again at the next turn.
    fn write_world_state(&mut self, now: Instant) {
        let state = WorldState {
            node: self.dds.private_namespace.clone(),
            written_unix_ns: now_ns(),
            runtime_params: (self.dds.params.set_at_run_time.lock())
                .expect("params lock")
                .clone(),
            ..self.session.world_state(now)
        };
        if !self.durable.write(&self.dds.node, &state) {
            self.session.persist_failed();
        }
    }

    /// When the loop must wake up at the latest, as of `now`.
    fn deadline(&self, now: Instant) -> Instant {
        let check = now + SHUTDOWN_CHECK;
        let params = self.dds.params.current.lock().expect("params lock");
        #[cfg(feature = "px4")]
        let bridge_tick = self.px4.next_tick(now);
        #[cfg(not(feature = "px4"))]
        let bridge_tick = None;
        (self.session.next_turn(&params, now).into_iter())
            .chain(bridge_tick)
            .chain([self.next_diagnostics, check])
            .min()
            .unwrap_or(check)
    }
}

/// How a thread that panicked ended, from its panic's payload.
fn panicked(payload: Box<dyn std::any::Any + Send>) -> String {
    format!("panicked: {}", crate::plan::panic_message(payload.as_ref()))
}

/// Runs the node until `shutdown` is set (by SIGINT or SIGTERM in the binary).
pub fn run(mut setup: NodeSetup, shutdown: Arc<AtomicBool>) -> Result<(), NodeError> {
    let state_path = durable::state_path(&setup);
    let restored = durable::restore(&mut setup, &state_path, now_ns());
    let set_at_run_time = restored
        .state
        .as_ref()
        .map(|state| state.runtime_params.clone())
        .unwrap_or_default();
    let mut dds = Dds::open(&setup, set_at_run_time)?;
    let spinner = dds.node.spinner().map_err(super::error::dds_error)?;
    let spinner_thread = std::thread::Builder::new()
        .name("dds-spinner".into())
        .spawn(move || smol::block_on(spinner.spin()))
        .map_err(|e| NodeError::PlannerStopped(format!("cannot start the DDS spinner: {e}")))?;
    let mailbox = Arc::new(Mailbox::default());
    let (planner_thread, plans) = planner::spawn(Arc::clone(&mailbox))?;

    rosout!(
        dds.node,
        LogLevel::Info,
        "uav_aoi_planner ready in {}",
        dds.private_namespace
    );
    if let Some(warning) = distro_mismatch(setup.params.node.ros_distro) {
        rosout!(dds.node, LogLevel::Warn, "{warning}");
    }
    let namespace = setup.namespace.trim_end_matches('/');
    let recording = match setup.params.node.log_enabled {
        true => Some(open_recorder(&setup, namespace)?),
        false => None,
    };
    let started = Instant::now();
    let restored_json = match &restored.state {
        Some(state) => serde_json::to_string(state).unwrap_or_default(),
        None => String::new(),
    };
    let session_params = serde_json::to_string(&setup.params).unwrap_or_default();
    let mut serving = Serving {
        session: Session::new(&setup.params, started),
        started,
        first_turn: Some((session_params, restored_json)),
        recording,
        health: Health::new(setup.qualified_name(), restored.summary.clone()),
        mailbox: Arc::clone(&mailbox),
        next_diagnostics: started,
        durable: Durable::new(state_path, setup.params.node.state_enabled),
        #[cfg(feature = "px4")]
        px4: px4::Px4Link::new(&setup.params, &dds.uavs, started),
        dds,
    };
    restored.log(&serving.dds.node);
    let Restored { state, .. } = restored;
    if let Some(state) = state {
        serving.resume(state, started);
    }
    let mut now = started;
    let outcome = loop {
        if shutdown.load(Ordering::SeqCst) {
            break Ok(());
        }
        let deadline = serving.deadline(now);
        let event = smol::block_on(next_event(&serving.dds, &plans, deadline));
        // The one place the loop reads the clock: the session and everything the turn does
        // go by this time.
        now = Instant::now();
        if let Err(e) = serving.handle(event, &plans, now) {
            rosout!(serving.dds.node, LogLevel::Fatal, "{e}");
            break Err(e);
        }
    };
    serving.shut_down(&mailbox, planner_thread, spinner_thread, outcome)
}
