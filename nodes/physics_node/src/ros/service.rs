//! Serving the evolution manager: rosters and window starts in, window
//! ends out; evaluation requests answered with isolated evaluations; bad
//! samples counted per topic.

use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use evolution::{EngineError, Evaluate, PortError};
use msgs::topics::{self, evolution_qos};
use msgs::{EvalRequest, EvalResult, Roster, WindowEnd, WindowStart};
use neat::Genome;
use node_support::peers::{self, Participant};
use node_support::{Admit, RunPeer};
use ros2_client::{Context, Gid, Node, Publisher, Subscription};
use runner::{LocalEvaluator, WindowRunner};
use tracing::{debug, error, info, warn};

use crate::Settings;
use crate::protocol::{Gate, ParsedRoster, RequestIds, WindowGate, parse_eval_request, window_end};
use node_support::Drops;

use super::control::Lockstep;

/// How long the idle serving loop sleeps between looks at its topics.
const IDLE: Duration = Duration::from_millis(2);
use super::endpoints::Physics;

/// The evolution topics of the serving loop.
pub(super) struct EvolutionTopics {
    pub(super) roster: Subscription<Roster>,
    pub(super) window_start: Subscription<WindowStart>,
    pub(super) eval_request: Subscription<EvalRequest>,
    /// Read to learn which requests are answered already (transient local
    /// hands a restarted node old requests).
    pub(super) eval_seen: Subscription<EvalResult>,
    pub(super) window_end: Publisher<WindowEnd>,
    pub(super) eval_result: Publisher<EvalResult>,
}

impl EvolutionTopics {
    pub(super) fn new(node: &mut Node) -> anyhow::Result<Self> {
        let q = evolution_qos();
        Ok(Self {
            roster: node_support::node::subscription(node, &topics::roster(), &q)?,
            window_start: node_support::node::subscription(node, &topics::window_start(), &q)?,
            eval_request: node_support::node::subscription(node, &topics::eval_request(), &q)?,
            eval_seen: node_support::node::subscription(node, &topics::eval_result(), &q)?,
            window_end: node_support::node::publisher(node, &topics::window_end(), &q)?,
            eval_result: node_support::node::publisher(node, &topics::eval_result(), &q)?,
        })
    }
}

/// Every message waiting on `sub` that `from` admits; samples that do not
/// deserialize are counted in `bad` and skipped (each one is consumed by
/// the take that fails, so the next take goes on with the next sample),
/// as are those of a writer `from` does not admit.
pub(super) fn take_all<M: 'static + serde::de::DeserializeOwned>(
    sub: &Subscription<M>,
    topic: &'static str,
    bad: &mut Drops,
    from: &mut Senders<'_>,
) -> Vec<M> {
    let mut out = Vec::new();
    // Bounded: a flood cannot hold the serving loop here for ever.
    for _ in 0..4096 {
        match sub.take() {
            Ok(Some((m, info))) => match from.admit(info.publisher_gid()) {
                Ok(()) => out.push(m),
                Err(who) => bad.foreign(topic, &who, from.expected()),
            },
            Ok(None) => break,
            Err(e) => bad.bad(topic, &e),
        }
    }
    out
}

/// Whose samples the serving loop takes: the run's manager's, or (of the
/// results on `/evolution/eval_result`) this node's own.
pub(super) enum Senders<'a> {
    Manager {
        context: &'a Context,
        peer: &'a mut RunPeer,
        /// Set when the manager is one first heard of now.
        renewed: &'a mut bool,
    },
    Own(Participant),
}

impl Senders<'_> {
    /// Ok for a sample of `writer` to take, else who wrote it.
    fn admit(&mut self, writer: Gid) -> Result<(), String> {
        match self {
            Senders::Manager {
                context,
                peer,
                renewed,
            } => match peer.admit(context, writer) {
                Admit::Known | Admit::Unclaimed => Ok(()),
                Admit::New => {
                    **renewed = true;
                    Ok(())
                }
                Admit::Foreign => Err(peers::hex(&peers::participant_of(writer))),
            },
            Senders::Own(own) => {
                let who = peers::participant_of(writer);
                if who == *own {
                    Ok(())
                } else {
                    Err(peers::hex(&who))
                }
            }
        }
    }

    fn expected(&self) -> &'static str {
        match self {
            Senders::Manager { .. } => "evolution manager",
            Senders::Own(_) => "physics node",
        }
    }
}

/// Request ids whose results on `/evolution/eval_result` are kept until
/// their request comes, and results kept per id.
const SEEN_IDS: usize = 4096;
const SEEN_PER_ID: usize = 8;

/// Serve the manager: evaluations and windows, until `stop`.
pub(super) fn serve(
    context: &Context,
    physics: &mut Physics,
    runner: &mut WindowRunner,
    settings: &Settings,
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    let config = &settings.config;
    let mut evaluator =
        LocalEvaluator::new(config, config.threads).context("building the evaluator")?;
    let evo = EvolutionTopics::new(&mut physics.node)?;
    physics.owners = Some(super::owners::SlotOwners::new(context, &mut physics.node)?);
    let mut answered: HashSet<u64> = HashSet::new();
    // The results seen on the topic per request id, until its request.
    let mut seen: HashMap<u64, Vec<EvalResult>> = HashMap::new();
    let mut gate = WindowGate::default();
    let mut requests = RequestIds::default();
    let mut bad = Drops::default();
    // The run's manager: the participant publishing its rosters.
    let mut manager = RunPeer::new("evolution manager", &topics::roster());
    let mut run_end = if settings.until_run_end {
        Some(node_support::RunEnd::new(&mut physics.node)?)
    } else {
        None
    };
    let own = peers::own_participant(context);
    let lockstep = Lockstep {
        rules: settings.rules,
        match_timeout: settings.match_timeout,
        await_observers: settings.await_observers.clone(),
        only_attended: false,
        drop_stale: true,
        mode: settings.lockstep,
    };
    info!(
        config = %settings.config_path,
        timeout_ms = settings.rules.timeout.as_millis() as u64,
        policy = settings.rules.policy.name(),
        lockstep = %settings.lockstep,
        external_slots = ?config.slots.external,
        evaluation_threads = evaluator.threads(),
        actuation_delay_steps = config.window.actuation_delay_steps,
        "serving evaluations and windows"
    );
    while !stop.load(Ordering::Relaxed) {
        let mut busy = false;
        for r in take_all(
            &evo.eval_seen,
            "/evolution/eval_result",
            &mut bad,
            &mut Senders::Own(own),
        ) {
            // Bounded: results for ids no request comes for cannot pile up.
            if seen.len() >= SEEN_IDS && !seen.contains_key(&r.request_id) {
                seen.clear();
            }
            let results = seen.entry(r.request_id).or_default();
            if results.len() < SEEN_PER_ID {
                results.push(r);
            }
        }
        let mut renewed = false;
        let mut from = Senders::Manager {
            context,
            peer: &mut manager,
            renewed: &mut renewed,
        };
        let reqs = take_all(
            &evo.eval_request,
            "/evolution/eval_request",
            &mut bad,
            &mut from,
        );
        let rosters = take_all(&evo.roster, "/evolution/roster", &mut bad, &mut from);
        let starts = take_all(
            &evo.window_start,
            "/evolution/window_start",
            &mut bad,
            &mut from,
        );
        if renewed {
            // A new manager: the ids of the one before mean nothing now.
            answered.clear();
            gate = WindowGate::default();
            requests = RequestIds::default();
        }
        for req in reqs {
            busy = true;
            if let Err(why) = requests.check(req.request_id) {
                bad.bad("/evolution/eval_request", &why);
                continue;
            }
            // Answered already: by this node, or by a result on the topic
            // that has the shape of an answer to it (another one is no
            // answer, and the request is served).
            let by_result = seen.get(&req.request_id).is_some_and(|results| {
                results
                    .iter()
                    .any(|r| r.check_answer(req.genomes.len()).is_ok())
            });
            seen.remove(&req.request_id);
            if !answered.insert(req.request_id) || by_result {
                debug!(request = req.request_id, "request answered already");
                continue;
            }
            let result = evaluate(&mut evaluator, &req);
            if !result.error.is_empty() {
                bad.bad("/evolution/eval_request", &result.error);
            }
            if let Err(e) = evo.eval_result.publish(result) {
                error!(request = req.request_id, error = %e, "publishing the eval result");
            }
        }
        for roster in rosters {
            busy = true;
            let seq = roster.window_seq;
            if (roster.duration_s - config.window.duration_s).abs() > 1e-9 {
                warn!(
                    window = seq,
                    roster_s = roster.duration_s,
                    config_s = config.window.duration_s,
                    "roster window length differs from the config's: running the config's"
                );
            }
            match ParsedRoster::parse(roster, config.population.max) {
                Ok(parsed) => {
                    let n = parsed.len();
                    match gate.roster(parsed) {
                        Gate::Stale => bad.stale("/evolution/roster", seq),
                        Gate::Ahead(next) => bad.bad(
                            "/evolution/roster",
                            &format!("window {seq} is ahead of the next one expected ({next})"),
                        ),
                        Gate::Accepted => {
                            info!(window = seq, robots = n, "roster stored");
                            // Endpoints now, so they match while controllers
                            // get ready (a failure here fails the window,
                            // reported in its WindowEnd).
                            if let Err(e) = physics.ensure_slots(n) {
                                error!(window = seq, "creating slot endpoints: {e:#}");
                            }
                        }
                    }
                }
                Err(e) => bad.bad("/evolution/roster", &format!("window {seq}: {e}")),
            }
        }
        for start in starts {
            busy = true;
            match gate.start(start.window_seq) {
                Gate::Stale => bad.stale("/evolution/window_start", start.window_seq),
                Gate::Ahead(next) => bad.bad(
                    "/evolution/window_start",
                    &format!(
                        "window {} is ahead of the next one expected ({next})",
                        start.window_seq
                    ),
                ),
                Gate::Accepted => {}
            }
        }
        if let Some(parsed) = gate.take_ready() {
            busy = true;
            let end = serve_window(physics, runner, settings, lockstep.clone(), parsed, stop);
            info!(
                    window = end.window_seq,
                    bad_samples = bad.total(),
                    per_topic = ?bad.bad_per_topic(),
                    foreign = bad.foreign_total(),
            foreign_per_topic = ?bad.foreign_per_topic(),
                    stale = ?bad.stale_per_topic(),
                    "bad samples on the evolution topics so far"
                );
            if let Err(e) = evo.window_end.publish(end) {
                error!(error = %e, "publishing the window end");
            }
        }
        match run_end.as_mut().and_then(|r| r.ended(context)) {
            Some(node_support::Ended::Outcome(outcome)) => {
                info!(%outcome, "the run ended: stopping (--until-run-end)");
                break;
            }
            Some(node_support::Ended::ManagerGone) => anyhow::bail!(
                "the run's evolution manager is gone without the run's outcome (--until-run-end): \
                 stopping; resume the run on the manager's host and start this host again"
            ),
            None => {}
        }
        if !busy {
            std::thread::sleep(IDLE);
        }
    }
    info!(
        bad_samples = bad.total(),
        per_topic = ?bad.bad_per_topic(),
        foreign = bad.foreign_total(),
        foreign_per_topic = ?bad.foreign_per_topic(),
        stale = ?bad.stale_per_topic(),
        "stopped"
    );
    Ok(())
}

pub(super) fn evaluate(evaluator: &mut LocalEvaluator, req: &EvalRequest) -> EvalResult {
    let t0 = Instant::now();
    let outcome = parse_eval_request(req).and_then(|(genomes, purpose)| {
        let refs: Vec<&Genome> = genomes.iter().collect();
        evaluator
            .evaluate(&refs, purpose)
            .map_err(|e| format!("request {}: {e}", req.request_id))
    });
    match outcome {
        Ok(fitness) => {
            info!(
                request = req.request_id,
                purpose = req.purpose,
                genomes = fitness.len(),
                s = t0.elapsed().as_secs_f64(),
                "evaluated"
            );
            EvalResult {
                request_id: req.request_id,
                fitness,
                error: String::new(),
            }
        }
        Err(e) => {
            warn!(request = req.request_id, "evaluation refused: {e}");
            EvalResult {
                request_id: req.request_id,
                fitness: Vec::new(),
                error: e,
            }
        }
    }
}

/// Run the window of a ready roster and say how it ended (a failed window
/// is reported in its `WindowEnd`, not an error of the node).
fn serve_window(
    physics: &mut Physics,
    runner: &mut WindowRunner,
    settings: &Settings,
    lockstep: Lockstep,
    parsed: &ParsedRoster,
    stop: &AtomicBool,
) -> WindowEnd {
    let r = &parsed.roster;
    info!(
        window = r.window_seq,
        generation = r.generation,
        robots = parsed.len(),
        "window start"
    );
    let wall = Instant::now();
    let spec = parsed.spec();
    let (result, counters) =
        physics.run_window(runner, &spec, &settings.config, lockstep, false, stop);
    // A stop asked for is no failure of the window: the node is ending.
    if let Err(EngineError::Port(PortError::Interrupted)) = &result {
        info!(window = r.window_seq, "window stopped by a signal");
        return crate::protocol::window_failed(r, &counters, PortError::Interrupted.to_string());
    }
    let end = result
        .map_err(|e| e.to_string())
        .and_then(|outcome| window_end(r, &outcome, &counters));
    let wall_s = wall.elapsed().as_secs_f64();
    let steps = runner.last_steps;
    match end {
        Ok(end) => {
            info!(
                window = r.window_seq,
                generation = r.generation,
                robots = parsed.len(),
                steps,
                wall_s,
                steps_per_s = steps as f64 / wall_s.max(1e-9),
                timeouts = counters.timeouts,
                holds = counters.holds,
                dropped = counters.dropped,
                foreign_commands = counters.foreign,
                stale = counters.stale,
                "window end"
            );
            end
        }
        Err(e) => {
            error!(window = r.window_seq, "window failed: {e}");
            crate::protocol::window_failed(r, &counters, e)
        }
    }
}
