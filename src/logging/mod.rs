//! Recording what the node hears and says to MCAP (`recorder`), and replaying a recording to
//! prove the planner still gives the same plans and the session the same decisions (`replay`,
//! `decisions`, and with the PX4 bridge every order it sent, `bridge_replay`); `recover` rescues a recording that was
//! cut short; `rosbag2` writes the `metadata.yaml` that makes a recording folder a rosbag2 bag.

#[cfg(feature = "px4")]
mod bridge_replay;
mod decisions;
pub mod recorder;
pub mod recover;
pub mod replay;
pub mod rosbag2;
