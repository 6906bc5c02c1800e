//! The temporal lobe's models file: the colour and the shape network, each with the features it
//! reads and the classes it names, in a versioned TOML file the daemon loads. A file of another
//! format or version, one whose features or classes are not this build's, or whose networks do
//! not fit together, is refused with what is wrong.
//!
//! The default models (`models/default.toml`, trained by `bica perception train` on the
//! world's samples) are embedded, so the embedded default runs without a file.

use bica_shm_types::task::{Colour, Shape};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::mlp::{Mlp, MlpError};
use crate::visual_cortex::Object;

/// The file's format name.
pub const FORMAT: &str = "bica-perception-models";
/// The file's version: a change of features or of the network's layout makes a new one.
pub const VERSION: u32 = 1;
/// The embedded default models.
pub const EMBEDDED: &str = include_str!("../../models/default.toml");

/// The colour network's features, in order.
pub const COLOUR_FEATURES: [&str; 3] = ["r", "g", "b"];
/// The shape network's features, in order.
pub const SHAPE_FEATURES: [&str; 6] = ["dx_m", "dy_m", "ratio", "fill", "height_m", "flat_top"];

/// One network with what it reads and names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Classifier {
    /// Its inputs' names, in order.
    pub features: Vec<String>,
    /// Its classes' names, in order (the vocabulary's own order).
    pub classes: Vec<String>,
    /// The network.
    pub mlp: Mlp,
}

impl Classifier {
    /// Whether this network reads `features` and names `classes`, and fits together; the
    /// error names the file (`origin`) and the network (`which`).
    pub fn check(
        &self,
        origin: &str,
        which: &'static str,
        features: &[&str],
        classes: Vec<String>,
    ) -> Result<(), ModelsError> {
        let mismatch = |what, got: &Vec<String>, want: Vec<String>| ModelsError::Mismatch {
            origin: origin.into(),
            which,
            what,
            got: got.clone(),
            want,
        };
        if self.features != names(features) {
            return Err(mismatch("features", &self.features, names(features)));
        }
        if self.classes != classes {
            return Err(mismatch("classes", &self.classes, classes));
        }
        let network = |source| ModelsError::Network {
            origin: origin.into(),
            which,
            source,
        };
        self.mlp.validate().map_err(network)?;
        if self.mlp.inputs() != features.len() || self.mlp.classes() != self.classes.len() {
            return Err(network(MlpError::Shape(format!(
                "{} inputs and {} classes for {} features and {} classes",
                self.mlp.inputs(),
                self.mlp.classes(),
                features.len(),
                self.classes.len()
            ))));
        }
        Ok(())
    }
}

/// The models file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Models {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// How the networks were trained (free text, for people).
    pub trained: String,
    /// The colour network.
    pub colour: Classifier,
    /// The shape network.
    pub shape: Classifier,
}

/// Why a models file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelsError {
    /// Not TOML, or not this layout.
    #[error("{origin}: not a models file: {why}")]
    Syntax {
        /// The file.
        origin: String,
        /// What the parser said.
        why: String,
    },
    /// Another format or version.
    #[error(
        "{origin}: format {format:?} version {version}, but this build reads {want_format:?} version {want_version}"
    )]
    Version {
        /// The file.
        origin: String,
        /// Its format.
        format: String,
        /// Its version.
        version: u32,
        /// The format this build reads there.
        want_format: &'static str,
        /// The version it reads.
        want_version: u32,
    },
    /// The features or classes are not this build's.
    #[error("{origin}: the {which} network's {what} are {got:?}, this build's are {want:?}")]
    Mismatch {
        /// The file.
        origin: String,
        /// Which network: "colour", "shape", "gesture" or "face".
        which: &'static str,
        /// "features" or "classes".
        what: &'static str,
        /// The file's.
        got: Vec<String>,
        /// This build's.
        want: Vec<String>,
    },
    /// A network does not fit together.
    #[error("{origin}: the {which} network: {source}")]
    Network {
        /// The file.
        origin: String,
        /// Which network: "colour", "shape", "gesture" or "face".
        which: &'static str,
        /// What is wrong.
        source: MlpError,
    },
}

/// What every models file opens with: which format and version it is.
#[derive(Deserialize)]
struct Stamp {
    format: String,
    version: u32,
}

/// A models file's text as `T` (the objects' or the people's file), once its format and
/// version are `want_format` and `want_version`. The stamp is read first, so a file of another
/// version is refused by its version even when its layout has changed too.
pub fn parse_stamped<T: DeserializeOwned>(
    origin: &str,
    text: &str,
    want_format: &'static str,
    want_version: u32,
) -> Result<T, ModelsError> {
    let syntax = |e: toml::de::Error| ModelsError::Syntax {
        origin: origin.into(),
        why: e.to_string().trim_end().to_owned(),
    };
    let stamp: Stamp = toml::from_str(text).map_err(syntax)?;
    if stamp.format != want_format || stamp.version != want_version {
        return Err(ModelsError::Version {
            origin: origin.into(),
            format: stamp.format,
            version: stamp.version,
            want_format,
            want_version,
        });
    }
    toml::from_str(text).map_err(syntax)
}

/// Owned copies of names.
pub fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| (*s).to_owned()).collect()
}

/// The colour classes' names in id order.
pub fn colour_classes() -> Vec<String> {
    Colour::ALL.iter().map(|c| c.name().to_owned()).collect()
}

/// The shape classes' names in id order.
pub fn shape_classes() -> Vec<String> {
    Shape::ALL.iter().map(|c| c.name().to_owned()).collect()
}

/// An object's colour features.
pub fn colour_features(o: &Object) -> [f32; 3] {
    o.colour
}

/// An object's shape features.
pub fn shape_features(o: &Object) -> [f32; 6] {
    [
        o.shape[0], o.shape[1], o.shape[2], o.fill, o.height_m, o.flat_top,
    ]
}

impl Models {
    /// Models from the networks, stamped with this build's format, features and classes.
    pub fn new(colour: Mlp, shape: Mlp, trained: String) -> Self {
        Self {
            format: FORMAT.into(),
            version: VERSION,
            trained,
            colour: Classifier {
                features: names(&COLOUR_FEATURES),
                classes: colour_classes(),
                mlp: colour,
            },
            shape: Classifier {
                features: names(&SHAPE_FEATURES),
                classes: shape_classes(),
                mlp: shape,
            },
        }
    }

    /// The embedded default models.
    pub fn embedded() -> Result<Self, ModelsError> {
        Self::from_toml("embedded models/default.toml", EMBEDDED)
    }

    /// Models from a file's text, checked.
    pub fn from_toml(origin: &str, text: &str) -> Result<Self, ModelsError> {
        let m: Models = parse_stamped(origin, text, FORMAT, VERSION)?;
        m.colour
            .check(origin, "colour", &COLOUR_FEATURES, colour_classes())?;
        m.shape
            .check(origin, "shape", &SHAPE_FEATURES, shape_classes())?;
        Ok(m)
    }

    /// The file's text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("models are plain numbers and strings")
    }

    /// An object's colour and shape, with the two networks' probabilities multiplied.
    pub fn recognise(&self, o: &Object) -> (Colour, Shape, f32) {
        let (c, pc) = self.colour.mlp.classify(&colour_features(o));
        let (s, ps) = self.shape.mlp.classify(&shape_features(o));
        (
            Colour::ALL.get(c).copied().unwrap_or(Colour::Red),
            Shape::ALL.get(s).copied().unwrap_or(Shape::Cube),
            pc * ps,
        )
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
            Models::embedded().unwrap().to_toml()
        );
        let e = Models::from_toml("mine.toml", &text)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown field") && e.contains("colour_gain"),
            "{e}"
        );
        assert!(e.starts_with("mine.toml"), "{e}");
    }

    #[test]
    fn the_embedded_models_load() {
        let m = Models::embedded().unwrap();
        assert_eq!(m.colour.mlp.classes(), Colour::ALL.len());
        assert_eq!(m.shape.mlp.inputs(), SHAPE_FEATURES.len());
        // and survive a round trip through their text
        assert_eq!(Models::from_toml("again", &m.to_toml()).unwrap(), m);
    }

    #[test]
    fn damaged_or_mismatched_files_are_refused_by_name() {
        let text = Models::embedded().unwrap().to_toml();
        let err = |t: &str| Models::from_toml("m.toml", t).unwrap_err().to_string();
        assert!(err("hello").contains("m.toml: not a models file"));
        assert!(err(&text.replace("version = 1", "version = 9")).contains("version 9"));
        // a file of another version is named by its stamp, whatever its layout
        let e = err("format = \"bica-perception-models\"\nversion = 2\nnets = 3\n");
        assert!(
            e.contains("version 2") && !e.contains("not a models file"),
            "{e}"
        );
        let e = err(&text.replace("\"purple\"", "\"pink\""));
        assert!(e.contains("colour network's classes"), "{e}");
        let e = err(&text.replace("\"flat_top\"", "\"flatness\""));
        assert!(e.contains("shape network's features"), "{e}");
        // a weight removed from the hidden layer
        let mut m = Models::embedded().unwrap();
        m.shape.mlp.w1[3].pop();
        let e = err(&m.to_toml());
        assert!(
            e.contains("the shape network") && e.contains("hidden layer"),
            "{e}"
        );
    }
}
