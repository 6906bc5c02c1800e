//! The temporal lobe's classifiers compared (`bica perception evaluate`, thesis Table 3.1 and
//! Fig 3.14): each model is trained on one set of samples and scored on another against the
//! world's truth, for colour (6 classes) and shape (5): its accuracy, confusion matrix and,
//! where it gives scores, one-vs-rest ROC curves with their areas.
//!
//! - [`classifiers`]: SVM, kNN, naive Bayes and a decision tree (smartcore), on the MLP's
//!   features, standardised.
//! - [`cnn`]: a small convolutional network on the object's image patches.
//! - [`metrics`]: confusion matrices, ROC curves and AUC.
//! - [`report`]: the markdown report, in sections, and the table printed to the terminal.
//! - [`pointing`]: the robot's pointing regressions (Table 3.2) and the person's pointed object.
//! - [`people`]: the person's gestures, answers and face on plays of the world's child.
//!
//! The MLP is the thesis's own (eq 3.1, [`bica_perception::temporal::mlp`]) on the features of the
//! models file ([`bica_perception::temporal::models`]).

pub mod classifiers;
pub mod cnn;
pub mod metrics;
pub mod people;
pub mod pointing;
pub mod report;

use std::collections::BTreeSet;
use std::time::Instant;

use bica_shm_types::task::{Colour, Shape};

use crate::dataset::Sample;
use bica_perception::temporal::mlp::{Mlp, Training};

use classifiers::{ClassifierSettings, Scored};
use cnn::{Cnn, CnnTraining};
use metrics::{Confusion, Roc};

/// What is recognised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Task {
    /// The block's colour.
    Colour,
    /// The block's shape.
    Shape,
}

impl Task {
    /// Both, in the thesis's column order.
    pub const ALL: [Task; 2] = [Task::Colour, Task::Shape];

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Task::Colour => "colour",
            Task::Shape => "shape",
        }
    }

    /// Its classes' names, in id order.
    pub fn classes(self) -> Vec<&'static str> {
        match self {
            Task::Colour => Colour::ALL.iter().map(|c| c.name()).collect(),
            Task::Shape => Shape::ALL.iter().map(|c| c.name()).collect(),
        }
    }

    /// A sample's class.
    pub fn label(self, s: &Sample) -> usize {
        match self {
            Task::Colour => s.colour.id() as usize,
            Task::Shape => s.shape.id() as usize,
        }
    }

    /// A sample's features for the MLP and the smartcore models (the models file's).
    pub fn features(self, s: &Sample) -> Vec<f32> {
        match self {
            Task::Colour => crate::dataset::sample_colour(s),
            Task::Shape => crate::dataset::sample_shape(s),
        }
    }
}

/// The models compared, in Table 3.1's order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Model {
    /// Support vector machine.
    Svm,
    /// k nearest neighbours.
    Knn,
    /// Decision tree.
    DecisionTree,
    /// Gaussian naive Bayes.
    NaiveBayes,
    /// The thesis's MLP.
    Mlp,
    /// The convolutional network on the image patches.
    Cnn,
}

impl Model {
    /// All, in Table 3.1's order.
    pub const ALL: [Model; 6] = [
        Model::Svm,
        Model::Knn,
        Model::DecisionTree,
        Model::NaiveBayes,
        Model::Mlp,
        Model::Cnn,
    ];

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Model::Svm => "SVM",
            Model::Knn => "kNN",
            Model::DecisionTree => "decision tree",
            Model::NaiveBayes => "naive Bayes",
            Model::Mlp => "MLP",
            Model::Cnn => "CNN",
        }
    }

    /// The thesis's figures (Table 3.1): colour and shape accuracy, %.
    pub fn thesis(self) -> (u32, u32) {
        match self {
            Model::Svm => (94, 93),
            Model::Knn => (92, 95),
            Model::DecisionTree => (92, 95),
            Model::NaiveBayes => (95, 94),
            Model::Mlp => (97, 96),
            Model::Cnn => (99, 98),
        }
    }

    /// What it reads.
    pub fn reads(self, task: Task) -> &'static str {
        match (self, task) {
            (Model::Cnn, _) => "16x16 mask, colour and height patches",
            (_, Task::Colour) => "r, g, b over the brightest",
            (_, Task::Shape) => "dx, dy, ratio, fill, height, flat top",
        }
    }
}

/// How every model is trained.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The MLP's training (the thesis's: SGD with momentum).
    pub mlp: Training,
    /// The CNN's.
    pub cnn: CnnTraining,
    /// The smartcore models'.
    pub classifiers: ClassifierSettings,
    /// The models to compare.
    pub models: Vec<Model>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            mlp: Training::default(),
            cnn: CnnTraining::default(),
            classifiers: ClassifierSettings::default(),
            models: Model::ALL.to_vec(),
        }
    }
}

/// One model on one task.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The model.
    pub model: Model,
    /// The task.
    pub task: Task,
    /// Truth by prediction on the test set.
    pub confusion: Confusion,
    /// Per class, its one-vs-rest ROC curve (`None` where the test set lacks the class or
    /// every sample is it); empty if the model gives no scores.
    pub roc: Vec<Option<Roc>>,
    /// Seconds spent training and testing.
    pub seconds: f64,
}

impl Outcome {
    /// The mean of the classes' areas under their ROC curves, if it has any.
    pub fn mean_auc(&self) -> Option<f64> {
        let a: Vec<f64> = self.roc.iter().flatten().map(|r| r.auc).collect();
        (!a.is_empty()).then(|| a.iter().sum::<f64>() / a.len() as f64)
    }
}

/// How many samples and scenes a set holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SetSize {
    /// Samples.
    pub samples: usize,
    /// Distinct scenes.
    pub scenes: usize,
}

/// The comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The training set.
    pub train: SetSize,
    /// The test set.
    pub test: SetSize,
    /// Scenes in both sets (0 for a test on unseen scenes).
    pub shared_scenes: usize,
    /// Per model and task, in the settings' model order, colour first.
    pub outcomes: Vec<Outcome>,
}

impl Evaluation {
    /// The outcome of `model` on `task`, if it was evaluated.
    pub fn outcome(&self, model: Model, task: Task) -> Option<&Outcome> {
        self.outcomes
            .iter()
            .find(|o| o.model == model && o.task == task)
    }
}

/// Why an evaluation could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// No training or no test samples.
    #[error("the {0} set has no samples")]
    Empty(&'static str),
    /// A class has no training sample: no model could learn it.
    #[error("no training sample is {task} {class:?}: every class must be in the training set")]
    MissingClass {
        /// The task.
        task: &'static str,
        /// The class.
        class: &'static str,
    },
    /// A model refused its data.
    #[error("the {model} on {task}: {why}")]
    Model {
        /// The model.
        model: &'static str,
        /// The task.
        task: &'static str,
        /// What it said.
        why: String,
    },
}

fn size(set: &[&Sample]) -> SetSize {
    let scenes: BTreeSet<u64> = set.iter().map(|s| s.scene).collect();
    SetSize {
        samples: set.len(),
        scenes: scenes.len(),
    }
}

/// Trains every model of `settings` on `train` and scores it on `test`; `progress` hears a
/// line as each model is done.
pub fn evaluate(
    train: &[&Sample],
    test: &[&Sample],
    settings: &Settings,
    progress: &mut dyn FnMut(&str),
) -> Result<Evaluation, EvalError> {
    if train.is_empty() {
        return Err(EvalError::Empty("training"));
    }
    if test.is_empty() {
        return Err(EvalError::Empty("test"));
    }
    for task in Task::ALL {
        let classes = task.classes();
        let seen: BTreeSet<usize> = train.iter().map(|s| task.label(s)).collect();
        if let Some(c) = (0..classes.len()).find(|c| !seen.contains(c)) {
            return Err(EvalError::MissingClass {
                task: task.name(),
                class: classes[c],
            });
        }
    }
    let train_scenes: BTreeSet<u64> = train.iter().map(|s| s.scene).collect();
    let shared: BTreeSet<u64> = test
        .iter()
        .map(|s| s.scene)
        .filter(|s| train_scenes.contains(s))
        .collect();
    let mut outcomes = Vec::new();
    for &model in &settings.models {
        // the two tasks are independent: one thread each
        let (colour, shape) = std::thread::scope(|scope| {
            let c = scope.spawn(|| run(model, Task::Colour, train, test, settings));
            let s = run(model, Task::Shape, train, test, settings);
            let c = c.join().unwrap_or_else(|_| {
                Err(EvalError::Model {
                    model: model.name(),
                    task: "colour",
                    why: "its thread panicked".into(),
                })
            });
            (c, s)
        });
        for o in [colour?, shape?] {
            progress(&format!(
                "{} {}: {:.1}% right on {} test samples ({:.1} s)",
                o.model.name(),
                o.task.name(),
                100.0 * o.confusion.accuracy().unwrap_or(0.0),
                o.confusion.total(),
                o.seconds
            ));
            outcomes.push(o);
        }
    }
    Ok(Evaluation {
        train: size(train),
        test: size(test),
        shared_scenes: shared.len(),
        outcomes,
    })
}

/// One model on one task.
fn run(
    model: Model,
    task: Task,
    train: &[&Sample],
    test: &[&Sample],
    s: &Settings,
) -> Result<Outcome, EvalError> {
    let start = Instant::now();
    let k = task.classes().len();
    let ys: Vec<usize> = train.iter().map(|x| task.label(x)).collect();
    let truth: Vec<usize> = test.iter().map(|x| task.label(x)).collect();
    let fail = |why: String| EvalError::Model {
        model: model.name(),
        task: task.name(),
        why,
    };
    let scored = match model {
        Model::Cnn => {
            let xs: Vec<Vec<f32>> = train.iter().map(|x| cnn::input(x)).collect();
            let (net, _) = Cnn::train(&xs, &ys, k, &s.cnn).map_err(|e| fail(e.to_string()))?;
            let scores: Vec<Vec<f32>> = test
                .iter()
                .map(|x| net.probabilities(&cnn::input(x)))
                .collect();
            Scored {
                predicted: scores.iter().map(|p| cnn::argmax(p)).collect(),
                scores: Some(scores),
            }
        }
        _ => {
            let xs: Vec<Vec<f32>> = train.iter().map(|x| task.features(x)).collect();
            let ts: Vec<Vec<f32>> = test.iter().map(|x| task.features(x)).collect();
            let c = &s.classifiers;
            let smart =
                |f: classifiers::Fit| f(&xs, &ys, k, &ts, c).map_err(|e| fail(e.to_string()));
            match model {
                Model::Svm => smart(classifiers::svm)?,
                Model::Knn => smart(classifiers::knn)?,
                Model::DecisionTree => smart(classifiers::decision_tree)?,
                Model::NaiveBayes => smart(classifiers::naive_bayes)?,
                // (the CNN took the arm above)
                Model::Mlp | Model::Cnn => {
                    let (net, _) =
                        Mlp::train(&xs, &ys, k, &s.mlp).map_err(|e| fail(e.to_string()))?;
                    let scores: Vec<Vec<f32>> = ts.iter().map(|x| net.probabilities(x)).collect();
                    Scored {
                        predicted: scores.iter().map(|p| cnn::argmax(p)).collect(),
                        scores: Some(scores),
                    }
                }
            }
        }
    };
    if scored.predicted.len() != test.len() {
        return Err(fail(format!(
            "{} answers for {} test samples",
            scored.predicted.len(),
            test.len()
        )));
    }
    let roc = match &scored.scores {
        Some(scores) => (0..k)
            .map(|c| {
                let col: Vec<f32> = scores
                    .iter()
                    .map(|r| r.get(c).copied().unwrap_or(0.0))
                    .collect();
                let pos: Vec<bool> = truth.iter().map(|&t| t == c).collect();
                metrics::roc(&col, &pos)
            })
            .collect(),
        None => Vec::new(),
    };
    Ok(Outcome {
        model,
        task,
        confusion: Confusion::from_pairs(k, &truth, &scored.predicted),
        roc,
        seconds: start.elapsed().as_secs_f64(),
    })
}
