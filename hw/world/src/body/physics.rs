//! The Bioloid in rapier3d: one dynamic rigid body per link, one impulse revolute joint per
//! servo (cheaper than multibody joints for this tree), each joint's motor set up every step by
//! the AX-12A model ([`super::actuator`]), on a floor with friction under gravity.
//!
//! Links do not collide with each other (only with the world): the folded poses of the motion
//! file (knees at the servo's end) bring neighbouring brackets together, which the real frames
//! clear by millimetres the boxes do not model.

use bica_hw::dynamixel::drive::{JointSense, MotorCommand};
use bica_hw::dynamixel::virtual_servo::STANDING;
use glam::{Affine3A, Mat3, Quat, Vec2, Vec3};
use rapier3d::prelude::*;

use super::BodyError;
use super::actuator::Actuator;
use super::description::RobotDescription;
use crate::geometry::{Label, Primitive, Shape};
use bica_hw::units::{self, units_to_rad};

/// Where and how the robot starts.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyConfig {
    /// The floor's (or tabletop's) height, m.
    pub floor_z: f32,
    /// Where the torso stands, world x-y, m.
    pub position: Vec2,
    /// Which way it faces, radians about z (0: +x).
    pub yaw: f32,
    /// The servos' start positions by ID (index = ID - 1), raw units.
    pub start: [u16; 18],
    /// The physics step, s.
    pub dt_s: f32,
    /// Friction of the feet (and every link) on the floor.
    pub friction: f32,
    /// The solver's substeps per step (rapier's `num_solver_iterations`).
    pub solver_iterations: usize,
    /// Velocity iterations per substep (rapier's `num_internal_pgs_iterations`): the motors
    /// hold the chain's load only when the solver converges along the 19 links.
    pub pgs_iterations: usize,
}

impl Default for BodyConfig {
    fn default() -> Self {
        Self {
            floor_z: 0.0,
            position: Vec2::ZERO,
            yaw: 0.0,
            start: STANDING,
            dt_s: 1.0 / 400.0,
            friction: 0.8,
            solver_iterations: 4,
            pgs_iterations: 8,
        }
    }
}

/// How the robot is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyStatus {
    /// Fallen: the torso more than 60 degrees from upright, or the head below the hips.
    pub fallen: bool,
    /// How many times it has fallen (each fall counted once, until it is up again).
    pub falls: u32,
    /// The torso's tilt from upright (its z axis from the world's), degrees.
    pub torso_tilt_deg: f32,
    /// The torso frame's origin above the floor, m.
    pub torso_height_m: f32,
    /// The torso frame's origin, world.
    pub torso_position: Vec3,
}

/// The torso's tilt beyond which the robot has fallen, degrees.
pub const FALLEN_TILT_DEG: f32 = 60.0;

const ROBOT: Group = Group::GROUP_1;
const WORLD: Group = Group::GROUP_2;

/// The robot's body in its physics world.
pub struct Body {
    world: PhysicsWorld,
    desc: RobotDescription,
    links: Vec<RigidBodyHandle>,
    joints: [ImpulseJointHandle; 18],
    /// Each joint's frame on the parent and on the child (rotation part, x along the axis).
    frame1: [Quat; 18],
    frame2: [Quat; 18],
    actuators: [Actuator; 18],
    torque_on: [bool; 18],
    dt_s: f32,
    steps: u64,
    floor_z: f32,
    fallen: bool,
    falls: u32,
    torso_velocity: Vec3,
    torso_acceleration: Vec3,
    /// The torso frame from the Kinect's skeleton frame (tilt 0).
    kinect: Affine3A,
    /// The point in the torso frame that counts as the head.
    head: Vec3,
}

fn pose(a: &Affine3A) -> Pose {
    let (_, r, t) = a.to_scale_rotation_translation();
    Pose::from_parts(t, r)
}

fn affine(p: &Pose) -> Affine3A {
    Affine3A::from_rotation_translation(p.rotation, p.translation)
}

/// The points that bound a shape, its own frame (a box's corners; round shapes' bounding box).
fn corners(shape: &Shape) -> [Vec3; 8] {
    let half = match *shape {
        Shape::Cuboid { half } | Shape::Prism { half } => half,
        Shape::Cylinder {
            radius,
            half_height,
        } => Vec3::new(radius, radius, half_height),
        Shape::Capsule {
            radius,
            half_height,
        } => Vec3::new(radius, radius, half_height + radius),
        Shape::Sphere { radius } => Vec3::splat(radius),
        Shape::Ellipsoid { radii } => radii,
    };
    let mut out = [Vec3::ZERO; 8];
    for (i, c) in out.iter_mut().enumerate() {
        *c = Vec3::new(
            if i & 1 == 0 { -half.x } else { half.x },
            if i & 2 == 0 { -half.y } else { half.y },
            if i & 4 == 0 { -half.z } else { half.z },
        );
    }
    out
}

impl Body {
    /// The robot standing (or sitting) on the floor as `config` says, its feet level.
    pub fn new(desc: &RobotDescription, config: &BodyConfig) -> Result<Self, BodyError> {
        let bad = |why: String| Err(BodyError::Config(why));
        if !(config.dt_s.is_finite() && config.dt_s > 0.0 && config.dt_s <= 0.02) {
            return bad(format!(
                "dt_s {} s: the step must lie in (0, 0.02] s",
                config.dt_s
            ));
        }
        if !(config.floor_z.is_finite() && config.position.is_finite() && config.yaw.is_finite()) {
            return bad("floor, position and yaw must be numbers".into());
        }
        if !(config.friction.is_finite() && config.friction >= 0.0) {
            return bad(format!("friction {}: must be 0 or more", config.friction));
        }
        if !(1..=64).contains(&config.solver_iterations) {
            return bad(format!(
                "solver_iterations {}: 1-64",
                config.solver_iterations
            ));
        }
        if !(1..=64).contains(&config.pgs_iterations) {
            return bad(format!("pgs_iterations {}: 1-64", config.pgs_iterations));
        }
        if let Some((i, p)) = config.start.iter().enumerate().find(|(_, p)| **p > 1023) {
            return bad(format!("start position {p} of servo {}: 0-1023", i + 1));
        }
        let raw = config.start.map(f64::from);
        let mut rel = vec![Affine3A::IDENTITY; desc.links.len()];
        desc.link_poses(&raw, &mut rel);
        // level the feet: the torso turned so that the feet's mean orientation is the world's
        let feet: Vec<Quat> = ["r_foot", "l_foot"]
            .iter()
            .filter_map(|n| desc.link(n))
            .map(|l| rel[l].to_scale_rotation_translation().1)
            .collect();
        let level = match feet.as_slice() {
            [a, b] => a.slerp(*b, 0.5).inverse(),
            [a] => a.inverse(),
            _ => Quat::IDENTITY,
        };
        let turn = Quat::from_rotation_z(config.yaw) * level;
        let mut lowest = f32::INFINITY;
        for (l, link) in desc.links.iter().enumerate() {
            for s in &link.shapes {
                let to_world = Affine3A::from_quat(turn) * rel[l] * s.origin;
                for c in corners(&s.shape) {
                    lowest = lowest.min(to_world.transform_point3(c).z);
                }
            }
        }
        if !lowest.is_finite() {
            return bad("the robot has no collision shapes to stand on".into());
        }
        let root = Affine3A::from_rotation_translation(
            turn,
            Vec3::new(
                config.position.x,
                config.position.y,
                config.floor_z - lowest + 0.0005,
            ),
        );

        let mut world = PhysicsWorld::new();
        world.gravity = Vec3::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = config.dt_s;
        world.integration_parameters.num_solver_iterations = config.solver_iterations;
        world.integration_parameters.num_internal_pgs_iterations = config.pgs_iterations;
        // Friction in the biased pass too: rapier integrates the positions with that pass's
        // velocities, so without friction there the joints' corrections slid the feet a little
        // every substep and the held robot turned on them (0.75 degree a second).
        world.integration_parameters.friction_in_bias_pass = true;
        // the floor: a thick slab whose top is floor_z
        let floor = world.insert_body(RigidBodyBuilder::fixed().translation(Vec3::new(
            config.position.x,
            config.position.y,
            config.floor_z - 0.5,
        )));
        world.insert_collider(
            ColliderBuilder::cuboid(50.0, 50.0, 0.5)
                .friction(config.friction)
                .collision_groups(InteractionGroups::new(
                    WORLD,
                    Group::ALL,
                    InteractionTestMode::And,
                )),
            Some(floor),
        );
        let mut links = Vec::with_capacity(desc.links.len());
        for (l, link) in desc.links.iter().enumerate() {
            let at = root * rel[l];
            let mass = MassProperties::with_inertia_matrix(link.com, link.mass, link.inertia);
            let h = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(pose(&at))
                    .additional_mass_properties(mass)
                    .can_sleep(false),
            );
            for s in &link.shapes {
                let (builder, turn) = match s.shape {
                    Shape::Cuboid { half } => {
                        (ColliderBuilder::cuboid(half.x, half.y, half.z), None)
                    }
                    // rapier's cylinder runs along y, the description's along z
                    Shape::Cylinder {
                        radius,
                        half_height,
                    } => (
                        ColliderBuilder::cylinder(half_height, radius),
                        Some(Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)),
                    ),
                    Shape::Capsule {
                        radius,
                        half_height,
                    } => (ColliderBuilder::capsule_z(half_height, radius), None),
                    Shape::Sphere { radius } => (ColliderBuilder::ball(radius), None),
                    Shape::Prism { half } | Shape::Ellipsoid { radii: half } => {
                        (ColliderBuilder::cuboid(half.x, half.y, half.z), None)
                    }
                };
                let mut origin = s.origin;
                if let Some(t) = turn {
                    origin *= Affine3A::from_quat(t);
                }
                world.insert_collider(
                    builder
                        .position(pose(&origin))
                        .density(0.0)
                        .friction(config.friction)
                        .collision_groups(InteractionGroups::new(
                            ROBOT,
                            WORLD,
                            InteractionTestMode::And,
                        )),
                    Some(h),
                );
            }
            links.push(h);
        }
        let mut handles = Vec::with_capacity(18);
        let mut frame1 = [Quat::IDENTITY; 18];
        let mut frame2 = [Quat::IDENTITY; 18];
        let range = bica_hw::units::RANGE_DEG.to_radians() as f32 / 2.0;
        for (k, j) in desc.joints.iter().enumerate() {
            let align = Quat::from_rotation_arc(Vec3::X, j.axis);
            let (_, origin_rot, origin_t) = j.origin.to_scale_rotation_translation();
            frame1[k] = origin_rot * align;
            frame2[k] = align;
            let mut joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(Pose::from_parts(origin_t, frame1[k]))
                .local_frame2(Pose::from_parts(Vec3::ZERO, frame2[k]))
                .contacts_enabled(false)
                .limits(JointAxis::AngX, [-range, range])
                .build();
            joint.set_motor_model(JointAxis::AngX, MotorModel::ForceBased);
            handles.push(world.insert_impulse_joint(links[j.parent], links[j.child], joint));
        }
        let joints: [ImpulseJointHandle; 18] = handles.try_into().expect("18 joints");
        let actuators = raw.map(Actuator::new);
        // the Kinect: the front face of the shape named "kinect" on the root (else the root's
        // highest point); skeleton x = the robot's left, y = up, z = ahead
        let root_link = &desc.links[desc.root];
        let (kinect_centre, kinect_front) = root_link
            .shapes
            .iter()
            .find(|s| s.name == "kinect")
            .map(|s| {
                let half = match s.shape {
                    Shape::Cuboid { half } => half.x,
                    _ => 0.0,
                };
                let c = Vec3::from(s.origin.translation);
                (c, c + Vec3::new(half, 0.0, 0.0))
            })
            .unwrap_or((Vec3::new(0.0, 0.0, 0.1), Vec3::new(0.0, 0.0, 0.1)));
        let skeleton_axes = Mat3::from_cols(Vec3::Y, Vec3::Z, Vec3::X);
        let kinect = Affine3A::from_mat3_translation(skeleton_axes, kinect_front);
        let mut body = Self {
            world,
            desc: desc.clone(),
            links,
            joints,
            frame1,
            frame2,
            actuators,
            torque_on: [true; 18],
            dt_s: config.dt_s,
            steps: 0,
            floor_z: config.floor_z,
            fallen: false,
            falls: 0,
            torso_velocity: Vec3::ZERO,
            torso_acceleration: Vec3::ZERO,
            kinect,
            head: kinect_centre,
        };
        body.fallen = body.status().fallen;
        Ok(body)
    }

    /// The joint's angle (rad) and rate (rad/s), servo sense.
    fn joint_state(&self, k: usize) -> (f64, f64) {
        let j = &self.desc.joints[k];
        let b1 = &self.world.bodies[self.links[j.parent]];
        let b2 = &self.world.bodies[self.links[j.child]];
        let f1 = b1.rotation() * self.frame1[k];
        let f2 = b2.rotation() * self.frame2[k];
        let rel = f1.inverse() * f2;
        let mut q = 2.0 * rel.x.atan2(rel.w);
        if q > std::f32::consts::PI {
            q -= std::f32::consts::TAU;
        } else if q < -std::f32::consts::PI {
            q += std::f32::consts::TAU;
        }
        let w = (b2.angvel() - b1.angvel()).dot(f1 * Vec3::X);
        let s = f64::from(j.sign);
        (s * f64::from(q), s * f64::from(w))
    }

    fn units(&self, k: usize) -> (f64, f64) {
        let (q, w) = self.joint_state(k);
        let j = &self.desc.joints[k];
        (j.units_of(q), w / units::RAD_PER_UNIT)
    }

    /// One fixed physics step: servo commands (index = ID - 1) in, joint senses out. No
    /// allocation.
    pub fn step(&mut self, commands: &[MotorCommand; 18], senses: &mut [JointSense; 18]) {
        let dt = f64::from(self.dt_s);
        for (k, cmd) in commands.iter().enumerate() {
            let (u, us) = self.units(k);
            let d = self.actuators[k].drive(cmd, u, us, dt);
            self.torque_on[k] = cmd.torque_on && cmd.goal.is_finite();
            let (sign, on, handle) = (self.desc.joints[k].sign, self.torque_on[k], self.joints[k]);
            // Through the child's attached joints, not `get_mut`: `get_mut` queues an island
            // event per joint per step, a vector rapier drops and grows again every step. The
            // motors never enable or disable a joint, so the islands need no refresh.
            let child = self.links[self.desc.joints[k].child];
            let drive = |_, _, h, joint: &mut ImpulseJoint| {
                if h != handle {
                    return;
                }
                let data = &mut joint.data;
                if on {
                    data.set_motor(
                        JointAxis::AngX,
                        sign * d.target_rad as f32,
                        sign * d.target_vel_rad_s as f32,
                        d.stiffness as f32,
                        d.damping as f32,
                    );
                } else {
                    // the gearbox's friction: a damper toward rest, capped
                    data.set_motor(JointAxis::AngX, 0.0, 0.0, 0.0, d.damping as f32);
                }
                data.set_motor_max_force(JointAxis::AngX, d.max_torque_nm as f32);
            };
            self.world
                .impulse_joints
                .map_attached_joints_mut(child, drive);
        }
        self.world.step();
        self.steps += 1;
        let substep = dt / self.world.integration_parameters.num_solver_iterations as f64;
        for (k, sense) in senses.iter_mut().enumerate() {
            let (u, us) = self.units(k);
            let impulse = self
                .world
                .impulse_joints
                .get(self.joints[k])
                .map_or(0.0, |j| j.data.motors[JointAxis::AngX as usize].impulse);
            let effort = if self.torque_on[k] {
                f64::from(self.desc.joints[k].sign) * f64::from(impulse) / substep
            } else {
                0.0
            };
            *sense = JointSense {
                position_units: u,
                velocity_units_s: us,
                effort_nm: effort,
            };
        }
        let v = self.world.bodies[self.links[self.desc.root]].linvel();
        self.torso_acceleration = (v - self.torso_velocity) / self.dt_s;
        self.torso_velocity = v;
        let fallen = self.status().fallen;
        if fallen && !self.fallen {
            self.falls += 1;
        }
        self.fallen = fallen;
    }

    /// The physics step, s.
    pub fn dt_s(&self) -> f32 {
        self.dt_s
    }

    /// Simulated time since the start, s.
    pub fn sim_time_s(&self) -> f64 {
        self.steps as f64 * f64::from(self.dt_s)
    }

    /// A link's pose, world from its frame.
    pub fn link_pose(&self, link: usize) -> Affine3A {
        affine(self.world.bodies[self.links[link]].position())
    }

    /// World from Kinect skeleton space (x camera-left, y up, z forward; see
    /// `bica_hw::camera`) with the tilt motor at `tilt_deg` (clamped to its range; positive
    /// turns the view up).
    pub fn camera_pose(&self, tilt_deg: f32) -> Affine3A {
        let t = bica_hw::camera::clamp_tilt_deg(tilt_deg);
        // about skeleton x (the camera's left): +z (ahead) turns toward +y (up)
        self.link_pose(self.desc.root) * self.kinect * Affine3A::from_rotation_x(-t.to_radians())
    }

    /// The Kinect's accelerometer (m/s^2, skeleton-space axes): the reaction to gravity when
    /// still ((0, 9.81, 0) upright), plus the torso's own acceleration.
    pub fn accelerometer(&self, tilt_deg: f32) -> Vec3 {
        let specific = self.torso_acceleration + Vec3::new(0.0, 0.0, 9.81);
        Vec3::from(self.camera_pose(tilt_deg).matrix3.transpose() * glam::Vec3A::from(specific))
    }

    /// Appends one primitive per collision shape (label `Robot(link index)`).
    pub fn primitives(&self, out: &mut Vec<Primitive>) {
        for (l, link) in self.desc.links.iter().enumerate() {
            let at = self.link_pose(l);
            for s in &link.shapes {
                out.push(Primitive {
                    shape: s.shape,
                    pose: at * s.origin,
                    colour: s.colour,
                    label: Label::Robot(l as u8),
                });
            }
        }
    }

    /// Fallen or not, falls so far, the torso's tilt and height.
    pub fn status(&self) -> BodyStatus {
        let torso = self.link_pose(self.desc.root);
        let up = Vec3::from(torso.matrix3.z_axis);
        let tilt = up.z.clamp(-1.0, 1.0).acos().to_degrees();
        let head_z = torso.transform_point3(self.head).z;
        // the hips: where the hip pitch joints (servos 11, 12) sit
        let hip_z = [10, 11]
            .iter()
            .map(|&k| {
                let j = &self.desc.joints[k];
                self.link_pose(j.child).translation.z
            })
            .fold(f32::NEG_INFINITY, f32::max);
        let fallen = tilt > FALLEN_TILT_DEG || head_z < hip_z;
        BodyStatus {
            fallen,
            falls: self.falls + u32::from(fallen && !self.fallen),
            torso_tilt_deg: tilt,
            torso_height_m: torso.translation.z - self.floor_z,
            torso_position: Vec3::from(torso.translation),
        }
    }

    /// The joints' positions, raw units by ID (index = ID - 1).
    pub fn joint_positions(&self) -> [f64; 18] {
        std::array::from_fn(|k| self.units(k).0)
    }

    /// The description the body was built from.
    pub fn description(&self) -> &RobotDescription {
        &self.desc
    }

    /// The servo angle of joint `k` (index = ID - 1) in radians, from its raw position.
    pub fn servo_angle(&self, k: usize) -> f64 {
        units_to_rad(self.units(k).0)
    }
}
