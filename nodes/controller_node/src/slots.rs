//! One arena slot's controller and the matching of a joint state with the
//! direction of the same stamp. Plain code: no DDS here.

use controller::Controller;
use msgs::Time;

/// Directions remembered per slot: physics sends direction then state for
/// every control step, so the matching direction is almost always the
/// newest; a few more cover a state that arrives behind a newer direction.
pub const DIRECTIONS_KEPT: usize = 4;

/// Which slots of a roster process `process` of `processes` hosts: those
/// with `k % processes == process`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ownership {
    /// This process's index P, `< processes`.
    pub process: u32,
    /// Number of controller processes M, `>= 1`.
    pub processes: u32,
}

impl Ownership {
    /// Whether slot `k` is ours.
    pub fn owns(&self, k: usize) -> bool {
        k as u64 % u64::from(self.processes) == u64::from(self.process)
    }

    /// Our slots among the `n` slots of a roster, ascending.
    pub fn slots(&self, n: usize) -> Vec<usize> {
        (0..n).filter(|&k| self.owns(k)).collect()
    }
}

/// What became of one message for a slot.
#[derive(Debug, PartialEq)]
pub enum Answer<'a> {
    /// The command to publish: the controller's targets, rad.
    Command(&'a [f64]),
    /// Kept until its partner (state or direction of the same stamp)
    /// arrives.
    Waiting,
    /// A state whose position array has the wrong length: dropped.
    Malformed {
        /// Values expected (the substrate's joint count).
        expected: usize,
        /// Values found.
        found: usize,
    },
    /// The slot has no controller (not in the roster, or its genome was
    /// invalid): ignored.
    NoController,
}

/// Per-slot message counts, for logs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SlotCounters {
    /// Commands computed.
    pub commands: u64,
    /// States with a wrong number of positions, dropped.
    pub malformed_states: u64,
    /// States holding a non-finite position (answered: the controller maps
    /// such inputs to 0, as the in-process runner does).
    pub non_finite_states: u64,
    /// Waiting states replaced by a newer one before their direction came.
    pub superseded_states: u64,
    /// States or directions that arrived while the slot had no controller.
    pub without_controller: u64,
}

/// One slot: its controller (if any), the latest directions by stamp, and
/// a state waiting for its direction.
#[derive(Debug)]
pub struct SlotControl {
    n_joints: usize,
    controller: Option<Controller>,
    /// Ring of (stamp, direction), `next` the slot to overwrite.
    directions: [Option<(Time, [f64; 2])>; DIRECTIONS_KEPT],
    next: usize,
    pending: Option<Time>,
    pending_position: Vec<f64>,
    out: Vec<f64>,
    counters: SlotCounters,
}

impl SlotControl {
    /// An empty slot of a robot with `n_joints` joints, no controller yet.
    pub fn new(n_joints: usize) -> Self {
        Self {
            n_joints,
            controller: None,
            directions: [None; DIRECTIONS_KEPT],
            next: 0,
            pending: None,
            pending_position: Vec::with_capacity(n_joints),
            out: vec![0.0; n_joints],
            counters: SlotCounters::default(),
        }
    }

    /// Install the controller of a new window (or none), forgetting the
    /// previous window's directions and waiting state: stamps restart.
    pub fn set_controller(&mut self, controller: Option<Controller>) {
        self.controller = controller;
        self.directions = [None; DIRECTIONS_KEPT];
        self.next = 0;
        self.pending = None;
    }

    /// The counts so far.
    pub fn counters(&self) -> SlotCounters {
        self.counters
    }

    /// NaN inputs the current controller replaced by 0.
    pub fn nan_inputs(&self) -> u64 {
        self.controller.as_ref().map_or(0, Controller::nan_inputs)
    }

    /// A direction for `stamp`: remembered; answers a waiting state of the
    /// same stamp.
    pub fn on_direction(&mut self, stamp: Time, direction: [f64; 2]) -> Answer<'_> {
        if self.controller.is_none() {
            self.counters.without_controller += 1;
            return Answer::NoController;
        }
        if let Some(slot) = self
            .directions
            .iter_mut()
            .find(|d| d.is_some_and(|(s, _)| s == stamp))
        {
            *slot = Some((stamp, direction));
        } else {
            self.directions[self.next] = Some((stamp, direction));
            self.next = (self.next + 1) % DIRECTIONS_KEPT;
        }
        if self.pending == Some(stamp) {
            self.pending = None;
            let position = std::mem::take(&mut self.pending_position);
            let answer_ok = self.compute(&position, stamp, direction);
            self.pending_position = position;
            if answer_ok {
                return Answer::Command(&self.out);
            }
        }
        Answer::Waiting
    }

    /// A joint state (positions in actuator order, rad) for `stamp`:
    /// answered at once when the direction of the same stamp is known,
    /// else kept until it comes.
    pub fn on_state(&mut self, stamp: Time, position: &[f64]) -> Answer<'_> {
        if self.controller.is_none() {
            self.counters.without_controller += 1;
            return Answer::NoController;
        }
        if position.len() != self.n_joints {
            self.counters.malformed_states += 1;
            return Answer::Malformed {
                expected: self.n_joints,
                found: position.len(),
            };
        }
        let direction = self
            .directions
            .iter()
            .flatten()
            .find(|(s, _)| *s == stamp)
            .map(|(_, d)| *d);
        match direction {
            Some(direction) if self.compute(position, stamp, direction) => {
                Answer::Command(&self.out)
            }
            Some(_) => Answer::Waiting,
            None => {
                if self.pending.is_some() {
                    self.counters.superseded_states += 1;
                }
                self.pending = Some(stamp);
                self.pending_position.clear();
                self.pending_position.extend_from_slice(position);
                Answer::Waiting
            }
        }
    }

    /// Run the controller into `out`; false only if the controller refused
    /// the sizes, which the length check above rules out.
    fn compute(&mut self, position: &[f64], stamp: Time, direction: [f64; 2]) -> bool {
        let Some(controller) = self.controller.as_mut() else {
            return false;
        };
        if position.iter().any(|p| !p.is_finite()) {
            self.counters.non_finite_states += 1;
        }
        match controller.step(position, stamp.seconds(), direction, &mut self.out) {
            Ok(()) => {
                self.counters.commands += 1;
                true
            }
            Err(_) => {
                self.counters.malformed_states += 1;
                false
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn controller(seed: u64) -> Controller {
        let substrate = controller::SubstrateConfig::default()
            .validate()
            .expect("default substrate");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut tracker = neat::InnovationTracker::new();
        let genome =
            neat::Genome::random(&neat::VariationConfig::default(), &mut tracker, &mut rng);
        substrate.decode(&genome)
    }

    fn expected(c: &Controller, position: &[f64], stamp: Time, dir: [f64; 2]) -> Vec<f64> {
        let mut c = c.clone();
        let mut out = vec![0.0; 8];
        c.step(position, stamp.seconds(), dir, &mut out)
            .expect("8 joints");
        out
    }

    const POSITION: [f64; 8] = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.8];

    #[test]
    fn ownership_is_k_mod_m() {
        let o = Ownership {
            process: 1,
            processes: 3,
        };
        assert_eq!(o.slots(8), vec![1, 4, 7]);
        assert!(o.owns(10) && !o.owns(9));
        let all = Ownership {
            process: 0,
            processes: 1,
        };
        assert_eq!(all.slots(3), vec![0, 1, 2]);
        assert!(
            Ownership {
                process: 2,
                processes: 3
            }
            .slots(2)
            .is_empty()
        );
    }

    #[test]
    fn command_equals_controller_step_bit_for_bit() {
        let c = controller(3);
        let stamp = Time::from_nanos(1_234_000_000);
        let dir = [0.6, -0.8];
        let want = expected(&c, &POSITION, stamp, dir);
        let mut slot = SlotControl::new(8);
        slot.set_controller(Some(c));
        assert_eq!(slot.on_direction(stamp, dir), Answer::Waiting);
        match slot.on_state(stamp, &POSITION) {
            Answer::Command(out) => {
                let bits: Vec<u64> = out.iter().map(|v| v.to_bits()).collect();
                let want_bits: Vec<u64> = want.iter().map(|v| v.to_bits()).collect();
                assert_eq!(bits, want_bits);
            }
            other => panic!("expected a command, got {other:?}"),
        }
        assert_eq!(slot.counters().commands, 1);
    }

    #[test]
    fn state_waits_for_the_direction_of_its_stamp() {
        let c = controller(4);
        let stamp = Time::from_nanos(20_000_000);
        let old = Time::from_nanos(18_000_000);
        let dir = [1.0, 0.0];
        let want = expected(&c, &POSITION, stamp, dir);
        let mut slot = SlotControl::new(8);
        slot.set_controller(Some(c));
        // An older direction does not answer the state.
        assert_eq!(slot.on_direction(old, [0.0, 1.0]), Answer::Waiting);
        assert_eq!(slot.on_state(stamp, &POSITION), Answer::Waiting);
        assert_eq!(slot.on_direction(stamp, dir), Answer::Command(&want));
        // Answered once only.
        assert_eq!(slot.on_direction(stamp, dir), Answer::Waiting);
        assert_eq!(slot.counters().commands, 1);
    }

    #[test]
    fn a_state_behind_newer_directions_still_finds_its_own() {
        let c = controller(5);
        let mut slot = SlotControl::new(8);
        slot.set_controller(Some(c.clone()));
        let t1 = Time::from_nanos(2_000_000);
        let t2 = Time::from_nanos(4_000_000);
        slot.on_direction(t1, [0.1, 0.2]);
        slot.on_direction(t2, [0.3, 0.4]);
        let want = expected(&c, &POSITION, t1, [0.1, 0.2]);
        assert_eq!(slot.on_state(t1, &POSITION), Answer::Command(&want));
    }

    #[test]
    fn a_waiting_state_is_superseded_by_a_newer_one() {
        let c = controller(6);
        let mut slot = SlotControl::new(8);
        slot.set_controller(Some(c.clone()));
        let t1 = Time::from_nanos(2_000_000);
        let t2 = Time::from_nanos(4_000_000);
        assert_eq!(slot.on_state(t1, &POSITION), Answer::Waiting);
        assert_eq!(slot.on_state(t2, &[0.0; 8]), Answer::Waiting);
        assert_eq!(slot.counters().superseded_states, 1);
        assert_eq!(slot.on_direction(t1, [0.0, 0.0]), Answer::Waiting);
        let want = expected(&c, &[0.0; 8], t2, [0.5, 0.5]);
        assert_eq!(slot.on_direction(t2, [0.5, 0.5]), Answer::Command(&want));
    }

    #[test]
    fn malformed_states_are_dropped_and_the_next_is_answered() {
        let c = controller(7);
        let mut slot = SlotControl::new(8);
        slot.set_controller(Some(c.clone()));
        let t = Time::from_nanos(6_000_000);
        slot.on_direction(t, [0.0, 1.0]);
        assert_eq!(
            slot.on_state(t, &[0.0; 3]),
            Answer::Malformed {
                expected: 8,
                found: 3
            }
        );
        assert_eq!(
            slot.on_state(t, &[]),
            Answer::Malformed {
                expected: 8,
                found: 0
            }
        );
        assert_eq!(slot.counters().malformed_states, 2);
        let want = expected(&c, &POSITION, t, [0.0, 1.0]);
        assert_eq!(slot.on_state(t, &POSITION), Answer::Command(&want));
    }

    #[test]
    fn non_finite_positions_are_answered_like_the_in_process_runner() {
        let c = controller(8);
        let mut slot = SlotControl::new(8);
        slot.set_controller(Some(c.clone()));
        let t = Time::from_nanos(8_000_000);
        let mut position = POSITION;
        position[2] = f64::NAN;
        position[5] = f64::INFINITY;
        let want = expected(&c, &position, t, [0.2, 0.2]);
        slot.on_direction(t, [0.2, 0.2]);
        match slot.on_state(t, &position) {
            Answer::Command(out) => {
                assert_eq!(out, want.as_slice());
                assert!(out.iter().all(|v| v.is_finite()));
            }
            other => panic!("expected a command, got {other:?}"),
        }
        assert_eq!(slot.counters().non_finite_states, 1);
        assert_eq!(slot.nan_inputs(), 2);
    }

    #[test]
    fn slots_without_controller_ignore_messages() {
        let mut slot = SlotControl::new(8);
        let t = Time::from_nanos(0);
        assert_eq!(slot.on_direction(t, [0.0, 0.0]), Answer::NoController);
        assert_eq!(slot.on_state(t, &POSITION), Answer::NoController);
        assert_eq!(slot.counters().without_controller, 2);
        slot.set_controller(Some(controller(9)));
        slot.on_direction(t, [0.0, 0.0]);
        slot.set_controller(None);
        assert_eq!(slot.on_state(t, &POSITION), Answer::NoController);
    }

    #[test]
    fn a_new_controller_forgets_the_old_window() {
        let mut slot = SlotControl::new(8);
        slot.set_controller(Some(controller(10)));
        let t = Time::from_nanos(2_000_000);
        slot.on_direction(t, [0.0, 0.0]);
        slot.set_controller(Some(controller(11)));
        assert_eq!(slot.on_state(t, &POSITION), Answer::Waiting);
    }
}
