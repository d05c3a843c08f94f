//! Numbers as text, byte for byte as Rust's formatter writes them, without its cost.
//!
//! Results files are mostly numbers: the CSV files of a 50 s mission hold about 25,000 floats,
//! and `{}` of an `f64` (Grisu with a Dragon fallback) was most of their writing time. The
//! shortest round-trip digits come from [Żmij](https://docs.rs/zmij) (the algorithm serde_json
//! prints with); [`push_f64`] lays them out as `{}` does: never an exponent, no `.0` on whole
//! numbers, `-0`, `NaN`, `inf`. Both algorithms give the shortest digit string closest to the
//! value, so the text is the same, except for a value exactly halfway between two such strings,
//! where they round differently: those few go to Rust's formatter. Property tests hold the two
//! to the same text.

use crate::Time;
use std::fmt;

/// The shortest decimal digits that read back as a finite, non-zero `v`: `0.d₁d₂… × 10^point`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShortestDigits {
    digits: [u8; 17],
    len: u8,
    /// Where the decimal point goes: after `point` digits (before the first when ≤ 0).
    pub point: i32,
    /// Whether `v` is negative.
    pub negative: bool,
}

impl ShortestDigits {
    /// The digits of a finite `v`; `None` for zero, NaN and the infinities.
    pub fn of(v: f64) -> Option<ShortestDigits> {
        if !v.is_finite() || v == 0.0 {
            return None;
        }
        let mut buffer = zmij::Buffer::new();
        let text = buffer.format_finite(v).as_bytes();
        let (negative, text) = match text.split_first() {
            Some((b'-', rest)) => (true, rest),
            _ => (false, text),
        };
        let (mantissa, exp) = match text.iter().position(|&c| c == b'e') {
            Some(i) => (&text[..i], parse_exponent(&text[i + 1..])),
            None => (text, 0),
        };
        // "0.00125" is digits 125 with the point two places before them; "1.5e3", 15 and 4.
        let (int, frac) = match mantissa.iter().position(|&c| c == b'.') {
            Some(i) => (&mantissa[..i], &mantissa[i + 1..]),
            None => (mantissa, &[][..]),
        };
        let mut d = ShortestDigits { digits: [b'0'; 17], len: 0, point: exp, negative };
        let mut push = |part: &[u8]| {
            // At most 17 significant digits; a fixed-notation text may pad them with zeros.
            let n = part.len().min(17 - usize::from(d.len));
            d.digits[usize::from(d.len)..][..n].copy_from_slice(&part[..n]);
            d.len += n as u8;
        };
        if int == b"0" {
            let zeros = frac.iter().take_while(|&&c| c == b'0').count();
            push(&frac[zeros..]);
            d.point -= zeros as i32;
        } else {
            push(int);
            push(frac);
            d.point += int.len() as i32;
        }
        while d.len > 1 && d.digits[usize::from(d.len) - 1] == b'0' {
            d.len -= 1;
        }
        Some(d)
    }

    /// The significant digits, as ASCII.
    pub fn digits(&self) -> &[u8] {
        &self.digits[..usize::from(self.len)]
    }
}

fn parse_exponent(text: &[u8]) -> i32 {
    let (sign, digits) = match text.split_first() {
        Some((b'-', rest)) => (-1, rest),
        Some((b'+', rest)) => (1, rest),
        _ => (1, text),
    };
    sign * digits.iter().fold(0i32, |n, &c| n * 10 + i32::from(c - b'0'))
}

/// Appends `v` as `format!("{v}")` writes it.
pub fn push_f64(out: &mut String, v: f64) {
    let _ = write_f64(out, v);
}

/// Writes `v` as `{}` does.
fn write_f64<W: fmt::Write>(out: &mut W, v: f64) -> fmt::Result {
    if !v.is_finite() || v == 0.0 {
        return out.write_str(if v.is_nan() {
            "NaN"
        } else if v == f64::INFINITY {
            "inf"
        } else if v == f64::NEG_INFINITY {
            "-inf"
        } else if v.is_sign_negative() {
            "-0"
        } else {
            "0"
        });
    }
    let mut buffer = zmij::Buffer::new();
    let text = buffer.format_finite(v);
    if !text.contains('e') {
        // Żmij's fixed notation is Display's, but for the `.0` of whole numbers.
        let text = text.strip_suffix(".0").unwrap_or(text);
        let decimals = text.find('.').map_or(0, |i| text.len() - i - 1);
        return if halfway(v, decimals as i32) { write!(out, "{v}") } else { out.write_str(text) };
    }
    let d = ShortestDigits::of(v).expect("finite and non-zero");
    let digits = d.digits();
    let len = digits.len() as i32;
    if halfway(v, len - d.point) {
        return write!(out, "{v}");
    }
    let text = |bytes| std::str::from_utf8(bytes).expect("ASCII digits");
    const ZEROS: &str = "0000000000000000000000000000000000000000000000000000000000000000";
    let zeros = |out: &mut W, mut n: usize| {
        while n > 0 {
            let k = n.min(ZEROS.len());
            out.write_str(&ZEROS[..k])?;
            n -= k;
        }
        Ok(())
    };
    if d.negative {
        out.write_str("-")?;
    }
    if d.point <= 0 {
        out.write_str("0.")?;
        zeros(out, d.point.unsigned_abs() as usize)?;
        out.write_str(text(digits))
    } else if d.point >= len {
        out.write_str(text(digits))?;
        zeros(out, (d.point - len) as usize)
    } else {
        let (int, frac) = digits.split_at(d.point as usize);
        out.write_str(text(int))?;
        out.write_str(".")?;
        out.write_str(text(frac))
    }
}

/// `{:.9}` of a time in seconds, from its integer nanoseconds: the text `{:.9}` of
/// [`Time::as_secs_f64`] gives for |t| below 2²³ s (97 days), beyond which the float has lost
/// the nanoseconds this keeps.
#[derive(Clone, Copy, Debug)]
pub struct NineDecimals(pub Time);

impl fmt::Display for NineDecimals {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ns = self.0.as_nanos();
        let sign = if ns < 0 { "-" } else { "" };
        let abs = ns.unsigned_abs();
        write!(f, "{sign}{}.{:09}", abs / 1_000_000_000, abs % 1_000_000_000)
    }
}

/// Whether finite `v` may lie exactly halfway between two shortest digit strings with
/// `decimals` places after the point (-582941820531138.25: "…138.2" and "…138.3" both read
/// back as it). Żmij then takes the even digit, Rust's formatter the larger; we let Rust's
/// decide. The exact value `m × 2^q` (m odd, q < 0) has its last digit, always a 5, at the
/// q-th decimal place, so a halfway case needs the digits to end one place before it.
fn halfway(v: f64, decimals: i32) -> bool {
    let bits = v.to_bits();
    let (biased, fraction) = ((bits >> 52) & 0x7ff, bits & ((1 << 52) - 1));
    let (m, e) = if biased == 0 { (fraction, -1074) } else { (fraction | 1 << 52, biased as i32 - 1075) };
    let q = e + m.trailing_zeros() as i32;
    q < 0 && decimals + 1 == -q
}

/// `{}` of an `f64` through [`push_f64`]'s algorithm, for format strings (`"{} W"`). Plain
/// `{}` only: width and precision flags are ignored.
#[derive(Clone, Copy, Debug)]
pub struct Shortest(pub f64);

impl fmt::Display for Shortest {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_f64(f, self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ours(v: f64) -> String {
        let mut s = String::new();
        push_f64(&mut s, v);
        s
    }

    #[test]
    fn special_and_boundary_values_read_as_display_writes_them() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.5,
            1e-7,
            1e-5,
            1e15,
            1e16,
            1e21,
            1e22,
            123456789.0,
            30.05218899608866,
            4996.894781100391,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(ours(v), format!("{v}"), "{v:e}");
        }
    }

    #[test]
    fn shortest_digits_and_point() {
        let d = ShortestDigits::of(0.00125).unwrap();
        assert_eq!((d.digits(), d.point, d.negative), (&b"125"[..], -2, false));
        let d = ShortestDigits::of(-1500.0).unwrap();
        assert_eq!((d.digits(), d.point, d.negative), (&b"15"[..], 4, true));
        assert_eq!(ShortestDigits::of(0.0), None);
    }

    #[test]
    fn the_display_wrapper_formats_in_place() {
        assert_eq!(format!("{} W", Shortest(30.5)), "30.5 W");
    }

    #[test]
    fn a_halfway_value_takes_the_digits_display_takes() {
        // Both "…138.2" and "…138.3" read back as this value; Żmij alone would print the first.
        let v = f64::from_bits(14051390772332826130); // -582941820531138.25 exactly
        assert_eq!(v, -582941820531138.0 - 0.25);
        assert_eq!(ours(v), "-582941820531138.3");
        assert!(halfway(v, 1));
        assert!(!halfway(0.1, 1));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]
        #[test]
        fn every_f64_reads_as_display_writes_it(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            prop_assert_eq!(ours(v), format!("{}", v));
        }

        /// Dyadic values with short expansions, where halfway cases between two shortest
        /// candidates happen.
        #[test]
        fn values_with_short_exact_expansions_read_as_display_writes_them(
            m in 1u64..1 << 53,
            q in -70i32..8,
        ) {
            let v = m as f64 * 2f64.powi(q);
            prop_assert_eq!(ours(v), format!("{}", v));
        }

        /// The digits and point read back as the value, and are the shortest that do.
        #[test]
        fn shortest_digits_read_back_as_the_value(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            if let Some(d) = ShortestDigits::of(v) {
                let digits = std::str::from_utf8(d.digits()).unwrap();
                let exp = d.point - digits.len() as i32;
                let sign = if d.negative { "-" } else { "" };
                prop_assert_eq!(format!("{sign}{digits}e{exp}").parse::<f64>().unwrap(), v);
                prop_assert_eq!(digits.len(), format!("{:e}", v.abs()).split('e').next().unwrap().replace('.', "").len());
            }
        }

        #[test]
        fn nanoseconds_as_seconds_read_as_the_float_formats_them(ns in -(1i64 << 23) * 1_000_000_000..(1i64 << 23) * 1_000_000_000) {
            let t = Time::from_nanos(ns);
            prop_assert_eq!(NineDecimals(t).to_string(), format!("{:.9}", t.as_secs_f64()));
        }

        #[test]
        fn the_display_wrapper_writes_what_push_f64_appends(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            prop_assert_eq!(format!("{}", Shortest(v)), ours(v));
        }

        #[test]
        fn everyday_magnitudes_read_as_display_writes_them(v in -1e7f64..1e7, scale in -12i32..12) {
            let v = v * 10f64.powi(scale);
            prop_assert_eq!(ours(v), format!("{}", v));
        }
    }
}
