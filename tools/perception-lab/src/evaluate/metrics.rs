//! How a classifier did on a test set: its confusion matrix, and per class a one-vs-rest ROC
//! curve from its scores with the area under it.

/// Counts of (true class, predicted class) pairs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Confusion {
    classes: usize,
    /// Row-major: `counts[truth * classes + predicted]`.
    counts: Vec<u32>,
}

impl Confusion {
    /// An empty matrix for `classes` classes.
    pub fn new(classes: usize) -> Self {
        Self {
            classes,
            counts: vec![0; classes * classes],
        }
    }

    /// The matrix of paired truths and predictions; a class at or past `classes` is not
    /// counted (the caller checked the labels).
    pub fn from_pairs(classes: usize, truth: &[usize], predicted: &[usize]) -> Self {
        let mut m = Self::new(classes);
        for (&t, &p) in truth.iter().zip(predicted) {
            m.add(t, p);
        }
        m
    }

    /// Counts one pair (ignored if either class is out of range).
    pub fn add(&mut self, truth: usize, predicted: usize) {
        if truth < self.classes && predicted < self.classes {
            self.counts[truth * self.classes + predicted] += 1;
        }
    }

    /// Adds another matrix's counts (one of another size is not added: the caller made both).
    pub fn merge(&mut self, other: &Confusion) {
        if other.classes == self.classes {
            for (a, b) in self.counts.iter_mut().zip(&other.counts) {
                *a += b;
            }
        }
    }

    /// How many classes.
    pub fn classes(&self) -> usize {
        self.classes
    }

    /// How often class `truth` was called `predicted`.
    pub fn get(&self, truth: usize, predicted: usize) -> u32 {
        if truth < self.classes && predicted < self.classes {
            self.counts[truth * self.classes + predicted]
        } else {
            0
        }
    }

    /// All pairs counted.
    pub fn total(&self) -> u32 {
        self.counts.iter().sum()
    }

    /// The pairs on the diagonal.
    pub fn correct(&self) -> u32 {
        (0..self.classes).map(|c| self.get(c, c)).sum()
    }

    /// The share right, or `None` for an empty matrix.
    pub fn accuracy(&self) -> Option<f64> {
        let n = self.total();
        (n > 0).then(|| f64::from(self.correct()) / f64::from(n))
    }

    /// Samples of class `truth`.
    pub fn support(&self, truth: usize) -> u32 {
        (0..self.classes).map(|p| self.get(truth, p)).sum()
    }

    /// The share of class `truth` called so (recall), or `None` if it had no samples.
    pub fn recall(&self, truth: usize) -> Option<f64> {
        let n = self.support(truth);
        (n > 0).then(|| f64::from(self.get(truth, truth)) / f64::from(n))
    }
}

/// A one-vs-rest ROC curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Roc {
    /// (false positive rate, true positive rate), from (0, 0) to (1, 1), one point per
    /// distinct score, highest score first.
    pub points: Vec<(f64, f64)>,
    /// The area under the curve: the chance that a positive sample scores above a negative
    /// one, a tie counting half.
    pub auc: f64,
}

/// The ROC curve of `scores` (higher = more likely positive) against the truth `positive`,
/// or `None` if either side is empty or a score is not a number.
pub fn roc(scores: &[f32], positive: &[bool]) -> Option<Roc> {
    if scores.len() != positive.len() || scores.iter().any(|s| s.is_nan()) {
        return None;
    }
    let pos = positive.iter().filter(|&&p| p).count();
    let neg = positive.len() - pos;
    if pos == 0 || neg == 0 {
        return None;
    }
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]));
    let mut points = vec![(0.0, 0.0)];
    let (mut tp, mut fp) = (0usize, 0usize);
    let mut auc = 0.0;
    let mut i = 0;
    while i < order.len() {
        // samples of one score move the curve together: a diagonal step for a tie
        let s = scores[order[i]];
        let (tp0, fp0) = (tp, fp);
        while i < order.len() && scores[order[i]] == s {
            if positive[order[i]] {
                tp += 1;
            } else {
                fp += 1;
            }
            i += 1;
        }
        // the trapezoid under the step
        auc += (fp - fp0) as f64 * (tp + tp0) as f64 / 2.0;
        points.push((fp as f64 / neg as f64, tp as f64 / pos as f64));
    }
    Some(Roc {
        points,
        auc: auc / (pos * neg) as f64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_confusion_matrix_counts_by_truth_and_prediction() {
        // truth 0 0 1 1 2, predicted 0 1 1 1 0
        let m = Confusion::from_pairs(3, &[0, 0, 1, 1, 2], &[0, 1, 1, 1, 0]);
        assert_eq!(m.get(0, 0), 1);
        assert_eq!(m.get(0, 1), 1);
        assert_eq!(m.get(1, 1), 2);
        assert_eq!(m.get(2, 0), 1);
        assert_eq!(m.get(2, 2), 0);
        assert_eq!((m.correct(), m.total()), (3, 5));
        assert_eq!(m.accuracy(), Some(0.6));
        assert_eq!(m.recall(0), Some(0.5));
        assert_eq!(m.recall(2), Some(0.0));
        assert_eq!(Confusion::new(3).accuracy(), None);
        assert_eq!(Confusion::new(3).recall(1), None);
        // out-of-range classes are not counted
        let mut m = Confusion::new(2);
        m.add(2, 0);
        m.add(0, 5);
        assert_eq!(m.total(), 0);
    }

    #[test]
    fn a_perfect_classifier_has_auc_1_and_a_reversed_one_0() {
        let truth = [true, true, false, false, false];
        let good = roc(&[0.9, 0.8, 0.3, 0.2, 0.1], &truth).unwrap();
        assert_eq!(good.auc, 1.0);
        assert_eq!(good.points[0], (0.0, 0.0));
        assert_eq!(good.points[2], (0.0, 1.0));
        assert_eq!(*good.points.last().unwrap(), (1.0, 1.0));
        let bad = roc(&[0.1, 0.2, 0.7, 0.8, 0.9], &truth).unwrap();
        assert_eq!(bad.auc, 0.0);
    }

    #[test]
    fn a_four_point_case_worked_by_hand() {
        // ranked: P(0.9) N(0.8) P(0.7) N(0.6): of the 4 (positive, negative) pairs the positive
        // is higher in 3, so AUC = 3/4; the curve is (0,0) (0,.5) (.5,.5) (.5,1) (1,1)
        let r = roc(&[0.9, 0.8, 0.7, 0.6], &[true, false, true, false]).unwrap();
        assert_eq!(r.auc, 0.75);
        assert_eq!(
            r.points,
            vec![(0.0, 0.0), (0.0, 0.5), (0.5, 0.5), (0.5, 1.0), (1.0, 1.0)]
        );
        // one score for all: a chance classifier, one diagonal step
        let tie = roc(&[0.5; 4], &[true, false, true, false]).unwrap();
        assert_eq!(tie.auc, 0.5);
        assert_eq!(tie.points, vec![(0.0, 0.0), (1.0, 1.0)]);
        // a tie across one positive and one negative counts half: pairs 1 + 0.5 + 1 + 1 = 3.5
        let half = roc(&[0.9, 0.5, 0.5, 0.1], &[true, true, false, false]).unwrap();
        assert_eq!(half.auc, 3.5 / 4.0);
    }

    #[test]
    fn a_curve_needs_both_sides_and_numbers() {
        assert_eq!(roc(&[0.1, 0.2], &[true, true]), None);
        assert_eq!(roc(&[0.1, 0.2], &[false, false]), None);
        assert_eq!(roc(&[0.1, f32::NAN], &[true, false]), None);
        assert_eq!(roc(&[0.1], &[true, false]), None);
    }
}
