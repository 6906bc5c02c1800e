//! The harness's load process: Kinect-sized frames and 64 B frames at 30 Hz through iceoryx2,
//! plus CPU burners, so the loops under test run on a busy 2-core machine.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use bica_hw::kinect::SimulatedKinect;
use bica_rt_config::SystemConfig;
use bica_runtime::clock::{now_ns, sleep_until_ns};
use bica_runtime::ipc::Ipc;
use bica_shm_types::KinectFrame;
use bica_shm_types::kinect::FRAME_PERIOD_NS;

use crate::probe::SmallProbe;

/// Options of the load process.
#[derive(Debug, Clone, clap::Args)]
pub struct LoadArgs {
    /// How long to publish.
    #[arg(long, default_value_t = 20.0)]
    pub seconds: f64,
    /// Share of each core the burner threads keep busy, 0-100.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u8).range(0..=100))]
    pub burn_percent: u8,
    /// Burner threads (default: one per CPU).
    #[arg(long)]
    pub burners: Option<usize>,
    /// iceoryx2 name prefix of the harness's private system.
    #[arg(long)]
    pub prefix: String,
}

/// Runs the load until `seconds` have passed.
pub fn run(config: &SystemConfig, args: &LoadArgs) -> anyhow::Result<()> {
    let mut ipc_cfg = config.ipc.clone();
    ipc_cfg.prefix = args.prefix.clone();
    let ipc = Ipc::new(&ipc_cfg, "bench-load")?;
    let large = &crate::probe_streams::large();
    let small = &crate::probe_streams::small();
    let mut large_pub = ipc.publisher::<KinectFrame>(large)?;
    let mut small_pub = ipc.publisher::<SmallProbe>(small)?;

    let stop = Arc::new(AtomicBool::new(false));
    let burners = args
        .burners
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()));
    let busy = Duration::from_micros(100 * u64::from(args.burn_percent.min(100)));
    let window = Duration::from_millis(10);
    let mut threads = Vec::new();
    for i in 0..burners {
        let stop = stop.clone();
        threads.push(
            std::thread::Builder::new()
                .name(format!("burn-{i}"))
                .spawn(move || burn(&stop, busy, window))?,
        );
    }

    let end = now_ns() + (args.seconds * 1e9) as u64;
    let mut next = now_ns() + FRAME_PERIOD_NS;
    let mut index = 0u64;
    while next < end {
        sleep_until_ns(next);
        large_pub.publish(now_ns(), |f| SimulatedKinect::render(index, f))?;
        // The small probe goes out half a period later, so the two never queue behind each other.
        sleep_until_ns(next + FRAME_PERIOD_NS / 2);
        small_pub.publish(now_ns(), |f| f.payload = [index; 4])?;
        index += 1;
        next += FRAME_PERIOD_NS;
    }
    stop.store(true, Ordering::Relaxed);
    for t in threads {
        let _ = t.join();
    }
    Ok(())
}

/// Computes for `busy` out of every `window`, sleeps for the rest.
fn burn(stop: &AtomicBool, busy: Duration, window: Duration) {
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    while !stop.load(Ordering::Relaxed) {
        let start = std::time::Instant::now();
        while start.elapsed() < busy {
            for _ in 0..1000 {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
            }
            std::hint::black_box(x);
        }
        std::thread::sleep(window.saturating_sub(start.elapsed()));
    }
}
