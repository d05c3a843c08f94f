//! Whole scenario runs in one process, by phase: `cargo bench -p iodsim-scenarios --bench
//! scenario_run [-- FILE...]` (default: `paper_s1.json` of `../shared/iodsim-scenarios/`).
//!
//! The `iodsim run` wall time of a small scenario is a few tens of milliseconds, and on a
//! shared machine its spread between runs is larger than most changes; this runs each file
//! `ITERATIONS` times (environment variable, default 30) and prints the fastest and the median
//! of each phase: loading the file (parse, validate, build the world), the simulation, and
//! writing the report and CSV files while the trace writer completes the captures. What a fresh
//! process adds is not included: start-up, building the type registry (done once here) and the
//! first touches of memory (about 3 ms for paper_s1 here). Results go to a temporary folder that
//! is removed.

use iodsim_scenarios::run::{run, RunOptions};
use iodsim_scenarios::scenario::{load, Options};
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let files: Vec<PathBuf> =
        std::env::args().skip(1).filter(|a| !a.starts_with("--")).map(PathBuf::from).collect();
    let files = if files.is_empty() {
        vec![PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/iodsim-scenarios/paper_s1.json")]
    } else {
        files
    };
    let iterations: usize = std::env::var("ITERATIONS").ok().and_then(|v| v.parse().ok()).unwrap_or(30);
    let out = std::env::temp_dir().join(format!("iodsim-bench-run-{}", std::process::id()));
    for file in &files {
        if !file.exists() {
            println!("{}: not found, skipped", file.display());
            continue;
        }
        let (mut load_ms, mut sim_ms, mut write_ms, mut total_ms) = (vec![], vec![], vec![], vec![]);
        let mut events = 0;
        for _ in 0..iterations {
            let _ = std::fs::remove_dir_all(&out);
            let start = Instant::now();
            let mut scenario = load(file, Options::default()).unwrap_or_else(|e| panic!("{e}"));
            let loaded = start.elapsed().as_secs_f64() * 1e3;
            let options =
                RunOptions { results_dir: Some(out.clone()), progress: false, ..RunOptions::default() };
            let summary = run(&mut scenario, &options).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            let total = start.elapsed().as_secs_f64() * 1e3;
            let sim = summary.wall_seconds * 1e3;
            events = summary.events;
            load_ms.push(loaded);
            sim_ms.push(sim);
            write_ms.push(total - loaded - sim);
            total_ms.push(total);
        }
        let name =
            file.file_name().map_or_else(|| file.display().to_string(), |n| n.to_string_lossy().into_owned());
        println!("{name}: {events} events, {iterations} runs; fastest / median in ms");
        for (phase, v) in
            [("load", load_ms), ("simulation", sim_ms), ("report", write_ms), ("total", total_ms)]
        {
            let (min, median) = min_median(v);
            println!("  {phase:<11} {min:7.2} {median:7.2}");
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}

fn min_median(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[0], v[v.len() / 2])
}
