//! Scripted play with the simulated world's child: the default scene under a seed and a child
//! profile, and a stream of the games' requests as a scenario manager would make them, frame by
//! frame. What the gesture, face and answer stages are built and scored on, in tests and in
//! `bica perception evaluate`; the world's truth frame says what the child really did.
//!
//! Each request asks for one of its game's gestures (the games' lists are the thesis's, 4.3;
//! standing up of a seated child and sitting down of a standing one),
//! stands for `timeout_s`, and the next follows `gap_s` after it ends. Seeds change the people's
//! looks and behaviour, the blocks and the light (within the scene's jitter).

use bica_shm_types::task::{Asker, Game, Gesture};
use bica_shm_types::{KinectFrame, TaskRequest, WorldTruth, kinect};
use bica_world::scene::{Scene, SceneError};
use bica_world::world::{World, WorldError};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The child's group (thesis Tables 4.2, 4.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChildProfile {
    /// The normal group.
    Normal,
    /// The ADHD group.
    Adhd,
}

impl ChildProfile {
    /// Both, in order.
    pub const BOTH: [ChildProfile; 2] = [ChildProfile::Normal, ChildProfile::Adhd];

    /// As the scene file spells it.
    pub fn name(self) -> &'static str {
        match self {
            ChildProfile::Normal => "normal",
            ChildProfile::Adhd => "adhd",
        }
    }
}

/// How the requests come.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaySettings {
    /// How long a request stands (s).
    pub timeout_s: f64,
    /// The pause after a request ends before the next (s).
    pub gap_s: f64,
    /// The first request's time (s): the child settles first.
    pub first_s: f64,
    /// Who asks.
    pub asker: Asker,
}

impl Default for PlaySettings {
    fn default() -> Self {
        Self {
            timeout_s: 9.0,
            gap_s: 2.0,
            first_s: 2.0,
            asker: Asker::Robot,
        }
    }
}

/// The scene of a play: the default under `seed`, the child of `profile`.
pub fn scene(seed: u64, profile: ChildProfile) -> Result<Scene, SceneError> {
    let text = format!(
        "seed = {seed}\n[[people]]\nrole = \"child\"\nprofile = \"{}\"\nposition = [1.80, 0.0]\nseated = true\ncondition = \"robot\"\nheight_m = {:.3}\n",
        profile.name(),
        // children of 4-6 years: 1.0-1.2 m
        1.0 + 0.2 * (seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as f64 / (1u64 << 24) as f64,
    );
    Scene::from_toml(&format!("play seed {seed}"), &text)
}

/// One frame of play.
pub struct PlayFrame<'a> {
    /// The frame's number, from 0.
    pub index: u64,
    /// Its time (s of the world's clock).
    pub t_s: f64,
    /// What the Kinect saw.
    pub kinect: &'a KinectFrame,
    /// What really was.
    pub truth: &'a WorldTruth,
    /// The request standing at this frame (number 0 before the first). Its `requested_ns` is
    /// the world's clock.
    pub request: &'a TaskRequest,
    /// Whether it still stands (not timed out).
    pub standing: bool,
}

/// A world and its request stream.
pub struct Play {
    world: World,
    settings: PlaySettings,
    rng: Xoshiro256PlusPlus,
    frame: Box<KinectFrame>,
    truth: Box<WorldTruth>,
    request: TaskRequest,
    index: u64,
    next_s: f64,
    ends_s: f64,
}

impl Play {
    /// Play in `scene`, the requests drawn from `seed`.
    pub fn new(scene: Scene, seed: u64, settings: PlaySettings) -> Result<Self, WorldError> {
        Ok(Self {
            world: World::new(scene)?,
            settings,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x91A7_0000_0000_0001),
            frame: bytemuck::zeroed_box(),
            truth: bytemuck::zeroed_box(),
            request: TaskRequest::none(),
            index: 0,
            next_s: settings.first_s,
            ends_s: 0.0,
        })
    }

    /// Whether the child sits now (the truth's hip centre below 0.45 m: a seat is 0.26 m high,
    /// a standing child's hips are above 0.5 m).
    fn seated(&self) -> bool {
        self.truth.person_count == 0 || self.truth.people[0].joints_world[0][2] < 0.45
    }

    /// The next frame (requests made as their times come).
    pub fn step(&mut self) -> PlayFrame<'_> {
        let t = self.index as f64 * kinect::FRAME_PERIOD_NS as f64 / 1e9;
        if t >= self.next_s {
            self.ask(t);
        }
        self.world
            .next_frame(Some(&self.request), &mut self.frame, &mut self.truth);
        let out = PlayFrame {
            index: self.index,
            t_s: t,
            kinect: &self.frame,
            truth: &self.truth,
            request: &self.request,
            standing: self.request.request != 0 && t < self.ends_s,
        };
        self.index += 1;
        out
    }

    fn ask(&mut self, t: f64) {
        let game = Game::ALL[self.rng.random_range(0..Game::ALL.len())];
        let list = game.gestures();
        let mut gesture = list[self.rng.random_range(0..list.len())];
        // as the games' manager would: a seated child is asked to stand, a standing one to sit
        if matches!(gesture, Gesture::StandUp | Gesture::SitDown) {
            gesture = if self.seated() {
                Gesture::StandUp
            } else {
                Gesture::SitDown
            };
        }
        self.request = TaskRequest {
            requested_ns: (t * 1e9).round() as u64,
            request: self.request.request + 1,
            game: game.id(),
            gesture: gesture.id(),
            asker: self.settings.asker.id(),
            timeout_ms: (self.settings.timeout_s * 1000.0).round() as u32,
            ..TaskRequest::none()
        };
        self.ends_s = t + self.settings.timeout_s;
        self.next_s = self.ends_s + self.settings.gap_s;
    }
}
