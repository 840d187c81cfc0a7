//! The dense kernels of the CPU transformer: matrix products in register tiles, the MLP, layer
//! norm, softmax and the element-wise functions, each summing in the order it states.

use burn::nn::{LayerNorm, Linear};
use burn::tensor::Tensor;

use crate::policy::model::{FeedForward, LAYER_NORM_EPSILON};
use crate::policy::network::MASKED_SCORE;

/// A linear layer: `x W + b`.
pub(super) struct Dense {
    pub(super) inputs: usize,
    pub(super) outputs: usize,
    /// `[inputs, outputs]`.
    pub(super) weight: Vec<f32>,
    pub(super) bias: Option<Vec<f32>>,
}

impl Dense {
    pub(super) fn new(linear: &Linear) -> Self {
        let [inputs, outputs] = linear.weight.val().dims();
        Self {
            inputs,
            outputs,
            weight: host(linear.weight.val()),
            bias: linear.bias.as_ref().map(|bias| host(bias.val())),
        }
    }

    /// `x` (`[rows, inputs]`) times the weight plus the bias: `[rows, outputs]`.
    pub(super) fn forward(&self, x: &[f32]) -> Vec<f32> {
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
pub(super) enum Registers {
    Avx512,
    Avx2,
    Portable,
}

pub(super) fn registers() -> Registers {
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

/// `[pub(super)] fn name(args) body`, compiled three times (AVX-512, AVX2, portable) and dispatched by
/// `registers()`: a small function of its own per hot loop, so each is vectorised well.
macro_rules! wide_registers {
    ($(#[$attribute:meta])* $visibility:vis fn $name:ident($($arg:ident: $type:ty),* $(,)?) $body:block) => {
        $(#[$attribute])*
        $visibility fn $name($($arg: $type),*) {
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
pub(super) const TILE_ROWS: usize = 4;
pub(super) const TILE_OUTPUTS: usize = 32;

wide_registers! {
    /// `y += x w` for `x` `[rows, inputs]`, `w` `[inputs, outputs]`, `y` `[rows, outputs]`, each
    /// output summing its products in input order: in tiles of `TILE_ROWS` x `TILE_OUTPUTS`
    /// accumulators, which the compiler keeps in registers; partial tiles at the edges take the
    /// plain loop, in the same order.
    pub(super) fn multiply(x: &[f32], w: &[f32], inputs: usize, outputs: usize, y: &mut [f32]) {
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

/// The feed-forward block: `W2 relu(W1 x + b1) + b2`.
pub(super) struct Mlp {
    pub(super) hidden: Dense,
    pub(super) output: Dense,
}

impl Mlp {
    pub(super) fn new(feed_forward: &FeedForward) -> Self {
        Self {
            hidden: Dense::new(&feed_forward.hidden),
            output: Dense::new(&feed_forward.output),
        }
    }

    pub(super) fn forward(&self, x: &[f32]) -> Vec<f32> {
        let mut hidden = self.hidden.forward(x);
        for h in &mut hidden {
            *h = h.max(0.0);
        }
        self.output.forward(&hidden)
    }
}

/// Layer normalisation over each `d`-row.
pub(super) struct Norm {
    pub(super) gamma: Vec<f32>,
    pub(super) beta: Option<Vec<f32>>,
}

impl Norm {
    pub(super) fn new(norm: &LayerNorm) -> Self {
        Self {
            gamma: host(norm.gamma.val()),
            beta: norm.beta.as_ref().map(|beta| host(beta.val())),
        }
    }

    pub(super) fn apply(&self, x: &mut [f32]) {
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

pub(super) fn host<const D: usize>(tensor: Tensor<D>) -> Vec<f32> {
    tensor
        .into_data()
        .try_to_vec()
        .expect("the policy's weights are f32")
}

pub(super) fn add(a: &[f32], b: &[f32]) -> Vec<f32> {
    a.iter().zip(b).map(|(x, y)| x + y).collect()
}

/// `[n, d]` to `[d, n]`.
pub(super) fn transposed(x: &[f32], d: usize) -> Vec<f32> {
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
    pub(super) fn accumulate_scores(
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
    pub(super) fn weighted_values(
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
    pub(super) fn softmax_rows(x: &mut [f32], n: usize) {
        for row in x.chunks_exact_mut(n) {
            softmax_in_place(row);
        }
    }
}

wide_registers! {
    /// The log-softmax of each `n`-row of `x`, in place.
    pub(super) fn log_softmax_rows(x: &mut [f32], n: usize) {
        for row in x.chunks_exact_mut(n) {
            log_softmax_in_place(row);
        }
    }
}

pub(super) fn softmax_in_place(x: &mut [f32]) {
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
pub(super) fn log_softmax_over(x: &mut [f32], open: &[usize]) {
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
pub(super) fn log_softmax_in_place(x: &mut [f32]) {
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
pub(super) fn exp(x: f32) -> f32 {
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
pub(super) fn tanh(x: f32) -> f32 {
    let e = exp(-2.0 * x.abs());
    ((1.0 - e) / (1.0 + e)).copysign(x)
}
