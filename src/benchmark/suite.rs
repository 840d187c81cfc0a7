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
//!
//! `--quick` runs the same pipeline on a few small instances (CI), and every run checks that
//! `exact` is never beaten where it ran.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::plots::{write_chart, Chart, Series, SeriesPoint};
use super::{run, BenchConfig, BenchRow};
use crate::params::Params;
use crate::params::Strategy;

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

const SNR_THRESHOLDS_DB: [f64; 3] = [10.0, 20.0, 30.0];

/// The paper's SNR study gives every cluster 20 nodes.
const SNR_SWEEP_NODE_COUNT: u32 = 20;

struct Sizes {
    main: Vec<usize>,
    small: Vec<usize>,
    node_sweep_clusters: usize,
    node_counts: Vec<u32>,
}

impl Sizes {
    fn for_suite(quick: bool) -> Self {
        if quick {
            Self {
                main: vec![5, 6, 7],
                small: vec![4],
                node_sweep_clusters: 6,
                node_counts: vec![5, 30],
            }
        } else {
            Self {
                main: (10..=45).step_by(5).collect(),
                small: vec![6, 8, 12],
                node_sweep_clusters: 20,
                node_counts: (5..=30).step_by(5).collect(),
            }
        }
    }
}

/// Runs (or resumes) every experiment, then writes the figures and `tables.md` into `out`.
pub fn run_suite(suite: &SuiteConfig) -> anyhow::Result<()> {
    std::fs::create_dir_all(&suite.out)
        .map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", suite.out.display()))?;
    let sizes = Sizes::for_suite(suite.quick);
    let bench =
        |name: &str, clusters: Vec<usize>, strategies: &[Strategy], params: Params, node_count| {
            let config = BenchConfig {
                cluster_counts: clusters,
                instances: suite.instances,
                seed: suite.seed,
                strategies: strategies.to_vec(),
                params,
                node_count,
            };
            let csv = suite.out.join(format!("{name}.csv"));
            if suite.plots_only {
                super::read_rows(&csv)
            } else {
                run(&config, &csv)
            }
        };
    let mut by_snr = Vec::new();
    for threshold in SNR_THRESHOLDS_DB {
        let params = Params {
            snr_threshold_db: threshold,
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
    write_figures(&suite.out, &main, &by_snr, &by_nodes)?;
    let tables = tables(
        suite,
        &main,
        &small,
        &by_snr,
        &by_nodes,
        sizes.node_sweep_clusters,
    );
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

/// Mean and standard deviation.
fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, variance.sqrt())
}

/// Per strategy, the values of `value` grouped by size, in `Strategy::ALL` order.
fn by_strategy_and_size(
    rows: &[BenchRow],
    value: impl Fn(&BenchRow) -> Option<f64>,
) -> Vec<(Strategy, BTreeMap<usize, Vec<f64>>)> {
    Strategy::ALL
        .iter()
        .filter_map(|&strategy| {
            let mut sizes: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
            for row in rows.iter().filter(|r| r.strategy == strategy) {
                if let Some(v) = value(row) {
                    sizes.entry(row.clusters).or_default().push(v);
                }
            }
            (!sizes.is_empty()).then_some((strategy, sizes))
        })
        .collect()
}

fn series_of(name: String, groups: &BTreeMap<usize, Vec<f64>>) -> Series {
    Series {
        name,
        points: groups
            .iter()
            .map(|(&x, values)| {
                let (mean, std) = mean_std(values);
                SeriesPoint {
                    x: x as f64,
                    mean,
                    low: mean - std,
                    high: mean + std,
                }
            })
            .collect(),
    }
}

/// The value of each row relative to `sampling` on the same instance.
fn relative_to_sampling(
    rows: &[BenchRow],
    value: impl Fn(&BenchRow) -> f64,
) -> impl Fn(&BenchRow) -> Option<f64> {
    let reference: BTreeMap<(usize, u64), f64> = rows
        .iter()
        .filter(|r| r.strategy == Strategy::Sampling)
        .map(|r| ((r.clusters, r.instance_seed), value(r)))
        .collect();
    move |row| {
        reference
            .get(&(row.clusters, row.instance_seed))
            .map(|reference| value(row) / reference)
    }
}

fn hover_share(row: &BenchRow) -> Option<f64> {
    row.hover_time_s.map(|hover| hover / row.oldest_aoi_s)
}

fn write_figures(
    out: &Path,
    main: &[BenchRow],
    by_snr: &[(f64, Vec<BenchRow>)],
    by_nodes: &[(u32, Vec<BenchRow>)],
) -> anyhow::Result<()> {
    let per_strategy = |value: &dyn Fn(&BenchRow) -> Option<f64>| -> Vec<Series> {
        by_strategy_and_size(main, value)
            .iter()
            .map(|(strategy, groups)| series_of(strategy.to_string(), groups))
            .collect()
    };
    let figures = [
        (
            "fig5a_total_aoi",
            "Total AoI (mean +- std)",
            "total AoI (s)",
            per_strategy(&|r| Some(r.total_aoi_s)),
        ),
        (
            "fig5b_oldest_aoi",
            "AoI of the oldest packet",
            "oldest packet AoI (s)",
            per_strategy(&|r| Some(r.oldest_aoi_s)),
        ),
        (
            "fig6_energy_vs_sampling",
            "Effective energy relative to sampling",
            "energy / energy of sampling",
            per_strategy(&relative_to_sampling(main, |r| r.effective_energy_j)),
        ),
    ];
    for (stem, title, y_label, series) in figures {
        write_chart(
            &out.join(stem),
            &Chart {
                title,
                x_label: "clusters M",
                y_label,
                series,
            },
        )?;
    }
    let sampling_per_snr = |value: &dyn Fn(&BenchRow) -> Option<f64>| -> Vec<Series> {
        by_snr
            .iter()
            .filter_map(|(threshold, rows)| {
                let groups = by_strategy_and_size(rows, value)
                    .into_iter()
                    .find(|(strategy, _)| *strategy == Strategy::Sampling)?;
                Some(series_of(format!("sampling, {threshold} dB"), &groups.1))
            })
            .collect()
    };
    write_chart(
        &out.join("fig7a_snr_total_aoi"),
        &Chart {
            title: "Total AoI of sampling per SNR threshold",
            x_label: "clusters M",
            y_label: "total AoI (s)",
            series: sampling_per_snr(&|r| Some(r.total_aoi_s)),
        },
    )?;
    write_chart(
        &out.join("fig7b_snr_hover_share"),
        &Chart {
            title: "Hover share of the oldest packet's AoI (sampling)",
            x_label: "clusters M",
            y_label: "hover time / oldest packet AoI",
            series: sampling_per_snr(&hover_share),
        },
    )?;
    let node_series: Vec<Series> = NODE_SWEEP_STRATEGIES
        .iter()
        .map(|&strategy| {
            let groups: BTreeMap<usize, Vec<f64>> = by_nodes
                .iter()
                .map(|(nodes, rows)| {
                    let values = rows
                        .iter()
                        .filter(|r| r.strategy == strategy)
                        .map(|r| r.total_aoi_s)
                        .collect();
                    (*nodes as usize, values)
                })
                .filter(|(_, values): &(usize, Vec<f64>)| !values.is_empty())
                .collect();
            series_of(strategy.to_string(), &groups)
        })
        .filter(|series| !series.points.is_empty())
        .collect();
    write_chart(
        &out.join("fig8_cluster_size"),
        &Chart {
            title: "Total AoI vs nodes per cluster",
            x_label: "nodes per cluster N",
            y_label: "total AoI (s)",
            series: node_series,
        },
    )
}

/// A Markdown table: one row per size, one column per strategy, each cell `cell(values)`.
fn size_table(
    groups: &[(Strategy, BTreeMap<usize, Vec<f64>>)],
    first_column: &str,
    cell: impl Fn(&[f64]) -> String,
) -> String {
    let sizes: std::collections::BTreeSet<usize> =
        groups.iter().flat_map(|(_, g)| g.keys().copied()).collect();
    let mut table = format!("| {first_column} |");
    for (strategy, _) in groups {
        let _ = write!(table, " {strategy} |");
    }
    table.push_str("\n|---|");
    table.push_str(&"---|".repeat(groups.len()));
    table.push('\n');
    for size in sizes {
        let _ = write!(table, "| {size} |");
        for (_, g) in groups {
            let text = g.get(&size).map(|v| cell(v)).unwrap_or_else(|| "-".into());
            let _ = write!(table, " {text} |");
        }
        table.push('\n');
    }
    table
}

fn mean_cell(values: &[f64]) -> String {
    let (mean, std) = mean_std(values);
    format!("{mean:.0} +- {std:.0}")
}

fn tables(
    suite: &SuiteConfig,
    main: &[BenchRow],
    small: &[BenchRow],
    by_snr: &[(f64, Vec<BenchRow>)],
    by_nodes: &[(u32, Vec<BenchRow>)],
    node_sweep_clusters: usize,
) -> String {
    let mut text = format!(
        "# Evaluation tables\n\nWritten by `uav-aoi-planner evaluate --out {} --instances {} --seed {}{}`; \
         instance i of size M is `gen --clusters M --seed ({} + i)`. Mean +- standard deviation \
         over the instances.\n\n",
        suite.out.display(),
        suite.instances,
        suite.seed,
        if suite.quick { " --quick" } else { "" },
        suite.seed
    );
    text.push_str("## Total AoI (s), Fig. 5a\n\n");
    text.push_str(&size_table(
        &by_strategy_and_size(main, |r| Some(r.total_aoi_s)),
        "M",
        mean_cell,
    ));
    text.push_str("\n## Total AoI relative to sampling (mean of per-instance ratios)\n\n");
    let ratio = relative_to_sampling(main, |r| r.total_aoi_s);
    text.push_str(&size_table(&by_strategy_and_size(main, &ratio), "M", |v| {
        format!("{:.4}", mean_std(v).0)
    }));
    text.push_str("\n## Oldest packet AoI (s), Fig. 5b\n\n");
    text.push_str(&size_table(
        &by_strategy_and_size(main, |r| Some(r.oldest_aoi_s)),
        "M",
        mean_cell,
    ));
    text.push_str("\n## Effective energy relative to sampling, Fig. 6\n\n");
    let energy = relative_to_sampling(main, |r| r.effective_energy_j);
    text.push_str(&size_table(
        &by_strategy_and_size(main, &energy),
        "M",
        |v| format!("{:.4}", mean_std(v).0),
    ));
    text.push_str("\n## Running time per instance (s), Table II\n\n");
    text.push_str(&size_table(
        &by_strategy_and_size(main, |r| Some(r.planning_time_s)),
        "M",
        |v| format!("{:.4}", mean_std(v).0),
    ));
    text.push_str("\n## Gap to the optimum (`exact`), mean / max (%)\n\n");
    let with_exact: Vec<BenchRow> = small
        .iter()
        .chain(main.iter())
        .filter(|r| r.clusters <= suite.params.exact_max_clusters as usize)
        .cloned()
        .collect();
    let optimum: BTreeMap<(usize, u64), f64> = with_exact
        .iter()
        .filter(|r| r.strategy == Strategy::Exact)
        .map(|r| ((r.clusters, r.instance_seed), r.total_aoi_s))
        .collect();
    let gap = |r: &BenchRow| {
        optimum
            .get(&(r.clusters, r.instance_seed))
            .map(|best| 100.0 * (r.total_aoi_s / best - 1.0))
    };
    text.push_str(&size_table(
        &by_strategy_and_size(&with_exact, gap),
        "M",
        |v| {
            format!(
                "{:.3} / {:.3}",
                mean_std(v).0,
                v.iter().copied().fold(0.0, f64::max)
            )
        },
    ));
    for (threshold, rows) in by_snr {
        let _ = write!(
            text,
            "\n## SNR threshold {threshold} dB, Fig. 7: total AoI (s)\n\n"
        );
        text.push_str(&size_table(
            &by_strategy_and_size(rows, |r| Some(r.total_aoi_s)),
            "M",
            mean_cell,
        ));
        let _ = write!(
            text,
            "\nHover share of the oldest packet's AoI at {threshold} dB:\n\n"
        );
        text.push_str(&size_table(
            &by_strategy_and_size(rows, hover_share),
            "M",
            |v| format!("{:.3}", mean_std(v).0),
        ));
    }
    let _ = write!(
        text,
        "\n## Nodes per cluster at M = {node_sweep_clusters}, Fig. 8: total AoI (s)\n\n"
    );
    let node_rows: Vec<BenchRow> = by_nodes
        .iter()
        .flat_map(|(nodes, rows)| {
            rows.iter().map(|r| BenchRow {
                clusters: *nodes as usize,
                ..r.clone()
            })
        })
        .collect();
    text.push_str(&size_table(
        &by_strategy_and_size(&node_rows, |r| Some(r.total_aoi_s)),
        "N",
        mean_cell,
    ));
    text
}
