//! Ptr-A*'s visiting-order network (Zhu et al., arXiv 2108.00354, after the pointer network of
//! Bello et al.): an LSTM encoder over the start and the clusters, an LSTM decoder fed the
//! embedding of the cluster visited last, and additive attention over the encoder states: one
//! glimpse, then the pointer `C tanh(v . tanh(W_ref e_j + W_q g))`, visited clusters masked in
//! both.
//!
//! The encoder reads the clusters in their input order (an LSTM is not permutation invariant;
//! that is one of the differences to the transformer the paper's comparison measures). The
//! decoder starts from the encoder's final state, with the start's embedding as its first input.
//! The references `W_ref e_j` are projected once per instance in `PointerEncoded`.

use burn::config::Config;
use burn::module::Module;
use burn::nn::{Linear, LinearConfig, Lstm, LstmConfig, LstmState};
use burn::tensor::activation::{log_softmax, softmax};
use burn::tensor::{Bool, Device, Tensor};

use super::features::{FeatureBatch, FeatureScales};
use super::network::{index_tensor, visited_mask, MASKED_SCORE};
use super::network::{EmbeddedModel, EncodedBatch, NetworkConfig, TourNetwork};

#[derive(Config, Debug, PartialEq)]
pub struct PointerConfig {
    /// Candidate hover points per cluster the model reads (3 numbers each); 25 with L_sub = 5.
    #[config(default = 25)]
    pub candidates_per_cluster: usize,
    /// Width of the embeddings, the LSTM states and the attention (128 in Bello et al.).
    #[config(default = 128)]
    pub hidden: usize,
    /// Attention glimpses before the pointer (1 in Bello et al.).
    #[config(default = 1)]
    pub glimpses: usize,
    /// C of the pointer `C tanh(u)`.
    #[config(default = 10.0)]
    pub tanh_clip: f64,
    /// Coordinates (m) are divided by this before they enter the model.
    #[config(default = 3000.0)]
    pub position_scale_m: f64,
    /// Node counts are divided by this before they enter the model.
    #[config(default = 30.0)]
    pub node_count_scale: f64,
}

impl NetworkConfig for PointerConfig {
    type Network = PointerNetwork;
    const KIND: &'static str = "pointer network";
    const EMBEDDED: EmbeddedModel = EmbeddedModel {
        folder: "models/ptr",
        config_json: include_str!("../../models/ptr/policy.json"),
        weights: include_bytes!("../../models/ptr/policy.bpk"),
    };

    fn feature_scales(&self) -> FeatureScales {
        FeatureScales {
            candidates_per_cluster: self.candidates_per_cluster,
            position_scale_m: self.position_scale_m,
            node_count_scale: self.node_count_scale,
            // The baseline of the paper reads only where the UAV is.
            packets_on_board_scale: None,
        }
    }

    fn init(&self, device: &Device) -> PointerNetwork {
        let h = self.hidden;
        let lstm = || LstmConfig::new(h, h, true).init(device);
        PointerNetwork {
            embedding: SequenceEmbedding::new(&self.feature_scales(), h, device),
            encoder: lstm(),
            decoder: lstm(),
            glimpse: AdditiveAttention::new(h, device),
            pointer: AdditiveAttention::new(h, device),
            glimpses: self.glimpses,
            tanh_clip: self.tanh_clip,
        }
    }
}

/// The start and the clusters embedded as one sequence, the start first.
#[derive(Module, Debug)]
pub(crate) struct SequenceEmbedding {
    cluster: Linear,
    start: Linear,
}

impl SequenceEmbedding {
    pub(crate) fn new(scales: &FeatureScales, hidden: usize, device: &Device) -> Self {
        Self {
            cluster: LinearConfig::new(scales.cluster_features(), hidden).init(device),
            start: LinearConfig::new(scales.start_features(), hidden).init(device),
        }
    }

    /// `[instances, clusters + 1, hidden]`.
    pub(crate) fn forward(&self, features: FeatureBatch) -> Tensor<3> {
        Tensor::cat(
            vec![
                self.start.forward(features.start),
                self.cluster.forward(features.clusters),
            ],
            1,
        )
    }
}

/// Bahdanau attention `v . tanh(W_ref e_j + W_q q)` with the references projected once.
#[derive(Module, Debug)]
pub(crate) struct AdditiveAttention {
    reference: Linear,
    query: Linear,
    score: Linear,
}

impl AdditiveAttention {
    pub(crate) fn new(hidden: usize, device: &Device) -> Self {
        let linear = |out| LinearConfig::new(hidden, out).with_bias(false).init(device);
        Self {
            reference: linear(hidden),
            query: linear(hidden),
            score: linear(1),
        }
    }

    /// `[instances, clusters, hidden]` projected references.
    pub(crate) fn project(&self, references: Tensor<3>) -> Tensor<3> {
        self.reference.forward(references)
    }

    /// Scores `[instances, group, clusters]` of `query` (`[instances, group, hidden]`) against
    /// the projected references of its instance.
    pub(crate) fn scores(&self, projected: &Tensor<3>, query: Tensor<3>) -> Tensor<3> {
        let [instances, group, hidden] = query.dims();
        let clusters = projected.dims()[1];
        let query = self
            .query
            .forward(query)
            .reshape([instances, group, 1, hidden]);
        let references = projected.clone().reshape([instances, 1, clusters, hidden]);
        self.score
            .forward((query + references).tanh())
            .reshape([instances, group, clusters])
    }

    /// The glimpse of `query`: the projected references weighted by the softmax of its scores,
    /// `[instances, group, hidden]`; `masked` (`[instances, group, clusters]`) references get
    /// weight 0.
    pub(crate) fn glimpse(
        &self,
        projected: &Tensor<3>,
        query: Tensor<3>,
        masked: Option<Tensor<3, Bool>>,
    ) -> Tensor<3> {
        let mut scores = self.scores(projected, query);
        if let Some(masked) = masked {
            scores = scores.mask_fill(masked, MASKED_SCORE);
        }
        softmax(scores, 2).matmul(projected.clone())
    }
}

#[derive(Module, Debug)]
pub struct PointerNetwork {
    embedding: SequenceEmbedding,
    encoder: Lstm,
    decoder: Lstm,
    glimpse: AdditiveAttention,
    pointer: AdditiveAttention,
    glimpses: usize,
    tanh_clip: f64,
}

/// The encoder's output for a batch of instances, decoded `rows_per_instance` times each.
#[derive(Debug, Clone)]
pub struct PointerEncoded {
    /// `[instances, clusters + 1, hidden]`: the decoder's inputs, token 0 the start.
    embedded: Tensor<3>,
    /// `[instances, hidden]` each: the encoder's final state.
    final_state: LstmState<2>,
    /// `[instances, clusters, hidden]`: the clusters' references projected for the glimpse and
    /// for the pointer.
    glimpse_references: Tensor<3>,
    pointer_references: Tensor<3>,
    rows_per_instance: usize,
}

impl EncodedBatch for PointerEncoded {
    fn tokens(&self) -> &Tensor<3> {
        &self.embedded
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

#[derive(Debug, Clone)]
pub struct PointerState {
    /// `[batch, hidden]` each.
    lstm: LstmState<2>,
    /// `[batch, 1, hidden]`: what the decoder reads next.
    next_input: Tensor<3>,
}

impl TourNetwork for PointerNetwork {
    type Encoded = PointerEncoded;
    type State = PointerState;

    fn encode(&self, features: FeatureBatch) -> PointerEncoded {
        let embedded = self.embedding.forward(features);
        let (states, final_state) = self.encoder.forward(embedded.clone(), None);
        let [instances, tokens, hidden] = states.dims();
        let references = states.slice([0..instances, 1..tokens, 0..hidden]);
        PointerEncoded {
            glimpse_references: self.glimpse.project(references.clone()),
            pointer_references: self.pointer.project(references),
            embedded,
            final_state,
            rows_per_instance: 1,
        }
    }

    fn start_decoding(&self, encoded: &PointerEncoded) -> PointerState {
        let instance_of_row: Vec<usize> = (0..encoded.batch())
            .map(|row| row / encoded.rows_per_instance)
            .collect();
        let rows = index_tensor(&instance_of_row, &encoded.embedded.device());
        PointerState {
            lstm: LstmState::new(
                encoded.final_state.cell.clone().select(0, rows.clone()),
                encoded.final_state.hidden.clone().select(0, rows),
            ),
            next_input: encoded.row_tokens(|_| 0),
        }
    }

    fn step(
        &self,
        encoded: &PointerEncoded,
        state: &mut PointerState,
        visited: &[bool],
    ) -> Tensor<2> {
        let (batch, group) = (encoded.batch(), encoded.rows_per_instance);
        let (instances, clusters) = (encoded.instances(), encoded.clusters());
        let device = encoded.embedded.device();
        let visited = visited_mask(visited, batch, clusters, &device);
        let grouped_mask: Tensor<3, Bool> = visited.clone().reshape([instances, group, clusters]);

        let (_, lstm) = self
            .decoder
            .forward(state.next_input.clone(), Some(state.lstm.clone()));
        let hidden = lstm.hidden.dims()[1];
        let mut query = lstm.hidden.clone().reshape([instances, group, hidden]);
        state.lstm = lstm;
        for _ in 0..self.glimpses {
            query = self.glimpse.glimpse(
                &encoded.glimpse_references,
                query,
                Some(grouped_mask.clone()),
            );
        }
        let scores = self
            .pointer
            .scores(&encoded.pointer_references, query)
            .reshape([batch, clusters])
            .tanh()
            .mul_scalar(self.tanh_clip)
            .mask_fill(visited, MASKED_SCORE);
        log_softmax(scores, 1)
    }

    fn advance(&self, encoded: &PointerEncoded, state: &mut PointerState, chosen: &[usize]) {
        state.next_input = encoded.row_tokens(|row| chosen[row] + 1);
    }

    fn reorder(state: PointerState, rows: &[usize]) -> PointerState {
        let rows = index_tensor(rows, &state.next_input.device());
        PointerState {
            lstm: LstmState::new(
                state.lstm.cell.select(0, rows.clone()),
                state.lstm.hidden.select(0, rows.clone()),
            ),
            next_input: state.next_input.select(0, rows),
        }
    }
}
