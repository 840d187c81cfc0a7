//! The ROS 2 side: the node (`node`), its messages (`messages`, matching `msg/*.msg`), the
//! cluster set it maintains from reports (`cluster_set`), what RViz draws of a plan
//! (`visualization`) and the ROS arguments it parses (`args`).

pub mod args;
pub mod cluster_set;
pub mod messages;
pub mod node;
pub mod simulated_heads;
pub mod topics;
pub mod visualization;
