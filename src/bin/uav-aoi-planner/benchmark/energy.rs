//! The energy experiment (spec, *Energy budgets*): on seeded instances, a budget of a fraction
//! of the energy the strategy's unconstrained plan needs; the strategy's plan within it (the
//! budget layer, `solvers::budget`) against cutting the unconstrained tour where the battery
//! runs out and flying home (`solvers::budget::visits_before_the_cut`), and against `exact` where it
//! runs. Resumable CSV, like every benchmark.

use std::collections::HashSet;
use std::path::Path;

use nalgebra::Point2;

use super::{append_csv, plan_single, read_csv};
use uav_aoi_planner::evaluation::{evaluate_some, Visit};
use uav_aoi_planner::instance::{Instance, InstanceDistribution, UavState};
use uav_aoi_planner::model::Problem;
use uav_aoi_planner::params::{Params, PlannerParams, Strategy};
use uav_aoi_planner::plan::{Plan, PlanStatus, Planner};
use uav_aoi_planner::progress::{Observer, Progress};
use uav_aoi_planner::solvers::budget::visits_before_the_cut;
use uav_aoi_planner::solvers::MAX_CLUSTERS_WITHIN_BUDGET;

pub struct EnergyBenchConfig {
    pub cluster_counts: Vec<usize>,
    pub instances: usize,
    pub seed: u64,
    /// Budgets as fractions of the unconstrained plan's energy.
    pub budget_fractions: Vec<f64>,
    /// The strategy under test (`params.strategy` is ignored).
    pub strategy: Strategy,
    pub params: Params,
}

/// How a row's plan was made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum EnergyMethod {
    /// The strategy within the budget.
    Budgeted,
    /// The strategy's unconstrained tour, cut where the battery runs out.
    CutTheTour,
    /// The exact optimum within the budget (M <= `MAX_CLUSTERS_WITHIN_BUDGET`).
    Exact,
}

/// One row of `energy.csv`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyRow {
    pub clusters: usize,
    pub instance_seed: u64,
    pub budget_fraction: f64,
    pub method: EnergyMethod,
    pub strategy: Strategy,
    /// Packets collected, and what every cluster holds.
    pub packets: f64,
    pub all_packets: f64,
    pub total_aoi_s: f64,
    pub energy_j: f64,
    pub budget_j: f64,
    /// The budgeted plan's and the unconstrained plan's planning times (s); the cut costs
    /// nothing beyond the unconstrained plan.
    pub planning_time_s: f64,
    pub unconstrained_planning_time_s: f64,
}

impl EnergyRow {
    /// The row of `plan`, planned by `method` with `strategy`, for instance `instance_seed`
    /// under the budget `budget_fraction` of the energy of `free`, the plan without a budget.
    fn of(
        (instance, instance_seed): (&Instance, u64),
        method: EnergyMethod,
        strategy: Strategy,
        plan: &Plan,
        free: &Plan,
        budget_fraction: f64,
    ) -> Self {
        Self {
            clusters: instance.clusters.len(),
            instance_seed,
            budget_fraction,
            method,
            strategy,
            packets: plan.packets_collected(),
            all_packets: (instance.clusters.iter())
                .map(|c| f64::from(c.node_count))
                .sum(),
            total_aoi_s: plan.total_aoi,
            energy_j: plan.energy,
            budget_j: budget_fraction * free.energy,
            planning_time_s: plan.planning_time,
            unconstrained_planning_time_s: free.planning_time,
        }
    }
}

/// Plans every missing row and appends it to `csv_path`; returns all rows.
// Long: one loop over (M, seed, budget fraction, method) that plans a row only when the CSV
// lacks it, so that an interrupted benchmark resumes; the nesting is the table's.
pub fn run(config: &EnergyBenchConfig, csv_path: &Path) -> anyhow::Result<Vec<EnergyRow>> {
    let mut rows: Vec<EnergyRow> = read_csv(csv_path)?;
    // Exact's rows are the strategy's yardstick whichever strategy was tested beside them.
    let key = |clusters: usize, seed: u64, fraction: f64, method, strategy| {
        let strategy = (method != EnergyMethod::Exact).then_some(strategy);
        (clusters, seed, fraction.to_bits(), method, strategy)
    };
    let done: HashSet<_> = (rows.iter())
        .map(|r| {
            key(
                r.clusters,
                r.instance_seed,
                r.budget_fraction,
                r.method,
                r.strategy,
            )
        })
        .collect();
    let mut csv = append_csv(csv_path)?;
    let planner = |strategy| {
        Planner::new(Params {
            planner: PlannerParams {
                strategy,
                exact_max_clusters: uav_aoi_planner::limits::MAX_EXACT_CLUSTERS,
                ..config.params.planner.clone()
            },
            ..config.params.clone()
        })
    };
    let (tested, exact) = (planner(config.strategy)?, planner(Strategy::Exact)?);
    let total = config.cluster_counts.len() * config.instances;
    let progress = Progress::stderr("energy", total as u64);
    for &clusters in &config.cluster_counts {
        for i in 0..config.instances as u64 {
            progress.inc(1);
            let instance_seed = config.seed + i;
            let instance = InstanceDistribution::default().generate(clusters, instance_seed);
            let pending = |fraction: f64, method| {
                !done.contains(&key(
                    clusters,
                    instance_seed,
                    fraction,
                    method,
                    config.strategy,
                ))
            };
            let exact_runs = clusters <= MAX_CLUSTERS_WITHIN_BUDGET;
            if !config.budget_fractions.iter().any(|&f| {
                pending(f, EnergyMethod::Budgeted)
                    || pending(f, EnergyMethod::CutTheTour)
                    || (exact_runs && pending(f, EnergyMethod::Exact))
            }) {
                continue;
            }
            progress.set_message(format!("M={clusters} seed {instance_seed}"));
            let free = plan_single(&tested, &instance)?;
            anyhow::ensure!(free.status == PlanStatus::Ok, "{:?}", free.reason);
            for &fraction in &config.budget_fractions {
                let budget_j = fraction * free.energy;
                let budgeted = with_budget(&instance, budget_j);
                let seeded = (&instance, instance_seed);
                let row = |method, plan: &Plan| {
                    EnergyRow::of(seeded, method, config.strategy, plan, &free, fraction)
                };
                let mut new_rows = Vec::new();
                if pending(fraction, EnergyMethod::Budgeted) {
                    let plan = plan_single(&tested, &budgeted)?;
                    new_rows.push(row(EnergyMethod::Budgeted, &plan));
                }
                if pending(fraction, EnergyMethod::CutTheTour) {
                    let cut = cut_plan(&budgeted, &free, &config.params)?;
                    new_rows.push(row(EnergyMethod::CutTheTour, &cut));
                }
                if exact_runs && pending(fraction, EnergyMethod::Exact) {
                    let plan = plan_single(&exact, &budgeted)?;
                    new_rows.push(row(EnergyMethod::Exact, &plan));
                }
                for new_row in new_rows {
                    csv.serialize(&new_row)?;
                    csv.flush()?;
                    rows.push(new_row);
                }
            }
        }
    }
    progress.finish();
    Ok(rows)
}

/// `instance` with a UAV at its base that may spend `budget_j`.
fn with_budget(instance: &Instance, budget_j: f64) -> Instance {
    Instance {
        uav: Some(UavState {
            energy_budget_j: Some(budget_j),
            ..UavState::empty_at(instance.start)
        }),
        ..instance.clone()
    }
}

/// The baseline: `free`'s waypoints flown until the battery would not bring the UAV home from
/// the next, then home; its figures (packets, total AoI, energy) as a plan.
fn cut_plan(budgeted: &Instance, free: &Plan, params: &Params) -> anyhow::Result<Plan> {
    let problem = Problem::new(budgeted, params)?;
    let index_of = |id: u32| budgeted.clusters.iter().position(|c| c.id == id);
    let visits: Vec<Visit> = (free.waypoints.iter())
        .map(|w| {
            let cluster = index_of(w.cluster_id).expect("a planned cluster");
            Visit::at_point(&problem, cluster, Point2::new(w.x, w.y))
        })
        .collect();
    let budget_j = problem.energy_budget_j.expect("a budgeted instance");
    let kept = visits_before_the_cut(&problem, &visits, budget_j);
    let metrics = evaluate_some(&problem, &visits[..kept]);
    Ok(Plan {
        waypoints: free.waypoints[..kept].to_vec(),
        total_aoi: metrics.total_aoi_s,
        energy: metrics.energy_j,
        planning_time: 0.0,
        ..free.clone()
    })
}

/// Per strategy, size and budget fraction: mean packets collected (% of all) and mean total AoI
/// of each method; the budgeted plan's packets over the cut's (mean, and the worst instance);
/// the AoI gap to exact; times.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergySummary {
    pub strategy: Strategy,
    pub clusters: usize,
    pub budget_fraction: f64,
    pub instances: usize,
    pub budgeted_packets_percent: f64,
    pub cut_packets_percent: f64,
    pub exact_packets_percent: Option<f64>,
    /// Mean of budgeted / cut packets - 1 (%), and its smallest value over the instances.
    pub mean_gain_percent: f64,
    pub worst_gain_percent: f64,
    pub budgeted_total_aoi_s: f64,
    pub cut_total_aoi_s: f64,
    /// Instances where the budgeted plan collected exact's packets (%), and its mean AoI gap to
    /// exact on those (%).
    pub same_packets_as_exact_percent: Option<f64>,
    pub gap_to_exact_percent: Option<f64>,
    /// Mean budgeted planning time over the mean unconstrained one.
    pub time_ratio: f64,
}

// Long: one row of the summary table per (M, budget fraction, method), each column a mean
// over the instances, written out in the table's order.
pub fn summarize(rows: &[EnergyRow]) -> Vec<EnergySummary> {
    use std::collections::BTreeMap;
    let exact: BTreeMap<(usize, u64, u64), &EnergyRow> = rows
        .iter()
        .filter(|r| r.method == EnergyMethod::Exact)
        .map(|r| {
            (
                (r.clusters, r.budget_fraction.to_bits(), r.instance_seed),
                r,
            )
        })
        .collect();
    type PerInstance<'a> = BTreeMap<u64, (Option<&'a EnergyRow>, Option<&'a EnergyRow>)>;
    let mut groups: BTreeMap<(String, usize, u64), (Strategy, PerInstance)> = BTreeMap::new();
    for row in rows.iter().filter(|r| r.method != EnergyMethod::Exact) {
        let group = groups
            .entry((
                row.strategy.name().to_owned(),
                row.clusters,
                row.budget_fraction.to_bits(),
            ))
            .or_insert((row.strategy, BTreeMap::new()));
        let pair = group.1.entry(row.instance_seed).or_default();
        match row.method {
            EnergyMethod::Budgeted => pair.0 = Some(row),
            _ => pair.1 = Some(row),
        }
    }
    groups
        .into_iter()
        .filter_map(|((_, clusters, fraction_bits), (strategy, instances))| {
            let complete: Vec<(&EnergyRow, &EnergyRow, Option<&EnergyRow>)> = instances
                .into_iter()
                .filter_map(|(seed, pair)| {
                    let exact = exact.get(&(clusters, fraction_bits, seed)).copied();
                    Some((pair.0?, pair.1?, exact))
                })
                .collect();
            if complete.is_empty() {
                return None;
            }
            let n = complete.len() as f64;
            let mean = |f: &dyn Fn(&EnergyRow) -> f64, of: usize| {
                complete.iter().map(|c| f([c.0, c.1][of])).sum::<f64>() / n
            };
            let percent = |r: &EnergyRow| 100.0 * r.packets / r.all_packets;
            let gains: Vec<f64> = complete
                .iter()
                .map(|(budgeted, cut, _)| 100.0 * (budgeted.packets / cut.packets.max(1.0) - 1.0))
                .collect();
            let with_exact: Vec<(&EnergyRow, &EnergyRow)> = complete
                .iter()
                .filter_map(|(budgeted, _, exact)| Some((*budgeted, (*exact)?)))
                .collect();
            let same: Vec<f64> = with_exact
                .iter()
                .filter(|(budgeted, exact)| {
                    budgeted.packets == exact.packets && exact.packets > 0.0
                })
                .map(|(budgeted, exact)| 100.0 * (budgeted.total_aoi_s / exact.total_aoi_s - 1.0))
                .collect();
            let all_exact = with_exact.len() == complete.len();
            Some(EnergySummary {
                strategy,
                clusters,
                budget_fraction: f64::from_bits(fraction_bits),
                instances: complete.len(),
                budgeted_packets_percent: mean(&percent, 0),
                cut_packets_percent: mean(&percent, 1),
                exact_packets_percent: all_exact
                    .then(|| with_exact.iter().map(|(_, e)| percent(e)).sum::<f64>() / n),
                mean_gain_percent: gains.iter().sum::<f64>() / n,
                worst_gain_percent: gains.iter().copied().fold(f64::INFINITY, f64::min),
                budgeted_total_aoi_s: mean(&|r| r.total_aoi_s, 0),
                cut_total_aoi_s: mean(&|r| r.total_aoi_s, 1),
                same_packets_as_exact_percent: all_exact.then(|| {
                    let same = with_exact
                        .iter()
                        .filter(|(b, e)| b.packets == e.packets)
                        .count();
                    100.0 * same as f64 / n
                }),
                gap_to_exact_percent: (!same.is_empty())
                    .then(|| same.iter().sum::<f64>() / same.len() as f64),
                time_ratio: mean(&|r| r.planning_time_s, 0)
                    / mean(&|r| r.unconstrained_planning_time_s, 0).max(1e-9),
            })
        })
        .collect()
}

/// The summary as a Markdown table.
pub fn summary_table(summaries: &[EnergySummary]) -> String {
    let mut table = String::from(
        "| strategy | M | budget (of the free plan's energy) | instances | packets: within budget (%) | packets: cut the tour (%) | packets: exact (%) | more packets than the cut: mean / worst (%) | total AoI within budget / cut (s) | exact's packets (% of instances) | AoI gap to exact there (%) | time / unconstrained time |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let optional = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.2}"));
    for s in summaries {
        table.push_str(&format!(
            "| {} | {} | {:.0} % | {} | {:.1} | {:.1} | {} | {:.2} / {:.2} | {:.0} / {:.0} | {} | {} | {:.2} |\n",
            s.strategy,
            s.clusters,
            100.0 * s.budget_fraction,
            s.instances,
            s.budgeted_packets_percent,
            s.cut_packets_percent,
            optional(s.exact_packets_percent),
            s.mean_gain_percent,
            s.worst_gain_percent,
            s.budgeted_total_aoi_s,
            s.cut_total_aoi_s,
            optional(s.same_packets_as_exact_percent),
            optional(s.gap_to_exact_percent),
            s.time_ratio,
        ));
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budgeted_plan_collects_at_least_the_cut_and_resumes() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("energy.csv");
        let config = EnergyBenchConfig {
            cluster_counts: vec![6, 14],
            instances: 2,
            seed: 5,
            budget_fractions: vec![0.5, 0.8],
            strategy: Strategy::LocalSearch,
            params: Params {
                planner: PlannerParams {
                    ls_max_stall: 30,
                    ..PlannerParams::default()
                },
                ..Params::default()
            },
        };
        let rows = run(&config, &csv).unwrap();
        // Exact at M = 6 only: 2 x 2 x 3 + 2 x 2 x 2 rows.
        assert_eq!(rows.len(), 12 + 8);
        assert_eq!(run(&config, &csv).unwrap(), rows);
        for row in &rows {
            assert!(row.energy_j <= row.budget_j, "{row:?}");
        }
        let summaries = summarize(&rows);
        assert_eq!(summaries.len(), 4);
        for s in &summaries {
            assert!(s.worst_gain_percent >= 0.0, "{s:?}");
            if s.clusters == 6 {
                assert_eq!(s.exact_packets_percent, Some(s.budgeted_packets_percent));
            }
        }
        assert!(summary_table(&summaries).contains("| ls | 14 | 80 % | 2 |"));
    }
}
