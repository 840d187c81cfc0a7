//! The paper's physical system model (section II), pinned down by `shared/spec/model.md`:
//! the channel, the candidate hover points, the power model, and `Problem`, which holds
//! everything a solver needs about one instance, precomputed.

pub mod candidates;
pub mod channel;
pub mod energy;
pub mod problem;

pub use problem::{Problem, ProblemError};
