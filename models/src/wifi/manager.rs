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
//!   mode until the first feedback and after a drop. Thresholds come from the PHY's own error
//!   model (the table-based one by default), as ns-3's.

use super::error_rate::{snr_for_success, table_success_rate, ErrorRateModel, TxParams};
use super::mode::{modes_of, non_ht_modes, ModulationClass, WifiMode, WifiModeKind, WIFI_MODE};
use super::phy::YansWifiPhy;
use super::standard::WifiPhyStandard;
use super::timing::TxVector;
use crate::network::Mac48Address;
use iodsim_core::attribute::{AttrType, AttrValue, CustomKind, CustomValue, SetCtx, Unit};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    impl_custom_value, register_interface, register_type, AttrKind, InitError, Object, ObjectId, ObjectType,
    Simulation, Time, TracedCallback,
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

/// The guard interval of HE frames (ns-3's `HeConfiguration::GuardInterval` default).
pub const HE_GUARD_INTERVAL_NS: u16 = 3200;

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
    /// The PHY (set at installation).
    pub phy: Option<ObjectId>,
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
            phy: None,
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
        match mode.modulation_class() {
            ModulationClass::Ht | ModulationClass::Vht => tx.gi_ns = self.gi_ns,
            // ns-3's HeConfiguration: a 3.2 µs guard interval by default.
            ModulationClass::He => tx.gi_ns = HE_GUARD_INTERVAL_NS,
            _ => {}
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
    /// A data frame to `peer`, sent with `tx`, was acknowledged; `ack_snr` is the SNR of the
    /// ACK here, `data_snr` the SNR the peer measured of the data frame.
    fn report_data_ok(&mut self, now: Time, peer: Mac48Address, ack_snr: f64, data_snr: f64, tx: &TxVector) {
        let _ = (now, peer, ack_snr, data_snr, tx);
    }
    /// A data frame to `peer` was not acknowledged.
    fn report_data_failed(&mut self, peer: Mac48Address) {
        let _ = peer;
    }
    /// A data frame to `peer` was dropped at its retry limit.
    fn report_final_data_failed(&mut self, now: Time, peer: Mac48Address) {
        let _ = (now, peer);
    }
    /// An RTS to `peer` was not answered.
    fn report_rts_failed(&mut self, peer: Mac48Address) {
        let _ = peer;
    }
    /// Whether a failed frame to `peer` is sent again; `normally` is the answer of the retry
    /// limits (`MaxSsrc`, `MaxSlrc`), which a manager may replace with its own.
    fn need_retransmission(&mut self, peer: Mac48Address, normally: bool) -> bool {
        let _ = peer;
        normally
    }
    /// An RTS to `peer` was answered; `rts_snr` is the SNR the peer measured of it.
    fn report_rts_ok(&mut self, peer: Mac48Address, cts_snr: f64, rts_snr: f64) {
        let _ = (peer, cts_snr, rts_snr);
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

/// `ns3::IdealWifiManager`: the fastest mode whose SNR threshold is below the SNR the peer
/// measured of our last acknowledged frame.
///
/// As ns-3's: the thresholds are the SNRs at which the PHY's own error-rate model gives a bit
/// error rate of `BerThreshold` on one bit (with the table-based model: the SNR at which the
/// one-byte packet error rate falls under its 1e-5 floor), per mode, stream count and channel
/// width, computed when the manager is initialised. The feedback is the SNR the peer measured
/// of our data frame (carried on its ACK; or of our RTS, on its CTS), with the width and streams
/// it was sent with; a candidate of another width or stream count sees it scaled by the ratio
/// (3 dB less per doubling). A frame dropped at its retry limit forgets the feedback, and the
/// next goes at the slowest mode. Only the PHY's best family is used between HT-capable peers
/// (HE, else VHT, else HT), at the channel's width.
#[derive(Debug)]
pub struct IdealWifiManager {
    core: ManagerCore,
    ber_threshold: f64,
    /// (mode, streams, width, SNR threshold); built on first use.
    thresholds: Vec<(WifiMode, u8, u16, f64)>,
    /// The last feedback per peer.
    peers: Vec<(Mac48Address, Feedback)>,
    rate: TracedCallback<(u64, u64)>,
    last_rate: u64,
}

/// What a peer last told of our frames: the SNR it measured (linear; 0 for none) of a frame of
/// this width and stream count.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Feedback {
    snr: f64,
    width_mhz: u16,
    nss: u8,
}

impl Feedback {
    /// The SNR a frame of `width_mhz` and `nss` streams would see: the noise grows with the
    /// width, the power per stream falls with the streams.
    fn scaled(&self, width_mhz: u16, nss: u8) -> f64 {
        if self.width_mhz == 0 {
            return 0.0;
        }
        let mut snr = self.snr;
        if width_mhz != self.width_mhz {
            snr *= f64::from(self.width_mhz) / f64::from(width_mhz);
        }
        if nss != self.nss {
            snr *= f64::from(self.nss.max(1)) / f64::from(nss);
        }
        snr
    }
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

impl Object for IdealWifiManager {
    /// Computes the thresholds from the PHY's error-rate model (ns-3 `BuildSnrThresholds`).
    fn initialize(&mut self, _: ObjectId, sim: &mut Simulation) -> Result<(), InitError> {
        let model =
            self.core.phy.and_then(|p| sim.get::<YansWifiPhy>(p).ok()).and_then(|p| p.error_rate_model());
        match model.and_then(|m| sim.get_as::<dyn ErrorRateModel>(m).ok()) {
            Some(m) => self.build_thresholds(|tx, snr| m.chunk_success_rate(tx, snr, 1)),
            None => self.build_thresholds(|tx, snr| table_success_rate(tx, snr, 1, 400)),
        }
        Ok(())
    }
}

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
    /// The threshold of every vector the PHY can send: its non-HT modes (on 22 MHz for DSSS,
    /// 20 otherwise), and every MCS on each width up to the channel's, with each stream count.
    fn build_thresholds(&mut self, success: impl Fn(&TxParams, f64) -> f64) {
        let Some(standard) = self.core.standard else { return };
        let target = 1.0 - self.ber_threshold;
        let mut entries = Vec::new();
        for mode in modes_of(&standard) {
            for tx in self.candidates(mode, None) {
                let params = TxParams { mode, width_mhz: tx.width_mhz, gi_ns: tx.gi_ns, nss: tx.nss };
                let snr = snr_for_success(|s| success(&params, s), target).unwrap_or(f64::INFINITY);
                entries.push((mode, tx.nss, tx.width_mhz, snr));
            }
        }
        self.thresholds = entries;
    }

    /// The vectors of `mode` on this PHY: one for a non-HT mode; for an MCS, each width up to
    /// the channel's (or only `width`) and each stream count the PHY has (HT: the MCS's own).
    fn candidates(&self, mode: WifiMode, width: Option<u16>) -> Vec<TxVector> {
        if mode.mcs().is_none() {
            return vec![self.core.vector(mode)];
        }
        let widths: Vec<u16> = match width {
            Some(w) => vec![w],
            None => [20, 40, 80, 160].into_iter().filter(|&w| w <= self.core.width_mhz.max(20)).collect(),
        };
        let streams: Vec<u8> = match mode.ht_streams() {
            Some(n) => vec![n],
            None => (1..=self.core.max_streams.max(1)).collect(),
        };
        let mut out = Vec::new();
        for &w in &widths {
            for &nss in &streams {
                let mut tx = self.core.vector(mode);
                tx.width_mhz = w;
                tx.nss = nss;
                if tx.nss <= self.core.max_streams.max(1) && tx.data_rate().is_some() {
                    out.push(tx);
                }
            }
        }
        out
    }

    fn ensure_thresholds(&mut self) {
        if self.thresholds.is_empty() {
            self.build_thresholds(|tx, snr| table_success_rate(tx, snr, 1, 400));
        }
    }

    fn threshold(&self, tx: &TxVector) -> f64 {
        self.thresholds
            .iter()
            .find(|(m, n, w, _)| *m == tx.mode && *n == tx.nss && *w == tx.width_mhz)
            .map_or(f64::INFINITY, |t| t.3)
    }

    /// The SNR thresholds: (vector, threshold), fastest first.
    pub fn thresholds(&mut self) -> Vec<(TxVector, f64)> {
        self.ensure_thresholds();
        let mut out: Vec<(TxVector, f64)> = self
            .thresholds
            .iter()
            .map(|&(mode, nss, w, t)| {
                let mut tx = self.core.vector(mode);
                (tx.nss, tx.width_mhz) = (nss, w);
                (tx, t)
            })
            .collect();
        out.sort_by_key(|t| std::cmp::Reverse(t.0.data_rate()));
        out
    }

    fn feedback(&self, peer: Mac48Address) -> Feedback {
        self.peers.iter().find(|(p, _)| *p == peer).map_or(Feedback::default(), |(_, f)| *f)
    }

    fn set_feedback(&mut self, peer: Mac48Address, f: Feedback) {
        match self.peers.iter_mut().find(|(p, _)| *p == peer) {
            Some(e) => e.1 = f,
            None => self.peers.push((peer, f)),
        }
    }

    /// The vector for `peer` (ns-3 `DoGetDataTxVector`).
    fn choose(&self, peer: Mac48Address) -> TxVector {
        let Some(standard) = self.core.standard else { return self.core.vector(self.core.default_mode()) };
        let feedback = self.feedback(peer);
        let modes = modes_of(&standard);
        let best_class = modes.iter().filter(|m| m.mcs().is_some()).map(|m| m.modulation_class()).max();
        let candidates: Vec<WifiMode> = match best_class {
            Some(class) => modes.iter().copied().filter(|m| m.modulation_class() == class).collect(),
            None => modes.iter().copied().filter(|m| m.mcs().is_none()).collect(),
        };
        // Before any feedback (or when nothing qualifies): the slowest mode of the family.
        let default = match best_class {
            Some(_) => candidates.first().map_or(self.core.vector(self.core.default_mode()), |m| {
                let mut tx = self.core.vector(*m);
                tx.nss = 1;
                tx
            }),
            None => self.core.vector(self.core.default_mode()),
        };
        let mut best = (default, 0u64);
        let width = self.core.width_mhz.max(20);
        for mode in candidates {
            let at = if mode.mcs().is_some() { Some(width) } else { None };
            for tx in self.candidates(mode, at) {
                let rate = tx.data_rate().unwrap_or(0);
                if rate > best.1 && self.threshold(&tx) < feedback.scaled(tx.width_mhz, tx.nss) {
                    best = (tx, rate);
                }
            }
        }
        best.0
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
        let tx = self.choose(peer);
        let rate = tx.data_rate().unwrap_or(0);
        if rate != self.last_rate {
            let old = self.last_rate;
            self.last_rate = rate;
            self.rate.fire(now, &(old, rate));
        }
        tx
    }
    /// The basic mode with the highest threshold under the last feedback (unscaled).
    fn rts_vector(&mut self, peer: Mac48Address) -> TxVector {
        self.ensure_thresholds();
        let snr = self.feedback(peer).snr;
        let best = self
            .thresholds
            .iter()
            .filter(|(m, _, _, t)| m.mcs().is_none() && m.is_bss_basic() && *t < snr && *t > 0.0)
            .max_by(|a, b| a.3.total_cmp(&b.3))
            .map(|(m, ..)| *m);
        self.core.vector(best.unwrap_or_else(|| self.core.default_mode()))
    }
    fn report_data_ok(&mut self, _: Time, peer: Mac48Address, _ack_snr: f64, data_snr: f64, tx: &TxVector) {
        if data_snr > 0.0 {
            // A non-HT frame on a wide channel is duplicated: its SNR is that of 20 MHz.
            let width_mhz = if tx.width_mhz == 22 { 22 } else { tx.rate_width_mhz() };
            self.set_feedback(peer, Feedback { snr: data_snr, width_mhz, nss: tx.nss.max(1) });
        }
    }
    fn report_rts_ok(&mut self, peer: Mac48Address, _cts_snr: f64, rts_snr: f64) {
        let width = if self.core.width_mhz >= 40 { 20 } else { self.core.width_mhz };
        self.set_feedback(peer, Feedback { snr: rts_snr, width_mhz: width, nss: 1 });
    }
    fn report_final_data_failed(&mut self, _: Time, peer: Mac48Address) {
        self.set_feedback(peer, Feedback::default());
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
        let data = TxVector::new(WifiMode::OFDM_6MBPS, 20);
        m.report_data_ok(Time::ZERO, peer, 0.0, 1e4, &data); // 40 dB
        assert_eq!(m.data_vector(Time::ZERO, peer).mode.name(), "OfdmRate54Mbps");
        // 8 dB: above the table thresholds of 18 Mb/s (6.985 dB), under 24 Mb/s (10.375 dB).
        m.report_data_ok(Time::ZERO, peer, 0.0, 10f64.powf(0.8), &data);
        assert_eq!(m.data_vector(Time::ZERO, peer).mode.name(), "OfdmRate18Mbps");
        // A drop forgets the feedback.
        m.report_final_data_failed(Time::ZERO, peer);
        assert_eq!(m.data_vector(Time::ZERO, peer).mode, WifiMode::OFDM_6MBPS);
        // Thresholds grow with the rate.
        let t: Vec<f64> = m.thresholds().iter().map(|(_, s)| *s).collect();
        assert!(t.windows(2).all(|w| w[0] >= w[1]), "{t:?}");
    }

    /// Feedback measured on a 20 MHz frame is 6 dB too optimistic for an 80 MHz candidate
    /// (ns-3 scales it by the widths).
    #[test]
    fn ideal_scales_feedback_to_the_candidate_width() {
        let mut m = IdealWifiManager::default();
        m.core.standard = Some(WifiPhyStandard::new(WifiStandard::Ac, WifiPhyBand::Band5GHz).unwrap());
        m.core.width_mhz = 80;
        let peer = Mac48Address::from_u64(3);
        let db = |x: f64| 10f64.powf(x / 10.0);
        // 24 dB on an 80 MHz frame: VhtMcs7 (20.775 dB) but not VhtMcs8 (24.525 dB).
        m.report_data_ok(Time::ZERO, peer, 0.0, db(24.0), &TxVector::new("VhtMcs0".parse().unwrap(), 80));
        assert_eq!(m.data_vector(Time::ZERO, peer).mode.name(), "VhtMcs7");
        // The same 24 dB on a duplicated 20 MHz non-HT frame is 18 dB at 80 MHz: VhtMcs5 (17.865).
        m.report_data_ok(Time::ZERO, peer, 0.0, db(24.0), &TxVector::new(WifiMode::OFDM_6MBPS, 80));
        assert_eq!(m.data_vector(Time::ZERO, peer).mode.name(), "VhtMcs5");
    }

    #[test]
    fn non_unicast_mode_parses_empty_as_default() {
        let k = OptionalWifiModeKind;
        assert!(k.parse_str("").is_ok());
        assert!(k.parse_str("DsssRate1Mbps").is_ok());
        assert!(k.parse_str("DsssRate1Mbit").unwrap_err().contains("DsssRate1Mbps"));
    }
}
