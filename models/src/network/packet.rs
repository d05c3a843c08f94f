//! Packets (ns-3 `Packet`): real header bytes, a payload of real bytes or virtual zeros, packet
//! tags and byte tags, a per-simulation unique id.
//!
//! ## Layout and cost
//! A packet is three regions, in order: `head` (real bytes, where headers are pushed), a run of
//! virtual zero bytes that costs no memory, and `tail` (real bytes: a real payload, trailers,
//! appended data). `head` and `tail` are slices of reference-counted buffers ([`Rc`]: a packet
//! lives in one simulation, on one thread, and the atomic counts of `Arc` were 4 % of a Wi-Fi
//! run; trace writers on other threads get copies of the bytes), so:
//!
//! - **clone** copies the struct and bumps at most four reference counts (head, tail, packet
//!   tags, byte tags). It never allocates and never copies bytes.
//! - **push_header** writes into the headroom reserved in front of `head` when `head`'s buffer
//!   is not shared; otherwise (copy-on-write) it copies `head` only (the headers, never a real
//!   payload, which lives in `tail`) into a fresh buffer with [`HEADROOM`] bytes in front. A
//!   packet that goes down a stack (UDP, IPv4, Ethernet) allocates its head buffer once.
//! - **pop_header** / **peek_header** move an offset; parsing reads the bytes in place when the
//!   header lies in `head`, else from a stack copy of the first [`MAX_HEADER_SIZE`] bytes.
//! - **virtual zeros** are materialised only by [`Packet::to_bytes`] / [`Packet::copy_to`] (the
//!   PCAP writer reuses one scratch buffer) and by the rare [`Packet::append`] of two packets that
//!   both hold zeros around real bytes. Checksums over zeros are computed without them.
//!
//! The unit tests check the no-copy claims on buffer identity (`Rc::ptr_eq`), since the crate
//! forbids the `unsafe` a counting allocator would need.
//!
//! ## Tags
//! Packet tags are typed (one per type, keyed by [`TypeId`]) and follow the packet through every
//! copy, fragment and append (the first operand's). Byte tags cover a byte range; headers added
//! later are outside that range, and fragments and appended packets keep the tags of the bytes
//! they carry (ns-3 semantics).

use super::headers::{Header, HeaderError, InternetChecksum, Trailer};
use std::any::{Any, TypeId};
use std::fmt;
use std::ops::Range;
use std::rc::Rc;

/// Bytes reserved in front of the headers when a head buffer is (re)allocated.
pub const HEADROOM: usize = 128;
/// The most bytes a header (or trailer) parser is given: larger headers do not exist in the
/// stacks modelled (Ethernet 14, IPv4 ≤ 60, TCP ≤ 60, ICMP unreachable ≤ 80, 802.11 ≤ 40).
pub const MAX_HEADER_SIZE: usize = 256;

/// The per-simulation packet id counter (a simulation extension, ns-3's global uid): ids start
/// at 0 and every created packet takes the next one. Copies and fragments keep the id.
#[derive(Debug, Default)]
pub struct PacketUids {
    next: u64,
}

impl PacketUids {
    /// The next id.
    #[allow(clippy::should_implement_trait)] // a counter, not an iterator
    pub fn next(&mut self) -> u64 {
        let id = self.next;
        self.next += 1;
        id
    }
}

/// A value that can be attached to a packet as a packet tag or byte tag.
pub trait Tag: Any + Clone + fmt::Debug + Send + Sync {}
impl<T: Any + Clone + fmt::Debug + Send + Sync> Tag for T {}

trait TagValue: Any + fmt::Debug + Send + Sync {
    fn clone_box(&self) -> Box<dyn TagValue>;
    fn as_any(&self) -> &dyn Any;
    fn into_any(self: Box<Self>) -> Box<dyn Any>;
}
impl<T: Tag> TagValue for T {
    fn clone_box(&self) -> Box<dyn TagValue> {
        Box::new(self.clone())
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn into_any(self: Box<Self>) -> Box<dyn Any> {
        self
    }
}

#[derive(Debug)]
struct TagEntry {
    id: TypeId,
    value: Box<dyn TagValue>,
}
impl Clone for TagEntry {
    fn clone(&self) -> Self {
        TagEntry { id: self.id, value: self.value.clone_box() }
    }
}

/// A byte tag over `[start, end)` in the packet's virtual coordinates (see `origin`).
#[derive(Debug)]
struct ByteTagEntry {
    id: TypeId,
    start: i64,
    end: i64,
    value: Box<dyn TagValue>,
}
impl Clone for ByteTagEntry {
    fn clone(&self) -> Self {
        ByteTagEntry { id: self.id, start: self.start, end: self.end, value: self.value.clone_box() }
    }
}

/// A slice `[start, end)` of a shared buffer; no buffer when empty and never allocated.
#[derive(Clone, Default)]
struct Chunk {
    buf: Option<Rc<Vec<u8>>>,
    start: usize,
    end: usize,
}

impl Chunk {
    fn from_vec(v: Vec<u8>, start: usize) -> Chunk {
        let end = v.len();
        Chunk { buf: Some(Rc::new(v)), start, end }
    }
    fn len(&self) -> usize {
        self.end - self.start
    }
    fn as_slice(&self) -> &[u8] {
        match &self.buf {
            Some(b) => &b[self.start..self.end],
            None => &[],
        }
    }
    fn slice(&self, r: Range<usize>) -> Chunk {
        if r.is_empty() {
            return Chunk::default();
        }
        Chunk { buf: self.buf.clone(), start: self.start + r.start, end: self.start + r.end }
    }
    fn concat(parts: &[&Chunk]) -> Chunk {
        let non_empty: Vec<&&Chunk> = parts.iter().filter(|c| c.len() > 0).collect();
        match non_empty.as_slice() {
            [] => Chunk::default(),
            [one] => (**one).clone(),
            many => {
                let mut v = Vec::with_capacity(many.iter().map(|c| c.len()).sum());
                for c in many {
                    v.extend_from_slice(c.as_slice());
                }
                Chunk::from_vec(v, 0)
            }
        }
    }

    /// `n` writable bytes in front of the chunk, in place when the buffer is ours and has the
    /// room, else in a fresh buffer with [`HEADROOM`] bytes in front (copy-on-write).
    fn prepend(&mut self, n: usize) -> &mut [u8] {
        let in_place = self.start >= n && self.buf.as_mut().is_some_and(|b| Rc::get_mut(b).is_some());
        if !in_place {
            let room = HEADROOM.max(n);
            let mut v = vec![0u8; room + self.len()];
            v[room..].copy_from_slice(self.as_slice());
            *self = Chunk::from_vec(v, room);
        }
        self.start -= n;
        let (start, end) = (self.start, self.start + n);
        let buf = self.buf.get_or_insert_with(Default::default);
        &mut Rc::make_mut(buf)[start..end]
    }

    /// `n` writable bytes after the chunk, in place when the buffer is ours.
    fn extend(&mut self, n: usize) -> &mut [u8] {
        let in_place = self.buf.as_mut().is_some_and(|b| Rc::get_mut(b).is_some());
        if !in_place {
            let mut v = Vec::with_capacity(self.len() + n + 16);
            v.extend_from_slice(self.as_slice());
            *self = Chunk::from_vec(v, 0);
        }
        let buf = Rc::make_mut(self.buf.get_or_insert_with(Default::default));
        buf.truncate(self.end);
        buf.resize(self.end + n, 0);
        let start = self.end;
        self.end += n;
        &mut buf[start..start + n]
    }
}

/// One region of a packet while it is being rearranged.
enum Seg {
    Bytes(Chunk),
    Zeros(usize),
}

/// A simulated packet. See the module documentation for its layout and costs.
#[derive(Clone)]
pub struct Packet {
    head: Chunk,
    zeros: usize,
    tail: Chunk,
    uid: u64,
    /// Virtual coordinate of byte 0, for byte tags: pushing a header lowers it, popping raises it.
    origin: i64,
    packet_tags: Option<Rc<Vec<TagEntry>>>,
    byte_tags: Option<Rc<Vec<ByteTagEntry>>>,
}

impl Packet {
    /// A packet of `len` virtual zero bytes (ns-3 `Create<Packet>(size)`), with the next id.
    pub fn zeros(uids: &mut PacketUids, len: usize) -> Packet {
        Packet::with_uid_zeros(uids.next(), len)
    }
    /// A packet holding a copy of `bytes`, with the next id.
    pub fn from_bytes(uids: &mut PacketUids, bytes: &[u8]) -> Packet {
        Packet::from_vec(uids.next(), bytes.to_vec())
    }
    /// A packet of `len` virtual zeros with a given id (for protocol machines that receive ids).
    pub fn with_uid_zeros(uid: u64, len: usize) -> Packet {
        Packet {
            head: Chunk::default(),
            zeros: len,
            tail: Chunk::default(),
            uid,
            origin: 0,
            packet_tags: None,
            byte_tags: None,
        }
    }
    /// A packet owning `bytes` (no copy) with a given id.
    pub fn from_vec(uid: u64, bytes: Vec<u8>) -> Packet {
        let tail = if bytes.is_empty() { Chunk::default() } else { Chunk::from_vec(bytes, 0) };
        Packet { tail, ..Packet::with_uid_zeros(uid, 0) }
    }

    /// The unique id (ns-3 `GetUid`).
    pub fn uid(&self) -> u64 {
        self.uid
    }
    /// Size in bytes, virtual zeros included (ns-3 `GetSize`).
    pub fn len(&self) -> usize {
        self.head.len() + self.zeros + self.tail.len()
    }
    /// Whether the packet has no byte.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    // ---- headers and trailers ----------------------------------------------------------------

    /// Prepends the serialised header.
    pub fn push_header<H: Header>(&mut self, header: &H) {
        let n = header.serialized_size();
        header.serialize(self.head.prepend(n));
        self.origin -= n as i64;
    }
    /// Parses the header at the start without removing it.
    pub fn peek_header<H: Header>(&self) -> Result<H, HeaderError> {
        self.parse_header::<H>().map(|(h, _)| h)
    }
    /// Parses and removes the header at the start; on error the packet is unchanged.
    pub fn pop_header<H: Header>(&mut self) -> Result<H, HeaderError> {
        let (h, n) = self.parse_header::<H>()?;
        self.remove_at_start(n.min(self.len()));
        Ok(h)
    }
    fn parse_header<H: Header>(&self) -> Result<(H, usize), HeaderError> {
        // Headers pushed by the stack sit whole in `head`: parse them in place. Only a header
        // that straddles regions (or an error, to report it on the full bytes) takes the copy.
        if self.head.len() > 0 {
            if let Ok(found) = H::deserialize(self.head.as_slice()) {
                return Ok(found);
            }
        }
        self.with_prefix(MAX_HEADER_SIZE, |b| H::deserialize(b))
    }
    /// Appends the serialised trailer.
    pub fn push_trailer<T: Trailer>(&mut self, trailer: &T) {
        let n = trailer.serialized_size();
        if self.tail.len() == 0 && self.zeros == 0 && self.head.len() > 0 {
            // Keep the packet in one buffer when it is headers only.
            let head = std::mem::take(&mut self.head);
            self.tail = head;
        }
        trailer.serialize(self.tail.extend(n));
    }
    /// Parses the trailer at the end without removing it.
    pub fn peek_trailer<T: Trailer>(&self) -> Result<T, HeaderError> {
        self.with_suffix(MAX_HEADER_SIZE, |b| T::deserialize(b).map(|(t, _)| t))
    }
    /// Parses and removes the trailer at the end; on error the packet is unchanged.
    pub fn pop_trailer<T: Trailer>(&mut self) -> Result<T, HeaderError> {
        let (t, n) = self.with_suffix(MAX_HEADER_SIZE, |b| T::deserialize(b))?;
        self.remove_at_end(n.min(self.len()));
        Ok(t)
    }

    /// Calls `f` with the first `min(n, len)` bytes, in place when they are real head bytes,
    /// else from a stack copy (no allocation up to [`MAX_HEADER_SIZE`]).
    fn with_prefix<R>(&self, n: usize, f: impl FnOnce(&[u8]) -> R) -> R {
        let n = n.min(self.len());
        if self.head.len() >= n {
            return f(&self.head.as_slice()[..n]);
        }
        let mut stack = [0u8; MAX_HEADER_SIZE];
        let mut heap;
        let buf: &mut [u8] = if n <= MAX_HEADER_SIZE {
            &mut stack[..n]
        } else {
            heap = vec![0u8; n];
            &mut heap
        };
        self.copy_range(0, buf);
        f(buf)
    }

    /// Calls `f` with the last `min(n, len)` bytes.
    fn with_suffix<R>(&self, n: usize, f: impl FnOnce(&[u8]) -> R) -> R {
        let n = n.min(self.len());
        if self.tail.len() >= n {
            let t = self.tail.as_slice();
            return f(&t[t.len() - n..]);
        }
        let mut stack = [0u8; MAX_HEADER_SIZE];
        let mut heap;
        let buf: &mut [u8] = if n <= MAX_HEADER_SIZE {
            &mut stack[..n]
        } else {
            heap = vec![0u8; n];
            &mut heap
        };
        self.copy_range(self.len() - n, buf);
        f(buf)
    }

    /// Copies bytes from `offset` into `out` (which must fit in the packet).
    fn copy_range(&self, offset: usize, out: &mut [u8]) {
        let mut pos = 0; // position in the packet of the region being read
        let mut done = 0;
        let mut take = |region: Option<&[u8]>, len: usize, done: &mut usize, pos: &mut usize| {
            let want = offset + *done;
            if *done < out.len() && want < *pos + len {
                let from = want - *pos;
                let k = (len - from).min(out.len() - *done);
                match region {
                    Some(bytes) => out[*done..*done + k].copy_from_slice(&bytes[from..from + k]),
                    None => out[*done..*done + k].fill(0),
                }
                *done += k;
            }
            *pos += len;
        };
        take(Some(self.head.as_slice()), self.head.len(), &mut done, &mut pos);
        take(None, self.zeros, &mut done, &mut pos);
        take(Some(self.tail.as_slice()), self.tail.len(), &mut done, &mut pos);
    }

    /// Removes `n` bytes from the start (ns-3 `RemoveAtStart`); removes everything if `n` is
    /// larger than the packet.
    pub fn remove_at_start(&mut self, n: usize) {
        let mut n = n.min(self.len());
        self.origin += n as i64;
        let k = n.min(self.head.len());
        self.head.start += k;
        n -= k;
        let k = n.min(self.zeros);
        self.zeros -= k;
        n -= k;
        self.tail.start += n;
    }

    /// Removes `n` bytes from the end (ns-3 `RemoveAtEnd`).
    pub fn remove_at_end(&mut self, n: usize) {
        let mut n = n.min(self.len());
        let k = n.min(self.tail.len());
        self.tail.end -= k;
        n -= k;
        let k = n.min(self.zeros);
        self.zeros -= k;
        n -= k;
        self.head.end -= n;
    }

    // ---- fragments and concatenation -------------------------------------------------------

    /// A copy of `len` bytes from `offset` (ns-3 `CreateFragment`), sharing the buffers, with the
    /// same id, the packet tags, and the byte tags of those bytes. Out-of-range parts are clipped.
    pub fn fragment(&self, offset: usize, len: usize) -> Packet {
        let total = self.len();
        let start = offset.min(total);
        let end = start.saturating_add(len).min(total);
        let clip = |lo: usize, n: usize| -> Range<usize> {
            let a = start.clamp(lo, lo + n) - lo;
            let b = end.clamp(lo, lo + n) - lo;
            a..b
        };
        let h = clip(0, self.head.len());
        let z = clip(self.head.len(), self.zeros);
        let t = clip(self.head.len() + self.zeros, self.tail.len());
        let origin = self.origin + start as i64;
        let byte_tags = self.byte_tags.as_ref().and_then(|tags| {
            let (lo, hi) = (origin, origin + (end - start) as i64);
            if tags.iter().all(|e| e.start < hi && e.end > lo) {
                return Some(tags.clone());
            }
            let kept: Vec<ByteTagEntry> =
                tags.iter().filter(|e| e.start < hi && e.end > lo).cloned().collect();
            (!kept.is_empty()).then(|| Rc::new(kept))
        });
        Packet {
            head: self.head.slice(h),
            zeros: z.len(),
            tail: self.tail.slice(t),
            uid: self.uid,
            origin,
            packet_tags: self.packet_tags.clone(),
            byte_tags,
        }
    }

    /// Appends `other`'s bytes and byte tags (ns-3 `AddAtEnd`); packet tags and id stay this
    /// packet's. Virtual zeros stay virtual except where both packets have zeros separated by
    /// real bytes (the smaller run is then materialised).
    pub fn append(&mut self, other: &Packet) {
        if other.is_empty() {
            return;
        }
        let shift = self.origin + self.len() as i64 - other.origin;
        let mut segs: Vec<Seg> = Vec::with_capacity(6);
        for (chunk, zeros) in [(&self.head, 0), (&Chunk::default(), self.zeros), (&self.tail, 0)]
            .into_iter()
            .chain([(&other.head, 0), (&Chunk::default(), other.zeros), (&other.tail, 0)])
        {
            if chunk.len() > 0 {
                segs.push(Seg::Bytes(chunk.clone()));
            } else if zeros > 0 {
                match segs.last_mut() {
                    Some(Seg::Zeros(z)) => *z += zeros,
                    _ => segs.push(Seg::Zeros(zeros)),
                }
            }
        }
        // Keep the largest zero run virtual; materialise the others.
        let keep = segs
            .iter()
            .enumerate()
            .filter_map(|(i, s)| match s {
                Seg::Zeros(z) => Some((*z, std::cmp::Reverse(i), i)),
                Seg::Bytes(_) => None,
            })
            .max()
            .map(|(_, _, i)| i);
        let materialise = |s: &Seg| match s {
            Seg::Bytes(c) => c.clone(),
            Seg::Zeros(z) => Chunk::from_vec(vec![0; *z], 0),
        };
        let (before, zeros, after): (Vec<Chunk>, usize, Vec<Chunk>) = match keep {
            Some(k) => (
                segs[..k].iter().map(materialise).collect(),
                match segs[k] {
                    Seg::Zeros(z) => z,
                    Seg::Bytes(_) => 0,
                },
                segs[k + 1..].iter().map(materialise).collect(),
            ),
            None => (Vec::new(), 0, segs.iter().map(materialise).collect()),
        };
        self.head = Chunk::concat(&before.iter().collect::<Vec<_>>());
        self.zeros = zeros;
        self.tail = Chunk::concat(&after.iter().collect::<Vec<_>>());
        if let Some(theirs) = &other.byte_tags {
            let mine = Rc::make_mut(self.byte_tags.get_or_insert_with(Default::default));
            mine.extend(theirs.iter().map(|e| ByteTagEntry {
                start: e.start + shift,
                end: e.end + shift,
                ..e.clone()
            }));
        }
    }

    /// Appends `n` virtual zero bytes at the end (padding): stays virtual unless real bytes
    /// already follow the zero run.
    pub fn append_zeros(&mut self, n: usize) {
        if self.tail.len() == 0 {
            self.zeros += n;
        } else {
            self.tail.extend(n);
        }
    }

    // ---- bytes ---------------------------------------------------------------------------------

    /// All bytes, virtual zeros materialised (ns-3 `CopyData`).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut v = Vec::with_capacity(self.len());
        self.copy_to(&mut v);
        v
    }
    /// Appends all bytes to `out` (reuse one buffer across packets to avoid allocating).
    pub fn copy_to(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(self.head.as_slice());
        out.resize(out.len() + self.zeros, 0);
        out.extend_from_slice(self.tail.as_slice());
    }
    /// Whether the packet holds virtual zeros (its payload costs no memory).
    pub fn has_virtual_zeros(&self) -> bool {
        self.zeros > 0
    }
    /// Feeds every byte into an Internet checksum, zeros without materialising them.
    pub fn checksum_into(&self, sum: &mut InternetChecksum) {
        sum.add_bytes(self.head.as_slice());
        sum.add_zeros(self.zeros);
        sum.add_bytes(self.tail.as_slice());
    }
    /// Calls `f` on each run of bytes in order: `Ok(bytes)` for real bytes, `Err(n)` for `n`
    /// virtual zeros (for CRCs and writers that stream).
    pub fn for_each_run(&self, mut f: impl FnMut(Result<&[u8], usize>)) {
        if self.head.len() > 0 {
            f(Ok(self.head.as_slice()));
        }
        if self.zeros > 0 {
            f(Err(self.zeros));
        }
        if self.tail.len() > 0 {
            f(Ok(self.tail.as_slice()));
        }
    }

    // ---- packet tags ---------------------------------------------------------------------------

    /// Attaches a packet tag, replacing (and returning) a tag of the same type.
    pub fn add_packet_tag<T: Tag>(&mut self, tag: T) -> Option<T> {
        let old = self.remove_packet_tag::<T>();
        let tags = Rc::make_mut(self.packet_tags.get_or_insert_with(Default::default));
        tags.push(TagEntry { id: TypeId::of::<T>(), value: Box::new(tag) });
        old
    }
    /// The packet tag of type `T`.
    pub fn packet_tag<T: Tag>(&self) -> Option<&T> {
        let tags = self.packet_tags.as_ref()?;
        tags.iter().find(|e| e.id == TypeId::of::<T>()).and_then(|e| e.value.as_any().downcast_ref())
    }
    /// Removes and returns the packet tag of type `T`.
    pub fn remove_packet_tag<T: Tag>(&mut self) -> Option<T> {
        let pos = self.packet_tags.as_ref()?.iter().position(|e| e.id == TypeId::of::<T>())?;
        let tags = Rc::make_mut(self.packet_tags.as_mut()?);
        let entry = tags.remove(pos);
        if tags.is_empty() {
            self.packet_tags = None;
        }
        entry.value.into_any().downcast::<T>().ok().map(|b| *b)
    }
    /// Removes every packet tag.
    pub fn remove_all_packet_tags(&mut self) {
        self.packet_tags = None;
    }

    // ---- byte tags ---------------------------------------------------------------------------

    /// Tags every byte of the packet as it is now (ns-3 `AddByteTag`).
    pub fn add_byte_tag<T: Tag>(&mut self, tag: T) {
        let len = self.len();
        self.add_byte_tag_range(tag, 0..len);
    }
    /// Tags the bytes in `range` (clipped to the packet).
    pub fn add_byte_tag_range<T: Tag>(&mut self, tag: T, range: Range<usize>) {
        let end = range.end.min(self.len());
        let start = range.start.min(end);
        let tags = Rc::make_mut(self.byte_tags.get_or_insert_with(Default::default));
        tags.push(ByteTagEntry {
            id: TypeId::of::<T>(),
            start: self.origin + start as i64,
            end: self.origin + end as i64,
            value: Box::new(tag),
        });
    }
    /// The byte tags of type `T` that cover bytes of the packet, with the range they cover, in
    /// the order they were added.
    pub fn byte_tags<T: Tag>(&self) -> impl Iterator<Item = (Range<usize>, &T)> + '_ {
        let (origin, len) = (self.origin, self.len() as i64);
        self.byte_tags.iter().flat_map(|t| t.iter()).filter_map(move |e| {
            if e.id != TypeId::of::<T>() {
                return None;
            }
            let a = (e.start - origin).clamp(0, len);
            let b = (e.end - origin).clamp(0, len);
            (a < b).then(|| {
                (a as usize..b as usize, e.value.as_any().downcast_ref::<T>().expect("keyed by type"))
            })
        })
    }
    /// Removes every byte tag.
    pub fn remove_all_byte_tags(&mut self) {
        self.byte_tags = None;
    }
}

impl fmt::Debug for Packet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Packet")
            .field("uid", &self.uid)
            .field("len", &self.len())
            .field("head", &self.head.len())
            .field("zeros", &self.zeros)
            .field("tail", &self.tail.len())
            .finish()
    }
}

impl PartialEq for Packet {
    /// Same bytes (tags and ids are not compared).
    fn eq(&self, other: &Packet) -> bool {
        self.len() == other.len() && self.to_bytes() == other.to_bytes()
    }
}

#[cfg(test)]
impl Packet {
    fn head_buffer(&self) -> Option<&Rc<Vec<u8>>> {
        self.head.buf.as_ref()
    }
    fn tail_buffer(&self) -> Option<&Rc<Vec<u8>>> {
        self.tail.buf.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::headers::{Ipv4Header, UdpHeader};
    use crate::network::Ipv4Address;
    use proptest::prelude::*;

    #[derive(Clone, Debug, PartialEq)]
    struct FlowId(u32);
    #[derive(Clone, Debug, PartialEq)]
    struct Mark(&'static str);

    fn udp_ip(p: &mut Packet) {
        p.push_header(&UdpHeader::new(49153, 9, p.len()));
        let mut ip = Ipv4Header::default();
        ip.source = Ipv4Address::new(10, 1, 1, 1);
        ip.destination = Ipv4Address::new(10, 1, 1, 2);
        ip.protocol = 17;
        ip.payload_size = p.len() as u16;
        p.push_header(&ip);
    }

    #[test]
    fn uids_are_per_simulation_and_copies_keep_them() {
        let mut sim = iodsim_core::Simulation::new();
        let a = Packet::zeros(sim.extension_mut::<PacketUids>(), 10);
        let b = Packet::zeros(sim.extension_mut::<PacketUids>(), 10);
        assert_eq!((a.uid(), b.uid()), (0, 1));
        assert_eq!(a.clone().uid(), 0);
        assert_eq!(b.fragment(2, 3).uid(), 1);
        let mut other = iodsim_core::Simulation::new();
        assert_eq!(Packet::zeros(other.extension_mut::<PacketUids>(), 1).uid(), 0);
    }

    #[test]
    fn push_into_headroom_does_not_copy_and_clone_shares() {
        let mut uids = PacketUids::default();
        let mut p = Packet::zeros(&mut uids, 1000);
        p.push_header(&UdpHeader::new(1, 2, 1000));
        let buf = p.head_buffer().unwrap().clone();
        let ptr = Rc::as_ptr(&buf);
        drop(buf);
        let mut ip = Ipv4Header::default();
        ip.payload_size = 1008;
        p.push_header(&ip);
        assert_eq!(Rc::as_ptr(p.head_buffer().unwrap()), ptr, "second header went into headroom");
        assert_eq!(p.len(), 1028);
        assert!(p.has_virtual_zeros());

        // A clone shares both buffers; popping moves offsets only.
        let mut q = p.clone();
        assert!(Rc::ptr_eq(p.head_buffer().unwrap(), q.head_buffer().unwrap()));
        let _: Ipv4Header = q.pop_header().unwrap();
        let _: UdpHeader = q.pop_header().unwrap();
        assert_eq!(q.len(), 1000);
        assert!(Rc::ptr_eq(p.head_buffer().unwrap(), q.head_buffer().unwrap()));

        // Pushing onto a shared head copies the head (headers only), never the payload.
        let mut real = Packet::from_bytes(&mut uids, &[7u8; 500]);
        let payload = Rc::as_ptr(real.tail_buffer().unwrap());
        let keep = real.clone();
        real.push_header(&UdpHeader::new(1, 2, 500));
        assert_eq!(Rc::as_ptr(real.tail_buffer().unwrap()), payload);
        assert_eq!(Rc::as_ptr(keep.tail_buffer().unwrap()), payload);
        let mut copy = real.clone();
        copy.push_header(&ip);
        assert!(!Rc::ptr_eq(copy.head_buffer().unwrap(), real.head_buffer().unwrap()), "copy-on-write");
        assert_eq!(real.len(), 508);
        assert_eq!(copy.len(), 528);
        assert_eq!(&copy.to_bytes()[20..], &real.to_bytes()[..]);
    }

    #[test]
    fn headers_pop_in_order_and_errors_leave_the_packet() {
        let mut uids = PacketUids::default();
        let mut p = Packet::zeros(&mut uids, 32);
        udp_ip(&mut p);
        let bytes = p.to_bytes();
        assert_eq!(bytes.len(), 60);
        let ip: Ipv4Header = p.peek_header().unwrap();
        assert_eq!(ip.protocol, 17);
        assert_eq!(p.pop_header::<Ipv4Header>().unwrap(), ip);
        let udp: UdpHeader = p.pop_header().unwrap();
        assert_eq!((udp.source_port, udp.destination_port), (49153, 9));
        assert_eq!(p.len(), 32);
        let mut short = Packet::zeros(&mut uids, 3);
        assert!(short.pop_header::<UdpHeader>().is_err());
        assert_eq!(short.len(), 3);
        // The same bytes parsed from a flat buffer.
        let mut flat = Packet::from_vec(9, bytes);
        assert_eq!(flat.pop_header::<Ipv4Header>().unwrap(), ip);
    }

    #[test]
    fn packet_tags_follow_copies() {
        let mut uids = PacketUids::default();
        let mut p = Packet::zeros(&mut uids, 10);
        assert_eq!(p.add_packet_tag(FlowId(3)), None);
        assert_eq!(p.add_packet_tag(FlowId(4)), Some(FlowId(3)));
        p.add_packet_tag(Mark("x"));
        let mut q = p.fragment(0, 5);
        assert_eq!(q.packet_tag::<FlowId>(), Some(&FlowId(4)));
        assert_eq!(q.remove_packet_tag::<FlowId>(), Some(FlowId(4)));
        assert_eq!(q.packet_tag::<FlowId>(), None);
        assert_eq!(p.packet_tag::<FlowId>(), Some(&FlowId(4)), "the original keeps its tag");
        assert_eq!(q.packet_tag::<Mark>(), Some(&Mark("x")));
    }

    #[test]
    fn byte_tags_cover_their_bytes_through_headers_fragments_and_appends() {
        let mut uids = PacketUids::default();
        let mut a = Packet::zeros(&mut uids, 100);
        a.add_byte_tag(Mark("a"));
        a.push_header(&UdpHeader::new(1, 2, 100));
        let tags: Vec<_> = a.byte_tags::<Mark>().collect();
        assert_eq!(tags, vec![(8..108, &Mark("a"))]);
        let mut b = Packet::from_bytes(&mut uids, &[1; 50]);
        b.add_byte_tag_range(Mark("b"), 10..20);
        a.append(&b);
        assert_eq!(a.len(), 158);
        let tags: Vec<_> = a.byte_tags::<Mark>().collect();
        assert_eq!(tags, vec![(8..108, &Mark("a")), (118..128, &Mark("b"))]);
        let f = a.fragment(100, 20);
        let tags: Vec<_> = f.byte_tags::<Mark>().collect();
        assert_eq!(tags, vec![(0..8, &Mark("a")), (18..20, &Mark("b"))]);
        let mut g = a.clone();
        g.remove_at_start(120);
        let tags: Vec<_> = g.byte_tags::<Mark>().collect();
        assert_eq!(tags, vec![(0..8, &Mark("b"))]);
        assert_eq!(g.byte_tags::<FlowId>().count(), 0);
    }

    #[test]
    fn zeros_stay_virtual_when_appending_zero_payloads() {
        let mut uids = PacketUids::default();
        let mut a = Packet::zeros(&mut uids, 1000);
        for _ in 0..10 {
            a.append(&Packet::zeros(&mut uids, 1000));
        }
        assert_eq!(a.len(), 11000);
        assert!(a.head_buffer().is_none() && a.tail_buffer().is_none(), "nothing allocated");
        let seg = a.fragment(500, 1380);
        assert_eq!(seg.len(), 1380);
        assert!(seg.head_buffer().is_none() && seg.tail_buffer().is_none());
    }

    #[test]
    fn trailers_round_trip() {
        use crate::network::headers::EthernetTrailer;
        let mut uids = PacketUids::default();
        let mut p = Packet::zeros(&mut uids, 46);
        p.push_header(&UdpHeader::new(1, 2, 46));
        let fcs = EthernetTrailer::with_fcs_of(&p);
        p.push_trailer(&fcs);
        assert_eq!(p.len(), 58);
        assert_eq!(p.peek_trailer::<EthernetTrailer>().unwrap(), fcs);
        assert_eq!(p.pop_trailer::<EthernetTrailer>().unwrap(), fcs);
        assert!(fcs.check_fcs(&p));
        assert_eq!(p.len(), 54);
    }

    /// A reference model of a packet's bytes: plain vectors.
    #[derive(Clone, Debug)]
    enum Op {
        Push(u16),
        Pop(u8),
        Trim(u8),
        Frag(u16, u16),
        AppendZeros(u16),
        AppendBytes(Vec<u8>),
        Clone,
    }

    fn op() -> impl Strategy<Value = Op> {
        prop_oneof![
            any::<u16>().prop_map(Op::Push),
            any::<u8>().prop_map(Op::Pop),
            any::<u8>().prop_map(Op::Trim),
            (any::<u16>(), any::<u16>()).prop_map(|(a, b)| Op::Frag(a % 600, b % 600)),
            (0u16..300).prop_map(Op::AppendZeros),
            prop::collection::vec(any::<u8>(), 0..40).prop_map(Op::AppendBytes),
            Just(Op::Clone),
        ]
    }

    proptest! {
        #[test]
        fn bytes_match_a_flat_reference(ops in prop::collection::vec(op(), 0..30)) {
            let mut uids = PacketUids::default();
            let mut p = Packet::zeros(&mut uids, 200);
            let mut model = vec![0u8; 200];
            let mut keep = Vec::new();
            for o in ops {
                match o {
                    Op::Push(port) => {
                        let h = UdpHeader::new(port, port.wrapping_add(1), 0);
                        p.push_header(&h);
                        let mut b = vec![0u8; 8];
                        h.serialize(&mut b);
                        b.extend_from_slice(&model);
                        model = b;
                    }
                    Op::Pop(n) => {
                        let n = (n as usize).min(model.len());
                        p.remove_at_start(n);
                        model.drain(..n);
                    }
                    Op::Trim(n) => {
                        let n = (n as usize).min(model.len());
                        p.remove_at_end(n);
                        model.truncate(model.len() - n);
                    }
                    Op::Frag(off, len) => {
                        p = p.fragment(off as usize, len as usize);
                        let a = (off as usize).min(model.len());
                        let b = (a + len as usize).min(model.len());
                        model = model[a..b].to_vec();
                    }
                    Op::AppendZeros(n) => {
                        p.append(&Packet::with_uid_zeros(0, n as usize));
                        model.resize(model.len() + n as usize, 0);
                    }
                    Op::AppendBytes(b) => {
                        p.append(&Packet::from_vec(0, b.clone()));
                        model.extend_from_slice(&b);
                    }
                    Op::Clone => keep.push((p.clone(), model.clone())),
                }
                prop_assert_eq!(p.len(), model.len());
                prop_assert_eq!(&p.to_bytes(), &model);
            }
            for (k, m) in keep {
                prop_assert_eq!(k.to_bytes(), m, "a clone is unaffected by later changes");
            }
        }
    }
}
