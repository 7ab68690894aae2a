//! The checkpoint file: `checkpoint.json` with a sha256 checksum of its
//! content, the previous generation's checkpoint kept beside it as
//! `checkpoint.prev.json`, and the reader that refuses a corrupted file
//! (naming it) and falls back to the previous one.
//!
//! Format: `{"sha256":"<64 lowercase hex>","offsets":{...},"state":...}`,
//! where the checksum is that of the same JSON without its `sha256` member
//! (the bytes `{"offsets":{...},"state":...}`). It stays plain JSON for
//! people and tools; the checksum is checked on the bytes, so no float is
//! re-serialized. A file without the `sha256` member (written before it
//! existed) is read unchecked, with a warning.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::RecordError;
use crate::recorder::{FileOffsets, sync_dir, write_atomic};

/// The file name of the checkpoint.
pub const CHECKPOINT_FILE: &str = "checkpoint.json";
/// The file name of the previous generation's checkpoint.
pub const CHECKPOINT_PREV_FILE: &str = "checkpoint.prev.json";
/// Where a refused checkpoint is moved when resume falls back to the
/// previous one (kept for inspection, never read).
pub const CHECKPOINT_CORRUPT_FILE: &str = "checkpoint.json.corrupt";

const PREFIX: &[u8] = b"{\"sha256\":\"";
const HEX_LEN: usize = 64;

/// What `checkpoint.json` holds, as written.
#[derive(Serialize)]
struct CheckpointOut<'a, T: ?Sized> {
    offsets: FileOffsets,
    state: &'a T,
}

/// What `checkpoint.json` holds, as read.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CheckpointIn<T> {
    offsets: FileOffsets,
    state: T,
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The bytes of a checkpoint of `state` at `offsets`, checksum included.
pub(crate) fn encode<T: Serialize + ?Sized>(
    offsets: FileOffsets,
    state: &T,
    path: &Path,
) -> Result<Vec<u8>, RecordError> {
    let body =
        serde_json::to_vec(&CheckpointOut { offsets, state }).map_err(RecordError::json(path))?;
    let mut out = Vec::with_capacity(body.len() + PREFIX.len() + HEX_LEN + 2);
    out.extend_from_slice(PREFIX);
    out.extend_from_slice(sha256_hex(&body).as_bytes());
    out.extend_from_slice(b"\",");
    // `body` is a JSON object: `{"offsets":...}`; drop its `{`.
    out.extend_from_slice(&body[1..]);
    Ok(out)
}

/// The state and offsets of checkpoint bytes read from `path`: a checksum
/// that does not match is [`RecordError::Corrupt`], malformed JSON
/// [`RecordError::Json`]; never a panic, whatever the bytes.
pub fn decode_checkpoint<T: DeserializeOwned>(
    bytes: &[u8],
    path: &Path,
) -> Result<(T, FileOffsets), RecordError> {
    let checked;
    let body: &[u8] = match bytes.strip_prefix(PREFIX) {
        Some(rest) => {
            let (Some(stored), Some(tail)) = (rest.get(..HEX_LEN), rest.get(HEX_LEN..)) else {
                return Err(RecordError::Corrupt {
                    path: path.to_path_buf(),
                });
            };
            let Some(members) = tail.strip_prefix(b"\",") else {
                return Err(RecordError::Corrupt {
                    path: path.to_path_buf(),
                });
            };
            let mut body = Vec::with_capacity(members.len() + 1);
            body.push(b'{');
            body.extend_from_slice(members);
            if sha256_hex(&body).as_bytes() != stored {
                return Err(RecordError::Corrupt {
                    path: path.to_path_buf(),
                });
            }
            checked = body;
            &checked
        }
        None => {
            tracing::warn!(file = %path.display(), "checkpoint without a checksum (an older run): read unchecked");
            bytes
        }
    };
    let c: CheckpointIn<T> = serde_json::from_slice(body).map_err(RecordError::json(path))?;
    Ok((c.state, c.offsets))
}

/// Reads `checkpoint.json` of the run in `dir`: the state it holds and the
/// file lengths at that moment. A truncated, malformed or corrupted file
/// (checksum) is an error naming it.
pub fn read_checkpoint<T: DeserializeOwned>(
    dir: impl AsRef<Path>,
) -> Result<(T, FileOffsets), RecordError> {
    let path = dir.as_ref().join(CHECKPOINT_FILE);
    let bytes = std::fs::read(&path).map_err(RecordError::io(&path))?;
    decode_checkpoint(&bytes, &path)
}

/// Which checkpoint a resume used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CheckpointUsed {
    /// `checkpoint.json`, the last finished generation's.
    Latest,
    /// `checkpoint.prev.json`: `checkpoint.json` was refused (moved to
    /// `checkpoint.json.corrupt`), the run goes on from one generation
    /// earlier, to the same records.
    Previous,
}

/// [`read_checkpoint`], falling back to `checkpoint.prev.json` when
/// `checkpoint.json` is refused (logged, naming it). After a fallback the
/// refused file is moved to `checkpoint.json.corrupt` and the previous
/// checkpoint copied to `checkpoint.json`, so the next checkpoint keeps a
/// good previous one.
pub(crate) fn read_for_resume<T: DeserializeOwned>(
    dir: &Path,
) -> Result<(T, FileOffsets, CheckpointUsed), RecordError> {
    let latest = match read_checkpoint(dir) {
        Ok((state, offsets)) => return Ok((state, offsets, CheckpointUsed::Latest)),
        Err(e) => e,
    };
    let prev_path = dir.join(CHECKPOINT_PREV_FILE);
    let prev = std::fs::read(&prev_path)
        .map_err(RecordError::io(&prev_path))
        .and_then(|b| decode_checkpoint::<T>(&b, &prev_path).map(|v| (v, b)));
    match prev {
        Ok(((state, offsets), bytes)) => {
            tracing::warn!(
                refused = %latest,
                using = %prev_path.display(),
                "the last checkpoint is not usable: resuming from the previous generation's"
            );
            let from = dir.join(CHECKPOINT_FILE);
            let to = dir.join(CHECKPOINT_CORRUPT_FILE);
            if from.exists() {
                std::fs::rename(&from, &to).map_err(RecordError::io(&to))?;
            }
            write_atomic(dir, CHECKPOINT_FILE, &bytes)?;
            Ok((state, offsets, CheckpointUsed::Previous))
        }
        Err(prev) => Err(RecordError::NoUsableCheckpoint {
            latest: Box::new(latest),
            prev_path,
            prev: Box::new(prev),
        }),
    }
}

/// Writes `bytes` as the new `checkpoint.json`, first keeping the current
/// one as `checkpoint.prev.json`. Each file is replaced atomically
/// (hard link or copy to a temporary name, then rename), so at every
/// moment `checkpoint.json` is a whole checkpoint and
/// `checkpoint.prev.json` is the previous or the same one.
pub(crate) fn write_with_prev(dir: &Path, bytes: &[u8]) -> Result<(), RecordError> {
    let current = dir.join(CHECKPOINT_FILE);
    if current.exists() {
        let tmp = dir.join(format!("{CHECKPOINT_PREV_FILE}.tmp"));
        let _ = std::fs::remove_file(&tmp);
        if std::fs::hard_link(&current, &tmp).is_ok() {
            let prev = dir.join(CHECKPOINT_PREV_FILE);
            std::fs::rename(&tmp, &prev).map_err(RecordError::io(&prev))?;
        } else {
            let old = std::fs::read(&current).map_err(RecordError::io(&current))?;
            write_atomic(dir, CHECKPOINT_PREV_FILE, &old)?;
        }
        crate::fault::wrote(CHECKPOINT_PREV_FILE);
    }
    write_atomic(dir, CHECKPOINT_FILE, bytes)?;
    sync_dir(dir)?;
    crate::fault::wrote(CHECKPOINT_FILE);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn offsets() -> FileOffsets {
        FileOffsets {
            generations: 10,
            genomes: 20,
            matings: 0,
            trajectories: 5,
            events: 7,
        }
    }

    #[test]
    fn encoded_checkpoints_are_json_and_decode_back() {
        let p = Path::new("x/checkpoint.json");
        let bytes = encode(offsets(), &vec![1.5f64, -0.1, 1e-300], p).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(v["sha256"].as_str().unwrap().len(), 64);
        let (state, o): (Vec<f64>, _) = decode_checkpoint(&bytes, p).unwrap();
        assert_eq!(state, vec![1.5, -0.1, 1e-300]);
        assert_eq!(o, offsets());
    }

    #[test]
    fn every_single_bit_flip_is_refused() {
        let p = Path::new("checkpoint.json");
        let bytes = encode(offsets(), &(3u32, "abc"), p).unwrap();
        for i in 0..bytes.len() {
            for bit in 0..8 {
                let mut b = bytes.clone();
                b[i] ^= 1 << bit;
                let r = decode_checkpoint::<(u32, String)>(&b, p);
                assert!(r.is_err(), "byte {i} bit {bit} accepted");
            }
        }
    }

    #[test]
    fn checkpoints_without_a_checksum_are_still_read() {
        let p = Path::new("checkpoint.json");
        let legacy = br#"{"offsets":{"generations":1,"genomes":0,"matings":0,"trajectories":0,"events":0},"state":42}"#;
        let (s, o): (u32, _) = decode_checkpoint(legacy, p).unwrap();
        assert_eq!((s, o.generations), (42, 1));
    }
}
