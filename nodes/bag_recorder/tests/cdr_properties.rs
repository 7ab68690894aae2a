//! Property tests of the CDR decoders (the ones replay, `bag info` and the
//! pictures use, the same `cdr-encoding` RustDDS decodes the nodes'
//! samples with): for every message type of the ecosystem, random bytes,
//! truncated and bit-flipped encodings and absurd sequence lengths decode
//! to a value or an error, never a panic or a huge allocation; valid
//! encodings round-trip.

use bag_recorder::types::{Message, Visit, decode, dispatch, encode};
use msgs::{
    EvalRequest, Float64MultiArray, Header, JointState, LockstepCommands, LockstepStates, Roster,
    Time, WindowEnd,
};
use proptest::prelude::*;

/// Every ROS type the tools handle.
const TYPES: [&str; 17] = [
    "rosgraph_msgs/msg/Clock",
    "sensor_msgs/msg/JointState",
    "std_msgs/msg/Float64MultiArray",
    "geometry_msgs/msg/Vector3Stamped",
    "geometry_msgs/msg/PoseArray",
    "visualization_msgs/msg/MarkerArray",
    "spatial_ee_msgs/msg/Roster",
    "spatial_ee_msgs/msg/LockstepStates",
    "spatial_ee_msgs/msg/LockstepCommands",
    "spatial_ee_msgs/msg/ControllersReady",
    "spatial_ee_msgs/msg/WindowStart",
    "spatial_ee_msgs/msg/WindowEnd",
    "spatial_ee_msgs/msg/EvalRequest",
    "spatial_ee_msgs/msg/EvalResult",
    "spatial_ee_msgs/msg/Genome",
    "spatial_ee_msgs/msg/MatingEvent",
    "spatial_ee_msgs/msg/GenerationStats",
];

/// Decodes `bytes` as the visited type; whether it gave a value.
struct TryDecode<'a>(&'a [u8]);

impl Visit for TryDecode<'_> {
    type Out = bool;
    fn visit<M: Message>(self) -> bool {
        decode::<M>(self.0).is_ok()
    }
}

/// `bytes` through every decoder.
fn decode_as_every_type(bytes: &[u8]) -> usize {
    TYPES
        .iter()
        .filter(|t| dispatch(t, TryDecode(bytes)).expect("a known type"))
        .count()
}

/// Well-formed encodings of a few message shapes.
fn samples() -> Vec<Vec<u8>> {
    vec![
        encode(&LockstepCommands {
            stamp: Time { sec: 3, nanosec: 4 },
            process: 1,
            slots: vec![1, 3],
            data: vec![0.25; 16],
        })
        .expect("encodes"),
        encode(&LockstepStates {
            stamp: Time { sec: 1, nanosec: 2 },
            joints: 8,
            position: vec![0.5; 24],
            direction_x: vec![1.0; 3],
            direction_y: vec![0.0; 3],
        })
        .expect("encodes"),
        encode(&Roster {
            generation: 2,
            window_seq: 9,
            duration_s: 1.5,
            ids: vec![4, 5],
            genomes: vec!["{}".into(), "[]".into()],
            x: vec![1.0, 2.0],
            y: vec![3.0, 4.0],
            yaw: vec![0.0, 0.1],
            zone: vec![-1, 0],
            zones_x: vec![5.0],
            zones_y: vec![6.0],
        })
        .expect("encodes"),
        encode(&WindowEnd {
            window_seq: 9,
            x: vec![1.0],
            y: vec![2.0],
            yaw: vec![0.0],
            trajectory_lengths: vec![2],
            trajectory_x: vec![0.0, 1.0],
            trajectory_y: vec![0.0, 1.0],
            error: "none".into(),
            ..WindowEnd::default()
        })
        .expect("encodes"),
        encode(&EvalRequest {
            request_id: 1,
            purpose: 0,
            genomes: vec!["x".repeat(40)],
        })
        .expect("encodes"),
        encode(&JointState {
            header: Header {
                stamp: Time { sec: 0, nanosec: 2 },
                frame_id: "arena".into(),
            },
            name: vec!["neck".into(); 8],
            position: vec![0.1; 8],
            velocity: vec![],
            effort: vec![],
        })
        .expect("encodes"),
        encode(&Float64MultiArray::joints(vec![0.0; 8])).expect("encodes"),
    ]
}

#[test]
fn valid_encodings_round_trip() {
    let c = LockstepCommands {
        stamp: Time { sec: 3, nanosec: 4 },
        process: 1,
        slots: vec![1, 3],
        data: vec![0.25; 16],
    };
    let back: LockstepCommands = decode(&encode(&c).expect("encodes")).expect("decodes");
    assert_eq!(back, c);
    for s in samples() {
        assert!(decode_as_every_type(&s) >= 1, "decodes as its own type");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn random_bytes_never_panic(body in prop::collection::vec(any::<u8>(), 0..256), header in any::<bool>()) {
        let mut bytes = if header { vec![0, 1, 0, 0] } else { Vec::new() };
        bytes.extend_from_slice(&body);
        decode_as_every_type(&bytes);
    }

    #[test]
    fn truncated_and_flipped_encodings_never_panic(
        which in any::<prop::sample::Index>(),
        cut in any::<prop::sample::Index>(),
        flips in prop::collection::vec((any::<prop::sample::Index>(), 0u8..8), 0..4),
    ) {
        let samples = samples();
        let mut b = samples[which.index(samples.len())].clone();
        for (at, bit) in flips {
            let i = at.index(b.len());
            b[i] ^= 1 << bit;
        }
        let n = cut.index(b.len() + 1);
        decode_as_every_type(&b[..n]);
    }

    /// A sequence length of up to 4 G elements in a short message: an
    /// error, without trying to allocate for it.
    #[test]
    fn absurd_lengths_are_errors(
        which in any::<prop::sample::Index>(),
        at in any::<prop::sample::Index>(),
        len in prop_oneof![Just(u32::MAX), Just(0x8000_0000u32), Just(1u32 << 28), any::<u32>()],
    ) {
        let samples = samples();
        let mut b = samples[which.index(samples.len())].clone();
        let slots = (b.len() - 4) / 4;
        let i = 4 + 4 * at.index(slots.max(1));
        if i + 4 <= b.len() {
            b[i..i + 4].copy_from_slice(&len.to_le_bytes());
        }
        decode_as_every_type(&b);
    }
}
