//! The `.msg` definition of every type the ecosystem sends, for the
//! `ros2msg` schemas of rosbag2 bags: [`schema`] gives a type's definition
//! followed by each dependency's (after a line of 80 `=` and
//! `MSG: pkg/Type`), depth first, each once, as `ros2 bag record` stores
//! them. The standard types are their ROS 2 Jazzy field lists (with the
//! constants where a type has them); ours are `msg/*.msg` verbatim. A test
//! parses every schema with PyPI `rosbags` and compares it with rosbags'
//! own Jazzy definitions.

/// (ROS type, `.msg` text).
const DEFINITIONS: &[(&str, &str)] = &[
    ("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n"),
    (
        "builtin_interfaces/msg/Duration",
        "int32 sec\nuint32 nanosec\n",
    ),
    (
        "std_msgs/msg/Header",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
    ),
    (
        "std_msgs/msg/ColorRGBA",
        "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    ),
    (
        "std_msgs/msg/MultiArrayDimension",
        "string label\nuint32 size\nuint32 stride\n",
    ),
    (
        "std_msgs/msg/MultiArrayLayout",
        "std_msgs/MultiArrayDimension[] dim\nuint32 data_offset\n",
    ),
    ("std_msgs/msg/String", "string data\n"),
    (
        "std_msgs/msg/Float64MultiArray",
        "std_msgs/MultiArrayLayout layout\nfloat64[] data\n",
    ),
    (
        "sensor_msgs/msg/JointState",
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
    ),
    (
        "sensor_msgs/msg/CompressedImage",
        "std_msgs/Header header\nstring format\nuint8[] data\n",
    ),
    (
        "geometry_msgs/msg/Vector3",
        "float64 x\nfloat64 y\nfloat64 z\n",
    ),
    (
        "geometry_msgs/msg/Vector3Stamped",
        "std_msgs/Header header\ngeometry_msgs/Vector3 vector\n",
    ),
    (
        "geometry_msgs/msg/Point",
        "float64 x\nfloat64 y\nfloat64 z\n",
    ),
    (
        "geometry_msgs/msg/Quaternion",
        "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    ),
    (
        "geometry_msgs/msg/Pose",
        "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
    ),
    (
        "geometry_msgs/msg/PoseArray",
        "std_msgs/Header header\ngeometry_msgs/Pose[] poses\n",
    ),
    ("rosgraph_msgs/msg/Clock", "builtin_interfaces/Time clock\n"),
    (
        "visualization_msgs/msg/UVCoordinate",
        "float32 u\nfloat32 v\n",
    ),
    (
        "visualization_msgs/msg/MeshFile",
        "string filename\nuint8[] data\n",
    ),
    (
        "visualization_msgs/msg/Marker",
        "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n\
int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n\
int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n\
int32 ARROW_STRIP=12\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n\
std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n\
std_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\n\
visualization_msgs/UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\n\
visualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials\n",
    ),
    (
        "visualization_msgs/msg/MarkerArray",
        "visualization_msgs/Marker[] markers\n",
    ),
    (
        "spatial_ee_msgs/msg/Roster",
        include_str!("../msg/Roster.msg"),
    ),
    (
        "spatial_ee_msgs/msg/LockstepStates",
        include_str!("../msg/LockstepStates.msg"),
    ),
    (
        "spatial_ee_msgs/msg/LockstepCommands",
        include_str!("../msg/LockstepCommands.msg"),
    ),
    (
        "spatial_ee_msgs/msg/ControllersReady",
        include_str!("../msg/ControllersReady.msg"),
    ),
    (
        "spatial_ee_msgs/msg/WindowStart",
        include_str!("../msg/WindowStart.msg"),
    ),
    (
        "spatial_ee_msgs/msg/WindowEnd",
        include_str!("../msg/WindowEnd.msg"),
    ),
    (
        "spatial_ee_msgs/msg/EvalRequest",
        include_str!("../msg/EvalRequest.msg"),
    ),
    (
        "spatial_ee_msgs/msg/EvalResult",
        include_str!("../msg/EvalResult.msg"),
    ),
    (
        "spatial_ee_msgs/msg/Genome",
        include_str!("../msg/Genome.msg"),
    ),
    (
        "spatial_ee_msgs/msg/MatingEvent",
        include_str!("../msg/MatingEvent.msg"),
    ),
    (
        "spatial_ee_msgs/msg/GenerationStats",
        include_str!("../msg/GenerationStats.msg"),
    ),
];

const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

/// Every ROS type with a definition here, e.g. `sensor_msgs/msg/JointState`.
pub fn known_types() -> impl Iterator<Item = &'static str> {
    DEFINITIONS.iter().map(|(t, _)| *t)
}

/// The `.msg` text of one type alone.
pub fn definition(ros_type: &str) -> Option<&'static str> {
    DEFINITIONS
        .iter()
        .find(|(t, _)| *t == ros_type)
        .map(|(_, d)| *d)
}

/// The fields of a `.msg` text as (type as written, name): comments,
/// blank lines and constants (`int32 X=1`) left out.
pub(crate) fn field_lines(text: &str) -> impl Iterator<Item = (&str, &str)> {
    text.lines().filter_map(|l| {
        let l = l.split('#').next().unwrap_or_default().trim();
        let mut parts = l.split_whitespace();
        let ty = parts.next()?;
        let name = parts.next()?;
        if name.contains('=') || parts.next().is_some_and(|p| p.starts_with('=')) {
            return None;
        }
        Some((ty, name))
    })
}

/// `pkg/msg/Type` of a message type written `Type` or `pkg/Type` (no array
/// suffix) in a `.msg` file of package `pkg`.
pub(crate) fn qualify(pkg: &str, base: &str) -> String {
    match base.split_once('/') {
        Some((p, t)) => format!("{p}/msg/{t}"),
        None => format!("{pkg}/msg/{base}"),
    }
}

/// `pkg/msg/Type` of a field type as written in a `.msg` file of package
/// `pkg` (`Type`, `pkg/Type`, with any array suffix), or None for a
/// primitive.
fn field_type(pkg: &str, token: &str) -> Option<String> {
    let base = token.split('[').next().unwrap_or(token);
    let base = base.split("<=").next().unwrap_or(base);
    (!PRIMITIVES.contains(&base)).then(|| qualify(pkg, base))
}

/// The types `ros_type`'s fields use, in field order.
fn dependencies(ros_type: &str, text: &str) -> Vec<String> {
    let pkg = ros_type.split('/').next().unwrap_or_default();
    field_lines(text)
        .filter_map(|(ty, _)| field_type(pkg, ty))
        .collect()
}

/// The `ros2msg` schema of `ros_type` (see the module documentation), or
/// None when the type or one of its dependencies has no definition here.
pub fn schema(ros_type: &str) -> Option<String> {
    let mut out = definition(ros_type)?.to_owned();
    let mut seen = vec![ros_type.to_owned()];
    let mut stack: Vec<String> = dependencies(ros_type, definition(ros_type)?);
    stack.reverse();
    while let Some(dep) = stack.pop() {
        if seen.contains(&dep) {
            continue;
        }
        let text = definition(&dep)?;
        if !out.ends_with('\n') {
            out.push('\n');
        }
        out.push_str(&"=".repeat(80));
        out.push_str("\nMSG: ");
        out.push_str(&dep.replacen("/msg/", "/", 1));
        out.push('\n');
        out.push_str(text);
        let mut more = dependencies(&dep, text);
        more.reverse();
        stack.extend(more);
        seen.push(dep);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_type_resolves_with_its_dependencies_once() {
        for t in known_types() {
            let s = schema(t).unwrap_or_else(|| panic!("{t} does not resolve"));
            assert!(s.starts_with(definition(t).expect("text")));
        }
        let s = schema("visualization_msgs/msg/MarkerArray").expect("markers");
        assert_eq!(s.matches("MSG: std_msgs/Header\n").count(), 1);
        assert_eq!(s.matches("MSG: builtin_interfaces/Time\n").count(), 1);
        assert!(s.contains("MSG: visualization_msgs/Marker\n"));
        assert!(s.contains("MSG: sensor_msgs/CompressedImage\n"));
        // Depth first: Header's Time comes right after Header.
        let h = s.find("MSG: std_msgs/Header").expect("header");
        let t = s.find("MSG: builtin_interfaces/Time").expect("time");
        assert!(t > h);
        assert_eq!(
            schema("spatial_ee_msgs/msg/Roster").expect("roster"),
            definition("spatial_ee_msgs/msg/Roster").expect("t")
        );
        assert!(schema("std_msgs/msg/Bool").is_none());
    }

    #[test]
    fn every_msg_file_of_the_package_is_listed() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("msg");
        for entry in std::fs::read_dir(&dir).expect("msg dir") {
            let name = entry
                .expect("entry")
                .file_name()
                .to_string_lossy()
                .into_owned();
            let Some(stem) = name.strip_suffix(".msg") else {
                continue;
            };
            let t = format!("spatial_ee_msgs/msg/{stem}");
            assert!(
                definition(&t).is_some(),
                "{t} is missing from definitions.rs"
            );
        }
    }
}
