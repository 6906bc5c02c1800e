//! The two tests of the thesis's analysis (4.4): a one-way ANOVA across groups (the four
//! games) and a paired t-test between two conditions (the teacher asking, the robot asking).
//! The sums are computed here; the p values come from statrs's F and Student's t
//! distributions.

use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

/// Why a test cannot be computed on the data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    /// Too few groups or values for the test's degrees of freedom.
    #[error("{0}")]
    TooFew(String),
    /// Every value equal within the groups (or every difference equal): the statistic is
    /// undefined.
    #[error("no variance: {0}")]
    NoVariance(String),
    /// A value that is not a finite number.
    #[error("a value that is not a finite number: {0}")]
    NotFinite(f64),
}

/// A one-way ANOVA's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anova {
    /// The F statistic: the mean square between groups over the mean square within.
    pub f: f64,
    /// P(F >= f) under the null hypothesis of equal means.
    pub p: f64,
    /// Degrees of freedom between groups (groups - 1) ...
    pub df_between: f64,
    /// ... and within them (values - groups).
    pub df_within: f64,
}

/// A paired t-test's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedT {
    /// The t statistic of the mean difference (a - b).
    pub t: f64,
    /// The two-sided p value.
    pub p: f64,
    /// Degrees of freedom (pairs - 1).
    pub df: f64,
    /// The mean of a - b.
    pub mean_difference: f64,
}

fn finite(values: &[f64]) -> Result<(), StatsError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&v) => Err(StatsError::NotFinite(v)),
        None => Ok(()),
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// A one-way ANOVA of `groups`: at least two groups, none empty, more values than groups.
pub fn one_way_anova(groups: &[&[f64]]) -> Result<Anova, StatsError> {
    for g in groups {
        finite(g)?;
    }
    let k = groups.len();
    let n: usize = groups.iter().map(|g| g.len()).sum();
    if k < 2 || groups.iter().any(|g| g.is_empty()) {
        return Err(StatsError::TooFew(format!(
            "an ANOVA needs two groups or more, none empty ({k} groups, sizes {:?})",
            groups.iter().map(|g| g.len()).collect::<Vec<_>>()
        )));
    }
    if n <= k {
        return Err(StatsError::TooFew(format!(
            "an ANOVA needs more values ({n}) than groups ({k}): at least one group with two"
        )));
    }
    let grand = groups.iter().flat_map(|g| g.iter()).sum::<f64>() / n as f64;
    let (mut between, mut within) = (0.0, 0.0);
    for g in groups {
        let m = mean(g);
        between += g.len() as f64 * (m - grand).powi(2);
        within += g.iter().map(|x| (x - m).powi(2)).sum::<f64>();
    }
    let (df_between, df_within) = ((k - 1) as f64, (n - k) as f64);
    // rounding leaves a trace of variance where there is none (three scores of 0.7): a sum
    // within a few ulps of the values' own size is none
    let scale = groups
        .iter()
        .flat_map(|g| g.iter())
        .map(|x| x * x)
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    if within <= 1e-12 * scale {
        return Err(StatsError::NoVariance(
            "every value equals its group's mean".into(),
        ));
    }
    let f = (between / df_between) / (within / df_within);
    let dist = FisherSnedecor::new(df_between, df_within)
        .map_err(|e| StatsError::TooFew(e.to_string()))?;
    Ok(Anova {
        f,
        p: dist.sf(f),
        df_between,
        df_within,
    })
}

/// A paired t-test of `a` against `b` (the same subjects in the same order): two pairs or
/// more.
pub fn paired_t(a: &[f64], b: &[f64]) -> Result<PairedT, StatsError> {
    finite(a)?;
    finite(b)?;
    if a.len() != b.len() {
        return Err(StatsError::TooFew(format!(
            "a paired test needs pairs: {} values against {}",
            a.len(),
            b.len()
        )));
    }
    let n = a.len();
    if n < 2 {
        return Err(StatsError::TooFew(format!(
            "a paired test needs two pairs or more ({n})"
        )));
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let m = mean(&d);
    let var = d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
    // as in the ANOVA: differences equal but for rounding (2/3 - 1/3 and 1 - 2/3) are equal
    let scale = d.iter().map(|x| x * x).sum::<f64>() / n as f64;
    if var <= 1e-12 * scale.max(f64::MIN_POSITIVE) {
        return Err(StatsError::NoVariance(
            "every pair differs by the same amount".into(),
        ));
    }
    let df = (n - 1) as f64;
    let t = m / (var.sqrt() / (n as f64).sqrt());
    let dist = StudentsT::new(0.0, 1.0, df).map_err(|e| StatsError::TooFew(e.to_string()))?;
    Ok(PairedT {
        t,
        p: 2.0 * dist.sf(t.abs()),
        df,
        mean_difference: m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn near(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn the_anova_of_three_small_groups_is_the_hand_computed_one() {
        // means 2, 5, 8 around 5: between = 3 (9 + 0 + 9) = 54 on 2 df; within = 3 (1 + 0 + 1)
        // = 6 on 6 df; F = 27 / 1 = 27. For F(2, d) the tail is (1 + 2f / d)^(-d / 2):
        // (1 + 9)^-3 = 0.001.
        let a = one_way_anova(&[&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0], &[7.0, 8.0, 9.0]]).unwrap();
        assert!(near(a.f, 27.0, 1e-12), "{a:?}");
        assert_eq!((a.df_between, a.df_within), (2.0, 6.0));
        assert!(near(a.p, 0.001, 1e-9), "{a:?}");
        // unequal sizes: [2, 4] and [6, 6, 9]: grand mean 27/5 = 5.4; between = 2 (3 - 5.4)^2
        // + 3 (7 - 5.4)^2 = 11.52 + 7.68 = 19.2 on 1 df; within = 2 + (1 + 1 + 4) = 8 on 3 df;
        // F = 19.2 / (8 / 3) = 7.2
        let b = one_way_anova(&[&[2.0, 4.0], &[6.0, 6.0, 9.0]]).unwrap();
        assert!(near(b.f, 7.2, 1e-12), "{b:?}");
        // F(1, 3) = t(3)^2: P(F > 7.2) = two-sided P(|t| > sqrt 7.2); for 3 df the t CDF is
        // 1/2 + (x / (1 + x^2) + atan x) / pi with x = t / sqrt 3
        let x = (7.2f64 / 3.0).sqrt();
        let cdf = 0.5 + (x / (1.0 + x * x) + x.atan()) / std::f64::consts::PI;
        assert!(near(b.p, 2.0 * (1.0 - cdf), 1e-9), "{b:?}");
    }

    #[test]
    fn the_paired_t_test_of_three_pairs_is_the_hand_computed_one() {
        // differences 1, 2, 3: mean 2, sd 1, t = 2 / (1 / sqrt 3) = 2 sqrt 3 on 2 df; for 2 df
        // the two-sided tail is 1 - t / sqrt(2 + t^2) = 1 - sqrt(12 / 14)
        let r = paired_t(&[3.0, 5.0, 8.0], &[2.0, 3.0, 5.0]).unwrap();
        assert!(near(r.t, 2.0 * 3f64.sqrt(), 1e-12), "{r:?}");
        assert_eq!((r.df, r.mean_difference), (2.0, 2.0));
        assert!(near(r.p, 1.0 - (12.0f64 / 14.0).sqrt(), 1e-9), "{r:?}");
        // the other way round: t negative, the same p
        let s = paired_t(&[2.0, 3.0, 5.0], &[3.0, 5.0, 8.0]).unwrap();
        assert!(near(s.t, -r.t, 1e-12) && near(s.p, r.p, 1e-12));
    }

    #[test]
    fn data_a_test_cannot_use_is_refused_with_the_reason() {
        assert!(matches!(
            one_way_anova(&[&[1.0, 2.0]]),
            Err(StatsError::TooFew(_))
        ));
        assert!(matches!(
            one_way_anova(&[&[1.0], &[2.0]]),
            Err(StatsError::TooFew(_))
        ));
        assert!(matches!(
            one_way_anova(&[&[1.0, 1.0], &[2.0, 2.0]]),
            Err(StatsError::NoVariance(_))
        ));
        assert!(matches!(
            one_way_anova(&[&[1.0, f64::NAN], &[2.0, 3.0]]),
            Err(StatsError::NotFinite(_))
        ));
        assert!(matches!(
            paired_t(&[1.0], &[2.0]),
            Err(StatsError::TooFew(_))
        ));
        assert!(matches!(
            paired_t(&[1.0, 2.0], &[1.0]),
            Err(StatsError::TooFew(_))
        ));
        assert!(matches!(
            paired_t(&[2.0, 3.0], &[1.0, 2.0]),
            Err(StatsError::NoVariance(_))
        ));
        // equal but for rounding
        assert!(matches!(
            paired_t(&[2.0 / 3.0, 1.0], &[1.0 / 3.0, 2.0 / 3.0]),
            Err(StatsError::NoVariance(_))
        ));
        assert!(matches!(
            one_way_anova(&[&[0.7, 0.7, 0.7], &[0.1 + 0.2, 0.3]]),
            Err(StatsError::NoVariance(_))
        ));
    }
}
