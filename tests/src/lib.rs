//! Integration tests live in it/. This library holds what they share.

use std::path::{Path, PathBuf};

/// A fresh directory under the system's temporary directory, removed with everything in it
/// when dropped, also when the test fails: test runs must not pile results folders up in /tmp.
pub struct ScratchDir(PathBuf);

impl ScratchDir {
    /// `iodsim-it-<name>-<process id>`, emptied if it exists.
    pub fn new(name: &str) -> ScratchDir {
        let dir = std::env::temp_dir().join(format!("iodsim-it-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
        ScratchDir(dir)
    }
}

impl std::ops::Deref for ScratchDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
