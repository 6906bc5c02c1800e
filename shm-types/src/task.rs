//! What the games ask of a person, and the words, colours, shapes and gestures they are made of.
//!
//! The ids here are shared by every process: the scenario manager asks with them (a
//! [`TaskRequest`]), the simulated world's child answers with them, perception reports them in
//! the `PerceptFrame`, and the world's truth frame labels with them. Each list is closed: a
//! value beyond it is [`crate::percept::NONE`] or refused by whoever reads it.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

use crate::header::FrameHeader;
use crate::percept::NONE;

vocabulary! {
    /// The four turn-taking games (thesis 4.3).
    Game {
        /// Peek-a-boo: the face hidden, then shown.
        PeekABoo = "peek-a-boo",
        /// Stand up, sit down.
        StandUpSitDown = "stand-up-sit-down",
        /// Just imitate: the partner copies a demonstrated gesture.
        JustImitate = "just-imitate",
        /// Getting to learn our body: show your chest, head, leg.
        LearnOurBody = "learn-our-body",
    }
}

vocabulary! {
    /// A person's postural gestures (thesis 4.2.1, 4.3): what the games ask for and what the
    /// world's people perform.
    Gesture {
        /// Both arms raised above the head.
        ArmsUp = "arms-up",
        /// Both hands on the chest.
        ShowChest = "show-chest",
        /// Both hands on the head.
        ShowHead = "show-head",
        /// One leg lifted forward, pointed at.
        ShowLeg = "show-leg",
        /// Rising from the chair.
        StandUp = "stand-up",
        /// Sitting down on the chair.
        SitDown = "sit-down",
        /// Both hands over the face.
        HideFace = "hide-face",
        /// The hands taken away from the face again.
        ShowFace = "show-face",
        /// Hands clapping in front of the chest.
        Clapping = "clapping",
        /// The right hand at the brow.
        Salute = "salute",
        /// An arm stretched toward an object.
        Pointing = "pointing",
        /// The head turned toward an object.
        Looking = "looking",
        /// Standing or sitting at rest, fidgeting.
        Idle = "idle",
        /// Attention elsewhere: looking away, wandering off.
        Distracted = "distracted",
    }
}

impl Game {
    /// The gestures the game is made of (thesis 4.3): what it asks for, and the wrong answers
    /// a child may give instead.
    pub fn gestures(self) -> &'static [Gesture] {
        match self {
            Game::PeekABoo => &[Gesture::HideFace, Gesture::ShowFace, Gesture::Clapping],
            Game::StandUpSitDown => &[Gesture::StandUp, Gesture::SitDown, Gesture::ArmsUp],
            Game::JustImitate => &[
                Gesture::ArmsUp,
                Gesture::Clapping,
                Gesture::Salute,
                Gesture::ShowChest,
                Gesture::ShowHead,
            ],
            Game::LearnOurBody => &[Gesture::ShowChest, Gesture::ShowHead, Gesture::ShowLeg],
        }
    }

    /// The gestures the game asks for, in the order a session asks them (thesis 4.3): its
    /// [`Game::gestures`] less those that are only ever wrong answers (clapping in
    /// peek-a-boo, arms up in stand-up sit-down).
    pub fn asked(self) -> &'static [Gesture] {
        match self {
            Game::PeekABoo => &[Gesture::HideFace, Gesture::ShowFace],
            Game::StandUpSitDown => &[Gesture::StandUp, Gesture::SitDown],
            Game::JustImitate | Game::LearnOurBody => self.gestures(),
        }
    }
}

vocabulary! {
    /// Colours of the table's blocks.
    Colour {
        /// Red.
        Red = "red",
        /// Green.
        Green = "green",
        /// Blue.
        Blue = "blue",
        /// Yellow.
        Yellow = "yellow",
        /// Orange.
        Orange = "orange",
        /// Purple.
        Purple = "purple",
    }
}

vocabulary! {
    /// Shapes of the table's blocks (Lego-like).
    Shape {
        /// A cube.
        Cube = "cube",
        /// A brick: a long box.
        Brick = "brick",
        /// A cylinder standing on its end.
        Cylinder = "cylinder",
        /// A triangular prism lying on a face.
        Prism = "prism",
        /// A ball.
        Sphere = "sphere",
    }
}

vocabulary! {
    /// The words a person in the world can say (colours, shapes, yes, no, the digits).
    Word {
        /// "red"
        Red = "red",
        /// "green"
        Green = "green",
        /// "blue"
        Blue = "blue",
        /// "yellow"
        Yellow = "yellow",
        /// "orange"
        Orange = "orange",
        /// "purple"
        Purple = "purple",
        /// "cube"
        Cube = "cube",
        /// "brick"
        Brick = "brick",
        /// "cylinder"
        Cylinder = "cylinder",
        /// "prism"
        Prism = "prism",
        /// "ball"
        Ball = "ball",
        /// "yes"
        Yes = "yes",
        /// "no"
        No = "no",
        /// "zero"
        Zero = "zero",
        /// "one"
        One = "one",
        /// "two"
        Two = "two",
        /// "three"
        Three = "three",
        /// "four"
        Four = "four",
        /// "five"
        Five = "five",
        /// "six"
        Six = "six",
        /// "seven"
        Seven = "seven",
        /// "eight"
        Eight = "eight",
        /// "nine"
        Nine = "nine",
    }
}

vocabulary! {
    /// Who gives a command (the thesis's two conditions, Tables 4.2 and 4.3).
    Asker {
        /// The human expert (teacher) gives the command.
        Teacher = "teacher",
        /// The robot gives the command.
        Robot = "robot",
    }
}

vocabulary! {
    /// Who asked the robot to move: the motor daemon's requests each name theirs, so that its
    /// arbitration and its record can tell a demonstration from a reaction.
    Requester {
        /// The limbic system's feedback (the basal ganglia's choice).
        Limbic = "limbic",
        /// The scenario manager: a game's demonstration, or pointing at an object.
        Scenario = "scenario",
        /// A person at the host: a test, `bica motor`, a therapist's console.
        Operator = "operator",
    }
}

/// One request to a person: "do this gesture" (and, for pointing and looking, "at that object";
/// for a question, "say this"). A new request has a new `request` number; repeated frames of one
/// request carry the same number, so a reader acts once per number.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.TaskRequest")]
pub struct TaskRequest {
    /// The common header.
    pub header: FrameHeader,
    /// When the request was made (`CLOCK_MONOTONIC`, ns): response times count from here.
    pub requested_ns: u64,
    /// Number of the request, from 1; 0 means "no request yet".
    pub request: u32,
    /// The game, a [`Game`] id.
    pub game: u32,
    /// The gesture asked for, a [`Gesture`] id.
    pub gesture: u32,
    /// The object the gesture refers to (index into the scene's objects), or [`NONE`].
    pub object: u32,
    /// The word the person should say, a [`Word`] id, or [`NONE`].
    pub word: u32,
    /// Who asks, an [`Asker`] id.
    pub asker: u32,
    /// The trial's time-out, ms: after it the request no longer stands.
    pub timeout_ms: u32,
    /// Reserved, zero.
    pub reserved: u32,
}
crate::impl_frame!(TaskRequest, "bica.TaskRequest", 1);
crate::assert_frame_size!(TaskRequest, 32 + 8 + 8 * 4);

impl TaskRequest {
    /// No request.
    pub fn none() -> Self {
        Self {
            object: NONE,
            word: NONE,
            ..Zeroable::zeroed()
        }
    }

    /// The request's game, gesture and asker, when each is a known id.
    pub fn decode(&self) -> Option<(Game, Gesture, Asker)> {
        Some((
            Game::from_id(self.game)?,
            Gesture::from_id(self.gesture)?,
            Asker::from_id(self.asker)?,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_game_asks_only_its_own_gestures_and_every_one_asks_two_or_more() {
        for &g in Game::ALL {
            assert!(g.asked().iter().all(|x| g.gestures().contains(x)), "{g:?}");
            assert!(g.asked().len() >= 2, "{g:?}");
        }
        assert!(!Game::PeekABoo.asked().contains(&Gesture::Clapping));
    }

    #[test]
    fn each_game_asks_for_distinct_postural_gestures() {
        for game in Game::ALL {
            let g = game.gestures();
            assert!(g.len() >= 3, "{game:?}: a wrong answer needs choices");
            for (k, a) in g.iter().enumerate() {
                assert!(!g[k + 1..].contains(a), "{game:?} repeats {a:?}");
                assert!(
                    !matches!(a, Gesture::Idle | Gesture::Distracted),
                    "{game:?} asks for {a:?}"
                );
            }
        }
        assert!(Game::PeekABoo.gestures().contains(&Gesture::HideFace));
        assert!(Game::StandUpSitDown.gestures().contains(&Gesture::SitDown));
    }

    #[test]
    fn ids_and_names_round_trip_and_unknown_ids_are_refused() {
        for g in Gesture::ALL {
            assert_eq!(Gesture::from_id(g.id()), Some(*g));
            assert_eq!(Gesture::from_name(g.name()), Some(*g));
        }
        assert_eq!(Gesture::from_id(Gesture::ALL.len() as u32), None);
        assert_eq!(Word::from_name("nine"), Some(Word::Nine));
        assert_eq!(Colour::from_name("magenta"), None);
        let mut r = TaskRequest::none();
        assert_eq!(
            r.decode(),
            Some((Game::PeekABoo, Gesture::ArmsUp, Asker::Teacher))
        );
        r.gesture = 99;
        assert_eq!(r.decode(), None);
    }
}
