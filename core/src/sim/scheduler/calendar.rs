//! `ns3::CalendarScheduler`: a calendar queue of small keys, plus a slab holding the actions.
//!
//! This is the queue iodsim used before the ladder (commit d6632fd), kept as a choice and as
//! the bench suite's reference: a ring of buckets, each a "day" of simulated time whose length
//! follows the spacing of the pending events, so insertion and removal cost O(1) on average. A
//! burst of simultaneous events appends in O(1). Keys are 24 bytes and compare as one 128-bit
//! integer; the context and action wait in the slab and never move. Its weak case is bursts of
//! nearly simultaneous events spaced by long silences (a Wi-Fi frame reaching 100 receivers,
//! then nothing for a millisecond): the day length is estimated from distinct instants with
//! Brown's trimming of long gaps, and re-estimated when insertions keep walking long lists.

use super::{order, Entry, PendingSet};

/// A key: time, sequence, and where the rest of the entry waits.
#[derive(Clone, Copy)]
struct Key {
    time: u64,
    seq: u64,
    slot: u32,
}

impl Key {
    #[inline]
    fn order(&self) -> u128 {
        order(self.time, self.seq)
    }
}

/// A calendar queue (R. Brown, 1988): a ring of buckets, each a "day" of `width` nanoseconds,
/// holding its keys in a list sorted smallest first. A pop looks at the bucket of the current
/// day; when the ring has been walked once without finding a key of the current year, the
/// minimum is found directly. The ring is resized (the day length re-estimated from the spacing
/// of the earliest keys, found by a selection, and the keys re-linked in linear time) when the
/// number of keys leaves [buckets / 2, 2 buckets]. Lists are threaded through one node pool, so
/// a key costs no allocation of its own.
pub(super) struct CalendarQueue<A> {
    /// First node of each bucket's list, or `NIL`.
    heads: Vec<u32>,
    /// Last node of each bucket's list: keys mostly arrive in increasing order within a bucket
    /// (bursts at one instant always do), and append in O(1).
    tails: Vec<u32>,
    /// Pops that had to search for the minimum since the last resize.
    misses: u32,
    /// Insertions that walked a long bucket list since the last resize.
    crowded: u32,
    nodes: Vec<CalNode>,
    free_nodes: Vec<u32>,
    /// Day length (ns), at least 1.
    width: u64,
    /// Absolute day number (time / width) being served.
    day: u64,
    len: usize,
    /// Context and action of each key, by its slot.
    slab: Vec<Option<(u32, A)>>,
    free_slots: Vec<u32>,
}

const NIL: u32 = u32::MAX;

/// A sorted insertion that walks more than this many keys of one bucket counts as crowded.
const CROWDED_STEPS: u32 = 16;

#[derive(Clone, Copy)]
struct CalNode {
    key: Key,
    next: u32,
}

impl<A> Default for CalendarQueue<A> {
    fn default() -> Self {
        CalendarQueue {
            heads: vec![NIL; 2],
            tails: vec![NIL; 2],
            misses: 0,
            crowded: 0,
            nodes: Vec::new(),
            free_nodes: Vec::new(),
            width: 1 << 20,
            day: 0,
            len: 0,
            slab: Vec::new(),
            free_slots: Vec::new(),
        }
    }
}

impl<A> PendingSet<A> for CalendarQueue<A> {
    #[inline]
    fn push(&mut self, entry: Entry<A>) {
        let value = Some((entry.context, entry.action));
        let slot = match self.free_slots.pop() {
            Some(i) => {
                self.slab[i as usize] = value;
                i
            }
            None => {
                self.slab.push(value);
                u32::try_from(self.slab.len() - 1).expect("more than 2^32 pending events")
            }
        };
        let key = Key { time: entry.time, seq: entry.seq, slot };
        let day = key.time / self.width;
        if day < self.day || self.len == 0 {
            self.day = day;
        }
        self.link(key);
        self.len += 1;
        if self.len > 2 * self.heads.len() {
            self.resize(self.heads.len() * 2);
        }
    }

    #[inline]
    fn pop(&mut self) -> Option<Entry<A>> {
        let key = self.pop_key()?;
        let (context, action) = self.slab[key.slot as usize].take().expect("a key's slot is full");
        self.free_slots.push(key.slot);
        Some(Entry { time: key.time, seq: key.seq, context, action })
    }

    fn clear(&mut self) {
        *self = CalendarQueue::default();
    }

    fn keys(&self) -> impl Iterator<Item = u128> + '_ {
        self.key_list().map(|k| k.order())
    }
}

impl<A> CalendarQueue<A> {
    #[inline]
    fn mask(&self) -> usize {
        self.heads.len() - 1
    }

    /// Links `key` into its bucket's sorted list; counts insertions that walk a long list.
    #[inline]
    fn link(&mut self, key: Key) {
        let steps = self.insert_sorted(key);
        // A day far longer than the spacing of a burst (timers 1 ms apart, then 200 frame events
        // within 300 µs) piles the burst into one bucket, and every out-of-order insertion walks
        // it: re-estimate the day length from the events now pending.
        if steps > CROWDED_STEPS {
            self.crowded += 1;
            if self.crowded > 8 {
                self.resize(self.heads.len());
            }
        }
    }

    /// Inserts `key` in order into its bucket; returns how many keys it walked past.
    #[inline]
    fn insert_sorted(&mut self, key: Key) -> u32 {
        let node = match self.free_nodes.pop() {
            Some(i) => {
                self.nodes[i as usize] = CalNode { key, next: NIL };
                i
            }
            None => {
                self.nodes.push(CalNode { key, next: NIL });
                (self.nodes.len() - 1) as u32
            }
        };
        self.link_node(node)
    }

    /// Links an allocated node into its bucket's list; returns how many keys it walked past.
    #[inline]
    fn link_node(&mut self, node: u32) -> u32 {
        let key = self.nodes[node as usize].key;
        let b = ((key.time / self.width) as usize) & self.mask();
        let order = key.order();
        let tail = self.tails[b];
        if tail == NIL || self.nodes[tail as usize].key.order() < order {
            if tail == NIL {
                self.heads[b] = node;
            } else {
                self.nodes[tail as usize].next = node;
            }
            self.tails[b] = node;
            return 0;
        }
        let mut prev = NIL;
        let mut cur = self.heads[b];
        let mut steps = 0u32;
        while cur != NIL && self.nodes[cur as usize].key.order() < order {
            prev = cur;
            cur = self.nodes[cur as usize].next;
            steps += 1;
        }
        self.nodes[node as usize].next = cur;
        if prev == NIL {
            self.heads[b] = node;
        } else {
            self.nodes[prev as usize].next = node;
        }
        steps
    }

    #[inline]
    fn unlink_head(&mut self, b: usize) -> Key {
        let node = self.heads[b];
        let n = self.nodes[node as usize];
        self.heads[b] = n.next;
        if n.next == NIL {
            self.tails[b] = NIL;
        }
        self.free_nodes.push(node);
        self.len -= 1;
        n.key
    }

    #[inline]
    fn pop_key(&mut self) -> Option<Key> {
        if self.len == 0 {
            return None;
        }
        let mask = self.mask();
        for _ in 0..self.heads.len() {
            let b = (self.day as usize) & mask;
            let head = self.heads[b];
            if head != NIL && self.nodes[head as usize].key.time / self.width == self.day {
                let k = self.unlink_head(b);
                self.shrink_if_sparse();
                return Some(k);
            }
            self.day += 1;
        }
        // A sparse stretch: jump to the day of the smallest key.
        let (b, min) = self
            .heads
            .iter()
            .enumerate()
            .filter(|(_, &h)| h != NIL)
            .map(|(b, &h)| (b, self.nodes[h as usize].key))
            .min_by_key(|(_, k)| k.order())
            .expect("len > 0");
        self.day = min.time / self.width;
        let k = self.unlink_head(b);
        self.misses += 1;
        if self.misses > 8 {
            // The day length no longer fits the spacing of the events: estimate it again.
            self.resize(self.heads.len());
        } else {
            self.shrink_if_sparse();
        }
        Some(k)
    }

    #[inline]
    fn shrink_if_sparse(&mut self) {
        if self.heads.len() > 2 && self.len < self.heads.len() / 2 {
            self.resize(self.heads.len() / 2);
        }
    }

    /// The nodes of every list, bucket by bucket.
    fn node_list(&self) -> impl Iterator<Item = u32> + '_ {
        self.heads.iter().flat_map(move |&h| {
            std::iter::successors((h != NIL).then_some(h), move |&i| {
                let n = self.nodes[i as usize].next;
                (n != NIL).then_some(n)
            })
        })
    }

    fn key_list(&self) -> impl Iterator<Item = Key> + '_ {
        self.node_list().map(|i| self.nodes[i as usize].key)
    }

    /// Rebuilds with `n` buckets and a day length equal to the mean non-zero gap between the
    /// earliest keys (simultaneous keys say nothing about the spacing; the old length stays if
    /// all of them are simultaneous).
    fn resize(&mut self, n: usize) {
        let live: Vec<u32> = self.node_list().collect();
        // The gaps between the first 25 distinct instants (a burst of simultaneous keys says
        // nothing about the spacing), without the gaps over twice their mean (Brown's
        // trimming: one long silence must not set the day length of the bursts around it).
        // Only the earliest keys are sorted (a selection, not a sort of every key).
        let mut times: Vec<u64> = live.iter().map(|&i| self.nodes[i as usize].key.time).collect();
        let sample = times.len().min(256);
        if sample > 0 && sample < times.len() {
            times.select_nth_unstable(sample - 1);
        }
        times.truncate(sample);
        times.sort_unstable();
        times.dedup();
        let gaps: Vec<u64> = times.windows(2).take(24).map(|w| w[1] - w[0]).collect();
        if !gaps.is_empty() {
            let mean = gaps.iter().sum::<u64>() / gaps.len() as u64;
            let kept: Vec<u64> = gaps.iter().copied().filter(|&g| g <= 2 * mean).collect();
            let trimmed = if kept.is_empty() { mean } else { kept.iter().sum::<u64>() / kept.len() as u64 };
            self.width = trimmed.max(1);
        }
        self.misses = 0;
        self.heads = vec![NIL; n.next_power_of_two()];
        self.tails = vec![NIL; n.next_power_of_two()];
        self.day = times.first().map_or(0, |t| t / self.width);
        // Each node into its bucket's sorted list, where it is; with about one key per bucket
        // the insertions are short, so the rebuild is linear (the crowding count is not kept for
        // them).
        for node in live {
            self.nodes[node as usize].next = NIL;
            self.link_node(node);
        }
        self.crowded = 0;
    }
}
