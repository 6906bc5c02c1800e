//! A small convolutional network on an object's image patches, the thesis's CNN of Table 3.1:
//! one 3x3 convolution layer (zero-padded, ReLU), 2x2 max pooling, a dense hidden layer (ReLU)
//! and a softmax output, trained on cross-entropy by mini-batch SGD with momentum, seeded.
//!
//! Written out by hand rather than taken from a tensor crate: the network is tiny and a tensor
//! crate would add minutes to every clean build; the unit tests check its forward pass on a
//! hand-worked input and its gradient against finite differences.

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::dataset::{PATCH, Sample};

/// Input channels: the mask; each pixel's r, g, b over its brightest channel; its brightness;
/// its height above the table (per 10 cm).
pub const CHANNELS: usize = 6;
/// Convolution filters.
pub const FILTERS: usize = 8;
/// The convolution kernel's side.
const K: usize = 3;
/// Side of the input.
const S: usize = PATCH;
/// Side after pooling.
const Q: usize = PATCH / 2;
/// Values after pooling.
const POOLED: usize = FILTERS * Q * Q;
/// Neurons in the dense hidden layer.
pub const HIDDEN: usize = 32;

/// A sample's patches as the network's input: `CHANNELS` planes of `PATCH` x `PATCH`.
pub fn input(s: &Sample) -> Vec<f32> {
    let n = S * S;
    let mut x = vec![0.0f32; CHANNELS * n];
    for k in 0..n {
        if s.patch[k] == 0 {
            continue;
        }
        x[k] = 1.0;
        let c = &s.colour_patch[k * 3..k * 3 + 3];
        let top = c.iter().copied().max().unwrap_or(0);
        if top > 0 {
            for (ch, &v) in c.iter().enumerate() {
                x[(1 + ch) * n + k] = f32::from(v) / f32::from(top);
            }
        }
        x[4 * n + k] = f32::from(top) / 255.0;
        x[5 * n + k] = f32::from(s.height_patch[k]) / 100.0;
    }
    x
}

/// The network's weights (or, shaped alike, their gradients or momenta).
#[derive(Debug, Clone, PartialEq)]
pub struct Cnn {
    /// Classes told apart.
    pub classes: usize,
    /// `FILTERS` x `CHANNELS` x 3 x 3.
    pub conv_w: Vec<f32>,
    /// Per filter.
    pub conv_b: Vec<f32>,
    /// `HIDDEN` x (`FILTERS` x 8 x 8), the pooled values filter by filter, row-major.
    pub hidden_w: Vec<f32>,
    /// Per hidden neuron.
    pub hidden_b: Vec<f32>,
    /// `classes` x `HIDDEN`.
    pub out_w: Vec<f32>,
    /// Per class.
    pub out_b: Vec<f32>,
}

/// How the network is trained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CnnTraining {
    /// Passes over the training set.
    pub epochs: usize,
    /// Samples per update.
    pub batch: usize,
    /// The step size.
    pub learning_rate: f32,
    /// The share of the last update carried into the next.
    pub momentum: f32,
    /// Seed of the initial weights and of the order of the samples.
    pub seed: u64,
}

impl Default for CnnTraining {
    fn default() -> Self {
        Self {
            epochs: 30,
            batch: 8,
            learning_rate: 0.01,
            momentum: 0.9,
            seed: 1,
        }
    }
}

/// Why a network could not be trained.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CnnError {
    /// Nothing to learn from.
    #[error("no training samples")]
    Empty,
    /// An input is not `CHANNELS` planes of `PATCH` x `PATCH`, or labels and inputs differ.
    #[error("sample {0}: not {CHANNELS} x {PATCH} x {PATCH} inputs with a label")]
    Inputs(usize),
    /// A label is not below the number of classes (at least 2).
    #[error("label {label} of sample {index}: the classes are 0..{classes}")]
    Label {
        /// The sample.
        index: usize,
        /// Its label.
        label: usize,
        /// How many classes there are.
        classes: usize,
    },
    /// A number is not finite.
    #[error("sample {0} holds a number that is not finite")]
    NotFinite(usize),
}

/// One sample's way through the network, kept for the backward pass.
#[derive(Debug, Clone)]
struct Trace {
    /// After the convolution and ReLU: `FILTERS` planes of `PATCH` x `PATCH`.
    conv: Vec<f32>,
    /// After pooling, and where in `conv` each came from.
    pooled: Vec<f32>,
    from: Vec<usize>,
    /// After the hidden layer's ReLU.
    hidden: Vec<f32>,
    /// The class probabilities.
    probs: Vec<f32>,
}

impl Trace {
    fn new(classes: usize) -> Self {
        Self {
            conv: vec![0.0; FILTERS * S * S],
            pooled: vec![0.0; POOLED],
            from: vec![0; POOLED],
            hidden: vec![0.0; HIDDEN],
            probs: vec![0.0; classes],
        }
    }
}

impl Cnn {
    /// A network of zeros for `classes` classes (the shape of gradients and momenta).
    pub fn zeros(classes: usize) -> Self {
        Self {
            classes,
            conv_w: vec![0.0; FILTERS * CHANNELS * K * K],
            conv_b: vec![0.0; FILTERS],
            hidden_w: vec![0.0; HIDDEN * POOLED],
            hidden_b: vec![0.0; HIDDEN],
            out_w: vec![0.0; classes * HIDDEN],
            out_b: vec![0.0; classes],
        }
    }

    /// Starting weights drawn from `rng`: He-uniform for the ReLU layers, Glorot-uniform for
    /// the output; biases 0.
    fn initial(classes: usize, rng: &mut Xoshiro256PlusPlus) -> Self {
        let mut m = Self::zeros(classes);
        let mut fill =
            |w: &mut [f32], a: f32| w.iter_mut().for_each(|v| *v = rng.random_range(-a..a));
        fill(&mut m.conv_w, (6.0 / (CHANNELS * K * K) as f32).sqrt());
        fill(&mut m.hidden_w, (6.0 / POOLED as f32).sqrt());
        fill(&mut m.out_w, (6.0 / (HIDDEN + classes) as f32).sqrt());
        m
    }

    fn tensors_mut(&mut self) -> [&mut Vec<f32>; 6] {
        [
            &mut self.conv_w,
            &mut self.conv_b,
            &mut self.hidden_w,
            &mut self.hidden_b,
            &mut self.out_w,
            &mut self.out_b,
        ]
    }

    fn forward(&self, x: &[f32], t: &mut Trace) {
        // convolution, zero padding, ReLU
        for f in 0..FILTERS {
            let w = &self.conv_w[f * CHANNELS * K * K..(f + 1) * CHANNELS * K * K];
            for y in 0..S {
                for xx in 0..S {
                    let mut s = self.conv_b[f];
                    for c in 0..CHANNELS {
                        for ky in 0..K {
                            let Some(iy) = (y + ky).checked_sub(1).filter(|&v| v < S) else {
                                continue;
                            };
                            for kx in 0..K {
                                let Some(ix) = (xx + kx).checked_sub(1).filter(|&v| v < S) else {
                                    continue;
                                };
                                s += w[(c * K + ky) * K + kx] * x[(c * S + iy) * S + ix];
                            }
                        }
                    }
                    t.conv[(f * S + y) * S + xx] = s.max(0.0);
                }
            }
        }
        // 2x2 max pooling
        for f in 0..FILTERS {
            for py in 0..Q {
                for px in 0..Q {
                    let mut best = (f * S + 2 * py) * S + 2 * px;
                    for (dy, dx) in [(0, 1), (1, 0), (1, 1)] {
                        let i = (f * S + 2 * py + dy) * S + 2 * px + dx;
                        if t.conv[i] > t.conv[best] {
                            best = i;
                        }
                    }
                    let o = (f * Q + py) * Q + px;
                    t.pooled[o] = t.conv[best];
                    t.from[o] = best;
                }
            }
        }
        for j in 0..HIDDEN {
            let w = &self.hidden_w[j * POOLED..(j + 1) * POOLED];
            let s: f32 = w.iter().zip(&t.pooled).map(|(a, b)| a * b).sum();
            t.hidden[j] = (s + self.hidden_b[j]).max(0.0);
        }
        for c in 0..self.classes {
            let w = &self.out_w[c * HIDDEN..(c + 1) * HIDDEN];
            t.probs[c] = w.iter().zip(&t.hidden).map(|(a, b)| a * b).sum::<f32>() + self.out_b[c];
        }
        let top = t.probs.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let mut total = 0.0;
        for p in &mut t.probs {
            *p = (*p - top).exp();
            total += *p;
        }
        for p in &mut t.probs {
            *p /= total;
        }
    }

    /// Adds the gradient of `-ln p[label]` for input `x` (whose forward pass is `t`) to `g`.
    fn backward(&self, x: &[f32], t: &Trace, label: usize, g: &mut Cnn) {
        let mut d_out = t.probs.clone();
        d_out[label] -= 1.0;
        let mut d_hidden = [0.0f32; HIDDEN];
        for (c, &d) in d_out.iter().enumerate() {
            g.out_b[c] += d;
            let w = &self.out_w[c * HIDDEN..(c + 1) * HIDDEN];
            let gw = &mut g.out_w[c * HIDDEN..(c + 1) * HIDDEN];
            for (j, dh) in d_hidden.iter_mut().enumerate() {
                gw[j] += d * t.hidden[j];
                *dh += w[j] * d;
            }
        }
        let mut d_pooled = vec![0.0f32; POOLED];
        for (j, dh) in d_hidden.iter_mut().enumerate() {
            if t.hidden[j] <= 0.0 {
                continue;
            }
            g.hidden_b[j] += *dh;
            let w = &self.hidden_w[j * POOLED..(j + 1) * POOLED];
            let gw = &mut g.hidden_w[j * POOLED..(j + 1) * POOLED];
            for i in 0..POOLED {
                gw[i] += *dh * t.pooled[i];
                d_pooled[i] += w[i] * *dh;
            }
        }
        // back through the pooling (to the maximum only) and the ReLU
        let mut d_conv = vec![0.0f32; FILTERS * S * S];
        for (i, &d) in d_pooled.iter().enumerate() {
            if t.conv[t.from[i]] > 0.0 {
                d_conv[t.from[i]] += d;
            }
        }
        for f in 0..FILTERS {
            let gw = &mut g.conv_w[f * CHANNELS * K * K..(f + 1) * CHANNELS * K * K];
            for y in 0..S {
                for xx in 0..S {
                    let d = d_conv[(f * S + y) * S + xx];
                    if d == 0.0 {
                        continue;
                    }
                    g.conv_b[f] += d;
                    for c in 0..CHANNELS {
                        for ky in 0..K {
                            let Some(iy) = (y + ky).checked_sub(1).filter(|&v| v < S) else {
                                continue;
                            };
                            for kx in 0..K {
                                let Some(ix) = (xx + kx).checked_sub(1).filter(|&v| v < S) else {
                                    continue;
                                };
                                gw[(c * K + ky) * K + kx] += d * x[(c * S + iy) * S + ix];
                            }
                        }
                    }
                }
            }
        }
    }

    /// Each class's probability for input `x` (see [`input`]).
    pub fn probabilities(&self, x: &[f32]) -> Vec<f32> {
        let mut t = Trace::new(self.classes);
        if x.len() == CHANNELS * S * S {
            self.forward(x, &mut t);
        }
        t.probs
    }

    /// The most likely class of input `x`.
    pub fn classify(&self, x: &[f32]) -> usize {
        argmax(&self.probabilities(x))
    }

    /// A network trained on inputs `xs` (see [`input`]) with labels `ys` below `classes`.
    /// Returns it and the mean cross-entropy of each epoch.
    pub fn train(
        xs: &[Vec<f32>],
        ys: &[usize],
        classes: usize,
        t: &CnnTraining,
    ) -> Result<(Cnn, Vec<f32>), CnnError> {
        if xs.is_empty() {
            return Err(CnnError::Empty);
        }
        for (i, x) in xs.iter().enumerate() {
            if x.len() != CHANNELS * S * S || i >= ys.len() {
                return Err(CnnError::Inputs(i));
            }
            if x.iter().any(|v| !v.is_finite()) {
                return Err(CnnError::NotFinite(i));
            }
        }
        if ys.len() != xs.len() {
            return Err(CnnError::Inputs(xs.len()));
        }
        if let Some((index, &label)) = ys
            .iter()
            .enumerate()
            .find(|(_, l)| **l >= classes || classes < 2)
        {
            return Err(CnnError::Label {
                index,
                label,
                classes,
            });
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(t.seed);
        let mut m = Cnn::initial(classes, &mut rng);
        let mut velocity = Cnn::zeros(classes);
        let mut grad = Cnn::zeros(classes);
        let mut trace = Trace::new(classes);
        let mut order: Vec<usize> = (0..xs.len()).collect();
        let mut losses = Vec::with_capacity(t.epochs);
        let batch = t.batch.max(1);
        for _ in 0..t.epochs {
            order.shuffle(&mut rng);
            let mut loss = 0.0f64;
            for chunk in order.chunks(batch) {
                for v in grad.tensors_mut() {
                    v.iter_mut().for_each(|g| *g = 0.0);
                }
                for &s in chunk {
                    m.forward(&xs[s], &mut trace);
                    loss -= f64::from(trace.probs[ys[s]].max(1e-12).ln());
                    m.backward(&xs[s], &trace, ys[s], &mut grad);
                }
                let step = t.learning_rate / chunk.len() as f32;
                let mu = t.momentum;
                for ((w, v), g) in m
                    .tensors_mut()
                    .into_iter()
                    .zip(velocity.tensors_mut())
                    .zip(grad.tensors_mut())
                {
                    for ((w, v), g) in w.iter_mut().zip(v.iter_mut()).zip(g.iter()) {
                        *v = mu * *v - step * g;
                        *w += *v;
                    }
                }
            }
            losses.push((loss / xs.len() as f64) as f32);
        }
        Ok((m, losses))
    }
}

/// The index of the largest value (the first of equals; 0 for none).
pub fn argmax(v: &[f32]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(c: usize, y: usize, x: usize) -> usize {
        (c * S + y) * S + x
    }

    #[test]
    fn the_forward_pass_of_a_hand_made_network() {
        // filter 0: the centre tap of channel 0 (1.0) and its right-hand neighbour (0.5),
        // bias -0.1; the other filters 0
        let mut m = Cnn::zeros(2);
        m.conv_w[K + 1] = 1.0; // channel 0, ky 1, kx 1
        m.conv_w[K + 2] = 0.5; // channel 0, ky 1, kx 2
        m.conv_b[0] = -0.1;
        // hidden 0 reads pooled (filter 0, row 2, column 3); hidden 1 reads -(0, 0, 0)
        m.hidden_w[2 * Q + 3] = 1.0;
        m.hidden_w[POOLED] = -1.0;
        // class 1's score is hidden 0, class 0's is 0
        m.out_w[HIDDEN] = 1.0;
        let mut x = vec![0.0; CHANNELS * S * S];
        x[at(0, 0, 0)] = 1.0;
        x[at(0, 5, 7)] = 2.0;
        // conv (0,0) = 1 - 0.1 = 0.9; conv (5,7) = 2 - 0.1 = 1.9; conv (5,6) = 0.5 * 2 - 0.1 =
        // 0.9; everything else relu(-0.1) = 0. Pooled (0,0) = 0.9, pooled (2,3) = max of rows
        // 4-5, columns 6-7 = 1.9. Hidden 0 = 1.9, hidden 1 = relu(-0.9) = 0.
        let mut t = Trace::new(2);
        m.forward(&x, &mut t);
        assert!((t.conv[at(0, 0, 0)] - 0.9).abs() < 1e-6);
        assert!((t.conv[at(0, 5, 6)] - 0.9).abs() < 1e-6);
        assert!((t.conv[at(0, 5, 7)] - 1.9).abs() < 1e-6);
        assert_eq!(t.conv.iter().filter(|&&v| v > 0.0).count(), 3);
        assert!((t.pooled[0] - 0.9).abs() < 1e-6);
        assert!((t.pooled[2 * Q + 3] - 1.9).abs() < 1e-6);
        assert_eq!(t.from[2 * Q + 3], at(0, 5, 7));
        assert!((t.hidden[0] - 1.9).abs() < 1e-6);
        assert_eq!(t.hidden[1], 0.0);
        // p1 = 1 / (1 + e^-1.9) = 0.869892
        let p = m.probabilities(&x);
        assert!((p[1] - 0.869_892).abs() < 1e-5, "{p:?}");
        assert_eq!(m.classify(&x), 1);
    }

    /// The loss of one sample, summed in f64.
    fn loss(m: &Cnn, x: &[f32], y: usize) -> f64 {
        -f64::from(m.probabilities(x)[y]).ln()
    }

    #[test]
    fn the_gradient_matches_finite_differences() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let mut m = Cnn::initial(3, &mut rng);
        // biases off zero, so every layer's are checked too
        for b in [&mut m.conv_b, &mut m.hidden_b, &mut m.out_b] {
            b.iter_mut().for_each(|v| *v = rng.random_range(-0.1..0.3));
        }
        let x: Vec<f32> = (0..CHANNELS * S * S)
            .map(|_| rng.random_range(0.0..1.0))
            .collect();
        let y = 2;
        let mut t = Trace::new(3);
        m.forward(&x, &mut t);
        let mut g = Cnn::zeros(3);
        m.backward(&x, &t, y, &mut g);
        let analytic: Vec<Vec<f32>> = g.tensors_mut().iter().map(|v| v.to_vec()).collect();
        let eps = 1e-3f32;
        // where the network's piecewise choices (which pixel a pool takes, which ReLU is on)
        // differ between the two sides, the loss has a kink and a difference means nothing
        let choices = |m: &Cnn| {
            let mut t = Trace::new(3);
            m.forward(&x, &mut t);
            let on = |v: &[f32]| v.iter().map(|&a| a > 0.0).collect::<Vec<_>>();
            (t.from.clone(), on(&t.conv), on(&t.hidden))
        };
        let (mut checked, mut kinks) = (0, 0);
        for (k, grads) in analytic.iter().enumerate() {
            // every weight of the small tensors, a spread of the large ones
            let stride = (grads.len() / 40).max(1);
            for i in (0..grads.len()).step_by(stride) {
                let mut plus = m.clone();
                plus.tensors_mut()[k][i] += eps;
                let mut minus = m.clone();
                minus.tensors_mut()[k][i] -= eps;
                if choices(&plus) != choices(&minus) {
                    kinks += 1;
                    continue;
                }
                let numeric = (loss(&plus, &x, y) - loss(&minus, &x, y)) / (2.0 * f64::from(eps));
                let a = f64::from(grads[i]);
                assert!(
                    (numeric - a).abs() <= 1e-3 + 2e-2 * a.abs().max(numeric.abs()),
                    "tensor {k} weight {i}: analytic {a}, numeric {numeric}"
                );
                checked += 1;
            }
        }
        assert!(kinks <= checked / 10, "{kinks} kinks, {checked} checked");
        assert!(checked > 150, "{checked}");
        // and not all of it is zero
        assert!(analytic[0].iter().any(|v| v.abs() > 1e-4));
    }

    #[test]
    fn it_learns_where_a_square_stands_and_is_reproducible() {
        // class 0: a bright square in the top-left quarter, class 1: in the bottom-right
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for i in 0..80 {
            let class = i % 2;
            let mut x = vec![0.0f32; CHANNELS * S * S];
            let (oy, ox) = (rng.random_range(0..5usize), rng.random_range(0..5usize));
            let base = if class == 0 { 0 } else { 8 };
            for y in 0..3 {
                for xx in 0..3 {
                    x[at(0, base + oy + y, base + ox + xx)] = 1.0;
                }
            }
            xs.push(x);
            ys.push(class);
        }
        let t = CnnTraining {
            epochs: 15,
            ..CnnTraining::default()
        };
        let (m, losses) = Cnn::train(&xs, &ys, 2, &t).unwrap();
        assert!(losses[losses.len() - 1] < losses[0] / 4.0, "{losses:?}");
        let right = xs
            .iter()
            .zip(&ys)
            .filter(|(x, y)| m.classify(x) == **y)
            .count();
        assert_eq!(right, 80);
        assert_eq!(Cnn::train(&xs, &ys, 2, &t).unwrap().0, m);
    }

    #[test]
    fn bad_training_data_is_refused() {
        let t = CnnTraining::default();
        assert_eq!(Cnn::train(&[], &[], 2, &t), Err(CnnError::Empty));
        let x = vec![0.0; CHANNELS * S * S];
        assert_eq!(
            Cnn::train(&[x.clone(), vec![0.0; 3]], &[0, 1], 2, &t),
            Err(CnnError::Inputs(1))
        );
        assert!(matches!(
            Cnn::train(std::slice::from_ref(&x), &[2], 2, &t),
            Err(CnnError::Label { label: 2, .. })
        ));
        let mut nan = x.clone();
        nan[7] = f32::NAN;
        assert_eq!(
            Cnn::train(&[x, nan], &[0, 1], 2, &t),
            Err(CnnError::NotFinite(1))
        );
    }
}
