//! Remote station managers: which mode each frame is sent with, when RTS/CTS protects it and how
//! often it is retried (ns-3 `ns3::WifiRemoteStationManager` and its rate controls).
//!
//! The interface carries the attributes every manager has (`MaxSsrc`, `MaxSlrc`,
//! `RtsCtsThreshold`, `FragmentationThreshold`, `NonUnicastMode`), so that
//! `Config::set_default("ns3::WifiRemoteStationManager::RtsCtsThreshold", ..)` reaches every
//! manager, as IoD-Sim's `staticNs3Config` expects. Two rate controls:
//! - [`ConstantRateWifiManager`]: `DataMode` for every unicast data frame, `ControlMode` for RTS.
//! - [`IdealWifiManager`]: the fastest mode whose SNR threshold (the SNR at which the error
//!   model gives a bit error rate of `BerThreshold`) does not exceed the SNR the peer measured
//!   on our last frame (returned with its ACK, an idealised feedback as in ns-3); the slowest
//!   mode until the first feedback. Thresholds come from the NIST model (the PHY's default
//!   error model here); ns-3 asks the PHY's own error model.

use super::error_rate::{nist_success_rate, snr_for_success, TxParams};
use super::mode::{modes_of, non_ht_modes, ModulationClass, WifiMode, WifiModeKind, WIFI_MODE};
use super::standard::WifiPhyStandard;
use super::timing::TxVector;
use crate::network::Mac48Address;
use iodsim_core::attribute::{AttrType, AttrValue, CustomKind, CustomValue, SetCtx, Unit};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    impl_custom_value, register_interface, register_type, AttrKind, Object, ObjectType, Time, TracedCallback,
};
use std::fmt;

/// A mode or none (`NonUnicastMode`'s default: use the PHY's default mode).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct OptionalWifiMode(pub Option<WifiMode>);

impl fmt::Display for OptionalWifiMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(m) => write!(f, "{m}"),
            None => f.write_str("Invalid-WifiMode"),
        }
    }
}

impl_custom_value!(OptionalWifiMode);

/// The kind of [`OptionalWifiMode`]: a mode name, or `""` / `"Invalid-WifiMode"` for none.
pub struct OptionalWifiModeKind;

impl CustomKind for OptionalWifiModeKind {
    fn name(&self) -> &'static str {
        "WifiMode"
    }
    fn expected(&self) -> String {
        format!("{}, or \"\" for the PHY's default mode", WifiModeKind.expected())
    }
    fn parse_str(&self, s: &str) -> Result<Box<dyn CustomValue>, String> {
        match s.trim() {
            "" | "Invalid-WifiMode" => Ok(Box::new(OptionalWifiMode(None))),
            t => Ok(Box::new(OptionalWifiMode(Some(t.parse()?)))),
        }
    }
    fn from_json(&self, v: &serde_json::Value) -> Result<Box<dyn CustomValue>, String> {
        v.as_str().ok_or_else(|| self.expected()).and_then(|s| self.parse_str(s))
    }
    fn accepts(&self, v: &dyn CustomValue) -> bool {
        v.downcast_ref::<OptionalWifiMode>().is_some()
    }
}

static OPTIONAL_WIFI_MODE: OptionalWifiModeKind = OptionalWifiModeKind;

impl AttrType for OptionalWifiMode {
    fn to_value(&self) -> AttrValue {
        AttrValue::Custom(Box::new(*self))
    }
    fn from_value(v: AttrValue, _: &mut SetCtx<'_>) -> Option<Self> {
        match v {
            AttrValue::Custom(c) => c.downcast_ref::<OptionalWifiMode>().copied(),
            _ => None,
        }
    }
}

/// What every manager has.
#[derive(Clone, Debug)]
pub struct ManagerCore {
    /// Transmissions of a short frame (or an RTS) before it is dropped.
    pub max_ssrc: u32,
    /// Transmissions of a long frame before it is dropped.
    pub max_slrc: u32,
    /// MPDUs longer than this (bytes) are protected by RTS/CTS.
    pub rts_cts_threshold: u32,
    /// Unicast data MPDUs longer than this (bytes) are fragmented.
    pub fragmentation_threshold: u32,
    /// Mode of group-addressed data frames (`None`: the PHY's default mode).
    pub non_unicast_mode: OptionalWifiMode,
    /// The PHY's standard (set at installation).
    pub standard: Option<WifiPhyStandard>,
    /// The channel width (MHz).
    pub width_mhz: u16,
    /// Guard interval of HT/VHT/HE frames (ns).
    pub gi_ns: u16,
    /// Streams the PHY sends.
    pub max_streams: u8,
}

impl Default for ManagerCore {
    fn default() -> Self {
        ManagerCore {
            max_ssrc: 7,
            max_slrc: 4,
            rts_cts_threshold: 4_692_480,
            fragmentation_threshold: 65_535,
            non_unicast_mode: OptionalWifiMode(None),
            standard: None,
            width_mhz: 20,
            gi_ns: 800,
            max_streams: 1,
        }
    }
}

impl ManagerCore {
    /// The PHY's default mode: the first mode of its standard (DSSS 1 Mb/s at 2.4 GHz for
    /// b/g/n/ax, OFDM 6 Mb/s elsewhere), as ns-3's `GetDefaultMode`. Management frames use it.
    pub fn default_mode(&self) -> WifiMode {
        self.standard.and_then(|s| non_ht_modes(&s).next()).unwrap_or(WifiMode::OFDM_6MBPS)
    }

    /// A TX vector for `mode` on this PHY.
    pub fn vector(&self, mode: WifiMode) -> TxVector {
        let mut tx = TxVector::new(mode, self.width_mhz);
        if matches!(mode.modulation_class(), ModulationClass::Ht | ModulationClass::Vht) {
            tx.gi_ns = self.gi_ns;
        }
        if matches!(mode.modulation_class(), ModulationClass::Vht | ModulationClass::He) {
            tx.nss = self.max_streams.max(1);
            if tx.data_rate().is_none() {
                tx.nss = 1;
            }
        }
        tx
    }

    /// The vector of group-addressed data frames.
    pub fn non_unicast_vector(&self) -> TxVector {
        self.vector(self.non_unicast_mode.0.unwrap_or_else(|| self.default_mode()))
    }

    /// Whether an MPDU of `bytes` (header and FCS included) to a unicast peer needs RTS/CTS.
    pub fn needs_rts(&self, bytes: usize) -> bool {
        bytes as u64 > u64::from(self.rts_cts_threshold)
    }
}

/// A remote station manager (ns-3 `ns3::WifiRemoteStationManager`).
pub trait WifiRemoteStationManager: Object {
    /// The shared part.
    fn core(&self) -> &ManagerCore;
    /// The shared part, mutably.
    fn core_mut(&mut self) -> &mut ManagerCore;
    /// The vector of the next unicast data frame to `peer`.
    fn data_vector(&mut self, now: Time, peer: Mac48Address) -> TxVector;
    /// The vector of an RTS to `peer`.
    fn rts_vector(&mut self, peer: Mac48Address) -> TxVector {
        let _ = peer;
        let core = self.core();
        core.vector(core.default_mode())
    }
    /// A data frame to `peer` was acknowledged; `ack_snr` is the SNR of the ACK here,
    /// `data_snr` the SNR the peer measured of the data frame.
    fn report_data_ok(&mut self, peer: Mac48Address, ack_snr: f64, data_snr: f64) {
        let _ = (peer, ack_snr, data_snr);
    }
    /// A data frame to `peer` was not acknowledged.
    fn report_data_failed(&mut self, peer: Mac48Address) {
        let _ = peer;
    }
    /// The modes the attributes fix (with the attribute names), which must exist for the
    /// PHY's standard: `NonUnicastMode` if set, plus a manager's own mode attributes.
    fn configured_modes(&self) -> Vec<(&'static str, WifiMode)> {
        self.core().non_unicast_mode.0.map(|m| ("NonUnicastMode", m)).into_iter().collect()
    }
}

fn describe_manager(
    t: TypeBuilder<dyn WifiRemoteStationManager>,
) -> TypeBuilder<dyn WifiRemoteStationManager> {
    let count = || AttrKind::uint32(Unit::Dimensionless);
    t.help("Chooses the mode of each frame, RTS/CTS protection and the retry limits.")
        .group("Wifi")
        .attr(
            "MaxSsrc",
            "Transmissions of a short frame (or an RTS) before it is dropped.",
            count().min(1.0),
            7u32,
            |m| m.core().max_ssrc,
            |m, v| m.core_mut().max_ssrc = v,
        )
        .attr(
            "MaxSlrc",
            "Transmissions of a long frame before it is dropped.",
            count().min(1.0),
            4u32,
            |m| m.core().max_slrc,
            |m, v| m.core_mut().max_slrc = v,
        )
        .attr(
            "RtsCtsThreshold",
            "MPDUs longer than this are protected by RTS/CTS.",
            AttrKind::uint32(Unit::Byte).max(4_692_480.0),
            4_692_480u32,
            |m| m.core().rts_cts_threshold,
            |m, v| m.core_mut().rts_cts_threshold = v,
        )
        .attr(
            "FragmentationThreshold",
            "Unicast data MPDUs longer than this are sent in fragments of at most this size.",
            AttrKind::uint32(Unit::Byte).min(256.0).max(65_535.0),
            65_535u32,
            |m| m.core().fragmentation_threshold,
            |m, v| m.core_mut().fragmentation_threshold = v,
        )
        .attr(
            "NonUnicastMode",
            "Mode of group-addressed data frames (empty: the PHY's default mode).",
            AttrKind::Custom(&OPTIONAL_WIFI_MODE),
            OptionalWifiMode(None),
            |m| m.core().non_unicast_mode,
            |m, v| m.core_mut().non_unicast_mode = v,
        )
}
register_interface!(dyn WifiRemoteStationManager, "ns3::WifiRemoteStationManager", describe_manager);

/// `ns3::ConstantRateWifiManager`: one mode for data, one for RTS.
#[derive(Debug)]
pub struct ConstantRateWifiManager {
    core: ManagerCore,
    data_mode: WifiMode,
    control_mode: WifiMode,
}

impl Default for ConstantRateWifiManager {
    fn default() -> Self {
        ConstantRateWifiManager {
            core: ManagerCore::default(),
            data_mode: WifiMode::OFDM_6MBPS,
            control_mode: WifiMode::OFDM_6MBPS,
        }
    }
}

impl Object for ConstantRateWifiManager {}

impl ObjectType for ConstantRateWifiManager {
    const NAME: &'static str = "ns3::ConstantRateWifiManager";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Sends every unicast data frame with DataMode and every RTS with ControlMode.")
            .group("Wifi")
            .parent::<dyn WifiRemoteStationManager>()
            .implements::<dyn WifiRemoteStationManager>(|m| m, |m| m)
            .attr(
                "DataMode",
                "The mode of unicast data frames.",
                AttrKind::Custom(&WIFI_MODE),
                WifiMode::OFDM_6MBPS,
                |m| m.data_mode,
                |m, v| m.data_mode = v,
            )
            .attr(
                "ControlMode",
                "The mode of RTS frames.",
                AttrKind::Custom(&WIFI_MODE),
                WifiMode::OFDM_6MBPS,
                |m| m.control_mode,
                |m, v| m.control_mode = v,
            )
    }
}
register_type!(ConstantRateWifiManager);

impl WifiRemoteStationManager for ConstantRateWifiManager {
    fn configured_modes(&self) -> Vec<(&'static str, WifiMode)> {
        let mut modes = vec![("DataMode", self.data_mode), ("ControlMode", self.control_mode)];
        modes.extend(self.core.non_unicast_mode.0.map(|m| ("NonUnicastMode", m)));
        modes
    }
    fn core(&self) -> &ManagerCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut ManagerCore {
        &mut self.core
    }
    fn data_vector(&mut self, _: Time, _: Mac48Address) -> TxVector {
        self.core.vector(self.data_mode)
    }
    fn rts_vector(&mut self, _: Mac48Address) -> TxVector {
        self.core.vector(self.control_mode)
    }
}

/// `ns3::IdealWifiManager`: the fastest mode the last SNR feedback allows.
#[derive(Debug)]
pub struct IdealWifiManager {
    core: ManagerCore,
    ber_threshold: f64,
    /// (vector, SNR threshold), fastest first; computed on first use.
    thresholds: Vec<(TxVector, f64)>,
    /// Last SNR feedback per peer.
    peers: Vec<(Mac48Address, f64)>,
    rate: TracedCallback<(u64, u64)>,
    last_rate: u64,
}

impl Default for IdealWifiManager {
    fn default() -> Self {
        IdealWifiManager {
            core: ManagerCore::default(),
            ber_threshold: 1e-6,
            thresholds: Vec::new(),
            peers: Vec::new(),
            rate: TracedCallback::default(),
            last_rate: 0,
        }
    }
}

impl Object for IdealWifiManager {}

impl ObjectType for IdealWifiManager {
    const NAME: &'static str = "ns3::IdealWifiManager";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Sends with the fastest mode whose SNR threshold the last feedback from the peer reaches.")
            .group("Wifi")
            .parent::<dyn WifiRemoteStationManager>()
            .implements::<dyn WifiRemoteStationManager>(|m| m, |m| m)
            .attr(
                "BerThreshold",
                "The bit error rate a mode must reach at the peer's SNR.",
                AttrKind::double(Unit::Dimensionless).min(0.0).max(1.0),
                1e-6,
                |m| m.ber_threshold,
                |m, v| m.ber_threshold = v,
            )
            .trace("Rate", "The data rate changed (old, new, in bit/s).", |m| &mut m.rate)
    }
}
register_type!(IdealWifiManager);

impl IdealWifiManager {
    fn ensure_thresholds(&mut self) {
        if !self.thresholds.is_empty() {
            return;
        }
        let Some(standard) = self.core.standard else { return };
        let modes = modes_of(&standard);
        let ht_capable = modes.iter().any(|m| m.mcs().is_some());
        let best_class = modes.iter().map(|m| m.modulation_class()).max();
        let target = 1.0 - self.ber_threshold;
        for mode in modes {
            let class = mode.modulation_class();
            // An HT-capable peer is sent the PHY's own family (ns-3 uses non-HT modes only for
            // non-HT peers; every peer here runs the same standard).
            if ht_capable && Some(class) != best_class {
                continue;
            }
            let tx = self.core.vector(mode);
            if tx.nss > self.core.max_streams.max(1) || tx.data_rate().is_none() {
                continue;
            }
            let params = TxParams { mode, width_mhz: tx.width_mhz, gi_ns: tx.gi_ns, nss: tx.nss };
            if let Some(snr) = snr_for_success(|s| nist_success_rate(&params, s, 1), target) {
                self.thresholds.push((tx, snr));
            }
        }
        self.thresholds.sort_by_key(|t| std::cmp::Reverse(t.0.data_rate()));
    }

    /// The SNR thresholds, fastest mode first.
    pub fn thresholds(&mut self) -> &[(TxVector, f64)] {
        self.ensure_thresholds();
        &self.thresholds
    }
}

impl WifiRemoteStationManager for IdealWifiManager {
    fn core(&self) -> &ManagerCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut ManagerCore {
        &mut self.core
    }
    fn data_vector(&mut self, now: Time, peer: Mac48Address) -> TxVector {
        self.ensure_thresholds();
        let snr = self.peers.iter().find(|(p, _)| *p == peer).map(|(_, s)| *s);
        let chosen = match snr {
            Some(snr) => self.thresholds.iter().find(|(_, t)| *t <= snr).or(self.thresholds.last()),
            None => self.thresholds.last(),
        };
        let tx = chosen.map_or_else(|| self.core.vector(self.core.default_mode()), |(tx, _)| *tx);
        let rate = tx.data_rate().unwrap_or(0);
        if rate != self.last_rate {
            let old = self.last_rate;
            self.last_rate = rate;
            self.rate.fire(now, &(old, rate));
        }
        tx
    }
    fn report_data_ok(&mut self, peer: Mac48Address, _ack_snr: f64, data_snr: f64) {
        match self.peers.iter_mut().find(|(p, _)| *p == peer) {
            Some(e) => e.1 = data_snr,
            None => self.peers.push((peer, data_snr)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wifi::standard::{WifiPhyBand, WifiStandard};

    #[test]
    fn ideal_picks_the_fastest_mode_the_snr_allows() {
        let mut m = IdealWifiManager::default();
        m.core.standard = Some(WifiPhyStandard::new(WifiStandard::A, WifiPhyBand::Band5GHz).unwrap());
        let peer = Mac48Address::from_u64(9);
        assert_eq!(m.data_vector(Time::ZERO, peer).mode, WifiMode::OFDM_6MBPS, "no feedback: slowest");
        m.report_data_ok(peer, 0.0, 1e4); // 40 dB
        assert_eq!(m.data_vector(Time::ZERO, peer).mode.name(), "OfdmRate54Mbps");
        m.report_data_ok(peer, 0.0, 10f64.powf(0.8)); // 8 dB: QPSK at most
        let mode = m.data_vector(Time::ZERO, peer).mode;
        assert!(mode.nominal_data_rate() <= 18_000_000 && mode.nominal_data_rate() >= 9_000_000, "{mode}");
        // Thresholds grow with the rate.
        let t: Vec<f64> = m.thresholds().iter().map(|(_, s)| *s).collect();
        assert!(t.windows(2).all(|w| w[0] >= w[1]), "{t:?}");
    }

    #[test]
    fn non_unicast_mode_parses_empty_as_default() {
        let k = OptionalWifiModeKind;
        assert!(k.parse_str("").is_ok());
        assert!(k.parse_str("DsssRate1Mbps").is_ok());
        assert!(k.parse_str("DsssRate1Mbit").unwrap_err().contains("DsssRate1Mbps"));
    }
}
