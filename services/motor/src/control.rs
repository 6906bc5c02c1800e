//! The motor daemon's control logic, one call per tick, without I/O: what the bus has seen and
//! what the limbic daemon chose go in; the command for the bus and the guard come out.
//!
//! The start rule: no servo is commanded (no goal, no torque) before its own present position
//! has been read. A servo's goal starts at its own reading, so nothing moves at start, however
//! many servos the first cycles reach and in whatever pose the robot stands or sits; a servo
//! that answers late is held from its reading then. A gesture starts from each servo's
//! reading, never from an assumed middle: one chosen before its servos are read (a restart
//! replays the last choice) waits for them, up to [`START_WAIT_NS`], and then plays on the
//! servos read, the others held where they turn out to be.
//!
//! The pointing gesture (thesis 3.3.2.2): a [`PointRequest`](bica_shm_types::PointRequest)'s
//! target goes through the pointing regression ([`bica_hw::pointing`]) to the posture of the
//! arm on the target's side; the arm's three servos move there on a minimum-jerk profile from
//! the goals they hold (each started at its servo's reading), hold it, and return to those
//! goals. It obeys the same rules as the gestures: it starts only from servos read, its goals
//! keep to the joint limits, the watchdog and the alarms stop it. A target the regression did
//! not learn is refused (counted, nothing moves).
//!
//! ## Who moves the robot: the arbitration
//! Three kinds of request reach the daemon, each naming who asked ([`Requester`]):
//! - **feedback**: the limbic system's choice (an `ActionSelection`, after an answer);
//! - **demonstrations**: a game's gesture shown to the child (a `GestureRequest`);
//! - **pointing**: a `PointRequest`.
//!
//! The rule:
//! 1. **A demonstration is never cut short.** Only the safety rules (the watchdog, the alarms)
//!    stop one. Whatever is asked while it plays waits, and plays after it.
//! 2. **A demonstration asked while feedback or pointing plays waits for it to end**, so the
//!    child sees the reaction to their answer whole before the next trial's demonstration.
//! 3. **Feedback and pointing replace each other**: a newer one asked while the other plays
//!    cuts it (the robot's newest reaction wins), unless a demonstration is waiting, which goes
//!    first.
//! 4. Each kind waits in one place: a newer request of a kind replaces an older one of that
//!    kind that has not started. The robot, once free, starts the request asked first. A
//!    request that waited [`MAX_WAIT_NS`] is dropped: a reaction that late answers nothing.
//!
//! Every request dropped, replaced before it started, or refused is counted. The
//! `ServoStates` frame says which `GestureRequest` started last and which one is over, so the
//! scenario manager knows when its demonstration has been shown.

use bica_hw::units;
use std::path::Path;
use std::sync::Arc;

use bica_hw::bioloid::Bioloid;
use bica_hw::dynamixel::protocol::ErrorBits;
use bica_hw::pointing::{PointingModels, Posture};
use bica_shm_types::servo::SERVO_COUNT;
use bica_shm_types::task::{self, Requester};

use crate::gestures::{self, Gesture};
use crate::motion::{PlayError, Player, min_jerk};
use crate::mtn::{MotionFile, MtnError, SLOTS};
use crate::safety::{Guard, Watchdog, WatchdogError, respond};
use crate::servo_bus::{Command, Seen};

/// The moving speed of a servo holding its goal (about 11 rpm): a servo pushed away comes back
/// without a snap.
pub const HOLD_SPEED: u16 = 100;

/// How long a chosen gesture waits for the servos it moves to be read before it plays on
/// those that have been.
pub const START_WAIT_NS: u64 = 1_000_000_000;

/// How long a request waits for the robot to be free before it is dropped.
pub const MAX_WAIT_NS: u64 = 10_000_000_000;

/// How long the arm holds a pointing posture when the request leaves it to the daemon.
pub const POINT_HOLD_MS: u32 = 2000;
/// The pointing arm's fastest joint speed (rad/s, about 14 rpm): a move lasts as long as its
/// largest step takes at this speed ...
pub const POINT_SPEED_RAD_S: f64 = 1.5;
/// ... and at least this long (s).
pub const POINT_MOVE_MIN_S: f64 = 0.6;
/// [`Outputs::playing`] while the robot points.
pub const POINTING: u8 = Gesture::ALL.len() as u8 + 1;

/// Why the control cannot be set up.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// The user's motion file.
    #[error(transparent)]
    Motions(#[from] MtnError),
    /// A motion file with no page named like a gesture.
    #[error("{path}: no page is named like a gesture ({names})")]
    NoGesturePage {
        /// The file.
        path: String,
        /// The gestures' names.
        names: String,
    },
    /// A gesture's page cannot play.
    #[error("motion page {page}: {source}")]
    Page {
        /// Its number.
        page: usize,
        /// Why.
        source: PlayError,
    },
    /// Watchdog times out of range.
    #[error(transparent)]
    Watchdog(#[from] WatchdogError),
    /// A period of zero.
    #[error("the motor period must be above 0")]
    Period,
}

/// The gesture library with the user's pages in place of the built-in ones of the same name.
pub fn library(motions: Option<&Path>) -> Result<(MotionFile, usize), ControlError> {
    let mut lib = gestures::library();
    let mut replaced = 0;
    if let Some(path) = motions {
        let mine = MotionFile::read(path)?;
        for page in &mine.pages {
            if let Some(g) = Gesture::by_name(&gesture_name(&page.name)) {
                let number = g as usize + 1;
                let mut p = page.clone();
                (p.number, p.next, p.exit) = (number, 0, 0);
                lib.pages[number - 1] = p;
                replaced += 1;
            }
        }
        if replaced == 0 {
            return Err(ControlError::NoGesturePage {
                path: path.display().to_string(),
                names: Gesture::ALL.map(|g| g.name()).join(", "),
            });
        }
    }
    Ok((lib, replaced))
}

/// A page's name as a gesture's: RoboPlus writes "Sit down", the library says "sit_down".
fn gesture_name(page: &str) -> String {
    page.trim()
        .to_lowercase()
        .split(|c: char| c.is_whitespace() || c == '-' || c == '_')
        .filter(|w| !w.is_empty())
        .collect::<Vec<_>>()
        .join("_")
}

/// The settings of the control.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Settings {
    /// The loop's period.
    pub period_ns: u64,
    /// Hold after this long without a fresh command.
    pub hold_after_ms: u64,
    /// Torque off after this long without one (0: never).
    pub limp_after_ms: u64,
    /// Torque limit of an overheating servo.
    pub cool_torque: u16,
}

/// What one tick takes in.
#[derive(Debug, Clone, Copy, Default)]
pub struct Inputs {
    /// The time now (monotonic ns).
    pub now_ns: u64,
    /// The bus's newest state, if a new one came.
    pub seen: Option<Seen>,
    /// The limbic daemon's heartbeat (its state stream) is fresh.
    pub heartbeat: bool,
    /// The newest action selection: its tick and gesture number.
    pub action: Option<(u64, u32)>,
    /// The newest pointing request.
    pub point: Option<PointInput>,
    /// The newest gesture (demonstration) request.
    pub gesture: Option<GestureInput>,
}

/// A pointing request as the control takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointInput {
    /// Its number (0: none yet).
    pub number: u64,
    /// The target (torso frame, m).
    pub target_m: [f32; 3],
    /// How long to hold (ms, 0 for [`POINT_HOLD_MS`]).
    pub hold_ms: u32,
    /// Who asks, a [`Requester`] id.
    pub requester: u32,
}

/// A gesture request as the control takes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GestureInput {
    /// Its number (0: none yet).
    pub number: u32,
    /// The gesture, a person's gesture ([`task::Gesture`]) id.
    pub gesture: u32,
    /// Who asks, a [`Requester`] id.
    pub requester: u32,
}

/// The three kinds of request, in [`Control`]'s waiting places' order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The limbic system's choice.
    Feedback = 0,
    /// A `GestureRequest`.
    Demonstration = 1,
    /// A `PointRequest`.
    Pointing = 2,
}

/// What one tick gives out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    /// For the bus: `None` until some servo has been read.
    pub command: Option<Command>,
    /// What the watchdog allows.
    pub guard: Guard,
    /// The gesture playing (its number + 1), [`POINTING`] while pointing, 0 for none.
    pub playing: u8,
    /// Who asked for what plays (or waits for its servos to be read), if anything does.
    pub playing_for: Option<Requester>,
    /// The last `GestureRequest` started (0: none yet) ...
    pub gesture_started: u32,
    /// ... and the last one over (played, stopped, refused or dropped).
    pub gesture_ended: u32,
    /// A request refused this tick, and why (for the daemon's fault count).
    pub refused: Option<&'static str>,
}

/// Counts of the arbitration's refusals and drops, since start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Arbitration {
    /// Requests replaced by a newer one of their kind before they started.
    pub superseded: u64,
    /// Requests dropped after waiting [`MAX_WAIT_NS`], or by the safety rules while waiting.
    pub dropped: u64,
    /// Gesture requests for a gesture the robot cannot show, or from an unknown requester.
    pub refused: u64,
}

/// What a waiting request will move.
#[derive(Debug, Clone, Copy)]
enum Move {
    Gesture(Gesture),
    Point { posture: Posture, hold_s: f64 },
}

/// A request waiting for the robot.
#[derive(Debug, Clone, Copy)]
struct Waiting {
    what: Move,
    requester: Requester,
    /// Its number (a `GestureRequest`'s, for the states frame).
    number: u32,
    since_ns: u64,
}

/// What the robot is doing, and for whom.
#[derive(Debug, Clone, Copy)]
struct Active {
    kind: Kind,
    requester: Requester,
    number: u32,
    started_ns: u64,
}

/// A pointing gesture: out to the posture, hold, back.
#[derive(Debug, Clone, Copy)]
struct Point {
    posture: Posture,
    /// Where its servos started.
    from: [u16; 3],
    /// Time into it (s).
    t_s: f64,
    move_s: f64,
    hold_s: f64,
}

/// A pointing posture waiting for its servos to be read.
#[derive(Debug, Clone, Copy)]
struct PendingPoint {
    posture: Posture,
    hold_s: f64,
    since_ns: u64,
}

/// A gesture chosen before its servos were all read.
#[derive(Debug, Clone, Copy)]
struct Pending {
    gesture: Gesture,
    since_ns: u64,
}

/// The control's state.
pub struct Control {
    robot: Bioloid,
    library: Arc<MotionFile>,
    player: Option<Player>,
    playing: Option<Gesture>,
    /// The servos the playing gesture drives (those read when it started).
    in_gesture: [bool; SERVO_COUNT],
    /// Where each was when it started.
    gesture_from: [u16; SERVO_COUNT],
    pending: Option<Pending>,
    watchdog: Watchdog,
    started_ns: u64,
    dt_s: f64,
    cool_torque: u16,
    /// Servos whose position has been read: the only ones commanded.
    known: [bool; SERVO_COUNT],
    goal: [u16; SERVO_COUNT],
    last_goal: [u16; SERVO_COUNT],
    torque_limit: [u16; SERVO_COUNT],
    seen: Seen,
    clamped: u64,
    last_action: Option<u64>,
    pointing: PointingModels,
    point: Option<Point>,
    pending_point: Option<PendingPoint>,
    last_point: Option<u64>,
    points_refused: u64,
    last_gesture: Option<u32>,
    /// One waiting place per [`Kind`].
    waiting: [Option<Waiting>; 3],
    active: Option<Active>,
    gesture_started: u32,
    gesture_ended: u32,
    arbitration: Arbitration,
}

impl Control {
    /// A control for `robot` playing gestures from `library`, started at `now_ns`. Every
    /// gesture's page is checked here, not on the loop.
    pub fn new(
        robot: Bioloid,
        library: Arc<MotionFile>,
        settings: Settings,
        now_ns: u64,
    ) -> Result<Self, ControlError> {
        if settings.period_ns == 0 {
            return Err(ControlError::Period);
        }
        for g in Gesture::ALL {
            let page = g as usize + 1;
            Player::new(&library, page, [512.0; SLOTS])
                .map_err(|source| ControlError::Page { page, source })?;
        }
        Ok(Self {
            robot,
            library,
            player: None,
            playing: None,
            in_gesture: [false; SERVO_COUNT],
            gesture_from: [0; SERVO_COUNT],
            pending: None,
            watchdog: Watchdog::new(settings.hold_after_ms, settings.limp_after_ms)?,
            started_ns: now_ns,
            dt_s: settings.period_ns as f64 * 1e-9,
            cool_torque: settings.cool_torque.min(1023),
            known: [false; SERVO_COUNT],
            goal: [0; SERVO_COUNT],
            last_goal: [0; SERVO_COUNT],
            torque_limit: [1023; SERVO_COUNT],
            seen: Seen::default(),
            clamped: 0,
            last_action: None,
            pointing: PointingModels::embedded(),
            point: None,
            pending_point: None,
            last_point: None,
            points_refused: 0,
            last_gesture: None,
            waiting: [None; 3],
            active: None,
            gesture_started: 0,
            gesture_ended: 0,
            arbitration: Arbitration::default(),
        })
    }

    /// The arbitration's counts so far.
    pub fn arbitration(&self) -> Arbitration {
        self.arbitration
    }

    /// Points with `models` (checked against the robot's arm when they were loaded) instead of
    /// the embedded ones.
    pub fn with_pointing(mut self, models: PointingModels) -> Self {
        self.pointing = models;
        self
    }

    /// Pointing requests refused so far (a target outside the region learnt, or its arm's
    /// servos never read).
    pub fn points_refused(&self) -> u64 {
        self.points_refused
    }

    /// What the bus last saw.
    pub fn seen(&self) -> &Seen {
        &self.seen
    }

    /// The servos read so far.
    pub fn known(&self) -> &[bool; SERVO_COUNT] {
        &self.known
    }

    /// Goals clamped to the joint limits so far.
    pub fn clamped(&self) -> u64 {
        self.clamped
    }

    /// Another robot is on the bus (the simulated world restarted): every reading is forgotten
    /// and the motion stopped, so the start rule applies again: no servo is commanded until it
    /// has been read anew, and each is then held at its new reading. Its torque limits start
    /// afresh; the last choice is not replayed.
    pub fn restart(&mut self) {
        self.player = None;
        self.playing = None;
        self.pending = None;
        self.point = None;
        self.pending_point = None;
        self.drop_waiting();
        self.end_active();
        self.in_gesture = [false; SERVO_COUNT];
        self.known = [false; SERVO_COUNT];
        self.torque_limit = [1023; SERVO_COUNT];
        self.seen = Seen::default();
    }

    /// Takes in what the bus saw: a servo read for the first time is held at its reading.
    fn take_seen(&mut self, s: Seen) {
        self.seen = s;
        for i in 0..SERVO_COUNT {
            if !self.known[i] && s.responded[i] == 1 {
                self.known[i] = true;
                self.goal[i] = s.position[i];
                self.last_goal[i] = s.position[i];
            }
        }
    }

    /// Starts the pending gesture when the servos it moves are read, or when it has waited
    /// long enough (then on those read).
    fn start_pending(&mut self, now_ns: u64) {
        let Some(p) = self.pending else {
            return;
        };
        let enabled = &self.library.enabled;
        let all_read = (0..SERVO_COUNT).all(|i| !enabled[i + 1] || self.known[i]);
        if !all_read && now_ns.saturating_sub(p.since_ns) < START_WAIT_NS {
            return;
        }
        self.pending = None;
        // from each servo's own reading
        let mut from = [0.0; SLOTS];
        for i in 0..SERVO_COUNT {
            from[i + 1] = f64::from(self.seen.position[i]);
        }
        let page = p.gesture as usize + 1;
        // every page was checked at start
        self.player = Player::new(&self.library, page, from).ok();
        self.playing = Some(p.gesture);
        self.in_gesture = self.known;
        self.gesture_from = self.seen.position;
    }

    /// Starts the pending pointing once its arm's servos are read, from their held goals; drops
    /// it if they are not read in [`START_WAIT_NS`].
    fn start_pending_point(&mut self, now_ns: u64) {
        let Some(p) = self.pending_point else {
            return;
        };
        let idx = p.posture.ids.map(|id| usize::from(id) - 1);
        if !idx.iter().all(|&i| self.known[i]) {
            if now_ns.saturating_sub(p.since_ns) >= START_WAIT_NS {
                self.pending_point = None;
                self.points_refused += 1;
            }
            return;
        }
        self.pending_point = None;
        // from the goals the arm holds (each started at its servo's reading), not from the
        // readings now: an arm held out sags a few steps under its weight, and coming back to
        // the sagged reading would leave it lower after every pointing
        let from = idx.map(|i| self.goal[i]);
        let step = from
            .iter()
            .zip(&p.posture.goals)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap_or(0);
        let move_s =
            (f64::from(step) * units::RAD_PER_UNIT / POINT_SPEED_RAD_S).max(POINT_MOVE_MIN_S);
        for (k, &i) in idx.iter().enumerate() {
            self.gesture_from[i] = from[k];
        }
        self.point = Some(Point {
            posture: p.posture,
            from,
            t_s: 0.0,
            move_s,
            hold_s: p.hold_s,
        });
    }

    /// The pointing's goals for this tick; it ends back where it started.
    fn advance_point(&mut self) {
        let Some(mut p) = self.point else {
            return;
        };
        p.t_s += self.dt_s;
        let (m, h) = (p.move_s, p.hold_s);
        // the share of the way from `from` to the posture
        let (share, done) = if p.t_s < m {
            (min_jerk(p.t_s / m), false)
        } else if p.t_s < m + h {
            (1.0, false)
        } else if p.t_s < 2.0 * m + h {
            (1.0 - min_jerk((p.t_s - m - h) / m), false)
        } else {
            (0.0, true)
        };
        for k in 0..3 {
            let i = usize::from(p.posture.ids[k]) - 1;
            let (a, b) = (f64::from(p.from[k]), f64::from(p.posture.goals[k]));
            let g = (a + (b - a) * share).round().clamp(0.0, 1023.0) as u16;
            self.goal[i] = self.clamp(i, g);
        }
        self.point = (!done).then_some(p);
    }

    /// A gesture's goal for servo `i` within its joint's limits, widened to where the servo
    /// started: one found beyond a limit is brought in along the motion, not snapped to it.
    fn clamp(&mut self, i: usize, goal: u16) -> u16 {
        let id = i as u8 + 1;
        let c = match self.robot.joint(id) {
            Some(j) => {
                let from = self.gesture_from[i];
                goal.clamp(j.lower.min(from), j.upper.max(from))
            }
            None => self.robot.clamp(id, goal).0,
        };
        self.clamped += u64::from(c != goal);
        c
    }

    /// One tick.
    pub fn tick(&mut self, inputs: Inputs) -> Outputs {
        let now = inputs.now_ns;
        if let Some(s) = inputs.seen {
            self.take_seen(s);
        }
        if inputs.heartbeat {
            self.watchdog.fresh(now);
        }
        let mut refused = None;
        if let Some((tick, gesture)) = inputs.action
            && self.last_action != Some(tick)
        {
            self.last_action = Some(tick);
            self.watchdog.fresh(now);
            if let Some(g) = Gesture::from_limbic(gesture) {
                self.wait(Kind::Feedback, Move::Gesture(g), Requester::Limbic, 0, now);
            }
        }
        if let Some(r) = inputs.gesture
            && r.number != 0
            && self.last_gesture != Some(r.number)
        {
            self.last_gesture = Some(r.number);
            self.watchdog.fresh(now);
            let shown = task::Gesture::from_id(r.gesture).and_then(Gesture::demonstrating);
            match (shown, Requester::from_id(r.requester)) {
                (Some(g), Some(who)) => {
                    self.wait(Kind::Demonstration, Move::Gesture(g), who, r.number, now)
                }
                (None, _) => {
                    refused = Some("a gesture request for a gesture the robot cannot show");
                    self.refuse_gesture(r.number);
                }
                (_, None) => {
                    refused = Some("a gesture request from an unknown requester");
                    self.refuse_gesture(r.number);
                }
            }
        }
        if let Some(p) = inputs.point
            && p.number != 0
            && self.last_point != Some(p.number)
        {
            self.last_point = Some(p.number);
            self.watchdog.fresh(now);
            let target = glam::Vec3::from_array(p.target_m);
            let posture = self.pointing.posture(target, &self.robot);
            match (posture, Requester::from_id(p.requester)) {
                // a target that is no place is a bad frame, not a place out of reach
                _ if !target.is_finite() => {
                    refused = Some("a pointing request whose target is not a number");
                    self.points_refused += 1;
                }
                (Ok(posture), Some(who)) => {
                    let hold = if p.hold_ms == 0 {
                        POINT_HOLD_MS
                    } else {
                        p.hold_ms
                    };
                    let what = Move::Point {
                        posture,
                        hold_s: f64::from(hold) * 1e-3,
                    };
                    self.wait(Kind::Pointing, what, who, 0, now);
                }
                (Err(_), _) => self.points_refused += 1,
                (_, None) => {
                    refused = Some("a pointing request from an unknown requester");
                    self.points_refused += 1;
                }
            }
        }
        // alarms
        let mut stop = false;
        for i in 0..SERVO_COUNT {
            let answer = respond(ErrorBits(self.seen.error[i]), self.cool_torque);
            if let Some(t) = answer.torque_limit {
                self.torque_limit[i] = self.torque_limit[i].min(t);
            }
            stop |= answer.stop_motion;
        }
        let guard = self.watchdog.guard(now, self.started_ns);
        if stop || guard != Guard::Active {
            self.player = None;
            self.pending = None;
            self.point = None;
            self.pending_point = None;
            self.drop_waiting();
        }
        self.arbitrate(now);
        self.start_pending(now);
        self.start_pending_point(now);
        if guard == Guard::Limp {
            // limp servos sag: when the torque comes back they hold where they are then
            for i in (0..SERVO_COUNT).filter(|&i| self.known[i]) {
                self.goal[i] = self.seen.position[i];
            }
        }
        if let Some(p) = self.player.as_mut() {
            let f = p.advance(self.dt_s);
            for i in 0..SERVO_COUNT {
                if f.enabled[i + 1] && self.in_gesture[i] {
                    let g = f.positions[i + 1].round().clamp(0.0, 1023.0) as u16;
                    // the motion's goals keep to the joint limits (a hold where the servo is
                    // does not: moving it into them at start would be a move)
                    self.goal[i] = self.clamp(i, g);
                }
            }
            if f.done {
                self.player = None;
            }
        }
        self.advance_point();
        let mut speed = [HOLD_SPEED; SERVO_COUNT];
        for (i, sp) in speed.iter_mut().enumerate() {
            // the step to this goal over one period, as a moving speed (0.111 rpm units); at
            // least the hold speed, so a servo pushed off its goal returns gently
            let step = f64::from(self.goal[i].abs_diff(self.last_goal[i]));
            let rad_s = step * units::RAD_PER_UNIT / self.dt_s;
            *sp = units::rad_s_to_speed(rad_s.min(11.0))
                .unwrap_or(1023)
                .max(HOLD_SPEED);
        }
        self.last_goal = self.goal;
        let command = self.known.contains(&true).then_some(Command {
            goal: self.goal,
            speed,
            torque_limit: self.torque_limit,
            torque_on: guard != Guard::Limp,
            known: self.known,
        });
        let playing = if self.point.is_some() {
            POINTING
        } else {
            self.playing
                .filter(|_| self.player.is_some())
                .map_or(0, |g| g as u8 + 1)
        };
        if !self.busy() {
            self.end_active();
        }
        Outputs {
            command,
            guard,
            playing,
            playing_for: self.active.map(|a| a.requester),
            gesture_started: self.gesture_started,
            gesture_ended: self.gesture_ended,
            refused,
        }
    }

    /// Something plays, or waits for its servos to be read.
    fn busy(&self) -> bool {
        self.player.is_some()
            || self.pending.is_some()
            || self.point.is_some()
            || self.pending_point.is_some()
    }

    /// Puts a request in its kind's waiting place (an older one there never started).
    fn wait(&mut self, kind: Kind, what: Move, requester: Requester, number: u32, now: u64) {
        let new = Waiting {
            what,
            requester,
            number,
            since_ns: now,
        };
        if let Some(old) = self.waiting[kind as usize].replace(new) {
            self.arbitration.superseded += 1;
            self.ended(kind, old.number);
        }
    }

    /// A gesture request that will never play.
    fn refuse_gesture(&mut self, number: u32) {
        self.arbitration.refused += 1;
        self.ended(Kind::Demonstration, number);
    }

    /// Notes a `GestureRequest` over.
    fn ended(&mut self, kind: Kind, number: u32) {
        if kind == Kind::Demonstration {
            self.gesture_ended = number;
        }
    }

    /// Drops every waiting request (the safety rules stopped the robot, or it changed).
    fn drop_waiting(&mut self) {
        for k in [Kind::Feedback, Kind::Demonstration, Kind::Pointing] {
            if let Some(w) = self.waiting[k as usize].take() {
                self.arbitration.dropped += 1;
                self.ended(k, w.number);
            }
        }
    }

    /// What played is over.
    fn end_active(&mut self) {
        if let Some(a) = self.active.take() {
            self.ended(a.kind, a.number);
        }
    }

    /// Starts the waiting request the rule says is next, if any.
    fn arbitrate(&mut self, now: u64) {
        for k in [Kind::Feedback, Kind::Demonstration, Kind::Pointing] {
            if let Some(w) = self.waiting[k as usize]
                && now.saturating_sub(w.since_ns) >= MAX_WAIT_NS
            {
                self.waiting[k as usize] = None;
                self.arbitration.dropped += 1;
                self.ended(k, w.number);
            }
        }
        if !self.busy() {
            self.end_active();
        }
        let next = match self.active {
            // free: the request asked first
            None => [Kind::Feedback, Kind::Demonstration, Kind::Pointing]
                .into_iter()
                .filter_map(|k| self.waiting[k as usize].map(|w| (w.since_ns, k)))
                .min_by_key(|&(since, k)| (since, k as u8))
                .map(|(_, k)| k),
            Some(a) if a.kind == Kind::Demonstration => None,
            // feedback or pointing plays: a newer one asked since it started cuts it, unless a
            // demonstration waits
            Some(a) => {
                if self.waiting[Kind::Demonstration as usize].is_some() {
                    None
                } else {
                    [Kind::Feedback, Kind::Pointing]
                        .into_iter()
                        .filter_map(|k| self.waiting[k as usize].map(|w| (w.since_ns, k)))
                        // asked after it started: one asked with it, or before, waits
                        .filter(|&(since, _)| since > a.started_ns)
                        .max_by_key(|&(since, k)| (since, k as u8))
                        .map(|(_, k)| k)
                }
            }
        };
        let Some(kind) = next else {
            return;
        };
        let Some(w) = self.waiting[kind as usize].take() else {
            return;
        };
        self.end_active();
        self.player = None;
        self.pending = None;
        self.point = None;
        self.pending_point = None;
        match w.what {
            Move::Gesture(gesture) => {
                self.pending = Some(Pending {
                    gesture,
                    since_ns: now,
                })
            }
            Move::Point { posture, hold_s } => {
                self.pending_point = Some(PendingPoint {
                    posture,
                    hold_s,
                    since_ns: now,
                })
            }
        }
        if kind == Kind::Demonstration {
            self.gesture_started = w.number;
        }
        self.active = Some(Active {
            kind,
            requester: w.requester,
            number: w.number,
            started_ns: now,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_hw::dynamixel::virtual_servo::{SITTING, STANDING};

    const MS: u64 = 1_000_000;

    /// A pointing request of the operator's: (number, target, hold ms).
    fn pt((number, target_m, hold_ms): (u64, [f32; 3], u32)) -> PointInput {
        PointInput {
            number,
            target_m,
            hold_ms,
            requester: Requester::Operator.id(),
        }
    }

    #[test]
    fn the_official_files_pages_replace_the_gestures_of_their_names() {
        assert_eq!(gesture_name(" Sit down "), "sit_down");
        assert_eq!(gesture_name("Stand-up"), "stand_up");
        let official = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../hw/robot/bio_prm_humanoidtypea_en.mtn"
        );
        let (lib, replaced) = library(Some(Path::new(official))).unwrap();
        // Clapping, Sit down and Stand up are ROBOTIS's pages of those names
        assert_eq!(replaced, 3);
        let file = MotionFile::read(Path::new(official)).unwrap();
        for (gesture, name) in [
            (Gesture::SitDown, "Sit down"),
            (Gesture::StandUp, "Stand up"),
            (Gesture::Clapping, "Clapping"),
        ] {
            let theirs = file.select(name).unwrap();
            let ours = &lib.pages[gesture as usize];
            assert_eq!(ours.steps, theirs.steps, "{name}");
            assert_eq!((ours.next, ours.exit), (0, 0), "{name} plays alone");
        }
    }

    fn control() -> Control {
        let lib = Arc::new(library(None).unwrap().0);
        let settings = Settings {
            period_ns: 10 * MS,
            hold_after_ms: 5000,
            limp_after_ms: 0,
            cool_torque: 512,
        };
        Control::new(Bioloid::embedded(), lib, settings, 0).unwrap()
    }

    /// The bus having read `ids` of a robot at `pose`.
    fn seen(pose: &[u16; 18], ids: &[usize]) -> Seen {
        let mut s = Seen::default();
        for &id in ids {
            s.position[id - 1] = pose[id - 1];
            s.responded[id - 1] = 1;
        }
        s
    }

    #[test]
    fn nothing_is_commanded_before_a_servo_is_read_and_each_holds_at_its_reading() {
        let mut c = control();
        // no reply yet: no command at all, not even torque
        let out = c.tick(Inputs {
            now_ns: 10 * MS,
            ..Inputs::default()
        });
        assert_eq!(out.command, None);
        // the first cycle reaches 7 servos of a sitting robot
        let first: Vec<usize> = (1..=7).collect();
        let out = c.tick(Inputs {
            now_ns: 20 * MS,
            seen: Some(seen(&SITTING, &first)),
            ..Inputs::default()
        });
        let cmd = out.command.expect("the read ones are held");
        let known: Vec<bool> = (0..18).map(|i| i < 7).collect();
        assert_eq!(cmd.known[..], known[..]);
        assert_eq!(&cmd.goal[..7], &SITTING[..7], "held where they are");
        assert!(cmd.torque_on);
        // servo 13 answers late, in another cycle (its old reply lost): held at its reading
        // then, even below the knee's limit
        let mut s = seen(&SITTING, &[13]);
        s.position[..7].copy_from_slice(&SITTING[..7]);
        let out = c.tick(Inputs {
            now_ns: 30 * MS,
            seen: Some(s),
            ..Inputs::default()
        });
        let cmd = out.command.unwrap();
        assert!(cmd.known[12] && !cmd.known[11]);
        assert_eq!(cmd.goal[12], SITTING[12]);
        assert_eq!(&cmd.goal[..7], &SITTING[..7], "the others still hold");
        // later replies that miss do not unlearn a servo
        let out = c.tick(Inputs {
            now_ns: 40 * MS,
            seen: Some(Seen::default()),
            ..Inputs::default()
        });
        assert!(out.command.unwrap().known[12]);
    }

    #[test]
    fn a_gesture_chosen_before_its_servos_are_read_waits_then_starts_from_their_readings() {
        let mut c = control();
        // a restart: the last choice (the salute, servos 1, 3, 5) is there at once
        let out = c.tick(Inputs {
            now_ns: 10 * MS,
            action: Some((5, Gesture::Salute as u32)),
            heartbeat: true,
            ..Inputs::default()
        });
        assert_eq!((out.command, out.playing), (None, 0));
        // the first servos read; the gesture's are not all among them
        let out = c.tick(Inputs {
            now_ns: 20 * MS,
            seen: Some(seen(&STANDING, &[1, 2, 3, 4])),
            heartbeat: true,
            ..Inputs::default()
        });
        assert_eq!(out.playing, 0, "waiting for its servos");
        let cmd = out.command.unwrap();
        assert_eq!(&cmd.goal[..4], &STANDING[..4]);
        // all read: it starts from each servo's own reading (the built-in pages move every
        // joint, so all 18 start from theirs)
        let all: Vec<usize> = (1..=18).collect();
        let mut last = STANDING;
        for k in 0..100u64 {
            let out = c.tick(Inputs {
                now_ns: (30 + 10 * k) * MS,
                seen: Some(seen(&STANDING, &all)),
                heartbeat: true,
                ..Inputs::default()
            });
            let cmd = out.command.unwrap();
            // smooth from the reading: no step of more than a few units per tick at first
            for (i, (&g, &was)) in cmd.goal.iter().zip(&last).enumerate() {
                assert!(
                    k >= 5 || g.abs_diff(was) <= 3,
                    "servo {} jumps from {was} to {g} at tick {k}",
                    i + 1
                );
            }
            last = cmd.goal;
            if k == 0 {
                assert_eq!(out.playing, Gesture::Salute as u8 + 1);
            }
        }
        assert!(last[0].abs_diff(STANDING[0]) > 50, "it played: {}", last[0]);
    }

    #[test]
    fn a_gesture_whose_servo_never_answers_plays_on_the_others_after_the_wait() {
        let mut c = control();
        // servo 5 (in the salute) never answers
        let some: Vec<usize> = (1..=18).filter(|&i| i != 5).collect();
        c.tick(Inputs {
            now_ns: 10 * MS,
            seen: Some(seen(&SITTING, &some)),
            action: Some((1, Gesture::Salute as u32)),
            heartbeat: true,
            ..Inputs::default()
        });
        let mut playing_at = None;
        for k in 1..200u64 {
            let now = (10 + 10 * k) * MS;
            let out = c.tick(Inputs {
                now_ns: now,
                seen: Some(seen(&SITTING, &some)),
                heartbeat: true,
                ..Inputs::default()
            });
            if out.playing != 0 && playing_at.is_none() {
                playing_at = Some(now);
            }
            assert!(!out.command.unwrap().known[4], "servo 5 never commanded");
        }
        let at = playing_at.expect("it played");
        assert!(at >= 10 * MS + START_WAIT_NS, "after the wait: {at}");
    }

    #[test]
    fn a_servo_found_beyond_its_limit_is_brought_in_by_a_gesture_not_snapped() {
        let robot = Bioloid::embedded();
        let knee = robot.joint(14).unwrap();
        let beyond = if knee.upper <= 1013 {
            knee.upper + 10
        } else {
            knee.lower - 10
        };
        let mut pose = SITTING;
        pose[13] = beyond;
        let mut c = control();
        let all: Vec<usize> = (1..=18).collect();
        let mut goals = Vec::new();
        for k in 0..300u64 {
            let out = c.tick(Inputs {
                now_ns: (10 + 10 * k) * MS,
                seen: Some(seen(&pose, &all)),
                heartbeat: true,
                action: Some((1, Gesture::Clapping as u32)),
                ..Inputs::default()
            });
            goals.push(out.command.unwrap().goal[13]);
        }
        assert_eq!(goals[0], beyond, "it starts where the knee is");
        // smoothly: the first steps of a minimum-jerk start are small (a snap to the limit
        // would be one of 10)
        for w in goals[..6].windows(2) {
            assert!(w[0].abs_diff(w[1]) <= 3, "a jump: {:?}", &goals[..6]);
        }
        // and ends within the limits
        let last = *goals.last().unwrap();
        assert!((knee.lower..=knee.upper).contains(&last), "{last}");
    }

    #[test]
    fn a_limp_robot_is_held_where_it_sagged_when_the_torque_returns() {
        let lib = Arc::new(library(None).unwrap().0);
        let settings = Settings {
            period_ns: 10 * MS,
            hold_after_ms: 100,
            limp_after_ms: 200,
            cool_torque: 512,
        };
        let mut c = Control::new(Bioloid::embedded(), lib, settings, 0).unwrap();
        let all: Vec<usize> = (1..=18).collect();
        let out = c.tick(Inputs {
            now_ns: 300 * MS,
            seen: Some(seen(&STANDING, &all)),
            ..Inputs::default()
        });
        assert!(!out.command.unwrap().torque_on, "limp");
        // it sat down while limp; a fresh command: torque on, where it is now
        let out = c.tick(Inputs {
            now_ns: 310 * MS,
            seen: Some(seen(&SITTING, &all)),
            ..Inputs::default()
        });
        assert_eq!(out.command.unwrap().goal, SITTING);
        let out = c.tick(Inputs {
            now_ns: 320 * MS,
            seen: Some(seen(&SITTING, &all)),
            action: Some((9, 99)),
            ..Inputs::default()
        });
        let cmd = out.command.unwrap();
        assert!(cmd.torque_on);
        assert_eq!(cmd.goal, SITTING);
    }

    #[test]
    fn a_period_of_zero_and_an_overflowing_watchdog_are_refused() {
        let lib = Arc::new(library(None).unwrap().0);
        let mut settings = Settings {
            period_ns: 0,
            hold_after_ms: 500,
            limp_after_ms: 0,
            cool_torque: 512,
        };
        let e = Control::new(Bioloid::embedded(), lib.clone(), settings, 0).err();
        assert!(matches!(e, Some(ControlError::Period)));
        settings.period_ns = 10 * MS;
        settings.hold_after_ms = u64::MAX / 1000;
        let e = Control::new(Bioloid::embedded(), lib, settings, 0)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("hold"), "{e}");
    }

    /// Ticks every 10 ms from `t0_ms` with all 18 servos read and reaching each goal at once,
    /// starting at `pose`, the first tick carrying `point`; the goals and `playing` of each.
    fn point_and_follow(
        c: &mut Control,
        pose: [u16; 18],
        point: (u64, [f32; 3], u32),
        ticks: u64,
    ) -> Vec<([u16; 18], u8)> {
        let all: Vec<usize> = (1..=18).collect();
        let mut at = pose;
        let mut out = Vec::new();
        for k in 0..ticks {
            let o = c.tick(Inputs {
                now_ns: (10 + 10 * k) * MS,
                seen: Some(seen(&at, &all)),
                heartbeat: true,
                point: (k == 1).then_some(pt(point)),
                ..Inputs::default()
            });
            at = o.command.unwrap().goal;
            out.push((at, o.playing));
        }
        out
    }

    #[test]
    fn the_arm_on_the_targets_side_points_within_half_a_block_of_it_and_comes_back() {
        use bica_hw::pointing::Arm;
        let arm = Arm::embedded();
        // a block of the default scene: 1.0 m ahead, 0.12 m to the right, 0.17 m below the
        // torso's origin; then its mirror image on the left
        for (target, right) in [([1.0, -0.12, -0.17], true), ([1.0, 0.12, -0.17], false)] {
            let mut c = control();
            let run = point_and_follow(&mut c, STANDING, (1, target, 500), 400);
            let (moving, held): (Vec<usize>, Vec<usize>) = if right {
                (vec![0, 2, 4], vec![1, 3, 5])
            } else {
                (vec![1, 3, 5], vec![0, 2, 4])
            };
            // the posture: the last tick before it starts back (the most playing ticks hold it)
            let pointing: Vec<&([u16; 18], u8)> = run.iter().filter(|r| r.1 == POINTING).collect();
            assert!(pointing.len() > 50, "{} ticks pointing", pointing.len());
            let mid = pointing[pointing.len() / 2].0;
            let miss = arm
                .ray_of_raw(&mid, right)
                .miss(glam::Vec3::from_array(target));
            assert!(miss < 0.025, "{target:?}: the ray passes {miss} m from it");
            // it moved that arm, not the other, nor a leg
            assert!(
                moving.iter().any(|&i| mid[i].abs_diff(STANDING[i]) > 50),
                "{mid:?}"
            );
            for i in held.iter().copied().chain(6..18) {
                assert!(
                    run.iter().all(|r| r.0[i] == STANDING[i]),
                    "servo {} moved",
                    i + 1
                );
            }
            // smoothly: at 1.5 rad/s and a minimum-jerk peak of 1.875 times the mean, under
            // 7 steps of 0.29 degrees per 10 ms
            for w in run.windows(2) {
                for &i in &moving {
                    assert!(w[0].0[i].abs_diff(w[1].0[i]) <= 7, "servo {} jumps", i + 1);
                }
            }
            // and back where it stood, the gesture over
            let (last, playing) = run[run.len() - 1];
            assert_eq!((last, playing), (STANDING, 0));
            assert_eq!(c.points_refused(), 0);
        }
    }

    #[test]
    fn a_target_out_of_reach_or_an_arm_never_read_moves_nothing() {
        // behind the robot: refused at once
        let mut c = control();
        let run = point_and_follow(&mut c, STANDING, (1, [-0.5, -0.1, -0.1], 0), 50);
        assert!(run.iter().all(|r| r.0 == STANDING && r.1 == 0));
        assert_eq!(c.points_refused(), 1);
        // the right arm's servos 1, 3, 5 never answer: never commanded, and the request is
        // dropped after the wait
        let mut c = control();
        let some: Vec<usize> = (1..=18).filter(|i| ![1, 3, 5].contains(i)).collect();
        for k in 0..150u64 {
            let out = c.tick(Inputs {
                now_ns: (10 + 10 * k) * MS,
                seen: Some(seen(&STANDING, &some)),
                heartbeat: true,
                point: Some(pt((7, [1.0, -0.12, -0.17], 0))),
                ..Inputs::default()
            });
            let cmd = out.command.unwrap();
            assert!(!cmd.known[0] && !cmd.known[2] && !cmd.known[4]);
            assert_eq!(out.playing, 0);
        }
        assert_eq!(c.points_refused(), 1, "once per request number");
    }

    /// Issue 25's probe: NaN targets were refused, but not counted among the refused inputs.
    #[test]
    fn a_target_that_is_not_a_number_is_a_refused_input() {
        let mut c = control();
        let mut said = None;
        for k in 0..20u64 {
            let out = c.tick(Inputs {
                now_ns: (10 + 10 * k) * MS,
                seen: Some(seen(&STANDING, &(1..=18).collect::<Vec<_>>())),
                heartbeat: true,
                point: Some(pt((3, [f32::NAN, 0.0, f32::INFINITY], 0))),
                ..Inputs::default()
            });
            said = said.or(out.refused);
            assert_eq!(out.playing, 0);
        }
        assert_eq!(c.points_refused(), 1, "once per request number");
        assert!(said.is_some_and(|w| w.contains("not a number")), "{said:?}");
    }

    #[test]
    fn a_gesture_chosen_while_pointing_replaces_it() {
        let mut c = control();
        let mut run = point_and_follow(&mut c, STANDING, (1, [1.0, -0.12, -0.17], 2000), 60);
        assert_eq!(run.pop().unwrap().1, POINTING);
        let all: Vec<usize> = (1..=18).collect();
        let out = c.tick(Inputs {
            now_ns: 700 * MS,
            seen: Some(seen(&STANDING, &all)),
            heartbeat: true,
            action: Some((9, Gesture::Clapping as u32)),
            point: Some(pt((1, [1.0, -0.12, -0.17], 2000))),
            ..Inputs::default()
        });
        assert_eq!(out.playing, Gesture::Clapping as u8 + 1);
    }

    /// A control on a robot whose 18 servos reach each goal at once, ticked every 10 ms.
    struct Robot {
        c: Control,
        at: [u16; 18],
        now_ns: u64,
    }

    impl Robot {
        fn new() -> Self {
            Self {
                c: control(),
                at: STANDING,
                now_ns: 0,
            }
        }

        /// One tick with `inputs` set by `with`.
        fn tick(&mut self, with: impl FnOnce(&mut Inputs)) -> Outputs {
            self.now_ns += 10 * MS;
            let all: Vec<usize> = (1..=18).collect();
            let mut inputs = Inputs {
                now_ns: self.now_ns,
                seen: Some(seen(&self.at, &all)),
                heartbeat: true,
                ..Inputs::default()
            };
            with(&mut inputs);
            let out = self.c.tick(inputs);
            self.at = out.command.unwrap().goal;
            out
        }

        /// `n` ticks without new requests.
        fn ticks(&mut self, n: usize) {
            for _ in 0..n {
                self.tick(|_| {});
            }
        }

        /// Ticks until `until` holds of an output, at most `max` ticks; the outputs.
        fn run(&mut self, max: usize, until: impl Fn(&Outputs) -> bool) -> Vec<Outputs> {
            let mut outs = Vec::new();
            for _ in 0..max {
                let o = self.tick(|_| {});
                let done = until(&o);
                outs.push(o);
                if done {
                    return outs;
                }
            }
            panic!("not within {max} ticks: last {:?}", outs.last());
        }
    }

    fn show(number: u32, g: task::Gesture) -> GestureInput {
        GestureInput {
            number,
            gesture: g.id(),
            requester: Requester::Scenario.id(),
        }
    }

    #[test]
    fn every_game_gesture_is_shown_on_request_to_its_end() {
        use task::Gesture as G;
        let mut r = Robot::new();
        for (n, (asked, page)) in [
            (G::ShowChest, Gesture::ShowChest),
            (G::ShowHead, Gesture::ShowHead),
            (G::ShowLeg, Gesture::ShowLeg),
            (G::ArmsUp, Gesture::ArmsUp),
            (G::SitDown, Gesture::SitDown),
            (G::StandUp, Gesture::StandUp),
            (G::HideFace, Gesture::HideFace),
            (G::ShowFace, Gesture::HideFace),
        ]
        .into_iter()
        .enumerate()
        {
            let number = n as u32 + 1;
            let from = r.at;
            let out = r.tick(|i| i.gesture = Some(show(number, asked)));
            assert_eq!(out.gesture_started, number, "{asked:?}");
            assert_eq!(out.playing_for, Some(Requester::Scenario));
            let outs = r.run(1000, |o| o.gesture_ended == number);
            let moved = outs
                .iter()
                .filter(|o| o.playing == page as u8 + 1)
                .map(|o| {
                    let g = o.command.unwrap().goal;
                    (0..18).map(|i| g[i].abs_diff(from[i])).max().unwrap()
                })
                .max()
                .unwrap_or(0);
            assert!(moved > 40, "{asked:?} played its page: moved {moved}");
            let last = outs.last().unwrap();
            assert_eq!((last.playing, last.playing_for), (0, None), "{asked:?}");
        }
        assert_eq!(r.c.arbitration(), Arbitration::default());
    }

    #[test]
    fn a_demonstration_is_never_cut_and_what_is_asked_meanwhile_plays_after_it() {
        let mut r = Robot::new();
        r.tick(|i| i.gesture = Some(show(5, task::Gesture::ArmsUp)));
        r.ticks(30);
        // feedback and a pointing request come during it: it plays on
        let o = r.tick(|i| {
            i.action = Some((1, Gesture::Clapping as u32));
            i.point = Some(pt((1, [1.0, -0.12, -0.17], 500)));
        });
        assert_eq!(o.playing, Gesture::ArmsUp as u8 + 1);
        let outs = r.run(1000, |o| o.gesture_ended == 5);
        assert!(
            outs.iter()
                .all(|o| matches!(o.playing, 0 | 11) && o.gesture_started == 5),
            "nothing else played during it"
        );
        // then the one asked first of the two: both came in one tick, feedback first; the
        // pointing waits for it to end (it was asked before the feedback started)
        let next = r.run(5, |o| o.playing != 0);
        assert_eq!(next.last().unwrap().playing, Gesture::Clapping as u8 + 1);
        assert_eq!(next.last().unwrap().playing_for, Some(Requester::Limbic));
        let outs = r.run(1000, |o| o.playing == POINTING);
        let clapping = outs
            .iter()
            .filter(|o| o.playing == Gesture::Clapping as u8 + 1)
            .count();
        assert!(
            clapping > 50,
            "the feedback played {clapping} ticks before the pointing"
        );
        assert!(
            outs[..outs.len() - 1]
                .iter()
                .all(|o| o.playing == Gesture::Clapping as u8 + 1 || o.playing == 0)
        );
        assert_eq!(outs.last().unwrap().playing_for, Some(Requester::Operator));
        assert_eq!(r.c.arbitration(), Arbitration::default());
    }

    #[test]
    fn a_demonstration_waits_for_the_feedback_under_way_then_cuts_nothing() {
        let mut r = Robot::new();
        r.tick(|i| i.action = Some((1, Gesture::OpeningTwoArms as u32)));
        r.ticks(20);
        let o = r.tick(|i| i.gesture = Some(show(9, task::Gesture::ShowHead)));
        assert_eq!(
            o.playing,
            Gesture::OpeningTwoArms as u8 + 1,
            "feedback plays on"
        );
        assert_eq!((o.gesture_started, o.gesture_ended), (0, 0));
        let outs = r.run(1000, |o| o.gesture_started == 9);
        assert!(
            outs[..outs.len() - 1]
                .iter()
                .all(|o| o.playing != 0 || o.playing_for.is_none())
        );
        // a newer feedback during the demonstration waits too, and plays after it
        r.tick(|i| i.action = Some((2, Gesture::Salute as u32)));
        let outs = r.run(1000, |o| o.gesture_ended == 9);
        assert!(outs.iter().all(|o| o.playing != Gesture::Salute as u8 + 1));
        let next = r.run(5, |o| o.playing != 0);
        assert_eq!(next.last().unwrap().playing, Gesture::Salute as u8 + 1);
    }

    #[test]
    fn a_newer_feedback_cuts_the_feedback_under_way() {
        let mut r = Robot::new();
        r.tick(|i| i.action = Some((1, Gesture::ArmShake as u32)));
        r.ticks(20);
        let o = r.tick(|i| i.action = Some((2, Gesture::HideFace as u32)));
        assert_eq!(o.playing, Gesture::HideFace as u8 + 1);
    }

    #[test]
    fn a_gesture_the_robot_cannot_show_or_an_unknown_asker_is_refused_and_over_at_once() {
        let mut r = Robot::new();
        let o = r.tick(|i| i.gesture = Some(show(3, task::Gesture::Looking)));
        assert_eq!((o.gesture_started, o.gesture_ended), (0, 3));
        assert!(o.refused.unwrap().contains("cannot show"));
        assert_eq!(o.playing, 0);
        let o = r.tick(|i| {
            i.gesture = Some(GestureInput {
                requester: 77,
                ..show(4, task::Gesture::ArmsUp)
            })
        });
        assert_eq!((o.gesture_ended, o.playing), (4, 0));
        assert!(o.refused.unwrap().contains("unknown requester"));
        let o = r.tick(|i| i.gesture = Some(show(99, task::Gesture::Distracted)));
        assert_eq!(o.gesture_ended, 99);
        // an unknown gesture id too
        let o = r.tick(|i| {
            i.gesture = Some(GestureInput {
                gesture: 1000,
                ..show(100, task::Gesture::ArmsUp)
            })
        });
        assert_eq!(o.gesture_ended, 100);
        assert_eq!(r.c.arbitration().refused, 4);
    }

    #[test]
    fn a_request_that_waits_too_long_is_dropped_and_over() {
        let mut r = Robot::new();
        // a pointing held 20 s; a demonstration waits behind it
        r.tick(|i| i.point = Some(pt((1, [1.0, -0.12, -0.17], 20_000))));
        r.tick(|i| i.gesture = Some(show(2, task::Gesture::ArmsUp)));
        let waited = r.run(2000, |o| o.gesture_ended == 2);
        let ticks = waited.len() as u64;
        assert!(
            (MAX_WAIT_NS / (10 * MS) - 2..=MAX_WAIT_NS / (10 * MS) + 2).contains(&ticks),
            "dropped after {ticks} ticks"
        );
        assert!(
            waited
                .iter()
                .all(|o| o.gesture_started == 0 && o.playing == POINTING)
        );
        assert_eq!(r.c.arbitration().dropped, 1);
    }

    #[test]
    fn the_safety_rules_stop_a_demonstration_and_drop_what_waits() {
        let lib = Arc::new(library(None).unwrap().0);
        let settings = Settings {
            period_ns: 10 * MS,
            hold_after_ms: 300,
            limp_after_ms: 0,
            cool_torque: 512,
        };
        let mut r = Robot {
            c: Control::new(Bioloid::embedded(), lib, settings, 0).unwrap(),
            at: STANDING,
            now_ns: 0,
        };
        r.tick(|i| i.gesture = Some(show(1, task::Gesture::ShowLeg)));
        r.tick(|i| i.action = Some((1, Gesture::Salute as u32)));
        // the limbic daemon's heartbeat stops: the watchdog holds, and both are over
        let mut last = None;
        for _ in 0..60 {
            last = Some(r.tick(|i| i.heartbeat = false));
        }
        let o = last.unwrap();
        assert_eq!(o.guard, Guard::Holding);
        assert_eq!((o.gesture_started, o.gesture_ended, o.playing), (1, 1, 0));
        assert_eq!(r.c.arbitration().dropped, 1, "the waiting feedback");
    }
}
