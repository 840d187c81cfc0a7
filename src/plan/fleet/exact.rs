//! The exact fleet optimum, the yardstick for small fleets: each UAV's optimal total AoI for
//! every subset of the clusters (`cost_of`, the exact single-UAV DP), then the best partition by
//! a dynamic programme over subsets, UAV by UAV (K 3^M steps).

/// The largest instance the yardstick takes: 2^M subsets per UAV, each an exact DP.
pub const MAX_EXACT_FLEET_CLUSTERS: usize = 12;

/// The best split among `uavs` UAVs of the subset of clusters `0..m` with the greatest
/// `value_of(subset)` that some split covers at a finite cost, given `cost_of(uav, subset)` (a
/// bit mask; infinite: that UAV cannot take it); returns each UAV's subset and the total. With
/// every cost finite and the value growing with the subset that is a split of all clusters.
pub(crate) fn best_partition(
    uavs: usize,
    m: usize,
    value_of: impl Fn(usize) -> f64,
    mut cost_of: impl FnMut(usize, usize) -> f64,
) -> (Vec<usize>, f64) {
    let full = (1usize << m) - 1;
    let costs: Vec<Vec<f64>> = (0..uavs)
        .map(|k| (0..=full).map(|set| cost_of(k, set)).collect())
        .collect();
    // best[k][set]: the cheapest way for UAVs 0..k to cover exactly `set`; choice: UAV k-1's part.
    let mut best = vec![vec![f64::INFINITY; full + 1]; uavs + 1];
    let mut choice = vec![vec![0usize; full + 1]; uavs + 1];
    best[0][0] = 0.0;
    for k in 1..=uavs {
        for set in 0..=full {
            let mut part = set;
            loop {
                let cost = best[k - 1][set & !part] + costs[k - 1][part];
                if cost < best[k][set] {
                    best[k][set] = cost;
                    choice[k][set] = part;
                }
                if part == 0 {
                    break;
                }
                part = (part - 1) & set;
            }
        }
    }
    let covered = (0..=full)
        .filter(|&set| best[uavs][set].is_finite())
        .max_by(|&a, &b| {
            value_of(a)
                .total_cmp(&value_of(b))
                .then(best[uavs][b].total_cmp(&best[uavs][a]))
        })
        .unwrap_or(full);
    let mut parts = vec![0; uavs];
    let mut set = covered;
    for k in (1..=uavs).rev() {
        parts[k - 1] = choice[k][set];
        set &= !parts[k - 1];
    }
    (parts, best[uavs][covered])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_cheapest_partition_by_brute_force() {
        // Cost of a subset for UAV k: (size + k)^2 plus the sum of its bits' weights.
        let weights = [3.0, 1.0, 4.0, 1.0, 5.0];
        let cost = |k: usize, set: usize| {
            let size = set.count_ones() as f64;
            let weight: f64 = (0..5)
                .filter(|b| set & (1 << b) != 0)
                .map(|b| weights[b])
                .sum();
            (size + k as f64).powi(2) * 0.5 + weight * (k + 1) as f64
        };
        let size = |set: usize| set.count_ones() as f64;
        let (parts, total) = best_partition(3, 5, size, cost);
        assert_eq!(parts.iter().fold(0, |acc, p| acc | p), 31);
        assert!(parts
            .iter()
            .enumerate()
            .all(|(i, a)| parts[i + 1..].iter().all(|b| a & b == 0)));
        let mut brute = f64::INFINITY;
        for assignment in 0..3usize.pow(5) {
            let mut sets = [0usize; 3];
            let mut code = assignment;
            for bit in 0..5 {
                sets[code % 3] |= 1 << bit;
                code /= 3;
            }
            brute = brute.min((0..3).map(|k| cost(k, sets[k])).sum());
        }
        assert!((total - brute).abs() < 1e-9, "{total} vs {brute}");
    }

    #[test]
    fn subsets_no_uav_can_take_are_left_out_for_the_most_value() {
        // UAV 0 takes at most 2 clusters, UAV 1 only cluster 3; cluster 4 nobody. Values:
        // cluster c is worth c + 1, so the best coverable set is {1, 2} + {3} (or {2, 3}...):
        // the two most valuable of 0..=2 plus cluster 3.
        let cost = |k: usize, set: usize| match k {
            0 if set.count_ones() <= 2 && set & 0b11000 == 0 => set as f64,
            1 if set & !0b01000 == 0 => 1.0,
            _ => f64::INFINITY,
        };
        let value = |set: usize| {
            (0..5)
                .filter(|c| set & (1 << c) != 0)
                .map(|c| c + 1)
                .sum::<usize>() as f64
        };
        let (parts, total) = best_partition(2, 5, value, cost);
        assert_eq!(parts, vec![0b00110, 0b01000]);
        assert_eq!(total, 6.0 + 1.0);
    }
}
