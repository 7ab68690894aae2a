//! The transport-free side of the protocol (msgs/README.md): a `Roster`
//! checked and parsed into what a `WindowSpec` borrows, which window a
//! `WindowStart` may run (transient local redelivers old ones), an
//! `EvalRequest` parsed into genomes and a purpose, and a `WindowOutcome`
//! flattened into a `WindowEnd`.

use std::collections::BTreeSet;

use evolution::{EvalPurpose, WindowOutcome, WindowRobot, WindowSpec};
use msgs::{EvalRequest, Roster, WindowEnd};
use neat::Genome;
use world::Vec2;

use crate::lockstep::Counters;

/// A checked roster: the genomes parsed and the zones as points, ready
/// to lend to a [`WindowSpec`].
#[derive(Debug, Clone)]
pub struct ParsedRoster {
    /// The message as received.
    pub roster: Roster,
    /// Genome per slot.
    pub genomes: Vec<Genome>,
    /// Zone centres, m.
    pub zones: Vec<Vec2>,
    /// Assigned zone per slot.
    pub zone: Vec<Option<usize>>,
}

impl ParsedRoster {
    /// Check `roster` (array lengths, finite poses, zone indices, genome
    /// JSON); the message is dropped whole on any error.
    pub fn parse(roster: Roster, max_slots: usize) -> Result<Self, String> {
        roster.check()?;
        let seq = roster.window_seq;
        // Before any endpoint is made for its slots.
        let max = max_slots.min(config::MAX_ROBOTS);
        if roster.ids.len() > max {
            return Err(format!(
                "roster {seq}: {} slots, more than the {max} a window of this run holds",
                roster.ids.len(),
            ));
        }
        let zones: Vec<Vec2> = roster
            .zones_x
            .iter()
            .zip(&roster.zones_y)
            .map(|(&x, &y)| [x, y])
            .collect();
        if zones.iter().flatten().any(|v| !v.is_finite()) {
            return Err(format!("roster {seq}: a zone centre is not finite"));
        }
        let mut zone = Vec::with_capacity(roster.ids.len());
        for (k, &z) in roster.zone.iter().enumerate() {
            zone.push(match z {
                -1 => None,
                z if z >= 0 && (z as usize) < zones.len() => Some(z as usize),
                z => {
                    return Err(format!(
                        "roster {seq}: slot {k} has zone {z}, expected -1 or 0..{}",
                        zones.len()
                    ));
                }
            });
        }
        for k in 0..roster.ids.len() {
            let (x, y, yaw) = (roster.x[k], roster.y[k], roster.yaw[k]);
            if !(x.is_finite() && y.is_finite() && yaw.is_finite()) {
                return Err(format!(
                    "roster {seq}: slot {k} has a pose that is not finite ({x}, {y}, {yaw})"
                ));
            }
        }
        let mut ids = BTreeSet::new();
        if let Some(id) = roster.ids.iter().find(|id| !ids.insert(**id)) {
            return Err(format!("roster {seq}: id {id} is in two slots"));
        }
        let genomes = roster
            .genomes
            .iter()
            .enumerate()
            .map(|(k, g)| {
                Genome::from_json(g).map_err(|e| format!("roster {seq}: genome of slot {k}: {e}"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            roster,
            genomes,
            zones,
            zone,
        })
    }

    /// Number of slots.
    pub fn len(&self) -> usize {
        self.genomes.len()
    }

    /// The window to run.
    pub fn spec(&self) -> WindowSpec<'_> {
        let r = &self.roster;
        WindowSpec {
            generation: r.generation,
            robots: (0..self.len())
                .map(|k| WindowRobot {
                    id: r.ids[k],
                    genome: &self.genomes[k],
                    position: [r.x[k], r.y[k]],
                    yaw: r.yaw[k],
                    zone: self.zone[k],
                })
                .collect(),
            zones: &self.zones,
        }
    }
}

/// Which window may run: the newest roster, once its `WindowStart` has
/// come, once. Starts for older windows (redelivered by transient local)
/// are ignored; a start that overtakes its roster waits for it. Windows
/// move forward one at a time: once a window is known, a roster or start
/// beyond the next one is no step of the protocol and is refused
/// ([`Gate::Ahead`]). Starts before any roster wait among the last
/// [`PENDING_STARTS`] and block nothing: the starts are a set, not a
/// high-water mark.
#[derive(Debug, Default)]
pub struct WindowGate {
    roster: Option<ParsedRoster>,
    /// Window_seqs started (by a WindowStart) whose window has not run,
    /// newest last, at most [`PENDING_STARTS`].
    started: std::collections::VecDeque<u64>,
    /// Highest window_seq run so far.
    ran: Option<u64>,
}

/// What the gate made of a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gate {
    /// Stored (roster) or noted (start).
    Accepted,
    /// Older than what is known or already run.
    Stale,
    /// Further ahead than the next window (the one given): no step of the
    /// protocol.
    Ahead(u64),
}

/// How many starts without their window [`WindowGate`] keeps.
pub const PENDING_STARTS: usize = 64;

impl WindowGate {
    /// Store `roster` unless a newer one (or a run of a newer window) is
    /// known.
    pub fn roster(&mut self, roster: ParsedRoster) -> Gate {
        let seq = roster.roster.window_seq;
        let newest = self.roster.as_ref().map(|r| r.roster.window_seq);
        if newest.is_some_and(|n| seq < n) || self.ran.is_some_and(|r| seq <= r) {
            return Gate::Stale;
        }
        if let Some(next) = self.next_beyond(seq) {
            return Gate::Ahead(next);
        }
        self.started.retain(|&s| s >= seq);
        self.roster = Some(roster);
        Gate::Accepted
    }

    /// Note `WindowStart{window_seq: seq}`.
    pub fn start(&mut self, seq: u64) -> Gate {
        if self.ran.is_some_and(|r| seq <= r) {
            return Gate::Stale;
        }
        if let Some(r) = &self.roster
            && seq < r.roster.window_seq
        {
            return Gate::Stale;
        }
        if let Some(next) = self.next_beyond(seq) {
            return Gate::Ahead(next);
        }
        if !self.started.contains(&seq) {
            if self.started.len() == PENDING_STARTS {
                self.started.pop_front();
            }
            self.started.push_back(seq);
        }
        Gate::Accepted
    }

    /// The next window once one is known, when `seq` lies beyond it:
    /// windows move forward one at a time (the first one heard of may
    /// have any number).
    fn next_beyond(&self, seq: u64) -> Option<u64> {
        let newest = self
            .roster
            .as_ref()
            .map(|r| r.roster.window_seq)
            .max(self.ran)?;
        let next = newest.saturating_add(1);
        (seq > next).then_some(next)
    }

    /// The roster whose window should run now, if any; marks it run.
    pub fn take_ready(&mut self) -> Option<&ParsedRoster> {
        let roster = self.roster.as_ref()?;
        let seq = roster.roster.window_seq;
        if self.started.contains(&seq) && self.ran.is_none_or(|r| r < seq) {
            self.ran = Some(seq);
            self.started.retain(|&s| s > seq);
            return self.roster.as_ref();
        }
        None
    }

    /// The stored roster.
    #[cfg(test)]
    pub fn current(&self) -> Option<&ParsedRoster> {
        self.roster.as_ref()
    }
}

/// Evaluation requests move forward one id at a time: after request r,
/// the next is r + 1 (r and older are redeliveries). A request further
/// ahead is no step of the protocol and is refused.
#[derive(Debug, Default)]
pub struct RequestIds {
    newest: Option<u64>,
}

impl RequestIds {
    /// Ok when `id` may be served, else why not.
    pub fn check(&mut self, id: u64) -> Result<(), String> {
        match self.newest {
            Some(n) if id > n.saturating_add(1) => Err(format!(
                "request {id} is ahead of the next one expected ({})",
                n + 1
            )),
            Some(n) if id <= n => Ok(()),
            _ => {
                self.newest = Some(id);
                Ok(())
            }
        }
    }
}

/// The genomes and purpose of an evaluation request.
pub fn parse_eval_request(req: &EvalRequest) -> Result<(Vec<Genome>, EvalPurpose), String> {
    let purpose = match req.purpose {
        EvalRequest::PURPOSE_BIRTH => EvalPurpose::Birth,
        EvalRequest::PURPOSE_INCUBATION => EvalPurpose::Incubation,
        p => {
            return Err(format!(
                "request {}: purpose {p} is not 0 (birth) or 1 (incubation)",
                req.request_id
            ));
        }
    };
    if let Some((i, bytes)) = msgs::oversized_genome(&req.genomes) {
        return Err(format!(
            "request {}: genome {i} has {bytes} bytes, more than the {} allowed",
            req.request_id,
            msgs::MAX_GENOME_BYTES
        ));
    }
    let genomes = req
        .genomes
        .iter()
        .enumerate()
        .map(|(i, g)| {
            Genome::from_json(g).map_err(|e| format!("request {}: genome {i}: {e}", req.request_id))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((genomes, purpose))
}

/// The `WindowEnd` of a window that ran: end poses and trajectories
/// (flattened slot after slot) and the counters.
pub fn window_end(
    roster: &Roster,
    outcome: &WindowOutcome,
    counters: &Counters,
) -> Result<WindowEnd, String> {
    let n = roster.ids.len();
    if outcome.positions.len() != n || outcome.yaws.len() != n || outcome.trajectories.len() != n {
        return Err(format!(
            "window {}: outcome has {} positions, {} yaws, {} trajectories for {n} slots",
            roster.window_seq,
            outcome.positions.len(),
            outcome.yaws.len(),
            outcome.trajectories.len()
        ));
    }
    let lengths = outcome
        .trajectories
        .iter()
        .map(|t| u32::try_from(t.len()).map_err(|_| format!("trajectory of {} points", t.len())))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(WindowEnd {
        window_seq: roster.window_seq,
        generation: roster.generation,
        x: outcome.positions.iter().map(|p| p[0]).collect(),
        y: outcome.positions.iter().map(|p| p[1]).collect(),
        yaw: outcome.yaws.clone(),
        trajectory_lengths: lengths,
        trajectory_x: outcome
            .trajectories
            .iter()
            .flatten()
            .map(|p| p[0])
            .collect(),
        trajectory_y: outcome
            .trajectories
            .iter()
            .flatten()
            .map(|p| p[1])
            .collect(),
        timeouts: counters.timeouts,
        dropped: counters.dropped,
        arena_resets: outcome.arena_resets,
        error: String::new(),
    })
}

/// The `WindowEnd` of a window that failed.
pub fn window_failed(roster: &Roster, counters: &Counters, error: String) -> WindowEnd {
    WindowEnd {
        window_seq: roster.window_seq,
        generation: roster.generation,
        timeouts: counters.timeouts,
        dropped: counters.dropped,
        error,
        ..WindowEnd::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn genome_json() -> String {
        Genome::new(Genome::io_nodes(), Vec::new())
            .expect("the bare I/O genome is valid")
            .to_json()
    }

    fn roster(seq: u64) -> Roster {
        Roster {
            generation: 4,
            window_seq: seq,
            duration_s: 60.0,
            ids: vec![10, 11, 12],
            genomes: vec![genome_json(); 3],
            x: vec![1.0, 2.0, 3.0],
            y: vec![4.0, 5.0, 6.0],
            yaw: vec![0.1, 0.2, 0.3],
            zone: vec![-1, 1, 0],
            zones_x: vec![7.0, 8.0],
            zones_y: vec![9.0, 10.0],
        }
    }

    #[test]
    fn roster_becomes_a_window_spec_with_no_zone_for_minus_one() {
        let parsed = ParsedRoster::parse(roster(3), ANY).expect("valid roster");
        let spec = parsed.spec();
        assert_eq!(spec.generation, 4);
        assert_eq!(spec.zones, &[[7.0, 9.0], [8.0, 10.0]]);
        assert_eq!(spec.robots.len(), 3);
        let r = &spec.robots;
        assert_eq!(
            (r[0].id, r[0].position, r[0].yaw, r[0].zone),
            (10, [1.0, 4.0], 0.1, None)
        );
        assert_eq!(
            (r[1].id, r[1].position, r[1].yaw, r[1].zone),
            (11, [2.0, 5.0], 0.2, Some(1))
        );
        assert_eq!(r[2].zone, Some(0));
        assert_eq!(r[2].genome, &parsed.genomes[2]);
    }

    #[test]
    fn malformed_rosters_are_refused() {
        let mut short = roster(1);
        short.x.pop();
        assert!(ParsedRoster::parse(short, ANY).is_err());
        let mut zone = roster(1);
        zone.zone[0] = 2;
        assert!(
            ParsedRoster::parse(zone, ANY)
                .unwrap_err()
                .contains("slot 0 has zone 2")
        );
        let mut zone = roster(1);
        zone.zone[0] = -2;
        assert!(ParsedRoster::parse(zone, ANY).is_err());
        let mut genome = roster(1);
        genome.genomes[1] = "{not json".into();
        assert!(
            ParsedRoster::parse(genome, ANY)
                .unwrap_err()
                .contains("genome of slot 1")
        );
        let mut nan = roster(1);
        nan.yaw[2] = f64::NAN;
        assert!(ParsedRoster::parse(nan, ANY).is_err());
        let mut twice = roster(1);
        twice.ids[2] = 10;
        assert!(
            ParsedRoster::parse(twice, ANY)
                .unwrap_err()
                .contains("id 10")
        );
        let mut zones = roster(1);
        zones.zones_y.pop();
        assert!(ParsedRoster::parse(zones, ANY).is_err());
    }

    /// No bound of the run's own below the arena's.
    const ANY: usize = usize::MAX;

    fn parsed(seq: u64) -> ParsedRoster {
        ParsedRoster::parse(roster(seq), ANY).expect("valid roster")
    }

    #[test]
    fn gate_runs_each_window_once() {
        let mut g = WindowGate::default();
        assert!(g.take_ready().is_none());
        assert_eq!(g.roster(parsed(1)), Gate::Accepted);
        assert!(g.take_ready().is_none(), "no start yet");
        assert_eq!(g.start(1), Gate::Accepted);
        assert_eq!(
            g.take_ready().map(|r| r.roster.window_seq),
            Some(1),
            "roster 1 started"
        );
        assert!(g.take_ready().is_none(), "once");
        // Redelivered start and roster of window 1.
        assert_eq!(g.start(1), Gate::Stale);
        assert_eq!(g.roster(parsed(1)), Gate::Stale);
        assert!(g.take_ready().is_none());
        // Window 2: the start overtakes the roster.
        assert_eq!(g.start(2), Gate::Accepted);
        assert!(g.take_ready().is_none());
        assert_eq!(g.roster(parsed(2)), Gate::Accepted);
        assert_eq!(g.take_ready().map(|r| r.roster.window_seq), Some(2));
    }

    #[test]
    fn windows_move_forward_one_at_a_time() {
        let mut g = WindowGate::default();
        // Before any window is known, a start may have any number: it
        // waits among the pending ones and blocks nothing.
        assert_eq!(g.start(u64::MAX), Gate::Accepted);
        assert_eq!(g.roster(parsed(7)), Gate::Accepted);
        // Once window 7 is known, only 8 may come next.
        assert_eq!(g.start(1 << 60), Gate::Ahead(8));
        assert_eq!(g.roster(parsed(u64::MAX)), Gate::Ahead(8));
        assert_eq!(g.roster(parsed(9)), Gate::Ahead(8));
        assert!(g.take_ready().is_none());
        assert_eq!(g.start(7), Gate::Accepted);
        assert_eq!(g.take_ready().map(|r| r.roster.window_seq), Some(7));
        // A flood of far-future starts neither grows the gate nor blocks
        // window 8.
        for s in 0..10_000u64 {
            assert_eq!(g.start(u64::MAX - s), Gate::Ahead(8));
        }
        assert!(g.started.len() <= PENDING_STARTS);
        // Window 8's start may overtake its roster.
        assert_eq!(g.start(8), Gate::Accepted);
        assert_eq!(g.roster(parsed(8)), Gate::Accepted);
        assert_eq!(g.take_ready().map(|r| r.roster.window_seq), Some(8));
        assert_eq!(g.roster(parsed(10)), Gate::Ahead(9));
    }

    #[test]
    fn requests_move_forward_one_id_at_a_time() {
        let mut ids = RequestIds::default();
        // The first may have any id; then r + 1, or a redelivery.
        assert!(ids.check(40).is_ok());
        assert!(ids.check(41).is_ok());
        assert!(ids.check(41).is_ok());
        assert!(ids.check(12).is_ok());
        let err = ids.check(u64::MAX).unwrap_err();
        assert!(err.contains("ahead of the next one expected (42)"), "{err}");
        assert!(ids.check(43).is_err());
        assert!(ids.check(42).is_ok());
    }

    #[test]
    fn late_joiner_runs_only_the_newest_window() {
        // Transient local hands a restarted node rosters 1..=5 and starts
        // 1..=4: nothing runs until window 5 starts.
        let mut g = WindowGate::default();
        for s in 1..=5 {
            g.roster(parsed(s));
        }
        for s in 1..=4 {
            assert_eq!(g.start(s), Gate::Stale);
        }
        assert!(g.take_ready().is_none());
        assert_eq!(g.current().map(|r| r.roster.window_seq), Some(5));
        g.start(5);
        assert_eq!(g.take_ready().map(|r| r.roster.window_seq), Some(5));
        // An older roster arriving late does not replace the newer one.
        let mut g = WindowGate::default();
        g.roster(parsed(7));
        assert_eq!(g.roster(parsed(6)), Gate::Stale);
        assert_eq!(g.current().map(|r| r.roster.window_seq), Some(7));
    }

    #[test]
    fn eval_requests_parse_or_say_why_not() {
        let mut req = EvalRequest {
            request_id: 9,
            purpose: 1,
            genomes: vec![genome_json(), genome_json()],
        };
        let (g, p) = parse_eval_request(&req).expect("valid");
        assert_eq!((g.len(), p), (2, EvalPurpose::Incubation));
        req.purpose = 0;
        assert_eq!(
            parse_eval_request(&req).expect("valid").1,
            EvalPurpose::Birth
        );
        req.purpose = 2;
        assert!(parse_eval_request(&req).unwrap_err().contains("purpose 2"));
        req.purpose = 0;
        req.genomes[1] = "[]".into();
        assert!(parse_eval_request(&req).unwrap_err().contains("genome 1"));
        req.genomes[1] = " ".repeat(msgs::MAX_GENOME_BYTES + 1);
        let e = parse_eval_request(&req).unwrap_err();
        assert!(e.contains("genome 1 has 262145 bytes"), "{e}");
    }

    #[test]
    fn rosters_beyond_the_bounds_are_refused_before_their_slots_are_made() {
        let n = config::MAX_ROBOTS + 1;
        let big = Roster {
            ids: (0..n as u64).collect(),
            genomes: vec![genome_json(); n],
            x: vec![1.0; n],
            y: vec![1.0; n],
            yaw: vec![0.0; n],
            zone: vec![-1; n],
            ..roster(3)
        };
        let e = ParsedRoster::parse(big, ANY).unwrap_err();
        assert!(e.contains("151 slots, more than the 150"), "{e}");
        // The run's own bound, when lower.
        let e = ParsedRoster::parse(roster(3), 2).unwrap_err();
        assert!(e.contains("3 slots, more than the 2"), "{e}");
        let mut huge = roster(3);
        huge.genomes[2] = " ".repeat(msgs::MAX_GENOME_BYTES + 1);
        let e = ParsedRoster::parse(huge, ANY).unwrap_err();
        assert!(e.contains("slot 2 has 262145 bytes"), "{e}");
    }

    #[test]
    fn outcome_flattens_into_window_end() {
        let r = roster(5);
        let outcome = WindowOutcome {
            positions: vec![[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]],
            yaws: vec![0.5, 0.6, 0.7],
            trajectories: vec![vec![[0.0, 0.1], [0.2, 0.3]], vec![], vec![[0.4, 0.5]]],
            arena_resets: 2,
        };
        let counters = Counters {
            timeouts: 3,
            holds: 1,
            dropped: 2,
            foreign: 0,
            stale: 0,
        };
        let end = window_end(&r, &outcome, &counters).expect("lengths agree");
        assert_eq!(end.arena_resets, 2);
        assert_eq!(end.window_seq, 5);
        assert_eq!(end.generation, 4);
        assert_eq!(end.x, vec![1.0, 3.0, 5.0]);
        assert_eq!(end.y, vec![2.0, 4.0, 6.0]);
        assert_eq!(end.yaw, vec![0.5, 0.6, 0.7]);
        assert_eq!(end.trajectory_lengths, vec![2, 0, 1]);
        assert_eq!(end.trajectory_x, vec![0.0, 0.2, 0.4]);
        assert_eq!(end.trajectory_y, vec![0.1, 0.3, 0.5]);
        assert_eq!((end.timeouts, end.dropped), (3, 2));
        assert!(end.error.is_empty());

        let mut short = outcome.clone();
        short.yaws.pop();
        assert!(window_end(&r, &short, &counters).is_err());

        let failed = window_failed(&r, &counters, "boom".into());
        assert_eq!((failed.window_seq, failed.generation), (5, 4));
        assert_eq!(failed.error, "boom");
        assert!(failed.x.is_empty());
    }
}
