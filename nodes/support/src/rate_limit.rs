//! Rate-limited logging of repeated problems (malformed messages, late
//! commands): the nodes drop and count every bad message but log at most
//! one line per period, saying how many were held back.

use std::time::{Duration, Instant};

/// Lets one log line through per period, counting what it held back.
#[derive(Debug, Clone, Copy)]
pub struct RateLimit {
    period: Duration,
    last: Option<Instant>,
    suppressed: u64,
}

impl RateLimit {
    /// At most one line per `period`.
    pub fn new(period: Duration) -> Self {
        Self {
            period,
            last: None,
            suppressed: 0,
        }
    }

    /// `Some(lines held back since the last one)` when a line may go out
    /// at `now`, else `None` (and the line is counted as held back).
    pub fn allow(&mut self, now: Instant) -> Option<u64> {
        match self.last {
            Some(last) if now.saturating_duration_since(last) < self.period => {
                self.suppressed += 1;
                None
            }
            _ => {
                self.last = Some(now);
                Some(std::mem::take(&mut self.suppressed))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_per_period_with_the_held_back_count() {
        let t0 = Instant::now();
        let mut r = RateLimit::new(Duration::from_secs(1));
        assert_eq!(r.allow(t0), Some(0));
        assert_eq!(r.allow(t0 + Duration::from_millis(10)), None);
        assert_eq!(r.allow(t0 + Duration::from_millis(900)), None);
        assert_eq!(r.allow(t0 + Duration::from_millis(1000)), Some(2));
        assert_eq!(r.allow(t0 + Duration::from_millis(1001)), None);
    }
}
