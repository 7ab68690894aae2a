//! Topic lookup by ROS name, for tools that take topic names from a user
//! (the bag recorder, replay): which [`TopicSpec`] and which QoS its
//! publishers offer, from the one table of [`crate::topics`].

use ros2_client::QosProfile;

use crate::topics::{self, TopicSpec};

/// A topic of the ecosystem and the QoS its publisher offers.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// Name and type.
    pub spec: TopicSpec,
    /// The publisher's QoS.
    pub qos: QosProfile,
}

/// The per-robot topic kinds, by base name.
pub const ROBOT_TOPICS: &[&str] = &["joint_states", "direction", "joint_commands"];

/// The global topics (not per robot): `/clock`, `/arena/*`,
/// `/evolution/*`.
pub fn global_topics() -> Vec<Entry> {
    let stream = topics::stream_qos();
    let evolution = topics::evolution_qos();
    let mut all = vec![
        Entry {
            spec: topics::clock(),
            qos: stream.clone(),
        },
        Entry {
            spec: topics::arena_poses(),
            qos: stream.clone(),
        },
        Entry {
            spec: topics::arena_markers(),
            qos: stream,
        },
    ];
    for spec in [
        topics::roster(),
        topics::controllers_ready(),
        topics::window_start(),
        topics::window_end(),
        topics::eval_request(),
        topics::eval_result(),
        topics::genomes(),
        topics::matings(),
        topics::generation(),
        topics::run_config(),
    ] {
        all.push(Entry {
            spec,
            qos: evolution.clone(),
        });
    }
    all
}

/// The per-robot topic `kind` (one of [`ROBOT_TOPICS`]) of slot `k`.
pub fn robot_topic(k: usize, kind: &str) -> Option<Entry> {
    let spec = match kind {
        "joint_states" => topics::joint_states(k),
        "direction" => topics::direction(k),
        "joint_commands" => topics::joint_commands(k),
        _ => return None,
    };
    Some(Entry {
        spec,
        qos: topics::control_qos(),
    })
}

/// The batched lockstep topics (`/lockstep/states`, `/lockstep/commands`):
/// the same numbers as the per-robot topics, for the nodes themselves; not
/// recorded unless asked for.
pub fn lockstep_topics() -> Vec<Entry> {
    vec![
        Entry {
            spec: topics::lockstep_states(),
            qos: topics::control_qos(),
        },
        Entry {
            spec: topics::lockstep_commands(),
            qos: topics::lockstep_commands_qos(),
        },
    ]
}

/// The topic called `name` (e.g. `/robot_3/joint_states`, `/clock`).
pub fn lookup(name: &str) -> Option<Entry> {
    if let Some(e) = global_topics()
        .into_iter()
        .chain(lockstep_topics())
        .find(|e| e.spec.ros_name() == name)
    {
        return Some(e);
    }
    let rest = name.strip_prefix("/robot_")?;
    let (k, kind) = rest.split_once('/')?;
    // Slots are written without leading zeros or signs.
    if k.is_empty() || !k.bytes().all(|b| b.is_ascii_digit()) || (k.len() > 1 && k.starts_with('0'))
    {
        return None;
    }
    robot_topic(k.parse().ok()?, kind)
}

/// What [`lookup`] knows, for error messages.
pub fn known_names() -> String {
    let mut names: Vec<String> = global_topics()
        .iter()
        .chain(&lockstep_topics())
        .map(|e| e.spec.ros_name())
        .collect();
    names.extend(ROBOT_TOPICS.iter().map(|k| format!("/robot_<k>/{k}")));
    names.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_resolve_to_their_types() {
        let e = lookup("/robot_12/joint_commands").expect("commands");
        assert_eq!(e.spec.ros_type(), "std_msgs/msg/Float64MultiArray");
        assert_eq!(e.qos, topics::control_qos());
        assert_eq!(
            lookup("/clock").expect("clock").spec.ros_type(),
            "rosgraph_msgs/msg/Clock"
        );
        assert_eq!(
            lookup("/evolution/roster").expect("roster").qos,
            topics::evolution_qos()
        );
        for bad in [
            "/robot_/joint_states",
            "/robot_01/joint_states",
            "/robot_1/legs",
            "/nope",
            "/robot_-1/direction",
        ] {
            assert!(lookup(bad).is_none(), "{bad}");
        }
        assert_eq!(
            lookup("/lockstep/commands").expect("lockstep").qos,
            topics::lockstep_commands_qos()
        );
        for e in global_topics().into_iter().chain(lockstep_topics()) {
            assert!(
                crate::definitions::schema(&e.spec.ros_type()).is_some(),
                "{}",
                e.spec.ros_name()
            );
        }
        assert!(known_names().contains("/robot_<k>/joint_states"));
    }
}
