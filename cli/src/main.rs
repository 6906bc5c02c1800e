//! `bica`: run the system, inspect its configuration, measure it.

#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use clap::{Parser, Subcommand};

use bica_runtime::daemon::{init_logging, load_config};

/// `println!` that hands back the write's error instead of panicking, so that a reader that
/// went away (`bica ... | head`) ends the command quietly (see [`is_broken_pipe`]).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

mod dxl_cmd;
mod limbic_cmd;
mod motor_cmd;
mod neural_cmd;
mod perception_cmd;
mod perception_people_cmd;
mod perception_pictures;
mod perception_pointing_cmd;
mod perception_watch;
mod report_cmd;
mod report_pictures;
mod study_cmd;
mod world_cmd;

#[derive(Debug, Parser)]
#[command(
    name = "bica",
    version,
    about = "bica: a brain-inspired cognitive architecture for a social humanoid robot",
    long_about = "bica runs the robot's perception, limbic and motor daemons as supervised real-time \
processes that exchange fixed-size frames through iceoryx2 shared memory. Without hardware the \
simulated world stands in for the Kinect and the servos."
)]
struct Cli {
    /// System configuration, merged over the embedded default (see `bica config show`).
    #[arg(long, global = true, value_name = "FILE")]
    config: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Start the supervisor: every enabled daemon, watched and restarted; Ctrl-C stops all in order.
    Run {
        /// One JSON object per line on stdout (events, status, summary) instead of the human view.
        #[arg(long)]
        json: bool,
        /// Stop by itself after this many seconds.
        #[arg(long, value_name = "SECONDS")]
        duration: Option<f64>,
        /// The session plan the scenario daemon plays (TOML over the embedded one: the four
        /// games, ten trials each); checked before anything starts.
        #[arg(long, value_name = "FILE")]
        session: Option<PathBuf>,
    },
    /// Show or check the configuration.
    Config {
        #[command(subcommand)]
        command: ConfigCommand,
    },
    /// Explore the neural substrate's models: CSV on stdout, optionally a PNG plot.
    Neural {
        #[command(subcommand)]
        command: neural_cmd::NeuralCommand,
    },
    /// The simulated world: pictures of what the robot's Kinect sees, or the world standalone.
    World {
        #[command(subcommand)]
        command: world_cmd::WorldCommand,
    },
    /// Perception offline: labelled samples of the table's blocks from the simulated world, the
    /// temporal lobe's networks trained on them, and its classifiers compared.
    Perception {
        #[command(subcommand)]
        command: perception_cmd::PerceptionCommand,
    },
    /// Simulated hardware, standalone: a virtual AX-12A servo bus.
    Sim {
        #[command(subcommand)]
        command: dxl_cmd::SimCommand,
    },
    /// Talk to Dynamixel AX-12A servos on a port: scan, ping, read, write, set-id, set-baud,
    /// monitor.
    Dxl {
        #[command(subcommand)]
        command: dxl_cmd::DxlCommand,
    },
    /// Gestures and motion files offline: list the gestures or a file's pages, play one and print or
    /// draw it.
    Motor {
        #[command(subcommand)]
        command: motor_cmd::MotorCommand,
    },
    /// The limbic system: watch the running daemon, or compare its two models offline.
    Limbic {
        #[command(subcommand)]
        command: limbic_cmd::LimbicCommand,
    },
    /// The interaction history as a report (Markdown): per game and group the ability score,
    /// the mean response time and the rehabilitation rate, the ANOVA across the games and the
    /// paired t-tests between the teacher's and the robot's commands.
    Report(report_cmd::ReportArgs),
    /// The thesis's study in simulated time (16 children under the teacher's and the robot's
    /// commands, the four games, ten trials each) through bica's own components: a new
    /// interaction history, its report, and what was measured against what the children did.
    Study(study_cmd::StudyArgs),
    /// Measure the system.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
}

#[derive(Debug, Subcommand)]
enum ConfigCommand {
    /// Print the effective configuration (the embedded default with --config merged over it).
    Show,
    /// Validate FILE (merged over the embedded default); exit 1 and list every problem if invalid.
    Check {
        /// The file to check.
        file: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
enum BenchCommand {
    /// Tick-latency harness: a 1 kHz loop under the runtime vs a bare clock_nanosleep loop, while
    /// another process publishes 1.5 MB frames at 30 Hz and burns CPU; plus cross-process
    /// transport latency of a 64 B and a 1.5 MB frame.
    Ticks(bica_bench::ticks::TicksArgs),
    /// Limbic deadline harness: the limbic system's tick in a 1 kHz SCHED_FIFO loop, fed a
    /// scripted session of answers, under the same load; execution-time and wake-up histograms.
    Limbic(bica_bench::limbic::LimbicArgs),
    /// Perception beside the limbic loop: the limbic tick's execution time in alternating
    /// segments without and with perception's 30 Hz loop (the daemon's tick over rendered world
    /// frames), and perception's own tick time against its 10 ms budget.
    Perception(bica_bench::perception::PerceptionArgs),
    /// The limbic tick (1 kHz, SCHED_FIFO) in alternating segments without and with the
    /// simulated world running beside it (`bica world run`), in one run.
    World(bica_bench::world::WorldArgs),
    /// Servo-bus benchmark: sync-write cycles and full state reads of 18 virtual AX-12A servos
    /// at 1 Mbps on a pseudo-terminal, against the wire-time limit.
    Servos(bica_bench::servos::ServosArgs),
    /// The harness's load process (started by `bench ticks` and `bench limbic`).
    #[command(hide = true)]
    Load(bica_bench::load::LoadArgs),
}

fn main() -> ExitCode {
    init_logging();
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        // as `yes | head` ends: the reader stopped, nothing went wrong (ripgrep's choice of 0)
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Has the scenario daemon play the plan in `file` (checked now, so a bad plan stops `bica run`
/// before any daemon starts), in place of any `--session` its arguments name.
fn play_plan(
    config: &mut bica_rt_config::SystemConfig,
    file: &std::path::Path,
) -> anyhow::Result<()> {
    let plan = bica_scenario::plan::Plan::from_file(file)?;
    let path = std::path::absolute(file)
        .with_context(|| format!("the session plan {}", file.display()))?;
    let scenario = config
        .daemons
        .get_mut("scenario")
        .filter(|d| d.enabled)
        .context("--session: the configuration runs no scenario daemon ([daemons.scenario])")?;
    let mut args = Vec::with_capacity(scenario.args.len() + 2);
    let mut it = scenario.args.iter();
    while let Some(a) = it.next() {
        if a == "--session" {
            it.next();
        } else if !a.starts_with("--session=") {
            args.push(a.clone());
        }
    }
    args.push("--session".into());
    args.push(path.display().to_string());
    scenario.args = args;
    eprintln!(
        "session plan {}: participant {}, {} trials",
        path.display(),
        plan.participant,
        plan.trials()
    );
    Ok(())
}

/// Whether `e` comes from writing into a pipe whose reader has gone.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run {
            json,
            duration,
            session,
        } => {
            let mut config = load_config(cli.config.as_deref())?;
            if let Some(plan) = session {
                play_plan(&mut config, &plan)?;
            }
            let duration = match duration {
                // try_from: a value past Duration's range (1e300) is refused, not a panic
                Some(s) => match Duration::try_from_secs_f64(s) {
                    Ok(d) if s > 0.0 => Some(d),
                    _ => anyhow::bail!("--duration must be a positive number of seconds, got {s}"),
                },
                None => None,
            };
            let ok = bica_supervisor::run(
                config,
                bica_supervisor::Options {
                    json,
                    duration,
                    exe_dir: None,
                },
            )?;
            Ok(if ok {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(3)
            })
        }
        Command::Config {
            command: ConfigCommand::Show,
        } => {
            let config = load_config(cli.config.as_deref())?;
            let text = toml::to_string(&config).context("serialising the configuration")?;
            use std::io::Write as _;
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes())?;
            out.flush()?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Config {
            command: ConfigCommand::Check { file },
        } => match bica_rt_config::load(&file) {
            // the IPC root as `bica run` would check it (nothing is made)
            Ok(c) => match bica_runtime::ipc::check_private_root(&c.ipc.root) {
                Ok(()) => {
                    outln!("{}: ok", file.display())?;
                    Ok(ExitCode::SUCCESS)
                }
                Err(e) => {
                    eprintln!(
                        "{}: invalid configuration:\n  - ipc.root: {e}",
                        file.display()
                    );
                    Ok(ExitCode::FAILURE)
                }
            },
            Err(e) => {
                eprintln!("{e}");
                Ok(ExitCode::FAILURE)
            }
        },
        Command::Report(args) => {
            let file = report_cmd::run(&args)?;
            outln!("wrote {}", file.display())?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Study(args) => {
            // progress on stderr as each session ends; the files written on stdout
            let files = study_cmd::run(&args, &|line| eprintln!("{line}"))?;
            for f in files {
                outln!("wrote {}", f.display())?;
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Limbic { command } => {
            let config = load_config(cli.config.as_deref())?;
            limbic_cmd::run(&config, command)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Motor { command } => {
            motor_cmd::run(command)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::World { command } => {
            let config = load_config(cli.config.as_deref())?;
            world_cmd::run_world(&config, command)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Perception { command } => {
            perception_cmd::run(command, cli.config.as_deref())?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Sim { command } => {
            dxl_cmd::run_sim(command)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Dxl { command } => {
            dxl_cmd::run_dxl(command)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Neural { command } => {
            neural_cmd::run(command)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            command: BenchCommand::Ticks(args),
        } => {
            let config = load_config(cli.config.as_deref())?;
            bica_bench::ticks::run(&config, cli.config.as_deref(), &args)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            command: BenchCommand::Limbic(args),
        } => {
            // the configuration is checked here; the load process reads it
            load_config(cli.config.as_deref())?;
            bica_bench::limbic::run(cli.config.as_deref(), &args)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            command: BenchCommand::Perception(args),
        } => {
            load_config(cli.config.as_deref())?;
            bica_bench::perception::run(cli.config.as_deref(), &args)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            command: BenchCommand::World(args),
        } => {
            load_config(cli.config.as_deref())?;
            bica_bench::world::run(cli.config.as_deref(), &args)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            command: BenchCommand::Servos(args),
        } => {
            bica_bench::servos::run(&args)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            command: BenchCommand::Load(args),
        } => {
            let config = load_config(cli.config.as_deref())?;
            bica_bench::load::run(&config, &args)?;
            Ok(ExitCode::SUCCESS)
        }
    }
}
