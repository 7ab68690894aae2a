//! Round trips, crash recovery and bad input of the bag crate.

use std::path::{Path, PathBuf};

use proptest::prelude::*;

use crate::qos::{Durability, History, Reliability};
use crate::{Bag, BagError, BagWriter, Compression, Qos, TopicSpec, WriterOptions, reindex};

fn tempdir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "bag-test-{tag}-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn clock_topic() -> TopicSpec {
    TopicSpec {
        name: "/clock".into(),
        type_name: "rosgraph_msgs/msg/Clock".into(),
        definition: "builtin_interfaces/Time clock\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n".into(),
        offered_qos: vec![Qos::new(History::KeepLast, 1, Reliability::Reliable, Durability::Volatile)],
        type_hash: "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564".into(),
    }
}

fn other_topic() -> TopicSpec {
    TopicSpec {
        name: "/evolution/window_start".into(),
        type_name: "spatial_ee_msgs/msg/WindowStart".into(),
        definition: "uint64 window_seq\n".into(),
        offered_qos: vec![Qos::new(
            History::KeepLast,
            64,
            Reliability::Reliable,
            Durability::TransientLocal,
        )],
        type_hash: String::new(),
    }
}

/// A CDR Clock message for second `i`.
fn clock_bytes(i: u32) -> Vec<u8> {
    let mut b = vec![0, 1, 0, 0];
    b.extend_from_slice(&(i as i32).to_le_bytes());
    b.extend_from_slice(&0u32.to_le_bytes());
    b
}

/// Writes `n` clock messages (and one other every 10), flushing every
/// `flush_every`; returns the (topic, log time, bytes) written.
fn write_bag(
    dir: &Path,
    n: u32,
    flush_every: u32,
    options: WriterOptions,
) -> (BagWriter, Vec<(String, u64, Vec<u8>)>) {
    let mut w = BagWriter::create(dir, options).expect("create");
    let clock = w.add_topic(&clock_topic()).expect("clock");
    let other = w.add_topic(&other_topic()).expect("other");
    let mut written = Vec::new();
    for i in 0..n {
        let t = 1_700_000_000_000_000_000 + u64::from(i) * 1_000_000;
        let data = clock_bytes(i);
        w.write(clock, t, t - 10, &data).expect("write");
        written.push(("/clock".to_owned(), t, data));
        if i % 10 == 0 {
            let data = [vec![0, 1, 0, 0], u64::from(i).to_le_bytes().to_vec()].concat();
            w.write(other, t, t, &data).expect("write");
            written.push(("/evolution/window_start".to_owned(), t, data));
        }
        if (i + 1) % flush_every == 0 {
            w.flush().expect("flush");
        }
    }
    (w, written)
}

fn read_all(dir: &Path) -> Vec<(String, u64, Vec<u8>)> {
    let bag = Bag::open(dir).expect("open");
    bag.messages()
        .map(|m| {
            let m = m.expect("message");
            (bag.topics()[m.topic].name.clone(), m.log_time, m.data)
        })
        .collect()
}

#[test]
fn round_trip_plain_and_zstd() {
    for compression in [Compression::None, Compression::Zstd] {
        let dir = tempdir(&format!("rt-{compression:?}")).join("run_bag");
        let (w, written) = write_bag(
            &dir,
            500,
            1000,
            WriterOptions {
                compression,
                chunk_size: 4096,
            },
        );
        let meta = w.finish().expect("finish");
        assert_eq!(meta.message_count, written.len() as u64);
        assert_eq!(read_all(&dir), written);
        let bag = Bag::open(&dir).expect("open");
        let m = bag.metadata();
        assert_eq!(m.relative_file_paths, vec!["run_bag_0.mcap".to_owned()]);
        assert_eq!(m.version, 9);
        assert_eq!(m.ros_distro, "jazzy");
        assert_eq!(m.topics_with_message_count[0].message_count, 500);
        assert_eq!(m.topics_with_message_count[1].message_count, 50);
        assert_eq!(bag.topics()[0].type_name, "rosgraph_msgs/msg/Clock");
        assert_eq!(bag.topics()[0].offered_qos, clock_topic().offered_qos);
        assert_eq!(bag.topics()[1].message_count, 50);
        assert_eq!(m.duration.nanoseconds, 499 * 1_000_000);
    }
}

#[test]
fn a_killed_writer_loses_only_its_open_chunk() {
    let dir = tempdir("kill").join("b");
    let (w, written) = write_bag(&dir, 1000, 100, WriterOptions::default());
    // A kill: no Drop, nothing buffered reaches the file. The last flush
    // was after message 999 (i + 1 = 1000), so write 37 more unflushed.
    let mut w = w;
    let clock = w.add_topic(&clock_topic()).expect("same handle");
    for i in 0..37 {
        w.write(clock, 1_800_000_000_000_000_000 + i, 0, &clock_bytes(9))
            .expect("write");
    }
    std::mem::forget(w);
    assert!(
        matches!(Bag::open(&dir), Err(BagError::Metadata { .. })),
        "a cut bag must not open before reindex"
    );
    let report = reindex(&dir).expect("reindex");
    assert!(report.files[0].rewritten);
    assert_eq!(report.metadata.message_count, written.len() as u64);
    assert_eq!(
        report.metadata.topics_with_message_count[0]
            .topic_metadata
            .type_description_hash,
        clock_topic().type_hash,
        "the type hash survives a reindex"
    );
    assert_eq!(read_all(&dir), written);
    assert!(
        dir.join("b_0.mcap.cut").exists(),
        "the cut original is kept"
    );
    // Reindexing a complete bag changes nothing in its messages.
    let again = reindex(&dir).expect("reindex again");
    assert!(!again.files[0].rewritten);
    assert_eq!(read_all(&dir), written);
}

#[test]
fn bad_input_is_named() {
    let dir = tempdir("bad");
    std::fs::write(dir.join("x"), "x").expect("write");
    assert!(matches!(
        BagWriter::create(&dir, WriterOptions::default()),
        Err(BagError::NotEmpty { .. })
    ));
    let empty = tempdir("bad-empty");
    let e = reindex(&empty).expect_err("no storage");
    assert!(e.to_string().contains("no .mcap"), "{e}");
    std::fs::write(empty.join("junk.mcap"), b"not an mcap file").expect("write");
    let e = reindex(&empty).expect_err("bad magic");
    assert!(e.to_string().contains("bad magic"), "{e}");
    let e = Bag::open(&tempdir("bad-none")).err().expect("no metadata");
    assert!(e.to_string().contains("reindex"), "{e}");
    let bag = tempdir("bad-type").join("b");
    let mut w = BagWriter::create(&bag, WriterOptions::default()).expect("create");
    w.add_topic(&clock_topic()).expect("clock");
    let mut wrong = clock_topic();
    wrong.type_name = "std_msgs/msg/String".into();
    let e = w.add_topic(&wrong).expect_err("other type");
    assert!(e.to_string().contains("rosgraph_msgs/msg/Clock"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// Cut the storage file anywhere: reindex recovers a prefix of what was
    /// written that holds at least every message of the chunks that ended
    /// before the cut.
    #[test]
    fn any_cut_recovers_a_prefix(cut_frac in 0.0f64..1.0, zstd in any::<bool>()) {
        let compression = if zstd { Compression::Zstd } else { Compression::None };
        let src = tempdir("cut-src").join("b");
        let (w, written) = write_bag(&src, 400, 400, WriterOptions { compression, chunk_size: 1024 });
        w.finish().expect("finish");
        let bytes = std::fs::read(src.join("b_0.mcap")).expect("read");
        let cut = ((bytes.len() as f64) * cut_frac) as usize;
        let dst = tempdir("cut-dst").join("b");
        std::fs::create_dir_all(&dst).expect("dir");
        std::fs::write(dst.join("b_0.mcap"), &bytes[..cut.max(8)]).expect("write");
        match reindex(&dst) {
            Ok(report) => {
                let got = read_all(&dst);
                prop_assert_eq!(report.metadata.message_count, got.len() as u64);
                prop_assert_eq!(&written[..got.len()], &got[..]);
                // Chunks are ~1 KiB of 16-byte messages plus headers: a cut
                // loses at most about two chunks' worth.
                let lost_bytes = (written.len() - got.len()) * 40;
                prop_assert!(lost_bytes <= bytes.len() - cut + 2 * 1024 + 512, "lost {} messages at cut {}", written.len() - got.len(), cut);
            }
            Err(e) => prop_assert!(cut < 64, "reindex failed at cut {}: {}", cut, e),
        }
    }
}

/// Reads everything `dir` gives, whatever it holds: open, every message,
/// and (on a copy) reindex; errors are fine, a panic is not.
fn read_whatever(dir: &Path) -> (usize, usize) {
    let (mut ok, mut bad) = (0, 0);
    if let Ok(bag) = Bag::open(dir) {
        for m in bag.messages().take(100_000) {
            match m {
                Ok(m) => {
                    assert!(m.topic < bag.topics().len(), "topic index in range");
                    ok += 1;
                }
                Err(_) => bad += 1,
            }
        }
    }
    let _ = reindex(dir);
    (ok, bad)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    /// A bag whose storage file or metadata had bytes overwritten (a bad
    /// disk, a partial copy) is read as far as it can be or refused with
    /// an error: never a panic, in the reader or in reindex.
    #[test]
    fn damaged_bags_are_errors_not_panics(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..16),
        zstd in any::<bool>(),
        metadata in any::<bool>(),
    ) {
        let compression = if zstd { Compression::Zstd } else { Compression::None };
        let src = tempdir("damage").join("b");
        let (w, _) = write_bag(&src, 120, 40, WriterOptions { compression, chunk_size: 512 });
        w.finish().expect("finish");
        let file = src.join(if metadata { "metadata.yaml" } else { "b_0.mcap" });
        let mut bytes = std::fs::read(&file).expect("read");
        for (at, v) in edits {
            let i = at.index(bytes.len());
            bytes[i] = v;
        }
        std::fs::write(&file, &bytes).expect("write");
        read_whatever(&src);
        let _ = std::fs::remove_dir_all(src.parent().expect("parent"));
    }

    /// Random bytes as the storage file.
    #[test]
    fn random_storage_files_are_errors_not_panics(
        bytes in prop::collection::vec(any::<u8>(), 0..2048),
        magic in any::<bool>(),
    ) {
        let src = tempdir("random").join("b");
        let (w, _) = write_bag(&src, 5, 5, WriterOptions { compression: Compression::None, chunk_size: 512 });
        w.finish().expect("finish");
        let mut data = if magic { b"\x89MCAP0\r\n".to_vec() } else { Vec::new() };
        data.extend_from_slice(&bytes);
        std::fs::write(src.join("b_0.mcap"), &data).expect("write");
        read_whatever(&src);
        let _ = std::fs::remove_dir_all(src.parent().expect("parent"));
    }
}
