//! The node's side of its services (`~/replan`, `~/clear`, the lifecycle services): each served
//! in the peers' request/reply mapping, its next request, and the requests waiting. A request
//! that cannot be decoded is an [`Undecodable`] of the service, as a sample of a topic is:
//! counted, said, skipped; the requests after it are read on.

use ros2_client::service::RmwRequestId;
use ros2_client::{
    Message, Name, Node, QosProfile, ReadError, Server, ServiceMapping, ServiceTypeName,
    WriteResult,
};

use super::undecodable::Undecodable;
use super::NodeError;
use crate::ros::error::dds_error;
use crate::ros::topics::READ_RETRY;

/// Where the node's services are: its private namespace, in the peers' request/reply mapping.
#[derive(Clone, Copy)]
pub(super) struct ServiceSite<'a> {
    pub mapping: ServiceMapping,
    pub namespace: &'a str,
}

impl ServiceSite<'_> {
    /// The service `~/<base>`, of type `<package>/srv/<type_name>`.
    pub(super) fn serve<Q: Message + Clone + 'static, A: Message + 'static>(
        self,
        node: &mut Node,
        base: &str,
        (package, type_name): (&str, &str),
    ) -> Result<Service<Q, A>, NodeError> {
        let name = (Name::new(self.namespace, base))
            .map_err(|e| NodeError::Name(format!("~/{base}: {e:?}")))?;
        let server = node
            .create_server(
                self.mapping,
                &name,
                &ServiceTypeName::new(package, type_name),
                QosProfile::publisher_default(),
                QosProfile::publisher_default(),
            )
            .map_err(dds_error)?;
        Ok(Service {
            server,
            name: format!("~/{base}"),
            type_name: format!("{package}/srv/{type_name}"),
        })
    }
}

/// A service of the node, with the names its undecodable requests are counted under.
pub(super) struct Service<Q: Message + 'static, A: Message + 'static> {
    server: Server<Q, A>,
    /// `~/<base>`.
    name: String,
    /// `<package>/srv/<type>`.
    type_name: String,
}

impl<Q: Message + 'static, A: Message + 'static> Service<Q, A> {
    /// The next request; `Err` for one that could not be decoded (the server has moved past
    /// it). A server that cannot read now is waited on, not spun on.
    pub(super) async fn next_request(&self) -> Result<(RmwRequestId, Q), Undecodable> {
        loop {
            match self.server.async_receive_request().await {
                Ok(request) => return Ok(request),
                Err(ReadError::Deserialization { reason }) => return Err(self.undecodable(reason)),
                Err(_) => smol::Timer::after(READ_RETRY).await,
            };
        }
    }

    /// Every request waiting, in order; one that could not be decoded goes to `skipped` and
    /// the drain goes on.
    pub(super) fn waiting(&self, mut skipped: impl FnMut(Undecodable)) -> Vec<(RmwRequestId, Q)> {
        let mut requests = Vec::new();
        loop {
            match self.server.receive_request() {
                Ok(Some(request)) => requests.push(request),
                Err(ReadError::Deserialization { reason }) => skipped(self.undecodable(reason)),
                // Nothing more, or nothing that can be read now.
                Ok(None) | Err(_) => return requests,
            }
        }
    }

    pub(super) fn send_response(&self, id: RmwRequestId, response: A) -> WriteResult<(), ()> {
        self.server.send_response(id, response)
    }

    fn undecodable(&self, reason: String) -> Undecodable {
        Undecodable {
            topic: self.name.clone(),
            type_name: self.type_name.clone(),
            reason,
        }
    }
}
