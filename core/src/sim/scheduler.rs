//! The event queue: a ladder queue whose entries carry their actions.
//!
//! IMPORTANT: the ordering contract of the whole simulator lives here. Events run in
//! non-decreasing time; events with equal times run in the order they were scheduled (FIFO by a
//! sequence number that grows with every `insert`). Cancelling is lazy: the event's sequence
//! number goes into a set, and the entry (with its action) is dropped when it surfaces.
//!
//! Why this shape (measured by the `scheduler` bench binary, against ns-3's schedulers on the
//! same workloads). A ladder queue (Tang, Goh and Thng, 2005) keeps three tiers:
//!
//! - **top**: an unsorted list of the far-future entries, appended in O(1);
//! - **rungs**: when the nearer tiers run dry, top is spread over a rung of buckets sized from
//!   its entry count and time span; a bucket too crowded to sort cheaply is spread again over a
//!   finer rung below (up to [`MAX_RUNGS`]). An insertion lands in the bucket of its time on the
//!   outermost rung that has not passed it, in O(1);
//! - **bottom**: the next bucket, sorted, popped from the front in O(1).
//!
//! A rung built from top leaves far entries in top when nearly all the others would fall into
//! its first bucket (a stop time or a far timer: every scenario has one), so that its buckets
//! fit the near entries; and an insertion finds its rung from the innermost one out. Both keep
//! insertions cheap when the ladder is deep: with one far event pending, the hold model ran at
//! 16 M events/s before and 25 M after (without one, 28 M).
//!
//! Each entry moves a bounded number of times, so insertion and removal are O(1) amortized, and
//! the tiers are read and written sequentially: a million events scheduled up front are
//! appended to top and sorted by two linear passes, not inserted one by one into a structure
//! they overflow. The entries hold the actions themselves (no side slab), so running an event
//! reads one cache line it was written to, and a burst of simultaneous events (many nodes with
//! the same timer) is one already-sorted bucket. Against the calendar queue with a side slab
//! that this replaced (2026-12-15, same machine): the 10k-pending hold model 18.5 → 29 M
//! events/s, 1 M events scheduled up front 4.1 → 11 M events/s (the calendar resized itself 19
//! times on the way), 10k aligned timers 48 → 45 M events/s. Rungs of at most [`MAX_BUCKETS`]
//! buckets keep a spread's writes in a few hundred streams that stay in cache; a wider first
//! rung was measured slower on the hold model and no faster up front. What remains of the up
//! front case is memory traffic: 48-byte entries written to top, then to their buckets, about
//! a third of it in page faults of the fresh memory. Also tried and dropped: spreading top in
//! place (an American-flag permutation: slower, its swaps are dependent random loads), and
//! spreading bottom over a finer rung when insertions double it (the Wi-Fi bench puts most
//! insertions into bottom, ~80 entries long on average, and ran no faster with it).

use crate::hash::FastHash;
use crate::time::Time;
use std::collections::{HashSet, VecDeque};

/// Identifies one scheduled event; returned by every `schedule*` call and used to cancel it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EventId {
    seq: u64,
    time: Time,
}

impl EventId {
    /// When the event is (or was) due.
    pub fn time(&self) -> Time {
        self.time
    }
    /// The global insertion number of the event: the FIFO tie-breaker.
    pub fn seq(&self) -> u64 {
        self.seq
    }
    /// `time << 64 | seq` with the time biased to unsigned: the queue's order.
    fn order(&self) -> u128 {
        (biased(self.time) as u128) << 64 | self.seq as u128
    }
}

/// `time + 2^63`, so that unsigned order is time order.
#[inline]
fn biased(time: Time) -> u64 {
    (time.as_nanos() as u64) ^ (1 << 63)
}

/// One pending event.
struct Entry<A> {
    /// Biased time (see [`biased`]).
    time: u64,
    seq: u64,
    context: u32,
    action: A,
}

impl<A> Entry<A> {
    #[inline]
    fn order(&self) -> u128 {
        (self.time as u128) << 64 | self.seq as u128
    }
}

/// A bucket with more entries than this is spread over a finer rung instead of being sorted.
const SPREAD_ABOVE: usize = 48;
/// Rungs are built with about this many entries per bucket.
const ENTRIES_PER_BUCKET: usize = 8;
/// The most buckets one rung has.
const MAX_BUCKETS: usize = 512;
/// The most rungs below top; deeper buckets are sorted however crowded they are.
const MAX_RUNGS: usize = 8;

/// Buckets of equal power-of-two width covering `[start, start + count << shift)`.
struct Rung<A> {
    buckets: Vec<Vec<Entry<A>>>,
    /// Buckets in use (`buckets` keeps spare ones, with their capacity, for later rungs).
    count: usize,
    start: u64,
    shift: u32,
    /// The next bucket to hand out; the ones before it are gone.
    current: usize,
    /// Later times belong to an outer rung (or to top): the end of the bucket this rung spreads.
    end: u64,
}

impl<A> Rung<A> {
    fn empty() -> Rung<A> {
        Rung { buckets: Vec::new(), count: 0, start: 0, shift: 0, current: 0, end: 0 }
    }
    /// Start of the first bucket not yet handed out: every later time belongs to this rung.
    #[inline]
    fn current_start(&self) -> u64 {
        self.bound(self.current)
    }
    /// Where the times this rung takes begin: the start of its next bucket, or its end once
    /// every bucket is handed out (the last bucket can reach past the end).
    #[inline]
    fn open_from(&self) -> u64 {
        self.current_start().min(self.end)
    }
    /// Start of bucket `k` (the end of the rung for `k == count`), saturated at the last instant:
    /// a rung over the whole time range ends past it.
    #[inline]
    fn bound(&self, k: usize) -> u64 {
        let offset = (k as u128) << self.shift;
        (u128::from(self.start) + offset).min(u128::from(u64::MAX)) as u64
    }
    #[inline]
    fn index(&self, time: u64) -> usize {
        (((time - self.start) >> self.shift) as usize).min(self.count - 1)
    }
}

/// A pending-event set with FIFO tie-breaking and lazy cancellation.
pub struct Scheduler<A> {
    /// The next entries, sorted.
    bottom: VecDeque<Entry<A>>,
    /// In use: `rungs[..depth]`, outermost first.
    rungs: Vec<Rung<A>>,
    depth: usize,
    /// Entries at or after `top_start`, unsorted, with their time range.
    top: Vec<Entry<A>>,
    top_start: u64,
    top_min: u64,
    top_max: u64,
    /// Scratch: entries per bucket while a rung is built.
    counts: Vec<u32>,
    /// Sequence numbers of cancelled entries not yet older than the last event run.
    cancelled: HashSet<u64, FastHash>,
    /// Cancelled entries taken off the queue after the last event run (order, sequence): they
    /// leave `cancelled` once an event at or after them runs.
    surfaced: Vec<(u128, u64)>,
    /// Order of the last event run: every earlier entry is gone, and every later insertion is
    /// later than it.
    last_popped: Option<u128>,
    /// Events inserted before the last `clear` are not pending.
    first_live_seq: u64,
    next_seq: u64,
    pending: usize,
}

/// One event taken off the queue, ready to run.
pub struct Due<A> {
    /// The event's identity.
    pub id: EventId,
    /// The context (ns-3's node id) the event was scheduled with.
    pub context: u32,
    /// What to do.
    pub action: A,
}

impl<A> Default for Scheduler<A> {
    fn default() -> Self {
        Scheduler {
            bottom: VecDeque::new(),
            rungs: Vec::new(),
            depth: 0,
            top: Vec::new(),
            top_start: 0,
            top_min: u64::MAX,
            top_max: 0,
            counts: Vec::new(),
            cancelled: HashSet::default(),
            surfaced: Vec::new(),
            last_popped: None,
            first_live_seq: 0,
            next_seq: 0,
            pending: 0,
        }
    }
}

impl<A> Scheduler<A> {
    /// Adds an event due at `time`. The caller checks that `time` is not in the past.
    #[inline]
    pub fn insert(&mut self, time: Time, context: u32, action: A) -> EventId {
        let seq = self.next_seq;
        self.next_seq += 1;
        self.pending += 1;
        let t = biased(time);
        let entry = Entry { time: t, seq, context, action };
        if t >= self.top_start {
            self.top_min = self.top_min.min(t);
            self.top_max = self.top_max.max(t);
            self.top.push(entry);
        } else if self.depth > 0 && t >= self.rungs[self.depth - 1].open_from() {
            // Innermost first: most insertions land near the present, and a far stop time can
            // make the ladder deep. Rung 0 ends at `top_start`, so the search ends there.
            let mut d = self.depth - 1;
            while t >= self.rungs[d].end {
                d -= 1;
            }
            let rung = &mut self.rungs[d];
            let b = rung.index(t);
            rung.buckets[b].push(entry);
        } else {
            // Before every rung's next bucket: among the sorted entries (usually at the end).
            let order = entry.order();
            if self.bottom.back().is_none_or(|last| last.order() < order) {
                self.bottom.push_back(entry);
            } else {
                let at = self.bottom.partition_point(|e| e.order() < order);
                self.bottom.insert(at, entry);
            }
        }
        EventId { seq, time }
    }

    /// Cancels a pending event (its action is dropped when the entry surfaces); false if it
    /// already ran or was cancelled.
    pub fn cancel(&mut self, id: EventId) -> bool {
        if !self.is_pending(id) {
            return false;
        }
        self.cancelled.insert(id.seq);
        self.pending -= 1;
        true
    }

    /// Whether the event is still waiting to run.
    pub fn is_pending(&self, id: EventId) -> bool {
        id.seq >= self.first_live_seq
            && id.seq < self.next_seq
            && !matches!(self.last_popped, Some(last) if id.order() <= last)
            && !self.cancelled.contains(&id.seq)
    }

    /// The time of the earliest pending event. Does not change the queue (it may scan every
    /// entry; the run loop never needs it).
    pub fn peek_time(&self) -> Option<Time> {
        let live = |e: &&Entry<A>| !self.cancelled.contains(&e.seq);
        let sorted = self.bottom.iter().find(live);
        let rest = self.rungs[..self.depth]
            .iter()
            .flat_map(|r| r.buckets[r.current..r.count].iter().flatten())
            .chain(&self.top)
            .filter(live);
        sorted.into_iter().chain(rest).map(|e| e.order()).min().map(|o| unbiased((o >> 64) as u64))
    }

    /// Removes and returns the earliest pending event.
    #[inline]
    pub fn pop(&mut self) -> Option<Due<A>> {
        loop {
            let Some(entry) = self.bottom.pop_front() else {
                if self.refill() {
                    continue;
                }
                return None;
            };
            let order = entry.order();
            if !self.cancelled.is_empty() && self.cancelled.contains(&entry.seq) {
                self.surfaced.push((order, entry.seq));
                continue;
            }
            self.last_popped = Some(order);
            if !self.surfaced.is_empty() {
                self.forget_surfaced(order);
            }
            self.pending -= 1;
            return Some(Due {
                id: EventId { seq: entry.seq, time: unbiased(entry.time) },
                context: entry.context,
                action: entry.action,
            });
        }
    }

    /// Number of events waiting to run (cancelled ones excluded).
    pub fn len(&self) -> usize {
        self.pending
    }

    /// Whether no event is waiting.
    pub fn is_empty(&self) -> bool {
        self.pending == 0
    }

    /// Drops every pending event.
    pub fn clear(&mut self) {
        self.bottom.clear();
        for rung in &mut self.rungs[..self.depth] {
            rung.buckets[..rung.count].iter_mut().for_each(Vec::clear);
        }
        self.depth = 0;
        self.top.clear();
        self.top_start = 0;
        self.top_min = u64::MAX;
        self.top_max = 0;
        self.cancelled.clear();
        self.surfaced.clear();
        self.last_popped = None;
        self.first_live_seq = self.next_seq;
        self.pending = 0;
    }

    /// Cancelled entries at or before `order` are older than the event now running: their ids
    /// are no longer pending by order alone.
    #[cold]
    fn forget_surfaced(&mut self, order: u128) {
        let cancelled = &mut self.cancelled;
        self.surfaced.retain(|&(o, seq)| {
            let keep = o > order;
            if !keep {
                cancelled.remove(&seq);
            }
            keep
        });
    }

    /// Moves the next bucket into the (empty) bottom, spreading crowded buckets over finer
    /// rungs and top over a new rung as needed; false if nothing is left.
    fn refill(&mut self) -> bool {
        loop {
            if self.depth == 0 {
                if self.top.is_empty() {
                    // Empty: every insertion goes to top until the next rung is built.
                    self.top_start = 0;
                    return false;
                }
                let mut entries = std::mem::take(&mut self.top);
                let (start, last) = (self.top_min, self.top_max.saturating_add(1));
                let end = first_rung_end(&entries, start, last);
                // The far entries (beyond `end`) stay in top. (Order within a bucket does not
                // matter: buckets are sorted when they become bottom.)
                let mut far = Vec::new();
                let mut i = 0;
                while end < last && i < entries.len() {
                    if entries[i].time >= end {
                        far.push(entries.swap_remove(i));
                    } else {
                        i += 1;
                    }
                }
                self.top = self.push_rung(entries, start, end);
                (self.top_min, self.top_max) =
                    far.iter().fold((u64::MAX, 0), |(lo, hi), e| (lo.min(e.time), hi.max(e.time)));
                self.top.extend(far);
                self.top_start = end;
                continue;
            }
            let d = self.depth - 1;
            let rung = &mut self.rungs[d];
            while rung.current < rung.count && rung.buckets[rung.current].is_empty() {
                rung.current += 1;
            }
            if rung.current == rung.count {
                self.depth -= 1;
                continue;
            }
            let b = rung.current;
            rung.current += 1;
            if rung.buckets[b].len() > SPREAD_ABOVE && rung.shift > 0 && self.depth < MAX_RUNGS {
                let entries = std::mem::take(&mut rung.buckets[b]);
                let start = entries.iter().map(|e| e.time).min().unwrap_or(rung.start);
                let end = rung.open_from();
                let emptied = self.push_rung(entries, start, end);
                self.rungs[d].buckets[b] = emptied;
                continue;
            }
            let spare = Vec::from(std::mem::take(&mut self.bottom));
            let mut next = std::mem::replace(&mut rung.buckets[b], spare);
            next.sort_unstable_by_key(Entry::order);
            self.bottom = VecDeque::from(next);
            return true;
        }
    }

    /// Spreads `entries` (times in `[start, end)`) over a new innermost rung; returns their
    /// vector, emptied, for reuse.
    fn push_rung(&mut self, mut entries: Vec<Entry<A>>, start: u64, end: u64) -> Vec<Entry<A>> {
        let (shift, count) = rung_shape(entries.len(), start, end);
        if self.rungs.len() == self.depth {
            self.rungs.push(Rung::empty());
        }
        let rung = &mut self.rungs[self.depth];
        if rung.buckets.len() < count {
            rung.buckets.resize_with(count, Vec::new);
        }
        (rung.count, rung.start, rung.shift, rung.current, rung.end) = (count, start, shift, 0, end);
        // Count first, so that each bucket grows once.
        self.counts.clear();
        self.counts.resize(count, 0);
        for e in &entries {
            self.counts[rung.index(e.time)] += 1;
        }
        for (bucket, &n) in rung.buckets.iter_mut().zip(&self.counts) {
            bucket.reserve(n as usize);
        }
        for e in entries.drain(..) {
            let b = rung.index(e.time);
            rung.buckets[b].push(e);
        }
        self.depth += 1;
        entries
    }
}

/// Bucket width (as a shift) and bucket count of a rung for `n` entries over `[start, end)`.
fn rung_shape(n: usize, start: u64, end: u64) -> (u32, usize) {
    let wanted = (n / ENTRIES_PER_BUCKET).clamp(1, MAX_BUCKETS).next_power_of_two();
    let span = (end - start).max(1);
    // A span over nearly the whole time range needs two buckets of 2^63.
    let shift = span.div_ceil(wanted as u64).checked_next_power_of_two().map_or(63, u64::trailing_zeros);
    (shift, (((span - 1) >> shift) + 1) as usize)
}

/// Where the first rung spread from top should end. Usually at top's end; but when most
/// entries would fall into the first bucket (a stop time or a few timers far beyond the rest),
/// the far ones stay in top and the rung covers only the near ones, tightly: otherwise the
/// rung's buckets are far too wide, every near insertion lands in one of its finer rungs instead
/// of being appended to top, and the ladder gets deep (measured: 10k pending events with one
/// far event ran at 16 M events/s instead of 28). Decided on a sample of at most ~1000 entries.
fn first_rung_end<A>(entries: &[Entry<A>], start: u64, mut end: u64) -> u64 {
    let step = (entries.len() / 1024).max(1);
    for _ in 0..MAX_RUNGS {
        let (shift, count) = rung_shape(entries.len(), start, end);
        if count <= 1 {
            break;
        }
        let first_end = start.saturating_add(1 << shift);
        let (mut inside, mut first) = (0usize, 0usize);
        for e in entries.iter().step_by(step).filter(|e| e.time < end) {
            inside += 1;
            first += usize::from(e.time < first_end);
        }
        if first * 2 <= inside {
            break;
        }
        // Most are near: shrink to the first bucket, and to its last entry if all of them are.
        end = if first == inside {
            entries.iter().map(|e| e.time).filter(|&t| t < first_end).max().map_or(first_end, |t| t + 1)
        } else {
            first_end
        };
    }
    end
}

fn unbiased(time: u64) -> Time {
    Time::from_nanos((time ^ (1 << 63)) as i64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn ids_order_by_time_then_sequence_including_negative_times() {
        let id = |t: i64, seq: u64| EventId { seq, time: Time::from_nanos(t) };
        assert!(id(-5, 9).order() < id(0, 0).order());
        assert!(id(3, 1).order() < id(3, 2).order() && id(3, 2).order() < id(4, 0).order());
        assert_eq!(unbiased(biased(Time::from_nanos(-7))), Time::from_nanos(-7));
    }

    #[test]
    fn equal_times_run_in_insertion_order() {
        let mut s = Scheduler::default();
        for i in 0..5 {
            s.insert(Time::from_secs(1), 0, i);
        }
        s.insert(Time::ZERO, 0, 99);
        let order: Vec<i32> = std::iter::from_fn(|| s.pop().map(|d| d.action)).collect();
        assert_eq!(order, [99, 0, 1, 2, 3, 4]);
    }

    #[test]
    fn extreme_times_keep_their_order() {
        // A few (one bucket's worth over the whole range) and enough to be spread over rungs,
        // crowded at both ends.
        for rounds in [1, 40] {
            extreme_times_in_order(rounds);
        }
    }

    fn extreme_times_in_order(rounds: usize) {
        let mut s = Scheduler::default();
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
        let mut s = Scheduler::default();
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

    #[test]
    fn a_million_events_come_out_sorted_and_clear_forgets_them() {
        let mut s = Scheduler::default();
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
        assert_eq!(n, 1_000_000);
        let a = s.insert(Time::from_secs(9), 0, 0);
        s.clear();
        assert!(!s.is_pending(a) && s.is_empty() && s.pop().is_none());
        let b = s.insert(Time::from_secs(1), 0, 1);
        assert!(s.is_pending(b));
        assert_eq!(s.pop().map(|d| d.action), Some(1));
    }

    /// The hold model (every event run schedules one more, a little later), with and without a
    /// stop time far beyond the rest: rungs are built, crowded and exhausted over and over, and
    /// insertions land in every tier.
    #[test]
    fn hold_model_runs_in_order_with_a_far_event_pending() {
        let next = |x: u64| x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let delay = |x: u64| Time::from_nanos(((x >> 33) % 1_000_000) as i64);
        for far in [false, true] {
            let mut s = Scheduler::default();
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
        for crowd in [47, 49] {
            let mut s = Scheduler::default();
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
            assert_eq!(rest, expected, "{crowd} in the last bucket");
        }
    }

    #[derive(Clone, Debug)]
    enum Op {
        Insert(i64),
        /// Many insertions at once (crowded buckets, finer rungs), spread over `[0, span)`.
        Burst(u16, i64),
        /// An insertion at the last instant (a stop time at the end of everything).
        Last,
        Cancel(usize),
        Pop,
    }

    fn op() -> impl Strategy<Value = Op> {
        prop_oneof![
            4 => (0i64..20).prop_map(Op::Insert),
            // Sparse, far-apart times: wide rungs whose first bucket holds every near event.
            1 => (0i64..2_000_000_000).prop_map(Op::Insert),
            1 => (1u16..120, prop_oneof![Just(1i64), 1i64..100, 1i64..1_000_000]).prop_map(|(n, span)| Op::Burst(n, span)),
            1 => Just(Op::Last),
            1 => any::<usize>().prop_map(Op::Cancel),
            2 => Just(Op::Pop),
        ]
    }

    proptest! {
        /// Against a naive model: a list sorted by (time, insertion order) on every pop.
        #[test]
        fn matches_naive_model(ops in proptest::collection::vec(op(), 0..400)) {
            let mut s = Scheduler::default();
            let mut model: Vec<(i64, u64, bool)> = Vec::new(); // (time, seq, live)
            let mut ids = Vec::new();
            let mut now = 0i64;
            for op in ops {
                match op {
                    Op::Insert(dt) => {
                        let t = now.saturating_add(dt);
                        let id = s.insert(Time::from_nanos(t), 0, ids.len() as u64);
                        model.push((t, id.seq(), true));
                        ids.push(id);
                    }
                    Op::Last => {
                        let id = s.insert(Time::from_nanos(i64::MAX), 0, ids.len() as u64);
                        model.push((i64::MAX, id.seq(), true));
                        ids.push(id);
                    }
                    Op::Burst(n, span) => {
                        for k in 0..i64::from(n) {
                            let t = now.saturating_add((k * 7919) % span);
                            let id = s.insert(Time::from_nanos(t), 0, ids.len() as u64);
                            model.push((t, id.seq(), true));
                            ids.push(id);
                        }
                    }
                    Op::Cancel(i) if !ids.is_empty() => {
                        let i = i % ids.len();
                        let live = model[i].2;
                        prop_assert_eq!(s.is_pending(ids[i]), live);
                        prop_assert_eq!(s.cancel(ids[i]), live);
                        model[i].2 = false;
                    }
                    Op::Cancel(_) => {}
                    Op::Pop => {
                        let expected = model.iter().enumerate().filter(|(_, m)| m.2)
                            .min_by_key(|(_, m)| (m.0, m.1)).map(|(i, _)| i);
                        let got = s.pop();
                        prop_assert_eq!(got.as_ref().map(|d| d.action as usize), expected);
                        if let Some(i) = expected {
                            prop_assert!(model[i].0 >= now);
                            now = model[i].0;
                            model[i].2 = false;
                        }
                    }
                }
                prop_assert_eq!(s.len(), model.iter().filter(|m| m.2).count());
                let earliest = model.iter().filter(|m| m.2).map(|m| m.0).min();
                prop_assert_eq!(s.peek_time().map(|t| t.as_nanos()), earliest);
            }
        }
    }
}
