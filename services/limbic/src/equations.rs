//! The limbic formulas of thesis section 4.2 (eq 4.1-4.5 and 4.11-4.13), each a pure function
//! with its singularities guarded. Where the thesis is ambiguous, the reading taken is written
//! beside the formula.

/// eq 4.1: arousal `A = 2 tanh(1 / t_resp) - 1` from the partner's response time in seconds. A
/// fast answer is arousing (A -> 1 as t -> 0), a slow one is not (A -> -1). `None` when the time
/// is not a positive finite number: then there is no event to appraise.
pub fn arousal(response_time_s: f32) -> Option<f32> {
    (response_time_s.is_finite() && response_time_s > 0.0)
        .then(|| 2.0 * (1.0 / response_time_s).tanh() - 1.0)
}

/// eq 4.2: valence `V = 2 tanh(10 / e) - 1` from the error of the recognised gesture. The thesis
/// writes "likelihood", but Appendix A passes the gesture error, and only an error makes the
/// formula sensible: a perfect gesture (e = 0) is pleasant (V = 1), a poor one unpleasant
/// (V -> -1; V = 0 at e = 18.2). `None` when the error is negative or not finite.
pub fn valence(gesture_error: f32) -> Option<f32> {
    (gesture_error.is_finite() && gesture_error >= 0.0)
        .then(|| 2.0 * (10.0 / gesture_error).tanh() - 1.0)
}

/// eq 4.3: the amygdala's reward `rew_am = ad / sqrt((1 - A)^2 + (1 - V)^2)`, `ad` the adrenaline
/// gain. The distance to the ideal event (1, 1) is held at `min_distance` or more, so the reward
/// stays finite; the default 0.25 makes the largest reward 4 ad, the value eq 4.12 measures
/// rewards against.
pub fn amygdala_reward(arousal: f32, valence: f32, adrenaline: f32, min_distance: f32) -> f32 {
    let distance = (1.0 - arousal).hypot(1.0 - valence);
    adrenaline / distance.max(min_distance)
}

/// eq 4.4: the working memory, the TF events (correct / incorrect) of the last `window` events,
/// and their performance `p = sum TF / window`. Read literally, the sum is divided by the
/// window's length even while fewer events have happened: a session starts at p = 0 and earns
/// its performance.
#[derive(Debug, Clone)]
pub struct WorkingMemory {
    events: Vec<bool>,
    next: usize,
    seen: usize,
}

impl WorkingMemory {
    /// An empty memory of `window` events (at least 1).
    pub fn new(window: usize) -> Self {
        Self {
            events: vec![false; window.max(1)],
            next: 0,
            seen: 0,
        }
    }

    /// One more event; the oldest drops out of a full window. Never allocates.
    pub fn push(&mut self, correct: bool) {
        self.events[self.next] = correct;
        self.next = (self.next + 1) % self.events.len();
        self.seen += 1;
    }

    /// p(t) in [0, 1].
    pub fn performance(&self) -> f32 {
        let held = self.seen.min(self.events.len());
        // the newest `held` entries end just before `next`
        let correct = (0..held)
            .filter(|k| {
                let at = (self.next + self.events.len() - 1 - k) % self.events.len();
                self.events[at]
            })
            .count();
        correct as f32 / self.events.len() as f32
    }

    /// Events seen since start.
    pub fn seen(&self) -> usize {
        self.seen
    }

    /// The window's length.
    pub fn window(&self) -> usize {
        self.events.len()
    }
}

/// eq 4.5: the hippocampal input `I_HC(x) = A exp(-(x - p)^2 / 2 V^2)` at a point `x` of the
/// performance axis: a Gaussian at the performance p whose amplitude is the arousal and whose
/// width is the valence. A negative arousal stays negative (a slow, unexciting event inhibits
/// the memory of that performance); the width is |V|, and never narrower than `min_width` (V near
/// 0 would otherwise make an impulse that falls between cells).
pub fn hippocampal_input(
    x: f32,
    performance: f32,
    arousal: f32,
    valence: f32,
    min_width: f32,
) -> f32 {
    let width = valence.abs().max(min_width);
    let d = x - performance;
    arousal * (-d * d / (2.0 * width * width)).exp()
}

/// The basal ganglia's four states (eq 4.11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum BgState {
    /// Rewarding and performing well.
    S1 = 1,
    /// Performing well, little reward.
    S2 = 2,
    /// Rewarding, performing poorly.
    S3 = 3,
    /// Neither.
    S4 = 4,
}

impl BgState {
    /// All four, in order.
    pub const ALL: [BgState; 4] = [BgState::S1, BgState::S2, BgState::S3, BgState::S4];

    /// 0-based index.
    pub fn index(self) -> usize {
        self as usize - 1
    }
}

/// eq 4.11: the state from a point (rew_am, p) of the basal-ganglia plane. The thesis names the
/// plane's axes (p, rew_am) but tests x1 >= 2 and x2 >= 0.75; a performance (a fraction) never
/// reaches 2 and the amygdala's reward mostly lies above 0.75, so the threshold 2 is read as
/// applying to rew_am and 0.75 to p: x1 = rew_am, x2 = p.
pub fn bg_state(
    reward_am: f32,
    performance: f32,
    reward_threshold: f32,
    performance_threshold: f32,
) -> BgState {
    match (
        reward_am >= reward_threshold,
        performance >= performance_threshold,
    ) {
        (true, true) => BgState::S1,
        (false, true) => BgState::S2,
        (true, false) => BgState::S3,
        (false, false) => BgState::S4,
    }
}

/// eq 4.12: the basal ganglia's reward `rew_bg = dp / sqrt((4 - rew_am)^2 + (1.5 - epi_resp)^2)`,
/// `dp` the dopamine gain; the distance is held at `min_distance` or more, so it stays finite.
pub fn bg_reward(reward_am: f32, episodic_response: f32, dopamine: f32, min_distance: f32) -> f32 {
    let distance = (4.0 - reward_am).hypot(1.5 - episodic_response);
    dopamine / distance.max(min_distance)
}

/// The robot's gestures, as the motor cortex knows them (thesis 4.2.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Gesture {
    /// Clapping.
    Clapping = 0,
    /// A salute.
    Salute = 1,
    /// Shaking an arm.
    ArmShake = 2,
    /// Shaking the head.
    HeadShake = 3,
    /// Opening both arms.
    OpenArms = 4,
    /// Hiding the face.
    HideFace = 5,
    /// Looking to the ground.
    LookToGround = 6,
}

impl Gesture {
    /// All seven, by index.
    pub const ALL: [Gesture; 7] = [
        Gesture::Clapping,
        Gesture::Salute,
        Gesture::ArmShake,
        Gesture::HeadShake,
        Gesture::OpenArms,
        Gesture::HideFace,
        Gesture::LookToGround,
    ];

    /// 0-based index.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Gesture::Clapping => "clapping",
            Gesture::Salute => "salute",
            Gesture::ArmShake => "arm shake",
            Gesture::HeadShake => "head shake",
            Gesture::OpenArms => "opening two arms",
            Gesture::HideFace => "hide face",
            Gesture::LookToGround => "look to ground",
        }
    }
}

/// The four action sets of eq 4.13.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum ActionSet {
    /// Clapping, salute.
    A1 = 1,
    /// Arm shake, head shake.
    A2 = 2,
    /// Opening two arms.
    A3 = 3,
    /// Hide face, look to ground.
    A4 = 4,
}

impl ActionSet {
    /// The gestures of the set.
    pub fn gestures(self) -> &'static [Gesture] {
        match self {
            ActionSet::A1 => &[Gesture::Clapping, Gesture::Salute],
            ActionSet::A2 => &[Gesture::ArmShake, Gesture::HeadShake],
            ActionSet::A3 => &[Gesture::OpenArms],
            ActionSet::A4 => &[Gesture::HideFace, Gesture::LookToGround],
        }
    }
}

/// eq 4.13: the action set from the state and the point's position `(x1, x2)` on the plane,
/// each axis scaled to [-1, 1] over the field (rew_am along x1, p along x2, as in
/// [`bg_state`]). In the thesis's raw units both coordinates are positive, so `x1 <= -x2`
/// would never hold and a2 could never be chosen: the test is read on the centred plane, where
/// it splits states 2 and 3 along the anti-diagonal. The last row's "s4" is a4.
pub fn action_set(state: BgState, x1: f32, x2: f32) -> ActionSet {
    match state {
        BgState::S1 => ActionSet::A1,
        BgState::S4 => ActionSet::A4,
        BgState::S2 | BgState::S3 if x1 <= -x2 => ActionSet::A2,
        BgState::S2 | BgState::S3 => ActionSet::A3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() <= 1e-6 * b.abs().max(1.0)
    }

    #[test]
    fn arousal_follows_eq_4_1() {
        // 2 tanh(1) - 1 and 2 tanh(2) - 1
        assert!(close(arousal(1.0).unwrap(), 0.523_188_3));
        assert!(close(arousal(0.5).unwrap(), 0.928_055_2));
        // the limits: an instant answer, a very slow one
        assert_eq!(arousal(1e-30), Some(1.0));
        assert!(close(arousal(1e6).unwrap(), -1.0 + 2e-6));
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            assert_eq!(arousal(bad), None, "t = {bad}");
        }
    }

    #[test]
    fn valence_follows_eq_4_2() {
        assert!(close(valence(10.0).unwrap(), 0.523_188_3));
        // 2 tanh(0.5) - 1
        assert!(close(valence(20.0).unwrap(), -0.075_765_7));
        // a perfect gesture: 10 / 0 = inf, tanh = 1
        assert_eq!(valence(0.0), Some(1.0));
        for bad in [-0.1, f32::NAN, f32::INFINITY] {
            assert_eq!(valence(bad), None, "e = {bad}");
        }
    }

    #[test]
    fn amygdala_reward_follows_eq_4_3_and_stays_finite() {
        // 1 / sqrt(2), 1 / (2 sqrt 2)
        assert!(close(
            amygdala_reward(0.0, 0.0, 1.0, 0.25),
            std::f32::consts::FRAC_1_SQRT_2
        ));
        assert!(close(amygdala_reward(-1.0, -1.0, 1.0, 0.25), 0.353_553_4));
        assert!(close(
            amygdala_reward(0.0, 0.0, 2.0, 0.25),
            std::f32::consts::SQRT_2
        ));
        // at and next to the singular point (1, 1): held at ad / 0.25
        assert_eq!(amygdala_reward(1.0, 1.0, 1.0, 0.25), 4.0);
        assert_eq!(amygdala_reward(0.9, 1.0, 1.0, 0.25), 4.0);
        // 0.6 away: not clamped
        assert!(close(amygdala_reward(0.4, 1.0, 1.0, 0.25), 1.0 / 0.6));
    }

    #[test]
    fn performance_is_the_windowed_tf_sum_of_eq_4_4() {
        let mut wm = WorkingMemory::new(4);
        assert_eq!(wm.performance(), 0.0);
        wm.push(true);
        wm.push(true);
        // two correct events in a window of four, literally sum / window
        assert_eq!(wm.performance(), 0.5);
        wm.push(false);
        wm.push(true);
        assert_eq!(wm.performance(), 0.75);
        // the first (correct) event drops out: F, T, F... window is F T T F now
        wm.push(false);
        assert_eq!(wm.performance(), 0.5);
        assert_eq!(wm.seen(), 5);
        // a window of 0 is taken as 1
        let mut one = WorkingMemory::new(0);
        one.push(true);
        assert_eq!((one.window(), one.performance()), (1, 1.0));
    }

    #[test]
    fn hippocampal_input_follows_eq_4_5_with_a_floor_on_its_width() {
        assert!(close(hippocampal_input(0.6, 0.6, 0.8, 0.2, 0.02), 0.8));
        // one width away: A e^(-1/2)
        assert!(close(
            hippocampal_input(0.8, 0.6, 0.8, 0.2, 0.02),
            0.8 * 0.606_530_66
        ));
        // negative valence: width |V|; negative arousal: an inhibitory input
        assert!(close(
            hippocampal_input(0.4, 0.6, -0.5, -0.2, 0.02),
            -0.5 * 0.606_530_66
        ));
        // V = 0: the floor width, not a division by zero
        let at = hippocampal_input(0.62, 0.6, 1.0, 0.0, 0.02);
        assert!(close(at, 0.606_530_66), "{at}");
    }

    #[test]
    fn states_follow_eq_4_11_with_rew_am_on_x1_and_p_on_x2() {
        assert_eq!(bg_state(2.0, 0.75, 2.0, 0.75), BgState::S1);
        assert_eq!(bg_state(1.99, 0.75, 2.0, 0.75), BgState::S2);
        assert_eq!(bg_state(2.0, 0.74, 2.0, 0.75), BgState::S3);
        assert_eq!(bg_state(0.0, 0.0, 2.0, 0.75), BgState::S4);
    }

    #[test]
    fn bg_reward_follows_eq_4_12_and_stays_finite() {
        // 1 / sqrt(16 + 2.25), 1 / sqrt(4 + 1)
        assert!(close(bg_reward(0.0, 0.0, 1.0, 0.25), 0.234_082_3));
        assert!(close(bg_reward(2.0, 0.5, 1.0, 0.25), 0.447_213_6));
        assert!(close(bg_reward(2.0, 0.5, 3.0, 0.25), 1.341_640_8));
        assert_eq!(bg_reward(4.0, 1.5, 1.0, 0.25), 4.0);
    }

    #[test]
    fn action_sets_follow_eq_4_13_on_the_centred_plane() {
        assert_eq!(action_set(BgState::S1, 0.9, 0.9), ActionSet::A1);
        assert_eq!(action_set(BgState::S4, -0.9, -0.9), ActionSet::A4);
        // state 2 (little reward, good performance): below the anti-diagonal a2, above a3
        assert_eq!(action_set(BgState::S2, -0.7, 0.6), ActionSet::A2);
        assert_eq!(action_set(BgState::S2, -0.5, 0.6), ActionSet::A3);
        // state 3 (rewarding, poor performance)
        assert_eq!(action_set(BgState::S3, 0.1, -0.5), ActionSet::A2);
        assert_eq!(action_set(BgState::S3, 0.6, -0.5), ActionSet::A3);
        // on the diagonal itself: a2 (x1 <= -x2)
        assert_eq!(action_set(BgState::S2, -0.5, 0.5), ActionSet::A2);
        let all: Vec<_> = [ActionSet::A1, ActionSet::A2, ActionSet::A3, ActionSet::A4]
            .iter()
            .flat_map(|s| s.gestures())
            .collect();
        assert_eq!(all.len(), Gesture::ALL.len(), "every gesture in one set");
    }
}
