//! The default pending-event structure: a ladder queue whose entries carry their actions.
//!
//! Why this shape (measured by the `scheduler` bench binary, against ns-3's schedulers on the
//! same workloads). A ladder queue (Tang, Goh and Thng, 2005) keeps three tiers:
//!
//! - **top**: an unsorted list of the far-future entries, appended in O(1);
//! - **rungs**: when the nearer tiers run dry, top is spread over a rung of buckets sized from
//!   its entry count and time span; a bucket too crowded to sort cheaply is spread again over a
//!   finer rung below (up to [`MAX_RUNGS`]). An insertion lands in the bucket of its time on the
//!   outermost rung that has not passed it, in O(1);
//! - **bottom**: the next bucket, sorted, popped from the front in O(1). Insertions before the
//!   next rung's bucket land here: appended when they are the latest (the common case), or
//!   inserted when that shifts few entries. When an insertion would shift many, bottom has
//!   become a long run that insertions keep landing inside, and it is spread over a finer rung
//!   (the paper's bottom-to-rung transfer); with all [`MAX_RUNGS`] rungs in use, the entry goes
//!   to a binary heap beside bottom (**late**) whose entries pops interleave with bottom's
//!   front. Before this (2026-12-23), a TCP transfer's per-segment events piled into the bottom
//!   made from one wide bucket (55 000 entries on average, each insertion shifting 2 000 of
//!   them): the TCP bench spent 69 % of its time moving memory.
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
//! place (an American-flag permutation: slower, its swaps are dependent random loads). Spreading
//! bottom whenever insertions double it made the Wi-Fi bench (most insertions go into a bottom
//! ~80 entries long) no faster; spreading it only when an insertion would shift more than
//! [`SHIFT_AT_MOST`] entries leaves that bench as it was and fixes the TCP case above.

use super::simple::Earliest;
use super::{Entry, PendingSet};
use std::collections::{BinaryHeap, VecDeque};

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

/// The ladder: top, rungs, bottom (see the module docs).
pub(super) struct LadderQueue<A> {
    /// The next entries, sorted.
    bottom: VecDeque<Entry<A>>,
    /// Entries that belong among `bottom`'s but arrived out of order, far from its ends: a heap,
    /// so that a crowded bottom costs O(log n) per insertion, not a shift of half of it.
    late: BinaryHeap<Earliest<A>>,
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
}

impl<A> Default for LadderQueue<A> {
    fn default() -> Self {
        LadderQueue {
            bottom: VecDeque::new(),
            late: BinaryHeap::new(),
            rungs: Vec::new(),
            depth: 0,
            top: Vec::new(),
            top_start: 0,
            top_min: u64::MAX,
            top_max: 0,
            counts: Vec::new(),
        }
    }
}

impl<A> PendingSet<A> for LadderQueue<A> {
    // Inlined into the run loop and `schedule_call` (a call passing the 48-byte entry through
    // memory cost the hold model 9 %).
    #[inline(always)]
    fn push(&mut self, entry: Entry<A>) {
        let t = entry.time;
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
            self.push_bottom(entry);
        }
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<Entry<A>> {
        loop {
            if self.late.is_empty() {
                if let Some(entry) = self.bottom.pop_front() {
                    return Some(entry);
                }
            } else {
                return Some(self.pop_merged());
            }
            if !self.refill() {
                return None;
            }
        }
    }

    fn clear(&mut self) {
        self.bottom.clear();
        self.late.clear();
        for rung in &mut self.rungs[..self.depth] {
            rung.buckets[..rung.count].iter_mut().for_each(Vec::clear);
        }
        self.depth = 0;
        self.top.clear();
        self.top_start = 0;
        self.top_min = u64::MAX;
        self.top_max = 0;
    }

    fn keys(&self) -> impl Iterator<Item = u128> + '_ {
        let rungs =
            self.rungs[..self.depth].iter().flat_map(|r| r.buckets[r.current..r.count].iter().flatten());
        let late = self.late.iter().map(|l| &l.0);
        self.bottom.iter().chain(late).chain(rungs).chain(&self.top).map(Entry::order)
    }
}

/// An insertion into bottom shifts at most this many entries; beyond, bottom is spread over a
/// finer rung (or, with every rung in use, the entry goes to the late heap).
const SHIFT_AT_MOST: usize = 32;

impl<A> LadderQueue<A> {
    /// An entry before every rung's next bucket: among the sorted entries (usually at the end).
    #[inline]
    fn push_bottom(&mut self, entry: Entry<A>) {
        let order = entry.order();
        if self.bottom.back().is_none_or(|last| last.order() < order) {
            self.bottom.push_back(entry);
            return;
        }
        let at = self.bottom.partition_point(|e| e.order() < order);
        // A deque shifts the shorter side.
        if at.min(self.bottom.len() - at) <= SHIFT_AT_MOST {
            self.bottom.insert(at, entry);
        } else if self.depth < MAX_RUNGS {
            self.spread_bottom(entry);
        } else {
            self.late.push(Earliest(entry));
        }
    }

    /// The earlier of bottom's front and the late heap's top (the heap is not empty).
    #[cold]
    fn pop_merged(&mut self) -> Entry<A> {
        let late_first =
            self.bottom.front().is_none_or(|b| self.late.peek().is_some_and(|l| l.0.order() < b.order()));
        if late_first {
            self.late.pop().expect("not empty").0
        } else {
            self.bottom.pop_front().expect("not empty")
        }
    }

    /// Bottom has grown by insertions into a long sorted run that new entries keep landing
    /// inside (it covers a whole bucket of an outer rung, which can be wide: a TCP transfer's
    /// per-segment events inside the bucket of a rung spread from a few far timers). Spread it,
    /// with `entry`, over a finer rung, as the ladder queue's paper does.
    #[cold]
    fn spread_bottom(&mut self, entry: Entry<A>) {
        let end = match self.depth {
            0 => self.top_start,
            d => self.rungs[d - 1].open_from(),
        };
        let mut entries = Vec::from(std::mem::take(&mut self.bottom));
        entries.extend(self.late.drain().map(|e| e.0));
        entries.push(entry);
        let start = entries.iter().map(|e| e.time).min().expect("not empty");
        self.bottom = VecDeque::from(self.push_rung(entries, start, end));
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A long bottom whose middle keeps receiving insertions is spread over a finer rung; with
    /// every rung in use, such insertions go to the late heap. Pops interleave everything in
    /// order either way.
    #[test]
    fn a_crowded_bottom_is_spread_or_takes_insertions_in_the_late_heap() {
        let entry = |time: u64, seq: u64| Entry { time, seq, context: 0, action: () };
        for full in [false, true] {
            let mut q = LadderQueue::default();
            // Far entries make a wide rung: its first bucket, [0, 2^27), becomes bottom.
            for seq in 0..64 {
                q.push(entry((1 << 30) + seq, seq));
            }
            q.push(entry(0, 64));
            assert_eq!(q.pop().map(|e| e.seq), Some(64));
            assert!(q.bottom.is_empty());
            if full {
                q.depth = MAX_RUNGS; // as if every rung were in use (deeper ones never match)
                for r in 1..MAX_RUNGS {
                    q.rungs.push(Rung::empty());
                    q.rungs[r].end = q.rungs[0].open_from();
                    q.rungs[r].start = q.rungs[0].open_from();
                }
            }
            let mut seq = 65;
            // Increasing times: appended to bottom.
            for k in 0..1000 {
                q.push(entry(10 + 10 * k, seq));
                seq += 1;
            }
            assert_eq!((q.bottom.len(), q.late.len()), (1000, 0));
            // Into the middle, shuffled.
            for k in 0..100 {
                q.push(entry(5005 + (k * 37 % 100), seq));
                seq += 1;
            }
            // After the far entries, in the outer rung's last bucket: it belongs there, not in
            // the rung just spread from bottom (which would run it before them).
            q.push(entry((1 << 30) + 32, seq));
            if full {
                assert_eq!(q.late.len(), 100);
            } else {
                assert!(q.late.is_empty() && q.bottom.len() < 1000, "{}", q.bottom.len());
            }
            let mut rest: Vec<(u64, u64)> = Vec::new();
            while rest.len() < 1100 {
                let e = q.pop().expect("pending");
                rest.push((e.time, e.seq));
            }
            let mut sorted = rest.clone();
            sorted.sort();
            assert_eq!(rest, sorted);
            let far: Vec<u64> = std::iter::from_fn(|| q.pop().map(|e| e.time)).collect();
            let expected: Vec<u64> = (0..33).chain(32..64).map(|k| (1 << 30) + k).collect();
            assert_eq!(far, expected);
        }
    }
}
