//! `bench` (strategies on seeded test sets), `bench-fleet` (fleet allocations) and `evaluate`
//! (the paper's section IV).

use std::path::PathBuf;
use std::process::ExitCode;

use crate::benchmark::energy as energy_bench;
use crate::benchmark::fleet::{self as fleet_bench, FleetBenchConfig};
#[cfg(feature = "plots")]
use crate::benchmark::suite::{run_suite, SuiteConfig};
use crate::benchmark::{self, BenchConfig};
use anyhow::Context;
use uav_aoi_planner::Strategy;

use crate::common::{emit, load_params, ModelArgs};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Comma-separated sizes M.
    #[arg(long, value_delimiter = ',', default_value = "10")]
    clusters: Vec<usize>,
    /// Instances per size.
    #[arg(long, default_value_t = 100)]
    instances: usize,
    #[arg(long, default_value_t = 1000)]
    seed: u64,
    /// Comma-separated strategies.
    #[arg(long, value_delimiter = ',', default_value = "exact,ls,ga,sa")]
    strategies: Vec<Strategy>,
    #[arg(long)]
    params_file: Option<PathBuf>,
    #[command(flatten)]
    model: ModelArgs,
    /// Missions in progress: every instance gets a UAV state anywhere in the area with up to
    /// this many packets on board (`gen --mid-mission-packets`); use a CSV of its own.
    #[arg(long)]
    mid_mission_packets: Option<u32>,
    /// Comma-separated energy budgets as fractions of each instance's unconstrained plan: runs
    /// the energy experiment instead (each strategy within the budget, its unconstrained tour
    /// cut where the battery runs out, `exact` for M <= 12), into a CSV of its own
    /// (results/energy.csv unless --csv says otherwise).
    #[arg(long, value_delimiter = ',')]
    energy_budget_fractions: Vec<f64>,
    /// The CSV of the energy experiment.
    #[arg(long, default_value = "results/energy.csv")]
    energy_csv: PathBuf,
    /// The CSV to append to; a (size, instance, strategy) already in it is not planned again,
    /// whatever model or parameters planned it, so give each model its own CSV.
    #[arg(long, default_value = "results/bench.csv")]
    csv: PathBuf,
    /// Comma-separated other `bench` CSVs (e.g. `ls` with a long time limit) whose rows count
    /// as candidates for each instance's best total AoI, the yardstick of every gap.
    #[arg(long, value_delimiter = ',')]
    reference: Vec<PathBuf>,
}

#[derive(clap::Args)]
pub struct BenchFleetArgs {
    /// Comma-separated fleet sizes K (UAVs, all at the base).
    #[arg(long, value_delimiter = ',', default_value = "2,3")]
    uavs: Vec<usize>,
    /// Comma-separated cluster counts M.
    #[arg(long, value_delimiter = ',', default_value = "8")]
    clusters: Vec<usize>,
    /// Instances per (K, M).
    #[arg(long, default_value_t = 20)]
    instances: usize,
    #[arg(long, default_value_t = 1000)]
    seed: u64,
    /// The single-UAV strategy that plans every UAV's share.
    #[arg(long, default_value = "ls")]
    strategy: Strategy,
    #[arg(long)]
    params_file: Option<PathBuf>,
    #[command(flatten)]
    model: ModelArgs,
    /// Comma-separated energy budgets, each UAV's as a fraction of what a UAV of the
    /// unbudgeted searched split spends on average: every allocation within each (rows of
    /// their own, with the share of the packets collected); none: no budgets.
    #[arg(long, value_delimiter = ',')]
    energy_budget_fractions: Vec<f64>,
    /// The CSV to append to.
    #[arg(long, default_value = "results/fleet.csv")]
    csv: PathBuf,
}

#[cfg(feature = "plots")]
#[derive(clap::Args)]
pub struct EvaluateArgs {
    #[arg(long, default_value = "results/paper")]
    out: PathBuf,
    #[arg(long, default_value_t = 100)]
    instances: usize,
    #[arg(long, default_value_t = 1000)]
    seed: u64,
    /// A few small instances through the whole pipeline (what CI runs).
    #[arg(long)]
    quick: bool,
    /// Only redraw the figures and tables from the CSVs in OUT, planning nothing.
    #[arg(long)]
    plots_only: bool,
    #[arg(long)]
    params_file: Option<PathBuf>,
    #[command(flatten)]
    model: ModelArgs,
}

/// Creates the folder a CSV is to be written into.
fn create_parent(csv: &std::path::Path) -> anyhow::Result<()> {
    if let Some(dir) = csv.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create", dir.display()))?;
    }
    Ok(())
}

pub fn bench(args: BenchArgs) -> anyhow::Result<ExitCode> {
    let mut params = load_params(args.params_file.as_deref())?;
    args.model.apply(&mut params);
    params.validate()?;
    if !args.energy_budget_fractions.is_empty() {
        let sizes = (args.clusters.as_slice(), args.instances, args.seed);
        let fractions = &args.energy_budget_fractions;
        return bench_energy(sizes, &args.strategies, fractions, &args.energy_csv, params);
    }
    create_parent(&args.csv)?;
    let config = BenchConfig {
        cluster_counts: args.clusters,
        instances: args.instances,
        seed: args.seed,
        strategies: args.strategies,
        params,
        node_count: None,
        mid_mission_packets: args.mid_mission_packets,
    };
    let mut reference = Vec::new();
    for path in &args.reference {
        if !path.exists() {
            anyhow::bail!("--reference {}: no such file", path.display());
        }
        reference.extend(benchmark::read_rows(path)?);
    }
    // The CSV keys rows by (size, instance, strategy) only: a row planned earlier with another
    // model or parameter file is kept, so say so before it silently stands in for a new plan.
    let earlier_rows = benchmark::read_rows(&args.csv)?.len();
    if earlier_rows > 0 {
        eprintln!(
            "bench: resuming {}: its {earlier_rows} rows are not planned again, whatever model or \
             parameters planned them (another --csv plans them afresh)",
            args.csv.display()
        );
    }
    let rows = benchmark::run(&config, &args.csv)?;
    emit(&benchmark::summary_table(&benchmark::summarize(
        &rows, &reference,
    )))?;
    Ok(ExitCode::SUCCESS)
}

/// Every `--energy-budget-fractions` value is a budget: finite and not negative.
fn check_budget_fractions(fractions: &[f64]) -> anyhow::Result<()> {
    for &fraction in fractions {
        anyhow::ensure!(
            fraction.is_finite() && fraction >= 0.0,
            "--energy-budget-fractions: {fraction} must be finite and >= 0"
        );
    }
    Ok(())
}

/// `bench --energy-budget-fractions`: each strategy within budgets against its cut tour, on
/// `sizes` (cluster counts, instances per size, first seed).
fn bench_energy(
    (clusters, instances, seed): (&[usize], usize, u64),
    strategies: &[Strategy],
    fractions: &[f64],
    csv: &std::path::Path,
    params: uav_aoi_planner::Params,
) -> anyhow::Result<ExitCode> {
    check_budget_fractions(fractions)?;
    create_parent(csv)?;
    let mut rows = Vec::new();
    for strategy in strategies.iter().filter(|s| **s != Strategy::Exact) {
        let config = energy_bench::EnergyBenchConfig {
            cluster_counts: clusters.to_vec(),
            instances,
            seed,
            budget_fractions: fractions.to_vec(),
            strategy: *strategy,
            params: params.clone(),
        };
        rows = energy_bench::run(&config, csv)?;
    }
    emit(&energy_bench::summary_table(&energy_bench::summarize(
        &rows,
    )))?;
    Ok(ExitCode::SUCCESS)
}

pub fn bench_fleet(args: BenchFleetArgs) -> anyhow::Result<ExitCode> {
    let mut params = load_params(args.params_file.as_deref())?;
    args.model.apply(&mut params);
    params.planner.strategy = args.strategy;
    params.validate()?;
    anyhow::ensure!(
        !args.uavs.contains(&0),
        "--uavs: a fleet has at least one UAV"
    );
    check_budget_fractions(&args.energy_budget_fractions)?;
    create_parent(&args.csv)?;
    let config = FleetBenchConfig {
        fleet_sizes: args.uavs,
        cluster_counts: args.clusters,
        instances: args.instances,
        seed: args.seed,
        params,
        budget_fractions: args.energy_budget_fractions,
    };
    let rows = fleet_bench::run(&config, &args.csv)?;
    emit(&fleet_bench::summary_table(&fleet_bench::summarize(&rows)))?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(feature = "plots")]
pub fn evaluate(args: EvaluateArgs) -> anyhow::Result<ExitCode> {
    let mut params = load_params(args.params_file.as_deref())?;
    args.model.apply(&mut params);
    params.validate()?;
    let suite = SuiteConfig {
        out: args.out,
        instances: args.instances,
        seed: args.seed,
        quick: args.quick,
        plots_only: args.plots_only,
        params,
    };
    run_suite(&suite)?;
    emit(&format!(
        "{}: figures and tables.md written\n",
        suite.out.display()
    ))?;
    Ok(ExitCode::SUCCESS)
}
