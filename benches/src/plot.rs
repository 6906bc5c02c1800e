//! The harnesses' pictures: percentile distributions (HdrHistogram style, x = "nines") of the two
//! loops' wake-up latency and of the two frames' transport latency; of the limbic tick's
//! execution time and wake-up latency; of the limbic tick beside perception and perception's
//! own.

use std::path::Path;

use anyhow::anyhow;
use hdrhistogram::Histogram;
use plotters::prelude::*;

/// Points (x = log10(1 / (1 - q)), y = value in us) of a percentile distribution.
fn curve(h: &Histogram<u64>) -> Vec<(f64, f64)> {
    h.iter_quantiles(5)
        .map(|v| {
            let q = v.quantile_iterated_to().min(0.999_999);
            (
                (1.0 / (1.0 - q)).log10(),
                v.value_iterated_to() as f64 / 1_000.0,
            )
        })
        .collect()
}

/// Draws both panels into a PNG at `path`.
pub fn draw(
    path: &Path,
    runtime: &Histogram<u64>,
    baseline: &Histogram<u64>,
    small: &Histogram<u64>,
    large: &Histogram<u64>,
    period_us: u64,
) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, (1400, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
    let (left, right) = root.split_horizontally(700);
    panel(
        &left,
        &format!("wake-up latency, {period_us} us loop"),
        &[
            ("runtime loop", runtime, &BLUE),
            ("bare clock_nanosleep", baseline, &RED),
        ],
        &[],
    )?;
    panel(
        &right,
        "cross-process transport latency",
        &[
            ("64 B frame", small, &GREEN),
            ("1.5 MB Kinect frame", large, &MAGENTA),
        ],
        &[],
    )?;
    root.present().map_err(|e| anyhow!("{e:?}"))?;
    Ok(())
}

/// The limbic harness's picture: the tick's execution time and wake-up latency, and the
/// execution-time budget, at `path`.
pub fn draw_limbic(
    path: &Path,
    title: &str,
    exec: &Histogram<u64>,
    wake: &Histogram<u64>,
    budget_us: f64,
) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
    panel(
        &root,
        title,
        &[
            ("execution time", exec, &BLUE),
            ("wake-up latency", wake, &RED),
        ],
        &[("execution budget (p99)", budget_us)],
    )?;
    root.present().map_err(|e| anyhow!("{e:?}"))?;
    Ok(())
}

/// The perception harness's picture: the limbic tick's execution time without and with
/// perception beside it, and perception's own tick against its budget, side by side.
pub fn draw_perception(
    path: &Path,
    without: &Histogram<u64>,
    with: &Histogram<u64>,
    perception: &Histogram<u64>,
) -> anyhow::Result<()> {
    const W: u32 = 1400;
    const H: u32 = 560;
    // drawn into memory and written as the world's pictures are: a new private file, never
    // through a link (plotters' own file output takes the umask's mode)
    let mut rgb = vec![0u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (W, H)).into_drawing_area();
        paint_perception(&root, without, with, perception)?;
        root.present().map_err(|e| anyhow!("{e:?}"))?;
    }
    bica_world::render::pictures::write_rgb_png(path, &rgb, W as usize, H as usize)?;
    Ok(())
}

fn paint_perception(
    root: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    without: &Histogram<u64>,
    with: &Histogram<u64>,
    perception: &Histogram<u64>,
) -> anyhow::Result<()> {
    root.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
    let (left, right) = root.split_horizontally(700);
    panel(
        &left,
        "limbic tick execution time, 1 kHz",
        &[
            ("without perception", without, &BLUE),
            ("with perception", with, &RED),
        ],
        &[],
    )?;
    panel(
        &right,
        "perception tick execution time, 30 Hz",
        &[("perception", perception, &GREEN)],
        &[("budget (p99)", crate::perception::PERCEPTION_BUDGET_US)],
    )?;
    Ok(())
}

/// One panel of percentile curves, with a dashed level line per `marks` (label, us).
fn panel(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    title: &str,
    series: &[(&str, &Histogram<u64>, &RGBColor)],
    marks: &[(&str, f64)],
) -> anyhow::Result<()> {
    let curves: Vec<Vec<(f64, f64)>> = series.iter().map(|(_, h, _)| curve(h)).collect();
    // Latencies span four or more decades (tens of us typical, milliseconds at the tail on a VM):
    // a log axis keeps both readable.
    let y_max = curves.iter().flatten().map(|p| p.1).fold(1.0, f64::max) * 1.5;
    let y_min = curves
        .iter()
        .flatten()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min)
        .clamp(0.1, y_max / 10.0)
        * 0.8;
    let x_max = curves
        .iter()
        .flatten()
        .map(|p| p.0)
        .fold(3.0, f64::max)
        .ceil();
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, (y_min..y_max).log_scale())
        .map_err(|e| anyhow!("{e:?}"))?;
    chart
        .configure_mesh()
        .x_desc("percentile")
        .y_desc("latency (us)")
        .x_labels(x_max as usize + 1)
        .x_label_formatter(&|x| match x.round() as i32 {
            0 => "0%".into(),
            n => format!("{}%", trim(100.0 - 100.0 / 10f64.powi(n))),
        })
        .y_label_formatter(&|y| trim(*y))
        .draw()
        .map_err(|e| anyhow!("{e:?}"))?;
    for ((name, _, colour), points) in series.iter().zip(curves) {
        let colour = **colour;
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))
            .map_err(|e| anyhow!("{e:?}"))?
            .label(*name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    for &(name, level) in marks {
        let grey = RGBColor(90, 90, 90);
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, level), (x_max, level)],
                8,
                5,
                grey.stroke_width(2),
            ))
            .map_err(|e| anyhow!("{e:?}"))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| anyhow!("{e:?}"))?;
    Ok(())
}

/// A number without trailing zeros ("99.9", "1000").
fn trim(v: f64) -> String {
    let s = format!("{v:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}
