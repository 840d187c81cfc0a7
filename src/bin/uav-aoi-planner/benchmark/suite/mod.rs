//! The paper's section IV evaluation, re-run with this project's numbers: every experiment is a
//! resumable benchmark CSV in the output folder, and the figures (SVG + PNG) and `tables.md` are
//! drawn from those CSVs.
//!
//! - `main.csv`: every strategy for M = 10, 15, ..., 45 (`exact` where M <= exact_max_clusters):
//!   Fig. 5a (total AoI), Fig. 5b (oldest packet), Fig. 6 (effective energy relative to
//!   `sampling`), Table II (running time).
//! - `small.csv`: every strategy for M = 6, 8, 12 with `exact`: with M = 10 of `main.csv`, the
//!   optimality gaps the paper does not report.
//! - `snr_10db.csv`, `snr_20db.csv`, `snr_30db.csv`: Fig. 7, total AoI and the hover share of the
//!   oldest packet's AoI per SNR threshold, every cluster of 20 nodes as in the paper.
//! - `nodes_N.csv`: M = 20 with every cluster of N nodes, N = 5, ..., 30: Fig. 8.
//! - `fleet.csv`: K = 1..4 UAVs at the base, M = 20, 60, 100, the fleet search against the
//!   equal-count sweep (each share planned by `ls`), 10 instances each: Fig. 9 and its table
//!   (not in the paper, which plans one UAV).
//!
//! - `scale.csv`: M = 45, 60, 100, 150, 200 (20 instances, 10 at 150, 3 at 200), the default
//!   `reconstruct` against `ls`, `greedy`, `sampling`, `ga`, `sa` and `ptr-sampling`;
//!   `scale_reference.csv`: `ls` with 30 s per instance on the same instances, the reference
//!   every gap of `scale.csv` is measured against (with the best of the other rows): Fig. 10
//!   (total AoI relative to the best known tour), Fig. 10b (time), their table.
//!
//! - `energy.csv`: M = 10, 20, 45, 100 (10 instances each), budgets of 50, 70 and 90 % of the
//!   default's unconstrained plan's energy: the default within the budget against its
//!   unconstrained tour cut where the battery runs out, and `exact` where it runs: Fig. 11 and
//!   its table (not in the paper).
//!
//! `--quick` runs the same pipeline on a few small instances (CI), and every run checks that
//! `exact` is never beaten where it ran.

mod aggregate;
mod figures;
mod tables;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use self::figures::{write_energy_figure, write_figures, write_scale_figures};
use self::tables::tables;
use super::energy::{self as energy_bench, EnergyBenchConfig, EnergyMethod, EnergyRow};
use super::fleet::{FleetBenchConfig, FleetBenchRow};
use super::plots::{write_chart, Chart, Series, SeriesPoint};
use super::{run, BenchConfig, BenchRow};
use uav_aoi_planner::params::{ModelParams, Params, PlannerParams, Strategy};

pub struct SuiteConfig {
    pub out: PathBuf,
    pub instances: usize,
    pub seed: u64,
    pub quick: bool,
    /// Draw the figures and tables from the CSVs as they are, planning nothing (for a partial or
    /// interrupted run).
    pub plots_only: bool,
    pub params: Params,
}

/// The SNR sweep: the paper's Fig. 7 shows `sampling` only; `greedy` is added (it costs
/// nothing), the baselines are left out (they would cost most of the sweep's time).
const SNR_SWEEP_STRATEGIES: [Strategy; 2] = [Strategy::Greedy, Strategy::Sampling];

/// The cluster-size sweep: the paper's Fig. 8 compares `sampling` with `ga` and `sa`.
const NODE_SWEEP_STRATEGIES: [Strategy; 5] = [
    Strategy::Greedy,
    Strategy::Sampling,
    Strategy::Genetic,
    Strategy::SimulatedAnnealing,
    Strategy::LocalSearch,
];

/// The reference `ls` of the scale experiment stops at its time limit, not by stalling.
const SCALE_REFERENCE_MAX_STALL: u32 = 100_000;

const SNR_THRESHOLDS_DB: [f64; 3] = [10.0, 20.0, 30.0];

/// The paper's SNR study gives every cluster 20 nodes.
const SNR_SWEEP_NODE_COUNT: u32 = 20;

/// The scale experiment: the default against the classical and learned strategies.
const SCALE_STRATEGIES: [Strategy; 7] = [
    Strategy::Reconstruct,
    Strategy::LocalSearch,
    Strategy::Greedy,
    Strategy::Sampling,
    Strategy::Genetic,
    Strategy::SimulatedAnnealing,
    Strategy::PointerSampling,
];

struct Sizes {
    main: Vec<usize>,
    /// The scale experiment's sizes with their instance counts.
    scale: Vec<(usize, usize)>,
    /// `ls`'s time limit for the scale experiment's reference (s).
    scale_reference_time_limit_s: f64,
    small: Vec<usize>,
    node_sweep_clusters: usize,
    node_counts: Vec<u32>,
    fleet_uavs: Vec<usize>,
    fleet_clusters: Vec<usize>,
    /// At most this many instances per (K, M) of the fleet experiment.
    fleet_instances: usize,
    energy_clusters: Vec<usize>,
    energy_budget_fractions: Vec<f64>,
    /// At most this many instances per size of the energy experiment.
    energy_instances: usize,
}

impl Sizes {
    fn for_suite(quick: bool) -> Self {
        if quick {
            Self {
                main: vec![5, 6, 7],
                scale: vec![(8, 1), (10, 1)],
                scale_reference_time_limit_s: 0.2,
                small: vec![4],
                node_sweep_clusters: 6,
                node_counts: vec![5, 30],
                fleet_uavs: vec![1, 2],
                fleet_clusters: vec![6],
                fleet_instances: 1,
                energy_clusters: vec![6],
                energy_budget_fractions: vec![0.6],
                energy_instances: 1,
            }
        } else {
            Self {
                main: (10..=45).step_by(5).collect(),
                scale: vec![(45, 20), (60, 20), (100, 20), (150, 10), (200, 3)],
                scale_reference_time_limit_s: 30.0,
                small: vec![6, 8, 12],
                node_sweep_clusters: 20,
                node_counts: (5..=30).step_by(5).collect(),
                fleet_uavs: vec![1, 2, 3, 4],
                fleet_clusters: vec![20, 60, 100],
                fleet_instances: 10,
                energy_clusters: vec![10, 20, 45, 100],
                energy_budget_fractions: vec![0.5, 0.7, 0.9],
                energy_instances: 10,
            }
        }
    }
}

/// Runs (or resumes) every experiment, then writes the figures and `tables.md` into `out`.
// Long because it is the evaluation's script: the experiments of the paper's section IV one
// after another, each resumable from its CSV.
pub fn run_suite(suite: &SuiteConfig) -> anyhow::Result<()> {
    std::fs::create_dir_all(&suite.out)
        .map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", suite.out.display()))?;
    let sizes = Sizes::for_suite(suite.quick);
    let bench_of = |name: &str,
                    clusters: Vec<usize>,
                    instances: usize,
                    strategies: &[Strategy],
                    params: Params,
                    node_count| {
        let config = BenchConfig {
            cluster_counts: clusters,
            instances,
            seed: suite.seed,
            strategies: strategies.to_vec(),
            params,
            node_count,
            mid_mission_packets: None,
        };
        let csv = suite.out.join(format!("{name}.csv"));
        if suite.plots_only {
            super::read_rows(&csv)
        } else {
            run(&config, &csv)
        }
    };
    let bench = |name: &str, clusters, strategies: &[Strategy], params, node_count| {
        bench_of(
            name,
            clusters,
            suite.instances,
            strategies,
            params,
            node_count,
        )
    };
    let mut by_snr = Vec::new();
    for threshold in SNR_THRESHOLDS_DB {
        let params = Params {
            model: ModelParams {
                snr_threshold_db: threshold,
                ..suite.params.model.clone()
            },
            ..suite.params.clone()
        };
        let rows = bench(
            &format!("snr_{threshold}db"),
            sizes.main.clone(),
            &SNR_SWEEP_STRATEGIES,
            params,
            Some(SNR_SWEEP_NODE_COUNT),
        )?;
        by_snr.push((threshold, rows));
    }
    let mut by_nodes = Vec::new();
    for &nodes in &sizes.node_counts {
        let rows = bench(
            &format!("nodes_{nodes}"),
            vec![sizes.node_sweep_clusters],
            &NODE_SWEEP_STRATEGIES,
            suite.params.clone(),
            Some(nodes),
        )?;
        by_nodes.push((nodes, rows));
    }
    let main = bench(
        "main",
        sizes.main.clone(),
        &Strategy::ALL,
        suite.params.clone(),
        None,
    )?;
    let small = bench(
        "small",
        sizes.small.clone(),
        &Strategy::ALL,
        suite.params.clone(),
        None,
    )?;
    check_exact_is_never_beaten(main.iter().chain(&small))?;
    let reference_params = Params {
        planner: PlannerParams {
            ls_time_limit_s: sizes.scale_reference_time_limit_s,
            ls_max_stall: SCALE_REFERENCE_MAX_STALL,
            ..suite.params.planner.clone()
        },
        ..suite.params.clone()
    };
    let (mut scale, mut scale_reference) = (Vec::new(), Vec::new());
    for &(clusters, instances) in &sizes.scale {
        let instances = instances.min(suite.instances);
        // One size at a time, so each has its own instance count; `bench` resumes per row.
        scale = bench_of(
            "scale",
            vec![clusters],
            instances,
            &SCALE_STRATEGIES,
            suite.params.clone(),
            None,
        )?;
        scale_reference = bench_of(
            "scale_reference",
            vec![clusters],
            instances,
            &[Strategy::LocalSearch],
            reference_params.clone(),
            None,
        )?;
    }
    let fleet_config = FleetBenchConfig {
        fleet_sizes: sizes.fleet_uavs.clone(),
        cluster_counts: sizes.fleet_clusters.clone(),
        instances: suite.instances.min(sizes.fleet_instances),
        seed: suite.seed,
        params: Params {
            planner: PlannerParams {
                strategy: Strategy::LocalSearch,
                ..suite.params.planner.clone()
            },
            ..suite.params.clone()
        },
        budget_fractions: Vec::new(),
    };
    let fleet_csv = suite.out.join("fleet.csv");
    let fleet = match suite.plots_only {
        true => super::read_csv(&fleet_csv)?,
        false => super::fleet::run(&fleet_config, &fleet_csv)?,
    };
    let energy_config = EnergyBenchConfig {
        cluster_counts: sizes.energy_clusters.clone(),
        instances: suite.instances.min(sizes.energy_instances),
        seed: suite.seed,
        budget_fractions: sizes.energy_budget_fractions.clone(),
        strategy: suite.params.planner.strategy,
        params: suite.params.clone(),
    };
    let energy_csv = suite.out.join("energy.csv");
    let energy = match suite.plots_only {
        true => super::read_csv(&energy_csv)?,
        false => energy_bench::run(&energy_config, &energy_csv)?,
    };
    write_energy_figure(&suite.out, &energy)?;
    write_figures(&suite.out, &main, &by_snr, &by_nodes, &fleet)?;
    write_scale_figures(&suite.out, &scale, &scale_reference)?;
    let mut tables = tables(
        suite,
        &main,
        &small,
        &by_snr,
        &by_nodes,
        sizes.node_sweep_clusters,
    );
    tables.push_str(
        "\n## A fleet of K UAVs at the base: the search against the equal-count sweep (each share \
         planned by `ls`), Fig. 9\n\n",
    );
    tables.push_str(&super::fleet::summary_table(&super::fleet::summarize(
        &fleet,
    )));
    tables.push_str(&format!(
        "\n## Every size: the default against every strategy, gaps to the best known tour \
         (`ls` with {} s included), Fig. 10\n\n",
        sizes.scale_reference_time_limit_s
    ));
    tables.push_str(&super::summary_table(&super::summarize(
        &scale,
        &scale_reference,
    )));
    tables.push_str(
        "\n## Energy budgets: the default within a budget against its unconstrained tour cut where \
         the battery runs out, Fig. 11\n\n",
    );
    tables.push_str(&energy_bench::summary_table(&energy_bench::summarize(
        &energy,
    )));
    let path = suite.out.join("tables.md");
    std::fs::write(&path, tables).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// Where `exact` ran, no strategy may find a lower total AoI on the same instance.
fn check_exact_is_never_beaten<'a>(
    rows: impl Iterator<Item = &'a BenchRow> + Clone,
) -> anyhow::Result<()> {
    let optimum: BTreeMap<(usize, u64), f64> = rows
        .clone()
        .filter(|r| r.strategy == Strategy::Exact)
        .map(|r| ((r.clusters, r.instance_seed), r.total_aoi_s))
        .collect();
    for row in rows {
        if let Some(&best) = optimum.get(&(row.clusters, row.instance_seed)) {
            anyhow::ensure!(
                row.total_aoi_s >= best * (1.0 - 1e-9),
                "M={} seed {}: {} found {} s, below the optimum {} s of exact",
                row.clusters,
                row.instance_seed,
                row.strategy,
                row.total_aoi_s,
                best
            );
        }
    }
    Ok(())
}
