//! RLC unacknowledged mode (3GPP TS 36.322 §5.1.2, ns-3 `LteRlcUm`), as a protocol machine
//! without a simulator: time is passed in, the one timer (t-Reordering) is a deadline the owner
//! polls ([`UmRx::timeout`]) and reports ([`UmRx::on_timeout`]).
//!
//! The transmitter fills each transmission opportunity with one UMD PDU: SDUs in order,
//! concatenated, the last one segmented when it does not fit, its header a 10-bit sequence
//! number, the framing info (does the PDU start inside an SDU, end inside one) and a length
//! indicator per SDU boundary inside it. Its buffer holds at most `MaxTxBufferSize` bytes (ns-3:
//! 10 kB); later SDUs are dropped. The receiver places PDUs in a reordering window of 512
//! sequence numbers, reassembles SDUs in sequence order and delivers them once every earlier
//! PDU is in or given up for lost (t-Reordering, ns-3: 100 ms); an SDU missing a segment is
//! discarded.
//!
//! ```
//! use iodsim_core::Time;
//! use iodsim_models::lte::rlc::um::{UmRx, UmTx};
//! use iodsim_models::network::Packet;
//!
//! let mut tx = UmTx::new(10 * 1024);
//! let mut rx = UmRx::new(Time::from_millis(100));
//! tx.push_sdu(Packet::from_vec(1, vec![7; 300]));
//! tx.push_sdu(Packet::from_vec(2, vec![8; 100]));
//! let mut delivered = Vec::new();
//! for bytes in [120, 120, 200] {
//!     if let Some(pdu) = tx.tx_opportunity(bytes) {
//!         delivered.extend(rx.receive(Time::ZERO, pdu).unwrap());
//!     }
//! }
//! assert_eq!(delivered.iter().map(|p| p.len()).collect::<Vec<_>>(), vec![300, 100]);
//! ```

use crate::network::headers::{Header, HeaderError};
use crate::network::Packet;
use iodsim_core::Time;
use std::collections::{BTreeMap, VecDeque};

/// Sequence numbers are 10 bits.
pub const SN_MODULUS: u16 = 1024;
/// Half the sequence number space.
pub const WINDOW: u16 = 512;
/// The fixed part of the header.
const FIXED_HEADER: usize = 2;
/// Largest length indicator (11 bits).
const MAX_LI: usize = 2047;

/// The UMD PDU header with a 10-bit sequence number (TS 36.322 §6.2.1.3).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UmdHeader {
    /// Framing info: the first byte is not the first of an SDU.
    pub starts_inside: bool,
    /// Framing info: the last byte is not the last of an SDU.
    pub ends_inside: bool,
    /// Sequence number.
    pub sn: u16,
    /// The length of every data field but the last.
    pub lengths: Vec<u16>,
}

impl Header for UmdHeader {
    fn serialized_size(&self) -> usize {
        FIXED_HEADER + lengths_size(self.lengths.len())
    }

    fn serialize(&self, buf: &mut [u8]) {
        let fi = (u8::from(self.starts_inside) << 1) | u8::from(self.ends_inside);
        let e = u8::from(!self.lengths.is_empty());
        buf[0] = (fi << 3) | (e << 2) | ((self.sn >> 8) as u8 & 0x3);
        buf[1] = self.sn as u8;
        write_lengths(&mut buf[FIXED_HEADER..], &self.lengths);
    }

    fn deserialize(buf: &[u8]) -> Result<(UmdHeader, usize), HeaderError> {
        let truncated = |needed| HeaderError::Truncated { header: "UmdHeader", needed, available: buf.len() };
        if buf.len() < FIXED_HEADER {
            return Err(truncated(FIXED_HEADER));
        }
        let fi = buf[0] >> 3 & 0x3;
        let more = buf[0] & 0x4 != 0;
        let sn = (u16::from(buf[0] & 0x3) << 8) | u16::from(buf[1]);
        let lengths = if more { read_lengths(&buf[FIXED_HEADER..], "UmdHeader")? } else { Vec::new() };
        let header = UmdHeader { starts_inside: fi & 0x2 != 0, ends_inside: fi & 0x1 != 0, sn, lengths };
        let size = header.serialized_size();
        Ok((header, size))
    }
}

/// Writes the E/LI fields of `lengths` (12 bits each, two per three bytes, the last padded to
/// a byte; E set on all but the last) at the start of `buf`.
pub(crate) fn write_lengths(buf: &mut [u8], lengths: &[u16]) {
    let mut bits: u64 = 0;
    let mut n = 0;
    let mut at = 0;
    for (k, &li) in lengths.iter().enumerate() {
        let more = u64::from(k + 1 < lengths.len());
        bits = (bits << 12) | (more << 11) | u64::from(li & 0x7ff);
        n += 12;
        while n >= 8 {
            buf[at] = (bits >> (n - 8)) as u8;
            at += 1;
            n -= 8;
        }
    }
    if n > 0 {
        buf[at] = (bits << (8 - n)) as u8;
    }
}

/// Reads E/LI fields from the start of `buf` until one has E clear.
pub(crate) fn read_lengths(buf: &[u8], header: &'static str) -> Result<Vec<u16>, HeaderError> {
    let mut lengths = Vec::new();
    let mut bit = 0;
    loop {
        let end = bit + 12;
        if buf.len() * 8 < end {
            return Err(HeaderError::Truncated { header, needed: end.div_ceil(8), available: buf.len() });
        }
        let field = read_bits(buf, bit, 12);
        lengths.push(field & 0x7ff);
        bit = end;
        if field & 0x800 == 0 {
            return Ok(lengths);
        }
    }
}

/// `n` (≤ 16) bits of `buf` from bit `at` (most significant first).
pub(crate) fn read_bits(buf: &[u8], at: usize, n: usize) -> u16 {
    (0..n).fold(0u16, |v, i| {
        let b = at + i;
        (v << 1) | u16::from(buf[b / 8] >> (7 - b % 8) & 1)
    })
}

/// The bytes the E/LI fields of `count` lengths take.
pub(crate) fn lengths_size(count: usize) -> usize {
    (count * 3).div_ceil(2)
}

/// SDUs waiting to be sent, the first possibly in part (both modes' transmit buffer).
#[derive(Clone, Debug)]
pub(crate) struct SduQueue {
    buffer: VecDeque<Packet>,
    /// Bytes of the first SDU already sent in earlier PDUs.
    sent_of_first: usize,
    /// Bytes still to send.
    buffered: usize,
    max_buffer: usize,
}

/// The data of one PDU taken from an [`SduQueue`].
pub(crate) struct Fields {
    /// The data fields, concatenated.
    pub data: Packet,
    /// The length of every field but the last.
    pub lengths: Vec<u16>,
    /// The first byte is not the first of an SDU.
    pub starts_inside: bool,
    /// The last byte is not the last of an SDU.
    pub ends_inside: bool,
}

impl SduQueue {
    pub(crate) fn new(max_buffer: usize) -> SduQueue {
        SduQueue { buffer: VecDeque::new(), sent_of_first: 0, buffered: 0, max_buffer }
    }

    /// Queues an SDU; false when the buffer would exceed its size.
    pub(crate) fn push(&mut self, sdu: Packet) -> bool {
        if self.buffered + sdu.len() > self.max_buffer {
            return false;
        }
        self.buffered += sdu.len();
        self.buffer.push_back(sdu);
        true
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.buffer.is_empty()
    }

    /// Bytes waiting, with ns-3's estimate of 2 header bytes per SDU.
    pub(crate) fn queued_bytes(&self) -> u32 {
        if self.buffered == 0 {
            0
        } else {
            (self.buffered + FIXED_HEADER * self.buffer.len()) as u32
        }
    }

    /// The data of a PDU of at most `room` bytes after its fixed header: SDUs in order,
    /// concatenated (each length indicator taking its 12 bits of the room), the last segmented
    /// when it does not fit. `None` when nothing waits or `room` is 0.
    pub(crate) fn take(&mut self, mut room: usize) -> Option<Fields> {
        if self.buffer.is_empty() || room == 0 {
            return None;
        }
        let starts_inside = self.sent_of_first > 0;
        let mut fields: Vec<Packet> = Vec::new();
        let mut ends_inside = false;
        while let Some(sdu) = self.buffer.front() {
            let left = sdu.len() - self.sent_of_first;
            if left > room {
                fields.push(sdu.fragment(self.sent_of_first, room));
                self.sent_of_first += room;
                self.buffered -= room;
                ends_inside = true;
                break;
            }
            fields.push(sdu.fragment(self.sent_of_first, left));
            self.buffered -= left;
            self.sent_of_first = 0;
            self.buffer.pop_front();
            room -= left;
            // Another field needs this one's length indicator: 12 bits, so 2 bytes for an odd
            // count and 1 more for an even one; and at least a byte of data after it.
            let li_cost = if fields.len() % 2 == 1 { 2 } else { 1 };
            if self.buffer.is_empty() || left > MAX_LI || room <= li_cost {
                break;
            }
            room -= li_cost;
        }
        let lengths = fields[..fields.len() - 1].iter().map(|f| f.len() as u16).collect();
        let mut data = fields[0].clone();
        for f in &fields[1..] {
            data.append(f);
        }
        Some(Fields { data, lengths, starts_inside, ends_inside })
    }
}

/// The transmitting side.
#[derive(Clone, Debug)]
pub struct UmTx {
    queue: SduQueue,
    next_sn: u16,
}

impl UmTx {
    /// A transmitter holding at most `max_buffer` bytes of SDUs (`MaxTxBufferSize`).
    pub fn new(max_buffer: usize) -> UmTx {
        UmTx { queue: SduQueue::new(max_buffer), next_sn: 0 }
    }

    /// Queues an SDU; false (dropped) when the buffer would exceed its size (ns-3 `TxDrop`).
    pub fn push_sdu(&mut self, sdu: Packet) -> bool {
        self.queue.push(sdu)
    }

    /// Bytes waiting, with ns-3's estimate of 2 header bytes per SDU (the buffer status).
    pub fn queued_bytes(&self) -> u32 {
        self.queue.queued_bytes()
    }

    /// Builds the PDU for a transmission opportunity of `bytes` (`None` if nothing waits or
    /// the opportunity cannot hold a header and a byte of data).
    pub fn tx_opportunity(&mut self, bytes: usize) -> Option<Packet> {
        let f = self.queue.take(bytes.checked_sub(FIXED_HEADER)?)?;
        let header = UmdHeader {
            starts_inside: f.starts_inside,
            ends_inside: f.ends_inside,
            sn: self.next_sn,
            lengths: f.lengths,
        };
        self.next_sn = (self.next_sn + 1) % SN_MODULUS;
        let mut pdu = f.data;
        pdu.push_header(&header);
        Some(pdu)
    }
}

/// A received PDU waiting for reassembly: its header and data.
#[derive(Clone, Debug)]
struct Stored {
    header: UmdHeader,
    data: Packet,
}

/// The receiving side.
#[derive(Clone, Debug)]
pub struct UmRx {
    t_reordering: Time,
    /// VR(UR): the earliest sequence number still waited for.
    ur: u16,
    /// VR(UX): the number after the one that started t-Reordering.
    ux: u16,
    /// VR(UH): one past the highest number received.
    uh: u16,
    timer: Option<Time>,
    buffer: BTreeMap<u16, Stored>,
    reassembly: Reassembly,
}

impl UmRx {
    /// A receiver with t-Reordering `t_reordering` (`ReorderingTimer`).
    pub fn new(t_reordering: Time) -> UmRx {
        UmRx {
            t_reordering,
            ur: 0,
            ux: 0,
            uh: 0,
            timer: None,
            buffer: BTreeMap::new(),
            reassembly: Reassembly::default(),
        }
    }

    /// When t-Reordering expires, if running.
    pub fn timeout(&self) -> Option<Time> {
        self.timer
    }

    /// `sn`'s place relative to the window's lower edge VR(UH) − 512 (modular arithmetic).
    fn offset(&self, sn: u16) -> u16 {
        (sn + SN_MODULUS - (self.uh + SN_MODULUS - WINDOW) % SN_MODULUS) % SN_MODULUS
    }

    fn in_window(&self, sn: u16) -> bool {
        self.offset(sn) < WINDOW
    }

    /// A PDU arrived at `now`: the SDUs it completes, in order. A PDU whose header does not
    /// parse is an error (and is dropped).
    pub fn receive(&mut self, now: Time, mut pdu: Packet) -> Result<Vec<Packet>, HeaderError> {
        let header: UmdHeader = pdu.pop_header()?;
        let x = header.sn;
        // Offsets from the window's lower edge: VR(UH) is always at the window's size.
        let (ox, our) = (self.offset(x), self.offset(self.ur));
        let duplicate = (our < ox && ox < WINDOW && self.buffer.contains_key(&x)) || ox < our;
        let mut out = Vec::new();
        if duplicate {
            return Ok(out);
        }
        self.buffer.insert(x, Stored { header, data: pdu });
        if !self.in_window(x) {
            // Beyond the window's top: the window moves; what falls out below is reassembled.
            self.uh = (x + 1) % SN_MODULUS;
            let floor = (self.uh + SN_MODULUS - WINDOW) % SN_MODULUS;
            self.reassemble_below(floor, &mut out);
            if !self.in_window(self.ur) {
                self.ur = floor;
            }
        }
        if self.buffer.contains_key(&self.ur) {
            self.ur = self.first_missing_from(self.ur);
            let ur = self.ur;
            self.reassemble_below(ur, &mut out);
        }
        self.update_timer(now);
        Ok(out)
    }

    /// t-Reordering expired at `now`: PDUs still missing before VR(UX) are given up; the SDUs
    /// that frees, in order.
    pub fn on_timeout(&mut self, now: Time) -> Vec<Packet> {
        let mut out = Vec::new();
        if self.timer.is_none_or(|t| t > now) {
            return out;
        }
        self.timer = None;
        self.ur = self.first_missing_from(self.ux);
        let ur = self.ur;
        self.reassemble_below(ur, &mut out);
        self.update_timer(now);
        out
    }

    fn update_timer(&mut self, now: Time) {
        if self.timer.is_some() {
            let ux_done = self.offset(self.ux) <= self.offset(self.ur);
            let ux_out = !self.in_window(self.ux) && self.ux != self.uh;
            if ux_done || ux_out {
                self.timer = None;
            }
        }
        if self.timer.is_none() && self.offset(self.uh) > self.offset(self.ur) {
            self.timer = Some(now + self.t_reordering);
            self.ux = self.uh;
        }
    }

    /// The first sequence number from `sn` on (up to VR(UH)) not received.
    fn first_missing_from(&self, mut sn: u16) -> u16 {
        while sn != self.uh && self.buffer.contains_key(&sn) {
            sn = (sn + 1) % SN_MODULUS;
        }
        sn
    }

    /// Reassembles, in order, every stored PDU below `limit` (in window order).
    fn reassemble_below(&mut self, limit: u16, out: &mut Vec<Packet>) {
        let limit_offset = self.offset(limit);
        let mut due: Vec<u16> =
            self.buffer.keys().copied().filter(|&sn| self.offset(sn) < limit_offset).collect();
        due.sort_by_key(|&sn| self.offset(sn));
        for sn in due {
            if let Some(s) = self.buffer.remove(&sn) {
                self.reassemble(sn, s, out);
            }
        }
    }

    fn reassemble(&mut self, sn: u16, s: Stored, out: &mut Vec<Packet>) {
        let h = &s.header;
        self.reassembly.push(sn, h.starts_inside, h.ends_inside, &h.lengths, &s.data, out);
    }
}

/// SDU reassembly from PDUs taken in sequence order (TS 36.322 §5.1.2.2.3, §5.1.3.2.3).
#[derive(Clone, Debug, Default)]
pub(crate) struct Reassembly {
    /// The partial SDU, and the sequence number of the PDU that continues it.
    partial: Option<(Packet, u16)>,
}

impl Reassembly {
    /// The data fields of PDU `sn` (split at `lengths`) join the partial SDU (when it is the
    /// next PDU and continues it) or start SDUs; complete SDUs go to `out`. A partial SDU not
    /// continued by the next PDU is discarded (a segment was lost).
    pub(crate) fn push(
        &mut self,
        sn: u16,
        starts_inside: bool,
        ends_inside: bool,
        lengths: &[u16],
        data: &Packet,
        out: &mut Vec<Packet>,
    ) {
        let mut fields = Vec::with_capacity(lengths.len() + 1);
        let mut at = 0;
        for &li in lengths {
            fields.push(data.fragment(at, usize::from(li)));
            at += usize::from(li);
        }
        fields.push(data.fragment(at, data.len().saturating_sub(at)));
        let last = fields.len() - 1;
        for (k, field) in fields.into_iter().enumerate() {
            let piece = if k == 0 && starts_inside {
                match self.partial.take() {
                    Some((mut p, expected)) if expected == sn => {
                        p.append(&field);
                        Some(p)
                    }
                    _ => None,
                }
            } else {
                self.partial = None;
                Some(field)
            };
            let Some(piece) = piece else { continue };
            if k == last && ends_inside {
                self.partial = Some((piece, (sn + 1) % SN_MODULUS));
            } else {
                out.push(piece);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn sdu(id: u64, len: usize) -> Packet {
        Packet::from_vec(id, (0..len).map(|i| (id as usize * 31 + i) as u8).collect())
    }

    #[test]
    fn header_round_trip() {
        for lengths in [vec![], vec![5], vec![5, 2047], vec![1, 2, 3]] {
            let h = UmdHeader { starts_inside: true, ends_inside: false, sn: 777, lengths };
            let mut buf = vec![0; h.serialized_size()];
            h.serialize(&mut buf);
            let (back, used) = UmdHeader::deserialize(&buf).unwrap();
            assert_eq!((back, used), (h.clone(), h.serialized_size()));
        }
        // TS 36.322: FI 01 (ends inside), E 0, SN 0x155.
        let h = UmdHeader { starts_inside: false, ends_inside: true, sn: 0x155, lengths: vec![] };
        let mut buf = vec![0; 2];
        h.serialize(&mut buf);
        assert_eq!(buf, [0b0000_1001, 0x55]);
    }

    #[test]
    fn segments_and_concatenates() {
        let mut tx = UmTx::new(10_000);
        assert!(tx.push_sdu(sdu(1, 100)) && tx.push_sdu(sdu(2, 50)));
        assert_eq!(tx.queued_bytes(), 154);
        // 2 header + 60 data: a segment of SDU 1.
        let p1 = tx.tx_opportunity(62).unwrap();
        assert_eq!(p1.len(), 62);
        // The rest of SDU 1 (40), an LI (2 bytes), then SDU 2 whole (50): 94 bytes.
        let p2 = tx.tx_opportunity(200).unwrap();
        assert_eq!(p2.len(), 2 + 2 + 40 + 50);
        let mut rx = UmRx::new(Time::from_millis(100));
        assert!(rx.receive(Time::ZERO, p1).unwrap().is_empty());
        let got = rx.receive(Time::ZERO, p2).unwrap();
        assert_eq!(
            got.iter().map(Packet::to_bytes).collect::<Vec<_>>(),
            vec![sdu(1, 100).to_bytes(), sdu(2, 50).to_bytes()]
        );
    }

    /// ns-3.37's `lte-rlc-um-transmitter` suite: SDUs in, opportunities of the given sizes,
    /// the data of each PDU (header off) exactly as the suite expects.
    #[test]
    fn ns3_transmitter_suite() {
        let text = |t: &str| Packet::from_vec(0, t.as_bytes().to_vec());
        let data = |tx: &mut UmTx, bytes: usize| {
            let mut pdu = tx.tx_opportunity(bytes).expect("a PDU");
            pdu.pop_header::<UmdHeader>().unwrap();
            String::from_utf8(pdu.to_bytes()).unwrap()
        };
        let abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZ";
        // One SDU, one PDU.
        let mut tx = UmTx::new(10_000);
        tx.push_sdu(text(abc));
        assert_eq!(data(&mut tx, 28), abc);
        // Segmentation.
        let mut tx = UmTx::new(10_000);
        tx.push_sdu(text(abc));
        for (bytes, want) in [(10, "ABCDEFGH"), (10, "IJKLMNOP"), (10, "QRSTUVWX"), (4, "YZ")] {
            assert_eq!(data(&mut tx, bytes), want);
        }
        // Concatenation.
        let mut tx = UmTx::new(10_000);
        for t in ["ABCDEFGH", "IJKLMNOPQR", "STUVWXYZ"] {
            tx.push_sdu(text(t));
        }
        assert_eq!(data(&mut tx, 31), abc);
        // The "ReportBufferStatus primitive" case: segments and concatenations in turn.
        let mut tx = UmTx::new(10_000);
        for t in ["ABCDEFGHIJ", "KLMNOPQRS", "TUVWXYZ"] {
            tx.push_sdu(text(t));
        }
        assert_eq!(data(&mut tx, (2 + 2) + (10 + 6)), "ABCDEFGHIJKLMNOP");
        for t in ["ABCDEFGH", "IJKLMNOPQRST", "UVWXYZ"] {
            tx.push_sdu(text(t));
        }
        assert_eq!(data(&mut tx, 2 + 3), "QRS");
        for t in ["ABCDEFGH", "IJKLMNOPQRST", "UVWXYZ", "ABCDEFGHIJ", "KLMNOPQRST", "UVWXYZ"] {
            tx.push_sdu(text(t));
        }
        assert_eq!(data(&mut tx, 2 + 7), "TUVWXYZ");
        assert_eq!(data(&mut tx, (2 + 2) + (8 + 2)), "ABCDEFGHIJ");
        for t in ["ABCDEFGHIJ", "KLMNOPQRST", "UVWXYZ"] {
            tx.push_sdu(text(t));
        }
        assert_eq!(data(&mut tx, 2 + 2), "KL");
        assert_eq!(data(&mut tx, 2 + 3), "MNO");
        assert_eq!(data(&mut tx, 2 + 5), "PQRST");
        assert_eq!(
            data(&mut tx, (2 + 2 + 1 + 2 + 1 + 2 + 1) + (6 + 8 + 12 + 6 + 10 + 10 + 3)),
            "UVWXYZABCDEFGHIJKLMNOPQRSTUVWXYZABCDEFGHIJKLMNOPQRSTUVW"
        );
        assert_eq!(data(&mut tx, (2 + 2 + 1 + 2) + (3 + 10 + 10 + 6)), "XYZABCDEFGHIJKLMNOPQRSTUVWXYZ");
        assert_eq!(tx.queued_bytes(), 0);
    }

    #[test]
    fn the_buffer_limit_drops() {
        let mut tx = UmTx::new(100);
        assert!(tx.push_sdu(sdu(1, 80)));
        assert!(!tx.push_sdu(sdu(2, 30)));
    }

    #[test]
    fn a_gap_waits_for_t_reordering() {
        let mut tx = UmTx::new(10_000);
        for id in 0..3 {
            tx.push_sdu(sdu(id, 40));
        }
        let pdus: Vec<Packet> = (0..3).map(|_| tx.tx_opportunity(42).unwrap()).collect();
        let mut rx = UmRx::new(Time::from_millis(100));
        assert_eq!(rx.receive(Time::ZERO, pdus[0].clone()).unwrap().len(), 1);
        // PDU 1 lost: PDU 2 waits.
        assert!(rx.receive(Time::from_millis(1), pdus[2].clone()).unwrap().is_empty());
        assert_eq!(rx.timeout(), Some(Time::from_millis(101)));
        let late = rx.on_timeout(Time::from_millis(101));
        assert_eq!(late.iter().map(Packet::to_bytes).collect::<Vec<_>>(), vec![sdu(2, 40).to_bytes()]);
        assert_eq!(rx.timeout(), None);
    }

    proptest! {
        /// Over a link that loses and reorders PDUs (each delayed by 0–2 opportunities), the
        /// SDUs delivered are whole, in order, never duplicated; with no loss, all of them.
        #[test]
        fn delivers_in_order_whole_sdus(
            sizes in proptest::collection::vec(1usize..1500, 1..40),
            opportunities in proptest::collection::vec(3usize..800, 1..200),
            fate in proptest::collection::vec(0u8..10, 200),
            lossy in any::<bool>(),
        ) {
            let mut tx = UmTx::new(1 << 20);
            for (k, &n) in sizes.iter().enumerate() {
                prop_assert!(tx.push_sdu(sdu(k as u64, n)));
            }
            let mut rx = UmRx::new(Time::from_millis(100));
            let mut in_flight: Vec<(usize, Packet)> = Vec::new();
            let mut got = Vec::new();
            let mut now = Time::ZERO;
            let mut k = 0;
            while k < 400 && (tx.queued_bytes() > 0 || !in_flight.is_empty()) {
                now += Time::from_millis(1);
                let bytes = opportunities[k % opportunities.len()];
                // 0: lost (about one PDU in ten on a lossy link), else delayed by 0–2.
                let f = if lossy { fate[k % fate.len()] } else { fate[k % fate.len()].max(1) };
                if let Some(pdu) = tx.tx_opportunity(bytes) {
                    if f != 0 {
                        in_flight.push((k + usize::from(f % 3), pdu));
                    }
                }
                let (due, later): (Vec<_>, Vec<_>) = in_flight.into_iter().partition(|(at, _)| *at <= k);
                in_flight = later;
                for (_, pdu) in due {
                    got.extend(rx.receive(now, pdu).unwrap());
                }
                k += 1;
            }
            got.extend(rx.on_timeout(now + Time::from_millis(200)));
            let expected: Vec<Vec<u8>> = sizes.iter().enumerate().map(|(k, &n)| sdu(k as u64, n).to_bytes()).collect();
            let mut next = 0;
            for g in &got {
                let bytes = g.to_bytes();
                let at = expected[next..].iter().position(|e| *e == bytes);
                prop_assert!(at.is_some(), "an SDU out of order, duplicated or corrupt");
                next += at.unwrap_or(0) + 1;
            }
            if !lossy && tx.queued_bytes() == 0 {
                prop_assert_eq!(got.len(), sizes.len());
            }
        }
    }
}
