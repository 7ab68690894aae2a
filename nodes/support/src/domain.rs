//! One node of a kind per DDS domain: a node that would corrupt another
//! run when doubled (the physics node, the evolution manager) looks for a
//! publisher of the topic only its kind publishes before it creates any
//! endpoint of its own, and refuses to start when it finds one.

use std::time::{Duration, Instant};

use msgs::topics::TopicSpec;
use ros2_client::Context;

/// `rt/<ros name>`: the DDS topic name of a ROS topic, after the process's
/// topic remaps (`--ros-args -r`), as its endpoints are named: what
/// discovery is searched for (the run's peers, slot owners, a second node
/// of a kind) is then the topic the endpoints really use.
pub fn dds_topic_name(topic: &TopicSpec) -> String {
    format!("rt{}", crate::ros_args::topic(&topic.ros_name()))
}

/// Fails when a publisher of `topic` is discovered on the domain within
/// `wait`: another `kind` (e.g. "physics node") runs there, and a second
/// one would `harm` (what doubling does, for the message). Two started
/// within `wait` of each other can both miss the other.
pub fn refuse_a_second(
    context: &Context,
    topic: &TopicSpec,
    wait: Duration,
    domain: u16,
    kind: &str,
    harm: &str,
) -> anyhow::Result<()> {
    let name = dds_topic_name(topic);
    let t0 = Instant::now();
    loop {
        if let Some(w) = context
            .domain_participant()
            .discovered_writers()
            .into_iter()
            .find(|w| w.publication_topic_data.topic_name == name)
        {
            anyhow::bail!(
                "another {kind} already runs on ROS_DOMAIN_ID={domain} (a publisher of {} was \
                 discovered, participant {:?}): refusing to start a second one, which {harm}; \
                 stop the other one or choose another ROS_DOMAIN_ID",
                topic.ros_name(),
                w.writer_proxy.remote_writer_guid.prefix
            );
        }
        if t0.elapsed() >= wait {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}
