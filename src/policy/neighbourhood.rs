//! Local decoding (after ELG and INViT, 2024): a transformer configured with a `neighbourhood`
//! of k attends (cross-attention) and points only at the k unvisited clusters nearest to the
//! head of the cluster the UAV has just visited, so each step sees a neighbourhood of the size
//! it was trained on and costs the same at any M (`docs/POLICY.md`, *Local decoding*). The first
//! choice, from where the UAV is, is free: an AoI tour often begins with a far cluster (flying
//! out empty costs no age), which no neighbourhood of the start holds. The burn network and its
//! CPU form both take the neighbourhood from here, so they compute the same function.

/// For one instance, every cluster's clusters sorted nearest first (by the distance between the
/// scaled head positions the model reads, ties by index). Computed once per instance and shared
/// by every row that decodes it.
#[derive(Debug, Clone)]
pub struct NearestClusters {
    clusters: usize,
    /// `[clusters, clusters]`.
    order: Vec<u32>,
}

impl NearestClusters {
    /// The order of an instance whose tokens are at `positions`
    /// (`HostFeatures::token_positions`).
    pub fn of(positions: &[(f32, f32)]) -> Self {
        let clusters = positions.len() - 1;
        let mut order = Vec::with_capacity(clusters * clusters);
        let mut distances: Vec<(f32, u32)> = Vec::with_capacity(clusters);
        for &(x, y) in &positions[1..] {
            distances.clear();
            distances.extend(
                positions[1..]
                    .iter()
                    .enumerate()
                    .map(|(cluster, &(cx, cy))| {
                        let (dx, dy) = (cx - x, cy - y);
                        (dx * dx + dy * dy, cluster as u32)
                    }),
            );
            distances.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            order.extend(distances.iter().map(|&(_, cluster)| cluster));
        }
        Self { clusters, order }
    }

    /// Writes to `out` (cleared first), sorted by index, the clusters a step from token `token`
    /// (0 the start, `m + 1` cluster `m`) may choose: every open cluster (by `visited`, one flag
    /// per cluster) from the start, else the `k` open ones nearest to the token's head, or all
    /// open ones if fewer.
    pub(crate) fn nearest_open(
        &self,
        token: usize,
        visited: &[bool],
        k: usize,
        out: &mut Vec<usize>,
    ) {
        out.clear();
        if token == 0 {
            out.extend((0..self.clusters).filter(|&cluster| !visited[cluster]));
            return;
        }
        let sorted = &self.order[(token - 1) * self.clusters..token * self.clusters];
        for &cluster in sorted {
            if out.len() == k {
                break;
            }
            if !visited[cluster as usize] {
                out.push(cluster as usize);
            }
        }
        out.sort_unstable();
    }
}

/// The clusters a local step may not use, `[rows, clusters]` row-major: every cluster but those
/// `NearestClusters::nearest_open` gives for row `r`'s token `tokens[r]` (`rows_per_instance`
/// rows per instance of `nearest`).
pub(crate) fn blocked_outside_neighbourhoods(
    nearest: &[NearestClusters],
    rows_per_instance: usize,
    tokens: &[usize],
    visited: &[bool],
    k: usize,
) -> Vec<bool> {
    let clusters = nearest.first().map_or(0, |n| n.clusters);
    let mut blocked = vec![true; visited.len()];
    let mut open = Vec::with_capacity(k);
    for (row, &token) in tokens.iter().enumerate() {
        let range = row * clusters..(row + 1) * clusters;
        nearest[row / rows_per_instance].nearest_open(token, &visited[range.clone()], k, &mut open);
        for &cluster in &open {
            blocked[range.start + cluster] = false;
        }
    }
    blocked
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::features::{FeatureScales, HostFeatures};

    fn scales() -> FeatureScales {
        FeatureScales {
            candidates_per_cluster: 0,
            position_scale_m: 1.0,
            node_count_scale: 1.0,
            packets_on_board_scale: None,
        }
    }

    /// Heads on a line at x = 1, 2, 3, 4, 10 and the start at 0.
    fn on_a_line() -> HostFeatures {
        let heads = [1.0, 2.0, 3.0, 4.0, 10.0];
        HostFeatures {
            instances: 1,
            clusters: heads.len(),
            cluster_values: heads.iter().flat_map(|&x| [x, 0.0, 0.0, 5.0]).collect(),
            start_values: vec![0.0, 0.0, 0.0],
            cluster_features: scales().cluster_features(),
            start_features: scales().start_features(),
        }
    }

    #[test]
    fn the_neighbourhood_is_the_k_nearest_open_clusters_in_index_order() {
        let nearest = NearestClusters::of(&on_a_line().token_positions(0));
        let mut open = Vec::new();
        // From the start, every open cluster.
        nearest.nearest_open(0, &[false, true, false, false, false], 2, &mut open);
        assert_eq!(open, [0, 2, 3, 4]);
        nearest.nearest_open(1, &[false; 5], 2, &mut open);
        assert_eq!(open, [0, 1]);
        // From cluster 2 (x = 3), clusters 1 and 3 tie at distance 1; the lower index wins.
        nearest.nearest_open(3, &[false, false, true, false, false], 1, &mut open);
        assert_eq!(open, [1]);
        nearest.nearest_open(3, &[false, true, true, false, false], 2, &mut open);
        assert_eq!(open, [0, 3]);
        // Fewer open clusters than k: all of them.
        nearest.nearest_open(5, &[true, true, true, false, false], 3, &mut open);
        assert_eq!(open, [3, 4]);
    }

    #[test]
    fn a_row_may_use_only_its_neighbourhood() {
        let nearest = [NearestClusters::of(&on_a_line().token_positions(0))];
        let mut visited = vec![false; 10];
        visited[5] = true;
        let blocked = blocked_outside_neighbourhoods(&nearest, 2, &[2, 1], &visited, 2);
        assert_eq!(
            blocked,
            [false, false, true, true, true, true, false, false, true, true]
        );
        let blocked = blocked_outside_neighbourhoods(&nearest, 2, &[0, 0], &visited, 2);
        assert_eq!(
            blocked,
            [false; 5]
                .iter()
                .chain(&visited[5..])
                .copied()
                .collect::<Vec<_>>()
        );
    }
}
