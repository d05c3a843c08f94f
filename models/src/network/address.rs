//! Link and network addresses: MAC-48, IPv4 addresses and masks, socket addresses (ns-3
//! `Mac48Address`, `Ipv4Address`, `Ipv4Mask`, `InetSocketAddress`), with their string forms and
//! attribute kinds.
//!
//! Every type prints in the ns-3 form and parses it back (`Display` / `FromStr` round trip).
//! Parse errors are typed ([`AddressError`]) and quote the input and say which part is wrong.

use iodsim_core::attribute::{AttrType, AttrValue, CustomKind, CustomValue, SetCtx};
use iodsim_core::{impl_custom_value, Simulation};
use serde_json::Value as Json;
use std::fmt;
use std::str::FromStr;

/// What was wrong with an address string.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum AddressErrorKind {
    /// Not the expected number of parts (`"1.2.3"`, `"00:01:02"`).
    PartCount {
        /// How many parts the form has.
        expected: usize,
        /// How many were found.
        found: usize,
    },
    /// A part is empty (`"1..2.3"`).
    EmptyPart {
        /// Index of the part, from 0.
        index: usize,
    },
    /// A part is not a number of the right base (`"1.2.x.4"`, `"0g:..."`).
    NotANumber {
        /// Index of the part, from 0.
        index: usize,
    },
    /// A part has leading zeros (`"01.2.3.4"`): ambiguous (octal in some C parsers).
    LeadingZero {
        /// Index of the part, from 0.
        index: usize,
    },
    /// A part is above its maximum (`"300.1.2.3"`).
    OutOfRange {
        /// Index of the part, from 0.
        index: usize,
        /// The value found.
        value: u64,
        /// The largest value allowed.
        max: u64,
    },
    /// A mask whose one bits are not contiguous from the top (`"255.0.255.0"`).
    NonContiguousMask,
    /// A prefix length above 32 (`"/33"`).
    PrefixTooLong {
        /// The length given.
        length: u64,
    },
    /// A socket address without the `:port` part.
    MissingPort,
    /// A port above 65535 (`"1.2.3.4:70000"`).
    PortOutOfRange {
        /// The value given.
        value: u64,
    },
    /// A port that is not a decimal number.
    BadPort,
}

/// An address string that does not parse: the input, the form expected, and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AddressError {
    /// Which form was expected: `"IPv4 address"`, `"IPv4 mask"`, `"MAC-48 address"`, ...
    pub what: &'static str,
    /// The input as given.
    pub input: String,
    /// What is wrong.
    pub kind: AddressErrorKind,
}

impl AddressError {
    fn new(what: &'static str, input: &str, kind: AddressErrorKind) -> AddressError {
        AddressError { what, input: input.to_owned(), kind }
    }
}

impl fmt::Display for AddressError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use AddressErrorKind::*;
        write!(f, "invalid {} {:?}: ", self.what, self.input)?;
        match &self.kind {
            PartCount { expected, found } => write!(f, "expected {expected} parts, found {found}"),
            EmptyPart { index } => write!(f, "part {} is empty", index + 1),
            NotANumber { index } => write!(f, "part {} is not a number", index + 1),
            LeadingZero { index } => write!(f, "part {} has a leading zero", index + 1),
            OutOfRange { index, value, max } => {
                write!(f, "part {} ({value}) is above {max}", index + 1)
            }
            NonContiguousMask => f.write_str("the one bits of a mask must be contiguous from the left"),
            PrefixTooLong { length } => write!(f, "prefix length {length} is above 32"),
            MissingPort => f.write_str("expected \"address:port\""),
            PortOutOfRange { value } => write!(f, "port {value} is above 65535"),
            BadPort => f.write_str("the port is not a decimal number"),
        }
    }
}

impl std::error::Error for AddressError {}

// ---- MAC-48 -------------------------------------------------------------------------------

/// A 48-bit IEEE MAC address (ns-3 `Mac48Address`), printed `00:00:00:00:00:01`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Mac48Address(pub [u8; 6]);

/// The per-simulation MAC address allocator (ns-3 `Mac48Address::Allocate`): the n-th call gives
/// the address whose 48 bits are n, starting at 1 (`00:00:00:00:00:01`).
#[derive(Debug, Default)]
pub struct Mac48Allocator {
    last: u64,
}

impl Mac48Allocator {
    /// The next address.
    pub fn allocate(&mut self) -> Mac48Address {
        self.last = (self.last + 1) & 0xffff_ffff_ffff;
        Mac48Address::from_u64(self.last)
    }
}

impl Mac48Address {
    /// `ff:ff:ff:ff:ff:ff`.
    pub const BROADCAST: Mac48Address = Mac48Address([0xff; 6]);

    /// The next address of `sim`'s allocator ([`Mac48Allocator`], a simulation extension).
    pub fn allocate(sim: &mut Simulation) -> Mac48Address {
        sim.extension_mut::<Mac48Allocator>().allocate()
    }
    /// The address whose 48 low bits are those of `v` (big-endian).
    pub fn from_u64(v: u64) -> Mac48Address {
        let b = v.to_be_bytes();
        Mac48Address([b[2], b[3], b[4], b[5], b[6], b[7]])
    }
    /// The 48 bits as a number.
    pub fn to_u64(self) -> u64 {
        self.0.iter().fold(0, |acc, b| acc << 8 | u64::from(*b))
    }
    /// The six bytes.
    pub fn octets(self) -> [u8; 6] {
        self.0
    }
    /// Whether this is `ff:ff:ff:ff:ff:ff`.
    pub fn is_broadcast(self) -> bool {
        self == Mac48Address::BROADCAST
    }
    /// Whether the group (multicast) bit is set; broadcast is a group address.
    pub fn is_group(self) -> bool {
        self.0[0] & 0x01 != 0
    }
    /// The Ethernet multicast address of an IPv4 multicast group (RFC 1112: `01:00:5e` and the
    /// low 23 bits of the group).
    pub fn ipv4_multicast(group: Ipv4Address) -> Mac48Address {
        let b = group.octets();
        Mac48Address([0x01, 0x00, 0x5e, b[1] & 0x7f, b[2], b[3]])
    }
}

impl fmt::Display for Mac48Address {
    /// `aa:bb:cc:dd:ee:ff` (built by hand: traces print millions of addresses).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const HEX: &[u8; 16] = b"0123456789abcdef";
        let mut out = [b':'; 17];
        for (i, b) in self.0.iter().enumerate() {
            out[3 * i] = HEX[usize::from(b >> 4)];
            out[3 * i + 1] = HEX[usize::from(b & 0x0f)];
        }
        f.write_str(std::str::from_utf8(&out).expect("ASCII"))
    }
}

impl FromStr for Mac48Address {
    type Err = AddressError;
    /// Six two-digit hexadecimal parts separated by `:` (either case).
    fn from_str(s: &str) -> Result<Mac48Address, AddressError> {
        const WHAT: &str = "MAC-48 address";
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() != 6 {
            return Err(AddressError::new(
                WHAT,
                s,
                AddressErrorKind::PartCount { expected: 6, found: parts.len() },
            ));
        }
        let mut out = [0u8; 6];
        for (index, p) in parts.iter().enumerate() {
            if p.is_empty() {
                return Err(AddressError::new(WHAT, s, AddressErrorKind::EmptyPart { index }));
            }
            if p.len() > 2 || !p.bytes().all(|c| c.is_ascii_hexdigit()) {
                return Err(AddressError::new(WHAT, s, AddressErrorKind::NotANumber { index }));
            }
            out[index] = u8::from_str_radix(p, 16).expect("checked hex digits");
        }
        Ok(Mac48Address(out))
    }
}

// ---- IPv4 -----------------------------------------------------------------------------------

/// An IPv4 address (ns-3 `Ipv4Address`), printed in dotted-decimal form.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Ipv4Address(pub u32);

impl Ipv4Address {
    /// `0.0.0.0` (ns-3 `GetAny`, `GetZero`).
    pub const ANY: Ipv4Address = Ipv4Address(0);
    /// `255.255.255.255`.
    pub const BROADCAST: Ipv4Address = Ipv4Address(u32::MAX);
    /// `127.0.0.1`.
    pub const LOOPBACK: Ipv4Address = Ipv4Address(0x7f00_0001);

    /// From four octets, first is most significant.
    pub const fn new(a: u8, b: u8, c: u8, d: u8) -> Ipv4Address {
        Ipv4Address(u32::from_be_bytes([a, b, c, d]))
    }
    /// The four octets in network order.
    pub fn octets(self) -> [u8; 4] {
        self.0.to_be_bytes()
    }
    /// From four bytes in network order.
    pub fn from_octets(b: [u8; 4]) -> Ipv4Address {
        Ipv4Address(u32::from_be_bytes(b))
    }
    /// The network part: `self & mask` (ns-3 `CombineMask`).
    pub fn subnet(self, mask: Ipv4Mask) -> Ipv4Address {
        Ipv4Address(self.0 & mask.0)
    }
    /// The directed broadcast address of `self`'s subnet: host bits all one
    /// (ns-3 `GetSubnetDirectedBroadcast`).
    pub fn subnet_broadcast(self, mask: Ipv4Mask) -> Ipv4Address {
        Ipv4Address(self.0 | !mask.0)
    }
    /// Whether the host bits are all one under `mask` (never for a /32 mask, as in ns-3).
    pub fn is_subnet_broadcast(self, mask: Ipv4Mask) -> bool {
        mask != Ipv4Mask::ONES && self.0 | mask.0 == u32::MAX
    }
    /// `255.255.255.255`.
    pub fn is_broadcast(self) -> bool {
        self == Ipv4Address::BROADCAST
    }
    /// `0.0.0.0`.
    pub fn is_any(self) -> bool {
        self == Ipv4Address::ANY
    }
    /// In `224.0.0.0/4`.
    pub fn is_multicast(self) -> bool {
        self.0 >> 28 == 0xe
    }
    /// In `224.0.0.0/24` (link-local multicast).
    pub fn is_local_multicast(self) -> bool {
        self.0 >> 8 == 0x00e0_0000
    }
    /// In `127.0.0.0/8`.
    pub fn is_loopback(self) -> bool {
        self.0 >> 24 == 127
    }
}

impl From<[u8; 4]> for Ipv4Address {
    fn from(b: [u8; 4]) -> Ipv4Address {
        Ipv4Address::from_octets(b)
    }
}

impl fmt::Display for Ipv4Address {
    /// Dotted decimal (built by hand: traces and reports print millions of addresses); padding
    /// and alignment requests are honoured.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut out = [0u8; 15];
        let mut n = 0;
        for (i, part) in self.octets().into_iter().enumerate() {
            if i > 0 {
                out[n] = b'.';
                n += 1;
            }
            if part >= 100 {
                out[n] = b'0' + part / 100;
                n += 1;
            }
            if part >= 10 {
                out[n] = b'0' + part / 10 % 10;
                n += 1;
            }
            out[n] = b'0' + part % 10;
            n += 1;
        }
        f.pad(std::str::from_utf8(&out[..n]).expect("ASCII"))
    }
}

/// Parses `a.b.c.d` with decimal parts `0..=255`, no leading zeros, no sign, no spaces.
fn parse_dotted(s: &str, what: &'static str) -> Result<u32, AddressError> {
    let parts: Vec<&str> = s.split('.').collect();
    if parts.len() != 4 {
        return Err(AddressError::new(
            what,
            s,
            AddressErrorKind::PartCount { expected: 4, found: parts.len() },
        ));
    }
    let mut v = 0u32;
    for (index, p) in parts.iter().enumerate() {
        if p.is_empty() {
            return Err(AddressError::new(what, s, AddressErrorKind::EmptyPart { index }));
        }
        if !p.bytes().all(|c| c.is_ascii_digit()) {
            return Err(AddressError::new(what, s, AddressErrorKind::NotANumber { index }));
        }
        if p.len() > 1 && p.starts_with('0') {
            return Err(AddressError::new(what, s, AddressErrorKind::LeadingZero { index }));
        }
        let n: u64 = p.parse().unwrap_or(u64::MAX);
        if n > 255 {
            return Err(AddressError::new(
                what,
                s,
                AddressErrorKind::OutOfRange { index, value: n, max: 255 },
            ));
        }
        v = v << 8 | n as u32;
    }
    Ok(v)
}

impl FromStr for Ipv4Address {
    type Err = AddressError;
    fn from_str(s: &str) -> Result<Ipv4Address, AddressError> {
        parse_dotted(s, "IPv4 address").map(Ipv4Address)
    }
}

/// An IPv4 network mask (ns-3 `Ipv4Mask`): contiguous one bits from the left. Parsed from a
/// prefix (`"/8"`) or the dotted form (`"255.0.0.0"`); printed dotted, as ns-3 prints it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Ipv4Mask(u32);

impl Default for Ipv4Mask {
    /// `/0`, like ns-3's default mask value.
    fn default() -> Ipv4Mask {
        Ipv4Mask(0)
    }
}

impl Ipv4Mask {
    /// `/32`.
    pub const ONES: Ipv4Mask = Ipv4Mask(u32::MAX);
    /// `/0`.
    pub const ZERO: Ipv4Mask = Ipv4Mask(0);

    /// The mask with `len` leading one bits; `None` above 32.
    pub fn from_prefix(len: u8) -> Option<Ipv4Mask> {
        match len {
            0 => Some(Ipv4Mask(0)),
            1..=32 => Some(Ipv4Mask(u32::MAX << (32 - u32::from(len)))),
            _ => None,
        }
    }
    /// The mask with the given bits; `None` when they are not contiguous from the left.
    pub fn from_bits(bits: u32) -> Option<Ipv4Mask> {
        (bits.leading_ones() + bits.trailing_zeros() == 32 || bits == 0).then_some(Ipv4Mask(bits))
    }
    /// The mask bits.
    pub fn bits(self) -> u32 {
        self.0
    }
    /// Number of leading one bits (ns-3 `GetPrefixLength`).
    pub fn prefix_len(self) -> u8 {
        self.0.leading_ones() as u8
    }
    /// Whether `a` and `b` are in the same subnet under this mask (ns-3 `IsMatch`).
    pub fn is_match(self, a: Ipv4Address, b: Ipv4Address) -> bool {
        a.0 & self.0 == b.0 & self.0
    }
}

impl fmt::Display for Ipv4Mask {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Ipv4Address(self.0).fmt(f)
    }
}

impl FromStr for Ipv4Mask {
    type Err = AddressError;
    /// `"/n"` with `n` in `0..=32`, or the dotted form with contiguous one bits.
    fn from_str(s: &str) -> Result<Ipv4Mask, AddressError> {
        const WHAT: &str = "IPv4 mask";
        if let Some(prefix) = s.strip_prefix('/') {
            if prefix.is_empty() || !prefix.bytes().all(|c| c.is_ascii_digit()) || prefix.len() > 9 {
                return Err(AddressError::new(WHAT, s, AddressErrorKind::NotANumber { index: 0 }));
            }
            let n: u64 = prefix.parse().expect("checked digits");
            return u8::try_from(n)
                .ok()
                .and_then(Ipv4Mask::from_prefix)
                .ok_or_else(|| AddressError::new(WHAT, s, AddressErrorKind::PrefixTooLong { length: n }));
        }
        let bits = parse_dotted(s, WHAT)?;
        Ipv4Mask::from_bits(bits)
            .ok_or_else(|| AddressError::new(WHAT, s, AddressErrorKind::NonContiguousMask))
    }
}

/// An IPv4 address and a port (ns-3 `InetSocketAddress`), printed `200.0.0.1:1337`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct InetSocketAddress {
    /// The address.
    pub ip: Ipv4Address,
    /// The port.
    pub port: u16,
}

impl InetSocketAddress {
    /// `ip:port`.
    pub fn new(ip: Ipv4Address, port: u16) -> InetSocketAddress {
        InetSocketAddress { ip, port }
    }

    /// Reads the JSON forms: `["200.0.0.1", 1337]` or `"200.0.0.1:1337"`.
    pub fn from_json(v: &Json) -> Result<InetSocketAddress, String> {
        match v {
            Json::String(s) => s.parse().map_err(|e: AddressError| e.to_string()),
            Json::Array(a) if a.len() == 2 => {
                let ip = match &a[0] {
                    Json::String(s) => s.parse::<Ipv4Address>().map_err(|e| e.to_string())?,
                    other => return Err(format!("the address must be a string, got {other}")),
                };
                let port = match &a[1] {
                    Json::Number(n) => match n.as_u64() {
                        Some(p) if p <= 65535 => p as u16,
                        Some(p) => return Err(format!("port {p} is above 65535")),
                        None => return Err(format!("the port must be an integer in 0..=65535, got {n}")),
                    },
                    Json::String(s) => parse_port(s, s).map_err(|e| e.to_string())?,
                    other => return Err(format!("the port must be a number, got {other}")),
                };
                Ok(InetSocketAddress { ip, port })
            }
            other => Err(format!("expected [\"a.b.c.d\", port] or \"a.b.c.d:port\", got {other}")),
        }
    }
}

fn parse_port(p: &str, input: &str) -> Result<u16, AddressError> {
    const WHAT: &str = "socket address";
    if p.is_empty() || !p.bytes().all(|c| c.is_ascii_digit()) {
        return Err(AddressError::new(WHAT, input, AddressErrorKind::BadPort));
    }
    let v: u64 = p.parse().unwrap_or(u64::MAX);
    u16::try_from(v)
        .map_err(|_| AddressError::new(WHAT, input, AddressErrorKind::PortOutOfRange { value: v }))
}

impl fmt::Display for InetSocketAddress {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.ip, self.port)
    }
}

impl FromStr for InetSocketAddress {
    type Err = AddressError;
    /// `a.b.c.d:port`.
    fn from_str(s: &str) -> Result<InetSocketAddress, AddressError> {
        let Some((ip, port)) = s.rsplit_once(':') else {
            return Err(AddressError::new("socket address", s, AddressErrorKind::MissingPort));
        };
        let ip: Ipv4Address = ip.parse()?;
        Ok(InetSocketAddress { ip, port: parse_port(port, s)? })
    }
}

// ---- attribute kinds ---------------------------------------------------------------------------

impl_custom_value!(Mac48Address);
impl_custom_value!(Ipv4Address);
impl_custom_value!(Ipv4Mask);
impl_custom_value!(InetSocketAddress);

/// The attribute kind of one address type: `AttrKind::Custom(&IPV4_ADDRESS)` and so on. The string
/// form is the type's `Display` form; JSON takes that string (and the `[ip, port]` pair for
/// socket addresses).
pub struct AddressKind<T> {
    name: &'static str,
    expected: &'static str,
    from_json: fn(&Json) -> Result<T, String>,
}

impl<T> fmt::Debug for AddressKind<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name)
    }
}

fn json_string<T: FromStr<Err = AddressError>>(v: &Json) -> Result<T, String> {
    match v {
        Json::String(s) => s.parse().map_err(|e: AddressError| e.to_string()),
        other => Err(format!("expected a string, got {other}")),
    }
}

/// Kind of `ns3::Ipv4Address` attributes (`RemoteAddress = "200.0.0.1"`).
pub static IPV4_ADDRESS: AddressKind<Ipv4Address> = AddressKind {
    name: "Ipv4Address",
    expected: "an IPv4 address such as \"200.0.0.1\"",
    from_json: json_string::<Ipv4Address>,
};
/// Kind of `ns3::Ipv4Mask` attributes (`"/8"` or `"255.0.0.0"`).
pub static IPV4_MASK: AddressKind<Ipv4Mask> = AddressKind {
    name: "Ipv4Mask",
    expected: "an IPv4 mask such as \"255.0.0.0\" or \"/8\"",
    from_json: json_string::<Ipv4Mask>,
};
/// Kind of `ns3::Mac48Address` attributes.
pub static MAC48_ADDRESS: AddressKind<Mac48Address> = AddressKind {
    name: "Mac48Address",
    expected: "a MAC-48 address such as \"00:00:00:00:00:01\"",
    from_json: json_string::<Mac48Address>,
};
/// Kind of socket-address attributes (`["200.0.0.1", 1337]` or `"200.0.0.1:1337"`).
pub static INET_SOCKET_ADDRESS: AddressKind<InetSocketAddress> = AddressKind {
    name: "InetSocketAddress",
    expected: "a socket address [\"a.b.c.d\", port] or \"a.b.c.d:port\" with port in 0..=65535",
    from_json: InetSocketAddress::from_json,
};

impl<T> CustomKind for AddressKind<T>
where
    T: FromStr<Err = AddressError> + CustomValue + Clone + Send + Sync + 'static,
{
    fn name(&self) -> &'static str {
        self.name
    }
    fn expected(&self) -> String {
        self.expected.into()
    }
    fn parse_str(&self, s: &str) -> Result<Box<dyn CustomValue>, String> {
        s.parse::<T>().map(|v| Box::new(v) as Box<dyn CustomValue>).map_err(|e| e.to_string())
    }
    fn from_json(&self, v: &Json) -> Result<Box<dyn CustomValue>, String> {
        (self.from_json)(v).map(|v| Box::new(v) as Box<dyn CustomValue>)
    }
    fn accepts(&self, v: &dyn CustomValue) -> bool {
        v.downcast_ref::<T>().is_some()
    }
}

macro_rules! address_attr_type {
    ($($t:ty),*) => {$(
        impl AttrType for $t {
            fn to_value(&self) -> AttrValue {
                AttrValue::Custom(Box::new(*self))
            }
            fn from_value(v: AttrValue, _: &mut SetCtx<'_>) -> Option<Self> {
                match v {
                    AttrValue::Custom(c) => c.downcast_ref::<$t>().copied(),
                    _ => None,
                }
            }
        }
    )*};
}
address_attr_type!(Mac48Address, Ipv4Address, Ipv4Mask, InetSocketAddress);

#[cfg(test)]
mod tests {
    use super::*;
    use iodsim_core::attribute::AttrKind;
    use iodsim_core::{register_type, Object, ObjectType, TypeBuilder};
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn addresses_print_as_the_formatter_would(v in any::<u32>(), m in any::<[u8; 6]>()) {
            let [a, b, c, d] = v.to_be_bytes();
            prop_assert_eq!(Ipv4Address(v).to_string(), format!("{a}.{b}.{c}.{d}"));
            let expected = format!("{:02x}:{:02x}:{:02x}:{:02x}:{:02x}:{:02x}", m[0], m[1], m[2], m[3], m[4], m[5]);
            prop_assert_eq!(Mac48Address(m).to_string(), expected);
            prop_assert_eq!(format!("{:<16}|", Ipv4Address(v)), format!("{:<16}|", format!("{a}.{b}.{c}.{d}")));
        }
    }

    #[test]
    fn mac_allocation_is_per_simulation() {
        let mut a = Simulation::new();
        let mut b = Simulation::new();
        assert_eq!(Mac48Address::allocate(&mut a).to_string(), "00:00:00:00:00:01");
        assert_eq!(Mac48Address::allocate(&mut a).to_string(), "00:00:00:00:00:02");
        assert_eq!(Mac48Address::allocate(&mut b).to_string(), "00:00:00:00:00:01");
        let mut alloc = Mac48Allocator::default();
        for _ in 0..255 {
            alloc.allocate();
        }
        assert_eq!(alloc.allocate().to_string(), "00:00:00:00:01:00");
    }

    #[test]
    fn parse_errors_say_what_is_wrong() {
        let cases: [(&str, Box<dyn Fn(&str) -> String>, &str); 12] = [
            (
                "300.1.2.3",
                Box::new(|s| s.parse::<Ipv4Address>().unwrap_err().to_string()),
                "part 1 (300) is above 255",
            ),
            (
                "1.2.3",
                Box::new(|s| s.parse::<Ipv4Address>().unwrap_err().to_string()),
                "expected 4 parts, found 3",
            ),
            ("1..2.3", Box::new(|s| s.parse::<Ipv4Address>().unwrap_err().to_string()), "part 2 is empty"),
            (
                "1.2.x.4",
                Box::new(|s| s.parse::<Ipv4Address>().unwrap_err().to_string()),
                "part 3 is not a number",
            ),
            ("01.2.3.4", Box::new(|s| s.parse::<Ipv4Address>().unwrap_err().to_string()), "leading zero"),
            ("255.0.255.0", Box::new(|s| s.parse::<Ipv4Mask>().unwrap_err().to_string()), "contiguous"),
            (
                "/33",
                Box::new(|s| s.parse::<Ipv4Mask>().unwrap_err().to_string()),
                "prefix length 33 is above 32",
            ),
            (
                "1.2.3.4:70000",
                Box::new(|s| s.parse::<InetSocketAddress>().unwrap_err().to_string()),
                "port 70000 is above 65535",
            ),
            (
                "1.2.3.4",
                Box::new(|s| s.parse::<InetSocketAddress>().unwrap_err().to_string()),
                "address:port",
            ),
            (
                "1.2.3.4:x",
                Box::new(|s| s.parse::<InetSocketAddress>().unwrap_err().to_string()),
                "not a decimal",
            ),
            (
                "00:01:02",
                Box::new(|s| s.parse::<Mac48Address>().unwrap_err().to_string()),
                "expected 6 parts",
            ),
            (
                "00:01:02:03:04:0g",
                Box::new(|s| s.parse::<Mac48Address>().unwrap_err().to_string()),
                "part 6 is not a number",
            ),
        ];
        for (input, parse, needle) in cases {
            let e = parse(input);
            assert!(e.contains(needle), "{input}: {e}");
            assert!(e.contains(&format!("{input:?}")), "{input}: {e}");
        }
        assert_eq!(
            "1.2.3".parse::<Ipv4Address>().unwrap_err().kind,
            AddressErrorKind::PartCount { expected: 4, found: 3 }
        );
    }

    #[test]
    fn subnets_and_masks() {
        let a: Ipv4Address = "200.0.0.17".parse().unwrap();
        let m: Ipv4Mask = "/8".parse().unwrap();
        assert_eq!(m, "255.0.0.0".parse().unwrap());
        assert_eq!(m.to_string(), "255.0.0.0");
        assert_eq!(m.prefix_len(), 8);
        assert_eq!(a.subnet(m).to_string(), "200.0.0.0");
        assert_eq!(a.subnet_broadcast(m).to_string(), "200.255.255.255");
        assert!("200.255.255.255".parse::<Ipv4Address>().unwrap().is_subnet_broadcast(m));
        assert!(m.is_match(a, Ipv4Address::new(200, 9, 9, 9)));
        assert!(!m.is_match(a, Ipv4Address::new(201, 0, 0, 1)));
        assert_eq!("/0".parse::<Ipv4Mask>().unwrap(), Ipv4Mask::ZERO);
        assert_eq!("0.0.0.0".parse::<Ipv4Mask>().unwrap(), Ipv4Mask::ZERO);
        assert_eq!(
            Mac48Address::ipv4_multicast("224.1.2.3".parse().unwrap()).to_string(),
            "01:00:5e:01:02:03"
        );
        assert!(Ipv4Address::new(224, 0, 0, 251).is_local_multicast());
    }

    #[derive(Default)]
    struct Sender {
        remote: Ipv4Address,
        peer: InetSocketAddress,
        mask: Ipv4Mask,
    }
    impl Object for Sender {}
    impl ObjectType for Sender {
        const NAME: &'static str = "test::network::Sender";
        fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
            t.help("Test of address attributes.")
                .group("Test")
                .attr_text(
                    "RemoteAddress",
                    "Destination.",
                    AttrKind::Custom(&IPV4_ADDRESS),
                    "0.0.0.0",
                    |s| s.remote,
                    |s, v| s.remote = v,
                )
                .attr_text(
                    "Peer",
                    "Peer socket.",
                    AttrKind::Custom(&INET_SOCKET_ADDRESS),
                    "0.0.0.0:0",
                    |s| s.peer,
                    |s, v| s.peer = v,
                )
                .attr_text("Mask", "Mask.", AttrKind::Custom(&IPV4_MASK), "/0", |s| s.mask, |s, v| s.mask = v)
        }
    }
    register_type!(Sender);

    #[test]
    fn address_attributes_from_strings_and_json() {
        let mut sim = Simulation::new();
        let json = serde_json::json!(["200.0.0.1", 1337]);
        let id = sim
            .create_by_name(
                "test::network::Sender",
                &[("RemoteAddress", "200.0.0.1".into()), ("Peer", (&json).into()), ("Mask", "/8".into())],
            )
            .unwrap();
        let s = sim.get::<Sender>(id).unwrap();
        assert_eq!(s.remote, Ipv4Address::new(200, 0, 0, 1));
        assert_eq!(s.peer, InetSocketAddress::new(Ipv4Address::new(200, 0, 0, 1), 1337));
        assert_eq!(s.mask.prefix_len(), 8);
        sim.push_root("SenderList", id);
        let e = sim.config().set("/SenderList/0/RemoteAddress", "300.1.2.3").unwrap_err().to_string();
        assert!(e.contains("part 1 (300) is above 255"), "{e}");
        let bad = serde_json::json!(["200.0.0.1", 70000]);
        let e = sim.config().set("/SenderList/0/Peer", &bad).unwrap_err().to_string();
        assert!(e.contains("port 70000 is above 65535"), "{e}");
        let e = sim.config().set("/SenderList/0/Mask", "255.0.255.0").unwrap_err().to_string();
        assert!(e.contains("contiguous"), "{e}");
    }

    proptest! {
        #[test]
        fn string_forms_round_trip(ip in any::<u32>(), port in any::<u16>(), prefix in 0u8..=32, mac in any::<[u8; 6]>()) {
            let a = Ipv4Address(ip);
            prop_assert_eq!(a.to_string().parse::<Ipv4Address>().unwrap(), a);
            let m = Ipv4Mask::from_prefix(prefix).unwrap();
            prop_assert_eq!(m.to_string().parse::<Ipv4Mask>().unwrap(), m);
            prop_assert_eq!(format!("/{prefix}").parse::<Ipv4Mask>().unwrap(), m);
            let s = InetSocketAddress::new(a, port);
            prop_assert_eq!(s.to_string().parse::<InetSocketAddress>().unwrap(), s);
            let mac = Mac48Address(mac);
            prop_assert_eq!(mac.to_string().parse::<Mac48Address>().unwrap(), mac);
        }

        #[test]
        fn arbitrary_strings_never_panic(s in "\\PC{0,24}") {
            let _ = s.parse::<Ipv4Address>();
            let _ = s.parse::<Ipv4Mask>();
            let _ = s.parse::<InetSocketAddress>();
            let _ = s.parse::<Mac48Address>();
        }
    }
}
