//! The results folder and files that never look complete before they are.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The results folder of a run, named as IoD-Sim names it: an absolute `resultsPath` is used as
/// given; a relative one (or `--results-dir`) gets a sub-folder `<name>-<YYYY-MM-DD.HH-MM-SS>`
/// (a `-2`, `-3`, ... is appended if that folder already exists, so a run never mixes its files
/// with another's).
pub fn results_folder(
    results_path: &str,
    override_dir: Option<&Path>,
    name: &str,
    stamp: &str,
) -> io::Result<PathBuf> {
    let base = match override_dir {
        Some(dir) => dir.to_path_buf(),
        None if Path::new(results_path).is_absolute() => {
            let dir = PathBuf::from(results_path);
            fs::create_dir_all(&dir)?;
            return Ok(dir);
        }
        None => std::env::current_dir()?.join(results_path.trim_end_matches('/')),
    };
    let mut dir = base.join(format!("{name}-{stamp}"));
    let mut n = 2;
    while dir.exists() {
        dir = base.join(format!("{name}-{stamp}-{n}"));
        n += 1;
    }
    fs::create_dir_all(&dir)?;
    Ok(dir)
}

/// A file written under a temporary name (`.<name>.partial`) and renamed into place by
/// [`AtomicFile::commit`]: an interrupted run leaves no file that looks complete.
pub struct AtomicFile {
    temp: PathBuf,
    target: PathBuf,
    out: io::BufWriter<fs::File>,
}

impl AtomicFile {
    /// Starts writing `dir/name`.
    pub fn create(dir: &Path, name: &str) -> io::Result<AtomicFile> {
        let temp = dir.join(format!(".{name}.partial"));
        let out = io::BufWriter::new(fs::File::create(&temp)?);
        Ok(AtomicFile { temp, target: dir.join(name), out })
    }

    /// Flushes and renames the file into place. Not synced to disk: the rename makes the
    /// file appear whole or not at all to anyone who interrupts the run (a signal, a panic, a
    /// job limit); surviving an operating-system crash would need an fsync per file, which
    /// cost paper_s1 a quarter of its wall time (the kernel's write-back, charged to the caller).
    pub fn commit(mut self) -> io::Result<PathBuf> {
        self.out.flush()?;
        fs::rename(&self.temp, &self.target)?;
        Ok(self.target)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.out.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// Writes a whole file atomically.
pub fn write_atomic(dir: &Path, name: &str, content: &[u8]) -> io::Result<PathBuf> {
    let mut f = AtomicFile::create(dir, name)?;
    f.write_all(content)?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_are_named_like_iodsim_and_never_reused() {
        let tmp = std::env::temp_dir().join(format!("iodsim-results-{}", std::process::id()));
        let a = results_folder("x/", Some(&tmp), "s1", "2026-01-01.00-00-00").unwrap();
        let b = results_folder("x/", Some(&tmp), "s1", "2026-01-01.00-00-00").unwrap();
        assert!(a.ends_with("s1-2026-01-01.00-00-00") && b.ends_with("s1-2026-01-01.00-00-00-2"));
        let f = AtomicFile::create(&a, "report.xml").unwrap();
        assert!(!a.join("report.xml").exists(), "not visible before commit");
        f.commit().unwrap();
        assert!(a.join("report.xml").exists() && !a.join(".report.xml.partial").exists());
        fs::remove_dir_all(&tmp).unwrap();
    }
}
