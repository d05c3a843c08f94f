//! `ns3::YansWifiPhy`: the 802.11 PHY on a YANS channel. It sends PPDUs (mode, width, power),
//! hears every signal the channel brings, decides which one it locks on to (preamble detection,
//! frame capture), decides at the end whether it was received (SINR over the frame's chunks, the
//! error-rate model, one uniform draw from the PHY's own stream) and tells its MAC through a
//! [`PhyListener`].
//!
//! States, as ns-3's `WifiPhyStateHelper`: **TX** until the end of a transmission; **RX** while a
//! PPDU whose preamble was detected is on the air; **CCA_BUSY** while the energy of the other
//! signals exceeds `CcaEdThreshold`; **IDLE** otherwise. The MAC is told whenever the medium
//! becomes (or stays longer) busy, with the instant it will be idle again as now known
//! ([`PhyEvent::MediumBusy`]).
//!
//! Reception of a signal arriving while idle (or CCA busy):
//! 1. *Preamble detection* (`ns3::ThresholdPreambleDetectionModel`): the PHY locks on if the
//!    signal's SINR at arrival is at least `Threshold` (4 dB) and its power at least
//!    `MinimumRssi` (−82 dBm); otherwise the signal is only interference (drop reason
//!    `PREAMBLE_DETECT_FAILURE`). ns-3 evaluates the SINR over the first 4 µs; we take it at the
//!    arrival instant, which differs only when another signal starts within those 4 µs.
//! 2. A PPDU the PHY cannot decode (a mode of another standard, wider than the channel, more
//!    streams than `MaxSupportedRxSpatialStreams`) keeps the PHY in RX (busy) and is dropped at
//!    its end (`UNSUPPORTED_SETTINGS`).
//! 3. At the end, the PHY header succeeds with the error model's probability over its chunks at
//!    the header mode, the payload likewise at the PPDU's mode; one uniform draw decides
//!    (`L_SIG_FAILURE` or `PAYLOAD_DECODE_ERROR` on failure).
//!
//! A signal arriving during a reception: if it is stronger and the current PPDU is still in its
//! 4 µs detection window, the PHY switches to it (`PREAMBLE_DETECTION_PACKET_SWITCH`, as
//! ns-3); if a `FrameCaptureModel`
//! (`ns3::SimpleFrameCaptureModel`) is set and the new signal is `Margin` dB stronger within
//! `CaptureWindow` of the current start, the PHY switches too (`FRAME_CAPTURE_PACKET_SWITCH`);
//! otherwise the new signal is interference (`RXING`). Arrivals while transmitting are dropped
//! (`TXING`); transmitting aborts a reception (`RECEPTION_ABORTED_BY_TX`).

use super::channel::{self, RxArrival, RxParams, TxSignal, WifiEndpoint};
use super::error_rate::{ErrorRateModel, TxParams};
use super::interference::{
    dbm_to_w, ratio_to_db, w_to_dbm, window_success, InterferenceHelper, SignalId, SinrChunk,
};
use super::mode::{check_mode, mode_allowed, ModulationClass, WifiMode};
use super::standard::{OperatingChannel, WifiPhyBand, WifiPhyStandard, WifiStandard};
use super::timing::{header_mode, ppdu_duration, preamble_and_header, TxVector};
use crate::network::Packet;
use iodsim_core::attribute::{AttrType, AttrValue, CustomKind, CustomValue, SetCtx, Unit};
use iodsim_core::random::RandomVariable;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    impl_custom_value, register_type, AttrKind, EventId, InitError, Object, ObjectId, ObjectType, Simulation,
    Time, TracedCallback,
};
use std::fmt;
use std::rc::Rc;
use std::str::FromStr;

/// What a PHY puts on the channel: the PSDU and how it is sent.
#[derive(Clone, Debug)]
pub struct WifiPpdu {
    /// The MPDU (MAC header, body, FCS).
    pub psdu: Packet,
    /// How it is sent (a receiver decodes it if its own standard allows the mode: the channel
    /// delivers only to PHYs on the sender's channel number).
    pub tx: TxVector,
}

/// Why a PHY dropped a signal (ns-3 `WifiPhyRxfailureReason`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhyDropReason {
    /// The PHY was transmitting.
    Txing,
    /// The PHY was receiving another PPDU.
    Rxing,
    /// The preamble was too weak to be detected.
    PreambleDetectFailure,
    /// The PPDU uses a mode, width or stream count the PHY does not support.
    UnsupportedSettings,
    /// The PHY header was not received.
    LSigFailure,
    /// The payload was not received.
    PayloadDecodeError,
    /// The PHY switched to a PPDU stronger by the frame capture model's margin.
    FrameCapturePacketSwitch,
    /// The PHY switched to a stronger PPDU arriving within the preamble detection window.
    PreambleDetectionPacketSwitch,
    /// A transmission started during the reception.
    ReceptionAbortedByTx,
}

impl fmt::Display for PhyDropReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PhyDropReason::Txing => "TXING",
            PhyDropReason::Rxing => "RXING",
            PhyDropReason::PreambleDetectFailure => "PREAMBLE_DETECT_FAILURE",
            PhyDropReason::UnsupportedSettings => "UNSUPPORTED_SETTINGS",
            PhyDropReason::LSigFailure => "L_SIG_FAILURE",
            PhyDropReason::PayloadDecodeError => "PAYLOAD_DECODE_ERROR",
            PhyDropReason::FrameCapturePacketSwitch => "FRAME_CAPTURE_PACKET_SWITCH",
            PhyDropReason::PreambleDetectionPacketSwitch => "PREAMBLE_DETECTION_PACKET_SWITCH",
            PhyDropReason::ReceptionAbortedByTx => "RECEPTION_ABORTED_BY_TX",
        })
    }
}

/// The argument of `MonitorSnifferRx` / `MonitorSnifferTx` (ns-3 passes the packet, channel
/// frequency, TX vector and, for receptions, signal and noise power).
#[derive(Clone, Debug)]
pub struct MonitorInfo {
    /// The PSDU.
    pub packet: Packet,
    /// Channel frequency (MHz).
    pub frequency_mhz: u16,
    /// How it was sent.
    pub tx: TxVector,
    /// Signal power at the receiver (dBm); `None` for transmissions.
    pub signal_dbm: Option<f64>,
    /// Noise plus interference power during the frame's first chunk (dBm); `None` for
    /// transmissions.
    pub noise_dbm: Option<f64>,
}

/// A successfully received PSDU, as handed to the MAC.
#[derive(Clone, Debug)]
pub struct RxOk {
    /// The PSDU.
    pub psdu: Packet,
    /// How it was sent.
    pub tx: TxVector,
    /// Its SNR (linear, signal over noise and the mean interference).
    pub snr: f64,
    /// Received power (dBm).
    pub rx_power_dbm: f64,
}

/// What the PHY tells its MAC.
#[derive(Clone, Debug)]
pub enum PhyEvent {
    /// The medium is busy (transmitting, receiving, or energy above `CcaEdThreshold`) from
    /// `from` (now, or the end of the preamble detection window of a signal that has just
    /// arrived) until `until`, as far as now known.
    MediumBusy {
        /// When the MAC senses it busy.
        from: Time,
        /// When it will be idle.
        until: Time,
    },
    /// A PSDU was received.
    RxOk(RxOk),
    /// A PPDU whose payload was not received (the MAC waits EIFS after it; a PHY header that
    /// fails does not cause EIFS, as in ns-3).
    RxFailed,
}

/// Who hears a PHY's events: `on_event(sim, target, event)`, called after the PHY has finished
/// its own work (so the listener may call the PHY back).
#[derive(Clone, Copy, Debug)]
pub struct PhyListener {
    /// The listening object (the MAC).
    pub target: ObjectId,
    /// What to call.
    pub on_event: fn(&mut Simulation, ObjectId, PhyEvent),
}

/// The PHY's `ChannelSettings` (ns-3 `"{number, width, band, primary20}"`): zeros and
/// `BAND_UNSPECIFIED` take the standard's defaults.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ChannelSettings {
    /// Channel number, 0 = the first channel of the width in the band.
    pub number: u8,
    /// Width (MHz), 0 = the standard's default.
    pub width_mhz: u16,
    /// Band, `None` = the standard's band.
    pub band: Option<WifiPhyBand>,
    /// Index of the primary 20 MHz channel.
    pub primary20: u8,
}

/// The band of `ChannelSettings` that means "the standard's".
const UNSPECIFIED_BAND: &str = "BAND_UNSPECIFIED";

impl fmt::Display for ChannelSettings {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let band = self.band.map_or(UNSPECIFIED_BAND, WifiPhyBand::settings_name);
        write!(f, "{{{}, {}, {band}, {}}}", self.number, self.width_mhz, self.primary20)
    }
}

impl FromStr for ChannelSettings {
    type Err = String;
    fn from_str(s: &str) -> Result<ChannelSettings, String> {
        let bad = || {
            format!("\"{s}\" is not channel settings; expected \"{{number, width, band, primary20}}\" such as \"{{36, 20, BAND_5GHZ, 0}}\"")
        };
        let inner = s.trim().strip_prefix('{').and_then(|t| t.strip_suffix('}')).ok_or_else(bad)?;
        let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
        if parts.len() != 4 {
            return Err(bad());
        }
        let band = match parts[2] {
            UNSPECIFIED_BAND => None,
            name => {
                Some(WifiPhyBand::ALL.into_iter().find(|b| b.settings_name() == name).ok_or_else(|| {
                    let names: Vec<&str> = WifiPhyBand::ALL.iter().map(|b| b.settings_name()).collect();
                    format!(
                        "unknown band \"{name}\" in channel settings; expected {UNSPECIFIED_BAND}, {}",
                        names.join(", ")
                    )
                })?)
            }
        };
        Ok(ChannelSettings {
            number: parts[0].parse().map_err(|_| bad())?,
            width_mhz: parts[1].parse().map_err(|_| bad())?,
            band,
            primary20: parts[3].parse().map_err(|_| bad())?,
        })
    }
}

impl_custom_value!(ChannelSettings);

/// The attribute kind of [`ChannelSettings`].
pub struct ChannelSettingsKind;

impl CustomKind for ChannelSettingsKind {
    fn name(&self) -> &'static str {
        "ChannelSettings"
    }
    fn expected(&self) -> String {
        "channel settings \"{number, width, band, primary20}\" such as \"{36, 20, BAND_5GHZ, 0}\"".into()
    }
    fn parse_str(&self, s: &str) -> Result<Box<dyn CustomValue>, String> {
        Ok(Box::new(s.parse::<ChannelSettings>()?))
    }
    fn from_json(&self, v: &serde_json::Value) -> Result<Box<dyn CustomValue>, String> {
        v.as_str().ok_or_else(|| self.expected()).and_then(|s| self.parse_str(s))
    }
    fn accepts(&self, v: &dyn CustomValue) -> bool {
        v.downcast_ref::<ChannelSettings>().is_some()
    }
}

static CHANNEL_SETTINGS: ChannelSettingsKind = ChannelSettingsKind;

impl AttrType for ChannelSettings {
    fn to_value(&self) -> AttrValue {
        AttrValue::Custom(Box::new(*self))
    }
    fn from_value(v: AttrValue, _: &mut SetCtx<'_>) -> Option<Self> {
        match v {
            AttrValue::Custom(c) => c.downcast_ref::<ChannelSettings>().copied(),
            _ => None,
        }
    }
}

/// `ns3::ThresholdPreambleDetectionModel`: a preamble is detected when its SNR and power reach
/// the thresholds.
#[derive(Debug, Clone, Copy)]
pub struct ThresholdPreambleDetectionModel {
    threshold_db: f64,
    minimum_rssi_dbm: f64,
}

impl Default for ThresholdPreambleDetectionModel {
    fn default() -> Self {
        ThresholdPreambleDetectionModel { threshold_db: 4.0, minimum_rssi_dbm: -82.0 }
    }
}

impl Object for ThresholdPreambleDetectionModel {}

impl ObjectType for ThresholdPreambleDetectionModel {
    const NAME: &'static str = "ns3::ThresholdPreambleDetectionModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Detects a preamble whose SNR reaches Threshold and whose power reaches MinimumRssi.")
            .group("Wifi")
            .attr(
                "Threshold",
                "Minimum SNR of a detected preamble.",
                AttrKind::double(Unit::Db),
                4.0,
                |m| m.threshold_db,
                |m, v| m.threshold_db = v,
            )
            .attr(
                "MinimumRssi",
                "Minimum power of a detected preamble.",
                AttrKind::double(Unit::Dbm),
                -82.0,
                |m| m.minimum_rssi_dbm,
                |m, v| m.minimum_rssi_dbm = v,
            )
    }
}
register_type!(ThresholdPreambleDetectionModel);

impl ThresholdPreambleDetectionModel {
    /// Whether a preamble of SNR `snr_db` at `rssi_dbm` is detected.
    pub fn detects(&self, snr_db: f64, rssi_dbm: f64) -> bool {
        snr_db >= self.threshold_db && rssi_dbm >= self.minimum_rssi_dbm
    }
}

/// `ns3::SimpleFrameCaptureModel`: switch to a new PPDU that is `Margin` dB stronger and arrives
/// within `CaptureWindow` of the current one's start.
#[derive(Debug, Clone, Copy)]
pub struct SimpleFrameCaptureModel {
    margin_db: f64,
    window: Time,
}

impl Default for SimpleFrameCaptureModel {
    fn default() -> Self {
        SimpleFrameCaptureModel { margin_db: 5.0, window: Time::from_micros(16) }
    }
}

impl Object for SimpleFrameCaptureModel {}

impl ObjectType for SimpleFrameCaptureModel {
    const NAME: &'static str = "ns3::SimpleFrameCaptureModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Switches to a new PPDU that is Margin dB stronger within CaptureWindow.")
            .group("Wifi")
            .attr(
                "Margin",
                "How much stronger the new PPDU must be.",
                AttrKind::double(Unit::Db),
                5.0,
                |m| m.margin_db,
                |m, v| m.margin_db = v,
            )
            .attr_text(
                "CaptureWindow",
                "How long after the current start a capture can happen.",
                AttrKind::time().min(0.0),
                "16us",
                |m| m.window,
                |m, v| m.window = v,
            )
    }
}
register_type!(SimpleFrameCaptureModel);

/// The last chunk success rates computed, by (TX parameters, SINR, bits): a static link sends
/// the same frames at the same SINR again and again, and the error model is the costliest part
/// of a reception. Direct-mapped; a slot holds the whole key, so a hit is always the value the
/// model would compute.
#[derive(Debug, Default)]
struct ChunkMemo {
    slots: Vec<Option<(TxParams, u64, u64, f64)>>,
}

impl ChunkMemo {
    const SLOTS: usize = 256;

    fn get_or(&mut self, params: TxParams, sinr: f64, nbits: u64, compute: impl FnOnce() -> f64) -> f64 {
        if self.slots.is_empty() {
            self.slots = vec![None; Self::SLOTS];
        }
        let bits = sinr.to_bits();
        let rate = u64::from(params.width_mhz) << 48 ^ u64::from(params.gi_ns) << 32 ^ u64::from(params.nss);
        let h = (bits ^ nbits.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ rate).wrapping_mul(0xff51_afd7_ed55_8ccd);
        let slot = (h >> 56) as usize % Self::SLOTS;
        if let Some((p, b, n, v)) = self.slots[slot] {
            if p == params && b == bits && n == nbits {
                return v;
            }
        }
        let v = compute();
        self.slots[slot] = Some((params, bits, nbits, v));
        v
    }
}

/// The reception the PHY is locked on to.
#[derive(Clone, Debug)]
struct Reception {
    signal: SignalId,
    ppdu: Rc<WifiPpdu>,
    rx_power_dbm: f64,
    start: Time,
    end: Time,
    decodable: bool,
    end_event: EventId,
}

/// The YANS Wi-Fi PHY.
#[derive(Debug)]
pub struct YansWifiPhy {
    // Attributes.
    tx_power_start: f64,
    tx_power_end: f64,
    tx_power_levels: u8,
    tx_gain: f64,
    rx_gain: f64,
    rx_sensitivity: f64,
    cca_ed_threshold: f64,
    cca_sensitivity: f64,
    /// The two thresholds in watts (set with them; read for every busy check).
    cca_ed_w: f64,
    cca_sensitivity_w: f64,
    antennas: u8,
    max_tx_streams: u8,
    max_rx_streams: u8,
    channel_settings: ChannelSettings,
    short_gi: bool,
    preamble_detection: Option<ObjectId>,
    frame_capture: Option<ObjectId>,
    error_rate_model: Option<ObjectId>,
    draw: Option<RandomVariable>,
    // Configuration from the helper.
    standard: WifiPhyStandard,
    operating: Option<OperatingChannel>,
    channel: Option<ObjectId>,
    mobility: Option<ObjectId>,
    node: Option<ObjectId>,
    device: Option<ObjectId>,
    listener: Option<PhyListener>,
    // State.
    interference: InterferenceHelper,
    tx_end: Time,
    rx: Option<Reception>,
    notified_busy_until: Time,
    /// Reused buffers of the SINR chunk computation (cut instants, chunks).
    scratch: (Vec<Time>, Vec<SinrChunk>),
    /// Recent chunk success rates.
    memo: ChunkMemo,
    // Traces.
    phy_tx_begin: TracedCallback<(Packet, f64)>,
    phy_rx_begin: TracedCallback<(Packet, f64)>,
    phy_rx_end: TracedCallback<Packet>,
    phy_rx_drop: TracedCallback<(Packet, PhyDropReason)>,
    monitor_rx: TracedCallback<MonitorInfo>,
    monitor_tx: TracedCallback<MonitorInfo>,
}

impl Default for YansWifiPhy {
    fn default() -> Self {
        YansWifiPhy {
            tx_power_start: 16.0206,
            tx_power_end: 16.0206,
            tx_power_levels: 1,
            tx_gain: 0.0,
            rx_gain: 0.0,
            rx_sensitivity: -101.0,
            cca_ed_threshold: -62.0,
            cca_sensitivity: -82.0,
            cca_ed_w: dbm_to_w(-62.0),
            cca_sensitivity_w: dbm_to_w(-82.0),
            antennas: 1,
            max_tx_streams: 1,
            max_rx_streams: 1,
            channel_settings: ChannelSettings::default(),
            short_gi: false,
            preamble_detection: None,
            frame_capture: None,
            error_rate_model: None,
            draw: None,
            standard: WifiPhyStandard::with_default_band(WifiStandard::A),
            operating: None,
            channel: None,
            mobility: None,
            node: None,
            device: None,
            listener: None,
            interference: InterferenceHelper::new(20e6),
            tx_end: Time::ZERO,
            rx: None,
            notified_busy_until: Time::ZERO,
            scratch: (Vec::new(), Vec::new()),
            memo: ChunkMemo::default(),
            phy_tx_begin: TracedCallback::default(),
            phy_rx_begin: TracedCallback::default(),
            phy_rx_end: TracedCallback::default(),
            phy_rx_drop: TracedCallback::default(),
            monitor_rx: TracedCallback::default(),
            monitor_tx: TracedCallback::default(),
        }
    }
}

impl Object for YansWifiPhy {
    /// Pushes the receive side to the channel again: `RxGain`, `RxSensitivity` or the channel
    /// may have been set by a config path since installation.
    fn initialize(&mut self, me: ObjectId, sim: &mut Simulation) -> Result<(), InitError> {
        if let Some(channel) = self.channel {
            let params = self.rx_params();
            if let Ok(ch) = sim.get_mut::<channel::YansWifiChannel>(channel) {
                ch.set_rx_params(channel, me, params).map_err(|e| InitError {
                    type_name: Self::NAME,
                    object: me,
                    reason: e.to_string(),
                })?;
            }
        }
        Ok(())
    }
}

impl ObjectType for YansWifiPhy {
    const NAME: &'static str = "ns3::YansWifiPhy";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        let dbm = || AttrKind::double(Unit::Dbm);
        let db = || AttrKind::double(Unit::Db);
        t.help("The 802.11 PHY of the YANS model: states, preamble detection, capture, SINR and error model.")
            .group("Wifi")
            .alias("ns3::WifiPhy")
            .attr(
                "TxPowerStart",
                "Minimum available transmission level.",
                dbm().min(-150.0),
                16.0206,
                |p| p.tx_power_start,
                |p, v| p.tx_power_start = v,
            )
            .attr(
                "TxPowerEnd",
                "Maximum available transmission level.",
                dbm().min(-150.0),
                16.0206,
                |p| p.tx_power_end,
                |p, v| p.tx_power_end = v,
            )
            .attr(
                "TxPowerLevels",
                "Number of transmission power levels between TxPowerStart and TxPowerEnd.",
                AttrKind::uint8(Unit::Dimensionless).min(1.0),
                1u8,
                |p| p.tx_power_levels,
                |p, v| p.tx_power_levels = v,
            )
            .attr("TxGain", "Transmission gain.", db(), 0.0, |p| p.tx_gain, |p, v| p.tx_gain = v)
            .attr("RxGain", "Reception gain.", db(), 0.0, |p| p.rx_gain, |p, v| p.rx_gain = v)
            .attr(
                "RxSensitivity",
                "Weakest signal (20 MHz) that has any effect on the PHY.",
                dbm(),
                -101.0,
                |p| p.rx_sensitivity,
                |p, v| p.rx_sensitivity = v,
            )
            .attr(
                "CcaEdThreshold",
                "Energy of other signals above which the medium is busy.",
                dbm(),
                -62.0,
                |p| p.cca_ed_threshold,
                |p, v| (p.cca_ed_threshold, p.cca_ed_w) = (v, dbm_to_w(v)),
            )
            .attr(
                "CcaSensitivity",
                "Power of a received PPDU above which the medium is busy.",
                dbm(),
                -82.0,
                |p| p.cca_sensitivity,
                |p, v| (p.cca_sensitivity, p.cca_sensitivity_w) = (v, dbm_to_w(v)),
            )
            .attr(
                "RxNoiseFigure",
                "Noise figure of the receiver.",
                db().min(0.0),
                7.0,
                |p| p.interference.noise_figure_db(),
                |p, v| p.interference.set_noise_figure_db(v),
            )
            .attr(
                "Antennas",
                "Number of antennas.",
                AttrKind::uint8(Unit::Dimensionless).min(1.0).max(8.0),
                1u8,
                |p| p.antennas,
                |p, v| p.antennas = v,
            )
            .attr(
                "MaxSupportedTxSpatialStreams",
                "Spatial streams the PHY can send.",
                AttrKind::uint8(Unit::Dimensionless).min(1.0).max(8.0),
                1u8,
                |p| p.max_tx_streams,
                |p, v| p.max_tx_streams = v,
            )
            .attr(
                "MaxSupportedRxSpatialStreams",
                "Spatial streams the PHY can receive.",
                AttrKind::uint8(Unit::Dimensionless).min(1.0).max(8.0),
                1u8,
                |p| p.max_rx_streams,
                |p, v| p.max_rx_streams = v,
            )
            .attr(
                "ChannelSettings",
                "Operating channel: {number, width, band, primary20}; zeros take the standard's defaults.",
                AttrKind::Custom(&CHANNEL_SETTINGS),
                ChannelSettings::default(),
                |p| p.channel_settings,
                |p, v| p.channel_settings = v,
            )
            .attr(
                "ShortGuardInterval",
                "Send HT/VHT frames with the 400 ns guard interval.",
                AttrKind::Bool,
                false,
                |p| p.short_gi,
                |p, v| p.short_gi = v,
            )
            .attr_read_only(
                "Frequency",
                "Centre frequency of the operating channel (MHz).",
                AttrKind::uint16(Unit::Dimensionless),
                |p| p.frequency_mhz(),
            )
            .attr_read_only(
                "ChannelWidth",
                "Width of the operating channel (MHz).",
                AttrKind::uint16(Unit::Dimensionless),
                |p| p.width_mhz(),
            )
            .attr_read_only(
                "ChannelNumber",
                "Number of the operating channel.",
                AttrKind::uint8(Unit::Dimensionless),
                |p| p.operating.map_or(0, |o| o.number),
            )
            .pointer(
                "PreambleDetectionModel",
                "Decides which preambles are detected (none: all are).",
                "ns3::ThresholdPreambleDetectionModel",
                |p| p.preamble_detection,
                |p, v| p.preamble_detection = v,
            )
            .pointer(
                "FrameCaptureModel",
                "Decides when to switch to a stronger PPDU (none: never after detection).",
                "ns3::SimpleFrameCaptureModel",
                |p| p.frame_capture,
                |p, v| p.frame_capture = v,
            )
            .pointer(
                "ErrorRateModel",
                "The error-rate model of received chunks.",
                "ns3::ErrorRateModel",
                |p| p.error_rate_model,
                |p, v| p.error_rate_model = v,
            )
            .pointer(
                "Channel",
                "The channel the PHY is attached to.",
                "ns3::YansWifiChannel",
                |p| p.channel,
                |p, v| p.channel = v,
            )
            .attr_text(
                "ErrorDraw",
                "Uniform draws deciding each reception.",
                AttrKind::Random,
                "ns3::UniformRandomVariable[Min=0.0|Max=1.0]",
                |p| p.draw.clone().expect("set at construction"),
                |p, v| p.draw = Some(v),
            )
            .trace("PhyTxBegin", "A PPDU started (packet, power in W).", |p| &mut p.phy_tx_begin)
            .trace("PhyRxBegin", "The PHY locked on to a PPDU (packet, received power in W).", |p| {
                &mut p.phy_rx_begin
            })
            .trace("PhyRxEnd", "A PSDU was received.", |p| &mut p.phy_rx_end)
            .trace("PhyRxDrop", "A signal was dropped (packet, reason).", |p| &mut p.phy_rx_drop)
            .trace(
                "MonitorSnifferRx",
                "A PSDU was received, with frequency, TX vector, signal and noise (dBm).",
                |p| &mut p.monitor_rx,
            )
            .trace("MonitorSnifferTx", "A PSDU was sent, with frequency and TX vector.", |p| {
                &mut p.monitor_tx
            })
    }
}
register_type!(YansWifiPhy);

/// Why a PHY could not be configured or used.
#[derive(Clone, Debug, PartialEq)]
pub enum WifiPhyError {
    /// The channel settings do not exist for the standard.
    Channel(String),
    /// The mode cannot be sent by this PHY.
    Mode(String),
    /// The channel refused (not attached, no models, a link that cannot be evaluated).
    Medium(String),
    /// The transmit power levels or the antenna configuration are inconsistent.
    Power(String),
}

impl fmt::Display for WifiPhyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WifiPhyError::Channel(s)
            | WifiPhyError::Mode(s)
            | WifiPhyError::Medium(s)
            | WifiPhyError::Power(s) => f.write_str(s),
        }
    }
}

impl std::error::Error for WifiPhyError {}

impl YansWifiPhy {
    /// The noise floor a PPDU sent with `tx` is measured against: over the narrower of the
    /// PPDU and the channel (ns-3's measurement channel width), so a non-HT PPDU on a 40 MHz
    /// channel is measured over its 20 MHz.
    fn noise_for(&self, tx: &TxVector) -> f64 {
        let width_hz = (f64::from(tx.rate_width_mhz()) * 1e6).min(self.interference.channel_width_hz());
        self.interference.noise_floor_over_w(width_hz)
    }

    /// The standard the PHY was configured for.
    pub fn standard(&self) -> WifiPhyStandard {
        self.standard
    }
    /// The operating channel (after [`configure`]).
    pub fn operating_channel(&self) -> Option<OperatingChannel> {
        self.operating
    }
    /// Centre frequency (MHz; 0 before configuration).
    pub fn frequency_mhz(&self) -> u16 {
        self.operating.map_or(0, |o| o.frequency_mhz)
    }
    /// Channel width (MHz; 0 before configuration).
    pub fn width_mhz(&self) -> u16 {
        self.operating.map_or(0, |o| o.width_mhz)
    }
    /// The band.
    pub fn band(&self) -> WifiPhyBand {
        self.operating.map_or(self.standard.band(), |o| o.band)
    }
    /// Whether the HT/VHT short guard interval is used.
    pub fn short_guard_interval(&self) -> bool {
        self.short_gi
    }
    /// Spatial streams the PHY sends.
    pub fn max_tx_streams(&self) -> u8 {
        self.max_tx_streams
    }
    /// The channel the PHY is attached to.
    pub fn channel(&self) -> Option<ObjectId> {
        self.channel
    }
    /// The signals the PHY hears.
    pub fn interference(&self) -> &InterferenceHelper {
        &self.interference
    }
    /// Connects the MAC.
    pub fn set_listener(&mut self, listener: PhyListener) {
        self.listener = Some(listener);
    }
    /// The error-rate model (none: NIST).
    pub fn error_rate_model(&self) -> Option<ObjectId> {
        self.error_rate_model
    }

    /// Gives the PHY the models of ns-3's `YansWifiPhyHelper` where none is set: threshold
    /// preamble detection and the error-rate model.
    pub fn set_default_models(&mut self, preamble_detection: ObjectId, error_rate_model: ObjectId) {
        self.preamble_detection.get_or_insert(preamble_detection);
        self.error_rate_model.get_or_insert(error_rate_model);
    }
    /// Records the node, device and mobility model the PHY belongs to.
    pub fn set_owner(&mut self, node: Option<ObjectId>, device: Option<ObjectId>, mobility: ObjectId) {
        self.node = node;
        self.device = device;
        self.mobility = Some(mobility);
    }

    /// Transmit power (dBm) at `level`: evenly spaced from `TxPowerStart` to `TxPowerEnd`.
    pub fn tx_power_dbm(&self, level: u8) -> f64 {
        if self.tx_power_levels <= 1 {
            return self.tx_power_start;
        }
        let step = (self.tx_power_end - self.tx_power_start) / f64::from(self.tx_power_levels - 1);
        self.tx_power_start + step * f64::from(level.min(self.tx_power_levels - 1))
    }

    fn rx_params(&self) -> RxParams {
        RxParams {
            channel_number: self.operating.map_or(0, |o| u16::from(o.number)),
            rx_gain_db: self.rx_gain,
            rx_sensitivity_dbm: self.rx_sensitivity,
        }
    }

    /// The instant the medium will be idle, as now known (`now` if idle): the end of our
    /// transmission, of the PPDU we are locked on to, of every other PPDU on the air at or above
    /// `CcaSensitivity` (carrier sense: a valid PPDU that strong keeps the medium busy even when
    /// the PHY is not receiving it), and of energy above `CcaEdThreshold`.
    pub fn busy_until(&self, now: Time) -> Time {
        let mut t = now.max(self.tx_end);
        if let Some(rx) = &self.rx {
            t = t.max(rx.end);
        }
        let sensitivity_w = self.cca_sensitivity_w;
        for s in self.interference.signals().iter().filter(|s| s.is_on_at(now) && s.power_w >= sensitivity_w)
        {
            t = t.max(s.end);
        }
        if let Some(u) = self.interference.busy_until_w(now, self.cca_ed_w) {
            t = t.max(u);
        }
        t
    }

    /// The end of the reception in progress, if any.
    pub fn receiving_until(&self) -> Option<Time> {
        self.rx.as_ref().map(|r| r.end)
    }

    /// Whether a PPDU sent by `sender` with `tx` can be decoded here.
    fn can_decode(&self, ppdu: &WifiPpdu) -> bool {
        let tx = &ppdu.tx;
        let width_ok = match tx.mode.modulation_class() {
            ModulationClass::Dsss | ModulationClass::HrDsss => true,
            _ => tx.width_mhz <= self.width_mhz().max(20),
        };
        mode_allowed(tx.mode, self.standard.standard(), self.standard.band())
            && width_ok
            && tx.nss <= self.max_rx_streams
    }

    fn detected(&self, sim: &Simulation, sinr_db: f64, rx_dbm: f64) -> bool {
        match self.preamble_detection.and_then(|m| sim.get::<ThresholdPreambleDetectionModel>(m).ok()) {
            Some(model) => model.detects(sinr_db, rx_dbm),
            None => true,
        }
    }
}

/// Configures `phy` for `standard`: resolves the operating channel from its `ChannelSettings`
/// (ns-3 `WifiPhy::ConfigureStandard` with the default channel of the band), sets the noise
/// bandwidth, and attaches it to `channel` with the given owner.
pub fn configure(
    sim: &mut Simulation,
    phy: ObjectId,
    standard: WifiPhyStandard,
    channel: ObjectId,
) -> Result<OperatingChannel, WifiPhyError> {
    let p = sim.get_mut::<YansWifiPhy>(phy).map_err(|e| WifiPhyError::Medium(e.to_string()))?;
    if p.max_tx_streams > p.antennas || p.max_rx_streams > p.antennas {
        return Err(WifiPhyError::Power(format!(
            "MaxSupportedTxSpatialStreams ({}) and MaxSupportedRxSpatialStreams ({}) cannot exceed Antennas ({})",
            p.max_tx_streams, p.max_rx_streams, p.antennas
        )));
    }
    if p.tx_power_end < p.tx_power_start {
        return Err(WifiPhyError::Power(format!(
            "TxPowerEnd ({} dBm) is below TxPowerStart ({} dBm); the power levels run from TxPowerStart up to TxPowerEnd",
            p.tx_power_end, p.tx_power_start
        )));
    }
    let s = p.channel_settings;
    let band = s.band.unwrap_or(standard.band());
    let standard =
        WifiPhyStandard::new(standard.standard(), band).map_err(|e| WifiPhyError::Channel(e.to_string()))?;
    let width = if s.width_mhz == 0 { standard.default_width_mhz() } else { s.width_mhz };
    let widths = standard.standard().channel_widths();
    if !widths.contains(&width) {
        let accepted: Vec<String> = widths.iter().map(u16::to_string).collect();
        return Err(WifiPhyError::Channel(format!(
            "ChannelSettings {s}: {standard} has no {width} MHz channels; it uses {} MHz",
            accepted.join(", ")
        )));
    }
    let operating = if s.number == 0 {
        OperatingChannel::first(band, width)
    } else {
        band.channel_frequency_mhz(s.number)
            .filter(|_| super::standard::channel_width_valid(band, s.number, width))
            .map(|frequency_mhz| OperatingChannel { number: s.number, frequency_mhz, width_mhz: width, band })
    }
    .ok_or_else(|| {
        WifiPhyError::Channel(format!(
            "ChannelSettings {s} name no {width} MHz channel in the {} band of {standard}",
            band.label()
        ))
    })?;
    p.standard = standard;
    p.operating = Some(operating);
    // DSSS occupies 22 MHz but its noise is measured over the 20 MHz channel, as ns-3 does;
    // 802.11p's 10 and 5 MHz channels over their own width.
    let noise_width_mhz = if operating.width_mhz == 22 { 20 } else { operating.width_mhz };
    p.interference.set_channel_width_hz(f64::from(noise_width_mhz) * 1e6);
    p.channel = Some(channel);
    let endpoint = WifiEndpoint {
        phy,
        mobility: p
            .mobility
            .ok_or_else(|| WifiPhyError::Medium("the PHY's node has no mobility model".into()))?,
        node: p.node,
        device: p.device,
        rx: p.rx_params(),
        deliver: receive,
    };
    channel::attach(sim, channel, endpoint).map_err(|e| WifiPhyError::Medium(e.to_string()))?;
    Ok(operating)
}

fn notify(sim: &mut Simulation, listener: Option<PhyListener>, event: PhyEvent) {
    if let Some(l) = listener {
        (l.on_event)(sim, l.target, event);
    }
}

/// Tells the MAC how long the medium is busy if that is later than it was last told; `from` is
/// when it learns of it (the end of a preamble detection window for a signal reaching an idle
/// medium, else now).
fn notify_busy(sim: &mut Simulation, phy: ObjectId, from: Time) {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<YansWifiPhy>(phy) else { return };
    let until = p.busy_until(now);
    if until > now && until > p.notified_busy_until {
        p.notified_busy_until = until;
        let listener = p.listener;
        notify(sim, listener, PhyEvent::MediumBusy { from: from.min(until), until });
    }
}

/// Sends `psdu` with `tx` (ns-3 `WifiPhy::Send`); returns the PPDU's duration. A reception in
/// progress is aborted.
pub fn send(sim: &mut Simulation, phy: ObjectId, psdu: Packet, tx: TxVector) -> Result<Time, WifiPhyError> {
    let now = sim.now();
    let p = sim.get_mut::<YansWifiPhy>(phy).map_err(|e| WifiPhyError::Medium(e.to_string()))?;
    check_mode(tx.mode, &p.standard).map_err(WifiPhyError::Mode)?;
    let band = p.band();
    let duration = ppdu_duration(psdu.len(), &tx, band).ok_or_else(|| {
        WifiPhyError::Mode(format!(
            "mode {} does not exist on {} MHz with {} streams",
            tx.mode, tx.width_mhz, tx.nss
        ))
    })?;
    let channel =
        p.channel.ok_or_else(|| WifiPhyError::Medium("the PHY is not attached to a channel".into()))?;
    if let Some(rx) = p.rx.take() {
        let ev = rx.end_event;
        p.phy_rx_drop.fire(now, &(rx.ppdu.psdu.clone(), PhyDropReason::ReceptionAbortedByTx));
        sim.cancel(ev);
    }
    let p = sim.get_mut::<YansWifiPhy>(phy).expect("looked up above");
    let power_dbm = p.tx_power_dbm(tx.power_level);
    p.tx_end = now + duration;
    let frequency_mhz = p.frequency_mhz();
    p.phy_tx_begin.fire_with(now, || (psdu.clone(), dbm_to_w(power_dbm)));
    p.monitor_tx.fire_with(now, || MonitorInfo {
        packet: psdu.clone(),
        frequency_mhz,
        tx,
        signal_dbm: None,
        noise_dbm: None,
    });
    let device = p.device;
    device_traces(sim, device, now, &psdu, DeviceEvent::Tx);
    let p = sim.get_mut::<YansWifiPhy>(phy).expect("looked up above");
    let ppdu = WifiPpdu { psdu, tx };
    let signal = TxSignal {
        tx_power_dbm: power_dbm,
        tx_gain_db: p.tx_gain,
        duration,
        width_hz: f64::from(tx.width_mhz) * 1e6,
        payload: Rc::new(ppdu),
    };
    channel::transmit(sim, channel, phy, signal).map_err(|e| WifiPhyError::Medium(e.to_string()))?;
    Ok(duration)
}

/// What the device-level traces of the `ns3::NetDevice` interface hear from the PHY.
#[derive(Clone, Copy)]
enum DeviceEvent {
    Tx,
    RxEnd,
    RxDrop,
}

/// Fires the device's `PhyTxBegin`, `PhyRxEnd`, `PhyRxDrop`, `Sniffer` and `PromiscSniffer`
/// with the PSDU (the same sources as on wired devices; the PHY has the richer ones).
fn device_traces(sim: &mut Simulation, device: Option<ObjectId>, now: Time, psdu: &Packet, e: DeviceEvent) {
    let Some(core) =
        device.and_then(|d| sim.get_as_mut::<dyn crate::link::NetDevice>(d).ok()).map(|d| d.core_mut())
    else {
        return;
    };
    match e {
        DeviceEvent::Tx => {
            core.phy_tx_begin.fire(now, psdu);
            core.sniffer.fire(now, psdu);
            core.promisc_sniffer.fire(now, psdu);
        }
        DeviceEvent::RxEnd => {
            core.phy_rx_end.fire(now, psdu);
            core.sniffer.fire(now, psdu);
            core.promisc_sniffer.fire(now, psdu);
        }
        DeviceEvent::RxDrop => core.rx_drop.fire(now, psdu),
    }
}

/// How long a PHY listens to a preamble before it decides whether it detected it (ns-3's
/// `PreambleDetectionDuration`): the MAC hears of a signal only then.
const PREAMBLE_DETECTION: Time = Time::from_micros(4);

/// The channel's delivery function: a signal reaches the PHY.
///
/// As in ns-3, a PHY decides at the end of a 4 µs detection window whether it detected a
/// preamble, on the SINR then: a signal arriving within the window of the reception in progress
/// either takes its place (when stronger) or counts against its SINR (two equally strong
/// frames arriving together are both lost, the collision of 802.11). The decision is made here,
/// at each arrival, with the signals known so far; only arrivals within the window can change
/// it. The medium turns busy for the MAC at the end of the window, not at the arrival: a
/// station whose backoff ends within those microseconds still transmits.
fn receive(sim: &mut Simulation, phy: ObjectId, arrival: RxArrival) {
    let now = sim.now();
    let Ok(ppdu) = arrival.payload.clone().downcast::<WifiPpdu>() else { return };
    let power_w = dbm_to_w(arrival.rx_power_dbm);
    let (capture, detection_ok) = {
        let Ok(p) = sim.get::<YansWifiPhy>(phy) else { return };
        let capture = p.frame_capture.and_then(|m| sim.get::<SimpleFrameCaptureModel>(m).ok().copied());
        let noise = p.noise_for(&ppdu.tx) + p.interference.power_at_w(now, None);
        let sinr_db = ratio_to_db(power_w / noise);
        (capture, p.detected(sim, sinr_db, arrival.rx_power_dbm))
    };
    let p = sim.get_mut::<YansWifiPhy>(phy).expect("looked up above");
    let was_idle = p.notified_busy_until <= now;
    let Ok(signal) = p.interference.add(now, now + arrival.duration, power_w) else {
        return;
    };
    let drop = |p: &mut YansWifiPhy, reason| p.phy_rx_drop.fire_with(now, || (ppdu.psdu.clone(), reason));
    if now < p.tx_end {
        drop(p, PhyDropReason::Txing);
    } else if let Some(cur) = &p.rx {
        let in_detection = now < cur.start + PREAMBLE_DETECTION;
        let stronger_in_detection = in_detection && arrival.rx_power_dbm > cur.rx_power_dbm;
        let captured = capture.is_some_and(|c| {
            now - cur.start <= c.window && arrival.rx_power_dbm >= cur.rx_power_dbm + c.margin_db
        });
        if stronger_in_detection || (captured && detection_ok) {
            let reason = if stronger_in_detection {
                PhyDropReason::PreambleDetectionPacketSwitch
            } else {
                PhyDropReason::FrameCapturePacketSwitch
            };
            let old = p.rx.take().expect("a reception");
            sim.cancel(old.end_event);
            let p = sim.get_mut::<YansWifiPhy>(phy).expect("looked up above");
            p.phy_rx_drop.fire_with(now, || (old.ppdu.psdu.clone(), reason));
            if detection_ok {
                start_reception(sim, phy, signal, ppdu, &arrival);
            } else {
                drop(p, PhyDropReason::PreambleDetectFailure);
            }
        } else if in_detection && !still_detected(sim, phy) {
            // The weaker or equal newcomer spoils the preamble being detected: neither is.
            let p = sim.get_mut::<YansWifiPhy>(phy).expect("looked up above");
            let old = p.rx.take().expect("a reception");
            sim.cancel(old.end_event);
            let p = sim.get_mut::<YansWifiPhy>(phy).expect("looked up above");
            p.phy_rx_drop.fire_with(now, || (old.ppdu.psdu.clone(), PhyDropReason::PreambleDetectFailure));
            drop(p, PhyDropReason::PreambleDetectFailure);
        } else {
            let p = sim.get_mut::<YansWifiPhy>(phy).expect("looked up above");
            drop(p, PhyDropReason::Rxing);
        }
    } else if detection_ok {
        start_reception(sim, phy, signal, ppdu, &arrival);
    } else {
        drop(p, PhyDropReason::PreambleDetectFailure);
    }
    // Nothing was on the air for the MAC: it learns of this signal when the window ends.
    let from = if was_idle { now + PREAMBLE_DETECTION } else { now };
    notify_busy(sim, phy, from);
}

/// Whether the reception in progress, still in its detection window, passes detection with the
/// signals now on the air.
fn still_detected(sim: &Simulation, phy: ObjectId) -> bool {
    let now = sim.now();
    let Ok(p) = sim.get::<YansWifiPhy>(phy) else { return false };
    let Some(cur) = &p.rx else { return false };
    let noise = p.noise_for(&cur.ppdu.tx) + p.interference.power_at_w(now, Some(cur.signal));
    let sinr_db = ratio_to_db(dbm_to_w(cur.rx_power_dbm) / noise);
    p.detected(sim, sinr_db, cur.rx_power_dbm)
}

fn start_reception(
    sim: &mut Simulation,
    phy: ObjectId,
    signal: SignalId,
    ppdu: Rc<WifiPpdu>,
    arrival: &RxArrival,
) {
    let now = sim.now();
    let end = now + arrival.duration;
    let end_event = sim.schedule_call(arrival.duration, end_reception, phy, 0).expect("a duration is >= 0");
    let p = sim.get_mut::<YansWifiPhy>(phy).expect("checked by the caller");
    let decodable = p.can_decode(&ppdu);
    let power_w = dbm_to_w(arrival.rx_power_dbm);
    p.phy_rx_begin.fire_with(now, || (ppdu.psdu.clone(), power_w));
    p.rx = Some(Reception {
        signal,
        ppdu,
        rx_power_dbm: arrival.rx_power_dbm,
        start: now,
        end,
        decodable,
        end_event,
    });
}

/// The probability that the header and the payload of `rx` were received, from the chunks of
/// constant SINR over the whole PPDU.
fn success_probability(
    sim: &Simulation,
    p: &YansWifiPhy,
    rx: &Reception,
    chunks: &[SinrChunk],
    memo: &mut ChunkMemo,
) -> (f64, f64) {
    let tx = &rx.ppdu.tx;
    let model = p.error_rate_model.and_then(|m| sim.get_as::<dyn ErrorRateModel>(m).ok());
    let (hmode, rates) = (header_mode(tx), chunk_rates(tx));
    let antennas = p.antennas;
    // The PHY header is one stream; the payload has the vector's.
    let chunk = |mode: WifiMode, rate: f64, streams: u8, memo: &mut ChunkMemo, sinr: f64, d: Time| -> f64 {
        let params = TxParams { mode, width_mhz: tx.width_mhz, gi_ns: tx.gi_ns, nss: tx.nss };
        let (sinr, nbits) = awgn_chunk(sinr, d, rate, streams, antennas);
        memo.get_or(params, sinr, nbits, || match model {
            Some(m) => m.chunk_success_rate(&params, sinr, nbits),
            None => super::error_rate::nist_success_rate(&params, sinr, nbits),
        })
    };
    let (training, header_len) = match tx.mode.modulation_class() {
        ModulationClass::Dsss | ModulationClass::HrDsss if tx.short_preamble => (72, 24),
        ModulationClass::Dsss | ModulationClass::HrDsss => (144, 48),
        ModulationClass::Ofdm => match tx.rate_width_mhz() {
            10 => (32, 8),
            5 => (64, 16),
            _ => (16, 4),
        },
        ModulationClass::ErpOfdm => (16, 4),
        ModulationClass::Ht | ModulationClass::Vht => (16, 12),
        ModulationClass::He => (16, 16),
    };
    let us = Time::from_micros;
    let header_from = rx.start + us(training);
    let header_to = (header_from + us(header_len)).min(rx.end);
    let payload_from = (rx.start + preamble_and_header(tx)).min(rx.end);
    let header =
        window_success(chunks, header_from, header_to, |sinr, d| chunk(hmode, rates.0, 1, memo, sinr, d));
    let payload = window_success(chunks, payload_from, rx.end, |sinr, d| {
        chunk(tx.mode, rates.1, tx.nss.max(1), memo, sinr, d)
    });
    (header, payload)
}

/// What the (AWGN) error model is asked about a chunk of `d` at `rate` bit/s with `streams`
/// spatial streams on `antennas` receive antennas, as ns-3's InterferenceHelper: the SINR with
/// the diversity gain `antennas / streams` when there are more antennas than streams, and the
/// bits (truncated) divided by the streams, so that a MIMO chunk errs as a SISO one.
fn awgn_chunk(sinr: f64, d: Time, rate: f64, streams: u8, antennas: u8) -> (f64, u64) {
    let gain = if antennas > streams { f64::from(antennas) / f64::from(streams) } else { 1.0 };
    (sinr * gain, (rate * d.as_secs_f64()) as u64 / u64::from(streams))
}

/// The bit rates (bit/s) of a PPDU's PHY header and payload: the header goes at its mode's own
/// rate (3 Mb/s for `OfdmRate3MbpsBW10MHz`), the payload at the vector's.
fn chunk_rates(tx: &TxVector) -> (f64, f64) {
    (header_mode(tx).nominal_data_rate() as f64, tx.data_rate().unwrap_or(1) as f64)
}

/// The end of a PPDU the PHY was locked on to: decide, trace, tell the MAC.
fn end_reception(sim: &mut Simulation, phy: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<YansWifiPhy>(phy) else { return };
    let Some(rx) = p.rx.clone() else { return };
    let (mut cuts, mut chunks) = std::mem::take(&mut p.scratch);
    let mut memo = std::mem::take(&mut p.memo);
    let p = sim.get::<YansWifiPhy>(phy).expect("looked up above");
    // A signal the interference helper no longer knows cannot be decoded (never expected).
    let noise_floor_w = p.noise_for(&rx.ppdu.tx);
    let known = p.interference.sinr_chunks_into(rx.signal, noise_floor_w, &mut cuts, &mut chunks).is_ok();
    let (header, payload) =
        if rx.decodable && known { success_probability(sim, p, &rx, &chunks, &mut memo) } else { (0.0, 0.0) };
    let p = sim.get_mut::<YansWifiPhy>(phy).expect("looked up above");
    p.memo = memo;
    p.rx = None;
    let u = p.draw.as_mut().map_or(0.5, RandomVariable::value);
    let listener = p.listener;
    let psdu = rx.ppdu.psdu.clone();
    let reason = if !rx.decodable {
        Some(PhyDropReason::UnsupportedSettings)
    } else if u >= header {
        Some(PhyDropReason::LSigFailure)
    } else if u >= header * payload {
        Some(PhyDropReason::PayloadDecodeError)
    } else {
        None
    };
    if let Some(reason) = reason {
        p.scratch = (cuts, chunks);
        let device = p.device;
        p.phy_rx_drop.fire(now, &(psdu.clone(), reason));
        device_traces(sim, device, now, &psdu, DeviceEvent::RxDrop);
        if reason == PhyDropReason::PayloadDecodeError {
            notify(sim, listener, PhyEvent::RxFailed);
        }
        notify_busy(sim, phy, now);
        return;
    }
    // SNR for the MAC and the sniffer: signal over the noise and the interference present when
    // the reception started (ns-3's CalculateNoiseInterferenceW), the first chunk's.
    let signal_w = dbm_to_w(rx.rx_power_dbm);
    let interference_at_start = chunks.first().map_or(0.0, |c| c.interference_w);
    p.scratch = (cuts, chunks);
    let noise_w = noise_floor_w + interference_at_start;
    let frequency_mhz = p.frequency_mhz();
    p.phy_rx_end.fire(now, &psdu);
    let tx = rx.ppdu.tx;
    p.monitor_rx.fire_with(now, || MonitorInfo {
        packet: psdu.clone(),
        frequency_mhz,
        tx,
        signal_dbm: Some(rx.rx_power_dbm),
        noise_dbm: Some(w_to_dbm(noise_w)),
    });
    let device = p.device;
    device_traces(sim, device, now, &psdu, DeviceEvent::RxEnd);
    let ok = RxOk { psdu, tx, snr: signal_w / noise_w, rx_power_dbm: rx.rx_power_dbm };
    notify(sim, listener, PhyEvent::RxOk(ok));
    notify_busy(sim, phy, now);
}

iodsim_core::log_component!("WifiPhy", "iodsim::wifi");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_get_the_diversity_gain_and_per_stream_bits_of_ns3() {
        let us = Time::from_micros;
        // 100 µs at 65 Mb/s: 6500 bits; SISO and no spare antenna: as they are.
        assert_eq!(awgn_chunk(10.0, us(100), 65e6, 1, 1), (10.0, 6500));
        // Two antennas, one stream: 3 dB more SINR.
        assert_eq!(awgn_chunk(10.0, us(100), 65e6, 1, 2), (20.0, 6500));
        // Two streams on two antennas: no gain, half the bits per stream.
        assert_eq!(awgn_chunk(10.0, us(100), 130e6, 2, 2), (10.0, 6500));
        // Four antennas, two streams: gain 2.
        assert_eq!(awgn_chunk(10.0, us(100), 130e6, 2, 4), (20.0, 6500));
        // Fractions of a bit are dropped, as ns-3's integer conversion does.
        assert_eq!(awgn_chunk(1.0, Time::from_nanos(1500), 1e6, 1, 1).1, 1);
    }

    #[test]
    fn headers_are_counted_at_their_own_rate() {
        let mode = |n: &str| n.parse::<WifiMode>().unwrap();
        // 802.11p (10 MHz): the header is BPSK 1/2 at 3 Mb/s, whatever the payload rate.
        let p = TxVector::new(mode("OfdmRate12MbpsBW10MHz"), 10);
        assert_eq!(chunk_rates(&p), (3e6, 12e6));
        assert_eq!(chunk_rates(&TxVector::new(mode("OfdmRate4_5MbpsBW5MHz"), 5)), (1.5e6, 4.5e6));
        assert_eq!(chunk_rates(&TxVector::new(mode("OfdmRate54Mbps"), 20)), (6e6, 54e6));
        assert_eq!(chunk_rates(&TxVector::new(mode("DsssRate11Mbps"), 22)), (1e6, 11e6));
        assert_eq!(chunk_rates(&TxVector::new(mode("HtMcs7"), 20)), (6e6, 65e6));
    }
}
