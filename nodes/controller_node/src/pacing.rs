//! Timing decisions of the node, as plain code over `Instant`s: when a
//! window's ControllersReady may go out, and how often a repeated problem
//! is logged.

use std::time::{Duration, Instant};

/// Longest wait for a slot's endpoints to match the physics node's before
/// ControllersReady is sent anyway.
pub const READY_TIMEOUT: Duration = Duration::from_secs(5);
/// After this long, slots whose topics have no remote endpoint at all are
/// taken as "physics not up" and no longer waited for.
pub const PHYSICS_GRACE: Duration = Duration::from_secs(1);

/// After endpoints are made, how long ControllersReady waits even once
/// the physics endpoints are seen: seeing them is immediate (they were
/// discovered before ours existed), but physics must in turn discover our
/// new endpoints, which took about 0.2 ms on loopback (measured by
/// tests/lockstep.rs); 100 times that covers a loaded machine. Reused
/// endpoints do not wait.
pub const NEW_ENDPOINT_SETTLE: Duration = Duration::from_millis(20);

/// How a slot's endpoints stand with respect to the physics node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MatchStatus {
    /// The physics side of every endpoint is there: the publisher of
    /// `/lockstep/states` and the subscription to `/lockstep/commands`.
    Matched,
    /// Not all there; `physics_seen`: some of them are (so the physics
    /// node is up and discovery is under way).
    Unmatched {
        /// Whether the physics side of the slot is known to exist.
        physics_seen: bool,
    },
}

/// The decision of [`ReadyGate::poll`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GateDecision {
    /// Keep waiting.
    Wait,
    /// Every slot matched.
    Ready,
    /// The unmatched slots have no physics peer after the grace period.
    ReadyWithoutPhysics(Vec<usize>),
    /// [`READY_TIMEOUT`] passed with these slots unmatched.
    TimedOut(Vec<usize>),
}

/// A window whose ControllersReady waits for its slots' endpoints to match.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadyGate {
    /// The window.
    pub window_seq: u64,
    /// The slots whose endpoints are checked.
    pub slots: Vec<usize>,
    /// The slots ControllersReady names.
    pub ready: Vec<u32>,
    since: Instant,
    settle: Duration,
}

impl ReadyGate {
    /// A gate opened at `now` that, even with every slot matched, stays
    /// shut for `settle`.
    pub fn new(
        window_seq: u64,
        slots: Vec<usize>,
        ready: Vec<u32>,
        now: Instant,
        settle: Duration,
    ) -> Self {
        Self {
            window_seq,
            slots,
            ready,
            since: now,
            settle,
        }
    }

    /// How long the gate has been open at `now`.
    pub fn age(&self, now: Instant) -> Duration {
        now.saturating_duration_since(self.since)
    }

    /// Whether ControllersReady may go out at `now`, given each slot's
    /// match status.
    pub fn poll(&self, now: Instant, status: impl Fn(usize) -> MatchStatus) -> GateDecision {
        let mut unmatched = Vec::new();
        let mut seen = false;
        for &k in &self.slots {
            if let MatchStatus::Unmatched { physics_seen } = status(k) {
                unmatched.push(k);
                seen |= physics_seen;
            }
        }
        let waited = now.saturating_duration_since(self.since);
        if unmatched.is_empty() {
            if waited >= self.settle {
                GateDecision::Ready
            } else {
                GateDecision::Wait
            }
        } else if waited >= READY_TIMEOUT {
            GateDecision::TimedOut(unmatched)
        } else if waited >= PHYSICS_GRACE && !seen {
            GateDecision::ReadyWithoutPhysics(unmatched)
        } else {
            GateDecision::Wait
        }
    }
}

pub use node_support::RateLimit;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ready_when_every_slot_matched() {
        let t0 = Instant::now();
        let gate = ReadyGate::new(1, vec![0, 2], vec![0, 2], t0, Duration::ZERO);
        assert_eq!(gate.poll(t0, |_| MatchStatus::Matched), GateDecision::Ready);
        let half = |k| {
            if k == 0 {
                MatchStatus::Matched
            } else {
                MatchStatus::Unmatched { physics_seen: true }
            }
        };
        assert_eq!(gate.poll(t0, half), GateDecision::Wait);
        assert_eq!(
            gate.poll(t0 + PHYSICS_GRACE, half),
            GateDecision::Wait,
            "physics is up: keep waiting past the grace"
        );
        assert_eq!(
            gate.poll(t0 + READY_TIMEOUT, half),
            GateDecision::TimedOut(vec![2])
        );
    }

    #[test]
    fn without_physics_ready_after_the_grace() {
        let t0 = Instant::now();
        let gate = ReadyGate::new(1, vec![1], vec![1], t0, Duration::ZERO);
        let none = |_| MatchStatus::Unmatched {
            physics_seen: false,
        };
        assert_eq!(gate.poll(t0, none), GateDecision::Wait);
        assert_eq!(
            gate.poll(t0 + PHYSICS_GRACE, none),
            GateDecision::ReadyWithoutPhysics(vec![1])
        );
    }

    #[test]
    fn no_slots_is_ready_at_once() {
        let t0 = Instant::now();
        let gate = ReadyGate::new(1, vec![], vec![], t0, Duration::ZERO);
        assert_eq!(
            gate.poll(t0, |_| MatchStatus::Unmatched {
                physics_seen: false
            }),
            GateDecision::Ready
        );
    }

    #[test]
    fn new_endpoints_settle_before_ready() {
        let t0 = Instant::now();
        let gate = ReadyGate::new(1, vec![0], vec![0], t0, NEW_ENDPOINT_SETTLE);
        let matched = |_| MatchStatus::Matched;
        assert_eq!(gate.poll(t0, matched), GateDecision::Wait);
        assert_eq!(
            gate.poll(t0 + NEW_ENDPOINT_SETTLE, matched),
            GateDecision::Ready
        );
    }

    #[test]
    fn rate_limit_counts_what_it_suppresses() {
        let t0 = Instant::now();
        let mut r = RateLimit::new(Duration::from_secs(1));
        assert_eq!(r.allow(t0), Some(0));
        assert_eq!(r.allow(t0 + Duration::from_millis(10)), None);
        assert_eq!(r.allow(t0 + Duration::from_millis(20)), None);
        assert_eq!(r.allow(t0 + Duration::from_secs(1)), Some(2));
    }
}
