//! The managed node on DDS: the lifecycle services (`~/change_state`, `~/get_state`,
//! `~/get_available_states`, `~/get_available_transitions`, `~/get_transition_graph`) and
//! `~/transition_event`. A `~/change_state` request becomes the session's input (the session
//! decides); the queries are answered at once from the session's state, which they do not
//! change.

use ros2_client::service::RmwRequestId;
use ros2_client::{Name, Node, QosProfile, Server, ServiceMapping, ServiceTypeName};

use super::NodeError;
use crate::interfaces::messages::lifecycle::{
    ChangeStateRequest, ChangeStateResponse, EmptyRequest, GetAvailableStatesResponse,
    GetAvailableTransitionsResponse, GetStateResponse, State, Transition as TransitionMessage,
    TransitionDescription, TransitionEvent,
};
use crate::ros::error::dds_error;
use crate::ros::topics::{self, DdsTopic, READ_RETRY};
use crate::session::lifecycle::{LifecycleEvent, LifecycleState, Named, Transition};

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
    change_state: Server<ChangeStateRequest, ChangeStateResponse>,
    get_state: Server<EmptyRequest, GetStateResponse>,
    get_available_states: Server<EmptyRequest, GetAvailableStatesResponse>,
    get_available_transitions: Server<EmptyRequest, GetAvailableTransitionsResponse>,
    get_transition_graph: Server<EmptyRequest, GetAvailableTransitionsResponse>,
    transition_event: ros2_client::Publisher<TransitionEvent>,
}

fn server<Q: ros2_client::Message + Clone + 'static, A: ros2_client::Message + 'static>(
    node: &mut Node,
    mapping: ServiceMapping,
    namespace: &str,
    base: &str,
    type_name: &str,
) -> Result<Server<Q, A>, NodeError> {
    let name =
        Name::new(namespace, base).map_err(|e| NodeError::Name(format!("~/{base}: {e:?}")))?;
    node.create_server(
        mapping,
        &name,
        &ServiceTypeName::new("lifecycle_msgs", type_name),
        QosProfile::publisher_default(),
        QosProfile::publisher_default(),
    )
    .map_err(dds_error)
}

impl LifecycleServer {
    /// The services in `namespace` (the node's private one), in the peers' `mapping`.
    pub(super) fn open(
        node: &mut Node,
        mapping: ServiceMapping,
        namespace: &str,
    ) -> Result<Self, NodeError> {
        let topic = topics::TRANSITION_EVENT.create(node, namespace)?;
        Ok(Self {
            change_state: server(node, mapping, namespace, "change_state", "ChangeState")?,
            get_state: server(node, mapping, namespace, "get_state", "GetState")?,
            get_available_states: server(
                node,
                mapping,
                namespace,
                "get_available_states",
                "GetAvailableStates",
            )?,
            get_available_transitions: server(
                node,
                mapping,
                namespace,
                "get_available_transitions",
                "GetAvailableTransitions",
            )?,
            get_transition_graph: server(
                node,
                mapping,
                namespace,
                "get_transition_graph",
                "GetAvailableTransitions",
            )?,
            transition_event: node.create_publisher(&topic, None).map_err(dds_error)?,
        })
    }

    /// The next call on any of the services.
    pub(super) async fn next_call(&self) -> LifecycleCall {
        use smol::future::race;
        let change = async {
            loop {
                match self.change_state.async_receive_request().await {
                    Ok((id, request)) => return change_call(id, &request),
                    Err(_) => smol::Timer::after(READ_RETRY).await,
                };
            }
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

    /// Every call already waiting.
    pub(super) fn waiting_calls(&self) -> Vec<LifecycleCall> {
        let mut calls = Vec::new();
        while let Ok(Some((id, request))) = self.change_state.receive_request() {
            calls.push(change_call(id, &request));
        }
        waiting_queries(&self.get_state, Query::State, &mut calls);
        let states = &self.get_available_states;
        waiting_queries(states, Query::AvailableStates, &mut calls);
        let transitions = &self.get_available_transitions;
        waiting_queries(transitions, Query::AvailableTransitions, &mut calls);
        let graph = &self.get_transition_graph;
        waiting_queries(graph, Query::TransitionGraph, &mut calls);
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

/// The next request to `server`, the service of `query`.
async fn next_query<A: ros2_client::Message + 'static>(
    server: &Server<EmptyRequest, A>,
    query: Query,
) -> LifecycleCall {
    loop {
        match server.async_receive_request().await {
            Ok((id, _)) => return LifecycleCall::Query(query, id),
            Err(_) => smol::Timer::after(READ_RETRY).await,
        };
    }
}

/// Every request waiting at `server`, the service of `query`, onto `calls`.
fn waiting_queries<A: ros2_client::Message + 'static>(
    server: &Server<EmptyRequest, A>,
    query: Query,
    calls: &mut Vec<LifecycleCall>,
) {
    while let Ok(Some((id, _))) = server.receive_request() {
        calls.push(LifecycleCall::Query(query, id));
    }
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
