//! The textbook pending-event structures, as ns-3 offers them: a binary heap
//! (`ns3::HeapScheduler`, `ns3::PriorityQueueScheduler`), an ordered map (`ns3::MapScheduler`,
//! ns-3's default) and a sorted list (`ns3::ListScheduler`). Each holds whole entries.

use super::{Entry, PendingSet};
use std::cmp::Ordering;
use std::collections::{BTreeMap, BinaryHeap, VecDeque};

/// An entry ordered so that a max-heap pops the smallest order first.
pub(super) struct Earliest<A>(pub(super) Entry<A>);

impl<A> PartialEq for Earliest<A> {
    fn eq(&self, other: &Self) -> bool {
        self.0.order() == other.0.order()
    }
}
impl<A> Eq for Earliest<A> {}
impl<A> PartialOrd for Earliest<A> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl<A> Ord for Earliest<A> {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.order().cmp(&self.0.order())
    }
}

/// A binary heap: O(log n) per insertion and removal.
pub(super) struct HeapQueue<A>(BinaryHeap<Earliest<A>>);

impl<A> Default for HeapQueue<A> {
    fn default() -> Self {
        HeapQueue(BinaryHeap::new())
    }
}

impl<A> PendingSet<A> for HeapQueue<A> {
    #[inline]
    fn push(&mut self, entry: Entry<A>) {
        self.0.push(Earliest(entry));
    }
    #[inline]
    fn pop(&mut self) -> Option<Entry<A>> {
        self.0.pop().map(|e| e.0)
    }
    fn clear(&mut self) {
        self.0.clear();
    }
    fn keys(&self) -> impl Iterator<Item = u128> + '_ {
        self.0.iter().map(|e| e.0.order())
    }
}

/// An ordered map from order to the rest of the entry (a B-tree where ns-3 has a red-black
/// tree): O(log n).
pub(super) struct MapQueue<A>(BTreeMap<u128, (u32, A)>);

impl<A> Default for MapQueue<A> {
    fn default() -> Self {
        MapQueue(BTreeMap::new())
    }
}

impl<A> PendingSet<A> for MapQueue<A> {
    #[inline]
    fn push(&mut self, entry: Entry<A>) {
        self.0.insert(entry.order(), (entry.context, entry.action));
    }
    #[inline]
    fn pop(&mut self) -> Option<Entry<A>> {
        let (order, (context, action)) = self.0.pop_first()?;
        Some(Entry { time: (order >> 64) as u64, seq: order as u64, context, action })
    }
    fn clear(&mut self) {
        self.0.clear();
    }
    fn keys(&self) -> impl Iterator<Item = u128> + '_ {
        self.0.keys().copied()
    }
}

/// A sorted list, popped from the front: O(1) removal, O(n) insertion (the shift; the place is
/// found by bisection where ns-3 walks the list).
pub(super) struct ListQueue<A>(VecDeque<Entry<A>>);

impl<A> Default for ListQueue<A> {
    fn default() -> Self {
        ListQueue(VecDeque::new())
    }
}

impl<A> PendingSet<A> for ListQueue<A> {
    #[inline]
    fn push(&mut self, entry: Entry<A>) {
        let order = entry.order();
        let at = self.0.partition_point(|e| e.order() < order);
        self.0.insert(at, entry);
    }
    #[inline]
    fn pop(&mut self) -> Option<Entry<A>> {
        self.0.pop_front()
    }
    fn clear(&mut self) {
        self.0.clear();
    }
    fn keys(&self) -> impl Iterator<Item = u128> + '_ {
        self.0.iter().map(Entry::order)
    }
}
