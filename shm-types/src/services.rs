//! Every iceoryx2 service name in one place. Daemons, the supervisor, the benchmarks and the
//! tests refer to these constants, never to string literals of their own.
//!
//! The publish-subscribe service and the event service of a stream share its name (iceoryx2 keeps
//! messaging patterns apart): the event service carries a "new frame" notification after each
//! send, which is what subscribers and deadline monitors wait on.

/// 30 Hz RGB-D + skeleton + audio frames from the Kinect (or the simulated world).
pub const KINECT: &str = "bica/kinect/frame";
/// Percepts from the perception daemon (thalamus, sensory cortex, attention).
pub const PERCEPT: &str = "bica/perception/percept";
/// The limbic state (amygdala, hippocampus, basal ganglia) from the 1 ms loop.
pub const LIMBIC_STATE: &str = "bica/limbic/state";
/// Actions selected by the basal ganglia.
pub const ACTION_SELECTION: &str = "bica/limbic/action";
/// Goal positions and speeds for the 18 servos.
pub const SERVO_COMMANDS: &str = "bica/motor/servo-commands";
/// Positions, speeds, loads and errors read back from the 18 servos.
pub const SERVO_STATES: &str = "bica/motor/servo-states";
/// Health frames of every daemon (one publisher per daemon).
pub const HEALTH: &str = "bica/health";
/// The latency harness's small (64 B) transport probe.
pub const BENCH_SMALL: &str = "bica/bench/small";
/// The latency harness's Kinect-sized transport probe.
pub const BENCH_LARGE: &str = "bica/bench/large";

/// All the stream names the configuration knows, for validation and `bica config show`.
pub const ALL: &[&str] = &[
    KINECT,
    PERCEPT,
    LIMBIC_STATE,
    ACTION_SELECTION,
    SERVO_COMMANDS,
    SERVO_STATES,
    HEALTH,
    BENCH_SMALL,
    BENCH_LARGE,
];
