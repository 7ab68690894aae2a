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
mod owners;
mod parameters;
mod port;
mod service;
mod viewer;

use demo::run_demo;
use endpoints::Physics;
use parameters::node_options;
use service::serve;

use std::sync::atomic::AtomicBool;

use anyhow::Context as _;
use msgs::topics::{self};
use ros2_client::NodeName;
use runner::WindowRunner;
use tracing::info;

use crate::Settings;

/// Start DDS and the node, then serve the manager (or run the demo) until
/// `stop` is set.
pub fn run(settings: &Settings, stop: &AtomicBool) -> anyhow::Result<()> {
    let dds = node_support::DdsSettings::from_env()?;
    let context = node_support::make_context(dds)?;
    // Only a physics node publishes /lockstep/states: two arenas on one
    // domain would take each other's rosters, commands and evaluation
    // requests and corrupt both runs.
    node_support::refuse_a_second(
        &context,
        &topics::lockstep_states(),
        settings.clash_wait,
        dds.domain_id,
        "physics node",
        "would corrupt both runs",
    )?;
    let mut node = context
        .new_node(
            {
                let (ns, name) = node_support::ros_args::node_name("physics");
                NodeName::new(&ns, &name).context("node name")?
            },
            node_options(settings),
        )
        .map_err(|e| anyhow::anyhow!("creating node /physics: {e:?}"))?;
    let _spinner = node_support::node::spin(&mut node)?;
    info!(
        domain = dds.domain_id,
        localhost_only = dds.localhost_only,
        "node /physics up"
    );
    let mut physics = Physics::new(node)?;
    let mut runner = WindowRunner::new(&settings.config).context("building the arena")?;
    match settings.demo {
        Some(demo) => run_demo(&mut physics, &mut runner, settings, demo, stop),
        None => serve(&context, &mut physics, &mut runner, settings, stop),
    }
}
