//! The wire bytes of every standard ROS 2 type in `msgs` against an
//! independent definition: PyPI `rosbags` (its ROS 2 Jazzy typestore and
//! its own CDR codec, `tests/interop/rosbags_check.py`; how: `support`).
//! Also checks the Marker constants and field list against Jazzy's. No
//! DDS: nothing here opens a socket.

/// What every process test shares (deadlines, loopback check): the
/// workspace's `tests/support`.
#[path = "../../../tests/support/mod.rs"]
mod e2e;

mod support;

use msgs::{
    Clock, ColorRGBA, CompressedImage, Duration, Float64MultiArray, Header, JointState, Marker,
    MarkerArray, MeshFile, MultiArrayDimension, MultiArrayLayout, Point, Pose, PoseArray,
    Quaternion, StringMsg, Time, UVCoordinate, Vector3, Vector3Stamped,
};
use serde_json::Value;
use support::{case, rosbags};

fn header(sec: i32, nanosec: u32, frame: &str) -> Header {
    Header {
        stamp: Time { sec, nanosec },
        frame_id: frame.into(),
    }
}

fn pose(x: f64, y: f64, z: f64) -> Pose {
    Pose {
        position: Point { x, y, z },
        orientation: Quaternion {
            x: 0.1,
            y: -0.2,
            z: 0.3,
            w: 0.9,
        },
    }
}

/// A marker with every field set to something recognizable, odd lengths
/// everywhere so alignment mistakes show.
fn full_marker() -> Marker {
    Marker {
        header: header(12, 345_678_901, "arena"),
        ns: "robots".into(),
        id: -7,
        kind: Marker::MESH_RESOURCE,
        action: Marker::ADD,
        pose: pose(1.5, -2.25, 0.125),
        scale: Vector3 {
            x: 0.4,
            y: 0.3,
            z: 0.1,
        },
        color: ColorRGBA {
            r: 0.1,
            g: 0.2,
            b: 0.3,
            a: 0.4,
        },
        lifetime: Duration {
            sec: 3,
            nanosec: 500_000_000,
        },
        frame_locked: true,
        points: vec![
            Point {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
            Point {
                x: -4.0,
                y: 5.5,
                z: 6.0,
            },
        ],
        colors: vec![
            ColorRGBA {
                r: 1.0,
                g: 0.0,
                b: 0.5,
                a: 1.0,
            };
            3
        ],
        texture_resource: "embedded://t".into(),
        texture: CompressedImage {
            header: header(1, 2, "cam"),
            format: "png".into(),
            data: vec![0x89, b'P', b'N'],
        },
        uv_coordinates: vec![UVCoordinate { u: 0.25, v: 0.75 }],
        text: "gecko #42".into(),
        mesh_resource: "package://x/mesh.stl".into(),
        mesh_file: MeshFile {
            filename: "a.stl".into(),
            data: vec![1, 2, 3, 4, 5],
        },
        mesh_use_embedded_materials: true,
    }
}

#[test]
fn every_standard_type_matches_rosbags_jazzy() {
    let joint_state = JointState {
        header: header(3, 4_000_000, ""),
        name: arena::JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        position: (0..8).map(|i| 0.1 * f64::from(i) - 0.3).collect(),
        velocity: vec![1.0, -2.0],
        effort: Vec::new(),
    };
    let command = Float64MultiArray {
        layout: MultiArrayLayout {
            dim: vec![MultiArrayDimension {
                label: "joints".into(),
                size: 8,
                stride: 8,
            }],
            data_offset: 1,
        },
        data: (0..8).map(|i| -0.05 * f64::from(i)).collect(),
    };
    let clock = Clock {
        clock: Time {
            sec: 61,
            nanosec: 2_000_000,
        },
    };
    let poses = PoseArray {
        header: header(5, 6, "arena"),
        poses: vec![pose(1.0, 2.0, 0.0), Pose::planar(24.5, 0.5, 2.0)],
    };
    let direction = Vector3Stamped {
        header: header(7, 8, "base"),
        vector: Vector3 {
            x: 0.6,
            y: -0.8,
            z: 0.0,
        },
    };
    let cases = [
        case(
            "builtin_interfaces/msg/Time",
            &Time {
                sec: -1,
                nanosec: 9,
            },
        ),
        case(
            "builtin_interfaces/msg/Duration",
            &Duration {
                sec: -3,
                nanosec: 999_999_999,
            },
        ),
        case("std_msgs/msg/Header", &header(1, 2, "odd")),
        case(
            "std_msgs/msg/ColorRGBA",
            &ColorRGBA {
                r: 0.1,
                g: 0.7,
                b: 1.0,
                a: 0.3,
            },
        ),
        case("sensor_msgs/msg/JointState", &joint_state),
        case("std_msgs/msg/Float64MultiArray", &command),
        case("rosgraph_msgs/msg/Clock", &clock),
        case("geometry_msgs/msg/PoseArray", &poses),
        case("geometry_msgs/msg/Vector3Stamped", &direction),
        case(
            "sensor_msgs/msg/CompressedImage",
            &CompressedImage {
                header: header(1, 0, "c"),
                format: "jpeg".into(),
                data: vec![0xff, 0xd8, 0xff, 0xe0, 7],
            },
        ),
        case(
            "visualization_msgs/msg/UVCoordinate",
            &UVCoordinate { u: 0.1, v: 0.9 },
        ),
        case(
            "visualization_msgs/msg/MeshFile",
            &MeshFile {
                filename: "m.dae".into(),
                data: vec![9; 7],
            },
        ),
        case("visualization_msgs/msg/Marker", &full_marker()),
        case(
            "visualization_msgs/msg/MarkerArray",
            &MarkerArray {
                markers: Vec::new(),
            },
        ),
        case(
            "std_msgs/msg/String",
            &StringMsg {
                data: "name: x\nwindow: {duration_s: 3.0}\n".into(),
            },
        ),
    ];
    let answers = rosbags(&cases);
    let decoded: Vec<&Value> = answers.iter().map(|a| &a["msg"]).collect();
    // Our Marker constants are Jazzy's.
    let jazzy = &answers[12]["constants"];
    for (name, ours) in [
        ("ARROW", Marker::ARROW),
        ("CUBE", Marker::CUBE),
        ("SPHERE", Marker::SPHERE),
        ("CYLINDER", Marker::CYLINDER),
        ("LINE_STRIP", Marker::LINE_STRIP),
        ("LINE_LIST", Marker::LINE_LIST),
        ("CUBE_LIST", Marker::CUBE_LIST),
        ("SPHERE_LIST", Marker::SPHERE_LIST),
        ("POINTS", Marker::POINTS),
        ("TEXT_VIEW_FACING", Marker::TEXT_VIEW_FACING),
        ("MESH_RESOURCE", Marker::MESH_RESOURCE),
        ("TRIANGLE_LIST", Marker::TRIANGLE_LIST),
        ("ARROW_STRIP", Marker::ARROW_STRIP),
        ("ADD", Marker::ADD),
        ("MODIFY", Marker::MODIFY),
        ("DELETE", Marker::DELETE),
        ("DELETEALL", Marker::DELETEALL),
    ] {
        assert_eq!(jazzy[name], ours, "Marker::{name}");
    }
    assert_eq!(jazzy.as_object().map(|o| o.len()), Some(17), "{jazzy}");
    // The Jazzy field list of Marker, in wire order.
    assert_eq!(
        answers[12]["fields"],
        serde_json::json!([
            "header",
            "ns",
            "id",
            "type",
            "action",
            "pose",
            "scale",
            "color",
            "lifetime",
            "frame_locked",
            "points",
            "colors",
            "texture_resource",
            "texture",
            "uv_coordinates",
            "text",
            "mesh_resource",
            "mesh_file",
            "mesh_use_embedded_materials"
        ])
    );
    // A few fields by hand as well, beyond the generic comparison.
    assert_eq!(decoded[4]["name"][2], "fl_leg");
    assert_eq!(decoded[6]["clock"]["sec"], 61);
    assert_eq!(decoded[12]["type"], 10);
    assert_eq!(decoded[12]["text"], "gecko #42");
    assert_eq!(
        decoded[12]["mesh_file"]["data"],
        serde_json::json!([1, 2, 3, 4, 5])
    );
    assert_eq!(decoded[12]["mesh_use_embedded_materials"], true);
}

/// A MarkerArray like the physics node's `/arena/markers`.
#[test]
fn arena_marker_array_matches_rosbags_jazzy() {
    let stamp = Time {
        sec: 0,
        nanosec: 500_000_000,
    };
    let base = |ns: &str, id: i32, kind: i32| Marker {
        header: Header {
            stamp,
            frame_id: "arena".into(),
        },
        ns: ns.into(),
        id,
        kind,
        ..Marker::default()
    };
    let color = ColorRGBA {
        r: 0.9,
        g: 0.3,
        b: 0.1,
        a: 1.0,
    };
    let mut markers = vec![Marker {
        action: Marker::DELETEALL,
        ..base("", 0, Marker::CUBE)
    }];
    for k in 0..3 {
        let mut p = Pose::planar(1.0 + f64::from(k), 2.0, 0.5 * f64::from(k));
        p.position.z = 0.11;
        markers.push(Marker {
            pose: p,
            scale: Vector3 {
                x: 0.3,
                y: 0.4,
                z: 0.1,
            },
            color,
            ..base("robots", k, Marker::CUBE)
        });
    }
    for k in 0..3 {
        markers.push(Marker {
            pose: pose(1.0 + f64::from(k), 2.0, 0.61),
            text: format!("{}", 100 + k),
            ..base("labels", k, Marker::TEXT_VIEW_FACING)
        });
    }
    markers.push(Marker {
        scale: Vector3 {
            x: 4.0,
            y: 4.0,
            z: 0.01,
        },
        color: ColorRGBA { a: 0.3, ..color },
        ..base("zones", 0, Marker::CYLINDER)
    });
    markers.push(Marker {
        scale: Vector3 {
            x: 0.05,
            y: 0.0,
            z: 0.0,
        },
        points: [
            (0.0, 0.0),
            (25.0, 0.0),
            (25.0, 25.0),
            (0.0, 25.0),
            (0.0, 0.0),
        ]
        .iter()
        .map(|&(x, y)| Point { x, y, z: 0.0 })
        .collect(),
        ..base("world", 0, Marker::LINE_STRIP)
    });
    let array = MarkerArray { markers };
    let answers = rosbags(&[case("visualization_msgs/msg/MarkerArray", &array)]);
    let m = answers[0]["msg"]["markers"].as_array().expect("markers");
    assert_eq!(m.len(), 9);
    let kinds: Vec<(i64, i64, &str, i64)> = m
        .iter()
        .map(|x| {
            (
                x["type"].as_i64().expect("type"),
                x["action"].as_i64().expect("action"),
                x["ns"].as_str().expect("ns"),
                x["id"].as_i64().expect("id"),
            )
        })
        .collect();
    assert_eq!(
        kinds,
        vec![
            (1, 3, "", 0),
            (1, 0, "robots", 0),
            (1, 0, "robots", 1),
            (1, 0, "robots", 2),
            (9, 0, "labels", 0),
            (9, 0, "labels", 1),
            (9, 0, "labels", 2),
            (3, 0, "zones", 0),
            (4, 0, "world", 0),
        ]
    );
    assert_eq!(m[2]["pose"]["position"]["x"], 2.0);
    assert_eq!(m[2]["pose"]["position"]["z"], 0.11);
    assert_eq!(m[6]["text"], "102");
    assert_eq!(m[7]["color"]["a"].as_f64().map(|a| a as f32), Some(0.3));
    assert_eq!(m[8]["points"][2]["y"], 25.0);
    assert_eq!(m[0]["header"]["frame_id"], "arena");
    assert_eq!(m[0]["header"]["stamp"]["nanosec"], 500_000_000);
}
