//! The classifier comparison end to end on a few scenes the `Collector` draws from the world:
//! every model is trained, tested and reported; a class missing from training is refused.

use bica_perception_lab::dataset::{Collector, Sample};
use bica_perception_lab::evaluate::{self, EvalError, Model, Settings, Task, report};

fn samples(seeds: std::ops::Range<u64>) -> Vec<Sample> {
    let mut c = Collector::new();
    seeds.flat_map(|s| c.scene(s, &[15]).unwrap()).collect()
}

#[test]
fn a_small_world_dataset_yields_a_report_of_every_model() {
    let train_set = samples(2000..2012);
    let test_set = samples(7000..7003);
    let train: Vec<&Sample> = train_set.iter().collect();
    let test: Vec<&Sample> = test_set.iter().collect();
    assert!(
        train.len() >= 30 && !test.is_empty(),
        "{} {}",
        train.len(),
        test.len()
    );
    let mut s = Settings::default();
    s.mlp.epochs = 60;
    s.cnn.epochs = 6;
    let mut lines = Vec::new();
    let e = evaluate::evaluate(&train, &test, &s, &mut |l| lines.push(l.to_owned())).unwrap();
    assert_eq!(e.shared_scenes, 0);
    assert_eq!((e.train.scenes, e.test.scenes), (12, 3));
    assert_eq!(lines.len(), 12, "{lines:?}");
    for model in Model::ALL {
        for task in Task::ALL {
            let o = e.outcome(model, task).unwrap();
            assert_eq!(
                o.confusion.total() as usize,
                test.len(),
                "{model:?} {task:?}"
            );
            assert_eq!(o.confusion.classes(), task.classes().len());
            // every model but naive Bayes gives scores, so a curve per class
            assert_eq!(
                o.roc.len(),
                if model == Model::NaiveBayes {
                    0
                } else {
                    task.classes().len()
                }
            );
        }
    }
    // the world's blocks are easy to tell apart even from 12 scenes: far better than chance
    let mlp = e.outcome(Model::Mlp, Task::Colour).unwrap();
    assert!(
        mlp.confusion.accuracy().unwrap() > 0.6,
        "{:?}",
        mlp.confusion
    );
    assert!(mlp.mean_auc().unwrap() > 0.8);
    let mut r = report::Report::new("t", "");
    r.push(report::classification_section(&e, &[]));
    let md = r.to_markdown();
    for model in Model::ALL {
        assert!(
            md.contains(&format!("| {} |", model.name())),
            "{}: {md}",
            model.name()
        );
        assert!(md.contains(&format!("**{}, colour**", model.name())));
        assert!(md.contains(&format!("**{}, shape**", model.name())));
    }
    let text = report::table_text(&e);
    assert_eq!(text.lines().count(), 1 + Model::ALL.len(), "{text}");
}

#[test]
fn a_class_absent_from_training_and_empty_sets_are_refused() {
    let all = samples(2000..2004);
    let no_red: Vec<&Sample> = all
        .iter()
        .filter(|s| s.colour != bica_shm_types::task::Colour::Red)
        .collect();
    assert!(no_red.len() < all.len(), "the scenes hold a red block");
    let test: Vec<&Sample> = all.iter().collect();
    let s = Settings::default();
    let err = evaluate::evaluate(&no_red, &test, &s, &mut |_| {}).unwrap_err();
    assert_eq!(
        err,
        EvalError::MissingClass {
            task: "colour",
            class: "red"
        }
    );
    assert!(
        err.to_string()
            .contains("every class must be in the training set")
    );
    assert_eq!(
        evaluate::evaluate(&[], &test, &s, &mut |_| {}).unwrap_err(),
        EvalError::Empty("training")
    );
    assert_eq!(
        evaluate::evaluate(&test, &[], &s, &mut |_| {}).unwrap_err(),
        EvalError::Empty("test")
    );
}
