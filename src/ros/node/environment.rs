//! What the ROS 2 environment variables tell the node about its peers: how far discovery
//! reaches (`ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_LOCALHOST_ONLY`, `ROS_STATIC_PEERS`) and
//! which request/reply mapping their services use (`RMW_IMPLEMENTATION`).

use std::net::IpAddr;

use ros2_client::ServiceMapping;

use super::NodeError;

/// How far automatic discovery reaches (`ROS_AUTOMATIC_DISCOVERY_RANGE`, Jazzy's meanings).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DiscoveryRange {
    /// `OFF`: no automatic discovery beyond this host's loopback multicast (rustdds cannot
    /// stop that), not even the unicast announcements to same-host participants; only static
    /// peers reachable over loopback.
    Off,
    /// `LOCALHOST` (or the deprecated `ROS_LOCALHOST_ONLY=1`): participants on this host only.
    Localhost,
    /// `SUBNET` (the default) and `SYSTEM_DEFAULT` (rustdds's own default, the same):
    /// multicast on every interface.
    Subnet,
}

/// What the participant is told about discovery by the environment.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Discovery {
    pub range: DiscoveryRange,
    /// `ROS_STATIC_PEERS`: hosts that also get the participant announcements by unicast, for
    /// networks without multicast.
    pub static_peers: Vec<IpAddr>,
}

impl Discovery {
    /// From the values of `ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_LOCALHOST_ONLY` and
    /// `ROS_STATIC_PEERS` (`None`: unset). An unknown range or a peer that is neither an
    /// address nor a resolvable host name is an error naming the variable.
    pub fn from_env(
        range: Option<&str>,
        localhost_only: Option<&str>,
        static_peers: Option<&str>,
    ) -> Result<Self, NodeError> {
        let range = match range.map(str::trim).unwrap_or_default() {
            _ if localhost_only.is_some_and(|v| v.trim() == "1") => DiscoveryRange::Localhost,
            "OFF" => DiscoveryRange::Off,
            "LOCALHOST" => DiscoveryRange::Localhost,
            "" | "SUBNET" | "SYSTEM_DEFAULT" => DiscoveryRange::Subnet,
            other => {
                return Err(NodeError::Environment {
                    variable: "ROS_AUTOMATIC_DISCOVERY_RANGE",
                    value: other.to_owned(),
                    reason: "expected OFF, LOCALHOST, SUBNET or SYSTEM_DEFAULT".to_owned(),
                })
            }
        };
        let static_peers = static_peers
            .unwrap_or_default()
            .split(';')
            .map(str::trim)
            .filter(|peer| !peer.is_empty())
            .map(resolve_peer)
            .collect::<Result<_, _>>()?;
        Ok(Self {
            range,
            static_peers,
        })
    }
}

/// A static peer: an IP address, or a host name resolved to its first address.
fn resolve_peer(peer: &str) -> Result<IpAddr, NodeError> {
    use std::net::ToSocketAddrs;
    if let Ok(address) = peer.parse::<IpAddr>() {
        return Ok(address);
    }
    let error = |reason: String| NodeError::Environment {
        variable: "ROS_STATIC_PEERS",
        value: peer.to_owned(),
        reason,
    };
    (peer, 0)
        .to_socket_addrs()
        .map_err(|e| error(format!("neither an IP address nor a known host name: {e}")))?
        .next()
        .map(|address| address.ip())
        .ok_or_else(|| error("the host name has no address".to_owned()))
}

/// The request/reply mapping of the RMW that `RMW_IMPLEMENTATION` names (`None`: unset, ROS 2's
/// default, rmw_fastrtps_cpp), so that its clients can call the node's services: Fast DDS and
/// Connext relate a reply to its request in the sample's metadata (the RPC over DDS spec's
/// enhanced mapping), Cyclone DDS in a header before the payload. An RMW that this DDS node
/// cannot serve is an error naming the variable.
pub(crate) fn service_mapping(
    rmw_implementation: Option<&str>,
) -> Result<ServiceMapping, NodeError> {
    match rmw_implementation.map(str::trim).unwrap_or_default() {
        "" | "rmw_fastrtps_cpp" | "rmw_fastrtps_dynamic_cpp" | "rmw_connextdds" => {
            Ok(ServiceMapping::Enhanced)
        }
        "rmw_cyclonedds_cpp" => Ok(ServiceMapping::Cyclone),
        other => Err(NodeError::Environment {
            variable: "RMW_IMPLEMENTATION",
            value: other.to_owned(),
            reason: "this node serves the services of rmw_fastrtps_cpp, \
                     rmw_fastrtps_dynamic_cpp, rmw_connextdds and rmw_cyclonedds_cpp clients: \
                     name one of them, or leave it unset (rmw_fastrtps_cpp)"
                .to_owned(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discovery_follows_the_ros_environment_variables() {
        let subnet = Discovery {
            range: DiscoveryRange::Subnet,
            static_peers: Vec::new(),
        };
        assert_eq!(Discovery::from_env(None, None, None).unwrap(), subnet);
        for value in ["SUBNET", "SYSTEM_DEFAULT", ""] {
            assert_eq!(
                Discovery::from_env(Some(value), None, None).unwrap(),
                subnet
            );
        }
        let range = |range, localhost_only| {
            Discovery::from_env(range, localhost_only, None)
                .unwrap()
                .range
        };
        assert_eq!(range(Some("LOCALHOST"), None), DiscoveryRange::Localhost);
        assert_eq!(range(Some("OFF"), None), DiscoveryRange::Off);
        assert_eq!(range(Some("SUBNET"), Some("1")), DiscoveryRange::Localhost);
        assert_eq!(range(None, Some("0")), DiscoveryRange::Subnet);
        let err = Discovery::from_env(Some("LAN"), None, None).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("ROS_AUTOMATIC_DISCOVERY_RANGE=\"LAN\": expected OFF"),
            "{err}"
        );

        let peers = Discovery::from_env(None, None, Some("192.0.2.2; ;2001:db8::1;localhost;"))
            .unwrap()
            .static_peers;
        assert_eq!(peers.len(), 3);
        assert_eq!(peers[0], "192.0.2.2".parse::<IpAddr>().unwrap());
        assert_eq!(peers[1], "2001:db8::1".parse::<IpAddr>().unwrap());
        assert!(peers[2].is_loopback());
        let err = Discovery::from_env(None, None, Some("192.0.2.2;no such host!")).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("ROS_STATIC_PEERS=\"no such host!\": "),
            "{err}"
        );
    }

    #[test]
    fn services_follow_the_rmw_that_the_environment_names() {
        for fast_dds_like in [
            None,
            Some(""),
            Some("rmw_fastrtps_cpp"),
            Some("rmw_connextdds"),
        ] {
            assert_eq!(
                service_mapping(fast_dds_like).unwrap(),
                ServiceMapping::Enhanced
            );
        }
        assert_eq!(
            service_mapping(Some(" rmw_cyclonedds_cpp ")).unwrap(),
            ServiceMapping::Cyclone
        );
        let err = service_mapping(Some("rmw_zenoh_cpp")).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("RMW_IMPLEMENTATION=\"rmw_zenoh_cpp\": this node serves"),
            "{err}"
        );
    }
}
