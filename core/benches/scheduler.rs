//! Scheduler throughput, measured as a bench binary (`cargo bench -p iodsim-core --bench
//! scheduler`). The two workloads of the Core issue, and two more:
//! - steady state ("hold model"): 10,000 pending events; every event schedules one successor at
//!   a pseudo-random delay, until 10 million events have run; also with one event far in the
//!   future pending (a stop time: it stretches the queue's first rung);
//! - 10,000 aligned periodic timers (bursts of simultaneous events), until 10 million events;
//! - 1,000,000 events with pseudo-random times scheduled up front, then run; and the same again
//!   in the simulation that ran them (its queue has the memory: no page faults on fresh memory).
//!
//! Each workload runs with the allocation-free `schedule_call` form and with closures that
//! capture 16 bytes (one small allocation per event). Times include scheduling the initial
//! events.

use iodsim_core::{ObjectId, Simulation, Time};
use std::hint::black_box;
use std::time::Instant;

const PENDING: u64 = 10_000;
const HOLD_EVENTS: u64 = 10_000_000;
const UPFRONT: u64 = 1_000_000;

/// A 64-bit LCG (Knuth's MMIX constants): cheap, deterministic delays in [0, 1 ms).
fn next(state: u64) -> u64 {
    state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407)
}
fn delay(state: u64) -> Time {
    Time::from_nanos(((state >> 33) % 1_000_000) as i64)
}

fn hold_call(sim: &mut Simulation, target: ObjectId, state: u64) {
    if sim.events_executed() + sim.events_pending() as u64 >= HOLD_EVENTS {
        return;
    }
    let s = next(state);
    sim.schedule_call(delay(s), hold_call, target, s).unwrap();
}

/// A periodic timer: every event reschedules itself one period later (all timers aligned, so
/// 10,000 events share each instant: the burst pattern of many nodes with the same timer).
fn periodic(sim: &mut Simulation, target: ObjectId, state: u64) {
    if sim.events_executed() + sim.events_pending() as u64 >= HOLD_EVENTS {
        return;
    }
    sim.schedule_call(Time::from_millis(1), periodic, target, state).unwrap();
}

fn hold_closure(sim: &mut Simulation, state: u64, extra: u64) {
    if sim.events_executed() + sim.events_pending() as u64 >= HOLD_EVENTS {
        return;
    }
    let s = next(state);
    sim.schedule(delay(s), move |sim| hold_closure(sim, s, black_box(extra))).unwrap();
}

/// Runs one workload unless the command line names others (`cargo bench --bench scheduler --
/// "up front"` runs the workloads whose names contain "up front").
fn measure(name: &str, setup: impl FnOnce(&mut Simulation)) {
    measure_in(name, Simulation::new(), setup);
}

/// Whether the command line asks for the workload `name`.
fn wanted(name: &str) -> bool {
    let filters: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    filters.is_empty() || filters.iter().any(|f| name.contains(f.as_str()))
}

fn measure_in(name: &str, mut sim: Simulation, setup: impl FnOnce(&mut Simulation)) {
    if !wanted(name) {
        return;
    }
    let executed_before = sim.events_executed();
    // Scheduling counts: a queue can defer its sorting work from insertion to removal.
    let start = Instant::now();
    setup(&mut sim);
    let scheduled = start.elapsed().as_secs_f64();
    sim.run().unwrap();
    let secs = start.elapsed().as_secs_f64();
    let events = sim.events_executed() - executed_before;
    println!(
        "{name:<48} {events:>10} events {secs:>7.3} s {:>7.2} M events/s  (initial scheduling {scheduled:.3} s)",
        events as f64 / secs / 1e6
    );
}

/// 1,000,000 events at pseudo-random times within the next second.
fn upfront_calls(sim: &mut Simulation) {
    let mut s = 7;
    for _ in 0..UPFRONT {
        s = next(s);
        let delay = Time::from_nanos((s >> 24) as i64 % 1_000_000_000);
        sim.schedule_call(delay, |_, _, _| {}, ObjectId::NONE, s).unwrap();
    }
}

fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmHWM:")).map(|l| l.to_string()))
        .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        .unwrap_or(0)
}

fn main() {
    let target = ObjectId::NONE;
    measure("hold, 10k pending, schedule_call", |sim| {
        let mut s = 1;
        for _ in 0..PENDING {
            s = next(s);
            sim.schedule_call(delay(s), hold_call, target, s).unwrap();
        }
    });
    measure("hold, 10k pending, a far event pending too", |sim| {
        // A stop time far beyond the rest (every scenario has one) stretches the first rung.
        sim.schedule_call(Time::from_secs(1_000_000), |_, _, _| {}, target, 0).unwrap();
        let mut s = 1;
        for _ in 0..PENDING {
            s = next(s);
            sim.schedule_call(delay(s), hold_call, target, s).unwrap();
        }
    });
    measure("hold, 10k pending, closure (16-byte capture)", |sim| {
        let mut s = 1;
        for i in 0..PENDING {
            s = next(s);
            let st = s;
            sim.schedule(delay(s), move |sim| hold_closure(sim, st, i)).unwrap();
        }
    });
    measure("10k aligned periodic timers, schedule_call", |sim| {
        for i in 0..PENDING {
            sim.schedule_call(Time::ZERO, periodic, target, i).unwrap();
        }
    });
    measure("1M scheduled up front, schedule_call", upfront_calls);
    // The same again in a simulation that has run it once: its queue keeps the memory, so
    // this is the cost without the kernel's page faults on fresh memory.
    let name = "1M scheduled up front again, schedule_call";
    if wanted(name) {
        let mut sim = Simulation::new();
        upfront_calls(&mut sim);
        sim.run().unwrap();
        measure_in(name, sim, upfront_calls);
    }
    measure("1M scheduled up front, closure (16-byte capture)", |sim| {
        let mut s = 7;
        for i in 0..UPFRONT {
            s = next(s);
            sim.schedule(Time::from_nanos((s >> 24) as i64 % 1_000_000_000), move |_| {
                black_box((s, i));
            })
            .unwrap();
        }
    });
    println!("peak RSS {} KiB", peak_rss_kib());
}
