//! The solver of each strategy, the model folders the learned ones need, and how a failure
//! or a panic becomes a plan's reason.

use crate::params::{Params, ParamsError, Strategy};
use crate::solvers::{build_classical, Solver};

use super::*;

/// What `run` returns, or why not: its error, or `panicked` and the panic's message. How every
/// planning step the node and `replay` take turns a failure into a reason.
pub(crate) fn caught<T, E: std::fmt::Display>(
    panicked: &str,
    run: impl FnOnce() -> Result<T, E>,
) -> Result<T, String> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(e)) => Err(e.to_string()),
        Err(panic) => Err(format!("{panicked}: {}", panic_message(panic.as_ref()))),
    }
}

/// The solver for `strategy`: classical ones from `solvers`, learned ones from `policy`.
pub fn build_solver(strategy: Strategy, params: &Params) -> Result<Box<dyn Solver>, PlanError> {
    if let Some(solver) = build_classical(strategy, params) {
        return Ok(solver);
    }
    #[cfg(feature = "learned")]
    if let Some(built) = crate::policy::build_learned(strategy, params) {
        return Ok(built?);
    }
    Err(PlanError::NotBuilt {
        strategy,
        feature: "learned",
    })
}

/// Checks that the model folders the parameters name (`model_path`, `pointer_model_path`)
/// hold a model, so that a wrong path is named by its key. File-system I/O: done when a planner
/// is built and when the node takes a parameter, not by `Params::validate`.
#[cfg_attr(not(feature = "learned"), allow(unused_variables))]
pub(crate) fn check_model_folders(params: &Params) -> Result<(), ParamsError> {
    // Without the learned strategies there is no model to find.
    #[cfg(feature = "learned")]
    for (key, path) in [
        ("model_path", &params.planner.model_path),
        ("pointer_model_path", &params.planner.pointer_model_path),
    ] {
        let holds_a_model = path.is_empty()
            || std::path::Path::new(path)
                .join(crate::policy::weights::CONFIG_FILE)
                .is_file();
        if !holds_a_model {
            return Err(ParamsError::Invalid {
                key,
                value: format!("{path:?}"),
                reason: "must be empty (the shipped model) or a folder holding policy.json and policy.bpk",
            });
        }
    }
    Ok(())
}

/// The text of a panic payload (`panic!` with a literal or a formatted message).
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_owned())
}
