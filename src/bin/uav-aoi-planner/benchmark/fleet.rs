//! The fleet experiment: K UAVs at the base, M clusters from the paper's generator, every
//! allocation (search, the sweep baseline, and the exact optimum where M is small enough) with
//! one single-UAV strategy, without energy budgets or with each UAV's budget a fraction of what
//! a UAV of the unbudgeted searched split spends on average; one CSV row per (K, M, instance,
//! budget, allocation), resumable like `run`. The summary gives each allocation's share of the
//! packets collected, its mean fleet total AoI, its gain over the sweep and its gap to the
//! optimum.

use std::collections::{BTreeMap, HashSet};
use std::path::Path;

use uav_aoi_planner::instance::{FleetUav, Instance, InstanceDistribution};
use uav_aoi_planner::params::{Params, Strategy};
use uav_aoi_planner::plan::fleet::exact::MAX_EXACT_FLEET_CLUSTERS;
use uav_aoi_planner::plan::fleet::Allocation;
use uav_aoi_planner::plan::PlanStatus;
use uav_aoi_planner::plan::Planner;
use uav_aoi_planner::progress::{Observer, Progress};

#[derive(Debug, Clone)]
pub struct FleetBenchConfig {
    pub fleet_sizes: Vec<usize>,
    pub cluster_counts: Vec<usize>,
    pub instances: usize,
    pub seed: u64,
    /// The single-UAV strategy that plans every share.
    pub params: Params,
    /// Each UAV's energy budget as a fraction of the mean energy per UAV of the unbudgeted
    /// searched split; empty: no budgets.
    pub budget_fractions: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FleetBenchRow {
    pub uavs: usize,
    pub clusters: usize,
    pub instance_seed: u64,
    pub allocation: String,
    pub strategy: Strategy,
    pub total_aoi_s: f64,
    pub planning_time_s: f64,
    /// Each UAV's budget as a fraction (`FleetBenchConfig::budget_fractions`); none: no budget
    /// (and in the rows of files written before budgets).
    #[serde(default)]
    pub budget_fraction: Option<f64>,
    /// The share of the instance's packets the fleet collects (%; none in older files: all).
    #[serde(default)]
    pub packets_collected_percent: Option<f64>,
}

/// A row's key: (K, M, instance, budget fraction's bits, allocation).
type RowKey = (usize, usize, u64, Option<u64>, String);

fn key_of(row: &FleetBenchRow) -> RowKey {
    (
        row.uavs,
        row.clusters,
        row.instance_seed,
        row.budget_fraction.map(f64::to_bits),
        row.allocation.clone(),
    )
}

/// Instance `seed` of `clusters` clusters (the default distribution) for a fleet of `uavs`
/// UAVs named `uav1`, `uav2`, ..., every one at the base with no budget.
fn fleet_instance(uavs: usize, clusters: usize, seed: u64) -> Instance {
    let mut instance = InstanceDistribution::default().generate(clusters, seed);
    let fleet = (1..=uavs).map(|k| FleetUav {
        id: format!("uav{k}"),
        ..FleetUav::default()
    });
    instance.uavs = Some(fleet.collect());
    instance
}

/// `instance` with every UAV's budget `fraction` of what a UAV spends on average without
/// budgets (`mean_energy_j`, planned at the first call for the instance).
fn with_budgets(
    planner: &mut Planner,
    instance: &Instance,
    fraction: f64,
    mean_energy_j: &mut Option<f64>,
) -> anyhow::Result<Instance> {
    let mean_j = match *mean_energy_j {
        Some(mean_j) => mean_j,
        None => {
            planner.set_allocation(Allocation::Search);
            let free = planner.plan(instance, &Progress::hidden())?;
            let uavs = instance.uavs.as_ref().map_or(1, Vec::len);
            *mean_energy_j.insert(free.energy / uavs as f64)
        }
    };
    let mut budgeted = instance.clone();
    for uav in budgeted.uavs.iter_mut().flatten() {
        uav.energy_budget_j = Some(fraction * mean_j);
    }
    Ok(budgeted)
}

/// Plans every missing row and appends it to `csv_path`; returns all rows.
pub fn run(config: &FleetBenchConfig, csv_path: &Path) -> anyhow::Result<Vec<FleetBenchRow>> {
    let mut rows: Vec<FleetBenchRow> = super::read_csv(csv_path)?;
    let done: HashSet<RowKey> = rows.iter().map(key_of).collect();
    let mut csv = super::append_csv(csv_path)?;
    let mut planner = Planner::new(config.params.clone())?;
    let budgets: Vec<Option<f64>> = match config.budget_fractions.is_empty() {
        true => vec![None],
        false => config.budget_fractions.iter().copied().map(Some).collect(),
    };
    let total = config.fleet_sizes.len()
        * config.cluster_counts.len()
        * config.instances
        * budgets.len()
        * 3;
    let progress = Progress::stderr("bench fleet", total as u64);
    for &uavs in &config.fleet_sizes {
        for &clusters in &config.cluster_counts {
            for i in 0..config.instances as u64 {
                let instance_seed = config.seed + i;
                let instance = fleet_instance(uavs, clusters, instance_seed);
                let all: f64 = (instance.clusters.iter())
                    .map(|c| f64::from(c.node_count))
                    .sum();
                // What a UAV spends on average without budgets, planned only if a budget needs it.
                let mut mean_energy_j = None;
                for &budget_fraction in &budgets {
                    for allocation in [Allocation::Search, Allocation::Sweep, Allocation::Exact] {
                        progress.inc(1);
                        let name = allocation.name();
                        let too_large =
                            allocation == Allocation::Exact && clusters > MAX_EXACT_FLEET_CLUSTERS;
                        let key = (
                            uavs,
                            clusters,
                            instance_seed,
                            budget_fraction.map(f64::to_bits),
                            name.to_owned(),
                        );
                        if too_large || done.contains(&key) {
                            continue;
                        }
                        let planned = match budget_fraction {
                            Some(fraction) => {
                                with_budgets(&mut planner, &instance, fraction, &mut mean_energy_j)?
                            }
                            None => instance.clone(),
                        };
                        progress.set_message(format!("K={uavs} M={clusters} {name}"));
                        planner.set_allocation(allocation);
                        let plan = planner.plan(&planned, &Progress::hidden())?;
                        anyhow::ensure!(
                            matches!(plan.status, PlanStatus::Ok | PlanStatus::Partial),
                            "K={uavs} M={clusters} seed {instance_seed}: {:?}",
                            plan.reason
                        );
                        let packets: f64 =
                            plan.plans.iter().map(|p| p.plan.packets_collected()).sum();
                        let row = FleetBenchRow {
                            allocation: name.to_owned(),
                            strategy: config.params.planner.strategy,
                            total_aoi_s: plan.total_aoi,
                            planning_time_s: plan.planning_time,
                            budget_fraction,
                            packets_collected_percent: Some(100.0 * packets / all),
                            uavs,
                            clusters,
                            instance_seed,
                        };
                        csv.serialize(&row)?;
                        csv.flush()?;
                        rows.push(row);
                    }
                }
            }
        }
    }
    progress.finish();
    Ok(rows)
}

#[derive(Debug, Clone, PartialEq)]
pub struct FleetSummary {
    pub uavs: usize,
    pub clusters: usize,
    /// Each UAV's budget as a fraction of the mean unbudgeted energy per UAV; none: no budget.
    pub budget_fraction: Option<f64>,
    pub allocation: String,
    pub instances: usize,
    /// Mean share of the packets collected (%).
    pub mean_packets_collected_percent: f64,
    pub mean_total_aoi_s: f64,
    /// Mean of the per-instance (sweep - this) / sweep (%).
    pub gain_over_sweep_percent: Option<f64>,
    /// Mean of the per-instance (this - exact) / exact (%).
    pub gap_to_exact_percent: Option<f64>,
    pub mean_planning_time_s: f64,
}

pub fn summarize(rows: &[FleetBenchRow]) -> Vec<FleetSummary> {
    let by_key: BTreeMap<RowKey, f64> = rows.iter().map(|r| (key_of(r), r.total_aoi_s)).collect();
    let mut groups: BTreeMap<(usize, usize, Option<u64>, String), Vec<&FleetBenchRow>> =
        BTreeMap::new();
    for row in rows {
        let (uavs, clusters, _, budget, allocation) = key_of(row);
        groups
            .entry((uavs, clusters, budget, allocation))
            .or_default()
            .push(row);
    }
    let mean_relative = |group: &[&FleetBenchRow], reference: &str, gain: bool| {
        let values: Vec<f64> = group
            .iter()
            .filter_map(|r| {
                let (uavs, clusters, seed, budget, _) = key_of(r);
                let base = by_key.get(&(uavs, clusters, seed, budget, reference.to_owned()))?;
                Some(match gain {
                    true => 100.0 * (base - r.total_aoi_s) / base,
                    false => 100.0 * (r.total_aoi_s - base) / base,
                })
            })
            .collect();
        (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
    };
    groups
        .into_iter()
        .map(|((uavs, clusters, budget, allocation), group)| {
            let n = group.len() as f64;
            let mean = |of: fn(&FleetBenchRow) -> f64| group.iter().map(|r| of(r)).sum::<f64>() / n;
            FleetSummary {
                uavs,
                clusters,
                budget_fraction: budget.map(f64::from_bits),
                instances: group.len(),
                mean_packets_collected_percent: mean(|r| {
                    r.packets_collected_percent.unwrap_or(100.0)
                }),
                mean_total_aoi_s: mean(|r| r.total_aoi_s),
                gain_over_sweep_percent: mean_relative(&group, "sweep", true),
                gap_to_exact_percent: mean_relative(&group, "exact", false),
                mean_planning_time_s: mean(|r| r.planning_time_s),
                allocation,
            }
        })
        .collect()
}

pub fn summary_table(summaries: &[FleetSummary]) -> String {
    let percent = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.2}"));
    let mut table = String::from(
        "| K | M | budget | allocation | instances | packets collected (%) | mean fleet total AoI (s) | gain over sweep (%) | gap to exact (%) | mean time (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for s in summaries {
        table.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.2} | {:.1} | {} | {} | {:.4} |\n",
            s.uavs,
            s.clusters,
            s.budget_fraction.map_or("-".to_owned(), |f| format!("{f}")),
            s.allocation,
            s.instances,
            s.mean_packets_collected_percent,
            s.mean_total_aoi_s,
            percent(s.gain_over_sweep_percent),
            percent(s.gap_to_exact_percent),
            s.mean_planning_time_s
        ));
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;
    use uav_aoi_planner::params::PlannerParams;

    #[test]
    fn fleet_runs_resume_and_the_optimum_bounds_the_search() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("fleet.csv");
        let config = FleetBenchConfig {
            fleet_sizes: vec![2],
            cluster_counts: vec![6],
            instances: 2,
            seed: 60,
            params: Params {
                planner: PlannerParams {
                    strategy: Strategy::Exact,
                    ..PlannerParams::default()
                },
                ..Params::default()
            },
            budget_fractions: Vec::new(),
        };
        let rows = run(&config, &csv).unwrap();
        assert_eq!(rows.len(), 2 * 3);
        assert_eq!(run(&config, &csv).unwrap(), rows);
        let summaries = summarize(&rows);
        let of = |name: &str| summaries.iter().find(|s| s.allocation == name).unwrap();
        assert!(of("search").gap_to_exact_percent.unwrap() >= -1e-9);
        assert!(
            of("sweep").gap_to_exact_percent.unwrap()
                >= of("search").gap_to_exact_percent.unwrap() - 1e-9
        );
        assert!(summary_table(&summaries).contains("| 2 | 6 | - | search | 2 | 100.00 |"));

        // Budgets: rows of their own beside the unbudgeted ones, resumed as well; a budget of
        // a tenth of what a UAV needs leaves packets behind, and never more than all of them.
        let budgeted = FleetBenchConfig {
            budget_fractions: vec![0.1, 1.0],
            ..config
        };
        let rows = run(&budgeted, &csv).unwrap();
        assert_eq!(rows.len(), 2 * 3 + 2 * 2 * 3);
        assert_eq!(run(&budgeted, &csv).unwrap(), rows);
        let summaries = summarize(&rows);
        let tenth = (summaries.iter())
            .find(|s| s.allocation == "search" && s.budget_fraction == Some(0.1))
            .unwrap();
        assert!(tenth.mean_packets_collected_percent < 100.0, "{tenth:?}");
        let exact = (summaries.iter())
            .find(|s| s.allocation == "exact" && s.budget_fraction == Some(0.1))
            .unwrap();
        assert!(
            exact.mean_packets_collected_percent >= tenth.mean_packets_collected_percent - 1e-9
        );
        assert!(summary_table(&summaries).contains("| 2 | 6 | 0.1 | search | 2 |"));
    }
}
