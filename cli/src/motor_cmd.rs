//! `bica motor`: the gesture library and motion files offline: list the gestures or a file's
//! pages, or play one (a gesture, or a page of a RoboPlus `.mtn` file such as ROBOTIS's own
//! `hw/robot/bio_prm_humanoidtypea_en.mtn`, by name or number) from the official stance, and
//! print or draw its joint trajectories, clamped by the robot description as the motor daemon
//! clamps them. A page that loops (a block, a walk) is stopped after `--stop-after` seconds and
//! ends through its exit pages, as RoboPlus stops it.

use bica_hw::units;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::bail;
use bica_hw::bioloid::{Bioloid, JOINT_NAMES};
use bica_motor::gestures::{self, Gesture};
use bica_motor::motion::Player;
use bica_motor::mtn::{MotionFile, SLOTS};
use plotters::prelude::*;

/// What `bica motor` does.
#[derive(Debug, clap::Subcommand)]
pub enum MotorCommand {
    /// List the built-in gestures (the motion pages the motor daemon plays).
    Gestures,
    /// List the named pages of a RoboPlus motion file: number, steps, speed rate and how long
    /// each plays (or that it loops until stopped, and through which exit page).
    Pages {
        /// The motion file.
        #[arg(value_name = "FILE")]
        motions: PathBuf,
    },
    /// Play a gesture (or a page of a motion file) offline, from the official stance; CSV
    /// `t_s,id,angle_deg` on stdout for every servo that moves, or a PNG of the trajectories
    /// with --plot.
    Play {
        /// A gesture name (see `bica motor gestures`), or a page of --motions by name or number.
        #[arg(value_name = "NAME|NUMBER")]
        name: String,
        /// A RoboPlus motion file to take the page from instead of the built-in library.
        #[arg(long, value_name = "FILE")]
        motions: Option<PathBuf>,
        /// Robot description with the joint limits (default: the embedded Bioloid Type A).
        #[arg(long, value_name = "FILE")]
        urdf: Option<PathBuf>,
        /// Draw the joint angles over time into this PNG instead of printing CSV.
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
        /// Stop a motion that loops (a block, a walk) after this many seconds (0-600): it
        /// ends through its exit pages.
        #[arg(
            long,
            value_name = "SECONDS",
            default_value_t = 10.0,
            allow_negative_numbers = true
        )]
        stop_after: f64,
    },
}

/// The longest an offline play runs, seconds (a stop's exit pages included).
const MAX_PLAY_S: f64 = 660.0;

/// The official stance as a player's start (IDs 0-25).
fn stance() -> [f64; SLOTS] {
    let mut from = [512.0; SLOTS];
    for (i, &p) in gestures::STANCE.iter().enumerate() {
        from[i + 1] = f64::from(p);
    }
    from
}

pub fn run(command: MotorCommand) -> anyhow::Result<()> {
    match command {
        MotorCommand::Gestures => {
            let lib = gestures::library();
            for g in Gesture::ALL {
                let page = lib.page_named(g.name()).expect("a page per gesture");
                let secs = lib.duration_s(page.number).unwrap_or(0.0);
                outln!(
                    "{:<18} page {:>2}, {} steps, {secs:.1} s",
                    g.name(),
                    page.number,
                    page.steps.len()
                )?;
            }
            Ok(())
        }
        MotorCommand::Pages { motions } => {
            let file = MotionFile::read(&motions)?;
            for p in file.named_pages() {
                let plays = match file.duration_s(p.number) {
                    Some(s) => format!("{s:.2} s"),
                    None if p.exit > 0 => format!("loops until stopped (exit page {})", p.exit),
                    None => "loops until stopped".to_owned(),
                };
                outln!(
                    "{:>3} {:<16} {} steps, speed rate {}, {plays}",
                    p.number,
                    p.name,
                    p.steps.len(),
                    p.speed_rate
                )?;
            }
            Ok(())
        }
        MotorCommand::Play {
            name,
            motions,
            urdf,
            plot,
            stop_after,
        } => {
            if !(0.0..=600.0).contains(&stop_after) {
                bail!("--stop-after {stop_after}: not 0-600 seconds");
            }
            let file = match &motions {
                Some(p) => MotionFile::read(p)?,
                None => gestures::library(),
            };
            let robot = match &urdf {
                Some(p) => Bioloid::from_file(p)?,
                None => Bioloid::embedded(),
            };
            let Some(page) = file.select(&name).map(|p| p.number) else {
                let names: Vec<String> = file
                    .named_pages()
                    .map(|p| format!("{} {}", p.number, p.name))
                    .collect();
                bail!(
                    "no page `{name}` (a name or a number from 1 to {}); named pages: {}",
                    file.pages.len(),
                    names.join(", ")
                );
            };
            let file = Arc::new(file);
            let mut player = Player::new(&file, page, stance())?;
            // 100 Hz, as the daemon plays it
            let mut rows: Vec<(f64, [u16; 18])> = Vec::new();
            let mut clamped = 0;
            // only a motion that loops is stopped: one that ends plays to its end
            let loops = file.duration_s(page).is_none();
            let mut stopped_at = None;
            for k in 0..(MAX_PLAY_S * 100.0) as usize {
                let t = k as f64 * 0.01;
                if loops && t >= stop_after && stopped_at.is_none() {
                    player.stop();
                    stopped_at = Some(t);
                }
                let f = player.advance(if k == 0 { 0.0 } else { 0.01 });
                let mut goals = [512u16; 18];
                for (i, g) in goals.iter_mut().enumerate() {
                    let raw = f.positions[i + 1].round().clamp(0.0, 1023.0) as u16;
                    let (c, was) = robot.clamp(i as u8 + 1, raw);
                    clamped += usize::from(was);
                    *g = c;
                }
                rows.push((t, goals));
                if f.done {
                    break;
                }
            }
            let end = rows.last().map_or(0.0, |r| r.0);
            if let Some(at) = stopped_at {
                eprintln!("still playing at {at:.2} s: stopped, ended at {end:.2} s");
            }
            if clamped > 0 {
                eprintln!("{clamped} goals clamped to the joint limits");
            }
            let moving: Vec<usize> = (0..18)
                .filter(|&i| rows.iter().any(|r| r.1[i] != rows[0].1[i]))
                .collect();
            match plot {
                Some(png) => draw(&png, &name, &rows, &moving),
                None => match csv(&rows, &moving) {
                    // a reader that stops early (`| head`) is no error
                    Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
                    other => Ok(other?),
                },
            }
        }
    }
}

fn csv(rows: &[(f64, [u16; 18])], moving: &[usize]) -> std::io::Result<()> {
    use std::io::Write;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    writeln!(out, "t_s,id,angle_deg")?;
    for (t, goals) in rows {
        for &i in moving {
            let deg = units::position_to_rad(goals[i]).to_degrees();
            writeln!(out, "{t:.2},{},{deg:.2}", i + 1)?;
        }
    }
    out.flush()
}

fn draw(
    path: &Path,
    name: &str,
    rows: &[(f64, [u16; 18])],
    moving: &[usize],
) -> anyhow::Result<()> {
    let fail = |e: &dyn std::fmt::Debug| anyhow::anyhow!("drawing {}: {e:?}", path.display());
    let root = BitMapBackend::new(path, (1100, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let t_end = rows.last().map_or(1.0, |r| r.0.max(0.1));
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("gesture `{name}`: joint angles as the motor daemon sends them (100 Hz)"),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, -150.0..150.0)
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("angle (deg, 0 = middle of the servo's range)")
        .draw()
        .map_err(|e| fail(&e))?;
    for (k, &i) in moving.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(
                rows.iter()
                    .map(|(t, g)| (*t, units::position_to_rad(g[i]).to_degrees())),
                colour.stroke_width(2),
            ))
            .map_err(|e| fail(&e))?
            .label(format!("{} ({})", i + 1, JOINT_NAMES[i]))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))?;
    eprintln!("plot: {}", path.display());
    Ok(())
}
