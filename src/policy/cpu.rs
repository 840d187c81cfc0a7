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

use burn::nn::{LayerNorm, Linear};
use burn::tensor::Tensor;

use super::features::{FeatureScales, HostFeatures};
use super::model::{step_encoding_values, Attention, FeedForward, Policy, LAYER_NORM_EPSILON};
use super::neighbourhood::NearestClusters;
use super::network::{Decoder, EncodedRows, Inference, NetworkConfig, MASKED_SCORE};
use super::{PolicyError, TrainedPolicy};
use crate::model::Problem;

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

    pub fn from_trained(trained: &TrainedPolicy) -> Self {
        Self::new(&trained.network, trained.config.feature_scales())
    }

    /// Encodes each instance of `features`: its tokens, and what the decoder reads of them.
    pub fn encode_features(&self, features: &HostFeatures) -> CpuEncoded {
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
        let (d, heads, clusters) = (self.d_model, self.heads, encoded.clusters);
        let instance_of = |row: usize| &encoded.instances[row / encoded.rows_per_instance];
        let position = step_encoding_values(state.step, d);
        let mut x: Vec<f32> = Vec::with_capacity(state.rows.len() * d);
        for (row, row_state) in state.rows.iter().enumerate() {
            let token = row_state.next_token;
            let embedded = &instance_of(row).tokens[token * d..(token + 1) * d];
            x.extend(embedded.iter().zip(&position).map(|(e, p)| e + p));
        }
        let mut context = vec![0.0; x.len()];
        // Local decoding: each row's neighbourhood, the open clusters it may see and choose.
        let neighbourhoods: Option<Vec<Vec<usize>>> = self.neighbourhood.map(|k| {
            let rows = state.rows.iter().enumerate();
            rows.map(|(row, row_state)| {
                let nearest = &instance_of(row).local().nearest;
                let row_visited = &visited[row * clusters..(row + 1) * clusters];
                let mut open = Vec::with_capacity(k);
                nearest.nearest_open(row_state.next_token, row_visited, k, &mut open);
                open
            })
            .collect()
        });
        for (layer_index, layer) in self.decoder.iter().enumerate() {
            let attention = &layer.self_attention;
            let (queries, keys, values) = (
                attention.query.forward(&x),
                attention.key.forward(&x),
                attention.value.forward(&x),
            );
            for (row, row_state) in state.rows.iter_mut().enumerate() {
                let seen = &mut row_state.history[layer_index];
                seen.push(
                    &keys[row * d..(row + 1) * d],
                    &values[row * d..(row + 1) * d],
                );
                let out = &mut context[row * d..(row + 1) * d];
                seen.attend(&queries[row * d..(row + 1) * d], heads, |_, _| false, out);
            }
            x = add(&x, &attention.output.forward(&context));
            layer.self_norm.apply(&mut x);

            let attention = &layer.cross_attention;
            let queries = attention.query.forward(&x);
            match &neighbourhoods {
                // Each row attends to the start and its own neighbourhood.
                Some(neighbourhoods) => {
                    let mut tokens = Vec::new();
                    for (row, open) in neighbourhoods.iter().enumerate() {
                        tokens.clear();
                        tokens.extend(std::iter::once(0).chain(open.iter().map(|&c| c + 1)));
                        let local = instance_of(row).local();
                        let keys_values = (
                            &local.cross_keys[layer_index][..],
                            &local.cross_values[layer_index][..],
                        );
                        let (query, out) = (&queries[row * d..][..d], &mut context[row * d..][..d]);
                        attend_tokens(query, heads, keys_values, &tokens, out);
                    }
                }
                // The rows of one instance share its keys, so they attend together.
                None => {
                    for rows in row_groups(state.rows.len(), encoded.rows_per_instance) {
                        // Token 0, the start, is never masked: the return leg is part of every
                        // tour.
                        let masked = |row: usize, token: usize| {
                            token > 0 && visited[(rows.start + row) * clusters + token - 1]
                        };
                        let out = &mut context[rows.start * d..rows.end * d];
                        let cross = &instance_of(rows.start).shared().cross[layer_index];
                        cross.attend(&queries[rows.start * d..rows.end * d], heads, masked, out);
                    }
                }
            }
            x = add(&x, &attention.output.forward(&context));
            layer.cross_norm.apply(&mut x);

            x = add(&x, &layer.feed_forward.forward(&x));
            layer.feed_forward_norm.apply(&mut x);
        }
        let queries = self.pointer_query.forward(&x);
        let scale = (d as f32).sqrt();
        let pointer = |score: f32| tanh(score / scale) * self.tanh_clip;
        if let Some(neighbourhoods) = &neighbourhoods {
            let mut log_probs = vec![MASKED_SCORE as f32; state.rows.len() * clusters];
            let rows = log_probs.chunks_exact_mut(clusters).zip(neighbourhoods);
            for (row, (log_probs, open)) in rows.enumerate() {
                let keys = &instance_of(row).local().pointer_keys;
                let query = &queries[row * d..][..d];
                for &cluster in open {
                    log_probs[cluster] = pointer(dot(query, &keys[cluster * d..][..d]));
                }
                log_softmax_over(log_probs, open);
            }
            state.step += 1;
            return log_probs;
        }
        let mut log_probs = vec![0.0; state.rows.len() * clusters];
        for rows in row_groups(state.rows.len(), encoded.rows_per_instance) {
            accumulate_scores(
                &queries[rows.start * d..rows.end * d],
                0..d,
                (
                    &instance_of(rows.start).shared().pointer_keys,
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
                    false => pointer(*score),
                };
            }
        }
        log_softmax_rows(&mut log_probs, clusters);
        state.step += 1;
        log_probs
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

impl Inference for CpuPolicy {
    type Decoder = CpuPolicy;

    fn decoder(&self) -> &CpuPolicy {
        self
    }

    fn encode(&self, problems: &[&Problem]) -> Result<CpuEncoded, PolicyError> {
        Ok(self.encode_features(&HostFeatures::new(&self.scales, problems)?))
    }
}

/// A linear layer: `x W + b`.
struct Dense {
    inputs: usize,
    outputs: usize,
    /// `[inputs, outputs]`.
    weight: Vec<f32>,
    bias: Option<Vec<f32>>,
}

impl Dense {
    fn new(linear: &Linear) -> Self {
        let [inputs, outputs] = linear.weight.val().dims();
        Self {
            inputs,
            outputs,
            weight: host(linear.weight.val()),
            bias: linear.bias.as_ref().map(|bias| host(bias.val())),
        }
    }

    /// `x` (`[rows, inputs]`) times the weight plus the bias: `[rows, outputs]`.
    fn forward(&self, x: &[f32]) -> Vec<f32> {
        let mut y = vec![0.0; x.len() / self.inputs * self.outputs];
        multiply(x, &self.weight, self.inputs, self.outputs, &mut y);
        if let Some(bias) = &self.bias {
            for out in y.chunks_exact_mut(self.outputs) {
                for (o, &b) in out.iter_mut().zip(bias) {
                    *o += b;
                }
            }
        }
        y
    }
}

/// The widest vector registers this CPU has (checked at run time; cached by `std`). Each hot
/// loop (`wide_registers!`) has a version compiled for each. The arithmetic is the same in all:
/// each sum runs in the order the code states and no multiply-add is fused, so wider registers
/// only compute more independent values at once and every version gives the same bits.
#[derive(Clone, Copy, PartialEq)]
enum Registers {
    Avx512,
    Avx2,
    Portable,
}

fn registers() -> Registers {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return Registers::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return Registers::Avx2;
        }
    }
    Registers::Portable
}

/// `fn name(args) body`, compiled three times (AVX-512, AVX2, portable) and dispatched by
/// `registers()`: a small function of its own per hot loop, so each is vectorised well.
macro_rules! wide_registers {
    ($(#[$attribute:meta])* fn $name:ident($($arg:ident: $type:ty),* $(,)?) $body:block) => {
        $(#[$attribute])*
        fn $name($($arg: $type),*) {
            #[inline(always)]
            fn portable($($arg: $type),*) $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f")]
            fn avx512($($arg: $type),*) {
                portable($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            fn avx2($($arg: $type),*) {
                portable($($arg),*)
            }
            match registers() {
                // SAFETY: the CPU has the feature each version is compiled for.
                #[cfg(target_arch = "x86_64")]
                Registers::Avx512 => unsafe { avx512($($arg),*) },
                #[cfg(target_arch = "x86_64")]
                Registers::Avx2 => unsafe { avx2($($arg),*) },
                _ => portable($($arg),*),
            }
        }
    };
}

/// Rows and outputs of one register tile.
const TILE_ROWS: usize = 4;
const TILE_OUTPUTS: usize = 32;

wide_registers! {
    /// `y += x w` for `x` `[rows, inputs]`, `w` `[inputs, outputs]`, `y` `[rows, outputs]`, each
    /// output summing its products in input order: in tiles of `TILE_ROWS` x `TILE_OUTPUTS`
    /// accumulators, which the compiler keeps in registers; partial tiles at the edges take the
    /// plain loop, in the same order.
    fn multiply(x: &[f32], w: &[f32], inputs: usize, outputs: usize, y: &mut [f32]) {
        let rows = x.len() / inputs;
        let full_rows = rows - rows % TILE_ROWS;
        let full_outputs = outputs - outputs % TILE_OUTPUTS;
        for first_row in (0..full_rows).step_by(TILE_ROWS) {
            for first_output in (0..full_outputs).step_by(TILE_OUTPUTS) {
                let mut tile = [[0.0f32; TILE_OUTPUTS]; TILE_ROWS];
                let rows: [&[f32]; TILE_ROWS] =
                    std::array::from_fn(|r| &x[(first_row + r) * inputs..][..inputs]);
                for (i, weight_row) in w.chunks_exact(outputs).enumerate().take(inputs) {
                    let weights: &[f32; TILE_OUTPUTS] = weight_row[first_output..][..TILE_OUTPUTS]
                        .try_into()
                        .expect("a tile's width");
                    for (accumulators, row) in tile.iter_mut().zip(&rows) {
                        let a = row[i];
                        for (acc, &weight) in accumulators.iter_mut().zip(weights) {
                            *acc += a * weight;
                        }
                    }
                }
                for (r, accumulators) in tile.iter().enumerate() {
                    let out = &mut y[(first_row + r) * outputs + first_output..][..TILE_OUTPUTS];
                    for (o, &acc) in out.iter_mut().zip(accumulators) {
                        *o += acc;
                    }
                }
            }
        }
        // The edges, row by row, each output still summed in input order.
        for row in 0..rows {
            let first_output = if row < full_rows { full_outputs } else { 0 };
            let out = &mut y[row * outputs + first_output..(row + 1) * outputs];
            for i in 0..inputs {
                let a = x[row * inputs + i];
                let weights = &w[i * outputs + first_output..(i + 1) * outputs];
                for (o, &weight) in out.iter_mut().zip(weights) {
                    *o += a * weight;
                }
            }
        }
    }
}

/// Multi-head attention's four projections (`model::Attention`).
struct Heads {
    query: Dense,
    key: Dense,
    value: Dense,
    output: Dense,
}

impl Heads {
    fn new(attention: &Attention) -> Self {
        Self {
            query: Dense::new(&attention.query),
            key: Dense::new(&attention.key),
            value: Dense::new(&attention.value),
            output: Dense::new(&attention.output),
        }
    }
}

/// Keys and values of a sequence of tokens, in columns `first..first + tokens` of their
/// storage: the keys transposed, `[d, capacity]` (so a query's scores are computed across tokens
/// at once), the values `[capacity, d]`.
#[derive(Clone)]
struct KeysValues {
    keys: Vec<f32>,
    values: Vec<f32>,
    first: usize,
    tokens: usize,
    capacity: usize,
    /// At most this many tokens are kept (the decoder's window): a push beyond drops the
    /// oldest.
    window: usize,
}

impl KeysValues {
    /// Room for the last `window` of any number of tokens of `d` values, none there yet. With a
    /// window, the storage holds twice that, so the kept tokens move to its front once every
    /// `window` pushes rather than at every push.
    fn with_window(d: usize, window: usize, windowed: bool) -> Self {
        let capacity = if windowed { 2 * window } else { window };
        Self {
            keys: vec![0.0; d * capacity],
            values: vec![0.0; d * capacity],
            first: 0,
            tokens: 0,
            capacity,
            window,
        }
    }

    /// `keys` and `values` `[tokens, d]`.
    fn of(keys: &[f32], values: &[f32], d: usize) -> Self {
        let tokens = keys.len() / d;
        Self {
            keys: transposed(keys, d),
            values: values.to_vec(),
            first: 0,
            tokens,
            capacity: tokens,
            window: tokens,
        }
    }

    fn push(&mut self, key: &[f32], value: &[f32]) {
        let d = key.len();
        if self.tokens == self.window {
            self.first += 1;
            self.tokens -= 1;
        }
        if self.first + self.tokens == self.capacity {
            let kept = self.first..self.first + self.tokens;
            for keys in self.keys.chunks_exact_mut(self.capacity) {
                keys.copy_within(kept.clone(), 0);
            }
            self.values.copy_within(kept.start * d..kept.end * d, 0);
            self.first = 0;
        }
        let column = self.first + self.tokens;
        for (dim, &k) in key.iter().enumerate() {
            self.keys[dim * self.capacity + column] = k;
        }
        self.values[column * d..(column + 1) * d].copy_from_slice(value);
        self.tokens += 1;
    }

    /// Multi-head attention of a group of queries (`[rows, d]`) over these tokens, the tokens
    /// for which `masked(row, token)` is true ignored: writes each row's context (before the
    /// output projection) to `out` (`[rows, d]`). The rows are taken `ATTENTION_GROUP` at a
    /// time, so each key is read once per group.
    fn attend(
        &self,
        queries: &[f32],
        heads: usize,
        masked: impl Fn(usize, usize) -> bool,
        out: &mut [f32],
    ) {
        let d = self.keys.len() / self.capacity.max(1);
        let head_dim = d / heads;
        let scale = (head_dim as f32).sqrt();
        let (rows, tokens) = (queries.len() / d, self.tokens);
        // Per head, per row of the group, per token.
        let mut weights = vec![0.0; heads * ATTENTION_GROUP.min(rows) * tokens];
        for first in (0..rows).step_by(ATTENTION_GROUP) {
            let group = ATTENTION_GROUP.min(rows - first);
            let group_queries = &queries[first * d..(first + group) * d];
            let weights = &mut weights[..heads * group * tokens];
            weights.fill(0.0);
            for (head, head_weights) in weights.chunks_exact_mut(group * tokens).enumerate() {
                let columns = head * head_dim..(head + 1) * head_dim;
                let keys = (&self.keys[self.first..], self.capacity, tokens);
                accumulate_scores(group_queries, columns, keys, head_weights);
                for (row, row_weights) in head_weights.chunks_exact_mut(tokens).enumerate() {
                    for (token, weight) in row_weights.iter_mut().enumerate() {
                        *weight = match masked(first + row, token) {
                            true => MASKED_SCORE as f32,
                            false => *weight / scale,
                        };
                    }
                }
            }
            softmax_rows(weights, tokens);
            let out = &mut out[first * d..(first + group) * d];
            let values = &self.values[self.first * d..];
            weighted_values(weights, (heads, group, tokens), values, out);
        }
    }
}

/// Multi-head attention of one query (`[d]`) over the tokens `tokens` (in that order) of
/// `keys` and `values` (both `[tokens, d]`): writes its context (before the output
/// projection) to `out` (`[d]`).
fn attend_tokens(
    query: &[f32],
    heads: usize,
    (keys, values): (&[f32], &[f32]),
    tokens: &[usize],
    out: &mut [f32],
) {
    let d = query.len();
    let head_dim = d / heads;
    let scale = (head_dim as f32).sqrt();
    let n = tokens.len();
    let mut weights = vec![0.0; heads * n];
    for (j, &token) in tokens.iter().enumerate() {
        let key = &keys[token * d..][..d];
        for head in 0..heads {
            let columns = head * head_dim..(head + 1) * head_dim;
            weights[head * n + j] = dot(&query[columns.clone()], &key[columns]) / scale;
        }
    }
    softmax_rows(&mut weights, n);
    out.fill(0.0);
    for (j, &token) in tokens.iter().enumerate() {
        let value = &values[token * d..][..d];
        for (head, (out, value)) in out
            .chunks_exact_mut(head_dim)
            .zip(value.chunks_exact(head_dim))
            .enumerate()
        {
            let weight = weights[head * n + j];
            for (o, &v) in out.iter_mut().zip(value) {
                *o += weight * v;
            }
        }
    }
}

/// `sum a[i] b[i]` as 8 interleaved partial sums, added in lane order at the end: a fixed order
/// (the same bits on every machine) that vectorises.
#[inline(always)]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    const LANES: usize = 8;
    let mut lanes = [0.0f32; LANES];
    let (a_chunks, b_chunks) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail = a_chunks.remainder().iter().zip(b_chunks.remainder());
    let tail = tail.fold(0.0, |sum, (x, y)| sum + x * y);
    for (a, b) in a_chunks.zip(b_chunks) {
        for lane in 0..LANES {
            lanes[lane] += a[lane] * b[lane];
        }
    }
    lanes.iter().fold(0.0, |sum, lane| sum + lane) + tail
}

/// Queries attended together over the same keys (`KeysValues::attend`).
const ATTENTION_GROUP: usize = 8;

/// The groups of consecutive rows that decode the same instance, at most `ATTENTION_GROUP`
/// each.
fn row_groups(
    rows: usize,
    rows_per_instance: usize,
) -> impl Iterator<Item = std::ops::Range<usize>> {
    (0..rows).step_by(rows_per_instance).flat_map(move |first| {
        let end = (first + rows_per_instance).min(rows);
        (first..end)
            .step_by(ATTENTION_GROUP)
            .map(move |start| start..(start + ATTENTION_GROUP).min(end))
    })
}

/// The feed-forward block: `W2 relu(W1 x + b1) + b2`.
struct Mlp {
    hidden: Dense,
    output: Dense,
}

impl Mlp {
    fn new(feed_forward: &FeedForward) -> Self {
        Self {
            hidden: Dense::new(&feed_forward.hidden),
            output: Dense::new(&feed_forward.output),
        }
    }

    fn forward(&self, x: &[f32]) -> Vec<f32> {
        let mut hidden = self.hidden.forward(x);
        for h in &mut hidden {
            *h = h.max(0.0);
        }
        self.output.forward(&hidden)
    }
}

/// Layer normalisation over each `d`-row.
struct Norm {
    gamma: Vec<f32>,
    beta: Option<Vec<f32>>,
}

impl Norm {
    fn new(norm: &LayerNorm) -> Self {
        Self {
            gamma: host(norm.gamma.val()),
            beta: norm.beta.as_ref().map(|beta| host(beta.val())),
        }
    }

    fn apply(&self, x: &mut [f32]) {
        let d = self.gamma.len();
        for row in x.chunks_exact_mut(d) {
            let mean = row.iter().sum::<f32>() / d as f32;
            let variance = row.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / d as f32;
            let inverse = 1.0 / (variance + LAYER_NORM_EPSILON as f32).sqrt();
            for (i, v) in row.iter_mut().enumerate() {
                *v = (*v - mean) * inverse * self.gamma[i];
                if let Some(beta) = &self.beta {
                    *v += beta[i];
                }
            }
        }
    }
}

fn host<const D: usize>(tensor: Tensor<D>) -> Vec<f32> {
    tensor
        .into_data()
        .try_to_vec()
        .expect("the policy's weights are f32")
}

fn add(a: &[f32], b: &[f32]) -> Vec<f32> {
    a.iter().zip(b).map(|(x, y)| x + y).collect()
}

/// `[n, d]` to `[d, n]`.
fn transposed(x: &[f32], d: usize) -> Vec<f32> {
    let n = x.len() / d;
    let mut out = vec![0.0; x.len()];
    for (i, row) in x.chunks_exact(d).enumerate() {
        for (dim, &v) in row.iter().enumerate() {
            out[dim * n + i] = v;
        }
    }
    out
}

wide_registers! {
    /// `scores[r][i] += sum over dims of queries[r][dim] keys[dim][i]` for each row `r` of `queries`
    /// (`[rows, d]`) and `n` keys transposed with row stride `stride` (`keys[dim * stride + i]`),
    /// summed in dimension order; `scores` is `[rows, n]`.
    fn accumulate_scores(
        queries: &[f32],
        dims: std::ops::Range<usize>,
        keys: (&[f32], usize, usize),
        scores: &mut [f32],
    ) {
        let (keys, stride, n) = keys;
        if n == 0 {
            return;
        }
        let d = queries.len() / (scores.len() / n);
        for dim in dims {
            let keys = &keys[dim * stride..][..n];
            for (query, row_scores) in queries.chunks_exact(d).zip(scores.chunks_exact_mut(n)) {
                let q = query[dim];
                for (score, &k) in row_scores.iter_mut().zip(keys) {
                    *score += q * k;
                }
            }
        }
    }
}

wide_registers! {
    /// Each row's context: `out[r][head] = sum over tokens t of weights[head][r][t] values[t][head]`
    /// (`weights` `[heads, rows, tokens]`, `values` `[tokens, d]`, `out` `[rows, d]`), summed in
    /// token order.
    fn weighted_values(
        weights: &[f32],
        shape: (usize, usize, usize),
        values: &[f32],
        out: &mut [f32],
    ) {
        let (heads, rows, tokens) = shape;
        let d = out.len() / rows;
        let head_dim = d / heads;
        for (row, out) in out.chunks_exact_mut(d).enumerate() {
            out.fill(0.0);
            for (token, value) in values.chunks_exact(d).take(tokens).enumerate() {
                // A masked token (weight exactly 0 in every head) adds nothing.
                let weight = |head: usize| weights[(head * rows + row) * tokens + token];
                if (0..heads).all(|head| weight(head) == 0.0) {
                    continue;
                }
                for (head, (out, value)) in out
                    .chunks_exact_mut(head_dim)
                    .zip(value.chunks_exact(head_dim))
                    .enumerate()
                {
                    let weight = weight(head);
                    for (o, &v) in out.iter_mut().zip(value) {
                        *o += weight * v;
                    }
                }
            }
        }
    }
}

wide_registers! {
    /// The softmax of each `n`-row of `x`, in place.
    fn softmax_rows(x: &mut [f32], n: usize) {
        for row in x.chunks_exact_mut(n) {
            softmax_in_place(row);
        }
    }
}

wide_registers! {
    /// The log-softmax of each `n`-row of `x`, in place.
    fn log_softmax_rows(x: &mut [f32], n: usize) {
        for row in x.chunks_exact_mut(n) {
            log_softmax_in_place(row);
        }
    }
}

fn softmax_in_place(x: &mut [f32]) {
    let max = x.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    for v in x.iter_mut() {
        *v = exp(*v - max);
    }
    let total: f32 = x.iter().sum();
    for v in x.iter_mut() {
        *v /= total;
    }
}

/// The log-softmax of `x` where only the entries `open` can be non-zero (the others hold
/// `MASKED_SCORE`): the same values as `log_softmax_in_place`, at the cost of `open` alone.
fn log_softmax_over(x: &mut [f32], open: &[usize]) {
    let max = open.iter().map(|&i| x[i]).fold(f32::NEG_INFINITY, f32::max);
    let total: f32 = open.iter().map(|&i| exp(x[i] - max)).sum();
    let log_total = f64::from(total).ln() as f32;
    let masked = MASKED_SCORE as f32 - max - log_total;
    let mut open = open.iter().peekable();
    for (i, v) in x.iter_mut().enumerate() {
        if open.next_if_eq(&&i).is_some() {
            *v = *v - max - log_total;
        } else {
            *v = masked;
        }
    }
}

#[inline(always)]
fn log_softmax_in_place(x: &mut [f32]) {
    let max = x.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let total: f32 = x.iter().map(|&v| exp(v - max)).sum();
    // In f64: the f32 result is the same whichever libm rounds it.
    let log_total = f64::from(total).ln() as f32;
    for v in x.iter_mut() {
        *v = *v - max - log_total;
    }
}

/// `e^x` from basic operations only (Cephes' `expf`: x = n ln 2 + r, a degree-6 polynomial in r,
/// 2^n from the exponent bits), so it gives the same bits on every machine, unlike the
/// platform's libm, whose implementation is picked by the CPU; within 2 ulp for x <= 88; 0 below
/// -87.3 (where f32 underflows), which masked scores reach. Branch-free, so loops of it vectorise.
#[inline(always)]
fn exp(x: f32) -> f32 {
    const LOG2_E: f32 = std::f32::consts::LOG2_E;
    const LN2_HIGH: f32 = 0.693_359_4;
    const LN2_LOW: f32 = -2.121_944_4e-4;
    // Adding 1.5 * 2^23 rounds to an integer, which then sits in the low mantissa bits.
    const ROUNDER: f32 = 12_582_912.0;
    let clamped = x.clamp(-87.3, 88.0);
    let biased = clamped * LOG2_E + ROUNDER;
    let n = biased - ROUNDER;
    let r = clamped - n * LN2_HIGH - n * LN2_LOW;
    let p = ((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r
        + 1.666_666_5e-1)
        * r
        + 0.5;
    let y = p * r * r + r + 1.0;
    let exponent = (biased.to_bits() as i32 - ROUNDER.to_bits() as i32 + 127) as u32;
    let scaled = y * f32::from_bits(exponent << 23);
    if x < -87.3 {
        0.0
    } else {
        scaled
    }
}

/// `tanh` through `exp`, for the same reason.
#[inline(always)]
fn tanh(x: f32) -> f32 {
    let e = exp(-2.0 * x.abs());
    ((1.0 - e) / (1.0 + e)).copysign(x)
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::super::decoding::{decode_orders, Choice};
    use super::super::tests::{problems, tiny_config};
    use super::*;

    /// The CPU form's log probabilities equal burn's, step after step, for several rows per
    /// instance with different visited clusters.
    fn same_function(trained: &TrainedPolicy, clusters: usize) {
        let cpu = CpuPolicy::from_trained(trained);
        let problems = problems(clusters, 2, 21);
        let refs: Vec<&Problem> = problems.iter().collect();
        let rows = 3;
        let burn_encoded = trained.encode(&refs).unwrap().with_rows_per_instance(rows);
        let cpu_encoded = cpu.encode(&refs).unwrap().with_rows_per_instance(rows);
        let network = &trained.network;
        let (mut burn_state, mut cpu_state) = (
            network.start_decoding(&burn_encoded),
            cpu.start_decoding(&cpu_encoded),
        );
        let batch = 2 * rows;
        let mut visited = vec![false; batch * clusters];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for step in 0..clusters - 1 {
            let expected = network
                .step(&burn_encoded, &mut burn_state, &visited)
                .into_data()
                .try_to_vec::<f32>()
                .unwrap();
            let found = cpu.step(&cpu_encoded, &mut cpu_state, &visited);
            for (i, (e, f)) in expected.iter().zip(&found).enumerate() {
                // Clusters a step may not choose (visited, or outside a local model's
                // neighbourhood) are near `MASKED_SCORE` in both, where an f32 ulp is 1e-3.
                let blocked = |p: f32| p < MASKED_SCORE as f32 / 2.0;
                assert_eq!(
                    blocked(*e),
                    blocked(*f),
                    "step {step}, entry {i}: {e} vs {f}"
                );
                if !blocked(*e) {
                    assert!((e - f).abs() < 1e-4, "step {step}, entry {i}: {e} vs {f}");
                }
            }
            // Each row visits a random open cluster next.
            let chosen: Vec<usize> = (0..batch)
                .map(|row| {
                    let open: Vec<usize> = (0..clusters)
                        .filter(|&c| !visited[row * clusters + c])
                        .collect();
                    open[rng.gen_range(0..open.len())]
                })
                .collect();
            for (row, &cluster) in chosen.iter().enumerate() {
                visited[row * clusters + cluster] = true;
            }
            network.advance(&burn_encoded, &mut burn_state, &chosen);
            cpu.advance(&cpu_encoded, &mut cpu_state, &chosen);
        }
        let burn_greedy = decode_orders(network, &trained.encode(&refs).unwrap(), Choice::Greedy);
        let cpu_greedy = decode_orders(&cpu, &cpu.encode(&refs).unwrap(), Choice::Greedy);
        assert_eq!(burn_greedy, cpu_greedy);
    }

    #[test]
    fn exp_and_tanh_are_accurate() {
        for i in -1000..=1000 {
            let x = i as f32 * 0.087;
            let exact = f64::from(x).exp();
            let relative = (f64::from(exp(x)) - exact).abs() / exact;
            assert!(relative < 3e-7, "exp({x}): {} vs {exact}", exp(x));
            let exact = f64::from(x).tanh();
            assert!((f64::from(tanh(x)) - exact).abs() < 3e-7, "tanh({x})");
        }
        assert_eq!(exp(-87.31), 0.0);
        assert_eq!(exp(MASKED_SCORE as f32), 0.0);
        assert!(exp(-87.29) > 0.0);
    }

    #[test]
    fn the_cpu_form_computes_the_burn_networks_function() {
        let device = crate::policy::device(crate::params::PolicyDevice::Cpu).unwrap();
        for config in [
            tiny_config(),
            tiny_config().with_packets_on_board_scale(Some(300.0)),
            // Local decoding, with a window short enough to move its tokens to the front once.
            tiny_config()
                .with_neighbourhood(Some(3))
                .with_decoder_window(Some(3)),
        ] {
            same_function(&TrainedPolicy::initialised(config, &device, 7), 9);
        }
        same_function(&TrainedPolicy::embedded(&device).unwrap(), 12);
        let reconstruction =
            TrainedPolicy::from_embedded(&super::super::model::RECONSTRUCTION_MODEL, &device);
        same_function(&reconstruction.unwrap(), 20);
    }
}
