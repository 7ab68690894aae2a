//! Temporary folders for the unit tests, removed on drop.

use std::path::{Path, PathBuf};

/// A fresh folder under the temp dir.
pub struct TestDir(PathBuf);

impl TestDir {
    /// An empty folder named after the test.
    pub fn new(name: &str) -> Self {
        let path = std::env::temp_dir().join(format!("sweep-unit-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap();
        Self(path)
    }

    /// A folder holding `base.yaml`, a small valid zone config.
    pub fn with_base(name: &str) -> Self {
        let d = Self::new(name);
        std::fs::write(
            d.path().join("base.yaml"),
            "name: unit\ngenerations: 2\npopulation: {initial: 4}\npairing: {method: zones, radius: 10}\nzones: {count: 3}\n",
        )
        .unwrap();
        d
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TestDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
