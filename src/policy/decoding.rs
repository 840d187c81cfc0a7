//! Turning a network (a `Decoder`: the transformer or the pointer network in burn, or the
//! transformer's CPU form) into visiting orders: greedy, sampling and beam search.
//!
//! The choice of each step is made on the host from the step's log probabilities: sampling draws
//! by inverse CDF in f64 over the unvisited clusters only, so it can never return a visited
//! cluster (burn's `categorical` can return the last index when its draw exceeds the f32 sum).
//! The last cluster of a tour is forced and costs no network step.

use burn::tensor::Tensor;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::network::index_tensor;
use super::network::{Decoder, EncodedRows, HostLogProbs, TourNetwork};
use crate::parallel::map_in_parallel;

#[non_exhaustive]
pub enum Choice<'a> {
    Greedy,
    Sample(&'a mut ChaCha8Rng),
    /// Sampling with uniform numbers drawn beforehand by `draw_uniforms` for a batch of
    /// `stride` rows, of which these are the rows from `first_row` on: the tours `Sample` would
    /// decode for them in the whole batch, so a batch can be decoded in parts side by side.
    Drawn {
        uniforms: &'a [f64],
        stride: usize,
        first_row: usize,
    },
}

/// The uniform numbers `Choice::Sample` draws from `rng` when it decodes `rows` rows of
/// `clusters` clusters, in its order: one per row and step, step-major (the last step is
/// forced and draws none).
pub(crate) fn draw_uniforms(rng: &mut ChaCha8Rng, clusters: usize, rows: usize) -> Vec<f64> {
    (0..clusters.saturating_sub(1) * rows)
        .map(|_| rng.gen::<f64>())
        .collect()
}

pub struct Rollouts {
    /// One visiting order (cluster indices) per row of the encoded batch.
    pub orders: Vec<Vec<usize>>,
    /// `[batch]`: the log probability of each order, when asked for (training).
    pub log_likelihood: Option<Tensor<1>>,
}

/// Decodes one complete tour per row of `encoded`, with the log probability of each when asked
/// for (training).
pub fn rollout<N: TourNetwork>(
    policy: &N,
    encoded: &N::Encoded,
    choice: Choice,
    track_log_likelihood: bool,
) -> Rollouts {
    let batch = encoded.batch();
    let mut picked = Vec::new();
    let orders = decode(policy, encoded, choice, |log_probs: &Tensor<2>, chosen| {
        if track_log_likelihood {
            let columns = index_tensor(chosen, &log_probs.device()).reshape([batch, 1]);
            picked.push(log_probs.clone().gather(1, columns));
        }
    });
    let log_likelihood = (track_log_likelihood && !picked.is_empty())
        .then(|| Tensor::cat(picked, 1).sum_dim(1).reshape([batch]));
    Rollouts {
        orders,
        log_likelihood,
    }
}

/// One complete tour per row of `encoded` (inference).
pub(crate) fn decode_orders<D: Decoder>(
    policy: &D,
    encoded: &D::Encoded,
    choice: Choice,
) -> Vec<Vec<usize>> {
    decode(policy, encoded, choice, |_, _| {})
}

/// The decoding loop: one complete tour per row; `on_step` sees each network step's log
/// probabilities and the clusters chosen from them (not the forced last one).
fn decode<D: Decoder>(
    policy: &D,
    encoded: &D::Encoded,
    mut choice: Choice,
    mut on_step: impl FnMut(&D::LogProbs, &[usize]),
) -> Vec<Vec<usize>> {
    let batch = encoded.batch();
    let clusters = encoded.clusters();
    let mut state = policy.start_decoding(encoded);
    let mut visited = vec![false; batch * clusters];
    let mut orders = vec![Vec::with_capacity(clusters); batch];
    for step in 0..clusters {
        let chosen: Vec<usize> = if step + 1 == clusters {
            (0..batch)
                .map(|row| last_unvisited(&visited[row * clusters..(row + 1) * clusters]))
                .collect()
        } else {
            let log_probs = policy.step(encoded, &mut state, &visited);
            let host = log_probs.host();
            let chosen: Vec<usize> = (0..batch)
                .map(|row| {
                    let range = row * clusters..(row + 1) * clusters;
                    let (row_log_probs, row_visited) = (&host[range.clone()], &visited[range]);
                    match &mut choice {
                        Choice::Greedy => most_likely(row_log_probs, row_visited),
                        Choice::Sample(rng) => sample(row_log_probs, row_visited, rng.gen()),
                        Choice::Drawn {
                            uniforms,
                            stride,
                            first_row,
                        } => {
                            let uniform = uniforms[step * *stride + *first_row + row];
                            sample(row_log_probs, row_visited, uniform)
                        }
                    }
                })
                .collect();
            on_step(&log_probs, &chosen);
            chosen
        };
        for (row, &cluster) in chosen.iter().enumerate() {
            visited[row * clusters + cluster] = true;
            orders[row].push(cluster);
        }
        if step + 2 < clusters {
            policy.advance(encoded, &mut state, &chosen);
        }
    }
    orders
}

/// `count` tours sampled from the single instance in `encoded`, `chunk` rows decoded together.
/// Each chunk draws with its own generator, seeded in chunk order from `rng`, and the chunks
/// run on all cores; the tours depend on the seed and `chunk` only, not on the core count.
pub(crate) fn sample_tours<D: Decoder>(
    policy: &D,
    encoded: &D::Encoded,
    count: usize,
    chunk: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<usize>> {
    let chunks: Vec<(usize, u64)> = (0..count)
        .step_by(chunk)
        .map(|first| (chunk.min(count - first), rng.gen()))
        .collect();
    let sample_chunk = |&(rows, seed): &(usize, u64)| {
        let mut chunk_rng = ChaCha8Rng::seed_from_u64(seed);
        let repeated = encoded.with_rows_per_instance(rows);
        decode_orders(policy, &repeated, Choice::Sample(&mut chunk_rng))
    };
    map_in_parallel(&chunks, sample_chunk).concat()
}

/// Beam search of width `width` on the single instance in `encoded`; returns the final beams,
/// most probable first.
pub(crate) fn beam_search<D: Decoder>(
    policy: &D,
    encoded: &D::Encoded,
    width: usize,
) -> Vec<Vec<usize>> {
    struct Beam {
        order: Vec<usize>,
        visited: Vec<bool>,
        log_prob: f64,
    }
    let clusters = encoded.clusters();
    let mut beams = vec![Beam {
        order: Vec::with_capacity(clusters),
        visited: vec![false; clusters],
        log_prob: 0.0,
    }];
    let mut state = policy.start_decoding(encoded);
    let mut expanded = encoded.clone();
    for step in 0..clusters.saturating_sub(1) {
        let visited: Vec<bool> = beams.iter().flat_map(|b| b.visited.clone()).collect();
        let log_probs = policy.step(&expanded, &mut state, &visited);
        let host = log_probs.host();
        let mut extensions: Vec<(usize, usize, f64)> = Vec::new();
        for (row, beam) in beams.iter().enumerate() {
            for cluster in (0..clusters).filter(|&c| !beam.visited[c]) {
                let score = beam.log_prob + f64::from(host[row * clusters + cluster]);
                extensions.push((row, cluster, score));
            }
        }
        extensions.sort_unstable_by(|a, b| b.2.total_cmp(&a.2));
        extensions.truncate(width);
        let parents: Vec<usize> = extensions.iter().map(|e| e.0).collect();
        beams = extensions
            .iter()
            .map(|&(row, cluster, log_prob)| {
                let mut beam = Beam {
                    order: beams[row].order.clone(),
                    visited: beams[row].visited.clone(),
                    log_prob,
                };
                beam.order.push(cluster);
                beam.visited[cluster] = true;
                beam
            })
            .collect();
        if step + 2 < clusters {
            state = D::reorder(state, &parents);
            if expanded.batch() != beams.len() {
                expanded = encoded.with_rows_per_instance(beams.len());
            }
            let chosen: Vec<usize> = beams.iter().map(|b| *b.order.last().unwrap()).collect();
            policy.advance(&expanded, &mut state, &chosen);
        }
    }
    beams
        .into_iter()
        .map(|mut beam| {
            beam.order.push(last_unvisited(&beam.visited));
            beam.order
        })
        .collect()
}

fn last_unvisited(visited: &[bool]) -> usize {
    visited
        .iter()
        .rposition(|&v| !v)
        .expect("a tour that is not complete has an unvisited cluster")
}

fn most_likely(log_probs: &[f32], visited: &[bool]) -> usize {
    (0..log_probs.len())
        .filter(|&c| !visited[c])
        .max_by(|&a, &b| log_probs[a].total_cmp(&log_probs[b]))
        .expect("a tour that is not complete has an unvisited cluster")
}

/// The open cluster at `uniform` (in [0, 1)) of the cumulative distribution (inverse CDF).
fn sample(log_probs: &[f32], visited: &[bool], uniform: f64) -> usize {
    // Below this, e^x is exactly 0 in f64, so skipping such clusters (those outside a local
    // model's neighbourhood) changes no sum and no choice, and saves their `exp`.
    const ZERO_IN_F64: f32 = -746.0;
    let open = || (0..log_probs.len()).filter(|&c| !visited[c] && log_probs[c] > ZERO_IN_F64);
    let total: f64 = open().map(|c| f64::from(log_probs[c]).exp()).sum();
    let mut remaining = uniform * total;
    for cluster in open() {
        remaining -= f64::from(log_probs[cluster]).exp();
        if remaining < 0.0 {
            return cluster;
        }
    }
    last_unvisited(visited)
}

#[cfg(test)]
mod tests {
    use super::super::features::FeatureBatch;
    use super::super::network::NetworkConfig;
    use super::super::tests::{problems, tiny_config, tiny_pointer_config};
    use super::super::{ReadingOrder, References};
    use super::*;
    use crate::model::Problem;
    use burn::tensor::Device;

    fn encode<C: NetworkConfig>(
        config: &C,
        network: &C::Network,
        problems: &[Problem],
    ) -> <C::Network as Decoder>::Encoded {
        let refs: Vec<&Problem> = problems.iter().collect();
        let features = FeatureBatch::new(&config.feature_scales(), &refs, &Device::flex()).unwrap();
        network.encode(features)
    }

    fn assert_permutation(order: &[usize], clusters: usize) {
        let mut sorted = order.to_vec();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..clusters).collect::<Vec<_>>(), "{order:?}");
    }

    fn every_decoding_returns_permutations_for<C: NetworkConfig>(config: C) {
        let network = config.init_seeded(&Device::flex(), 0);
        let problems = problems(7, 4, 3);
        let encoded = encode(&config, &network, &problems);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let greedy = rollout(&network, &encoded, Choice::Greedy, false).orders;
        let sampled = rollout(&network, &encoded, Choice::Sample(&mut rng), true);
        assert_eq!(sampled.log_likelihood.unwrap().dims(), [4]);
        for order in greedy.iter().chain(&sampled.orders) {
            assert_permutation(order, 7);
        }
        let single = encode(&config, &network, &problems[1..2]);
        let many = sample_tours(&network, &single, 50, 16, &mut rng);
        assert_eq!(many.len(), 50);
        let beams = beam_search(&network, &single, 10);
        assert_eq!(beams.len(), 10);
        let distinct: std::collections::HashSet<_> = beams.iter().collect();
        assert_eq!(distinct.len(), 10, "beams are distinct tours");
        for order in many.iter().chain(&beams) {
            assert_permutation(order, 7);
        }
    }

    #[test]
    fn every_decoding_returns_permutations() {
        every_decoding_returns_permutations_for(tiny_config());
        every_decoding_returns_permutations_for(tiny_pointer_config());
        for references in [
            References::Embeddings,
            References::EncoderStatesPlusEmbeddings,
        ] {
            every_decoding_returns_permutations_for(
                tiny_pointer_config()
                    .with_references(Some(references))
                    .with_reading_order(Some(ReadingOrder::AngleAroundStart)),
            );
        }
    }

    fn beam_search_is_ordered_for<C: NetworkConfig>(config: C) {
        let network = config.init_seeded(&Device::flex(), 0);
        let encoded = encode(&config, &network, &problems(6, 1, 9));
        let greedy = rollout(&network, &encoded, Choice::Greedy, false).orders;
        assert_eq!(beam_search(&network, &encoded, 1), greedy);
        let log_likelihood = |order: &Vec<usize>| {
            let mut state = network.start_decoding(&encoded);
            let mut visited = vec![false; 6];
            let mut total = 0.0;
            for (step, &cluster) in order.iter().enumerate().take(5) {
                let host = network.step(&encoded, &mut state, &visited).host().to_vec();
                total += f64::from(host[cluster]);
                visited[cluster] = true;
                if step < 4 {
                    network.advance(&encoded, &mut state, &[cluster]);
                }
            }
            total
        };
        let beams = beam_search(&network, &encoded, 8);
        let scores: Vec<f64> = beams.iter().map(log_likelihood).collect();
        assert!(scores.windows(2).all(|w| w[0] >= w[1] - 1e-5), "{scores:?}");
    }

    #[test]
    fn beam_of_width_one_is_greedy_and_the_most_probable_beam_comes_first() {
        beam_search_is_ordered_for(tiny_config());
        beam_search_is_ordered_for(tiny_pointer_config());
    }

    fn sampling_is_seeded_for<C: NetworkConfig>(config: C) {
        let network = config.init_seeded(&Device::flex(), 0);
        let encoded = encode(&config, &network, &problems(8, 1, 4));
        let draw = |seed| {
            sample_tours(
                &network,
                &encoded,
                40,
                16,
                &mut ChaCha8Rng::seed_from_u64(seed),
            )
        };
        assert_eq!(draw(1), draw(1));
        assert_ne!(draw(1), draw(2));
    }

    #[test]
    fn a_batch_decoded_in_parts_with_drawn_uniforms_gives_the_sampled_tours() {
        let config = tiny_config();
        let network = config.init_seeded(&Device::flex(), 0);
        let problems = problems(7, 3, 5);
        let rows = 4;
        let encoded = encode(&config, &network, &problems).with_rows_per_instance(rows);
        let whole = decode_orders(
            &network,
            &encoded,
            Choice::Sample(&mut ChaCha8Rng::seed_from_u64(8)),
        );
        let uniforms = draw_uniforms(&mut ChaCha8Rng::seed_from_u64(8), 7, 3 * rows);
        let parts: Vec<Vec<usize>> = (0..3)
            .flat_map(|instance| {
                let part = encode(&config, &network, &problems[instance..instance + 1]);
                let drawn = Choice::Drawn {
                    uniforms: &uniforms,
                    stride: 3 * rows,
                    first_row: instance * rows,
                };
                decode_orders(&network, &part.with_rows_per_instance(rows), drawn)
            })
            .collect();
        assert_eq!(parts, whole);
        let distinct: std::collections::HashSet<_> = whole.iter().collect();
        assert!(distinct.len() > 1, "the test must sample different tours");
    }

    #[test]
    fn sampling_is_determined_by_the_seed() {
        sampling_is_seeded_for(tiny_config());
        sampling_is_seeded_for(tiny_pointer_config());
    }

    #[test]
    fn sampling_never_returns_a_visited_cluster_even_with_rounding() {
        // All mass on a visited cluster and an f32 total that rounds: the draw still lands on
        // an open one.
        let log_probs = [0.0, -200.0, -200.0];
        let visited = [true, false, false];
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        for _ in 0..100 {
            assert_ne!(sample(&log_probs, &visited, rng.gen()), 0);
        }
    }
}
