//! [`RunRecorder`]: the writer of a run directory, with checkpoints and
//! resume.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::checkpoint::{CHECKPOINT_FILE, CHECKPOINT_PREV_FILE};
use crate::error::RecordError;
use crate::generations::{GENERATIONS_HEADER, GenerationRow};
use crate::summary::{SUMMARY_FILE, Summary};

/// The file name of the config, written verbatim at create.
pub const CONFIG_FILE: &str = "config.yaml";
/// The file name of the per-generation statistics.
pub const GENERATIONS_FILE: &str = "generations.csv";

/// A JSON Lines stream of the run: each value appended is one line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    /// `genomes.jsonl`: every genotype ever born.
    Genomes,
    /// `matings.jsonl`: every mating.
    Matings,
    /// `trajectories.jsonl`: downsampled trajectories.
    Trajectories,
    /// `events.jsonl`: everything else that happens (zone relocations,
    /// deaths, ...).
    Events,
}

impl Stream {
    /// Every stream, in a fixed order.
    pub const ALL: [Self; 4] = [
        Self::Genomes,
        Self::Matings,
        Self::Trajectories,
        Self::Events,
    ];

    /// The file name of the stream inside the run directory.
    pub const fn file_name(self) -> &'static str {
        match self {
            Self::Genomes => "genomes.jsonl",
            Self::Matings => "matings.jsonl",
            Self::Trajectories => "trajectories.jsonl",
            Self::Events => "events.jsonl",
        }
    }

    const fn index(self) -> usize {
        match self {
            Self::Genomes => 0,
            Self::Matings => 1,
            Self::Trajectories => 2,
            Self::Events => 3,
        }
    }
}

/// The byte length of every appended record file at one moment. A
/// checkpoint stores them so that resume can cut the files back to exactly
/// that moment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileOffsets {
    /// Length of `generations.csv`, bytes.
    pub generations: u64,
    /// Length of `genomes.jsonl`, bytes.
    pub genomes: u64,
    /// Length of `matings.jsonl`, bytes.
    pub matings: u64,
    /// Length of `trajectories.jsonl`, bytes.
    pub trajectories: u64,
    /// Length of `events.jsonl`, bytes.
    pub events: u64,
}

impl FileOffsets {
    /// The recorded length of one stream, bytes.
    pub const fn stream(&self, stream: Stream) -> u64 {
        match stream {
            Stream::Genomes => self.genomes,
            Stream::Matings => self.matings,
            Stream::Trajectories => self.trajectories,
            Stream::Events => self.events,
        }
    }

    fn stream_mut(&mut self, stream: Stream) -> &mut u64 {
        match stream {
            Stream::Genomes => &mut self.genomes,
            Stream::Matings => &mut self.matings,
            Stream::Trajectories => &mut self.trajectories,
            Stream::Events => &mut self.events,
        }
    }
}

/// The writer of one run directory (see the crate docs for its files).
///
/// Streams are buffered; [`RunRecorder::write_generation`],
/// [`RunRecorder::checkpoint`] and [`RunRecorder::write_summary`] flush and
/// sync them. Dropping the recorder flushes the buffers but ignores errors,
/// so end a run with [`RunRecorder::write_summary`] (or
/// [`RunRecorder::sync`]).
#[derive(Debug)]
pub struct RunRecorder {
    dir: PathBuf,
    generations: File,
    /// Indexed by [`Stream::index`].
    streams: Vec<BufWriter<File>>,
    /// Scratch buffer for one serialized line, so that a value that fails
    /// to serialize leaves no partial line in the file.
    line: Vec<u8>,
}

impl RunRecorder {
    /// Starts a new run in `dir` (created with its parents if needed):
    /// writes `config.yaml` and the CSV header and creates empty streams.
    ///
    /// Fails with [`RecordError::RunExists`] if `dir` already holds a run
    /// (`generations.csv` exists). A stale `checkpoint.json` or
    /// `summary.json` without a `generations.csv` is removed, since it
    /// belongs to no run.
    pub fn create(dir: impl AsRef<Path>, config_yaml: &str) -> Result<Self, RecordError> {
        let dir = dir.as_ref().to_path_buf();
        std::fs::create_dir_all(&dir).map_err(RecordError::io(&dir))?;
        let csv_path = dir.join(GENERATIONS_FILE);
        if csv_path.exists() {
            return Err(RecordError::RunExists { dir });
        }
        for stale in [CHECKPOINT_FILE, CHECKPOINT_PREV_FILE, SUMMARY_FILE] {
            remove_if_present(&dir.join(stale))?;
        }

        // Atomic: a run killed here leaves no torn config.yaml to resume.
        write_atomic(&dir, CONFIG_FILE, config_yaml.as_bytes())?;

        let mut streams = Vec::with_capacity(Stream::ALL.len());
        for stream in Stream::ALL {
            let path = dir.join(stream.file_name());
            let file = OpenOptions::new()
                .create(true)
                .write(true)
                .truncate(true)
                .open(&path)
                .and_then(|f| f.sync_all().map(|()| f))
                .map_err(RecordError::io(&path))?;
            streams.push(BufWriter::new(file));
        }

        // Created last and exclusively: its existence marks the directory as
        // holding a run, and a concurrent create loses cleanly.
        let mut generations = OpenOptions::new()
            .create_new(true)
            .append(true)
            .open(&csv_path)
            .map_err(|source| {
                if source.kind() == std::io::ErrorKind::AlreadyExists {
                    RecordError::RunExists { dir: dir.clone() }
                } else {
                    RecordError::Io {
                        path: csv_path.clone(),
                        source,
                    }
                }
            })?;
        generations
            .write_all(GENERATIONS_HEADER.as_bytes())
            .and_then(|()| generations.write_all(b"\n"))
            .and_then(|()| generations.sync_all())
            .map_err(RecordError::io(&csv_path))?;
        sync_dir(&dir)?;
        tracing::debug!(dir = %dir.display(), "created run records");

        Ok(Self {
            dir,
            generations,
            streams,
            line: Vec::new(),
        })
    }

    /// Replaces `config.yaml` of the run in `dir`, atomically (a new
    /// provenance header; the config after it is the run's own and stays
    /// as it was).
    pub fn rewrite_config(dir: impl AsRef<Path>, config_yaml: &str) -> Result<(), RecordError> {
        write_atomic(dir.as_ref(), CONFIG_FILE, config_yaml.as_bytes())
    }

    /// Whether `dir` holds a run that stopped before its first checkpoint
    /// (its `config.yaml` is there, no checkpoint is): no generation
    /// finished, so resuming it means starting it again from its config
    /// (after [`RunRecorder::discard_unfinished`]).
    pub fn stopped_before_first_checkpoint(dir: impl AsRef<Path>) -> bool {
        let dir = dir.as_ref();
        dir.join(CONFIG_FILE).exists()
            && !dir.join(CHECKPOINT_FILE).exists()
            && !dir.join(CHECKPOINT_PREV_FILE).exists()
    }

    /// Removes the records of a run that stopped before its first
    /// checkpoint (see [`RunRecorder::stopped_before_first_checkpoint`];
    /// refused otherwise), so that it can be created again in `dir`. Its
    /// `config.yaml` stays.
    pub fn discard_unfinished(dir: impl AsRef<Path>) -> Result<(), RecordError> {
        let dir = dir.as_ref();
        if !Self::stopped_before_first_checkpoint(dir) {
            return Err(RecordError::NothingToResume {
                dir: dir.to_path_buf(),
                missing: CONFIG_FILE,
            });
        }
        let mut names = vec![GENERATIONS_FILE, SUMMARY_FILE];
        names.extend(Stream::ALL.map(Stream::file_name));
        for name in names {
            remove_if_present(&dir.join(name))?;
            remove_if_present(&tmp_path(dir, name))?;
        }
        let pictures = dir.join(crate::svg::PICTURES_DIR);
        if pictures.exists() {
            std::fs::remove_dir_all(&pictures).map_err(RecordError::io(&pictures))?;
        }
        sync_dir(dir)
    }

    /// Resumes the run in `dir` from its `checkpoint.json`: returns the
    /// recorder, with every file cut back to its checkpointed length, and
    /// the checkpointed state. See [`RunRecorder::resume_at`]. A corrupted
    /// `checkpoint.json` (checksum) is refused, naming it, and the
    /// previous generation's `checkpoint.prev.json` used instead when it
    /// is whole (the run then redoes one generation, to the same records).
    pub fn resume<T: DeserializeOwned>(dir: impl AsRef<Path>) -> Result<(Self, T), RecordError> {
        let dir = dir.as_ref();
        for required in [GENERATIONS_FILE, CHECKPOINT_FILE] {
            if !dir.join(required).exists() {
                return Err(RecordError::NothingToResume {
                    dir: dir.to_path_buf(),
                    missing: required,
                });
            }
        }
        let (state, offsets, _) = crate::checkpoint::read_for_resume(dir)?;
        Ok((Self::resume_at(dir, &offsets)?, state))
    }

    /// Reopens the run in `dir` and truncates every record file to its
    /// length in `offsets`, dropping whatever was written after that moment
    /// (e.g. by a run that was killed after its last checkpoint). New
    /// records are appended from there. A `summary.json` is removed, since
    /// it describes a later moment than `offsets`.
    ///
    /// Fails with [`RecordError::ShorterThanCheckpoint`] if a file is
    /// shorter than its offset: the files then do not belong to it.
    pub fn resume_at(dir: impl AsRef<Path>, offsets: &FileOffsets) -> Result<Self, RecordError> {
        let dir = dir.as_ref().to_path_buf();
        let csv_path = dir.join(GENERATIONS_FILE);
        if !csv_path.exists() {
            return Err(RecordError::NothingToResume {
                dir,
                missing: GENERATIONS_FILE,
            });
        }
        let generations = reopen_truncated(&csv_path, offsets.generations, false)?;
        let mut streams = Vec::with_capacity(Stream::ALL.len());
        for stream in Stream::ALL {
            let path = dir.join(stream.file_name());
            // A stream file lost with nothing in it can be recreated.
            let create = offsets.stream(stream) == 0;
            let file = reopen_truncated(&path, offsets.stream(stream), create)?;
            streams.push(BufWriter::new(file));
        }
        remove_if_present(&dir.join(SUMMARY_FILE))?;
        remove_if_present(&tmp_path(&dir, CHECKPOINT_FILE))?;
        remove_if_present(&tmp_path(&dir, CHECKPOINT_PREV_FILE))?;
        remove_if_present(&tmp_path(&dir, SUMMARY_FILE))?;
        sync_dir(&dir)?;
        tracing::info!(dir = %dir.display(), ?offsets, "resumed run records");
        Ok(Self {
            dir,
            generations,
            streams,
            line: Vec::new(),
        })
    }

    /// The run directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Appends `value` as one JSON line to `stream` (buffered).
    pub fn append<T: Serialize + ?Sized>(
        &mut self,
        stream: Stream,
        value: &T,
    ) -> Result<(), RecordError> {
        self.line.clear();
        serde_json::to_writer(&mut self.line, value)
            .map_err(RecordError::json(self.dir.join(stream.file_name())))?;
        self.line.push(b'\n');
        self.streams[stream.index()]
            .write_all(&self.line)
            .map_err(RecordError::io(self.dir.join(stream.file_name())))
    }

    /// Writes the buffered stream records to the files (no sync).
    pub fn flush(&mut self) -> Result<(), RecordError> {
        for stream in Stream::ALL {
            self.streams[stream.index()]
                .flush()
                .map_err(RecordError::io(self.dir.join(stream.file_name())))?;
        }
        Ok(())
    }

    /// Flushes the streams and syncs every record file to disk.
    pub fn sync(&mut self) -> Result<(), RecordError> {
        for stream in Stream::ALL {
            let writer = &mut self.streams[stream.index()];
            writer
                .flush()
                .and_then(|()| writer.get_ref().sync_data())
                .map_err(RecordError::io(self.dir.join(stream.file_name())))?;
            crate::fault::wrote(stream.file_name());
        }
        self.generations
            .sync_data()
            .map_err(RecordError::io(self.dir.join(GENERATIONS_FILE)))
    }

    /// Flushes the streams and returns the current length of every record
    /// file.
    pub fn offsets(&mut self) -> Result<FileOffsets, RecordError> {
        self.flush()?;
        let len = |file: &File, name: &str| {
            file.metadata()
                .map(|m| m.len())
                .map_err(RecordError::io(self.dir.join(name)))
        };
        let mut offsets = FileOffsets {
            generations: len(&self.generations, GENERATIONS_FILE)?,
            ..FileOffsets::default()
        };
        for stream in Stream::ALL {
            *offsets.stream_mut(stream) =
                len(self.streams[stream.index()].get_ref(), stream.file_name())?;
        }
        Ok(offsets)
    }

    /// Records a finished generation: flushes and syncs every stream first,
    /// then appends and syncs the CSV row, so a generation's row never
    /// reaches the disk before its other records.
    pub fn write_generation(&mut self, row: &GenerationRow) -> Result<(), RecordError> {
        self.sync()?;
        let path = self.dir.join(GENERATIONS_FILE);
        self.generations
            .write_all(row.to_csv_line().as_bytes())
            .and_then(|()| self.generations.sync_data())
            .map_err(RecordError::io(path))?;
        crate::fault::wrote(GENERATIONS_FILE);
        Ok(())
    }

    /// Writes `checkpoint.json` atomically (to `checkpoint.json.tmp`,
    /// synced, then renamed over the old one, which is kept as
    /// `checkpoint.prev.json`): `state` together with the current
    /// [`FileOffsets`] and a sha256 checksum, after syncing every record
    /// file. Returns the offsets.
    pub fn checkpoint<T: Serialize + ?Sized>(
        &mut self,
        state: &T,
    ) -> Result<FileOffsets, RecordError> {
        self.sync()?;
        let offsets = self.offsets()?;
        let bytes = crate::checkpoint::encode(offsets, state, &self.dir.join(CHECKPOINT_FILE))?;
        crate::checkpoint::write_with_prev(&self.dir, &bytes)?;
        tracing::debug!(dir = %self.dir.display(), ?offsets, "checkpoint written");
        Ok(offsets)
    }

    /// Ends the run: syncs every record file, then writes `summary.json`
    /// atomically.
    pub fn write_summary(&mut self, summary: &Summary) -> Result<(), RecordError> {
        self.sync()?;
        let mut bytes = serde_json::to_vec_pretty(summary)
            .map_err(RecordError::json(self.dir.join(SUMMARY_FILE)))?;
        bytes.push(b'\n');
        write_atomic(&self.dir, SUMMARY_FILE, &bytes)?;
        crate::fault::wrote(SUMMARY_FILE);
        Ok(())
    }

    /// Writes the picture of `generation` to `pictures/gen_NNNNN.svg`; see
    /// [`crate::write_picture`].
    pub fn write_picture(&self, generation: u64, svg: &str) -> Result<PathBuf, RecordError> {
        crate::svg::write_picture(&self.dir, generation, svg)
    }
}

fn tmp_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.tmp"))
}

/// Writes `dir/name` so that a crash leaves either the old or the new
/// contents, never a mix: write a temporary file, sync it, rename it over
/// the target, sync the directory.
pub(crate) fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), RecordError> {
    let tmp = tmp_path(dir, name);
    let mut file = File::create(&tmp).map_err(RecordError::io(&tmp))?;
    file.write_all(bytes)
        .and_then(|()| file.sync_all())
        .map_err(RecordError::io(&tmp))?;
    drop(file);
    let target = dir.join(name);
    std::fs::rename(&tmp, &target).map_err(RecordError::io(&target))?;
    sync_dir(dir)
}

/// Opens `path` for appending and cuts it to `len` bytes.
fn reopen_truncated(path: &Path, len: u64, create: bool) -> Result<File, RecordError> {
    let file = OpenOptions::new()
        .append(true)
        .create(create)
        .open(path)
        .map_err(RecordError::io(path))?;
    let actual = file.metadata().map_err(RecordError::io(path))?.len();
    if actual < len {
        return Err(RecordError::ShorterThanCheckpoint {
            path: path.to_path_buf(),
            expected: len,
            actual,
        });
    }
    if actual > len {
        tracing::info!(
            file = %path.display(),
            dropped_bytes = actual - len,
            "dropping records written after the checkpoint"
        );
        file.set_len(len)
            .and_then(|()| file.sync_all())
            .map_err(RecordError::io(path))?;
    }
    Ok(file)
}

fn remove_if_present(path: &Path) -> Result<(), RecordError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(RecordError::Io {
            path: path.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Makes a create, rename or remove inside `dir` durable.
pub(crate) fn sync_dir(dir: &Path) -> Result<(), RecordError> {
    #[cfg(unix)]
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(RecordError::io(dir))?;
    #[cfg(not(unix))]
    let _ = dir;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checkpoint::read_checkpoint;
    use crate::generations::tests::row;
    use crate::jsonl::read_jsonl;
    use crate::summary::{Outcome, read_summary};
    use crate::{read_generations, testdir::TestDir};

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Birth {
        id: u64,
        parents: Option<(u64, u64)>,
    }

    #[test]
    fn create_write_and_read_back() {
        let t = TestDir::new("roundtrip");
        let dir = t.path().join("nested/out");
        let mut rec = RunRecorder::create(&dir, "seed: 7\n").unwrap();
        assert_eq!(rec.dir(), dir);
        for g in 0..3 {
            rec.append(
                Stream::Genomes,
                &Birth {
                    id: g,
                    parents: None,
                },
            )
            .unwrap();
            rec.append(
                Stream::Events,
                &serde_json::json!({"kind": "death", "id": g}),
            )
            .unwrap();
            rec.write_generation(&row(g)).unwrap();
        }
        let text = std::fs::read_to_string(dir.join(GENERATIONS_FILE)).unwrap();
        assert_eq!(text.lines().next().unwrap(), GENERATIONS_HEADER);
        assert_eq!(text.lines().count(), 4);
        assert_eq!(
            std::fs::read_to_string(dir.join(CONFIG_FILE)).unwrap(),
            "seed: 7\n"
        );
        // The row is only written after the streams were flushed.
        let births: Vec<Birth> = read_jsonl(dir.join("genomes.jsonl")).unwrap();
        assert_eq!(births.len(), 3);
        assert_eq!(
            births[2],
            Birth {
                id: 2,
                parents: None
            }
        );
        let events: Vec<serde_json::Value> = read_jsonl(dir.join("events.jsonl")).unwrap();
        assert_eq!(events[1]["kind"], "death");
        let matings: Vec<serde_json::Value> = read_jsonl(dir.join("matings.jsonl")).unwrap();
        assert!(matings.is_empty());
        assert_eq!(
            read_generations(&dir).unwrap(),
            (0..3).map(row).collect::<Vec<_>>()
        );

        let summary = Summary {
            outcome: Outcome::Completed,
            last_generation: 2,
            seed: 7,
            best_fitness: 3.0,
            best_genome_id: 2,
            wall_s: 1.25,
            generations_planned: 3,
            final_population: 30,
            provenance: None,
        };
        rec.write_summary(&summary).unwrap();
        assert_eq!(read_summary(&dir).unwrap(), summary);
        let text = std::fs::read_to_string(dir.join(SUMMARY_FILE)).unwrap();
        assert!(text.contains("\"outcome\": \"completed\""), "{text}");
        assert!(!dir.join("summary.json.tmp").exists());
    }

    fn write_run(dir: &Path, generations: std::ops::Range<u64>) -> RunRecorder {
        let mut rec = RunRecorder::create(dir, "a: 1\n").unwrap();
        for g in generations {
            rec.append(Stream::Trajectories, &[[g as f64, 0.5], [1.0, 2.0]])
                .unwrap();
            rec.write_generation(&row(g)).unwrap();
        }
        rec
    }

    #[test]
    fn same_rows_give_byte_identical_files() {
        let t = TestDir::new("determinism");
        drop(write_run(&t.path().join("a"), 0..5));
        drop(write_run(&t.path().join("b"), 0..5));
        for name in [GENERATIONS_FILE, "trajectories.jsonl", CONFIG_FILE] {
            assert_eq!(
                std::fs::read(t.path().join("a").join(name)).unwrap(),
                std::fs::read(t.path().join("b").join(name)).unwrap(),
                "{name}"
            );
        }
    }

    #[test]
    fn create_on_an_existing_run_fails_clearly() {
        let t = TestDir::new("exists");
        drop(write_run(t.path(), 0..1));
        let err = RunRecorder::create(t.path(), "a: 2\n").unwrap_err();
        assert!(matches!(err, RecordError::RunExists { .. }), "{err:?}");
        let msg = err.to_string();
        assert!(msg.contains(&t.path().display().to_string()), "{msg}");
        assert!(msg.contains("--resume") && msg.contains("--out"), "{msg}");
        // The existing run is untouched.
        assert_eq!(
            std::fs::read_to_string(t.path().join(CONFIG_FILE)).unwrap(),
            "a: 1\n"
        );
        assert_eq!(read_generations(t.path()).unwrap().len(), 1);
    }

    #[test]
    fn offsets_are_the_file_lengths() {
        let t = TestDir::new("offsets");
        let mut rec = write_run(t.path(), 0..2);
        rec.append(Stream::Matings, &1u8).unwrap();
        let offsets = rec.offsets().unwrap();
        let len = |name: &str| std::fs::metadata(t.path().join(name)).unwrap().len();
        assert_eq!(offsets.generations, len(GENERATIONS_FILE));
        assert_eq!(offsets.matings, 2);
        for s in Stream::ALL {
            assert_eq!(offsets.stream(s), len(s.file_name()), "{s:?}");
        }
    }

    #[test]
    fn checkpoint_round_trips() {
        let t = TestDir::new("checkpoint");
        let mut rec = write_run(t.path(), 0..2);
        let state = vec![Birth {
            id: 4,
            parents: Some((1, 2)),
        }];
        let offsets = rec.checkpoint(&state).unwrap();
        let (back, back_offsets): (Vec<Birth>, _) = read_checkpoint(t.path()).unwrap();
        assert_eq!(back, state);
        assert_eq!(back_offsets, offsets);
        assert!(!t.path().join("checkpoint.json.tmp").exists());
        // A second checkpoint replaces the first.
        rec.write_generation(&row(2)).unwrap();
        let later = rec.checkpoint(&state).unwrap();
        assert!(later.generations > offsets.generations);
        assert_eq!(read_checkpoint::<Vec<Birth>>(t.path()).unwrap().1, later);
    }

    #[test]
    fn broken_checkpoints_are_errors_not_panics() {
        let t = TestDir::new("badcheckpoint");
        let mut rec = write_run(t.path(), 0..2);
        rec.checkpoint(&42u32).unwrap();
        let good = std::fs::read(t.path().join(CHECKPOINT_FILE)).unwrap();
        for bad in [
            &good[..good.len() / 2],
            b"".as_slice(),
            b"\x00\xffgarbage".as_slice(),
            br#"{"offsets":{"generations":1},"state":42}"#.as_slice(),
            br#"{"offsets":{"generations":1,"genomes":0,"matings":0,"trajectories":0,"events":0},"state":"x"}"#.as_slice(),
        ] {
            std::fs::write(t.path().join(CHECKPOINT_FILE), bad).unwrap();
            let err = read_checkpoint::<u32>(t.path()).unwrap_err();
            assert!(
                matches!(err, RecordError::Json { .. } | RecordError::Corrupt { .. }),
                "{err:?}"
            );
            assert!(err.to_string().contains(CHECKPOINT_FILE), "{err}");
            assert!(RunRecorder::resume::<u32>(t.path()).is_err());
        }
    }

    #[test]
    fn a_corrupted_checkpoint_is_refused_and_the_previous_one_used() {
        let t = TestDir::new("prevcheckpoint");
        let mut rec = write_run(t.path(), 0..2);
        let first = rec.checkpoint(&1u32).unwrap();
        rec.write_generation(&row(2)).unwrap();
        rec.checkpoint(&2u32).unwrap();
        drop(rec);
        let path = t.path().join(CHECKPOINT_FILE);
        let mut bytes = std::fs::read(&path).unwrap();
        let at = bytes.len() - 3;
        bytes[at] ^= 0x04;
        std::fs::write(&path, &bytes).unwrap();
        let err = read_checkpoint::<u32>(t.path()).unwrap_err();
        assert!(matches!(err, RecordError::Corrupt { .. }), "{err:?}");
        assert!(
            err.to_string().contains("checkpoint.json: corrupted"),
            "{err}"
        );
        // Resume uses the previous generation's state and offsets.
        let (mut rec, state) = RunRecorder::resume::<u32>(t.path()).unwrap();
        assert_eq!(state, 1);
        assert_eq!(rec.offsets().unwrap(), first);
        assert_eq!(
            std::fs::read(t.path().join(crate::CHECKPOINT_CORRUPT_FILE)).unwrap(),
            bytes
        );
        assert_eq!(read_checkpoint::<u32>(t.path()).unwrap().0, 1);
        // Both broken: refused, naming both.
        std::fs::write(&path, b"{}").unwrap();
        std::fs::write(t.path().join(CHECKPOINT_PREV_FILE), b"").unwrap();
        let msg = RunRecorder::resume::<u32>(t.path())
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains(CHECKPOINT_FILE) && msg.contains(CHECKPOINT_PREV_FILE),
            "{msg}"
        );
    }

    #[test]
    fn resume_without_a_run_or_checkpoint_is_refused() {
        let t = TestDir::new("noresume");
        let err = RunRecorder::resume::<u32>(t.path()).unwrap_err();
        assert!(
            matches!(
                err,
                RecordError::NothingToResume {
                    missing: GENERATIONS_FILE,
                    ..
                }
            ),
            "{err:?}"
        );
        drop(write_run(t.path(), 0..1));
        let err = RunRecorder::resume::<u32>(t.path()).unwrap_err();
        assert!(
            matches!(
                err,
                RecordError::NothingToResume {
                    missing: CHECKPOINT_FILE,
                    ..
                }
            ),
            "{err}"
        );
    }

    #[test]
    fn resume_refuses_files_shorter_than_the_checkpoint() {
        let t = TestDir::new("shorter");
        let mut rec = write_run(t.path(), 0..3);
        let mut offsets = rec.offsets().unwrap();
        drop(rec);
        offsets.genomes = 10;
        let err = RunRecorder::resume_at(t.path(), &offsets).unwrap_err();
        assert!(
            matches!(
                err,
                RecordError::ShorterThanCheckpoint {
                    expected: 10,
                    actual: 0,
                    ..
                }
            ),
            "{err:?}"
        );
    }
}
