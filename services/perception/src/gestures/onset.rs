//! When a movement into a gesture began: the answer's onset (the response time's end).
//!
//! A gesture is recognised once the body is in its posture, which it takes a while to reach
//! from where it was (the world's children: 0.25 to 0.9 s, mean 0.57 s, issue 14's
//! evaluation). The onset the response time runs to is where that movement began
//! ([`Movement::start_of`]). On the world's children its error is a tenth of a second
//! (`bica study`'s agreement: mean +0.006 s, mean absolute 0.11 s over 17 answers).
//!
//! The posture is the frame's first [`POSE`] features: the hands about the body, to the head
//! and apart, the hips' bend, the lean and the shoulders' twist, all in the body's own scale,
//! so a person walking or seen from farther off does not move it.

use super::features::FEATURES;

/// The posture features.
pub const POSE: usize = 13;
/// Frames kept: 3 s at 30 Hz, longer than any movement into a gesture.
pub const FRAMES: usize = 90;
/// Frames a posture is averaged over (the skeleton's jitter moves a feature by a tenth of the
/// body's scale from frame to frame).
const SMOOTH: usize = 5;
/// The longest a movement into a gesture takes (s): the posture this long before it was
/// recognised is where it came from.
pub const REACH_S: f64 = 1.8;
/// The movement began where the posture was last this share of the way from the recognised one.
pub const FROM: f32 = 0.9;
/// Less change than this (in the body's scale) is no movement.
pub const MOVING: f32 = 0.3;

/// The recent postures.
#[derive(Debug, Clone)]
pub struct Movement {
    pose: [[f32; POSE]; FRAMES],
    at_ns: [u64; FRAMES],
    seen: [bool; FRAMES],
    /// The next slot, and the slots filled.
    next: usize,
    len: usize,
}

impl Default for Movement {
    fn default() -> Self {
        Self::new()
    }
}

impl Movement {
    /// No posture yet.
    pub fn new() -> Self {
        Self {
            pose: [[0.0; POSE]; FRAMES],
            at_ns: [0; FRAMES],
            seen: [false; FRAMES],
            next: 0,
            len: 0,
        }
    }

    /// One frame at `now_ns`: the person's features, or `None` when nobody was seen.
    pub fn push(&mut self, now_ns: u64, features: Option<&[f32; FEATURES]>) {
        let k = self.next;
        self.at_ns[k] = now_ns;
        self.seen[k] = features.is_some();
        if let Some(f) = features {
            self.pose[k].copy_from_slice(&f[..POSE]);
        }
        self.next = (k + 1) % FRAMES;
        self.len = (self.len + 1).min(FRAMES);
    }

    /// The slot `back` frames before the newest.
    fn slot(&self, back: usize) -> usize {
        (self.next + FRAMES - 1 - back) % FRAMES
    }

    /// The posture `back` frames before the newest, averaged over [`SMOOTH`] frames around it
    /// (those kept and seen); `None` where none is.
    fn smoothed(&self, back: usize) -> Option<[f32; POSE]> {
        let lo = back.saturating_sub(SMOOTH / 2);
        let hi = (back + SMOOTH / 2).min(self.len.saturating_sub(1));
        let mut sum = [0.0f32; POSE];
        let mut n = 0;
        for b in lo..=hi {
            let k = self.slot(b);
            if self.seen[k] {
                for (s, p) in sum.iter_mut().zip(&self.pose[k]) {
                    *s += p;
                }
                n += 1;
            }
        }
        (n > 0).then(|| sum.map(|s| s / n as f32))
    }

    /// When the movement into the posture first recognised at `recognised_ns` began: not
    /// before `not_before_ns` (the request), and `recognised_ns` itself where the body did not
    /// move into it (or it is not kept).
    ///
    /// The body's posture [`REACH_S`] before the recognised frame (or at the request, if
    /// later) is where it came from; the movement began at the last frame at which the
    /// (smoothed) posture was still [`FROM`] of the way from the recognised posture as that.
    pub fn start_of(&self, recognised_ns: u64, not_before_ns: u64) -> u64 {
        let Some(first) = (0..self.len).find(|&b| self.at_ns[self.slot(b)] == recognised_ns) else {
            return recognised_ns;
        };
        let from_ns = recognised_ns
            .saturating_sub((REACH_S * 1e9) as u64)
            .max(not_before_ns);
        let Some(origin) = (first..self.len)
            .take_while(|&b| self.at_ns[self.slot(b)] >= from_ns)
            .filter(|&b| self.seen[self.slot(b)])
            .last()
        else {
            return recognised_ns;
        };
        let (Some(target), Some(start)) = (self.smoothed(first), self.smoothed(origin)) else {
            return recognised_ns;
        };
        let far = |p: &[f32; POSE]| {
            p.iter()
                .zip(&target)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max)
        };
        let whole = far(&start);
        if whole < MOVING {
            return recognised_ns;
        }
        for back in first..=origin {
            if self.smoothed(back).is_some_and(|p| far(&p) >= FROM * whole) {
                return self.at_ns[self.slot(back)].max(not_before_ns);
            }
        }
        recognised_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FRAME: u64 = 33_333_333;

    fn features(x: f32) -> [f32; FEATURES] {
        let mut f = [0.0; FEATURES];
        f[1] = x;
        f
    }

    #[test]
    fn the_onset_is_where_the_body_began_to_move_into_the_posture() {
        let mut m = Movement::new();
        // still at 0 for frames 0-29, a hand rising 0.1 a frame over frames 30-39, then held
        for k in 0..60u64 {
            let x = (k.saturating_sub(30).min(10)) as f32 * 0.1;
            m.push(k * FRAME, Some(&features(x)));
        }
        // recognised at frame 38, the movement began after frame 30 (its last still frame)
        let onset = m.start_of(38 * FRAME, 0);
        assert!(
            (30 * FRAME..=31 * FRAME).contains(&onset),
            "onset at frame {}",
            onset as f64 / FRAME as f64
        );
        // never before the request
        assert_eq!(m.start_of(38 * FRAME, 34 * FRAME), 34 * FRAME);
    }

    #[test]
    fn a_posture_reached_without_moving_or_out_of_reach_is_its_own_onset() {
        let mut m = Movement::new();
        for k in 0..40u64 {
            m.push(k * FRAME, Some(&features(0.5)));
        }
        assert_eq!(m.start_of(20 * FRAME, 0), 20 * FRAME);
        // a frame not kept
        assert_eq!(m.start_of(500 * FRAME, 0), 500 * FRAME);
        // nobody seen just before: the walk back stops there
        let mut m = Movement::new();
        for k in 0..10u64 {
            m.push(k * FRAME, None);
        }
        for k in 10..20u64 {
            m.push(k * FRAME, Some(&features((k - 10) as f32 * 0.2)));
        }
        // (it moved from the first frame seen, the 10th: the smoothing over the frames seen
        // places it one later)
        assert_eq!(m.start_of(19 * FRAME, 0), 11 * FRAME);
    }
}
