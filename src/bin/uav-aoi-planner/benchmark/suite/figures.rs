//! The figures of the evaluation (SVG + PNG), drawn from the rows of its CSVs.

use super::aggregate::{
    by_strategy_and_size, hover_share, relative_to_best, relative_to_sampling, series_of,
};
use super::*;

/// What a figure plots of each row (`None`: the row is left out).
type RowValue = Box<dyn Fn(&BenchRow) -> Option<f64>>;

/// Writes every figure of the evaluation into `out`.
// Long because it is the list of the paper's figures, one entry each (name, title, axis, data).
pub(super) fn write_figures(
    out: &Path,
    main: &[BenchRow],
    by_snr: &[(f64, Vec<BenchRow>)],
    by_nodes: &[(u32, Vec<BenchRow>)],
    fleet: &[FleetBenchRow],
) -> anyhow::Result<()> {
    write_fleet_figure(out, fleet)?;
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
            "fig5a_total_aoi_relative",
            "Total AoI relative to the best strategy on each instance (mean +- std)",
            "total AoI / best on the instance",
            per_strategy(&relative_to_best(main, |r| r.total_aoi_s)),
        ),
        (
            "fig5b_oldest_aoi",
            "AoI of the oldest packet",
            "oldest packet AoI (s)",
            per_strategy(&|r| Some(r.oldest_aoi_s)),
        ),
        (
            "fig5b_oldest_aoi_relative",
            "Oldest packet's AoI relative to the lowest on each instance (mean +- std)",
            "oldest packet AoI / lowest on the instance",
            per_strategy(&relative_to_best(main, |r| r.oldest_aoi_s)),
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
    // Fig. 8 absolute, and relative to the best strategy on each instance of its node count.
    let node_series = |value: &dyn Fn(&[BenchRow]) -> RowValue| {
        NODE_SWEEP_STRATEGIES
            .iter()
            .map(|&strategy| {
                let groups: BTreeMap<usize, Vec<f64>> = by_nodes
                    .iter()
                    .map(|(nodes, rows)| {
                        let value = value(rows);
                        let values = rows
                            .iter()
                            .filter(|r| r.strategy == strategy)
                            .filter_map(value.as_ref())
                            .collect();
                        (*nodes as usize, values)
                    })
                    .filter(|(_, values): &(usize, Vec<f64>)| !values.is_empty())
                    .collect();
                series_of(strategy.to_string(), &groups)
            })
            .filter(|series| !series.points.is_empty())
            .collect::<Vec<Series>>()
    };
    write_chart(
        &out.join("fig8_cluster_size"),
        &Chart {
            title: "Total AoI vs nodes per cluster",
            x_label: "nodes per cluster N",
            y_label: "total AoI (s)",
            series: node_series(&|_| Box::new(|r| Some(r.total_aoi_s))),
        },
    )?;
    write_chart(
        &out.join("fig8_cluster_size_relative"),
        &Chart {
            title: "Total AoI relative to the best strategy on each instance (mean +- std)",
            x_label: "nodes per cluster N",
            y_label: "total AoI / best on the instance",
            series: node_series(&|rows| Box::new(relative_to_best(rows, |r| r.total_aoi_s))),
        },
    )
}

/// Fig. 9: per M, the fleet search's gain over the equal-count sweep against K (mean, min, max
/// over the instances).
fn write_fleet_figure(out: &Path, fleet: &[FleetBenchRow]) -> anyhow::Result<()> {
    let sweep: BTreeMap<(usize, usize, u64), f64> = fleet
        .iter()
        .filter(|r| r.allocation == "sweep")
        .map(|r| ((r.uavs, r.clusters, r.instance_seed), r.total_aoi_s))
        .collect();
    let mut gains: BTreeMap<usize, BTreeMap<usize, Vec<f64>>> = BTreeMap::new();
    for row in fleet.iter().filter(|r| r.allocation == "search") {
        if let Some(base) = sweep.get(&(row.uavs, row.clusters, row.instance_seed)) {
            gains
                .entry(row.clusters)
                .or_default()
                .entry(row.uavs)
                .or_default()
                .push(100.0 * (base - row.total_aoi_s) / base);
        }
    }
    let series = gains
        .into_iter()
        .map(|(clusters, by_uavs)| Series {
            name: format!("M = {clusters}"),
            points: by_uavs
                .into_iter()
                .map(|(uavs, values)| SeriesPoint {
                    x: uavs as f64,
                    mean: values.iter().sum::<f64>() / values.len() as f64,
                    low: values.iter().copied().fold(f64::INFINITY, f64::min),
                    high: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                })
                .collect(),
        })
        .collect();
    write_chart(
        &out.join("fig9_fleet_gain"),
        &Chart {
            title: "Fleet: total AoI saved by the search over the equal-count sweep",
            x_label: "UAVs K",
            y_label: "saving over the sweep (%)",
            series,
        },
    )
}

/// Fig. 10: each strategy's total AoI relative to the best known tour of the instance (the best
/// of every row and of the reference), per M; Fig. 10b: planning time per M.
pub(super) fn write_scale_figures(
    out: &Path,
    scale: &[BenchRow],
    reference: &[BenchRow],
) -> anyhow::Result<()> {
    let everything: Vec<BenchRow> = scale.iter().chain(reference).cloned().collect();
    let relative = relative_to_best(&everything, |r| r.total_aoi_s);
    let mut with_reference: Vec<Series> = by_strategy_and_size(scale, &relative)
        .iter()
        .map(|(strategy, groups)| series_of(strategy.to_string(), groups))
        .collect();
    let reference_groups = by_strategy_and_size(reference, &relative);
    with_reference.extend(
        reference_groups
            .iter()
            .map(|(_, groups)| series_of("ls, reference time limit".to_owned(), groups)),
    );
    write_chart(
        &out.join("fig10_scale_relative_aoi"),
        &Chart {
            title: "Total AoI relative to the best known tour (mean +- std)",
            x_label: "clusters M",
            y_label: "total AoI / best known",
            series: with_reference,
        },
    )?;
    write_chart(
        &out.join("fig10b_scale_time"),
        &Chart {
            title: "Planning time (mean +- std)",
            x_label: "clusters M",
            y_label: "planning time (s)",
            series: by_strategy_and_size(scale, |r| Some(r.planning_time_s))
                .iter()
                .map(|(strategy, groups)| series_of(strategy.to_string(), groups))
                .collect(),
        },
    )
}

/// Packets collected against the budget, within it and by cutting the tour, per size: the
/// energy experiment's figure (not in the paper).
pub(super) fn write_energy_figure(out: &Path, rows: &[EnergyRow]) -> anyhow::Result<()> {
    let mut groups: BTreeMap<(usize, &str), BTreeMap<usize, Vec<f64>>> = BTreeMap::new();
    for row in rows {
        let method = match row.method {
            EnergyMethod::Budgeted => "within the budget",
            EnergyMethod::CutTheTour => "cut the tour",
            EnergyMethod::Exact => continue,
        };
        let budget_percent = (100.0 * row.budget_fraction).round() as usize;
        groups
            .entry((row.clusters, method))
            .or_default()
            .entry(budget_percent)
            .or_default()
            .push(100.0 * row.packets / row.all_packets);
    }
    write_chart(
        &out.join("fig11_energy_packets"),
        &Chart {
            title: "Packets collected within an energy budget (mean +- std)",
            x_label: "budget (% of the unconstrained plan's energy)",
            y_label: "packets collected (% of all)",
            series: groups
                .iter()
                .map(|((clusters, method), values)| {
                    series_of(format!("M = {clusters}, {method}"), values)
                })
                .collect(),
        },
    )
}
