//! What the end-to-end tests that start real processes share: the
//! repository root, the folder of the release binaries, fresh temporary
//! folders and children killed whatever happens. Each test crate uses a
//! part of it.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Child;

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `SPATIAL_EE_BIN_DIR` (launch_scripts/test.sh sets it) or
/// `target/release`, after checking that each of `needed` is there.
pub fn bin_dir(needed: &[&str]) -> PathBuf {
    let dir = std::env::var_os("SPATIAL_EE_BIN_DIR")
        .map_or_else(|| root().join("target/release"), PathBuf::from);
    for b in needed {
        assert!(
            dir.join(b).exists(),
            "{} missing: build with `cargo build --release --bins` (launch_scripts/test.sh does)",
            dir.join(b).display()
        );
    }
    dir
}

/// A new, empty folder `spatial-ee-<test>-<pid>-<name>` in the temp dir.
pub fn tmp(test: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("spatial-ee-{test}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir
}

/// Child processes, killed and reaped when dropped (a failing assertion
/// leaves nothing running).
pub struct Kill(pub Vec<Child>);

impl Drop for Kill {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}
