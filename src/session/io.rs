//! What the session hears ([`Input`]), what it asks the node to do ([`Effect`]), and what it
//! counts: the vocabulary between the session and the node that drives it.

use std::sync::Arc;

use super::lifecycle::{LifecycleEvent, Transition};
use crate::interfaces::messages::{BatteryState, ClusterReport, TriggerResponse, UavState};
use crate::interfaces::plan_input::PlanInput;
use crate::plan::FleetPlan;

/// A plan the planner finished for a job the session asked for.
#[derive(Debug)]
pub struct Planned {
    pub job: Arc<PlanInput>,
    pub outcome: FleetPlan,
    /// `Some(i)`: the job's improving plan number `i` (0: the first, before the search);
    /// `None`: its final plan.
    pub improving: Option<u32>,
}

/// What the session hears. `R` names a service request, for its response.
#[derive(Debug)]
#[non_exhaustive]
pub enum Input<R> {
    Report(ClusterReport),
    /// A state of the session's UAV number `uav`.
    State {
        uav: usize,
        state: UavState,
    },
    /// A battery report of the session's UAV number `uav`.
    Battery {
        uav: usize,
        battery: BatteryState,
    },
    /// `~/replan`: plan now.
    Replan(R),
    /// `~/clear`: forget the mission.
    Clear(R),
    /// Parameters were set at run time: the next plan uses them, the world state keeps them.
    ParamsSet,
    Planned(Planned),
    /// `~/change_state`, asking for this transition (`None`: one that names none).
    ChangeState(R, Option<Transition>),
}

impl<R> Input<R> {
    /// Its letter in a recorded turn (`SessionTurn::inputs`).
    pub fn letter(&self) -> char {
        match self {
            Input::Report(_) | Input::State { .. } | Input::Battery { .. } => 'm',
            Input::ParamsSet => 's',
            Input::Replan(_) => 'r',
            Input::Clear(_) => 'c',
            Input::Planned(_) => 'p',
            Input::ChangeState(_, requested) => Transition::letter(*requested),
        }
    }
}

/// How much a log line matters (ROS's levels that the session uses).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Level {
    Info,
    Warn,
    Error,
}

/// What the session asks the node to do, in order.
#[derive(Debug)]
#[non_exhaustive]
pub enum Effect<R> {
    Log(Level, String),
    /// Answer the service request `R`.
    Respond(R, TriggerResponse),
    /// Plan this job (it replaces any job the planner has not started).
    Plan(Box<PlanInput>),
    /// Write the world state (`Session::world_state`) before carrying out what follows.
    Persist,
    /// Publish (and record) `planned` as plan number `plan_seq`.
    Publish {
        planned: Box<Planned>,
        plan_seq: u32,
    },
    /// Publish a step of a lifecycle transition on `~/transition_event`.
    Lifecycle(LifecycleEvent),
}

impl<R> Effect<R> {
    /// Its letter in a recorded turn (`SessionTurn::effects`); a log line has none.
    pub fn letter(&self) -> Option<char> {
        match self {
            Effect::Log(..) => None,
            Effect::Respond(..) => Some('a'),
            Effect::Plan(_) => Some('j'),
            Effect::Persist => Some('w'),
            Effect::Publish { .. } => Some('p'),
            Effect::Lifecycle(_) => Some('l'),
        }
    }
}

/// How many messages the session took and refused, for `/diagnostics`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub reports_accepted: u64,
    pub reports_dropped: u64,
    pub states_accepted: u64,
    pub states_dropped: u64,
    pub batteries_accepted: u64,
    pub batteries_dropped: u64,
    /// Reports, UAV states and battery states that arrived while the node was not active.
    pub ignored_inactive: u64,
}
