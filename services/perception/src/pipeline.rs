//! One Kinect frame through the stages built so far: the thalamus, the table, the visual
//! cortex, the temporal lobe's recognition of each object, the parietal lobe's pointing, and
//! the person's gesture and face.
//! Every buffer is sized at start; a frame allocates nothing (`tests/pipeline_world.rs`).

use bica_hw::camera::RGB;
use bica_hw::pointing::KinectMount;
use bica_shm_types::KinectFrame;
use bica_shm_types::task::{Colour, Shape};
use glam::Vec3;

use crate::gestures::model::PeopleModels;
use crate::gestures::{PersonSeen, PersonSense};
use crate::parietal::{Pointing, pointed_object, pointing};
use crate::temporal::models::Models;
use crate::thalamus::depth::DepthImage;
use crate::thalamus::hsv::HsvImage;
use crate::thalamus::{tracked_person, up_of};
use crate::visual_cortex::table::{NoTable, Table, TableFinder, TableSearch};
use crate::visual_cortex::{Object, VisualCortex, VisualSettings};

/// Most objects a frame reports (the rest, smallest, are left out).
pub const MAX_SEEN: usize = 8;
/// How far a block's centre may lie from a pointing ray and still be the pointed one (m).
pub const MAX_POINTING_MISS_M: f32 = 0.1;

/// One recognised object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen {
    /// The visual cortex's object.
    pub object: Object,
    /// Its recognised colour ...
    pub colour: Colour,
    /// ... and shape ...
    pub shape: Shape,
    /// ... and the product of the two networks' probabilities.
    pub confidence: f32,
    /// Its place in the robot's torso frame (metres), where the robot points at it.
    pub target: Vec3,
}

/// What one frame showed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sight {
    /// The table, or why there was none.
    pub table: Result<Table, NoTable>,
    /// The objects, largest first; the first `count` are valid.
    pub objects: [Option<Seen>; MAX_SEEN],
    /// Valid entries of `objects`.
    pub count: usize,
    /// The first fully tracked person's pointing arm, if one points.
    pub pointing: Option<Pointing>,
    /// The object it points at (an index into `objects`).
    pub pointed: Option<usize>,
    /// The person: their gesture and face, when a skeleton is tracked.
    pub person: Option<PersonSeen>,
}

/// Why a frame was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum BadFrame {
    /// The frame says it holds no colour or depth image.
    #[error("the frame holds no colour or no depth image (flags {0:#x})")]
    NoImages(u32),
}

/// The stages' buffers.
pub struct Pipeline {
    models: Models,
    person: PersonSense,
    hsv: HsvImage,
    depth: DepthImage,
    finder: TableFinder,
    cortex: VisualCortex,
    mount: KinectMount,
}

impl Pipeline {
    /// A pipeline recognising objects with `models`, gestures and faces with `people`.
    pub fn new(models: Models, people: PeopleModels) -> Self {
        Self {
            models,
            person: PersonSense::new(people),
            hsv: HsvImage::new(RGB.width, RGB.height),
            depth: DepthImage::new(RGB),
            finder: TableFinder::new(TableSearch::default()),
            cortex: VisualCortex::new(RGB, VisualSettings::default()),
            mount: KinectMount::embedded(),
        }
    }

    /// The visual cortex (its mask and blobs of the last frame).
    pub fn cortex(&self) -> &VisualCortex {
        &self.cortex
    }

    /// One frame seen for the person only: the depth image, the skeleton, the gesture and the
    /// face, the stages a partner's answer is made of; no table, objects or pointing. What
    /// `bica study` runs, whose games ask for gestures only. Needs the depth image alone.
    pub fn see_person(&mut self, frame: &KinectFrame) -> Result<Sight, BadFrame> {
        use bica_shm_types::kinect::flags;
        if frame.flags & flags::HAS_DEPTH == 0 {
            return Err(BadFrame::NoImages(frame.flags));
        }
        let _ = self.depth.convert(&frame.depth);
        Ok(Sight {
            table: Err(NoTable::NotLooked),
            objects: [None; MAX_SEEN],
            count: 0,
            pointing: None,
            pointed: None,
            person: self
                .person
                .see(tracked_person(frame), up_of(frame), &self.depth),
        })
    }

    /// One frame seen.
    pub fn see(&mut self, frame: &KinectFrame) -> Result<Sight, BadFrame> {
        use bica_shm_types::kinect::flags;
        let need = flags::HAS_RGB | flags::HAS_DEPTH;
        if frame.flags & need != need {
            return Err(BadFrame::NoImages(frame.flags));
        }
        // the frame's arrays are this camera's size by type, so this cannot fail
        let _ = self.depth.convert(&frame.depth);
        let mut sight = Sight {
            table: self.finder.find(&self.depth, Vec3::from_array(frame.accel)),
            objects: [None; MAX_SEEN],
            count: 0,
            pointing: None,
            pointed: None,
            person: None,
        };
        let person = tracked_person(frame);
        sight.person = self.person.see(person, up_of(frame), &self.depth);
        let Ok(table) = sight.table else {
            return Ok(sight);
        };
        // the colour map only where objects can be, which the region fits by construction
        let _ = self
            .hsv
            .convert_within(&frame.rgb, self.cortex.region(&table));
        let objects = self.cortex.see(&frame.rgb, &self.hsv, &self.depth, &table);
        for (slot, o) in sight.objects.iter_mut().zip(objects) {
            let (colour, shape, confidence) = self.models.recognise(o);
            *slot = Some(Seen {
                object: *o,
                colour,
                shape,
                confidence,
                target: self.mount.to_torso(o.position, frame.tilt_deg),
            });
            sight.count += 1;
        }
        sight.pointing = person.and_then(|s| pointing(s, &table));
        if let Some(p) = &sight.pointing {
            let seen = &objects[..sight.count];
            sight.pointed = pointed_object(p, seen, MAX_POINTING_MISS_M);
        }
        Ok(sight)
    }
}
