//! The robot description: the project's URDF (`hw/robot/bioloid-type-a.urdf`) read into links
//! (mass, inertia, collision shapes, colours) and the 18 servo joints (servo ID, parent and
//! child link, origin, axis, limits), in the order of the servo IDs.
//!
//! Conventions (the URDF's header says why): a link's frame sits on the joint that carries it;
//! a joint's angle is its servo's angle (0 at raw 511.5, positive as raw grows), so
//! `sign` is +1 for this file, and the axis says which way a growing raw turns the child.

use super::BodyError;
use crate::geometry::Shape;
use bica_hw::bioloid::{Bioloid, EMBEDDED_URDF, JOINT_NAMES, pose_of};
use bica_hw::units;
use glam::{Affine3A, Mat3, Quat, Vec3};

/// One collision shape of a link (also what is drawn).
#[derive(Debug, Clone, PartialEq)]
pub struct LinkShape {
    /// Its name in the URDF (`<collision name=..>`).
    pub name: String,
    /// The solid, centred on its own frame.
    pub shape: Shape,
    /// The link's frame from the shape's.
    pub origin: Affine3A,
    /// Diffuse colour, linear RGB (from the `<visual>` of the same name, else the link's
    /// first, else grey).
    pub colour: Vec3,
}

/// One rigid link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Its name.
    pub name: String,
    /// Mass, kg.
    pub mass: f32,
    /// Centre of mass in the link's frame, m.
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, link axes, kg m^2.
    pub inertia: Mat3,
    /// Its collision shapes.
    pub shapes: Vec<LinkShape>,
}

/// One servo joint (revolute).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its name.
    pub name: &'static str,
    /// Its servo's ID (1-18).
    pub servo_id: u8,
    /// The parent and child links (indices into [`RobotDescription::links`]).
    pub parent: usize,
    /// See `parent`.
    pub child: usize,
    /// The parent link's frame from the joint's frame (at joint angle 0).
    pub origin: Affine3A,
    /// The axis, unit, joint frame: a positive angle turns the child about it (right hand).
    pub axis: Vec3,
    /// Joint angle = sign * servo angle (servo angle: 0 at raw 511.5, positive as raw grows).
    pub sign: f32,
    /// Limits of the servo angle, radians (what bica clamps goals to).
    pub lower_rad: f64,
    /// See `lower_rad`.
    pub upper_rad: f64,
}

impl Joint {
    /// The joint angle (radians) of a servo position (raw units, fractional allowed).
    pub fn angle_of(&self, units: f64) -> f64 {
        f64::from(self.sign) * units::units_to_rad(units)
    }

    /// The servo position (raw units) of a joint angle.
    pub fn units_of(&self, angle_rad: f64) -> f64 {
        units::rad_to_units(angle_rad * f64::from(self.sign))
    }

    /// The child's frame relative to the parent's at joint angle `q`.
    pub fn transform(&self, q: f32) -> Affine3A {
        self.origin * Affine3A::from_quat(Quat::from_axis_angle(self.axis, q))
    }
}

/// The Bioloid as the simulator needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotDescription {
    /// The links; `root` (the torso) carries the others.
    pub links: Vec<Link>,
    /// The root link's index.
    pub root: usize,
    /// The joints by servo ID (index = ID - 1).
    pub joints: Vec<Joint>,
    /// The joints in an order where a parent link's pose is known before its child's.
    pub tree_order: [usize; 18],
}

impl RobotDescription {
    /// The repository's own description (`hw/robot/bioloid-type-a.urdf`, embedded).
    pub fn embedded() -> Result<Self, BodyError> {
        Self::from_urdf("embedded bioloid-type-a.urdf", EMBEDDED_URDF)
    }

    /// A description from URDF text; `path_for_errors` names it in errors.
    pub fn from_urdf(path_for_errors: &str, text: &str) -> Result<Self, BodyError> {
        Self::of(&Bioloid::from_urdf(path_for_errors, text)?)
    }

    /// The simulator's view of the robot: its servo joints and their limits as the motor daemon
    /// reads them, its links' masses, inertias and shapes from the same description.
    pub fn of(limits: &Bioloid) -> Result<Self, BodyError> {
        let path = limits.origin();
        let robot = limits.urdf();
        let link_err = |link: &str, why: String| BodyError::Link {
            path: path.to_owned(),
            link: link.to_owned(),
            why,
        };
        let mut links = Vec::with_capacity(robot.links.len());
        for l in &robot.links {
            let m = l.inertial.mass.value;
            if !(m.is_finite() && m > 0.0) {
                return Err(link_err(
                    &l.name,
                    format!("mass {m} kg: it needs a positive mass"),
                ));
            }
            let i = &l.inertial.inertia;
            let frame = pose_of(&l.inertial.origin);
            let local = Mat3::from_cols_array(&[
                i.ixx as f32,
                i.ixy as f32,
                i.ixz as f32,
                i.ixy as f32,
                i.iyy as f32,
                i.iyz as f32,
                i.ixz as f32,
                i.iyz as f32,
                i.izz as f32,
            ]);
            let r = Mat3::from(frame.matrix3);
            let inertia = r * local * r.transpose();
            let diag = [inertia.x_axis.x, inertia.y_axis.y, inertia.z_axis.z];
            if diag.iter().any(|d| !(d.is_finite() && *d > 0.0))
                || diag[0] + diag[1] < diag[2]
                || diag[1] + diag[2] < diag[0]
                || diag[0] + diag[2] < diag[1]
            {
                return Err(link_err(
                    &l.name,
                    format!("inertia {diag:?} is not a solid's (positive, triangle inequality)"),
                ));
            }
            let default_colour = l
                .visual
                .iter()
                .find_map(|v| v.material.as_ref().and_then(|m| m.color.as_ref()))
                .map(|c| Vec3::new(c.rgba.0[0] as f32, c.rgba.0[1] as f32, c.rgba.0[2] as f32))
                .unwrap_or(Vec3::splat(0.2));
            let mut shapes = Vec::with_capacity(l.collision.len());
            for (k, c) in l.collision.iter().enumerate() {
                let name = c.name.clone().unwrap_or_else(|| format!("collision {k}"));
                let shape = match &c.geometry {
                    urdf_rs::Geometry::Box { size } => Shape::Cuboid {
                        half: Vec3::new(size.0[0] as f32, size.0[1] as f32, size.0[2] as f32) / 2.0,
                    },
                    urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
                        radius: *radius as f32,
                        half_height: *length as f32 / 2.0,
                    },
                    urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
                        radius: *radius as f32,
                        half_height: *length as f32 / 2.0,
                    },
                    urdf_rs::Geometry::Sphere { radius } => Shape::Sphere {
                        radius: *radius as f32,
                    },
                    other => {
                        return Err(link_err(
                            &l.name,
                            format!(
                                "collision {name}: {other:?}: boxes, cylinders, capsules and spheres only"
                            ),
                        ));
                    }
                };
                let ok = match shape {
                    Shape::Cuboid { half } => half.min_element() > 0.0 && half.is_finite(),
                    Shape::Cylinder {
                        radius,
                        half_height,
                    }
                    | Shape::Capsule {
                        radius,
                        half_height,
                    } => {
                        radius > 0.0
                            && half_height >= 0.0
                            && radius.is_finite()
                            && half_height.is_finite()
                    }
                    Shape::Sphere { radius } => radius > 0.0 && radius.is_finite(),
                    _ => true,
                };
                if !ok {
                    return Err(link_err(
                        &l.name,
                        format!("collision {name}: size {shape:?} is not a solid"),
                    ));
                }
                let colour = l
                    .visual
                    .iter()
                    .filter(|v| v.name.as_deref() == Some(name.as_str()))
                    .find_map(|v| v.material.as_ref().and_then(|m| m.color.as_ref()))
                    .map(|c| Vec3::new(c.rgba.0[0] as f32, c.rgba.0[1] as f32, c.rgba.0[2] as f32))
                    .unwrap_or(default_colour);
                shapes.push(LinkShape {
                    name,
                    shape,
                    origin: pose_of(&c.origin),
                    colour,
                });
            }
            links.push(Link {
                name: l.name.clone(),
                mass: m as f32,
                com: Vec3::from(frame.translation),
                inertia,
                shapes,
            });
        }
        let index = |name: &str| links.iter().position(|l| l.name == name);
        let mut joints = Vec::with_capacity(18);
        for (i, &name) in JOINT_NAMES.iter().enumerate() {
            let j = robot
                .joints
                .iter()
                .find(|j| j.name == name)
                .expect("bica-hw found it");
            let jerr = |why: String| BodyError::Joint {
                path: path.to_owned(),
                joint: name.to_owned(),
                why,
            };
            let parent = index(&j.parent.link)
                .ok_or_else(|| jerr(format!("parent link {} is not in the file", j.parent.link)))?;
            let child = index(&j.child.link)
                .ok_or_else(|| jerr(format!("child link {} is not in the file", j.child.link)))?;
            let a = Vec3::new(
                j.axis.xyz.0[0] as f32,
                j.axis.xyz.0[1] as f32,
                j.axis.xyz.0[2] as f32,
            );
            if !(a.is_finite() && a.length() > 1e-6) {
                return Err(jerr(format!("axis {a} is no direction")));
            }
            let lim = limits.joints[i];
            joints.push(Joint {
                name,
                servo_id: i as u8 + 1,
                parent,
                child,
                origin: pose_of(&j.origin),
                axis: a.normalize(),
                sign: 1.0,
                lower_rad: lim.lower_rad,
                upper_rad: lim.upper_rad,
            });
        }
        if let Some(j) = robot
            .joints
            .iter()
            .find(|j| !JOINT_NAMES.contains(&j.name.as_str()))
        {
            return Err(BodyError::Joint {
                path: path.to_owned(),
                joint: j.name.clone(),
                why: "is not one of the 18 servo joints (fold fixed parts into their link)".into(),
            });
        }
        // a tree: each link is the child of at most one joint, one root, all reached from it
        let mut parent_of = vec![None; links.len()];
        for (k, j) in joints.iter().enumerate() {
            if parent_of[j.child].replace(k).is_some() || j.child == j.parent {
                return Err(BodyError::Joint {
                    path: path.to_owned(),
                    joint: j.name.to_owned(),
                    why: format!("link {} already has a parent joint", links[j.child].name),
                });
            }
        }
        let roots: Vec<usize> = (0..links.len())
            .filter(|&l| parent_of[l].is_none())
            .collect();
        if roots.len() != 1 {
            let names: Vec<&str> = roots.iter().map(|&r| links[r].name.as_str()).collect();
            return Err(BodyError::Link {
                path: path.to_owned(),
                link: names.join(", "),
                why: "the links must form one tree with one root (these have no parent joint)"
                    .into(),
            });
        }
        let root = roots[0];
        let mut order = Vec::with_capacity(18);
        let mut known = vec![false; links.len()];
        known[root] = true;
        while order.len() < 18 {
            let before = order.len();
            for (k, j) in joints.iter().enumerate() {
                if known[j.parent] && !known[j.child] {
                    known[j.child] = true;
                    order.push(k);
                }
            }
            if order.len() == before {
                return Err(BodyError::Link {
                    path: path.to_owned(),
                    link: links[root].name.clone(),
                    why: "some joints are not reached from the root (a cycle)".into(),
                });
            }
        }
        Ok(Self {
            links,
            root,
            joints,
            tree_order: order.try_into().expect("18"),
        })
    }

    /// Each link's pose relative to the root link's frame, with the servos at `raw` (by ID).
    pub fn link_poses(&self, raw: &[f64; 18], out: &mut [Affine3A]) {
        out[self.root] = Affine3A::IDENTITY;
        for &k in &self.tree_order {
            let j = &self.joints[k];
            out[j.child] = out[j.parent] * j.transform(j.angle_of(raw[k]) as f32);
        }
    }

    /// The index of a link by name.
    pub fn link(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }
}
