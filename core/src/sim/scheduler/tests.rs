//! The ordering contract, checked on every kind of pending-event structure.

use super::*;
use proptest::prelude::*;

/// The kinds whose insertions are not O(n) (the sorted list is checked on smaller inputs).
fn fast_kinds() -> impl Iterator<Item = SchedulerKind> {
    SchedulerKind::ALL.into_iter().filter(|&k| k != SchedulerKind::List)
}

#[test]
fn ids_order_by_time_then_sequence_including_negative_times() {
    let id = |t: i64, seq: u64| EventId { seq, time: Time::from_nanos(t) };
    assert!(id(-5, 9).order() < id(0, 0).order());
    assert!(id(3, 1).order() < id(3, 2).order() && id(3, 2).order() < id(4, 0).order());
    assert_eq!(unbiased(biased(Time::from_nanos(-7))), Time::from_nanos(-7));
}

#[test]
fn equal_times_run_in_insertion_order() {
    for kind in SchedulerKind::ALL {
        let mut s = Scheduler::new(kind);
        for i in 0..5 {
            s.insert(Time::from_secs(1), 0, i);
        }
        s.insert(Time::ZERO, 0, 99);
        let order: Vec<i32> = std::iter::from_fn(|| s.pop().map(|d| d.action)).collect();
        assert_eq!(order, [99, 0, 1, 2, 3, 4], "{kind:?}");
    }
}

#[test]
fn extreme_times_keep_their_order() {
    // A few (one bucket's worth over the whole range) and enough to be spread over rungs,
    // crowded at both ends.
    for kind in SchedulerKind::ALL {
        for rounds in [1, 40] {
            extreme_times_in_order(kind, rounds);
        }
    }
}

fn extreme_times_in_order(kind: SchedulerKind, rounds: usize) {
    let mut s = Scheduler::new(kind);
    let times = [i64::MAX, i64::MIN, 0, i64::MAX - 1, -1, i64::MAX, 1 << 40, i64::MIN + 1];
    for round in 0..rounds {
        for &t in &times {
            s.insert(Time::from_nanos(t), 0, round);
        }
    }
    let mut last = (i64::MIN, 0);
    let mut n = 0;
    while let Some(d) = s.pop() {
        let key = (d.id.time().as_nanos(), d.id.seq());
        assert!(n == 0 || key > last, "{key:?} after {last:?}");
        last = key;
        n += 1;
    }
    assert_eq!(n, rounds * times.len());
}

#[test]
fn cancel_is_exact_and_once() {
    for kind in SchedulerKind::ALL {
        let mut s = Scheduler::new(kind);
        let a = s.insert(Time::from_secs(1), 0, 'a');
        let b = s.insert(Time::from_secs(1), 0, 'b');
        assert!(s.cancel(a));
        assert!(!s.cancel(a));
        assert!(!s.is_pending(a) && s.is_pending(b));
        assert_eq!(s.len(), 1);
        assert_eq!(s.pop().unwrap().action, 'b');
        // b ran: its id must not cancel anything any more.
        let c = s.insert(Time::from_secs(2), 0, 'c');
        assert!(!s.cancel(b));
        assert!(!s.is_pending(b) && s.is_pending(c));
        assert_eq!(s.peek_time(), Some(Time::from_secs(2)));
    }
}

#[test]
fn a_million_events_come_out_sorted_and_clear_forgets_them() {
    for kind in fast_kinds() {
        let mut s = Scheduler::new(kind);
        let mut x = 7u64;
        let mut ids = Vec::new();
        for i in 0..1_000_000u32 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            // Every 64th event shares an instant with a burst of others.
            let t = if i % 64 == 0 { 500_000_000 } else { (x >> 34) as i64 };
            ids.push(s.insert(Time::from_nanos(t), 0, i));
        }
        let mut last = (i64::MIN, 0u64);
        let mut n = 0;
        while let Some(d) = s.pop() {
            let key = (d.id.time().as_nanos(), d.id.seq());
            assert!(key > last, "{key:?} after {last:?}");
            last = key;
            n += 1;
            if n == 10 {
                assert!(!s.is_pending(d.id) && s.is_pending(ids[0]) == (ids[0].time() > d.id.time()));
            }
        }
        assert_eq!(n, 1_000_000, "{kind:?}");
        let a = s.insert(Time::from_secs(9), 0, 0);
        s.clear();
        assert!(!s.is_pending(a) && s.is_empty() && s.pop().is_none());
        let b = s.insert(Time::from_secs(1), 0, 1);
        assert!(s.is_pending(b));
        assert_eq!(s.pop().map(|d| d.action), Some(1));
    }
}

/// The hold model (every event run schedules one more, a little later), with and without a
/// stop time far beyond the rest: rungs are built, crowded and exhausted over and over, and
/// insertions land in every tier.
#[test]
fn hold_model_runs_in_order_with_a_far_event_pending() {
    let next = |x: u64| x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let delay = |x: u64| Time::from_nanos(((x >> 33) % 1_000_000) as i64);
    for (kind, far) in fast_kinds().flat_map(|k| [(k, false), (k, true)]) {
        let mut s = Scheduler::new(kind);
        if far {
            s.insert(Time::from_secs(1_000_000), 0, 0);
        }
        // Each event carries its own pseudo-random sequence, as the scheduler bench.
        let mut x = 1;
        for _ in 0..10_000 {
            x = next(x);
            s.insert(delay(x), 0, x);
        }
        let mut last = (Time::ZERO, 0);
        for _ in 0..300_000 {
            let d = s.pop().unwrap();
            let key = (d.id.time(), d.id.seq());
            assert!(key > last, "{key:?} after {last:?}");
            last = key;
            let x = next(d.action);
            s.insert(d.id.time() + delay(x), 0, x);
        }
        assert_eq!(s.len(), 10_000 + usize::from(far));
    }
}

/// A rung's last bucket reaches past the rung's end (buckets have power-of-two widths). Once
/// it is handed out, a time between the two belongs to the rung outside, not among the
/// sorted entries, nor in a finer rung spread from that bucket: either would run it before
/// an earlier entry of the outer rung.
#[test]
fn a_time_past_an_exhausted_rung_goes_to_the_rung_outside() {
    // 47 entries in the last bucket are sorted; 49 are spread over a finer rung.
    for (kind, crowd) in SchedulerKind::ALL.into_iter().flat_map(|k| [(k, 47), (k, 49)]) {
        let mut s = Scheduler::new(kind);
        let t = Time::from_nanos;
        // Rung 0 over [0, 4096) in buckets of 512; its bucket [1024, 1536) is spread over a
        // rung of 64 ns buckets from 1030, whose last one, from 1478, ends at 1542.
        let mut times = vec![0, 1030, 1031, 1537, 4095];
        times.extend(1480..1480 + crowd);
        for &time in &times {
            s.insert(t(time), 0, time);
        }
        let popped: Vec<i64> = (0..4).map(|_| s.pop().unwrap().action).collect();
        assert_eq!(popped, [0, 1030, 1031, 1480]);
        s.insert(t(1540), 0, 1540);
        let rest: Vec<i64> = std::iter::from_fn(|| s.pop().map(|d| d.action)).collect();
        let mut expected: Vec<i64> = (1481..1480 + crowd).chain([1537, 1540, 4095]).collect();
        expected.sort();
        assert_eq!(rest, expected, "{kind:?}, {crowd} in the last bucket");
    }
}

#[derive(Clone, Debug)]
enum Op {
    Insert(i64),
    /// Many insertions at once (crowded buckets, finer rungs), spread over `[0, span)`.
    Burst(u16, i64),
    /// Many insertions in increasing order, `step` apart: a long sorted run that later
    /// insertions land inside (the ladder spreads such a bottom over a finer rung).
    Ascending(u16, i64),
    /// An insertion at the last instant (a stop time at the end of everything).
    Last,
    Cancel(usize),
    Pop,
    /// Moves the pending events into another structure.
    Switch(SchedulerKind),
}

fn kind() -> impl Strategy<Value = SchedulerKind> {
    proptest::sample::select(SchedulerKind::ALL.to_vec())
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        4 => (0i64..20).prop_map(Op::Insert),
        // Sparse, far-apart times: wide rungs whose first bucket holds every near event.
        1 => (0i64..2_000_000_000).prop_map(Op::Insert),
        1 => (1u16..120, prop_oneof![Just(1i64), 1i64..100, 1i64..1_000_000]).prop_map(|(n, span)| Op::Burst(n, span)),
        1 => (1u16..150, 1i64..50).prop_map(|(n, step)| Op::Ascending(n, step)),
        1 => Just(Op::Last),
        1 => any::<usize>().prop_map(Op::Cancel),
        2 => Just(Op::Pop),
    ]
}

/// Mostly the operations of one structure, sometimes a switch to another.
fn ops() -> impl Strategy<Value = Vec<Op>> {
    proptest::collection::vec(prop_oneof![40 => op(), 1 => kind().prop_map(Op::Switch)], 0..400)
}

/// The naive model: the live events as (time, sequence, index) in a sorted set.
#[derive(Default)]
struct Model {
    live: std::collections::BTreeSet<(i64, u64, usize)>,
    /// Every event inserted, by index: its id and time.
    all: Vec<(EventId, i64)>,
}

impl Model {
    fn insert(&mut self, s: &mut Scheduler<usize>, t: i64) {
        let i = self.all.len();
        let id = s.insert(Time::from_nanos(t), 0, i);
        self.live.insert((t, id.seq(), i));
        self.all.push((id, t));
    }
}

proptest! {
    /// Against a naive model: a set sorted by (time, insertion order).
    #[test]
    fn matches_naive_model(start in kind(), ops in ops()) {
        let mut s = Scheduler::new(start);
        let mut m = Model::default();
        let mut now = 0i64;
        for (n, op) in ops.into_iter().enumerate() {
            match op {
                Op::Insert(dt) => m.insert(&mut s, now.saturating_add(dt)),
                Op::Ascending(n, step) => {
                    for k in 0..i64::from(n) {
                        m.insert(&mut s, now.saturating_add(k * step));
                    }
                }
                Op::Last => m.insert(&mut s, i64::MAX),
                Op::Burst(n, span) => {
                    for k in 0..i64::from(n) {
                        m.insert(&mut s, now.saturating_add((k * 7919) % span));
                    }
                }
                Op::Cancel(i) if !m.all.is_empty() => {
                    let i = i % m.all.len();
                    let (id, t) = m.all[i];
                    let live = m.live.remove(&(t, id.seq(), i));
                    prop_assert_eq!(s.is_pending(id), live);
                    prop_assert_eq!(s.cancel(id), live);
                }
                Op::Cancel(_) => {}
                Op::Switch(kind) => {
                    s.set_kind(kind);
                    prop_assert_eq!(s.kind(), kind);
                }
                Op::Pop => {
                    let expected = m.live.pop_first();
                    let got = s.pop();
                    prop_assert_eq!(got.as_ref().map(|d| d.action), expected.map(|e| e.2));
                    if let Some((t, _, _)) = expected {
                        prop_assert!(t >= now);
                        now = t;
                    }
                }
            }
            prop_assert_eq!(s.len(), m.live.len());
            // peek_time scans every entry: checked after every fourth operation.
            if n % 4 == 0 {
                let earliest = m.live.first().map(|e| e.0);
                prop_assert_eq!(s.peek_time().map(|t| t.as_nanos()), earliest);
            }
        }
    }
}
