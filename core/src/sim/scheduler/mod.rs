//! The event queue: one ordering contract, several pending-event structures behind it.
//!
//! IMPORTANT: the ordering contract of the whole simulator lives here. Events run in
//! non-decreasing time; events with equal times run in the order they were scheduled (FIFO by a
//! sequence number that grows with every `insert`). Cancelling is lazy: the event's sequence
//! number goes into a set, and the entry (with its action) is dropped when it surfaces.
//!
//! [`Scheduler`] owns that contract (sequence numbers, cancellation, the pending count). The
//! structure that keeps the entries in order is chosen as in ns-3, by the `SchedulerType`
//! global value ([`SchedulerKind`]):
//!
//! - `ns3::LadderScheduler` (the default, [`ladder`]): a ladder queue, O(1) amortized per event
//!   whatever the workload;
//! - `ns3::CalendarScheduler` ([`calendar`]): Brown's calendar queue, O(1) on average when the
//!   day length fits the spacing of the events;
//! - `ns3::HeapScheduler` and `ns3::PriorityQueueScheduler` ([`simple`]): a binary heap,
//!   O(log n);
//! - `ns3::MapScheduler` ([`simple`]): an ordered map (ns-3's default), O(log n);
//! - `ns3::ListScheduler` ([`simple`]): a sorted list, O(n) per insertion.
//!
//! Every structure gives the same order (they are tested against one naive model), so the
//! choice changes speed, never results. The `event_queues` bench measures them on real
//! workloads (`docs/ns3-comparison/README.md` has the figures); the ladder must never be more
//! than 10 % slower than the best of them on any.

mod calendar;
mod ladder;
mod simple;
#[cfg(test)]
mod tests;

use crate::hash::FastHash;
use crate::time::Time;
use calendar::CalendarQueue;
use ladder::LadderQueue;
use simple::{HeapQueue, ListQueue, MapQueue};
use std::collections::HashSet;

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
        order(biased(self.time), self.seq)
    }
}

/// The structure that keeps pending events in order (ns-3's `SchedulerType`). Every kind runs
/// events in the same order; they differ in speed only.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SchedulerKind {
    /// A ladder queue (Tang, Goh and Thng, 2005): O(1) amortized. iodsim's default.
    #[default]
    Ladder,
    /// A calendar queue (Brown, 1988): O(1) on average while its day length fits.
    Calendar,
    /// A binary heap: O(log n).
    Heap,
    /// ns-3's `std::priority_queue` scheduler: the same binary heap as [`SchedulerKind::Heap`].
    PriorityQueue,
    /// An ordered map (ns-3's default): O(log n).
    Map,
    /// A sorted list: O(n) per insertion, for tiny queues.
    List,
}

crate::attr_enum!(SchedulerKind {
    Ladder => "ns3::LadderScheduler",
    Calendar => "ns3::CalendarScheduler",
    Heap => "ns3::HeapScheduler",
    PriorityQueue => "ns3::PriorityQueueScheduler",
    Map => "ns3::MapScheduler",
    List => "ns3::ListScheduler",
});

impl SchedulerKind {
    /// Every kind, the default first.
    pub const ALL: [SchedulerKind; 6] = [
        SchedulerKind::Ladder,
        SchedulerKind::Calendar,
        SchedulerKind::Heap,
        SchedulerKind::PriorityQueue,
        SchedulerKind::Map,
        SchedulerKind::List,
    ];

    /// The kind of an ns-3 name (`"ns3::HeapScheduler"`).
    pub fn from_name(name: &str) -> Option<SchedulerKind> {
        SchedulerKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// `time + 2^63`, so that unsigned order is time order.
#[inline]
fn biased(time: Time) -> u64 {
    (time.as_nanos() as u64) ^ (1 << 63)
}

fn unbiased(time: u64) -> Time {
    Time::from_nanos((time ^ (1 << 63)) as i64)
}

/// Biased time and sequence as one key: the queue's order.
#[inline]
fn order(time: u64, seq: u64) -> u128 {
    (time as u128) << 64 | seq as u128
}

/// One pending event, as the structures hold it.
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
        order(self.time, self.seq)
    }
}

/// What every pending-event structure does. Entries come out in [`Entry::order`]; the
/// structures know nothing of cancellation.
trait PendingSet<A>: Default {
    fn push(&mut self, entry: Entry<A>);
    fn pop(&mut self) -> Option<Entry<A>>;
    fn clear(&mut self);
    /// The order keys of every entry held, in any order (for `peek_time`: not a hot path).
    fn keys(&self) -> impl Iterator<Item = u128> + '_;
}

/// The structure in use. An enum, not a trait object: the run loop's insertions and removals
/// are one predictable branch away from the ladder's code, which the compiler inlines.
enum Queue<A> {
    Ladder(LadderQueue<A>),
    Calendar(CalendarQueue<A>),
    Heap(HeapQueue<A>),
    Map(MapQueue<A>),
    List(ListQueue<A>),
}

/// `$body` with `$q` bound to the structure in use.
macro_rules! each {
    ($queue:expr, $q:ident => $body:expr) => {
        match $queue {
            Queue::Ladder($q) => $body,
            Queue::Calendar($q) => $body,
            Queue::Heap($q) => $body,
            Queue::Map($q) => $body,
            Queue::List($q) => $body,
        }
    };
}

impl<A> Queue<A> {
    fn new(kind: SchedulerKind) -> Queue<A> {
        match kind {
            SchedulerKind::Ladder => Queue::Ladder(LadderQueue::default()),
            SchedulerKind::Calendar => Queue::Calendar(CalendarQueue::default()),
            SchedulerKind::Heap | SchedulerKind::PriorityQueue => Queue::Heap(HeapQueue::default()),
            SchedulerKind::Map => Queue::Map(MapQueue::default()),
            SchedulerKind::List => Queue::List(ListQueue::default()),
        }
    }
    /// The ladder's code inline, the others' behind a call: the run loop's branch is always
    /// taken the same way.
    #[inline]
    fn push(&mut self, entry: Entry<A>) {
        match self {
            Queue::Ladder(q) => q.push(entry),
            other => other.push_other(entry),
        }
    }
    #[inline]
    fn pop(&mut self) -> Option<Entry<A>> {
        match self {
            Queue::Ladder(q) => q.pop(),
            other => other.pop_other(),
        }
    }
    #[inline(never)]
    fn push_other(&mut self, entry: Entry<A>) {
        each!(self, q => q.push(entry))
    }
    #[inline(never)]
    fn pop_other(&mut self) -> Option<Entry<A>> {
        each!(self, q => q.pop())
    }
}

/// A pending-event set with FIFO tie-breaking and lazy cancellation.
pub struct Scheduler<A> {
    queue: Queue<A>,
    kind: SchedulerKind,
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
        Scheduler::new(SchedulerKind::default())
    }
}

impl<A> Scheduler<A> {
    /// An empty scheduler of the given kind.
    pub fn new(kind: SchedulerKind) -> Scheduler<A> {
        Scheduler {
            queue: Queue::new(kind),
            kind,
            cancelled: HashSet::default(),
            surfaced: Vec::new(),
            last_popped: None,
            first_live_seq: 0,
            next_seq: 0,
            pending: 0,
        }
    }

    /// The structure in use.
    pub fn kind(&self) -> SchedulerKind {
        self.kind
    }

    /// Moves every pending event into a structure of another kind (ns-3's
    /// `Simulator::SetScheduler`); their order, ids and cancellations are kept.
    pub fn set_kind(&mut self, kind: SchedulerKind) {
        if kind == self.kind {
            return;
        }
        let mut next = Queue::new(kind);
        while let Some(entry) = self.queue.pop() {
            next.push(entry);
        }
        self.queue = next;
        self.kind = kind;
    }

    /// Adds an event due at `time`. The caller checks that `time` is not in the past.
    #[inline]
    pub fn insert(&mut self, time: Time, context: u32, action: A) -> EventId {
        let seq = self.next_seq;
        self.next_seq += 1;
        self.pending += 1;
        self.queue.push(Entry { time: biased(time), seq, context, action });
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
        let live = |o: &u128| !self.cancelled.contains(&(*o as u64));
        let earliest = each!(&self.queue, q => q.keys().filter(live).min());
        earliest.map(|o| unbiased((o >> 64) as u64))
    }

    /// Removes and returns the earliest pending event.
    #[inline]
    pub fn pop(&mut self) -> Option<Due<A>> {
        loop {
            let entry = self.queue.pop()?;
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
        each!(&mut self.queue, q => q.clear());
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
}
