//! Shared by the tests that start the real `physics_node` binary: the
//! child process (killed when dropped, whatever the test does), a demo-mode
//! start, and a ROS 2 client node on the same domain.

// Each test file uses its own subset of these helpers.
#![allow(dead_code)]

use std::process::{Child, Command, Stdio};

use node_support::DdsSettings;
use ros2_client::dds::{Context, Node};
use ros2_client::{NodeName, NodeOptions};

/// A child process killed and reaped on drop: no node outlives its test
/// (after SIGKILL the reaping wait returns at once).
pub struct Killed(pub Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `physics_node` with `args` (e.g. the demo options) on `domain`,
/// localhost-only, its log on the test's stderr; first checks that only
/// `lo` is up.
pub fn start(domain: u16, args: &[&str]) -> Killed {
    crate::e2e::require_loopback_only();
    let child = Command::new(crate::e2e::bin_dir(&["physics_node"]).join("physics_node"))
        .args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("RUST_LOG", "info,rustdds=error,ros2_client=error")
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start physics_node");
    Killed(child)
}

/// A test's own ROS 2 node `/<name>` on `domain` (no rosout), with its
/// spinner running. Keep the context alive as long as the node. First
/// checks that only `lo` is up.
pub fn client(domain: u16, name: &str, options: NodeOptions) -> (Context, Node) {
    crate::e2e::require_loopback_only();
    let context = node_support::make_context(DdsSettings::localhost(domain)).expect("DDS context");
    let mut node = context
        .new_node(
            NodeName::new("/", name).expect("name"),
            options.enable_rosout(false),
        )
        .expect("node");
    node_support::node::spin(&mut node).expect("spinner");
    (context, node)
}
