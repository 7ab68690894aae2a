//! Small helpers every node uses: endpoints from a [`TopicSpec`], and a
//! spinner thread per node (parameter services, ROS graph updates).

use ros2_client::QosProfile;
use ros2_client::dds::{Node, Publisher, Subscription};
use serde::Serialize;
use serde::de::DeserializeOwned;

use msgs::topics::TopicSpec;

/// An endpoint could not be created.
#[derive(Debug, thiserror::Error)]
#[error("creating {what} on {topic}: {message}")]
pub struct EndpointError {
    /// "publisher", "subscription", "spinner".
    pub what: &'static str,
    /// The ROS topic name.
    pub topic: String,
    /// What ros2-client said.
    pub message: String,
}

fn err(what: &'static str, spec: &TopicSpec, e: impl std::fmt::Debug) -> EndpointError {
    EndpointError {
        what,
        topic: spec.ros_name(),
        message: format!("{e:?}"),
    }
}

/// The ros2-client name of `spec`'s topic after the process's topic
/// remaps (`--ros-args -r FROM:=TO`, [`crate::ros_args`]).
fn topic_name(what: &'static str, spec: &TopicSpec) -> Result<ros2_client::Name, EndpointError> {
    let own = spec.ros_name();
    let remapped = crate::ros_args::topic(&own);
    if remapped == own {
        return spec.name().map_err(|e| err(what, spec, e));
    }
    let (ns, base) = remapped.rsplit_once('/').unwrap_or(("", &remapped));
    let ns = if ns.is_empty() { "/" } else { ns };
    ros2_client::Name::new(ns, base).map_err(|e| err(what, spec, e))
}

/// A publisher of `M` on `spec` (remapped) with `qos`.
pub fn publisher<M: Serialize>(
    node: &mut Node,
    spec: &TopicSpec,
    qos: &QosProfile,
) -> Result<Publisher<M>, EndpointError> {
    let name = topic_name("publisher", spec)?;
    let topic = node
        .create_topic(&name, spec.message_type(), qos)
        .map_err(|e| err("publisher", spec, e))?;
    node.create_publisher::<M>(&topic, Some(qos.clone()))
        .map_err(|e| err("publisher", spec, e))
}

/// A subscription to `M` on `spec` (remapped) with `qos`.
pub fn subscription<M: 'static + DeserializeOwned>(
    node: &mut Node,
    spec: &TopicSpec,
    qos: &QosProfile,
) -> Result<Subscription<M>, EndpointError> {
    let name = topic_name("subscription", spec)?;
    let topic = node
        .create_topic(&name, spec.message_type(), qos)
        .map_err(|e| err("subscription", spec, e))?;
    node.create_subscription::<M>(&topic, Some(qos.clone()))
        .map_err(|e| err("subscription", spec, e))
}

/// Run `node`'s spinner (parameter services, graph events) on a thread of
/// its own for the rest of the process.
pub fn spin(node: &mut Node) -> Result<std::thread::JoinHandle<()>, EndpointError> {
    let spinner = node.spinner().map_err(|e| EndpointError {
        what: "spinner",
        topic: node.fully_qualified_name(),
        message: format!("{e:?}"),
    })?;
    Ok(std::thread::spawn(move || {
        if let Err(e) = futures::executor::block_on(spinner.spin()) {
            tracing::warn!(error = ?e, "node spinner stopped");
        }
    }))
}
