//! The temporal lobe's classifier (thesis 3.3.2.3, eq 3.1): a feed-forward network with one
//! hidden layer of 10 neurons, `y = f(W x + b)` in each layer: tanh in the hidden layer, softmax
//! at the output, trained on cross-entropy by stochastic gradient descent with momentum.
//!
//! Inputs are standardised by the training set's mean and standard deviation, which the model
//! keeps. Classifying allocates nothing: the layers are small enough for the stack.

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// Neurons in the hidden layer (the thesis's 10).
pub const HIDDEN: usize = 10;
/// Most inputs a model may take.
pub const MAX_INPUTS: usize = 24;
/// Most classes a model may tell apart.
pub const MAX_CLASSES: usize = 16;

/// A trained network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mlp {
    /// Per input: the training set's mean ...
    pub mean: Vec<f32>,
    /// ... and standard deviation (at least 1e-6).
    pub std: Vec<f32>,
    /// Hidden layer: `HIDDEN` rows of `inputs` weights.
    pub w1: Vec<Vec<f32>>,
    /// Hidden layer biases.
    pub b1: Vec<f32>,
    /// Output layer: one row of `HIDDEN` weights per class.
    pub w2: Vec<Vec<f32>>,
    /// Output biases.
    pub b2: Vec<f32>,
}

/// How a network is trained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Training {
    /// Passes over the training set.
    pub epochs: usize,
    /// The step size.
    pub learning_rate: f32,
    /// The share of the last update carried into the next.
    pub momentum: f32,
    /// Seed of the initial weights and of the order of the samples.
    pub seed: u64,
}

impl Default for Training {
    fn default() -> Self {
        Self {
            epochs: 200,
            learning_rate: 0.02,
            momentum: 0.9,
            seed: 1,
        }
    }
}

/// Why a network is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MlpError {
    /// Nothing to learn from.
    #[error("no training samples")]
    Empty,
    /// A sample's length differs from the first's, or is out of bounds.
    #[error("sample {index} has {got} inputs, not {want} (1..={MAX_INPUTS})")]
    Inputs {
        /// The sample.
        index: usize,
        /// Its length.
        got: usize,
        /// The expected length.
        want: usize,
    },
    /// A label is not below the number of classes, or the classes are out of bounds.
    #[error(
        "label {label} of sample {index}: the classes are 0..{classes} (at most {MAX_CLASSES})"
    )]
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
    /// A stored network's shapes do not fit together.
    #[error("the network's layers do not fit together: {0}")]
    Shape(String),
}

impl Mlp {
    /// Inputs the network takes.
    pub fn inputs(&self) -> usize {
        self.mean.len()
    }

    /// Classes it tells apart.
    pub fn classes(&self) -> usize {
        self.b2.len()
    }

    /// Checks that the layers fit together and hold finite numbers (for a network read from a
    /// file).
    pub fn validate(&self) -> Result<(), MlpError> {
        let n = self.inputs();
        let shape = |why: String| Err(MlpError::Shape(why));
        if n == 0 || n > MAX_INPUTS || self.std.len() != n {
            return shape(format!("{n} inputs and {} deviations", self.std.len()));
        }
        if self.w1.len() != HIDDEN
            || self.b1.len() != HIDDEN
            || self.w1.iter().any(|r| r.len() != n)
        {
            return shape(format!("the hidden layer is not {HIDDEN} x {n}"));
        }
        let k = self.classes();
        if !(2..=MAX_CLASSES).contains(&k)
            || self.w2.len() != k
            || self.w2.iter().any(|r| r.len() != HIDDEN)
        {
            return shape(format!("the output layer is not {k} x {HIDDEN}"));
        }
        let mut all = self
            .mean
            .iter()
            .chain(&self.std)
            .chain(self.w1.iter().flatten())
            .chain(&self.b1)
            .chain(self.w2.iter().flatten())
            .chain(&self.b2);
        if all.any(|v| !v.is_finite()) || self.std.iter().any(|&s| s <= 0.0) {
            return shape("a weight is not a finite number, or a deviation is not positive".into());
        }
        Ok(())
    }

    /// The hidden layer's activations and the output layer's scores of `x` (its first
    /// `inputs()` values are used): eq 3.1 before the softmax.
    fn layers(&self, x: &[f32]) -> ([f32; HIDDEN], [f32; MAX_CLASSES]) {
        let mut z = [0.0f32; MAX_INPUTS];
        for (i, zi) in z.iter_mut().enumerate().take(self.inputs()) {
            *zi = (x.get(i).copied().unwrap_or(0.0) - self.mean[i]) / self.std[i];
        }
        let mut h = [0.0f32; HIDDEN];
        for (j, hj) in h.iter_mut().enumerate() {
            let s: f32 = self.w1[j].iter().zip(&z).map(|(w, v)| w * v).sum();
            *hj = (s + self.b1[j]).tanh();
        }
        let mut p = [0.0f32; MAX_CLASSES];
        for (c, pc) in p.iter_mut().enumerate().take(self.classes()) {
            *pc = self.w2[c].iter().zip(&h).map(|(w, v)| w * v).sum::<f32>() + self.b2[c];
        }
        (h, p)
    }

    /// The hidden layer's activations and the class probabilities of `x`.
    fn forward(&self, x: &[f32]) -> ([f32; HIDDEN], [f32; MAX_CLASSES]) {
        let (h, mut p) = self.layers(x);
        softmax(&mut p[..self.classes()]);
        (h, p)
    }

    /// A regression network's outputs for `x` (the first `classes()` are used): the output
    /// layer without the softmax, for a network from [`Mlp::train_regression`].
    pub fn regress(&self, x: &[f32]) -> [f32; MAX_CLASSES] {
        self.layers(x).1
    }

    /// The most likely class of `x` and its probability.
    pub fn classify(&self, x: &[f32]) -> (usize, f32) {
        let (_, p) = self.forward(x);
        let mut best = (0, p[0]);
        for (c, &pc) in p.iter().enumerate().take(self.classes()) {
            if pc > best.1 {
                best = (c, pc);
            }
        }
        best
    }

    /// Each class's probability for `x`, in a fixed array (the first `classes()` are used):
    /// for loops that must not allocate.
    pub fn posterior(&self, x: &[f32]) -> [f32; MAX_CLASSES] {
        self.forward(x).1
    }

    /// Each class's probability for `x`.
    pub fn probabilities(&self, x: &[f32]) -> Vec<f32> {
        let (_, p) = self.forward(x);
        p[..self.classes()].to_vec()
    }

    /// A network trained on `xs` (one feature vector each) with labels `ys` (class indices
    /// below `classes`). Returns it and the mean cross-entropy of each epoch.
    pub fn train(
        xs: &[Vec<f32>],
        ys: &[usize],
        classes: usize,
        t: &Training,
    ) -> Result<(Mlp, Vec<f32>), MlpError> {
        check_inputs(xs)?;
        for (index, &label) in ys.iter().enumerate() {
            if label >= classes || !(2..=MAX_CLASSES).contains(&classes) {
                return Err(MlpError::Label {
                    index,
                    label,
                    classes,
                });
            }
        }
        check_count(xs, ys.len())?;
        descend(xs, classes, t, |s, scores, d2| {
            let y = ys[s];
            let p = &mut scores[..classes];
            softmax(p);
            // softmax + cross-entropy: the output error is p - onehot(y)
            for c in 0..classes {
                d2[c] = p[c] - if c == y { 1.0 } else { 0.0 };
            }
            -f64::from(p[y].max(1e-12).ln())
        })
    }

    /// A regression network (eq 3.1 with a linear output layer) trained on `xs` with target
    /// vectors `ys` (2 to [`MAX_CLASSES`] values each; scale them near unit size) by the same
    /// SGD with momentum, on half the squared error. Returns it and the mean squared error of
    /// each epoch; [`Mlp::regress`] evaluates it.
    pub fn train_regression(
        xs: &[Vec<f32>],
        ys: &[Vec<f32>],
        t: &Training,
    ) -> Result<(Mlp, Vec<f32>), MlpError> {
        check_inputs(xs)?;
        let outputs = ys.first().map_or(0, |y| y.len());
        for (index, y) in ys.iter().enumerate() {
            if y.len() != outputs || !(2..=MAX_CLASSES).contains(&outputs) {
                return Err(MlpError::Label {
                    index,
                    label: y.len(),
                    classes: outputs,
                });
            }
            if y.iter().any(|v| !v.is_finite()) {
                return Err(MlpError::NotFinite(index));
            }
        }
        check_count(xs, ys.len())?;
        let (m, losses) = descend(xs, outputs, t, |s, out, d2| {
            let mut loss = 0.0f64;
            for o in 0..outputs {
                d2[o] = out[o] - ys[s][o];
                loss += f64::from(d2[o] * d2[o]);
            }
            loss / outputs as f64
        })?;
        Ok((m, losses))
    }
}

/// The numbers of `p` turned into probabilities, in place.
fn softmax(p: &mut [f32]) {
    let top = p.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut total = 0.0;
    for pc in p.iter_mut() {
        *pc = (*pc - top).exp();
        total += *pc;
    }
    for pc in p.iter_mut() {
        *pc /= total;
    }
}

/// Every sample has as many inputs as the first (1..=MAX_INPUTS), all finite.
fn check_inputs(xs: &[Vec<f32>]) -> Result<(), MlpError> {
    let n = xs.first().ok_or(MlpError::Empty)?.len();
    for (index, x) in xs.iter().enumerate() {
        if x.len() != n || n == 0 || n > MAX_INPUTS {
            return Err(MlpError::Inputs {
                index,
                got: x.len(),
                want: n,
            });
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(MlpError::NotFinite(index));
        }
    }
    Ok(())
}

/// As many targets as samples.
fn check_count(xs: &[Vec<f32>], targets: usize) -> Result<(), MlpError> {
    if targets != xs.len() {
        return Err(MlpError::Inputs {
            index: targets.min(xs.len()),
            got: 0,
            want: xs[0].len(),
        });
    }
    Ok(())
}

/// Stochastic gradient descent with momentum (the thesis's training) of a network with
/// `outputs` outputs on `xs` (checked). `error(sample, outputs, d2)` turns the output layer's
/// scores of a sample into its error at the output layer (`d2`, the loss's gradient by the
/// scores) and returns the sample's loss. Returns the network and each epoch's mean loss.
fn descend(
    xs: &[Vec<f32>],
    outputs: usize,
    t: &Training,
    mut error: impl FnMut(usize, &mut [f32; MAX_CLASSES], &mut [f32; MAX_CLASSES]) -> f64,
) -> Result<(Mlp, Vec<f32>), MlpError> {
    let n = xs[0].len();
    let count = xs.len() as f32;
    let mean: Vec<f32> = (0..n)
        .map(|i| xs.iter().map(|x| x[i]).sum::<f32>() / count)
        .collect();
    let std: Vec<f32> = (0..n)
        .map(|i| {
            let v = xs.iter().map(|x| (x[i] - mean[i]).powi(2)).sum::<f32>() / count;
            v.sqrt().max(1e-6)
        })
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(t.seed);
    // Glorot-uniform starting weights
    let mut init = |fan_in: usize, fan_out: usize| {
        let a = (6.0 / (fan_in + fan_out) as f32).sqrt();
        (0..fan_out)
            .map(|_| (0..fan_in).map(|_| rng.random_range(-a..a)).collect())
            .collect::<Vec<Vec<f32>>>()
    };
    let mut m = Mlp {
        w1: init(n, HIDDEN),
        b1: vec![0.0; HIDDEN],
        w2: init(HIDDEN, outputs),
        b2: vec![0.0; outputs],
        mean,
        std,
    };
    // the momentum terms, shaped like the weights
    let mut v1 = vec![vec![0.0f32; n]; HIDDEN];
    let mut vb1 = [0.0f32; HIDDEN];
    let mut v2 = vec![vec![0.0f32; HIDDEN]; outputs];
    let mut vb2 = vec![0.0f32; outputs];
    let mut order: Vec<usize> = (0..xs.len()).collect();
    let mut losses = Vec::with_capacity(t.epochs);
    for _ in 0..t.epochs {
        order.shuffle(&mut rng);
        let mut loss = 0.0f64;
        for &s in &order {
            let x = &xs[s];
            let (h, mut scores) = m.layers(x);
            let mut d2 = [0.0f32; MAX_CLASSES];
            loss += error(s, &mut scores, &mut d2);
            let mut d1 = [0.0f32; HIDDEN];
            for (j, dj) in d1.iter_mut().enumerate() {
                let back: f32 = (0..outputs).map(|c| m.w2[c][j] * d2[c]).sum();
                *dj = back * (1.0 - h[j] * h[j]);
            }
            let (lr, mu) = (t.learning_rate, t.momentum);
            for c in 0..outputs {
                for j in 0..HIDDEN {
                    v2[c][j] = mu * v2[c][j] - lr * d2[c] * h[j];
                    m.w2[c][j] += v2[c][j];
                }
                vb2[c] = mu * vb2[c] - lr * d2[c];
                m.b2[c] += vb2[c];
            }
            for j in 0..HIDDEN {
                for i in 0..n {
                    let z = (x[i] - m.mean[i]) / m.std[i];
                    v1[j][i] = mu * v1[j][i] - lr * d1[j] * z;
                    m.w1[j][i] += v1[j][i];
                }
                vb1[j] = mu * vb1[j] - lr * d1[j];
                m.b1[j] += vb1[j];
            }
        }
        losses.push((loss / xs.len() as f64) as f32);
    }
    Ok((m, losses))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hand_made_network_computes_eq_3_1() {
        // one input, standardised as is; hidden neuron 0 = tanh(x), the others 0; class 1's
        // score = 2 * h0, class 0's = 0
        let mut w1 = vec![vec![0.0]; HIDDEN];
        w1[0][0] = 1.0;
        let mut w2 = vec![vec![0.0; HIDDEN]; 2];
        w2[1][0] = 2.0;
        let m = Mlp {
            mean: vec![0.0],
            std: vec![1.0],
            w1,
            b1: vec![0.0; HIDDEN],
            w2,
            b2: vec![0.0, 0.0],
        };
        m.validate().unwrap();
        // x = 0.5: h0 = tanh(0.5) = 0.462117; scores 0 and 0.924234; p1 = 1 / (1 + e^-0.924234)
        let p = m.probabilities(&[0.5]);
        assert!((p[1] - 0.715_90).abs() < 1e-4, "{p:?}");
        assert!((p[0] + p[1] - 1.0).abs() < 1e-6);
        assert_eq!(m.classify(&[0.5]).0, 1);
        assert_eq!(m.classify(&[-0.5]).0, 0);
    }

    #[test]
    fn it_learns_three_separable_clusters() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let centres = [[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]];
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for _ in 0..300 {
            let c = rng.random_range(0..3);
            let x = centres[c].map(|v| v + rng.random_range(-0.8..0.8f32));
            xs.push(x.to_vec());
            ys.push(c);
        }
        let (m, losses) = Mlp::train(&xs, &ys, 3, &Training::default()).unwrap();
        m.validate().unwrap();
        assert!(losses[losses.len() - 1] < losses[0] / 5.0, "{losses:?}");
        let right = xs
            .iter()
            .zip(&ys)
            .filter(|(x, y)| m.classify(x).0 == **y)
            .count();
        assert!(right >= 297, "{right} of 300");
        // the same seed, the same network
        let (again, _) = Mlp::train(&xs, &ys, 3, &Training::default()).unwrap();
        assert_eq!(m, again);
    }

    #[test]
    fn bad_training_data_and_bad_networks_are_refused() {
        let t = Training::default();
        assert_eq!(Mlp::train(&[], &[], 2, &t), Err(MlpError::Empty));
        let two = vec![vec![1.0, 2.0], vec![1.0]];
        assert!(matches!(
            Mlp::train(&two, &[0, 1], 2, &t),
            Err(MlpError::Inputs { index: 1, .. })
        ));
        let ok = vec![vec![1.0], vec![2.0]];
        assert!(matches!(
            Mlp::train(&ok, &[0, 2], 2, &t),
            Err(MlpError::Label { label: 2, .. })
        ));
        let nan = vec![vec![1.0], vec![f32::NAN]];
        assert_eq!(
            Mlp::train(&nan, &[0, 1], 2, &t),
            Err(MlpError::NotFinite(1))
        );
        let (mut m, _) = Mlp::train(&ok, &[0, 1], 2, &Training { epochs: 2, ..t }).unwrap();
        m.w2[0].pop();
        assert!(matches!(m.validate(), Err(MlpError::Shape(_))));
    }

    #[test]
    fn a_regression_network_outputs_its_scores_and_learns_a_smooth_map() {
        // the hand-made network above: output 1 = 2 tanh(0.5) = 0.924234, output 0 = 0
        let mut w1 = vec![vec![0.0]; HIDDEN];
        w1[0][0] = 1.0;
        let mut w2 = vec![vec![0.0; HIDDEN]; 2];
        w2[1][0] = 2.0;
        let m = Mlp {
            mean: vec![0.0],
            std: vec![1.0],
            w1,
            b1: vec![0.0; HIDDEN],
            w2,
            b2: vec![0.0, 0.25],
        };
        let y = m.regress(&[0.5]);
        assert!(
            y[0].abs() < 1e-7 && (y[1] - 1.174_234).abs() < 1e-5,
            "{y:?}"
        );
        // (sin x0, x0 x1) on [-1, 1]^2
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let xs: Vec<Vec<f32>> = (0..400)
            .map(|_| {
                vec![
                    rng.random_range(-1.0..1.0f32),
                    rng.random_range(-1.0..1.0f32),
                ]
            })
            .collect();
        let ys: Vec<Vec<f32>> = xs.iter().map(|x| vec![x[0].sin(), x[0] * x[1]]).collect();
        let t = Training {
            epochs: 300,
            learning_rate: 0.01,
            ..Training::default()
        };
        let (m, losses) = Mlp::train_regression(&xs, &ys, &t).unwrap();
        m.validate().unwrap();
        assert!(
            losses[losses.len() - 1] < 1e-3,
            "{:?}",
            &losses[losses.len() - 3..]
        );
        let y = m.regress(&[0.5, -0.5]);
        assert!(
            (y[0] - 0.5f32.sin()).abs() < 0.05 && (y[1] + 0.25).abs() < 0.05,
            "{y:?}"
        );
        // targets of unequal length, or one, are refused
        assert!(matches!(
            Mlp::train_regression(&xs[..2], &[vec![1.0, 2.0], vec![1.0]], &t),
            Err(MlpError::Label { index: 1, .. })
        ));
        assert!(Mlp::train_regression(&xs[..1], &[vec![1.0]], &t).is_err());
    }
}
