//! The mission session: every decision the node makes, with no DDS, no threads and no clock
//! inside. The node turns what it hears into [`Input`]s and hands them over a turn at a time
//! with the time of the turn ([`Session::turn`]); it carries out the [`Effect`]s that come back,
//! in order. The session owns the cluster set, every UAV's mission, the replan rules (debounce,
//! `replan_period_s`, lost UAVs, batteries), `plan_seq` and when the world state is written;
//! so those rules are tested here with a made-up clock, and the same inputs at the same times
//! make the same decisions. It is a managed node's session (`lifecycle`): only an `active`
//! one takes reports and plans.

mod io;
pub mod lifecycle;
mod persist;
mod transitions;
mod uav;
pub mod world_state;

#[cfg(test)]
mod tests;

pub use io::{Counts, Effect, Input, Level, Planned};

use std::time::{Duration, Instant};

use self::lifecycle::LifecycleState;
use self::persist::PersistSchedule;
use self::uav::UavMission;
use self::world_state::{UavSnapshot, WorldState};
use crate::instance::{Instance, PlanarPoint};
use crate::interfaces::cluster_set::ClusterSet;
use crate::interfaces::messages::{BatteryState, ClusterReport, TriggerResponse, UavState};
use crate::interfaces::mission::{Battery, StateChange};
use crate::interfaces::plan_input::{LostUav, PlanInput};
use crate::params::Params;
use crate::plan::PlanStatus;

/// One mission: the node's clusters and UAVs, and when to plan and persist them.
pub struct Session {
    clusters: ClusterSet,
    /// One per UAV the node plans for, in its order.
    uavs: Vec<UavMission>,
    /// Whether the UAVs are a fleet (`fleet` is set): its plans are published as a fleet's.
    fleet: bool,
    /// When the debounced replan is due, if one is.
    replan_due: Option<Instant>,
    /// When the last job was posted (for `replan_period_s`).
    last_post: Instant,
    plan_seq: u32,
    persist: PersistSchedule,
    counts: Counts,
    lifecycle: LifecycleState,
}

impl Session {
    /// A session for `params` (read once: the frame, the map, the fleet, `state_enabled`,
    /// `autostart`): with `autostart`, active and planning at once, so that late joiners learn
    /// the (empty) state; without, unconfigured until `~/change_state` says otherwise.
    pub fn new(params: &Params, now: Instant) -> Self {
        let names = match params.node.fleet.is_empty() {
            true => vec![String::new()],
            false => params.node.fleet.clone(),
        };
        Self {
            clusters: ClusterSet::new(
                &params.node.frame_id,
                params.node.max_clusters as usize,
                params.model.map_extent_m,
            ),
            uavs: (names.into_iter())
                .map(|name| UavMission::new(name, params))
                .collect(),
            fleet: !params.node.fleet.is_empty(),
            replan_due: params.node.autostart.then_some(now),
            last_post: now,
            plan_seq: 0,
            persist: PersistSchedule::new(params.node.state_enabled),
            counts: Counts::default(),
            lifecycle: match params.node.autostart {
                true => LifecycleState::Active,
                false => LifecycleState::Unconfigured,
            },
        }
    }

    /// Takes `inputs` (everything that arrived since the last turn) at `now` with `params`,
    /// then plans if a replan is due and persists if a write is due; what the node must do, in
    /// order. A turn that takes a burst costs one job and one write, not one per message.
    pub fn turn<R>(
        &mut self,
        inputs: impl IntoIterator<Item = Input<R>>,
        params: &Params,
        now: Instant,
    ) -> Vec<Effect<R>> {
        let mut effects = Vec::new();
        let mut changed = false;
        let mut replan_now = false;
        for input in inputs {
            let active = self.lifecycle == LifecycleState::Active;
            match input {
                Input::Report(_) | Input::State { .. } | Input::Battery { .. } if !active => {
                    self.ignored_while_not_active(&mut effects);
                }
                Input::Replan(request) if !active => {
                    let message = format!(
                        "not planning: the node is {} (activate it with ~/change_state)",
                        self.lifecycle.named().label
                    );
                    effects.push(respond_with(request, false, message));
                }
                Input::Clear(request) if self.lifecycle == LifecycleState::Finalized => {
                    effects.push(respond_with(request, false, "the node is finalized".into()));
                }
                // A plan of a job posted before the node left `active` is not published.
                Input::Planned(_) if !active => {}
                Input::ChangeState(request, requested) => {
                    changed |= self.change_state(request, requested, params, now, &mut effects);
                }
                Input::Report(report) => changed |= self.report(&report, params, &mut effects),
                Input::State { uav, state } => {
                    changed |= self.uav_state(uav, &state, params, now, &mut effects);
                }
                Input::Battery { uav, battery } => {
                    changed |= self.battery(uav, &battery, params, &mut effects);
                }
                Input::Replan(request) => {
                    replan_now = true;
                    let message = format!("replanning {} clusters", self.clusters.len());
                    effects.push(respond(request, message));
                }
                Input::Clear(request) => changed |= self.clear(request, params, &mut effects),
                Input::ParamsSet => {
                    self.persist.urgent = true;
                    changed = true;
                }
                Input::Planned(planned) => self.planned(planned, now, &mut effects),
            }
        }
        if self.lifecycle != LifecycleState::Active {
            return self.persisted_if_due(effects, params, now);
        }
        changed |= self.find_lost(params, now, &mut effects);
        if changed && self.replan_due.is_none() {
            self.replan_due = Some(now + Duration::from_millis(params.node.replan_debounce_ms));
        }
        if replan_now || self.replan_due.is_some_and(|due| now >= due) {
            self.replan_due = None;
            effects.push(Effect::Plan(Box::new(self.job(params, now))));
        }
        self.persisted_if_due(effects, params, now)
    }

    /// `effects`, then a write of the world state if one is due.
    fn persisted_if_due<R>(
        &mut self,
        mut effects: Vec<Effect<R>>,
        params: &Params,
        now: Instant,
    ) -> Vec<Effect<R>> {
        if self.persist.due(now, params) {
            self.persist.written(now);
            effects.push(Effect::Persist);
        }
        effects
    }

    /// Counts an input that the node, not active, does not take, and says the first.
    fn ignored_while_not_active<R>(&mut self, effects: &mut Vec<Effect<R>>) {
        if self.counts.ignored_inactive == 0 {
            effects.push(Effect::Log(
                Level::Warn,
                format!(
                    "the node is {}: reports and UAV states are not taken until it is \
                     activated (further ones are counted on /diagnostics)",
                    self.lifecycle.named().label
                ),
            ));
        }
        self.counts.ignored_inactive += 1;
    }

    /// When the node must call `turn` again at the latest, inputs or not: a debounced replan,
    /// a fleet UAV's state timeout, a moved state to write.
    pub(crate) fn next_turn(&self, params: &Params, now: Instant) -> Option<Instant> {
        if self.lifecycle != LifecycleState::Active {
            return self.persist.moved_due(now, params);
        }
        let timeout = state_timeout(params);
        // A loss already due was decided by the last turn (every UAV silent: none is lost).
        let losses = (self.uavs.iter())
            .filter(|uav| !uav.lost)
            .filter_map(|uav| uav.lost_at(timeout))
            .filter(|&at| at > now);
        (self.replan_due.into_iter())
            .chain(losses)
            .chain(self.persist.moved_due(now, params))
            .min()
    }

    /// The write the node asked for (`Effect::Persist`) failed: try again at the next turn.
    pub(crate) fn persist_failed(&mut self) {
        self.persist.urgent = true;
    }

    /// Whether something accepted is not written yet (a clean stop writes it).
    pub(crate) fn persist_pending(&self) -> bool {
        self.persist.enabled && (self.persist.urgent || self.persist.moved)
    }

    /// Whether a mission is under way: clusters reported or a UAV state taken (the datum may
    /// change only when none is).
    pub(crate) fn holds_mission(&self) -> bool {
        !self.clusters.is_empty() || self.uavs.iter().any(|uav| uav.mission.accepted() > 0)
    }

    /// The primary state the session is in.
    pub(crate) fn lifecycle_state(&self) -> LifecycleState {
        self.lifecycle
    }

    /// The number of the last plan published.
    pub fn plan_seq(&self) -> u32 {
        self.plan_seq
    }

    pub fn cluster_count(&self) -> usize {
        self.clusters.len()
    }

    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// Everything a restart needs, as of `now`; the node fills in who it is, the wall-clock
    /// time and the parameters set at run time.
    pub fn world_state(&self, now: Instant) -> WorldState {
        let uavs = (self.uavs.iter())
            .map(|uav| UavSnapshot {
                name: uav.name.clone(),
                mission: uav.mission.snapshot(),
                silent_for_s: (uav.last_state)
                    .map(|at| now.saturating_duration_since(at).as_secs_f64()),
                lost: uav.lost,
            })
            .collect();
        WorldState {
            node: String::new(),
            written_unix_ns: 0,
            plan_seq: self.plan_seq,
            clusters: self.clusters.clusters().copied().collect(),
            uavs,
            runtime_params: Default::default(),
        }
    }

    /// Takes back a restored world state at `now`; what no longer fits (a cluster outside a
    /// smaller map, a UAV no longer in the fleet) is left out and said.
    pub fn restore(&mut self, state: WorldState, now: Instant) -> Vec<String> {
        let mut warnings: Vec<String> = (self.clusters.restore(&state.clusters).into_iter())
            .map(|e| format!("restored cluster left out: {e}"))
            .collect();
        for snapshot in state.uavs {
            let Some(uav) = self.uavs.iter_mut().find(|u| u.name == snapshot.name) else {
                warnings.push(format!(
                    "restored state of UAV {:?} left out: not in fleet",
                    snapshot.name
                ));
                continue;
            };
            if let Err(e) = uav.mission.restore(snapshot.mission) {
                warnings.push(format!("restored {e} left out"));
                continue;
            }
            uav.last_state = match snapshot.silent_for_s {
                // The node's downtime is not counted: it heard nothing, which says nothing.
                Some(silent_s) => Duration::try_from_secs_f64(silent_s)
                    .ok()
                    .and_then(|silent| now.checked_sub(silent))
                    .or(Some(now)),
                None => None,
            };
            uav.lost = snapshot.lost;
        }
        self.plan_seq = state.plan_seq;
        warnings
    }

    /// Applies a report; whether it changed the clusters.
    fn report<R>(
        &mut self,
        report: &ClusterReport,
        params: &Params,
        effects: &mut Vec<Effect<R>>,
    ) -> bool {
        let datum = params.datum().ok().flatten();
        match self.clusters.apply_located(report, datum.as_ref()) {
            Ok(changed) => {
                self.counts.reports_accepted += 1;
                self.persist.urgent |= changed;
                changed
            }
            Err(e) => {
                self.counts.reports_dropped += 1;
                effects.push(Effect::Log(
                    Level::Warn,
                    format!("dropped cluster report: {e}"),
                ));
                false
            }
        }
    }

    /// Applies a state of UAV `k`; whether it calls for a replan: a change of the collected
    /// clusters, a lost UAV back, or a state that only moved on once `replan_period_s` has
    /// passed.
    fn uav_state<R>(
        &mut self,
        k: usize,
        state: &UavState,
        params: &Params,
        now: Instant,
        effects: &mut Vec<Effect<R>>,
    ) -> bool {
        let datum = params.datum().ok().flatten();
        let Some(uav) = self.uavs.get_mut(k) else {
            return false;
        };
        let change = match uav.mission.apply_located(state, datum.as_ref()) {
            Ok(change) => change,
            Err(e) => {
                self.counts.states_dropped += 1;
                let whose = uav.whose();
                effects.push(Effect::Log(
                    Level::Warn,
                    format!("ignored UAV state{whose}: {e}"),
                ));
                return false;
            }
        };
        self.counts.states_accepted += 1;
        uav.last_state = Some(now);
        let back = std::mem::take(&mut uav.lost);
        if back {
            effects.push(Effect::Log(
                Level::Info,
                format!("{} reports again: replanning with it", uav.name),
            ));
        }
        let restart_needs_it = change == StateChange::Collected || back;
        self.persist.urgent |= restart_needs_it;
        self.persist.moved |= !restart_needs_it;
        let period_passed = params.node.replan_period_s > 0.0
            && now.saturating_duration_since(self.last_post).as_secs_f64()
                >= params.node.replan_period_s;
        restart_needs_it || period_passed || uav.energy_replan_due(params)
    }

    /// Applies a battery report of UAV `k`; whether it calls for a replan
    /// (`UavMission::energy_replan_due`).
    fn battery<R>(
        &mut self,
        k: usize,
        message: &BatteryState,
        params: &Params,
        effects: &mut Vec<Effect<R>>,
    ) -> bool {
        let Some(uav) = self.uavs.get_mut(k) else {
            return false;
        };
        match uav
            .mission
            .apply_battery(message, &Battery::from_params(params))
        {
            Ok(_) => {
                self.counts.batteries_accepted += 1;
                self.persist.moved = true;
                uav.energy_replan_due(params)
            }
            Err(e) => {
                self.counts.batteries_dropped += 1;
                let whose = uav.whose();
                effects.push(Effect::Log(
                    Level::Warn,
                    format!("ignored battery state{whose}: {e}"),
                ));
                false
            }
        }
    }

    /// Marks the fleet UAVs whose state timed out at `now` as lost (unless that would leave no
    /// UAV at all: then the clusters stay where they are); whether that changed the fleet.
    fn find_lost<R>(
        &mut self,
        params: &Params,
        now: Instant,
        effects: &mut Vec<Effect<R>>,
    ) -> bool {
        let timeout = state_timeout(params);
        let timed_out: Vec<bool> = (self.uavs.iter())
            .map(|uav| uav.lost_at(timeout).is_some_and(|at| at <= now))
            .collect();
        let all = timed_out.iter().all(|&t| t);
        let mut changed = false;
        for (uav, timed_out) in self.uavs.iter_mut().zip(timed_out) {
            let lost = timed_out && !all;
            if lost && !uav.lost {
                effects.push(Effect::Log(
                    Level::Warn,
                    format!(
                        "no uav_state from {} for {} s: its clusters go to the other UAVs",
                        uav.name, params.node.fleet_state_timeout_s
                    ),
                ));
            }
            changed |= lost != uav.lost;
            uav.lost = lost;
        }
        self.persist.urgent |= changed;
        changed
    }

    /// Forgets the mission: every cluster and every UAV's state (a new mission starts; a UAV's
    /// next state is taken as its first), in the world state too. The parameters and
    /// `plan_seq` stay.
    fn clear<R>(&mut self, request: R, params: &Params, effects: &mut Vec<Effect<R>>) -> bool {
        let had = self.clusters.len();
        let changed = self.forget_mission(params);
        effects.push(respond(request, format!("cleared {had} clusters")));
        changed
    }

    /// Numbers a finished plan; the world state is written before it is published, so a
    /// restarted node never numbers a plan twice.
    fn planned<R>(&mut self, planned: Planned, now: Instant, effects: &mut Vec<Effect<R>>) {
        self.plan_seq = self.plan_seq.wrapping_add(1);
        let plan_seq = self.plan_seq;
        if self.persist.enabled {
            self.persist.written(now);
            effects.push(Effect::Persist);
        }
        if planned.outcome.status == PlanStatus::Failed {
            let reason = planned.outcome.reason.as_deref().unwrap_or_default();
            effects.push(Effect::Log(
                Level::Error,
                format!("plan {plan_seq} failed: {reason}"),
            ));
        }
        effects.push(Effect::Publish {
            planned: Box::new(planned),
            plan_seq,
        });
    }

    /// The clusters still to visit and the newest UAV states, to plan with `params`.
    fn job(&mut self, params: &Params, now: Instant) -> PlanInput {
        let start = PlanarPoint {
            x: params.node.start_x_m,
            y: params.node.start_y_m,
        };
        let battery = Battery::from_params(params);
        for uav in &mut self.uavs {
            uav.planned_with_energy_j = uav.mission.energy_remaining_j();
        }
        self.last_post = now;
        if self.fleet {
            return self.fleet_job(params, start, &battery);
        }
        let (instance, uav_state) =
            (self.uavs[0].mission).instance(&self.clusters, start, &battery);
        PlanInput {
            instance: Instance {
                datum: params.datum().ok().flatten(),
                ..instance
            },
            params: params.clone(),
            uav_states: vec![uav_state],
            lost: Vec::new(),
        }
    }

    /// The fleet's job: the clusters no UAV has collected, for every UAV not lost.
    fn fleet_job(&self, params: &Params, start: PlanarPoint, battery: &Battery) -> PlanInput {
        let mut instance = self.clusters.instance(start);
        instance.datum = params.datum().ok().flatten();
        let collected: std::collections::BTreeSet<u32> = (self.uavs.iter())
            .flat_map(|uav| uav.mission.collected())
            .collect();
        instance.clusters.retain(|c| !collected.contains(&c.id));
        let mut planned = Vec::new();
        let mut uav_states = Vec::new();
        let mut lost = Vec::new();
        for (k, uav) in self.uavs.iter().enumerate() {
            let (mut fleet_uav, state) = uav.mission.fleet_uav(&uav.name, battery);
            fleet_uav.base = params.fleet_base(k).map(|(x, y)| PlanarPoint { x, y });
            match uav.lost {
                true => lost.push(LostUav {
                    uav: fleet_uav,
                    state,
                }),
                false => {
                    planned.push(fleet_uav);
                    uav_states.push(state);
                }
            }
        }
        PlanInput {
            instance: Instance {
                uavs: Some(planned),
                ..instance
            },
            params: params.clone(),
            uav_states,
            lost,
        }
    }
}

/// How long a fleet UAV may go without a state before it is lost (`None`: never, or not a
/// fleet).
fn state_timeout(params: &Params) -> Option<Duration> {
    let timeout = Duration::try_from_secs_f64(params.node.fleet_state_timeout_s).ok()?;
    (!params.node.fleet.is_empty() && !timeout.is_zero()).then_some(timeout)
}

fn respond<R>(request: R, message: String) -> Effect<R> {
    respond_with(request, true, message)
}

fn respond_with<R>(request: R, success: bool, message: String) -> Effect<R> {
    Effect::Respond(request, TriggerResponse { success, message })
}
