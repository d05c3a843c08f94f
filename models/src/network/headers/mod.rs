//! Protocol headers with real wire formats: Ethernet II (and 802.3 LLC/SNAP), PPP, ARP, IPv4,
//! ICMPv4, UDP, TCP and GTP-U.
//!
//! Every header implements [`Header`]: it serialises into exactly `serialized_size()` bytes and
//! parses from the front of a byte slice, returning how many bytes it used. Parsing never panics:
//! short or malformed input gives a [`HeaderError`] naming the header, the field and the value.
//! `Display` prints the ns-3 `Print` text used in ASCII traces.
//!
//! Checksums: IPv4 computes its header checksum when serialised and records on parsing whether
//! it was right ([`Ipv4Header::checksum_ok`]). UDP, TCP and ICMP checksums cover a payload, so
//! they are computed over a [`Packet`](super::Packet) with
//! [`UdpHeader::compute_checksum`] and friends, virtual zero payloads included, without
//! materialising them ([`InternetChecksum`]).

mod arp;
mod ethernet;
mod gtpu;
mod icmpv4;
mod ipv4;
mod ppp;
mod tcp;
mod udp;

pub use arp::{ArpHeader, ArpOp};
pub use ethernet::{ether_type, EthernetHeader, EthernetTrailer, LlcSnapHeader};
pub use gtpu::{GtpuHeader, GTPU_PORT};
pub use icmpv4::{Icmpv4DestinationUnreachable, Icmpv4Echo, Icmpv4Header, Icmpv4TimeExceeded};
pub use ipv4::{ip_protocol, Ipv4Header};
pub use ppp::{ppp_protocol, PppHeader};
pub use tcp::{tcp_flags, TcpHeader, TcpOption, TcpOptionsFull};
pub use udp::UdpHeader;

use super::address::Ipv4Address;
use std::fmt;

/// A protocol header: a fixed or self-describing number of bytes at the front of a packet.
pub trait Header: Sized {
    /// Bytes [`serialize`](Header::serialize) writes.
    fn serialized_size(&self) -> usize;
    /// Writes the header into `buf`, which is exactly `serialized_size()` bytes long.
    fn serialize(&self, buf: &mut [u8]);
    /// Parses a header from the front of `buf` (which may hold more bytes after it) and returns it
    /// with the number of bytes it took. The result must depend only on the header's own bytes
    /// (a packet parses in place from a shorter prefix when it can), and bytes that are too few
    /// or malformed give an error, never a panic.
    fn deserialize(buf: &[u8]) -> Result<(Self, usize), HeaderError>;
}

/// A protocol trailer: bytes at the end of a packet (the Ethernet FCS).
pub trait Trailer: Sized {
    /// Bytes [`serialize`](Trailer::serialize) writes.
    fn serialized_size(&self) -> usize;
    /// Writes the trailer into `buf`, exactly `serialized_size()` bytes long.
    fn serialize(&self, buf: &mut [u8]);
    /// Parses a trailer from the *end* of `buf` and returns it with the number of bytes it took.
    fn deserialize(buf: &[u8]) -> Result<(Self, usize), HeaderError>;
}

/// Why bytes do not parse as a header.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum HeaderError {
    /// Fewer bytes than the header needs.
    Truncated {
        /// The header type, e.g. `"Ipv4Header"`.
        header: &'static str,
        /// Bytes needed.
        needed: usize,
        /// Bytes available.
        available: usize,
    },
    /// A field with a value the format does not allow (or that this model does not support).
    Invalid {
        /// The header type.
        header: &'static str,
        /// The field, e.g. `"version"`.
        field: &'static str,
        /// The value found.
        value: u64,
        /// What the field must be.
        reason: &'static str,
    },
}

impl HeaderError {
    pub(crate) fn need(header: &'static str, needed: usize, buf: &[u8]) -> Result<(), HeaderError> {
        if buf.len() < needed {
            Err(HeaderError::Truncated { header, needed, available: buf.len() })
        } else {
            Ok(())
        }
    }
    pub(crate) fn invalid(
        header: &'static str,
        field: &'static str,
        value: u64,
        reason: &'static str,
    ) -> HeaderError {
        HeaderError::Invalid { header, field, value, reason }
    }
}

impl fmt::Display for HeaderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HeaderError::Truncated { header, needed, available } => {
                write!(f, "{header}: truncated: needs {needed} bytes, {available} available")
            }
            HeaderError::Invalid { header, field, value, reason } => {
                write!(f, "{header}: {field} = {value}: {reason}")
            }
        }
    }
}

impl std::error::Error for HeaderError {}

/// The Internet checksum (RFC 1071) accumulated over a byte stream that may contain runs of
/// virtual zeros: a zero run adds nothing but shifts the byte parity of what follows.
#[derive(Clone, Copy, Debug, Default)]
pub struct InternetChecksum {
    sum: u64,
    odd: bool,
}

impl InternetChecksum {
    /// An empty sum.
    pub fn new() -> InternetChecksum {
        InternetChecksum::default()
    }
    /// The sum started with the IPv4 pseudo-header (RFC 768, RFC 9293 §3.1) for a transport
    /// segment of `length` bytes (header and payload).
    pub fn ipv4_pseudo_header(
        src: Ipv4Address,
        dst: Ipv4Address,
        protocol: u8,
        length: u16,
    ) -> InternetChecksum {
        let mut c = InternetChecksum::new();
        c.add_bytes(&src.octets());
        c.add_bytes(&dst.octets());
        c.add_bytes(&[0, protocol]);
        c.add_bytes(&length.to_be_bytes());
        c
    }
    /// Adds bytes that follow what was added so far.
    pub fn add_bytes(&mut self, mut b: &[u8]) {
        if self.odd {
            if let Some((first, rest)) = b.split_first() {
                self.sum += u64::from(*first);
                self.odd = false;
                b = rest;
            }
        }
        let mut pairs = b.chunks_exact(2);
        for p in &mut pairs {
            self.sum += u64::from(u16::from_be_bytes([p[0], p[1]]));
        }
        if let [last] = pairs.remainder() {
            self.sum += u64::from(*last) << 8;
            self.odd = true;
        }
    }
    /// Adds `n` zero bytes without materialising them.
    pub fn add_zeros(&mut self, n: usize) {
        if n % 2 == 1 {
            self.odd = !self.odd;
        }
    }
    /// The one's-complement checksum of everything added (the value to write in the field).
    pub fn finish(&self) -> u16 {
        let mut s = self.sum;
        while s >> 16 != 0 {
            s = (s & 0xffff) + (s >> 16);
        }
        !(s as u16)
    }
}

/// The IEEE 802.3 CRC-32 (the Ethernet FCS), fed incrementally.
#[derive(Clone, Debug, Default)]
pub struct Crc32(crc32fast::Hasher);

impl Crc32 {
    /// Adds bytes.
    pub fn add_bytes(&mut self, b: &[u8]) {
        self.0.update(b);
    }
    /// Adds `n` zero bytes.
    pub fn add_zeros(&mut self, mut n: usize) {
        const Z: [u8; 256] = [0; 256];
        while n > 0 {
            let k = n.min(Z.len());
            self.0.update(&Z[..k]);
            n -= k;
        }
    }
    /// The CRC value.
    pub fn finish(&self) -> u32 {
        self.0.clone().finalize()
    }
}

pub(crate) fn be16(b: &[u8], at: usize) -> u16 {
    u16::from_be_bytes([b[at], b[at + 1]])
}
pub(crate) fn be32(b: &[u8], at: usize) -> u32 {
    u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

#[cfg(test)]
pub(crate) mod testing {
    use super::*;
    use proptest::prelude::*;

    /// Serialises, checks the size, parses back and compares.
    pub fn round_trip<H: Header + PartialEq + fmt::Debug>(h: &H) -> Result<(), TestCaseError> {
        let mut buf = vec![0u8; h.serialized_size()];
        h.serialize(&mut buf);
        buf.extend_from_slice(&[0xaa; 7]); // trailing bytes must be left alone
        let (back, n) = H::deserialize(&buf).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(n, h.serialized_size());
        prop_assert_eq!(&back, h);
        Ok(())
    }

    /// Random bytes either parse (and then re-serialise to a valid header) or give an error.
    pub fn never_panics<H: Header>(bytes: &[u8]) {
        if let Ok((h, n)) = H::deserialize(bytes) {
            assert!(n <= bytes.len());
            let mut buf = vec![0u8; h.serialized_size()];
            h.serialize(&mut buf);
        }
    }

    #[test]
    fn checksum_matches_rfc1071_example_and_handles_odd_zero_runs() {
        // RFC 1071 §3 example: 00 01 f2 03 f4 f5 f6 f7 sums to 0xddf2.
        let mut c = InternetChecksum::new();
        c.add_bytes(&[0x00, 0x01, 0xf2, 0x03, 0xf4, 0xf5, 0xf6, 0xf7]);
        assert_eq!(c.finish(), !0xddf2);
        // Zero runs of odd length shift the parity of what follows.
        for split in 0..9 {
            let data = [1u8, 2, 3, 0, 0, 0, 7, 8, 9];
            let mut flat = InternetChecksum::new();
            flat.add_bytes(&data);
            let mut parts = InternetChecksum::new();
            parts.add_bytes(&data[..3.min(split)]);
            parts.add_bytes(&data[3.min(split)..3]);
            parts.add_zeros(3);
            parts.add_bytes(&data[6..]);
            assert_eq!(parts.finish(), flat.finish());
        }
        let mut crc = Crc32::default();
        crc.add_bytes(b"123456789");
        assert_eq!(crc.finish(), 0xcbf4_3926);
    }
}
