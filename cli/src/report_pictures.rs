//! The report's pictures, in the spirit of thesis Figs 4.19-4.25, from the limbic snapshot
//! each trial recorded: where the amygdala put each answer on the emotion plane, its reward per
//! event under both conditions, the hippocampus's windowed performance p against its episodic
//! response, and the basal ganglia's reward with the action set they chose. Each event-indexed
//! curve is the mean over the sessions of a condition at each trial of the session.
//!
//! (The thesis's field snapshots need the fields themselves, which the history does not keep:
//! the limbic daemon publishes them live, `bica limbic watch --map` draws the amygdala's.)

use std::path::{Path, PathBuf};

use bica_history::TrialRow;
use plotters::prelude::*;

const W: u32 = 1100;
const H: u32 = 650;
/// The conditions and their colours.
const CONDITIONS: [(&str, RGBColor); 2] = [
    ("teacher", RGBColor(200, 90, 20)),
    ("robot", RGBColor(30, 90, 200)),
];

/// One curve: its name, colour and points (event, value).
type Series = (String, RGBColor, Vec<(f64, f64)>);

/// A picture written: its title and file.
pub struct Picture {
    /// What it shows.
    pub title: &'static str,
    /// The PNG.
    pub file: PathBuf,
}

/// The mean of `value` over the sessions of `asker` at each trial of the session (the trials
/// in the order the history holds them), for the trials with a snapshot.
fn per_event(
    rows: &[TrialRow],
    asker: &str,
    value: impl Fn(&bica_history::LimbicSnapshot) -> f64,
) -> Vec<(f64, f64)> {
    let mut sums: Vec<(f64, u32)> = Vec::new();
    let mut session = None;
    let mut k = 0usize;
    for r in rows.iter().filter(|r| r.asker == asker) {
        if session != Some(r.session) {
            session = Some(r.session);
            k = 0;
        }
        if let Some(l) = &r.limbic {
            if sums.len() <= k {
                sums.resize(k + 1, (0.0, 0));
            }
            sums[k].0 += value(l);
            sums[k].1 += 1;
        }
        k += 1;
    }
    sums.iter()
        .enumerate()
        .filter(|(_, (_, n))| *n > 0)
        .map(|(k, (s, n))| ((k + 1) as f64, s / f64::from(*n)))
        .collect()
}

fn range(points: impl Iterator<Item = f64>, lo: f64, hi: f64) -> std::ops::Range<f64> {
    let (mut a, mut b) = (lo, hi);
    for v in points.filter(|v| v.is_finite()) {
        a = a.min(v);
        b = b.max(v);
    }
    let pad = 0.05 * (b - a).max(1e-3);
    (a - pad)..(b + pad)
}

/// Draws into an RGB buffer and writes it as a private PNG.
fn png(
    file: &Path,
    draw: impl FnOnce(DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
) -> anyhow::Result<()> {
    let mut rgb = vec![0u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (W, H)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e:?}"))?;
        draw(root.clone()).map_err(|e| anyhow::anyhow!("drawing {}: {e}", file.display()))?;
        root.present().map_err(|e| anyhow::anyhow!("{e:?}"))?;
    }
    bica_world::render::pictures::write_rgb_png(file, &rgb, W as usize, H as usize)?;
    Ok(())
}

/// Curves per event, one per condition and quantity.
fn curves(file: &Path, title: &str, y_desc: &str, series: &[Series]) -> anyhow::Result<()> {
    let x_end = series
        .iter()
        .flat_map(|s| s.2.iter().map(|p| p.0))
        .fold(1.0, f64::max);
    let y = range(
        series.iter().flat_map(|s| s.2.iter().map(|p| p.1)),
        0.0,
        0.0,
    );
    png(file, |root| {
        let e = |e: &dyn std::fmt::Debug| format!("{e:?}");
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.5..x_end + 0.5, y)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("event (trial of the session)")
            .y_desc(y_desc)
            .draw()
            .map_err(|x| e(&x))?;
        for (name, colour, points) in series {
            let c = *colour;
            chart
                .draw_series(LineSeries::new(points.iter().copied(), c.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c.stroke_width(2)));
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(|x| e(&x))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
        Ok(())
    })
}

/// Every answer on the emotion plane (valence across, arousal up), by condition.
fn plane(file: &Path, rows: &[TrialRow]) -> anyhow::Result<()> {
    png(file, |root| {
        let e = |e: &dyn std::fmt::Debug| format!("{e:?}");
        let points = |asker: &str| -> Vec<(f64, f64)> {
            rows.iter()
                .filter(|r| r.asker == asker)
                .filter_map(|r| r.limbic.as_ref().map(|l| (l.valence, l.arousal)))
                .collect()
        };
        let all: Vec<(f64, f64)> = CONDITIONS.iter().flat_map(|c| points(c.0)).collect();
        let x = range(all.iter().map(|p| p.0), -1.0, 1.0);
        let y = range(all.iter().map(|p| p.1), 0.0, 1.0);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "The amygdala: each answer's valence and arousal",
                ("sans-serif", 22),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x, y)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("valence V")
            .y_desc("arousal A")
            .draw()
            .map_err(|x| e(&x))?;
        for (asker, colour) in CONDITIONS {
            chart
                .draw_series(
                    points(asker)
                        .into_iter()
                        .map(|p| Circle::new(p, 4, colour.mix(0.7).filled())),
                )
                .map_err(|x| e(&x))?
                .label(format!("commands from the {asker}"))
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, colour.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
        Ok(())
    })
}

/// Writes the pictures into `out`; none when no trial has a limbic snapshot.
pub fn draw(rows: &[TrialRow], out: &Path) -> anyhow::Result<Vec<Picture>> {
    if rows.iter().all(|r| r.limbic.is_none()) {
        return Ok(Vec::new());
    }
    let mut pictures = Vec::new();
    let file = out.join("emotion-plane.png");
    plane(&file, rows)?;
    pictures.push(Picture {
        title: "The amygdala: each answer on the emotion plane (Fig 4.19)",
        file,
    });
    let per = |asker: &str, f: fn(&bica_history::LimbicSnapshot) -> f64| per_event(rows, asker, f);
    let by_condition = |f: fn(&bica_history::LimbicSnapshot) -> f64, what: &str| {
        CONDITIONS
            .iter()
            .map(|(a, c)| (format!("{what}, the {a}'s commands"), *c, per(a, f)))
            .collect::<Vec<_>>()
    };
    let figures: [(&str, &'static str, &str, Vec<Series>); 3] = [
        (
            "reward-amygdala.png",
            "The amygdala's reward per event, both experiments (Figs 4.20, 4.21)",
            "rew_am",
            by_condition(|l| l.rew_am, "rew_am"),
        ),
        (
            "performance-memory.png",
            "The hippocampus: windowed performance p and episodic response (Figs 4.22, 4.23)",
            "p, epi_resp",
            [
                by_condition(|l| l.performance, "p"),
                by_condition(|l| l.epi_resp, "epi_resp")
                    .into_iter()
                    .map(|(n, c, p)| (n, c.mix(0.5).to_rgba().rgb_colour(), p))
                    .collect(),
            ]
            .concat(),
        ),
        (
            "basal-ganglia.png",
            "The basal ganglia: their reward and the action set chosen per event (Figs 4.24, 4.25)",
            "rew_bg; action set / 4",
            [
                by_condition(|l| l.rew_bg, "rew_bg"),
                by_condition(|l| f64::from(l.action_set) / 4.0, "action set / 4")
                    .into_iter()
                    .map(|(n, c, p)| (n, c.mix(0.5).to_rgba().rgb_colour(), p))
                    .collect(),
            ]
            .concat(),
        ),
    ];
    for (name, title, y_desc, series) in figures {
        let file = out.join(name);
        curves(&file, title, y_desc, &series)?;
        pictures.push(Picture { title, file });
    }
    Ok(pictures)
}

/// A lighter shade of a colour, as a plain RGB colour.
trait RgbColour {
    fn rgb_colour(&self) -> RGBColor;
}

impl RgbColour for RGBAColor {
    fn rgb_colour(&self) -> RGBColor {
        let (r, g, b) = self.rgb();
        // mixed with white by the alpha (the series are drawn on white)
        let a = self.alpha();
        let m = |c: u8| (f64::from(c) * a + 255.0 * (1.0 - a)).round() as u8;
        RGBColor(m(r), m(g), m(b))
    }
}
