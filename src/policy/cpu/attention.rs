//! Attention on the CPU: heads, the keys and values of the encoded instance, and the
//! attention of each decoded row over them, in groups of rows.

use crate::policy::model::Attention;
use crate::policy::network::MASKED_SCORE;

use super::kernels::*;

/// Multi-head attention's four projections (`model::Attention`).
pub(super) struct Heads {
    pub(super) query: Dense,
    pub(super) key: Dense,
    pub(super) value: Dense,
    pub(super) output: Dense,
}

impl Heads {
    pub(super) fn new(attention: &Attention) -> Self {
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
pub(super) struct KeysValues {
    pub(super) keys: Vec<f32>,
    pub(super) values: Vec<f32>,
    pub(super) first: usize,
    pub(super) tokens: usize,
    pub(super) capacity: usize,
    /// At most this many tokens are kept (the decoder's window): a push beyond drops the
    /// oldest.
    pub(super) window: usize,
}

impl KeysValues {
    /// Room for the last `window` of any number of tokens of `d` values, none there yet. With a
    /// window, the storage holds twice that, so the kept tokens move to its front once every
    /// `window` pushes rather than at every push.
    pub(super) fn with_window(d: usize, window: usize, windowed: bool) -> Self {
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
    pub(super) fn of(keys: &[f32], values: &[f32], d: usize) -> Self {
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

    pub(super) fn push(&mut self, key: &[f32], value: &[f32]) {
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
    pub(super) fn attend(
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
pub(super) fn attend_tokens(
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
pub(super) fn dot(a: &[f32], b: &[f32]) -> f32 {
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
pub(super) const ATTENTION_GROUP: usize = 8;

/// The groups of consecutive rows that decode the same instance, at most `ATTENTION_GROUP`
/// each.
pub(super) fn row_groups(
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
