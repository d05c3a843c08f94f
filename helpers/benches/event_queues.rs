//! The event-queue suite: every pending-event structure (`SchedulerType`) on the workload
//! shapes a simulation meets, real ones and synthetic ones; prints, per workload, the fastest
//! wall time of each structure and how the default (the ladder) compares with the best.
//!
//! Run it when the queue changes: `cargo bench -p iodsim-helpers --bench event_queues`
//! (release profile; a few minutes). Arguments filter the workloads by name (`-- tcp timers`);
//! `IODSIM_BENCH_SCHEDULERS` runs some structures only (`ladder,heap`, say, for a profile);
//! `IODSIM_BENCH_REPEATS` sets the runs per structure (default 3, the fastest counts; the
//! structures take turns so that a slow minute of the host hits them all). The figures are in
//! `docs/ns3-comparison/README.md`.
//!
//! The rule: on no workload is the ladder more than 10 % slower than the best structure; a
//! line that breaks it ends in `SLOWER`.
//!
//! Workloads:
//! - **tcp bulk transfer**: the `tcp_transfer` bench (100 MB over 1 Gbps, 683k events: TCP's
//!   per-segment events and timers, and TIME_WAIT 240 s after);
//! - **wifi telemetry**: the `wifi_telemetry` bench, 100 stations, 10 s of traffic (a frame's
//!   arrivals at every PHY within nanoseconds, then silence);
//! - **hold**: 10,000 pending events, each run schedules one successor at a pseudo-random delay
//!   in [0, 1 ms), 10 M events; and the same with one event far in the future (a stop time);
//! - **timers at one instant**: 10,000 periodic 1 ms timers, all aligned;
//! - **bursts a few ns apart**: every 1 ms a transmission reaches 200 receivers a few
//!   nanoseconds apart, each of which ends its reception 100 µs later;
//! - **far future**: the hold model where one event in 64 also arms a timer 240 s ahead
//!   (TIME_WAIT, lease and stop times piling up beyond the busy present);
//! - **re-armed timers**: 1,000 connections each re-arming a 200 ms timeout (cancel, schedule)
//!   at every step, steps a pseudo-random [0, 1 ms) apart: nearly every entry in the queue is
//!   a cancelled one;
//! - **up front**: 1,000,000 events at pseudo-random times within a second, scheduled before the
//!   run; and the same with 90 % of them cancelled before the run.

use common::env_or;
use iodsim_core::{EventId, ObjectId, SchedulerKind, Simulation, Time};
use std::time::Instant;

mod common;
#[path = "../../models/benches/common/tcp_bulk.rs"]
mod tcp_bulk;
#[path = "common/wifi_cell.rs"]
mod wifi_cell;

/// The structures compared: the default, its predecessor (iodsim's calendar queue of commit
/// d6632fd), a binary heap, and ns-3's default (an ordered map). The sorted list is left out:
/// O(n) insertions take minutes here.
const KINDS: [SchedulerKind; 4] =
    [SchedulerKind::Ladder, SchedulerKind::Calendar, SchedulerKind::Heap, SchedulerKind::Map];

/// Events of the synthetic workloads.
const EVENTS: u64 = 10_000_000;

/// A 64-bit LCG (Knuth's MMIX constants): cheap, deterministic delays.
fn next(state: u64) -> u64 {
    state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407)
}
/// A delay in [0, 1 ms).
fn delay(state: u64) -> Time {
    Time::from_nanos(((state >> 33) % 1_000_000) as i64)
}

/// Whether the synthetic workload has scheduled its share of events.
fn enough(sim: &Simulation) -> bool {
    sim.events_executed() + sim.events_pending() as u64 >= EVENTS
}

fn hold(sim: &mut Simulation, target: ObjectId, state: u64) {
    if enough(sim) {
        return;
    }
    let s = next(state);
    sim.schedule_call(delay(s), hold, target, s).unwrap();
}

fn hold_setup(sim: &mut Simulation) {
    let mut s = 1;
    for _ in 0..10_000 {
        s = next(s);
        sim.schedule_call(delay(s), hold, ObjectId::NONE, s).unwrap();
    }
}

fn periodic(sim: &mut Simulation, target: ObjectId, state: u64) {
    if !enough(sim) {
        sim.schedule_call(Time::from_millis(1), periodic, target, state).unwrap();
    }
}

/// A transmission: 200 receptions start a few nanoseconds apart (distances differ by a metre
/// or two), and the next transmission is 1 ms later.
fn transmit(sim: &mut Simulation, target: ObjectId, state: u64) {
    if enough(sim) {
        return;
    }
    let mut s = state;
    let mut at = Time::ZERO;
    for _ in 0..200 {
        s = next(s);
        at += Time::from_nanos(1 + (s >> 61) as i64);
        sim.schedule_call(at, start_reception, target, 0).unwrap();
    }
    sim.schedule_call(Time::from_millis(1), transmit, target, s).unwrap();
}

fn start_reception(sim: &mut Simulation, target: ObjectId, _: u64) {
    sim.schedule_call(Time::from_micros(100), |_, _, _| {}, target, 0).unwrap();
}

fn hold_with_far_timers(sim: &mut Simulation, target: ObjectId, state: u64) {
    if enough(sim) {
        return;
    }
    let s = next(state);
    if s >> 58 == 0 {
        sim.schedule_call(Time::from_secs(240), |_, _, _| {}, target, 0).unwrap();
    }
    sim.schedule_call(delay(s), hold_with_far_timers, target, s).unwrap();
}

/// The timeout of every connection of the re-armed timers workload.
#[derive(Default)]
struct Timeouts(Vec<Option<EventId>>);

fn step(sim: &mut Simulation, target: ObjectId, state: u64) {
    if enough(sim) {
        return;
    }
    let connection = (state >> 40) as usize % 1_000;
    let armed = sim.extension_mut::<Timeouts>().0[connection].take();
    if let Some(id) = armed {
        sim.cancel(id);
    }
    let id = sim.schedule_call(Time::from_millis(200), |_, _, _| {}, target, 0).unwrap();
    sim.extension_mut::<Timeouts>().0[connection] = Some(id);
    let s = next(state);
    sim.schedule_call(delay(s), step, target, (s & !(0xffff << 40)) | ((connection as u64) << 40)).unwrap();
}

fn up_front(sim: &mut Simulation, cancel_nine_in_ten: bool) {
    let mut s = 7;
    for i in 0..1_000_000u64 {
        s = next(s);
        let id = sim
            .schedule_call(
                Time::from_nanos((s >> 24) as i64 % 1_000_000_000),
                |_, _, _| {},
                ObjectId::NONE,
                s,
            )
            .unwrap();
        if cancel_nine_in_ten && i % 10 != 0 {
            sim.cancel(id);
        }
    }
}

/// What a workload checks after its run (that the transfer completed, say).
type Check = Box<dyn FnOnce(&Simulation)>;

/// One workload: its name and how to set it up in a fresh simulation (the run follows).
struct Workload {
    name: &'static str,
    setup: Box<dyn Fn(&mut Simulation) -> Check>,
}

/// A synthetic workload: nothing to check but the event count, which every kind must agree on.
fn synthetic(setup: impl Fn(&mut Simulation) + 'static) -> Box<dyn Fn(&mut Simulation) -> Check> {
    Box::new(move |sim| {
        setup(sim);
        Box::new(|_| {})
    })
}

fn workloads() -> Vec<Workload> {
    let mb = env_or("IODSIM_BENCH_MB", 100);
    let seconds = env_or("IODSIM_BENCH_SECONDS", 10) as i64;
    let w = |name, setup: Box<dyn Fn(&mut Simulation) -> Check>| Workload { name, setup };
    vec![
        w(
            "tcp bulk transfer",
            Box::new(move |sim| {
                let transfer = tcp_bulk::build(sim, mb * 1_000_000, 536);
                Box::new(move |sim| {
                    transfer.done(sim, mb * 1_000_000);
                })
            }),
        ),
        w(
            "wifi telemetry",
            Box::new(move |sim| {
                wifi_cell::build(sim, 100, seconds);
                Box::new(|sim| {
                    let flows = sim.extension::<common::Flows>().expect("set up");
                    assert!(flows.received * 100 >= flows.sent * 99, "{} of {}", flows.received, flows.sent);
                })
            }),
        ),
        w("hold, 10k pending", synthetic(hold_setup)),
        w(
            "hold, 10k pending, one far event",
            synthetic(|sim| {
                sim.schedule_call(Time::from_secs(1_000_000), |_, _, _| {}, ObjectId::NONE, 0).unwrap();
                hold_setup(sim);
            }),
        ),
        w(
            "timers at one instant, 10k",
            synthetic(|sim| {
                for i in 0..10_000 {
                    sim.schedule_call(Time::ZERO, periodic, ObjectId::NONE, i).unwrap();
                }
            }),
        ),
        w(
            "bursts a few ns apart",
            synthetic(|sim| {
                sim.schedule_call(Time::ZERO, transmit, ObjectId::NONE, 3).unwrap();
            }),
        ),
        w(
            "far future, 1 in 64 arms 240 s",
            synthetic(|sim| {
                let mut s = 1;
                for _ in 0..10_000 {
                    s = next(s);
                    sim.schedule_call(delay(s), hold_with_far_timers, ObjectId::NONE, s).unwrap();
                }
            }),
        ),
        w(
            "re-armed timers, 1k connections",
            synthetic(|sim| {
                sim.extension_mut::<Timeouts>().0 = vec![None; 1_000];
                for c in 0..1_000u64 {
                    sim.schedule_call(delay(next(c)), step, ObjectId::NONE, c << 40).unwrap();
                }
            }),
        ),
        w("up front, 1M", synthetic(|sim| up_front(sim, false))),
        w("up front, 1M, 90 % cancelled", synthetic(|sim| up_front(sim, true))),
    ]
}

/// Wall time of setting up and running `workload` with `kind`, and the events run.
fn run_once(workload: &Workload, kind: SchedulerKind) -> (f64, u64) {
    let mut sim = Simulation::new();
    sim.set_global("SchedulerType", kind.name()).expect("a scheduler kind");
    let start = Instant::now();
    let check = (workload.setup)(&mut sim);
    sim.run().expect("run");
    let secs = start.elapsed().as_secs_f64();
    check(&sim);
    (secs, sim.events_executed())
}

/// The short name of a kind in the table (`ladder` for `ns3::LadderScheduler`).
fn short(kind: SchedulerKind) -> String {
    kind.name().trim_start_matches("ns3::").trim_end_matches("Scheduler").to_lowercase()
}

fn main() {
    iodsim_models::link();
    let only = std::env::var("IODSIM_BENCH_SCHEDULERS").unwrap_or_default();
    let kinds: Vec<SchedulerKind> =
        KINDS.into_iter().filter(|&k| only.is_empty() || only.split(',').any(|o| o == short(k))).collect();
    let filters: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let repeats = env_or("IODSIM_BENCH_REPEATS", 3).max(1);
    print!("{:<34} {:>10}", "workload (fastest of runs, s)", "events");
    for &kind in &kinds {
        print!(" {:>10}", short(kind));
    }
    println!("  {} / best", short(kinds[0]));
    for workload in workloads() {
        if !filters.is_empty() && !filters.iter().any(|f| workload.name.contains(f.as_str())) {
            continue;
        }
        let mut best = vec![f64::INFINITY; kinds.len()];
        let mut events = None;
        for _ in 0..repeats {
            for (k, &kind) in kinds.iter().enumerate() {
                let (secs, n) = run_once(&workload, kind);
                assert!(events.is_none_or(|e| e == n), "{kind:?} ran {n} events, another kind {events:?}");
                events = Some(n);
                best[k] = best[k].min(secs);
            }
        }
        print!("{:<34} {:>10}", workload.name, events.unwrap_or(0));
        for &secs in &best {
            print!(" {secs:>10.3}");
        }
        let fastest = best.iter().copied().fold(f64::INFINITY, f64::min);
        let ratio = best[0] / fastest;
        println!("  {ratio:>5.2}{}", if ratio > 1.10 { "  SLOWER" } else { "" });
    }
    common::print_peak_rss();
}
