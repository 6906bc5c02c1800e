//! The gesture and face networks' file: like the objects' models file (`temporal::models`), a
//! versioned TOML file of two networks, each with the features it reads and the classes it
//! names, refused with what is wrong when it is not this build's. The defaults
//! (`models/people.toml`, trained by `bica perception train-people` on the world's child) are
//! embedded.

use bica_shm_types::task::Gesture;
use serde::{Deserialize, Serialize};

use super::features::{FEATURE_NAMES, FEATURES};
use crate::temporal::mlp::Mlp;
use crate::temporal::models::{Classifier, ModelsError, names, parse_stamped};

/// The file's format name.
pub const FORMAT: &str = "bica-perception-people";
/// The file's version: 2 has the hands' stand-ins, the quick rise and the torso's turn from
/// the camera (1's turn was always 0).
pub const VERSION: u32 = 2;
/// The embedded default networks.
pub const EMBEDDED: &str = include_str!("../../models/people.toml");

/// The gestures the network tells apart: every gesture but looking (a turn of the head alone,
/// which the parietal lobe's head direction covers).
pub const GESTURES: [Gesture; 13] = [
    Gesture::ArmsUp,
    Gesture::ShowChest,
    Gesture::ShowHead,
    Gesture::ShowLeg,
    Gesture::StandUp,
    Gesture::SitDown,
    Gesture::HideFace,
    Gesture::ShowFace,
    Gesture::Clapping,
    Gesture::Salute,
    Gesture::Pointing,
    Gesture::Idle,
    Gesture::Distracted,
];

/// The face network's inputs: these of the frame's features, then what covers the head
/// ([`super::features::head_cover`]).
pub const FACE_INPUTS: [usize; 11] = [1, 2, 4, 5, 6, 7, 11, 12, 13, 16, 17];
/// The names of the two cover inputs.
pub const COVER_NAMES: [&str; 2] = ["head_cover_share", "head_front_m"];
/// The face network's inputs in all.
pub const FACE_INPUT_COUNT: usize = FACE_INPUTS.len() + COVER_NAMES.len();
/// The face network's classes.
pub const FACE_CLASSES: [&str; 2] = ["absent", "present"];

/// The face network's inputs of a frame's features and its head's cover.
pub fn face_inputs(v: &[f32; FEATURES], cover: [f32; 2]) -> [f32; FACE_INPUT_COUNT] {
    let mut out = [0.0; FACE_INPUT_COUNT];
    for (o, &i) in out.iter_mut().zip(&FACE_INPUTS) {
        *o = v[i];
    }
    out[FACE_INPUTS.len()..].copy_from_slice(&cover);
    out
}

fn face_feature_names() -> Vec<&'static str> {
    let picked = FACE_INPUTS.iter().map(|&i| FEATURE_NAMES[i]);
    picked.chain(COVER_NAMES).collect()
}

/// The gesture classes' names.
pub fn gesture_classes() -> Vec<String> {
    GESTURES.iter().map(|g| g.name().to_owned()).collect()
}

/// The file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeopleModels {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// How they were trained (free text, for people).
    pub trained: String,
    /// The gesture network.
    pub gesture: Classifier,
    /// The face network.
    pub face: Classifier,
}

impl PeopleModels {
    /// Models from the networks, stamped with this build's format, features and classes.
    pub fn new(gesture: Mlp, face: Mlp, trained: String) -> Self {
        Self {
            format: FORMAT.into(),
            version: VERSION,
            trained,
            gesture: Classifier {
                features: names(&FEATURE_NAMES),
                classes: gesture_classes(),
                mlp: gesture,
            },
            face: Classifier {
                features: names(&face_feature_names()),
                classes: names(&FACE_CLASSES),
                mlp: face,
            },
        }
    }

    /// The embedded defaults.
    pub fn embedded() -> Result<Self, ModelsError> {
        Self::from_toml("embedded models/people.toml", EMBEDDED)
    }

    /// Models from a file's text, checked.
    pub fn from_toml(origin: &str, text: &str) -> Result<Self, ModelsError> {
        let m: PeopleModels = parse_stamped(origin, text, FORMAT, VERSION)?;
        m.gesture
            .check(origin, "gesture", &FEATURE_NAMES, gesture_classes())?;
        m.face
            .check(origin, "face", &face_feature_names(), names(&FACE_CLASSES))?;
        Ok(m)
    }

    /// The file's text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("models are plain numbers and strings")
    }

    /// The gesture networks' classes.
    pub fn gesture_count(&self) -> usize {
        GESTURES.len()
    }

    /// The gesture of class `i` (idle past the list).
    pub fn gesture_of(&self, i: usize) -> Gesture {
        GESTURES.get(i).copied().unwrap_or(Gesture::Idle)
    }

    /// The class of `g`, if the network has one.
    pub fn class_of(g: Gesture) -> Option<usize> {
        GESTURES.iter().position(|x| *x == g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 25's probe: the models files took keys they do not have (the configuration, the
    /// plan and the scene refuse them).
    #[test]
    fn a_file_with_a_key_it_does_not_have_is_refused_by_the_key() {
        // at the top, before any table
        let text = format!(
            "colour_gain = 2.0\n{}",
            PeopleModels::embedded().unwrap().to_toml()
        );
        let e = PeopleModels::from_toml("mine.toml", &text)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown field") && e.contains("colour_gain"),
            "{e}"
        );
        assert!(e.starts_with("mine.toml"), "{e}");
    }

    #[test]
    fn the_embedded_networks_load_and_a_damaged_file_is_refused_by_name() {
        let m = PeopleModels::embedded().unwrap();
        assert_eq!(m.gesture.mlp.classes(), GESTURES.len());
        assert_eq!(m.face.mlp.inputs(), FACE_INPUT_COUNT);
        let text = m.to_toml();
        assert_eq!(PeopleModels::from_toml("again", &text).unwrap(), m);
        let old = text.replacen("version = 2", "version = 1", 1);
        let e = PeopleModels::from_toml("old.toml", &old)
            .unwrap_err()
            .to_string();
        assert!(e.contains("old.toml") && e.contains("version 1"), "{e}");
        let renamed = text.replacen("\"hands_apart\"", "\"hands\"", 1);
        let e = PeopleModels::from_toml("f.toml", &renamed)
            .unwrap_err()
            .to_string();
        assert!(e.contains("gesture network's features"), "{e}");
        let e = PeopleModels::from_toml("g.toml", "format = 3")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("g.toml: not a models file"), "{e}");
        // the objects' file is not a people file
        let objects = crate::temporal::models::EMBEDDED;
        let e = PeopleModels::from_toml("o.toml", objects)
            .unwrap_err()
            .to_string();
        assert!(e.contains("o.toml"), "{e}");
    }

    #[test]
    fn every_class_names_a_gesture_and_back() {
        for (i, g) in GESTURES.iter().enumerate() {
            assert_eq!(PeopleModels::class_of(*g), Some(i));
        }
        assert_eq!(PeopleModels::class_of(Gesture::Looking), None);
    }
}
