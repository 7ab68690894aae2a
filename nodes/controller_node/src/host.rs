//! The controllers of one process's slots across windows: which roster to
//! act on, decoding each owned slot's genome, answering each control
//! step's `LockstepStates` for the owned slots. Plain code: the DDS side
//! lives in `ros/`.

use std::collections::BTreeMap;

use controller::Substrate;
use msgs::{LockstepStates, Roster};

use crate::slots::{Answer, Drive, Ownership, SlotControl, SlotCounters};

/// Process-wide message counts, for logs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct HostCounters {
    /// Rosters refused by `Roster::check` or for too many slots.
    pub malformed_rosters: u64,
    /// Rosters whose window was handled already (or older than one
    /// handled), skipped.
    pub stale_rosters: u64,
    /// Owned slots whose genome did not parse: left without controller.
    pub invalid_genomes: u64,
    /// `LockstepStates` whose arrays disagree, or with a joint count other
    /// than the substrate's: dropped.
    pub malformed_states: u64,
}

/// What one `LockstepStates` gave.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepAnswers {
    /// Commands computed (one per owned slot with a controller).
    pub commands: usize,
    /// Of those, slots whose positions held a non-finite value.
    pub non_finite: usize,
}

/// What a roster asks of the transport.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RosterPlan {
    /// The roster's window.
    pub window_seq: u64,
    /// Its generation.
    pub generation: u32,
    /// Every slot of the roster this process owns, ascending.
    pub owned: Vec<usize>,
    /// Owned slots seen for the first time: their endpoints must be made.
    pub new_slots: Vec<usize>,
    /// Owned slots with a controller: the `slots` of ControllersReady.
    pub ready: Vec<u32>,
}

/// The controllers of the slots of this process.
#[derive(Debug)]
pub struct ControllerHost {
    ownership: Ownership,
    substrate: Substrate,
    max_slots: usize,
    /// External slots (never hosted) and open-loop ones (the gait).
    drivers: config::SlotsConfig,
    slots: BTreeMap<usize, SlotControl>,
    last_window: Option<u64>,
    counters: HostCounters,
}

impl ControllerHost {
    /// A host of `ownership`'s slots decoding with `substrate`; rosters of
    /// more than `max_slots` slots are refused (a bound on the nodes made).
    /// The slots of `drivers.external` are never hosted (an outside node
    /// drives them); those of `drivers.open_loop` run its gait.
    pub fn new(
        ownership: Ownership,
        substrate: Substrate,
        max_slots: usize,
        drivers: config::SlotsConfig,
    ) -> Self {
        Self {
            ownership,
            substrate,
            max_slots,
            drivers,
            slots: BTreeMap::new(),
            last_window: None,
            counters: HostCounters::default(),
        }
    }

    /// The process-wide counts.
    pub fn counters(&self) -> HostCounters {
        self.counters
    }

    /// Counts summed over every slot, and the NaN inputs replaced.
    pub fn slot_totals(&self) -> (SlotCounters, u64) {
        let mut sum = SlotCounters::default();
        let mut nan = 0;
        for s in self.slots.values() {
            let c = s.counters();
            sum.commands += c.commands;
            sum.malformed_states += c.malformed_states;
            sum.non_finite_states += c.non_finite_states;
            nan += s.nan_inputs();
        }
        (sum, nan)
    }

    /// Of the rosters received together (a late joiner gets the whole
    /// transient-local history at once), the newest well-formed one of a
    /// window not handled yet; the others are logged and counted.
    pub fn select_roster(&mut self, mut batch: Vec<Roster>) -> Option<Roster> {
        // Windows move forward one at a time: after window w (handled, or
        // the newest of this batch so far) only w + 1 may come; the first
        // one heard of may have any number.
        batch.sort_by_key(|r| r.window_seq);
        let mut best: Option<Roster> = None;
        for roster in batch {
            if let Err(problem) = self.check(&roster) {
                self.counters.malformed_rosters += 1;
                tracing::warn!(window_seq = roster.window_seq, %problem, "malformed roster dropped");
                continue;
            }
            let seq = roster.window_seq;
            let newest = best.as_ref().map(|b| b.window_seq).or(self.last_window);
            if newest.is_some_and(|n| seq <= n) {
                self.counters.stale_rosters += 1;
                tracing::debug!(
                    window_seq = seq,
                    "roster of a handled or older window skipped"
                );
                continue;
            }
            if let Some(n) = newest
                && seq > n.saturating_add(1)
            {
                self.counters.malformed_rosters += 1;
                tracing::warn!(
                    window_seq = seq,
                    expected = n + 1,
                    "roster ahead of the next window dropped"
                );
                continue;
            }
            if let Some(older) = best.replace(roster) {
                self.counters.stale_rosters += 1;
                tracing::debug!(
                    window_seq = older.window_seq,
                    "roster superseded by a newer one"
                );
            }
        }
        best
    }

    /// A new manager took over the run: the windows of the one before
    /// say nothing of the next one's number.
    pub fn forget_windows(&mut self) {
        self.last_window = None;
    }

    fn check(&self, roster: &Roster) -> Result<(), String> {
        roster.check()?;
        if roster.ids.len() > self.max_slots {
            return Err(format!(
                "roster {}: {} slots, more than the {} allowed",
                roster.window_seq,
                roster.ids.len(),
                self.max_slots
            ));
        }
        Ok(())
    }

    /// Act on a roster chosen by [`ControllerHost::select_roster`]: decode
    /// the genome of every owned slot (an invalid one is logged and leaves
    /// its slot without controller), clear the slots no longer in the
    /// roster, and say what the transport must do.
    pub fn apply_roster(&mut self, roster: &Roster) -> RosterPlan {
        self.last_window = Some(roster.window_seq);
        let owned: Vec<usize> = self
            .ownership
            .slots(roster.ids.len())
            .into_iter()
            .filter(|&k| !self.drivers.is_external(k))
            .collect();
        for (k, slot) in self.slots.iter_mut() {
            if !owned.contains(k) {
                slot.set_controller(None);
            }
        }
        let n_joints = self.substrate.n_joints();
        let mut new_slots = Vec::new();
        let mut ready = Vec::new();
        for &k in &owned {
            let controller = match neat::Genome::from_json(&roster.genomes[k]) {
                // Its genome is not used.
                _ if self.drivers.is_open_loop(k) => Some(Drive::Gait(self.drivers.gait.clone())),
                Ok(genome) => Some(Drive::Controller(self.substrate.decode(&genome))),
                Err(error) => {
                    self.counters.invalid_genomes += 1;
                    tracing::error!(
                        window_seq = roster.window_seq,
                        slot = k,
                        id = roster.ids[k],
                        %error,
                        "invalid genome: the slot gets no controller"
                    );
                    None
                }
            };
            if controller.is_some() {
                ready.push(k as u32);
            }
            let slot = self.slots.entry(k).or_insert_with(|| {
                new_slots.push(k);
                SlotControl::new(n_joints)
            });
            slot.set_drive(controller);
        }
        RosterPlan {
            window_seq: roster.window_seq,
            generation: roster.generation,
            owned,
            new_slots,
            ready,
        }
    }

    /// Per-robot lockstep: answer slot `k`'s own state (its `joint_states`
    /// positions and `direction` of one stamp); `None` when the slot is
    /// not hosted here or has no controller this window.
    pub fn on_slot(
        &mut self,
        k: usize,
        stamp: msgs::Time,
        position: &[f64],
        direction: [f64; 2],
    ) -> Option<Answer<'_>> {
        let slot = self.slots.get_mut(&k)?;
        if !slot.has_controller() {
            return None;
        }
        Some(slot.on_step(stamp, position, direction))
    }

    /// Answer one control step: every owned slot of the roster that has
    /// a controller gets its command, handed to `command(k, targets)` in
    /// ascending slot order. A message whose arrays disagree (or whose
    /// joint count is not the substrate's) is dropped whole: `Err` says
    /// why.
    pub fn on_states(
        &mut self,
        states: &LockstepStates,
        mut command: impl FnMut(usize, &[f64]),
    ) -> Result<StepAnswers, String> {
        let n = match states.slots() {
            Ok(n) if states.joints as usize == self.substrate.n_joints() => n,
            Ok(_) => {
                self.counters.malformed_states += 1;
                return Err(format!(
                    "{} joints per slot, expected {}",
                    states.joints,
                    self.substrate.n_joints()
                ));
            }
            Err(e) => {
                self.counters.malformed_states += 1;
                return Err(e);
            }
        };
        let mut answers = StepAnswers::default();
        for (&k, slot) in self.slots.range_mut(..n) {
            if !slot.has_controller() {
                continue;
            }
            let position = states.position_of(k);
            let direction = [states.direction_x[k], states.direction_y[k]];
            if let Answer::Command(targets) = slot.on_step(states.stamp, position, direction) {
                answers.commands += 1;
                if position.iter().any(|p| !p.is_finite()) {
                    answers.non_finite += 1;
                }
                command(k, targets);
            }
        }
        Ok(answers)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use msgs::Time;
    use rand::SeedableRng;

    fn genome(seed: u64) -> neat::Genome {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut tracker = neat::InnovationTracker::new();
        neat::Genome::random(&neat::VariationConfig::default(), &mut tracker, &mut rng)
    }

    fn roster(window_seq: u64, genomes: Vec<String>) -> Roster {
        let n = genomes.len();
        Roster {
            generation: 1,
            window_seq,
            duration_s: 1.0,
            ids: (0..n as u64).collect(),
            genomes,
            x: vec![0.0; n],
            y: vec![0.0; n],
            yaw: vec![0.0; n],
            zone: vec![-1; n],
            zones_x: vec![],
            zones_y: vec![],
        }
    }

    fn host(process: u32, processes: u32) -> ControllerHost {
        let substrate = controller::SubstrateConfig::default()
            .validate()
            .expect("default substrate");
        ControllerHost::new(
            Ownership { process, processes },
            substrate,
            150,
            config::SlotsConfig::default(),
        )
    }

    #[test]
    fn external_slots_are_not_hosted_and_open_loop_ones_run_the_gait() {
        let substrate = controller::SubstrateConfig::default()
            .validate()
            .expect("default substrate");
        let drivers = config::SlotsConfig {
            external: vec![1],
            open_loop: vec![2],
            ..Default::default()
        };
        let mut h = ControllerHost::new(
            Ownership {
                process: 0,
                processes: 1,
            },
            substrate,
            150,
            drivers.clone(),
        );
        let plan = h.apply_roster(&roster(1, (0..3).map(|s| genome(s).to_json()).collect()));
        assert_eq!(plan.owned, vec![0, 2]);
        assert_eq!(plan.ready, vec![0, 2]);
        let t = Time::from_nanos(4_000_000);
        let got = answers(&mut h, &states(t, 3));
        assert_eq!(got.iter().map(|a| a.0).collect::<Vec<_>>(), vec![0, 2]);
        let mut want = vec![0.0; 8];
        drivers.gait.targets(t.seconds(), &mut want);
        assert_eq!(got[1].1, want);
        assert!(h.on_slot(1, t, &[0.0; 8], [0.0, 0.0]).is_none());
    }

    /// A step of `n` slots, slot k's positions all `0.25 * k`, direction
    /// (k, -k).
    fn states(stamp: Time, n: usize) -> LockstepStates {
        LockstepStates {
            stamp,
            joints: 8,
            position: (0..n).flat_map(|k| [0.25 * k as f64; 8]).collect(),
            direction_x: (0..n).map(|k| k as f64).collect(),
            direction_y: (0..n).map(|k| -(k as f64)).collect(),
        }
    }

    fn answers(h: &mut ControllerHost, s: &LockstepStates) -> Vec<(usize, Vec<f64>)> {
        let mut out = Vec::new();
        h.on_states(s, |k, t| out.push((k, t.to_vec())))
            .expect("well formed");
        out
    }

    #[test]
    fn a_roster_decodes_only_the_owned_slots() {
        let mut h = host(1, 2);
        let genomes: Vec<String> = (0..5).map(|s| genome(s).to_json()).collect();
        let r = roster(3, genomes);
        let plan = h.apply_roster(&r);
        assert_eq!(plan.owned, vec![1, 3]);
        assert_eq!(plan.new_slots, vec![1, 3]);
        assert_eq!(plan.ready, vec![1, 3]);
        assert_eq!(plan.window_seq, 3);
        let t = Time::from_nanos(2_000_000);
        let substrate = controller::SubstrateConfig::default()
            .validate()
            .expect("substrate");
        let want = |k: usize| {
            let mut c = substrate.decode(&genome(k as u64));
            let mut out = vec![0.0; 8];
            c.step(
                &[0.25 * k as f64; 8],
                t.seconds(),
                [k as f64, -(k as f64)],
                &mut out,
            )
            .expect("8 joints");
            out
        };
        assert_eq!(
            answers(&mut h, &states(t, 5)),
            vec![(1, want(1)), (3, want(3))]
        );
    }

    #[test]
    fn malformed_states_are_dropped_whole() {
        let mut h = host(0, 1);
        h.apply_roster(&roster(1, (0..2).map(|s| genome(s).to_json()).collect()));
        let t = Time::from_nanos(0);
        let mut short = states(t, 2);
        short.position.pop();
        let mut calls = 0;
        assert!(h.on_states(&short, |_, _| calls += 1).is_err());
        let mut dirs = states(t, 2);
        dirs.direction_y.pop();
        assert!(h.on_states(&dirs, |_, _| calls += 1).is_err());
        let mut joints = states(t, 1);
        joints.joints = 16;
        assert!(h.on_states(&joints, |_, _| calls += 1).is_err());
        assert_eq!(calls, 0);
        assert_eq!(h.counters().malformed_states, 3);
        // Non-finite positions are answered (they enter as 0) and reported.
        let mut nan = states(t, 2);
        nan.position[9] = f64::NAN;
        let got = h.on_states(&nan, |_, _| calls += 1).expect("well formed");
        assert_eq!(
            got,
            StepAnswers {
                commands: 2,
                non_finite: 1
            }
        );
    }

    #[test]
    fn endpoints_are_made_once_and_slots_leaving_lose_their_controller() {
        let mut h = host(0, 1);
        let plan = h.apply_roster(&roster(1, (0..3).map(|s| genome(s).to_json()).collect()));
        assert_eq!(plan.new_slots, vec![0, 1, 2]);
        let plan = h.apply_roster(&roster(2, (0..2).map(|s| genome(s).to_json()).collect()));
        assert!(plan.new_slots.is_empty());
        assert_eq!(plan.owned, vec![0, 1]);
        let t = Time::from_nanos(0);
        let got: Vec<usize> = answers(&mut h, &states(t, 3)).iter().map(|a| a.0).collect();
        assert_eq!(got, vec![0, 1], "slot 2 left the roster");
        let plan = h.apply_roster(&roster(3, (0..4).map(|s| genome(s).to_json()).collect()));
        assert_eq!(plan.new_slots, vec![3]);
    }

    #[test]
    fn an_invalid_genome_leaves_its_slot_without_controller() {
        let mut h = host(0, 1);
        let r = roster(
            1,
            vec![genome(1).to_json(), "{not json".into(), "{}".into()],
        );
        let plan = h.apply_roster(&r);
        assert_eq!(plan.owned, vec![0, 1, 2]);
        assert_eq!(plan.ready, vec![0]);
        assert_eq!(h.counters().invalid_genomes, 2);
        let t = Time::from_nanos(0);
        let got: Vec<usize> = answers(&mut h, &states(t, 3)).iter().map(|a| a.0).collect();
        assert_eq!(got, vec![0]);
    }

    #[test]
    fn only_the_newest_unhandled_well_formed_roster_is_taken() {
        let mut h = host(0, 1);
        let g = || vec![genome(1).to_json()];
        let mut bad = roster(9, g());
        bad.x.clear();
        let picked = h
            .select_roster(vec![roster(4, g()), roster(6, g()), roster(5, g()), bad])
            .expect("a roster");
        assert_eq!(picked.window_seq, 6);
        assert_eq!(h.counters().malformed_rosters, 1);
        assert_eq!(h.counters().stale_rosters, 2);
        h.apply_roster(&picked);
        assert!(
            h.select_roster(vec![roster(6, g()), roster(2, g())])
                .is_none()
        );
        // Beyond the next window: dropped, and window 7 still comes.
        let mut forged = roster(u64::MAX, g());
        forged.ids.clear();
        forged.genomes.clear();
        forged.x.clear();
        forged.y.clear();
        forged.yaw.clear();
        forged.zone.clear();
        assert!(h.select_roster(vec![forged, roster(8, g())]).is_none());
        assert_eq!(h.counters().malformed_rosters, 3);
        assert_eq!(
            h.select_roster(vec![roster(7, g())]).map(|r| r.window_seq),
            Some(7)
        );
        // A new manager numbers its windows anew.
        h.apply_roster(&roster(7, g()));
        h.forget_windows();
        assert_eq!(
            h.select_roster(vec![roster(123_456, g())])
                .map(|r| r.window_seq),
            Some(123_456)
        );
    }

    #[test]
    fn too_many_slots_is_malformed() {
        let mut h = host(0, 1);
        let genomes = vec![genome(1).to_json(); 151];
        assert!(h.select_roster(vec![roster(1, genomes)]).is_none());
        assert_eq!(h.counters().malformed_rosters, 1);
    }

    #[test]
    fn an_empty_roster_owns_nothing_and_is_ready_at_once() {
        let mut h = host(2, 3);
        let plan = h.apply_roster(&roster(1, vec![genome(1).to_json(); 2]));
        assert!(plan.owned.is_empty() && plan.ready.is_empty());
    }
}
