//! The evaluation's report: a markdown document of sections, so that further evaluations
//! (pointing, gestures, face presence) add their own beside the classifiers'; and the table
//! printed to the terminal.

use std::fmt::Write as _;

use super::{Evaluation, Model, Task};

/// One section: a `##` heading and its body.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// The heading.
    pub title: String,
    /// Markdown.
    pub body: String,
}

/// A report: a title, a preamble, and sections in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The `#` heading.
    pub title: String,
    /// Text before the first section (how it was made).
    pub preamble: String,
    /// The sections.
    pub sections: Vec<Section>,
}

impl Report {
    /// An empty report.
    pub fn new(title: impl Into<String>, preamble: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            preamble: preamble.into(),
            sections: Vec::new(),
        }
    }

    /// Appends a section.
    pub fn push(&mut self, section: Section) {
        self.sections.push(section);
    }

    /// The whole report as markdown.
    pub fn to_markdown(&self) -> String {
        let mut s = format!("# {}\n\n", self.title);
        if !self.preamble.is_empty() {
            s += self.preamble.trim_end();
            s += "\n\n";
        }
        for sec in &self.sections {
            let _ = write!(s, "## {}\n\n{}\n\n", sec.title, sec.body.trim_end());
        }
        s.truncate(s.trim_end().len());
        s.push('\n');
        s
    }
}

fn percent(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |a| format!("{:.1}", 100.0 * a))
}

fn auc(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |a| format!("{a:.3}"))
}

/// Table 3.1 as measured beside the thesis's: one row per model, markdown.
pub fn table_markdown(e: &Evaluation) -> String {
    let mut s = String::from(
        "| No. | model | colour % (measured) | colour % (thesis) | shape % (measured) | shape % (thesis) | colour AUC | shape AUC | seconds |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for (i, model) in models_of(e).into_iter().enumerate() {
        let (tc, ts) = model.thesis();
        let c = e.outcome(model, Task::Colour);
        let sh = e.outcome(model, Task::Shape);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {tc} | {} | {ts} | {} | {} | {:.1} |",
            i + 1,
            model.name(),
            percent(c.and_then(|o| o.confusion.accuracy())),
            percent(sh.and_then(|o| o.confusion.accuracy())),
            auc(c.and_then(|o| o.mean_auc())),
            auc(sh.and_then(|o| o.mean_auc())),
            c.map_or(0.0, |o| o.seconds) + sh.map_or(0.0, |o| o.seconds)
        );
    }
    s
}

/// The same table for a terminal: aligned columns.
pub fn table_text(e: &Evaluation) -> String {
    let mut s = format!(
        "{:<14} {:>9} {:>7} {:>9} {:>7} {:>7} {:>7}\n",
        "model", "colour %", "thesis", "shape %", "thesis", "AUC c", "AUC s"
    );
    for model in models_of(e) {
        let (tc, ts) = model.thesis();
        let c = e.outcome(model, Task::Colour);
        let sh = e.outcome(model, Task::Shape);
        let _ = writeln!(
            s,
            "{:<14} {:>9} {:>7} {:>9} {:>7} {:>7} {:>7}",
            model.name(),
            percent(c.and_then(|o| o.confusion.accuracy())),
            tc,
            percent(sh.and_then(|o| o.confusion.accuracy())),
            ts,
            auc(c.and_then(|o| o.mean_auc())),
            auc(sh.and_then(|o| o.mean_auc())),
        );
    }
    s
}

/// The models evaluated, in their order.
fn models_of(e: &Evaluation) -> Vec<Model> {
    let mut v: Vec<Model> = Vec::new();
    for o in &e.outcomes {
        if !v.contains(&o.model) {
            v.push(o.model);
        }
    }
    v
}

/// A confusion matrix as a markdown table: rows the truth, columns the prediction, and each
/// row's recall.
pub fn confusion_markdown(e: &Evaluation, model: Model, task: Task) -> Option<String> {
    let o = e.outcome(model, task)?;
    let names = task.classes();
    let mut s = String::from("| truth \\ predicted |");
    for n in &names {
        let _ = write!(s, " {n} |");
    }
    s += " recall % |\n|---|";
    s += &"---|".repeat(names.len() + 1);
    s.push('\n');
    for (t, n) in names.iter().enumerate() {
        let _ = write!(s, "| **{n}** |");
        for p in 0..names.len() {
            let v = o.confusion.get(t, p);
            if t == p {
                let _ = write!(s, " **{v}** |");
            } else {
                let _ = write!(s, " {v} |");
            }
        }
        let _ = writeln!(s, " {} |", percent(o.confusion.recall(t)));
    }
    Some(s)
}

/// The classifiers' section: Table 3.1 side by side, what each model reads, the per-class
/// AUC of the models with scores, and every confusion matrix.
pub fn classification_section(e: &Evaluation, pictures: &[(&str, &str)]) -> Section {
    let mut b = format!(
        "Trained on {} samples of {} scenes, tested on {} samples of {} scenes{}, against the world's truth.\n\n",
        e.train.samples,
        e.train.scenes,
        e.test.samples,
        e.test.scenes,
        if e.shared_scenes == 0 {
            " that training never saw".to_owned()
        } else {
            format!(
                " ({} of them also in the training set: not a test on unseen scenes)",
                e.shared_scenes
            )
        }
    );
    b += "### Table 3.1, measured beside the thesis's\n\n";
    b += &table_markdown(e);
    b += "\nAUC: the mean over the classes of the one-vs-rest area under the ROC curve, from the \
          model's scores (the MLP's and CNN's softmax, the SVM's decision values, kNN's votes, \
          the tree's leaf shares; naive Bayes gives classes only). Seconds: training and testing, \
          summed over the two tasks (which run on two threads at once).\n\n";
    b += "| model | colour reads | shape reads |\n|---|---|---|\n";
    for model in models_of(e) {
        let _ = writeln!(
            b,
            "| {} | {} | {} |",
            model.name(),
            model.reads(Task::Colour),
            model.reads(Task::Shape)
        );
    }
    b += "\n### Area under each class's ROC curve\n\n";
    for task in Task::ALL {
        let names = task.classes();
        let _ = write!(b, "| {} |", task.name());
        for n in &names {
            let _ = write!(b, " {n} |");
        }
        b += "\n|---|";
        b += &"---|".repeat(names.len());
        b.push('\n');
        for model in models_of(e) {
            let Some(o) = e.outcome(model, task).filter(|o| !o.roc.is_empty()) else {
                continue;
            };
            let _ = write!(b, "| {} |", model.name());
            for r in &o.roc {
                let _ = write!(b, " {} |", auc(r.as_ref().map(|r| r.auc)));
            }
            b.push('\n');
        }
        b.push('\n');
    }
    for (file, what) in pictures {
        let _ = writeln!(b, "![{what}]({file})\n");
    }
    b += "### Confusion matrices (Fig 3.14)\n\n";
    for model in models_of(e) {
        for task in Task::ALL {
            if let Some(m) = confusion_markdown(e, model, task) {
                let _ = writeln!(b, "**{}, {}**\n\n{m}", model.name(), task.name());
            }
        }
    }
    Section {
        title: "Colour and shape recognition (thesis 3.3.2.3, Table 3.1, Fig 3.14)".into(),
        body: b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluate::metrics::{Confusion, roc};
    use crate::evaluate::{Outcome, SetSize};

    fn evaluation() -> Evaluation {
        // the MLP right on 5 of 6 colour samples (one red called green), all shapes right
        let colour = Confusion::from_pairs(6, &[0, 0, 1, 2, 3, 4], &[0, 1, 1, 2, 3, 4]);
        let shape = Confusion::from_pairs(5, &[0, 1, 2, 3, 4], &[0, 1, 2, 3, 4]);
        let r = roc(&[0.9, 0.1], &[true, false]);
        Evaluation {
            train: SetSize {
                samples: 10,
                scenes: 2,
            },
            test: SetSize {
                samples: 6,
                scenes: 1,
            },
            shared_scenes: 0,
            outcomes: vec![
                Outcome {
                    model: Model::Mlp,
                    task: Task::Colour,
                    confusion: colour,
                    roc: vec![r.clone(), None, None, None, None, None],
                    seconds: 1.0,
                },
                Outcome {
                    model: Model::Mlp,
                    task: Task::Shape,
                    confusion: shape,
                    roc: Vec::new(),
                    seconds: 0.5,
                },
            ],
        }
    }

    #[test]
    fn the_table_sets_the_measured_beside_the_thesis() {
        let e = evaluation();
        let t = table_markdown(&e);
        let row = t.lines().nth(2).unwrap();
        assert_eq!(
            row, "| 1 | MLP | 83.3 | 97 | 100.0 | 96 | 1.000 | - | 1.5 |",
            "{t}"
        );
        let text = table_text(&e);
        assert!(text.lines().nth(1).unwrap().starts_with("MLP"), "{text}");
        assert!(text.contains("83.3") && text.contains("100.0"), "{text}");
    }

    #[test]
    fn a_confusion_matrix_reads_truth_by_row() {
        let e = evaluation();
        let m = confusion_markdown(&e, Model::Mlp, Task::Colour).unwrap();
        let red = m.lines().nth(2).unwrap();
        assert_eq!(red, "| **red** | **1** | 1 | 0 | 0 | 0 | 0 | 50.0 |", "{m}");
        let purple = m.lines().nth(7).unwrap();
        assert!(purple.ends_with(" - |"), "{m}");
        assert_eq!(confusion_markdown(&e, Model::Cnn, Task::Colour), None);
    }

    #[test]
    fn sections_follow_one_another() {
        let mut r = Report::new("Evaluation", "made by a test");
        r.push(classification_section(&evaluation(), &[("roc.png", "ROC")]));
        r.push(Section {
            title: "Pointing".into(),
            body: "later".into(),
        });
        let md = r.to_markdown();
        assert!(md.starts_with("# Evaluation\n\nmade by a test\n\n## Colour and shape"));
        let colour = md.find("## Colour and shape").unwrap();
        let pointing = md.find("## Pointing\n\nlater\n").unwrap();
        assert!(colour < pointing);
        assert!(md.contains("![ROC](roc.png)"));
        assert!(md.contains("training never saw"));
        assert!(md.ends_with("later\n"));
    }
}
