//! What every ROS 2 node of the ecosystem needs besides its messages, once:
//! the DDS context from the ROS 2 environment (`ROS_DOMAIN_ID`,
//! localhost-only discovery), endpoints from a topic spec and a spinner
//! thread, the log setup, the watch that stops a node whose parent died,
//! rate-limited log lines, the SIGINT/SIGTERM stop flag, the check that no
//! other node of a kind runs on the domain, who a node takes a run's
//! messages from (`peers`), which participant hosts which node (`graph`), read-only parameters,
//! the ROS 2 arguments (`--ros-args`, `ros_args`) and the end of a run
//! seen from a host without its manager (`RunEnd`) and the DDS Security of
//! the ROS 2 environment (`security`: each node's SROS2 enclave). The
//! messages, topic names and QoS themselves are the `msgs` crate's.

mod context;
mod domain;
mod drops;
pub mod graph;
mod logging;
pub mod node;
mod orphan;
mod params;
pub mod peers;
mod rate_limit;
pub mod ros_args;
mod run_end;
pub mod security;
mod signals;

pub use context::{ContextError, DdsSettings, make_context};
pub use domain::{dds_topic_name, refuse_a_second};
pub use drops::{DropCounts, Drops, TopicDrops};
pub use graph::NodeGraph;
pub use logging::{BENCH_NODE_FILTER, DEFAULT_FILTER, init_logging};
pub use orphan::exit_when_orphaned;
pub use params::{ReadOnly, read_only, read_only_options};
pub use peers::{Admit, RunPeer};
pub use rate_limit::RateLimit;
pub use run_end::{Ended, RunEnd};
pub use security::Security;
pub use signals::stop_on_signals;
