//! Playing a motion file's pages in time: each step moves every enabled servo from where the
//! last step left it to the step's positions along a minimum-jerk profile (zero velocity and
//! acceleration at both ends, so a gesture starts and stops without a jolt), then holds for the
//! step's pause. A page repeats as often as it says, then goes on to its next page; stopping
//! finishes the current page and plays its exit page. Times scale by 32 / speed rate, as in
//! RoboPlus.

use std::sync::Arc;

use crate::mtn::{MotionFile, Page, SLOTS};

/// Why a motion cannot start.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PlayError {
    /// No such page.
    #[error("the motion file has no page {0}")]
    NoPage(usize),
    /// A page without steps.
    #[error("page {number} ({name}) has no steps")]
    Empty {
        /// Its number.
        number: usize,
        /// Its name.
        name: String,
    },
}

/// The minimum-jerk profile: 0 at 0, 1 at 1, flat at both ends.
pub fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

/// Where the servos should be now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Goal per ID (raw positions, fractional: round when writing).
    pub positions: [f64; SLOTS],
    /// Which IDs the motion drives.
    pub enabled: [bool; SLOTS],
    /// The page playing (its number), or the last one when done.
    pub page: usize,
    /// The motion is over; `positions` is where it ended.
    pub done: bool,
}

/// A motion being played. It shares its file (starting one does not allocate).
#[derive(Debug, Clone)]
pub struct Player {
    file: Arc<MotionFile>,
    page: usize,
    repeat: u32,
    step: usize,
    /// Time into the current step (its move, then its pause), seconds.
    t: f64,
    from: [f64; SLOTS],
    stopping: bool,
    /// Playing the exit page: it ends the motion, whatever it chains to.
    exiting: bool,
    done: bool,
}

/// Scale of a page's times.
fn time_scale(p: &Page) -> f64 {
    32.0 / f64::from(p.speed_rate.max(1))
}

impl Player {
    /// Plays `file` from page `page`, the servos starting at `from` (their present positions).
    pub fn new(file: &Arc<MotionFile>, page: usize, from: [f64; SLOTS]) -> Result<Self, PlayError> {
        file.page(page).ok_or(PlayError::NoPage(page))?;
        // the start page and every page another one chains to need steps
        let reached = |n: usize| n == page || file.pages.iter().any(|o| o.next == n || o.exit == n);
        if let Some(q) = file
            .pages
            .iter()
            .find(|q| q.steps.is_empty() && reached(q.number))
        {
            return Err(PlayError::Empty {
                number: q.number,
                name: q.name.clone(),
            });
        }
        Ok(Self {
            file: Arc::clone(file),
            page,
            repeat: 0,
            step: 0,
            t: 0.0,
            from,
            stopping: false,
            exiting: false,
            done: false,
        })
    }

    /// Asks the motion to stop: the current page plays to its end, then its exit page.
    pub fn stop(&mut self) {
        self.stopping = true;
    }

    fn current(&self) -> &Page {
        self.file
            .page(self.page)
            .expect("checked at start and on every page change")
    }

    /// The goals at the current time.
    fn frame(&self) -> Frame {
        let p = self.current();
        let s = &p.steps[self.step.min(p.steps.len() - 1)];
        let move_s = s.time_s * time_scale(p);
        let k = if self.done || move_s <= 0.0 {
            1.0
        } else {
            min_jerk(self.t / move_s)
        };
        let mut positions = self.from;
        for (i, x) in positions.iter_mut().enumerate() {
            if self.file.enabled[i] {
                *x += (f64::from(s.positions[i]) - *x) * k;
            }
        }
        Frame {
            positions,
            enabled: self.file.enabled,
            page: self.page,
            done: self.done,
        }
    }

    /// Advances by `dt_s` and returns where the servos should be.
    pub fn advance(&mut self, dt_s: f64) -> Frame {
        if self.done {
            return self.frame();
        }
        self.t += dt_s.max(0.0);
        // a file of zero-length steps chaining in a circle must not hang the caller
        for _ in 0..10_000 {
            let p = self.current();
            let scale = time_scale(p);
            let s = &p.steps[self.step];
            let length = (s.time_s + s.pause_s) * scale;
            if self.t < length {
                return self.frame();
            }
            let (target, steps, repeat, next, exit) =
                (s.positions, p.steps.len(), p.repeat, p.next, p.exit);
            // the step is over: it becomes the start of the next
            self.t -= length;
            for (i, x) in self.from.iter_mut().enumerate() {
                if self.file.enabled[i] {
                    *x = f64::from(target[i]);
                }
            }
            self.step += 1;
            if self.step < steps {
                continue;
            }
            self.step = 0;
            self.repeat += 1;
            if self.repeat < repeat && !self.stopping && !self.exiting {
                continue;
            }
            self.repeat = 0;
            let then = if self.stopping { exit } else { next };
            if then == 0 || self.exiting || (self.stopping && self.page == exit) {
                self.done = true;
                self.step = steps - 1;
                return self.frame();
            }
            // the exit page plays once, then the motion ends
            self.exiting = self.stopping;
            self.stopping = false;
            self.page = then;
        }
        self.done = true;
        self.frame()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mtn::tests::two_pages;

    fn file() -> Arc<MotionFile> {
        Arc::new(MotionFile::parse("t.mtn", &two_pages()).unwrap())
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-6
    }

    #[test]
    fn the_minimum_jerk_profile_starts_and_ends_flat() {
        assert_eq!((min_jerk(0.0), min_jerk(1.0)), (0.0, 1.0));
        assert!(close(min_jerk(0.5), 0.5));
        // slope ~0 at the ends, 1.875 in the middle
        let slope = |t: f64| (min_jerk(t + 1e-6) - min_jerk(t - 1e-6)) / 2e-6;
        assert!(slope(1e-6).abs() < 1e-3 && slope(1.0 - 1e-6).abs() < 1e-3);
        assert!((slope(0.5) - 1.875).abs() < 1e-3);
    }

    #[test]
    fn pages_play_their_steps_on_time_repeat_and_chain() {
        let f = file();
        let mut p = Player::new(&f, 1, [512.0; SLOTS]).unwrap();
        let mut t = 0.0;
        let mut at = |p: &mut Player, until: f64| {
            let fr = p.advance(until - t);
            t = until;
            fr
        };
        // step 1: 512 -> 400 over 0.5 s, halfway at 0.25 s
        assert!(close(at(&mut p, 0.25).positions[5], 456.0));
        assert!(close(at(&mut p, 0.5).positions[5], 400.0));
        // its pause holds until 0.6 s
        assert!(close(at(&mut p, 0.59).positions[5], 400.0));
        // step 2: 400 -> 600 over 0.25 s
        assert!(close(at(&mut p, 0.725).positions[5], 500.0));
        // the page repeats: at 0.85 + 0.25 it is halfway from 600 back to 400
        let f2 = at(&mut p, 1.1);
        assert!(close(f2.positions[5], 500.0) && f2.page == 1, "{f2:?}");
        // then page 2 at speed rate 64: its 1 s step takes 0.5 s, 600 -> 512
        let f3 = at(&mut p, 1.7 + 0.25);
        assert!(close(f3.positions[5], 556.0) && f3.page == 2, "{f3:?}");
        let end = at(&mut p, 2.3);
        assert!(end.done && close(end.positions[5], 512.0), "{end:?}");
        // a disabled ID is left where it was
        assert!(close(end.positions[0], 512.0) && !end.enabled[0]);
    }

    #[test]
    fn stopping_finishes_the_page_and_plays_the_exit_page() {
        // a walking loop: page 1 chains to itself; its exit page is 2
        let text = two_pages().replace("play_param=2 0 2 32 32", "play_param=1 2 1 32 32");
        let f = Arc::new(MotionFile::parse("t.mtn", &text).unwrap());
        let mut p = Player::new(&f, 1, [512.0; SLOTS]).unwrap();
        // it loops for as long as nobody stops it
        for _ in 0..40 {
            assert!(!p.advance(0.1).done);
        }
        p.stop();
        let mut frames = Vec::new();
        for _ in 0..40 {
            frames.push(p.advance(0.05));
        }
        assert!(frames.iter().any(|f| f.page == 2), "the exit page played");
        let last = frames.last().unwrap();
        assert!(last.done && close(last.positions[5], 512.0), "{last:?}");
    }

    #[test]
    fn a_missing_or_empty_page_is_refused() {
        let f = file();
        assert_eq!(
            Player::new(&f, 3, [512.0; SLOTS]).unwrap_err(),
            PlayError::NoPage(3)
        );
        let text = two_pages().replace("step=512", "x=512");
        let f = Arc::new(MotionFile::parse("t.mtn", &text).unwrap());
        let e = Player::new(&f, 1, [512.0; SLOTS]).unwrap_err();
        assert!(e.to_string().contains("page 2 (rest) has no steps"), "{e}");
    }
}
