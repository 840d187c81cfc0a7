//! Plans a flight from Rust: an instance (a JSON file, or 12 seeded clusters), the default
//! parameters but a classical strategy, and the plan printed: one per UAV (an instance that
//! lists `uavs` is a fleet; one without is a fleet of one).
//!
//! `cargo run --release --example plan -- [INSTANCE.json]`

use std::path::Path;

use uav_aoi_planner::instance::InstanceDistribution;
use uav_aoi_planner::params::PlannerParams;
use uav_aoi_planner::progress::Progress;
use uav_aoi_planner::{Instance, Params, Planner, Strategy};

fn main() -> anyhow::Result<()> {
    let instance = match std::env::args().nth(1) {
        Some(path) => Instance::from_json_file(Path::new(&path))?,
        None => InstanceDistribution::default().generate(12, 7),
    };
    let params = Params {
        planner: PlannerParams {
            strategy: Strategy::LocalSearch,
            ..PlannerParams::default()
        },
        ..Params::default()
    };
    // One entry point for one UAV and a fleet: a fleet plan, with one plan per UAV.
    let plan = Planner::new(params)?.plan(&instance, &Progress::hidden())?;
    println!("{}", serde_json::to_string_pretty(&plan)?);
    for uav in &plan.plans {
        eprintln!(
            "{}: {} hover points, mission time {:.1} s",
            if uav.uav.is_empty() {
                "the UAV"
            } else {
                &uav.uav
            },
            uav.plan.waypoints.len(),
            uav.plan.mission_time
        );
    }
    eprintln!("total AoI {:.1} s", plan.total_aoi);
    Ok(())
}
