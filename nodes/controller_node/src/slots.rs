//! One arena slot's controller. Plain code: no DDS here.

use controller::{Controller, GaitConfig};
use msgs::Time;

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

/// What became of one control step for a slot.
#[derive(Debug, PartialEq)]
pub enum Answer<'a> {
    /// The command to publish: the controller's targets, rad.
    Command(&'a [f64]),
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
}

/// What computes a slot's commands in a window.
#[derive(Debug)]
pub enum Drive {
    /// The decoded controller of the slot's genome.
    Controller(Controller),
    /// The open-loop gait of `slots.open_loop` (the genome is not used).
    Gait(GaitConfig),
}

/// One slot: what drives it (if anything) and the buffer of its last
/// command.
#[derive(Debug)]
pub struct SlotControl {
    n_joints: usize,
    controller: Option<Drive>,
    out: Vec<f64>,
    counters: SlotCounters,
}

impl SlotControl {
    /// An empty slot of a robot with `n_joints` joints, no controller yet.
    pub fn new(n_joints: usize) -> Self {
        Self {
            n_joints,
            controller: None,
            out: vec![0.0; n_joints],
            counters: SlotCounters::default(),
        }
    }

    /// Install the controller of a new window (or none).
    pub fn set_controller(&mut self, controller: Option<Controller>) {
        self.controller = controller.map(Drive::Controller);
    }

    /// Install what drives the slot in a new window (or nothing).
    pub fn set_drive(&mut self, drive: Option<Drive>) {
        self.controller = drive;
    }

    /// Whether the slot has a controller in the current window.
    pub fn has_controller(&self) -> bool {
        self.controller.is_some()
    }

    /// The counts so far.
    pub fn counters(&self) -> SlotCounters {
        self.counters
    }

    /// NaN inputs the current controller replaced by 0.
    pub fn nan_inputs(&self) -> u64 {
        match &self.controller {
            Some(Drive::Controller(c)) => c.nan_inputs(),
            _ => 0,
        }
    }

    /// One control step: the joint positions (actuator order, rad) and
    /// the direction input of the step stamped `stamp`; the controller's
    /// command, with CPG time `stamp.seconds()` (an open-loop slot: the
    /// gait at that time, whatever the state).
    pub fn on_step(&mut self, stamp: Time, position: &[f64], direction: [f64; 2]) -> Answer<'_> {
        let controller = match self.controller.as_mut() {
            None => return Answer::NoController,
            Some(Drive::Gait(gait)) => {
                gait.targets(stamp.seconds(), &mut self.out);
                self.counters.commands += 1;
                return Answer::Command(&self.out);
            }
            Some(Drive::Controller(c)) => c,
        };
        if position.len() != self.n_joints {
            self.counters.malformed_states += 1;
            return Answer::Malformed {
                expected: self.n_joints,
                found: position.len(),
            };
        }
        if position.iter().any(|p| !p.is_finite()) {
            self.counters.non_finite_states += 1;
        }
        match controller.step(position, stamp.seconds(), direction, &mut self.out) {
            Ok(()) => {
                self.counters.commands += 1;
                Answer::Command(&self.out)
            }
            // The length check above rules this out.
            Err(_) => {
                self.counters.malformed_states += 1;
                Answer::Malformed {
                    expected: self.n_joints,
                    found: position.len(),
                }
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
        match slot.on_step(stamp, &POSITION, dir) {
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
    fn steps_in_a_row_follow_the_controller_state() {
        let c = controller(4);
        let mut reference = c.clone();
        let mut slot = SlotControl::new(8);
        slot.set_controller(Some(c));
        let mut want = vec![0.0; 8];
        for step in 0..5u64 {
            let stamp = Time::from_nanos(step * 20_000_000);
            let dir = [step as f64 * 0.1, 1.0];
            reference
                .step(&POSITION, stamp.seconds(), dir, &mut want)
                .expect("8 joints");
            assert_eq!(slot.on_step(stamp, &POSITION, dir), Answer::Command(&want));
        }
        assert_eq!(slot.counters().commands, 5);
    }

    #[test]
    fn malformed_states_are_dropped_and_the_next_is_answered() {
        let c = controller(7);
        let mut slot = SlotControl::new(8);
        slot.set_controller(Some(c.clone()));
        let t = Time::from_nanos(6_000_000);
        assert_eq!(
            slot.on_step(t, &[0.0; 3], [0.0, 1.0]),
            Answer::Malformed {
                expected: 8,
                found: 3
            }
        );
        assert_eq!(
            slot.on_step(t, &[], [0.0, 1.0]),
            Answer::Malformed {
                expected: 8,
                found: 0
            }
        );
        assert_eq!(slot.counters().malformed_states, 2);
        let want = expected(&c, &POSITION, t, [0.0, 1.0]);
        assert_eq!(
            slot.on_step(t, &POSITION, [0.0, 1.0]),
            Answer::Command(&want)
        );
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
        match slot.on_step(t, &position, [0.2, 0.2]) {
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
    fn an_open_loop_slot_answers_the_gait_of_the_stamp() {
        let gait = GaitConfig::default();
        let mut slot = SlotControl::new(8);
        slot.set_drive(Some(Drive::Gait(gait.clone())));
        let t = Time::from_nanos(346_000_000);
        let mut want = vec![0.0; 8];
        gait.targets(runner_time(346_000_000), &mut want);
        assert_eq!(
            slot.on_step(t, &POSITION, [1.0, 0.0]),
            Answer::Command(&want)
        );
        // Malformed states do not matter to an open loop.
        assert_eq!(slot.on_step(t, &[], [1.0, 0.0]), Answer::Command(&want));
    }

    /// The time the in-process runner gives step nanoseconds `ns`.
    fn runner_time(ns: u64) -> f64 {
        ns as f64 / 1e9
    }

    #[test]
    fn slots_without_controller_ignore_steps() {
        let mut slot = SlotControl::new(8);
        let t = Time::from_nanos(0);
        assert!(!slot.has_controller());
        assert_eq!(slot.on_step(t, &POSITION, [0.0, 0.0]), Answer::NoController);
        slot.set_controller(Some(controller(9)));
        assert!(slot.has_controller());
        slot.set_controller(None);
        assert_eq!(slot.on_step(t, &POSITION, [0.0, 0.0]), Answer::NoController);
        assert_eq!(slot.counters(), SlotCounters::default());
    }
}
