//! EPS bearers (ns-3 `EpsBearer`, 3GPP TS 23.203 §6.1.7): a QoS class identifier by ns-3's
//! names, its standardised characteristics (resource type, priority, packet delay budget,
//! packet error loss rate) from ns-3's Release 11 table (its default) or Release 15 table, and
//! the guaranteed and maximum bit rates of a GBR bearer (`GbrQosInformation`).
//!
//! ```
//! use iodsim_models::lte::bearer::{EpsBearer, Qci};
//!
//! let b: Qci = "GBR_CONV_VIDEO".parse().unwrap();
//! let bearer = EpsBearer::new(b).unwrap();
//! assert!(bearer.is_gbr());
//! assert_eq!((bearer.priority(), bearer.packet_delay_budget_ms()), (4, 150));
//! let err = "GBR_CONV_VIDO".parse::<Qci>().unwrap_err();
//! assert!(err.to_string().contains("did you mean GBR_CONV_VIDEO"));
//! ```

use std::fmt;
use std::str::FromStr;

/// A QoS class identifier (ns-3 `EpsBearer::Qci`, with its numbers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(non_camel_case_types, missing_docs)]
pub enum Qci {
    GBR_CONV_VOICE = 1,
    GBR_CONV_VIDEO = 2,
    GBR_GAMING = 3,
    GBR_NON_CONV_VIDEO = 4,
    GBR_MC_PUSH_TO_TALK = 65,
    GBR_NMC_PUSH_TO_TALK = 66,
    GBR_MC_VIDEO = 67,
    GBR_V2X = 75,
    NGBR_IMS = 5,
    NGBR_VIDEO_TCP_OPERATOR = 6,
    NGBR_VOICE_VIDEO_GAMING = 7,
    NGBR_VIDEO_TCP_PREMIUM = 8,
    NGBR_VIDEO_TCP_DEFAULT = 9,
    NGBR_MC_DELAY_SIGNAL = 69,
    NGBR_MC_DATA = 70,
    NGBR_V2X = 79,
    NGBR_LOW_LAT_EMBB = 80,
    DGBR_DISCRETE_AUT_SMALL = 82,
    DGBR_DISCRETE_AUT_LARGE = 83,
    DGBR_ITS = 84,
    DGBR_ELECTRICITY = 85,
}

/// Every QCI with its name.
const NAMES: [(Qci, &str); 21] = [
    (Qci::GBR_CONV_VOICE, "GBR_CONV_VOICE"),
    (Qci::GBR_CONV_VIDEO, "GBR_CONV_VIDEO"),
    (Qci::GBR_GAMING, "GBR_GAMING"),
    (Qci::GBR_NON_CONV_VIDEO, "GBR_NON_CONV_VIDEO"),
    (Qci::GBR_MC_PUSH_TO_TALK, "GBR_MC_PUSH_TO_TALK"),
    (Qci::GBR_NMC_PUSH_TO_TALK, "GBR_NMC_PUSH_TO_TALK"),
    (Qci::GBR_MC_VIDEO, "GBR_MC_VIDEO"),
    (Qci::GBR_V2X, "GBR_V2X"),
    (Qci::NGBR_IMS, "NGBR_IMS"),
    (Qci::NGBR_VIDEO_TCP_OPERATOR, "NGBR_VIDEO_TCP_OPERATOR"),
    (Qci::NGBR_VOICE_VIDEO_GAMING, "NGBR_VOICE_VIDEO_GAMING"),
    (Qci::NGBR_VIDEO_TCP_PREMIUM, "NGBR_VIDEO_TCP_PREMIUM"),
    (Qci::NGBR_VIDEO_TCP_DEFAULT, "NGBR_VIDEO_TCP_DEFAULT"),
    (Qci::NGBR_MC_DELAY_SIGNAL, "NGBR_MC_DELAY_SIGNAL"),
    (Qci::NGBR_MC_DATA, "NGBR_MC_DATA"),
    (Qci::NGBR_V2X, "NGBR_V2X"),
    (Qci::NGBR_LOW_LAT_EMBB, "NGBR_LOW_LAT_EMBB"),
    (Qci::DGBR_DISCRETE_AUT_SMALL, "DGBR_DISCRETE_AUT_SMALL"),
    (Qci::DGBR_DISCRETE_AUT_LARGE, "DGBR_DISCRETE_AUT_LARGE"),
    (Qci::DGBR_ITS, "DGBR_ITS"),
    (Qci::DGBR_ELECTRICITY, "DGBR_ELECTRICITY"),
];

impl Qci {
    /// ns-3's name.
    pub fn name(self) -> &'static str {
        NAMES.iter().find(|(q, _)| *q == self).map_or("?", |(_, n)| n)
    }

    /// The QCI number.
    pub fn value(self) -> u8 {
        self as u8
    }
}

impl fmt::Display for Qci {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A bearer that cannot be made.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BearerError {
    /// Not one of ns-3's QCI names.
    UnknownQci {
        /// The name given.
        name: String,
        /// The closest name, if any is close.
        suggestion: Option<&'static str>,
    },
    /// A QCI the chosen release's table does not define (ns-3 aborts).
    NotInRelease {
        /// The QCI.
        qci: Qci,
        /// The release (11 or 15).
        release: u8,
    },
    /// A release ns-3 has no table for.
    Release(u8),
    /// A guaranteed rate above the maximum one.
    GbrAboveMbr {
        /// "downlink" or "uplink".
        direction: &'static str,
        /// Guaranteed (bit/s).
        gbr: u64,
        /// Maximum (bit/s).
        mbr: u64,
    },
}

impl fmt::Display for BearerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BearerError::UnknownQci { name, suggestion } => {
                write!(f, "{name:?} is not a QCI (expected one of ns-3's EpsBearer names, such as GBR_CONV_VOICE or NGBR_VIDEO_TCP_DEFAULT)")?;
                if let Some(s) = suggestion {
                    write!(f, "; did you mean {s}?")?;
                }
                Ok(())
            }
            BearerError::NotInRelease { qci, release } => {
                write!(
                    f,
                    "{qci} is not defined by the Release {release} table (use ns3::EpsBearer::Release 15)"
                )
            }
            BearerError::Release(r) => write!(f, "EpsBearer release {r} has no table (expected 11 or 15)"),
            BearerError::GbrAboveMbr { direction, gbr, mbr } => write!(
                f,
                "the guaranteed {direction} bit rate {gbr} bit/s is above the maximum {mbr} bit/s (expected GBR <= MBR)"
            ),
        }
    }
}

impl std::error::Error for BearerError {}

impl FromStr for Qci {
    type Err = BearerError;
    fn from_str(s: &str) -> Result<Qci, BearerError> {
        NAMES.iter().find(|(_, n)| *n == s).map(|(q, _)| *q).ok_or_else(|| BearerError::UnknownQci {
            name: s.to_string(),
            suggestion: iodsim_core::suggest::nearest(s, NAMES.iter().map(|(_, n)| *n)),
        })
    }
}

/// Guaranteed and maximum bit rates (bit/s), each way (ns-3 `GbrQosInformation`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GbrQosInformation {
    /// Guaranteed downlink rate.
    pub gbr_dl: u64,
    /// Guaranteed uplink rate.
    pub gbr_ul: u64,
    /// Maximum downlink rate.
    pub mbr_dl: u64,
    /// Maximum uplink rate.
    pub mbr_ul: u64,
}

/// The standardised characteristics of a QCI: GBR, priority, delay budget (ms), packet error
/// loss rate.
type Requirements = (bool, u8, u16, f64);

/// TS 23.203 Release 11 (ns-3's default table).
fn rel11(q: Qci) -> Option<Requirements> {
    use Qci::*;
    Some(match q {
        GBR_CONV_VOICE => (true, 2, 100, 1.0e-2),
        GBR_CONV_VIDEO => (true, 4, 150, 1.0e-3),
        GBR_GAMING => (true, 3, 50, 1.0e-3),
        GBR_NON_CONV_VIDEO => (true, 5, 300, 1.0e-6),
        NGBR_IMS => (false, 1, 100, 1.0e-6),
        NGBR_VIDEO_TCP_OPERATOR => (false, 6, 300, 1.0e-6),
        NGBR_VOICE_VIDEO_GAMING => (false, 7, 100, 1.0e-3),
        NGBR_VIDEO_TCP_PREMIUM => (false, 8, 300, 1.0e-6),
        NGBR_VIDEO_TCP_DEFAULT => (false, 9, 300, 1.0e-6),
        _ => return None,
    })
}

/// TS 23.203 Release 15.
fn rel15(q: Qci) -> Requirements {
    use Qci::*;
    match q {
        GBR_CONV_VOICE => (true, 20, 100, 1.0e-2),
        GBR_CONV_VIDEO => (true, 40, 150, 1.0e-3),
        GBR_GAMING => (true, 30, 50, 1.0e-3),
        GBR_NON_CONV_VIDEO => (true, 50, 300, 1.0e-6),
        GBR_MC_PUSH_TO_TALK => (true, 7, 75, 1.0e-2),
        GBR_NMC_PUSH_TO_TALK => (true, 20, 100, 1.0e-2),
        GBR_MC_VIDEO => (true, 15, 100, 1.0e-3),
        GBR_V2X => (true, 25, 50, 1.0e-2),
        NGBR_IMS => (false, 10, 100, 1.0e-6),
        NGBR_VIDEO_TCP_OPERATOR => (false, 60, 300, 1.0e-6),
        NGBR_VOICE_VIDEO_GAMING => (false, 70, 100, 1.0e-3),
        NGBR_VIDEO_TCP_PREMIUM => (false, 80, 300, 1.0e-6),
        NGBR_VIDEO_TCP_DEFAULT => (false, 90, 300, 1.0e-6),
        NGBR_MC_DELAY_SIGNAL => (false, 5, 60, 1.0e-6),
        NGBR_MC_DATA => (false, 55, 200, 1.0e-6),
        NGBR_V2X => (false, 65, 5, 1.0e-2),
        NGBR_LOW_LAT_EMBB => (false, 68, 10, 1.0e-6),
        DGBR_DISCRETE_AUT_SMALL => (true, 19, 10, 1.0e-4),
        DGBR_DISCRETE_AUT_LARGE => (true, 22, 10, 1.0e-4),
        DGBR_ITS => (true, 24, 30, 1.0e-5),
        DGBR_ELECTRICITY => (true, 21, 5, 1.0e-5),
    }
}

/// An EPS bearer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpsBearer {
    /// The QoS class.
    pub qci: Qci,
    /// Its bit rates (meaningful for GBR classes).
    pub gbr: GbrQosInformation,
    requirements: Requirements,
}

impl EpsBearer {
    /// A bearer of class `qci` under ns-3's default Release 11 table.
    pub fn new(qci: Qci) -> Result<EpsBearer, BearerError> {
        EpsBearer::with_release(qci, 11)
    }

    /// A bearer under the table of `release` (11 or 15, ns-3's `ns3::EpsBearer::Release`).
    pub fn with_release(qci: Qci, release: u8) -> Result<EpsBearer, BearerError> {
        let requirements = match release {
            11 => rel11(qci).ok_or(BearerError::NotInRelease { qci, release })?,
            15 => rel15(qci),
            r => return Err(BearerError::Release(r)),
        };
        Ok(EpsBearer { qci, gbr: GbrQosInformation::default(), requirements })
    }

    /// With guaranteed and maximum rates: a guaranteed rate above the maximum one is refused
    /// (a maximum of 0 means none is set).
    pub fn with_rates(self, gbr: GbrQosInformation) -> Result<EpsBearer, BearerError> {
        for (direction, g, m) in [("downlink", gbr.gbr_dl, gbr.mbr_dl), ("uplink", gbr.gbr_ul, gbr.mbr_ul)] {
            if m > 0 && g > m {
                return Err(BearerError::GbrAboveMbr { direction, gbr: g, mbr: m });
            }
        }
        Ok(EpsBearer { gbr, ..self })
    }

    /// Guaranteed bit rate class.
    pub fn is_gbr(&self) -> bool {
        self.requirements.0
    }

    /// Priority (lower first).
    pub fn priority(&self) -> u8 {
        self.requirements.1
    }

    /// Packet delay budget (ms).
    pub fn packet_delay_budget_ms(&self) -> u16 {
        self.requirements.2
    }

    /// Packet error loss rate.
    pub fn packet_error_loss_rate(&self) -> f64 {
        self.requirements.3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gbr_above_mbr_is_refused() {
        let b = EpsBearer::new(Qci::GBR_CONV_VIDEO).unwrap();
        let rates = GbrQosInformation { gbr_dl: 2_000_000, mbr_dl: 1_000_000, ..Default::default() };
        let e = b.with_rates(rates).unwrap_err().to_string();
        assert!(e.contains("downlink") && e.contains("2000000") && e.contains("1000000"), "{e}");
        let ok = GbrQosInformation { gbr_dl: 1_000_000, mbr_dl: 2_000_000, gbr_ul: 500_000, mbr_ul: 0 };
        assert_eq!(b.with_rates(ok).unwrap().gbr, ok);
    }

    #[test]
    fn names_round_trip_and_releases_differ() {
        for (q, n) in NAMES {
            assert_eq!(n.parse::<Qci>().unwrap(), q);
            assert_eq!(q.to_string(), n);
        }
        assert_eq!(Qci::NGBR_VIDEO_TCP_DEFAULT.value(), 9);
        assert_eq!(
            EpsBearer::new(Qci::GBR_V2X),
            Err(BearerError::NotInRelease { qci: Qci::GBR_V2X, release: 11 })
        );
        assert_eq!(EpsBearer::with_release(Qci::GBR_CONV_VOICE, 15).unwrap().priority(), 20);
        assert!(matches!(EpsBearer::with_release(Qci::GBR_CONV_VOICE, 12), Err(BearerError::Release(12))));
    }
}
