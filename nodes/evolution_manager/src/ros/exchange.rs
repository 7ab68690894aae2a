//! The engine's two ports as exchanges over the evolution topics: an
//! evaluation request and its reply; a roster, the controllers' ready, the
//! window start and its end (with the window's faults recorded).

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use evolution::{EngineError, EvalPurpose, PortError, WindowOutcome, WindowSpec};
use msgs::{ControllersReady, EvalRequest, Roster, WindowEnd, WindowStart};
use neat::Genome;
use node_support::peers::{Participant, participant_of};

use super::bus::Bus;

/// Poll interval of the reply loops.
const POLL: Duration = Duration::from_micros(200);
/// At most this many `ControllersReady` wait for their writer to be known.
const PENDING_READIES: usize = 256;
/// How often a reply loop checks that the physics node is still matched.
const LIVENESS_EVERY: Duration = Duration::from_secs(1);

impl Bus {
    pub(super) fn evaluate(
        &mut self,
        genomes: &[&Genome],
        purpose: EvalPurpose,
    ) -> Result<Vec<f64>, EngineError> {
        self.next_request += 1;
        let request_id = self.nonce.wrapping_add(self.next_request);
        let request = EvalRequest {
            request_id,
            purpose: match purpose {
                EvalPurpose::Birth => EvalRequest::PURPOSE_BIRTH,
                EvalPurpose::Incubation => EvalRequest::PURPOSE_INCUBATION,
            },
            genomes: genomes.iter().map(|g| g.to_json()).collect(),
        };
        self.eval_request
            .publish(request)
            .map_err(|e| PortError::Transport(format!("publishing an EvalRequest: {e:?}")))?;
        let limit = self.reply_limit.for_work(genomes.len(), self.eval_s);
        let t0 = Instant::now();
        let mut checked = t0;
        loop {
            match self.eval_result.take() {
                Ok(Some((_, info)))
                    if !self.by_physics("/evolution/eval_result", info.publisher_gid()) => {}
                Ok(Some((r, _))) if r.request_id == request_id => {
                    match r.check_answer(genomes.len()) {
                        Err(why) => self.bad.bad("/evolution/eval_result", &why),
                        Ok(()) if !r.error.is_empty() => {
                            return Err(PortError::Remote(format!(
                                "physics_node could not evaluate: {}",
                                r.error
                            ))
                            .into());
                        }
                        Ok(()) => return Ok(r.fitness),
                    }
                }
                Ok(Some(_)) => {}
                Ok(None) => std::thread::sleep(POLL),
                Err(e) => self.bad.bad("/evolution/eval_result", &e),
            }
            self.check_reply_wait(
                t0,
                &mut checked,
                limit,
                || self.eval_result.get_publisher_count(&self.node),
                &format!("the EvalResult of {} genomes", genomes.len()),
            )?;
        }
    }

    /// A mating window run by the physics node with the controller nodes.
    pub fn window(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError> {
        self.next_window += 1;
        let window_seq = self.nonce.wrapping_add(self.next_window);
        let n = spec.robots.len();
        let roster = Roster {
            generation: spec.generation,
            window_seq,
            duration_s: self.window_s,
            ids: spec.robots.iter().map(|r| r.id).collect(),
            genomes: spec.robots.iter().map(|r| r.genome.to_json()).collect(),
            x: spec.robots.iter().map(|r| r.position[0]).collect(),
            y: spec.robots.iter().map(|r| r.position[1]).collect(),
            yaw: spec.robots.iter().map(|r| r.yaw).collect(),
            zone: spec
                .robots
                .iter()
                .map(|r| r.zone.map_or(-1, |z| z as i32))
                .collect(),
            zones_x: spec.zones.iter().map(|z| z[0]).collect(),
            zones_y: spec.zones.iter().map(|z| z[1]).collect(),
        };
        self.roster
            .publish(roster)
            .map_err(|e| PortError::Transport(format!("publishing the Roster: {e:?}")))?;

        // Every slot needs a ready controller (or the timeout passes);
        // external slots have none.
        let mut ready: BTreeSet<u32> = (0..n)
            .filter(|k| self.external.contains(k))
            .map(|k| k as u32)
            .collect();
        let deadline = Instant::now() + self.settings.ready_timeout;
        // Readies of this window whose writer is not (yet) known to host
        // their process's node: looked at again as the graph fills in.
        let mut pending: Vec<(ControllersReady, Participant)> = Vec::new();
        while ready.len() < n {
            match self.ready.take() {
                Ok(Some((r, info))) if r.window_seq == window_seq => {
                    // Bounded: a flood of them is counted, not kept.
                    if pending.len() >= PENDING_READIES {
                        let (_, who) = pending.remove(0);
                        self.bad.foreign(
                            "/evolution/controllers_ready",
                            &node_support::peers::hex(&who),
                            "controller processes",
                        );
                    }
                    pending.push((r, participant_of(info.publisher_gid())));
                }
                Ok(Some(_)) => {}
                Ok(None) => std::thread::sleep(POLL),
                Err(e) => self.bad.bad("/evolution/controllers_ready", &e),
            }
            if !pending.is_empty() {
                self.graph.refresh();
                let (graph, context) = (&self.graph, &self.context);
                let roster_topic = node_support::dds_topic_name(&msgs::topics::roster());
                pending.retain(|(r, who)| {
                    // A participant that has said nothing of its nodes yet
                    // (its `ros_discovery_info` late or lost) must at least
                    // read the rosters.
                    let theirs = match graph.nodes_of(who) {
                        Some(nodes) => nodes
                            .iter()
                            .any(|n| *n == format!("/controller_process_{}", r.process)),
                        None => node_support::peers::reads(context, who, &roster_topic),
                    };
                    if theirs {
                        ready.extend(r.slots.iter().filter(|&&k| (k as usize) < n));
                    }
                    !theirs
                });
            }
            if Instant::now() > deadline {
                let missing: Vec<usize> =
                    (0..n).filter(|k| !ready.contains(&(*k as u32))).collect();
                tracing::warn!(
                    generation = spec.generation,
                    ?missing,
                    "starting the window without these slots' controllers"
                );
                break;
            }
        }
        for (_, who) in pending {
            self.bad.foreign(
                "/evolution/controllers_ready",
                &node_support::peers::hex(&who),
                "controller processes",
            );
        }
        self.window_start
            .publish(WindowStart { window_seq })
            .map_err(|e| PortError::Transport(format!("publishing WindowStart: {e:?}")))?;
        let limit = self.reply_limit.for_work(n, self.window_s);
        let t0 = Instant::now();
        let mut checked = t0;
        let (end, outcome) = loop {
            match self.window_end.take() {
                Ok(Some((_, info)))
                    if !self.by_physics("/evolution/window_end", info.publisher_gid()) => {}
                Ok(Some((e, _))) if e.window_seq == window_seq => {
                    if !e.error.is_empty() {
                        return Err(PortError::Remote(format!(
                            "physics_node: window failed: {}",
                            e.error
                        ))
                        .into());
                    }
                    // A reply for this window that breaks its shape is no
                    // answer: dropped, counted, and the real one waited for.
                    match outcome(&e, n) {
                        Err(why) => self.bad.bad("/evolution/window_end", &why),
                        Ok(o) => break (e, o),
                    }
                }
                Ok(Some(_)) => {}
                Ok(None) => std::thread::sleep(POLL),
                Err(e) => self.bad.bad("/evolution/window_end", &e),
            }
            self.check_reply_wait(
                t0,
                &mut checked,
                limit,
                || self.window_end.get_publisher_count(&self.node),
                &format!(
                    "the WindowEnd of generation {} ({n} robots)",
                    spec.generation
                ),
            )?;
        };
        self.window_faults = (end.timeouts, end.dropped);
        if end.timeouts > 0 || end.dropped > 0 {
            tracing::warn!(
                generation = spec.generation,
                timeouts = end.timeouts,
                dropped = end.dropped,
                "window had late or malformed commands"
            );
            self.record_faults(spec.generation, &end);
        }
        Ok(outcome)
    }

    /// Whether a reply on `topic` by `writer` is the run's physics node's;
    /// anyone else's is counted as foreign.
    fn by_physics(&mut self, topic: &'static str, writer: ros2_client::Gid) -> bool {
        let admitted = self.physics.admit(&self.context, writer).admitted();
        if !admitted {
            let who = node_support::peers::hex(&node_support::peers::participant_of(writer));
            self.bad.foreign(topic, &who, "physics node");
        }
        admitted
    }

    /// Appends a window's fault counts to `OUT/faults.jsonl` (beside the
    /// run records, not one of them: the records of a run with faults
    /// equal those of one without wherever the faults changed nothing, as
    /// dropped junk does). A write failure is logged, not fatal.
    pub(super) fn record_faults(&self, generation: u32, end: &WindowEnd) {
        let Some(path) = &self.faults else { return };
        let line = serde_json::json!({
            "generation": generation,
            "window_seq": end.window_seq,
            "timeouts": end.timeouts,
            "dropped": end.dropped,
            "bad_samples": self.bad.total(),
            "foreign": self.bad.foreign_total(),
        });
        let written = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .and_then(|mut f| {
                use std::io::Write as _;
                writeln!(f, "{line}")
            });
        if let Err(e) = written {
            tracing::warn!(file = %path.display(), error = %e, "could not append the fault counts");
        }
    }

    /// Fails a reply wait that began at `t0` once `limit` has passed, or
    /// (looked at every [`LIVENESS_EVERY`]) once the physics node's
    /// publisher of the reply is gone (`publishers` matched: 0), e.g. when
    /// its process died.
    pub(super) fn check_reply_wait(
        &self,
        t0: Instant,
        checked: &mut Instant,
        limit: Duration,
        publishers: impl Fn() -> usize,
        what: &str,
    ) -> Result<(), EngineError> {
        let now = Instant::now();
        if now.duration_since(t0) > limit {
            return Err(PortError::NoReply(format!(
                "no reply from physics_node within {limit:?} ({what}; --reply-timeout-s sets the limit)"
            ))
            .into());
        }
        if now.duration_since(*checked) >= LIVENESS_EVERY {
            *checked = now;
            if publishers() == 0 {
                return Err(PortError::NoReply(format!(
                    "physics_node left while the manager waited for {what} (its endpoints are gone)"
                ))
                .into());
            }
        }
        Ok(())
    }
}

/// A WindowEnd back into the engine's outcome (checking its shape).
pub(super) fn outcome(end: &WindowEnd, n: usize) -> Result<WindowOutcome, EngineError> {
    let total: usize = end.trajectory_lengths.iter().map(|&l| l as usize).sum();
    if end.x.len() != n
        || end.y.len() != n
        || end.yaw.len() != n
        || (end.trajectory_lengths.len() != n && !end.trajectory_lengths.is_empty())
        || end.trajectory_x.len() != total
        || end.trajectory_y.len() != total
    {
        return Err(PortError::Protocol(format!("malformed WindowEnd for {n} slots")).into());
    }
    if !end
        .x
        .iter()
        .chain(&end.y)
        .chain(&end.yaw)
        .all(|v| v.is_finite())
    {
        return Err(PortError::Protocol(format!(
            "a WindowEnd for {n} slots with a pose that is not finite"
        ))
        .into());
    }
    let mut trajectories = Vec::with_capacity(n);
    let mut at = 0;
    for k in 0..n {
        let len = end.trajectory_lengths.get(k).copied().unwrap_or(0) as usize;
        trajectories.push(
            (at..at + len)
                .map(|i| [end.trajectory_x[i], end.trajectory_y[i]])
                .collect(),
        );
        at += len;
    }
    Ok(WindowOutcome {
        positions: end.x.iter().zip(&end.y).map(|(&x, &y)| [x, y]).collect(),
        yaws: end.yaw.clone(),
        trajectories,
        arena_resets: end.arena_resets,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_end_unflattens_trajectories() {
        let end = WindowEnd {
            x: vec![1.0, 2.0],
            y: vec![3.0, 4.0],
            yaw: vec![0.1, 0.2],
            trajectory_lengths: vec![2, 1],
            trajectory_x: vec![1.0, 1.5, 2.0],
            trajectory_y: vec![3.0, 3.5, 4.0],
            ..WindowEnd::default()
        };
        let o = outcome(&end, 2).expect("valid");
        assert_eq!(o.positions, vec![[1.0, 3.0], [2.0, 4.0]]);
        assert_eq!(
            o.trajectories,
            vec![vec![[1.0, 3.0], [1.5, 3.5]], vec![[2.0, 4.0]]]
        );
        assert!(outcome(&end, 3).is_err());
        let bad = WindowEnd {
            trajectory_x: vec![1.0],
            ..end
        };
        assert!(outcome(&bad, 2).is_err());
    }

    #[test]
    fn a_window_end_with_a_pose_that_is_not_finite_is_no_outcome() {
        let end = WindowEnd {
            x: vec![1.0, f64::NAN],
            y: vec![3.0, 4.0],
            yaw: vec![0.1, 0.2],
            ..WindowEnd::default()
        };
        assert!(outcome(&end, 2).is_err());
    }
}
