//! Recording what the node hears and says to MCAP (`recorder`), and replaying a recording to
//! prove the planner still gives the same plans (`replay`); `recover` rescues a recording that was
//! cut short.

pub mod recorder;
pub mod recover;
pub mod replay;
