//! The ROS 2 side: the node (`node`), its topics and their QoS (`topics`), its messages
//! (`messages`, matching `msg/*.msg`), the cluster set it maintains from reports
//! (`cluster_set`), what RViz draws of a plan (`visualization`), the ROS arguments it parses
//! (`args`), and a stand-in for the ground network (`simulated_heads`).

pub mod args;
pub mod cluster_set;
pub mod messages;
pub mod node;
pub mod simulated_heads;
pub mod topics;
pub mod visualization;
