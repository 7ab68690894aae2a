//! The end of the run, for a node on a host without the manager
//! (`--until-run-end`): the run's manager publishes its outcome in the
//! last `/evolution/generation` sample; a node that sees it stops.

use msgs::{GenerationStatsMsg, topics};
use ros2_client::{Context, Node, Subscription};

use crate::peers::{Admit, RunPeer};

/// How long a node stays after it saw the outcome, so that its
/// acknowledgement reaches the manager.
const ACK_LINGER: std::time::Duration = std::time::Duration::from_millis(400);

/// Reads `/evolution/generation` from the run's manager.
pub struct RunEnd {
    generation: Subscription<GenerationStatsMsg>,
    manager: RunPeer,
}

impl RunEnd {
    /// Subscribe on `node`.
    pub fn new(node: &mut Node) -> anyhow::Result<Self> {
        Ok(Self {
            generation: crate::node::subscription(
                node,
                &topics::generation(),
                &topics::evolution_qos(),
            )?,
            manager: RunPeer::new("evolution manager", &topics::roster()),
        })
    }

    /// The run's outcome (`completed`, `extinct`, `exploded`) once its
    /// manager published it; samples of any other participant, and
    /// samples that do not deserialize, are skipped.
    pub fn outcome(&mut self, context: &Context) -> Option<String> {
        // Bounded: a flood cannot hold the caller's loop here.
        for _ in 0..256 {
            match self.generation.take() {
                Ok(Some((g, info))) => {
                    let ours = matches!(
                        self.manager.admit(context, info.publisher_gid()),
                        Admit::Known | Admit::New
                    );
                    if ours && !g.outcome.is_empty() {
                        // The manager waits for every reader's
                        // acknowledgement of its last sample, which goes
                        // out with the writer's next heartbeat (every
                        // 100 ms): stay that long before stopping.
                        std::thread::sleep(ACK_LINGER);
                        return Some(g.outcome);
                    }
                }
                Ok(None) => return None,
                Err(e) => tracing::debug!(error = %e, "a bad /evolution/generation sample"),
            }
        }
        None
    }
}
