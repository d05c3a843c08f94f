//! What the bench binaries share: reading their size from the environment and reporting peak
//! memory.

/// The unsigned integer in environment variable `name`, or `default`.
pub fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Peak resident set size in kB (`VmHWM` of /proc/self/status), if the system reports it.
pub fn peak_rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Prints the peak RSS line of a bench report.
pub fn print_peak_rss() {
    match peak_rss_kb() {
        Some(kb) => println!("  peak RSS            {:.1} MB", kb as f64 / 1024.0),
        None => println!("  peak RSS            unavailable (no /proc/self/status)"),
    }
}
