//! One log line per interval for a failure that repeats (a full disk refuses every
//! event a retrying client sends): the first is logged at once, the rest are counted
//! and reported with the next line.

use std::time::{Duration, Instant};

/// Lets one report through per `interval` and counts the ones held back.
#[derive(Debug)]
pub(crate) struct RepeatLimiter {
    interval: Duration,
    last: Option<Instant>,
    held: u64,
}

impl RepeatLimiter {
    /// A limiter letting one report through per `interval`.
    pub(crate) fn new(interval: Duration) -> RepeatLimiter {
        RepeatLimiter {
            interval,
            last: None,
            held: 0,
        }
    }

    /// `Some(n)` when this report should be logged, `n` being how many were held
    /// back since the last one logged; `None` when it should be counted only.
    pub(crate) fn allow(&mut self) -> Option<u64> {
        self.allow_at(Instant::now())
    }

    fn allow_at(&mut self, now: Instant) -> Option<u64> {
        match self.last {
            Some(last) if now.duration_since(last) < self.interval => {
                self.held += 1;
                None
            }
            _ => {
                self.last = Some(now);
                Some(std::mem::take(&mut self.held))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_report_per_interval_with_the_count_held_back() {
        let mut limiter = RepeatLimiter::new(Duration::from_secs(5));
        let t0 = Instant::now();
        assert_eq!(limiter.allow_at(t0), Some(0));
        for i in 1..1000 {
            assert_eq!(limiter.allow_at(t0 + Duration::from_millis(i)), None);
        }
        assert_eq!(limiter.allow_at(t0 + Duration::from_secs(5)), Some(999));
        assert_eq!(limiter.allow_at(t0 + Duration::from_secs(6)), None);
        assert_eq!(limiter.allow_at(t0 + Duration::from_secs(11)), Some(1));
    }
}
