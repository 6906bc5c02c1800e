//! The rules a configuration must follow beyond its shape. Every rule adds a problem rather than
//! stopping at the first, so one run of `bica config check` shows everything to fix.

use crate::error::Problem;
use crate::model::{
    DaemonConfig, IpcConfig, SchedPolicy, StreamConfig, SupervisorConfig, SystemConfig,
};

/// Shortest loop period accepted: 100 us (10 kHz). A loop that wakes more often spends its
/// period on the wake-up itself; bica's fastest, the limbic loop, runs at 1 ms.
const MIN_PERIOD_US: u64 = 100;
/// Longest loop period accepted: 10 s (anything slower is not a periodic loop).
const MAX_PERIOD_US: u64 = 10_000_000;
/// Longest iceoryx2 service name we accept (iceoryx2's limit is 255 bytes).
const MAX_SERVICE_NAME: usize = 255;
/// Longest restart window: a week.
const MAX_WINDOW_MS: u64 = 7 * 24 * 3_600_000;

/// The problems found so far.
#[derive(Default)]
struct Problems(Vec<Problem>);

impl Problems {
    fn add(&mut self, key: impl Into<String>, problem: impl Into<String>, allowed: &str) {
        self.0.push(Problem {
            key: key.into(),
            problem: problem.into(),
            allowed: allowed.to_owned(),
        });
    }
}

pub(crate) fn check(c: &SystemConfig) -> Vec<Problem> {
    let mut out = Problems::default();
    check_ipc(&c.ipc, &mut out);
    check_supervisor(&c.supervisor, &mut out);
    let cpus = online_cpus();
    for (name, d) in &c.daemons {
        check_daemon(c, name, d, cpus, &mut out);
    }
    if c.start_order().len() != c.daemons.values().filter(|d| d.enabled).count() {
        out.add(
            "daemons.*.after",
            "the `after` lists form a cycle",
            "an order without cycles",
        );
    }
    for (name, st) in &c.streams {
        check_stream(name, st, &mut out);
    }
    for known in ["kinect", "health"] {
        if !c.streams.contains_key(known) {
            out.add(
                format!("streams.{known}"),
                "is missing",
                "keep the stream of the embedded default",
            );
        }
    }
    out.0
}

fn check_ipc(ipc: &IpcConfig, out: &mut Problems) {
    if ipc.root.is_empty() || !ipc.root.starts_with('/') {
        out.add(
            "ipc.root",
            format!("{:?} is not an absolute path", ipc.root),
            "an absolute directory path",
        );
    }
    let prefix_ok = !ipc.prefix.is_empty()
        && ipc.prefix.len() <= 32
        && ipc
            .prefix
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
    if !prefix_ok {
        out.add(
            "ipc.prefix",
            format!("{:?} is not a usable file-name prefix", ipc.prefix),
            "1-32 characters of A-Z a-z 0-9 _ -",
        );
    }
}

fn check_supervisor(s: &SupervisorConfig, out: &mut Problems) {
    for (key, value) in [
        ("health_timeout_ms", s.health_timeout_ms),
        ("start_timeout_ms", s.start_timeout_ms),
        ("stop_timeout_ms", s.stop_timeout_ms),
        ("status_interval_ms", s.status_interval_ms),
        ("restart.backoff_initial_ms", s.restart.backoff_initial_ms),
        ("restart.backoff_max_ms", s.restart.backoff_max_ms),
    ] {
        if value == 0 || value > 600_000 {
            out.add(
                format!("supervisor.{key}"),
                format!("{value} is out of range"),
                "1..=600000",
            );
        }
    }
    if s.restart.backoff_max_ms < s.restart.backoff_initial_ms {
        out.add(
            "supervisor.restart.backoff_max_ms",
            format!(
                "{} is below backoff_initial_ms ({})",
                s.restart.backoff_max_ms, s.restart.backoff_initial_ms
            ),
            ">= supervisor.restart.backoff_initial_ms",
        );
    }
    if s.restart.window_ms == 0 || s.restart.window_ms > MAX_WINDOW_MS {
        out.add(
            "supervisor.restart.window_ms",
            format!("{} is out of range", s.restart.window_ms),
            "1..=604800000 (up to a week)",
        );
    }
}

fn check_daemon(c: &SystemConfig, name: &str, d: &DaemonConfig, cpus: usize, out: &mut Problems) {
    let key = |field: &str| format!("daemons.{name}.{field}");
    let name_ok = !name.is_empty()
        && name.len() <= 24
        && name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-');
    if !name_ok {
        out.add(
            format!("daemons.{name}"),
            format!("{name:?} is not a usable daemon name"),
            "1-24 characters of a-z 0-9 -",
        );
    }
    check_timing(c, name, d, out);
    if d.sched == SchedPolicy::Fifo && !(1..=99).contains(&d.priority) {
        out.add(
            key("priority"),
            format!("{} is not a SCHED_FIFO priority", d.priority),
            "1..=99 with sched = \"fifo\"",
        );
    }
    // The simulated world's physics (rapier3d) allocates when it meets a new contact, and no
    // SCHED_FIFO loop of bica may allocate (docs/world.md).
    let program = d.binary.clone().unwrap_or_else(|| format!("bica-{name}"));
    let runs_world = std::path::Path::new(&program)
        .file_name()
        .is_some_and(|f| f == "bica-world");
    if runs_world && d.sched == SchedPolicy::Fifo {
        out.add(
            key("sched"),
            "the simulated world's physics allocates, which no SCHED_FIFO loop may".to_string(),
            "\"other\" for bica-world",
        );
    }
    if let Some(us) = d.wake_latency_us.filter(|&us| us > 2_000_000_000) {
        out.add(
            key("wake_latency_us"),
            format!("{us} us is beyond what the kernel takes"),
            "0..=2000000000",
        );
    }
    for &cpu in &d.cpus {
        if cpu >= cpus {
            out.add(
                key("cpus"),
                format!("CPU {cpu} does not exist on this machine (it has {cpus})"),
                &format!("0..={}", cpus.saturating_sub(1)),
            );
        }
    }
    for dep in &d.after {
        if !c.daemons.contains_key(dep) {
            out.add(
                key("after"),
                format!("names {dep:?}, which is not a configured daemon"),
                "names of [daemons.*]",
            );
        } else if dep == name {
            out.add(
                key("after"),
                "names the daemon itself",
                "names of other daemons",
            );
        }
    }
    if d.binary.as_deref() == Some("") {
        out.add(key("binary"), "is empty", "a program name or path");
    }
}

/// A daemon's period, deadline and health period.
fn check_timing(c: &SystemConfig, name: &str, d: &DaemonConfig, out: &mut Problems) {
    let key = |field: &str| format!("daemons.{name}.{field}");
    if !(MIN_PERIOD_US..=MAX_PERIOD_US).contains(&d.period_us) {
        out.add(
            key("period_us"),
            format!("{} is out of range", d.period_us),
            "100..=10000000 (100 us to 10 s)",
        );
    }
    if let Some(deadline) = d.deadline_us
        && (deadline == 0 || deadline > d.period_us)
    {
        out.add(
            key("deadline_us"),
            format!("{deadline} is not within the period ({} us)", d.period_us),
            "1..=period_us",
        );
    }
    if d.health_period_ms == 0 || d.health_period_ms > 10_000 {
        out.add(
            key("health_period_ms"),
            format!("{} is out of range", d.health_period_ms),
            "1..=10000",
        );
    }
    let timeout = c.supervisor.health_timeout_ms;
    if d.health_period_ms >= timeout {
        out.add(
            key("health_period_ms"),
            format!(
                "{} is not below supervisor.health_timeout_ms ({timeout}): the daemon would look hung",
                d.health_period_ms
            ),
            "< supervisor.health_timeout_ms",
        );
    }
}

fn check_stream(name: &str, st: &StreamConfig, out: &mut Problems) {
    let key = |field: &str| format!("streams.{name}.{field}");
    if st.service.is_empty() {
        out.add(
            key("service"),
            "is missing: bica has no default service name for this stream",
            "1-255 ASCII characters",
        );
    } else if st.service.len() > MAX_SERVICE_NAME || !st.service.is_ascii() {
        out.add(
            key("service"),
            format!("{:?} is not a usable service name", st.service),
            "1-255 ASCII characters",
        );
    }
    if st.subscriber_buffer == 0 || st.subscriber_buffer > 1024 {
        out.add(
            key("subscriber_buffer"),
            format!("{} is out of range", st.subscriber_buffer),
            "1..=1024",
        );
    }
    if st.history > st.subscriber_buffer {
        out.add(
            key("history"),
            format!(
                "{} is larger than subscriber_buffer ({})",
                st.history, st.subscriber_buffer
            ),
            "0..=subscriber_buffer",
        );
    }
    for (field, value) in [
        ("max_publishers", st.max_publishers),
        ("max_subscribers", st.max_subscribers),
    ] {
        if value == 0 || value > 64 {
            out.add(key(field), format!("{value} is out of range"), "1..=64");
        }
    }
    if st.expected_period_us > 0 && st.silent_after_periods == 0 {
        out.add(
            key("silent_after_periods"),
            "is 0 for a watched stream",
            ">= 1",
        );
    }
}

/// CPUs the kernel has online.
fn online_cpus() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .max(bica_os::sched::online_cpus())
}

#[cfg(test)]
mod tests {
    use crate::load::load_str;

    fn keys(toml: &str) -> Vec<String> {
        load_str("t.toml", toml)
            .unwrap_err()
            .problems()
            .iter()
            .map(|p| p.key.clone())
            .collect()
    }

    #[test]
    fn zero_period_is_refused() {
        assert_eq!(
            keys("[daemons.kinect]\nperiod_us = 0\n"),
            ["daemons.kinect.period_us"]
        );
    }

    #[test]
    fn absurd_periods_are_refused_with_the_key_path() {
        for period in [1, 99, 10_000_001, i64::MAX as u64] {
            assert_eq!(
                keys(&format!("[daemons.limbic]\nperiod_us = {period}\n")),
                ["daemons.limbic.period_us"],
                "period_us = {period}"
            );
        }
        let fastest = load_str("t.toml", "[daemons.limbic]\nperiod_us = 100\n").unwrap();
        assert_eq!(fastest.daemons["limbic"].period_us, 100);
    }

    #[test]
    fn a_restart_window_of_zero_is_refused() {
        assert_eq!(
            keys("[supervisor.restart]\nwindow_ms = 0\n"),
            ["supervisor.restart.window_ms"]
        );
    }

    #[test]
    fn deadline_beyond_period_is_refused() {
        assert_eq!(
            keys("[daemons.kinect]\ndeadline_us = 40000\n"),
            ["daemons.kinect.deadline_us"]
        );
    }

    #[test]
    fn fifo_without_priority_is_refused() {
        assert_eq!(
            keys("[daemons.kinect]\npriority = 0\n"),
            ["daemons.kinect.priority"]
        );
    }

    #[test]
    fn the_world_under_sched_fifo_is_refused() {
        assert_eq!(
            keys("[daemons.world]\nsched = \"fifo\"\npriority = 30\n"),
            ["daemons.world.sched"]
        );
        // by its program too, under another name
        assert_eq!(
            keys(
                "[daemons.sim]\nbinary = \"/opt/bica/bica-world\"\nperiod_us = 2500\nsched = \"fifo\"\npriority = 30\n"
            ),
            ["daemons.sim.sched"]
        );
        let other = load_str("t.toml", "[daemons.world]\nsched = \"other\"\n").unwrap();
        assert_eq!(other.daemons["world"].sched, crate::SchedPolicy::Other);
    }

    #[test]
    fn a_wake_latency_beyond_the_kernels_range_is_refused() {
        assert_eq!(
            keys("[daemons.limbic]\nwake_latency_us = 3000000000\n"),
            ["daemons.limbic.wake_latency_us"]
        );
        let fine = load_str("t.toml", "[daemons.limbic]\nwake_latency_us = 50\n").unwrap();
        assert_eq!(fine.daemons["limbic"].wake_latency_us, Some(50));
    }

    #[test]
    fn a_missing_cpu_is_refused() {
        assert_eq!(
            keys("[daemons.kinect]\ncpus = [4096]\n"),
            ["daemons.kinect.cpus"]
        );
    }

    #[test]
    fn unknown_and_cyclic_dependencies_are_refused() {
        let k = keys(
            "[daemons.a]\nperiod_us = 1000\nafter = [\"b\"]\n[daemons.b]\nperiod_us = 1000\nafter = [\"a\", \"zz\"]\n",
        );
        assert!(k.contains(&"daemons.b.after".to_owned()), "{k:?}");
        assert!(k.contains(&"daemons.*.after".to_owned()), "{k:?}");
    }

    #[test]
    fn all_problems_are_reported_at_once() {
        let k = keys("[daemons.kinect]\nperiod_us = 0\n[streams.kinect]\nsubscriber_buffer = 0\n");
        assert_eq!(k.len(), 2, "{k:?}");
    }

    #[test]
    fn start_order_follows_after() {
        let c = load_str("t.toml", "[daemons.b]\nperiod_us = 1000\nafter = [\"world\"]\n[daemons.a]\nperiod_us = 1000\nafter = [\"b\"]\n").unwrap();
        // the embedded defaults' daemons come along; only the dependencies fix an order
        let order = c.start_order();
        let at = |name: &str| order.iter().position(|d| d == name).expect("listed");
        assert!(at("world") < at("b") && at("b") < at("a"), "{order:?}");
        assert!(
            at("limbic") < at("motor") && at("world") < at("motor"),
            "{order:?}"
        );
        assert!(at("world") < at("perception"), "{order:?}");
        // the scenario after everything it plays with
        for d in ["perception", "limbic", "motor"] {
            assert!(at(d) < at("scenario"), "{order:?}");
        }
        // the world, perception, limbic, motor and scenario from the defaults (the Kinect's
        // test pattern is off), and the two here
        assert!(!order.iter().any(|d| d == "kinect"), "{order:?}");
        assert_eq!(order.len(), 7, "{order:?}");
    }
}
