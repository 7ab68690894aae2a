//! Standard ROS 2 message types (Jazzy layouts), as serde structs.

use serde::{Deserialize, Serialize};

/// builtin_interfaces/Time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Time {
    /// Simulation time of physics step `step` at `dt_ns` nanoseconds a step.
    pub fn from_nanos(ns: u64) -> Self {
        Self {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Total nanoseconds (negative times clamp to 0).
    pub fn nanos(&self) -> u64 {
        (self.sec.max(0) as u64) * 1_000_000_000 + self.nanosec as u64
    }

    /// Seconds as f64, computed as nanoseconds / 1e9 — the one formula
    /// both the in-process runner and the DDS nodes use for CPG time, so
    /// the two give bit-identical controllers.
    pub fn seconds(&self) -> f64 {
        self.nanos() as f64 / 1e9
    }
}

/// std_msgs/Header.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Time stamp.
    pub stamp: Time,
    /// Frame id.
    pub frame_id: String,
}

/// sensor_msgs/JointState.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    /// Stamp: the simulation time of the state.
    pub header: Header,
    /// Joint names, in actuator order.
    pub name: Vec<String>,
    /// Joint angles, rad.
    pub position: Vec<f64>,
    /// Joint velocities, rad/s.
    pub velocity: Vec<f64>,
    /// Joint efforts (empty).
    pub effort: Vec<f64>,
}

/// std_msgs/MultiArrayDimension.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    /// Label.
    pub label: String,
    /// Size.
    pub size: u32,
    /// Stride.
    pub stride: u32,
}

/// std_msgs/MultiArrayLayout.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    /// Dimensions.
    pub dim: Vec<MultiArrayDimension>,
    /// Padding elements at the front.
    pub data_offset: u32,
}

/// std_msgs/String: `/evolution/config` carries the run's resolved config
/// YAML in it.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

/// std_msgs/Float64MultiArray: joint position commands, as ros2_control's
/// forward position controller takes them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Float64MultiArray {
    /// Layout (one dimension "joints" of 8 here).
    pub layout: MultiArrayLayout,
    /// The values.
    pub data: Vec<f64>,
}

impl Float64MultiArray {
    /// A flat command of `data`.
    pub fn joints(data: Vec<f64>) -> Self {
        let n = data.len() as u32;
        Self {
            layout: MultiArrayLayout {
                dim: vec![MultiArrayDimension {
                    label: "joints".into(),
                    size: n,
                    stride: n,
                }],
                data_offset: 0,
            },
            data,
        }
    }

    /// A command answering the control step stamped `stamp`: [`Self::joints`]
    /// plus a second layout dimension [`STAMP_LABEL`] with `size` =
    /// `stamp.sec` and `stride` = `stamp.nanosec` (msgs/README.md, the
    /// stamp protocol; stock consumers of a Float64MultiArray read `data`
    /// and pass over it).
    pub fn joints_answering(data: Vec<f64>, stamp: Time) -> Self {
        let mut msg = Self::joints(data);
        msg.layout.dim.push(MultiArrayDimension {
            label: STAMP_LABEL.into(),
            size: stamp.sec.max(0) as u32,
            stride: stamp.nanosec,
        });
        msg
    }

    /// The stamp of the control step this command answers, if it carries
    /// one (a layout dimension labelled [`STAMP_LABEL`]); a nanosecond
    /// field of 1e9 or more, or seconds beyond `i32`, are not a stamp.
    pub fn answered_stamp(&self) -> Option<Time> {
        let d = self.layout.dim.iter().find(|d| d.label == STAMP_LABEL)?;
        let sec = i32::try_from(d.size).ok()?;
        (d.stride < 1_000_000_000).then_some(Time {
            sec,
            nanosec: d.stride,
        })
    }
}

/// The label of the layout dimension of a joint command that names the
/// stamp of the control step it answers.
pub const STAMP_LABEL: &str = "stamp";

/// rosgraph_msgs/Clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Clock {
    /// The simulation time.
    pub clock: Time,
}

/// geometry_msgs/Vector3.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// geometry_msgs/Vector3Stamped: the 2 direction inputs (z = 0).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3Stamped {
    /// Stamp: the simulation time the direction belongs to.
    pub header: Header,
    /// The vector.
    pub vector: Vector3,
}

/// geometry_msgs/Point.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// geometry_msgs/Quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// geometry_msgs/Pose.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

/// geometry_msgs/PoseArray: every robot's torso pose (frame "arena").
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseArray {
    /// Stamp and frame.
    pub header: Header,
    /// One pose per slot.
    pub poses: Vec<Pose>,
}

impl Pose {
    /// A planar pose (z = 0) with `yaw` about z.
    pub fn planar(x: f64, y: f64, yaw: f64) -> Self {
        let (s, c) = (yaw / 2.0).sin_cos();
        Self {
            position: Point { x, y, z: 0.0 },
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: s,
                w: c,
            },
        }
    }
}

/// builtin_interfaces/Duration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Duration {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

/// std_msgs/ColorRGBA, components in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Alpha (0: invisible, 1: opaque).
    pub a: f32,
}

/// sensor_msgs/CompressedImage (a Marker's texture; empty here).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Stamp and frame.
    pub header: Header,
    /// "jpeg", "png", ...
    pub format: String,
    /// The compressed image.
    pub data: Vec<u8>,
}

/// visualization_msgs/UVCoordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UVCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// visualization_msgs/MeshFile (a Marker's embedded mesh; empty here).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    /// File name, for its extension.
    pub filename: String,
    /// The file's bytes.
    pub data: Vec<u8>,
}

/// visualization_msgs/Marker, the Jazzy layout (texture, UV coordinates
/// and the embedded mesh file included; verified against the rosbags
/// Jazzy typestore by `nodes/physics_node/tests/rosbags_interop.rs`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and frame.
    pub header: Header,
    /// Namespace; (ns, id) names the marker.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// Shape: [`Marker::CUBE`], ...
    #[serde(rename = "type")]
    pub kind: i32,
    /// [`Marker::ADD`], [`Marker::DELETE`] or [`Marker::DELETEALL`].
    pub action: i32,
    /// Pose in the header's frame.
    pub pose: Pose,
    /// Size, m (x, y, z); text: z is the letter height.
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRGBA,
    /// How long the marker lives (0: until replaced or deleted).
    pub lifetime: Duration,
    /// Re-transform into the frame every update.
    pub frame_locked: bool,
    /// Points (line strips, lists, points).
    pub points: Vec<Point>,
    /// Per-point colours (empty: `color` for all).
    pub colors: Vec<ColorRGBA>,
    /// Texture resource URI.
    pub texture_resource: String,
    /// Texture image.
    pub texture: CompressedImage,
    /// Texture coordinates per point.
    pub uv_coordinates: Vec<UVCoordinate>,
    /// Text of TEXT_VIEW_FACING.
    pub text: String,
    /// Mesh resource URI of MESH_RESOURCE.
    pub mesh_resource: String,
    /// Embedded mesh of MESH_RESOURCE.
    pub mesh_file: MeshFile,
    /// Use the mesh's own materials.
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    /// Type ARROW.
    pub const ARROW: i32 = 0;
    /// Type CUBE.
    pub const CUBE: i32 = 1;
    /// Type SPHERE.
    pub const SPHERE: i32 = 2;
    /// Type CYLINDER.
    pub const CYLINDER: i32 = 3;
    /// Type LINE_STRIP.
    pub const LINE_STRIP: i32 = 4;
    /// Type LINE_LIST.
    pub const LINE_LIST: i32 = 5;
    /// Type CUBE_LIST.
    pub const CUBE_LIST: i32 = 6;
    /// Type SPHERE_LIST.
    pub const SPHERE_LIST: i32 = 7;
    /// Type POINTS.
    pub const POINTS: i32 = 8;
    /// Type TEXT_VIEW_FACING.
    pub const TEXT_VIEW_FACING: i32 = 9;
    /// Type MESH_RESOURCE.
    pub const MESH_RESOURCE: i32 = 10;
    /// Type TRIANGLE_LIST.
    pub const TRIANGLE_LIST: i32 = 11;
    /// Type ARROW_STRIP.
    pub const ARROW_STRIP: i32 = 12;
    /// Action ADD (also MODIFY).
    pub const ADD: i32 = 0;
    /// Action MODIFY (= ADD).
    pub const MODIFY: i32 = 0;
    /// Action DELETE.
    pub const DELETE: i32 = 2;
    /// Action DELETEALL: removes every marker of the namespace (all
    /// namespaces when `ns` is empty).
    pub const DELETEALL: i32 = 3;
}

/// visualization_msgs/MarkerArray.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers, applied in order.
    pub markers: Vec<Marker>,
}

#[cfg(test)]
mod stamp_tests {
    use super::*;

    #[test]
    fn a_command_carries_the_stamp_it_answers() {
        let t = Time::from_nanos(12_345_678_000);
        let msg = Float64MultiArray::joints_answering(vec![0.5; 8], t);
        assert_eq!(msg.answered_stamp(), Some(t));
        assert_eq!(msg.layout.dim[0].label, "joints");
        assert_eq!(
            Float64MultiArray::joints(vec![0.5; 8]).answered_stamp(),
            None
        );
        let mut bad = msg.clone();
        bad.layout.dim[1].stride = 1_000_000_000;
        assert_eq!(bad.answered_stamp(), None);
        bad.layout.dim[1].stride = 0;
        bad.layout.dim[1].size = u32::MAX;
        assert_eq!(bad.answered_stamp(), None);
    }
}
