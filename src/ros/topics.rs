//! The DDS side of the node's topics (`interfaces::topics`): their QoS and the topics on a
//! node, and the ros2-client message trait for every message type the node sends or takes.

use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{MessageTypeName, Name, Node, QosProfile};

use super::error::{dds_error, NodeError};
use crate::interfaces::messages::{
    BatteryState, ClusterReport, DiagnosticArray, FleetPlan, HumbleMarkerArray, MarkerArray, Path,
    Plan, TriggerRequest, TriggerResponse, UavState, UavStateFirstLayout,
};
pub use crate::interfaces::topics::*;

/// How long a reader or a service that failed to read waits before it tries again.
pub(crate) const READ_RETRY: std::time::Duration = std::time::Duration::from_millis(100);

/// A `TopicDef` as DDS sees it.
pub trait DdsTopic {
    /// Reliable (or best effort); transient local when latched, else volatile; keep last the
    /// def's depth.
    fn qos(&self) -> QosProfile;
    /// The DDS topic on `node`, in `namespace` (`""`: the node's own namespace).
    fn create(&self, node: &Node, namespace: &str) -> Result<rustdds::Topic, NodeError>;
}

impl DdsTopic for TopicDef {
    fn qos(&self) -> QosProfile {
        let durability = if self.latched {
            Durability::TransientLocal
        } else {
            Durability::Volatile
        };
        let profile = QosProfile::subscription_default();
        let profile = match self.best_effort {
            true => profile.reliability_best_effort(),
            false => profile.reliability_reliable(WhenFull::DEFAULT),
        };
        profile
            .durability(durability)
            .history(History::KeepLast { depth: self.depth })
    }

    fn create(&self, node: &Node, namespace: &str) -> Result<rustdds::Topic, NodeError> {
        let name = Name::new(namespace, self.base_name)
            .map_err(|e| NodeError::Name(format!("{namespace}/{}: {e:?}", self.base_name)))?;
        node.create_topic(
            &name,
            MessageTypeName::new(self.package, self.type_name),
            &self.qos(),
        )
        .map_err(dds_error)
    }
}

impl ros2_client::Message for ClusterReport {}
impl ros2_client::Message for UavState {}
/// Test peers send it as a peer built before `energy_remaining_j` does.
impl ros2_client::Message for UavStateFirstLayout {}
impl ros2_client::Message for BatteryState {}
impl ros2_client::Message for Plan {}
impl ros2_client::Message for FleetPlan {}
impl ros2_client::Message for TriggerRequest {}
impl ros2_client::Message for TriggerResponse {}
impl ros2_client::Message for Path {}
impl ros2_client::Message for MarkerArray {}
impl ros2_client::Message for HumbleMarkerArray {}
impl ros2_client::Message for DiagnosticArray {}

mod lifecycle_messages {
    use crate::interfaces::messages::lifecycle::*;
    impl ros2_client::Message for TransitionEvent {}
    impl ros2_client::Message for ChangeStateRequest {}
    impl ros2_client::Message for ChangeStateResponse {}
    impl ros2_client::Message for EmptyRequest {}
    impl ros2_client::Message for GetStateResponse {}
    impl ros2_client::Message for GetAvailableStatesResponse {}
    impl ros2_client::Message for GetAvailableTransitionsResponse {}
}

#[cfg(feature = "px4")]
mod px4_messages {
    use crate::px4::messages::*;
    impl ros2_client::Message for VehicleLocalPosition {}
    impl ros2_client::Message for VehicleStatus {}
    impl ros2_client::Message for BatteryStatus {}
    impl ros2_client::Message for VehicleLandDetected {}
    impl ros2_client::Message for VehicleCommandAck {}
    impl ros2_client::Message for OffboardControlMode {}
    impl ros2_client::Message for TrajectorySetpoint {}
    impl ros2_client::Message for VehicleCommand {}
}
