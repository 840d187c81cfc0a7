//! `tables.md`: the evaluation's tables in Markdown, drawn from the rows of its CSVs.

use super::aggregate::{by_strategy_and_size, hover_share, mean_std, relative_to_sampling};
use super::*;

/// A Markdown table: one row per size, one column per strategy, each cell `cell(values)`.
pub(super) fn size_table(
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

pub(super) fn mean_cell(values: &[f64]) -> String {
    let (mean, std) = mean_std(values);
    format!("{mean:.0} +- {std:.0}")
}

/// The evaluation's `tables.md`.
// Long because it is the document itself: one section per table of the paper, in its order.
pub(super) fn tables(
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
        .filter(|r| r.clusters <= suite.params.planner.exact_max_clusters as usize)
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
