//! What the node exchanges with the ROS 2 world, without DDS: the message types (`messages`,
//! matching `msg/*.msg` and the standard packages), their `ros2msg` definitions (`schemas`),
//! their CDR encoding (`cdr`), the table of topics (`topics`), the cluster set that reports
//! build (`cluster_set`), the UAV's mission that `uav_state` updates (`mission`), what a plan
//! is planned from and announces for one UAV or a fleet (`plan_input`), and what RViz draws of
//! a plan (`visualization`). The recorder, the
//! replay and the node all build on it.

pub mod cdr;
pub mod cluster_set;
pub mod messages;
pub mod mission;
pub mod on_board;
pub mod plan_input;
pub mod schemas;
pub mod topics;
pub mod visualization;
