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
//! arm on the target's side; the arm's three servos move there from their readings on a
//! minimum-jerk profile, hold it, and return to where they started. It obeys the same rules as
//! the gestures: it starts only from servos read, its goals keep to the joint limits, the
//! watchdog and the alarms stop it, and a newer choice or request replaces it. A target the
//! regression did not learn is refused (counted, nothing moves).

use std::path::Path;
use std::sync::Arc;

use bica_hw::bioloid::Bioloid;
use bica_hw::dynamixel::ax12;
use bica_hw::dynamixel::protocol::ErrorBits;
use bica_hw::pointing::{PointingModels, Posture};
use bica_shm_types::servo::SERVO_COUNT;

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

/// How long the arm holds a pointing posture when the request leaves it to the daemon.
pub const POINT_HOLD_MS: u32 = 2000;
/// The pointing arm's fastest joint speed (rad/s, about 14 rpm): a move lasts as long as its
/// largest step takes at this speed ...
pub const POINT_SPEED_RAD_S: f64 = 1.5;
/// ... and at least this long (s).
pub const POINT_MOVE_MIN_S: f64 = 0.6;
/// [`Outputs::playing`] while the robot points.
pub const POINTING: u8 = Gesture::ALL.len() as u8 + 1;
/// Radians per raw step.
const RAD_PER_STEP: f64 = 300.0 * std::f64::consts::PI / 180.0 / 1023.0;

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
    /// The newest pointing request: its number, its target (torso frame, m) and how long to
    /// hold (ms, 0 for [`POINT_HOLD_MS`]).
    pub point: Option<(u64, [f32; 3], u32)>,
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
        })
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

    /// Starts the pending pointing once its arm's servos are read, from their readings; drops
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
        let from = idx.map(|i| self.seen.position[i]);
        let step = from
            .iter()
            .zip(&p.posture.goals)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap_or(0);
        let move_s = (f64::from(step) * RAD_PER_STEP / POINT_SPEED_RAD_S).max(POINT_MOVE_MIN_S);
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
        if let Some((tick, gesture)) = inputs.action
            && self.last_action != Some(tick)
        {
            self.last_action = Some(tick);
            self.watchdog.fresh(now);
            if let Some(g) = Gesture::from_limbic(gesture) {
                self.player = None;
                self.point = None;
                self.pending_point = None;
                self.pending = Some(Pending {
                    gesture: g,
                    since_ns: now,
                });
            }
        }
        if let Some((number, target, hold_ms)) = inputs.point
            && number != 0
            && self.last_point != Some(number)
        {
            self.last_point = Some(number);
            self.watchdog.fresh(now);
            match self
                .pointing
                .posture(glam::Vec3::from_array(target), &self.robot)
            {
                Ok(posture) => {
                    self.player = None;
                    self.pending = None;
                    self.point = None;
                    let hold = if hold_ms == 0 { POINT_HOLD_MS } else { hold_ms };
                    self.pending_point = Some(PendingPoint {
                        posture,
                        hold_s: f64::from(hold) * 1e-3,
                        since_ns: now,
                    });
                }
                Err(_) => self.points_refused += 1,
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
        }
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
            let rad_s = step * (300f64 / 1023.0).to_radians() / self.dt_s;
            *sp = ax12::rad_s_to_speed(rad_s.min(11.0))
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
        Outputs {
            command,
            guard,
            playing,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_hw::dynamixel::virtual_servo::{SITTING, STANDING};

    const MS: u64 = 1_000_000;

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
            point: None,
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
                point: None,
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
                point: (k == 1).then_some(point),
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
                point: Some((7, [1.0, -0.12, -0.17], 0)),
                ..Inputs::default()
            });
            let cmd = out.command.unwrap();
            assert!(!cmd.known[0] && !cmd.known[2] && !cmd.known[4]);
            assert_eq!(out.playing, 0);
        }
        assert_eq!(c.points_refused(), 1, "once per request number");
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
            point: Some((1, [1.0, -0.12, -0.17], 2000)),
        });
        assert_eq!(out.playing, Gesture::Clapping as u8 + 1);
    }
}
