//! The QoS profile of a recorded topic, in the YAML layout rosbag2 (Jazzy,
//! metadata version 9) writes: in `metadata.yaml` as a list under
//! `offered_qos_profiles`, and in each MCAP channel's metadata as the same
//! list dumped to a YAML string.

use serde::{Deserialize, Serialize};

/// History kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum History {
    /// Keep the last `depth` samples.
    KeepLast,
    /// Keep every sample.
    KeepAll,
    /// The middleware's default.
    SystemDefault,
    /// Not known (a peer that did not say).
    Unknown,
}

/// Reliability kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reliability {
    /// Lost samples are repaired.
    Reliable,
    /// Lost samples stay lost.
    BestEffort,
    /// The middleware's default.
    SystemDefault,
    /// Not known.
    Unknown,
}

/// Durability kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Durability {
    /// Late joiners get nothing old.
    Volatile,
    /// Late joiners get the writer's history.
    TransientLocal,
    /// The middleware's default.
    SystemDefault,
    /// Not known.
    Unknown,
}

/// Liveliness kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Liveliness {
    /// Asserted by the middleware.
    Automatic,
    /// Asserted per topic by the application.
    ManualByTopic,
    /// The middleware's default.
    SystemDefault,
    /// Not known.
    Unknown,
}

/// A duration as rosbag2 writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosTime {
    /// Seconds.
    pub sec: i64,
    /// Nanoseconds.
    pub nsec: u64,
}

impl QosTime {
    /// `RMW_DURATION_INFINITE` as rosbag2 Jazzy writes it.
    pub const INFINITE: QosTime = QosTime {
        sec: 9_223_372_036,
        nsec: 854_775_807,
    };
}

/// One offered QoS profile.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Qos {
    /// History kind.
    pub history: History,
    /// History depth (for keep last).
    pub depth: u32,
    /// Reliability.
    pub reliability: Reliability,
    /// Durability.
    pub durability: Durability,
    /// Deadline.
    pub deadline: QosTime,
    /// Lifespan.
    pub lifespan: QosTime,
    /// Liveliness.
    pub liveliness: Liveliness,
    /// Liveliness lease duration.
    pub liveliness_lease_duration: QosTime,
    /// Whether the topic name skips the `rt/` convention.
    pub avoid_ros_namespace_conventions: bool,
}

impl Qos {
    /// A profile with these kinds and infinite deadline, lifespan and lease.
    pub fn new(
        history: History,
        depth: u32,
        reliability: Reliability,
        durability: Durability,
    ) -> Self {
        Self {
            history,
            depth,
            reliability,
            durability,
            deadline: QosTime::INFINITE,
            lifespan: QosTime::INFINITE,
            liveliness: Liveliness::Automatic,
            liveliness_lease_duration: QosTime::INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }
}

/// The profiles as the YAML string an MCAP channel's `offered_qos_profiles`
/// metadata holds (empty for none, as rosbag2 writes it).
pub fn profiles_to_yaml(profiles: &[Qos]) -> String {
    if profiles.is_empty() {
        return String::new();
    }
    // Serializing plain data structs to YAML cannot fail.
    serde_yaml::to_string(profiles)
        .map(|s| s.trim_end().to_owned())
        .unwrap_or_default()
}

/// Parses the string form back; an empty string is no profiles.
pub fn profiles_from_yaml(text: &str) -> Result<Vec<Qos>, String> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    serde_yaml::from_str(text).map_err(|e| format!("offered_qos_profiles: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_round_trip_uses_jazzy_names() {
        let q = Qos::new(
            History::KeepLast,
            64,
            Reliability::Reliable,
            Durability::TransientLocal,
        );
        let text = profiles_to_yaml(std::slice::from_ref(&q));
        assert!(text.starts_with("- history: keep_last\n"), "{text}");
        assert!(text.contains("durability: transient_local"), "{text}");
        assert!(text.contains("sec: 9223372036"), "{text}");
        assert_eq!(profiles_from_yaml(&text).unwrap(), vec![q]);
        assert_eq!(profiles_to_yaml(&[]), "");
        assert_eq!(profiles_from_yaml("").unwrap(), vec![]);
        assert!(profiles_from_yaml("- history: sometimes").is_err());
    }
}
