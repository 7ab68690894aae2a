//! The transport-free bookkeeping of one lockstep control step: checking a
//! joint command, deciding when a missing command is late (counted) and
//! when its slot gives up and holds its last targets, and the window's
//! timeout and drop counters. `ros/` feeds it what DDS delivers.

use std::time::{Duration, Instant};

use arena::N_JOINTS;

/// What to do with a slot whose command is late.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TimeoutPolicy {
    /// Keep waiting up to the long wait limit, then hold.
    Wait,
    /// Hold the slot's last targets as soon as the command timeout passes.
    Hold,
}

impl TimeoutPolicy {
    /// The name used on the command line and as the ROS parameter.
    pub fn name(self) -> &'static str {
        match self {
            TimeoutPolicy::Wait => "wait",
            TimeoutPolicy::Hold => "hold",
        }
    }
}

/// How long a control step waits for each slot's command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WaitRules {
    /// After this a missing command is late and counted as a timeout.
    pub timeout: Duration,
    /// What a late command leads to.
    pub policy: TimeoutPolicy,
    /// `wait` policy: give up (hold) after this long.
    pub wait_limit: Duration,
}

/// Where a slot without a command stands after some waiting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Within the timeout: keep waiting.
    Wait,
    /// Late (counted once), still waiting (`wait` policy).
    Late,
    /// Give up: the slot keeps its last targets for this step.
    Hold,
}

impl WaitRules {
    /// The verdict for a slot that has waited `elapsed` without a command.
    pub fn verdict(&self, elapsed: Duration) -> Verdict {
        if elapsed < self.timeout {
            Verdict::Wait
        } else if self.policy == TimeoutPolicy::Hold || elapsed >= self.wait_limit {
            Verdict::Hold
        } else {
            Verdict::Late
        }
    }
}

/// Why a joint command was dropped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// Not one target per joint.
    #[error("command has {0} values, expected {N_JOINTS}")]
    Length(usize),
    /// NaN or infinite target.
    #[error("command value {index} is {value}, not finite")]
    NotFinite {
        /// Position in the command.
        index: usize,
        /// The value.
        value: f64,
    },
}

/// The joint targets of a well-formed command: exactly the f64s received
/// (no rounding or clamping here: the arena clamps to the control range,
/// as in the in-process run, so both runs see the same numbers).
pub fn check_command(data: &[f64]) -> Result<[f64; N_JOINTS], CommandError> {
    let targets: [f64; N_JOINTS] = data
        .try_into()
        .map_err(|_| CommandError::Length(data.len()))?;
    if let Some((index, &value)) = targets.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(CommandError::NotFinite { index, value });
    }
    Ok(targets)
}

/// What a sample on a slot's own `joint_commands` is to the control step
/// stamped `stamp`.
#[derive(Debug, Clone, PartialEq)]
pub enum SlotCommand {
    /// A copy of an answer the slot gave on `/lockstep/commands` (its
    /// controller publishes it for observers): not an answer.
    Copy,
    /// Stamped for another step (an earlier one that timed out).
    Stale,
    /// This step's targets.
    Answer([f64; N_JOINTS]),
    /// Dropped: not one finite target per joint.
    Malformed(CommandError),
}

/// Classifies a command sample of a slot's own topic: `answered` is the
/// stamp it carries (none for an unstamped command), `batched` whether the
/// slot answered on `/lockstep/commands` in this window. A malformed
/// sample is malformed whichever way the slot answers.
pub fn classify_slot_command<T: PartialEq>(
    data: &[f64],
    answered: Option<T>,
    stamp: &T,
    batched: bool,
) -> SlotCommand {
    match check_command(data) {
        Ok(_) if batched => SlotCommand::Copy,
        Ok(_) if answered.is_some_and(|s| &s != stamp) => SlotCommand::Stale,
        Ok(t) => SlotCommand::Answer(t),
        Err(e) => SlotCommand::Malformed(e),
    }
}

/// Why a `/lockstep/commands` sample was dropped whole.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{slots} slots but {values} values, expected {N_JOINTS} per slot")]
pub struct BatchError {
    /// Slots named.
    pub slots: usize,
    /// Values carried.
    pub values: usize,
}

/// The slot commands of one `LockstepCommands` (`slots`, then `data` slot
/// after slot): each slot with its checked targets, or the whole sample
/// refused when the lengths disagree.
pub fn split_commands<'a>(
    slots: &'a [u32],
    data: &'a [f64],
) -> Result<impl Iterator<Item = (usize, Result<[f64; N_JOINTS], CommandError>)> + 'a, BatchError> {
    if Some(data.len()) != slots.len().checked_mul(N_JOINTS) {
        return Err(BatchError {
            slots: slots.len(),
            values: data.len(),
        });
    }
    Ok(slots
        .iter()
        .zip(data.chunks_exact(N_JOINTS))
        .map(|(&k, c)| (k as usize, check_command(c))))
}

/// Counts of one window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    /// Slot-steps whose command came after the command timeout (or never).
    pub timeouts: u64,
    /// Slot-steps that held the last targets because no command came.
    pub holds: u64,
    /// Malformed commands, commands for slots outside the roster and
    /// commands from a participant that may not command their slot.
    pub dropped: u64,
    /// Of those, the commands from a participant that may not command
    /// their slot.
    pub foreign: u64,
    /// Commands found queued before a step's states went out: answers that
    /// came too late for an earlier step (already counted as timeouts).
    pub stale: u64,
}

/// One control step's wait: which slots still owe a command, which are
/// already counted late.
#[derive(Debug, Clone)]
pub struct StepWait {
    /// The slot still owes a command for this step.
    pending: Vec<bool>,
    /// The slot was counted as late in this step.
    late: Vec<bool>,
    remaining: usize,
    started: Instant,
}

impl StepWait {
    /// A step waiting for every slot where `expect` is true.
    pub fn new(expect: impl IntoIterator<Item = bool>, started: Instant) -> Self {
        let pending: Vec<bool> = expect.into_iter().collect();
        let remaining = pending.iter().filter(|p| **p).count();
        let late = vec![false; pending.len()];
        Self {
            pending,
            late,
            remaining,
            started,
        }
    }

    /// Whether every slot has answered or given up.
    pub fn done(&self) -> bool {
        self.remaining == 0
    }

    /// Whether slot `k` still owes a command.
    pub fn is_pending(&self, k: usize) -> bool {
        self.pending.get(k).copied().unwrap_or(false)
    }

    /// Slot `k` answered (a well-formed command); false when it had
    /// already answered or given up (the caller then keeps the targets it
    /// has, and a later command simply waits for the next step).
    pub fn answer(&mut self, k: usize) -> bool {
        match self.pending.get_mut(k) {
            Some(p) if *p => {
                *p = false;
                self.remaining -= 1;
                true
            }
            _ => false,
        }
    }

    /// Apply `rules` at time `now` to every slot still pending: newly late
    /// slots are counted as timeouts, slots that give up as holds (and
    /// their timeout is counted if it was not yet). Returns the slots that
    /// gave up in this call.
    pub fn tick(&mut self, now: Instant, rules: &WaitRules, counters: &mut Counters) -> Vec<usize> {
        let verdict = rules.verdict(now.saturating_duration_since(self.started));
        if verdict == Verdict::Wait {
            return Vec::new();
        }
        let mut held = Vec::new();
        for k in 0..self.pending.len() {
            if !self.pending[k] {
                continue;
            }
            if !self.late[k] {
                self.late[k] = true;
                counters.timeouts += 1;
            }
            if verdict == Verdict::Hold {
                self.pending[k] = false;
                self.remaining -= 1;
                counters.holds += 1;
                held.push(k);
            }
        }
        held
    }
}

pub use node_support::RateLimit;

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    fn rules(policy: TimeoutPolicy) -> WaitRules {
        WaitRules {
            timeout: 10 * MS,
            policy,
            wait_limit: 100 * MS,
        }
    }

    #[test]
    fn a_slot_command_is_a_copy_stale_an_answer_or_malformed() {
        let good = [0.5; N_JOINTS];
        // Batched slots: a well-formed sample on the own topic is the copy.
        assert_eq!(
            classify_slot_command(&good, Some(3), &4, true),
            SlotCommand::Copy
        );
        assert_eq!(
            classify_slot_command(&good, None::<u32>, &4, true),
            SlotCommand::Copy
        );
        // Own topic: another step's stamp is stale, this step's or none an
        // answer.
        assert_eq!(
            classify_slot_command(&good, Some(3), &4, false),
            SlotCommand::Stale
        );
        assert_eq!(
            classify_slot_command(&good, Some(4), &4, false),
            SlotCommand::Answer(good)
        );
        assert_eq!(
            classify_slot_command(&good, None::<u32>, &4, false),
            SlotCommand::Answer(good)
        );
        // Malformed either way, stamp or not.
        for batched in [false, true] {
            assert_eq!(
                classify_slot_command(&good[..5], Some(4), &4, batched),
                SlotCommand::Malformed(CommandError::Length(5))
            );
            let mut nan = good;
            nan[0] = f64::NAN;
            assert!(matches!(
                classify_slot_command(&nan, Some(3), &4, batched),
                SlotCommand::Malformed(CommandError::NotFinite { index: 0, .. })
            ));
        }
    }

    #[test]
    fn command_must_have_eight_finite_values() {
        let good = [0.1, -0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 1e300];
        assert_eq!(check_command(&good), Ok(good));
        assert_eq!(check_command(&good[..7]), Err(CommandError::Length(7)));
        assert_eq!(check_command(&[]), Err(CommandError::Length(0)));
        assert_eq!(check_command(&[0.0; 9]), Err(CommandError::Length(9)));
        let mut nan = good;
        nan[3] = f64::NAN;
        assert!(matches!(
            check_command(&nan),
            Err(CommandError::NotFinite { index: 3, .. })
        ));
        let mut inf = good;
        inf[0] = f64::NEG_INFINITY;
        assert!(matches!(
            check_command(&inf),
            Err(CommandError::NotFinite { index: 0, .. })
        ));
    }

    #[test]
    fn command_values_pass_bit_for_bit() {
        let odd = [
            0.1 + 0.2,
            f64::MIN_POSITIVE,
            -0.0,
            1.0 / 3.0,
            f64::EPSILON,
            -7.5,
            2.0,
            1e-300,
        ];
        let got = check_command(&odd).expect("well formed");
        for (a, b) in got.iter().zip(&odd) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn batched_commands_split_per_slot() {
        let mut data: Vec<f64> = (0..16).map(|i| i as f64 * 0.1).collect();
        let got: Vec<_> = split_commands(&[3, 5], &data)
            .expect("lengths agree")
            .collect();
        assert_eq!(got.len(), 2);
        assert_eq!(got[0].0, 3);
        assert_eq!(got[0].1.as_ref().expect("finite")[..], data[..8]);
        assert_eq!(got[1].0, 5);
        assert_eq!(got[1].1.as_ref().expect("finite")[..], data[8..]);
        // A NaN spoils only its own slot.
        data[9] = f64::NAN;
        let got: Vec<_> = split_commands(&[3, 5], &data)
            .expect("lengths agree")
            .collect();
        assert!(got[0].1.is_ok());
        assert!(matches!(
            got[1].1,
            Err(CommandError::NotFinite { index: 1, .. })
        ));
        // Lengths that disagree refuse the whole sample.
        assert_eq!(
            split_commands(&[3, 5], &data[..15]).err(),
            Some(BatchError {
                slots: 2,
                values: 15
            })
        );
        assert!(split_commands(&[1], &[]).is_err());
        assert_eq!(split_commands(&[], &[]).expect("empty").count(), 0);
    }

    #[test]
    fn verdicts_of_both_policies() {
        let wait = rules(TimeoutPolicy::Wait);
        assert_eq!(wait.verdict(5 * MS), Verdict::Wait);
        assert_eq!(wait.verdict(10 * MS), Verdict::Late);
        assert_eq!(wait.verdict(99 * MS), Verdict::Late);
        assert_eq!(wait.verdict(100 * MS), Verdict::Hold);
        let hold = rules(TimeoutPolicy::Hold);
        assert_eq!(hold.verdict(5 * MS), Verdict::Wait);
        assert_eq!(hold.verdict(10 * MS), Verdict::Hold);
    }

    #[test]
    fn wait_policy_counts_a_late_slot_once_then_holds() {
        let t0 = Instant::now();
        let r = rules(TimeoutPolicy::Wait);
        let mut c = Counters::default();
        let mut w = StepWait::new([true, true, false], t0);
        assert!(!w.done());
        assert!(!w.is_pending(2), "slot 2 is not waited for");
        assert!(w.answer(0));
        assert!(!w.answer(0), "a second answer is not a new one");
        assert!(w.tick(t0 + 5 * MS, &r, &mut c).is_empty());
        assert_eq!(c, Counters::default());
        // Late: counted once however often we look.
        assert!(w.tick(t0 + 20 * MS, &r, &mut c).is_empty());
        assert!(w.tick(t0 + 50 * MS, &r, &mut c).is_empty());
        assert_eq!(c.timeouts, 1);
        assert_eq!(c.holds, 0);
        // A late answer still lands (wait policy).
        assert!(w.answer(1));
        assert!(w.done());
        assert_eq!(c.timeouts, 1);
    }

    #[test]
    fn wait_policy_gives_up_at_the_limit() {
        let t0 = Instant::now();
        let r = rules(TimeoutPolicy::Wait);
        let mut c = Counters::default();
        let mut w = StepWait::new([true, true], t0);
        w.tick(t0 + 20 * MS, &r, &mut c);
        assert_eq!(w.tick(t0 + 100 * MS, &r, &mut c), vec![0, 1]);
        assert!(w.done());
        assert_eq!(
            c,
            Counters {
                timeouts: 2,
                holds: 2,
                dropped: 0,
                foreign: 0,
                stale: 0
            }
        );
        assert!(!w.answer(0), "too late for this step");
    }

    #[test]
    fn hold_policy_holds_at_the_timeout_and_counts() {
        let t0 = Instant::now();
        let r = rules(TimeoutPolicy::Hold);
        let mut c = Counters::default();
        let mut w = StepWait::new([true, true, true], t0);
        assert!(w.answer(1));
        assert_eq!(w.tick(t0 + 10 * MS, &r, &mut c), vec![0, 2]);
        assert!(w.done());
        assert_eq!(c.timeouts, 2);
        assert_eq!(c.holds, 2);
    }

    #[test]
    fn nothing_expected_is_done_at_once() {
        let w = StepWait::new([false, false], Instant::now());
        assert!(w.done());
        assert!(StepWait::new([], Instant::now()).done());
    }

    #[test]
    fn rate_limit_lets_one_line_per_period() {
        let t0 = Instant::now();
        let mut r = RateLimit::new(Duration::from_secs(1));
        assert_eq!(r.allow(t0), Some(0));
        assert_eq!(r.allow(t0 + 10 * MS), None);
        assert_eq!(r.allow(t0 + 500 * MS), None);
        assert_eq!(r.allow(t0 + 1000 * MS), Some(2));
        assert_eq!(r.allow(t0 + 1001 * MS), None);
    }
}
