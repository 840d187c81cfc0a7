//! uav_aoi_planner: plans the data-collection flight of a UAV over a clustered IoT network so
//! that the collected data is as fresh as possible (minimal total Age of Information).
//!
//! The modules follow the data: `limits` (every bound on an input), `params` (every tunable
//! value) and `instance` (what is to be planned) feed `model` (the paper's physical model, precomputed per instance as a `Problem`);
//! `hover_selection` picks one hover point per cluster for a visiting order; `solvers` choose the
//! order, among them the transformer of `policy` (the paper's TWA*); `evaluation` scores a trajectory; `plan` turns a tour into what users receive;
//! `benchmark` compares strategies on seeded test sets.

#[cfg(all(feature = "jazzy", feature = "humble"))]
compile_error!(
    "features `jazzy` and `humble` exclude each other: build for Humble with \
     --no-default-features --features humble"
);

pub mod atomic_file;
pub mod benchmark;
pub mod evaluation;
pub mod hover_selection;
pub mod instance;
pub mod interfaces;
pub mod limits;
pub mod logging;
pub mod model;
pub mod params;
pub mod plan;
#[cfg(feature = "learned")]
pub mod policy;
pub mod progress;
#[cfg(feature = "ros")]
pub mod ros;
pub mod solvers;
pub mod statistics;

pub use instance::Instance;
pub use params::Params;
pub use params::Strategy;
pub use plan::{Plan, PlanStatus, Planner};
