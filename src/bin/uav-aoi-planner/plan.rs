//! `plan`: one instance, one plan (a fleet plan when the instance lists `uavs`).

use std::path::PathBuf;
use std::process::ExitCode;

#[cfg(feature = "plots")]
use crate::benchmark::plan_map::{write_plan_map, MapRoute};
use anyhow::Context;
use uav_aoi_planner::plan::fleet::Allocation;
use uav_aoi_planner::progress::Progress;
use uav_aoi_planner::{Instance, PlanStatus, Planner, Strategy};

use crate::common::{load_params, write_output, DatumArgs, ModelArgs};

/// Exit status of `plan` when no hover point can meet the SNR threshold.
const EXIT_INFEASIBLE: u8 = 3;

#[derive(clap::Args)]
pub struct PlanArgs {
    /// Instance JSON file.
    #[arg(long)]
    instance: PathBuf,
    /// exact (optimal, M <= 13), ls (local search), ga or sa (the paper's baselines), the
    /// transformer: greedy, sampling, beam, sampling-ls (sampling, then ls from the best
    /// sampled tour), reconstruct (the transformer re-plans stretches of the tour, any M),
    /// or the pointer network: ptr-greedy, ptr-sampling. Overrides the parameter file.
    #[arg(long)]
    strategy: Option<Strategy>,
    /// ROS 2 parameter file (default: built-in defaults).
    #[arg(long)]
    params_file: Option<PathBuf>,
    /// Seed of the strategy's random choices. Overrides the parameter file.
    #[arg(long)]
    seed: Option<u64>,
    /// W: tours sampled (sampling, sampling-ls, ptr-sampling) or beams kept (beam).
    #[arg(long)]
    width: Option<u32>,
    /// Threads the plan uses at most (0: every core); the plan is the same for every count.
    /// Overrides the parameter file's planning_threads.
    #[arg(long)]
    threads: Option<u32>,
    /// Print each improving plan the search finds (its number, total AoI and time) to stderr,
    /// as the node publishes them (`anytime_checkpoints`); one UAV's plans only.
    #[arg(long)]
    anytime: bool,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    datum: DatumArgs,
    /// For a fleet (`uavs` in the instance): how the clusters are split among the UAVs.
    #[arg(long, value_enum, default_value = "search")]
    allocation: AllocationArg,
    /// Output file (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also draw the plan as a map into this SVG file.
    #[cfg(feature = "plots")]
    #[arg(long)]
    svg: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum AllocationArg {
    /// Sweeps, then inter-route local search.
    Search,
    /// Equal-count angular sectors around the base (the naive baseline).
    Sweep,
    /// The optimum over every split (M <= 12).
    Exact,
}

/// Draws the map of `routes` into `svg`, when `--svg` asked for one.
#[cfg(feature = "plots")]
pub(crate) fn draw_map(
    svg: Option<&std::path::Path>,
    instance: &Instance,
    routes: &[MapRoute],
    params: &uav_aoi_planner::Params,
    caption: &str,
) -> anyhow::Result<()> {
    let Some(svg) = svg else {
        return Ok(());
    };
    let hover_radius_m = uav_aoi_planner::model::channel::Channel::new(params).hover_radius_m();
    write_plan_map(svg, instance, routes, hover_radius_m, caption)
}

/// Draws the map of one UAV's `plan` into `svg` (when given), its caption led by `title`.
#[cfg(feature = "plots")]
pub(crate) fn draw_single(
    svg: Option<&std::path::Path>,
    instance: &Instance,
    plan: &uav_aoi_planner::Plan,
    params: &uav_aoi_planner::Params,
    title: &str,
) -> anyhow::Result<()> {
    let routes = [MapRoute { label: "UAV", plan }];
    let caption = format!(
        "{title}{} clusters, {}: total AoI {:.0} s, mission {:.0} s",
        plan.waypoints.len(),
        plan.strategy,
        plan.total_aoi,
        plan.mission_time
    );
    draw_map(svg, instance, &routes, params, &caption)
}

/// Draws the map of every UAV's route of `plan` into `svg` (when given), its caption led by
/// `title`.
#[cfg(feature = "plots")]
pub(crate) fn draw_fleet(
    svg: Option<&std::path::Path>,
    instance: &Instance,
    plan: &uav_aoi_planner::plan::fleet::FleetPlan,
    params: &uav_aoi_planner::Params,
    title: &str,
) -> anyhow::Result<()> {
    let routes: Vec<MapRoute> = plan
        .plans
        .iter()
        .map(|p| MapRoute {
            label: &p.uav,
            plan: &p.plan,
        })
        .collect();
    let caption = format!(
        "{title}{} UAVs, {}: fleet total AoI {:.0} s, longest mission {:.0} s",
        plan.plans.len(),
        plan.strategy,
        plan.total_aoi,
        plan.mission_time
    );
    draw_map(svg, instance, &routes, params, &caption)
}

/// `--anytime`'s report of each improving plan.
fn print_improving() -> impl FnMut(Option<uav_aoi_planner::Plan>) -> std::ops::ControlFlow<()> {
    let mut count = 0;
    move |plan| {
        if let Some(plan) = plan {
            eprintln!(
                "improving plan {count}: total AoI {:.3} s after {:.3} s",
                plan.total_aoi, plan.planning_time
            );
            count += 1;
        }
        std::ops::ControlFlow::Continue(())
    }
}

pub fn run(args: PlanArgs) -> anyhow::Result<ExitCode> {
    let mut params = load_params(args.params_file.as_deref())?;
    if let Some(strategy) = args.strategy {
        params.planner.strategy = strategy;
    }
    if let Some(seed) = args.seed {
        params.planner.seed = seed;
    }
    if let Some(width) = args.width {
        match params.planner.strategy {
            Strategy::Beam => params.planner.beam_width = width,
            _ => params.planner.sampling_width = width,
        }
    }
    if let Some(threads) = args.threads {
        params.planner.planning_threads = threads;
    }
    args.model.apply(&mut params);
    params.validate()?;
    let datum = match args.datum.datum()? {
        Some(datum) => Some(datum),
        None => params.datum()?,
    };
    let instance = Instance::from_json_file_with_datum(&args.instance, datum)?;
    instance
        .validate_extent(params.model.map_extent_m)
        .with_context(|| args.instance.display().to_string())?;
    let progress = match args.anytime {
        true => Progress::hidden(),
        false => Progress::stderr(params.planner.strategy.name(), 1),
    };
    let mut planner = Planner::new(params.clone())?;
    planner.set_allocation(match args.allocation {
        AllocationArg::Search => Allocation::Search,
        AllocationArg::Sweep => Allocation::Sweep,
        AllocationArg::Exact => Allocation::Exact,
    });
    let plan = match args.anytime {
        true => planner.plan_anytime(&instance, &progress, &mut print_improving())?,
        false => planner.plan(&instance, &progress)?,
    };
    if args.anytime {
        eprintln!(
            "final plan: total AoI {:.3} s after {:.3} s",
            plan.total_aoi, plan.planning_time
        );
    }
    let (status, reason) = (plan.status, plan.reason.clone());
    // One UAV's plan is written as a plan, a fleet's as a fleet plan.
    let json = match instance.uavs {
        Some(_) => {
            #[cfg(feature = "plots")]
            draw_fleet(args.svg.as_deref(), &instance, &plan, &params, "")?;
            serde_json::to_string_pretty(&plan)?
        }
        None => {
            let plan = plan.into_single().context("one UAV, one plan")?;
            #[cfg(feature = "plots")]
            draw_single(args.svg.as_deref(), &instance, &plan, &params, "")?;
            serde_json::to_string_pretty(&plan)?
        }
    };
    write_output(args.out.as_deref(), &json)?;
    if status == PlanStatus::Infeasible {
        eprintln!("{}", reason.as_deref().unwrap_or("infeasible"));
        return Ok(ExitCode::from(EXIT_INFEASIBLE));
    }
    Ok(ExitCode::SUCCESS)
}
