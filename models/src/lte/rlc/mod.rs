//! The RLC (3GPP TS 36.322) entities of a radio bearer, one object per bearer and end behind
//! the `ns3::LteRlc` interface ([`LteRlc`]) the MACs call:
//! - `ns3::LteRlcSm`, ns-3's saturation mode: a source that always has data, filling every
//!   transmission opportunity with one PDU, and a sink that counts what arrives (the workload
//!   of ns-3's scheduler test suites);
//! - `ns3::LteRlcTm`, the transparent mode: SDUs pass whole, without a header, when an
//!   opportunity holds them (the mode of the RRC's SRB0 in the real protocol);
//! - `ns3::LteRlcUm`, the unacknowledged mode, around the protocol machine of [`um`]
//!   (segmentation, concatenation, reordering, t-Reordering);
//! - `ns3::LteRlcAm`, the acknowledged mode, around [`am`] (ARQ with status reports, polling,
//!   retransmission, the three timers).
//!
//! The free functions ([`transmit_sdu`], [`tx_opportunity`], [`receive`]) are what the MACs and
//! the layer above use: they fire the interface's traces (`TxPDU`, `RxPDU` with the delay since
//! the PDU was sent, `TxDrop`), report buffer changes to the MAC, hand SDUs up and keep one
//! timer event per entity at the machine's deadline.

pub mod am;
pub mod um;

use super::messages::MacPdu;
use crate::network::Packet;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::sim::EventId;
use iodsim_core::{
    register_interface, register_type, AttrKind, Object, ObjectId, ObjectType, Simulation, Time,
    TracedCallback, Unit,
};

/// What an RLC entity has waiting, as the MAC reports it to the scheduler.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct BufferStatus {
    /// Bytes of new data.
    pub tx_queue: u32,
    /// Bytes of retransmissions.
    pub retx_queue: u32,
    /// Bytes of status PDUs.
    pub status_pdu: u32,
}

impl BufferStatus {
    /// Everything waiting.
    pub fn total(&self) -> u32 {
        self.tx_queue + self.retx_queue + self.status_pdu
    }
}

/// Which MAC an entity reports to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RlcSide {
    /// Not bound yet.
    #[default]
    Unbound,
    /// The eNB MAC (downlink sender).
    Enb(ObjectId),
    /// The UE MAC (uplink sender).
    Ue(ObjectId),
}

/// Where an entity hands the SDUs it reassembles (the PDCP, a test sink).
pub type SduSink = fn(&mut Simulation, ObjectId, Packet);

/// What every RLC entity shares.
#[derive(Debug, Default)]
pub struct RlcCore {
    /// The UE.
    pub rnti: u16,
    /// The logical channel.
    pub lcid: u8,
    /// The MAC it reports to.
    pub side: RlcSide,
    /// The layer above: where received SDUs go.
    pub upper: Option<(SduSink, ObjectId)>,
    /// The UE's IMSI and the cell, for the statistics.
    pub imsi: u64,
    /// The serving cell.
    pub cell: u16,
    /// The statistics calculator the entity reports its PDUs to (`LteHelper::enable_rlc_traces`).
    pub stats: Option<std::rc::Rc<std::cell::RefCell<super::stats::RadioBearerStatsCalculator>>>,
    timer: Option<(Time, EventId)>,
    tx_pdu: TracedCallback<(u16, u8, u32)>,
    rx_pdu: TracedCallback<(u16, u8, u32, u64)>,
    tx_drop: TracedCallback<Packet>,
}

/// An RLC entity (ns-3 `ns3::LteRlc`).
pub trait LteRlc: Object {
    /// The shared part.
    fn core(&self) -> &RlcCore;
    /// The shared part, mutably.
    fn core_mut(&mut self) -> &mut RlcCore;
    /// Sets up the protocol machine from the attributes (after they are set).
    fn start(&mut self) {}
    /// An SDU from above; false when dropped.
    fn push_sdu(&mut self, now: Time, sdu: Packet) -> bool;
    /// What waits.
    fn buffer_status(&self) -> BufferStatus;
    /// The PDU filling an opportunity of `bytes`, if any.
    fn build_pdu(&mut self, now: Time, bytes: u32) -> Option<Packet>;
    /// A PDU arrived: the SDUs it completes.
    fn accept_pdu(&mut self, now: Time, pdu: Packet) -> Vec<Packet>;
    /// The machine's next deadline.
    fn deadline(&self) -> Option<Time> {
        None
    }
    /// The deadline passed: the SDUs that frees.
    fn expire(&mut self, _now: Time) -> Vec<Packet> {
        Vec::new()
    }
}

fn describe_rlc(t: TypeBuilder<dyn LteRlc>) -> TypeBuilder<dyn LteRlc> {
    t.help("An RLC entity of one radio bearer at one end.")
        .group("Lte")
        .trace("TxPDU", "A PDU went to the MAC (RNTI, LCID, bytes).", |r| &mut r.core_mut().tx_pdu)
        .trace("RxPDU", "A PDU arrived (RNTI, LCID, bytes, delay in ns).", |r| &mut r.core_mut().rx_pdu)
        .trace("TxDrop", "An SDU was dropped (buffer full).", |r| &mut r.core_mut().tx_drop)
}
register_interface!(dyn LteRlc, "ns3::LteRlc", describe_rlc);

impl RlcCore {
    /// The `TxPDU` trace, for typed sinks ([`iodsim_core::Simulation::connect_trace`]).
    pub fn tx_pdu_trace(&mut self) -> &mut TracedCallback<(u16, u8, u32)> {
        &mut self.tx_pdu
    }

    /// The `RxPDU` trace (RNTI, LCID, bytes, delay in ns).
    pub fn rx_pdu_trace(&mut self) -> &mut TracedCallback<(u16, u8, u32, u64)> {
        &mut self.rx_pdu
    }

    /// The `TxDrop` trace.
    pub fn tx_drop_trace(&mut self) -> &mut TracedCallback<Packet> {
        &mut self.tx_drop
    }
}

/// Binds entity `rlc` to UE `rnti`'s logical channel `lcid` and its MAC, and starts it.
pub fn bind(
    sim: &mut Simulation,
    rlc: ObjectId,
    rnti: u16,
    lcid: u8,
    side: RlcSide,
) -> Result<(), iodsim_core::ObjectError> {
    let r = sim.get_as_mut::<dyn LteRlc>(rlc)?;
    let core = r.core_mut();
    (core.rnti, core.lcid, core.side) = (rnti, lcid, side);
    r.start();
    report(sim, rlc);
    Ok(())
}

/// Tells the entity's MAC that its buffer changed.
fn report(sim: &mut Simulation, rlc: ObjectId) {
    match sim.get_as::<dyn LteRlc>(rlc).map(|r| r.core().side) {
        Ok(RlcSide::Enb(mac)) => super::enb::report_buffer(sim, mac, rlc),
        Ok(RlcSide::Ue(mac)) => super::ue::buffer_changed(sim, mac),
        _ => {}
    }
}

/// An SDU from the layer above (ns-3 `TransmitPdcpPdu`); false when it was dropped.
pub fn transmit_sdu(sim: &mut Simulation, rlc: ObjectId, sdu: Packet) -> bool {
    let now = sim.now();
    let Ok(r) = sim.get_as_mut::<dyn LteRlc>(rlc) else { return false };
    let accepted = r.push_sdu(now, sdu.clone());
    if !accepted {
        r.core_mut().tx_drop.fire(now, &sdu);
        return false;
    }
    report(sim, rlc);
    true
}

/// A transmission opportunity of `bytes` from the MAC: the PDU, if the entity has one.
pub fn tx_opportunity(sim: &mut Simulation, rlc: ObjectId, bytes: u32) -> Option<MacPdu> {
    let now = sim.now();
    let r = sim.get_as_mut::<dyn LteRlc>(rlc).ok()?;
    let packet = r.build_pdu(now, bytes)?;
    let core = r.core_mut();
    let (rnti, lcid) = (core.rnti, core.lcid);
    core.tx_pdu.fire(now, &(rnti, lcid, packet.len() as u32));
    if let Some(stats) = &core.stats {
        let downlink = matches!(core.side, RlcSide::Enb(_));
        let key = super::stats::BearerKey { cell: core.cell, imsi: core.imsi, rnti, lcid };
        stats.borrow_mut().tx_pdu(now, downlink, key, packet.len() as u32);
    }
    rearm(sim, rlc);
    report(sim, rlc);
    Some(MacPdu { rnti, lcid, packet, sent: now })
}

/// The buffer status of entity `rlc`.
pub fn buffer_status(sim: &Simulation, rlc: ObjectId) -> BufferStatus {
    sim.get_as::<dyn LteRlc>(rlc).map(|r| r.buffer_status()).unwrap_or_default()
}

/// A PDU arrived from the MAC.
pub fn receive(sim: &mut Simulation, rlc: ObjectId, pdu: MacPdu) {
    let now = sim.now();
    let Ok(r) = sim.get_as_mut::<dyn LteRlc>(rlc) else { return };
    let delay = (now - pdu.sent).as_nanos().max(0) as u64;
    let core = r.core_mut();
    core.rx_pdu.fire(now, &(core.rnti, core.lcid, pdu.packet.len() as u32, delay));
    if let Some(stats) = &core.stats {
        let downlink = matches!(core.side, RlcSide::Ue(_));
        let key =
            super::stats::BearerKey { cell: core.cell, imsi: core.imsi, rnti: core.rnti, lcid: core.lcid };
        stats.borrow_mut().rx_pdu(now, downlink, key, pdu.packet.len() as u32, delay);
    }
    let sdus = r.accept_pdu(now, pdu.packet);
    deliver(sim, rlc, sdus);
    rearm(sim, rlc);
    report(sim, rlc); // a status report may wait now
}

fn deliver(sim: &mut Simulation, rlc: ObjectId, sdus: Vec<Packet>) {
    let Some((sink, target)) = sim.get_as::<dyn LteRlc>(rlc).ok().and_then(|r| r.core().upper) else {
        return;
    };
    for sdu in sdus {
        sink(sim, target, sdu);
    }
}

/// Keeps one timer event at the machine's deadline.
fn rearm(sim: &mut Simulation, rlc: ObjectId) {
    let Ok(r) = sim.get_as::<dyn LteRlc>(rlc) else { return };
    let (want, have) = (r.deadline(), r.core().timer);
    if want == have.map(|(t, _)| t) {
        return;
    }
    if let Some((_, event)) = have {
        sim.cancel(event);
    }
    let now = sim.now();
    let timer = want.and_then(|at| {
        let event = sim.schedule_call((at - now).max(Time::ZERO), expired, rlc, 0).ok()?;
        Some((at, event))
    });
    if let Ok(r) = sim.get_as_mut::<dyn LteRlc>(rlc) {
        r.core_mut().timer = timer;
    }
}

fn expired(sim: &mut Simulation, rlc: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(r) = sim.get_as_mut::<dyn LteRlc>(rlc) else { return };
    r.core_mut().timer = None;
    let sdus = r.expire(now);
    deliver(sim, rlc, sdus);
    rearm(sim, rlc);
    report(sim, rlc);
}

/// The saturation-mode RLC of one logical channel at one end.
#[derive(Debug, Default)]
pub struct LteRlcSm {
    core: RlcCore,
}

impl Object for LteRlcSm {}

impl ObjectType for LteRlcSm {
    const NAME: &'static str = "ns3::LteRlcSm";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("RLC saturation mode: always data to send, PDUs counted on arrival.")
            .group("Lte")
            .parent::<dyn LteRlc>()
            .implements::<dyn LteRlc>(|r| r, |r| r)
    }
}
register_type!(LteRlcSm);

/// The queue the saturation mode always reports (ns-3's figure).
const SATURATED_QUEUE: u32 = 80_000;

impl LteRlc for LteRlcSm {
    fn core(&self) -> &RlcCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut RlcCore {
        &mut self.core
    }
    /// Upper-layer SDUs are ignored: the mode makes its own data.
    fn push_sdu(&mut self, _: Time, _: Packet) -> bool {
        true
    }
    fn buffer_status(&self) -> BufferStatus {
        BufferStatus { tx_queue: SATURATED_QUEUE, ..BufferStatus::default() }
    }
    fn build_pdu(&mut self, _: Time, bytes: u32) -> Option<Packet> {
        (bytes > 0).then(|| Packet::with_uid_zeros(0, bytes as usize))
    }
    /// Counted (`RxPDU`), not handed up.
    fn accept_pdu(&mut self, _: Time, _: Packet) -> Vec<Packet> {
        Vec::new()
    }
}

/// The transparent-mode RLC of one logical channel at one end.
#[derive(Debug)]
pub struct LteRlcTm {
    core: RlcCore,
    max_tx_buffer: u32,
    buffer: std::collections::VecDeque<Packet>,
    buffered: u32,
}

impl Default for LteRlcTm {
    fn default() -> Self {
        LteRlcTm {
            core: RlcCore::default(),
            max_tx_buffer: 2 * 1024 * 1024,
            buffer: Default::default(),
            buffered: 0,
        }
    }
}

impl Object for LteRlcTm {}

impl ObjectType for LteRlcTm {
    const NAME: &'static str = "ns3::LteRlcTm";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("RLC transparent mode: SDUs whole, no header (TS 36.322 4.2.1.1).")
            .group("Lte")
            .parent::<dyn LteRlc>()
            .implements::<dyn LteRlc>(|r| r, |r| r)
            .attr(
                "MaxTxBufferSize",
                "Largest transmit buffer; SDUs beyond it are dropped.",
                AttrKind::uint32(Unit::Byte),
                2u32 * 1024 * 1024,
                |r| r.max_tx_buffer,
                |r, v| r.max_tx_buffer = v,
            )
    }
}
register_type!(LteRlcTm);

impl LteRlc for LteRlcTm {
    fn core(&self) -> &RlcCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut RlcCore {
        &mut self.core
    }
    fn push_sdu(&mut self, _: Time, sdu: Packet) -> bool {
        if self.buffered + sdu.len() as u32 > self.max_tx_buffer {
            return false;
        }
        self.buffered += sdu.len() as u32;
        self.buffer.push_back(sdu);
        true
    }
    fn buffer_status(&self) -> BufferStatus {
        BufferStatus { tx_queue: self.buffered, ..BufferStatus::default() }
    }
    /// The first SDU if the opportunity holds it (no segmentation in this mode).
    fn build_pdu(&mut self, _: Time, bytes: u32) -> Option<Packet> {
        if self.buffer.front()?.len() as u32 > bytes {
            return None;
        }
        let sdu = self.buffer.pop_front()?;
        self.buffered -= sdu.len() as u32;
        Some(sdu)
    }
    fn accept_pdu(&mut self, _: Time, pdu: Packet) -> Vec<Packet> {
        vec![pdu]
    }
}

/// The unacknowledged-mode RLC of one logical channel at one end.
#[derive(Debug)]
pub struct LteRlcUm {
    core: RlcCore,
    max_tx_buffer: u32,
    reordering_timer: Time,
    tx: um::UmTx,
    rx: um::UmRx,
}

impl Default for LteRlcUm {
    fn default() -> Self {
        LteRlcUm {
            core: RlcCore::default(),
            max_tx_buffer: 10 * 1024,
            reordering_timer: Time::from_millis(100),
            tx: um::UmTx::new(10 * 1024),
            rx: um::UmRx::new(Time::from_millis(100)),
        }
    }
}

impl Object for LteRlcUm {}

impl ObjectType for LteRlcUm {
    const NAME: &'static str = "ns3::LteRlcUm";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("RLC unacknowledged mode: segmentation, concatenation, reordering (TS 36.322).")
            .group("Lte")
            .parent::<dyn LteRlc>()
            .implements::<dyn LteRlc>(|r| r, |r| r)
            .attr(
                "MaxTxBufferSize",
                "Largest transmit buffer; SDUs beyond it are dropped.",
                AttrKind::uint32(Unit::Byte),
                10u32 * 1024,
                |r| r.max_tx_buffer,
                |r, v| r.max_tx_buffer = v,
            )
            .attr(
                "ReorderingTimer",
                "t-Reordering: how long a missing PDU is waited for.",
                AttrKind::time(),
                Time::from_millis(100),
                |r| r.reordering_timer,
                |r, v| r.reordering_timer = v,
            )
    }
}
register_type!(LteRlcUm);

impl LteRlc for LteRlcUm {
    fn core(&self) -> &RlcCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut RlcCore {
        &mut self.core
    }
    fn start(&mut self) {
        self.tx = um::UmTx::new(self.max_tx_buffer as usize);
        self.rx = um::UmRx::new(self.reordering_timer);
    }
    fn push_sdu(&mut self, _: Time, sdu: Packet) -> bool {
        self.tx.push_sdu(sdu)
    }
    fn buffer_status(&self) -> BufferStatus {
        BufferStatus { tx_queue: self.tx.queued_bytes(), ..BufferStatus::default() }
    }
    fn build_pdu(&mut self, _: Time, bytes: u32) -> Option<Packet> {
        self.tx.tx_opportunity(bytes as usize)
    }
    fn accept_pdu(&mut self, now: Time, pdu: Packet) -> Vec<Packet> {
        // A PDU that does not parse is dropped, as a corrupted one would be.
        self.rx.receive(now, pdu).unwrap_or_default()
    }
    fn deadline(&self) -> Option<Time> {
        self.rx.timeout()
    }
    fn expire(&mut self, now: Time) -> Vec<Packet> {
        self.rx.on_timeout(now)
    }
}

/// The acknowledged-mode RLC of one logical channel at one end.
#[derive(Debug)]
pub struct LteRlcAm {
    core: RlcCore,
    settings: am::AmSettings,
    machine: am::RlcAm,
}

impl Default for LteRlcAm {
    fn default() -> Self {
        let settings = am::AmSettings::default();
        LteRlcAm { core: RlcCore::default(), settings, machine: am::RlcAm::new(settings) }
    }
}

impl Object for LteRlcAm {}

impl ObjectType for LteRlcAm {
    const NAME: &'static str = "ns3::LteRlcAm";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("RLC acknowledged mode: ARQ with status reports and polling (TS 36.322).")
            .group("Lte")
            .parent::<dyn LteRlc>()
            .implements::<dyn LteRlc>(|r| r, |r| r)
            .attr(
                "PollRetransmitTimer",
                "t-PollRetransmit: how long a poll waits for its status report.",
                AttrKind::time(),
                Time::from_millis(20),
                |r| r.settings.poll_retransmit,
                |r, v| r.settings.poll_retransmit = v,
            )
            .attr(
                "ReorderingTimer",
                "t-Reordering: how long a missing PDU is waited for before it is reported.",
                AttrKind::time(),
                Time::from_millis(10),
                |r| r.settings.reordering,
                |r, v| r.settings.reordering = v,
            )
            .attr(
                "StatusProhibitTimer",
                "t-StatusProhibit: the least time between two status reports.",
                AttrKind::time(),
                Time::from_millis(10),
                |r| r.settings.status_prohibit,
                |r, v| r.settings.status_prohibit = v,
            )
            .attr(
                "TxOpportunityForRetxAlwaysBigEnough",
                "Send a retransmission even in a smaller opportunity (ns-3's test shortcut).",
                AttrKind::Bool,
                false,
                |r| r.settings.retx_always_fits,
                |r, v| r.settings.retx_always_fits = v,
            )
            .attr(
                "MaxTxBufferSize",
                "Largest transmit buffer; SDUs beyond it are dropped.",
                AttrKind::uint32(Unit::Byte),
                10u32 * 1024,
                |r| r.settings.max_tx_buffer as u32,
                |r, v| r.settings.max_tx_buffer = v as usize,
            )
    }
}
register_type!(LteRlcAm);

impl LteRlc for LteRlcAm {
    fn core(&self) -> &RlcCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut RlcCore {
        &mut self.core
    }
    fn start(&mut self) {
        self.machine = am::RlcAm::new(self.settings);
    }
    fn push_sdu(&mut self, _: Time, sdu: Packet) -> bool {
        self.machine.push_sdu(sdu)
    }
    fn buffer_status(&self) -> BufferStatus {
        self.machine.buffer_status()
    }
    fn build_pdu(&mut self, now: Time, bytes: u32) -> Option<Packet> {
        self.machine.tx_opportunity(now, bytes as usize)
    }
    fn accept_pdu(&mut self, now: Time, pdu: Packet) -> Vec<Packet> {
        self.machine.receive(now, pdu).unwrap_or_default()
    }
    fn deadline(&self) -> Option<Time> {
        self.machine.deadline()
    }
    fn expire(&mut self, now: Time) -> Vec<Packet> {
        self.machine.expire(now);
        Vec::new()
    }
}

impl LteRlcAm {
    /// PDUs dropped after the most retransmissions.
    pub fn discarded(&self) -> u32 {
        self.machine.discarded()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transparent_mode_passes_whole_sdus() {
        let mut tm = LteRlcTm::default();
        assert!(tm.push_sdu(Time::ZERO, Packet::from_vec(1, vec![1; 100])));
        assert_eq!(tm.buffer_status().tx_queue, 100);
        assert!(tm.build_pdu(Time::ZERO, 99).is_none(), "no segmentation");
        let pdu = tm.build_pdu(Time::ZERO, 100).unwrap();
        assert_eq!(pdu.len(), 100);
        assert_eq!(tm.accept_pdu(Time::ZERO, pdu).len(), 1);
        assert_eq!(tm.buffer_status().tx_queue, 0);
    }

    #[test]
    fn saturation_fills_every_opportunity() {
        let mut sim = Simulation::new();
        let rlc = sim.create::<LteRlcSm>().unwrap().id();
        bind(&mut sim, rlc, 3, 3, RlcSide::Unbound).unwrap();
        let pdu = tx_opportunity(&mut sim, rlc, 277).unwrap();
        assert_eq!((pdu.rnti, pdu.lcid, pdu.packet.len()), (3, 3, 277));
        assert_eq!(buffer_status(&sim, rlc).tx_queue, 80_000);
    }
}
