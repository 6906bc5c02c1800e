//! Attention (thesis 3.3.3): how far the robot's focus is from the human's, and how well the
//! recent events went.
//!
//! - **The pointing error** (eq 3.3), `x_r^h = x_o^r - x_o^h`: the location of the object the
//!   robot attends to minus that of the object the human attends to, here on the table top
//!   (metres along the camera's forward direction and across). Zero when both attend to the
//!   same object.
//! - **The windowed performance** (eq 3.4), `p = sum(TF_i, i = t..t + dt) / dt`: the TF bits of
//!   the last `dt` events summed and divided by `dt`. The thesis leaves open whether `dt` counts
//!   seconds or events; its sum runs over event indices, so here it counts events. Divided by
//!   `dt` even before `dt` events have happened, as the equation is written: performance grows
//!   from 0 as the first events come in.

use glam::Vec2;

/// Eq 3.3: the robot's attended location minus the human's.
pub fn pointing_error(robot: Vec2, human: Vec2) -> Vec2 {
    robot - human
}

/// Most events a window can span.
pub const MAX_WINDOW: usize = 64;

/// Eq 3.4 over the last `window` events, in fixed memory.
#[derive(Debug, Clone)]
pub struct Performance {
    window: usize,
    /// The last `window` bits, a ring; slots no event has filled yet hold 0.
    bits: [bool; MAX_WINDOW],
    next: usize,
}

impl Performance {
    /// A window of `window` events (clamped to 1..=[`MAX_WINDOW`]).
    pub fn new(window: usize) -> Self {
        Self {
            window: window.clamp(1, MAX_WINDOW),
            bits: [false; MAX_WINDOW],
            next: 0,
        }
    }

    /// Adds one event's TF bit.
    pub fn push(&mut self, tf: bool) {
        self.bits[self.next] = tf;
        self.next = (self.next + 1) % self.window;
    }

    /// The windowed performance: the last events' TF bits summed, over the window's length.
    pub fn value(&self) -> f32 {
        let ones = self.bits[..self.window].iter().filter(|&&b| b).count();
        ones as f32 / self.window as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pointing_error_is_the_difference_of_the_locations() {
        let e = pointing_error(Vec2::new(1.0, 0.1), Vec2::new(0.95, -0.05));
        assert!((e - Vec2::new(0.05, 0.15)).length() < 1e-6);
        assert_eq!(pointing_error(Vec2::ONE, Vec2::ONE), Vec2::ZERO);
    }

    #[test]
    fn performance_by_hand() {
        // window 4: TF 1, 1, 0, 1, 0, 0
        let mut p = Performance::new(4);
        assert_eq!(p.value(), 0.0);
        p.push(true);
        assert_eq!(p.value(), 0.25, "one event of four: 1/4");
        p.push(true);
        p.push(false);
        p.push(true);
        assert_eq!(p.value(), 0.75, "1 + 1 + 0 + 1 over 4");
        p.push(false);
        assert_eq!(
            p.value(),
            0.5,
            "the first event left the window: 1 + 0 + 1 + 0"
        );
        p.push(false);
        assert_eq!(p.value(), 0.25, "0 + 1 + 0 + 0");
    }

    #[test]
    fn a_window_out_of_range_is_clamped() {
        let mut p = Performance::new(0);
        p.push(true);
        assert_eq!(p.value(), 1.0);
        let mut q = Performance::new(1000);
        for _ in 0..MAX_WINDOW {
            q.push(true);
        }
        assert_eq!(q.value(), 1.0);
    }
}
