//! The fleet experiment: K UAVs at the base, M clusters from the paper's generator, every
//! allocation (search, the sweep baseline, and the exact optimum where M is small enough) with
//! one single-UAV strategy; one CSV row per (K, M, instance, allocation), resumable like `run`.
//! The summary gives each allocation's mean fleet total AoI, its gain over the sweep and its
//! gap to the optimum.

use std::collections::{BTreeMap, HashSet};
use std::path::Path;

use crate::fleet::exact::MAX_EXACT_FLEET_CLUSTERS;
use crate::fleet::{Allocation, FleetPlanner};
use crate::instance::{FleetUav, InstanceDistribution};
use crate::params::{Params, Strategy};
use crate::plan::PlanStatus;
use crate::progress::Progress;

#[derive(Debug, Clone)]
pub struct FleetBenchConfig {
    pub fleet_sizes: Vec<usize>,
    pub cluster_counts: Vec<usize>,
    pub instances: usize,
    pub seed: u64,
    /// The single-UAV strategy that plans every share.
    pub params: Params,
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
}

fn allocation_name(allocation: Allocation) -> &'static str {
    match allocation {
        Allocation::Search => "search",
        Allocation::Sweep => "sweep",
        Allocation::Exact => "exact",
    }
}

/// Plans every missing row and appends it to `csv_path`; returns all rows.
pub fn run(config: &FleetBenchConfig, csv_path: &Path) -> anyhow::Result<Vec<FleetBenchRow>> {
    let mut rows: Vec<FleetBenchRow> = super::read_csv(csv_path)?;
    let done: HashSet<(usize, usize, u64, String)> = rows
        .iter()
        .map(|r| (r.uavs, r.clusters, r.instance_seed, r.allocation.clone()))
        .collect();
    let mut csv = super::append_csv(csv_path)?;
    let planner = FleetPlanner::new(config.params.clone())?;
    let total = config.fleet_sizes.len() * config.cluster_counts.len() * config.instances * 3;
    let progress = Progress::stderr("bench fleet", total as u64);
    for &uavs in &config.fleet_sizes {
        for &clusters in &config.cluster_counts {
            for i in 0..config.instances as u64 {
                let instance_seed = config.seed + i;
                let mut instance =
                    InstanceDistribution::default().generate(clusters, instance_seed);
                instance.uavs = Some(
                    (1..=uavs)
                        .map(|k| FleetUav {
                            id: format!("uav{k}"),
                            ..FleetUav::default()
                        })
                        .collect(),
                );
                for allocation in [Allocation::Search, Allocation::Sweep, Allocation::Exact] {
                    progress.inc(1);
                    let name = allocation_name(allocation);
                    let too_large =
                        allocation == Allocation::Exact && clusters > MAX_EXACT_FLEET_CLUSTERS;
                    if too_large || done.contains(&(uavs, clusters, instance_seed, name.to_owned()))
                    {
                        continue;
                    }
                    progress.set_message(format!("K={uavs} M={clusters} {name}"));
                    let plan = planner.plan(&instance, allocation, &Progress::hidden())?;
                    anyhow::ensure!(
                        plan.status == PlanStatus::Ok,
                        "K={uavs} M={clusters} seed {instance_seed}: {:?}",
                        plan.reason
                    );
                    let row = FleetBenchRow {
                        uavs,
                        clusters,
                        instance_seed,
                        allocation: name.to_owned(),
                        strategy: config.params.strategy,
                        total_aoi_s: plan.total_aoi,
                        planning_time_s: plan.planning_time,
                    };
                    csv.serialize(&row)?;
                    csv.flush()?;
                    rows.push(row);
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
    pub allocation: String,
    pub instances: usize,
    pub mean_total_aoi_s: f64,
    /// Mean of the per-instance (sweep - this) / sweep (%).
    pub gain_over_sweep_percent: Option<f64>,
    /// Mean of the per-instance (this - exact) / exact (%).
    pub gap_to_exact_percent: Option<f64>,
    pub mean_planning_time_s: f64,
}

pub fn summarize(rows: &[FleetBenchRow]) -> Vec<FleetSummary> {
    let key = |r: &FleetBenchRow, allocation: &str| {
        (r.uavs, r.clusters, r.instance_seed, allocation.to_owned())
    };
    let by_key: BTreeMap<(usize, usize, u64, String), f64> = rows
        .iter()
        .map(|r| (key(r, &r.allocation), r.total_aoi_s))
        .collect();
    let mut groups: BTreeMap<(usize, usize, String), Vec<&FleetBenchRow>> = BTreeMap::new();
    for row in rows {
        groups
            .entry((row.uavs, row.clusters, row.allocation.clone()))
            .or_default()
            .push(row);
    }
    let mean_relative = |group: &[&FleetBenchRow], reference: &str, gain: bool| {
        let values: Vec<f64> = group
            .iter()
            .filter_map(|r| {
                let base = by_key.get(&key(r, reference))?;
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
        .map(|((uavs, clusters, allocation), group)| {
            let n = group.len() as f64;
            FleetSummary {
                uavs,
                clusters,
                instances: group.len(),
                mean_total_aoi_s: group.iter().map(|r| r.total_aoi_s).sum::<f64>() / n,
                gain_over_sweep_percent: mean_relative(&group, "sweep", true),
                gap_to_exact_percent: mean_relative(&group, "exact", false),
                mean_planning_time_s: group.iter().map(|r| r.planning_time_s).sum::<f64>() / n,
                allocation,
            }
        })
        .collect()
}

pub fn summary_table(summaries: &[FleetSummary]) -> String {
    let percent = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.2}"));
    let mut table = String::from(
        "| K | M | allocation | instances | mean fleet total AoI (s) | gain over sweep (%) | gap to exact (%) | mean time (s) |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for s in summaries {
        table.push_str(&format!(
            "| {} | {} | {} | {} | {:.1} | {} | {} | {:.4} |\n",
            s.uavs,
            s.clusters,
            s.allocation,
            s.instances,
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
                strategy: Strategy::Exact,
                ..Params::default()
            },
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
        assert!(summary_table(&summaries).contains("| 2 | 6 | search | 2 |"));
    }
}
