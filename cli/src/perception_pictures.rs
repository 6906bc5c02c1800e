//! The pictures of `bica perception evaluate`: the MLP's and CNN's one-vs-rest ROC curves
//! (thesis Fig 3.14) and their confusion matrices as shaded grids, drawn into memory and
//! written as private PNGs.

use std::path::Path;

use anyhow::Context;
use bica_perception_lab::evaluate::{Evaluation, Model, Task};
use plotters::prelude::*;

const W: u32 = 1100;
const H: u32 = 900;

/// Curve colours: the block colours themselves for colour, a plain palette for shape.
fn class_colour(task: Task, class: usize) -> RGBColor {
    let colours = [
        RGBColor(220, 30, 30),
        RGBColor(30, 160, 50),
        RGBColor(30, 70, 220),
        RGBColor(200, 170, 0),
        RGBColor(255, 130, 0),
        RGBColor(140, 40, 170),
    ];
    let shapes = [
        RGBColor(0, 0, 0),
        RGBColor(230, 90, 20),
        RGBColor(20, 120, 200),
        RGBColor(40, 160, 60),
        RGBColor(170, 50, 150),
    ];
    match task {
        Task::Colour => colours[class % colours.len()],
        Task::Shape => shapes[class % shapes.len()],
    }
}

/// The panels drawn: the models with scores among the MLP and the CNN, by task.
fn panels(e: &Evaluation) -> Vec<(Model, Task)> {
    [Model::Mlp, Model::Cnn]
        .into_iter()
        .flat_map(|m| Task::ALL.map(|t| (m, t)))
        .filter(|&(m, t)| e.outcome(m, t).is_some())
        .collect()
}

fn draw(
    file: &Path,
    paint: impl FnOnce(&DrawingArea<BitMapBackend, plotters::coord::Shift>) -> anyhow::Result<()>,
) -> anyhow::Result<bool> {
    let mut rgb = vec![0u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (W, H)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e:?}"))?;
        paint(&root)?;
        root.present().map_err(|e| anyhow::anyhow!("{e:?}"))?;
    }
    bica_world::render::pictures::write_rgb_png(file, &rgb, W as usize, H as usize)
        .with_context(|| format!("writing {}", file.display()))?;
    Ok(true)
}

/// The ROC curves: a panel per model and task, a curve per class; `false` if no model to draw.
pub fn roc(file: &Path, e: &Evaluation) -> anyhow::Result<bool> {
    let panels = panels(e);
    if panels.is_empty() {
        return Ok(false);
    }
    draw(file, |root| {
        let fail = |e: &dyn std::fmt::Debug| anyhow::anyhow!("drawing {}: {e:?}", file.display());
        let rows = panels.len().div_ceil(2);
        for (area, &(model, task)) in root.split_evenly((rows, 2)).iter().zip(&panels) {
            let Some(o) = e.outcome(model, task) else {
                continue;
            };
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!(
                        "{} {}: ROC, one class against the rest",
                        model.name(),
                        task.name()
                    ),
                    ("sans-serif", 18),
                )
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d(0.0..1.0, 0.0..1.02)
                .map_err(|e| fail(&e))?;
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .x_desc("false positive rate")
                .y_desc("true positive rate")
                .draw()
                .map_err(|e| fail(&e))?;
            chart
                .draw_series(LineSeries::new(
                    [(0.0, 0.0), (1.0, 1.0)],
                    RGBColor(180, 180, 180),
                ))
                .map_err(|e| fail(&e))?;
            let names = task.classes();
            for (c, r) in o.roc.iter().enumerate() {
                let Some(r) = r else { continue };
                let colour = class_colour(task, c);
                chart
                    .draw_series(LineSeries::new(
                        r.points.iter().copied(),
                        colour.stroke_width(2),
                    ))
                    .map_err(|e| fail(&e))?
                    .label(format!("{} (AUC {:.3})", names[c], r.auc))
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| fail(&e))?;
        }
        Ok(())
    })
}

/// The confusion matrices: a grid per model and task, each cell shaded by its share of the
/// row (the true class) and labelled with its count; `false` if no model to draw.
pub fn confusion(file: &Path, e: &Evaluation) -> anyhow::Result<bool> {
    let panels = panels(e);
    if panels.is_empty() {
        return Ok(false);
    }
    draw(file, |root| {
        let fail = |e: &dyn std::fmt::Debug| anyhow::anyhow!("drawing {}: {e:?}", file.display());
        let rows = panels.len().div_ceil(2);
        for (area, &(model, task)) in root.split_evenly((rows, 2)).iter().zip(&panels) {
            let Some(o) = e.outcome(model, task) else {
                continue;
            };
            let names = task.classes();
            let k = names.len() as i32;
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!(
                        "{} {}: {:.1}% right (rows: truth)",
                        model.name(),
                        task.name(),
                        100.0 * o.confusion.accuracy().unwrap_or(0.0)
                    ),
                    ("sans-serif", 18),
                )
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(70)
                .build_cartesian_2d((0..k - 1).into_segmented(), (0..k - 1).into_segmented())
                .map_err(|e| fail(&e))?;
            let label = |v: &SegmentValue<i32>| match v {
                SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => names
                    .get(*i as usize)
                    .map_or_else(String::new, |n| (*n).to_owned()),
                SegmentValue::Last => String::new(),
            };
            // the truth from the top down, as the tables read
            let flip = |t: i32| k - 1 - t;
            let ylabel = |v: &SegmentValue<i32>| match v {
                SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => {
                    label(&SegmentValue::Exact(flip(*i)))
                }
                SegmentValue::Last => String::new(),
            };
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("predicted")
                .x_label_formatter(&label)
                .y_label_formatter(&ylabel)
                .draw()
                .map_err(|e| fail(&e))?;
            for t in 0..k {
                let support = f64::from(o.confusion.support(t as usize).max(1));
                for p in 0..k {
                    let n = o.confusion.get(t as usize, p as usize);
                    let share = f64::from(n) / support;
                    let shade = (255.0 * (1.0 - share)) as u8;
                    let fill = if t == p {
                        RGBColor(shade, 255 - (255 - shade) / 3, shade)
                    } else {
                        RGBColor(255, shade, shade)
                    };
                    let y = flip(t);
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [
                                (SegmentValue::Exact(p), SegmentValue::Exact(y)),
                                (SegmentValue::Exact(p + 1), SegmentValue::Exact(y + 1)),
                            ],
                            fill.filled(),
                        )))
                        .map_err(|e| fail(&e))?;
                    chart
                        .draw_series(std::iter::once(Text::new(
                            n.to_string(),
                            (SegmentValue::CenterOf(p), SegmentValue::CenterOf(y)),
                            ("sans-serif", 16).into_font().color(&BLACK),
                        )))
                        .map_err(|e| fail(&e))?;
                }
            }
        }
        Ok(())
    })
}
