//! What can stop the node, each error keeping its cause.

use crate::logging::recorder::RecorderError;
use crate::params::ParamsError;
use crate::ros::security::SecurityError;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NodeError {
    #[error(transparent)]
    Params(#[from] ParamsError),
    #[error("`-p {key}:={value}`: not YAML")]
    OverrideYaml {
        key: String,
        value: String,
        source: serde_norway::Error,
    },
    #[error("ROS_DOMAIN_ID={0:?}: expected an integer in 0..=232")]
    DomainId(String),
    #[error("{variable}={value:?}: {reason}")]
    Environment {
        variable: &'static str,
        value: String,
        reason: String,
    },
    #[error("security")]
    Security(#[from] SecurityError),
    #[error("invalid ROS name: {0}")]
    Name(String),
    #[error("DDS")]
    Dds(#[source] Box<dyn std::error::Error + Send + Sync>),
    #[error("MCAP log")]
    Recorder(#[from] RecorderError),
    #[error("the planner thread stopped: {0}")]
    PlannerStopped(String),
}

/// A DDS error (ros2-client's and rustdds's error types), kept as the cause.
pub(crate) fn dds_error(e: impl std::error::Error + Send + Sync + 'static) -> NodeError {
    NodeError::Dds(Box::new(e))
}

/// The error for a `-p key:=value` whose value is not YAML.
pub(crate) fn yaml_error(key: &str, value: &str, source: serde_norway::Error) -> NodeError {
    NodeError::OverrideYaml {
        key: key.to_owned(),
        value: value.to_owned(),
        source,
    }
}
