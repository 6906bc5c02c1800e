//! Emotion labels from a point (A, V) of the arousal-valence plane (thesis Fig. 4.6, Table 4.1).
//!
//! The plane is read as a circumplex: valence along the horizontal axis, arousal along the
//! vertical one, a label per sector of angle, and a neutral disc at the centre where neither
//! is pronounced. The sectors are configuration; the defaults place the thesis's nine labels
//! around the circle in Russell's order.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The thesis's nine emotions, and neutral for the centre of the plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u32)]
pub enum Emotion {
    /// Near the centre: no pronounced emotion.
    Neutral = 0,
    /// Pleasant, moderately aroused.
    Happy = 1,
    /// Pleasant, calm.
    Relaxed = 2,
    /// Pleasant, highly aroused.
    Excited = 3,
    /// Unpleasant, moderately low arousal.
    Sad = 4,
    /// Unpleasant, low arousal.
    Depressed = 5,
    /// Unpleasant, highly aroused.
    Angry = 6,
    /// Low arousal, neither pleasant nor unpleasant.
    Fatigued = 7,
    /// Pleasant, low arousal.
    Calm = 8,
    /// Highly aroused, unpleasant.
    Stressed = 9,
}

impl Emotion {
    /// All labels, by their number.
    pub const ALL: [Emotion; 10] = [
        Emotion::Neutral,
        Emotion::Happy,
        Emotion::Relaxed,
        Emotion::Excited,
        Emotion::Sad,
        Emotion::Depressed,
        Emotion::Angry,
        Emotion::Fatigued,
        Emotion::Calm,
        Emotion::Stressed,
    ];

    /// The label of a number (as frames carry it), if it is one.
    pub fn from_number(n: u32) -> Option<Emotion> {
        Self::ALL.get(n as usize).copied()
    }

    /// The label as a word.
    pub fn name(self) -> &'static str {
        match self {
            Emotion::Neutral => "neutral",
            Emotion::Happy => "happy",
            Emotion::Relaxed => "relaxed",
            Emotion::Excited => "excited",
            Emotion::Sad => "sad",
            Emotion::Depressed => "depressed",
            Emotion::Angry => "angry",
            Emotion::Fatigued => "fatigued",
            Emotion::Calm => "calm",
            Emotion::Stressed => "stressed",
        }
    }
}

/// One label's sector: angles (degrees, counter-clockwise from the positive valence axis) from
/// `from_deg` up to `to_deg`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sector {
    /// The label.
    pub label: Emotion,
    /// Start angle, included.
    pub from_deg: f32,
    /// End angle, excluded; larger than `from_deg`.
    pub to_deg: f32,
}

/// The regions of the plane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmotionRegions {
    /// Inside this distance from the centre the emotion is neutral.
    pub neutral_radius: f32,
    /// Sectors in order of angle, together covering 360 degrees from the first one's start.
    pub sectors: Vec<Sector>,
}

impl Default for EmotionRegions {
    fn default() -> Self {
        let sector = |label, from_deg, to_deg| Sector {
            label,
            from_deg,
            to_deg,
        };
        Self {
            neutral_radius: 0.2,
            sectors: vec![
                sector(Emotion::Happy, -20.0, 25.0),
                sector(Emotion::Excited, 25.0, 75.0),
                sector(Emotion::Stressed, 75.0, 120.0),
                sector(Emotion::Angry, 120.0, 160.0),
                sector(Emotion::Sad, 160.0, 200.0),
                sector(Emotion::Depressed, 200.0, 245.0),
                sector(Emotion::Fatigued, 245.0, 285.0),
                sector(Emotion::Calm, 285.0, 315.0),
                sector(Emotion::Relaxed, 315.0, 340.0),
            ],
        }
    }
}

/// Why a set of regions was refused.
#[derive(Debug, Error, PartialEq)]
pub enum RegionError {
    /// No sectors at all.
    #[error("emotion regions: no sectors")]
    Empty,
    /// A bad neutral radius.
    #[error("emotion regions: neutral_radius must be a finite number >= 0, not {0}")]
    NeutralRadius(f32),
    /// A sector that is empty, reversed or not finite.
    #[error(
        "emotion regions: sector {index} ({label}) runs from {from} to {to} degrees; it must run forwards"
    )]
    Reversed {
        /// Position in the list.
        index: usize,
        /// Its label.
        label: &'static str,
        /// Its start.
        from: f32,
        /// Its end.
        to: f32,
    },
    /// A gap or an overlap between two neighbours.
    #[error(
        "emotion regions: sector {index} ({label}) starts at {from} degrees, but the one before ends at {previous_end}"
    )]
    NotContiguous {
        /// Position in the list.
        index: usize,
        /// Its label.
        label: &'static str,
        /// Its start.
        from: f32,
        /// The previous sector's end.
        previous_end: f32,
    },
    /// The sectors do not close the circle.
    #[error("emotion regions: the sectors cover {0} degrees, not 360")]
    NotACircle(f32),
}

impl EmotionRegions {
    /// Checks that the sectors tile the circle exactly once.
    pub fn validate(&self) -> Result<(), RegionError> {
        if !(self.neutral_radius.is_finite() && self.neutral_radius >= 0.0) {
            return Err(RegionError::NeutralRadius(self.neutral_radius));
        }
        let first = self.sectors.first().ok_or(RegionError::Empty)?;
        let mut end = first.from_deg;
        for (index, s) in self.sectors.iter().enumerate() {
            if !(s.from_deg.is_finite() && s.to_deg.is_finite() && s.to_deg > s.from_deg) {
                return Err(RegionError::Reversed {
                    index,
                    label: s.label.name(),
                    from: s.from_deg,
                    to: s.to_deg,
                });
            }
            if s.from_deg != end {
                return Err(RegionError::NotContiguous {
                    index,
                    label: s.label.name(),
                    from: s.from_deg,
                    previous_end: end,
                });
            }
            end = s.to_deg;
        }
        let covered = end - first.from_deg;
        if (covered - 360.0).abs() > 1e-3 {
            return Err(RegionError::NotACircle(covered));
        }
        Ok(())
    }

    /// The label of the point (A, V); regions assumed valid. Non-finite points are neutral.
    pub fn classify(&self, arousal: f32, valence: f32) -> Emotion {
        if !(arousal.is_finite() && valence.is_finite())
            || arousal.hypot(valence) < self.neutral_radius
        {
            return Emotion::Neutral;
        }
        let Some(first) = self.sectors.first() else {
            return Emotion::Neutral;
        };
        // the angle, turned into the circle that starts at the first sector
        let angle = arousal.atan2(valence).to_degrees();
        let angle = first.from_deg + (angle - first.from_deg).rem_euclid(360.0);
        self.sectors
            .iter()
            .find(|s| angle < s.to_deg)
            .or(self.sectors.last())
            .map_or(Emotion::Neutral, |s| s.label)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::equations::{arousal, valence};

    #[test]
    fn the_default_regions_tile_the_circle_with_the_nine_labels() {
        let r = EmotionRegions::default();
        r.validate().unwrap();
        let mut labels: Vec<_> = r.sectors.iter().map(|s| s.label.name()).collect();
        labels.sort();
        assert_eq!(
            labels,
            [
                "angry",
                "calm",
                "depressed",
                "excited",
                "fatigued",
                "happy",
                "relaxed",
                "sad",
                "stressed"
            ]
        );
    }

    #[test]
    fn points_get_the_label_of_their_sector() {
        let r = EmotionRegions::default();
        // (A, V): valence right, arousal up
        assert_eq!(r.classify(0.0, 0.9), Emotion::Happy);
        assert_eq!(r.classify(0.7, 0.7), Emotion::Excited);
        assert_eq!(r.classify(0.9, -0.1), Emotion::Stressed);
        assert_eq!(r.classify(0.6, -0.6), Emotion::Angry);
        assert_eq!(r.classify(0.0, -0.9), Emotion::Sad);
        assert_eq!(r.classify(-0.7, -0.7), Emotion::Depressed);
        assert_eq!(r.classify(-0.9, 0.0), Emotion::Fatigued);
        assert_eq!(r.classify(-0.8, 0.5), Emotion::Calm);
        assert_eq!(r.classify(-0.3, 0.8), Emotion::Relaxed);
        // just below the first sector's start (-20 degrees) wraps to the last sector
        assert_eq!(r.classify(-0.36, 0.93), Emotion::Relaxed);
        assert_eq!(r.classify(0.05, 0.05), Emotion::Neutral);
        assert_eq!(r.classify(f32::NAN, 0.5), Emotion::Neutral);
    }

    #[test]
    fn fast_accurate_answers_excite_and_slow_wrong_ones_depress() {
        let r = EmotionRegions::default();
        let (a, v) = (arousal(0.5).unwrap(), valence(2.0).unwrap());
        assert_eq!(r.classify(a, v), Emotion::Excited);
        let (a, v) = (arousal(5.0).unwrap(), valence(50.0).unwrap());
        assert_eq!(r.classify(a, v), Emotion::Depressed);
    }

    #[test]
    fn labels_go_to_numbers_and_back() {
        for e in Emotion::ALL {
            assert_eq!(Emotion::from_number(e as u32), Some(e));
        }
        assert_eq!(Emotion::from_number(10), None);
    }

    #[test]
    fn bad_regions_are_refused_with_the_reason() {
        let mut r = EmotionRegions::default();
        r.sectors[3].from_deg = 121.0;
        assert!(matches!(
            r.validate(),
            Err(RegionError::NotContiguous { index: 3, .. })
        ));
        let mut r = EmotionRegions::default();
        r.sectors.pop();
        assert_eq!(r.validate(), Err(RegionError::NotACircle(335.0)));
        let mut r = EmotionRegions::default();
        r.sectors[0].to_deg = -30.0;
        assert!(matches!(
            r.validate(),
            Err(RegionError::Reversed { index: 0, .. })
        ));
        let r = EmotionRegions {
            sectors: vec![],
            ..Default::default()
        };
        assert_eq!(r.validate(), Err(RegionError::Empty));
        let r = EmotionRegions {
            neutral_radius: f32::NAN,
            ..Default::default()
        };
        assert!(matches!(r.validate(), Err(RegionError::NeutralRadius(_))));
    }
}
