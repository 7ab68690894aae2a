//! The comparison of two runs' records that must be equal (a run and its
//! twin: in process and over DDS, killed and resumed, disturbed and not),
//! shared by the suites that make runs (included with `#[path]`; it uses
//! `record` and `serde_json`, which the node crates' copies of `support`
//! do not have). The including crate has `mod support;`.
// Each suite uses part of it.
#![allow(dead_code)]

use std::path::Path;

/// The JSON Lines streams of a run folder.
pub const STREAMS: [&str; 4] = [
    "genomes.jsonl",
    "matings.jsonl",
    "trajectories.jsonl",
    "events.jsonl",
];

/// `summary.json` of `dir` without what differs between equal runs: the
/// wall time and the provenance (times, command lines, hosts).
pub fn summary_to_compare(dir: &Path) -> serde_json::Value {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut v: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if let Some(o) = v.as_object_mut() {
        o.remove("wall_s");
        o.remove("provenance");
    }
    v
}

/// Panics unless the finished runs in `a` and `b` hold the same records:
/// `generations.csv` but for `wall_s`, every JSON Lines stream and every
/// window start of `windows/` byte for byte, and `summary.json` but for its
/// wall time and provenance. `logs` goes into the failure.
pub fn assert_same_records(a: &Path, b: &Path, logs: &str) {
    let (da, db) = (a.display(), b.display());
    assert_eq!(
        crate::support::rows_without_wall(a),
        crate::support::rows_without_wall(b),
        "generations.csv differs between {da} and {db}\n{logs}"
    );
    for f in STREAMS {
        let x = std::fs::read(a.join(f)).unwrap_or_else(|e| panic!("{da}/{f}: {e}\n{logs}"));
        let y = std::fs::read(b.join(f)).unwrap_or_else(|e| panic!("{db}/{f}: {e}\n{logs}"));
        assert!(x == y, "{f} differs between {da} and {db}\n{logs}");
    }
    // The window starts `spatial-ee video` replays.
    let windows = record::recorded_windows(a);
    assert!(!windows.is_empty(), "no windows/ in {da}\n{logs}");
    assert_eq!(
        windows,
        record::recorded_windows(b),
        "windows/ differs between {da} and {db}\n{logs}"
    );
    for g in windows {
        let x = std::fs::read(record::window_path(a, g)).expect("window");
        let y = std::fs::read(record::window_path(b, g)).expect("window");
        assert!(x == y, "window {g} differs between {da} and {db}\n{logs}");
    }
    assert_eq!(
        summary_to_compare(a),
        summary_to_compare(b),
        "summary.json differs between {da} and {db}\n{logs}"
    );
}
