//! End-to-end tests of a run directory: checkpoint, kill, resume, and the
//! readers' tolerance of torn writes.

// Helpers outside #[test] functions panic on failure too: this is a test.
#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use record::{
    GENERATIONS_HEADER, GenerationRow, Outcome, RecordError, RunRecorder, Stream, Summary,
    read_checkpoint, read_generations, read_jsonl,
};
use serde::{Deserialize, Serialize};

struct TestDir(PathBuf);

impl TestDir {
    fn new(name: &str) -> Self {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let path =
            std::env::temp_dir().join(format!("record-it-{}-{n}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap();
        Self(path)
    }

    fn join(&self, p: &str) -> PathBuf {
        self.0.join(p)
    }
}

impl Drop for TestDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct EngineState {
    next_generation: u64,
    rng_words: Vec<u64>,
}

fn state(next_generation: u64) -> EngineState {
    EngineState {
        next_generation,
        rng_words: vec![next_generation * 31, 7],
    }
}

fn row(g: u64) -> GenerationRow {
    GenerationRow {
        generation: g,
        population: 10 + g as usize,
        births: g,
        deaths: 1,
        matings: g / 2,
        mean_pair_distance: if g == 0 { f64::NAN } else { 1.5 / g as f64 },
        fitness_min: 0.0,
        fitness_mean: 0.5 * g as f64,
        fitness_max: g as f64,
        fitness_std: 0.1,
        energy_mean: 10.0,
        energy_min: 1.0,
        energy_max: 20.0,
        dispersion: 3.25,
        zone_occupancy: 0.5,
        diverged: 0,
        arena_resets: 0,
        // The same in every run here, so whole files can be compared.
        wall_s: g as f64 * 0.5,
    }
}

/// Rows as CSV text, which compares NaN fields as equal.
fn lines(rows: Vec<GenerationRow>) -> Vec<String> {
    rows.iter().map(GenerationRow::to_csv_line).collect()
}

/// Everything the engine would record during generation `g`.
fn record_generation(rec: &mut RunRecorder, g: u64) {
    rec.append(
        Stream::Genomes,
        &serde_json::json!({"id": g, "nodes": [1, 2, 3]}),
    )
    .unwrap();
    rec.append(Stream::Matings, &(g, g + 1)).unwrap();
    rec.append(
        Stream::Trajectories,
        &serde_json::json!({"id": g, "points": [[0.5, 1.0], [g as f64, 2.0]]}),
    )
    .unwrap();
    rec.append(Stream::Events, &serde_json::json!({"kind": "zone", "g": g}))
        .unwrap();
    rec.write_generation(&row(g)).unwrap();
}

/// Every file of a run directory with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_file() {
            files.insert(
                entry.file_name().to_string_lossy().into_owned(),
                std::fs::read(entry.path()).unwrap(),
            );
        }
    }
    files
}

fn append_raw(path: &Path, bytes: &[u8]) {
    std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .unwrap()
        .write_all(bytes)
        .unwrap();
}

#[test]
fn resume_truncates_to_the_checkpoint_and_continues_identically() {
    let t = TestDir::new("resume");
    let (killed, stopped, straight) = (t.join("killed"), t.join("stopped"), t.join("straight"));

    // A run that checkpoints after generation 2, runs on, and is killed in
    // the middle of generation 5 (torn lines in two files).
    let mut rec = RunRecorder::create(&killed, "seed: 1\n").unwrap();
    for g in 0..3 {
        record_generation(&mut rec, g);
    }
    let at = rec.checkpoint(&state(3)).unwrap();
    for g in 3..5 {
        record_generation(&mut rec, g);
    }
    rec.append(Stream::Genomes, &"half of generation 5")
        .unwrap();
    rec.write_summary(&Summary {
        outcome: Outcome::Completed,
        last_generation: 4,
        seed: 1,
        best_fitness: 4.0,
        best_genome_id: 4,
        wall_s: 2.0,
        generations_planned: 5,
        final_population: 14,
        provenance: None,
    })
    .unwrap();
    drop(rec);
    append_raw(&killed.join("genomes.jsonl"), b"{\"id\": 5, \"nod");
    append_raw(&killed.join("generations.csv"), b"5,15,5");
    assert_eq!(read_generations(&killed).unwrap().len(), 5);

    // A run that stopped cleanly at the checkpoint.
    let mut rec = RunRecorder::create(&stopped, "seed: 1\n").unwrap();
    for g in 0..3 {
        record_generation(&mut rec, g);
    }
    assert_eq!(rec.checkpoint(&state(3)).unwrap(), at);
    drop(rec);

    let (mut rec, resumed): (RunRecorder, EngineState) = RunRecorder::resume(&killed).unwrap();
    assert_eq!(resumed, state(3));
    assert_eq!(rec.offsets().unwrap(), at);
    assert_eq!(snapshot(&killed), snapshot(&stopped));
    assert!(!killed.join("summary.json").exists());

    // Continuing the resumed run gives the bytes of an uninterrupted one.
    for g in 3..6 {
        record_generation(&mut rec, g);
    }
    drop(rec);
    let mut rec = RunRecorder::create(&straight, "seed: 1\n").unwrap();
    for g in 0..3 {
        record_generation(&mut rec, g);
    }
    rec.checkpoint(&state(3)).unwrap();
    for g in 3..6 {
        record_generation(&mut rec, g);
    }
    drop(rec);
    assert_eq!(snapshot(&killed), snapshot(&straight));
    let rows = read_generations(&killed).unwrap();
    assert_eq!(rows.len(), 6);
    assert!(rows[0].mean_pair_distance.is_nan());
    assert_eq!(rows[5], row(5));
}

#[test]
fn resume_at_explicit_offsets() {
    let t = TestDir::new("resume_at");
    let dir = t.join("run");
    let mut rec = RunRecorder::create(&dir, "").unwrap();
    record_generation(&mut rec, 0);
    let at = rec.offsets().unwrap();
    record_generation(&mut rec, 1);
    drop(rec);
    let mut rec = RunRecorder::resume_at(&dir, &at).unwrap();
    assert_eq!(rec.offsets().unwrap(), at);
    drop(rec);
    assert_eq!(lines(read_generations(&dir).unwrap()), lines(vec![row(0)]));
    assert_eq!(
        read_jsonl::<serde_json::Value>(dir.join("events.jsonl"))
            .unwrap()
            .len(),
        1
    );
}

#[test]
fn readers_ignore_a_torn_last_line() {
    let t = TestDir::new("torn");
    let dir = t.join("run");
    let mut rec = RunRecorder::create(&dir, "").unwrap();
    for g in 0..3 {
        record_generation(&mut rec, g);
    }
    drop(rec);
    append_raw(&dir.join("generations.csv"), b"3,13,3,1,1,0.5,0,1.5");
    append_raw(&dir.join("matings.jsonl"), b"[3,");
    assert_eq!(
        lines(read_generations(&dir).unwrap()),
        lines((0..3).map(row).collect())
    );
    let matings: Vec<(u64, u64)> = read_jsonl(dir.join("matings.jsonl")).unwrap();
    assert_eq!(matings, vec![(0, 1), (1, 2), (2, 3)]);

    // A torn row that parses by accident (cut inside wall_s) is dropped too.
    let csv = std::fs::read_to_string(dir.join("generations.csv")).unwrap();
    let cut = csv.rfind('\n').unwrap() + 1;
    std::fs::write(dir.join("generations.csv"), &csv[..cut]).unwrap();
    append_raw(
        &dir.join("generations.csv"),
        row(3)
            .to_csv_line()
            .trim_end()
            .trim_end_matches('5')
            .as_bytes(),
    );
    assert_eq!(read_generations(&dir).unwrap().len(), 3);
}

#[test]
fn readers_report_bad_lines_with_file_and_line() {
    let t = TestDir::new("badlines");
    let dir = t.join("run");
    let mut rec = RunRecorder::create(&dir, "").unwrap();
    record_generation(&mut rec, 0);
    drop(rec);
    append_raw(&dir.join("generations.csv"), b"1,x\n");
    let err = read_generations(&dir).unwrap_err();
    assert!(matches!(err, RecordError::Csv { line: 3, .. }), "{err:?}");
    assert!(err.to_string().contains("generations.csv line 3"), "{err}");

    append_raw(&dir.join("events.jsonl"), b"not json\n");
    let err = read_jsonl::<serde_json::Value>(dir.join("events.jsonl")).unwrap_err();
    assert!(err.to_string().contains("events.jsonl line 2"), "{err}");

    std::fs::write(dir.join("generations.csv"), "generation,population\n").unwrap();
    let err = read_generations(&dir).unwrap_err();
    assert!(err.to_string().contains("header"), "{err}");
    assert!(GENERATIONS_HEADER.starts_with("generation,population,"));

    let err = read_generations(t.join("missing")).unwrap_err();
    assert!(matches!(err, RecordError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("generations.csv"), "{err}");
}

#[test]
fn checkpoint_state_can_be_read_without_resuming() {
    let t = TestDir::new("readckpt");
    let dir = t.join("run");
    let mut rec = RunRecorder::create(&dir, "").unwrap();
    record_generation(&mut rec, 0);
    let at = rec.checkpoint(&state(1)).unwrap();
    drop(rec);
    let (s, offsets): (EngineState, _) = read_checkpoint(&dir).unwrap();
    assert_eq!((s, offsets), (state(1), at));
}
