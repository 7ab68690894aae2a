//! The ROS 2 type hash (REP 2016, `RIHS01_<sha256>`) of a message type, as
//! Jazzy's rosidl computes it and rosbag2 stores it per topic
//! (`type_description_hash` in `metadata.yaml`, `topic_type_hash` in the
//! MCAP channel): the SHA-256 of the JSON of the type description (the
//! type's fields, then every referenced type's, sorted by name; constants
//! and default values left out) with `", "` and `": "` separators.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use sha2::{Digest, Sha256};

use crate::definitions::{definition, field_lines, qualify};

/// `FIELD_TYPE_*` of type_description_interfaces/FieldType for a
/// primitive `.msg` type.
fn primitive_id(t: &str) -> Option<u8> {
    Some(match t {
        "int8" => 2,
        "uint8" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "char" => 13,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

struct Field {
    name: String,
    type_id: u32,
    capacity: u64,
    string_capacity: u64,
    nested: String,
}

/// The fields of `ros_type`'s definition (constants skipped).
fn fields(ros_type: &str) -> Option<Vec<Field>> {
    let pkg = ros_type.split('/').next()?;
    let mut out = Vec::new();
    for (ty, name) in field_lines(definition(ros_type)?) {
        let (base, increment, capacity) = match ty.split_once('[') {
            None => (ty, 0, 0),
            Some((base, rest)) => {
                let inner = rest.strip_suffix(']')?;
                if inner.is_empty() {
                    (base, 144, 0)
                } else if let Some(n) = inner.strip_prefix("<=") {
                    (base, 96, n.parse().ok()?)
                } else {
                    (base, 48, inner.parse().ok()?)
                }
            }
        };
        let (type_id, string_capacity, nested) = if let Some(n) = base.strip_prefix("string<=") {
            (21, n.parse().ok()?, String::new())
        } else if let Some(id) = primitive_id(base) {
            (u32::from(id), 0, String::new())
        } else {
            let nested = qualify(pkg, base);
            (1, 0, nested)
        };
        out.push(Field {
            name: name.to_owned(),
            type_id: type_id + increment,
            capacity,
            string_capacity,
            nested,
        });
    }
    if out.is_empty() {
        out.push(Field {
            name: "structure_needs_at_least_one_member".into(),
            type_id: 3,
            capacity: 0,
            string_capacity: 0,
            nested: String::new(),
        });
    }
    Some(out)
}

fn quote(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_default()
}

fn describe(ros_type: &str, fields: &[Field]) -> String {
    let mut s = format!("{{\"type_name\": {}, \"fields\": [", quote(ros_type));
    for (i, f) in fields.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        let _ = write!(
            s,
            "{{\"name\": {}, \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": {}}}}}",
            quote(&f.name),
            f.type_id,
            f.capacity,
            f.string_capacity,
            quote(&f.nested)
        );
    }
    s.push_str("]}");
    s
}

/// `RIHS01_<hex>` of `ros_type` (e.g. `sensor_msgs/msg/JointState`), or
/// None when it or a type it uses has no definition in
/// [`crate::definitions`].
pub fn type_hash(ros_type: &str) -> Option<String> {
    let main = fields(ros_type)?;
    let mut referenced: BTreeMap<String, Vec<Field>> = BTreeMap::new();
    let mut todo: Vec<String> = main.iter().map(|f| f.nested.clone()).collect();
    while let Some(t) = todo.pop() {
        if t.is_empty() || t == ros_type || referenced.contains_key(&t) {
            continue;
        }
        let f = fields(&t)?;
        todo.extend(f.iter().map(|f| f.nested.clone()));
        referenced.insert(t, f);
    }
    let refs: Vec<String> = referenced.iter().map(|(t, f)| describe(t, f)).collect();
    let json = format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        describe(ros_type, &main),
        refs.join(", ")
    );
    let digest = Sha256::digest(json.as_bytes());
    let mut hex = String::with_capacity(64);
    for b in digest {
        let _ = write!(hex, "{b:02x}");
    }
    Some(format!("RIHS01_{hex}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hashes_are_pinned_and_defined_for_every_type() {
        // The hashes ROS 2 Jazzy publishes for these types (also what PyPI
        // rosbags computes; tests/interop/bag_check.py compares every
        // recorded topic's hash with rosbags').
        assert_eq!(
            type_hash("sensor_msgs/msg/JointState").as_deref(),
            Some("RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e")
        );
        assert_eq!(
            type_hash("rosgraph_msgs/msg/Clock").as_deref(),
            Some("RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564")
        );
        assert_eq!(
            type_hash("std_msgs/msg/String").as_deref(),
            Some("RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18")
        );
        for t in crate::definitions::known_types() {
            let h = type_hash(t).unwrap_or_else(|| panic!("{t}"));
            assert!(h.starts_with("RIHS01_") && h.len() == 71, "{t}: {h}");
        }
        assert!(type_hash("std_msgs/msg/Bool").is_none());
    }
}
