//! Grouping benchmark rows by strategy and size, and their means and ratios.

use super::*;

/// Mean and standard deviation.
pub(super) fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, variance.sqrt())
}

/// Per strategy, the values of `value` grouped by size, in `Strategy::ALL` order.
pub(super) fn by_strategy_and_size(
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

pub(super) fn series_of(name: String, groups: &BTreeMap<usize, Vec<f64>>) -> Series {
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
pub(super) fn relative_to_sampling(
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

/// The value of each row relative to the lowest value any strategy reached on the same instance.
pub(super) fn relative_to_best(
    rows: &[BenchRow],
    value: impl Fn(&BenchRow) -> f64,
) -> impl Fn(&BenchRow) -> Option<f64> {
    let best = super::super::best_per_instance(rows.iter(), &value);
    move |row| {
        best.get(&(row.clusters, row.instance_seed))
            .map(|best| value(row) / best)
    }
}

pub(super) fn hover_share(row: &BenchRow) -> Option<f64> {
    row.hover_time_s.map(|hover| hover / row.oldest_aoi_s)
}
