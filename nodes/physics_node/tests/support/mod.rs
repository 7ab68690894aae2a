//! Shared by the tests that check messages against PyPI `rosbags` (ROS 2
//! Jazzy typestore, its own CDR codec): `tests/interop/rosbags_check.py`.
//!
//! A message is encoded as ros2-client sends it — RustDDS's encoder
//! (`cdr-encoding`, CDR little-endian) after the encapsulation header
//! 00 01 00 00 — written to a temporary file and decoded by rosbags, which
//! must (1) read every byte with the Jazzy field layout, (2) encode what it
//! read back to the very same bytes, and (3) have read the values we wrote,
//! field by field by ROS name.

use std::path::PathBuf;
use std::process::Command;

use byteorder::LittleEndian;
use serde::Serialize;
use serde_json::Value;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `msg` as it goes on the wire: encapsulation CDR_LE, options 0, body.
pub fn wire<T: Serialize>(msg: &T) -> Vec<u8> {
    let mut bytes = vec![0x00, 0x01, 0x00, 0x00];
    bytes.extend(cdr_encoding::to_vec::<T, LittleEndian>(msg).expect("CDR encoding"));
    bytes
}

/// One message to check: its ROS type, wire bytes and our values as JSON
/// (serde field names are the ROS field names).
pub struct Case {
    /// e.g. `visualization_msgs/msg/Marker`.
    pub ros_type: &'static str,
    /// Wire bytes.
    pub bytes: Vec<u8>,
    /// Our values.
    pub ours: Value,
}

pub fn case<T: Serialize>(ros_type: &'static str, msg: &T) -> Case {
    Case {
        ros_type,
        bytes: wire(msg),
        ours: serde_json::to_value(msg).expect("json"),
    }
}

/// Decode every case with rosbags; returns its answers, in order (`msg`:
/// what it read; `constants`: those of the Jazzy definition).
pub fn rosbags(cases: &[Case]) -> Vec<Value> {
    let python = root().join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} missing: run launch_scripts/setup.sh",
        python.display()
    );
    let dir = std::env::temp_dir().join(format!(
        "spatial-ee-rosbags-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut cmd = Command::new(&python);
    cmd.arg(root().join("tests/interop/rosbags_check.py"));
    for (i, c) in cases.iter().enumerate() {
        let path = dir.join(format!("{i}.cdr"));
        std::fs::write(&path, &c.bytes).expect("write cdr");
        cmd.arg(c.ros_type).arg(&path);
    }
    let out = crate::e2e::output(&mut cmd, std::time::Duration::from_secs(120), &[]);
    let _ = std::fs::remove_dir_all(&dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "rosbags_check.py failed ({}):\n{}\n{stdout}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert_eq!(
        lines.len(),
        cases.len(),
        "one answer per message:\n{stdout}"
    );
    for (c, l) in cases.iter().zip(&lines) {
        assert_eq!(l["type"], c.ros_type);
        assert_eq!(
            l["reencoded_equal"], true,
            "{}: rosbags encodes what it read to other bytes ({} vs our {})",
            c.ros_type, l["reencoded_length"], l["length"]
        );
        same(&c.ours, &l["msg"], c.ros_type);
    }
    lines
}

/// `ours` and `theirs` hold the same fields and values. Numbers: integers
/// exactly; float32 fields (the r, g, b, a of ColorRGBA and u, v of
/// UVCoordinate) after rounding to f32; float64 to a relative 1e-15 (the
/// decimal text of JSON in between).
pub fn same(ours: &Value, theirs: &Value, path: &str) {
    match (ours, theirs) {
        (Value::Object(a), Value::Object(b)) => {
            let mut ka: Vec<&String> = a.keys().collect();
            let mut kb: Vec<&String> = b.keys().collect();
            ka.sort();
            kb.sort();
            assert_eq!(ka, kb, "{path}: field names");
            for (k, v) in a {
                same(v, &b[k], &format!("{path}.{k}"));
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            assert_eq!(a.len(), b.len(), "{path}: length");
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                same(x, y, &format!("{path}[{i}]"));
            }
        }
        (Value::Number(a), Value::Number(b)) => {
            if a.is_f64() || b.is_f64() {
                let (x, y) = (a.as_f64().expect("f64"), b.as_f64().expect("f64"));
                let field = path.rsplit('.').next().unwrap_or("");
                if ["r", "g", "b", "a", "u", "v"].contains(&field) {
                    assert_eq!(x as f32, y as f32, "{path}: float32");
                } else {
                    assert!(
                        (x - y).abs() <= 1e-15 * x.abs().max(y.abs()),
                        "{path}: {x} vs {y}"
                    );
                }
            } else {
                assert_eq!(a, b, "{path}");
            }
        }
        _ => assert_eq!(ours, theirs, "{path}"),
    }
}
