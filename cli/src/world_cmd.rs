//! `bica world`: the simulated world on its own: pictures of what the robot sees, or the world
//! running standalone with its servo bus and its Kinect frames.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use clap::Subcommand;

use bica_runtime::clock::{now_ns, sleep_until_ns};
use bica_shm_types::task::{Asker, Game, Gesture};
use bica_shm_types::{KinectFrame, TaskRequest, WorldTruth};
use bica_world::render::pictures;
use bica_world::world::World;
use bica_world_daemon::Options;

#[derive(Debug, Subcommand)]
pub enum WorldCommand {
    /// Render what the robot's Kinect sees, as PNGs in DIR: colour.png, depth.png (colour-mapped
    /// metres) and skeleton.png (the tracked skeletons over the colour image).
    Render {
        #[command(flatten)]
        options: Options,
        /// Simulated seconds before the picture is taken (the robot settles, the people move).
        #[arg(long, default_value_t = 1.0, value_name = "SECONDS")]
        at: f64,
        /// Ask the child for this gesture at time 0 (e.g. arms-up, hide-face, pointing).
        #[arg(long, value_name = "GESTURE")]
        ask: Option<String>,
        /// The directory for the pictures (created, private to you, if it does not exist).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Run the world standalone until Ctrl-C: prints its servo port (for `bica motor` or
    /// `bica dxl`), publishes its Kinect frames, and a status line every few seconds on stderr;
    /// at the end prints how long its camera frames took (p50, p99, max).
    Run {
        #[command(flatten)]
        options: Options,
        /// Seconds between status lines (0: none).
        #[arg(long, default_value_t = 5.0, value_name = "SECONDS")]
        status_every_s: f64,
    },
}

pub fn run_world(
    config: &bica_rt_config::SystemConfig,
    command: WorldCommand,
) -> anyhow::Result<()> {
    match command {
        WorldCommand::Render {
            options,
            at,
            ask,
            out,
        } => render(options, at, ask.as_deref(), &out),
        WorldCommand::Run {
            options,
            status_every_s,
        } => run(config, options, status_every_s),
    }
}

fn render(options: Options, at: f64, ask: Option<&str>, out: &Path) -> anyhow::Result<()> {
    anyhow::ensure!(
        at.is_finite() && (0.0..=600.0).contains(&at),
        "--at must be 0-600 simulated seconds, got {at}"
    );
    let request = match ask {
        None => None,
        Some(name) => {
            let gesture = Gesture::from_name(name).ok_or_else(|| {
                let names: Vec<&str> = Gesture::ALL.iter().map(|g| g.name()).collect();
                anyhow::anyhow!("--ask {name}: not a gesture; one of {}", names.join(", "))
            })?;
            let mut r = TaskRequest::none();
            r.request = 1;
            r.game = Game::JustImitate.id();
            r.gesture = gesture.id();
            r.asker = Asker::Robot.id();
            r.timeout_ms = 10_000;
            if matches!(gesture, Gesture::Pointing | Gesture::Looking) {
                r.object = 0;
            }
            Some(r)
        }
    };
    let scene = options.scene()?;
    bica_os::fs::private_output_dir(out).with_context(|| format!("--out {}", out.display()))?;
    let mut world = World::new(scene).context("building the world")?;
    let mut frame: Box<KinectFrame> = bytemuck::zeroed_box();
    let mut truth: Box<WorldTruth> = bytemuck::zeroed_box();
    let frames = (at * 30.0).round() as u64 + 1;
    for _ in 0..frames {
        world.next_frame(request.as_ref(), &mut frame, &mut truth);
    }
    let (w, h) = (
        bica_shm_types::kinect::RGB_WIDTH,
        bica_shm_types::kinect::RGB_HEIGHT,
    );
    let colour = out.join("colour.png");
    pictures::write_rgb_png(&colour, &frame.rgb, w, h)?;
    let depth = out.join("depth.png");
    pictures::write_depth_png(&depth, &frame.depth, w, h)?;
    let mut overlay = frame.rgb.to_vec();
    for s in frame.tracked_skeletons() {
        let joints = pictures::joint_pixels(s);
        pictures::draw_skeleton(&mut overlay, w, h, &joints);
    }
    let skeleton = out.join("skeleton.png");
    pictures::write_rgb_png(&skeleton, &overlay, w, h)?;
    for p in [&colour, &depth, &skeleton] {
        outln!("{}", p.display())?;
    }
    let seen = truth.objects[..truth.object_count as usize]
        .iter()
        .filter(|o| o.visible_pixels > 0)
        .count();
    eprintln!(
        "t = {at:.2} s: {seen} of {} blocks in view, {} skeleton(s) tracked, robot {}",
        truth.object_count,
        frame.skeleton_count,
        if truth.robot_fallen == 1 {
            "fallen"
        } else {
            "upright"
        }
    );
    Ok(())
}

fn run(
    config: &bica_rt_config::SystemConfig,
    options: Options,
    status_every_s: f64,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        status_every_s.is_finite() && status_every_s >= 0.0,
        "--status-every-s must be 0 or more seconds, got {status_every_s}"
    );
    let stop = Arc::new(AtomicBool::new(false));
    for s in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(s, stop.clone()).context("installing signal handlers")?;
    }
    let daemon = config
        .daemons
        .get("world")
        .context("no [daemons.world] section in the configuration")?;
    let period = daemon.period_ns();
    let mut task = bica_world_daemon::build(config, "world-standalone", &options, period)?;
    if let Some(port) = task.port() {
        outln!("{}", port.display())?;
    }
    let started = now_ns();
    let mut next = started;
    let mut next_status = started;
    while !stop.load(Ordering::Relaxed) {
        sleep_until_ns(next);
        task.run_once()?;
        next += period;
        let now = now_ns();
        if now > next {
            next = now;
        }
        if status_every_s > 0.0 && now >= next_status {
            next_status = now + (status_every_s * 1e9) as u64;
            eprintln!("{}", task.status_line());
        }
    }
    // the camera's frame times, on stdout after the port: `bica bench world` reads them
    if let Some(times) = task.finish() {
        outln!("{}", times.summary_line())?;
    }
    Ok(())
}
