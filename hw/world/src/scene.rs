//! The scene file: the room, the table and its blocks, the lighting, where the robot stands and
//! who sits across from it. TOML, merged over the embedded default (`scenes/default.toml`): a
//! table (section) in the file replaces the keys it names and keeps the default's others; an
//! array (`objects`, `people`) replaces the default's whole list. Unknown keys are refused with
//! their path; values are checked (see [`Scene::from_toml`]).
//!
//! The seed varies, uniformly within the `[jitter]` section's bounds, each block's position on the
//! table top and its yaw, and the lighting (ambient and directional levels, direction, colour
//! temperature). [`Scene::with_seed`] re-draws those variations for another seed, keeping the
//! rest (and any edit made to the public fields since).

use bica_shm_types::task::{Asker, Colour, Shape as BlockShape};
use bica_shm_types::world::{MAX_TRUTH_OBJECTS, MAX_TRUTH_PEOPLE};
use glam::{Affine3A, Quat, Vec2, Vec3};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Deserialize;

use crate::geometry::{Label, Lighting, Primitive, Shape};

/// The embedded default scene's text.
pub const DEFAULT_SCENE: &str = include_str!("../scenes/default.toml");

/// A scene file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// Not TOML at all.
    #[error("{origin}: not a TOML scene: {message}")]
    Syntax {
        /// The file's name (or what it came from).
        origin: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A key is unknown, missing or of the wrong type.
    #[error("{origin}: {path}: {message}")]
    Field {
        /// The file's name.
        origin: String,
        /// The key's path, e.g. `objects[2].colour`.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A value is out of its range or inconsistent with the rest of the scene.
    #[error("{origin}: {path}: {message}")]
    Invalid {
        /// The file's name.
        origin: String,
        /// The key's path.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// The room: a floor and four walls.
#[derive(Debug, Clone, PartialEq)]
pub struct Room {
    /// The floor's corner with the smallest x and y (world, m).
    pub min: Vec2,
    /// The opposite corner.
    pub max: Vec2,
    /// The walls' height (m).
    pub height: f32,
    /// The floor's colour (linear RGB).
    pub floor_rgb: Vec3,
    /// The walls' colour.
    pub wall_rgb: Vec3,
}

/// The small table between the robot and the child.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Centre of its top, x and y (world, m).
    pub centre: Vec2,
    /// Top's extent along x and y, and the top surface's height above the floor (m).
    pub size: Vec3,
    /// The top's thickness (m).
    pub top_thickness: f32,
    /// Its colour.
    pub rgb: Vec3,
}

impl Table {
    /// Height of the top surface above the floor.
    pub fn top_z(&self) -> f32 {
        self.size.z
    }

    /// Whether a point's x, y lies on the top (within `margin` of its edge, inside).
    pub fn contains_xy(&self, p: Vec2, margin: f32) -> bool {
        let d = (p - self.centre).abs();
        d.x <= self.size.x / 2.0 - margin && d.y <= self.size.y / 2.0 - margin
    }
}

/// One block on the table.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    /// Its colour's name.
    pub colour: Colour,
    /// Its shape.
    pub shape: BlockShape,
    /// Full extents along its own axes (m).
    pub size: Vec3,
    /// Its centre (world, m).
    pub position: Vec3,
    /// Rotation about the vertical (rad).
    pub yaw: f32,
    /// Its diffuse colour (linear RGB).
    pub rgb: Vec3,
}

impl SceneObject {
    /// World from the block's own frame.
    pub fn pose(&self) -> Affine3A {
        Affine3A::from_rotation_translation(Quat::from_rotation_z(self.yaw), self.position)
    }

    /// Radius of the circle that holds its footprint.
    pub fn footprint_radius(&self) -> f32 {
        Vec2::new(self.size.x, self.size.y).length() / 2.0
    }

    /// The solid it is drawn as.
    pub fn solid(&self) -> Shape {
        let half = self.size / 2.0;
        match self.shape {
            BlockShape::Cube | BlockShape::Brick => Shape::Cuboid { half },
            BlockShape::Cylinder => Shape::Cylinder {
                radius: half.x.min(half.y),
                half_height: half.z,
            },
            BlockShape::Prism => Shape::Prism { half },
            BlockShape::Sphere => Shape::Sphere {
                radius: half.x.min(half.y).min(half.z),
            },
        }
    }
}

/// The robot's start pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartPose {
    /// The official motion file's standing pose.
    Standing,
    /// Sitting.
    Sitting,
    /// Raw AX-12A goal positions for ids 1..18 (0..1023).
    Raw([u16; 18]),
}

/// Where the robot stands.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotPlacement {
    /// Its feet's centre, x and y (world, m).
    pub position: Vec2,
    /// Its heading about z (rad; 0 faces +x).
    pub yaw: f32,
    /// The height its feet stand at: the platform's top (0 = on the floor).
    pub floor_z: f32,
    /// The platform's footprint (x, y), centred on `position`.
    pub platform_size: Vec2,
    /// The servos' start pose.
    pub start_pose: StartPose,
    /// The Kinect's tilt at start, degrees (-27..27; negative looks down).
    pub kinect_tilt_deg: f32,
}

/// A person's part in the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The child who plays the games.
    Child,
    /// The teacher who, in the teacher condition, gives and demonstrates the commands.
    Teacher,
}

/// How a scripted person answers one request (a scene's `answers`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The asked gesture.
    Right,
    /// Another of the game's gestures (another object, another word).
    Wrong,
    /// Nothing: the request times out.
    Silent,
}

impl Outcome {
    /// Its name in a scene file.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Right => "right",
            Outcome::Wrong => "wrong",
            Outcome::Silent => "none",
        }
    }
}

/// Most entries a scene's `answers` script may hold.
pub const MAX_SCRIPTED_ANSWERS: usize = 1024;

/// Whose success rates and response times a person has (thesis Tables 4.2, 4.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Profile {
    /// The teacher's row of Table 4.2 (10/10).
    Teacher,
    /// The normal group.
    Normal,
    /// The ADHD group.
    Adhd,
}

/// A small chair.
#[derive(Debug, Clone, PartialEq)]
pub struct Chair {
    /// The seat's height above the floor (m).
    pub seat_height: f32,
    /// The seat's extent (depth along the person's facing, width).
    pub seat_size: Vec2,
    /// Its colour.
    pub rgb: Vec3,
}

/// One person in the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct PersonConfig {
    /// Child or teacher.
    pub role: Role,
    /// Their success rates and response times.
    pub profile: Profile,
    /// Their place (the chair's centre, or where they stand), x and y (world, m).
    pub position: Vec2,
    /// Their heading about z (rad; 0 faces +x). The file's default faces the robot.
    pub facing: f32,
    /// Sitting on the chair at the start.
    pub seated: bool,
    /// Who gives the commands in this scene (the thesis's two conditions): what a request whose
    /// asker id is unknown is taken for. A request's own asker decides otherwise.
    pub condition: Asker,
    /// Standing height (m).
    pub height_m: f32,
    /// Their chair, if they have one.
    pub chair: Option<Chair>,
    /// Their voice in the word bank (taken modulo the bank's voices); `None`: chosen by the seed.
    pub voice: Option<u8>,
    /// A script of outcomes: the n-th request they take is answered as its n-th entry, the
    /// last repeated. Empty: each outcome is drawn from the profile's success rate. Response
    /// times are drawn from the profile either way.
    pub answers: Vec<Outcome>,
}

/// What the seed varies, and how much (uniform within +- each).
#[derive(Debug, Clone, PartialEq)]
pub struct Jitter {
    /// Each block's x and y (m).
    pub object_position_m: f32,
    /// Each block's yaw (degrees).
    pub object_yaw_deg: f32,
    /// The ambient level.
    pub ambient: f32,
    /// The directional light's level.
    pub intensity: f32,
    /// The light's direction (degrees).
    pub light_direction_deg: f32,
    /// The colour temperature (K).
    pub colour_temperature_k: f32,
}

/// The variations the seed applied, so another seed can replace them.
#[derive(Debug, Clone, Default, PartialEq)]
struct Applied {
    objects: [(Vec2, f32); MAX_TRUTH_OBJECTS],
    ambient: f32,
    intensity: f32,
    direction: Quat,
    colour_temperature_k: f32,
}

/// A whole scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The seed (of the variations here, and of the people and sensors elsewhere).
    pub seed: u64,
    /// The room.
    pub room: Room,
    /// The table.
    pub table: Table,
    /// The blocks on it (at most [`MAX_TRUTH_OBJECTS`]).
    pub objects: Vec<SceneObject>,
    /// The light.
    pub lighting: Lighting,
    /// The robot.
    pub robot: RobotPlacement,
    /// The people (at most [`MAX_TRUTH_PEOPLE`]; the child first). A person's index here is the
    /// index in their labels.
    pub people: Vec<PersonConfig>,
    /// The seed's bounds.
    pub jitter: Jitter,
    applied: Applied,
}

// ---- the file's form -------------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileScene {
    seed: u64,
    room: FileRoom,
    table: FileTable,
    lighting: FileLighting,
    jitter: FileJitter,
    robot: FileRobot,
    objects: Vec<FileObject>,
    people: Vec<FilePerson>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRoom {
    min: [f32; 2],
    max: [f32; 2],
    height: f32,
    floor_rgb: [f32; 3],
    wall_rgb: [f32; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileTable {
    centre: [f32; 2],
    size: [f32; 3],
    top_thickness: f32,
    rgb: [f32; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLighting {
    ambient: f32,
    intensity: f32,
    direction: [f32; 3],
    colour_temperature_k: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileJitter {
    object_position_m: f32,
    object_yaw_deg: f32,
    ambient: f32,
    intensity: f32,
    light_direction_deg: f32,
    colour_temperature_k: f32,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum FileStartPose {
    Named(String),
    Raw([u16; 18]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRobot {
    position: [f32; 2],
    yaw_deg: f32,
    floor_z: f32,
    platform_size: [f32; 2],
    start_pose: FileStartPose,
    kinect_tilt_deg: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileObject {
    colour: String,
    shape: String,
    position: [f32; 2],
    #[serde(default)]
    yaw_deg: f32,
    #[serde(default)]
    size: Option<[f32; 3]>,
    #[serde(default)]
    rgb: Option<[f32; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileChair {
    #[serde(default = "default_seat_height")]
    seat_height: f32,
    #[serde(default = "default_seat_size")]
    seat_size: [f32; 2],
    #[serde(default = "default_chair_rgb")]
    rgb: [f32; 3],
}

fn default_seat_height() -> f32 {
    0.26
}
fn default_seat_size() -> [f32; 2] {
    [0.28, 0.30]
}
fn default_chair_rgb() -> [f32; 3] {
    [0.15, 0.35, 0.60]
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FilePerson {
    role: String,
    #[serde(default)]
    profile: Option<String>,
    position: [f32; 2],
    #[serde(default)]
    facing_deg: Option<f32>,
    #[serde(default)]
    seated: Option<bool>,
    #[serde(default)]
    condition: Option<String>,
    #[serde(default)]
    height_m: Option<f32>,
    #[serde(default)]
    chair: Option<FileChairOrBool>,
    #[serde(default)]
    voice: Option<u8>,
    #[serde(default)]
    answers: Vec<String>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum FileChairOrBool {
    Flag(bool),
    Chair(FileChair),
}

/// The linear RGB a colour name is drawn with, unless the file says otherwise.
pub fn colour_rgb(c: Colour) -> Vec3 {
    match c {
        Colour::Red => Vec3::new(0.75, 0.05, 0.04),
        Colour::Green => Vec3::new(0.05, 0.50, 0.10),
        Colour::Blue => Vec3::new(0.04, 0.14, 0.72),
        Colour::Yellow => Vec3::new(0.85, 0.70, 0.05),
        Colour::Orange => Vec3::new(0.90, 0.30, 0.02),
        Colour::Purple => Vec3::new(0.38, 0.07, 0.52),
    }
}

/// A block's full extents when the file gives none (Lego-Duplo-like, about 5 cm: 25-30 pixels
/// across at the table's 1 m).
pub fn default_size(shape: BlockShape) -> Vec3 {
    match shape {
        BlockShape::Cube => Vec3::splat(0.05),
        BlockShape::Brick => Vec3::new(0.08, 0.04, 0.04),
        BlockShape::Cylinder => Vec3::new(0.05, 0.05, 0.06),
        BlockShape::Prism => Vec3::new(0.06, 0.05, 0.05),
        BlockShape::Sphere => Vec3::splat(0.05),
    }
}

struct Check<'a> {
    origin: &'a str,
}

impl Check<'_> {
    fn fail<T>(
        &self,
        path: impl Into<String>,
        message: impl Into<String>,
    ) -> Result<T, SceneError> {
        Err(SceneError::Invalid {
            origin: self.origin.to_owned(),
            path: path.into(),
            message: message.into(),
        })
    }

    fn positive(&self, path: &str, v: f32) -> Result<f32, SceneError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            self.fail(
                path,
                format!("must be a positive number of metres, not {v}"),
            )
        }
    }

    fn finite(&self, path: &str, v: f32) -> Result<f32, SceneError> {
        if v.is_finite() {
            Ok(v)
        } else {
            self.fail(path, format!("must be a finite number, not {v}"))
        }
    }

    fn range(&self, path: &str, v: f32, lo: f32, hi: f32) -> Result<f32, SceneError> {
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            self.fail(path, format!("{v} is outside {lo}..{hi}"))
        }
    }

    fn rgb(&self, path: &str, v: [f32; 3]) -> Result<Vec3, SceneError> {
        if v.iter().all(|c| c.is_finite() && (0.0..=1.0).contains(c)) {
            Ok(Vec3::from(v))
        } else {
            self.fail(path, format!("{v:?}: colour components are 0..1"))
        }
    }

    fn xy(&self, path: &str, v: [f32; 2]) -> Result<Vec2, SceneError> {
        for (i, c) in v.iter().enumerate() {
            self.finite(&format!("{path}[{i}]"), *c)?;
        }
        Ok(Vec2::from(v))
    }
}

/// Merges `over` into `base`: tables key by key, anything else replaced.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

impl Scene {
    /// The embedded default scene (`hw/world/scenes/default.toml`).
    pub fn embedded() -> Scene {
        match Scene::from_toml("scenes/default.toml", "") {
            Ok(s) => s,
            // the embedded file is checked by this crate's tests
            Err(e) => unreachable!("the embedded scene is invalid: {e}"),
        }
    }

    /// Reads a scene file from its text, merged over the embedded default (see the module's
    /// documentation); `origin` names it in errors.
    ///
    /// Checked: sizes and heights positive; colours and shapes from the vocabulary
    /// ([`Colour`], [`BlockShape`]); each block's footprint on the table top and apart from the
    /// others (by the jitter's margin); at most 8 blocks, at most 2 people (at most one child,
    /// listed first, and one teacher); people, table and robot inside the room; lighting levels
    /// 0..1, a non-zero direction, 1500-12000 K; the Kinect's tilt within -27..27 degrees; raw
    /// start positions 0..1023; a child's height 0.9-1.3 m, an adult's 1.4-2.0 m.
    pub fn from_toml(origin: &str, text: &str) -> Result<Scene, SceneError> {
        let syntax = |e: toml::de::Error| SceneError::Syntax {
            origin: origin.to_owned(),
            message: e.to_string().trim_end().to_owned(),
        };
        let mut merged: toml::Table = toml::from_str(DEFAULT_SCENE).map_err(syntax)?;
        let file: toml::Table = toml::from_str(text).map_err(syntax)?;
        merge(&mut merged, file);
        let raw: FileScene =
            serde_path_to_error::deserialize(toml::Value::Table(merged)).map_err(|e| {
                SceneError::Field {
                    origin: origin.to_owned(),
                    path: e.path().to_string(),
                    // toml appends the key again on a second line: the path says it already
                    message: e
                        .inner()
                        .to_string()
                        .lines()
                        .next()
                        .unwrap_or_default()
                        .to_owned(),
                }
            })?;
        let scene = Self::check(origin, raw)?;
        let seed = scene.seed;
        Ok(scene.with_seed(seed))
    }

    fn check(origin: &str, f: FileScene) -> Result<Scene, SceneError> {
        let c = Check { origin };
        // room
        let room = Room {
            min: c.xy("room.min", f.room.min)?,
            max: c.xy("room.max", f.room.max)?,
            height: c.positive("room.height", f.room.height)?,
            floor_rgb: c.rgb("room.floor_rgb", f.room.floor_rgb)?,
            wall_rgb: c.rgb("room.wall_rgb", f.room.wall_rgb)?,
        };
        if room.max.x - room.min.x < 1.0 || room.max.y - room.min.y < 1.0 {
            return c.fail(
                "room.max",
                "the room must be at least 1 m each way (max > min)",
            );
        }
        let inside = |p: Vec2, margin: f32| {
            p.x >= room.min.x + margin
                && p.y >= room.min.y + margin
                && p.x <= room.max.x - margin
                && p.y <= room.max.y - margin
        };
        // table
        let size = f.table.size;
        for (i, v) in size.iter().enumerate() {
            c.positive(&format!("table.size[{i}]"), *v)?;
        }
        let table = Table {
            centre: c.xy("table.centre", f.table.centre)?,
            size: Vec3::from(size),
            top_thickness: c.positive("table.top_thickness", f.table.top_thickness)?,
            rgb: c.rgb("table.rgb", f.table.rgb)?,
        };
        if table.top_thickness >= table.size.z {
            return c.fail("table.top_thickness", "thicker than the table is high");
        }
        let half = Vec2::new(table.size.x, table.size.y) / 2.0;
        if !inside(table.centre - half, 0.0) || !inside(table.centre + half, 0.0) {
            return c.fail("table.centre", "the table does not fit inside the room");
        }
        // lighting
        let dir = Vec3::from(f.lighting.direction);
        if !dir.is_finite() || dir.length() < 1e-3 {
            return c.fail("lighting.direction", "must be a non-zero vector");
        }
        let lighting = Lighting {
            ambient: c.range("lighting.ambient", f.lighting.ambient, 0.0, 1.0)?,
            intensity: c.range("lighting.intensity", f.lighting.intensity, 0.0, 1.0)?,
            direction: dir.normalize(),
            colour_temperature_k: c.range(
                "lighting.colour_temperature_k",
                f.lighting.colour_temperature_k,
                1500.0,
                12000.0,
            )?,
        };
        let j = &f.jitter;
        let jitter = Jitter {
            object_position_m: c.range(
                "jitter.object_position_m",
                j.object_position_m,
                0.0,
                0.1,
            )?,
            object_yaw_deg: c.range("jitter.object_yaw_deg", j.object_yaw_deg, 0.0, 180.0)?,
            ambient: c.range("jitter.ambient", j.ambient, 0.0, 0.5)?,
            intensity: c.range("jitter.intensity", j.intensity, 0.0, 0.5)?,
            light_direction_deg: c.range(
                "jitter.light_direction_deg",
                j.light_direction_deg,
                0.0,
                45.0,
            )?,
            colour_temperature_k: c.range(
                "jitter.colour_temperature_k",
                j.colour_temperature_k,
                0.0,
                3000.0,
            )?,
        };
        // robot
        let r = &f.robot;
        let start_pose = match &r.start_pose {
            FileStartPose::Named(n) if n == "standing" => StartPose::Standing,
            FileStartPose::Named(n) if n == "sitting" => StartPose::Sitting,
            FileStartPose::Named(n) => {
                return c.fail(
                    "robot.start_pose",
                    format!("unknown pose {n:?}: standing, sitting or 18 raw positions"),
                );
            }
            FileStartPose::Raw(p) => {
                if let Some(i) = p.iter().position(|v| *v > 1023) {
                    return c.fail(
                        format!("robot.start_pose[{i}]"),
                        format!("{} is beyond the AX-12A's 0..1023", p[i]),
                    );
                }
                StartPose::Raw(*p)
            }
        };
        let robot = RobotPlacement {
            position: c.xy("robot.position", r.position)?,
            yaw: c.finite("robot.yaw_deg", r.yaw_deg)?.to_radians(),
            floor_z: c.range("robot.floor_z", r.floor_z, 0.0, 1.5)?,
            platform_size: Vec2::new(
                c.positive("robot.platform_size[0]", r.platform_size[0])?,
                c.positive("robot.platform_size[1]", r.platform_size[1])?,
            ),
            start_pose,
            kinect_tilt_deg: c.range("robot.kinect_tilt_deg", r.kinect_tilt_deg, -27.0, 27.0)?,
        };
        if !inside(robot.position, 0.1) {
            return c.fail("robot.position", "outside the room");
        }
        // objects
        if f.objects.len() > MAX_TRUTH_OBJECTS {
            return c.fail(
                "objects",
                format!("{} blocks: at most {MAX_TRUTH_OBJECTS}", f.objects.len()),
            );
        }
        let mut objects = Vec::with_capacity(f.objects.len());
        for (i, o) in f.objects.iter().enumerate() {
            let path = format!("objects[{i}]");
            let Some(colour) = Colour::from_name(&o.colour) else {
                let names: Vec<_> = Colour::ALL.iter().map(|c| c.name()).collect();
                return c.fail(
                    format!("{path}.colour"),
                    format!(
                        "unknown colour {:?} (one of {})",
                        o.colour,
                        names.join(", ")
                    ),
                );
            };
            let Some(shape) = BlockShape::from_name(&o.shape) else {
                let names: Vec<_> = BlockShape::ALL.iter().map(|c| c.name()).collect();
                return c.fail(
                    format!("{path}.shape"),
                    format!("unknown shape {:?} (one of {})", o.shape, names.join(", ")),
                );
            };
            let size = match o.size {
                Some(s) => {
                    for (k, v) in s.iter().enumerate() {
                        c.range(&format!("{path}.size[{k}]"), *v, 0.005, 0.3)?;
                    }
                    Vec3::from(s)
                }
                None => default_size(shape),
            };
            let rgb = match o.rgb {
                Some(v) => c.rgb(&format!("{path}.rgb"), v)?,
                None => colour_rgb(colour),
            };
            let xy = c.xy(&format!("{path}.position"), o.position)?;
            let obj = SceneObject {
                colour,
                shape,
                size,
                position: Vec3::new(xy.x, xy.y, table.top_z() + size.z / 2.0),
                yaw: c
                    .finite(&format!("{path}.yaw_deg"), o.yaw_deg)?
                    .to_radians(),
                rgb,
            };
            // the whole footprint, moved as far as the jitter may move it, stays on the top
            if !footprint_on_table(&obj, &table, jitter.object_position_m) {
                return c.fail(
                    format!("{path}.position"),
                    format!(
                        "[{}, {}]: the block is not on the table top ({:.2}..{:.2} x {:.2}..{:.2})",
                        xy.x,
                        xy.y,
                        table.centre.x - table.size.x / 2.0,
                        table.centre.x + table.size.x / 2.0,
                        table.centre.y - table.size.y / 2.0,
                        table.centre.y + table.size.y / 2.0,
                    ),
                );
            }
            for (k, other) in objects.iter().enumerate() {
                let other: &SceneObject = other;
                let gap = (obj.position.truncate() - other.position.truncate()).length()
                    - obj.footprint_radius()
                    - other.footprint_radius()
                    - 2.0 * jitter.object_position_m;
                if gap < 0.0 {
                    return c.fail(format!("{path}.position"), format!("overlaps objects[{k}]"));
                }
            }
            objects.push(obj);
        }
        // people
        if f.people.len() > MAX_TRUTH_PEOPLE {
            return c.fail(
                "people",
                format!("{} people: at most {MAX_TRUTH_PEOPLE}", f.people.len()),
            );
        }
        let mut people: Vec<PersonConfig> = Vec::with_capacity(f.people.len());
        for (i, p) in f.people.iter().enumerate() {
            let path = format!("people[{i}]");
            let role = match p.role.as_str() {
                "child" => Role::Child,
                "teacher" => Role::Teacher,
                other => {
                    return c.fail(
                        format!("{path}.role"),
                        format!("unknown role {other:?} (child or teacher)"),
                    );
                }
            };
            if people.iter().any(|q| q.role == role) {
                return c.fail(format!("{path}.role"), "at most one child and one teacher");
            }
            if role == Role::Child && i != 0 {
                return c.fail(format!("{path}.role"), "the child comes first in people");
            }
            let profile = match p.profile.as_deref() {
                None if role == Role::Teacher => Profile::Teacher,
                None => Profile::Normal,
                Some("teacher") => Profile::Teacher,
                Some("normal") => Profile::Normal,
                Some("adhd") => Profile::Adhd,
                Some(other) => {
                    return c.fail(
                        format!("{path}.profile"),
                        format!("unknown profile {other:?} (teacher, normal or adhd)"),
                    );
                }
            };
            let condition = match p.condition.as_deref() {
                None => Asker::Robot,
                Some(n) => match Asker::from_name(n) {
                    Some(a) => a,
                    None => {
                        return c.fail(
                            format!("{path}.condition"),
                            format!("unknown condition {n:?} (teacher or robot)"),
                        );
                    }
                },
            };
            let position = c.xy(&format!("{path}.position"), p.position)?;
            if !inside(position, 0.2) {
                return c.fail(format!("{path}.position"), "outside the room");
            }
            let facing = match p.facing_deg {
                Some(d) => c.finite(&format!("{path}.facing_deg"), d)?.to_radians(),
                None => {
                    let to = robot.position - position;
                    to.y.atan2(to.x)
                }
            };
            let (lo, hi, default_h) = match role {
                Role::Child => (0.9, 1.3, 1.10),
                Role::Teacher => (1.4, 2.0, 1.65),
            };
            let height_m = c.range(
                &format!("{path}.height_m"),
                p.height_m.unwrap_or(default_h),
                lo,
                hi,
            )?;
            let chair = match &p.chair {
                None => (role == Role::Child).then(default_chair),
                Some(FileChairOrBool::Flag(true)) => Some(default_chair()),
                Some(FileChairOrBool::Flag(false)) => None,
                Some(FileChairOrBool::Chair(ch)) => Some(Chair {
                    seat_height: c.range(
                        &format!("{path}.chair.seat_height"),
                        ch.seat_height,
                        0.15,
                        0.6,
                    )?,
                    seat_size: Vec2::new(
                        c.range(
                            &format!("{path}.chair.seat_size[0]"),
                            ch.seat_size[0],
                            0.15,
                            0.6,
                        )?,
                        c.range(
                            &format!("{path}.chair.seat_size[1]"),
                            ch.seat_size[1],
                            0.15,
                            0.6,
                        )?,
                    ),
                    rgb: c.rgb(&format!("{path}.chair.rgb"), ch.rgb)?,
                }),
            };
            let seated = p.seated.unwrap_or(chair.is_some());
            if seated && chair.is_none() {
                return c.fail(format!("{path}.seated"), "seated without a chair");
            }
            if table.contains_xy(position, -0.25) {
                return c.fail(
                    format!("{path}.position"),
                    "too close to the table (keep 0.25 m from its edge)",
                );
            }
            if p.answers.len() > MAX_SCRIPTED_ANSWERS {
                return c.fail(
                    format!("{path}.answers"),
                    format!(
                        "{} entries (at most {MAX_SCRIPTED_ANSWERS}; the last one repeats)",
                        p.answers.len()
                    ),
                );
            }
            let mut answers = Vec::with_capacity(p.answers.len());
            for (k, a) in p.answers.iter().enumerate() {
                match [Outcome::Right, Outcome::Wrong, Outcome::Silent]
                    .into_iter()
                    .find(|o| o.name() == a)
                {
                    Some(o) => answers.push(o),
                    None => {
                        return c.fail(
                            format!("{path}.answers[{k}]"),
                            format!("unknown outcome {a:?} (right, wrong or none)"),
                        );
                    }
                }
            }
            people.push(PersonConfig {
                role,
                profile,
                position,
                facing,
                seated,
                condition,
                height_m,
                chair,
                voice: p.voice,
                answers,
            });
        }
        Ok(Scene {
            seed: f.seed,
            room,
            table,
            objects,
            lighting,
            robot,
            people,
            jitter,
            applied: Applied {
                direction: Quat::IDENTITY,
                ..Applied::default()
            },
        })
    }

    /// The same scene under another seed: the block positions and yaws and the lighting are
    /// varied anew (within [`Scene::jitter`]) around the values before the previous seed's
    /// variation.
    pub fn with_seed(mut self, seed: u64) -> Scene {
        // undo the previous variation
        let old = std::mem::take(&mut self.applied);
        for (o, (dxy, dyaw)) in self.objects.iter_mut().zip(old.objects.iter()) {
            o.position.x -= dxy.x;
            o.position.y -= dxy.y;
            o.yaw -= dyaw;
        }
        self.lighting.ambient -= old.ambient;
        self.lighting.intensity -= old.intensity;
        self.lighting.colour_temperature_k -= old.colour_temperature_k;
        self.lighting.direction = (old.direction.inverse() * self.lighting.direction).normalize();

        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5CE4_E5EE_D000_0001);
        let j = self.jitter.clone();
        let mut u = |a: f32| {
            if a > 0.0 {
                rng.random_range(-a..=a)
            } else {
                0.0
            }
        };
        let mut applied = Applied {
            direction: Quat::IDENTITY,
            ..Applied::default()
        };
        for (i, o) in self.objects.iter_mut().enumerate() {
            let d = Vec2::new(u(j.object_position_m), u(j.object_position_m));
            let dyaw = u(j.object_yaw_deg).to_radians();
            o.position.x += d.x;
            o.position.y += d.y;
            o.yaw += dyaw;
            applied.objects[i] = (d, dyaw);
        }
        let l = &mut self.lighting;
        let da = u(j.ambient).clamp(-l.ambient, 1.0 - l.ambient);
        let di = u(j.intensity).clamp(-l.intensity, 1.0 - l.intensity);
        let dk = u(j.colour_temperature_k);
        let axis = Vec3::new(u(1.0), u(1.0), u(1.0));
        let angle = u(j.light_direction_deg).to_radians();
        let q = if axis.length() > 1e-3 {
            Quat::from_axis_angle(axis.normalize(), angle)
        } else {
            Quat::IDENTITY
        };
        l.ambient += da;
        l.intensity += di;
        l.colour_temperature_k += dk;
        l.direction = (q * l.direction).normalize();
        applied.ambient = da;
        applied.intensity = di;
        applied.colour_temperature_k = dk;
        applied.direction = q;
        self.applied = applied;
        self.seed = seed;
        self
    }

    /// Floor, walls, table, chairs, the robot's platform and the blocks, appended to `out`
    /// (labels: Room for the room, chairs and platform; Table; Object(i)).
    pub fn static_primitives(&self, out: &mut Vec<Primitive>) {
        let r = &self.room;
        let t = 0.05; // walls' and floor's thickness
        let mid = (r.min + r.max) / 2.0;
        let ext = r.max - r.min;
        let mut cuboid = |centre: Vec3, half: Vec3, yaw: f32, colour: Vec3, label: Label| {
            out.push(Primitive {
                shape: Shape::Cuboid { half },
                pose: Affine3A::from_rotation_translation(Quat::from_rotation_z(yaw), centre),
                colour,
                label,
            });
        };
        cuboid(
            mid.extend(-t / 2.0),
            Vec3::new(ext.x / 2.0, ext.y / 2.0, t / 2.0),
            0.0,
            r.floor_rgb,
            Label::Room,
        );
        let h = r.height / 2.0;
        for (centre, half) in [
            (
                Vec2::new(r.min.x - t / 2.0, mid.y),
                Vec2::new(t / 2.0, ext.y / 2.0 + t),
            ),
            (
                Vec2::new(r.max.x + t / 2.0, mid.y),
                Vec2::new(t / 2.0, ext.y / 2.0 + t),
            ),
            (
                Vec2::new(mid.x, r.min.y - t / 2.0),
                Vec2::new(ext.x / 2.0, t / 2.0),
            ),
            (
                Vec2::new(mid.x, r.max.y + t / 2.0),
                Vec2::new(ext.x / 2.0, t / 2.0),
            ),
        ] {
            cuboid(
                centre.extend(h),
                half.extend(h),
                0.0,
                r.wall_rgb,
                Label::Room,
            );
        }
        // the table: its top and four legs
        let tb = &self.table;
        let top = tb.top_z();
        cuboid(
            tb.centre.extend(top - tb.top_thickness / 2.0),
            Vec3::new(tb.size.x / 2.0, tb.size.y / 2.0, tb.top_thickness / 2.0),
            0.0,
            tb.rgb,
            Label::Table,
        );
        let leg = 0.02;
        let leg_h = (top - tb.top_thickness) / 2.0;
        for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
            let c = tb.centre
                + Vec2::new(
                    sx * (tb.size.x / 2.0 - 2.0 * leg),
                    sy * (tb.size.y / 2.0 - 2.0 * leg),
                );
            cuboid(
                c.extend(leg_h),
                Vec3::new(leg, leg, leg_h),
                0.0,
                tb.rgb * 0.8,
                Label::Table,
            );
        }
        // the robot's platform
        let rb = &self.robot;
        if rb.floor_z > 0.0 {
            cuboid(
                rb.position.extend(rb.floor_z / 2.0),
                (rb.platform_size / 2.0).extend(rb.floor_z / 2.0),
                rb.yaw,
                Vec3::new(0.30, 0.30, 0.33),
                Label::Room,
            );
        }
        // chairs: a seat, a back behind the sitter, four legs
        for p in &self.people {
            let Some(ch) = &p.chair else { continue };
            let rot = Quat::from_rotation_z(p.facing);
            let at = |x: f32, y: f32, z: f32| p.position.extend(0.0) + rot * Vec3::new(x, y, z);
            let seat_t = 0.02;
            let (d, w) = (ch.seat_size.x / 2.0, ch.seat_size.y / 2.0);
            cuboid(
                at(0.0, 0.0, ch.seat_height - seat_t / 2.0),
                Vec3::new(d, w, seat_t / 2.0),
                p.facing,
                ch.rgb,
                Label::Room,
            );
            let back_h = 0.25 * p.height_m / 1.1;
            cuboid(
                at(-d - 0.01, 0.0, ch.seat_height + back_h / 2.0 + 0.05),
                Vec3::new(0.01, w, back_h / 2.0),
                p.facing,
                ch.rgb,
                Label::Room,
            );
            let lh = (ch.seat_height - seat_t) / 2.0;
            for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
                cuboid(
                    at(sx * (d - 0.015), sy * (w - 0.015), lh),
                    Vec3::new(0.012, 0.012, lh),
                    p.facing,
                    ch.rgb * 0.7,
                    Label::Room,
                );
            }
        }
        // the blocks
        for (i, o) in self.objects.iter().enumerate() {
            let mut pose = o.pose();
            if o.shape == BlockShape::Cylinder || o.shape == BlockShape::Sphere {
                // round solids: a yaw changes nothing but keep the pose for the truth
                pose =
                    Affine3A::from_rotation_translation(Quat::from_rotation_z(o.yaw), o.position);
            }
            out.push(Primitive {
                shape: o.solid(),
                pose,
                colour: o.rgb,
                label: Label::Object(i as u8),
            });
        }
    }
}

fn default_chair() -> Chair {
    Chair {
        seat_height: default_seat_height(),
        seat_size: Vec2::from(default_seat_size()),
        rgb: Vec3::from(default_chair_rgb()),
    }
}

/// Whether a block's footprint, moved by up to `margin` each way, lies on the table top.
fn footprint_on_table(o: &SceneObject, t: &Table, margin: f32) -> bool {
    let rot = Quat::from_rotation_z(o.yaw);
    let h = o.size / 2.0;
    [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
        .iter()
        .all(|(sx, sy)| {
            let c = o.position + rot * Vec3::new(sx * h.x, sy * h.y, 0.0);
            t.contains_xy(c.truncate(), margin)
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        Scene::from_toml("test.toml", text).unwrap_err().to_string()
    }

    #[test]
    fn the_embedded_scene_is_valid_and_as_documented() {
        let s = Scene::embedded();
        assert_eq!(s.objects.len(), 4);
        assert_eq!(s.people.len(), 1);
        assert_eq!(s.people[0].role, Role::Child);
        assert!(s.people[0].seated && s.people[0].chair.is_some());
        // the child faces the robot
        assert!((s.people[0].facing.abs() - std::f32::consts::PI).abs() < 1e-5);
        // blocks at 0.8 m or more from a camera about 0.78 m up over the robot's feet
        let cam = Vec3::new(0.03, 0.0, s.robot.floor_z + 0.38);
        for o in &s.objects {
            let d = (o.position - cam).length();
            assert!(d > 0.85, "{o:?} at {d} m");
            assert!(footprint_on_table(o, &s.table, 0.0));
            assert!((o.position.z - (s.table.top_z() + o.size.z / 2.0)).abs() < 1e-6);
        }
        let mut prims = Vec::new();
        s.static_primitives(&mut prims);
        let objects = prims
            .iter()
            .filter(|p| matches!(p.label, Label::Object(_)))
            .count();
        assert_eq!(objects, 4);
        assert!(prims.iter().any(|p| p.label == Label::Table));
    }

    #[test]
    fn an_unknown_key_is_refused_with_its_path() {
        let e = err("[table]\ncolour = [1, 0, 0]\n");
        assert!(e.contains("table") && e.contains("colour"), "{e}");
        let e = err(
            "[[objects]]\ncolour = \"red\"\nshape = \"cube\"\nposition = [1.0, 0.0]\nmass = 1\n",
        );
        assert!(e.contains("objects[0]") && e.contains("mass"), "{e}");
        let e = err("sed = 4\n");
        assert!(e.contains("sed"), "{e}");
    }

    #[test]
    fn a_block_off_the_table_is_refused() {
        let e = err("[[objects]]\ncolour = \"red\"\nshape = \"cube\"\nposition = [1.5, 0.0]\n");
        assert!(
            e.contains("objects[0].position") && e.contains("not on the table"),
            "{e}"
        );
        // overhanging the edge by a centimetre is off too
        let e = err("[[objects]]\ncolour = \"red\"\nshape = \"cube\"\nposition = [1.28, 0.0]\n");
        assert!(e.contains("objects[0].position"), "{e}");
        let ok = Scene::from_toml(
            "t",
            "[[objects]]\ncolour = \"red\"\nshape = \"cube\"\nposition = [1.25, 0.0]\n",
        );
        assert!(ok.is_ok(), "{ok:?}");
    }

    #[test]
    fn bad_values_name_their_key() {
        let e = err("[[objects]]\ncolour = \"magenta\"\nshape = \"cube\"\nposition = [1.0, 0.0]\n");
        assert!(
            e.contains("objects[0].colour") && e.contains("magenta"),
            "{e}"
        );
        let e = err("[[objects]]\ncolour = \"red\"\nshape = \"pyramid\"\nposition = [1.0, 0.0]\n");
        assert!(e.contains("objects[0].shape"), "{e}");
        let e = err("[table]\nsize = [0.5, -0.6, 0.5]\n");
        assert!(e.contains("table.size[1]"), "{e}");
        let e = err("[robot]\nkinect_tilt_deg = 40\n");
        assert!(e.contains("robot.kinect_tilt_deg"), "{e}");
        let e = err("[lighting]\nambient = \"bright\"\n");
        assert!(e.contains("lighting.ambient"), "{e}");
        let e = err("[robot]\nstart_pose = \"dancing\"\n");
        assert!(e.contains("robot.start_pose"), "{e}");
        let mut nine = String::new();
        for i in 0..9 {
            nine += &format!(
                "[[objects]]\ncolour = \"red\"\nshape = \"cube\"\nposition = [{}, 0.0]\n",
                0.9 + 0.02 * i as f32
            );
        }
        assert!(err(&nine).contains("at most 8"));
        let e = err(
            "[[objects]]\ncolour = \"red\"\nshape = \"cube\"\nposition = [1.0, 0.0]\n[[objects]]\ncolour = \"blue\"\nshape = \"cube\"\nposition = [1.03, 0.0]\n",
        );
        assert!(
            e.contains("objects[1].position") && e.contains("overlaps"),
            "{e}"
        );
        let three = "[[people]]\nrole = \"child\"\nposition = [1.8, 0]\n[[people]]\nrole = \"teacher\"\nposition = [1.3, -0.9]\n[[people]]\nrole = \"teacher\"\nposition = [1.3, 0.9]\n";
        assert!(err(three).contains("at most 2"));
        let e = err("[[people]]\nrole = \"child\"\nposition = [1.8, 0]\nprofile = \"sleepy\"\n");
        assert!(e.contains("people[0].profile"), "{e}");
        let e = err("[[people]]\nrole = \"teacher\"\nposition = [1.3, -0.9]\nseated = true\n");
        assert!(e.contains("people[0].seated"), "{e}");
        assert!(err("seed = [").contains("not a TOML scene"));
        let e = err(
            "[[people]]\nrole = \"child\"\nposition = [1.8, 0]\nanswers = [\"right\", \"maybe\"]\n",
        );
        assert!(
            e.contains("people[0].answers[1]") && e.contains("maybe"),
            "{e}"
        );
    }

    #[test]
    fn a_script_of_answers_is_read_in_order() {
        let s = Scene::from_toml(
            "t",
            "[[people]]\nrole = \"child\"\nposition = [1.8, 0]\n\
             answers = [\"right\", \"wrong\", \"none\", \"right\"]\n",
        )
        .unwrap();
        use Outcome::*;
        assert_eq!(s.people[0].answers, [Right, Wrong, Silent, Right]);
        assert!(Scene::embedded().people[0].answers.is_empty());
    }

    #[test]
    fn a_file_is_merged_over_the_default() {
        let s = Scene::from_toml("t", "[table]\nrgb = [0.1, 0.2, 0.3]\n").unwrap();
        let d = Scene::embedded();
        assert_eq!(s.table.rgb, Vec3::new(0.1, 0.2, 0.3));
        assert_eq!(s.table.size, d.table.size);
        assert_eq!(s.objects, d.objects);
        let two = Scene::from_toml(
            "t",
            "[[people]]\nrole = \"child\"\nprofile = \"adhd\"\nposition = [1.8, 0]\n\
             [[people]]\nrole = \"teacher\"\nposition = [1.3, -0.9]\ncondition = \"teacher\"\n",
        )
        .unwrap();
        assert_eq!(two.people.len(), 2);
        assert_eq!(two.people[0].profile, Profile::Adhd);
        assert_eq!(two.people[1].profile, Profile::Teacher);
        assert!(!two.people[1].seated && two.people[1].chair.is_none());
    }

    #[test]
    fn the_seed_varies_placement_and_light_within_bounds_and_repeats() {
        let a = Scene::embedded().with_seed(7);
        let b = Scene::embedded().with_seed(7);
        let c = Scene::embedded().with_seed(8);
        assert_eq!(a, b);
        assert_ne!(a.objects[0].position, c.objects[0].position);
        assert_ne!(a.lighting, c.lighting);
        // re-seeding returns to the same variation, whatever came before
        assert_eq!(
            c.clone().with_seed(7).objects[0].position,
            a.objects[0].position
        );
        let base =
            Scene::from_toml("t", "[jitter]\nobject_position_m = 0\nobject_yaw_deg = 0\n").unwrap();
        for seed in 0..50 {
            let s = Scene::embedded().with_seed(seed);
            for (o, n) in s.objects.iter().zip(&base.objects) {
                let d = (o.position - n.position).abs();
                assert!(d.x <= 0.0101 && d.y <= 0.0101 && d.z == 0.0, "{d}");
                assert!((o.yaw - n.yaw).abs() <= 8f32.to_radians() + 1e-5);
                assert!(footprint_on_table(o, &s.table, 0.0));
            }
            assert!((s.lighting.ambient - 0.35).abs() <= 0.0401);
            assert!((s.lighting.direction.length() - 1.0).abs() < 1e-5);
        }
    }
}
