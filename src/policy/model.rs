//! The transformer of paper section III-A,B: an encoder over the clusters and an autoregressive
//! decoder with a single-head pointer.
//!
//! Token 0 is the start `c0`, token `m + 1` is cluster `m`. The decoder consumes one token per
//! step (the encoder output of the cluster just visited, token 0 at the first step, plus the
//! sinusoidal encoding of the step) and keeps its self-attention keys and values in a
//! `DecoderState`, so each step costs one token. The encoder's cross-attention keys/values and the
//! pointer keys are computed once per instance in `Encoded`. A token's decoder representation is
//! the one computed at its own step (with the visited mask of that step); training and inference
//! both decode this way, so they see the same function.

use std::sync::Arc;

use burn::config::Config;
use burn::module::Module;
use burn::nn::{LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::tensor::activation::{log_softmax, relu, softmax};
use burn::tensor::{Bool, Device, Int, Tensor, TensorData};

use super::features::{FeatureBatch, FeatureScales};
use super::neighbourhood::{blocked_outside_neighbourhoods, NearestClusters};
use super::network::{
    index_tensor, row_tokens, visited_mask, Decoder, EmbeddedModel, EncodedRows, NetworkConfig,
    TourNetwork, MASKED_SCORE,
};

/// Every layer norm's epsilon (burn's default; the CPU form uses the same).
pub(super) const LAYER_NORM_EPSILON: f64 = 1e-5;

#[derive(Config, Debug, PartialEq)]
pub struct PolicyConfig {
    /// Candidate hover points per cluster the model reads (3 numbers each); 25 with L_sub = 5.
    #[config(default = 25)]
    pub candidates_per_cluster: usize,
    #[config(default = 64)]
    pub d_model: usize,
    #[config(default = 8)]
    pub heads: usize,
    #[config(default = 3)]
    pub encoder_layers: usize,
    #[config(default = 2)]
    pub decoder_layers: usize,
    #[config(default = 256)]
    pub feed_forward: usize,
    /// C of the pointer `C tanh(q k / sqrt(d))`.
    #[config(default = 10.0)]
    pub tanh_clip: f64,
    /// Coordinates (m) are divided by this before they enter the model.
    #[config(default = 3000.0)]
    pub position_scale_m: f64,
    /// Node counts are divided by this before they enter the model.
    #[config(default = 30.0)]
    pub node_count_scale: f64,
    /// Conditioned on the mission's state: the start token also reads the landing point and
    /// the packets on board, divided by this (`None`: a model that reads only where the UAV
    /// is, like every model trained before missions in progress).
    #[config(default = "None")]
    pub packets_on_board_scale: Option<f64>,
    /// Local decoding (`neighbourhood`): each step's cross-attention and pointer see only the
    /// start and this many open clusters nearest to where the UAV is (`None`: every open
    /// cluster).
    #[config(default = "None")]
    pub neighbourhood: Option<usize>,
    /// The decoder's self-attention reads only the last this many tokens of the tour (`None`:
    /// all of them). With `neighbourhood`, a step costs the same at any M.
    #[config(default = "None")]
    pub decoder_window: Option<usize>,
}

/// The transformer `reconstruct` uses: `models/twa` trained further on stretches of long tours
/// (`train --segment-fraction`), better at re-planning stretches and worse at whole tours than
/// the model it started from (`models/twa-rc/MODEL_CARD.md`).
pub(crate) const RECONSTRUCTION_MODEL: EmbeddedModel = EmbeddedModel {
    folder: "models/twa-rc",
    config_json: include_str!("../../models/twa-rc/policy.json"),
    weights: include_bytes!("../../models/twa-rc/policy.bpk"),
};

/// `models/twa` trained further on 20-80 clusters, then on 30-60 at a lower learning rate
/// (`models/twa-large/MODEL_CARD.md`).
const LARGE_INSTANCE_MODEL: EmbeddedModel = EmbeddedModel {
    folder: "models/twa-large",
    config_json: include_str!("../../models/twa-large/policy.json"),
    weights: include_bytes!("../../models/twa-large/policy.bpk"),
};

/// `LARGE_INSTANCE_MODEL`'s run, from before its last stage, trained further on 60-100 clusters,
/// then on 80-120 at a lower learning rate (`models/twa-xl/MODEL_CARD.md`).
const EXTRA_LARGE_INSTANCE_MODEL: EmbeddedModel = EmbeddedModel {
    folder: "models/twa-xl",
    config_json: include_str!("../../models/twa-xl/policy.json"),
    weights: include_bytes!("../../models/twa-xl/policy.bpk"),
};

/// `LARGE_INSTANCE_MODEL`'s run, from before its last stages, trained further with local
/// decoding (`neighbourhood` and `decoder_window` 24) on 30-120 clusters, so that a step of its
/// decoder costs the same at any M (`models/twa-local/MODEL_CARD.md`).
const LOCAL_DECODING_MODEL: EmbeddedModel = EmbeddedModel {
    folder: "models/twa-local",
    config_json: include_str!("../../models/twa-local/policy.json"),
    weights: include_bytes!("../../models/twa-local/policy.bpk"),
};

/// The shipped transformers of `greedy` and `beam`, each with the most clusters of the
/// instances it plans (the last plans every larger one too). Each is the better of two
/// neighbours on its side of the split (`docs/BENCHMARKS.md`, *A lower learning rate: greedy's
/// targets*): `models/twa` (trained on up to 20 clusters) against `LARGE_INSTANCE_MODEL` is
/// 1.2 / 0.4 % better at 22 / 23 and 0.3 / 0.7 % worse at 24 / 25; `LARGE_INSTANCE_MODEL`
/// against `EXTRA_LARGE_INSTANCE_MODEL` 0.4 / 0.2 % better at 45 / 60 and 0.2 / 0.4 % worse at
/// 65 / 70.
pub(crate) const DECODING_TRANSFORMERS_BY_SIZE: [(usize, EmbeddedModel); 3] = [
    (23, <PolicyConfig as NetworkConfig>::EMBEDDED),
    (60, LARGE_INSTANCE_MODEL),
    (usize::MAX, EXTRA_LARGE_INSTANCE_MODEL),
];

/// The shipped transformers of `sampling` and `sampling-ls`: those of
/// `DECODING_TRANSFORMERS_BY_SIZE` up to 60 clusters, `LOCAL_DECODING_MODEL` beyond. Sampling
/// decodes `sampling_width` tours, so the global decoder's attention over every cluster at
/// every step (O(M^2) per tour) is most of its time at large M; the local one keeps the time
/// linear in M, within 0.2-0.7 % of the global one's total AoI beyond 60 clusters
/// (`docs/BENCHMARKS.md`, *Sampling with local decoding*).
pub(crate) const SAMPLING_TRANSFORMERS_BY_SIZE: [(usize, EmbeddedModel); 3] = [
    DECODING_TRANSFORMERS_BY_SIZE[0],
    DECODING_TRANSFORMERS_BY_SIZE[1],
    (usize::MAX, LOCAL_DECODING_MODEL),
];

impl NetworkConfig for PolicyConfig {
    type Network = Policy;
    const KIND: &'static str = "transformer";
    const EMBEDDED: EmbeddedModel = EmbeddedModel {
        folder: "models/twa",
        config_json: include_str!("../../models/twa/policy.json"),
        weights: include_bytes!("../../models/twa/policy.bpk"),
    };

    /// Local decoding changes no weight: a curriculum stage may restrict decoding to
    /// neighbourhoods.
    fn same_weights_as(&self, other: &PolicyConfig) -> bool {
        let decoding_aside = |config: &PolicyConfig| PolicyConfig {
            neighbourhood: None,
            decoder_window: None,
            ..config.clone()
        };
        decoding_aside(self) == decoding_aside(other)
    }

    fn problem(&self) -> Option<&'static str> {
        if self.d_model % self.heads != 0 {
            return Some("`policy.d_model` must be a multiple of `policy.heads`");
        }
        let local = [self.neighbourhood, self.decoder_window];
        local
            .contains(&Some(0))
            .then_some("`policy.neighbourhood` and `policy.decoder_window` must be >= 1")
    }

    fn feature_scales(&self) -> FeatureScales {
        FeatureScales {
            candidates_per_cluster: self.candidates_per_cluster,
            position_scale_m: self.position_scale_m,
            node_count_scale: self.node_count_scale,
            packets_on_board_scale: self.packets_on_board_scale,
        }
    }

    fn init(&self, device: &Device) -> Policy {
        let d = self.d_model;
        let attention = || AttentionConfig::new(d, self.heads).init(device);
        let norm = || {
            LayerNormConfig::new(d)
                .with_epsilon(LAYER_NORM_EPSILON)
                .init(device)
        };
        let feed_forward = || FeedForward {
            hidden: LinearConfig::new(d, self.feed_forward).init(device),
            output: LinearConfig::new(self.feed_forward, d).init(device),
        };
        Policy {
            cluster_embedding: LinearConfig::new(self.feature_scales().cluster_features(), d)
                .init(device),
            start_embedding: LinearConfig::new(self.feature_scales().start_features(), d)
                .init(device),
            encoder: (0..self.encoder_layers)
                .map(|_| EncoderLayer {
                    attention: attention(),
                    attention_norm: norm(),
                    feed_forward: feed_forward(),
                    feed_forward_norm: norm(),
                })
                .collect(),
            decoder: (0..self.decoder_layers)
                .map(|_| DecoderLayer {
                    self_attention: attention(),
                    self_norm: norm(),
                    cross_attention: attention(),
                    cross_norm: norm(),
                    feed_forward: feed_forward(),
                    feed_forward_norm: norm(),
                })
                .collect(),
            pointer_query: LinearConfig::new(d, d).with_bias(false).init(device),
            pointer_key: LinearConfig::new(d, d).with_bias(false).init(device),
            d_model: d,
            tanh_clip: self.tanh_clip,
            neighbourhood: self.neighbourhood,
            decoder_window: self.decoder_window,
        }
    }
}

#[derive(Config, Debug)]
struct AttentionConfig {
    d_model: usize,
    heads: usize,
}

impl AttentionConfig {
    fn init(&self, device: &Device) -> Attention {
        let linear = || LinearConfig::new(self.d_model, self.d_model).init(device);
        Attention {
            query: linear(),
            key: linear(),
            value: linear(),
            output: linear(),
            heads: self.heads,
        }
    }
}

/// Multi-head attention whose keys and values are computed separately, so callers can cache,
/// grow and reorder them (burn's `MhaCache` can do neither of the last two).
#[derive(Module, Debug)]
pub(super) struct Attention {
    pub(super) query: Linear,
    pub(super) key: Linear,
    pub(super) value: Linear,
    pub(super) output: Linear,
    pub(super) heads: usize,
}

/// Keys and values split into heads: `[batch, heads, tokens, d_model / heads]` each.
#[derive(Debug, Clone)]
pub(crate) struct KeysValues {
    keys: Tensor<4>,
    values: Tensor<4>,
}

impl KeysValues {
    fn append(self, new: KeysValues) -> KeysValues {
        KeysValues {
            keys: Tensor::cat(vec![self.keys, new.keys], 2),
            values: Tensor::cat(vec![self.values, new.values], 2),
        }
    }

    /// The last `window` tokens (all when there are fewer).
    fn last(self, window: usize) -> KeysValues {
        let [batch, heads, tokens, head_dim] = self.keys.dims();
        if tokens <= window {
            return self;
        }
        let kept = [0..batch, 0..heads, tokens - window..tokens, 0..head_dim];
        KeysValues {
            keys: self.keys.slice(kept.clone()),
            values: self.values.slice(kept),
        }
    }

    fn select(self, rows: &Tensor<1, Int>) -> KeysValues {
        KeysValues {
            keys: self.keys.select(0, rows.clone()),
            values: self.values.select(0, rows.clone()),
        }
    }
}

impl Attention {
    fn split_heads(&self, x: Tensor<3>) -> Tensor<4> {
        let [batch, tokens, d] = x.dims();
        x.reshape([batch, tokens, self.heads, d / self.heads])
            .swap_dims(1, 2)
    }

    fn keys_values(&self, x: Tensor<3>) -> KeysValues {
        KeysValues {
            keys: self.split_heads(self.key.forward(x.clone())),
            values: self.split_heads(self.value.forward(x)),
        }
    }

    /// `mask` (`[batch, 1, queries, keys]`, broadcast over heads) is true where a key must be
    /// ignored.
    fn attend(&self, x: Tensor<3>, kv: &KeysValues, mask: Option<Tensor<4, Bool>>) -> Tensor<3> {
        let [batch, tokens, d] = x.dims();
        let query = self.split_heads(self.query.forward(x));
        let head_dim = (d / self.heads) as f32;
        let mut scores = query
            .matmul(kv.keys.clone().swap_dims(2, 3))
            .div_scalar(head_dim.sqrt());
        if let Some(mask) = mask {
            let [_, heads, queries, keys] = scores.dims();
            scores = scores.mask_fill(mask.expand([batch, heads, queries, keys]), MASKED_SCORE);
        }
        let context = softmax(scores, 3)
            .matmul(kv.values.clone())
            .swap_dims(1, 2)
            .reshape([batch, tokens, d]);
        self.output.forward(context)
    }
}

#[derive(Module, Debug)]
pub(super) struct FeedForward {
    pub(super) hidden: Linear,
    pub(super) output: Linear,
}

impl FeedForward {
    fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        self.output.forward(relu(self.hidden.forward(x)))
    }
}

#[derive(Module, Debug)]
pub(super) struct EncoderLayer {
    pub(super) attention: Attention,
    pub(super) attention_norm: LayerNorm,
    pub(super) feed_forward: FeedForward,
    pub(super) feed_forward_norm: LayerNorm,
}

impl EncoderLayer {
    fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let kv = self.attention.keys_values(x.clone());
        let x = self
            .attention_norm
            .forward(x.clone() + self.attention.attend(x, &kv, None));
        self.feed_forward_norm
            .forward(x.clone() + self.feed_forward.forward(x))
    }
}

#[derive(Module, Debug)]
pub(super) struct DecoderLayer {
    pub(super) self_attention: Attention,
    pub(super) self_norm: LayerNorm,
    pub(super) cross_attention: Attention,
    pub(super) cross_norm: LayerNorm,
    pub(super) feed_forward: FeedForward,
    pub(super) feed_forward_norm: LayerNorm,
}

/// The transformer; its fields are read by its CPU form (`cpu::CpuPolicy`).
#[derive(Module, Debug)]
pub struct Policy {
    pub(super) cluster_embedding: Linear,
    pub(super) start_embedding: Linear,
    pub(super) encoder: Vec<EncoderLayer>,
    pub(super) decoder: Vec<DecoderLayer>,
    pub(super) pointer_query: Linear,
    pub(super) pointer_key: Linear,
    pub(super) d_model: usize,
    pub(super) tanh_clip: f64,
    pub(super) neighbourhood: Option<usize>,
    pub(super) decoder_window: Option<usize>,
}

/// The encoder's output for a batch of instances with the same number of clusters, and what the
/// decoder reads from it at every step. The decoder works on `rows_per_instance` rows (tours) per
/// instance, instance-major: row `r` decodes instance `r / rows_per_instance`. The rows of one
/// instance share its keys, so each cross-attention and pointer step is one matrix product per
/// instance and head rather than one per row.
#[derive(Debug, Clone)]
pub struct Encoded {
    /// `[instances, clusters + 1, d]`, token 0 the start.
    tokens: Tensor<3>,
    /// Per decoder layer, the cross-attention keys/values of `tokens`.
    cross: Vec<KeysValues>,
    /// `[instances, d, clusters]`: the pointer's keys of the cluster tokens, transposed.
    pointer_keys: Tensor<3>,
    /// Per instance, for local decoding (`neighbourhood`).
    nearest: Option<Arc<Vec<NearestClusters>>>,
    rows_per_instance: usize,
}

impl EncodedRows for Encoded {
    fn instances(&self) -> usize {
        self.tokens.dims()[0]
    }

    fn clusters(&self) -> usize {
        self.tokens.dims()[1] - 1
    }

    fn rows_per_instance(&self) -> usize {
        self.rows_per_instance
    }

    fn with_rows_per_instance(&self, rows: usize) -> Encoded {
        Encoded {
            rows_per_instance: rows,
            ..self.clone()
        }
    }
}

impl Encoded {
    fn device(&self) -> Device {
        self.tokens.device()
    }
}

/// What the decoder has seen of each tour so far.
#[derive(Debug, Clone)]
pub struct DecoderState {
    /// Per decoder layer, the self-attention keys/values of the tokens consumed so far.
    history: Vec<Option<KeysValues>>,
    /// `[batch, 1, d]`: the encoder output of the token to consume next.
    next_token: Tensor<3>,
    /// That token's index per row (0 the start, `m + 1` cluster `m`): where the UAV is.
    next_token_index: Vec<usize>,
    step: usize,
}

impl TourNetwork for Policy {
    fn encode(&self, features: FeatureBatch) -> Encoded {
        let nearest = self.neighbourhood.map(|_| {
            let of_instances = features.token_positions.iter();
            Arc::new(of_instances.map(|p| NearestClusters::of(p)).collect())
        });
        let mut tokens = Tensor::cat(
            vec![
                self.start_embedding.forward(features.start),
                self.cluster_embedding.forward(features.clusters),
            ],
            1,
        );
        for layer in &self.encoder {
            tokens = layer.forward(tokens);
        }
        let [batch, token_count, d] = tokens.dims();
        let cross = self
            .decoder
            .iter()
            .map(|layer| layer.cross_attention.keys_values(tokens.clone()))
            .collect();
        let pointer_keys = self
            .pointer_key
            .forward(tokens.clone().slice([0..batch, 1..token_count, 0..d]))
            .swap_dims(1, 2);
        Encoded {
            tokens,
            cross,
            pointer_keys,
            nearest,
            rows_per_instance: 1,
        }
    }
}

impl Decoder for Policy {
    type Encoded = Encoded;
    type State = DecoderState;
    type LogProbs = Tensor<2>;

    fn start_decoding(&self, encoded: &Encoded) -> DecoderState {
        DecoderState {
            history: vec![None; self.decoder.len()],
            next_token: row_tokens(&encoded.tokens, encoded.rows_per_instance, |_| 0),
            next_token_index: vec![0; encoded.batch()],
            step: 0,
        }
    }

    /// Consumes the state's next token.
    fn step(&self, encoded: &Encoded, state: &mut DecoderState, visited: &[bool]) -> Tensor<2> {
        let [instances, token_count, d] = encoded.tokens.dims();
        let (batch, group) = (encoded.batch(), encoded.rows_per_instance);
        let clusters = token_count - 1;
        let device = encoded.device();
        // The clusters this step may neither attend to nor choose.
        let blocked = match (self.neighbourhood, &encoded.nearest) {
            (Some(k), Some(nearest)) => {
                let tokens = &state.next_token_index;
                blocked_outside_neighbourhoods(nearest, group, tokens, visited, k)
            }
            _ => visited.to_vec(),
        };
        let blocked = visited_mask(&blocked, batch, clusters, &device);
        let start_never_masked =
            Tensor::<2, Bool>::from_data(TensorData::new(vec![false; batch], [batch, 1]), &device);
        let cross_mask = Tensor::cat(vec![start_never_masked, blocked.clone()], 1).reshape([
            instances,
            1,
            group,
            token_count,
        ]);

        let mut x = state.next_token.clone() + step_encoding(state.step, d, &device);
        let layers = self.decoder.iter().zip(&encoded.cross);
        for ((layer, cross), history) in layers.zip(state.history.iter_mut()) {
            let new = layer.self_attention.keys_values(x.clone());
            let mut kv = match history.take() {
                Some(seen) => seen.append(new),
                None => new,
            };
            if let Some(window) = self.decoder_window {
                kv = kv.last(window);
            }
            let attended = layer.self_attention.attend(x.clone(), &kv, None);
            *history = Some(kv);
            x = layer.self_norm.forward(x + attended);
            let grouped = x.clone().reshape([instances, group, d]);
            let crossed = layer
                .cross_attention
                .attend(grouped, cross, Some(cross_mask.clone()))
                .reshape([batch, 1, d]);
            x = layer.cross_norm.forward(x + crossed);
            x = layer
                .feed_forward_norm
                .forward(x.clone() + layer.feed_forward.forward(x));
        }
        let query = self.pointer_query.forward(x).reshape([instances, group, d]);
        let scores = query
            .matmul(encoded.pointer_keys.clone())
            .reshape([batch, clusters])
            .div_scalar((self.d_model as f64).sqrt())
            .tanh()
            .mul_scalar(self.tanh_clip)
            .mask_fill(blocked, MASKED_SCORE);
        state.step += 1;
        log_softmax(scores, 1)
    }

    /// Sets the token the next `step` consumes: cluster `chosen[i]` for row `i`.
    fn advance(&self, encoded: &Encoded, state: &mut DecoderState, chosen: &[usize]) {
        state.next_token = row_tokens(&encoded.tokens, encoded.rows_per_instance, |row| {
            chosen[row] + 1
        });
        state.next_token_index = chosen.iter().map(|&cluster| cluster + 1).collect();
    }

    fn reorder(state: DecoderState, rows: &[usize]) -> DecoderState {
        let next_token_index = rows
            .iter()
            .map(|&row| state.next_token_index[row])
            .collect();
        let rows = index_tensor(rows, &state.next_token.device());
        DecoderState {
            history: state
                .history
                .into_iter()
                .map(|kv| kv.map(|kv| kv.select(&rows)))
                .collect(),
            next_token: state.next_token.select(0, rows.clone()),
            next_token_index,
            step: state.step,
        }
    }
}

/// The sinusoidal encoding of decoding step `step`, `[1, 1, d]`.
fn step_encoding(step: usize, d: usize, device: &Device) -> Tensor<3> {
    Tensor::from_data(
        TensorData::new(step_encoding_values(step, d), [1, 1, d]),
        device,
    )
}

/// The sinusoidal encoding of decoding step `step`: `d` values.
pub(super) fn step_encoding_values(step: usize, d: usize) -> Vec<f32> {
    (0..d)
        .map(|i| {
            let frequency = 1.0 / 10_000f64.powf((2 * (i / 2)) as f64 / d as f64);
            let angle = step as f64 * frequency;
            (if i % 2 == 0 { angle.sin() } else { angle.cos() }) as f32
        })
        .collect()
}

#[cfg(test)]
mod tests;
