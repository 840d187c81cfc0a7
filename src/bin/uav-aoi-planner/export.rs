//! `export`: a plan (or a fleet plan) as mission files for ground stations, autopilots and GIS.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use uav_aoi_planner::export::{write_missions, MissionFormat, PlanFile};

use crate::common::{load_params, parse_named, DatumArgs};

#[derive(clap::Args)]
pub struct ExportArgs {
    /// A plan JSON file, as `plan` writes it (one UAV's, or a fleet's).
    #[arg(long)]
    plan: PathBuf,
    /// qgc-plan (QGroundControl .plan), mavlink-wpl (QGC WPL 110: Mission Planner, MAVProxy),
    /// geojson or kml.
    #[arg(long, value_parser = parse_format)]
    format: MissionFormat,
    /// Output file; for a fleet, one per UAV with its id before the extension
    /// (site.plan -> site.uav1.plan).
    #[arg(long)]
    out: PathBuf,
    /// The parameter file the plan was made with: its speed_mps becomes the mission's speed
    /// (default: built-in defaults).
    #[arg(long)]
    params_file: Option<PathBuf>,
    #[command(flatten)]
    datum: DatumArgs,
}

fn parse_format(name: &str) -> Result<MissionFormat, String> {
    parse_named(name, "qgc-plan, mavlink-wpl, geojson or kml")
}

pub fn run(args: ExportArgs) -> anyhow::Result<ExitCode> {
    let params = load_params(args.params_file.as_deref())?;
    let text = std::fs::read_to_string(&args.plan)
        .with_context(|| format!("{}: cannot read", args.plan.display()))?;
    let what = || args.plan.display().to_string();
    let plan = PlanFile::from_json_str(&text).with_context(what)?;
    let missions = plan
        .missions(args.datum.datum()?, params.model.speed_mps)
        .with_context(what)?;
    let written = write_missions(&args.out, &missions, args.format)
        .with_context(|| format!("{}: cannot write", args.out.display()))?;
    for path in written {
        eprintln!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
