//! `gen`: a random instance from the paper's distribution, optionally a mission in progress.

use std::path::PathBuf;
use std::process::ExitCode;

use uav_aoi_planner::instance::InstanceDistribution;

use crate::common::write_output;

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
    /// Output file (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: GenArgs) -> anyhow::Result<ExitCode> {
    let distribution = InstanceDistribution {
        fixed_node_count: args.node_count,
        ..InstanceDistribution::default()
    };
    let instance = match args.mid_mission_packets {
        Some(packets) => distribution.generate_mid_mission(args.clusters, packets, args.seed),
        None => distribution.generate(args.clusters, args.seed),
    };
    write_output(args.out.as_deref(), &instance.to_json_pretty())?;
    Ok(ExitCode::SUCCESS)
}
