//! What a Kinect SDK 1.x skeleton tracker reports of the people in view.
//!
//! Per joint (projected into the colour image, to which the label image is registered):
//! - outside the image, behind the camera or outside the depth range (0.8-4 m): not tracked;
//! - a pixel of its own body parts within a pixel of its projection (the upper arm or forearm
//!   for an elbow, the head, face or hair for the head, ...): tracked;
//! - otherwise (its pixel shows something else: a block, the table, the other person, another
//!   part of the same body in front of it): inferred.
//!
//! The whole skeleton is lost (not reported) when fewer than 10 joints are in the image (the
//! person mostly out of view) or fewer than 5 are tracked (hidden). A tracking id stays the
//! same while the person stays tracked; a person who is lost and found again gets a new one, as
//! the SDK does.
//!
//! Positions are skeleton space plus seeded jitter, per axis normal with sigma
//! `2 mm + 1 mm * (z / 1 m)^2` for a tracked joint and four times that for an inferred one,
//! clipped at 3 sigma. The jitter of a frame depends only on the seed and the frame number.

use bica_hw::camera::{Intrinsics, MAX_DEPTH_M, MIN_DEPTH_M};
use bica_shm_types::kinect::{
    JOINT_COUNT, Joint, JointId, KinectFrame, MAX_SKELETONS, Skeleton, tracking,
};
use bica_shm_types::world::MAX_TRUTH_PEOPLE;
use glam::{Affine3A, Vec3};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::Person;
use crate::geometry::{BodyPart, Label};

/// Joints in view below which the skeleton is lost.
pub const MIN_IN_VIEW: usize = 10;
/// Tracked joints below which the skeleton is lost.
pub const MIN_TRACKED: usize = 5;

/// A joint's jitter's sigma (m) at depth `z`.
pub fn jitter_sigma_m(z: f32, inferred: bool) -> f32 {
    let s = 0.002 + 0.001 * z * z;
    if inferred { 4.0 * s } else { s }
}

/// The body parts whose pixels show a joint.
pub fn joint_parts(j: JointId) -> &'static [BodyPart] {
    use BodyPart as B;
    match j {
        JointId::HipCenter => &[B::Pelvis, B::Torso],
        JointId::Spine => &[B::Torso],
        JointId::ShoulderCenter => &[B::Torso, B::Neck],
        JointId::Head => &[B::Head, B::Face, B::Hair],
        JointId::ShoulderLeft => &[B::Torso, B::UpperArmLeft],
        JointId::ElbowLeft => &[B::UpperArmLeft, B::ForearmLeft],
        JointId::WristLeft => &[B::ForearmLeft, B::HandLeft],
        JointId::HandLeft => &[B::HandLeft],
        JointId::ShoulderRight => &[B::Torso, B::UpperArmRight],
        JointId::ElbowRight => &[B::UpperArmRight, B::ForearmRight],
        JointId::WristRight => &[B::ForearmRight, B::HandRight],
        JointId::HandRight => &[B::HandRight],
        JointId::HipLeft => &[B::Pelvis, B::ThighLeft],
        JointId::KneeLeft => &[B::ThighLeft, B::ShinLeft],
        JointId::AnkleLeft => &[B::ShinLeft, B::FootLeft],
        JointId::FootLeft => &[B::FootLeft],
        JointId::HipRight => &[B::Pelvis, B::ThighRight],
        JointId::KneeRight => &[B::ThighRight, B::ShinRight],
        JointId::AnkleRight => &[B::ShinRight, B::FootRight],
        JointId::FootRight => &[B::FootRight],
    }
}

/// The skeleton tracker: one per scene.
#[derive(Debug, Clone)]
pub struct Tracker {
    seed: u64,
    /// Each person's current tracking id, 0 while not tracked.
    ids: [u32; MAX_TRUTH_PEOPLE],
    next_id: u32,
}

impl Tracker {
    /// A tracker whose jitter comes from `seed`.
    pub fn new(seed: u64) -> Tracker {
        Tracker {
            seed,
            ids: [0; MAX_TRUTH_PEOPLE],
            next_id: 1,
        }
    }

    /// The tracking id person `i` has now (0: not tracked).
    pub fn tracking_id(&self, i: usize) -> u32 {
        self.ids.get(i).copied().unwrap_or(0)
    }

    /// What the tracker reports for this frame: `out.skeletons` and `out.skeleton_count` (the
    /// rest of `out` is left alone). `camera` is world from skeleton space; `labels` is the
    /// colour image's label image (`intrinsics.width * intrinsics.height` packed
    /// [`Label`]s; one of another size counts as showing nobody). People are reported in
    /// their order (at most [`MAX_SKELETONS`]). No allocation.
    pub fn observe(
        &mut self,
        frame: u64,
        people: &[Person],
        camera: &Affine3A,
        intrinsics: &Intrinsics,
        labels: &[u32],
        out: &mut KinectFrame,
    ) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(
            self.seed ^ 0x7AC4_E500_0000_0000 ^ frame.wrapping_mul(0x9E37_79B9_7F4A_7C15),
        );
        let labels_ok = labels.len() == intrinsics.width * intrinsics.height;
        let from_world = camera.inverse();
        let mut count = 0;
        for (i, person) in people.iter().enumerate().take(MAX_TRUTH_PEOPLE) {
            let mut sk = Skeleton {
                tracking_id: 0,
                state: tracking::TRACKED,
                joints: [Joint::default(); JOINT_COUNT],
            };
            let (mut in_view, mut tracked) = (0, 0);
            for (k, id) in JointId::ALL.iter().enumerate() {
                let p = from_world.transform_point3(person.joints_world()[k]);
                let state = joint_state(
                    p,
                    *id,
                    i as u8,
                    intrinsics,
                    if labels_ok { labels } else { &[] },
                );
                if state == tracking::NOT_TRACKED {
                    continue;
                }
                in_view += 1;
                let inferred = state == tracking::INFERRED;
                if !inferred {
                    tracked += 1;
                }
                let sigma = jitter_sigma_m(p.z, inferred);
                let mut noise = || {
                    let n: f32 = StandardNormal.sample(&mut rng);
                    n.clamp(-3.0, 3.0) * sigma
                };
                let q = p + Vec3::new(noise(), noise(), noise());
                sk.joints[k] = Joint {
                    position: q.to_array(),
                    state,
                };
            }
            if in_view < MIN_IN_VIEW || tracked < MIN_TRACKED {
                self.ids[i] = 0;
                continue;
            }
            if self.ids[i] == 0 {
                self.ids[i] = self.next_id;
                self.next_id = self.next_id.wrapping_add(1).max(1);
            }
            sk.tracking_id = self.ids[i];
            if count < MAX_SKELETONS {
                out.skeletons[count] = sk;
                count += 1;
            }
        }
        for s in out.skeletons.iter_mut().skip(count) {
            s.tracking_id = 0;
            s.state = tracking::NOT_TRACKED;
        }
        out.skeleton_count = count as u32;
    }
}

/// A joint's tracking state from where it projects and what the label image shows there.
fn joint_state(p: Vec3, id: JointId, person: u8, c: &Intrinsics, labels: &[u32]) -> u32 {
    if !(MIN_DEPTH_M..=MAX_DEPTH_M).contains(&p.z) {
        return tracking::NOT_TRACKED;
    }
    let Some(px) = c.project(p) else {
        return tracking::NOT_TRACKED;
    };
    if !c.contains(px) {
        return tracking::NOT_TRACKED;
    }
    if labels.is_empty() {
        return tracking::INFERRED;
    }
    let (u, v) = (px.x as i64, px.y as i64);
    let parts = joint_parts(id);
    for dv in -1..=1 {
        for du in -1..=1 {
            let (x, y) = (u + du, v + dv);
            if x < 0 || y < 0 || x >= c.width as i64 || y >= c.height as i64 {
                continue;
            }
            if let Label::Person(i, part) = Label::unpack(labels[y as usize * c.width + x as usize])
                && i == person
                && parts.iter().any(|b| *b as u16 == part)
            {
                return tracking::TRACKED;
            }
        }
    }
    tracking::INFERRED
}

/// Whether a face is visible: at least half of the `expected_face_pixels` (what an unhidden
/// face would fill, e.g. from [`Person::expected_face_pixels`]) are among the `face_pixels`
/// the image shows of it. No face is visible where none is expected.
pub fn face_visible(face_pixels: u64, expected_face_pixels: u32) -> bool {
    expected_face_pixels > 0 && 2 * face_pixels >= u64::from(expected_face_pixels)
}
