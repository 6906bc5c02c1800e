//! The classifiers the thesis's Table 3.1 sets beside its MLP, from smartcore: a support
//! vector machine (RBF kernel, one-vs-rest over smartcore's binary SVC), k nearest neighbours,
//! Gaussian naive Bayes and a decision tree (Gini).
//!
//! Every one sees the features standardised by the training set's mean and deviation: the
//! SVM's kernel and kNN's distance need it, and it changes nothing for naive Bayes or the tree.

use smartcore::linalg::basic::matrix::DenseMatrix;
use smartcore::naive_bayes::gaussian::{GaussianNB, GaussianNBParameters};
use smartcore::neighbors::knn_classifier::{KNNClassifier, KNNClassifierParameters};
use smartcore::svm::Kernels;
use smartcore::svm::svc::{SVC, SVCParameters};
use smartcore::tree::decision_tree_classifier::{
    DecisionTreeClassifier, DecisionTreeClassifierParameters,
};

/// A model's answers on the test set.
#[derive(Debug, Clone, PartialEq)]
pub struct Scored {
    /// The class it picked for each test sample.
    pub predicted: Vec<usize>,
    /// Per test sample, a score for each class (higher = more likely), if it gives them.
    pub scores: Option<Vec<Vec<f32>>>,
}

/// A smartcore model's run: trained on the first features and labels, with this many
/// classes, answering for the test features.
pub type Fit = fn(
    &[Vec<f32>],
    &[usize],
    usize,
    &[Vec<f32>],
    &ClassifierSettings,
) -> Result<Scored, ClassifierError>;

/// What smartcore refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ClassifierError(pub String);

fn failed(e: smartcore::error::Failed) -> ClassifierError {
    ClassifierError(e.to_string())
}

/// The settings of the smartcore models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassifierSettings {
    /// The SVM's penalty of a margin violation.
    pub svm_c: f64,
    /// The RBF kernel's gamma, times the number of features (1 = 1 / features).
    pub svm_gamma: f64,
    /// The SVM solver's passes over the data.
    pub svm_epochs: usize,
    /// Neighbours kNN asks.
    pub knn_k: usize,
    /// The tree's deepest level.
    pub tree_depth: u16,
    /// Seed of the SVM's and the tree's random choices.
    pub seed: u64,
}

impl Default for ClassifierSettings {
    fn default() -> Self {
        Self {
            svm_c: 10.0,
            svm_gamma: 1.0,
            svm_epochs: 2,
            knn_k: 5,
            tree_depth: 12,
            seed: 1,
        }
    }
}

/// Standardises features by a training set's mean and deviation.
#[derive(Debug, Clone, PartialEq)]
pub struct Standardiser {
    mean: Vec<f64>,
    std: Vec<f64>,
}

impl Standardiser {
    /// Fitted on `xs` (rows of equal length).
    pub fn fit(xs: &[Vec<f32>]) -> Self {
        let n = xs.first().map_or(0, Vec::len);
        let count = xs.len().max(1) as f64;
        let mean: Vec<f64> = (0..n)
            .map(|i| xs.iter().map(|x| f64::from(x[i])).sum::<f64>() / count)
            .collect();
        let std = (0..n)
            .map(|i| {
                let v = xs
                    .iter()
                    .map(|x| (f64::from(x[i]) - mean[i]).powi(2))
                    .sum::<f64>()
                    / count;
                v.sqrt().max(1e-9)
            })
            .collect();
        Self { mean, std }
    }

    /// `xs` standardised, as a matrix.
    pub fn matrix(&self, xs: &[Vec<f32>]) -> Result<DenseMatrix<f64>, ClassifierError> {
        let rows: Vec<Vec<f64>> = xs
            .iter()
            .map(|x| {
                x.iter()
                    .zip(self.mean.iter().zip(&self.std))
                    .map(|(&v, (m, s))| (f64::from(v) - m) / s)
                    .collect()
            })
            .collect();
        DenseMatrix::from_2d_vec(&rows).map_err(failed)
    }
}

/// The training and test matrices, standardised by the training set.
fn matrices(
    train: &[Vec<f32>],
    test: &[Vec<f32>],
) -> Result<(DenseMatrix<f64>, DenseMatrix<f64>), ClassifierError> {
    if train.is_empty() || test.is_empty() {
        return Err(ClassifierError("an empty training or test set".into()));
    }
    let s = Standardiser::fit(train);
    Ok((s.matrix(train)?, s.matrix(test)?))
}

fn labels_u32(ys: &[usize]) -> Vec<u32> {
    ys.iter().map(|&y| y as u32).collect()
}

fn argmax(v: &[f32]) -> usize {
    super::cnn::argmax(v)
}

/// The SVM: per class an RBF-kernel SVC of that class against the rest; the class whose
/// machine's decision value is highest wins, and the decision values are its scores.
pub fn svm(
    train: &[Vec<f32>],
    ys: &[usize],
    classes: usize,
    test: &[Vec<f32>],
    s: &ClassifierSettings,
) -> Result<Scored, ClassifierError> {
    let (x, t) = matrices(train, test)?;
    let features = train[0].len().max(1) as f64;
    let params: SVCParameters<f64, i32, DenseMatrix<f64>, Vec<i32>> = SVCParameters::default()
        .with_c(s.svm_c)
        .with_epoch(s.svm_epochs.max(1))
        .with_kernel(Kernels::rbf().with_gamma(s.svm_gamma / features))
        .with_seed(Some(s.seed));
    let mut scores = vec![vec![0.0f32; classes]; test.len()];
    for c in 0..classes {
        // 1 for this class, 0 for the rest: smartcore's SVC takes the larger label as its
        // positive side
        let y: Vec<i32> = ys.iter().map(|&v| i32::from(v == c)).collect();
        let machine = SVC::fit(&x, &y, &params).map_err(failed)?;
        let d = machine.decision_function(&t).map_err(failed)?;
        for (row, v) in scores.iter_mut().zip(d) {
            row[c] = v as f32;
        }
    }
    Ok(Scored {
        predicted: scores.iter().map(|r| argmax(r)).collect(),
        scores: Some(scores),
    })
}

/// k nearest neighbours (Euclidean, uniform votes); the share of votes are its scores.
pub fn knn(
    train: &[Vec<f32>],
    ys: &[usize],
    classes: usize,
    test: &[Vec<f32>],
    s: &ClassifierSettings,
) -> Result<Scored, ClassifierError> {
    let (x, t) = matrices(train, test)?;
    let y = labels_u32(ys);
    let params = KNNClassifierParameters::default().with_k(s.knn_k.max(1));
    let model = KNNClassifier::fit(&x, &y, params).map_err(failed)?;
    let votes = model.predict_proba(&t).map_err(failed)?;
    scored_by_class(votes, ys, classes)
}

/// Gaussian naive Bayes; it gives classes only.
///
/// smartcore's has no variance smoothing, and a feature constant within a class (the
/// brightest channel is 1 by construction) has a variance of 0 and makes every likelihood
/// NaN: the training features get a seeded jitter of 1e-3 standard deviations, the part
/// scikit-learn's `var_smoothing` plays.
pub fn naive_bayes(
    train: &[Vec<f32>],
    ys: &[usize],
    _classes: usize,
    test: &[Vec<f32>],
    s: &ClassifierSettings,
) -> Result<Scored, ClassifierError> {
    use rand::{RngExt, SeedableRng};
    use smartcore::linalg::basic::arrays::{Array, MutArray};
    let (mut x, t) = matrices(train, test)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(s.seed ^ 0x0BA7_E500);
    let (rows, cols) = x.shape();
    for r in 0..rows {
        for c in 0..cols {
            let v = *x.get((r, c)) + rng.random_range(-1.7e-3..1.7e-3);
            x.set((r, c), v);
        }
    }
    let y = labels_u32(ys);
    let model = GaussianNB::fit(&x, &y, GaussianNBParameters::default()).map_err(failed)?;
    let p: Vec<u32> = model.predict(&t).map_err(failed)?;
    Ok(Scored {
        predicted: p.into_iter().map(|v| v as usize).collect(),
        scores: None,
    })
}

/// A decision tree (Gini, at most `tree_depth` levels); the class shares of its leaf are its
/// scores.
pub fn decision_tree(
    train: &[Vec<f32>],
    ys: &[usize],
    classes: usize,
    test: &[Vec<f32>],
    s: &ClassifierSettings,
) -> Result<Scored, ClassifierError> {
    use smartcore::linalg::basic::arrays::Array;
    let (x, t) = matrices(train, test)?;
    let y = labels_u32(ys);
    let params = DecisionTreeClassifierParameters {
        max_depth: Some(s.tree_depth.max(1)),
        seed: Some(s.seed),
        ..Default::default()
    };
    let model = DecisionTreeClassifier::fit(&x, &y, params).map_err(failed)?;
    let p = model.predict_proba(&t).map_err(failed)?;
    let (rows, cols) = p.shape();
    let shares = (0..rows)
        .map(|r| (0..cols).map(|c| *p.get((r, c))).collect())
        .collect();
    scored_by_class(shares, ys, classes)
}

/// Scores given in the order of the training set's classes (ascending, as smartcore keeps
/// them), spread out to every class's place; the best is the prediction.
fn scored_by_class(
    rows: Vec<Vec<f64>>,
    ys: &[usize],
    classes: usize,
) -> Result<Scored, ClassifierError> {
    let mut seen: Vec<usize> = ys.to_vec();
    seen.sort_unstable();
    seen.dedup();
    let mut scores = Vec::with_capacity(rows.len());
    for r in rows {
        if r.len() != seen.len() {
            return Err(ClassifierError(format!(
                "{} scores for {} classes",
                r.len(),
                seen.len()
            )));
        }
        let mut row = vec![0.0f32; classes];
        for (&c, v) in seen.iter().zip(r) {
            if let Some(slot) = row.get_mut(c) {
                *slot = v as f32;
            }
        }
        scores.push(row);
    }
    Ok(Scored {
        predicted: scores.iter().map(|r| argmax(r)).collect(),
        scores: Some(scores),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Three clusters in 2-D, `n` points each, the same draw for the same seed.
    fn clusters(n: usize, seed: u64) -> (Vec<Vec<f32>>, Vec<usize>) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let centres = [[0.0, 0.0], [4.0, 0.0], [0.0, 40.0]];
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for i in 0..3 * n {
            let c = i % 3;
            // the third cluster far out on y only: standardising keeps it from dominating
            xs.push(vec![
                centres[c][0] + rng.random_range(-1.0..1.0f32),
                centres[c][1] + rng.random_range(-1.0..1.0f32),
            ]);
            ys.push(c);
        }
        (xs, ys)
    }

    #[test]
    fn every_model_separates_three_clusters() {
        let (xs, ys) = clusters(30, 1);
        let (test, truth) = clusters(10, 2);
        let s = ClassifierSettings::default();
        for (name, f) in [
            ("svm", svm as Fit),
            ("knn", knn),
            ("naive bayes", naive_bayes),
            ("tree", decision_tree),
        ] {
            let r: Scored = f(&xs, &ys, 3, &test, &s).unwrap();
            let right = r
                .predicted
                .iter()
                .zip(&truth)
                .filter(|(p, t)| p == t)
                .count();
            assert_eq!(right, 30, "{name}: {:?}", r.predicted);
            if let Some(scores) = &r.scores {
                assert_eq!(scores.len(), 30);
                assert!(scores.iter().all(|row| row.len() == 3), "{name}");
            }
        }
    }

    #[test]
    fn naive_bayes_copes_with_a_feature_constant_within_a_class() {
        // class 0's first feature is always 1 (as a colour's brightest channel is): a zero
        // variance, which without the jitter makes every likelihood NaN
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for i in 0..60 {
            let c = i % 2;
            let first = if c == 0 {
                1.0
            } else {
                rng.random_range(0.2..0.8f32)
            };
            xs.push(vec![first, rng.random_range(0.0..1.0f32)]);
            ys.push(c);
        }
        let r = naive_bayes(&xs, &ys, 2, &xs, &ClassifierSettings::default()).unwrap();
        assert_eq!(r.predicted, ys);
    }

    #[test]
    fn scores_land_in_their_class_places() {
        // the training set has classes 0 and 2 of 3: smartcore's two columns go to 0 and 2
        let r = scored_by_class(vec![vec![0.2, 0.8]], &[0, 2, 2], 3).unwrap();
        assert_eq!(r.scores, Some(vec![vec![0.2, 0.0, 0.8]]));
        assert_eq!(r.predicted, vec![2]);
        assert!(scored_by_class(vec![vec![1.0]], &[0, 1], 2).is_err());
        assert!(svm(&[], &[], 2, &[vec![1.0]], &ClassifierSettings::default()).is_err());
    }
}
