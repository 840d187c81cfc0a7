//! Recording what the node hears and says to MCAP (`recorder`), and replaying a recording to
//! prove the planner still gives the same plans (`replay`).

pub mod recorder;
pub mod replay;
pub mod schemas;
