//! The 802.11 MAC: DCF/EDCA channel access, acknowledged frame exchanges with retries and
//! RTS/CTS, virtual carrier sense (NAV), duplicate detection, and the three roles of ns-3:
//! `ns3::ApWifiMac` (beacons, probe responses, association), `ns3::StaWifiMac` (passive or
//! active scanning, association by `Ssid`, reassociation after `MaxMissedBeacons` lost beacons)
//! and `ns3::AdhocWifiMac`.
//!
//! **Channel access** (IEEE 802.11-2020 10.3.2, 10.23.2). One access function per MAC with the
//! parameters of the non-QoS DCF (AIFSN 2, i.e. DIFS) or, when `QosSupported` (802.11n/ac/ax),
//! of the EDCA best-effort category (AIFSN 3); CW from the standard's CWmin to CWmax. The
//! backoff counter is drawn uniformly in [0, CW] from the MAC's own stream after every frame
//! exchange (post-backoff) and whenever a frame finds the medium busy; it counts down in slots
//! only while the medium has been idle for AIFS (EIFS after a frame received in error), and
//! freezes while the PHY reports the medium busy or the NAV is set. Instead of an event per
//! slot, the MAC computes the instant its counter reaches zero and reschedules that single event
//! when the medium turns busy (the slots that elapsed are kept off the counter).
//! Beacons use the beacon access function of ns-3: PIFS and no backoff.
//!
//! **Frame exchange.** Unicast frames are acknowledged after SIFS; a missing ACK (none started
//! SIFS + slot + preamble after the frame) doubles CW and retries, up to `MaxSsrc` transmissions
//! (`MaxSlrc` for frames longer than `RtsCtsThreshold`, which are preceded by RTS/CTS); then the
//! frame is dropped (`MacTxDrop`). Duration fields set the NAV of the other stations.
//! Group-addressed frames are sent once, with `NonUnicastMode` (data) or the default mode
//! (management). The transmit queue holds at most `MaxQueueSize` frames for at most
//! `MaxQueueDelay` (ns-3 `WifiMacQueue`: 500 packets, 500 ms).
//!
//! **Fragmentation.** A unicast data MPDU longer than the manager's `FragmentationThreshold` is
//! sent as fragments of at most that size (same sequence number, fragment numbers from 0, "more
//! fragments" on all but the last), each acknowledged, the next following SIFS after the ACK
//! without contending again (a fragment burst); the duration field of a fragment reserves the
//! medium up to the next fragment's ACK. A lost fragment is retried after backoff like any
//! frame. The receiver reassembles them in order.
//!
//! Not modelled (said in docs/differences.md): A-MPDU/A-MSDU aggregation and block ACK, the
//! other three EDCA categories, power save.

use super::access::{AccessParams, Backoff, Medium};
use super::elements::{Capabilities, Carrier};
use super::frame::{capability, rate_octet, FrameKind, MgmtBody, WifiMacHeader, WifiMacTrailer};
use super::manager::WifiRemoteStationManager;
use super::mode::non_ht_modes;
use super::phy::{self, PhyEvent, PhyListener, RxOk, YansWifiPhy};
use super::standard::{WifiPhyBand, WifiPhyStandard};
use super::timing::{answer_vector, ppdu_duration, preamble_and_header, MacTiming, TxVector};
use crate::network::headers::Header;
use crate::network::{Mac48Address, Packet};
use iodsim_core::attribute::Unit;
use iodsim_core::random::RandomVariable;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    register_interface, register_type, AttrKind, EventId, InitError, Object, ObjectId, ObjectType,
    Simulation, Time, TracedCallback,
};
use std::collections::VecDeque;

/// The SNR at which a peer received our frame, carried back on its ACK or CTS (ns-3 `SnrTag`):
/// the idealised feedback of `IdealWifiManager`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SnrTag(pub f64);

/// A frame waiting for the medium.
#[derive(Clone, Debug)]
struct Mpdu {
    header: WifiMacHeader,
    /// The body (LLC/SNAP and payload, or a management body).
    body: Packet,
    enqueued: Time,
}

impl Mpdu {
    /// Size on the air: header, body, FCS.
    fn size(&self) -> usize {
        self.header.serialized_size() + self.body.len() + WifiMacHeader::FCS_SIZE
    }
    fn is_group(&self) -> bool {
        self.header.addr1.is_group()
    }
    fn psdu(&self) -> Packet {
        let mut p = self.body.clone();
        p.push_header(&self.header);
        p.push_trailer(&WifiMacTrailer::default());
        p
    }
}

/// What the exchange in progress is waiting for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Waiting {
    /// Nothing yet (access pending).
    Access,
    /// The CTS answering our RTS.
    Cts,
    /// The ACK of our frame.
    Ack,
    /// The end of our group-addressed frame.
    TxEnd,
}

#[derive(Clone, Debug)]
struct Exchange {
    mpdu: Mpdu,
    /// The data frame itself has been sent: sending it again sets the Retry bit.
    data_sent: bool,
    waiting: Waiting,
    tx: TxVector,
}

impl Exchange {
    fn new(mpdu: Mpdu, tx: TxVector) -> Exchange {
        Exchange { mpdu, data_sent: false, waiting: Waiting::Access, tx }
    }
}

/// An access function's retry counts (IEEE 802.11-2020 10.23.2.12: the station's short and
/// long retry counts, one pair per access category as ns-3 keeps them): failures against
/// `MaxSsrc` (unanswered RTS, unacknowledged short frames) and against `MaxSlrc`
/// (unacknowledged frames longer than `RtsCtsThreshold`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct RetryCounts {
    short: u32,
    long: u32,
}

impl RetryCounts {
    /// Counts a failed attempt (`rts`: the RTS went unanswered; `long`: the frame is longer
    /// than the RTS threshold); true when the retry limit is reached.
    fn count_failure(&mut self, rts: bool, long: bool, max_ssrc: u32, max_slrc: u32) -> bool {
        let (count, max) =
            if long && !rts { (&mut self.long, max_slrc) } else { (&mut self.short, max_ssrc) };
        *count += 1;
        *count >= max
    }
    /// The frame was dropped: the count it reached restarts.
    fn dropped(&mut self, rts: bool, long: bool) {
        if long && !rts {
            self.long = 0;
        } else {
            self.short = 0;
        }
    }
    /// A frame (long or not) was acknowledged, or an RTS answered (`long` false).
    fn success(&mut self, long: bool) {
        if long {
            self.long = 0;
        } else {
            self.short = 0;
        }
    }
}

/// What an access function serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum AccessCategory {
    /// The DCF of a non-QoS MAC: every frame.
    Dcf,
    /// EDCA voice: management frames of a QoS MAC.
    Vo,
    /// EDCA best effort: data frames of a QoS MAC (TID 0; nothing here sets another).
    Be,
    /// An AP's beacons: AIFSN 1, no backoff.
    Beacon,
}

impl AccessCategory {
    /// ns-3's parameters (`WifiMac::ConfigureDcf`, IEEE 802.11-2020 Table 9-155) for a PHY
    /// whose CW bounds are `timing`'s; `dsss`: a PHY with DSSS rates (longer TXOP limits).
    fn params(self, timing: &MacTiming, dsss: bool) -> AccessParams {
        let (cw_min, cw_max) = (timing.cw_min, timing.cw_max);
        let none = Time::ZERO;
        let (aifsn, cw_min, cw_max, txop_limit, edca) = match self {
            AccessCategory::Dcf => (2, cw_min, cw_max, none, false),
            AccessCategory::Vo => {
                let limit = Time::from_micros(if dsss { 3264 } else { 2080 });
                // (CWmin + 1) / 4 − 1 and (CWmin + 1) / 2 − 1: 3 and 7 for CWmin 15.
                (2, (cw_min + 1) / 4 - 1, cw_min.div_ceil(2) - 1, limit, true)
            }
            AccessCategory::Be => (3, cw_min, cw_max, none, true),
            AccessCategory::Beacon => (1, 0, 0, none, false),
        };
        AccessParams { aifsn, cw_min, cw_max, txop_limit, edca }
    }
}

/// One access function (ns-3 `Txop` / `QosTxop`): its queue, the frame it is sending, its
/// backoff.
#[derive(Debug)]
struct Txop {
    ac: AccessCategory,
    backoff: Backoff,
    queue: VecDeque<Mpdu>,
    /// The frame being sent (across its retries).
    current: Option<Exchange>,
    /// The remaining fragments of the MSDU being sent.
    burst: VecDeque<Mpdu>,
    /// When the TXOP in progress began.
    txop_start: Option<Time>,
    retries: RetryCounts,
}

impl Txop {
    fn new(ac: AccessCategory, timing: &MacTiming, dsss: bool) -> Txop {
        Txop {
            ac,
            backoff: Backoff::new(ac.params(timing, dsss)),
            queue: VecDeque::new(),
            current: None,
            burst: VecDeque::new(),
            txop_start: None,
            retries: RetryCounts::default(),
        }
    }
    fn has_frames(&self) -> bool {
        self.current.is_some() || !self.queue.is_empty()
    }
    /// What is left at `now` of the TXOP in progress (zero without a TXOP limit).
    fn txop_left(&self, now: Time) -> Time {
        let limit = self.backoff.params.txop_limit;
        match self.txop_start {
            Some(start) if limit > Time::ZERO => (start + limit - now).max(Time::ZERO),
            _ => Time::ZERO,
        }
    }
}

/// A data frame for the node: the payload with its LLC/SNAP header.
#[derive(Clone, Debug)]
pub struct Delivery {
    /// The payload, LLC/SNAP header first.
    pub packet: Packet,
    /// Source address.
    pub from: Mac48Address,
    /// Destination address.
    pub to: Mac48Address,
}

/// The AP's state.
#[derive(Debug)]
pub struct ApState {
    beacon_interval: Time,
    beacon_generation: bool,
    beacon_jitter: bool,
    jitter: Option<RandomVariable>,
    /// Associated stations and their AIDs, in association order.
    stations: Vec<(Mac48Address, u16)>,
    next_aid: u16,
    /// Associated stations that did not ask for the short slot.
    long_slot_stations: Vec<Mac48Address>,
    /// Whether the BSS uses the short slot (ERP, supported, no long-slot station), as
    /// advertised; the AP's own slot follows at its next beacon.
    short_slot: bool,
}

impl Default for ApState {
    fn default() -> Self {
        ApState {
            beacon_interval: Time::from_micros(102_400),
            beacon_generation: true,
            beacon_jitter: true,
            jitter: None,
            stations: Vec::new(),
            next_aid: 1,
            long_slot_stations: Vec::new(),
            short_slot: false,
        }
    }
}

/// Where a station is in joining a BSS.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StaLink {
    /// Listening for beacons (or probe responses); the best candidate so far.
    Scanning(Option<(Mac48Address, f64)>),
    /// Association request sent to the AP.
    WaitAssocResp(Mac48Address),
    /// Associated with the AP, with this AID.
    Associated(Mac48Address, u16),
}

/// The station's state.
#[derive(Debug)]
pub struct StaState {
    active_probing: bool,
    probe_request_timeout: Time,
    wait_beacon_timeout: Time,
    assoc_request_timeout: Time,
    max_missed_beacons: u32,
    link: StaLink,
    /// The capability field of the AP chosen while scanning.
    best_capability: u16,
    last_beacon: Time,
    beacon_interval: Time,
    timer: Option<EventId>,
}

impl StaState {
    /// When beacons have been missing this long, the association is lost.
    fn beacon_loss_limit(&self) -> Time {
        self.beacon_interval * i64::from(self.max_missed_beacons)
    }
}

impl Default for StaState {
    fn default() -> Self {
        StaState {
            active_probing: false,
            probe_request_timeout: Time::from_millis(50),
            wait_beacon_timeout: Time::from_millis(120),
            assoc_request_timeout: Time::from_millis(500),
            max_missed_beacons: 10,
            link: StaLink::Scanning(None),
            best_capability: 0,
            last_beacon: Time::ZERO,
            beacon_interval: Time::from_micros(102_400),
            timer: None,
        }
    }
}

/// The role of a MAC.
#[derive(Debug)]
pub enum Role {
    /// An access point.
    Ap(ApState),
    /// A station of an infrastructure BSS.
    Sta(StaState),
    /// A station of an independent BSS.
    Adhoc,
}

/// Everything a Wi-Fi MAC has, whatever its role.
#[derive(Debug)]
pub struct MacCore {
    ssid: String,
    qos_supported: bool,
    max_queue_size: u32,
    max_queue_delay: Time,
    backoff: Option<RandomVariable>,
    /// The role-specific part.
    pub role: Role,
    // Wiring.
    phy: Option<ObjectId>,
    manager: Option<ObjectId>,
    device: Option<ObjectId>,
    deliver: Option<fn(&mut Simulation, ObjectId, Delivery)>,
    address: Mac48Address,
    timing: MacTiming,
    standard: Option<WifiPhyStandard>,
    started: bool,
    short_slot_time_supported: bool,
    /// The access functions with their queues, in the order ns-3 grants them: the DCF, or
    /// AC_VO then AC_BE (QoS), then an AP's beacon function.
    txops: Vec<Txop>,
    sequence: u16,
    /// Per sender, the sequence and fragment number of the last frame received.
    last_seen: Vec<(Mac48Address, u16, u8)>,
    /// Per sender, an MSDU being reassembled: its sequence number, the next fragment expected
    /// and the body so far.
    reassembly: Vec<(Mac48Address, u16, u8, Packet)>,
    // Channel access.
    medium: Medium,
    /// A busy period the PHY reported that starts after the access event due before it: it is
    /// applied once that event has run (the access goes first, as in ns-3).
    pending_busy: Option<(Time, Time)>,
    access_event: Option<EventId>,
    /// The access function whose frame is on the air or awaits its response.
    active: Option<usize>,
    timeout_event: Option<EventId>,
    // Traces.
    mac_tx: TracedCallback<Packet>,
    mac_tx_drop: TracedCallback<Packet>,
    mac_rx: TracedCallback<Packet>,
    mac_rx_drop: TracedCallback<Packet>,
    assoc: TracedCallback<Mac48Address>,
    deassoc: TracedCallback<Mac48Address>,
}

impl MacCore {
    fn new(role: Role) -> MacCore {
        MacCore {
            ssid: "default".into(),
            qos_supported: false,
            max_queue_size: 500,
            max_queue_delay: Time::from_millis(500),
            backoff: None,
            role,
            phy: None,
            manager: None,
            device: None,
            deliver: None,
            address: Mac48Address::default(),
            timing: MacTiming {
                slot: Time::from_micros(9),
                sifs: Time::from_micros(16),
                cw_min: 15,
                cw_max: 1023,
            },
            standard: None,
            started: false,
            short_slot_time_supported: true,
            txops: Vec::new(),
            sequence: 0,
            last_seen: Vec::new(),
            reassembly: Vec::new(),
            medium: Medium::new(Time::from_micros(9), Time::from_micros(16), Time::from_micros(60)),
            pending_busy: None,
            access_event: None,
            active: None,
            timeout_event: None,
            mac_tx: TracedCallback::default(),
            mac_tx_drop: TracedCallback::default(),
            mac_rx: TracedCallback::default(),
            mac_rx_drop: TracedCallback::default(),
            assoc: TracedCallback::default(),
            deassoc: TracedCallback::default(),
        }
    }

    /// The MAC address.
    pub fn address(&self) -> Mac48Address {
        self.address
    }
    /// The SSID.
    pub fn ssid(&self) -> &str {
        &self.ssid
    }
    /// Whether QoS (EDCA) is used.
    pub fn qos_supported(&self) -> bool {
        self.qos_supported
    }
    /// The PHY.
    pub fn phy(&self) -> Option<ObjectId> {
        self.phy
    }
    /// The station manager.
    pub fn manager(&self) -> Option<ObjectId> {
        self.manager
    }
    /// The BSSID: the AP's address for an AP or an associated station.
    pub fn bssid(&self) -> Option<Mac48Address> {
        match &self.role {
            Role::Ap(_) => Some(self.address),
            Role::Sta(s) => match s.link {
                StaLink::Associated(b, _) => Some(b),
                _ => None,
            },
            Role::Adhoc => Some(self.address),
        }
    }
    /// Whether a station is associated (always true for AP and ad hoc).
    pub fn is_associated(&self) -> bool {
        match &self.role {
            Role::Sta(s) => matches!(s.link, StaLink::Associated(..)),
            _ => true,
        }
    }
    /// The stations associated with an AP (empty for other roles).
    pub fn associated_stations(&self) -> Vec<Mac48Address> {
        match &self.role {
            Role::Ap(ap) => ap.stations.iter().map(|(m, _)| *m).collect(),
            _ => Vec::new(),
        }
    }
    /// Frames waiting.
    pub fn queue_len(&self) -> usize {
        self.txops.iter().map(|t| t.queue.len()).sum()
    }

    /// The band the MAC's PHY works in (that of the standard it was wired with).
    fn band(&self) -> WifiPhyBand {
        self.standard.map_or(WifiPhyBand::Band5GHz, |s| s.band())
    }

    fn manager_core<'a>(&self, sim: &'a Simulation) -> Option<&'a super::manager::ManagerCore> {
        self.manager.and_then(|m| sim.get_as::<dyn WifiRemoteStationManager>(m).ok()).map(|m| m.core())
    }

    /// Whether the PHY is ERP (802.11g, and 802.11n/ax at 2.4 GHz): its slot can be short.
    fn is_erp(&self) -> bool {
        self.standard.is_some_and(|s| {
            s.band() == WifiPhyBand::Band2_4GHz && !matches!(s.standard(), super::standard::WifiStandard::B)
        })
    }

    /// The capability field of our management frames: ESS, and the short slot (an AP: when
    /// its BSS uses it; a station: when it supports it, as ns-3's).
    fn capability(&self) -> u16 {
        let slot = |short: bool| if short { capability::SHORT_SLOT } else { 0 };
        match &self.role {
            Role::Ap(ap) => capability::ESS | slot(ap.short_slot),
            // A station: short preamble and slot when ERP (no ESS bit, as ns-3's).
            Role::Sta(_) if self.is_erp() => {
                capability::SHORT_PREAMBLE | slot(self.short_slot_time_supported)
            }
            Role::Sta(_) => 0,
            Role::Adhoc => capability::IBSS,
        }
    }

    /// A station takes the slot its AP advertises (ERP PHYs only; ns-3 `UpdateApInfo`).
    fn follow_ap_slot(&mut self, capability: u16) {
        if self.is_erp() {
            self.set_slot(capability & capability::SHORT_SLOT != 0);
        }
    }

    /// Uses the 9 µs (short) or 20 µs slot from now on.
    fn set_slot(&mut self, short: bool) {
        let slot = Time::from_micros(if short { 9 } else { 20 });
        self.timing.slot = slot;
        self.medium.slot = slot;
    }

    /// The access function of data frames (the DCF, or AC_BE).
    fn data_txop(&self) -> usize {
        self.txops.iter().position(|t| matches!(t.ac, AccessCategory::Dcf | AccessCategory::Be)).unwrap_or(0)
    }

    /// The access function of management frames (the DCF, or AC_VO: IEEE 802.11-2020 10.2.3.2).
    fn mgmt_txop(&self) -> usize {
        self.txops.iter().position(|t| matches!(t.ac, AccessCategory::Dcf | AccessCategory::Vo)).unwrap_or(0)
    }

    /// Draws a new backoff for access function `t` from its window, counted from `now`.
    fn draw_backoff(&mut self, t: usize, now: Time) {
        let u = self.backoff.as_mut().map_or(0.0, RandomVariable::value);
        let b = &mut self.txops[t].backoff;
        let slots = ((u * f64::from(b.cw + 1)) as u32).min(b.cw);
        b.start_now(slots, now);
    }

    /// Brings every function's backoff up to `at` (the medium turns busy, or a decision).
    fn update_backoffs(&mut self, at: Time) {
        let medium = self.medium;
        for t in &mut self.txops {
            medium.update_backoff(&mut t.backoff, at);
        }
    }

    /// Applies a pending busy period once its start has passed.
    fn settle(&mut self, now: Time) {
        if let Some((from, until)) = self.pending_busy.filter(|(from, _)| *from < now) {
            self.pending_busy = None;
            self.update_backoffs(from);
            self.medium.mark_busy(from, until);
        }
    }

    fn next_sequence(&mut self) -> u16 {
        let s = self.sequence;
        self.sequence = (self.sequence + 1) & 0x0fff;
        s
    }
}

/// A Wi-Fi MAC (ns-3 `ns3::WifiMac`).
pub trait WifiMac: Object {
    /// The shared part.
    fn mac(&self) -> &MacCore;
    /// The shared part, mutably.
    fn mac_mut(&mut self) -> &mut MacCore;
}

fn describe_mac(t: TypeBuilder<dyn WifiMac>) -> TypeBuilder<dyn WifiMac> {
    t.help("An 802.11 MAC: channel access, frame exchanges, BSS membership.")
        .group("Wifi")
        .attr(
            "Ssid",
            "The SSID of the BSS.",
            AttrKind::String,
            "default".to_string(),
            |m| m.mac().ssid.clone(),
            |m, v| m.mac_mut().ssid = v,
        )
        .attr(
            "QosSupported",
            "Use QoS data frames and EDCA (set for 802.11n/ac/ax by the helper).",
            AttrKind::Bool,
            false,
            |m| m.mac().qos_supported,
            |m, v| m.mac_mut().qos_supported = v,
        )
        .attr(
            "ShortSlotTimeSupported",
            "Use the 9 µs slot of ERP (802.11g, and 802.11n/ax at 2.4 GHz) when the BSS allows it.",
            AttrKind::Bool,
            true,
            |m| m.mac().short_slot_time_supported,
            |m, v| m.mac_mut().short_slot_time_supported = v,
        )
        .attr(
            "MaxQueueSize",
            "Frames the transmit queue holds.",
            AttrKind::uint32(Unit::Dimensionless).min(1.0),
            500u32,
            |m| m.mac().max_queue_size,
            |m, v| m.mac_mut().max_queue_size = v,
        )
        .attr_text(
            "MaxQueueDelay",
            "Frames older than this are dropped from the queue.",
            AttrKind::time().min(0.0),
            "500ms",
            |m| m.mac().max_queue_delay,
            |m, v| m.mac_mut().max_queue_delay = v,
        )
        .attr_text(
            "Backoff",
            "Draws the backoff counter (uniform in [0, 1), scaled to the contention window).",
            AttrKind::Random,
            "ns3::UniformRandomVariable[Min=0.0|Max=1.0]",
            |m| m.mac().backoff.clone().expect("set at construction"),
            |m, v| m.mac_mut().backoff = Some(v),
        )
        .pointer(
            "WifiRemoteStationManager",
            "The station manager.",
            "ns3::WifiRemoteStationManager",
            |m| m.mac().manager,
            |m, v| m.mac_mut().manager = v,
        )
        .trace("MacTx", "A packet was queued for transmission.", |m| &mut m.mac_mut().mac_tx)
        .trace("MacTxDrop", "A packet was dropped before or after transmission attempts.", |m| {
            &mut m.mac_mut().mac_tx_drop
        })
        .trace("MacRx", "A packet was received and handed up.", |m| &mut m.mac_mut().mac_rx)
        .trace("MacRxDrop", "A received frame was dropped (duplicate, not for this BSS).", |m| {
            &mut m.mac_mut().mac_rx_drop
        })
}
register_interface!(dyn WifiMac, "ns3::WifiMac", describe_mac);

macro_rules! wifi_mac_type {
    ($t:ident, $role:expr) => {
        impl Default for $t {
            fn default() -> Self {
                $t { mac: MacCore::new($role) }
            }
        }
        impl WifiMac for $t {
            fn mac(&self) -> &MacCore {
                &self.mac
            }
            fn mac_mut(&mut self) -> &mut MacCore {
                &mut self.mac
            }
        }
        impl Object for $t {
            fn initialize(&mut self, me: ObjectId, sim: &mut Simulation) -> Result<(), InitError> {
                start(&mut self.mac, me, sim);
                Ok(())
            }
        }
    };
}

/// `ns3::ApWifiMac`.
#[derive(Debug)]
pub struct ApWifiMac {
    mac: MacCore,
}
wifi_mac_type!(ApWifiMac, Role::Ap(ApState::default()));

fn ap(m: &ApWifiMac) -> &ApState {
    match &m.mac.role {
        Role::Ap(a) => a,
        _ => unreachable!("an ApWifiMac has the AP role"),
    }
}
fn ap_mut(m: &mut ApWifiMac) -> &mut ApState {
    match &mut m.mac.role {
        Role::Ap(a) => a,
        _ => unreachable!("an ApWifiMac has the AP role"),
    }
}

impl ObjectType for ApWifiMac {
    const NAME: &'static str = "ns3::ApWifiMac";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The MAC of an access point: beacons, probe responses, association, relaying within the BSS.")
            .group("Wifi")
            .parent::<dyn WifiMac>()
            .implements::<dyn WifiMac>(|m| m, |m| m)
            .attr_text(
                "BeaconInterval",
                "Time between beacons.",
                AttrKind::time().min(1e-6),
                "102400us",
                |m| ap(m).beacon_interval,
                |m, v| ap_mut(m).beacon_interval = v,
            )
            .attr(
                "BeaconGeneration",
                "Whether the AP sends beacons.",
                AttrKind::Bool,
                true,
                |m| ap(m).beacon_generation,
                |m, v| ap_mut(m).beacon_generation = v,
            )
            .attr(
                "EnableBeaconJitter",
                "Start beaconing at a random instant within the first interval.",
                AttrKind::Bool,
                true,
                |m| ap(m).beacon_jitter,
                |m, v| ap_mut(m).beacon_jitter = v,
            )
            .attr_text(
                "BeaconJitter",
                "Draws the first beacon's instant (uniform in [0, 1) of an interval).",
                AttrKind::Random,
                "ns3::UniformRandomVariable[Min=0.0|Max=1.0]",
                |m| ap(m).jitter.clone().expect("set at construction"),
                |m, v| ap_mut(m).jitter = Some(v),
            )
    }
}
register_type!(ApWifiMac);

/// `ns3::StaWifiMac`.
#[derive(Debug)]
pub struct StaWifiMac {
    mac: MacCore,
}
wifi_mac_type!(StaWifiMac, Role::Sta(StaState::default()));

fn sta(m: &StaWifiMac) -> &StaState {
    match &m.mac.role {
        Role::Sta(s) => s,
        _ => unreachable!("a StaWifiMac has the station role"),
    }
}
fn sta_mut(m: &mut StaWifiMac) -> &mut StaState {
    match &mut m.mac.role {
        Role::Sta(s) => s,
        _ => unreachable!("a StaWifiMac has the station role"),
    }
}

impl ObjectType for StaWifiMac {
    const NAME: &'static str = "ns3::StaWifiMac";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The MAC of a station: scanning, association with the AP of its Ssid, reassociation after beacon loss.")
            .group("Wifi")
            .parent::<dyn WifiMac>()
            .implements::<dyn WifiMac>(|m| m, |m| m)
            .attr("ActiveProbing", "Send probe requests instead of waiting for beacons.", AttrKind::Bool, false, |m| sta(m).active_probing, |m, v| sta_mut(m).active_probing = v)
            .attr_text("ProbeRequestTimeout", "How long to wait for probe responses.", AttrKind::time().min(1e-6), "50ms", |m| sta(m).probe_request_timeout, |m, v| sta_mut(m).probe_request_timeout = v)
            .attr_text("WaitBeaconTimeout", "How long to listen for beacons when scanning passively.", AttrKind::time().min(1e-6), "120ms", |m| sta(m).wait_beacon_timeout, |m, v| sta_mut(m).wait_beacon_timeout = v)
            .attr_text("AssocRequestTimeout", "How long to wait for an association response before asking again.", AttrKind::time().min(1e-6), "500ms", |m| sta(m).assoc_request_timeout, |m, v| sta_mut(m).assoc_request_timeout = v)
            .attr("MaxMissedBeacons", "Beacons missed in a row before the station reassociates.", AttrKind::uint32(Unit::Dimensionless).min(1.0), 10u32, |m| sta(m).max_missed_beacons, |m, v| sta_mut(m).max_missed_beacons = v)
            .trace("Assoc", "The station associated (BSSID).", |m| &mut m.mac.assoc)
            .trace("DeAssoc", "The station lost its association (BSSID).", |m| &mut m.mac.deassoc)
    }
}
register_type!(StaWifiMac);

/// `ns3::AdhocWifiMac`.
#[derive(Debug)]
pub struct AdhocWifiMac {
    mac: MacCore,
}
wifi_mac_type!(AdhocWifiMac, Role::Adhoc);

impl ObjectType for AdhocWifiMac {
    const NAME: &'static str = "ns3::AdhocWifiMac";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The MAC of an independent BSS: frames go straight to their destination.")
            .group("Wifi")
            .parent::<dyn WifiMac>()
            .implements::<dyn WifiMac>(|m| m, |m| m)
    }
}
register_type!(AdhocWifiMac);

// ---------------------------------------------------------------------------------------------
// Wiring

/// How a MAC is connected (by the device helper).
#[derive(Clone, Copy, Debug)]
pub struct MacWiring {
    /// The PHY.
    pub phy: ObjectId,
    /// The station manager.
    pub manager: ObjectId,
    /// The device (target of `deliver`).
    pub device: ObjectId,
    /// Called with each data frame for the node.
    pub deliver: fn(&mut Simulation, ObjectId, Delivery),
    /// The MAC address.
    pub address: Mac48Address,
    /// The PHY's standard and band.
    pub standard: WifiPhyStandard,
}

/// Connects a MAC to its PHY, manager and device, and the PHY to the MAC.
pub fn wire(sim: &mut Simulation, mac: ObjectId, w: MacWiring) -> Result<(), iodsim_core::ObjectError> {
    let timing = MacTiming::of(w.standard.standard(), w.standard.band());
    // EIFS − DIFS: SIFS and an ACK at the PHY's lowest (default) rate.
    let ack = sim.get_as::<dyn WifiRemoteStationManager>(w.manager).map(|m| {
        let core = m.core();
        airtime(CONTROL_RESPONSE_BYTES, &core.vector(core.default_mode()), w.standard.band())
    })?;
    let m = sim.get_as_mut::<dyn WifiMac>(mac)?.mac_mut();
    m.phy = Some(w.phy);
    m.manager = Some(w.manager);
    m.device = Some(w.device);
    m.deliver = Some(w.deliver);
    m.address = w.address;
    m.standard = Some(w.standard);
    m.timing = timing;
    m.medium = Medium::new(timing.slot, timing.sifs, timing.sifs + ack);
    build_txops(m);
    sim.get_mut::<YansWifiPhy>(w.phy)?.set_listener(PhyListener { target: mac, on_event });
    Ok(())
}

/// The access functions of the MAC's role and QoS setting (ns-3 creates the same).
fn build_txops(m: &mut MacCore) {
    // ns-3 gives the DSSS TXOP limits to 802.11b only (ERP PHYs get the OFDM ones).
    let dsss = m.standard.is_some_and(|s| matches!(s.standard(), super::standard::WifiStandard::B));
    let mut acs = if m.qos_supported {
        vec![AccessCategory::Vo, AccessCategory::Be]
    } else {
        vec![AccessCategory::Dcf]
    };
    if matches!(m.role, Role::Ap(_)) {
        acs.push(AccessCategory::Beacon);
    }
    m.txops = acs.into_iter().map(|ac| Txop::new(ac, &m.timing, dsss)).collect();
}

/// Starts the role's procedures (beacons, scanning), once. An AP or ad hoc MAC draws its
/// initial backoffs now; a station does not (ns-3's `StaWifiMac` never initialises its
/// access functions, so its first frames go without one).
fn start(m: &mut MacCore, me: ObjectId, sim: &mut Simulation) {
    if m.started || m.phy.is_none() {
        return;
    }
    m.started = true;
    let qos_changed = m.txops.iter().any(|t| t.ac == AccessCategory::Dcf) == m.qos_supported;
    if qos_changed && m.txops.iter().all(|t| !t.has_frames()) {
        build_txops(m);
    }
    let now = sim.now();
    // An ERP AP's BSS starts with the short slot (no station yet needs the long one).
    let short = m.is_erp() && m.short_slot_time_supported;
    if let Role::Ap(ap) = &mut m.role {
        ap.short_slot = short;
    }
    match &mut m.role {
        Role::Ap(ap) if ap.beacon_generation => {
            let u =
                if ap.beacon_jitter { ap.jitter.as_mut().map_or(0.0, RandomVariable::value) } else { 0.0 };
            let first = Time::from_secs_f64(ap.beacon_interval.as_secs_f64() * u);
            sim.schedule_call(first, send_beacon, me, 0).expect("a delay >= 0");
        }
        Role::Sta(_) => {
            sim.schedule_call(Time::ZERO, start_scanning, me, 0).expect("a delay >= 0");
        }
        _ => {}
    }
    if !matches!(m.role, Role::Sta(_)) {
        for t in 0..m.txops.len() {
            m.draw_backoff(t, now);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Sending

/// Why a packet was not queued.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnqueueError {
    /// A station that is not associated cannot send.
    NotAssociated,
    /// The queue is full.
    QueueFull,
    /// The MAC is not connected to a PHY.
    NotInstalled,
}

/// Queues `packet` (LLC/SNAP header first) from `from` to `to` (ns-3 `WifiMac::Enqueue`).
pub fn enqueue(
    sim: &mut Simulation,
    mac: ObjectId,
    packet: Packet,
    from: Mac48Address,
    to: Mac48Address,
) -> Result<(), EnqueueError> {
    let now = sim.now();
    let m = sim.get_as_mut::<dyn WifiMac>(mac).map_err(|_| EnqueueError::NotInstalled)?.mac_mut();
    if m.phy.is_none() {
        return Err(EnqueueError::NotInstalled);
    }
    let kind = if m.qos_supported { FrameKind::QosData } else { FrameKind::Data };
    let me = m.address;
    let mut header = match &m.role {
        Role::Sta(s) => match s.link {
            StaLink::Associated(bssid, _) => {
                let mut h = WifiMacHeader::new(kind, bssid, me, to);
                h.to_ds = true;
                h
            }
            _ => {
                m.mac_tx_drop.fire(now, &packet);
                return Err(EnqueueError::NotAssociated);
            }
        },
        Role::Ap(_) => {
            let mut h = WifiMacHeader::new(kind, to, me, from);
            h.from_ds = true;
            h
        }
        Role::Adhoc => WifiMacHeader::new(kind, to, me, me),
    };
    let t = m.data_txop();
    if m.txops[t].queue.len() >= m.max_queue_size as usize {
        // A full queue first makes room by dropping its stale frames (ns-3 `WifiMacQueue`).
        let max_delay = m.max_queue_delay;
        let (queue, drop) = (&mut m.txops[t].queue, &mut m.mac_tx_drop);
        queue.retain(|f| {
            let stale = f.header.kind.is_data() && now - f.enqueued >= max_delay;
            if stale {
                drop.fire(now, &f.body);
            }
            !stale
        });
    }
    if m.txops[t].queue.len() >= m.max_queue_size as usize {
        m.mac_tx_drop.fire(now, &packet);
        return Err(EnqueueError::QueueFull);
    }
    header.sequence = m.next_sequence();
    m.mac_tx.fire(now, &packet);
    queue_frame(sim, mac, t, Mpdu { header, body: packet, enqueued: now });
    Ok(())
}

/// Queues a management frame: beacons on the beacon function, the others on the management
/// one.
fn enqueue_mgmt(sim: &mut Simulation, mac: ObjectId, mut header: WifiMacHeader, body: &MgmtBody) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    header.sequence = m.next_sequence();
    let bytes = body.to_bytes();
    let body = Packet::from_vec(0, bytes);
    let t = if header.kind == FrameKind::Beacon {
        m.txops.iter().position(|t| t.ac == AccessCategory::Beacon).unwrap_or(0)
    } else {
        m.mgmt_txop()
    };
    queue_frame(sim, mac, t, Mpdu { header, body, enqueued: now });
}

/// Puts a frame in access function `t`'s queue (ns-3 `Txop::Queue`): one that finds the
/// function idle with no backoff left draws one if the medium is busy, and goes without one
/// otherwise; then the function asks for access.
fn queue_frame(sim: &mut Simulation, mac: ObjectId, t: usize, mpdu: Mpdu) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    m.settle(now);
    m.update_backoffs(now);
    let txop = &m.txops[t];
    if !txop.has_frames() && m.active != Some(t) && txop.backoff.slots == 0 {
        let medium = m.medium;
        if medium.immediate_access(&mut m.txops[t].backoff, now) {
            m.draw_backoff(t, now);
        }
    }
    m.txops[t].queue.push_back(mpdu);
    request_access(sim, mac, t);
}

/// Access function `t` contends for the medium if it has a frame and is not already (ns-3
/// `ChannelAccessManager::RequestAccess`).
fn request_access(sim: &mut Simulation, mac: ObjectId, t: usize) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let txop = &m.txops[t];
    if txop.backoff.requested || m.active == Some(t) || !txop.has_frames() {
        return;
    }
    let medium = m.medium;
    medium.align(&mut m.txops[t].backoff);
    m.update_backoffs(now);
    m.txops[t].backoff.requested = true;
    grant(sim, mac);
}

/// Gives the medium to the first contending function whose backoff has ended (the others
/// that ended too lose an internal collision), then arms the access event for the next one.
fn grant(sim: &mut Simulation, mac: ObjectId) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    if m.active.is_none() && !m.medium.is_busy(now) {
        let medium = m.medium;
        let due: Vec<usize> = (0..m.txops.len())
            .filter(|&t| m.txops[t].backoff.requested && medium.backoff_end(&m.txops[t].backoff) <= now)
            .collect();
        if let Some((&winner, losers)) = due.split_first() {
            m.txops[winner].backoff.requested = false;
            for &t in losers {
                internal_collision(sim, mac, t);
            }
            start_transmission(sim, mac, winner);
        }
    }
    arm_access(sim, mac);
}

/// Schedules the access event at the earliest backoff end of the contending functions.
fn arm_access(sim: &mut Simulation, mac: ObjectId) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let medium = m.medium;
    let next =
        m.txops.iter().filter(|t| t.backoff.requested).map(|t| medium.backoff_end(&t.backoff).max(now)).min();
    let current = m.access_event.map(|e| e.time());
    if next == current {
        return;
    }
    if let Some(ev) = m.access_event.take() {
        sim.cancel(ev);
    }
    if let Some(at) = next {
        let ev = sim.schedule_call(at - now, access_timeout, mac, 0).expect("at >= now");
        sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut().access_event = Some(ev);
    }
}

/// The access event: a backoff may have ended.
fn access_timeout(sim: &mut Simulation, mac: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    m.access_event = None;
    m.settle(now);
    m.update_backoffs(now);
    grant(sim, mac);
    // A busy period that began after this access is applied now.
    if let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) {
        if let Some((from, until)) = m.pending_busy.take() {
            m.update_backoffs(from.max(now));
            m.medium.mark_busy(from, until);
            arm_access(sim, mac);
        }
    }
}

/// Function `t` reached zero together with a higher-priority one: its frame counts a failed
/// attempt (and is dropped at its retry limit), and it draws a new backoff.
fn internal_collision(sim: &mut Simulation, mac: ObjectId, t: usize) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let txop = &mut m.txops[t];
    if txop.current.is_none() {
        if let Some(mpdu) = txop.queue.pop_front() {
            txop.current = Some(Exchange::new(mpdu, TxVector::new(super::mode::WifiMode::OFDM_6MBPS, 20)));
        }
    }
    let Some(ex) = m.txops[t].current.clone() else {
        release(sim, mac, t);
        return;
    };
    if ex.mpdu.is_group() {
        release(sim, mac, t);
        return;
    }
    let _ = now;
    count_failure(sim, mac, t, ex, false);
}

/// The medium is busy (PHY or NAV) from `from` until `until`: the backoffs count up to `from`,
/// and the access event moves, unless an access is due before the MAC senses the medium busy
/// (then the busy period waits for it).
fn medium_busy(sim: &mut Simulation, mac: ObjectId, from: Time, until: Time, nav: bool) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    m.settle(now);
    if until <= now {
        return;
    }
    if nav {
        m.update_backoffs(now);
        m.medium.nav_end = m.medium.nav_end.max(until);
    } else if from > now && m.access_event.is_some_and(|ev| ev.time() <= from) {
        let (f, u) = m.pending_busy.map_or((from, until), |(f, u)| (f.min(from), u.max(until)));
        m.pending_busy = Some((f, u));
        return;
    } else {
        m.update_backoffs(from.max(now));
        m.medium.mark_busy(from, until);
    }
    arm_access(sim, mac);
}

/// The vector of the current frame and whether RTS/CTS protects it.
fn choose_vector(sim: &mut Simulation, manager: ObjectId, mpdu: &Mpdu) -> (TxVector, bool) {
    let now = sim.now();
    let Ok(mgr) = sim.get_as_mut::<dyn WifiRemoteStationManager>(manager) else {
        return (TxVector::new(super::mode::WifiMode::OFDM_6MBPS, 20), false);
    };
    if mpdu.header.kind.is_management() {
        let core = mgr.core();
        return (core.vector(core.default_mode()), false);
    }
    if mpdu.is_group() {
        return (mgr.core().non_unicast_vector(), false);
    }
    let rts = mgr.core().needs_rts(mpdu.size());
    (mgr.data_vector(now, mpdu.header.addr1), rts)
}

/// Function `t` won the medium: its next frame goes (data frames older than `MaxQueueDelay`
/// are dropped first).
fn start_transmission(sim: &mut Simulation, mac: ObjectId, t: usize) {
    let now = sim.now();
    let threshold = sim
        .get_as::<dyn WifiMac>(mac)
        .ok()
        .and_then(|m| m.mac().manager_core(sim))
        .map_or(usize::MAX, |c| c.fragmentation_threshold as usize);
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let max_delay = m.max_queue_delay;
    let txop = &mut m.txops[t];
    // A data frame whose lifetime ran out while it was being retried goes too (ns-3 wipes
    // expired frames at every access; the window and retry counts stay as they are).
    if let Some(ex) =
        txop.current.take_if(|ex| ex.mpdu.header.kind.is_data() && now - ex.mpdu.enqueued >= max_delay)
    {
        txop.burst.clear();
        m.mac_tx_drop.fire(now, &ex.mpdu.body);
    }
    let txop = &mut m.txops[t];
    if txop.current.is_none() {
        let next = loop {
            match txop.queue.pop_front() {
                Some(f) if f.header.kind.is_data() && now - f.enqueued >= max_delay => {
                    m.mac_tx_drop.fire(now, &f.body)
                }
                other => break other,
            }
        };
        let txop = &mut m.txops[t];
        let Some(mut mpdu) = next else {
            release(sim, mac, t);
            return;
        };
        if mpdu.header.kind.is_data()
            && !mpdu.is_group()
            && mpdu.size() > threshold
            && mpdu.header.fragment == 0
        {
            let mut parts: VecDeque<Mpdu> = fragment(mpdu, threshold).into();
            mpdu = parts.pop_front().expect("at least one fragment");
            txop.burst = parts;
        }
        // The vector is chosen at each transmission.
        txop.current = Some(Exchange::new(mpdu, TxVector::new(super::mode::WifiMode::OFDM_6MBPS, 20)));
    }
    let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut();
    if m.txops[t].txop_start.is_none() {
        m.txops[t].txop_start = Some(now);
    }
    m.active = Some(t);
    transmit_current(sim, mac);
}

fn transmit_current(sim: &mut Simulation, mac: ObjectId) {
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
    let (Some(phy), Some(manager), Some(t)) = (m.phy, m.manager, m.active) else { return };
    let Some(mut ex) = m.txops[t].current.clone() else { return };
    let (sifs, band) = (m.timing.sifs, m.band());
    let (tx, rts) = choose_vector(sim, manager, &ex.mpdu);
    ex.tx = tx;
    if !rts {
        send_data(sim, mac, ex);
        return;
    }
    let rts_tx = sim
        .get_as_mut::<dyn WifiRemoteStationManager>(manager)
        .map(|m| m.rts_vector(ex.mpdu.header.addr1))
        .unwrap_or(tx);
    let cts_tx = answer_vector(&rts_tx, band);
    let response = |v: &TxVector| airtime(CONTROL_RESPONSE_BYTES, &answer_vector(v, band), band);
    let nav = sifs * 3 + response(&rts_tx) + airtime(ex.mpdu.size(), &tx, band) + response(&tx);
    let h =
        WifiMacHeader::control(FrameKind::Rts, ex.mpdu.header.addr1, Some(ex.mpdu.header.addr2), micros(nav));
    send_and_wait(sim, mac, phy, ex, control_frame(h), rts_tx, Waiting::Cts, cts_tx);
}

/// Airtime of a PSDU of `bytes` sent with `tx` in `band` (zero for a vector the band lacks).
fn airtime(bytes: usize, tx: &TxVector, band: WifiPhyBand) -> Time {
    ppdu_duration(bytes, tx, band).unwrap_or(Time::ZERO)
}

/// ACK and CTS: frame control, duration and receiver address (10 bytes), and the FCS.
const CONTROL_RESPONSE_BYTES: usize = 14;

/// Sends the exchange's data frame (when access is granted, or SIFS after the CTS) and waits
/// for its ACK (or, for a group frame, its end).
fn send_data(sim: &mut Simulation, mac: ObjectId, mut ex: Exchange) {
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
    let (Some(phy), Some(t)) = (m.phy, m.active) else { return };
    let (sifs, band) = (m.timing.sifs, m.band());
    let next_fragment = m.txops[t].burst.front().map(Mpdu::size);
    let tx = ex.tx;
    ex.mpdu.header.retry |= ex.data_sent;
    ex.data_sent = true;
    let ack_tx = answer_vector(&tx, band);
    let ack_time = airtime(CONTROL_RESPONSE_BYTES, &ack_tx, band);
    let group = ex.mpdu.is_group();
    // Within a TXOP (an EDCA function with a TXOP limit), Duration/ID covers what is left of
    // it after the frame, at least the ACK (IEEE 802.11-2020 9.2.5.2, as ns-3 sets it): the
    // others defer for the whole TXOP, until its holder's CF-End.
    let txop = &m.txops[t];
    let txop_left = (txop.backoff.params.txop_limit > Time::ZERO)
        .then(|| (txop.txop_left(sim.now()) - airtime(ex.mpdu.size(), &tx, band)).max(Time::ZERO));
    ex.mpdu.header.duration_us = match (group, next_fragment) {
        (true, _) => micros(txop_left.unwrap_or(Time::ZERO)),
        // A fragment reserves the medium up to the ACK of the next one.
        (false, Some(next)) if ex.mpdu.header.more_fragments => {
            micros(sifs * 3 + ack_time * 2 + airtime(next, &tx, band))
        }
        (false, _) => micros(txop_left.unwrap_or(Time::ZERO).max(sifs + ack_time)),
    };
    let waiting = if group { Waiting::TxEnd } else { Waiting::Ack };
    let psdu = ex.mpdu.psdu();
    send_and_wait(sim, mac, phy, ex, psdu, tx, waiting, ack_tx);
}

/// Sends `psdu` of the exchange and arms the timeout of what it waits for (`response`: the
/// vector of the awaited CTS or ACK).
#[allow(clippy::too_many_arguments)]
fn send_and_wait(
    sim: &mut Simulation,
    mac: ObjectId,
    phy: ObjectId,
    mut ex: Exchange,
    psdu: Packet,
    tx: TxVector,
    waiting: Waiting,
    response: TxVector,
) {
    ex.waiting = waiting;
    let Ok(duration) = phy::send(sim, phy, psdu, tx) else {
        // A mode the PHY cannot send: the frame is dropped (the scenario check reports such
        // modes before a run).
        if let Ok(Some(t)) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac().active) {
            finish_exchange(sim, mac, t, false);
        }
        return;
    };
    let now = sim.now();
    let m = sim.get_as::<dyn WifiMac>(mac).expect("the MAC is sending").mac();
    // ns-3's ACK (CTS) timeout: the frame, SIFS, a slot and the response's preamble and header.
    let timeout = match waiting {
        Waiting::TxEnd => duration,
        _ => duration + m.timing.sifs + m.timing.slot + preamble_and_header(&response),
    };
    let ev = sim.schedule_call(timeout, response_timeout, mac, 0).expect("a delay >= 0");
    let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("the MAC is sending").mac_mut();
    own_transmission(m, now, duration);
    if waiting != Waiting::TxEnd {
        m.medium.timeout_end = now + timeout;
    }
    if let Some(t) = m.active {
        m.txops[t].current = Some(ex);
    }
    m.timeout_event = Some(ev);
}

/// Our transmission occupies the medium from `now` for `duration`; it ends an EIFS.
fn own_transmission(m: &mut MacCore, now: Time, duration: Time) {
    m.update_backoffs(now);
    m.medium.tx_end = m.medium.tx_end.max(now + duration);
    m.medium.rx_failed = false;
}

/// A control frame (no body) as a PSDU.
fn control_frame(h: WifiMacHeader) -> Packet {
    let mut p = Packet::from_vec(0, Vec::new());
    p.push_header(&h);
    p.push_trailer(&WifiMacTrailer::default());
    p
}

fn micros(t: Time) -> u16 {
    (t.as_nanos().max(0) as u64).div_ceil(1000).min(32_767) as u16
}

/// No response came in time (or a group frame ended).
fn response_timeout(sim: &mut Simulation, mac: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    m.timeout_event = None;
    m.settle(now);
    let Some(t) = m.active else { return };
    let Some(ex) = m.txops[t].current.clone() else { return };
    if ex.waiting == Waiting::TxEnd {
        finish_exchange(sim, mac, t, true);
        return;
    }
    // A response that has started is waited for.
    let phy = m.phy;
    if let Some(end) = phy.and_then(|p| sim.get::<YansWifiPhy>(p).ok()).and_then(|p| p.receiving_until()) {
        if end >= now {
            let ev = sim.schedule_call(end - now, response_timeout, mac, 0).expect("end >= now");
            let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut();
            m.timeout_event = Some(ev);
            m.medium.timeout_end = m.medium.timeout_end.max(end);
            return;
        }
    }
    let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut();
    // The wait counts as busy: the new backoff runs AIFS after the timeout.
    m.medium.timeout_end = now;
    m.active = None;
    m.txops[t].txop_start = None;
    let rts_failed = ex.waiting == Waiting::Cts;
    count_failure(sim, mac, t, ex, rts_failed);
}

/// The frame of function `t` failed an attempt (no response, or an internal collision): the
/// manager learns of it, the frame is retried with a doubled window or dropped at its retry
/// limit, and the function draws a new backoff.
fn count_failure(sim: &mut Simulation, mac: ObjectId, t: usize, mut ex: Exchange, rts_failed: bool) {
    let now = sim.now();
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
    let manager = m.manager;
    let (long, max_ssrc, max_slrc) =
        manager.and_then(|g| sim.get_as::<dyn WifiRemoteStationManager>(g).ok()).map_or((false, 7, 4), |g| {
            (g.core().needs_rts(ex.mpdu.size()), g.core().max_ssrc, g.core().max_slrc)
        });
    // Rate control learns from data frames (and RTS failures apart).
    let data = ex.mpdu.header.kind.is_data();
    let peer = ex.mpdu.header.addr1;
    let limit_reached = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut().txops[t]
        .retries
        .count_failure(rts_failed, long, max_ssrc, max_slrc);
    let mut retransmit = !limit_reached;
    if let Some(g) =
        manager.filter(|_| data).and_then(|g| sim.get_as_mut::<dyn WifiRemoteStationManager>(g).ok())
    {
        if rts_failed {
            // Unanswered RTS stay within MaxSsrc whatever the manager (ns-3's Minstrel would
            // retry them forever: its own limit counts data failures only).
            g.report_rts_failed(peer);
        } else {
            g.report_data_failed(peer);
            retransmit = g.need_retransmission(peer, retransmit);
        }
        if !retransmit {
            g.report_final_data_failed(now, peer);
        }
    }
    if !retransmit {
        let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut();
        m.txops[t].retries.dropped(rts_failed, long);
        m.txops[t].burst.clear();
        m.mac_tx_drop.fire(now, &ex.mpdu.body);
        m.txops[t].current = None;
        m.txops[t].backoff.reset();
        release(sim, mac, t);
        return;
    }
    let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut();
    m.txops[t].backoff.fail();
    ex.waiting = Waiting::Access;
    m.txops[t].current = Some(ex);
    release(sim, mac, t);
}

/// The exchange of function `t` is over (acknowledged, or a group frame sent): reset the
/// window, and go on within the TXOP or release the medium.
fn finish_exchange(sim: &mut Simulation, mac: ObjectId, t: usize, success: bool) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    if let Some(ev) = m.timeout_event.take() {
        sim.cancel(ev);
    }
    let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut();
    let group = m.txops[t].current.as_ref().is_some_and(|c| c.mpdu.is_group());
    m.txops[t].current = None;
    if success && !group {
        m.txops[t].backoff.reset();
    }
    // Within a TXOP with more than SIFS left, the holder looks SIFS later for a frame that
    // fits (ns-3's QosFrameExchangeManager::TransmissionSucceeded).
    let sifs = m.timing.sifs;
    if success && m.txops[t].txop_left(now) > sifs {
        sim.schedule(sifs, move |s| continue_txop(s, mac, t)).expect("SIFS >= 0");
        return;
    }
    end_txop(sim, mac, t);
}

/// Function `t`'s TXOP is over: it gives the medium back.
fn end_txop(sim: &mut Simulation, mac: ObjectId, t: usize) {
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    m.active = None;
    m.txops[t].txop_start = None;
    release(sim, mac, t);
}

/// SIFS after a success within function `t`'s TXOP: its next frame goes if its exchange fits
/// in what is left, else a CF-End gives the rest back.
fn continue_txop(sim: &mut Simulation, mac: ObjectId, t: usize) {
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
    if m.active != Some(t) || m.txops[t].current.is_some() {
        return;
    }
    if next_fits_txop(sim, mac, t) {
        start_transmission(sim, mac, t);
    } else {
        send_cf_end(sim, mac, t);
    }
}

/// Whether the exchange of function `t`'s next frame (the frame, and SIFS and an ACK if it
/// is unicast) fits in what is left of its TXOP. Frames needing RTS/CTS or fragmentation wait
/// for the next TXOP.
fn next_fits_txop(sim: &mut Simulation, mac: ObjectId, t: usize) -> bool {
    let now = sim.now();
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return false };
    let txop = &m.txops[t];
    let (Some(next), Some(manager)) = (txop.queue.front(), m.manager) else { return false };
    let left = txop.txop_left(now);
    if next.size() > m.manager_core(sim).map_or(usize::MAX, |c| c.fragmentation_threshold as usize) {
        return false;
    }
    let (sifs, band, group) = (m.timing.sifs, m.band(), next.is_group());
    let next = next.clone();
    let (tx, rts) = choose_vector(sim, manager, &next);
    let ack = if group {
        Time::ZERO
    } else {
        sifs + airtime(CONTROL_RESPONSE_BYTES, &answer_vector(&tx, band), band)
    };
    !rts && airtime(next.size(), &tx, band) + ack <= left
}

/// Ends function `t`'s TXOP with a CF-End (at the RTS vector, to the broadcast address) when
/// what is left is longer than it, so that the others' NAV is reset (ns-3
/// `SendCfEndIfNeeded`); the medium is given back at its end.
fn send_cf_end(sim: &mut Simulation, mac: ObjectId, t: usize) {
    let now = sim.now();
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
    let (Some(phy), Some(manager)) = (m.phy, m.manager) else { return end_txop(sim, mac, t) };
    let (left, band, me) = (m.txops[t].txop_left(now), m.band(), m.address);
    let Ok(tx) = sim
        .get_as_mut::<dyn WifiRemoteStationManager>(manager)
        .map(|g| g.rts_vector(Mac48Address::BROADCAST))
    else {
        return end_txop(sim, mac, t);
    };
    let psdu = control_frame(WifiMacHeader::control(FrameKind::CfEnd, Mac48Address::BROADCAST, Some(me), 0));
    if airtime(psdu.len(), &tx, band) >= left {
        return end_txop(sim, mac, t);
    }
    let Ok(duration) = phy::send(sim, phy, psdu, tx) else { return end_txop(sim, mac, t) };
    if let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) {
        own_transmission(m, now, duration);
    }
    sim.schedule(duration, move |s| end_txop(s, mac, t)).expect("a duration >= 0");
}

/// A CF-End: the TXOP it ends no longer reserves the medium (ns-3 `NavResetTimeout`).
fn reset_nav(sim: &mut Simulation, mac: ObjectId) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    m.settle(now);
    if m.medium.nav_end > now {
        m.update_backoffs(now);
        m.medium.nav_end = now;
        arm_access(sim, mac);
    }
}

/// Function `t` gives the medium back (ns-3 `NotifyChannelReleased`): a new backoff from its
/// window, and access again if frames remain.
fn release(sim: &mut Simulation, mac: ObjectId, t: usize) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    m.txops[t].backoff.requested = false;
    m.draw_backoff(t, now);
    if m.txops[t].has_frames() {
        request_access(sim, mac, t);
    } else {
        arm_access(sim, mac);
    }
}

// ---------------------------------------------------------------------------------------------
// Receiving

/// The PHY's events.
fn on_event(sim: &mut Simulation, mac: ObjectId, event: PhyEvent) {
    match event {
        PhyEvent::MediumBusy { from, until } => medium_busy(sim, mac, from, until, false),
        PhyEvent::RxFailed => {
            let now = sim.now();
            if let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) {
                m.settle(now);
                (m.medium.rx_end, m.medium.rx_failed) = (now, true);
            }
        }
        PhyEvent::RxOk(ok) => {
            let now = sim.now();
            if let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) {
                m.settle(now);
                (m.medium.rx_end, m.medium.rx_failed) = (now, false);
            }
            receive(sim, mac, ok)
        }
    }
}

fn receive(sim: &mut Simulation, mac: ObjectId, ok: RxOk) {
    let now = sim.now();
    let mut psdu = ok.psdu.clone();
    let (Ok(header), Ok(_)) = (psdu.pop_header::<WifiMacHeader>(), psdu.pop_trailer::<WifiMacTrailer>())
    else {
        return;
    };
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
    let (me, nav_until, sifs, band) = (m.address, m.medium.nav_end, m.timing.sifs, m.band());
    if header.addr1 != me && !header.addr1.is_group() {
        // Virtual carrier sense: another exchange reserves the medium.
        if header.duration_us > 0 && header.duration_us <= 32_767 {
            let until = now + Time::from_micros(i64::from(header.duration_us));
            medium_busy(sim, mac, now, until, true);
        }
        return;
    }
    match header.kind {
        FrameKind::Ack => ack_received(sim, mac, &ok),
        FrameKind::Cts => cts_received(sim, mac, &ok),
        FrameKind::Rts => {
            if nav_until <= now {
                let cts_tx = answer_vector(&ok.tx, band);
                let cts_time = airtime(CONTROL_RESPONSE_BYTES, &cts_tx, band);
                let nav = Time::from_micros(i64::from(header.duration_us)) - sifs - cts_time;
                let h =
                    WifiMacHeader::control(FrameKind::Cts, header.addr2, None, micros(nav.max(Time::ZERO)));
                respond(sim, mac, h, cts_tx, ok.snr);
            }
        }
        FrameKind::CfEnd => reset_nav(sim, mac),
        _ => {
            if !header.addr1.is_group() {
                // The ACK's Duration/ID is what the frame's leaves after it (ns-3
                // SendNormalAck): the rest of a TXOP, or nothing.
                let ack_tx = answer_vector(&ok.tx, band);
                let rest = Time::from_micros(i64::from(header.duration_us))
                    - sifs
                    - airtime(CONTROL_RESPONSE_BYTES, &ack_tx, band);
                let ack = WifiMacHeader::control(FrameKind::Ack, header.addr2, None, micros(rest));
                respond(sim, mac, ack, ack_tx, ok.snr);
            }
            let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
            if is_duplicate(m, &header) {
                m.mac_rx_drop.fire(now, &psdu);
                return;
            }
            let Some(body) = reassemble(m, &header, psdu) else { return };
            if header.kind.is_management() {
                management_received(sim, mac, &header, &body, ok.snr);
            } else {
                data_received(sim, mac, &header, body);
            }
        }
    }
}

/// Remembers the last sequence and fragment number per sender; a retry of it is a duplicate.
fn is_duplicate(m: &mut MacCore, h: &WifiMacHeader) -> bool {
    match m.last_seen.iter_mut().find(|(a, _, _)| *a == h.addr2) {
        Some(e) if h.retry && e.1 == h.sequence && e.2 == h.fragment => true,
        Some(e) => {
            (e.1, e.2) = (h.sequence, h.fragment);
            false
        }
        None => {
            m.last_seen.push((h.addr2, h.sequence, h.fragment));
            false
        }
    }
}

/// Adds a fragment to the sender's MSDU being reassembled; the whole body once the last
/// fragment is in. A fragment out of order (one was lost for good) discards the MSDU, as the
/// receiver cannot complete it.
fn reassemble(m: &mut MacCore, h: &WifiMacHeader, body: Packet) -> Option<Packet> {
    if !h.more_fragments && h.fragment == 0 {
        return Some(body);
    }
    let slot = m.reassembly.iter().position(|(a, _, _, _)| *a == h.addr2);
    if h.fragment == 0 {
        if let Some(i) = slot {
            m.reassembly.swap_remove(i);
        }
        m.reassembly.push((h.addr2, h.sequence, 1, body));
        return None;
    }
    let i = slot?;
    let (_, seq, next, _) = m.reassembly[i];
    if seq != h.sequence || next != h.fragment {
        m.reassembly.swap_remove(i);
        return None;
    }
    m.reassembly[i].3.append(&body);
    m.reassembly[i].2 += 1;
    if h.more_fragments {
        return None;
    }
    Some(m.reassembly.swap_remove(i).3)
}

/// Splits a unicast data MPDU whose size exceeds `threshold` into fragments of at most
/// `threshold` bytes (header and FCS included), numbered from 0, all but the last flagged
/// "more fragments".
fn fragment(mpdu: Mpdu, threshold: usize) -> Vec<Mpdu> {
    let overhead = mpdu.header.serialized_size() + WifiMacHeader::FCS_SIZE;
    let per = threshold.saturating_sub(overhead).max(1);
    let len = mpdu.body.len();
    let count = len.div_ceil(per).max(1);
    (0..count)
        .map(|i| {
            let mut header = mpdu.header;
            header.fragment = i as u8;
            header.more_fragments = i + 1 < count;
            let body = mpdu.body.fragment(i * per, per.min(len - i * per));
            Mpdu { header, body, enqueued: mpdu.enqueued }
        })
        .collect()
}

/// Sends an ACK or CTS SIFS after the frame that solicited it, without channel access.
fn respond(sim: &mut Simulation, mac: ObjectId, header: WifiMacHeader, tx: TxVector, snr: f64) {
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
    let Some(phy) = m.phy else { return };
    let sifs = m.timing.sifs;
    let mut p = control_frame(header);
    p.add_packet_tag(SnrTag(snr));
    sim.schedule(sifs, move |s| {
        let now = s.now();
        if let Ok(d) = phy::send(s, phy, p, tx) {
            if let Ok(m) = s.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) {
                m.settle(now);
                own_transmission(m, now, d);
                arm_access(s, mac);
            }
        }
    })
    .expect("SIFS >= 0");
}

fn ack_received(sim: &mut Simulation, mac: ObjectId, ok: &RxOk) {
    let now = sim.now();
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
    let Some(t) = m.active else { return };
    let Some(ex) = m.txops[t].current.clone() else { return };
    if ex.waiting != Waiting::Ack {
        return;
    }
    let data_snr = ok.psdu.packet_tag::<SnrTag>().map_or(ok.snr, |t| t.0);
    let long = m.manager_core(sim).is_some_and(|c| c.needs_rts(ex.mpdu.size()));
    if let Some(g) = m.manager.and_then(|g| sim.get_as_mut::<dyn WifiRemoteStationManager>(g).ok()) {
        g.report_data_ok(now, ex.mpdu.header.addr1, ok.snr, data_snr, &ex.tx);
    }
    let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut();
    m.medium.timeout_end = now;
    m.txops[t].retries.success(long);
    if let Some(next) = m.txops[t].burst.pop_front() {
        // The next fragment follows SIFS after the ACK, without contending again.
        if let Some(ev) = m.timeout_event.take() {
            sim.cancel(ev);
        }
        let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut();
        m.txops[t].current = Some(Exchange::new(next, ex.tx));
        let sifs = m.timing.sifs;
        sim.schedule(sifs, move |s| transmit_current(s, mac)).expect("SIFS >= 0");
        return;
    }
    finish_exchange(sim, mac, t, true);
}

fn cts_received(sim: &mut Simulation, mac: ObjectId, ok: &RxOk) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let Some(t) = m.active else { return };
    let Some(ex) = m.txops[t].current.as_mut() else { return };
    if ex.waiting != Waiting::Cts {
        return;
    }
    ex.waiting = Waiting::Ack;
    let peer = ex.mpdu.header.addr1;
    m.medium.timeout_end = now;
    m.txops[t].retries.success(false);
    let (timeout, sifs, manager) = (m.timeout_event.take(), m.timing.sifs, m.manager);
    if let Some(ev) = timeout {
        sim.cancel(ev);
    }
    let rts_snr = ok.psdu.packet_tag::<SnrTag>().map_or(ok.snr, |t| t.0);
    if let Some(g) = manager.and_then(|g| sim.get_as_mut::<dyn WifiRemoteStationManager>(g).ok()) {
        g.report_rts_ok(peer, ok.snr, rts_snr);
    }
    sim.schedule(sifs, move |s| {
        let Ok(m) = s.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
        let Some(ex) = m.active.and_then(|t| m.txops[t].current.clone()) else { return };
        send_data(s, mac, ex);
    })
    .expect("SIFS >= 0");
}

fn data_received(sim: &mut Simulation, mac: ObjectId, h: &WifiMacHeader, body: Packet) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let me = m.address;
    let (from, to) = (h.source(), h.destination());
    let mut forward: Option<(Packet, Mac48Address, Mac48Address)> = None;
    let up = match &m.role {
        // A group frame the AP relays back to its sender is not delivered again (SA is us).
        Role::Sta(s) => {
            matches!(s.link, StaLink::Associated(bssid, _) if h.from_ds && h.addr2 == bssid) && h.addr3 != me
        }
        Role::Ap(ap) => {
            let known = ap.stations.iter().any(|(a, _)| *a == h.addr2);
            if !(h.to_ds && known) {
                false
            } else if to == me {
                true
            } else if to.is_group() {
                forward = Some((body.clone(), from, to));
                true
            } else if ap.stations.iter().any(|(a, _)| *a == to) {
                forward = Some((body.clone(), from, to));
                false
            } else {
                true
            }
        }
        Role::Adhoc => !h.to_ds && !h.from_ds,
    };
    if !up && forward.is_none() {
        m.mac_rx_drop.fire(now, &body);
        return;
    }
    if up {
        m.mac_rx.fire(now, &body);
        if let (Some(dev), Some(deliver)) = (m.device, m.deliver) {
            let packet = if forward.is_some() { body.clone() } else { body };
            deliver(sim, dev, Delivery { packet, from, to });
        }
    }
    if let Some((p, from, to)) = forward {
        let _ = enqueue(sim, mac, p, from, to);
    }
}

// ---------------------------------------------------------------------------------------------
// Roles: management

/// The rates of this MAC's Supported Rates elements. An access point marks its BSS basic
/// rates; a station marks none (as ns-3's).
fn supported_rates(m: &MacCore) -> Vec<u8> {
    let Some(standard) = m.standard else { return Vec::new() };
    let ap = matches!(m.role, Role::Ap(_));
    non_ht_modes(&standard).map(|x| rate_octet(x, ap && x.is_bss_basic())).collect()
}

/// The DS Parameter Set of our beacons: the channel, at 2.4 GHz only (as ns-3's).
fn operating_channel_number(sim: &Simulation, m: &MacCore) -> Option<u8> {
    let channel = m.phy.and_then(|p| sim.get::<YansWifiPhy>(p).ok()).and_then(|p| p.operating_channel())?;
    (channel.band == WifiPhyBand::Band2_4GHz).then_some(channel.number)
}

/// What the MAC's capability elements describe (none without a PHY).
fn capabilities(sim: &Simulation, m: &MacCore) -> Option<Capabilities> {
    let p = m.phy.and_then(|p| sim.get::<YansWifiPhy>(p).ok())?;
    Some(Capabilities {
        standard: m.standard?,
        channel: p.operating_channel()?,
        short_gi: p.short_guard_interval(),
        streams: p.max_tx_streams(),
        qos: m.qos_supported,
    })
}

/// Adds the capability elements to a management body (ERP Information in beacons only, as
/// ns-3.42 writes them).
fn add_elements(body: &mut MgmtBody, caps: Option<Capabilities>, carrier: Carrier) {
    let Some(c) = caps else { return };
    if carrier == Carrier::Beacon {
        body.erp = c.erp_information();
    }
    body.rate_selector = c.rate_selector();
    body.elements = c.elements(carrier);
}

fn send_beacon(sim: &mut Simulation, mac: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
    let Role::Ap(ap) = &m.role else { return };
    let interval = ap.beacon_interval;
    let channel = operating_channel_number(sim, m);
    let cap = m.capability();
    let mut body =
        bss_description(FrameKind::Beacon, now, interval, m.ssid.clone(), supported_rates(m), channel, cap);
    add_elements(&mut body, capabilities(sim, m), Carrier::Beacon);
    let h = WifiMacHeader::new(FrameKind::Beacon, Mac48Address::BROADCAST, m.address, m.address);
    enqueue_mgmt(sim, mac, h, &body);
    sim.schedule_call(interval, send_beacon, mac, 0).expect("interval > 0");
    // The AP's slot follows what its BSS uses from this beacon on (ns-3 `SendOneBeacon`).
    let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut();
    if m.is_erp() {
        let short = matches!(&m.role, Role::Ap(ap) if ap.short_slot);
        m.set_slot(short);
    }
}

/// The body of a beacon or probe response: what an AP tells stations of its BSS.
fn bss_description(
    kind: FrameKind,
    now: Time,
    interval: Time,
    ssid: String,
    rates: Vec<u8>,
    channel: Option<u8>,
    capability: u16,
) -> MgmtBody {
    let mut body = MgmtBody::new(kind);
    body.timestamp_us = (now.as_nanos() / 1000) as u64;
    body.beacon_interval_tu = (interval.as_nanos() / 1_024_000).clamp(1, 65_535) as u16;
    body.capability = capability;
    body.ssid = Some(ssid);
    body.rates = rates;
    body.channel = channel;
    body
}

fn management_received(sim: &mut Simulation, mac: ObjectId, h: &WifiMacHeader, body: &Packet, snr: f64) {
    let Ok(body) = MgmtBody::parse(h.kind, &body.to_bytes()) else { return };
    let is_ap = matches!(sim.get_as::<dyn WifiMac>(mac).map(|m| &m.mac().role), Ok(Role::Ap(_)));
    if is_ap {
        ap_management(sim, mac, h, &body);
    } else {
        sta_management(sim, mac, h, &body, snr);
    }
}

fn ap_management(sim: &mut Simulation, mac: ObjectId, h: &WifiMacHeader, body: &MgmtBody) {
    let now = sim.now();
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
    let channel = operating_channel_number(sim, m);
    let caps = capabilities(sim, m);
    let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut();
    let (me, rates, ssid, cap) = (m.address, supported_rates(m), m.ssid.clone(), m.capability());
    let erp = m.is_erp() && m.short_slot_time_supported;
    let Role::Ap(ap) = &mut m.role else { return };
    let response = match h.kind {
        FrameKind::ProbeRequest if body.ssid.as_deref().is_some_and(|s| s.is_empty() || s == ssid) => {
            let kind = FrameKind::ProbeResponse;
            let mut body = bss_description(kind, now, ap.beacon_interval, ssid, rates, channel, cap);
            add_elements(&mut body, caps, Carrier::Beacon);
            Some((kind, body))
        }
        FrameKind::AssocRequest | FrameKind::ReassocRequest => {
            let accepted = body.ssid.as_deref() == Some(ssid.as_str());
            let aid = match ap.stations.iter().find(|(a, _)| *a == h.addr2) {
                Some(&(_, aid)) => aid,
                None if accepted => {
                    let aid = ap.next_aid;
                    ap.next_aid += 1;
                    ap.stations.push((h.addr2, aid));
                    aid
                }
                None => 0,
            };
            if accepted {
                // The BSS keeps the short slot while every station asks for it (from the next
                // beacon on).
                ap.long_slot_stations.retain(|a| *a != h.addr2);
                if body.capability & capability::SHORT_SLOT == 0 {
                    ap.long_slot_stations.push(h.addr2);
                }
                ap.short_slot = erp && ap.long_slot_stations.is_empty();
            }
            let kind = if h.kind == FrameKind::AssocRequest {
                FrameKind::AssocResponse
            } else {
                FrameKind::ReassocResponse
            };
            let mut resp = MgmtBody::new(kind);
            resp.capability =
                if ap.short_slot { cap | capability::SHORT_SLOT } else { cap & !capability::SHORT_SLOT };
            resp.status = if accepted { 0 } else { 1 };
            resp.aid = aid;
            resp.rates = rates;
            add_elements(&mut resp, caps, Carrier::AssocResponse);
            Some((kind, resp))
        }
        FrameKind::Disassociation => {
            ap.stations.retain(|(a, _)| *a != h.addr2);
            ap.long_slot_stations.retain(|a| *a != h.addr2);
            ap.short_slot = erp && ap.long_slot_stations.is_empty();
            None
        }
        _ => None,
    };
    if let Some((kind, body)) = response {
        enqueue_mgmt(sim, mac, WifiMacHeader::new(kind, h.addr2, me, me), &body);
    }
}

fn sta_management(sim: &mut Simulation, mac: ObjectId, h: &WifiMacHeader, body: &MgmtBody, snr: f64) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let ssid = m.ssid.clone();
    let Role::Sta(s) = &mut m.role else { return };
    match h.kind {
        FrameKind::Beacon | FrameKind::ProbeResponse if body.ssid.as_deref() == Some(ssid.as_str()) => {
            let bssid = h.addr2;
            match &mut s.link {
                StaLink::Scanning(best)
                    if (h.kind == FrameKind::Beacon && !s.active_probing
                        || h.kind == FrameKind::ProbeResponse)
                        && best.is_none_or(|(_, b)| snr > b) =>
                {
                    *best = Some((bssid, snr));
                    s.best_capability = body.capability;
                }
                StaLink::Associated(b, _) if *b == bssid && h.kind == FrameKind::Beacon => {
                    s.last_beacon = now;
                    s.beacon_interval = Time::from_micros(i64::from(body.beacon_interval_tu) * 1024);
                    m.follow_ap_slot(body.capability);
                }
                _ => {}
            }
        }
        FrameKind::AssocResponse | FrameKind::ReassocResponse => {
            if let StaLink::WaitAssocResp(bssid) = s.link {
                if h.addr2 == bssid && body.status == 0 {
                    s.link = StaLink::Associated(bssid, body.aid);
                    s.last_beacon = now;
                    let timer = s.timer.take();
                    m.follow_ap_slot(body.capability);
                    if let Some(ev) = timer {
                        sim.cancel(ev);
                    }
                    let m = sim.get_as_mut::<dyn WifiMac>(mac).expect("looked up above").mac_mut();
                    m.assoc.fire(now, &bssid);
                    schedule_beacon_watch(sim, mac);
                }
            }
        }
        FrameKind::Disassociation => {
            if let StaLink::Associated(bssid, _) = s.link {
                if h.addr2 == bssid {
                    lose_association(sim, mac);
                }
            }
        }
        _ => {}
    }
}

fn set_sta_timer(sim: &mut Simulation, mac: ObjectId, after: Time, f: fn(&mut Simulation, ObjectId, u64)) {
    let ev = sim.schedule_call(after, f, mac, 0).expect("a delay >= 0");
    if let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac) {
        if let Role::Sta(s) = &mut m.mac_mut().role {
            if let Some(old) = s.timer.replace(ev) {
                sim.cancel(old);
            }
        }
    }
}

fn start_scanning(sim: &mut Simulation, mac: ObjectId, _: u64) {
    let caps = sim.get_as::<dyn WifiMac>(mac).ok().and_then(|m| capabilities(sim, m.mac()));
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let ssid = m.ssid.clone();
    let me = m.address;
    let rates = supported_rates(m);
    let Role::Sta(s) = &mut m.role else { return };
    s.link = StaLink::Scanning(None);
    let (active, wait) =
        (s.active_probing, if s.active_probing { s.probe_request_timeout } else { s.wait_beacon_timeout });
    if active {
        let mut body = MgmtBody::new(FrameKind::ProbeRequest);
        body.ssid = Some(ssid);
        body.rates = rates;
        add_elements(&mut body, caps, Carrier::Request);
        let h =
            WifiMacHeader::new(FrameKind::ProbeRequest, Mac48Address::BROADCAST, me, Mac48Address::BROADCAST);
        enqueue_mgmt(sim, mac, h, &body);
    }
    set_sta_timer(sim, mac, wait, scanning_done);
}

fn scanning_done(sim: &mut Simulation, mac: ObjectId, _: u64) {
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let Role::Sta(s) = &mut m.role else { return };
    s.timer = None;
    match s.link {
        StaLink::Scanning(Some((bssid, _))) => {
            s.link = StaLink::WaitAssocResp(bssid);
            let capability = s.best_capability;
            m.follow_ap_slot(capability);
            send_assoc_request(sim, mac, 0);
        }
        StaLink::Scanning(None) => start_scanning(sim, mac, 0),
        _ => {}
    }
}

fn send_assoc_request(sim: &mut Simulation, mac: ObjectId, _: u64) {
    let caps = sim.get_as::<dyn WifiMac>(mac).ok().and_then(|m| capabilities(sim, m.mac()));
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let ssid = m.ssid.clone();
    let me = m.address;
    let rates = supported_rates(m);
    let cap = m.capability();
    let Role::Sta(s) = &mut m.role else { return };
    let StaLink::WaitAssocResp(bssid) = s.link else { return };
    let timeout = s.assoc_request_timeout;
    let mut body = MgmtBody::new(FrameKind::AssocRequest);
    body.capability = cap;
    // ns-3 asks for no listen interval (it has no power save).
    body.listen_interval = 0;
    body.ssid = Some(ssid);
    body.rates = rates;
    add_elements(&mut body, caps, Carrier::Request);
    enqueue_mgmt(sim, mac, WifiMacHeader::new(FrameKind::AssocRequest, bssid, me, bssid), &body);
    set_sta_timer(sim, mac, timeout, send_assoc_request);
}

fn schedule_beacon_watch(sim: &mut Simulation, mac: ObjectId) {
    let Ok(m) = sim.get_as::<dyn WifiMac>(mac).map(|m| m.mac()) else { return };
    let Role::Sta(s) = &m.role else { return };
    let due = s.last_beacon + s.beacon_loss_limit();
    let after = (due - sim.now()).max(Time::ZERO);
    set_sta_timer(sim, mac, after, beacon_watch);
}

fn beacon_watch(sim: &mut Simulation, mac: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let Role::Sta(s) = &mut m.role else { return };
    s.timer = None;
    if !matches!(s.link, StaLink::Associated(..)) {
        return;
    }
    if now - s.last_beacon >= s.beacon_loss_limit() {
        lose_association(sim, mac);
    } else {
        schedule_beacon_watch(sim, mac);
    }
}

fn lose_association(sim: &mut Simulation, mac: ObjectId) {
    let now = sim.now();
    let Ok(m) = sim.get_as_mut::<dyn WifiMac>(mac).map(|m| m.mac_mut()) else { return };
    let Role::Sta(s) = &mut m.role else { return };
    let StaLink::Associated(bssid, _) = s.link else { return };
    s.link = StaLink::Scanning(None);
    m.deassoc.fire(now, &bssid);
    sim.schedule_call(Time::ZERO, start_scanning, mac, 0).expect("a delay >= 0");
}

iodsim_core::log_component!("WifiMac", "iodsim::wifi");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unanswered_rts_and_unacknowledged_long_data_count_against_their_own_limits() {
        // MaxSsrc 7, MaxSlrc 4: three lost RTS leave the long data frame its four attempts.
        let mut r = RetryCounts::default();
        for _ in 0..3 {
            assert!(!r.count_failure(true, true, 7, 4));
        }
        for _ in 0..3 {
            assert!(!r.count_failure(false, true, 7, 4));
        }
        assert!(r.count_failure(false, true, 7, 4), "the fourth data failure drops it");
        r.dropped(false, true);
        assert_eq!(r.long, 0, "the count restarts after a drop");
        // A short frame counts every failure against MaxSsrc.
        let mut r = RetryCounts::default();
        assert!((0..6).all(|_| !r.count_failure(false, false, 7, 4)));
        assert!(r.count_failure(false, false, 7, 4));
        r.dropped(false, false);
        // Lost RTS alone reach MaxSsrc; an answered RTS restarts the short count.
        let mut r = RetryCounts::default();
        assert!((0..5).all(|_| !r.count_failure(true, true, 7, 4)));
        r.success(false);
        assert!((0..6).all(|_| !r.count_failure(true, true, 7, 4)));
        assert!(r.count_failure(true, true, 7, 4));
    }
}
