//! The world put together: the body's physics on one side, everything the Kinect sees and hears
//! on the other, and what passes between them.
//!
//! The two sides can run on different threads at different rates (the daemon steps the physics
//! at 400 Hz and renders at 30 Hz): the physics side hands the camera side a [`BodyView`] (the
//! robot's primitives, the camera's pose, the accelerometer, the robot's status), a plain `Copy`
//! value that crosses threads without a lock. [`World`] runs both in one thread on simulated
//! time, for tools, tests and studies.

use glam::{Affine3A, Vec3};

use bica_hw::camera::{self, Intrinsics};
use bica_hw::dynamixel::drive::{JointSense, MotorCommand};
use bica_hw::dynamixel::virtual_servo;
use bica_shm_types::kinect::{self, KinectFrame};
use bica_shm_types::task::TaskRequest;
use bica_shm_types::world::{MAX_TRUTH_OBJECTS, MAX_TRUTH_PEOPLE, ObjectTruth, WorldTruth};

use crate::audio::{Microphones, WordBank};
use crate::body::{Body, BodyConfig, BodyStatus, RobotDescription};
use crate::geometry::{BodyPart, Label, Primitive};
use crate::people::{Person, Tracker, face_visible};
use crate::render::{Images, Renderer};
use crate::scene::{Scene, StartPose};

/// Most primitives the robot's body is drawn with.
pub const MAX_BODY_PRIMITIVES: usize = 64;
/// Servos on the Bioloid.
pub const SERVOS: usize = 18;
/// The tilt motor's speed, degrees per second (the Kinect v1's motor is slow: a full sweep of
/// 54 degrees takes a couple of seconds).
pub const TILT_SPEED_DEG_S: f32 = 20.0;
/// Room noise level of the microphones (RMS, full scale 1).
pub const ROOM_NOISE: f32 = 0.001;

/// Why the world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The robot's description or body.
    #[error("the robot's body: {0}")]
    Body(#[from] crate::body::BodyError),
    /// The word bank.
    #[error("the word bank: {0}")]
    Audio(#[from] crate::audio::AudioError),
}

/// What the camera side needs of the body, once per physics step or less.
#[derive(Debug, Clone, Copy)]
pub struct BodyView {
    /// Simulated time of the physics, seconds.
    pub sim_time_s: f64,
    /// Physics steps so far.
    pub steps: u64,
    /// World from Kinect skeleton space, with the tilt applied.
    pub camera: Affine3A,
    /// The accelerometer, m/s^2 in skeleton-space axes.
    pub accel: Vec3,
    /// The tilt motor's angle, degrees.
    pub tilt_deg: f32,
    /// Fallen or not, and how far from upright.
    pub status: BodyStatus,
    /// The robot's primitives; the first `primitive_count` are valid.
    pub primitives: [Primitive; MAX_BODY_PRIMITIVES],
    /// Valid entries of `primitives`.
    pub primitive_count: usize,
}

/// The physics side: the body, its servos' commands and senses, and the Kinect's tilt motor.
pub struct PhysicsSide {
    body: Body,
    commands: [MotorCommand; SERVOS],
    senses: [JointSense; SERVOS],
    tilt_deg: f32,
    tilt_target_deg: f32,
    steps: u64,
    held: bool,
    scratch: Vec<Primitive>,
}

impl PhysicsSide {
    /// The robot placed as the scene says, standing still in its start pose.
    pub fn new(scene: &Scene) -> Result<Self, WorldError> {
        let description = RobotDescription::embedded()?;
        let config = BodyConfig {
            floor_z: scene.robot.floor_z,
            position: scene.robot.position,
            yaw: scene.robot.yaw,
            start: start_positions(&scene.robot.start_pose),
            ..BodyConfig::default()
        };
        let body = Body::new(&description, &config)?;
        // until the first command arrives every servo holds where it stands, as a powered
        // AX-12A does not: it is limp until its torque is switched on
        let mut side = Self {
            body,
            commands: [MotorCommand::default(); SERVOS],
            senses: [JointSense::default(); SERVOS],
            tilt_deg: scene.robot.kinect_tilt_deg,
            tilt_target_deg: scene.robot.kinect_tilt_deg,
            steps: 0,
            held: false,
            scratch: Vec::with_capacity(MAX_BODY_PRIMITIVES),
        };
        side.body.primitives(&mut side.scratch);
        side.scratch.clear();
        Ok(side)
    }

    /// Every servo holds `positions` (IDs 1-18) stiffly (full torque one unit past the goal, so
    /// the robot's weight barely moves it): the in-process world when no bus commands it, and
    /// the hands holding the robot until its host switches a torque on.
    pub fn hold(&mut self, positions: &[u16; SERVOS]) {
        for (c, &p) in self.commands.iter_mut().zip(positions) {
            *c = MotorCommand {
                torque_on: true,
                goal: f64::from(p),
                speed_limit_units_s: virtual_servo::TOP_SPEED_UNITS_S,
                torque_fraction: 1.0,
                cw_margin: 0,
                ccw_margin: 0,
                cw_slope: 1,
                ccw_slope: 1,
                punch: 32,
            };
        }
    }

    /// Steps the robot as it is held for `seconds` of simulated time: placed on the floor, it
    /// comes to rest before anything reads its servos or sees it through the camera (a real
    /// robot is set down before it is switched on), however late a loaded machine runs the loop.
    pub fn settle(&mut self, seconds: f32) {
        let steps = (seconds / self.dt_s()).ceil().max(0.0) as u32;
        for _ in 0..steps {
            self.step();
        }
    }

    /// The servos' latest commands (index = ID - 1).
    pub fn commands_mut(&mut self) -> &mut [MotorCommand; SERVOS] {
        &mut self.commands
    }

    /// Holds the robot in `positions` until the host first switches a servo's torque on: as a
    /// person holds a standing robot while switching it on, since AX-12As power up limp.
    pub fn hold_until_torque(&mut self, positions: &[u16; SERVOS]) {
        self.hold(positions);
        self.held = true;
    }

    /// Whether the robot is still held (no servo's torque has been switched on yet).
    pub fn held(&self) -> bool {
        self.held
    }

    /// The servos' commands as their control tables say (index = ID - 1). While the robot is
    /// held they take effect only once one of them switches a torque on.
    pub fn command(&mut self, commands: &[MotorCommand; SERVOS]) {
        if self.held && !commands.iter().any(|c| c.torque_on) {
            return;
        }
        self.held = false;
        self.commands = *commands;
    }

    /// What the joints did in the last step (index = ID - 1).
    pub fn senses(&self) -> &[JointSense; SERVOS] {
        &self.senses
    }

    /// Sets where the tilt motor should go (clamped to its range).
    pub fn set_tilt_target(&mut self, deg: f32) {
        if deg.is_finite() {
            self.tilt_target_deg = deg.clamp(camera::TILT_RANGE_DEG.0, camera::TILT_RANGE_DEG.1);
        }
    }

    /// One physics step.
    pub fn step(&mut self) {
        self.body.step(&self.commands, &mut self.senses);
        let dt = self.body.dt_s();
        let max = TILT_SPEED_DEG_S * dt;
        self.tilt_deg += (self.tilt_target_deg - self.tilt_deg).clamp(-max, max);
        self.steps += 1;
    }

    /// The physics step, seconds.
    pub fn dt_s(&self) -> f32 {
        self.body.dt_s()
    }

    /// The body as the camera side needs it.
    pub fn view(&mut self) -> BodyView {
        self.scratch.clear();
        self.body.primitives(&mut self.scratch);
        let mut primitives = [EMPTY; MAX_BODY_PRIMITIVES];
        let n = self.scratch.len().min(MAX_BODY_PRIMITIVES);
        primitives[..n].copy_from_slice(&self.scratch[..n]);
        BodyView {
            sim_time_s: self.body.sim_time_s(),
            steps: self.steps,
            camera: self.body.camera_pose(self.tilt_deg),
            accel: self.body.accelerometer(self.tilt_deg),
            tilt_deg: self.tilt_deg,
            status: self.body.status(),
            primitives,
            primitive_count: n,
        }
    }

    /// The body itself (for tests).
    pub fn body(&self) -> &Body {
        &self.body
    }
}

/// The raw positions (IDs 1-18) of a scene's start pose.
pub fn start_positions(pose: &StartPose) -> [u16; SERVOS] {
    match pose {
        StartPose::Standing => virtual_servo::STANDING,
        StartPose::Sitting => virtual_servo::SITTING,
        StartPose::Raw(p) => *p,
    }
}

const EMPTY: Primitive = Primitive {
    shape: crate::geometry::Shape::Sphere { radius: 0.0 },
    pose: Affine3A::IDENTITY,
    colour: Vec3::ZERO,
    label: Label::Background,
};

/// The camera side: the scene, its people, and the Kinect's images, skeletons and audio.
pub struct CameraSide {
    scene: Scene,
    people: Vec<Person>,
    tracker: Tracker,
    renderer: Renderer,
    bank: WordBank,
    mics: Microphones,
    intrinsics: Intrinsics,
    prims: Vec<Primitive>,
    static_count: usize,
    /// Per person: the start time of the utterance last put on the microphones.
    said: [f64; MAX_TRUTH_PEOPLE],
    frame: u64,
}

impl CameraSide {
    /// The scene's static parts and people, seeded by the scene's seed.
    pub fn new(scene: Scene) -> Result<Self, WorldError> {
        let bank = WordBank::embedded()?;
        let intrinsics = camera::RGB;
        let people: Vec<Person> = scene
            .people
            .iter()
            .take(MAX_TRUTH_PEOPLE)
            .enumerate()
            .map(|(i, p)| Person::new(p, &scene, scene.seed.wrapping_add(1 + i as u64)))
            .collect();
        let mut prims = Vec::with_capacity(512);
        scene.static_primitives(&mut prims);
        let static_count = prims.len();
        Ok(Self {
            mics: Microphones::new(scene.seed ^ 0xA0D1_0000, ROOM_NOISE),
            tracker: Tracker::new(scene.seed ^ 0x7AC4_0000),
            renderer: Renderer::new(intrinsics),
            scene,
            people,
            bank,
            intrinsics,
            prims,
            static_count,
            said: [f64::NEG_INFINITY; MAX_TRUTH_PEOPLE],
            frame: 0,
        })
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The people.
    pub fn people(&self) -> &[Person] {
        &self.people
    }

    /// Draws the colour image (the default) or not ([`Renderer::set_colour`]).
    pub fn set_colour(&mut self, on: bool) {
        self.renderer.set_colour(on);
    }

    /// The renderer (its label and z images of the last frame).
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// Captures the frame at time `t_s` (seconds since the world began; the Kinect's frames are
    /// numbered from 0 at 30 Hz): moves the people on, renders, tracks, records the audio, and
    /// writes what was true into `truth`. `epoch_ns` maps the world's time onto the
    /// `CLOCK_MONOTONIC` of the frames' timestamps. No allocation.
    pub fn capture(
        &mut self,
        t_s: f64,
        epoch_ns: u64,
        body: &BodyView,
        request: Option<&TaskRequest>,
        frame: &mut KinectFrame,
        truth: &mut WorldTruth,
    ) {
        for p in &mut self.people {
            p.update(t_s, request);
        }
        // the scene's statics stay; the robot and the people are drawn anew
        self.prims.truncate(self.static_count);
        self.prims
            .extend_from_slice(&body.primitives[..body.primitive_count]);
        for (i, p) in self.people.iter().enumerate() {
            p.primitives(i as u8, &mut self.prims);
        }
        let index = self.frame;
        let mut images = Images {
            rgb: &mut frame.rgb,
            depth: &mut frame.depth,
        };
        self.renderer.render(
            &self.prims,
            &body.camera,
            &self.scene.lighting,
            self.scene.seed,
            index,
            &mut images,
        );
        self.tracker.observe(
            index,
            &self.people,
            &body.camera,
            &self.intrinsics,
            self.renderer.labels(),
            frame,
        );

        // words begin on the microphones at the sample of their start
        let camera_from_world = body.camera.inverse();
        for (i, p) in self.people.iter().enumerate() {
            if let Some(said) = p.saying()
                && said.started_s > self.said[i]
            {
                self.said[i] = said.started_s;
                let mouth = camera_from_world.transform_point3(said.mouth);
                let start = (said.started_s.max(0.0) * kinect::AUDIO_RATE_HZ as f64) as u64;
                self.mics.say(
                    &self.bank,
                    said.word,
                    usize::from(said.voice) % self.bank.voices().max(1),
                    mouth,
                    start,
                );
            }
        }
        self.mics.fill(index, &mut frame.audio);

        let stamp = epoch_ns + (t_s * 1e9) as u64;
        frame.device_rgb_timestamp = stamp;
        frame.device_depth_timestamp = stamp;
        frame.accel = body.accel.to_array();
        frame.tilt_deg = body.tilt_deg;
        frame.flags = kinect::flags::HAS_RGB | kinect::flags::HAS_DEPTH | kinect::flags::SIMULATED;

        self.fill_truth(t_s, epoch_ns, body, truth);
        self.frame += 1;
    }

    fn fill_truth(&self, t_s: f64, epoch_ns: u64, body: &BodyView, truth: &mut WorldTruth) {
        let camera_from_world = body.camera.inverse();
        truth.sim_time_ns = (t_s * 1e9) as u64;
        truth.seed = self.scene.seed;
        truth.object_count = self.scene.objects.len().min(MAX_TRUTH_OBJECTS) as u32;
        // every block's and every face's pixels, from the renderer's count per primitive (a
        // pass over the label image per frame cost 0.8 ms); a block past the truth's slots, or
        // a person past them, adds nothing
        let mut visible = [0u32; MAX_TRUTH_OBJECTS];
        let mut faces = [0u64; MAX_TRUTH_PEOPLE];
        let face = BodyPart::Face as u16;
        for (p, &n) in self.prims.iter().zip(self.renderer.visible_pixels()) {
            match p.label {
                Label::Object(i) => {
                    if let Some(v) = visible.get_mut(usize::from(i)) {
                        *v += n;
                    }
                }
                Label::Person(i, part) if part == face => {
                    if let Some(f) = faces.get_mut(usize::from(i)) {
                        *f += u64::from(n);
                    }
                }
                _ => {}
            }
        }
        for (i, (o, t)) in self
            .scene
            .objects
            .iter()
            .zip(truth.objects.iter_mut())
            .enumerate()
        {
            let c = camera_from_world.transform_point3(o.position);
            let pixel = self
                .intrinsics
                .project(c)
                .unwrap_or(glam::Vec2::splat(-1.0));
            *t = ObjectTruth {
                colour: o.colour.id(),
                shape: o.shape.id(),
                position: o.position.to_array(),
                rotation: glam::Quat::from_rotation_z(o.yaw).to_array(),
                size: o.size.to_array(),
                camera: c.to_array(),
                pixel: pixel.to_array(),
                visible_pixels: visible[i],
            };
        }
        truth.person_count = self.people.len().min(MAX_TRUTH_PEOPLE) as u32;
        for (i, (p, t)) in self.people.iter().zip(truth.people.iter_mut()).enumerate() {
            let expected = p.expected_face_pixels(&body.camera, &self.intrinsics);
            let face = face_visible(faces[i], expected);
            *t = p.truth(&body.camera, &self.intrinsics, face);
            // the person's times are the world's seconds; the frames' are CLOCK_MONOTONIC
            t.gesture_started_ns += epoch_ns;
            if t.answered_ns > 0 {
                t.answered_ns += epoch_ns;
            }
        }
        let m = body.camera;
        let cols = [
            m.matrix3.x_axis,
            m.matrix3.y_axis,
            m.matrix3.z_axis,
            m.translation,
        ];
        for (k, c) in cols.iter().enumerate() {
            truth.camera_pose[k * 3..k * 3 + 3].copy_from_slice(&c.to_array());
        }
        truth.robot_fallen = u32::from(body.status.fallen);
        truth.tilt_deg = body.tilt_deg;
    }
}

/// The whole world in one thread on simulated time: physics steps between 30 Hz frames.
pub struct World {
    physics: PhysicsSide,
    camera: CameraSide,
    frame: u64,
}

impl World {
    /// The world of `scene`.
    pub fn new(scene: Scene) -> Result<Self, WorldError> {
        let mut physics = PhysicsSide::new(&scene)?;
        physics.hold(&start_positions(&scene.robot.start_pose));
        Ok(Self {
            physics,
            camera: CameraSide::new(scene)?,
            frame: 0,
        })
    }

    /// The physics side (to command the servos directly, without a bus).
    pub fn physics(&mut self) -> &mut PhysicsSide {
        &mut self.physics
    }

    /// The camera side.
    pub fn camera(&self) -> &CameraSide {
        &self.camera
    }

    /// Steps the physics up to the next frame's time, then captures that frame.
    pub fn next_frame(
        &mut self,
        request: Option<&TaskRequest>,
        frame: &mut KinectFrame,
        truth: &mut WorldTruth,
    ) {
        let t = self.frame as f64 * kinect::FRAME_PERIOD_NS as f64 / 1e9;
        while (self.physics.body.sim_time_s()) < t {
            self.physics.step();
        }
        let view = self.physics.view();
        self.camera.capture(t, 0, &view, request, frame, truth);
        self.frame += 1;
    }
}
