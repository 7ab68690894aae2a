//! Property tests of the checkpoint reader: a real checkpoint truncated at
//! any length, with any bit flipped or any bytes overwritten, is always
//! refused with an error naming the file (the sha256 checksum catches
//! what still parses), never accepted changed and never a panic; resume
//! then falls back to the previous generation's checkpoint.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use proptest::prelude::*;
use record::{
    CHECKPOINT_FILE, CHECKPOINT_PREV_FILE, RecordError, RunRecorder, Stream, decode_checkpoint,
};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct State {
    generation: u64,
    fitness: Vec<f64>,
    ids: Vec<u64>,
    name: String,
}

fn state(generation: u64) -> State {
    State {
        generation,
        fitness: vec![0.1, -2.5e-7, 3.25, f64::MAX],
        ids: vec![1, 2, 99],
        name: "gecko".into(),
    }
}

struct Dir(PathBuf);

impl Dir {
    fn new() -> Self {
        static N: AtomicU32 = AtomicU32::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let p = std::env::temp_dir().join(format!("record-prop-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A run of two checkpointed generations; the bytes of its last checkpoint.
fn run(dir: &Path) -> Vec<u8> {
    let mut rec = RunRecorder::create(dir, "seed: 1\n").unwrap();
    for g in 0..2 {
        rec.append(Stream::Genomes, &state(g)).unwrap();
        rec.checkpoint(&state(g)).unwrap();
    }
    std::fs::read(dir.join(CHECKPOINT_FILE)).unwrap()
}

fn good() -> &'static [u8] {
    static GOOD: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    GOOD.get_or_init(|| run(&Dir::new().0))
}

fn refused(bytes: &[u8]) -> Result<(), TestCaseError> {
    let path = Path::new("some/run/checkpoint.json");
    match decode_checkpoint::<State>(bytes, path) {
        Ok((s, _)) => prop_assert!(false, "a damaged checkpoint was accepted: {s:?}"),
        Err(e) => {
            prop_assert!(
                matches!(e, RecordError::Corrupt { .. } | RecordError::Json { .. }),
                "{e:?}"
            );
            prop_assert!(e.to_string().contains("some/run/checkpoint.json"), "{e}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn truncated_checkpoints_are_refused(len in 0usize..10_000) {
        let g = good();
        refused(&g[..len % g.len()])?;
    }

    #[test]
    fn bit_flipped_checkpoints_are_refused(at in any::<prop::sample::Index>(), bit in 0u8..8) {
        let mut b = good().to_vec();
        let i = at.index(b.len());
        b[i] ^= 1 << bit;
        refused(&b)?;
    }

    #[test]
    fn overwritten_checkpoints_are_refused_or_unchanged(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6)
    ) {
        let mut b = good().to_vec();
        for (at, v) in edits {
            let i = at.index(b.len());
            b[i] = v;
        }
        if b != good() {
            refused(&b)?;
        }
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = decode_checkpoint::<State>(&bytes, Path::new("checkpoint.json"));
        let mut with_prefix = b"{\"sha256\":\"".to_vec();
        with_prefix.extend_from_slice(&bytes);
        let _ = decode_checkpoint::<State>(&with_prefix, Path::new("checkpoint.json"));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn resume_from_a_damaged_checkpoint_uses_the_previous_one(
        at in any::<prop::sample::Index>(), bit in 0u8..8, cut in any::<bool>()
    ) {
        let dir = Dir::new();
        let bytes = run(&dir.0);
        let mut damaged = bytes.clone();
        let i = at.index(bytes.len());
        if cut {
            damaged.truncate(i);
        } else {
            damaged[i] ^= 1 << bit;
        }
        std::fs::write(dir.0.join(CHECKPOINT_FILE), &damaged).unwrap();
        let (_, s) = RunRecorder::resume::<State>(&dir.0).unwrap();
        prop_assert_eq!(s, state(0));
        // The previous one damaged too: refused, naming both files.
        let dir = Dir::new();
        run(&dir.0);
        std::fs::write(dir.0.join(CHECKPOINT_FILE), &damaged).unwrap();
        std::fs::write(dir.0.join(CHECKPOINT_PREV_FILE), &damaged).unwrap();
        let e = RunRecorder::resume::<State>(&dir.0).unwrap_err().to_string();
        prop_assert!(e.contains(CHECKPOINT_FILE) && e.contains(CHECKPOINT_PREV_FILE), "{}", e);
    }
}
