//! What the loop hears, turned into the session's inputs: each sample recorded as it is taken,
//! the service calls waiting, the samples that did not decode counted.

use ros2_client::log::LogLevel;
use ros2_client::rosout;

use super::events::{self, drain, Event};
use super::lifecycle::LifecycleCall;
use super::outputs::{now_ns, RecordedTopics};
use super::planner::planner_gone;
use super::{NodeError, Request, Serving};
use crate::interfaces::cdr;
use crate::logging::recorder::RecorderError;
use crate::session::Input;

impl Serving {
    /// Records `message`, an input, on the recorded topic `topic` picks (`what` names it if
    /// that fails).
    pub(super) fn record_input<M: serde::Serialize>(
        &mut self,
        topic: impl Fn(&RecordedTopics) -> usize,
        what: &str,
        message: &M,
    ) {
        if let Some(recording) = self.recording.as_mut() {
            let channel = topic(&recording.topics);
            let recorded = cdr::encode(message)
                .map_err(RecorderError::from)
                .and_then(|cdr| recording.recorder.record(channel, now_ns(), &cdr));
            recording.note(&self.dds.node, what, recorded);
        }
    }

    /// Records what `event` brought and turns it into the session's input (a tick brings
    /// none).
    pub(super) fn input(&mut self, event: Event) -> Result<Option<Input<Request>>, NodeError> {
        Ok(Some(match event {
            Event::Report(report) => {
                self.record_input(|t| t.reports, "a report", &report);
                Input::Report(report)
            }
            Event::State(uav, state) => {
                self.record_input(|t| t.uavs[uav].state, "a UAV state", &state);
                Input::State { uav, state }
            }
            Event::Battery(uav, battery) => {
                self.record_input(|t| t.uavs[uav].battery, "a battery state", &battery);
                Input::Battery { uav, battery }
            }
            Event::Undecodable(skipped) => {
                self.skipped(skipped);
                return Ok(None);
            }
            Event::Replan(id) => Input::Replan(Request::Replan(id)),
            Event::Clear(id) => Input::Clear(Request::Clear(id)),
            Event::Lifecycle(call) => return Ok(self.lifecycle_call(call)),
            Event::Planned(planned) => Input::Planned(*planned),
            // Taken by the bridge in `handle` before the session's turn.
            #[cfg(feature = "px4")]
            Event::Px4(_) => return Ok(None),
            Event::PlannerGone => return Err(planner_gone()),
            Event::Tick => return Ok(None),
        }))
    }

    /// A `~/change_state` request as the session's input; a query answered at once.
    pub(super) fn lifecycle_call(&self, call: LifecycleCall) -> Option<Input<Request>> {
        match call {
            LifecycleCall::ChangeState(id, requested) => {
                Some(Input::ChangeState(Request::ChangeState(id), requested))
            }
            LifecycleCall::Query(query, id) => {
                let state = self.session.lifecycle_state();
                if let Err(e) = self.dds.lifecycle.answer(query, id, state) {
                    rosout!(
                        self.dds.node,
                        LogLevel::Warn,
                        "cannot answer a lifecycle {query:?} request: {e}"
                    );
                }
                None
            }
        }
    }

    /// Counts a sample that failed to decode on `/diagnostics`, and says the first of each
    /// topic.
    pub(super) fn skipped(&mut self, skipped: events::Undecodable) {
        if self.health.undecodable(&skipped.topic, &skipped.type_name) {
            rosout!(
                self.dds.node,
                LogLevel::Warn,
                "a sample on {} could not be decoded as {} and was skipped: {}; further ones \
                 are counted on /diagnostics (undecodable_samples)",
                skipped.topic,
                skipped.type_name,
                skipped.reason
            );
        }
    }

    /// Everything waiting besides the event that woke the loop, as the session's inputs, in
    /// order: reports, each UAV's states and batteries (with the samples that did not decode),
    /// `~/replan`, `~/clear`, the lifecycle services.
    pub(super) fn waiting_inputs(
        &mut self,
        inputs: &mut Vec<Input<Request>>,
    ) -> Result<(), NodeError> {
        let mut skipped = Vec::new();
        let mut waiting: Vec<Event> = drain(&self.dds.reports, |u| skipped.push(u))
            .into_iter()
            .map(Event::Report)
            .collect();
        for (k, uav) in self.dds.uavs.iter().enumerate() {
            let states = drain(&uav.states, |u| skipped.push(u));
            waiting.extend(states.into_iter().map(|state| Event::State(k, state)));
            let batteries = drain(&uav.batteries, |u| skipped.push(u));
            waiting.extend(
                batteries
                    .into_iter()
                    .map(|battery| Event::Battery(k, battery)),
            );
        }
        waiting.extend(skipped.into_iter().map(Event::Undecodable));
        for event in waiting {
            inputs.extend(self.input(event)?);
        }
        let mut unreadable = Vec::new();
        let replans = self.dds.replan.waiting(|u| unreadable.push(u));
        inputs.extend(
            replans
                .into_iter()
                .map(|(id, _)| Input::Replan(Request::Replan(id))),
        );
        let clears = self.dds.clear.waiting(|u| unreadable.push(u));
        inputs.extend(
            clears
                .into_iter()
                .map(|(id, _)| Input::Clear(Request::Clear(id))),
        );
        for call in self.dds.lifecycle.waiting_calls(|u| unreadable.push(u)) {
            inputs.extend(self.lifecycle_call(call));
        }
        for request in unreadable {
            self.skipped(request);
        }
        Ok(())
    }
}
