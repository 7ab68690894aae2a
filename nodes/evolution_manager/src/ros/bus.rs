//! The manager's [`Bus`]: its node, parameters and endpoints, the check
//! that no other manager runs on the domain, and waiting for the physics
//! node.

use std::time::{Duration, Instant};

use anyhow::Context as _;
use config::ExperimentConfig;
use msgs::{
    ControllersReady, EvalRequest, EvalResult, GenerationStatsMsg, GenomeMsg, MatingEvent, Roster,
    StringMsg, WindowEnd, WindowStart, topics,
};
use node_support::node::{publisher, spin, subscription};
use ros2_client::dds::{Context, Node, Publisher, Subscription};
use ros2_client::{NodeName, ParameterValue};

pub use node_support::DdsSettings;

use super::{ReplyLimit, Settings};

/// How long a starting manager looks for another one on its domain.
pub(super) const CLASH_WAIT: Duration = Duration::from_millis(1000);

/// Every endpoint of the manager: the engine's two ports over DDS.
pub struct Bus {
    pub(super) node: Node,
    pub(super) roster: Publisher<Roster>,
    pub(super) window_start: Publisher<WindowStart>,
    pub(super) eval_request: Publisher<EvalRequest>,
    pub(super) genomes: Publisher<GenomeMsg>,
    pub(super) matings: Publisher<MatingEvent>,
    pub(super) generation: Publisher<GenerationStatsMsg>,
    /// `/evolution/config`: the run's `config.yaml` (its provenance header
    /// and the config), sent once at start and kept (transient local) for
    /// late joiners such as a bag recorder.
    pub(super) run_config: Publisher<StringMsg>,
    pub(super) ready: Subscription<ControllersReady>,
    pub(super) window_end: Subscription<WindowEnd>,
    pub(super) eval_result: Subscription<EvalResult>,
    pub(super) settings: Settings,
    pub(super) reply_limit: ReplyLimit,
    pub(super) window_s: f64,
    pub(super) eval_s: f64,
    /// The config's external slots: no controller process answers for
    /// them, so the window does not wait for their ControllersReady (the
    /// physics node waits for their own endpoints instead).
    pub(super) external: Vec<usize>,
    /// Unique per manager process, so window sequence numbers of a resumed
    /// run never repeat ones a long-lived physics node already ran.
    pub(super) nonce: u64,
    pub(super) next_request: u64,
    pub(super) next_window: u64,
    /// Samples dropped because they did not deserialize, per topic
    /// (well-formed ones of other requests or windows are ignored, as
    /// transient local redelivers old ones); the total goes out with every
    /// generation.
    pub(super) bad: node_support::Drops,
    /// The run's physics node, the participant publishing
    /// `/lockstep/states`: replies from anyone else are foreign.
    pub(super) physics: node_support::RunPeer,
    /// Which participant hosts which node: a `ControllersReady` of
    /// process p is taken only from the one hosting
    /// `/controller_process_<p>`.
    pub(super) graph: node_support::NodeGraph,
    /// `OUT/faults.jsonl`, once the run's folder is known.
    pub(super) faults: Option<std::path::PathBuf>,
    /// The last window's `(timeouts, dropped)`, reported with its
    /// generation's statistics.
    pub(super) window_faults: (u64, u64),
    /// What `bad` held when the last statistics went out, so each
    /// generation reports its own drops.
    pub(super) reported: node_support::DropCounts,
    /// Last: fields drop in order, and the endpoints must go before the
    /// DDS participant they live in.
    pub(super) context: Context,
}

impl Bus {
    /// Join DDS (`dds`: domain, localhost-only) with the manager node and
    /// its endpoints.
    pub fn new(
        config: &ExperimentConfig,
        settings: &Settings,
        dds: DdsSettings,
    ) -> anyhow::Result<Self> {
        let context = node_support::make_context(dds)?;
        // Only a manager publishes /evolution/roster (a bag replay too:
        // replay into another domain): two would drive one physics node
        // with two runs' windows.
        node_support::refuse_a_second(
            &context,
            &topics::roster(),
            CLASH_WAIT,
            dds.domain_id,
            "evolution manager",
            "would drive its physics node too",
        )?;
        let params: Vec<node_support::ReadOnly> = vec![
            (
                "seed",
                ParameterValue::Integer(config.seed as i64),
                "the run's seed: every random choice flows from it",
            ),
            (
                "generations",
                ParameterValue::Integer(config.generations as i64),
                "generations the run is planned for",
            ),
            (
                "population",
                ParameterValue::Integer(config.population.initial as i64),
                "robots the run starts with",
            ),
            (
                "processes",
                ParameterValue::Integer(settings.processes as i64),
                "controller processes the slots are spread over",
            ),
            (
                "experiment",
                ParameterValue::String(config.name.clone()),
                "the config's experiment name",
            ),
        ];
        let options = node_support::read_only_options(
            params,
            "it reports the run's config, fixed when the run started (records in its output \
             folder)",
            &crate::cli::ROS_ARGS,
        );
        let mut node = context
            .new_node(
                {
                    let (ns, name) = node_support::ros_args::node_name("evolution_manager");
                    NodeName::new(&ns, &name).context("node name")?
                },
                options,
            )
            .map_err(|e| anyhow::anyhow!("creating the evolution_manager node: {e:?}"))?;
        let q = topics::evolution_qos();
        let run_config = publisher(&mut node, &topics::run_config(), &q)?;
        let graph = node_support::NodeGraph::new(&context, &mut node)?;
        let bus = Self {
            roster: publisher(&mut node, &topics::roster(), &q)?,
            window_start: publisher(&mut node, &topics::window_start(), &q)?,
            eval_request: publisher(&mut node, &topics::eval_request(), &q)?,
            genomes: publisher(&mut node, &topics::genomes(), &q)?,
            matings: publisher(&mut node, &topics::matings(), &q)?,
            generation: publisher(&mut node, &topics::generation(), &q)?,
            run_config,
            ready: subscription(&mut node, &topics::controllers_ready(), &q)?,
            window_end: subscription(&mut node, &topics::window_end(), &q)?,
            eval_result: subscription(&mut node, &topics::eval_result(), &q)?,
            settings: settings.clone(),
            reply_limit: settings
                .reply_timeout
                .map_or(ReplyLimit::Scaled, ReplyLimit::Fixed),
            window_s: config.window.duration_s,
            eval_s: config.evaluation.duration_s,
            external: config.slots.external.clone(),
            nonce: (std::process::id() as u64) << 32
                ^ std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_secs() & 0xffff_ffff),
            next_request: 0,
            next_window: 0,
            bad: node_support::Drops::default(),
            physics: node_support::RunPeer::new("physics node", &topics::lockstep_states()),
            graph,
            faults: None,
            window_faults: (0, 0),
            reported: node_support::DropCounts::default(),
            context,
            node,
        };
        Ok(bus)
    }

    /// Wait until the physics node's endpoints matched ours.
    pub fn wait_for_physics(&self) -> anyhow::Result<()> {
        let deadline = Instant::now() + self.settings.physics_timeout;
        loop {
            let matched = self.eval_request.get_subscription_count(&self.node) > 0
                && self.eval_result.get_publisher_count(&self.node) > 0
                && self.window_end.get_publisher_count(&self.node) > 0;
            if matched {
                return Ok(());
            }
            anyhow::ensure!(
                Instant::now() < deadline,
                "no physics_node answered within {:?} (is it running, on the same ROS_DOMAIN_ID?)",
                self.settings.physics_timeout
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Publishes the run's config on `/evolution/config` as the run's
    /// `config.yaml` holds it: under `provenance`'s header, when there is one.
    pub fn publish_config(
        &self,
        config: &ExperimentConfig,
        provenance: Option<&record::Provenance>,
    ) -> anyhow::Result<()> {
        let yaml = config::to_yaml(config);
        let data = provenance.map_or_else(|| yaml.clone(), |p| p.header_on(&yaml));
        self.run_config
            .publish(StringMsg { data })
            .map_err(|e| anyhow::anyhow!("publishing /evolution/config: {e:?}"))
    }

    /// Run the node's spinner (parameter services, graph) on a thread.
    pub fn spin(&mut self) -> anyhow::Result<()> {
        spin(&mut self.node)?;
        Ok(())
    }
}
