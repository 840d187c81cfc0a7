//! The transformer (`model::Policy`) for inference on the CPU, in plain f32 loops: the same
//! function (a test compares the two), without burn's per-operation tensors. At this model's
//! size a decoding step multiplies a few dozen rows by 64 x 64 matrices, and burn's allocations,
//! copies and dispatch per operation cost more than the arithmetic (`docs/POLICY.md`,
//! *Inference on the CPU*).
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
                let cross = self
                    .decoder
                    .iter()
                    .map(|layer| KeysValues {
                        keys: layer.cross_attention.key.forward(&tokens),
                        values: layer.cross_attention.value.forward(&tokens),
                    })
                    .collect();
                let pointer_keys = self.pointer_key.forward(&tokens[d..]);
                EncodedInstance {
                    tokens,
                    cross,
                    pointer_keys,
                }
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
        let keys_values = KeysValues {
            keys: self.attention.key.forward(&tokens),
            values: self.attention.value.forward(&tokens),
        };
        let mut context = vec![0.0; tokens.len()];
        for (query, out) in queries.chunks_exact(d).zip(context.chunks_exact_mut(d)) {
            keys_values.attend(query, heads, |_| false, out);
        }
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
    cross: Vec<KeysValues>,
    /// `[clusters, d]`.
    pointer_keys: Vec<f32>,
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
        let row = RowState {
            history: vec![KeysValues::default(); self.decoder.len()],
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
        for (layer_index, layer) in self.decoder.iter().enumerate() {
            let attention = &layer.self_attention;
            let (queries, keys, values) = (
                attention.query.forward(&x),
                attention.key.forward(&x),
                attention.value.forward(&x),
            );
            for (row, row_state) in state.rows.iter_mut().enumerate() {
                let seen = &mut row_state.history[layer_index];
                seen.keys.extend_from_slice(&keys[row * d..(row + 1) * d]);
                seen.values
                    .extend_from_slice(&values[row * d..(row + 1) * d]);
                let out = &mut context[row * d..(row + 1) * d];
                seen.attend(&queries[row * d..(row + 1) * d], heads, |_| false, out);
            }
            x = add(&x, &attention.output.forward(&context));
            layer.self_norm.apply(&mut x);

            let attention = &layer.cross_attention;
            let queries = attention.query.forward(&x);
            for row in 0..state.rows.len() {
                let row_visited = &visited[row * clusters..(row + 1) * clusters];
                // Token 0, the start, is never masked: the return leg is part of every tour.
                let masked = |token: usize| token > 0 && row_visited[token - 1];
                let out = &mut context[row * d..(row + 1) * d];
                let cross = &instance_of(row).cross[layer_index];
                cross.attend(&queries[row * d..(row + 1) * d], heads, masked, out);
            }
            x = add(&x, &attention.output.forward(&context));
            layer.cross_norm.apply(&mut x);

            x = add(&x, &layer.feed_forward.forward(&x));
            layer.feed_forward_norm.apply(&mut x);
        }
        let queries = self.pointer_query.forward(&x);
        let scale = (d as f32).sqrt();
        let mut log_probs = Vec::with_capacity(state.rows.len() * clusters);
        for (row, query) in queries.chunks_exact(d).enumerate() {
            let keys = &instance_of(row).pointer_keys;
            let first = log_probs.len();
            log_probs.extend(keys.chunks_exact(d).enumerate().map(|(cluster, key)| {
                if visited[row * clusters + cluster] {
                    MASKED_SCORE as f32
                } else {
                    (dot(query, key) / scale).tanh() * self.tanh_clip
                }
            }));
            log_softmax_in_place(&mut log_probs[first..]);
        }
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

/// `y += x w` for `x` `[rows, inputs]`, `w` `[inputs, outputs]`, `y` `[rows, outputs]`: each
/// output sums its products in input order, whatever the instruction set, so the kernels that
/// run where AVX2 or AVX-512 is found give the same bits as the portable one (wider registers
/// only compute more outputs at once, and no multiply-add is fused).
fn multiply(x: &[f32], w: &[f32], inputs: usize, outputs: usize, y: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has the feature the function is compiled for.
            return unsafe { multiply_avx512(x, w, inputs, outputs, y) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: as above.
            return unsafe { multiply_avx2(x, w, inputs, outputs, y) };
        }
    }
    multiply_tiled(x, w, inputs, outputs, y);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn multiply_avx512(x: &[f32], w: &[f32], inputs: usize, outputs: usize, y: &mut [f32]) {
    multiply_tiled(x, w, inputs, outputs, y);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn multiply_avx2(x: &[f32], w: &[f32], inputs: usize, outputs: usize, y: &mut [f32]) {
    multiply_tiled(x, w, inputs, outputs, y);
}

/// Rows and outputs of one register tile.
const TILE_ROWS: usize = 4;
const TILE_OUTPUTS: usize = 32;

/// `multiply` in tiles of `TILE_ROWS` x `TILE_OUTPUTS` accumulators, which the compiler keeps
/// in registers; partial tiles at the edges take the plain loop, in the same order.
#[inline(always)]
fn multiply_tiled(x: &[f32], w: &[f32], inputs: usize, outputs: usize, y: &mut [f32]) {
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

/// Keys and values of a sequence of tokens, `[tokens, d]` each.
#[derive(Clone, Default)]
struct KeysValues {
    keys: Vec<f32>,
    values: Vec<f32>,
}

impl KeysValues {
    /// Multi-head attention of one query (`d` values) over these tokens, the tokens for which
    /// `masked` is true ignored: writes the context (before the output projection) to `out`.
    fn attend(&self, query: &[f32], heads: usize, masked: impl Fn(usize) -> bool, out: &mut [f32]) {
        let d = query.len();
        let head_dim = d / heads;
        let scale = (head_dim as f32).sqrt();
        let tokens = self.keys.len() / d;
        let mut weights = vec![0.0; tokens];
        for head in 0..heads {
            let columns = head * head_dim..(head + 1) * head_dim;
            let query = &query[columns.clone()];
            for (token, weight) in weights.iter_mut().enumerate() {
                *weight = if masked(token) {
                    MASKED_SCORE as f32
                } else {
                    let key = &self.keys[token * d..(token + 1) * d];
                    dot(query, &key[columns.clone()]) / scale
                };
            }
            softmax_in_place(&mut weights);
            let out = &mut out[columns.clone()];
            out.fill(0.0);
            for (token, &weight) in weights.iter().enumerate() {
                let value = &self.values[token * d + head * head_dim..][..head_dim];
                for (o, &v) in out.iter_mut().zip(value) {
                    *o += weight * v;
                }
            }
        }
    }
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

fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn softmax_in_place(x: &mut [f32]) {
    let max = x.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut total = 0.0;
    for v in x.iter_mut() {
        *v = (*v - max).exp();
        total += *v;
    }
    for v in x.iter_mut() {
        *v /= total;
    }
}

fn log_softmax_in_place(x: &mut [f32]) {
    let max = x.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let log_total = x.iter().map(|v| (v - max).exp()).sum::<f32>().ln();
    for v in x.iter_mut() {
        *v = *v - max - log_total;
    }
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
                if !visited[i] {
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
    fn the_cpu_form_computes_the_burn_networks_function() {
        let device = crate::policy::device(crate::params::PolicyDevice::Cpu).unwrap();
        for config in [
            tiny_config(),
            tiny_config().with_packets_on_board_scale(Some(300.0)),
        ] {
            same_function(&TrainedPolicy::initialised(config, &device, 7), 9);
        }
        same_function(&TrainedPolicy::embedded(&device).unwrap(), 12);
        let reconstruction =
            TrainedPolicy::from_embedded(&super::super::model::RECONSTRUCTION_MODEL, &device);
        same_function(&reconstruction.unwrap(), 20);
    }
}
