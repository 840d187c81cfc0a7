//! Random tours and random changes to tours, shared by the stochastic solvers. A tour is the
//! sequence of global candidate indices, so a move on the order carries each cluster's point.

use rand::seq::SliceRandom;
use rand::Rng;

use crate::model::Problem;

/// A uniformly random order with a uniformly random candidate in every cluster.
pub(crate) fn random_tour(problem: &Problem, rng: &mut impl Rng) -> Vec<usize> {
    let k = problem.candidates_per_cluster;
    let mut tour: Vec<usize> = (0..problem.cluster_count())
        .map(|c| c * k + rng.gen_range(0..k))
        .collect();
    tour.shuffle(rng);
    tour
}

/// One random change: swap two visits, reverse a stretch, or move one visit's hover point.
pub(crate) fn random_neighbour(problem: &Problem, tour: &mut [usize], rng: &mut impl Rng) {
    let n = tour.len();
    match rng.gen_range(0..3) {
        0 if n >= 2 => {
            let (a, b) = (rng.gen_range(0..n), rng.gen_range(0..n));
            tour.swap(a, b);
        }
        1 if n >= 2 => {
            let (a, b) = (rng.gen_range(0..n), rng.gen_range(0..n));
            tour[a.min(b)..=a.max(b)].reverse();
        }
        _ => {
            let k = problem.candidates_per_cluster;
            let at = rng.gen_range(0..n);
            tour[at] = problem.cluster_of(tour[at]) * k + rng.gen_range(0..k);
        }
    }
}

/// Order crossover (OX): a stretch of `first` in place, the other clusters in `second`'s order,
/// each visit keeping the hover point of the parent it comes from.
pub(crate) fn order_crossover(
    problem: &Problem,
    first: &[usize],
    second: &[usize],
    child: &mut Vec<usize>,
    taken: &mut Vec<bool>,
    rng: &mut impl Rng,
) {
    let n = first.len();
    let (a, b) = (rng.gen_range(0..n), rng.gen_range(0..n));
    let (lo, hi) = (a.min(b), a.max(b));
    taken.clear();
    taken.resize(problem.cluster_count(), false);
    for &p in &first[lo..=hi] {
        taken[problem.cluster_of(p)] = true;
    }
    child.clear();
    let mut rest = second
        .iter()
        .copied()
        .filter(|&p| !taken[problem.cluster_of(p)]);
    child.extend(rest.by_ref().take(lo));
    child.extend_from_slice(&first[lo..=hi]);
    child.extend(rest);
}

/// The double-bridge kick of iterated local search: cut into four stretches A B C D and
/// reconnect as A C B D, a change that 2-opt and relocate cannot undo in one move.
pub(crate) fn double_bridge(tour: &mut Vec<usize>, rng: &mut impl Rng) {
    let n = tour.len();
    if n < 4 {
        tour.shuffle(rng);
        return;
    }
    let mut cuts = [
        rng.gen_range(1..n),
        rng.gen_range(1..n),
        rng.gen_range(1..n),
    ];
    cuts.sort_unstable();
    let [i, j, l] = cuts;
    let mut kicked = Vec::with_capacity(n);
    kicked.extend_from_slice(&tour[..i]);
    kicked.extend_from_slice(&tour[j..l]);
    kicked.extend_from_slice(&tour[i..j]);
    kicked.extend_from_slice(&tour[l..]);
    *tour = kicked;
}

/// A local double bridge: two adjacent stretches of at most `max_stretch` visits each, at a
/// random place, swapped (A B -> B A), in place. Returns where the first begins, where the
/// second begins now and where both end (exclusive). A tour of one visit stays as it is.
pub(crate) fn swap_adjacent_stretches(
    tour: &mut [usize],
    max_stretch: usize,
    rng: &mut impl Rng,
) -> (usize, usize, usize) {
    let n = tour.len();
    if n < 2 {
        return (0, 0, n);
    }
    let first = rng.gen_range(1..=max_stretch.clamp(1, n - 1));
    let second = rng.gen_range(1..=max_stretch.clamp(1, n - first));
    let lo = rng.gen_range(0..=n - first - second);
    tour[lo..lo + first + second].rotate_left(first);
    (lo, lo + second, lo + first + second)
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::evaluation::Tour;
    use crate::instance::InstanceDistribution;
    use crate::params::Params;
    use crate::solvers::tests::assert_valid_tour;

    #[test]
    fn moves_keep_tours_valid() {
        let instance = InstanceDistribution::default().generate(9, 4);
        let problem = Problem::new(&instance, &Params::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let (mut child, mut taken) = (Vec::new(), Vec::new());
        for _ in 0..500 {
            let mut a = random_tour(&problem, &mut rng);
            let b = random_tour(&problem, &mut rng);
            random_neighbour(&problem, &mut a, &mut rng);
            double_bridge(&mut a, &mut rng);
            swap_adjacent_stretches(&mut a, 5, &mut rng);
            order_crossover(&problem, &a, &b, &mut child, &mut taken, &mut rng);
            for tour in [&a, &child] {
                assert_valid_tour(
                    &problem,
                    &Tour {
                        points: tour.clone(),
                    },
                );
            }
        }
    }
}
