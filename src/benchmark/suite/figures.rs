//! The figures of the evaluation (SVG + PNG), drawn from the rows of its CSVs.

use super::aggregate::{by_strategy_and_size, hover_share, relative_to_sampling, series_of};
use super::*;

pub(super) fn write_figures(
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
