//! Stretches of long tours as training instances: what re-construction (`policy::reconstruct`)
//! asks the network to re-plan. A stretch of `clusters` visits of a nearest-neighbour tour of a
//! larger instance (`clusters + 1 ..= segment_source_max_clusters` clusters) becomes a mission of
//! its own (`Problem::subproblem`): departing from the head visited before it (or the base),
//! landing at the head visited after it (or the base), with the packets collected before it on
//! board. So the network sees the density of large instances, landing points anywhere and
//! thousands of packets on board, while it only ever plans `clusters` clusters.

use rand::Rng;

use crate::instance::InstanceDistribution;
use crate::model::{Problem, ProblemError};
use crate::params::Params;
use crate::solvers::nearest_neighbour_order;

/// The largest source instance a run may ask for (its tour costs O(M^2) per training instance).
pub(super) const MAX_SOURCE_CLUSTERS: usize = 10_000;

/// A random stretch of `clusters` visits of a larger instance drawn from `rng`.
pub(super) fn draw_segment(
    clusters: usize,
    source_max_clusters: usize,
    params: &Params,
    rng: &mut impl Rng,
) -> Result<Problem, ProblemError> {
    let source_clusters = rng.gen_range(clusters + 1..=source_max_clusters.max(clusters + 1));
    let instance = InstanceDistribution::default().generate_with(source_clusters, rng);
    let source = Problem::new(&instance, params)?;
    let order = nearest_neighbour_order(&source);
    let first = rng.gen_range(0..=source_clusters - clusters);
    let head = |position: usize| source.clusters[order[position]].head_in_map;
    Ok(source.stretch_of_tour(&order, first..first + clusters, head))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn segments_are_missions_of_the_asked_size_cut_from_larger_tours() {
        let params = Params::default();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let segments: Vec<Problem> = (0..40)
            .map(|_| draw_segment(10, 60, &params, &mut rng).unwrap())
            .collect();
        assert!(segments.iter().all(|s| s.cluster_count() == 10));
        // Most stretches start after other visits and land before further ones.
        let in_flight = segments.iter().filter(|s| s.packets_on_board > 0.0).count();
        let landing_elsewhere = segments
            .iter()
            .filter(|s| s.start_in_map != nalgebra::Point2::origin())
            .count();
        assert!(
            in_flight >= 30 && landing_elsewhere >= 30,
            "{in_flight} {landing_elsewhere}"
        );
    }
}
