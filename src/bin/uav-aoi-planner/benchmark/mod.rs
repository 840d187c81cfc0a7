//! Strategy comparison on seeded test sets: every strategy plans every instance, one CSV row per
//! (size, instance, strategy), and a summary of mean AoI, gap to the best reference and time.
//!
//! Runs resume: rows already in the CSV are read back and not planned again. `suite` runs the
//! paper's section IV evaluation on top of this and `plots` draws it; `fleet` compares fleet
//! splits, `energy` plans within energy budgets.

pub mod energy;
pub mod fleet;
#[cfg(feature = "plots")]
pub mod plan_map;
#[cfg(feature = "plots")]
pub mod plots;
#[cfg(feature = "plots")]
pub mod suite;

use std::collections::{BTreeMap, HashSet};
use std::path::Path;

use anyhow::Context;

use uav_aoi_planner::instance::{Instance, InstanceDistribution};
use uav_aoi_planner::params::{Params, PlannerParams, Strategy};
use uav_aoi_planner::plan::{Plan, PlanStatus, Planner};
use uav_aoi_planner::progress::{Observer, Progress};

#[derive(Debug, Clone)]
pub struct BenchConfig {
    pub cluster_counts: Vec<usize>,
    pub instances: usize,
    pub seed: u64,
    pub strategies: Vec<Strategy>,
    pub params: Params,
    /// Every cluster gets this many nodes instead of a random count (paper Fig. 8).
    pub node_count: Option<u32>,
    /// Missions in progress: every instance gets a UAV state with up to this many packets on
    /// board (`InstanceDistribution::generate_mid_mission`).
    pub mid_mission_packets: Option<u32>,
}

/// One row of a benchmark CSV (`csv` + serde; the header names the fields).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BenchRow {
    pub clusters: usize,
    /// Instance i of a size is `gen --clusters M --seed (seed + i)`.
    pub instance_seed: u64,
    pub strategy: Strategy,
    pub total_aoi_s: f64,
    pub oldest_aoi_s: f64,
    pub effective_energy_j: f64,
    pub planning_time_s: f64,
    /// Total hover time of the tour (s), the hover share of the oldest packet's AoI; absent in
    /// CSVs written before the column existed.
    #[serde(default)]
    pub hover_time_s: Option<f64>,
}

/// Reads the rows of an earlier run; a missing file is an empty run.
pub fn read_rows(csv_path: &Path) -> anyhow::Result<Vec<BenchRow>> {
    read_csv(csv_path)
}

/// The rows of a CSV written by `append_csv`; a missing file has none.
fn read_csv<Row: serde::de::DeserializeOwned>(csv_path: &Path) -> anyhow::Result<Vec<Row>> {
    let file = match std::fs::File::open(csv_path) {
        Ok(file) => file,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(anyhow::anyhow!("{}: {e}", csv_path.display())),
    };
    csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(file)
        .deserialize()
        .map(|row| row.map_err(|e| anyhow::anyhow!("{}: {e}", csv_path.display())))
        .collect()
}

/// Plans every missing (size, instance, strategy) and appends it to `csv_path`; returns all rows.
/// `exact` is skipped on sizes above `exact_max_clusters`, which it would refuse.
pub fn run(config: &BenchConfig, csv_path: &Path) -> anyhow::Result<Vec<BenchRow>> {
    let mut rows = read_rows(csv_path)?;
    let done: HashSet<(usize, u64, Strategy)> = rows
        .iter()
        .map(|r| (r.clusters, r.instance_seed, r.strategy))
        .collect();
    let mut csv = append_csv(csv_path)?;
    let planners: Vec<Planner> = config
        .strategies
        .iter()
        .map(|strategy| {
            Planner::new(Params {
                planner: PlannerParams {
                    strategy: *strategy,
                    ..config.params.planner.clone()
                },
                ..config.params.clone()
            })
        })
        .collect::<Result<_, _>>()?;
    let total = config.cluster_counts.len() * config.instances * planners.len();
    let progress = Progress::stderr("bench", total as u64);
    let distribution = InstanceDistribution {
        fixed_node_count: config.node_count,
        ..InstanceDistribution::default()
    };
    for &clusters in &config.cluster_counts {
        for i in 0..config.instances as u64 {
            let instance_seed = config.seed + i;
            let instance = match config.mid_mission_packets {
                Some(packets) => {
                    distribution.generate_mid_mission(clusters, packets, instance_seed)
                }
                None => distribution.generate(clusters, instance_seed),
            };
            for planner in &planners {
                progress.inc(1);
                let refused = planner.strategy() == Strategy::Exact
                    && clusters > config.params.planner.exact_max_clusters as usize;
                if refused || done.contains(&(clusters, instance_seed, planner.strategy())) {
                    continue;
                }
                progress.set_message(format!("M={clusters} {}", planner.strategy()));
                let plan = plan_single(planner, &instance)?;
                anyhow::ensure!(
                    plan.status == PlanStatus::Ok,
                    "M={clusters} seed {instance_seed}: {:?}",
                    plan.reason
                );
                let row = BenchRow {
                    clusters,
                    instance_seed,
                    strategy: planner.strategy(),
                    total_aoi_s: plan.total_aoi,
                    oldest_aoi_s: plan.oldest_aoi,
                    effective_energy_j: plan.effective_energy,
                    planning_time_s: plan.planning_time,
                    hover_time_s: Some(plan.waypoints.iter().map(|w| w.hover_duration).sum()),
                };
                csv.serialize(&row)?;
                csv.flush()?;
                rows.push(row);
            }
        }
    }
    progress.finish();
    Ok(rows)
}

/// A CSV writer that appends to `csv_path`; the header goes into a new (empty) file only.
/// `planner`'s plan of `instance`, which has one UAV, as every instance a benchmark draws.
pub(crate) fn plan_single(planner: &Planner, instance: &Instance) -> anyhow::Result<Plan> {
    let plan = planner.plan(instance, &Progress::hidden())?;
    plan.into_single().context("a drawn instance has one UAV")
}

fn append_csv(csv_path: &Path) -> anyhow::Result<csv::Writer<std::fs::File>> {
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(csv_path)
        .map_err(|e| anyhow::anyhow!("{}: {e}", csv_path.display()))?;
    let empty = file.metadata()?.len() == 0;
    Ok(csv::WriterBuilder::new()
        .has_headers(empty)
        .from_writer(file))
}

#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub clusters: usize,
    pub strategy: Strategy,
    pub instances: usize,
    pub mean_total_aoi_s: f64,
    /// Mean and largest relative excess over the best strategy on the same instance (%).
    pub mean_gap_percent: f64,
    pub max_gap_percent: f64,
    pub mean_planning_time_s: f64,
}

/// Per size and strategy, the gap of each instance to the best total AoI any strategy found
/// on it (the optimum wherever `exact` ran), the `reference` rows (e.g. a long `ls` run)
/// included; those are not summarised themselves.
pub fn summarize(rows: &[BenchRow], reference: &[BenchRow]) -> Vec<Summary> {
    let best = best_per_instance(rows.iter().chain(reference), |r| r.total_aoi_s);
    let mut groups: BTreeMap<(usize, usize), Vec<&BenchRow>> = BTreeMap::new();
    for row in rows {
        let rank = Strategy::ALL
            .iter()
            .position(|s| *s == row.strategy)
            .unwrap_or(usize::MAX);
        groups.entry((row.clusters, rank)).or_default().push(row);
    }
    groups
        .into_values()
        .map(|group| {
            let n = group.len() as f64;
            let gaps: Vec<f64> = group
                .iter()
                .map(|r| 100.0 * (r.total_aoi_s / best[&(r.clusters, r.instance_seed)] - 1.0))
                .collect();
            Summary {
                clusters: group[0].clusters,
                strategy: group[0].strategy,
                instances: group.len(),
                mean_total_aoi_s: group.iter().map(|r| r.total_aoi_s).sum::<f64>() / n,
                mean_gap_percent: gaps.iter().sum::<f64>() / n,
                max_gap_percent: gaps.iter().copied().fold(0.0, f64::max),
                mean_planning_time_s: group.iter().map(|r| r.planning_time_s).sum::<f64>() / n,
            }
        })
        .collect()
}

/// The lowest `value` (e.g. the total AoI) of each (size, instance seed) among `rows`.
pub(crate) fn best_per_instance<'a>(
    rows: impl Iterator<Item = &'a BenchRow>,
    value: impl Fn(&BenchRow) -> f64,
) -> BTreeMap<(usize, u64), f64> {
    let mut best: BTreeMap<(usize, u64), f64> = BTreeMap::new();
    for row in rows {
        let entry = best
            .entry((row.clusters, row.instance_seed))
            .or_insert(f64::INFINITY);
        *entry = entry.min(value(row));
    }
    best
}

/// The summary as a Markdown table.
pub fn summary_table(summaries: &[Summary]) -> String {
    let mut table = String::from(
        "| M | strategy | instances | mean total AoI (s) | mean gap to best (%) | max gap (%) | mean time (s) |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for s in summaries {
        table.push_str(&format!(
            "| {} | {} | {} | {:.1} | {:.3} | {:.3} | {:.4} |\n",
            s.clusters,
            s.strategy,
            s.instances,
            s.mean_total_aoi_s,
            s.mean_gap_percent,
            s.max_gap_percent,
            s.mean_planning_time_s
        ));
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_resume_and_exact_is_never_beaten() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("bench.csv");
        let config = BenchConfig {
            cluster_counts: vec![5, 7],
            instances: 3,
            seed: 40,
            strategies: Strategy::built(),
            params: Params {
                planner: PlannerParams {
                    ga_iterations: 300,
                    ls_max_stall: 30,
                    ..PlannerParams::default()
                },
                ..Params::default()
            },
            node_count: None,
            mid_mission_packets: None,
        };
        let rows = run(&config, &csv).unwrap();
        assert_eq!(rows.len(), 2 * 3 * Strategy::built().len());
        assert_eq!(read_rows(&csv).unwrap(), rows);
        // A second run finds everything done and plans nothing.
        assert_eq!(run(&config, &csv).unwrap(), rows);
        assert_eq!(read_rows(&csv).unwrap().len(), rows.len());
        for summary in summarize(&rows, &[]) {
            if summary.strategy == Strategy::Exact {
                assert!(summary.max_gap_percent < 1e-9);
            }
            assert!(summary.mean_gap_percent >= 0.0);
        }
        assert!(summary_table(&summarize(&rows, &[])).contains("| 7 | ga | 3 |"));
        // A reference that beats every strategy on an instance sets every gap there.
        let mut reference = rows[0].clone();
        reference.total_aoi_s /= 2.0;
        let (clusters, strategy) = (rows[0].clusters, rows[0].strategy);
        let against = summarize(&rows, &[reference]);
        let summary = against
            .iter()
            .find(|s| s.clusters == clusters && s.strategy == strategy)
            .unwrap();
        assert!(summary.max_gap_percent >= 100.0 - 1e-9);
    }
}
