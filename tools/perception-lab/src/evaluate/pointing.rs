//! Pointing in `bica perception evaluate` (thesis 3.3.2.2, Table 3.2):
//!
//! - **Table 3.2**: the regressions from a target's location to the robot's pointing posture,
//!   side by side: the MLP 1x10 ([`bica_perception::robot_pointing`]), smartcore's epsilon-SVR (RBF
//!   kernel, one per output), its decision tree regressor, and a polynomial regression (degree
//!   3, least squares by smartcore's linear regression on the monomials), each trained on one
//!   set of the arm's postures and scored on another: the share of targets whose predicted
//!   posture's ray, through the forward kinematics, passes within half a block (2.5 cm) of it.
//! - **The person's pointed object**: plays on the default scene under seeds never used in
//!   training (blocks and light varied by the seed), the world's child asked again and again to
//!   point at one of the blocks; every frame where the truth says the child holds a pointing
//!   arm (reached: at least [`SETTLED_S`] into the gesture) is seen by the whole pipeline, and
//!   the object it names is scored against the object the truth says the child points at.

use std::fmt::Write as _;
use std::time::Instant;

use bica_hw::pointing::Arm;
use bica_shm_types::task::{Asker, Game, Gesture};
use bica_shm_types::{KinectFrame, TaskRequest, WorldTruth, kinect};
use glam::Vec3;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use smartcore::linalg::basic::arrays::Array;
use smartcore::linalg::basic::matrix::DenseMatrix;
use smartcore::linear::linear_regression::{LinearRegression, LinearRegressionParameters};
use smartcore::svm::Kernels;
use smartcore::svm::svr::{SVR, SVRParameters};
use smartcore::tree::decision_tree_regressor::{
    DecisionTreeRegressor, DecisionTreeRegressorParameters,
};

use super::EvalError;
use super::classifiers::Standardiser;
use super::report::Section;
use crate::play::{self, ChildProfile};
use bica_perception::pipeline::Pipeline;
use bica_perception::robot_pointing::{self, DEFAULT_REGION, HIT_M, PointingSample};
use bica_perception::temporal::mlp::Training;

/// How long into a pointing gesture its arm counts as arrived (s): the child reaches in 1 s.
pub const SETTLED_S: f64 = 1.2;

/// The regressions of Table 3.2, in its order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regressor {
    /// Epsilon-support vector regression.
    Svm,
    /// Decision tree regressor.
    DecisionTree,
    /// Polynomial regression ("nonlinear regression").
    Polynomial,
    /// The thesis's MLP.
    Mlp,
}

impl Regressor {
    /// All, in Table 3.2's order.
    pub const ALL: [Regressor; 4] = [
        Regressor::Svm,
        Regressor::DecisionTree,
        Regressor::Polynomial,
        Regressor::Mlp,
    ];

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Regressor::Svm => "SVM (SVR)",
            Regressor::DecisionTree => "decision tree",
            Regressor::Polynomial => "nonlinear (polynomial) regression",
            Regressor::Mlp => "MLP",
        }
    }

    /// The thesis's figure (Table 3.2), %.
    pub fn thesis(self) -> u32 {
        match self {
            Regressor::Svm => 94,
            Regressor::DecisionTree => 92,
            Regressor::Polynomial => 95,
            Regressor::Mlp => 98,
        }
    }
}

/// How the pointing evaluation runs.
#[derive(Debug, Clone, PartialEq)]
pub struct PointingSettings {
    /// Postures to train the regressions on.
    pub train_samples: usize,
    /// Postures to score them on (drawn with another seed).
    pub test_samples: usize,
    /// The seed of the postures and of the models.
    pub seed: u64,
    /// The MLP's training.
    pub mlp: Training,
    /// The SVR's C and epsilon (on standardised outputs).
    pub svr_c: f64,
    /// See `svr_c`.
    pub svr_eps: f64,
    /// The decision tree's depth.
    pub tree_depth: u16,
    /// The polynomial's degree.
    pub degree: u32,
    /// Plays of the person's pointing: seeds from `first_seed`, each with both profiles.
    pub plays: u32,
    /// The first play's seed.
    pub first_seed: u64,
    /// Seconds of each play.
    pub seconds: f64,
}

impl Default for PointingSettings {
    fn default() -> Self {
        Self {
            train_samples: 1000,
            test_samples: 1000,
            seed: 1,
            mlp: robot_pointing::default_training(),
            svr_c: 10.0,
            svr_eps: 0.01,
            tree_depth: 12,
            degree: 3,
            plays: 6,
            first_seed: 7000,
            seconds: 40.0,
        }
    }
}

/// One regression scored.
#[derive(Debug, Clone, PartialEq)]
pub struct RegressionOutcome {
    /// The model.
    pub model: Regressor,
    /// The share of test targets pointed at within [`HIT_M`].
    pub right: f64,
    /// The median miss (m).
    pub median_miss_m: f64,
    /// The 90th percentile miss (m).
    pub p90_miss_m: f64,
    /// Seconds to train and test.
    pub seconds: f64,
}

/// The person's pointing, counted over frames and over gestures.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PersonPointing {
    /// Plays run.
    pub plays: u32,
    /// Frames the truth shows a settled pointing arm at a block.
    pub frames: u64,
    /// Of those, frames where perception named that block ...
    pub right: u64,
    /// ... named another ...
    pub wrong: u64,
    /// ... or named none (no pointing arm seen, or no block near its ray).
    pub none: u64,
    /// Pointing gestures (a settled stretch at one block).
    pub gestures: u64,
    /// Gestures whose most named block over their frames was the right one.
    pub gestures_right: u64,
}

impl PersonPointing {
    /// The share of frames right.
    pub fn frame_share(&self) -> f64 {
        self.right as f64 / self.frames.max(1) as f64
    }

    /// The share of gestures right.
    pub fn gesture_share(&self) -> f64 {
        self.gestures_right as f64 / self.gestures.max(1) as f64
    }
}

/// The pointing evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct PointingEvaluation {
    /// The settings.
    pub settings: PointingSettings,
    /// Table 3.2, in its order.
    pub regressions: Vec<RegressionOutcome>,
    /// The person's pointing.
    pub person: PersonPointing,
}

fn fail(model: Regressor) -> impl Fn(String) -> EvalError {
    move |why| EvalError::Model {
        model: model.name(),
        task: "pointing",
        why,
    }
}

/// The monomials of `x` up to `degree` (1 first).
fn monomials(x: &[f64], degree: u32) -> Vec<f64> {
    let mut out = vec![1.0];
    let mut last: Vec<(usize, f64)> = vec![(0, 1.0)];
    for _ in 0..degree {
        let mut next = Vec::new();
        for &(from, v) in &last {
            for (i, xi) in x.iter().enumerate().skip(from) {
                next.push((i, v * xi));
            }
        }
        out.extend(next.iter().map(|p| p.1));
        last = next;
    }
    out
}

fn rows(m: &DenseMatrix<f64>) -> Vec<Vec<f64>> {
    let (r, c) = m.shape();
    (0..r)
        .map(|i| (0..c).map(|j| *m.get((i, j))).collect())
        .collect()
}

/// One regression trained on `train` and applied to `test`: the predicted angles.
fn predict(
    model: Regressor,
    train: &[PointingSample],
    test: &[PointingSample],
    s: &PointingSettings,
) -> Result<Vec<[f32; 2]>, EvalError> {
    let f = fail(model);
    if model == Regressor::Mlp {
        let (net, _) = robot_pointing::train_net(train, &s.mlp).map_err(|e| f(e.to_string()))?;
        return Ok(test
            .iter()
            .map(|p| net.predict(p.target.to_array()))
            .collect());
    }
    let xs = robot_pointing::inputs(train);
    let ts = robot_pointing::inputs(test);
    let st = Standardiser::fit(&xs);
    let (x, t) = (
        st.matrix(&xs).map_err(|e| f(e.to_string()))?,
        st.matrix(&ts).map_err(|e| f(e.to_string()))?,
    );
    let mut out = vec![[0.0f32; 2]; test.len()];
    for o in 0..2 {
        // each output standardised, as the MLP's are
        let y: Vec<f64> = train.iter().map(|p| f64::from(p.angles[o])).collect();
        let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
        let sd = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len().max(1) as f64)
            .sqrt()
            .max(1e-9);
        let y: Vec<f64> = y.iter().map(|v| (v - mean) / sd).collect();
        let p: Vec<f64> = match model {
            Regressor::Svm => {
                let params: SVRParameters<f64> = SVRParameters::default()
                    .with_c(s.svr_c)
                    .with_eps(s.svr_eps)
                    .with_kernel(Kernels::rbf().with_gamma(1.0 / 3.0));
                let m = SVR::fit(&x, &y, &params).map_err(|e| f(e.to_string()))?;
                m.predict(&t).map_err(|e| f(e.to_string()))?
            }
            Regressor::DecisionTree => {
                let params = DecisionTreeRegressorParameters {
                    max_depth: Some(s.tree_depth.max(1)),
                    seed: Some(s.seed),
                    ..Default::default()
                };
                let m = DecisionTreeRegressor::fit(&x, &y, params).map_err(|e| f(e.to_string()))?;
                m.predict(&t).map_err(|e| f(e.to_string()))?
            }
            Regressor::Polynomial | Regressor::Mlp => {
                let expand = |m: &DenseMatrix<f64>| {
                    let r: Vec<Vec<f64>> = rows(m)
                        .iter()
                        .map(|row| monomials(row, s.degree.clamp(1, 6)))
                        .collect();
                    DenseMatrix::from_2d_vec(&r).map_err(|e| f(e.to_string()))
                };
                let (px, pt) = (expand(&x)?, expand(&t)?);
                let m = LinearRegression::fit(&px, &y, LinearRegressionParameters::default())
                    .map_err(|e| f(e.to_string()))?;
                m.predict(&pt).map_err(|e| f(e.to_string()))?
            }
        };
        if p.len() != test.len() {
            return Err(f(format!("{} answers for {} targets", p.len(), test.len())));
        }
        for (row, v) in out.iter_mut().zip(p) {
            row[o] = (v * sd + mean) as f32;
        }
    }
    Ok(out)
}

fn quantile(sorted: &[f32], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    f64::from(sorted[i.min(sorted.len() - 1)])
}

/// Table 3.2: every regression trained and scored.
pub fn regressions(
    s: &PointingSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<RegressionOutcome>, EvalError> {
    if s.train_samples == 0 || s.test_samples == 0 {
        return Err(EvalError::Empty(if s.train_samples == 0 {
            "pointing training"
        } else {
            "pointing test"
        }));
    }
    let arm = Arm::embedded();
    let train = robot_pointing::samples(&arm, &DEFAULT_REGION, s.train_samples, s.seed);
    let test = robot_pointing::samples(
        &arm,
        &DEFAULT_REGION,
        s.test_samples,
        s.seed.wrapping_add(1 << 32),
    );
    let mut out = Vec::new();
    for model in Regressor::ALL {
        let start = Instant::now();
        let predicted = predict(model, &train, &test, s)?;
        let mut misses = robot_pointing::misses(&arm, &test, &predicted);
        let right = robot_pointing::right_share(&misses);
        misses.sort_by(f32::total_cmp);
        let o = RegressionOutcome {
            model,
            right,
            median_miss_m: quantile(&misses, 0.5),
            p90_miss_m: quantile(&misses, 0.9),
            seconds: start.elapsed().as_secs_f64(),
        };
        progress(&format!(
            "pointing {}: {:.1}% of {} targets within {} cm (median miss {:.1} mm, {:.1} s)",
            model.name(),
            100.0 * right,
            test.len(),
            HIT_M * 100.0,
            o.median_miss_m * 1000.0,
            o.seconds
        ));
        out.push(o);
    }
    Ok(out)
}

/// The truth's object nearest a seen position (camera space), if any is within 10 cm.
fn truth_object(truth: &WorldTruth, at: Vec3) -> Option<u32> {
    (0..truth.object_count.min(truth.objects.len() as u32))
        .map(|i| {
            (
                i,
                (Vec3::from_array(truth.objects[i as usize].camera) - at).length(),
            )
        })
        .filter(|&(_, d)| d < 0.1)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// One play: the child asked to point at a block every few seconds.
fn person_play(
    seed: u64,
    profile: ChildProfile,
    seconds: f64,
    pipeline: &mut Pipeline,
) -> Result<PersonPointing, EvalError> {
    let world_err = |why: String| EvalError::Model {
        model: "the world",
        task: "pointing",
        why,
    };
    let scene = play::scene(seed, profile).map_err(|e| world_err(e.to_string()))?;
    let objects = scene.objects.len().max(1) as u32;
    let mut world = bica_world::world::World::new(scene).map_err(|e| world_err(e.to_string()))?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x9017_0000_0000_0005);
    let mut frame: Box<KinectFrame> = bytemuck::zeroed_box();
    let mut truth: Box<WorldTruth> = bytemuck::zeroed_box();
    let mut request = TaskRequest::none();
    // a request every 6 s, standing 5 s: the child reaches in 1 s and holds 1.5-3 s
    let (first_s, every_s, stand_s) = (2.0, 6.0, 5.0);
    let mut next_s = first_s;
    let mut out = PersonPointing {
        plays: 1,
        ..Default::default()
    };
    // the gesture being scored: (its start, its block) and its frames' votes per named block
    let mut current: Option<(u64, u32)> = None;
    let mut seen_since: Option<(u64, f64)> = None;
    let mut votes = [0u32; 9];
    let close = |votes: &mut [u32; 9], block: u32, out: &mut PersonPointing| {
        let total: u32 = votes.iter().sum();
        if total > 0 {
            out.gestures += 1;
            let best = (0..9).max_by_key(|&k| votes[k]).unwrap_or(8);
            out.gestures_right += u64::from(best as u32 == block);
        }
        *votes = [0; 9];
    };
    let frames = (seconds * 1e9 / kinect::FRAME_PERIOD_NS as f64) as u64;
    for index in 0..frames {
        let t = index as f64 * kinect::FRAME_PERIOD_NS as f64 / 1e9;
        if t >= next_s {
            request = TaskRequest {
                requested_ns: (t * 1e9).round() as u64,
                request: request.request + 1,
                game: Game::JustImitate.id(),
                gesture: Gesture::Pointing.id(),
                object: rng.random_range(0..objects),
                asker: Asker::Robot.id(),
                timeout_ms: (stand_s * 1000.0) as u32,
                ..TaskRequest::none()
            };
            next_s += every_s;
        }
        world.next_frame(Some(&request), &mut frame, &mut truth);
        let person = (truth.person_count > 0).then(|| truth.people[0]);
        // when this gesture was first seen (its start time is its identity)
        let pointing = person
            .filter(|p| p.gesture == Gesture::Pointing.id() && p.attending < truth.object_count);
        seen_since = match (pointing, seen_since) {
            (Some(p), Some((k, since))) if k == p.gesture_started_ns => Some((k, since)),
            (Some(p), _) => Some((p.gesture_started_ns, t)),
            (None, _) => None,
        };
        let settled =
            pointing.filter(|_| seen_since.is_some_and(|(_, since)| t - since >= SETTLED_S));
        let now = settled.map(|p| (p.gesture_started_ns, p.attending));
        if now != current {
            if let Some((_, block)) = current {
                close(&mut votes, block, &mut out);
            }
            current = now;
        }
        let Some(p) = settled else {
            continue;
        };
        let sight = pipeline.see(&frame).map_err(|e| world_err(e.to_string()))?;
        out.frames += 1;
        let named = sight
            .pointed
            .and_then(|i| sight.objects[i])
            .and_then(|o| truth_object(&truth, o.object.position));
        match named {
            Some(k) if k == p.attending => out.right += 1,
            Some(_) => out.wrong += 1,
            None => out.none += 1,
        }
        votes[named.map_or(8, |k| k.min(7) as usize)] += 1;
    }
    if let Some((_, block)) = current {
        close(&mut votes, block, &mut out);
    }
    Ok(out)
}

/// The person's pointing over `s.plays` seeds with both profiles (two threads).
pub fn person(
    s: &PointingSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<PersonPointing, EvalError> {
    let jobs: Vec<(u64, ChildProfile)> = (0..u64::from(s.plays))
        .flat_map(|k| ChildProfile::BOTH.map(|p| (s.first_seed + k, p)))
        .collect();
    let models = || {
        let m = bica_perception::temporal::models::Models::embedded();
        let p = bica_perception::gestures::model::PeopleModels::embedded();
        match (m, p) {
            (Ok(m), Ok(p)) => Ok(Pipeline::new(m, p)),
            (Err(e), _) | (_, Err(e)) => Err(EvalError::Model {
                model: "the embedded models",
                task: "pointing",
                why: e.to_string(),
            }),
        }
    };
    let (tx, rx) = std::sync::mpsc::channel();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::thread::scope(|scope| {
        for _ in 0..2 {
            let (tx, next, jobs) = (tx.clone(), &next, &jobs);
            scope.spawn(move || {
                let mut pipeline = match models() {
                    Ok(p) => p,
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        return;
                    }
                };
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&(seed, profile)) = jobs.get(k) else {
                        return;
                    };
                    let r = person_play(seed, profile, s.seconds, &mut pipeline);
                    let _ = tx.send(r.map(|o| (seed, profile, o)));
                }
            });
        }
        drop(tx);
        let mut all = Vec::new();
        for r in rx {
            if let Ok((seed, profile, o)) = &r {
                progress(&format!(
                    "pointing: play seed {seed} ({}): {} of {} frames right, {} of {} gestures",
                    profile.name(),
                    o.right,
                    o.frames,
                    o.gestures_right,
                    o.gestures
                ));
            }
            all.push(r);
        }
        all
    });
    let mut total = PersonPointing::default();
    for r in results {
        let o = r?.2;
        total.plays += o.plays;
        total.frames += o.frames;
        total.right += o.right;
        total.wrong += o.wrong;
        total.none += o.none;
        total.gestures += o.gestures;
        total.gestures_right += o.gestures_right;
    }
    Ok(total)
}

/// Both parts.
pub fn evaluate(
    s: &PointingSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<PointingEvaluation, EvalError> {
    let regressions = regressions(s, progress)?;
    let person = if s.plays > 0 {
        person(s, progress)?
    } else {
        PersonPointing::default()
    };
    Ok(PointingEvaluation {
        settings: s.clone(),
        regressions,
        person,
    })
}

/// Table 3.2 as measured beside the thesis's, markdown.
pub fn table_markdown(e: &PointingEvaluation) -> String {
    let mut s = String::from(
        "| No. | model | right % (measured) | right % (thesis) | median miss mm | 90th percentile mm | seconds |\n|---|---|---|---|---|---|---|\n",
    );
    for (i, o) in e.regressions.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {} | {:.1} | {:.1} | {:.1} |",
            i + 1,
            o.model.name(),
            100.0 * o.right,
            o.model.thesis(),
            1000.0 * o.median_miss_m,
            1000.0 * o.p90_miss_m,
            o.seconds
        );
    }
    s
}

/// The tables for the terminal.
pub fn table_text(e: &PointingEvaluation) -> String {
    let mut s = String::from("Table 3.2 (pointing): model, right % measured / thesis\n");
    for o in &e.regressions {
        let _ = writeln!(
            s,
            "  {:<36} {:>5.1} / {}",
            o.model.name(),
            100.0 * o.right,
            o.model.thesis()
        );
    }
    let p = &e.person;
    if p.plays > 0 {
        let _ = writeln!(
            s,
            "the person's pointed object: {:.1}% of {} frames, {:.1}% of {} gestures ({} plays)",
            100.0 * p.frame_share(),
            p.frames,
            100.0 * p.gesture_share(),
            p.gestures,
            p.plays
        );
    }
    s
}

/// The report's pointing sections.
pub fn sections(e: &PointingEvaluation) -> Vec<Section> {
    let s = &e.settings;
    let table = Section {
        title: "The robot's pointing regressions (Table 3.2)".into(),
        body: format!(
            "Trained on {} postures of the robot's right arm, tested on {} others (seed {}): \
             right = the predicted posture's ray (shoulder to hand, through the forward \
             kinematics) passes within {} cm of the target.\n\n{}",
            s.train_samples,
            s.test_samples,
            s.seed,
            HIT_M * 100.0,
            table_markdown(e)
        ),
    };
    let p = &e.person;
    let person = Section {
        title: "The person's pointed object".into(),
        body: format!(
            "{} plays of {} s: seeds {}..={} (never used in training), each with a child of \
             both profiles, asked to point at a block drawn at random every 6 s; scored on the \
             frames where the truth shows the arm settled ({} s into the gesture) at a block.\n\n\
             | frames | right | wrong block | none named | right % | gestures | gestures right % |\n\
             |---|---|---|---|---|---|---|\n\
             | {} | {} | {} | {} | {:.1} | {} | {:.1} |\n",
            p.plays,
            s.seconds,
            s.first_seed,
            s.first_seed + u64::from(s.plays.max(1)) - 1,
            SETTLED_S,
            p.frames,
            p.right,
            p.wrong,
            p.none,
            100.0 * p.frame_share(),
            p.gestures,
            100.0 * p.gesture_share()
        ),
    };
    vec![table, person]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monomials_of_two_inputs_to_degree_two() {
        let m = monomials(&[2.0, 3.0], 2);
        // 1, x, y, x^2, xy, y^2
        assert_eq!(m, vec![1.0, 2.0, 3.0, 4.0, 6.0, 9.0]);
        // three inputs to degree 3: C(6, 3) = 20 terms
        assert_eq!(monomials(&[1.0, 1.0, 1.0], 3).len(), 20);
    }

    #[test]
    fn the_regressions_point_within_a_block_mostly() {
        let s = PointingSettings {
            train_samples: 400,
            test_samples: 200,
            mlp: Training {
                epochs: 150,
                ..robot_pointing::default_training()
            },
            plays: 0,
            ..Default::default()
        };
        let r = regressions(&s, &mut |_| {}).unwrap();
        assert_eq!(r.len(), 4);
        let by = |m: Regressor| r.iter().find(|o| o.model == m).unwrap().right;
        // a smooth map of three inputs: the MLP and the cubic fit it closely; a tree of
        // 400 samples cannot be within 1.4 degrees everywhere
        assert!(by(Regressor::Mlp) > 0.85, "{r:?}");
        assert!(by(Regressor::Polynomial) > 0.85, "{r:?}");
        assert!(by(Regressor::DecisionTree) < by(Regressor::Mlp), "{r:?}");
    }
}
