//! The controllers of one process's slots across windows: which roster to
//! act on, decoding each owned slot's genome, routing states and
//! directions to the slot. Plain code: the DDS side lives in `ros.rs`.

use std::collections::BTreeMap;

use controller::Substrate;
use msgs::{JointState, Roster, Vector3Stamped};

use crate::slots::{Answer, Ownership, SlotControl, SlotCounters};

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
    slots: BTreeMap<usize, SlotControl>,
    last_window: Option<u64>,
    counters: HostCounters,
}

impl ControllerHost {
    /// A host of `ownership`'s slots decoding with `substrate`; rosters of
    /// more than `max_slots` slots are refused (a bound on the nodes made).
    pub fn new(ownership: Ownership, substrate: Substrate, max_slots: usize) -> Self {
        Self {
            ownership,
            substrate,
            max_slots,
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
            sum.superseded_states += c.superseded_states;
            sum.without_controller += c.without_controller;
            nan += s.nan_inputs();
        }
        (sum, nan)
    }

    /// Of the rosters received together (a late joiner gets the whole
    /// transient-local history at once), the newest well-formed one of a
    /// window not handled yet; the others are logged and counted.
    pub fn select_roster(&mut self, batch: Vec<Roster>) -> Option<Roster> {
        let mut best: Option<Roster> = None;
        for roster in batch {
            if let Err(problem) = self.check(&roster) {
                self.counters.malformed_rosters += 1;
                tracing::warn!(window_seq = roster.window_seq, %problem, "malformed roster dropped");
                continue;
            }
            let seq = roster.window_seq;
            let stale = self.last_window.is_some_and(|last| seq <= last)
                || best.as_ref().is_some_and(|b| seq <= b.window_seq);
            if stale {
                self.counters.stale_rosters += 1;
                tracing::debug!(
                    window_seq = seq,
                    "roster of a handled or older window skipped"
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
        let owned = self.ownership.slots(roster.ids.len());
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
                Ok(genome) => Some(self.substrate.decode(&genome)),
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
            slot.set_controller(controller);
        }
        RosterPlan {
            window_seq: roster.window_seq,
            generation: roster.generation,
            owned,
            new_slots,
            ready,
        }
    }

    /// A joint state for slot `k`.
    pub fn on_state(&mut self, k: usize, state: &JointState) -> Answer<'_> {
        match self.slots.get_mut(&k) {
            Some(slot) => slot.on_state(state.header.stamp, &state.position),
            None => Answer::NoController,
        }
    }

    /// A direction for slot `k`.
    pub fn on_direction(&mut self, k: usize, direction: &Vector3Stamped) -> Answer<'_> {
        match self.slots.get_mut(&k) {
            Some(slot) => slot.on_direction(
                direction.header.stamp,
                [direction.vector.x, direction.vector.y],
            ),
            None => Answer::NoController,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use msgs::{Header, Time, Vector3};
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
        ControllerHost::new(Ownership { process, processes }, substrate, 150)
    }

    fn state(stamp: Time, position: Vec<f64>) -> JointState {
        JointState {
            header: Header {
                stamp,
                frame_id: String::new(),
            },
            position,
            ..JointState::default()
        }
    }

    fn direction(stamp: Time, x: f64, y: f64) -> Vector3Stamped {
        Vector3Stamped {
            header: Header {
                stamp,
                frame_id: String::new(),
            },
            vector: Vector3 { x, y, z: 0.0 },
        }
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
        assert_eq!(
            h.on_direction(0, &direction(t, 0.0, 0.0)),
            Answer::NoController
        );
        assert_eq!(h.on_direction(3, &direction(t, 0.0, 0.0)), Answer::Waiting);
        let mut c = controller::SubstrateConfig::default()
            .validate()
            .expect("substrate")
            .decode(&genome(3));
        let mut want = vec![0.0; 8];
        c.step(&[0.25; 8], t.seconds(), [0.0, 0.0], &mut want)
            .expect("8 joints");
        assert_eq!(
            h.on_state(3, &state(t, vec![0.25; 8])),
            Answer::Command(&want)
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
        assert_eq!(h.on_state(2, &state(t, vec![0.0; 8])), Answer::NoController);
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
        assert_eq!(h.on_state(1, &state(t, vec![0.0; 8])), Answer::NoController);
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
        assert_eq!(
            h.select_roster(vec![roster(7, g())]).map(|r| r.window_seq),
            Some(7)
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
