//! Whole runs: the default mission writes a complete results folder, and the same scenario,
//! seed and run give byte-identical results apart from wall-clock fields.

use iodsim_core::SchedulerKind;
use iodsim_scenarios::run::{run, RunOptions};
use iodsim_scenarios::scenario::{build, jsonc, Options};
use std::path::{Path, PathBuf};

fn default_mission() -> serde_json::Value {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/default.json"))
            .unwrap();
    jsonc::parse(&text).unwrap()
}

fn run_into(dir: &Path) -> PathBuf {
    run_with(dir, SchedulerKind::default())
}

/// The default mission with its events kept in order by a `kind` structure.
fn run_with(dir: &Path, kind: SchedulerKind) -> PathBuf {
    let mut s = build(&default_mission(), Path::new("default.json"), Options::default()).unwrap();
    s.sim.set_global("SchedulerType", kind.name()).unwrap();
    let options =
        RunOptions { results_dir: Some(dir.to_path_buf()), progress: false, ..RunOptions::default() };
    run(&mut s, &options).unwrap().results
}

/// `executedAt` and the wall-clock duration are the only fields allowed to differ.
fn without_wall_clock(xml: &str) -> String {
    xml.lines()
        .map(|l| {
            if l.contains("executedAt=") {
                l.split(" executedAt=").next().unwrap().to_string()
            } else if l.trim_start().starts_with("<real>") {
                "<real/>".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every file of two results folders is the same but the wall-clock ones (progress.log, and
/// summary.xml's two fields): the CSV files, the Wi-Fi captures and ASCII traces, the routing
/// tables.
fn assert_same_results(a: &Path, b: &Path, what: &str) {
    let mut compared = 0;
    for entry in std::fs::read_dir(a).unwrap().flatten() {
        let f = entry.file_name().to_string_lossy().into_owned();
        if f == "progress.log" || f == "summary.xml" {
            continue;
        }
        let (x, y) = (std::fs::read(a.join(&f)).unwrap(), std::fs::read(b.join(&f)).unwrap());
        assert!(!x.is_empty() || f == "scenario.log", "{f} has content");
        assert_eq!(x, y, "{f} differs between {what}");
        compared += 1;
    }
    assert!(compared >= 10, "the Wi-Fi traces are among the files compared ({compared})");
    let (x, y) = (
        std::fs::read_to_string(a.join("summary.xml")).unwrap(),
        std::fs::read_to_string(b.join("summary.xml")).unwrap(),
    );
    assert_eq!(without_wall_clock(&x), without_wall_clock(&y), "summary.xml differs between {what}");
    assert!(x.contains("<Drones>") && x.contains("<typeID>ns3::InputPeripheral</typeID>"));
}

#[test]
fn the_same_run_twice_gives_identical_results() {
    let base = iodsim_tests::ScratchDir::new("run");
    let a = run_into(&base.join("a"));
    let b = run_into(&base.join("b"));
    assert_same_results(&a, &b, "identical runs");
    let names: Vec<String> = std::fs::read_dir(&a)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.ends_with(".partial")), "no partial files left: {names:?}");
}

/// The scheduler is a matter of speed: every `SchedulerType` runs the events in the same order,
/// so the results are the same files.
#[test]
fn every_scheduler_type_gives_the_same_results() {
    let base = iodsim_tests::ScratchDir::new("schedulers");
    let ladder = run_with(&base.join("ladder"), SchedulerKind::Ladder);
    for kind in SchedulerKind::ALL.into_iter().skip(1) {
        let other = run_with(&base.join(kind.name().trim_start_matches("ns3::")), kind);
        assert_same_results(&ladder, &other, &format!("the ladder and {}", kind.name()));
    }
}

#[test]
fn the_default_mission_flies_through_its_region_and_drains_its_batteries() {
    let base = iodsim_tests::ScratchDir::new("mission");
    let dir = run_into(&base);
    let states = std::fs::read_to_string(dir.join("peripheral_states.csv")).unwrap();
    assert!(states.lines().any(|l| l.starts_with("0,1,") && l.ends_with("IDLE,ON")), "{states}");
    let energy = std::fs::read_to_string(dir.join("energy.csv")).unwrap();
    let last: Vec<f64> = energy
        .lines()
        .rfind(|l| l.starts_with("0,"))
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    // 60 s at about 25-37 W drains 1.5-2.3 kJ of the 5 kJ battery.
    let used = 5000.0 - last[7];
    assert!((1400.0..2400.0).contains(&used), "used {used} J");
}

/// A finished scenario keeps its world for inspection, and refuses a second run instead of
/// writing a second, empty results folder.
#[test]
fn a_scenario_runs_once_and_keeps_its_world() {
    let dir = iodsim_tests::ScratchDir::new("run-once");
    let mut s = build(&default_mission(), Path::new("default.json"), Options::default()).unwrap();
    let options =
        RunOptions { results_dir: Some(dir.to_path_buf()), progress: false, ..RunOptions::default() };
    let summary = run(&mut s, &options).unwrap();
    assert_eq!(s.sim.events_executed(), summary.events);
    assert!((s.sim.now().as_secs_f64() - summary.simulated_seconds).abs() < 1e-12);
    let again = run(&mut s, &options).unwrap_err();
    assert!(again.to_string().contains("already run"), "{again}");
    assert_eq!(std::fs::read_dir(&*dir).unwrap().count(), 1, "no second results folder");
}
