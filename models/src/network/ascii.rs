//! ns-3 ASCII traces: one line per queue or device event,
//! `<event> <time in s> <trace path> <packet summary>`, in files named
//! `<prefix>-<node id>-<device id>.tr`.
//!
//! Events are `+` (enqueued), `-` (dequeued), `r` (received by the device), `d` (dropped). The
//! time is printed as C++ `ostream << double` prints seconds (six significant digits: `2`,
//! `2.00108`, `1e-06`), and the packet summary is ns-3's `Packet::Print` text: each header as
//! `ns3::Name (fields)`, then `Payload (size=N)`, then trailers, separated by spaces.
//! [`packet_summary`] dissects a packet's real bytes to produce it.

use super::headers::{
    ether_type, ip_protocol, ppp_protocol, ArpHeader, EthernetHeader, EthernetTrailer, Header,
    Icmpv4DestinationUnreachable, Icmpv4Echo, Icmpv4Header, Icmpv4TimeExceeded, Ipv4Header, LlcSnapHeader,
    PppHeader, TcpHeader, UdpHeader,
};
use super::packet::Packet;
use iodsim_core::text::ShortestDigits;
use iodsim_core::Time;
use std::fmt::{self, Write as _};

/// The kind of an ASCII trace line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AsciiEvent {
    /// `+`: a packet entered a device queue.
    Enqueue,
    /// `-`: a packet left a device queue for transmission.
    Dequeue,
    /// `r`: a device received a packet.
    Receive,
    /// `d`: a queue or device dropped a packet.
    Drop,
}

impl AsciiEvent {
    /// The line's first character.
    pub fn symbol(self) -> char {
        match self {
            AsciiEvent::Enqueue => '+',
            AsciiEvent::Dequeue => '-',
            AsciiEvent::Receive => 'r',
            AsciiEvent::Drop => 'd',
        }
    }
}

/// The ns-3 file name of a device's ASCII trace: `<prefix>-<node id>-<device id>.tr`.
pub fn ascii_file_name(prefix: &str, node: u32, device: u32) -> String {
    format!("{prefix}-{node}-{device}.tr")
}

/// One trace line (without the newline): `+ 2.00108 /NodeList/0/DeviceList/0/$ns3::CsmaNetDevice/TxQueue/Enqueue <summary>`.
pub fn ascii_trace_line(event: AsciiEvent, time: Time, context: &str, summary: &str) -> String {
    format!("{} {} {context} {summary}", event.symbol(), seconds_text(time))
}

/// Seconds as C++ prints a `double` by default (`%g`, six significant digits).
pub fn seconds_text(time: Time) -> String {
    let mut out = String::new();
    push_seconds_text(&mut out, time);
    out
}

/// [`seconds_text`] appended to `out` (the per-line form of the trace writers).
pub fn push_seconds_text(out: &mut String, time: Time) {
    match seconds_fast(time.as_nanos()) {
        Some((int, frac, width)) => {
            use std::fmt::Write as _;
            let _ = write!(out, "{int}");
            if width > 0 {
                let _ = write!(out, ".{frac:0width$}");
            }
        }
        None => push_g6(out, time.as_secs_f64()),
    }
}

/// `%g` of `ns` nanoseconds in seconds from the integer, for 10⁻⁴ s ≤ t < 10⁶ s (every trace
/// time in practice): rounded to six significant digits, trailing zeros dropped. `None` where
/// the float formatter must decide (a tie in the rounding, a carry into a seventh digit, or out
/// of range), so the text is always the one `format_g6` gives.
///
/// The result is the integer part, the fraction without its trailing zeros, and how many
/// digits that fraction prints with (0: none).
fn seconds_fast(ns: i64) -> Option<(i64, i64, usize)> {
    if !(100_000..1_000_000_000_000_000).contains(&ns) {
        return None;
    }
    // Decimal exponent of the value in seconds: ns has 10 + e digits.
    let digits = ns.ilog10() as i32 + 1;
    let e = digits - 10;
    let decimals = (5 - e) as u32;
    let unit = 10i64.pow(9 - decimals);
    let (q, r) = (ns / unit, ns % unit);
    if 2 * r == unit {
        return None;
    }
    let rounded = q + i64::from(2 * r > unit);
    // Six digits before rounding; a seventh is a carry (9.999995 s is "10").
    if rounded >= 1_000_000 {
        return None;
    }
    let scale = 10i64.pow(decimals);
    let (int, frac) = (rounded / scale, rounded % scale);
    if decimals == 0 || frac == 0 {
        return Some((int, 0, 0));
    }
    let (mut frac, mut width) = (frac, decimals as usize);
    while frac % 10 == 0 {
        frac /= 10;
        width -= 1;
    }
    Some((int, frac, width))
}

/// `%g` (C's and C++'s default stream format of a `double`: six significant digits, the style
/// chosen by the exponent, trailing zeros dropped). One exact formatting gives the digits of
/// both styles; whole numbers below 10⁶ print without any.
pub fn format_g6(v: f64) -> String {
    let mut out = String::with_capacity(16);
    push_g6(&mut out, v);
    out
}

/// [`format_g6`] appended to `out`, without allocating.
pub fn push_g6(out: &mut String, v: f64) {
    use std::fmt::Write as _;
    if !v.is_finite() {
        out.push_str(if v.is_nan() {
            "nan"
        } else if v > 0.0 {
            "inf"
        } else {
            "-inf"
        });
        return;
    }
    if v == 0.0 {
        out.push('0');
        return;
    }
    if v.fract() == 0.0 && v.abs() < 1e6 {
        let _ = write!(out, "{}", v as i64);
        return;
    }
    let (digits, exp) = six_digits(v.abs());
    if v < 0.0 {
        out.push('-');
    }
    // `int` then `.frac` without its trailing zeros (no point if nothing is left).
    let push_trimmed = |out: &mut String, int: &[u8], frac: &[u8]| {
        out.extend(int.iter().map(|&d| d as char));
        let frac = &frac[..frac.iter().rposition(|&d| d != b'0').map_or(0, |i| i + 1)];
        if !frac.is_empty() {
            out.push('.');
            out.extend(frac.iter().map(|&d| d as char));
        }
    };
    if !(-4..6).contains(&exp) {
        push_trimmed(out, &digits[..1], &digits[1..]);
        let _ = write!(out, "e{}{:02}", if exp < 0 { '-' } else { '+' }, exp.abs());
    } else if exp >= 0 {
        let split = exp as usize + 1;
        push_trimmed(out, &digits[..split], &digits[split..]);
    } else {
        // 0.000ddddd: at most three zeros after the point, then the six digits.
        let mut frac = [b'0'; 9];
        let zeros = (-exp - 1) as usize;
        frac[zeros..zeros + 6].copy_from_slice(&digits);
        push_trimmed(out, b"0", &frac[..zeros + 6]);
    }
}

/// The six significant digits of `v > 0` exactly rounded, and the decimal exponent of the
/// first. From the shortest round-trip digits when they decide it: a 6-digit rounding boundary
/// (7 digits ending in 5) strictly between `v` and its shortest representation would itself be
/// a shorter or closer representation, so rounding those digits rounds `v`, except when they
/// end exactly on the boundary; then (and for ties) from the exact expansion, `{:.5e}`.
fn six_digits(v: f64) -> ([u8; 6], i32) {
    let shortest = ShortestDigits::of(v).expect("positive and finite");
    let (n, mut exp) = (shortest.digits().len(), shortest.point - 1);
    let mut all = [b'0'; 17];
    all[..n].copy_from_slice(shortest.digits());
    let mut digits: [u8; 6] = all[..6].try_into().expect("six digits");
    let rest = &all[6..n.max(6)];
    let up = match rest.first() {
        None => false,
        Some(b'5') if rest[1..].iter().all(|&c| c == b'0') => return exact_six_digits(v),
        Some(&c) => c >= b'5',
    };
    if up {
        // One more at the sixth digit, carried; 9.99999|5… becomes 1.00000 one decade up.
        match digits.iter().rposition(|&d| d != b'9') {
            Some(i) => {
                digits[i] += 1;
                digits[i + 1..].fill(b'0');
            }
            None => {
                digits = *b"100000";
                exp += 1;
            }
        }
    }
    (digits, exp)
}

/// [`six_digits`] from the exact decimal expansion.
fn exact_six_digits(v: f64) -> ([u8; 6], i32) {
    let (all, _, exp) = scientific_digits(format_args!("{v:.5e}"));
    (all[..6].try_into().expect("six digits"), exp)
}

/// The mantissa digits (at most 17, zeros after the last), their count and the exponent of a
/// number formatted in Rust's `e` style (`d.ddde-x`).
fn scientific_digits(formatted: std::fmt::Arguments<'_>) -> ([u8; 17], usize, i32) {
    use std::fmt::Write as _;
    let mut text = StackText::<40>::default();
    let _ = text.write_fmt(formatted);
    let (mantissa, exp) = text.as_str().split_once('e').expect("scientific format has an exponent");
    let (mut digits, mut n) = ([b'0'; 17], 0);
    for c in mantissa.bytes().filter(u8::is_ascii_digit) {
        digits[n] = c;
        n += 1;
    }
    (digits, n, exp.parse().expect("integer exponent"))
}

/// A fixed-capacity text buffer for formatting short numbers without allocating.
struct StackText<const N: usize> {
    bytes: [u8; N],
    len: usize,
}

impl<const N: usize> StackText<N> {
    fn as_str(&self) -> &str {
        std::str::from_utf8(&self.bytes[..self.len]).expect("only str was written")
    }
}

impl<const N: usize> Default for StackText<N> {
    fn default() -> Self {
        StackText { bytes: [0; N], len: 0 }
    }
}

impl<const N: usize> std::fmt::Write for StackText<N> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.len + s.len();
        self.bytes.get_mut(self.len..end).ok_or(std::fmt::Error)?.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// What a packet starts with, for [`packet_summary`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FirstHeader {
    /// An Ethernet header; `trailer` when an [`EthernetTrailer`] ends the frame (ns-3 CSMA
    /// devices always add one).
    Ethernet {
        /// Whether the frame ends with a 4-byte FCS trailer.
        trailer: bool,
    },
    /// A PPP header (point-to-point devices).
    Ppp,
    /// An IPv4 header (IP-level traces).
    Ipv4,
    /// An LLC/SNAP header (the body of an 802.11 data frame).
    Llc,
}

/// The ns-3 `Packet::Print` text of a packet, obtained by dissecting its bytes. Bytes that are
/// not a known header are the `Payload`; a header that does not parse ends the dissection there.
pub fn packet_summary(first: FirstHeader, packet: &Packet) -> String {
    let mut out = String::new();
    packet_summary_into(&mut out, first, packet);
    out
}

/// [`packet_summary`] appended to `out`.
pub fn packet_summary_into(out: &mut String, first: FirstHeader, packet: &Packet) {
    let start = out.len();
    let mut p = packet.clone();
    let mut trailer = None;
    if let FirstHeader::Ethernet { trailer: true } = first {
        trailer = p.pop_trailer::<EthernetTrailer>().ok();
    }
    let _ = dissect(first, &mut p, out);
    if !p.is_empty() {
        let _ = write!(out, "Payload (size={}) ", p.len());
    }
    if let Some(t) = trailer {
        let _ = write!(out, "ns3::EthernetTrailer ({t}) ");
    }
    let end = start + out[start..].trim_end().len();
    out.truncate(end);
}

fn item<H: Header + fmt::Display>(p: &mut Packet, out: &mut String, name: &str) -> Option<H> {
    let h = p.pop_header::<H>().ok()?;
    let _ = write!(out, "{name} ({h}) ");
    Some(h)
}

fn dissect(first: FirstHeader, p: &mut Packet, out: &mut String) -> Option<()> {
    let next = match first {
        FirstHeader::Ethernet { .. } => {
            let eth: EthernetHeader = item(p, out, "ns3::EthernetHeader")?;
            if eth.is_length() {
                item::<LlcSnapHeader>(p, out, "ns3::LlcSnapHeader")?.ether_type
            } else {
                eth.length_type
            }
        }
        FirstHeader::Ppp => match item::<PppHeader>(p, out, "ns3::PppHeader")?.protocol {
            ppp_protocol::IPV4 => ether_type::IPV4,
            _ => return Some(()),
        },
        FirstHeader::Ipv4 => ether_type::IPV4,
        FirstHeader::Llc => item::<LlcSnapHeader>(p, out, "ns3::LlcSnapHeader")?.ether_type,
    };
    match next {
        ether_type::ARP => {
            item::<ArpHeader>(p, out, "ns3::ArpHeader")?;
        }
        ether_type::IPV4 => {
            let ip: Ipv4Header = item(p, out, "ns3::Ipv4Header")?;
            if ip.fragment_offset != 0 {
                return Some(());
            }
            match ip.protocol {
                ip_protocol::UDP => {
                    item::<UdpHeader>(p, out, "ns3::UdpHeader")?;
                }
                ip_protocol::TCP => {
                    item::<TcpHeader>(p, out, "ns3::TcpHeader")?;
                }
                ip_protocol::ICMP => {
                    let icmp: Icmpv4Header = item(p, out, "ns3::Icmpv4Header")?;
                    match icmp.icmp_type {
                        Icmpv4Header::ECHO | Icmpv4Header::ECHO_REPLY => {
                            item::<Icmpv4Echo>(p, out, "ns3::Icmpv4Echo")?;
                        }
                        Icmpv4Header::DEST_UNREACH => {
                            item::<Icmpv4DestinationUnreachable>(
                                p,
                                out,
                                "ns3::Icmpv4DestinationUnreachable",
                            )?;
                        }
                        Icmpv4Header::TIME_EXCEEDED => {
                            item::<Icmpv4TimeExceeded>(p, out, "ns3::Icmpv4TimeExceeded")?;
                        }
                        _ => {}
                    }
                }
                _ => {}
            }
        }
        _ => {}
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::address::{Ipv4Address, Mac48Address};
    use crate::network::packet::PacketUids;

    /// `%g` the slow, obvious way: the style from the e-format's exponent, then each style
    /// formatted on its own.
    fn g6_by_two_formats(v: f64) -> String {
        let sci = format!("{v:.5e}");
        let (mantissa, exp) = sci.split_once('e').unwrap();
        let exp: i32 = exp.parse().unwrap();
        let trim = |s: &str| {
            if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                s.to_string()
            }
        };
        if !(-4..6).contains(&exp) {
            format!("{}e{}{:02}", trim(mantissa), if exp < 0 { '-' } else { '+' }, exp.abs())
        } else {
            trim(&format!("{v:.*}", (5 - exp) as usize))
        }
    }

    #[test]
    fn six_digits_from_the_shortest_form_are_the_exactly_rounded_ones() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut values = vec![1.0000005, 9.9999995, 9.999995, 0.1234565, 123456.5, 999999.5, 1.5, 2.5e-300];
        for _ in 0..300_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            values.push(f64::from_bits(x >> 2));
            // Values with few digits: the tie cases.
            values.push((x % 100_000_000) as f64 / 10f64.powi((x >> 40) as i32 % 12));
        }
        for v in values.into_iter().filter(|v| v.is_finite() && *v > 0.0) {
            assert_eq!(six_digits(v), exact_six_digits(v), "{v:e}");
        }
    }

    #[test]
    fn one_format_gives_the_digits_of_both_g6_styles() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for i in 0..200_000 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            // Random bit patterns, and values of the sizes positions and powers have.
            let v = if i % 2 == 0 {
                f64::from_bits(x)
            } else {
                ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((i % 17) - 8)
            };
            if v.is_finite() && v != 0.0 {
                assert_eq!(format_g6(v), g6_by_two_formats(v), "{v:e}");
            }
        }
        for (v, s) in [
            (0.0, "0"),
            (12.345678, "12.3457"),
            (1000.0, "1000"),
            (1e6, "1e+06"),
            (0.0001, "0.0001"),
            (1.5e-5, "1.5e-05"),
            (-3.25, "-3.25"),
            (999999.7, "1e+06"),
            (60.0, "60"),
            (45.000001, "45"),
            (-0.5, "-0.5"),
            (123456.4, "123456"),
            (0.000123456789, "0.000123457"),
            (-2.5e-7, "-2.5e-07"),
            (1.0e100, "1e+100"),
            (99999.95, "99999.9"),
            (f64::NAN, "nan"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(format_g6(v), s, "{v}");
        }
    }

    #[test]
    fn the_integer_path_prints_what_the_float_path_prints() {
        let mut ns: i64 = 100_000;
        while ns < 1_000_000_000_000_000 {
            for k in [0, 1, 3, 499, 500, 501, 999, 4_999, 5_000, 5_001, 123_456, 999_999] {
                let t = ns + k * (ns / 1_000_000).max(1);
                if seconds_fast(t).is_some() {
                    assert_eq!(seconds_text(Time::from_nanos(t)), format_g6(t as f64 / 1e9), "{t} ns");
                }
            }
            ns = ns * 7 / 3;
        }
        assert_eq!(seconds_fast(1_000_000_000), Some((1, 0, 0)));
        assert_eq!(seconds_fast(1_003_190_000), Some((1, 319, 5)));
        assert_eq!(seconds_fast(120_954_000), Some((0, 120954, 6)));
    }

    #[test]
    fn seconds_print_like_cpp_ostream() {
        let cases = [
            (0, "0"),
            (2_000_000_000, "2"),
            (2_001_080_000, "2.00108"),
            (2_003_686_400, "2.00369"),
            (1_000, "1e-06"),
            (15_017_600_000, "15.0176"),
            (123_456_789_000_000, "123457"),
            (1_234_567_000_000_000, "1.23457e+06"),
            (100_000, "0.0001"),
            (10_000, "1e-05"),
            (9_999_999_999, "10"),
        ];
        for (ns, text) in cases {
            assert_eq!(seconds_text(Time::from_nanos(ns)), text, "{ns} ns");
        }
    }

    #[test]
    fn lines_match_the_ns3_tutorial_output() {
        let mut uids = PacketUids::default();
        let (src, dst) = (Ipv4Address::new(10, 1, 1, 1), Ipv4Address::new(10, 1, 1, 2));
        let mut p = Packet::zeros(&mut uids, 1024);
        p.push_header(&UdpHeader::new(49153, 9, 1024));
        p.push_header(&Ipv4Header::new(src, dst, 17, 1032));
        p.push_header(&PppHeader { protocol: ppp_protocol::IPV4 });
        let line = ascii_trace_line(
            AsciiEvent::Enqueue,
            Time::from_secs(2),
            "/NodeList/0/DeviceList/0/$ns3::PointToPointNetDevice/TxQueue/Enqueue",
            &packet_summary(FirstHeader::Ppp, &p),
        );
        assert_eq!(
            line,
            "+ 2 /NodeList/0/DeviceList/0/$ns3::PointToPointNetDevice/TxQueue/Enqueue ns3::PppHeader \
             (Point-to-Point Protocol: IP (0x0021)) ns3::Ipv4Header (tos 0x0 DSCP Default ECN Not-ECT ttl 64 \
             id 0 protocol 17 offset (bytes) 0 flags [none] length: 1052 10.1.1.1 > 10.1.1.2) \
             ns3::UdpHeader (length: 1032 49153 > 9) Payload (size=1024)"
        );
        assert_eq!(ascii_file_name("myfirst", 0, 1), "myfirst-0-1.tr");

        // An ARP request padded to the Ethernet minimum, as ns-3's CSMA device sends it.
        let mut arp = Packet::zeros(&mut uids, 18);
        arp.push_header(&ArpHeader::request(Mac48Address::from_u64(1), src, dst));
        arp.push_header(&EthernetHeader::new(
            Mac48Address::from_u64(1),
            Mac48Address::BROADCAST,
            ether_type::ARP,
        ));
        arp.push_trailer(&EthernetTrailer::default());
        assert_eq!(
            packet_summary(FirstHeader::Ethernet { trailer: true }, &arp),
            "ns3::EthernetHeader ( length/type=0x806, source=00:00:00:00:00:01, destination=ff:ff:ff:ff:ff:ff) \
             ns3::ArpHeader (request source mac: 00-06-00:00:00:00:00:01 source ipv4: 10.1.1.1 dest ipv4: 10.1.1.2) \
             Payload (size=18) ns3::EthernetTrailer (fcs=0)"
        );
        assert_eq!(
            ascii_trace_line(AsciiEvent::Drop, Time::from_nanos(2_003_686_400), "/x", "y"),
            "d 2.00369 /x y"
        );
    }
}
