//! The managed node on DDS: the lifecycle services (`~/change_state`, `~/get_state`,
//! `~/get_available_states`, `~/get_available_transitions`, `~/get_transition_graph`) and
//! `~/transition_event`. A `~/change_state` request becomes the session's input (the session
//! decides); the queries are answered at once from the session's state, which they do not
//! change.

use ros2_client::service::RmwRequestId;
use ros2_client::{Node, ServiceMapping};

use super::services::{Service, ServiceSite};
use super::undecodable::Undecodable;
use super::NodeError;
use crate::interfaces::messages::lifecycle::{
    ChangeStateRequest, ChangeStateResponse, EmptyRequest, GetAvailableStatesResponse,
    GetAvailableTransitionsResponse, GetStateResponse, State, Transition as TransitionMessage,
    TransitionDescription, TransitionEvent,
};
use crate::ros::error::dds_error;
use crate::ros::topics::{self, DdsTopic};
use crate::session::lifecycle::{LifecycleEvent, LifecycleState, Named, Transition};

/// The package of the lifecycle services' types.
const LIFECYCLE: &str = "lifecycle_msgs";

/// A call on one of the lifecycle services.
#[derive(Debug)]
pub(super) enum LifecycleCall {
    /// `~/change_state`, asking for this transition (`None`: one that names none).
    ChangeState(RmwRequestId, Option<Transition>),
    Query(Query, RmwRequestId),
}

/// A lifecycle service that only reads the state.
#[derive(Debug, Clone, Copy)]
pub(super) enum Query {
    State,
    AvailableStates,
    /// The transitions of the current state.
    AvailableTransitions,
    /// Every transition of every state.
    TransitionGraph,
}

/// The lifecycle services and `~/transition_event` of the node.
pub(super) struct LifecycleServer {
    change_state: Service<ChangeStateRequest, ChangeStateResponse>,
    get_state: Service<EmptyRequest, GetStateResponse>,
    get_available_states: Service<EmptyRequest, GetAvailableStatesResponse>,
    get_available_transitions: Service<EmptyRequest, GetAvailableTransitionsResponse>,
    get_transition_graph: Service<EmptyRequest, GetAvailableTransitionsResponse>,
    transition_event: ros2_client::Publisher<TransitionEvent>,
}

impl LifecycleServer {
    /// The services in `namespace` (the node's private one), in the peers' `mapping`.
    pub(super) fn open(
        node: &mut Node,
        mapping: ServiceMapping,
        namespace: &str,
    ) -> Result<Self, NodeError> {
        let topic = topics::TRANSITION_EVENT.create(node, namespace)?;
        let site = ServiceSite { mapping, namespace };
        let transitions = (LIFECYCLE, "GetAvailableTransitions");
        Ok(Self {
            change_state: site.serve(node, "change_state", (LIFECYCLE, "ChangeState"))?,
            get_state: site.serve(node, "get_state", (LIFECYCLE, "GetState"))?,
            get_available_states: site.serve(
                node,
                "get_available_states",
                (LIFECYCLE, "GetAvailableStates"),
            )?,
            get_available_transitions: site.serve(
                node,
                "get_available_transitions",
                transitions,
            )?,
            get_transition_graph: site.serve(node, "get_transition_graph", transitions)?,
            transition_event: node.create_publisher(&topic, None).map_err(dds_error)?,
        })
    }

    /// The next call on any of the services; `Err` for a request that could not be decoded.
    pub(super) async fn next_call(&self) -> Result<LifecycleCall, Undecodable> {
        use smol::future::race;
        let change = async {
            let (id, request) = self.change_state.next_request().await?;
            Ok(change_call(id, &request))
        };
        race(
            change,
            race(
                next_query(&self.get_state, Query::State),
                race(
                    race(
                        next_query(&self.get_available_states, Query::AvailableStates),
                        next_query(&self.get_available_transitions, Query::AvailableTransitions),
                    ),
                    next_query(&self.get_transition_graph, Query::TransitionGraph),
                ),
            ),
        )
        .await
    }

    /// Every call already waiting; a request that could not be decoded goes to `skipped`.
    pub(super) fn waiting_calls(&self, mut skipped: impl FnMut(Undecodable)) -> Vec<LifecycleCall> {
        let change = self.change_state.waiting(&mut skipped);
        let mut calls: Vec<LifecycleCall> = (change.iter())
            .map(|(id, request)| change_call(*id, request))
            .collect();
        let mut queries = |service: &dyn WaitingQueries, query| {
            calls.extend(service.waiting_queries(query, &mut skipped));
        };
        queries(&self.get_state, Query::State);
        queries(&self.get_available_states, Query::AvailableStates);
        queries(&self.get_available_transitions, Query::AvailableTransitions);
        queries(&self.get_transition_graph, Query::TransitionGraph);
        calls
    }

    /// Answers `query` in `state`.
    pub(super) fn answer(
        &self,
        query: Query,
        id: RmwRequestId,
        state: LifecycleState,
    ) -> Result<(), String> {
        let sent = match query {
            Query::State => self.get_state.send_response(
                id,
                GetStateResponse {
                    current_state: state_message(state.named()),
                },
            ),
            Query::AvailableStates => self.get_available_states.send_response(
                id,
                GetAvailableStatesResponse {
                    available_states: (LifecycleState::ALL.iter())
                        .map(|s| state_message(s.named()))
                        .collect(),
                },
            ),
            Query::AvailableTransitions => self
                .get_available_transitions
                .send_response(id, transitions_of(&[state])),
            Query::TransitionGraph => self
                .get_transition_graph
                .send_response(id, transitions_of(&LifecycleState::ALL)),
        };
        sent.map_err(|e| format!("{e:?}"))
    }

    /// Answers a `~/change_state` request.
    pub(super) fn answer_change(&self, id: RmwRequestId, success: bool) -> Result<(), String> {
        (self.change_state)
            .send_response(id, ChangeStateResponse { success })
            .map_err(|e| format!("{e:?}"))
    }

    /// Publishes `event` on `~/transition_event`, stamped `timestamp_ns` (since the epoch).
    pub(super) fn publish(&self, event: &LifecycleEvent, timestamp_ns: u64) -> Result<(), String> {
        (self.transition_event)
            .publish(TransitionEvent {
                timestamp: timestamp_ns,
                transition: transition_message(event.transition),
                start_state: state_message(event.start),
                goal_state: state_message(event.goal),
            })
            .map_err(|e| format!("{e:?}"))
    }
}

/// A query service's requests waiting, whatever its response type.
trait WaitingQueries {
    /// Every request waiting, as calls of `query`; one that could not be decoded goes to
    /// `skipped`.
    fn waiting_queries(
        &self,
        query: Query,
        skipped: &mut dyn FnMut(Undecodable),
    ) -> Vec<LifecycleCall>;
}

impl<A: ros2_client::Message + 'static> WaitingQueries for Service<EmptyRequest, A> {
    fn waiting_queries(
        &self,
        query: Query,
        skipped: &mut dyn FnMut(Undecodable),
    ) -> Vec<LifecycleCall> {
        (self.waiting(skipped).into_iter())
            .map(|(id, _)| LifecycleCall::Query(query, id))
            .collect()
    }
}

/// The next call on `service`, the service of `query`.
async fn next_query<A: ros2_client::Message + 'static>(
    service: &Service<EmptyRequest, A>,
    query: Query,
) -> Result<LifecycleCall, Undecodable> {
    let (id, _) = service.next_request().await?;
    Ok(LifecycleCall::Query(query, id))
}

fn change_call(id: RmwRequestId, request: &ChangeStateRequest) -> LifecycleCall {
    let requested = Transition::requested(request.transition.id, &request.transition.label);
    LifecycleCall::ChangeState(id, requested)
}

/// The transitions leaving each of `states`, into their transition states (as rcl lists them).
fn transitions_of(states: &[LifecycleState]) -> GetAvailableTransitionsResponse {
    let available_transitions = (states.iter())
        .flat_map(|&state| {
            (Transition::available(state).iter()).map(move |t| TransitionDescription {
                transition: transition_message(t.named(state)),
                start_state: state_message(state.named()),
                goal_state: state_message(t.through()),
            })
        })
        .collect();
    GetAvailableTransitionsResponse {
        available_transitions,
    }
}

fn state_message(named: Named) -> State {
    State {
        id: named.id,
        label: named.label.to_owned(),
    }
}

fn transition_message(named: Named) -> TransitionMessage {
    TransitionMessage {
        id: named.id,
        label: named.label.to_owned(),
    }
}
