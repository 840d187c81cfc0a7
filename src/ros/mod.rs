//! The ROS 2 side, over DDS: the node (`node`), the DDS side of its topics (`topics`), its
//! errors (`error`), the ROS arguments it parses (`args`), SROS2 (`security`), and stand-ins
//! for the ground network (`simulated_heads`), for a UAV that flies the plans
//! (`simulated_flight`) and for a fleet that flies a fleet node's plans (`simulated_fleet`).
//! What it exchanges, without DDS, is in `interfaces`.

pub mod args;
pub mod error;
pub mod node;
pub mod security;
pub mod simulated_fleet;
pub mod simulated_flight;
pub mod simulated_heads;
#[cfg(feature = "px4")]
pub mod simulated_px4;
pub mod topics;
