//! Exponential restart back-off.

use std::time::Duration;

/// Delays between restarts: `initial`, doubling up to `max`; back to `initial` after a daemon
/// stayed up for `reset_after`.
#[derive(Debug, Clone)]
pub struct Backoff {
    initial: Duration,
    max: Duration,
    reset_after: Duration,
    next: Duration,
}

impl Backoff {
    /// A back-off starting at `initial`.
    pub fn new(initial: Duration, max: Duration, reset_after: Duration) -> Self {
        Self {
            initial,
            max,
            reset_after,
            next: initial,
        }
    }

    /// The delay before the restart of a daemon that had been up for `uptime`.
    pub fn delay(&mut self, uptime: Duration) -> Duration {
        if uptime >= self.reset_after {
            self.next = self.initial;
        }
        let d = self.next;
        self.next = (self.next * 2).min(self.max);
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubles_up_to_the_cap_and_resets_after_a_long_run() {
        let ms = Duration::from_millis;
        let mut b = Backoff::new(ms(100), ms(500), ms(10_000));
        let quick = ms(50);
        let delays: Vec<_> = (0..5).map(|_| b.delay(quick)).collect();
        assert_eq!(delays, [ms(100), ms(200), ms(400), ms(500), ms(500)]);
        assert_eq!(b.delay(ms(20_000)), ms(100));
        assert_eq!(b.delay(quick), ms(200));
    }
}
