//! Every iceoryx2 service name in one place. Daemons, the supervisor, the benchmarks and the
//! tests refer to these constants, never to string literals of their own.
//!
//! The publish-subscribe service and the event service of a stream share its name (iceoryx2 keeps
//! messaging patterns apart): the event service carries a "new frame" notification after each
//! send, which is what subscribers and deadline monitors wait on.

/// 30 Hz RGB-D + skeleton + audio frames from the Kinect (or the simulated world).
pub const KINECT: &str = "bica/kinect/frame";
/// Commands to the Kinect (its tilt motor).
pub const KINECT_COMMAND: &str = "bica/kinect/command";
/// Percepts from the perception daemon (thalamus, sensory cortex, attention).
pub const PERCEPT: &str = "bica/perception/percept";
/// The limbic state (amygdala, hippocampus, basal ganglia) from the 1 ms loop.
pub const LIMBIC_STATE: &str = "bica/limbic/state";
/// Actions selected by the basal ganglia.
pub const ACTION_SELECTION: &str = "bica/limbic/action";
/// Requests to the motor daemon to point at a place.
pub const POINT_REQUEST: &str = "bica/motor/point";
/// Requests to the motor daemon to play a gesture (the games' demonstrations).
pub const GESTURE_REQUEST: &str = "bica/motor/gesture";
/// Positions, speeds, loads and errors read back from the 18 servos.
pub const SERVO_STATES: &str = "bica/motor/servo-states";
/// Requests to a person from the scenario manager (or the teacher): what to do next.
pub const TASK_REQUEST: &str = "bica/scenario/task";
/// The scenario manager's state: the session's game, trial, phase and score.
pub const SCENARIO_STATE: &str = "bica/scenario/state";
/// What the robot says (the scenario manager's prompts and feedback).
pub const SPEECH: &str = "bica/scenario/speech";
/// The simulated world's truth behind each Kinect frame: for tests and scoring only.
pub const WORLD_TRUTH: &str = "bica/world/truth";
/// The simulated world's status: its servo port, the robot's falls.
pub const WORLD_STATUS: &str = "bica/world/status";
/// Health frames of every daemon (one publisher per daemon).
pub const HEALTH: &str = "bica/health";

/// Every stream by its short name in the configuration (`[streams.<short>]`), with its default
/// service name. The configuration takes its `service` defaults from here.
pub const STREAMS: &[(&str, &str)] = &[
    ("kinect", KINECT),
    ("kinect_command", KINECT_COMMAND),
    ("percept", PERCEPT),
    ("limbic_state", LIMBIC_STATE),
    ("action_selection", ACTION_SELECTION),
    ("servo_states", SERVO_STATES),
    ("point_request", POINT_REQUEST),
    ("gesture_request", GESTURE_REQUEST),
    ("task_request", TASK_REQUEST),
    ("scenario_state", SCENARIO_STATE),
    ("speech", SPEECH),
    ("world_truth", WORLD_TRUTH),
    ("world_status", WORLD_STATUS),
    ("health", HEALTH),
];

/// The default service name of the stream with this short name.
pub fn default_service(short: &str) -> Option<&'static str> {
    STREAMS
        .iter()
        .find(|(s, _)| *s == short)
        .map(|(_, name)| *name)
}
