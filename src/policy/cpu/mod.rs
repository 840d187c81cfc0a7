//! The transformer (`model::Policy`) for inference on the CPU, in plain f32 loops: the same
//! function (a test compares the two), without burn's per-operation tensors, which cost more than
//! the arithmetic when few rows are decoded (`greedy` takes half the time), and with its own
//! layouts for attention (`docs/POLICY.md`, *Inference on the CPU*).
//!
//! Every sum runs in the order the code states (vectorised across outputs, never reassociated)
//! and uses no fused multiply-add, so the log probabilities, and with them every plan, are the
//! same on any machine that runs the same build; burn's matrix kernels pick their blocking and
//! instruction set by the CPU they find.
//!
//! Layout: matrices are row-major `[inputs, outputs]` as burn's `Linear` stores them; a batch
//! of vectors is row-major `[rows, d]`; head `h` of a `d`-vector is its columns
//! `h * d / heads..(h + 1) * d / heads`.

use std::sync::Arc;

use super::features::{FeatureScales, HostFeatures};
use super::model::{step_encoding_values, Policy};
use super::neighbourhood::NearestClusters;
use super::network::{Decoder, EncodedRows, Inference, NetworkConfig, MASKED_SCORE};
use super::{PolicyError, TrainedPolicy};
use crate::model::Problem;

mod attention;
mod kernels;
#[cfg(test)]
mod tests;

use self::attention::*;
use self::kernels::*;

/// A trained transformer's weights as host values, ready to plan on the CPU.
pub struct CpuPolicy {
    scales: FeatureScales,
    d_model: usize,
    heads: usize,
    tanh_clip: f32,
    cluster_embedding: Dense,
    start_embedding: Dense,
    encoder: Vec<CpuEncoderLayer>,
    decoder: Vec<CpuDecoderLayer>,
    pointer_query: Dense,
    pointer_key: Dense,
    neighbourhood: Option<usize>,
    decoder_window: Option<usize>,
}

struct CpuEncoderLayer {
    attention: Heads,
    attention_norm: Norm,
    feed_forward: Mlp,
    feed_forward_norm: Norm,
}

struct CpuDecoderLayer {
    self_attention: Heads,
    self_norm: Norm,
    cross_attention: Heads,
    cross_norm: Norm,
    feed_forward: Mlp,
    feed_forward_norm: Norm,
}

impl CpuPolicy {
    /// The host form of `policy`, which reads features scaled by `scales`.
    pub fn new(policy: &Policy, scales: FeatureScales) -> Self {
        let heads = policy.decoder.first().map_or_else(
            || policy.encoder[0].attention.heads,
            |layer| layer.self_attention.heads,
        );
        Self {
            scales,
            d_model: policy.d_model,
            heads,
            tanh_clip: policy.tanh_clip as f32,
            cluster_embedding: Dense::new(&policy.cluster_embedding),
            start_embedding: Dense::new(&policy.start_embedding),
            encoder: policy
                .encoder
                .iter()
                .map(|layer| CpuEncoderLayer {
                    attention: Heads::new(&layer.attention),
                    attention_norm: Norm::new(&layer.attention_norm),
                    feed_forward: Mlp::new(&layer.feed_forward),
                    feed_forward_norm: Norm::new(&layer.feed_forward_norm),
                })
                .collect(),
            decoder: policy
                .decoder
                .iter()
                .map(|layer| CpuDecoderLayer {
                    self_attention: Heads::new(&layer.self_attention),
                    self_norm: Norm::new(&layer.self_norm),
                    cross_attention: Heads::new(&layer.cross_attention),
                    cross_norm: Norm::new(&layer.cross_norm),
                    feed_forward: Mlp::new(&layer.feed_forward),
                    feed_forward_norm: Norm::new(&layer.feed_forward_norm),
                })
                .collect(),
            pointer_query: Dense::new(&policy.pointer_query),
            pointer_key: Dense::new(&policy.pointer_key),
            neighbourhood: policy.neighbourhood,
            decoder_window: policy.decoder_window,
        }
    }

    pub(crate) fn from_trained(trained: &TrainedPolicy) -> Self {
        Self::new(&trained.network, trained.config.feature_scales())
    }

    /// Encodes each instance of `features`: its tokens, and what the decoder reads of them.
    fn encode_features(&self, features: &HostFeatures) -> CpuEncoded {
        let d = self.d_model;
        let cluster_rows = features.clusters * features.cluster_features;
        let instances = (0..features.instances)
            .map(|instance| {
                let start = &features.start_values
                    [instance * features.start_features..(instance + 1) * features.start_features];
                let clusters = &features.cluster_values
                    [instance * cluster_rows..(instance + 1) * cluster_rows];
                let mut tokens = self.start_embedding.forward(start);
                tokens.extend(self.cluster_embedding.forward(clusters));
                for layer in &self.encoder {
                    tokens = layer.forward(tokens, self.heads, d);
                }
                let cross = self.decoder.iter().map(|layer| {
                    let attention = &layer.cross_attention;
                    (
                        attention.key.forward(&tokens),
                        attention.value.forward(&tokens),
                    )
                });
                let pointer_keys = self.pointer_key.forward(&tokens[d..]);
                let keys = match self.neighbourhood {
                    Some(_) => {
                        let (cross_keys, cross_values) = cross.unzip();
                        DecoderKeys::Local(LocalKeys {
                            nearest: NearestClusters::of(&features.token_positions(instance)),
                            cross_keys,
                            cross_values,
                            pointer_keys,
                        })
                    }
                    None => DecoderKeys::Shared(SharedKeys {
                        cross: cross
                            .map(|(keys, values)| KeysValues::of(&keys, &values, d))
                            .collect(),
                        pointer_keys: transposed(&pointer_keys, d),
                    }),
                };
                EncodedInstance { tokens, keys }
            })
            .collect();
        CpuEncoded {
            instances: Arc::new(instances),
            clusters: features.clusters,
            rows_per_instance: 1,
        }
    }
}

impl CpuEncoderLayer {
    fn forward(&self, tokens: Vec<f32>, heads: usize, d: usize) -> Vec<f32> {
        let queries = self.attention.query.forward(&tokens);
        let keys_values = KeysValues::of(
            &self.attention.key.forward(&tokens),
            &self.attention.value.forward(&tokens),
            d,
        );
        let mut context = vec![0.0; tokens.len()];
        keys_values.attend(&queries, heads, |_, _| false, &mut context);
        let mut x = add(&tokens, &self.attention.output.forward(&context));
        self.attention_norm.apply(&mut x);
        let mut x = add(&x, &self.feed_forward.forward(&x));
        self.feed_forward_norm.apply(&mut x);
        x
    }
}

/// An encoded batch: per instance its tokens (token 0 the start), the cross-attention keys and
/// values of every decoder layer and the pointer's keys of the clusters. Shared by every row
/// that decodes the instance.
#[derive(Clone)]
pub struct CpuEncoded {
    instances: Arc<Vec<EncodedInstance>>,
    clusters: usize,
    rows_per_instance: usize,
}

struct EncodedInstance {
    /// `[clusters + 1, d]`.
    tokens: Vec<f32>,
    keys: DecoderKeys,
}

/// What the decoder's steps read of an instance besides its tokens, laid out for how they read
/// it: a model that sees every token at every step, or a local one (`neighbourhood`).
enum DecoderKeys {
    Shared(SharedKeys),
    Local(LocalKeys),
}

/// For steps that see every token: the rows of an instance attend together, so the keys are
/// transposed (each query's scores come across the tokens at once).
struct SharedKeys {
    /// Per decoder layer, the cross-attention keys and values.
    cross: Vec<KeysValues>,
    /// `[d, clusters]`: the pointer's keys, transposed.
    pointer_keys: Vec<f32>,
}

/// For local steps, each of which gathers a few tokens: the neighbourhoods, and keys and values
/// by token (row-major), so that a token's key is contiguous.
struct LocalKeys {
    nearest: NearestClusters,
    /// Per decoder layer, the cross-attention keys and values, `[clusters + 1, d]`.
    cross_keys: Vec<Vec<f32>>,
    cross_values: Vec<Vec<f32>>,
    /// The pointer's keys, `[clusters, d]`.
    pointer_keys: Vec<f32>,
}

impl EncodedInstance {
    /// The encoding of a model without a neighbourhood (`CpuPolicy::encode_features` lays the
    /// keys out by the model's decoding).
    fn shared(&self) -> &SharedKeys {
        match &self.keys {
            DecoderKeys::Shared(keys) => keys,
            DecoderKeys::Local(_) => unreachable!("a model without a neighbourhood encoded this"),
        }
    }

    /// The encoding of a local model.
    fn local(&self) -> &LocalKeys {
        match &self.keys {
            DecoderKeys::Local(keys) => keys,
            DecoderKeys::Shared(_) => unreachable!("a local model encoded this"),
        }
    }
}

impl CpuEncoded {
    /// The encoded instance that row `row` decodes.
    fn instance_of(&self, row: usize) -> &EncodedInstance {
        &self.instances[row / self.rows_per_instance]
    }
}

impl EncodedRows for CpuEncoded {
    fn instances(&self) -> usize {
        self.instances.len()
    }

    fn clusters(&self) -> usize {
        self.clusters
    }

    fn rows_per_instance(&self) -> usize {
        self.rows_per_instance
    }

    fn with_rows_per_instance(&self, rows: usize) -> Self {
        Self {
            rows_per_instance: rows,
            ..self.clone()
        }
    }
}

/// What the decoder has seen of each row's tour so far.
#[derive(Clone)]
pub struct CpuState {
    rows: Vec<RowState>,
    step: usize,
}

#[derive(Clone)]
struct RowState {
    /// Per decoder layer, the self-attention keys and values of the tokens consumed so far.
    history: Vec<KeysValues>,
    /// The token the next step consumes (0 the start, `m + 1` cluster `m`).
    next_token: usize,
}

impl Decoder for CpuPolicy {
    type Encoded = CpuEncoded;
    type State = CpuState;
    type LogProbs = Vec<f32>;

    fn start_decoding(&self, encoded: &CpuEncoded) -> CpuState {
        // A tour consumes one token per cluster but the last; a window keeps fewer.
        let clusters = encoded.clusters;
        let window = self.decoder_window.filter(|&window| window < clusters);
        let kept = window.unwrap_or(clusters);
        let history = KeysValues::with_window(self.d_model, kept, window.is_some());
        let row = RowState {
            history: vec![history; self.decoder.len()],
            next_token: 0,
        };
        CpuState {
            rows: vec![row; encoded.batch()],
            step: 0,
        }
    }

    fn step(&self, encoded: &CpuEncoded, state: &mut CpuState, visited: &[bool]) -> Vec<f32> {
        let mut x = self.embedded_step(encoded, state);
        // Local decoding: each row's neighbourhood, the open clusters it may see and choose.
        let neighbourhoods: Option<Vec<Vec<usize>>> =
            (self.neighbourhood).map(|k| open_neighbourhoods(encoded, state, visited, k));
        let mut context = vec![0.0; x.len()];
        for (layer_index, layer) in self.decoder.iter().enumerate() {
            let attention = &layer.self_attention;
            let (queries, keys, values) = (
                attention.query.forward(&x),
                attention.key.forward(&x),
                attention.value.forward(&x),
            );
            let d = self.d_model;
            for (row, row_state) in state.rows.iter_mut().enumerate() {
                let seen = &mut row_state.history[layer_index];
                seen.push(
                    &keys[row * d..(row + 1) * d],
                    &values[row * d..(row + 1) * d],
                );
                let out = &mut context[row * d..(row + 1) * d];
                seen.attend(
                    &queries[row * d..(row + 1) * d],
                    self.heads,
                    |_, _| false,
                    out,
                );
            }
            x = add(&x, &attention.output.forward(&context));
            layer.self_norm.apply(&mut x);

            let attention = &layer.cross_attention;
            let queries = attention.query.forward(&x);
            let visible =
                (neighbourhoods.as_deref()).map_or(Visible::Unvisited(visited), Visible::Near);
            self.cross_attend(encoded, layer_index, &queries, visible, &mut context);
            x = add(&x, &attention.output.forward(&context));
            layer.cross_norm.apply(&mut x);

            x = add(&x, &layer.feed_forward.forward(&x));
            layer.feed_forward_norm.apply(&mut x);
        }
        let queries = self.pointer_query.forward(&x);
        state.step += 1;
        match &neighbourhoods {
            Some(neighbourhoods) => self.local_log_probs(encoded, &queries, neighbourhoods),
            None => self.global_log_probs(encoded, &queries, visited),
        }
    }

    fn advance(&self, _encoded: &CpuEncoded, state: &mut CpuState, chosen: &[usize]) {
        for (row_state, &cluster) in state.rows.iter_mut().zip(chosen) {
            row_state.next_token = cluster + 1;
        }
    }

    fn reorder(state: CpuState, rows: &[usize]) -> CpuState {
        CpuState {
            rows: rows.iter().map(|&row| state.rows[row].clone()).collect(),
            step: state.step,
        }
    }
}

/// What a row's cross-attention and pointer see of the clusters.
#[derive(Clone, Copy)]
enum Visible<'a> {
    /// Every cluster its row has not visited (`visited` row by row), and the start.
    Unvisited(&'a [bool]),
    /// Local decoding: the start and each row's open neighbourhood.
    Near(&'a [Vec<usize>]),
}

impl CpuPolicy {
    /// The decoder's input of this step: each row's last chosen token, embedded, plus the
    /// step's position encoding.
    fn embedded_step(&self, encoded: &CpuEncoded, state: &CpuState) -> Vec<f32> {
        let d = self.d_model;
        let position = step_encoding_values(state.step, d);
        let mut x: Vec<f32> = Vec::with_capacity(state.rows.len() * d);
        for (row, row_state) in state.rows.iter().enumerate() {
            let token = row_state.next_token;
            let embedded = &encoded.instance_of(row).tokens[token * d..(token + 1) * d];
            x.extend(embedded.iter().zip(&position).map(|(e, p)| e + p));
        }
        x
    }

    /// Each row's attention over the encoded clusters of layer `layer_index` into `context`.
    fn cross_attend(
        &self,
        encoded: &CpuEncoded,
        layer_index: usize,
        queries: &[f32],
        visible: Visible<'_>,
        context: &mut [f32],
    ) {
        let (d, heads, clusters) = (self.d_model, self.heads, encoded.clusters);
        match visible {
            // Each row attends to the start and its own neighbourhood.
            Visible::Near(neighbourhoods) => {
                let mut tokens = Vec::new();
                for (row, open) in neighbourhoods.iter().enumerate() {
                    tokens.clear();
                    tokens.extend(std::iter::once(0).chain(open.iter().map(|&c| c + 1)));
                    let local = encoded.instance_of(row).local();
                    let keys_values = (
                        &local.cross_keys[layer_index][..],
                        &local.cross_values[layer_index][..],
                    );
                    let (query, out) = (&queries[row * d..][..d], &mut context[row * d..][..d]);
                    attend_tokens(query, heads, keys_values, &tokens, out);
                }
            }
            // The rows of one instance share its keys, so they attend together.
            Visible::Unvisited(visited) => {
                let rows_in_all = queries.len() / d;
                for rows in row_groups(rows_in_all, encoded.rows_per_instance) {
                    // Token 0, the start, is never masked: the return leg is part of every
                    // tour.
                    let masked = |row: usize, token: usize| {
                        token > 0 && visited[(rows.start + row) * clusters + token - 1]
                    };
                    let out = &mut context[rows.start * d..rows.end * d];
                    let cross = &encoded.instance_of(rows.start).shared().cross[layer_index];
                    cross.attend(&queries[rows.start * d..rows.end * d], heads, masked, out);
                }
            }
        }
    }

    /// The pointer's clipped score of a query-key dot product.
    fn pointer(&self, score: f32) -> f32 {
        tanh(score / (self.d_model as f32).sqrt()) * self.tanh_clip
    }

    /// Local decoding's log-probabilities: over each row's open neighbourhood only.
    fn local_log_probs(
        &self,
        encoded: &CpuEncoded,
        queries: &[f32],
        neighbourhoods: &[Vec<usize>],
    ) -> Vec<f32> {
        let (d, clusters) = (self.d_model, encoded.clusters);
        let mut log_probs = vec![MASKED_SCORE as f32; neighbourhoods.len() * clusters];
        let rows = log_probs.chunks_exact_mut(clusters).zip(neighbourhoods);
        for (row, (log_probs, open)) in rows.enumerate() {
            let keys = &encoded.instance_of(row).local().pointer_keys;
            let query = &queries[row * d..][..d];
            for &cluster in open {
                log_probs[cluster] = self.pointer(dot(query, &keys[cluster * d..][..d]));
            }
            log_softmax_over(log_probs, open);
        }
        log_probs
    }

    /// The log-probabilities over every cluster a row has not visited.
    fn global_log_probs(
        &self,
        encoded: &CpuEncoded,
        queries: &[f32],
        visited: &[bool],
    ) -> Vec<f32> {
        let (d, clusters) = (self.d_model, encoded.clusters);
        let rows_in_all = queries.len() / d;
        let mut log_probs = vec![0.0; rows_in_all * clusters];
        for rows in row_groups(rows_in_all, encoded.rows_per_instance) {
            accumulate_scores(
                &queries[rows.start * d..rows.end * d],
                0..d,
                (
                    &encoded.instance_of(rows.start).shared().pointer_keys,
                    clusters,
                    clusters,
                ),
                &mut log_probs[rows.start * clusters..rows.end * clusters],
            );
        }
        for (scores, row_visited) in log_probs
            .chunks_exact_mut(clusters)
            .zip(visited.chunks_exact(clusters))
        {
            for (score, &visited) in scores.iter_mut().zip(row_visited) {
                *score = match visited {
                    true => MASKED_SCORE as f32,
                    false => self.pointer(*score),
                };
            }
        }
        log_softmax_rows(&mut log_probs, clusters);
        log_probs
    }
}

/// Each row's open neighbourhood: the `k` nearest clusters it has not visited, around its last
/// choice.
fn open_neighbourhoods(
    encoded: &CpuEncoded,
    state: &CpuState,
    visited: &[bool],
    k: usize,
) -> Vec<Vec<usize>> {
    let clusters = encoded.clusters;
    (state.rows.iter().enumerate())
        .map(|(row, row_state)| {
            let nearest = &encoded.instance_of(row).local().nearest;
            let row_visited = &visited[row * clusters..(row + 1) * clusters];
            let mut open = Vec::with_capacity(k);
            nearest.nearest_open(row_state.next_token, row_visited, k, &mut open);
            open
        })
        .collect()
}

impl Inference for CpuPolicy {
    type Decoder = CpuPolicy;

    fn decoder(&self) -> &CpuPolicy {
        self
    }

    fn encode(&self, problems: &[&Problem]) -> Result<CpuEncoded, PolicyError> {
        Ok(self.encode_features(&HostFeatures::new(&self.scales, problems)?))
    }
}
