//! The real dissector the capture tests decode with: `tshark`, skipped with a notice when it is
//! not installed (`.ci/run` installs it).

use std::path::Path;
use std::process::Command;

/// Whether tshark can be run; prints a notice naming `what` is skipped if not.
pub fn available(what: &str) -> bool {
    let ok = Command::new("tshark").arg("-v").output().is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("NOTICE: tshark is not installed; skipping {what} (apt-get install tshark)");
    }
    ok
}

/// Per frame, the requested fields (first occurrence), with tshark's `-o` preferences.
pub fn fields(file: &Path, prefs: &[&str], fields: &[&str]) -> Vec<Vec<String>> {
    let mut cmd = Command::new("tshark");
    cmd.arg("-r").arg(file).args(["-n", "-T", "fields", "-E", "separator=|", "-E", "occurrence=f"]);
    for pref in prefs {
        cmd.args(["-o", pref]);
    }
    for f in fields {
        cmd.args(["-e", f]);
    }
    let out = cmd.output().expect("tshark runs");
    assert!(out.status.success(), "tshark failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout)
        .expect("utf-8")
        .lines()
        .map(|l| l.split('|').map(str::to_owned).collect())
        .collect()
}
