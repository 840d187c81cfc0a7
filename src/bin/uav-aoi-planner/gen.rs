//! `gen`: a random instance from the paper's distribution, optionally a mission in progress,
//! optionally with an energy budget.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use uav_aoi_planner::instance::{InstanceDistribution, UavState};
use uav_aoi_planner::plan::Planner;
use uav_aoi_planner::progress::Progress;

use crate::common::{load_params, write_output};

#[derive(clap::Args)]
pub struct GenArgs {
    /// Number of clusters M.
    #[arg(long)]
    clusters: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Give every cluster this many nodes instead of drawing them.
    #[arg(long)]
    node_count: Option<u32>,
    /// A mission in progress: add a `uav` state anywhere in the area with up to this many
    /// packets on board (each aged up to an hour).
    #[arg(long)]
    mid_mission_packets: Option<u32>,
    /// Give the UAV an energy budget of this fraction of the energy its plan needs without one
    /// (planned with --params-file's strategy, the default: `reconstruct`).
    #[arg(long)]
    energy_budget_fraction: Option<f64>,
    /// The parameters of that plan (default: built-in defaults).
    #[arg(long)]
    params_file: Option<PathBuf>,
    /// Output file (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: GenArgs) -> anyhow::Result<ExitCode> {
    let distribution = InstanceDistribution {
        fixed_node_count: args.node_count,
        ..InstanceDistribution::default()
    };
    let mut instance = match args.mid_mission_packets {
        Some(packets) => distribution.generate_mid_mission(args.clusters, packets, args.seed),
        None => distribution.generate(args.clusters, args.seed),
    };
    if let Some(fraction) = args.energy_budget_fraction {
        anyhow::ensure!(
            fraction.is_finite() && fraction >= 0.0,
            "--energy-budget-fraction: {fraction} must be finite and >= 0"
        );
        let planner = Planner::new(load_params(args.params_file.as_deref())?)?;
        let free = planner
            .plan(&instance, &Progress::hidden())
            .context("planning the instance without a budget")?;
        let state = instance.uav_state();
        instance.uav = Some(UavState {
            energy_budget_j: Some(fraction * free.energy),
            ..state
        });
        instance.validate()?;
    }
    write_output(args.out.as_deref(), &instance.to_json_pretty())?;
    Ok(ExitCode::SUCCESS)
}
