//! uav_aoi_planner: plans the data-collection flight of a UAV over a clustered IoT network so
//! that the collected data is as fresh as possible (minimal total Age of Information).
//!
//! Layers, each using only those before it (checked by `tests/check_layers.py`; one sentence
//! per module in `docs/ARCHITECTURE.md`):
//!
//! `limits, atomic_file, progress, statistics, parallel, geo -> params, instance -> model ->
//! evaluation -> hover_selection -> solvers (classical) -> policy (learned) -> plan -> interfaces,
//! export -> session -> px4 -> logging -> ros -> bin` (the benchmarks are the binary's).
//!
//! `policy` needs the `learned` feature (burn), `ros` the `ros` feature (DDS), `px4` the `px4`
//! feature (the PX4 bridge, with `ros` its DDS side); the rest is the planning core.
//!
//! Planning from Rust (`examples/plan.rs` is the same as a program). One entry point for one UAV
//! and a fleet: the plan has one `Plan` per UAV, and an instance without `uavs` is a fleet of
//! one:
//!
//! ```
//! use uav_aoi_planner::instance::InstanceDistribution;
//! use uav_aoi_planner::progress::Progress;
//! use uav_aoi_planner::params::PlannerParams;
//! use uav_aoi_planner::{Params, PlanStatus, Planner, Strategy};
//!
//! let instance = InstanceDistribution::default().generate(6, 1);
//! let exact = Params {
//!     planner: PlannerParams {
//!         strategy: Strategy::Exact,
//!         ..PlannerParams::default()
//!     },
//!     ..Params::default()
//! };
//! let plan = Planner::new(exact)?.plan(&instance, &Progress::hidden())?;
//! assert_eq!(plan.status, PlanStatus::Ok);
//! let [uav] = &plan.plans[..] else { panic!("a fleet of one") };
//! assert_eq!(uav.plan.waypoints.len(), instance.clusters.len(), "one hover point per cluster");
//! assert_eq!(plan.total_aoi, uav.plan.total_aoi);
//! # Ok::<(), uav_aoi_planner::plan::PlanError>(())
//! ```

// Crate-internal items used only by the modules behind features (the node, the PX4 bridge,
// the learned planners) look unused in a build without them; the full build checks dead code.
#![cfg_attr(
    not(all(feature = "ros", feature = "px4", feature = "learned")),
    allow(dead_code)
)]

#[cfg(all(feature = "jazzy", feature = "humble"))]
compile_error!(
    "features `jazzy` and `humble` exclude each other: build for Humble with \
     --no-default-features --features learned,plots,humble"
);

pub(crate) mod atomic_file;
pub mod evaluation;
pub mod export;
pub mod geo;
pub mod hover_selection;
pub mod instance;
pub mod interfaces;
pub mod limits;
pub mod logging;
pub mod model;
pub(crate) mod parallel;
pub mod params;
pub mod plan;
#[cfg(feature = "learned")]
pub mod policy;
pub mod progress;
#[cfg(feature = "px4")]
pub mod px4;
#[cfg(feature = "ros")]
pub mod ros;
pub mod session;
pub mod solvers;
pub(crate) mod statistics;

pub use instance::Instance;
pub use params::Params;
pub use params::Strategy;
pub use plan::{FleetPlan, Plan, PlanStatus, Planner};
