//! Everything of the physics node that touches DDS (ros2-client), one
//! concern a file: the node `/physics` and its start (this file, which also
//! refuses a second physics node on the domain), its endpoints
//! (`endpoints.rs`), the lockstep control of a window (`control.rs`, its
//! `ControlPort` in `port.rs`), the viewer topics and one window under that
//! control (`viewer.rs`), its read-only parameters (`parameters.rs`), the
//! demo mode (`demo.rs`) and the serving loop of the manager's evaluations
//! and windows (`service.rs`). Slots are served over the batched topics
//! `/lockstep/states` and `/lockstep/commands` or, with `--lockstep
//! per-robot` and for the config's external slots, over their own topics
//! (commands stamped with the step they answer). The command
//! classification and every other decision that needs no DDS is
//! transport-free, in `lockstep.rs` and `protocol.rs`.

mod control;
mod demo;
mod endpoints;
mod parameters;
mod port;
mod service;
mod viewer;

use demo::run_demo;
use endpoints::Physics;
use parameters::node_options;
use service::serve;

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use msgs::topics::{self};
use ros2_client::NodeName;
use runner::WindowRunner;
use tracing::info;

use crate::Settings;

/// Start DDS and the node, then serve the manager (or run the demo) until
/// `stop` is set.
pub fn run(settings: &Settings, stop: &AtomicBool) -> anyhow::Result<()> {
    let dds = msgs::DdsSettings::from_env()?;
    let context = msgs::make_context(dds)?;
    refuse_a_second_physics(&context, settings.clash_wait, dds.domain_id)?;
    let mut node = context
        .new_node(
            NodeName::new("/", "physics").context("node name")?,
            node_options(settings),
        )
        .map_err(|e| anyhow::anyhow!("creating node /physics: {e:?}"))?;
    let _spinner = msgs::node::spin(&mut node)?;
    info!(
        domain = dds.domain_id,
        localhost_only = dds.localhost_only,
        "node /physics up"
    );
    let mut physics = Physics::new(node)?;
    let mut runner = WindowRunner::new(&settings.config).context("building the arena")?;
    match settings.demo {
        Some(demo) => run_demo(&mut physics, &mut runner, settings, demo, stop),
        None => serve(&mut physics, &mut runner, settings, stop),
    }
}

/// Fails when another physics node runs on this DDS domain: one that
/// publishes `/lockstep/states` (only a physics node does) is looked for
/// during `wait`, before this node creates any endpoint. Two arenas on one
/// domain would take each other's rosters, commands and evaluation
/// requests and corrupt both runs; refusing is the only safe answer.
/// (Two started within `wait` of each other can both miss the other.)
fn refuse_a_second_physics(
    context: &ros2_client::Context,
    wait: Duration,
    domain: u16,
) -> anyhow::Result<()> {
    let states = format!("rt{}", topics::lockstep_states().ros_name());
    let t0 = Instant::now();
    loop {
        if let Some(w) = context
            .domain_participant()
            .discovered_writers()
            .into_iter()
            .find(|w| w.publication_topic_data.topic_name == states)
        {
            anyhow::bail!(
                "another physics node already runs on ROS_DOMAIN_ID={domain} (a publisher of \
                 {} was discovered, participant {:?}): refusing to start a second one, which \
                 would corrupt both runs; stop the other ecosystem or choose another ROS_DOMAIN_ID",
                topics::lockstep_states().ros_name(),
                w.writer_proxy.remote_writer_guid.prefix
            );
        }
        if t0.elapsed() >= wait {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}
