//! `bica limbic watch`: the running limbic daemon's state, read from its shared-memory stream,
//! a line per interval, optionally with the amygdala's field drawn in the terminal.

use std::time::{Duration, Instant};

use bica_limbic::emotion::Emotion;
use bica_limbic::equations::Gesture;
use bica_rt_config::SystemConfig;
use bica_runtime::Ipc;
use bica_shm_types::{LimbicState, PLANE_SNAPSHOT};

/// What `bica limbic` does.
#[derive(Debug, clap::Subcommand)]
pub enum LimbicCommand {
    /// Print the limbic daemon's state once per interval: emotion (A, V, label, rew_am),
    /// memory (p, epi_resp, J), the basal ganglia's last choice, the tissue's rates.
    Watch {
        /// Stop after this many lines (0: until Ctrl-C).
        #[arg(long, default_value_t = 0)]
        count: u64,
        /// Milliseconds between lines.
        #[arg(long, default_value_t = 1000)]
        interval_ms: u64,
        /// Also draw the amygdala's field (arousal up, valence right) in shades.
        #[arg(long)]
        map: bool,
        /// Give up when no state has come for this many seconds.
        #[arg(long, default_value_t = 10.0)]
        timeout_s: f64,
    },
}

/// One line of the state.
fn line(s: &LimbicState) -> String {
    let emotion = Emotion::from_number(s.emotion).map_or("?", Emotion::name);
    let gesture = Gesture::ALL
        .get(s.gesture as usize)
        .filter(|_| s.action_set != 0)
        .map_or("-", |g| g.name());
    format!(
        "tick {:>8}  events {:>4}  A {:+.2} V {:+.2} {:<9} rew_am {:.2}  p {:.2} epi {:.2} J {:.2}  \
         s{} a{} {:<16} rew_bg {:.2}  rates {:.0}/{:.0}/{:.0} Hz  percept {}",
        s.tick,
        s.events,
        s.arousal,
        s.valence,
        emotion,
        s.reward_amygdala,
        s.performance,
        s.episodic_response,
        s.cost,
        s.bg_state,
        s.action_set,
        gesture,
        s.reward_bg,
        s.rates_hz[0],
        s.rates_hz[1],
        s.rates_hz[2],
        if s.percept_age_ms < 0.0 {
            "none yet".to_owned()
        } else {
            format!("{:.0} ms ago", s.percept_age_ms)
        },
    )
}

/// The amygdala's snapshot as rows of shades, high arousal on top.
fn map(s: &LimbicState) -> String {
    const SHADES: &[u8] = b" .:-=+*#%@";
    let mut out = String::new();
    for r in (0..PLANE_SNAPSHOT).rev() {
        out.push_str("  |");
        for c in 0..PLANE_SNAPSHOT {
            let u = s.amygdala_field[r * PLANE_SNAPSHOT + c];
            // activation from -5 (rest) to +5 and above
            let k = (((u + 5.0) / 10.0).clamp(0.0, 1.0) * (SHADES.len() - 1) as f32) as usize;
            out.push(SHADES[k] as char);
            out.push(SHADES[k] as char);
        }
        out.push_str("|\n");
    }
    out
}

pub fn run(config: &SystemConfig, command: LimbicCommand) -> anyhow::Result<()> {
    let LimbicCommand::Watch {
        count,
        interval_ms,
        map: draw,
        timeout_s,
    } = command;
    anyhow::ensure!(
        timeout_s.is_finite() && timeout_s > 0.0,
        "--timeout-s must be a positive number of seconds, got {timeout_s}"
    );
    anyhow::ensure!(interval_ms > 0, "--interval-ms must be at least 1");
    let ipc = Ipc::new(&config.ipc, &format!("bica-watch-{}", std::process::id()))?;
    let mut states = ipc.subscriber::<LimbicState>(config.stream("limbic_state")?)?;
    let (mut printed, mut last_seen) = (0u64, Instant::now());
    loop {
        std::thread::sleep(Duration::from_millis(interval_ms));
        match states.latest()? {
            Some(sample) => {
                let s = sample.payload();
                last_seen = Instant::now();
                println!("{}", line(s));
                if draw {
                    print!("{}", map(s));
                }
                printed += 1;
                if count > 0 && printed >= count {
                    return Ok(());
                }
            }
            None if last_seen.elapsed().as_secs_f64() > timeout_s => {
                anyhow::bail!(
                    "no limbic state for {timeout_s} s on {}: is bica-limbic running (bica run)?",
                    config.stream("limbic_state")?.service
                );
            }
            None => {}
        }
    }
}
