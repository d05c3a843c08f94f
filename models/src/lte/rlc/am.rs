//! RLC acknowledged mode (3GPP TS 36.322 §5.1.3, §5.2, §5.3; ns-3 `LteRlcAm`), as a protocol
//! machine without a simulator: one entity both sends (data PDUs, retransmissions) and
//! receives (data PDUs, and the peer's status PDUs), with its three timers as deadlines the
//! owner polls ([`RlcAm::deadline`]) and reports ([`RlcAm::expire`]).
//!
//! - Sending: AMD PDUs as in UM (10-bit sequence numbers, framing info, length indicators,
//!   segmentation and concatenation) within a 512-number window from VT(A); each is kept until
//!   a status PDU acknowledges it, retransmitted whole when NACKed (at most `max_retx` times,
//!   then dropped, ns-3's 5) and before any new data; polling per §5.2.2 (ns-3's `pollPDU` 1,
//!   `pollByte` 50, so every PDU polls) with t-PollRetransmit (20 ms).
//! - Receiving: the window from VR(R); SDUs reassembled and delivered in order as VR(R)
//!   advances; t-Reordering (10 ms) sets VR(MS) past a gap; a poll, or t-Reordering, triggers
//!   a status PDU (ACK_SN = VR(MS), a NACK per missing number below it) sent first at the next
//!   opportunity unless t-StatusProhibit (10 ms) runs.
//!
//! As in ns-3, a retransmission is not re-segmented: it waits for an opportunity that holds it.
//!
//! ```
//! use iodsim_core::Time;
//! use iodsim_models::lte::rlc::am::{AmSettings, RlcAm};
//! use iodsim_models::network::Packet;
//!
//! let (mut a, mut b) = (RlcAm::new(AmSettings::default()), RlcAm::new(AmSettings::default()));
//! a.push_sdu(Packet::from_vec(1, vec![9; 500]));
//! let lost = a.tx_opportunity(Time::ZERO, 600).unwrap();
//! drop(lost);
//! // The poll timer expires: the PDU goes again and arrives; the receiver's status acks it.
//! let t = a.deadline().unwrap();
//! a.expire(t);
//! let again = a.tx_opportunity(t, 600).unwrap();
//! assert_eq!(b.receive(t, again).unwrap().len(), 1);
//! let status = b.tx_opportunity(t, 100).unwrap();
//! a.receive(t, status).unwrap();
//! assert_eq!(a.buffer_status().total(), 0);
//! ```

use super::um::{
    lengths_size, read_bits, read_lengths, write_lengths, Reassembly, SduQueue, SN_MODULUS, WINDOW,
};
use super::BufferStatus;
use crate::network::headers::{Header, HeaderError};
use crate::network::Packet;
use iodsim_core::Time;
use std::collections::BTreeMap;

/// The AMD PDU header (TS 36.322 §6.2.1.4), not a segment (RF = 0).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AmdHeader {
    /// Polling bit: the sender asks for a status report.
    pub poll: bool,
    /// Framing info: the first byte is not the first of an SDU.
    pub starts_inside: bool,
    /// Framing info: the last byte is not the last of an SDU.
    pub ends_inside: bool,
    /// Sequence number.
    pub sn: u16,
    /// The length of every data field but the last.
    pub lengths: Vec<u16>,
}

impl Header for AmdHeader {
    fn serialized_size(&self) -> usize {
        2 + lengths_size(self.lengths.len())
    }

    fn serialize(&self, buf: &mut [u8]) {
        let fi = (u8::from(self.starts_inside) << 1) | u8::from(self.ends_inside);
        let e = u8::from(!self.lengths.is_empty());
        buf[0] = 0x80 | (u8::from(self.poll) << 5) | (fi << 3) | (e << 2) | ((self.sn >> 8) as u8 & 0x3);
        buf[1] = self.sn as u8;
        write_lengths(&mut buf[2..], &self.lengths);
    }

    fn deserialize(buf: &[u8]) -> Result<(AmdHeader, usize), HeaderError> {
        if buf.len() < 2 {
            return Err(HeaderError::Truncated { header: "AmdHeader", needed: 2, available: buf.len() });
        }
        if buf[0] & 0x80 == 0 || buf[0] & 0x40 != 0 {
            let reason = "1 (data) with RF 0 (segments are not built)";
            return Err(HeaderError::Invalid {
                header: "AmdHeader",
                field: "D/C, RF",
                value: u64::from(buf[0] >> 6),
                reason,
            });
        }
        let fi = buf[0] >> 3 & 0x3;
        let sn = (u16::from(buf[0] & 0x3) << 8) | u16::from(buf[1]);
        let lengths = if buf[0] & 0x4 != 0 { read_lengths(&buf[2..], "AmdHeader")? } else { Vec::new() };
        let h = AmdHeader {
            poll: buf[0] & 0x20 != 0,
            starts_inside: fi & 2 != 0,
            ends_inside: fi & 1 != 0,
            sn,
            lengths,
        };
        let size = h.serialized_size();
        Ok((h, size))
    }
}

/// The STATUS PDU (TS 36.322 §6.2.1.6), without segment offsets.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StatusPdu {
    /// The next sequence number not reported on: everything below it but the NACKs arrived.
    pub ack_sn: u16,
    /// Missing sequence numbers.
    pub nacks: Vec<u16>,
}

impl Header for StatusPdu {
    fn serialized_size(&self) -> usize {
        (15 + 12 * self.nacks.len()).div_ceil(8)
    }

    fn serialize(&self, buf: &mut [u8]) {
        buf.iter_mut().for_each(|b| *b = 0);
        let mut at = 0;
        let mut put = |v: u16, n: usize| {
            for i in (0..n).rev() {
                if v >> i & 1 == 1 {
                    buf[at / 8] |= 0x80 >> (at % 8);
                }
                at += 1;
            }
        };
        put(0, 4); // D/C 0 (control), CPT 000 (status)
        put(self.ack_sn, 10);
        put(u16::from(!self.nacks.is_empty()), 1);
        for (k, &n) in self.nacks.iter().enumerate() {
            put(n, 10);
            put(u16::from(k + 1 < self.nacks.len()), 1);
            put(0, 1); // E2: no segment offsets
        }
    }

    fn deserialize(buf: &[u8]) -> Result<(StatusPdu, usize), HeaderError> {
        let truncated = |needed| HeaderError::Truncated { header: "StatusPdu", needed, available: buf.len() };
        if buf.len() < 2 {
            return Err(truncated(2));
        }
        if buf[0] & 0xf0 != 0 {
            let reason = "0 (control) with CPT 000 (status)";
            return Err(HeaderError::Invalid {
                header: "StatusPdu",
                field: "D/C, CPT",
                value: u64::from(buf[0] >> 4),
                reason,
            });
        }
        let ack_sn = read_bits(buf, 4, 10);
        let mut more = read_bits(buf, 14, 1) == 1;
        let mut at = 15;
        let mut nacks = Vec::new();
        while more {
            if buf.len() * 8 < at + 12 {
                return Err(truncated((at + 12).div_ceil(8)));
            }
            nacks.push(read_bits(buf, at, 10));
            more = read_bits(buf, at + 10, 1) == 1;
            if read_bits(buf, at + 11, 1) == 1 {
                let reason = "0 (segment offsets are not built)";
                return Err(HeaderError::Invalid { header: "StatusPdu", field: "E2", value: 1, reason });
            }
            at += 12;
        }
        let s = StatusPdu { ack_sn, nacks };
        let size = s.serialized_size();
        Ok((s, size))
    }
}

/// The entity's settings (ns-3's attributes and constants).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AmSettings {
    /// Largest transmit buffer (`MaxTxBufferSize`, 10 kB).
    pub max_tx_buffer: usize,
    /// t-PollRetransmit (`PollRetransmitTimer`, 20 ms).
    pub poll_retransmit: Time,
    /// t-Reordering (`ReorderingTimer`, 10 ms).
    pub reordering: Time,
    /// t-StatusProhibit (`StatusProhibitTimer`, 10 ms).
    pub status_prohibit: Time,
    /// maxRetxThreshold (ns-3: 5).
    pub max_retx: u8,
    /// pollPDU (ns-3: 1).
    pub poll_pdu: u32,
    /// pollByte (ns-3: 50).
    pub poll_byte: u32,
    /// Send a retransmission even when the opportunity is smaller
    /// (`TxOpportunityForRetxAlwaysBigEnough`, false).
    pub retx_always_fits: bool,
}

impl Default for AmSettings {
    fn default() -> Self {
        AmSettings {
            max_tx_buffer: 10 * 1024,
            poll_retransmit: Time::from_millis(20),
            reordering: Time::from_millis(10),
            status_prohibit: Time::from_millis(10),
            max_retx: 5,
            poll_pdu: 1,
            poll_byte: 50,
            retx_always_fits: false,
        }
    }
}

/// A sent PDU waiting for its acknowledgement.
#[derive(Clone, Debug)]
struct Sent {
    header: AmdHeader,
    data: Packet,
    retx_count: u8,
    queued_for_retx: bool,
}

impl Sent {
    fn size(&self) -> usize {
        self.header.serialized_size() + self.data.len()
    }
}

/// An acknowledged-mode entity.
#[derive(Clone, Debug)]
pub struct RlcAm {
    s: AmSettings,
    queue: SduQueue,
    /// VT(A): the oldest sequence number not acknowledged.
    vt_a: u16,
    /// VT(S): the next new sequence number.
    vt_s: u16,
    sent: BTreeMap<u16, Sent>,
    pdu_without_poll: u32,
    byte_without_poll: u32,
    poll_sn: u16,
    force_poll: bool,
    t_poll: Option<Time>,
    /// VR(R): the oldest sequence number not received.
    vr_r: u16,
    /// VR(H): one past the highest received.
    vr_h: u16,
    /// VR(MS): the status report's ACK_SN.
    vr_ms: u16,
    /// VR(X): the number after the one that started t-Reordering.
    vr_x: u16,
    rx: BTreeMap<u16, (AmdHeader, Packet)>,
    t_reordering: Option<Time>,
    status_triggered: bool,
    /// A poll waiting for VR(MS) to pass it.
    poll_pending: Option<u16>,
    t_prohibit: Option<Time>,
    reassembly: Reassembly,
    discarded: u32,
}

impl RlcAm {
    /// A fresh entity.
    pub fn new(s: AmSettings) -> RlcAm {
        RlcAm {
            s,
            queue: SduQueue::new(s.max_tx_buffer),
            vt_a: 0,
            vt_s: 0,
            sent: BTreeMap::new(),
            pdu_without_poll: 0,
            byte_without_poll: 0,
            poll_sn: 0,
            force_poll: false,
            t_poll: None,
            vr_r: 0,
            vr_h: 0,
            vr_ms: 0,
            vr_x: 0,
            rx: BTreeMap::new(),
            t_reordering: None,
            status_triggered: false,
            poll_pending: None,
            t_prohibit: None,
            reassembly: Reassembly::default(),
            discarded: 0,
        }
    }

    fn tx_off(&self, sn: u16) -> u16 {
        (sn + SN_MODULUS - self.vt_a) % SN_MODULUS
    }

    fn rx_off(&self, sn: u16) -> u16 {
        (sn + SN_MODULUS - self.vr_r) % SN_MODULUS
    }

    /// PDUs dropped after `max_retx` retransmissions (ns-3 would tell the RRC).
    pub fn discarded(&self) -> u32 {
        self.discarded
    }

    /// Queues an SDU; false (dropped) when the buffer would exceed its size.
    pub fn push_sdu(&mut self, sdu: Packet) -> bool {
        self.queue.push(sdu)
    }

    /// New data, retransmissions and a status report waiting (the buffer status).
    pub fn buffer_status(&self) -> BufferStatus {
        let retx = self.sent.values().filter(|p| p.queued_for_retx).map(|p| p.size() as u32).sum();
        let status = if self.status_triggered { self.status().serialized_size() as u32 } else { 0 };
        BufferStatus { tx_queue: self.queue.queued_bytes(), retx_queue: retx, status_pdu: status }
    }

    /// The next deadline of the three timers.
    pub fn deadline(&self) -> Option<Time> {
        let prohibit = self.t_prohibit.filter(|_| self.status_triggered);
        [self.t_poll, self.t_reordering, prohibit].into_iter().flatten().min()
    }

    fn status(&self) -> StatusPdu {
        let mut nacks = Vec::new();
        let mut sn = self.vr_r;
        while sn != self.vr_ms {
            if !self.rx.contains_key(&sn) {
                nacks.push(sn);
            }
            sn = (sn + 1) % SN_MODULUS;
        }
        StatusPdu { ack_sn: self.vr_ms, nacks }
    }

    /// The PDU for an opportunity of `bytes`: a status report first (unless prohibited), then
    /// the oldest retransmission (if it fits; nothing else is sent while one waits), then new
    /// data within the window.
    pub fn tx_opportunity(&mut self, now: Time, bytes: usize) -> Option<Packet> {
        if self.status_triggered && self.t_prohibit.is_none_or(|t| t <= now) {
            let mut status = self.status();
            // What does not fit is left for the next report: ACK_SN stops at the first NACK
            // left out.
            while status.serialized_size() > bytes && !status.nacks.is_empty() {
                status.ack_sn = status.nacks.pop().unwrap_or(status.ack_sn);
            }
            if status.serialized_size() <= bytes {
                self.status_triggered = false;
                self.t_prohibit = Some(now + self.s.status_prohibit);
                return Some(Packet::from_vec(0, to_bytes(&status)));
            }
        }
        let oldest_retx = self
            .sent
            .keys()
            .copied()
            .filter(|sn| self.sent[sn].queued_for_retx)
            .min_by_key(|&sn| self.tx_off(sn));
        if let Some(sn) = oldest_retx {
            let fits = self.sent[&sn].size() <= bytes || self.s.retx_always_fits;
            if !fits {
                return None;
            }
            let p = self.sent.get_mut(&sn)?;
            p.queued_for_retx = false;
            let data_len = p.data.len();
            let poll = self.poll_decision(now, data_len, true);
            let p = self.sent.get_mut(&sn)?;
            p.header.poll = poll;
            let mut pdu = p.data.clone();
            pdu.push_header(&p.header);
            return Some(pdu);
        }
        if self.tx_off(self.vt_s) >= WINDOW {
            return None; // the window is full
        }
        // ns-3 keeps 4 bytes for the header (an AMD PDU segment's size) though a PDU's fixed
        // header takes 2: the same PDUs as ns-3's for the same opportunities.
        let f = self.queue.take(bytes.checked_sub(4)?)?;
        let sn = self.vt_s;
        self.vt_s = (sn + 1) % SN_MODULUS;
        let header = AmdHeader {
            poll: false,
            starts_inside: f.starts_inside,
            ends_inside: f.ends_inside,
            sn,
            lengths: f.lengths,
        };
        self.sent.insert(sn, Sent { header, data: f.data, retx_count: 0, queued_for_retx: false });
        let poll = self.poll_decision(now, self.sent[&sn].data.len(), false);
        let p = self.sent.get_mut(&sn)?;
        p.header.poll = poll;
        let mut pdu = p.data.clone();
        pdu.push_header(&p.header);
        Some(pdu)
    }

    /// §5.2.2.1: whether the PDU being sent polls (and the poll bookkeeping when it does).
    fn poll_decision(&mut self, now: Time, data_len: usize, retransmission: bool) -> bool {
        if !retransmission {
            self.pdu_without_poll += 1;
            self.byte_without_poll += data_len as u32;
        }
        let retx_waiting = self.sent.values().any(|p| p.queued_for_retx);
        let last = self.queue.is_empty() && !retx_waiting;
        let stalled = self.tx_off(self.vt_s) >= WINDOW;
        let poll = self.pdu_without_poll >= self.s.poll_pdu
            || self.byte_without_poll >= self.s.poll_byte
            || last
            || stalled
            || self.force_poll;
        if poll {
            self.pdu_without_poll = 0;
            self.byte_without_poll = 0;
            self.force_poll = false;
            self.poll_sn = (self.vt_s + SN_MODULUS - 1) % SN_MODULUS;
            self.t_poll = Some(now + self.s.poll_retransmit);
        }
        poll
    }

    /// A PDU from the peer: data (the SDUs it completes, in order) or a status report.
    pub fn receive(&mut self, now: Time, mut pdu: Packet) -> Result<Vec<Packet>, HeaderError> {
        let first = pdu.fragment(0, 1).to_bytes();
        if first.first().is_some_and(|b| b & 0x80 == 0) {
            let status: StatusPdu = pdu.pop_header()?;
            self.on_status(status);
            return Ok(Vec::new());
        }
        let header: AmdHeader = pdu.pop_header()?;
        let x = header.sn;
        let poll = header.poll;
        let mut out = Vec::new();
        let inside = self.rx_off(x) < WINDOW;
        if inside && !self.rx.contains_key(&x) {
            self.rx.insert(x, (header, pdu));
            if self.rx_off(x) >= self.rx_off(self.vr_h) {
                self.vr_h = (x + 1) % SN_MODULUS;
            }
            if x == self.vr_ms {
                self.vr_ms = self.first_missing((x + 1) % SN_MODULUS);
            }
            if x == self.vr_r {
                self.vr_r = self.first_missing((x + 1) % SN_MODULUS);
                self.deliver_in_order(&mut out);
            }
            self.update_reordering(now);
        }
        // §5.2.3: a poll triggers a report once x < VR(MS) or x >= VR(MR) (modulo VR(R)).
        let due = |e: &RlcAm, sn: u16| e.rx_off(sn) < e.rx_off(e.vr_ms) || e.rx_off(sn) >= WINDOW;
        if poll {
            if !inside || due(self, x) {
                self.status_triggered = true;
            } else {
                self.poll_pending = Some(x);
            }
        }
        if self.poll_pending.is_some_and(|p| due(self, p)) {
            self.poll_pending = None;
            self.status_triggered = true;
        }
        Ok(out)
    }

    /// The first sequence number from `sn` on not received (stopping at VR(H)).
    fn first_missing(&self, mut sn: u16) -> u16 {
        while self.rx.contains_key(&sn) && self.rx_off(sn) < self.rx_off(self.vr_h) {
            sn = (sn + 1) % SN_MODULUS;
        }
        sn
    }

    /// Reassembles every stored PDU below VR(R), in order.
    fn deliver_in_order(&mut self, out: &mut Vec<Packet>) {
        let below: Vec<u16> = {
            let mut v: Vec<u16> = self.rx.keys().copied().filter(|&sn| self.rx_off(sn) >= WINDOW).collect();
            // Below VR(R) the offsets wrap: order by distance back from VR(R).
            v.sort_by_key(|&sn| std::cmp::Reverse((self.vr_r + SN_MODULUS - sn) % SN_MODULUS));
            v
        };
        for sn in below {
            if let Some((h, data)) = self.rx.remove(&sn) {
                self.reassembly.push(sn, h.starts_inside, h.ends_inside, &h.lengths, &data, out);
            }
        }
    }

    fn update_reordering(&mut self, now: Time) {
        if self.t_reordering.is_some() {
            let done = self.vr_x == self.vr_r;
            let outside = self.rx_off(self.vr_x) >= WINDOW && self.vr_x != (self.vr_r + WINDOW) % SN_MODULUS;
            if done || outside {
                self.t_reordering = None;
            }
        }
        if self.t_reordering.is_none() && self.rx_off(self.vr_h) > 0 {
            self.t_reordering = Some(now + self.s.reordering);
            self.vr_x = self.vr_h;
        }
    }

    /// §5.2.1: a status report acknowledges everything below ACK_SN but its NACKs, which are
    /// queued for retransmission (or dropped past `max_retx`).
    fn on_status(&mut self, s: StatusPdu) {
        let ack_off = self.tx_off(s.ack_sn);
        if ack_off > self.tx_off(self.vt_s) {
            return; // not for anything sent
        }
        let nacked = |sn: u16| s.nacks.contains(&sn);
        let acked: Vec<u16> =
            self.sent.keys().copied().filter(|&sn| self.tx_off(sn) < ack_off && !nacked(sn)).collect();
        // §5.2.2.2: a report on POLL_SN, positive or negative, answers the poll.
        if self.tx_off(self.poll_sn) < ack_off && self.sent.contains_key(&self.poll_sn) {
            self.t_poll = None;
        }
        for sn in acked {
            self.sent.remove(&sn);
        }
        for &n in &s.nacks {
            if self.tx_off(n) >= ack_off {
                continue;
            }
            if let Some(p) = self.sent.get_mut(&n) {
                if !p.queued_for_retx {
                    p.retx_count += 1;
                    p.queued_for_retx = true;
                }
                if p.retx_count > self.s.max_retx {
                    self.sent.remove(&n);
                    self.discarded += 1;
                }
            }
        }
        self.advance_vt_a();
    }

    fn advance_vt_a(&mut self) {
        let mut sn = self.vt_a;
        while sn != self.vt_s && !self.sent.contains_key(&sn) {
            sn = (sn + 1) % SN_MODULUS;
        }
        self.vt_a = sn;
    }

    /// The timers due at `now` (SDUs are delivered only as data arrives: none here).
    pub fn expire(&mut self, now: Time) {
        if self.t_poll.is_some_and(|t| t <= now) {
            // §5.2.2.3: retransmit the last PDU sent (or any unacknowledged) with a poll.
            self.t_poll = None;
            let retx_waiting = self.sent.values().any(|p| p.queued_for_retx);
            let stalled = self.tx_off(self.vt_s) >= WINDOW;
            if (self.queue.is_empty() && !retx_waiting) || stalled {
                let last = (self.vt_s + SN_MODULUS - 1) % SN_MODULUS;
                let pick = if self.sent.contains_key(&last) {
                    Some(last)
                } else {
                    self.sent.keys().copied().min_by_key(|&sn| self.tx_off(sn))
                };
                if let Some(p) = pick.and_then(|sn| self.sent.get_mut(&sn)) {
                    if !p.queued_for_retx {
                        p.retx_count += 1;
                        p.queued_for_retx = true;
                    }
                }
            }
            self.force_poll = true;
        }
        if self.t_reordering.is_some_and(|t| t <= now) {
            self.t_reordering = None;
            self.vr_ms = self.first_missing(self.vr_x);
            self.status_triggered = true;
            if self.rx_off(self.vr_h) > self.rx_off(self.vr_ms) {
                self.t_reordering = Some(now + self.s.reordering);
                self.vr_x = self.vr_h;
            }
        }
        if self.t_prohibit.is_some_and(|t| t <= now) {
            self.t_prohibit = None;
        }
    }
}

fn to_bytes<H: Header>(h: &H) -> Vec<u8> {
    let mut buf = vec![0; h.serialized_size()];
    h.serialize(&mut buf);
    buf
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn sdu(id: u64, len: usize) -> Packet {
        Packet::from_vec(id, (0..len).map(|i| (id as usize * 17 + i) as u8).collect())
    }

    #[test]
    fn headers_round_trip() {
        let h = AmdHeader {
            poll: true,
            starts_inside: false,
            ends_inside: true,
            sn: 1000,
            lengths: vec![3, 900],
        };
        let bytes = to_bytes(&h);
        assert_eq!(bytes[0] >> 7, 1, "D/C: data");
        assert_eq!(AmdHeader::deserialize(&bytes).unwrap(), (h.clone(), h.serialized_size()));
        for nacks in [vec![], vec![7], vec![1, 2, 1023]] {
            let s = StatusPdu { ack_sn: 513, nacks };
            let bytes = to_bytes(&s);
            assert_eq!(bytes[0] >> 4, 0, "D/C control, CPT status");
            assert_eq!(StatusPdu::deserialize(&bytes).unwrap(), (s.clone(), s.serialized_size()));
        }
    }

    #[test]
    fn a_nacked_pdu_is_retransmitted_before_new_data() {
        let (mut a, mut b) = (RlcAm::new(AmSettings::default()), RlcAm::new(AmSettings::default()));
        for k in 0..3 {
            a.push_sdu(sdu(k, 100));
        }
        // 100 bytes of data a PDU: ns-3 keeps 4 bytes of each opportunity for the header.
        let p0 = a.tx_opportunity(Time::ZERO, 104).unwrap();
        let _lost = a.tx_opportunity(Time::ZERO, 104).unwrap();
        let p2 = a.tx_opportunity(Time::ZERO, 104).unwrap();
        let mut got = b.receive(Time::ZERO, p0).unwrap();
        got.extend(b.receive(Time::ZERO, p2).unwrap());
        assert_eq!(got.len(), 1, "SDU 2 waits for SDU 1");
        // SN 1 is reported missing once t-Reordering gives up waiting for it.
        let t = b.deadline().expect("t-Reordering runs");
        assert_eq!(t, Time::from_millis(10));
        b.expire(t);
        let status = b.tx_opportunity(t, 10).unwrap();
        assert_eq!(status.to_bytes(), to_bytes(&StatusPdu { ack_sn: 3, nacks: vec![1] }));
        a.receive(t, status).unwrap();
        assert_eq!(a.buffer_status().retx_queue, 102);
        a.push_sdu(sdu(3, 100));
        let again = a.tx_opportunity(t, 500).unwrap();
        let got: Vec<Vec<u8>> = b.receive(t, again).unwrap().iter().map(Packet::to_bytes).collect();
        assert_eq!(got, vec![sdu(1, 100).to_bytes(), sdu(2, 100).to_bytes()]);
    }

    /// ns-3.37's `lte-rlc-am-transmitter` suite: the data of each PDU (header off) for the
    /// suite's SDUs and opportunities.
    #[test]
    fn ns3_transmitter_suite() {
        let text = |t: &str| Packet::from_vec(0, t.as_bytes().to_vec());
        let data = |am: &mut RlcAm, bytes: usize| {
            let mut pdu = am.tx_opportunity(Time::ZERO, bytes).expect("a PDU");
            pdu.pop_header::<AmdHeader>().unwrap();
            String::from_utf8(pdu.to_bytes()).unwrap()
        };
        let fresh = || RlcAm::new(AmSettings::default());
        let abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZ";
        let mut am = fresh();
        am.push_sdu(text(abc));
        assert_eq!(data(&mut am, 30), abc);
        let mut am = fresh();
        am.push_sdu(text("ABCDEFGHIJKLMNOPQRSTUVWXYZZ"));
        for (bytes, want) in [(12, "ABCDEFGH"), (12, "IJKLMNOP"), (12, "QRSTUVWX"), (7, "YZZ")] {
            assert_eq!(data(&mut am, bytes), want);
        }
        let mut am = fresh();
        for t in ["ABCDEFGH", "IJKLMNOPQR", "STUVWXYZ"] {
            am.push_sdu(text(t));
        }
        assert_eq!(data(&mut am, 33), abc);
        let mut am = fresh();
        for t in ["ABCDEFGHIJ", "KLMNOPQRS", "TUVWXYZ"] {
            am.push_sdu(text(t));
        }
        assert_eq!(data(&mut am, (4 + 2) + (10 + 6)), "ABCDEFGHIJKLMNOP");
        for t in ["ABCDEFGH", "IJKLMNOPQRST", "UVWXYZ"] {
            am.push_sdu(text(t));
        }
        assert_eq!(data(&mut am, 4 + 3), "QRS");
        for t in ["ABCDEFGH", "IJKLMNOPQRST", "UVWXYZ", "ABCDEFGHIJ", "KLMNOPQRST", "UVWXYZ"] {
            am.push_sdu(text(t));
        }
        assert_eq!(data(&mut am, 4 + 7), "TUVWXYZ");
        assert_eq!(data(&mut am, (4 + 2) + (8 + 2)), "ABCDEFGHIJ");
        for t in ["ABCDEFGHIJ", "KLMNOPQRSTU", "VWXYZ"] {
            am.push_sdu(text(t));
        }
        assert_eq!(data(&mut am, 4 + 3), "KLM");
        assert_eq!(data(&mut am, 4 + 3), "NOP");
        assert_eq!(data(&mut am, 4 + 4), "QRST");
        assert_eq!(
            data(&mut am, (4 + 2 + 1 + 2 + 1 + 2 + 1) + (6 + 8 + 12 + 6 + 10 + 10 + 3)),
            "UVWXYZABCDEFGHIJKLMNOPQRSTUVWXYZABCDEFGHIJKLMNOPQRSTUVW"
        );
        assert_eq!(data(&mut am, (4 + 2 + 1 + 2) + (3 + 10 + 10 + 7)), "XYZABCDEFGHIJKLMNOPQRSTUVWXYZ");
    }

    proptest! {
        /// Over links that lose up to 30 % of PDUs both ways (data and status) and delay them
        /// by 0–3 opportunities, everything arrives, once, in order, whole.
        #[test]
        fn delivers_everything_in_order_over_lossy_links(
            sizes in proptest::collection::vec(1usize..1200, 1..30),
            opportunities in proptest::collection::vec(20usize..700, 1..50),
            seed in any::<u64>(),
            loss_in_ten in 0u64..4,
        ) {
            // Each PDU's fate (lost, or delayed by 0–3 opportunities) from a xorshift stream, so
            // that shrinking keeps the loss rate.
            let mut state = seed | 1;
            let mut draw = move || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                state
            };
            let settings = AmSettings { max_retx: 255, max_tx_buffer: 1 << 20, ..AmSettings::default() };
            let (mut a, mut b) = (RlcAm::new(settings), RlcAm::new(settings));
            for (k, &n) in sizes.iter().enumerate() {
                prop_assert!(a.push_sdu(sdu(k as u64, n)));
            }
            let mut to_b: Vec<(usize, Packet)> = Vec::new();
            let mut to_a: Vec<(usize, Packet)> = Vec::new();
            let mut got = Vec::new();
            let mut k = 0;
            while k < 5000 && got.len() < sizes.len() {
                let now = Time::from_millis(k as i64);
                for e in [&mut a, &mut b] {
                    if e.deadline().is_some_and(|t| t <= now) {
                        e.expire(now);
                    }
                }
                if let Some(p) = a.tx_opportunity(now, opportunities[k % opportunities.len()]) {
                    let f = draw();
                    if f % 10 >= loss_in_ten {
                        to_b.push((k + (f >> 8) as usize % 4, p));
                    }
                }
                if let Some(p) = b.tx_opportunity(now, 40) {
                    let f = draw();
                    if f % 10 >= loss_in_ten {
                        to_a.push((k + (f >> 8) as usize % 4, p));
                    }
                }
                let (due, later): (Vec<_>, Vec<_>) = to_b.into_iter().partition(|(at, _)| *at <= k);
                to_b = later;
                for (_, p) in due {
                    got.extend(b.receive(now, p).unwrap());
                }
                let (due, later): (Vec<_>, Vec<_>) = to_a.into_iter().partition(|(at, _)| *at <= k);
                to_a = later;
                for (_, p) in due {
                    prop_assert!(a.receive(now, p).unwrap().is_empty());
                }
                k += 1;
            }
            let expected: Vec<Vec<u8>> = sizes.iter().enumerate().map(|(k, &n)| sdu(k as u64, n).to_bytes()).collect();
            let got: Vec<Vec<u8>> = got.iter().map(Packet::to_bytes).collect();
            let first_wrong = got.iter().zip(&expected).position(|(g, e)| g != e);
            prop_assert!(first_wrong.is_none(), "SDU {:?} wrong", first_wrong);
            prop_assert_eq!(got.len(), expected.len(), "SDUs delivered after {} steps", k);
            prop_assert_eq!(a.discarded(), 0);
        }
    }
}
