//! The message types the recorder and replay handle, by ROS type name:
//! CDR bytes to a typed message and back, with the encoder RustDDS sends
//! with (so a recorded message holds the bytes that were on the wire).

use byteorder::LittleEndian;
use msgs::{
    Clock, ControllersReady, EvalRequest, EvalResult, Float64MultiArray, GenerationStatsMsg,
    GenomeMsg, JointState, LockstepCommands, LockstepStates, MarkerArray, MatingEvent, PoseArray,
    Roster, StringMsg, Vector3Stamped, WindowEnd, WindowStart,
};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// The CDR little-endian encapsulation header (representation CDR_LE,
/// options 0) that starts every message.
pub const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// A message type the tools handle.
pub trait Message: Serialize + DeserializeOwned + std::fmt::Debug + Send + Sync + 'static {}
impl<T: Serialize + DeserializeOwned + std::fmt::Debug + Send + Sync + 'static> Message for T {}

/// `msg` as it goes on the wire: encapsulation header, then the CDR body.
pub fn encode<M: Serialize>(msg: &M) -> Result<Vec<u8>, String> {
    let mut bytes = CDR_LE.to_vec();
    bytes.extend(cdr_encoding::to_vec::<M, LittleEndian>(msg).map_err(|e| e.to_string())?);
    Ok(bytes)
}

/// A message from its wire bytes (CDR little-endian only, as every DDS on
/// x86 sends).
pub fn decode<M: DeserializeOwned>(bytes: &[u8]) -> Result<M, String> {
    match bytes.get(..4) {
        Some(h) if h[..2] == CDR_LE[..2] => {}
        Some(h) => {
            return Err(format!(
                "encapsulation {:02x}{:02x} is not CDR little-endian (0001)",
                h[0], h[1]
            ));
        }
        None => {
            return Err(format!(
                "{} bytes: shorter than the CDR header",
                bytes.len()
            ));
        }
    }
    cdr_encoding::from_bytes::<M, LittleEndian>(&bytes[4..])
        .map(|(m, _)| m)
        .map_err(|e| e.to_string())
}

/// Calls `read` with every message of `bag`, in order: a message it cannot
/// decode (`Err`) is left out and counted, the first few and the count
/// logged, never the end of the reading. Fails only when the bag itself
/// cannot be read.
pub fn read_each(
    bag: &bag::Bag,
    mut read: impl FnMut(&bag::BagMessage) -> Result<(), String>,
) -> Result<(), bag::BagError> {
    let mut skipped = 0u64;
    for m in bag.messages() {
        let m = m?;
        if let Err(e) = read(&m) {
            skipped += 1;
            if skipped <= 5 {
                tracing::warn!(topic = %bag.topics()[m.topic].name, error = %e, "a message does not decode: left out");
            }
        }
    }
    if skipped > 0 {
        tracing::warn!(skipped, bag = %bag.dir().display(), "messages of the bag left out");
    }
    Ok(())
}

/// Something to do with a message type, chosen by name in [`dispatch`].
pub trait Visit {
    /// The result.
    type Out;
    /// Do it for type `M`.
    fn visit<M: Message>(self) -> Self::Out;
}

/// Runs `v` with the Rust type of `ros_type` (e.g.
/// `sensor_msgs/msg/JointState`), or None for a type not handled here.
pub fn dispatch<V: Visit>(ros_type: &str, v: V) -> Option<V::Out> {
    Some(match ros_type {
        "rosgraph_msgs/msg/Clock" => v.visit::<Clock>(),
        "sensor_msgs/msg/JointState" => v.visit::<JointState>(),
        "std_msgs/msg/Float64MultiArray" => v.visit::<Float64MultiArray>(),
        "std_msgs/msg/String" => v.visit::<StringMsg>(),
        "geometry_msgs/msg/Vector3Stamped" => v.visit::<Vector3Stamped>(),
        "geometry_msgs/msg/PoseArray" => v.visit::<PoseArray>(),
        "visualization_msgs/msg/MarkerArray" => v.visit::<MarkerArray>(),
        "spatial_ee_msgs/msg/Roster" => v.visit::<Roster>(),
        "spatial_ee_msgs/msg/LockstepStates" => v.visit::<LockstepStates>(),
        "spatial_ee_msgs/msg/LockstepCommands" => v.visit::<LockstepCommands>(),
        "spatial_ee_msgs/msg/ControllersReady" => v.visit::<ControllersReady>(),
        "spatial_ee_msgs/msg/WindowStart" => v.visit::<WindowStart>(),
        "spatial_ee_msgs/msg/WindowEnd" => v.visit::<WindowEnd>(),
        "spatial_ee_msgs/msg/EvalRequest" => v.visit::<EvalRequest>(),
        "spatial_ee_msgs/msg/EvalResult" => v.visit::<EvalResult>(),
        "spatial_ee_msgs/msg/Genome" => v.visit::<GenomeMsg>(),
        "spatial_ee_msgs/msg/MatingEvent" => v.visit::<MatingEvent>(),
        "spatial_ee_msgs/msg/GenerationStats" => v.visit::<GenerationStatsMsg>(),
        _ => return None,
    })
}

/// `bag::Qos` of a ros2-client profile, for the bag's metadata.
pub fn bag_qos(q: &ros2_client::QosProfile) -> bag::Qos {
    use bag::qos::{Durability, History, QosTime, Reliability};
    use ros2_client::qos as r;
    let (history, depth) = match q.history {
        r::History::KeepLast { depth } => (History::KeepLast, depth as u32),
        r::History::KeepAll => (History::KeepAll, 0),
    };
    let reliability = match q.reliability {
        r::Reliability::BestEffort => Reliability::BestEffort,
        r::Reliability::Reliable { .. } => Reliability::Reliable,
    };
    let durability = match q.durability {
        r::Durability::Volatile => Durability::Volatile,
        r::Durability::TransientLocal => Durability::TransientLocal,
    };
    let time = |d: Option<std::time::Duration>| {
        d.map_or(QosTime::INFINITE, |d| QosTime {
            sec: d.as_secs() as i64,
            nsec: u64::from(d.subsec_nanos()),
        })
    };
    let mut out = bag::Qos::new(history, depth, reliability, durability);
    out.deadline = time(q.deadline);
    out.lifespan = time(q.lifespan);
    out.liveliness_lease_duration = time(q.liveliness_lease);
    if q.liveliness == r::Liveliness::ManualByTopic {
        out.liveliness = bag::qos::Liveliness::ManualByTopic;
    }
    out
}

/// A ros2-client profile for a recorded `bag::Qos` (replay offers what the
/// original publisher offered; unknown kinds fall back to reliable,
/// volatile, keep last 1).
pub fn ros_qos(q: Option<&bag::Qos>) -> ros2_client::QosProfile {
    use bag::qos::{Durability, History, Reliability};
    use ros2_client::qos as r;
    let mut out = msgs::topics::stream_qos();
    let Some(q) = q else { return out };
    out.history = match q.history {
        History::KeepAll => r::History::KeepAll,
        _ => r::History::KeepLast {
            depth: q.depth.max(1) as usize,
        },
    };
    if q.reliability == Reliability::BestEffort {
        out.reliability = r::Reliability::BestEffort;
    }
    if q.durability == Durability::TransientLocal {
        out.durability = r::Durability::TransientLocal;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    struct RoundTrip(Vec<u8>);
    impl Visit for RoundTrip {
        type Out = Result<Vec<u8>, String>;
        fn visit<M: Message>(self) -> Self::Out {
            encode(&decode::<M>(&self.0)?)
        }
    }

    #[test]
    fn every_catalog_type_dispatches_and_round_trips() {
        for e in msgs::catalog::global_topics().into_iter().chain(
            msgs::catalog::ROBOT_TOPICS
                .iter()
                .filter_map(|k| msgs::catalog::robot_topic(0, k)),
        ) {
            let t = e.spec.ros_type();
            assert!(
                dispatch(&t, RoundTrip(Vec::new())).is_some(),
                "{t} not handled"
            );
        }
        let bytes = encode(&Clock {
            clock: msgs::Time { sec: 3, nanosec: 4 },
        })
        .expect("encode");
        assert_eq!(bytes, [0, 1, 0, 0, 3, 0, 0, 0, 4, 0, 0, 0]);
        let again = dispatch("rosgraph_msgs/msg/Clock", RoundTrip(bytes.clone())).expect("known");
        assert_eq!(again.expect("round trip"), bytes);
        assert!(
            decode::<Clock>(&[0, 0, 0, 0, 1]).is_err(),
            "big-endian refused"
        );
        assert!(decode::<Clock>(&[0, 1]).is_err());
        assert!(
            decode::<JointState>(&[0, 1, 0, 0, 9, 9]).is_err(),
            "truncated refused"
        );
        let q = bag_qos(&msgs::topics::evolution_qos());
        assert_eq!(
            (q.depth, q.durability),
            (64, bag::qos::Durability::TransientLocal)
        );
        assert_eq!(
            ros_qos(Some(&q)).durability,
            ros2_client::qos::Durability::TransientLocal
        );
    }
}
